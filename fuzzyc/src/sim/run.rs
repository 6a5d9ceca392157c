//! The closed loop: sample, filter, control, hold, integrate exactly to the next sample.

use super::controller::{ControlInput, Controller};
use super::integrate::{Failure, Integrator, Method, Stats};
use super::plant::{self, Plant};
use super::scenario::Scenario;
use super::sensor::Sensor;
use serde::Serialize;
use std::collections::VecDeque;

/// One control period: the state sampled at `t = k·Ts` and the command computed from it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Reference, m.
    pub x_ref: f64,
    /// True position, m.
    pub x: f64,
    /// Filtered measurement the controller saw, m.
    pub x_meas: f64,
    /// Velocity, m/s.
    pub v: f64,
    /// Chamber 1 pressure, Pa.
    pub p1: f64,
    /// Chamber 2 pressure, Pa.
    pub p2: f64,
    /// Spool position, −1…1.
    pub spool: f64,
    /// Command computed from this sample (clamped to [−1, 1]).
    pub u: f64,
    /// Net air mass drawn from the supply since t = 0, kg.
    pub air_mass_kg: f64,
    /// The inputs of the controller's fuzzy regulator for this sample (normalised error and
    /// rate, as the controller computed them; see [`Controller::regulator_inputs`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regulator: Option<[f64; 2]>,
    /// The error (m) and rate (m/s) at full scale that `regulator` is normalised by, as the
    /// law chose them for this sample (see [`Controller::regulator_scales`]).
    #[serde(skip)]
    pub regulator_scales: Option<[f64; 2]>,
}

/// The result of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trace {
    /// Scenario label.
    pub label: String,
    /// Control period, s.
    pub ts: f64,
    /// Valve dead-zone half-width (the metrics count reversals outside it).
    pub dz: f64,
    /// Stroke, m (the end stops are at 0 and `stroke`).
    pub stroke: f64,
    /// One row per control period, `t = 0, Ts, …, duration`.
    pub samples: Vec<Sample>,
    /// Integrator work.
    pub stats: Stats,
}

/// A run that could not be completed; no partial result is returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The integrator failed (step-size underflow or a non-finite state).
    #[error("integration failed at t = {t} s: {what}")]
    Integration {
        /// Time, s.
        t: f64,
        /// What happened.
        what: String,
    },
    /// The scenario holds an impossible value (it was edited after loading).
    #[error("{0}")]
    Invalid(String),
    /// The controller returned NaN or an infinity.
    #[error("the controller returned a non-finite command ({u}) at t = {t} s")]
    BadCommand {
        /// Time, s.
        t: f64,
        /// The command.
        u: f64,
    },
}

/// Options of [`run`].
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Called now and then with the fraction of the run done (0…1).
    pub progress: Option<&'a mut dyn FnMut(f64)>,
    /// Overrides the scenario's integrator (convergence studies).
    pub method: Option<Method>,
}

impl std::fmt::Debug for RunOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("progress", &self.progress.is_some())
            .field("method", &self.method)
            .finish()
    }
}

/// Simulates `scenario` under `controller`.
///
/// At every `t_k = k·Ts` the true position is sampled by the sensor, the controller computes
/// `u_k` from the filtered value, and `u_k` is applied from `t_k + delay` until the next
/// command takes over (before the first command takes effect the valve is driven with 0).
/// Between events the ODE is integrated exactly (to the integrator's tolerance).
pub fn run(
    scenario: &Scenario,
    controller: &mut dyn Controller,
    mut options: RunOptions<'_>,
) -> Result<Trace, SimError> {
    scenario
        .validate()
        .map_err(|e| SimError::Invalid(e.to_string()))?;
    let p = &scenario.plant;
    let plant = Plant::new(p);
    let init = &scenario.initial;
    let mut y = plant.initial_state(
        init.x,
        init.v,
        init.p1.unwrap_or(p.p_atm),
        init.p2.unwrap_or(p.p_atm),
        init.spool,
    );
    y[plant::Z] = init.z;
    let method = options.method.unwrap_or(scenario.run.method);
    if let Method::Ros34pw2 { rtol } = method
        && !(rtol > 1e-14 && rtol < 0.1)
    {
        return Err(SimError::Invalid(format!(
            "rtol = {rtol}: must lie in (1e-14, 0.1)"
        )));
    }
    if let Method::Rk4 { dt } = method
        && !(dt > 0.0 && dt.is_finite())
    {
        return Err(SimError::Invalid(format!("rk4_dt = {dt}: must be > 0")));
    }
    let mut integ = Integrator::new(method, p.ts.min(p.tau_v) / 4.0);
    let mut sensor = Sensor::new(p);
    let n = scenario.periods();
    let ts = p.ts;
    let tol = 1e-9 * ts;
    let mut pending: VecDeque<(f64, f64)> = VecDeque::new();
    let mut u_applied = 0.0;
    let mut samples = Vec::with_capacity(n + 1);
    let report_every = (n / 100).max(1);

    for k in 0..=n {
        let t = k as f64 * ts;
        let x_ref = scenario.reference.at(t, tol);
        let x_meas = sensor.sample(y[plant::X]);
        let u_raw = controller.step(&ControlInput {
            t,
            x_ref,
            x_meas,
            ts,
        });
        if !u_raw.is_finite() {
            return Err(SimError::BadCommand { t, u: u_raw });
        }
        let u = u_raw.clamp(-1.0, 1.0);
        samples.push(Sample {
            t,
            x_ref,
            x: y[plant::X],
            x_meas,
            v: y[plant::V],
            p1: y[plant::P1],
            p2: y[plant::P2],
            spool: y[plant::S],
            u,
            air_mass_kg: y[plant::MSUP],
            regulator: controller.regulator_inputs(),
            regulator_scales: controller.regulator_scales(),
        });
        if k == n {
            break;
        }
        pending.push_back((t + p.delay, u));
        let t_end = (k + 1) as f64 * ts;
        let mut t_cur = t;
        loop {
            while let Some(&(ta, ua)) = pending.front() {
                if ta <= t_cur + tol {
                    u_applied = ua;
                    pending.pop_front();
                } else {
                    break;
                }
            }
            let t_next = pending.front().map_or(t_end, |&(ta, _)| ta.min(t_end));
            let t_next = if t_end - t_next <= tol { t_end } else { t_next };
            integ
                .advance(&plant, &mut y, t_cur, t_next, u_applied)
                .map_err(|f| match f {
                    Failure::StepUnderflow { t, h } => SimError::Integration {
                        t,
                        what: format!("step size underflow (h = {h:e} s)"),
                    },
                    Failure::NonFinite { t } => SimError::Integration {
                        t,
                        what: "the state became non-finite".into(),
                    },
                })?;
            t_cur = t_next;
            if t_cur >= t_end {
                break;
            }
        }
        if !y.iter().all(|v| v.is_finite()) {
            return Err(SimError::Integration {
                t: t_end,
                what: "the state became non-finite".into(),
            });
        }
        if k % report_every == 0
            && let Some(cb) = options.progress.as_mut()
        {
            cb(k as f64 / n as f64);
        }
    }
    if let Some(cb) = options.progress.as_mut() {
        cb(1.0);
    }
    Ok(Trace {
        label: scenario.label.clone(),
        ts,
        dz: p.dz,
        stroke: p.l,
        samples,
        stats: integ.stats,
    })
}
