//! `backend = "f64"`: the drive law with the f64 interpreter, and f64 copies of
//! `fuzzy_runtime::{Pid, HybridSwitch}` (same structure, so the two backends differ only in
//! arithmetic).

use super::{DriveParams, History, Mode};
use crate::diag::SourceFile;
use crate::interp::Engine;
use crate::ir::FunctionBlock;
use crate::sim::{ControlInput, Controller, ScenarioError};

/// `fuzzy_runtime::Pid` in f64: `u = kp·e + Σ ki·Ts·e + kd·(e − e_prev)/Ts`, clamped to ±1,
/// with a clamped integrator and integrator tracking for bumpless transfer.
#[derive(Debug, Clone, Default)]
pub(crate) struct Pid {
    pub kp: f64,
    pub ki_ts: f64,
    pub kd_over_ts: f64,
    integral: f64,
    prev_error: f64,
}

impl Pid {
    fn p_and_d(&self, e: f64) -> f64 {
        self.kp * e + self.kd_over_ts * (e - self.prev_error)
    }

    pub fn step(&mut self, e: f64) -> f64 {
        let pd = self.p_and_d(e);
        self.integral = (self.integral + self.ki_ts * e).clamp(-1.0, 1.0);
        self.prev_error = e;
        (pd + self.integral).clamp(-1.0, 1.0)
    }

    pub fn track(&mut self, e: f64, u: f64) {
        let pd = self.p_and_d(e);
        self.integral = (u - pd).clamp(-1.0, 1.0);
        self.prev_error = e;
    }
}

/// `fuzzy_runtime::HybridSwitch` in f64.
#[derive(Debug, Clone, Default)]
pub(crate) struct Switch {
    pub threshold: f64,
    pub decay: f64,
    fuzzy_active: bool,
    offset: f64,
    last: f64,
}

impl Switch {
    pub fn step(&mut self, e: f64, pid: &mut Pid, fuzzy_u: f64) -> f64 {
        let near = e.abs() <= self.threshold;
        let u = if near {
            if self.fuzzy_active {
                self.offset -= self.offset * self.decay;
            } else {
                self.offset = self.last - fuzzy_u;
            }
            let u = (fuzzy_u + self.offset).clamp(-1.0, 1.0);
            pid.track(e, u);
            u
        } else {
            pid.step(e)
        };
        self.fuzzy_active = near;
        self.last = u;
        u
    }
}

/// The drive law on f64.
pub(crate) struct Law {
    engine: Engine,
    inv_e_scale: f64,
    rate_gain: f64,
    u_scale: f64,
    dz_comp: f64,
    inv_dz_eps: f64,
    history: History<f64>,
    hybrid: Option<(Pid, Switch)>,
    schedule: super::Schedule,
    io: ([f64; 2], Vec<f64>),
}

impl Law {
    pub fn new(
        p: &DriveParams,
        mode: Mode,
        plant: &crate::sim::PlantParams,
        source: &SourceFile,
        block: &FunctionBlock,
    ) -> Result<Self, ScenarioError> {
        let ts = plant.ts;
        let engine = super::f64_engine(source, block)?;
        let n_out = engine.output_names().len();
        Ok(Self {
            engine,
            inv_e_scale: 1.0 / p.e_scale,
            rate_gain: p.e_scale / (f64::from(p.rate_window) * ts * p.de_scale),
            u_scale: p.u_scale,
            dz_comp: p.dz_comp,
            inv_dz_eps: 1.0 / p.dz_eps,
            history: History::new(p.rate_window),
            hybrid: (mode == Mode::Hybrid).then(|| {
                (
                    Pid {
                        kp: p.kp,
                        ki_ts: p.ki * ts,
                        kd_over_ts: p.kd / ts,
                        ..Pid::default()
                    },
                    Switch {
                        threshold: p.threshold,
                        decay: p.decay,
                        ..Switch::default()
                    },
                )
            }),
            io: ([0.0; 2], vec![0.0; n_out]),
            schedule: super::Schedule::new(p, plant),
        })
    }

    /// The command for error `e` (m) at filtered position `x` (m).
    pub fn command(&mut self, e: f64, x: f64) -> f64 {
        let en = e * self.inv_e_scale;
        let old = self.history.push(en);
        self.io.0 = [en, (en - old) * self.rate_gain];
        self.engine.evaluate(&self.io.0, &mut self.io.1);
        let uf = self.u_scale * self.schedule.gain(x) * self.io.1[0];
        let u = match &mut self.hybrid {
            Some((pid, switch)) => switch.step(e, pid, uf),
            None => uf.clamp(-1.0, 1.0),
        };
        (u + self.dz_comp * (u * self.inv_dz_eps).clamp(-1.0, 1.0)).clamp(-1.0, 1.0)
    }
}

impl Controller for Law {
    fn step(&mut self, input: &ControlInput) -> f64 {
        self.command(input.x_ref - input.x_meas, input.x_meas)
    }
}
