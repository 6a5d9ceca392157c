//! The plant ODE of `docs/drive-model.md` §1–5: carriage, valve spool, two chambers.
//!
//! The state is `[x, v, p1, p2, s, m1, m2, z]` followed by one quadrature, the net
//! air mass drawn from the supply (for the `air_mass_kg` metric), so that it is integrated with
//! the same accuracy as the rest.

use super::flow::FlowLaw;
use super::friction::friction;
use super::params::{Friction, PlantParams, Thermo};
use nalgebra::SVector;

/// Typical velocity for error control, m/s: small, because while the carriage creeps at
/// v ~ v_eps the time of breakaway depends on the velocity to that level.
pub const V_SCALE: f64 = 1e-3;

/// Length of the integrated state vector.
pub const N: usize = 9;
/// The integrated state: see the index constants.
pub type State = SVector<f64, N>;

/// Carriage position from end 1, m.
pub const X: usize = 0;
/// Carriage velocity, m/s.
pub const V: usize = 1;
/// Pressure of chamber 1 (the one that grows with x), Pa absolute.
pub const P1: usize = 2;
/// Pressure of chamber 2, Pa absolute.
pub const P2: usize = 3;
/// Spool position, normalised −1…1.
pub const S: usize = 4;
/// Air mass in chamber 1, kg.
pub const M1: usize = 5;
/// Air mass in chamber 2, kg.
pub const M2: usize = 6;
/// LuGre bristle deflection, m (constant with the tanh map).
pub const Z: usize = 7;
/// Net air mass taken from the supply since t = 0, kg (a quadrature, not a physical state).
pub const MSUP: usize = 8;

/// A plant ready to be integrated: the parameters and the constants derived from them.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The parameters it was built from.
    pub p: PlantParams,
    /// Piston area.
    pub area: f64,
    /// Effective valve area `k_conn · A_valve`.
    pub a_e: f64,
    law: FlowLaw,
    /// Typical magnitude of every state component, for error control.
    pub scale: State,
    /// Smallest magnitude a finite-difference increment is scaled from (per component).
    pub fd_floor: State,
}

/// Auxiliary quantities of one right-hand-side evaluation (used by tests and plots).
#[derive(Debug, Clone, Copy)]
pub struct Aux {
    /// Chamber volumes, m³.
    pub vol: [f64; 2],
    /// Chamber temperatures, K.
    pub temp: [f64; 2],
    /// Signed mass flow from the supply into chamber 1 and 2, kg/s.
    pub q_supply: [f64; 2],
}

impl Plant {
    /// Builds the plant of validated parameters.
    pub fn new(p: &PlantParams) -> Self {
        let area = p.area();
        let m_typ = p.p_atm * (p.v01 + p.v02 + area * p.l) / (2.0 * p.r_gas * p.t_s);
        let z_typ = p.f_s.max(p.f_c).max(1.0) / p.sigma0;
        let scale = State::from_column_slice(&[
            0.1, V_SCALE, p.p_atm, p.p_atm, 1.0, m_typ, m_typ, z_typ, m_typ,
        ]);
        let mut fd_floor = scale * 1e-3;
        // Large enough to keep rounding out of the pressure rows, small against v_eps.
        fd_floor[V] = 1e-4;
        Self {
            fd_floor,
            p: p.clone(),
            area,
            a_e: p.k_conn * p.a_valve,
            law: FlowLaw::new(p),
            scale,
        }
    }

    /// Chamber volumes at position `x`.
    #[inline]
    pub fn volumes(&self, x: f64) -> [f64; 2] {
        [
            self.p.v01 + self.area * x,
            self.p.v02 + self.area * (self.p.l - x),
        ]
    }

    /// The initial state with chamber temperatures at `T_s` (masses from the ideal gas law).
    pub fn initial_state(&self, x: f64, v: f64, p1: f64, p2: f64, s: f64) -> State {
        let [v1, v2] = self.volumes(x);
        let rt = self.p.r_gas * self.p.t_s;
        State::from_column_slice(&[x, v, p1, p2, s, p1 * v1 / rt, p2 * v2 / rt, 0.0, 0.0])
    }

    /// Chamber temperatures of state `y` (`T_s` unless `thermo = "energy"`).
    #[inline]
    pub fn temperatures(&self, y: &State, vol: [f64; 2]) -> [f64; 2] {
        match self.p.thermo {
            Thermo::Energy => [
                y[P1] * vol[0] / (y[M1] * self.p.r_gas),
                y[P2] * vol[1] / (y[M2] * self.p.r_gas),
            ],
            Thermo::Polytropic | Thermo::Isothermal => [self.p.t_s, self.p.t_s],
        }
    }

    /// End-stop force: the stops only push, never pull.
    #[inline]
    fn stop_force(&self, x: f64, v: f64) -> f64 {
        let p = &self.p;
        if x < 0.0 {
            (-p.k_stop * x - p.c_stop * v).max(0.0)
        } else if x > p.l {
            (-p.k_stop * (x - p.l) - p.c_stop * v).min(0.0)
        } else {
            0.0
        }
    }

    /// Opening areas of the four metering edges `[P→1, 1→R, P→2, 2→R]` at spool `s`.
    #[inline]
    pub fn edge_areas(&self, s: f64) -> [f64; 4] {
        let dz = self.p.dz;
        let se = s.signum() * (s.abs() - dz).max(0.0) / (1.0 - dz);
        let leak = self.p.leak * self.a_e;
        let pos = self.a_e * se.max(0.0) + leak;
        let neg = self.a_e * (-se).max(0.0) + leak;
        [pos, neg, neg, pos]
    }

    /// dy/dt at state `y` under command `u` (already clamped to [−1, 1]).
    ///
    /// Returns non-finite values for states outside the physical domain (a non-positive
    /// pressure, mass or volume), so the integrator rejects the step instead of going on.
    #[inline]
    pub fn rhs(&self, y: &State, u: f64) -> State {
        self.rhs_aux(y, u).0
    }

    /// [`Plant::rhs`] plus the auxiliary quantities.
    pub fn rhs_aux(&self, y: &State, u: f64) -> (State, Aux) {
        let p = &self.p;
        let (x, v, p1, p2, s) = (y[X], y[V], y[P1], y[P2], y[S]);
        let vol = self.volumes(x);
        let mut dy = State::zeros();
        let bad = !(p1 > 0.0 && p2 > 0.0 && vol[0] > 0.0 && vol[1] > 0.0)
            || (p.thermo == Thermo::Energy && !(y[M1] > 0.0 && y[M2] > 0.0));
        let temp = self.temperatures(y, vol);
        let aux0 = Aux {
            vol,
            temp,
            q_supply: [0.0; 2],
        };
        if bad {
            return (State::repeat(f64::NAN), aux0);
        }

        // Valve.
        dy[S] = (u - s) / p.tau_v;
        let [a_p1, a_1r, a_p2, a_2r] = self.edge_areas(s);
        let law = &self.law;
        let q_p1 = law.mass_flow(a_p1, p.p_s, p.t_s, p1, temp[0]);
        let q_1r = law.mass_flow(a_1r, p1, temp[0], p.p_atm, p.t_s);
        let q_p2 = law.mass_flow(a_p2, p.p_s, p.t_s, p2, temp[1]);
        let q_2r = law.mass_flow(a_2r, p2, temp[1], p.p_atm, p.t_s);
        let inflow = [
            q_p1.max(0.0) + (-q_1r).max(0.0),
            q_p2.max(0.0) + (-q_2r).max(0.0),
        ];
        let outflow = [
            (-q_p1).max(0.0) + q_1r.max(0.0),
            (-q_p2).max(0.0) + q_2r.max(0.0),
        ];
        let dvol = [self.area * v, -self.area * v];
        let pres = [p1, p2];

        for i in 0..2 {
            let dp = match p.thermo {
                Thermo::Energy => {
                    let wall = 2.0 * self.area + std::f64::consts::PI * p.d * vol[i] / self.area;
                    let q_heat = p.h_w * wall * (p.t_s - temp[i]);
                    law.k() * p.r_gas / vol[i] * (inflow[i] * p.t_s - outflow[i] * temp[i])
                        - law.k() * pres[i] / vol[i] * dvol[i]
                        + (law.k() - 1.0) / vol[i] * q_heat
                }
                Thermo::Polytropic => {
                    p.r_gas * p.t_s / vol[i] * (p.alpha_in * inflow[i] - p.alpha_out * outflow[i])
                        - p.alpha_v * pres[i] / vol[i] * dvol[i]
                }
                Thermo::Isothermal => {
                    p.r_gas * p.t_s / vol[i] * (inflow[i] - outflow[i]) - pres[i] / vol[i] * dvol[i]
                }
            };
            dy[P1 + i] = dp;
            dy[M1 + i] = inflow[i] - outflow[i];
        }
        dy[MSUP] = q_p1 + q_p2;

        // Motion.
        let fr = friction(p, v, y[Z]);
        dy[X] = v;
        dy[V] = (self.area * (p1 - p2) - fr.force + self.stop_force(x, v) + p.f_load) / p.m;
        dy[Z] = if p.friction == Friction::Lugre {
            fr.dz
        } else {
            0.0
        };
        (
            dy,
            Aux {
                q_supply: [q_p1, q_p2],
                ..aux0
            },
        )
    }

    /// The state components the right-hand side depends on (the non-zero Jacobian columns).
    pub fn active_columns(&self) -> &'static [usize] {
        match (self.p.thermo, self.p.friction) {
            (Thermo::Energy, Friction::Tanh) => &[X, V, P1, P2, S, M1, M2],
            (Thermo::Energy, Friction::Lugre) => &[X, V, P1, P2, S, M1, M2, Z],
            (_, Friction::Tanh) => &[X, V, P1, P2, S],
            (_, Friction::Lugre) => &[X, V, P1, P2, S, Z],
        }
    }

    /// The rows of column `col` of the Jacobian that can be non-zero, not counting the
    /// supply-air quadrature `MSUP` (its row is left out of the Jacobian; see `integrate`).
    pub fn column_rows(&self, col: usize) -> &'static [usize] {
        let energy = self.p.thermo == Thermo::Energy;
        let lugre = self.p.friction == Friction::Lugre;
        match col {
            // Volumes change the pressure rates and (energy form) the temperatures, hence
            // the flows; the end stop acts on v.
            X if energy => &[V, P1, P2, M1, M2],
            X => &[V, P1, P2],
            V if lugre => &[X, V, P1, P2, Z],
            V => &[X, V, P1, P2],
            P1 => &[V, P1, M1],
            P2 => &[V, P2, M2],
            S => &[S, P1, P2, M1, M2],
            M1 => &[P1, M1],
            M2 => &[P2, M2],
            Z => &[V, Z],
            _ => &[],
        }
    }

    /// Groups of active columns with disjoint row sets, so one right-hand-side evaluation
    /// perturbing all columns of a group gives all their Jacobian columns (Curtis–Powell–Reid).
    pub fn column_groups(&self) -> &'static [&'static [usize]] {
        match (self.p.thermo, self.p.friction) {
            (Thermo::Energy, Friction::Tanh) => &[&[X], &[V], &[P1, M2], &[P2, M1], &[S]],
            (Thermo::Energy, Friction::Lugre) => &[&[X], &[V], &[P1, M2], &[P2, M1], &[S, Z]],
            (_, Friction::Tanh) => &[&[X], &[V], &[P1], &[P2], &[S]],
            (_, Friction::Lugre) => &[&[X], &[V], &[P1], &[P2], &[S, Z]],
        }
    }
}
