//! `backend = "fixed"`: the drive law in `I16F16`, as firmware runs it. The regulator is
//! [`FixedEngine`] (the generated code's computation, bit for bit), the PID, switch and near/far
//! fields are [`fuzzy_runtime::Pid`], [`fuzzy_runtime::HybridSwitch`] and [`fuzzy_runtime::drive`]; the scaling, rate and dead-zone
//! inverse use the same saturating `I16F16` operations a firmware loop would.

use super::force::ForceParams;
use super::{DriveParams, History, Mode};
use crate::back::FixedEngine;
use crate::diag::SourceFile;
use crate::ir::FunctionBlock;
use crate::sim::{ControlInput, Controller, ScenarioError};
use fuzzy_runtime::drive::{
    BrakeAdapt, BrakingCurve, Motion, NearCommand, NearField, ObserverGains, SlowAverage,
    SpeedObserver, scheduled,
};
use fuzzy_runtime::fixed::types::{I16F16, I32F32};
use fuzzy_runtime::force::{
    ChamberConstants, FLOW_POINTS, ForceConstants, ForceField, MAX_AVG, STRIBECK_POINTS,
    STRIBECK_SPAN,
};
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

/// The far field of the hybrid: braking curve, velocity PI, switch.
struct Far {
    curve: BrakingCurve,
    adapt: BrakeAdapt,
    speeds: History<I16F16>,
    was_near: bool,
    pid: Pid,
    switch: HybridSwitch,
    threshold: I16F16,
    restart_speed: I16F16,
    ka_over_kv: I16F16,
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

/// The force near field's constants for the firmware, from the f64 design and the plant's
/// hardware (the flow function and the Stribeck curve as tables), and the chambers' starting
/// pressures in bar.
pub(crate) fn force_constants(
    k: &ForceParams,
    hardware: &crate::sim::PlantParams,
) -> Result<(ForceConstants, ChamberConstants, [I32F32; 2]), ScenarioError> {
    let key = "near";
    let w = |v: f64| wide_constant(key, v);
    let nominal = super::force::nominal_plant(hardware);
    let law = crate::sim::flow::FlowLaw::new(&nominal);
    let kk = nominal.k;
    let c1 = law.psi(0.0);
    let b_crit = (2.0 / (kk + 1.0)).powf(kk / (kk - 1.0));
    let s_crit = (1.0 - b_crit).sqrt();
    let last = (FLOW_POINTS - 1) as f64;
    let mut flow = [I32F32::ZERO; FLOW_POINTS];
    for (j, g) in flow.iter_mut().enumerate() {
        let s = j as f64 * s_crit / last;
        *g = w(law.psi(1.0 - s * s) / c1)?;
    }
    let r_lam = nominal.r_lam;
    let area = nominal.area();
    let steps = super::force::substeps(nominal.ts, super::force::CHAMBER_STEP);
    let h = nominal.ts / steps as f64;
    let chambers = ChamberConstants {
        steps: u8::try_from(steps).map_err(|_| {
            ScenarioError::invalid(
                "plant",
                "Ts",
                nominal.ts,
                "too long for the fixed-point chamber model (at most 255 substeps)".into(),
            )
        })?,
        inv_steps: w(1.0 / steps as f64)?,
        h: w(h)?,
        h_over_tau: w(h / nominal.tau_v)?,
        dz: w(nominal.dz)?,
        inv_open: w(1.0 / (1.0 - nominal.dz))?,
        area: w(area * 1e6)?,
        v0: [w(nominal.v01 * 1e6)?, w(nominal.v02 * 1e6)?],
        stroke: w(nominal.l)?,
        p_supply: w(nominal.p_s * 1e-5)?,
        p_exhaust: w(nominal.p_atm * 1e-5)?,
        t_supply: w(nominal.t_s)?,
        inv_sqrt_t_supply: w(1.0 / nominal.t_s.sqrt())?,
        flow_gain: w(nominal.k_conn * nominal.a_valve * 1e11 * c1)?,
        flow,
        flow_scale: w(last / s_crit)?,
        one_minus_r_lam: w(1.0 - r_lam)?,
        lam_slope: w(law.psi(r_lam) / (1.0 - r_lam) / c1)?,
        c_flow: w(kk * nominal.r_gas * 1e-5)?,
        k: w(kk)?,
        c_heat: w((kk - 1.0) * 10.0)?,
        heat: [
            w(nominal.h_w * 2.0 * area)?,
            w(nominal.h_w * std::f64::consts::PI * nominal.d * 1e-6 / area)?,
        ],
        c_temp: w(1e5 / nominal.r_gas)?,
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
        f_scale: w(k.f_scale)?,
        force_gain: w(k.force_gain)?,
        force_step: w(k.force_rate * k.ts)?,
        hold: constant("force_hold", k.hold)?,
        hold_force: w(k.hold_force)?,
        stick_speed: w(k.stick_speed)?,
        patience: k.patience,
        sure_speed: w(super::force::SURE_SPEED)?,
    };
    let p_start = [w(k.p_start[0] * 1e-5)?, w(k.p_start[1] * 1e-5)?];
    Ok((force, chambers, p_start))
}

/// The force near field with the regulator's scales for it.
struct ForceNearField {
    field: ForceField,
    inv_e_scale: I16F16,
    inv_de_scale: I32F32,
}

/// The drive law on `I16F16`.
pub(crate) struct Law {
    engine: FixedEngine,
    inv_e_scale: I16F16,
    rate_gain: I16F16,
    inv_window_ts: I16F16,
    u_scale: I16F16,
    dz_comp: I16F16,
    inv_dz_eps: I16F16,
    history: History<I16F16>,
    average: SlowAverage,
    near: NearField,
    far: Option<Far>,
    schedule: super::Schedule,
    schedule_floor: I16F16,
    out: Vec<i64>,
    observer: Option<SpeedObserver>,
    obs_near: bool,
    inv_de_scale: I16F16,
    last_u: I16F16,
    /// The command applied over the last period (after the dead-zone inverse).
    last_applied: I16F16,
    /// `near = "force"`.
    force: Option<ForceNearField>,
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
        let ts = plant.ts;
        let engine = super::fixed_engine(source, block, p.resolution)?;
        let design = super::ObserverDesign::new(p, plant);
        let force = match super::force_params(p, mode, plant, chambers, &design) {
            Some(k) => {
                let (constants, chambers, p_start) = force_constants(&k, plant)?;
                Some(ForceNearField {
                    field: ForceField::new(constants, chambers, p_start),
                    inv_e_scale: constant("force_e_scale", 1.0 / p.force_e_scale)?,
                    inv_de_scale: wide_constant("force_de_scale", 1.0 / p.force_de_scale)?,
                })
            }
            None => None,
        };
        let n_out = engine.tables().outputs.len();
        let one = I16F16::ONE;
        let far = match mode {
            Mode::Fuzzy => None,
            Mode::Hybrid => Some(Far {
                curve: BrakingCurve {
                    v_max: constant("v_max", p.v_max)?,
                    two_a: constant("a_brake", 2.0 * p.a_brake)?,
                    k_pos: constant("k_pos", p.k_pos)?,
                },
                adapt: BrakeAdapt::new(
                    constant("brake_ratio", p.brake_ratio)?,
                    constant("a_min", p.a_min)?,
                    constant("a_brake", p.a_brake)?,
                ),
                speeds: History::new(p.rate_window),
                was_near: true,
                pid: Pid::new(PidGains {
                    kp: constant("Kv", p.kv)?,
                    ki_ts: constant("Kiv", p.kiv * ts)?,
                    kd_over_ts: I16F16::ZERO,
                    out_min: -one,
                    out_max: one,
                }),
                switch: HybridSwitch::new(
                    constant("threshold", p.threshold)?,
                    constant("decay", p.decay)?,
                ),
                threshold: constant("threshold", p.threshold)?,
                restart_speed: constant("restart_speed", p.restart_speed)?,
                ka_over_kv: constant("Ka", if p.kv > 0.0 { p.ka / p.kv } else { 0.0 })?,
            }),
        };
        let observer = if mode == Mode::Hybrid && p.obs_q > 0.0 {
            Some(SpeedObserver::new(observer_gains(&design)?))
        } else {
            None
        };
        let window_ts = f64::from(p.rate_window) * ts;
        Ok(Self {
            engine,
            inv_e_scale: constant("e_scale", 1.0 / p.e_scale)?,
            rate_gain: constant("de_scale", 1.0 / (window_ts * p.de_scale))?,
            inv_window_ts: constant("rate_window", 1.0 / window_ts)?,
            u_scale: constant("u_scale", p.u_scale)?,
            dz_comp: constant("dz_comp", p.dz_comp)?,
            inv_dz_eps: constant("dz_eps", 1.0 / p.dz_eps)?,
            history: History::new(p.rate_window),
            average: SlowAverage::new(p.avg_window, constant("snap", p.snap)?),
            near: NearField::new(
                wide_constant("Ki", p.ki * ts)?,
                wide_constant("i_lim", p.i_lim)?,
                constant("hold", p.hold)?,
                constant("release", p.release)?,
            )
            // The speed limit on entering the hold is a hybrid key (see float.rs).
            .with_hold_speed(if mode == Mode::Hybrid {
                constant("hold_speed", p.hold_speed)?
            } else {
                I16F16::MAX
            })
            .with_release_guard(p.release_guard),
            far,
            out: vec![0; n_out],
            schedule_floor: constant("schedule_floor", p.schedule_floor)?,
            schedule: super::Schedule::new(p, plant),
            observer,
            obs_near: p.obs_near,
            inv_de_scale: constant("de_scale", 1.0 / p.de_scale)?,
            last_u: I16F16::ZERO,
            last_applied: I16F16::ZERO,
            force,
        })
    }

    /// The command for error `e` (m, rounded to `I16F16` as an ADC reading would be) at
    /// filtered position `x` (m). The schedule gains are the f64 values rounded to `I16F16`, as
    /// a firmware table of the gain over the position would hold them.
    pub fn command(&mut self, e: f64, x: f64) -> f64 {
        let one = I16F16::ONE;
        let e = I16F16::saturating_from_num(e);
        let de = e.saturating_sub(self.history.push(e));
        let obs = self
            .observer
            .as_mut()
            .map(|o| o.update(I16F16::saturating_from_num(x), self.last_u));
        let rate = match obs {
            Some(m) if self.obs_near => m.v.saturating_mul(self.inv_de_scale).saturating_neg(),
            _ => de.saturating_mul(self.rate_gain),
        };
        let valve_near = self.force.as_ref().is_none_or(|f| f.field.valve_turn());
        let uf = if valve_near {
            let inputs = [
                i64::from(e.saturating_mul(self.inv_e_scale).to_bits()),
                i64::from(rate.to_bits()),
            ];
            self.engine.evaluate_raw(&inputs, &mut self.out);
            // The engine's outputs are I16F16 bits (GenOptions::default()).
            let valve = I16F16::from_bits(self.out[0] as i32);
            let gain = I16F16::saturating_from_num(self.schedule.gain(x));
            scheduled(
                self.u_scale.saturating_mul(valve),
                gain,
                self.schedule_floor,
            )
        } else {
            I16F16::ZERO
        };
        let avg = self.average.update(e);
        let u = match &mut self.far {
            Some(far) => {
                let near = e.saturating_abs() <= far.threshold;
                // Speed and acceleration estimates; a move starts on leaving the near field, and
                // again while the carriage is (nearly) at rest outside it.
                let v = de.saturating_mul(self.inv_window_ts).saturating_neg();
                let a = v
                    .saturating_sub(far.speeds.push(v))
                    .saturating_mul(self.inv_window_ts);
                let move_start = !near && far.was_near;
                let restart = move_start || (!near && v.saturating_abs() < far.restart_speed);
                let a_brake = far.adapt.update(a, restart);
                far.curve.two_a = a_brake.saturating_add(a_brake);
                far.was_near = near;
                let m = obs.unwrap_or(Motion { v, a: I16F16::ZERO });
                let v_hold = if self.obs_near { m.v } else { v };
                let idle = NearCommand {
                    u: I16F16::ZERO,
                    hold: false,
                };
                let cmd = match &mut self.force {
                    Some(force) => {
                        let z = I16F16::saturating_from_num(x);
                        let speed = force.field.observe(self.last_applied, z, m.v, move_start);
                        if near && force.field.valve_turn() {
                            self.near.step_at(avg, uf, v_hold)
                        } else if near {
                            let rate = speed.saturating_mul(force.inv_de_scale).saturating_neg();
                            let inputs = [
                                i64::from(e.saturating_mul(force.inv_e_scale).to_bits()),
                                i64::from(I16F16::saturating_from_num(rate).to_bits()),
                            ];
                            self.engine.evaluate_raw(&inputs, &mut self.out);
                            let regulator = I16F16::from_bits(self.out[0] as i32);
                            let c = force.field.command(e, avg, regulator);
                            NearCommand {
                                u: c.u,
                                hold: c.hold,
                            }
                        } else {
                            force.field.leave();
                            self.near.reset();
                            idle
                        }
                    }
                    None if near => self.near.step_at(avg, uf, v_hold),
                    None => {
                        self.near.reset();
                        idle
                    }
                };
                let far_gain = I16F16::saturating_from_num(self.schedule.far_gain(x));
                let ve = far
                    .curve
                    .v_ref(e)
                    .saturating_sub(m.v)
                    .saturating_sub(far.ka_over_kv.saturating_mul(m.a))
                    .saturating_mul(far_gain);
                let u = far.switch.step_on(near, ve, &mut far.pid, cmd.u);
                if cmd.hold {
                    far.switch.set_last(I16F16::ZERO);
                    I16F16::ZERO
                } else {
                    u
                }
            }
            None => self.near.step(avg, uf).u.clamp(-one, one),
        };
        self.last_u = u;
        let ramp = u.saturating_mul(self.inv_dz_eps).clamp(-one, one);
        let u = u
            .saturating_add(self.dz_comp.saturating_mul(ramp))
            .clamp(-one, one);
        self.last_applied = u;
        u.to_num::<f64>()
    }
}

impl Controller for Law {
    fn step(&mut self, input: &ControlInput) -> f64 {
        self.command(input.x_ref - input.x_meas, input.x_meas)
    }
}
