//! `backend = "fixed"`: the drive law in `I16F16`, as firmware runs it: the runtime's
//! [`FixedLaw`] on the constants [`drive_constants`] derives (those `fuzzyc firmware` writes),
//! with [`FixedEngine`] as the regulator (the generated code's computation, bit for bit).

use super::force::ForceParams;
use super::{DriveParams, Mode};
use crate::back::FixedEngine;
use crate::diag::SourceFile;
use crate::ir::FunctionBlock;
use crate::sim::{ControlInput, Controller, ScenarioError, Thermo};
use fuzzy_runtime::PidGains;
use fuzzy_runtime::drive::{BrakingCurve, ObserverGains};
use fuzzy_runtime::fixed::types::{I16F16, I32F32};
use fuzzy_runtime::force::{
    ChamberConstants, FLOW_POINTS, ForceConstants, MAX_AVG, STRIBECK_POINTS, STRIBECK_SPAN,
};
use fuzzy_runtime::law::{
    DriveConstants, FixedLaw, ForceSetup, Gains, LawConstants, NearConstants, Regulator,
};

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

/// A constant for the firmware's wide accumulators (`I32F32`), or an error naming the key.
fn wide_constant(key: &str, v: f64) -> Result<I32F32, ScenarioError> {
    I32F32::checked_from_num(v).ok_or_else(|| {
        ScenarioError::invalid(
            "controller",
            key,
            v,
            "does not fit I32F32 for backend = \"fixed\"".into(),
        )
    })
}

/// The observer's constants for the firmware, from the f64 design.
pub(crate) fn observer_gains(k: &super::ObserverDesign) -> Result<ObserverGains, ScenarioError> {
    let w = |v: f64| wide_constant("obs_q", v);
    Ok(ObserverGains {
        t: w(k.t)?,
        t2h: w(k.t2h)?,
        f_av: w(k.f_av)?,
        f_aa: w(k.f_aa)?,
        g_u: w(k.g_u)?,
        d: w(k.d)?,
        l_x: w(k.l[0])?,
        l_v: w(k.l[1])?,
        l_a: w(k.l[2])?,
    })
}

/// The force near field's constants for the firmware, from the f64 design and the drive model
/// (its flow law and the Stribeck curve as tables, its gas law and leak), and the chambers'
/// starting pressures in bar.
pub(crate) fn force_constants(
    k: &ForceParams,
    model: &crate::sim::PlantParams,
) -> Result<(ForceConstants, ChamberConstants, [I32F32; 2]), ScenarioError> {
    let key = "near";
    let w = |v: f64| wide_constant(key, v);
    let law = crate::sim::flow::FlowLaw::new(model);
    let kk = model.k;
    let c1 = law.psi(0.0);
    let s_crit = (1.0 - law.critical_ratio()).sqrt();
    let last = (FLOW_POINTS - 1) as f64;
    let mut flow = [I32F32::ZERO; FLOW_POINTS];
    for (j, g) in flow.iter_mut().enumerate() {
        let s = j as f64 * s_crit / last;
        *g = w(law.psi(1.0 - s * s) / c1)?;
    }
    // The gas law's exponents of inflow, outflow and compression (sim::plant's `rhs`).
    let (energy, [alpha_in, alpha_out, alpha_v]) = match model.thermo {
        Thermo::Energy => (true, [kk; 3]),
        Thermo::Polytropic => (false, [model.alpha_in, model.alpha_out, model.alpha_v]),
        Thermo::Isothermal => (false, [1.0; 3]),
    };
    let r_lam = model.r_lam;
    let area = model.area();
    let steps = super::force::substeps(model.ts, super::force::CHAMBER_STEP);
    let h = model.ts / steps as f64;
    let chambers = ChamberConstants {
        steps: u8::try_from(steps).map_err(|_| {
            ScenarioError::invalid(
                "plant",
                "Ts",
                model.ts,
                "too long for the fixed-point chamber model (at most 255 substeps)".into(),
            )
        })?,
        inv_steps: w(1.0 / steps as f64)?,
        h: w(h)?,
        h_over_tau: w(h / model.tau_v)?,
        dz: w(model.dz)?,
        inv_open: w(1.0 / (1.0 - model.dz))?,
        area: w(area * 1e6)?,
        v0: [w(model.v01 * 1e6)?, w(model.v02 * 1e6)?],
        stroke: w(model.l)?,
        p_supply: w(model.p_s * 1e-5)?,
        p_exhaust: w(model.p_atm * 1e-5)?,
        t_supply: w(model.t_s)?,
        inv_sqrt_t_supply: w(1.0 / model.t_s.sqrt())?,
        flow_gain: w(model.k_conn * model.a_valve * 1e11 * law.choked())?,
        flow,
        flow_scale: w(last / s_crit)?,
        one_minus_r_lam: w(1.0 - r_lam)?,
        lam_slope: w(law.psi(r_lam) / (1.0 - r_lam) / c1)?,
        leak: w(model.leak)?,
        energy,
        c_flow: w(alpha_in * model.r_gas * 1e-5)?,
        c_out: w(alpha_out * model.r_gas * 1e-5)?,
        k: w(alpha_v)?,
        c_heat: w((kk - 1.0) * 10.0)?,
        heat: [
            w(model.h_w * 2.0 * area)?,
            w(model.h_w * std::f64::consts::PI * model.d * 1e-6 / area)?,
        ],
        c_temp: w(1e5 / model.r_gas)?,
        force_per_bar: w(area * 1e5)?,
    };
    let span = f64::from(STRIBECK_SPAN);
    let last = (STRIBECK_POINTS - 1) as f64;
    let mut stribeck = [I32F32::ZERO; STRIBECK_POINTS];
    for (j, e) in stribeck.iter_mut().enumerate() {
        let q = j as f64 * span / last;
        *e = w((-q * q).exp())?;
    }
    let motion_steps = super::force::substeps(k.ts, super::force::MOTION_STEP);
    let n_avg = u8::try_from(k.n_avg)
        .ok()
        .filter(|n| usize::from(*n) <= MAX_AVG)
        .ok_or_else(|| {
            ScenarioError::invalid(
                "plant",
                "n_avg",
                k.n_avg as f64,
                format!(
                    "near = \"force\" with backend = \"fixed\" mirrors at most {MAX_AVG} samples"
                ),
            )
        })?;
    let force = ForceConstants {
        ts: w(k.ts)?,
        steps: u8::try_from(motion_steps).unwrap_or(u8::MAX),
        h: w(k.ts / motion_steps as f64)?,
        f_static: w(k.f_static)?,
        f_coulomb: w(k.f_coulomb)?,
        f_stribeck: w(k.f_static - k.f_coulomb)?,
        stribeck_scale: w(last / (span * k.v_stribeck))?,
        stribeck,
        b_viscous: w(k.b_viscous)?,
        l_x: w(k.l_x)?,
        l_v: w(k.l_v)?,
        n_avg,
        inv_n_avg: w(1.0 / f64::from(n_avg))?,
        lag: w(k.lag)?,
        mass: w(k.mass)?,
        mass_min: w(k.mass_min)?,
        mass_max: w(k.mass_max)?,
        mass_window: u16::try_from(k.mass_window).unwrap_or(u16::MAX),
        load_band: w(k.load_band)?,
        load_max: w(k.load_max)?,
        load: w(k.load)?,
        f_scale: w(k.f_scale)?,
        inv_model_mass: w(k.inv_model_mass)?,
        force_gain: w(k.force_gain)?,
        force_step: w(k.force_rate * k.ts)?,
        hold: constant("force_hold", k.hold)?,
        hold_force: w(k.hold_force)?,
        hold_u: constant("hold_u", k.hold_u)?,
        release: constant("force_release", k.release)?,
        stall_band: constant("force_release", k.stall_band)?,
        stall: k.stall,
        stick_speed: w(k.stick_speed)?,
        patience: k.patience,
        sure_speed: w(super::force::SURE_SPEED)?,
        trust_speed: w(k.trust_speed)?,
        trust_ratio: w(k.trust_ratio)?,
    };
    let p_start = [w(k.p_start[0] * 1e-5)?, w(k.p_start[1] * 1e-5)?];
    Ok((force, chambers, p_start))
}

/// The rate window's capacity: `rate_window` is at most 1000 periods.
pub(crate) const WINDOW: usize = 1024;

/// Every constant of the law for firmware, from the keys, the plant the controller is built
/// for and the chambers' starting pressures: the one place the period-dependent constants are
/// derived, for the simulator's fixed backend and for `fuzzyc firmware`.
pub(crate) fn drive_constants(
    p: &DriveParams,
    mode: Mode,
    plant: &crate::sim::PlantParams,
    chambers: [f64; 2],
) -> Result<DriveConstants, ScenarioError> {
    let ts = plant.ts;
    let hybrid = mode == Mode::Hybrid;
    let design = super::ObserverDesign::new(p, plant);
    let force = match super::force_params(p, mode, plant, chambers, &design) {
        Some(k) => {
            let (force, chambers, p_start) = force_constants(&k, plant)?;
            Some(ForceSetup {
                force,
                chambers,
                p_start,
                inv_de_scale: wide_constant("force_de_scale", 1.0 / p.force_de_scale)?,
            })
        }
        None => None,
    };
    let observer = if hybrid && p.obs_q > 0.0 {
        Some(observer_gains(&design)?)
    } else {
        None
    };
    let window_ts = f64::from(p.rate_window) * ts;
    let law = LawConstants {
        hybrid,
        obs_near: p.obs_near,
        rate_window: u16::try_from(p.rate_window).unwrap_or(u16::MAX),
        inv_e_scale: constant("e_scale", 1.0 / p.e_scale)?,
        rate_gain: constant("de_scale", 1.0 / (window_ts * p.de_scale))?,
        inv_window_ts: constant("rate_window", 1.0 / window_ts)?,
        inv_de_scale: constant("de_scale", 1.0 / p.de_scale)?,
        force_inv_e_scale: if force.is_some() {
            constant("force_e_scale", 1.0 / p.force_e_scale)?
        } else {
            I16F16::ZERO
        },
        u_scale: constant("u_scale", p.u_scale)?,
        schedule_floor: constant("schedule_floor", p.schedule_floor)?,
        threshold: constant("threshold", p.threshold)?,
        restart_speed: constant("restart_speed", p.restart_speed)?,
        ka_over_kv: constant("Ka", if p.kv > 0.0 { p.ka / p.kv } else { 0.0 })?,
        dz_comp: constant("dz_comp", p.dz_comp)?,
        inv_dz_eps: constant("dz_eps", 1.0 / p.dz_eps)?,
        new_target: constant("new_target", super::NEW_TARGET)?,
        near_band: constant("near_band", super::NEAR_BAND)?,
        stroke: constant("L", plant.l)?,
        stop_band: constant("stop_band", super::STOP_BAND)?,
        shape_max: constant("shape_max", p.shape_max)?,
        shape_gain: constant("shape_gain", p.shape_gain)?,
        shape_speed: constant("shape_speed", p.shape_speed)?,
        shape_accel_ts: constant("shape_accel", p.shape_accel * ts)?,
        ts: wide_constant("Ts", ts)?,
        shape_lead: constant("shape_lead", p.shape_lead)?,
        shape_gap: constant("shape_gap", p.shape_gap)?,
        shape_breakaway: constant("shape_breakaway", p.shape_breakaway)?,
        shape_snap: constant("shape_snap", p.shape_snap)?,
        force_inv_de_scale: if force.is_some() {
            constant("force_de_scale", 1.0 / p.force_de_scale)?
        } else {
            I16F16::ZERO
        },
        reversal_pause: super::pause_periods(p, ts),
        reversal_speed: constant("reversal_speed", p.reversal_speed)?,
    };
    let one = I16F16::ONE;
    Ok(DriveConstants {
        law,
        observer,
        force,
        near: NearConstants {
            ki_ts: wide_constant("Ki", p.ki * ts)?,
            fallback_ki_ts: wide_constant("fallback_ki", p.fallback_ki * ts)?,
            i_lim: wide_constant("i_lim", p.i_lim)?,
            hold: constant("hold", p.hold)?,
            release: constant("release", p.release)?,
            // The speed limit on entering the hold is a hybrid key (the fuzzy kind keeps the
            // plain hold band).
            hold_speed: if hybrid {
                constant("hold_speed", p.hold_speed)?
            } else {
                I16F16::MAX
            },
            release_guard: p.release_guard,
        },
        avg_window: p.avg_window,
        snap: constant("snap", p.snap)?,
        curve: BrakingCurve {
            v_max: constant("v_max", p.v_max)?,
            two_a: constant("a_brake", 2.0 * p.a_brake)?,
            k_pos: constant("k_pos", p.k_pos)?,
        },
        brake: [
            constant("brake_ratio", p.brake_ratio)?,
            constant("a_min", p.a_min)?,
            constant("a_brake", p.a_brake)?,
        ],
        pid: PidGains {
            kp: constant("Kv", p.kv)?,
            ki_ts: constant("Kiv", p.kiv * ts)?,
            kd_over_ts: I16F16::ZERO,
            out_min: -one,
            out_max: one,
        },
        decay: constant("decay", p.decay)?,
    })
}

/// The generated regulator's computation on `I16F16` bits.
struct Engine {
    engine: FixedEngine,
    out: Vec<i64>,
}

impl Regulator<I16F16> for Engine {
    fn regulate(&mut self, error: I16F16, rate: I16F16) -> I16F16 {
        let inputs = [i64::from(error.to_bits()), i64::from(rate.to_bits())];
        self.engine.evaluate_raw(&inputs, &mut self.out);
        // The engine's outputs are I16F16 bits (GenOptions::default()).
        I16F16::from_bits(self.out[0] as i32)
    }
}

/// The drive law on `I16F16`: the runtime's [`FixedLaw`], the firmware's own.
pub(crate) struct Law {
    engine: Engine,
    law: Box<FixedLaw<WINDOW>>,
    schedule: super::Schedule,
    params: DriveParams,
}

impl Law {
    pub fn new(
        p: &DriveParams,
        mode: Mode,
        plant: &crate::sim::PlantParams,
        chambers: [f64; 2],
        source: &SourceFile,
        block: &FunctionBlock,
    ) -> Result<Self, ScenarioError> {
        let engine = super::fixed_engine(source, block, p.resolution)?;
        let k = drive_constants(p, mode, plant, chambers)?;
        let n_out = engine.tables().outputs.len();
        Ok(Self {
            engine: Engine {
                engine,
                out: vec![0; n_out],
            },
            law: Box::new(FixedLaw::fixed(&k)),
            schedule: super::Schedule::new(p, plant),
            params: p.clone(),
        })
    }

    /// The command for error `e` (m, rounded to `I16F16` as an ADC reading would be) at
    /// filtered position `x` (m). The schedule gains are the f64 values rounded to `I16F16`, as
    /// a firmware table of the gain over the position would hold them.
    pub fn command(&mut self, e: f64, x: f64) -> f64 {
        let gains = Gains {
            near: I16F16::saturating_from_num(self.schedule.gain(x)),
            far: I16F16::saturating_from_num(self.schedule.far_gain(x)),
        };
        let e = I16F16::saturating_from_num(e);
        let x = I16F16::saturating_from_num(x);
        self.law.step(e, x, gains, &mut self.engine).to_num::<f64>()
    }
}

impl Controller for Law {
    fn step(&mut self, input: &ControlInput) -> f64 {
        self.command(input.x_ref - input.x_meas, input.x_meas)
    }

    fn regulator_inputs(&self) -> Option<[f64; 2]> {
        Some(self.law.regulator_inputs().map(|v| v.to_num::<f64>()))
    }

    fn regulator_scales(&self) -> Option<[f64; 2]> {
        Some(self.params.regulator_scales(self.law.regulator_field()))
    }
}
