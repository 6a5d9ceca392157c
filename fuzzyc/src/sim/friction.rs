//! Friction maps (`docs/drive-model.md` §5): the Stribeck curve `g(v)` shared by the regularised Coulomb map
//! and the LuGre bristle model.

use super::params::{Friction, PlantParams};

/// Friction force and bristle rate for one state.
#[derive(Debug, Clone, Copy)]
pub struct FrictionOut {
    /// Friction force opposing motion, N.
    pub force: f64,
    /// dz/dt of the LuGre bristle state (0 for the tanh map).
    pub dz: f64,
}

/// `g(v) = F_c + (F_s − F_c) exp(−(v/v_s)²)`.
#[inline]
pub fn stribeck(p: &PlantParams, v: f64) -> f64 {
    let q = v / p.v_s;
    p.f_c + (p.f_s - p.f_c) * (-q * q).exp()
}

/// Friction of the chosen map at velocity `v` and bristle deflection `z`.
#[inline]
pub fn friction(p: &PlantParams, v: f64, z: f64) -> FrictionOut {
    let g = stribeck(p, v);
    match p.friction {
        Friction::Tanh => FrictionOut {
            force: g * (v / p.v_eps).tanh() + p.b_v * v,
            dz: 0.0,
        },
        Friction::Lugre => {
            let dz = v - p.sigma0 * v.abs() * z / g;
            FrictionOut {
                force: p.sigma0 * z + p.sigma1 * dz + p.b_v * v,
                dz,
            }
        }
    }
}
