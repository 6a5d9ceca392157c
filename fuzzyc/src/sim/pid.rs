//! The reference PID of `docs/drive-model.md` §6, the baseline every other controller is compared with.

use super::controller::{ControlInput, Controller};
use super::params::{Bound, check};
use super::scenario::ScenarioError;
use serde::{Deserialize, Serialize};

/// Gains and shaping of the reference PID; the keys of `[controller] kind = "pid"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidParams {
    /// Proportional gain, 1/m.
    #[serde(rename = "Kp")]
    pub kp: f64,
    /// Integral gain, 1/(m s).
    #[serde(rename = "Ki")]
    pub ki: f64,
    /// Derivative gain, s/m.
    #[serde(rename = "Kd")]
    pub kd: f64,
    /// Time constant of the derivative filter, s.
    pub tau_d: f64,
    /// Amplitude of the smooth dead-zone inverse.
    pub dz_comp: f64,
    /// Smoothing width of the dead-zone inverse.
    pub dz_eps: f64,
    /// Integrator clamp.
    pub i_lim: f64,
    /// Integrate only while |e| is below this, m.
    pub i_zone: f64,
}

impl Default for PidParams {
    fn default() -> Self {
        Self {
            kp: 5.0,
            ki: 20.0,
            kd: 0.1,
            tau_d: 0.005,
            dz_comp: 0.036,
            dz_eps: 1e-3,
            i_lim: 0.1,
            i_zone: 0.005,
        }
    }
}

impl PidParams {
    /// Rejects impossible values, naming the key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        use Bound::*;
        let s = "controller";
        check(s, "Kp", self.kp, Finite)?;
        check(s, "Ki", self.ki, Finite)?;
        check(s, "Kd", self.kd, Finite)?;
        check(s, "tau_d", self.tau_d, NonNegative)?;
        check(s, "dz_comp", self.dz_comp, NonNegative)?;
        check(s, "dz_eps", self.dz_eps, Positive)?;
        check(s, "i_lim", self.i_lim, NonNegative)?;
        check(s, "i_zone", self.i_zone, NonNegative)?;
        Ok(())
    }
}

/// The reference PID: derivative on the filtered measurement, conditional integration,
/// smooth dead-zone inverse, output clamp.
#[derive(Debug, Clone)]
pub struct Pid {
    p: PidParams,
    ts: f64,
    a: f64,
    d: f64,
    i: f64,
    x_prev: Option<f64>,
}

impl Pid {
    /// A PID for control period `ts`, with zero integrator and derivative state.
    pub fn new(p: PidParams, ts: f64) -> Self {
        Self {
            a: p.tau_d / (p.tau_d + ts),
            p,
            ts,
            d: 0.0,
            i: 0.0,
            x_prev: None,
        }
    }

    /// The integral term `I`.
    pub fn integral(&self) -> f64 {
        self.i
    }

    /// Sets the integral term (clamped to ±`i_lim`), e.g. for a bumpless switch of a hybrid
    /// controller onto the PID.
    pub fn set_integral(&mut self, i: f64) {
        self.i = i.clamp(-self.p.i_lim, self.p.i_lim);
    }

    /// The gains.
    pub fn params(&self) -> &PidParams {
        &self.p
    }

    /// One period: the command for reference `x_ref` and filtered measurement `x_meas`.
    pub fn update(&mut self, x_ref: f64, x_meas: f64) -> f64 {
        let p = &self.p;
        let e = x_ref - x_meas;
        let x_prev = self.x_prev.unwrap_or(x_meas);
        self.d = self.a * self.d + (1.0 - self.a) * (x_meas - x_prev) / self.ts;
        self.x_prev = Some(x_meas);
        if e.abs() < p.i_zone {
            self.i = (self.i + p.ki * e * self.ts).clamp(-p.i_lim, p.i_lim);
        }
        let mut u = p.kp * e + self.i - p.kd * self.d;
        u += p.dz_comp * (u / p.dz_eps).tanh();
        u.clamp(-1.0, 1.0)
    }
}

impl Controller for Pid {
    fn step(&mut self, input: &ControlInput) -> f64 {
        self.update(input.x_ref, input.x_meas)
    }
}
