//! The drive controllers: the `fuzzy` and `hybrid` kinds of `[controller]`.
//!
//! ```text
//! e = x_ref − x̄ ─► error = e/e_scale ─┬────────────────► FCL block ─► u_scale·valve ─► u_f
//!                  derror = Δerror over rate_window     (error, derror)
//!                  (hybrid: derror = −v̂/de_scale, v̂ and â from the speed observer on x̄ and
//!                  the last command, see [`ObserverDesign`])
//! ē = slow average of e (avg_window periods, snaps beyond `snap`)
//! near field: |ē| ≤ hold → u = 0 (valve closed, stiction holds; the hybrid enters this only
//!             while |v̂| ≤ hold_speed), else u_f + Σ Ki·Ts·ē
//! hybrid: |e| > threshold → far field: PI on (v_ref(e) − v̂ − (Ka/Kv)·â)·(k_mid/k(x̄))^far_schedule,
//!         v_ref = sign(e)·min(v_max, √(2·a_brake·|e|), k_pos·|e|),
//!         a_brake adapted to brake_ratio × the move's peak
//!         acceleration (of −Δe/(rate_window·Ts), within [a_min, a_brake]; a move restarts on leaving the near field
//!         and while that speed is below restart_speed); else the near field (a decaying transfer offset; the PI tracks)
//! hybrid: a new target behind a carriage faster than reversal_speed: held where it stops for
//!         reversal_pause, then the move to the target from rest
//! u = dz(u) = u + dz_comp·clamp(u/dz_eps, ±1), clamped to [−1, 1]
//! ```
//!
//! The hybrid's default near field is `near = "force"` instead (`force.rs`'s module doc): the
//! block's inputs are `e/force_e_scale` and `−v/force_de_scale` (v the motion model's speed),
//! its output a force demand `F_c·sign(v) + f_scale·valve` (`f_scale·√max(1, m̂/m)` while it
//! brakes: m̂ the fitted payload, m the model's mass), and an inner loop
//! `u = force_gain·(demand − F̂)` tracks it on a chamber model's force estimate; while the
//! model says the carriage sticks, the demand ramps to breakaway. The valve near field above
//! takes over after `force_patience` without a hold, and at control periods above
//! [`FORCE_MAX_TS`].
//!
//! Both backends run this one law, [`fuzzy_runtime::law::DriveLaw`]: `backend = "fixed"` on
//! the runtime's [`fuzzy_runtime::law::FixedParts`] with [`crate::back::FixedEngine`], i.e.
//! the firmware's own arithmetic (`I16F16`), `backend = "f64"` on f64 twins of those parts
//! with the f64 interpreter. Every key has a tuned default, so `kind = "hybrid"` alone is the best controller.

pub mod firmware;
mod fixed;
mod float;
mod force;
pub mod model;
pub mod size;

use crate::back::{FixedEngine, GenOptions};
use crate::diag::{RenderOptions, SourceFile, render_text};
use crate::front::{self, FrontOptions};
use crate::interp::{Engine, EngineOptions};
use crate::ir::FunctionBlock;
use crate::sim::{
    Card, ControlInput, Controller, ControllerConfig, ControllerRegistry, ScenarioError,
    parse_table,
};
use fuzzy_runtime::law::RegulatorField;
use serde::Deserialize;
use std::path::Path;

/// The default regulator, `rules/drive.fcl`, built in so `kind = "hybrid"` needs no file.
pub const DRIVE_FCL: &str = include_str!("../../../rules/drive.fcl");

/// Registers the `fuzzy` and `hybrid` kinds.
pub fn register(registry: &mut ControllerRegistry) {
    registry.register("fuzzy", |cfg| build(cfg, Mode::Fuzzy));
    registry.register("hybrid", |cfg| build(cfg, Mode::Hybrid));
}

/// A registry with every controller kind: `open_loop`, `pid`, `fuzzy`, `hybrid`.
pub fn registry() -> ControllerRegistry {
    let mut r = ControllerRegistry::default();
    register(&mut r);
    r
}

/// Which arithmetic runs the controller.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
pub enum Backend {
    /// The f64 interpreter.
    #[default]
    #[serde(rename = "f64")]
    F64,
    /// The firmware's fixed-point computation (`I16F16`), bit-exact with generated code.
    #[serde(rename = "fixed")]
    Fixed,
}

/// Fuzzy alone, or PID far from the set point and fuzzy near it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// `kind = "fuzzy"`.
    Fuzzy,
    /// `kind = "hybrid"`.
    Hybrid,
}

/// The keys of `[controller] kind = "fuzzy" | "hybrid"`, with their tuned defaults.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DriveParams {
    /// FCL file of the regulator (relative to the scenario file); `None`: the built-in
    /// `rules/drive.fcl`. Its first input is the error, the second the rate, its first output
    /// the valve command, all normalised.
    pub file: Option<String>,
    /// Arithmetic.
    pub backend: Backend,
    /// Error magnitude above which the hybrid uses the far field (braking curve), m.
    pub threshold: f64,
    /// Error at full scale of the `error` input, m.
    pub e_scale: f64,
    /// Rate at full scale of the `derror` input, m/s.
    pub de_scale: f64,
    /// Command per unit of the block's output.
    pub u_scale: f64,
    /// The rate is the error difference over this many periods (a noise filter).
    pub rate_window: u32,
    /// Far field: top speed of the braking curve, m/s.
    pub v_max: f64,
    /// Far field: deceleration of the braking curve `v_ref = √(2·a_brake·|e|)`, m/s² (the
    /// highest one, with the payload adaptation).
    pub a_brake: f64,
    /// Far field: slope of the braking curve's linear part near the target, 1/s.
    pub k_pos: f64,
    /// Far field: payload adaptation, `a_brake` is lowered to `brake_ratio` × the peak
    /// acceleration measured since the move began (0: off), but not below `a_min`.
    pub brake_ratio: f64,
    /// Far field: the lowest adapted braking deceleration, m/s².
    pub a_min: f64,
    /// Far field: the payload adaptation also restarts while the speed estimate is below this
    /// (m/s; 0: only on leaving the near field), so a carriage that stalled short of the
    /// threshold re-learns the peak from its slow re-approach instead of re-using the fast
    /// move's, and does not come in too fast.
    pub restart_speed: f64,
    /// Far field: velocity-loop proportional gain, command per m/s.
    #[serde(rename = "Kv")]
    pub kv: f64,
    /// Far field: velocity-loop integral gain, command per m (of integrated speed error).
    #[serde(rename = "Kiv")]
    pub kiv: f64,
    /// Fraction of the transfer offset removed per period after a switch to fuzzy.
    pub decay: f64,
    /// Near field: integral gain on the averaged error, 1/(m s).
    #[serde(rename = "Ki")]
    pub ki: f64,
    /// Near field: bound of the integral term (command).
    pub i_lim: f64,
    /// Near field: the averaged error is a first-order average over this many periods...
    pub avg_window: u32,
    /// The defaults are tuned for a measurement averaged over 8 samples (the bar's `n_avg`).
    /// Given a raw noisy sensor (`n_avg = 1`, `noise_sd > 0`) the controller averages the
    /// last `sensor_window` samples itself, exactly as the plant's filter would (1: off).
    pub sensor_window: u32,
    /// ...that snaps to the measurement when they differ by more than this, m.
    pub snap: f64,
    /// Near field: inside ±hold (m, averaged error) the valve is closed and stiction holds.
    pub hold: f64,
    /// Near field: the hold ends when the averaged error leaves ±release, m (≥ hold).
    pub release: f64,
    /// Hybrid near field: the hold is only entered while the speed estimate is within
    /// ±hold_speed (m/s), so an average lagging a slowly moving carriage does not close the
    /// valve as it passes the target.
    pub hold_speed: f64,
    /// Near field: for this many periods after the hold releases, a regulator command that
    /// pushes away from the target is dropped (the carriage moved with the valve closed, so it
    /// rests at breakaway that way; 0: off).
    pub release_guard: u16,
    /// Amplitude of the dead-zone inverse added to the command.
    pub dz_comp: f64,
    /// Command over which the dead-zone inverse ramps to its full amplitude.
    pub dz_eps: f64,
    /// Scale the regulator's output by the pneumatic stiffness at mid stroke over that at the
    /// measured position (from the plant's bore, stroke and dead volumes), so the loop gain
    /// does not grow near the end stops where one chamber is small.
    pub gain_schedule: bool,
    /// The gain schedule scales only the part of the regulator's command beyond this (command
    /// units); smaller commands pass unscaled. Scaled whole, the small commands that move the
    /// carriage the last millimetre would fall into the valve's dead band near the end stops,
    /// and with a quiet sensor (no noise to chatter them out) the carriage would stop 1–1.6 mm
    /// off.
    pub schedule_floor: f64,
    /// Far field: the velocity loop's error is scaled by (stiffness at mid stroke / stiffness
    /// at x̄) to this power (0: off). Near an end stop the small chamber makes the air spring
    /// up to 3× stiffer; without this a light carriage (0.5–1 kg) starting there, or a slower
    /// control period (2 ms), excites the air spring and oscillates into the stop.
    pub far_schedule: f64,
    /// Speed observer: process noise on the rate of the acceleration (m²/s⁵; 0: no observer,
    /// the speed is the difference of x̄ over `rate_window`).
    pub obs_q: f64,
    /// Speed observer: the nominal payload of its model, kg.
    pub obs_mass: f64,
    /// Force near field: the payload its motion model assumes until a move's fit has one
    /// (kg). Light on purpose: a motion model heavier than the carriage lags it and the force
    /// loop limit-cycles, one lighter leads it, which only damps more.
    pub force_mass: f64,
    /// Speed observer: use its speed for the near field's rate and the hold decision too.
    pub obs_near: bool,
    /// Far field: feedback of the observer's acceleration, command per m/s².
    #[serde(rename = "Ka")]
    pub ka: f64,
    /// Output samples of integral defuzzifiers for `backend = "fixed"` (`None`: the file's
    /// `OPTION RESOLUTION`, else the code generator's default).
    pub resolution: Option<u32>,
    /// Hybrid near field: `"force"` (the regulator's output is a force demand, tracked with a
    /// model of the chambers; see `force.rs`; at control periods up to [`FORCE_MAX_TS`], the
    /// valve near field beyond, and without the speed observer, `obs_q = 0`) or `"valve"` (the
    /// regulator's output is the valve command, with the hold band and the gain schedule).
    pub near: NearMode,
    /// Force near field: error at full scale of the regulator's `error` input, m.
    pub force_e_scale: f64,
    /// Force near field: speed at full scale of the regulator's `derror` input, m/s.
    pub force_de_scale: f64,
    /// Force near field: force demand per unit of the regulator's output, N, for a payload up
    /// to the model's mass `m` (a heavier fitted payload `m̂` raises it by `√(m̂/m)` while the
    /// regulator brakes).
    pub f_scale: f64,
    /// Force near field: valve command per newton of force error (the inner force loop), at a
    /// 1 ms control period (scaled by 1 ms / `Ts`).
    pub force_gain: f64,
    /// Force near field: rate at which the force demand rises while the carriage sticks, N/s.
    pub force_rate: f64,
    /// Force near field: inside ±this averaged error a sticking carriage is held, m.
    pub force_hold: f64,
    /// Force near field: in the hold the force is brought within ±this (N, well inside static
    /// friction) before the valve closes; a carriage left at breakaway force hopped 2 mm when
    /// the trapped air's drift broke it away.
    pub hold_force: f64,
    /// Force near field: the largest valve command (magnitude) of that adjustment, so the hold
    /// is entered without a full-scale jolt.
    pub hold_u: f64,
    /// Force near field: a carriage stuck for `force_stall` within half way from `force_hold`
    /// to this (the stall band) is held too, and a hold ends once the averaged error leaves
    /// ±this and the carriage has moved by the stall band from where it was held, or was held
    /// beyond half way from the stall band to this, m.
    pub force_release: f64,
    /// Force near field: how long a carriage sticks inside ±`force_release` before it is
    /// held, s.
    pub force_stall: f64,
    /// The controller's model of the drive ([`model::DriveModel`]): a file name relative to the
    /// scenario, or an inline table; read by [`model::DriveModel::of_controller`].
    pub model: Option<toml::Value>,
    /// Motion model: correction of the position by the measurement residual (fraction per
    /// period).
    pub motion_lx: f64,
    /// Motion model: correction of the speed by the measurement residual, 1/s.
    pub motion_lv: f64,
    /// Payload estimate: fitted over this many periods from the start of each move.
    pub mass_window: u32,
    /// Payload estimate: bounds, kg.
    pub mass_min: f64,
    /// Payload estimate: upper bound, kg.
    pub mass_max: f64,
    /// Load estimate (a constant external force, fitted with the payload): the part within
    /// ±this is taken for the friction model's error and dropped, N.
    pub load_band: f64,
    /// Force near field: if it has not brought the carriage to rest (a hold) within this many
    /// seconds in the near field (not counting the time the carriage spends creeping in
    /// within the stall band, where the stall's hold comes), the valve near field takes over
    /// until the next move (the next target, or leaving the near field). A drive that differs
    /// from the controller's model (other chamber thermodynamics, friction with presliding, an
    /// unknown load) can leave the force law chattering millimetres off.
    pub force_patience: f64,
    /// Force near field: the motion model's speed is checked against the speed observer's
    /// in the far field, above this observed speed (m/s: the observer's noise is a few per
    /// cent of it there).
    pub trust_speed: f64,
    /// Force near field: a move whose motion model's speed was off the observer's by more
    /// than this share of it (on average over the last `fuzzy_runtime::force::TRUST_PERIODS`
    /// checked periods after the payload fit) has the valve near field instead: the chamber model is wrong on this drive, and
    /// the force law would brake on the wrong speed (0: the model is always trusted).
    pub trust_ratio: f64,
    /// The valve near field's integral gain, 1/(m s), where it is the force near field's
    /// fallback (the speed check's moves, `force_patience`'s, the supervisor's recovery): on a
    /// drive unlike the model a load or a wider dead zone would leave the carriage creeping
    /// millimetres short for a second. `Ki` stays the gain where the valve near field is the
    /// near field (`near = "valve"`, `kind = "fuzzy"`).
    pub fallback_ki: f64,
    /// Reference shaping: a move whose target is at most this far (m) from where it starts
    /// is led by a shaped reference the near field tracks (0: off). The reference's speed and
    /// acceleration are what the heaviest payload follows, so the regulator never sees a step
    /// it would answer with more force than the remaining millimetres can brake.
    pub shape_max: f64,
    /// Shaped reference: speed per m of distance to the target, 1/s.
    pub shape_gain: f64,
    /// Shaped reference: top speed, m/s.
    pub shape_speed: f64,
    /// Shaped reference: largest acceleration, m/s².
    pub shape_accel: f64,
    /// Shaped reference: it snaps to the target within this, m.
    pub shape_snap: f64,
    /// Shaped reference: its largest lead on the carriage, m.
    pub shape_lead: f64,
    /// Shaped reference: its largest lead on the carriage, m.
    pub shape_gap: f64,
    /// Shaped reference: the carriage has broken away once this far from its start, m.
    pub shape_breakaway: f64,
    /// A new target behind a carriage running faster than `reversal_speed` is taken in two
    /// moves: the carriage is held where the braking stops it for this long (s; 0: off), so
    /// the force law brings down the chambers' pressure difference the braking built, then
    /// it goes to the target from rest.
    pub reversal_pause: f64,
    /// Above this speed (m/s) away from a new target the carriage reverses
    /// (`reversal_pause`).
    pub reversal_speed: f64,
}

/// `reversal_pause` in whole control periods (0 keeps it off).
pub(crate) fn pause_periods(p: &DriveParams, ts: f64) -> u32 {
    // Non-negative and finite by `validate`; at least one period when on.
    let n = (p.reversal_pause / ts).round();
    if p.reversal_pause > 0.0 {
        (n.max(1.0).min(f64::from(u32::MAX))) as u32
    } else {
        0
    }
}

/// The hybrid's near field.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NearMode {
    /// A force demand tracked with a chamber model.
    #[default]
    Force,
    /// The valve command.
    Valve,
}

impl Default for DriveParams {
    fn default() -> Self {
        Self {
            file: None,
            backend: Backend::F64,
            threshold: 0.015,
            e_scale: 0.030,
            de_scale: 0.16,
            u_scale: 0.2,
            rate_window: 8,
            v_max: 4.0,
            a_brake: 30.0,
            k_pos: 100.0,
            brake_ratio: 0.5,
            a_min: 5.0,
            restart_speed: 0.05,
            kv: 0.35,
            kiv: 0.0,
            decay: 0.1,
            ki: 0.0,
            i_lim: 0.05,
            avg_window: 32,
            sensor_window: 8,
            snap: 0.001,
            hold: 0.0003,
            release: 0.0008,
            hold_speed: 0.06,
            release_guard: 30,
            dz_comp: 0.039,
            dz_eps: 0.002,
            gain_schedule: true,
            schedule_floor: 0.01,
            far_schedule: 0.4,
            obs_q: 1500.0,
            obs_mass: 2.5,
            force_mass: 1.0,
            obs_near: true,
            ka: 0.004,
            resolution: None,
            near: NearMode::Force,
            force_e_scale: 0.021875,
            force_de_scale: 0.875,
            f_scale: 350.0,
            force_gain: 0.06,
            force_rate: 15000.0,
            force_hold: 0.00025,
            hold_force: 12.0,
            hold_u: 0.25,
            force_release: 0.0006,
            force_stall: 0.15,
            model: None,
            motion_lx: 0.1,
            motion_lv: 10.0,
            mass_window: 150,
            mass_min: 0.5,
            mass_max: 10.0,
            load_band: 4.0,
            force_patience: 0.4,
            trust_speed: 0.4,
            trust_ratio: 0.15,
            fallback_ki: 2.0,
            shape_max: 0.04,
            shape_gain: 20.0,
            shape_speed: 0.2,
            shape_accel: 4.0,
            shape_snap: 5e-5,
            shape_lead: 0.001,
            shape_gap: 0.003,
            shape_breakaway: 0.0005,
            reversal_pause: 0.08,
            reversal_speed: 0.1,
        }
    }
}

/// Keys only the hybrid reads.
const HYBRID_KEYS: [&str; 48] = [
    "reversal_pause",
    "reversal_speed",
    "shape_gap",
    "shape_breakaway",
    "shape_lead",
    "shape_max",
    "shape_gain",
    "shape_speed",
    "shape_accel",
    "shape_snap",
    "force_release",
    "force_stall",
    "force_mass",
    "hold_force",
    "hold_u",
    "load_band",
    "force_patience",
    "trust_speed",
    "trust_ratio",
    "fallback_ki",
    "near",
    "force_e_scale",
    "force_de_scale",
    "f_scale",
    "force_gain",
    "force_rate",
    "force_hold",
    "motion_lx",
    "motion_lv",
    "mass_window",
    "mass_min",
    "mass_max",
    "threshold",
    "v_max",
    "a_brake",
    "k_pos",
    "brake_ratio",
    "a_min",
    "restart_speed",
    "Kv",
    "Kiv",
    "decay",
    "hold_speed",
    "obs_q",
    "obs_mass",
    "obs_near",
    "Ka",
    "far_schedule",
];

impl DriveParams {
    /// The regulator's input scales (error at full scale, m; rate at full scale, m/s) in the
    /// field the law chose ([`DriveLaw::regulator_field`](fuzzy_runtime::law::DriveLaw)).
    pub fn regulator_scales(&self, field: RegulatorField) -> [f64; 2] {
        match field {
            RegulatorField::Valve => [self.e_scale, self.de_scale],
            RegulatorField::Force => [self.force_e_scale, self.force_de_scale],
        }
    }

    fn validate(&self, mode: Mode, table: &toml::Table) -> Result<(), ScenarioError> {
        let s = "controller";
        // The generator's own check, here so that the error names this key, not the FCL file.
        if let Some(r) = self.resolution
            && let Err(reason) = crate::back::fixed::check_resolution(r)
        {
            return Err(ScenarioError::invalid(
                s,
                "resolution",
                f64::from(r),
                reason,
            ));
        }
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ScenarioError::invalid(
                    s,
                    key,
                    v,
                    "must be finite and > 0".into(),
                ))
            }
        };
        let nonneg = |key: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(ScenarioError::invalid(
                    s,
                    key,
                    v,
                    "must be finite and >= 0".into(),
                ))
            }
        };
        nonneg("threshold", self.threshold)?;
        pos("e_scale", self.e_scale)?;
        pos("de_scale", self.de_scale)?;
        nonneg("u_scale", self.u_scale)?;
        pos("v_max", self.v_max)?;
        pos("a_brake", self.a_brake)?;
        pos("k_pos", self.k_pos)?;
        nonneg("brake_ratio", self.brake_ratio)?;
        pos("a_min", self.a_min)?;
        nonneg("restart_speed", self.restart_speed)?;
        nonneg("Kv", self.kv)?;
        if self.kv > 0.0 && self.kv < 1e-6 {
            // `Ka / Kv` and the loop's own terms overflow below it; 0 turns the loop off.
            return Err(ScenarioError::invalid(
                s,
                "Kv",
                self.kv,
                "must be 0 (no velocity loop) or >= 1e-6".into(),
            ));
        }
        nonneg("Kiv", self.kiv)?;
        nonneg("Ki", self.ki)?;
        nonneg("i_lim", self.i_lim)?;
        pos("snap", self.snap)?;
        nonneg("hold", self.hold)?;
        nonneg("release", self.release)?;
        pos("hold_speed", self.hold_speed)?;
        if self.release < self.hold {
            return Err(ScenarioError::invalid(
                s,
                "release",
                self.release,
                format!("must be >= hold ({})", self.hold),
            ));
        }
        nonneg("dz_comp", self.dz_comp)?;
        nonneg("schedule_floor", self.schedule_floor)?;
        nonneg("obs_q", self.obs_q)?;
        pos("obs_mass", self.obs_mass)?;
        nonneg("Ka", self.ka)?;
        if !(0.0..=2.0).contains(&self.far_schedule) {
            return Err(ScenarioError::invalid(
                s,
                "far_schedule",
                self.far_schedule,
                "must lie in [0, 2] (an exponent; 0 turns the schedule off)".into(),
            ));
        }
        if self.ka > 0.0 && self.kv == 0.0 {
            return Err(ScenarioError::invalid(
                s,
                "Ka",
                self.ka,
                "needs Kv > 0 (it acts through the velocity loop)".into(),
            ));
        }
        pos("dz_eps", self.dz_eps)?;
        pos("force_e_scale", self.force_e_scale)?;
        pos("force_de_scale", self.force_de_scale)?;
        nonneg("f_scale", self.f_scale)?;
        pos("force_gain", self.force_gain)?;
        nonneg("force_rate", self.force_rate)?;
        nonneg("force_hold", self.force_hold)?;
        nonneg("hold_force", self.hold_force)?;
        if !(self.hold_u > 0.0 && self.hold_u <= 1.0) {
            return Err(ScenarioError::invalid(
                s,
                "hold_u",
                self.hold_u,
                "must lie in (0, 1]".into(),
            ));
        }
        nonneg("force_release", self.force_release)?;
        pos("force_stall", self.force_stall)?;
        if !(0.0..=1.0).contains(&self.motion_lx) {
            return Err(ScenarioError::invalid(
                s,
                "motion_lx",
                self.motion_lx,
                "must lie in [0, 1]".into(),
            ));
        }
        nonneg("motion_lv", self.motion_lv)?;
        nonneg("load_band", self.load_band)?;
        nonneg("force_patience", self.force_patience)?;
        pos("trust_speed", self.trust_speed)?;
        nonneg("trust_ratio", self.trust_ratio)?;
        nonneg("fallback_ki", self.fallback_ki)?;
        nonneg("shape_max", self.shape_max)?;
        pos("shape_gain", self.shape_gain)?;
        pos("shape_speed", self.shape_speed)?;
        pos("shape_accel", self.shape_accel)?;
        pos("shape_gap", self.shape_gap)?;
        nonneg("shape_snap", self.shape_snap)?;
        nonneg("shape_lead", self.shape_lead)?;
        nonneg("shape_breakaway", self.shape_breakaway)?;
        nonneg("reversal_pause", self.reversal_pause)?;
        pos("reversal_speed", self.reversal_speed)?;
        pos("mass_min", self.mass_min)?;
        if !(self.mass_max.is_finite() && self.mass_max >= self.mass_min) {
            return Err(ScenarioError::invalid(
                s,
                "mass_max",
                self.mass_max,
                format!("must be finite and >= mass_min ({})", self.mass_min),
            ));
        }
        if !(self.force_mass >= self.mass_min && self.force_mass <= self.mass_max) {
            return Err(ScenarioError::invalid(
                s,
                "force_mass",
                self.force_mass,
                format!(
                    "must lie in [mass_min, mass_max] = [{}, {}]",
                    self.mass_min, self.mass_max
                ),
            ));
        }
        if !(self.obs_mass >= self.mass_min && self.obs_mass <= self.mass_max) {
            return Err(ScenarioError::invalid(
                s,
                "obs_mass",
                self.obs_mass,
                format!(
                    "must lie in [mass_min, mass_max] = [{}, {}]",
                    self.mass_min, self.mass_max
                ),
            ));
        }
        // Without the observer the hybrid has no force near field: an error if asked for by
        // name, else (a scenario from before `near`) the valve near field.
        if mode == Mode::Hybrid
            && table.contains_key("near")
            && self.near == NearMode::Force
            && self.obs_q == 0.0
        {
            return Err(ScenarioError::invalid(
                s,
                "obs_q",
                0.0,
                "near = \"force\" needs the speed observer (obs_q > 0)".into(),
            ));
        }
        if !(self.decay > 0.0 && self.decay <= 1.0) {
            return Err(ScenarioError::invalid(
                s,
                "decay",
                self.decay,
                "must lie in (0, 1]".into(),
            ));
        }
        for (key, v) in [
            ("rate_window", self.rate_window),
            ("avg_window", self.avg_window),
            ("sensor_window", self.sensor_window),
            ("mass_window", self.mass_window),
        ] {
            if v == 0 || v > 1000 {
                return Err(ScenarioError::invalid(
                    s,
                    key,
                    f64::from(v),
                    "must lie in 1..=1000 periods".into(),
                ));
            }
        }
        if mode == Mode::Fuzzy
            && let Some(k) = HYBRID_KEYS.iter().find(|k| table.contains_key(**k))
        {
            return Err(ScenarioError::section(
                s,
                &format!("`{k}` only applies to kind = \"hybrid\""),
            ));
        }
        Ok(())
    }
}

impl DriveParams {
    /// The keys of a `[controller]` table (an old friction key gets an error naming the model
    /// key that replaced it).
    pub fn of_table(table: &toml::Table) -> Result<Self, ScenarioError> {
        if let Some(e) = model::renamed_key_error(table) {
            return Err(e);
        }
        parse_table(table, "controller")
    }

    /// The defaults for the controller's drive model: today's defaults with every key that is
    /// a property of the drive scaled by the model's ratio to the nominal model (the
    /// similarity rule, [`size`]; on the nominal model these are [`DriveParams::default`]
    /// exactly).
    pub fn for_model(model: &crate::sim::PlantParams) -> Self {
        let mut p = Self::default();
        size::scale(&mut p, &size::Ratios::of(model), |_| true);
        p
    }

    /// The keys of a `[controller]` table over the defaults for `model`
    /// ([`DriveParams::for_model`]): a key the table gives is used as given.
    pub fn of_model(
        table: &toml::Table,
        model: &crate::sim::PlantParams,
    ) -> Result<Self, ScenarioError> {
        let mut p = Self::of_table(table)?;
        size::scale(&mut p, &size::Ratios::of(model), |key| {
            !table.contains_key(key)
        });
        Ok(p)
    }
}

fn build(cfg: &ControllerConfig<'_>, mode: Mode) -> Result<Box<dyn Controller>, ScenarioError> {
    let model = model::DriveModel::of_controller(cfg.table, cfg.base_dir)?;
    let params = DriveParams::of_model(cfg.table, model.params())?;
    params.validate(mode, cfg.table)?;
    let (source, block) = load_block(params.file.as_deref(), cfg.base_dir)?;
    let window = sensor_window(&params, &model, cfg.card);
    let plant = controller_plant(&params, &model, cfg.card);
    let chambers = cfg.initial.map(|p| p.unwrap_or(plant.p_atm));
    if mode == Mode::Hybrid && params.obs_q > 0.0 {
        ObserverDesign::new(&params, &plant).check(&plant)?;
    }
    let law: Box<dyn Controller> = match params.backend {
        Backend::F64 => Box::new(float::Law::new(
            &params, mode, &plant, chambers, &source, &block,
        )?),
        Backend::Fixed => Box::new(fixed::Law::new(
            &params, mode, &plant, chambers, &source, &block,
        )?),
    };
    Ok(match window {
        Some(n) => Box::new(Averaged {
            law,
            window: std::collections::VecDeque::with_capacity(n),
            n,
        }),
        None => law,
    })
}

/// A card without a sensor filter, on a sensor the model says is noisy, gets the moving
/// average the defaults were tuned behind (`Some(n)`).
fn sensor_window(p: &DriveParams, model: &model::DriveModel, card: Card) -> Option<usize> {
    (card.n_avg == 1 && model.params().noise_sd > 0.0 && p.sensor_window > 1)
        .then_some(p.sensor_window as usize)
}

/// The drive as the controller knows it: its model, at the card's period and behind the
/// card's filter (or its own moving average when it adds one), so the observers are built for
/// the filtered measurement.
pub(crate) fn controller_plant(
    p: &DriveParams,
    model: &model::DriveModel,
    card: Card,
) -> crate::sim::PlantParams {
    let n_avg = sensor_window(p, model, card).unwrap_or(card.n_avg);
    model.for_card(card.ts, n_avg)
}

/// A controller behind a moving average of the measurement over the last `n` samples: the
/// plant's sensor filter (`sim::sensor`) in front of the law, the same operations in the same
/// order (the first sample fills the window; the sum afresh, over `n`).
struct Averaged {
    law: Box<dyn Controller>,
    window: std::collections::VecDeque<f64>,
    n: usize,
}

impl Controller for Averaged {
    fn step(&mut self, input: &ControlInput) -> f64 {
        if self.window.is_empty() {
            self.window
                .extend(std::iter::repeat_n(input.x_meas, self.n));
        } else {
            self.window.pop_front();
            self.window.push_back(input.x_meas);
        }
        let x_meas = self.window.iter().sum::<f64>() / self.n as f64;
        self.law.step(&ControlInput { x_meas, ..*input })
    }

    fn regulator_inputs(&self) -> Option<[f64; 2]> {
        self.law.regulator_inputs()
    }

    fn regulator_scales(&self) -> Option<[f64; 2]> {
        self.law.regulator_scales()
    }
}

fn fcl_error(source: &SourceFile, d: &[crate::diag::Diagnostic]) -> ScenarioError {
    ScenarioError::section(
        "controller",
        &format!(
            "file `{}`:\n{}",
            source.name,
            render_text(source, d, &RenderOptions::default()).trim_end()
        ),
    )
}

/// Reads and checks a regulator (`None`: the built-in `rules/drive.fcl`, else `file` relative
/// to `base_dir`); the first block must have two inputs and an output.
pub fn load_block(
    file: Option<&str>,
    base_dir: &Path,
) -> Result<(SourceFile, FunctionBlock), ScenarioError> {
    let source = match file {
        None => SourceFile::new("rules/drive.fcl (built in)", DRIVE_FCL),
        Some(f) => {
            let path = base_dir.join(f);
            let bytes = crate::diag::read_source(&path).map_err(|source| ScenarioError::Key {
                section: "controller".into(),
                key: "file".into(),
                message: format!("cannot read `{}`: {source}", path.display()),
            })?;
            let decoded = crate::diag::decode(path.display().to_string(), &bytes);
            if let Some(d) = decoded.error {
                return Err(fcl_error(&decoded.source, &[d]));
            }
            decoded.source
        }
    };
    let checked =
        front::compile(&source, &FrontOptions::default()).map_err(|d| fcl_error(&source, &d))?;
    let Some(block) = checked.module.blocks.into_iter().next() else {
        return Err(ScenarioError::section(
            "controller",
            &format!("file `{}` holds no FUNCTION_BLOCK", source.name),
        ));
    };
    let n_in = block.inputs().count();
    let n_out = block.outputs().count();
    if n_in != 2 || n_out < 1 {
        return Err(ScenarioError::section(
            "controller",
            &format!(
                "file `{}`: block `{}` needs 2 inputs (error, rate) and an output, found {n_in} and {n_out}",
                source.name, block.name
            ),
        ));
    }
    Ok((source, block))
}

/// Builds the f64 engine of a block (the `plot` and `backend = "f64"` path).
pub(crate) fn f64_engine(
    source: &SourceFile,
    block: &FunctionBlock,
) -> Result<Engine, ScenarioError> {
    Engine::new(
        block,
        &EngineOptions {
            semantics: regulator_semantics(source),
            resolution: None,
        },
    )
    .map_err(|errs| {
        let spans = block_spans(source);
        let d: Vec<_> = errs
            .iter()
            .map(|e| e.to_diagnostic(spans.as_ref()))
            .collect();
        fcl_error(source, &d)
    })
}

pub(crate) fn fixed_engine(
    source: &SourceFile,
    block: &FunctionBlock,
    resolution: Option<u32>,
) -> Result<FixedEngine, ScenarioError> {
    let options = GenOptions {
        resolution,
        semantics: Some(regulator_semantics(source)),
        ..GenOptions::default()
    };
    FixedEngine::new(block, &options).map_err(|unplaced| {
        let spans = block_spans(source);
        let placed = FixedEngine::with_spans(block, spans.as_ref(), &options).err();
        fcl_error(source, &placed.unwrap_or(unplaced))
    })
}

/// The profile the regulator is read under: its dialect's, as `fuzzyc eval` reads the file, so
/// the drive evaluates it as every other command does. [`load_block`] has checked the file.
fn regulator_semantics(source: &SourceFile) -> crate::ir::Semantics {
    front::compile(source, &FrontOptions::default())
        .map_or(crate::ir::Semantics::Iec, |c| c.module.dialect.into())
}

/// The spans of the first block of `source` (the one [`load_block`] returns), to place an
/// engine's errors on what the file wrote. Only the error paths call it: it reads the file
/// again rather than carrying the spans through every controller.
fn block_spans(source: &SourceFile) -> Option<crate::ir::SpanTable> {
    let checked = front::compile(source, &FrontOptions::default()).ok()?;
    checked.module.spans.into_iter().next()
}

/// Gain schedule on the chamber volumes: k(x) ∝ 1/V1 + 1/V2, gain = k(L/2)/k(x) ≤ 1.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Schedule {
    on: bool,
    far_power: f64,
    a: f64,
    l: f64,
    v01: f64,
    v02: f64,
    k_mid: f64,
}

impl Schedule {
    pub(crate) fn new(p: &DriveParams, plant: &crate::sim::PlantParams) -> Self {
        let a = std::f64::consts::PI * plant.d * plant.d / 4.0;
        let mut s = Self {
            on: p.gain_schedule,
            far_power: p.far_schedule,
            a,
            l: plant.l,
            v01: plant.v01,
            v02: plant.v02,
            k_mid: 0.0,
        };
        s.k_mid = s.stiffness(plant.l / 2.0);
        s
    }

    fn stiffness(&self, x: f64) -> f64 {
        let x = x.clamp(0.0, self.l);
        1.0 / (self.v01 + self.a * x) + 1.0 / (self.v02 + self.a * (self.l - x))
    }

    /// The far field's velocity-loop scale (`far_schedule`), independent of `gain_schedule`.
    pub(crate) fn far_gain(&self, x: f64) -> f64 {
        if self.far_power > 0.0 {
            (self.k_mid / self.stiffness(x))
                .min(1.0)
                .powf(self.far_power)
        } else {
            1.0
        }
    }

    /// The regulator's gain at `x` (`gain_schedule`), applied beyond `schedule_floor` only
    /// (`fuzzy_runtime::drive::scheduled`).
    pub(crate) fn gain(&self, x: f64) -> f64 {
        if self.on {
            (self.k_mid / self.stiffness(x)).min(1.0)
        } else {
            1.0
        }
    }
}

/// `force_patience` in control periods.
pub(crate) fn patience_periods(p: &DriveParams, plant: &crate::sim::PlantParams) -> u32 {
    (p.force_patience / plant.ts)
        .round()
        .clamp(0.0, f64::from(u32::MAX)) as u32
}

/// The longest control period the force near field runs at, s: its chamber model and inner
/// force loop run at the control rate, and at 3 ms (with the 8-sample filter's 10 ms of lag)
/// heavy carriages overshoot by centimetres. Slower cards get the valve near field.
pub const FORCE_MAX_TS: f64 = 2e-3;

/// A change of the reference (`e + x̄`) beyond this is a new target: the supervisor starts a
/// new watch, m. Above the rounding of `e + x̄` in `I16F16`.
pub(crate) const NEW_TARGET: f64 = 1e-4;

/// The supervisor: a move has been near its target once inside ±this (the bar's ±2 mm), m.
pub(crate) const NEAR_BAND: f64 = 2e-3;

/// The supervisor: a filtered position within this of an end stop is at the stop, m.
pub(crate) const STOP_BAND: f64 = 2e-3;

/// The force near field's constants, when the hybrid uses it (`near = "force"` and
/// `Ts ≤ FORCE_MAX_TS`).
pub(crate) fn force_params(
    p: &DriveParams,
    mode: Mode,
    plant: &crate::sim::PlantParams,
    chambers: [f64; 2],
    design: &ObserverDesign,
) -> Option<force::ForceParams> {
    let fast_enough = plant.ts <= FORCE_MAX_TS * (1.0 + 1e-9);
    (mode == Mode::Hybrid && p.near == NearMode::Force && p.obs_q > 0.0 && fast_enough).then(|| {
        let load_max = size::load_max(&size::Ratios::of(plant));
        force::ForceParams {
            p_start: chambers,
            f_scale: p.f_scale,
            inv_model_mass: 1.0 / plant.m,
            // The gain is per newton at a 1 ms period: the force moves b·u·Ts per period.
            force_gain: p.force_gain * 1e-3 / plant.ts,
            force_rate: p.force_rate,
            f_static: plant.f_s,
            f_coulomb: plant.f_c,
            v_stribeck: plant.v_s,
            b_viscous: plant.b_v,
            l_x: p.motion_lx,
            l_v: p.motion_lv,
            mass: p.force_mass,
            mass_min: p.mass_min,
            mass_max: p.mass_max,
            mass_window: p.mass_window,
            load_band: p.load_band,
            load_max,
            load: plant.f_load.clamp(-load_max, load_max),
            hold: p.force_hold,
            hold_force: p.hold_force,
            hold_u: p.hold_u,
            release: p.force_release.max(p.force_hold),
            // Halfway between the hold band and the release: a stalled carriage is held with
            // the noise of its average still inside the release band.
            stall_band: 0.5 * (p.force_hold + p.force_release.max(p.force_hold)),
            stall: (p.force_stall / plant.ts)
                .round()
                .clamp(1.0, f64::from(u32::MAX)) as u32,
            stick_speed: 1e-3,
            patience: patience_periods(p, plant),
            trust_speed: p.trust_speed,
            trust_ratio: p.trust_ratio,
            n_avg: plant.n_avg.max(1),
            lag: design.d,
            ts: plant.ts,
        }
    })
}

/// The drive linearised at mid stroke, as the speed observer's model and the similarity rule
/// ([`size`]) see it: `ȧ = (b·u − k_air·v − b_v·a)/m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LinearDrive {
    /// Flow gain: the rate of the pneumatic force per unit valve opening, N/s (choked flow
    /// from the supply into one chamber and from the other to exhaust, at the mean pressure).
    pub b: f64,
    /// The air spring at mid stroke, `k·p0·A²·(1/V1 + 1/V2)` with both chambers at the larger
    /// dead volume, N/m.
    pub k_air: f64,
}

impl LinearDrive {
    /// From the model's geometry, supply, gas law and valve (not its payload or friction).
    pub(crate) fn of(plant: &crate::sim::PlantParams) -> Self {
        use crate::sim::Thermo;
        let area = std::f64::consts::PI * plant.d * plant.d / 4.0;
        let vol = plant.v01.max(plant.v02) + area * plant.l / 2.0;
        let p0 = 0.5 * (plant.p_s + plant.p_atm);
        // The gas law's exponents of inflow and compression (`sim::plant`'s `rhs`).
        let (alpha_in, alpha_v) = match plant.thermo {
            Thermo::Energy => (plant.k, plant.k),
            Thermo::Polytropic => (plant.alpha_in, plant.alpha_v),
            Thermo::Isothermal => (1.0, 1.0),
        };
        // Choked flow per unit opening, supply into one chamber and the other to exhaust.
        let law = crate::sim::flow::FlowLaw::new(plant);
        let a_e = plant.k_conn * plant.a_valve;
        let mdot = |pu: f64| law.mass_flow(a_e, pu, plant.t_s, 0.0, plant.t_s);
        let dp = |pu: f64| alpha_in * plant.r_gas * plant.t_s * mdot(pu) / vol;
        let b = area * (dp(plant.p_s) + dp(p0));
        let k_air = alpha_v * p0 * area * area * 2.0 / vol;
        Self { b, k_air }
    }
}

/// The speed observer's constants: a steady-state Kalman filter on a linear model of the drive
/// at mid stroke, state `[x, v, a]` (position, speed, net acceleration), input the valve
/// command `u` (before the dead-zone inverse, i.e. the spool opening past the dead zone):
///
/// ```text
/// predict: x += T·v + T²/2·a;  v += T·a;  a += f_av·v + f_aa·a + g_u·u
///          (ȧ = (b·u − k_air·v − b_v·a)/m, the pneumatic force's rate: flow gain b, air spring
///          k_air = k·p0·A²·(1/V1 + 1/V2), viscous friction b_v, nominal payload m)
/// correct: r = x̄ − (x − d·v)  (the moving average lags the position by d = (n_avg − 1)/2·T)
///          [x, v, a] += [l_x, l_v, l_a]·r
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ObserverDesign {
    pub t: f64,
    pub t2h: f64,
    pub f_av: f64,
    pub f_aa: f64,
    pub g_u: f64,
    pub d: f64,
    pub l: [f64; 3],
}

impl ObserverDesign {
    /// An error naming the control period when the design is not finite (a period far from
    /// the drive's, e.g. `Ts = 1` meant as milliseconds, makes the Riccati iteration diverge),
    /// so no controller runs on NaN gains.
    pub(crate) fn check(&self, plant: &crate::sim::PlantParams) -> Result<(), ScenarioError> {
        let values = [
            self.f_av, self.f_aa, self.g_u, self.d, self.l[0], self.l[1], self.l[2],
        ];
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(ScenarioError::invalid(
                "plant",
                "Ts",
                plant.ts,
                "the hybrid's speed observer has no finite design at this control period \
                 (seconds; the drive is tuned for 1–3 ms)"
                    .into(),
            ))
        }
    }

    /// The model from the plant's geometry, supply and valve (the hardware the firmware is
    /// built for) and the nominal payload `obs_mass`; the gains from the sensor noise over the
    /// filter length and the process noise `obs_q` (m²/s⁵, on the acceleration's rate).
    pub(crate) fn new(p: &DriveParams, plant: &crate::sim::PlantParams) -> Self {
        let t = plant.ts;
        let LinearDrive { b, k_air } = LinearDrive::of(plant);
        let m = p.obs_mass;
        let f_av = -t * k_air / m;
        let f_aa = -t * plant.b_v / m;
        let g_u = t * b / m;
        let d = (plant.n_avg.max(1) as f64 - 1.0) / 2.0 * t;
        // Steady-state Kalman gain: iterate the Riccati recursion.
        let f = [
            [1.0, t, t * t / 2.0],
            [0.0, 1.0, t],
            [0.0, f_av, 1.0 + f_aa],
        ];
        let h = [1.0, -d, 0.0];
        let sd = plant.noise_sd.max(1e-5);
        let r = sd * sd / plant.n_avg.max(1) as f64;
        let q = p.obs_q * t;
        let mut pm = [[0.0; 3]; 3];
        pm[0][0] = 1e-6;
        pm[1][1] = 1.0;
        pm[2][2] = 1e4;
        let mut l = [0.0; 3];
        for _ in 0..20_000 {
            // Predict: P = F P Fᵀ + Q.
            let mut fp = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    fp[i][j] = (0..3).map(|k| f[i][k] * pm[k][j]).sum();
                }
            }
            let mut pp = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    pp[i][j] = (0..3).map(|k| fp[i][k] * f[j][k]).sum();
                }
            }
            pp[2][2] += q;
            // Correct: L = P Hᵀ / (H P Hᵀ + R), P = (I − L H) P.
            let ph: [f64; 3] = std::array::from_fn(|i| (0..3).map(|k| pp[i][k] * h[k]).sum());
            let s: f64 = (0..3).map(|k| h[k] * ph[k]).sum::<f64>() + r;
            for i in 0..3 {
                l[i] = ph[i] / s;
            }
            for i in 0..3 {
                for j in 0..3 {
                    pm[i][j] = pp[i][j] - l[i] * ph[j];
                }
            }
        }
        Self {
            t,
            t2h: t * t / 2.0,
            f_av,
            f_aa,
            g_u,
            d,
            l,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic sequence in [-1, 1) from `seed` (an LCG; no test dependency needed).
    pub(crate) fn sequence(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect()
    }

    /// The bar's plant: the default `[plant]` with 0.5 mm of sensor noise over an 8-sample filter.
    pub(crate) fn bar_plant() -> crate::sim::PlantParams {
        crate::sim::PlantParams {
            noise_sd: 0.5e-3,
            n_avg: 8,
            ..crate::sim::PlantParams::default()
        }
    }

    /// The trace records the regulator's inputs as the law computed them, with the scales of
    /// the field the law served: for the fuzzy kind the normalised error of the filtered
    /// measurement, for the hybrid the force near field's scales (its error, and a rate that
    /// is 0 while the motion model sticks) until it runs out of patience, then the valve near
    /// field's; the valve near field's throughout above 2 ms, where the force near field is
    /// not built.
    #[test]
    fn the_trace_holds_the_regulators_inputs() {
        use crate::sim::{self, RunOptions, Scenario};
        let p = DriveParams::default();
        let valve = p.regulator_scales(RegulatorField::Valve);
        let force = p.regulator_scales(RegulatorField::Force);
        assert_ne!(valve, force);
        // kind, backend, [plant] and [controller] lines, the scales in the order used.
        type Case<'a> = (&'a str, &'a str, &'a str, &'a str, &'a [[f64; 2]]);
        let cases: [Case<'_>; 6] = [
            ("fuzzy", "f64", "", "", &[valve]),
            ("fuzzy", "fixed", "", "", &[valve]),
            ("hybrid", "f64", "", "", &[force]),
            ("hybrid", "fixed", "Ts = 3e-3\n", "", &[valve]),
            ("hybrid", "f64", "Ts = 3e-3\n", "", &[valve]),
            // No patience: the valve near field takes over on entering the near field.
            (
                "hybrid",
                "fixed",
                "",
                "force_patience = 0.01\n",
                &[force, valve],
            ),
        ];
        for (kind, backend, plant, controller, want) in cases {
            let text = format!(
                "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\n{plant}[initial]\nx = 0.1\n[controller]\n\
                 kind = \"{kind}\"\nbackend = \"{backend}\"\n{controller}[reference]\nx_ref = 0.2\n\
                 [run]\nduration = 0.6\n"
            );
            let s = Scenario::from_toml(&text, "t", Path::new(".")).unwrap();
            let mut c = registry().build(&s).unwrap();
            let trace = sim::run(&s, &mut c, RunOptions::default()).unwrap();
            let mut used: Vec<[f64; 2]> = Vec::new();
            let mut at_rest = 0;
            for sample in &trace.samples {
                let [e, de] = sample.regulator.expect("a regulator's inputs");
                let scales = sample.regulator_scales.expect("the regulator's scales");
                if used.last() != Some(&scales) {
                    used.push(scales);
                }
                let expected = (sample.x_ref - sample.x_meas) / scales[0];
                assert!(
                    (e - expected).abs() < 1e-3,
                    "{kind} {backend}: {e} vs {expected}"
                );
                at_rest += usize::from(de == 0.0);
            }
            assert_eq!(used, want, "{kind} {backend} {plant}{controller}");
            if want == [force] {
                assert!(at_rest > 100, "{at_rest}");
            }
        }
    }

    /// The firmware example includes the constants `fuzzyc firmware` writes for the bar's
    /// scenario; the checked-in file must be what the tool writes now, so the example runs the
    /// simulated controller's arithmetic.
    #[test]
    fn firmware_example_has_the_tools_constants() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let scenario = crate::sim::Scenario::load(&dir.join("examples/drive/bar.toml")).unwrap();
        let written = firmware::constants(&scenario).unwrap();
        let checked_in =
            std::fs::read_to_string(dir.join("examples/firmware/drive_constants.rs")).unwrap();
        assert!(
            written == checked_in,
            "examples/firmware/drive_constants.rs is stale: run `fuzzyc firmware \
             examples/drive/bar.toml -o examples/firmware/drive_constants.rs`"
        );
        // And the observer in it is the design's for the defaults on the bar's plant.
        let k = ObserverDesign::new(&DriveParams::default(), &bar_plant());
        let gains = fixed::observer_gains(&k).unwrap();
        assert!(written.contains(&format!("l_v: I32F32::from_bits({})", gains.l_v.to_bits())));
    }
}
