//! The plant parameters of `docs/drive-model.md` §8, by their names, in SI units, with their
//! defaults, plus the sensor and loop-timing keys the simulator owns.

use super::scenario::{ScenarioError, number};
use serde::{Deserialize, Serialize};

/// How the chamber gas is modelled (`docs/drive-model.md` §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Thermo {
    /// First law with chamber temperatures and wall heat transfer `h_w`.
    #[default]
    Energy,
    /// Richer & Hurmuzlu: `T_i = T_s`, exponents `alpha_in`, `alpha_out`, `alpha_v`.
    Polytropic,
    /// The polytropic form with every exponent 1 (`p V = m R T_s` exactly).
    Isothermal,
}

/// Friction map (`docs/drive-model.md` §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Friction {
    /// Stribeck curve times `tanh(v / v_eps)` plus viscous friction.
    #[default]
    Tanh,
    /// LuGre bristle model with the same Stribeck curve.
    Lugre,
}

/// Mass-flow law of a metering edge (`docs/drive-model.md` §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FlowModel {
    /// Isentropic nozzle (Sanville, Richer & Hurmuzlu).
    #[default]
    Sanville,
    /// ISO 6358 sonic conductance `C_iso` and critical ratio `b_iso`.
    Iso6358,
}

/// Every `[plant]` parameter of `docs/drive-model.md` §8: the plant's, and the sensor and timing keys of §6
/// (the PID gains live in `[controller]`). Names are the scenario keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantParams {
    /// Gas constant of air, J/(kg K).
    #[serde(rename = "R")]
    pub r_gas: f64,
    /// Ratio of specific heats.
    pub k: f64,
    /// Supply = ambient = wall temperature, K.
    #[serde(rename = "T_s")]
    pub t_s: f64,
    /// Atmospheric (exhaust) pressure, Pa absolute.
    pub p_atm: f64,
    /// Supply pressure, Pa absolute.
    pub p_s: f64,
    /// Chamber gas model.
    pub thermo: Thermo,
    /// Wall heat-transfer coefficient, W/(m² K) (energy form; 0 = adiabatic).
    pub h_w: f64,
    /// Polytropic exponent of inflow.
    pub alpha_in: f64,
    /// Polytropic exponent of outflow.
    pub alpha_out: f64,
    /// Polytropic exponent of the volume change.
    pub alpha_v: f64,
    /// Bore, m.
    #[serde(rename = "D")]
    pub d: f64,
    /// Stroke, m.
    #[serde(rename = "L")]
    pub l: f64,
    /// Dead volume of chamber 1, m³.
    #[serde(rename = "V01")]
    pub v01: f64,
    /// Dead volume of chamber 2, m³.
    #[serde(rename = "V02")]
    pub v02: f64,
    /// Moving mass (carriage + payload), kg.
    pub m: f64,
    /// External force along +x, N.
    #[serde(rename = "F_load")]
    pub f_load: f64,
    /// Friction map.
    pub friction: Friction,
    /// Static friction force, N.
    #[serde(rename = "F_s")]
    pub f_s: f64,
    /// Coulomb friction force, N.
    #[serde(rename = "F_c")]
    pub f_c: f64,
    /// Coulomb friction as a share of `F_s` (0–1), instead of `F_c`: when given, `F_c` is
    /// `F_c_ratio · F_s`, set when the scenario (or drive model) is read
    /// ([`PlantParams::apply_f_c_ratio`]), so a sweep over `F_s` keeps the ratio.
    #[serde(rename = "F_c_ratio", default, skip_serializing_if = "Option::is_none")]
    pub f_c_ratio: Option<f64>,
    /// Stribeck velocity, m/s.
    pub v_s: f64,
    /// Viscous friction coefficient, N s/m.
    pub b_v: f64,
    /// Regularisation velocity of the tanh map, m/s.
    pub v_eps: f64,
    /// LuGre bristle stiffness, N/m.
    pub sigma0: f64,
    /// LuGre bristle damping, N s/m.
    pub sigma1: f64,
    /// End-stop stiffness, N/m.
    pub k_stop: f64,
    /// End-stop damping, N s/m.
    pub c_stop: f64,
    /// Flow law.
    pub flow_model: FlowModel,
    /// Valve orifice area, m².
    #[serde(rename = "A_valve")]
    pub a_valve: f64,
    /// Fittings and tube losses: effective area `A_e = k_conn · A_valve`.
    pub k_conn: f64,
    /// ISO 6358 sonic conductance, m³/(s Pa).
    #[serde(rename = "C_iso")]
    pub c_iso: f64,
    /// ISO 6358 critical pressure ratio.
    pub b_iso: f64,
    /// ANR reference density, kg/m³.
    pub rho0: f64,
    /// ANR reference temperature, K.
    #[serde(rename = "T0")]
    pub t0: f64,
    /// Pressure ratio above which the flow law is replaced by its laminar (linear) patch.
    pub r_lam: f64,
    /// Spool time constant, s.
    pub tau_v: f64,
    /// Dead-zone half-width of the spool (normalised).
    pub dz: f64,
    /// Null leakage as a fraction of `A_e`.
    pub leak: f64,
    /// Control period (sampling, zero-order hold), s.
    #[serde(rename = "Ts")]
    pub ts: f64,
    /// Standard deviation of the position-sensor noise, m.
    pub noise_sd: f64,
    /// Length of the moving-average filter, samples.
    pub n_avg: usize,
    /// Seed of the sensor-noise generator.
    pub seed: u64,
    /// Quantisation step of the potentiometer, m (none when omitted).
    pub pot_resolution: Option<f64>,
    /// Delay between a sample and the application of the command computed from it, s.
    pub delay: f64,
}

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            r_gas: 287.0,
            k: 1.4,
            t_s: 293.15,
            p_atm: 1.013e5,
            p_s: 7.013e5,
            thermo: Thermo::Energy,
            h_w: 30.0,
            alpha_in: 1.4,
            alpha_out: 1.0,
            alpha_v: 1.2,
            d: 0.025,
            l: 0.500,
            v01: 1.0e-5,
            v02: 1.0e-5,
            m: 1.5,
            f_load: 0.0,
            friction: Friction::Tanh,
            f_s: 20.0,
            f_c: 14.0,
            f_c_ratio: None,
            v_s: 0.02,
            b_v: 40.0,
            v_eps: 1e-5,
            sigma0: 1e5,
            sigma1: 300.0,
            k_stop: 1e7,
            c_stop: 5e3,
            flow_model: FlowModel::Sanville,
            a_valve: 1.163e-5,
            k_conn: 0.6,
            c_iso: 2.32e-8,
            b_iso: 0.528,
            rho0: 1.185,
            t0: 293.15,
            r_lam: 0.999,
            tau_v: 1.0 / (2.0 * std::f64::consts::PI * 100.0),
            dz: 0.04,
            leak: 0.0,
            ts: 1e-3,
            noise_sd: 0.0,
            n_avg: 1,
            seed: 1,
            pot_resolution: None,
            delay: 0.0,
        }
    }
}

/// What a value must satisfy; used to build error messages that name the key.
#[derive(Clone, Copy)]
pub(crate) enum Bound {
    Positive,
    NonNegative,
    Finite,
    /// Open interval (lo, hi).
    Open(f64, f64),
    /// Half-open interval [lo, hi).
    ClosedOpen(f64, f64),
    /// Half-open interval (lo, hi].
    OpenClosed(f64, f64),
    /// Closed interval [lo, hi].
    Within(f64, f64),
}

impl Bound {
    fn holds(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Bound::Positive => v > 0.0,
                Bound::NonNegative => v >= 0.0,
                Bound::Finite => true,
                Bound::Open(lo, hi) => v > lo && v < hi,
                Bound::ClosedOpen(lo, hi) => v >= lo && v < hi,
                Bound::OpenClosed(lo, hi) => v > lo && v <= hi,
                Bound::Within(lo, hi) => v >= lo && v <= hi,
            }
    }

    fn describe(self) -> String {
        match self {
            Bound::Positive => "must be > 0".into(),
            Bound::NonNegative => "must be >= 0".into(),
            Bound::Finite => "must be a finite number".into(),
            Bound::Open(lo, hi) => format!("must lie in ({}, {})", number(lo), number(hi)),
            Bound::ClosedOpen(lo, hi) => format!("must lie in [{}, {})", number(lo), number(hi)),
            Bound::OpenClosed(lo, hi) => format!("must lie in ({}, {}]", number(lo), number(hi)),
            Bound::Within(lo, hi) => format!("must lie in [{}, {}]", number(lo), number(hi)),
        }
    }
}

/// Longest moving-average filter of the position sensor, samples (the window is allocated).
pub const MAX_N_AVG: usize = 1000;

/// Checks one value; the error names `section.key`.
pub(crate) fn check(section: &str, key: &str, v: f64, bound: Bound) -> Result<(), ScenarioError> {
    if bound.holds(v) {
        Ok(())
    } else {
        Err(ScenarioError::invalid(section, key, v, bound.describe()))
    }
}

impl PlantParams {
    /// Rejects values outside the documented ranges, naming the key (`plant.m = -1: must lie
    /// in (0, 10000]`). The ranges are physical (a gas, a cylinder, a valve and a sensor that
    /// can exist) with room on both sides, and narrow enough that every accepted drive
    /// integrates to finite numbers: the regularisations `v_eps` and `r_lam` and the spool lag
    /// `tau_v` have lower bounds below which the integrator's steps stall.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.validate_in("plant")
    }

    /// [`PlantParams::validate`], naming `section` in the errors (a drive model's table or
    /// file).
    pub fn validate_in(&self, section: &str) -> Result<(), ScenarioError> {
        use Bound::*;
        let s = section;
        check(s, "R", self.r_gas, Within(10.0, 1e4))?;
        check(s, "k", self.k, OpenClosed(1.0, 2.0))?;
        check(s, "T_s", self.t_s, Within(100.0, 1000.0))?;
        check(s, "p_atm", self.p_atm, Within(1e3, 1e6))?;
        check(s, "p_s", self.p_s, OpenClosed(self.p_atm, 1e7))?;
        check(s, "h_w", self.h_w, Within(0.0, 1e4))?;
        check(s, "alpha_in", self.alpha_in, OpenClosed(0.0, 3.0))?;
        check(s, "alpha_out", self.alpha_out, OpenClosed(0.0, 3.0))?;
        check(s, "alpha_v", self.alpha_v, OpenClosed(0.0, 3.0))?;
        check(s, "D", self.d, Within(1e-3, 1.0))?;
        check(s, "L", self.l, Within(1e-3, 10.0))?;
        check(s, "V01", self.v01, Within(1e-9, 1.0))?;
        check(s, "V02", self.v02, Within(1e-9, 1.0))?;
        check(s, "m", self.m, Within(1e-3, 1e4))?;
        check(s, "F_load", self.f_load, Within(-1e5, 1e5))?;
        check(s, "F_s", self.f_s, Within(0.0, 1e5))?;
        check(s, "F_c", self.f_c, Within(0.0, 1e5))?;
        check(s, "v_s", self.v_s, Within(1e-6, 10.0))?;
        check(s, "b_v", self.b_v, Within(0.0, 1e6))?;
        check(s, "v_eps", self.v_eps, Within(1e-8, 1e-2))?;
        check(s, "sigma0", self.sigma0, OpenClosed(0.0, 1e9))?;
        check(s, "sigma1", self.sigma1, Within(0.0, 1e6))?;
        if self.friction == Friction::Lugre {
            // The bristle law divides by g(v) ≥ min(F_c, F_s).
            check(s, "F_c", self.f_c, OpenClosed(0.0, 1e5))?;
            check(s, "F_s", self.f_s, OpenClosed(0.0, 1e5))?;
        }
        check(s, "k_stop", self.k_stop, OpenClosed(0.0, 1e10))?;
        check(s, "c_stop", self.c_stop, Within(0.0, 1e8))?;
        check(s, "A_valve", self.a_valve, Within(1e-9, 1e-2))?;
        check(s, "k_conn", self.k_conn, OpenClosed(0.0, 1.0))?;
        check(s, "C_iso", self.c_iso, OpenClosed(0.0, 1e-5))?;
        check(s, "b_iso", self.b_iso, ClosedOpen(0.0, 1.0))?;
        check(s, "rho0", self.rho0, Within(0.1, 10.0))?;
        check(s, "T0", self.t0, Within(100.0, 1000.0))?;
        check(s, "r_lam", self.r_lam, Within(0.9, 0.999_999))?;
        check(s, "tau_v", self.tau_v, Within(1e-5, 1.0))?;
        check(s, "dz", self.dz, ClosedOpen(0.0, 1.0))?;
        check(s, "leak", self.leak, Within(0.0, 1.0))?;
        check(s, "Ts", self.ts, Within(1e-5, 1.0))?;
        check(s, "noise_sd", self.noise_sd, Within(0.0, self.l))?;
        if !(1..=MAX_N_AVG).contains(&self.n_avg) {
            return Err(ScenarioError::Invalid {
                section: s.into(),
                key: "n_avg".into(),
                value: self.n_avg.to_string(),
                reason: format!("must lie in [1, {MAX_N_AVG}] samples (1 = no filter)"),
            });
        }
        if let Some(q) = self.pot_resolution {
            check(s, "pot_resolution", q, Within(1e-9, self.l))?;
        }
        check(s, "delay", self.delay, Within(0.0, 1.0))?;
        Ok(())
    }

    /// Sets `F_c = F_c_ratio · F_s` when `F_c_ratio` is given (`section` names the table in
    /// errors). `f_c_given`: the table also gives `F_c`, which is an error at `F_c` (one of the two).
    pub fn apply_f_c_ratio(&mut self, section: &str, f_c_given: bool) -> Result<(), ScenarioError> {
        let Some(ratio) = self.f_c_ratio else {
            return Ok(());
        };
        if f_c_given {
            return Err(ScenarioError::Key {
                section: section.into(),
                key: "F_c".into(),
                message: "the table gives `F_c_ratio` too: give either `F_c` (N) or `F_c_ratio` \
                          (its share of `F_s`), not both"
                    .into(),
            });
        }
        check(section, "F_c_ratio", ratio, Bound::Within(0.0, 1.0))?;
        self.f_c = ratio * self.f_s;
        Ok(())
    }

    /// Piston area `A = π D² / 4`, m².
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.d * self.d / 4.0
    }
}
