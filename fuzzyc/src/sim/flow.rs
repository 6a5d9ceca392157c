//! Mass flow through one metering edge of the valve (spec §3), with the laminar patch that
//! keeps the slope finite as the pressure difference vanishes.

use super::params::{FlowModel, PlantParams};

/// The constants of the chosen flow law, computed once per plant.
#[derive(Debug, Clone, Copy)]
pub struct FlowLaw {
    model: FlowModel,
    k: f64,
    inv_k: f64,
    /// Critical pressure ratio of the law (b* or b_iso).
    b_crit: f64,
    c1: f64,
    c2: f64,
    r_lam: f64,
    /// ψ(r_lam) / (1 − r_lam): the slope of the laminar patch.
    lam_slope: f64,
    /// ISO 6358: C_iso ρ0 √T0 / A_valve, so that ṁ = iso_gain · a · p_u / √T_u · φ(r).
    iso_gain: f64,
}

impl FlowLaw {
    /// Precomputes the law of `p`.
    pub fn new(p: &PlantParams) -> Self {
        let k = p.k;
        let c1 = (k / p.r_gas * (2.0 / (k + 1.0)).powf((k + 1.0) / (k - 1.0))).sqrt();
        let c2 = (2.0 * k / (p.r_gas * (k - 1.0))).sqrt();
        let b_crit = match p.flow_model {
            FlowModel::Sanville => (2.0 / (k + 1.0)).powf(k / (k - 1.0)),
            FlowModel::Iso6358 => p.b_iso,
        };
        let mut law = Self {
            model: p.flow_model,
            k,
            inv_k: 1.0 / k,
            b_crit,
            c1,
            c2,
            r_lam: p.r_lam,
            lam_slope: 0.0,
            iso_gain: p.c_iso * p.rho0 * p.t0.sqrt() / p.a_valve,
        };
        law.lam_slope = law.psi_turbulent(p.r_lam) / (1.0 - p.r_lam);
        law
    }

    /// ψ (Sanville, units √(kg K/J)·…) or φ (ISO, dimensionless) without the laminar patch.
    fn psi_turbulent(&self, r: f64) -> f64 {
        match self.model {
            FlowModel::Sanville => {
                if r <= self.b_crit {
                    self.c1
                } else {
                    // r^(1/k) · √(1 − r^((k−1)/k)), with r^((k−1)/k) = r / r^(1/k): one powf.
                    let r1k = r.powf(self.inv_k);
                    self.c2 * r1k * (1.0 - r / r1k).max(0.0).sqrt()
                }
            }
            FlowModel::Iso6358 => {
                if r <= self.b_crit {
                    1.0
                } else {
                    let q = (r - self.b_crit) / (1.0 - self.b_crit);
                    (1.0 - q * q).max(0.0).sqrt()
                }
            }
        }
    }

    /// The flow function of the pressure ratio, laminar patch included.
    pub fn psi(&self, r: f64) -> f64 {
        if r > self.r_lam {
            self.lam_slope * (1.0 - r)
        } else {
            self.psi_turbulent(r)
        }
    }

    /// Signed mass flow (kg/s) through area `a` from node a (p_a, T_a) to node b (p_b, T_b):
    /// positive when air flows from a to b. The upstream node is the one at higher pressure.
    #[inline]
    pub fn mass_flow(&self, a: f64, p_a: f64, t_a: f64, p_b: f64, t_b: f64) -> f64 {
        if a <= 0.0 {
            return 0.0;
        }
        let (pu, tu, pd, sign) = if p_a >= p_b {
            (p_a, t_a, p_b, 1.0)
        } else {
            (p_b, t_b, p_a, -1.0)
        };
        let r = pd / pu;
        let gain = match self.model {
            FlowModel::Sanville => 1.0,
            FlowModel::Iso6358 => self.iso_gain,
        };
        sign * gain * a * pu / tu.sqrt() * self.psi(r)
    }

    /// The ratio of specific heats this law was built for.
    pub fn k(&self) -> f64 {
        self.k
    }

    /// The critical pressure ratio: below it the flow is choked.
    pub fn critical_ratio(&self) -> f64 {
        self.b_crit
    }

    /// Choked mass flow per unit area, upstream pressure and 1/√(upstream temperature):
    /// [`FlowLaw::mass_flow`] is this times `a·p_u/√T_u·ψ(r)/ψ(0)`.
    pub fn choked(&self) -> f64 {
        self.mass_flow(1.0, 1.0, 1.0, 0.0, 1.0)
    }
}
