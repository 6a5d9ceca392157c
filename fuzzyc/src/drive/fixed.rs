//! `backend = "fixed"`: the drive law in `I16F16`, as firmware runs it. The regulator is
//! [`FixedEngine`] (the generated code's computation, bit for bit), the PID and switch are
//! [`fuzzy_runtime::Pid`] and [`fuzzy_runtime::HybridSwitch`]; the scaling, rate and dead-zone
//! inverse use the same saturating `I16F16` operations a firmware loop would.

use super::{DriveParams, History, Mode};
use crate::back::FixedEngine;
use crate::diag::SourceFile;
use crate::ir::FunctionBlock;
use crate::sim::{ControlInput, Controller, ScenarioError};
use fuzzy_runtime::fixed::types::I16F16;
use fuzzy_runtime::{HybridSwitch, Pid, PidGains};

/// A constant for the firmware: the key's value in `I16F16`, or an error naming it.
pub(crate) fn constant(key: &str, v: f64) -> Result<I16F16, ScenarioError> {
    I16F16::checked_from_num(v).ok_or_else(|| {
        ScenarioError::invalid(
            "controller",
            key,
            v,
            "does not fit I16F16 (|x| < 32768) for backend = \"fixed\"".into(),
        )
    })
}

/// The drive law on `I16F16`.
pub(crate) struct Law {
    engine: FixedEngine,
    inv_e_scale: I16F16,
    rate_gain: I16F16,
    u_scale: I16F16,
    dz_comp: I16F16,
    inv_dz_eps: I16F16,
    history: History<I16F16>,
    hybrid: Option<(Pid, HybridSwitch)>,
    schedule: super::Schedule,
    out: Vec<i64>,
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
        let engine = super::fixed_engine(source, block, p.resolution)?;
        let n_out = engine.tables().outputs.len();
        let one = I16F16::ONE;
        let hybrid = match mode {
            Mode::Fuzzy => None,
            Mode::Hybrid => Some((
                Pid::new(PidGains {
                    kp: constant("Kp", p.kp)?,
                    ki_ts: constant("Ki", p.ki * ts)?,
                    kd_over_ts: constant("Kd", p.kd / ts)?,
                    out_min: -one,
                    out_max: one,
                }),
                HybridSwitch::new(
                    constant("threshold", p.threshold)?,
                    constant("decay", p.decay)?,
                ),
            )),
        };
        Ok(Self {
            engine,
            inv_e_scale: constant("e_scale", 1.0 / p.e_scale)?,
            rate_gain: constant(
                "de_scale",
                p.e_scale / (f64::from(p.rate_window) * ts * p.de_scale),
            )?,
            u_scale: constant("u_scale", p.u_scale)?,
            dz_comp: constant("dz_comp", p.dz_comp)?,
            inv_dz_eps: constant("dz_eps", 1.0 / p.dz_eps)?,
            history: History::new(p.rate_window),
            hybrid,
            out: vec![0; n_out],
            schedule: super::Schedule::new(p, plant),
        })
    }

    /// The command for error `e` (m, rounded to `I16F16` as an ADC reading would be) at
    /// filtered position `x` (m). The schedule gain is the f64 value rounded to `I16F16`, as a
    /// firmware table of the gain over the position would hold it.
    pub fn command(&mut self, e: f64, x: f64) -> f64 {
        let one = I16F16::ONE;
        let e = I16F16::saturating_from_num(e);
        let en = e.saturating_mul(self.inv_e_scale);
        let old = self.history.push(en);
        let den = en.saturating_sub(old).saturating_mul(self.rate_gain);
        let inputs = [i64::from(en.to_bits()), i64::from(den.to_bits())];
        self.engine.evaluate_raw(&inputs, &mut self.out);
        // The engine's outputs are I16F16 bits (GenOptions::default()).
        let valve = I16F16::from_bits(self.out[0] as i32);
        let gain = I16F16::saturating_from_num(self.schedule.gain(x));
        let uf = self.u_scale.saturating_mul(gain).saturating_mul(valve);
        let u = match &mut self.hybrid {
            Some((pid, switch)) => switch.step(e, pid, uf),
            None => uf.clamp(-one, one),
        };
        let ramp = u.saturating_mul(self.inv_dz_eps).clamp(-one, one);
        let u = u
            .saturating_add(self.dz_comp.saturating_mul(ramp))
            .clamp(-one, one);
        u.to_num::<f64>()
    }
}

impl Controller for Law {
    fn step(&mut self, input: &ControlInput) -> f64 {
        self.command(input.x_ref - input.x_meas, input.x_meas)
    }
}
