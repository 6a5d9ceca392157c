//! `backend = "f64"`: the runtime's drive law ([`fuzzy_runtime::law::DriveLaw`]) on f64 parts,
//! with the f64 interpreter as its regulator. The parts are twins of the runtime's
//! fixed-point ones (`fuzzy_runtime::{Pid, HybridSwitch}`, `fuzzy_runtime::drive`; the force
//! near field in `force.rs`), tested against them below, so the two backends differ only in
//! the arithmetic of the parts.

use super::fixed::WINDOW;
use super::{DriveParams, Mode};
use crate::diag::SourceFile;
use crate::interp::Engine;
use crate::ir::FunctionBlock;
use crate::sim::{ControlInput, Controller, ScenarioError};
use fuzzy_runtime::drive::{Motion, NearCommand};
use fuzzy_runtime::law::{DriveLaw, Gains, LawConstants, Parts, Regulator};

/// `fuzzy_runtime::Pid` in f64: `u = kp·e + Σ ki·Ts·e + kd·(e − e_prev)/Ts`, clamped to ±1,
/// with a clamped integrator and integrator tracking for bumpless transfer; the first sample
/// sets `e_prev` (no derivative kick).
#[derive(Debug, Clone, Default)]
pub(crate) struct Pid {
    pub kp: f64,
    pub ki_ts: f64,
    pub kd_over_ts: f64,
    integral: f64,
    prev_error: f64,
    primed: bool,
}

impl Pid {
    fn p_and_d(&mut self, e: f64) -> f64 {
        if !self.primed {
            self.prev_error = e;
            self.primed = true;
        }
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
    pub decay: f64,
    fuzzy_active: bool,
    offset: f64,
    last: f64,
}

impl Switch {
    pub fn step_on(&mut self, near: bool, pid_input: f64, pid: &mut Pid, fuzzy_u: f64) -> f64 {
        let u = if near {
            if self.fuzzy_active {
                self.offset -= self.offset * self.decay;
            } else {
                self.offset = self.last - fuzzy_u;
            }
            let u = (fuzzy_u + self.offset).clamp(-1.0, 1.0);
            pid.track(pid_input, u);
            u
        } else {
            let u = pid.step(pid_input);
            if pid.ki_ts == 0.0 {
                pid.integral -= pid.integral * self.decay;
            }
            u
        };
        self.fuzzy_active = near;
        self.last = u;
        u
    }

    pub fn set_last(&mut self, u: f64) {
        self.offset = 0.0;
        self.last = u;
    }
}

/// `fuzzy_runtime::drive::BrakingCurve` in f64.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BrakingCurve {
    pub v_max: f64,
    pub two_a: f64,
    pub k_pos: f64,
}

impl BrakingCurve {
    pub fn v_ref(&self, e: f64) -> f64 {
        let v = (self.two_a * e.abs())
            .sqrt()
            .min(self.v_max)
            .min(self.k_pos * e.abs());
        if e < 0.0 { -v } else { v }
    }
}

/// `fuzzy_runtime::drive::BrakeAdapt` in f64.
#[derive(Debug, Clone)]
pub(crate) struct BrakeAdapt {
    pub ratio: f64,
    pub a_min: f64,
    pub a_max: f64,
    accel: f64,
    peak: f64,
}

impl BrakeAdapt {
    pub fn update(&mut self, accel: f64, restart: bool) -> f64 {
        if restart {
            self.peak = 0.0;
        }
        self.accel += (accel - self.accel) * 0.125;
        self.peak = self.peak.max(self.accel.abs());
        if self.ratio == 0.0 {
            return self.a_max;
        }
        (self.ratio * self.peak).clamp(self.a_min.min(self.a_max), self.a_max)
    }
}

/// `fuzzy_runtime::drive::SlowAverage` in f64.
#[derive(Debug, Clone)]
pub(crate) struct SlowAverage {
    alpha: f64,
    snap: f64,
    state: f64,
    primed: bool,
}

impl SlowAverage {
    pub fn new(window: u32, snap: f64) -> Self {
        Self {
            alpha: 1.0 / f64::from(window.max(1)),
            snap,
            state: 0.0,
            primed: false,
        }
    }

    pub fn update(&mut self, x: f64) -> f64 {
        let d = x - self.state;
        if !self.primed || d.abs() > self.snap {
            self.state = x;
            self.primed = true;
        } else {
            self.state += d * self.alpha;
        }
        self.state
    }
}

/// `fuzzy_runtime::drive::NearField` in f64: returns the command and whether it holds.
#[derive(Debug, Clone)]
pub(crate) struct NearField {
    pub ki_ts: f64,
    pub fallback_ki_ts: f64,
    pub i_lim: f64,
    pub hold: f64,
    pub release: f64,
    pub hold_speed: f64,
    pub release_guard: u16,
    since_release: u16,
    holding: bool,
    integral: f64,
}

impl NearField {
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.holding = false;
    }

    pub fn step_at(&mut self, avg_error: f64, fuzzy_u: f64, speed: f64) -> (f64, bool) {
        self.step_with(avg_error, fuzzy_u, speed, self.ki_ts)
    }

    /// `fuzzy_runtime::drive::NearField::step_fallback`.
    pub fn step_fallback(&mut self, avg_error: f64, fuzzy_u: f64, speed: f64) -> (f64, bool) {
        self.step_with(avg_error, fuzzy_u, speed, self.fallback_ki_ts)
    }

    fn step_with(&mut self, avg_error: f64, fuzzy_u: f64, speed: f64, ki_ts: f64) -> (f64, bool) {
        let a = avg_error.abs();
        self.holding = if self.holding {
            a <= self.release.max(self.hold)
        } else {
            a <= self.hold && speed.abs() <= self.hold_speed
        };
        if self.holding {
            self.since_release = 0;
            return (0.0, true);
        }
        self.since_release = self.since_release.saturating_add(1);
        let away = fuzzy_u * avg_error < 0.0;
        let fuzzy_u = if self.since_release <= self.release_guard && away {
            0.0
        } else {
            fuzzy_u
        };
        if self.integral * avg_error < 0.0 {
            self.integral = 0.0;
        }
        self.integral = (self.integral + ki_ts * avg_error).clamp(-self.i_lim, self.i_lim);
        (fuzzy_u + self.integral, false)
    }
}

/// `fuzzy_runtime::drive::SpeedObserver` in f64 (see [`super::ObserverDesign`]).
#[derive(Debug, Clone)]
pub(crate) struct Observer {
    pub k: super::ObserverDesign,
    x: f64,
    v: f64,
    a: f64,
    primed: bool,
}

impl Observer {
    pub fn new(k: super::ObserverDesign) -> Self {
        Self {
            k,
            x: 0.0,
            v: 0.0,
            a: 0.0,
            primed: false,
        }
    }

    /// One period: `u` the command applied since the last sample, `z` the filtered position.
    /// Returns the speed and acceleration estimates.
    pub fn update(&mut self, z: f64, u: f64) -> (f64, f64) {
        let k = &self.k;
        if !self.primed {
            self.x = z;
            self.primed = true;
        } else {
            let x = self.x + k.t * self.v + k.t2h * self.a;
            let v = self.v + k.t * self.a;
            let a = self.a + k.f_av * self.v + k.f_aa * self.a + k.g_u * u;
            (self.x, self.v, self.a) = (x, v, a);
        }
        let r = z - (self.x - k.d * self.v);
        self.x += k.l[0] * r;
        self.v += k.l[1] * r;
        self.a += k.l[2] * r;
        (self.v, self.a)
    }
}

/// The regulator's f64 scale through the gain schedule: the f64 twin of
/// `fuzzy_runtime::drive::scheduled`.
pub(crate) fn scheduled(u: f64, gain: f64, floor: f64) -> f64 {
    let m = u.abs();
    (m.min(floor) + gain * (m - floor).max(0.0)).copysign(u)
}

/// The parts of the law in f64: the twins above and the f64 force near field.
pub(crate) struct FloatParts {
    observer: Option<Observer>,
    force: Option<(super::force::ForceField, f64)>,
    near: NearField,
    average: SlowAverage,
    curve: BrakingCurve,
    adapt: BrakeAdapt,
    pid: Pid,
    switch: Switch,
}

impl FloatParts {
    fn new(
        p: &DriveParams,
        mode: Mode,
        plant: &crate::sim::PlantParams,
        chambers: [f64; 2],
    ) -> Self {
        let ts = plant.ts;
        let hybrid = mode == Mode::Hybrid;
        let design = super::ObserverDesign::new(p, plant);
        Self {
            observer: (hybrid && p.obs_q > 0.0).then(|| Observer::new(design)),
            force: super::force_params(p, mode, plant, chambers, &design).map(|k| {
                (
                    super::force::ForceField::new(k, plant),
                    1.0 / p.force_de_scale,
                )
            }),
            near: NearField {
                ki_ts: p.ki * ts,
                fallback_ki_ts: p.fallback_ki * ts,
                i_lim: p.i_lim,
                hold: p.hold,
                release: p.release,
                // The speed limit on entering the hold is a hybrid key (the fuzzy kind keeps
                // the plain hold band).
                hold_speed: if hybrid { p.hold_speed } else { f64::MAX },
                release_guard: p.release_guard,
                since_release: u16::MAX,
                holding: false,
                integral: 0.0,
            },
            average: SlowAverage::new(p.avg_window, p.snap),
            curve: BrakingCurve {
                v_max: p.v_max,
                two_a: 2.0 * p.a_brake,
                k_pos: p.k_pos,
            },
            adapt: BrakeAdapt {
                ratio: p.brake_ratio,
                a_min: p.a_min,
                a_max: p.a_brake,
                accel: 0.0,
                peak: 0.0,
            },
            pid: Pid {
                kp: p.kv,
                ki_ts: p.kiv * ts,
                kd_over_ts: 0.0,
                ..Pid::default()
            },
            switch: Switch {
                decay: p.decay,
                ..Switch::default()
            },
        }
    }
}

impl Parts for FloatParts {
    type S = f64;

    fn observe(&mut self, z: f64, u: f64) -> Option<Motion<f64>> {
        self.observer.as_mut().map(|o| {
            let (v, a) = o.update(z, u);
            Motion { v, a }
        })
    }

    fn average(&mut self, e: f64) -> f64 {
        self.average.update(e)
    }

    fn near_step(&mut self, avg: f64, u: f64, speed: f64) -> NearCommand<f64> {
        // With the force near field built, the valve near field runs only as its fallback.
        let (u, hold) = if self.force.is_some() {
            self.near.step_fallback(avg, u, speed)
        } else {
            self.near.step_at(avg, u, speed)
        };
        NearCommand { u, hold }
    }

    fn near_reset(&mut self) {
        self.near.reset();
    }

    fn scheduled(u: f64, gain: f64, floor: f64) -> f64 {
        scheduled(u, gain, floor)
    }

    fn v_ref(&mut self, e: f64, accel: f64, restart: bool) -> f64 {
        self.curve.two_a = 2.0 * self.adapt.update(accel, restart);
        self.curve.v_ref(e)
    }

    fn switch(&mut self, near: bool, ve: f64, u: f64) -> f64 {
        self.switch.step_on(near, ve, &mut self.pid, u)
    }

    fn switch_hold(&mut self) {
        self.switch.set_last(0.0);
    }

    fn has_force(&self) -> bool {
        self.force.is_some()
    }

    fn force_observe(&mut self, applied: f64, z: f64, v: f64, move_start: bool) -> f64 {
        self.force.as_mut().map_or(0.0, |(f, inv_de_scale)| {
            -f.observe(applied, z, v, move_start) * *inv_de_scale
        })
    }

    fn force_valve_turn(&self) -> bool {
        self.force.as_ref().is_some_and(|(f, _)| f.valve_turn())
    }

    fn force_command(&mut self, e: f64, avg: f64, regulator: f64) -> NearCommand<f64> {
        let (u, hold) = self
            .force
            .as_mut()
            .map_or((0.0, false), |(f, _)| f.command(e, avg, regulator));
        NearCommand { u, hold }
    }

    fn force_leave(&mut self) {
        if let Some((f, _)) = &mut self.force {
            f.leave();
        }
    }

    fn force_new_target(&mut self) {
        if let Some((f, _)) = &mut self.force {
            f.new_target();
        }
    }

    fn far_restart(&mut self) {
        self.pid.integral = 0.0;
        self.pid.primed = false;
        self.switch.set_last(0.0);
    }
}

/// The f64 interpreter as the law's regulator.
struct F64Engine {
    engine: Engine,
    out: Vec<f64>,
}

impl Regulator<f64> for F64Engine {
    fn regulate(&mut self, error: f64, rate: f64) -> f64 {
        self.engine.evaluate(&[error, rate], &mut self.out);
        self.out[0]
    }
}

/// The drive law on f64: the runtime's [`DriveLaw`] on the f64 parts.
pub(crate) struct Law {
    engine: F64Engine,
    law: Box<DriveLaw<FloatParts, WINDOW>>,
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
        let engine = super::f64_engine(source, block)?;
        let n_out = engine.output_names().len();
        let ts = plant.ts;
        let window_ts = f64::from(p.rate_window) * ts;
        let k = LawConstants {
            hybrid: mode == Mode::Hybrid,
            obs_near: p.obs_near,
            rate_window: u16::try_from(p.rate_window).unwrap_or(u16::MAX),
            inv_e_scale: 1.0 / p.e_scale,
            rate_gain: 1.0 / (window_ts * p.de_scale),
            inv_window_ts: 1.0 / window_ts,
            inv_de_scale: 1.0 / p.de_scale,
            force_inv_e_scale: 1.0 / p.force_e_scale,
            u_scale: p.u_scale,
            schedule_floor: p.schedule_floor,
            threshold: p.threshold,
            restart_speed: p.restart_speed,
            ka_over_kv: if p.kv > 0.0 { p.ka / p.kv } else { 0.0 },
            dz_comp: p.dz_comp,
            inv_dz_eps: 1.0 / p.dz_eps,
            new_target: super::NEW_TARGET,
            near_band: super::NEAR_BAND,
            stroke: plant.l,
            stop_band: super::STOP_BAND,
            shape_max: p.shape_max,
            shape_gain: p.shape_gain,
            shape_speed: p.shape_speed,
            shape_accel_ts: p.shape_accel * ts,
            ts,
            shape_lead: p.shape_lead,
            shape_gap: p.shape_gap,
            shape_breakaway: p.shape_breakaway,
            shape_snap: p.shape_snap,
            force_inv_de_scale: 1.0 / p.force_de_scale,
            reversal_pause: super::pause_periods(p, ts),
            reversal_speed: p.reversal_speed,
        };
        Ok(Self {
            engine: F64Engine {
                engine,
                out: vec![0.0; n_out],
            },
            law: Box::new(DriveLaw::new(FloatParts::new(p, mode, plant, chambers), k)),
            schedule: super::Schedule::new(p, plant),
            params: p.clone(),
        })
    }

    /// The command for error `e` (m) at filtered position `x` (m).
    pub fn command(&mut self, e: f64, x: f64) -> f64 {
        let gains = Gains {
            near: self.schedule.gain(x),
            far: self.schedule.far_gain(x),
        };
        self.law.step(e, x, gains, &mut self.engine)
    }
}

impl Controller for Law {
    fn step(&mut self, input: &ControlInput) -> f64 {
        self.command(input.x_ref - input.x_meas, input.x_meas)
    }

    fn regulator_inputs(&self) -> Option<[f64; 2]> {
        Some(self.law.regulator_inputs())
    }

    fn regulator_scales(&self) -> Option<[f64; 2]> {
        Some(self.params.regulator_scales(self.law.regulator_field()))
    }
}

#[cfg(test)]
mod tests {
    //! The f64 copies against the runtime's fixed-point originals on the same inputs: they
    //! must agree to the rounding of `I16F16`, so the two backends run one law.
    use super::*;
    use fuzzy_runtime::drive as rt;
    use fuzzy_runtime::fixed::types::{I16F16, I32F32};

    fn fx(v: f64) -> I16F16 {
        I16F16::from_num(v)
    }

    /// A deterministic sequence in [-1, 1).
    fn sequence(n: usize) -> Vec<f64> {
        super::super::tests::sequence(n, 0x2545_f491_4f6c_dd1d)
    }

    #[test]
    fn braking_curve_and_adaptation_match_the_runtime() {
        let mut adapt = BrakeAdapt {
            ratio: 0.5,
            a_min: 5.0,
            a_max: 30.0,
            accel: 0.0,
            peak: 0.0,
        };
        let mut adapt_rt = rt::BrakeAdapt::new(fx(0.5), fx(5.0), fx(30.0));
        for (k, r) in sequence(2000).into_iter().enumerate() {
            let accel = 80.0 * r;
            let restart = k % 500 == 0;
            let a = adapt.update(accel, restart);
            let a_rt = adapt_rt.update(fx(accel), restart).to_num::<f64>();
            assert!((a - a_rt).abs() < 1e-3, "{k}: {a} vs {a_rt}");
            let curve = BrakingCurve {
                v_max: 4.0,
                two_a: 2.0 * a,
                k_pos: 100.0,
            };
            let curve_rt = rt::BrakingCurve {
                v_max: fx(4.0),
                two_a: fx(2.0 * a),
                k_pos: fx(100.0),
            };
            let e = 0.5 * r;
            let v = curve.v_ref(e);
            let v_rt = curve_rt.v_ref(fx(e)).to_num::<f64>();
            assert!((v - v_rt).abs() < 2e-3, "{k}: e = {e}: {v} vs {v_rt}");
        }
    }

    #[test]
    fn slow_average_and_near_field_match_the_runtime() {
        let mut avg = SlowAverage::new(32, 0.001);
        let mut avg_rt = rt::SlowAverage::new(32, fx(0.001));
        let mut near = NearField {
            ki_ts: 0.05,
            fallback_ki_ts: 0.05,
            i_lim: 0.05,
            hold: 0.0003,
            release: 0.0006,
            hold_speed: 0.06,
            release_guard: 30,
            since_release: u16::MAX,
            holding: false,
            integral: 0.0,
        };
        let mut near_rt = rt::NearField::new(
            I32F32::from_num(0.05),
            I32F32::from_num(0.05),
            fx(0.0003),
            fx(0.0006),
        )
        .with_hold_speed(fx(0.06))
        .with_release_guard(30);
        for (k, r) in sequence(3000).into_iter().enumerate() {
            // A carriage at rest near 0.3 mm, with 0.2 mm of noise and a jump every 1000.
            let x = 0.0003 + 0.001 * (k / 1000) as f64 + 0.0002 * r;
            let a = avg.update(x);
            let a_rt = avg_rt.update(fx(x)).to_num::<f64>();
            assert!((a - a_rt).abs() < 5e-5, "{k}: {a} vs {a_rt}");
            // The near field on the runtime's average (a hold decision on the boundary
            // could otherwise differ by the rounding alone).
            // A speed estimate that crosses the limit now and then (away from the boundary).
            let speed = if k % 7 < 3 {
                0.1 * r.signum()
            } else {
                0.03 * r
            };
            let (u, hold) = near.step_at(a_rt, 0.1 * r, speed);
            let cmd = near_rt.step_at(fx(a_rt), fx(0.1 * r), fx(speed));
            assert_eq!(hold, cmd.hold, "{k}");
            assert!((u - cmd.u.to_num::<f64>()).abs() < 1e-3, "{k}");
        }
    }

    #[test]
    fn the_fallback_integral_stops_at_the_target_in_both_twins() {
        // `Ki` = 0 as the near field, 0.5 per period and m as the force near field's fallback.
        let mut near = NearField {
            ki_ts: 0.0,
            fallback_ki_ts: 0.5,
            i_lim: 0.05,
            hold: 0.0003,
            release: 0.0006,
            hold_speed: f64::MAX,
            release_guard: 0,
            since_release: u16::MAX,
            holding: false,
            integral: 0.0,
        };
        let mut near_rt =
            rt::NearField::new(I32F32::ZERO, I32F32::from_num(0.05), fx(0.0003), fx(0.0006))
                .with_fallback_ki(I32F32::from_num(0.5));
        let mut both = |avg: f64, fallback: bool| {
            let (u, hold) = if fallback {
                near.step_fallback(avg, 0.0, 0.0)
            } else {
                near.step_at(avg, 0.0, 0.0)
            };
            let cmd = if fallback {
                near_rt.step_fallback(fx(avg), I16F16::ZERO, I16F16::ZERO)
            } else {
                near_rt.step_at(fx(avg), I16F16::ZERO, I16F16::ZERO)
            };
            assert_eq!(hold, cmd.hold, "{avg}");
            assert!(
                (u - cmd.u.to_num::<f64>()).abs() < 1e-4,
                "{avg}: {u} vs {}",
                cmd.u
            );
            u
        };
        // 2 mm short: the fallback winds up 0.001 per period to its bound; `Ki` does not.
        assert_eq!(both(0.002, false), 0.0);
        let wound: Vec<f64> = (0..60).map(|_| both(0.002, true)).collect();
        assert!((wound[9] - 0.010).abs() < 1e-4, "{}", wound[9]);
        assert!((wound[59] - 0.05).abs() < 1e-4, "{}", wound[59]);
        // Inside the hold band the valve is closed and the integral kept.
        assert_eq!(both(0.0001, true), 0.0);
        assert!((both(0.002, true) - 0.05).abs() < 1e-4);
        // Past the target it is dropped: what it wound up short cannot push on.
        let past = both(-0.002, true);
        assert!((past + 0.001).abs() < 1e-4, "{past}");
        assert!((both(-0.002, true) + 0.002).abs() < 1e-4);
    }

    #[test]
    fn speed_observer_matches_the_runtime_and_tracks_a_move() {
        let plant = super::super::tests::bar_plant();
        let design = super::super::ObserverDesign::new(&DriveParams::default(), &plant);
        assert!(design.l.iter().all(|l| *l > 0.0), "{design:?}");
        let mut obs = Observer::new(design);
        let mut obs_rt =
            rt::SpeedObserver::new(super::super::fixed::observer_gains(&design).unwrap());
        // A carriage accelerating at 20 m/s² for 50 ms, then coasting at 1 m/s, seen through
        // the 8-sample average with 0.5 mm (sd) of noise; the command is about what holds 1 m/s in
        // the model (the air spring against the flow) with a random part.
        let (mut x, mut v) = (0.1, 0.0);
        let mut window = [x; 8];
        let noise = sequence(400);
        let (mut lag, mut lag_window, mut ms, mut ms_window): (f64, f64, f64, f64) =
            (0.0, 0.0, 0.0, 0.0);
        let mut zs = Vec::new();
        for k in 0..400 {
            let a = if k < 50 { 20.0 } else { 0.0 };
            x += v * 1e-3 + a * 5e-7;
            v += a * 1e-3;
            window[k % 8] = x + 8.66e-4 * noise[k];
            let z = window.iter().sum::<f64>() / 8.0;
            zs.push(z);
            let u = 0.26 + 0.01 * noise[(k + 7) % 400];
            let (ve, _) = obs.update(z, u);
            let m = obs_rt.update(fx(z), fx(u));
            let ve_rt = m.v.to_num::<f64>();
            // The I16F16 position (15 µm steps) against the f64 one.
            assert!((ve - ve_rt).abs() < 0.02, "{k}: {ve} vs {ve_rt}");
            // The speed error while accelerating (lag) and its mean square while coasting.
            let window_error = if k >= 8 {
                (z - zs[k - 8]) / 8e-3 - v
            } else {
                v
            };
            if k < 60 {
                lag = lag.max((ve - v).abs());
                lag_window = lag_window.max(window_error.abs());
            } else if k > 200 {
                ms += (ve - v).powi(2) / 199.0;
                ms_window += window_error.powi(2) / 199.0;
            }
        }
        // Against the difference of x̄ over 8 periods: less lag while accelerating (0.12 against
        // 0.21 m/s here, though the command does not announce the acceleration), about the
        // same noise while coasting (0.040 against 0.033 m/s rms).
        assert!(lag < 0.7 * lag_window, "lag {lag} vs {lag_window}");
        assert!(
            ms < 1.5 * 1.5 * ms_window,
            "rms {} vs {}",
            ms.sqrt(),
            ms_window.sqrt()
        );
    }

    #[test]
    fn gain_schedule_matches_the_runtime() {
        let p = DriveParams::default();
        let schedule = super::super::Schedule::new(&p, &crate::sim::PlantParams::default());
        for (k, r) in sequence(400).into_iter().enumerate() {
            let x = 0.5 * k as f64 / 400.0;
            let u = 0.05 * r;
            let gain = schedule.gain(x);
            let u_rt = rt::scheduled(fx(u), fx(gain), fx(p.schedule_floor)).to_num::<f64>();
            let scaled = scheduled(u, gain, p.schedule_floor);
            assert!((scaled - u_rt).abs() < 1e-4, "{k}: {scaled} vs {u_rt}");
            // Commands within the floor pass unscaled; the schedule only ever lowers them.
            if u.abs() <= p.schedule_floor {
                assert_eq!(scaled, u);
            }
            assert!(scaled.abs() <= u.abs() && scaled * u >= 0.0);
        }
    }

    #[test]
    fn pid_and_switch_match_the_runtime() {
        let mut pid = Pid {
            kp: 0.2,
            ki_ts: 0.001,
            kd_over_ts: 2.0,
            ..Pid::default()
        };
        let mut switch = Switch {
            decay: 0.1,
            ..Switch::default()
        };
        let mut pid_rt = fuzzy_runtime::Pid::new(fuzzy_runtime::PidGains {
            kp: fx(0.2),
            ki_ts: fx(0.001),
            kd_over_ts: fx(2.0),
            out_min: fx(-1.0),
            out_max: fx(1.0),
        });
        let mut switch_rt = fuzzy_runtime::HybridSwitch::new(fx(0.0), fx(0.1));
        for (k, r) in sequence(2000).into_iter().enumerate() {
            let near = (k / 100) % 2 == 1;
            let (input, fuzzy_u) = (r, 0.3 * r);
            let u = switch.step_on(near, input, &mut pid, fuzzy_u);
            let u_rt = switch_rt
                .step_on(near, fx(input), &mut pid_rt, fx(fuzzy_u))
                .to_num::<f64>();
            assert!((u - u_rt).abs() < 2e-3, "{k}: {u} vs {u_rt}");
        }
    }
}
