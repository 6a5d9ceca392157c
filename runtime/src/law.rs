//! The hybrid drive law, once: the composition of the parts in [`crate::drive`],
//! [`crate::force`] and [`crate::pid`] into a controller, generic over its arithmetic.
//!
//! The law decides, each period, which field acts (far: a braking-curve speed reference and a
//! velocity loop; near: the regulator, on a force demand or on the valve command), when a move
//! starts, when the valve holds, how the command passes from one field to the other
//! (bumpless), and applies the valve's dead-zone inverse. The arithmetic of each part lives in
//! its [`Parts`]: [`FixedParts`] is the firmware's (saturating `I16F16`/`I32F32`, no float);
//! the simulator's f64 backend implements [`Parts`] with f64 twins of the same parts, so both
//! backends and the firmware run this one [`DriveLaw::step`].
//!
//! ```text
//! e, x ─► Δe over rate_window ─► rate ─┬─► regulator(e/e_scale, rate) ─► u_f (valve near field)
//!          observer(x, u) ─► v̂, â      │
//! far  (|e| > threshold): PI on (v_ref(e) − v̂ − Ka/Kv·â)·far_gain, through the switch
//! near (|e| ≤ threshold): force near field (regulator on e/force_e_scale, −v_model) or the
//!       valve near field (u_f + integral, hold band), through the switch; a move of at most
//!       shape_max tracks a shaped reference r (e → r − x, rate → w − v)
//! a new target behind a carriage faster than reversal_speed: e → (where it stops) − x for
//!       reversal_pause periods, then the target's e (a move from rest)
//! u ─► dead-zone inverse ─► valve
//! ```

use crate::drive::{
    BrakeAdapt, BrakingCurve, Motion, NearCommand, NearField, ObserverGains, SlowAverage,
    SpeedObserver, scheduled,
};
use crate::force::{ChamberConstants, ForceConstants, ForceField};
use crate::pid::{HybridSwitch, Pid, PidGains};
use fixed::types::{I16F16, I32F32};

/// The scalar operations of the law's own arithmetic: saturating in fixed point, plain in f64.
pub trait Scalar: Copy + PartialOrd + core::fmt::Debug {
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// `self + o`.
    fn add(self, o: Self) -> Self;
    /// `self − o`.
    fn sub(self, o: Self) -> Self;
    /// `self · o`.
    fn mul(self, o: Self) -> Self;
    /// `−self`.
    fn neg(self) -> Self;
    /// `|self|`.
    fn abs(self) -> Self;
    /// `self` limited to `[lo, hi]` (`hi` wins if they cross).
    fn within(self, lo: Self, hi: Self) -> Self;
    /// The wider arithmetic of the slow integrators (a reference that moves by less than
    /// this one's resolution in a period).
    type Wide: Scalar;
    /// `self` in the wider arithmetic.
    fn widen(self) -> Self::Wide;
    /// `w` back in this arithmetic (saturating).
    fn narrow(w: Self::Wide) -> Self;
}

/// The saturating operations of a fixed-point type, and its wide arithmetic.
macro_rules! fixed_scalar {
    ($t:ty, $wide:ty, $widen:expr, $narrow:expr) => {
        impl Scalar for $t {
            const ZERO: Self = <$t>::ZERO;
            const ONE: Self = <$t>::ONE;
            #[inline]
            fn add(self, o: Self) -> Self {
                self.saturating_add(o)
            }
            #[inline]
            fn sub(self, o: Self) -> Self {
                self.saturating_sub(o)
            }
            #[inline]
            fn mul(self, o: Self) -> Self {
                self.saturating_mul(o)
            }
            #[inline]
            fn neg(self) -> Self {
                self.saturating_neg()
            }
            #[inline]
            fn abs(self) -> Self {
                self.saturating_abs()
            }
            #[inline]
            fn within(self, lo: Self, hi: Self) -> Self {
                self.max(lo).min(hi)
            }
            type Wide = $wide;
            #[inline]
            fn widen(self) -> $wide {
                $widen(self)
            }
            #[inline]
            fn narrow(w: $wide) -> Self {
                $narrow(w)
            }
        }
    };
}

fixed_scalar!(I16F16, I32F32, I32F32::from, I16F16::saturating_from_num);
fixed_scalar!(
    I32F32,
    I32F32,
    core::convert::identity,
    core::convert::identity
);

/// The simulator's f64 backend (host only; no firmware path instantiates it).
impl Scalar for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline]
    fn add(self, o: Self) -> Self {
        self + o
    }
    #[inline]
    fn sub(self, o: Self) -> Self {
        self - o
    }
    #[inline]
    fn mul(self, o: Self) -> Self {
        self * o
    }
    #[inline]
    fn neg(self) -> Self {
        -self
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn within(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    type Wide = f64;
    #[inline]
    fn widen(self) -> f64 {
        self
    }
    #[inline]
    fn narrow(w: f64) -> Self {
        w
    }
}

/// The parts of the law in one arithmetic: the stateful estimators and sub-laws the law
/// composes. A part that a configuration lacks (no observer, no force near field) reports so
/// (`observe` returns `None`, `has_force` false) and its other methods are not called.
pub trait Parts {
    /// The law's scalar.
    type S: Scalar;
    /// Speed observer on the filtered position `z` and the last command `u` (before the
    /// dead-zone inverse); `None` without one.
    fn observe(&mut self, z: Self::S, u: Self::S) -> Option<Motion<Self::S>>;
    /// The slow average of the error.
    fn average(&mut self, e: Self::S) -> Self::S;
    /// The valve near field: integral, hold band, release guard.
    fn near_step(&mut self, avg: Self::S, u: Self::S, speed: Self::S) -> NearCommand<Self::S>;
    /// Leaves the valve near field.
    fn near_reset(&mut self);
    /// The regulator's command `u` through the gain schedule `gain` beyond `floor`.
    fn scheduled(u: Self::S, gain: Self::S, floor: Self::S) -> Self::S;
    /// Adapts the braking deceleration to the acceleration `accel` (`restart`: a move begins)
    /// and returns the braking curve's speed reference for the error `e`.
    fn v_ref(&mut self, e: Self::S, accel: Self::S, restart: bool) -> Self::S;
    /// The bumpless switch: the near field's `u` while `near`, else the velocity loop on `ve`.
    fn switch(&mut self, near: bool, ve: Self::S, u: Self::S) -> Self::S;
    /// The hold closed the valve this period: the switch starts over from 0.
    fn switch_hold(&mut self);
    /// Whether the force near field is built.
    fn has_force(&self) -> bool;
    /// The force near field's models, every hybrid period: `applied` the command of the last
    /// period (after the dead-zone inverse), `z` the filtered position, `v` the speed estimate.
    /// Returns the regulator's rate input (the motion model's speed, normalised, negated).
    fn force_observe(
        &mut self,
        applied: Self::S,
        z: Self::S,
        v: Self::S,
        move_start: bool,
    ) -> Self::S;
    /// Whether the force law has had its patience (the valve near field's turn).
    fn force_valve_turn(&self) -> bool;
    /// The force law's command for the error, its average and the regulator's output.
    fn force_command(
        &mut self,
        e: Self::S,
        avg: Self::S,
        regulator: Self::S,
    ) -> NearCommand<Self::S>;
    /// Leaves the force near field.
    fn force_leave(&mut self);
    /// A new target after the first: the force law's patience starts over.
    fn force_new_target(&mut self);
    /// The supervisor's recovery: the far field's loop and the switch start over from rest
    /// (no integral, no transfer offset).
    fn far_restart(&mut self);
}

/// The field whose scales normalise the regulator's inputs of a period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RegulatorField {
    /// The valve command near field (`e_scale`, `de_scale`): the fuzzy kind, a hybrid without
    /// the force near field, and the hybrid's force law once it has run out of patience.
    Valve,
    /// The force near field (`force_e_scale`, `force_de_scale`).
    Force,
}

/// The fuzzy regulator: normalised error and rate in, its first output (normalised) out.
pub trait Regulator<S> {
    /// One evaluation.
    fn regulate(&mut self, error: S, rate: S) -> S;
}

/// The two gain schedules at this period's position (tables over the position of the
/// pneumatic stiffness at mid stroke over that at `x`; [`Gains::UNITY`] without them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains<S> {
    /// Scale of the regulator's valve command beyond `schedule_floor`.
    pub near: S,
    /// Scale of the far field's velocity error.
    pub far: S,
}

impl<S: Scalar> Gains<S> {
    /// No schedule.
    pub const UNITY: Self = Self {
        near: S::ONE,
        far: S::ONE,
    };
}

/// The law's own constants, derived from the controller's keys and the control period by
/// `fuzzyc` (in one place, for the simulator and for `fuzzyc firmware`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawConstants<S: Scalar> {
    /// `kind = "hybrid"` (far field, observer, force near field); false: the fuzzy kind.
    pub hybrid: bool,
    /// The observer's speed is the valve near field's rate and hold speed.
    pub obs_near: bool,
    /// The rate is the error difference over this many periods.
    pub rate_window: u16,
    /// 1/`e_scale`.
    pub inv_e_scale: S,
    /// 1/(`rate_window`·Ts·`de_scale`).
    pub rate_gain: S,
    /// 1/(`rate_window`·Ts).
    pub inv_window_ts: S,
    /// 1/`de_scale`.
    pub inv_de_scale: S,
    /// 1/`force_e_scale`.
    pub force_inv_e_scale: S,
    /// Command per unit of the regulator's output.
    pub u_scale: S,
    /// Commands up to this pass the gain schedule unscaled.
    pub schedule_floor: S,
    /// Error magnitude above which the far field acts, m.
    pub threshold: S,
    /// Below this speed outside the near field the payload adaptation restarts, m/s.
    pub restart_speed: S,
    /// `Ka`/`Kv`.
    pub ka_over_kv: S,
    /// Amplitude of the dead-zone inverse.
    pub dz_comp: S,
    /// 1/`dz_eps`.
    pub inv_dz_eps: S,
    /// A change of the reference (`e + x`) beyond this is a new target, m.
    pub new_target: S,
    /// Supervisor: a move has been near its target once inside ±`near_band`, m.
    pub near_band: S,
    /// Supervisor: the stroke, m (its end stops are at 0 and `stroke`).
    pub stroke: S,
    /// Supervisor: a filtered position within this of a stop is at the stop, m.
    pub stop_band: S,
    /// Reference shaping: a move whose target is at most this far from the carriage when it
    /// is set is led by a shaped reference (0: off), m.
    pub shape_max: S,
    /// Shaped reference: speed per m of distance to the target, 1/s.
    pub shape_gain: S,
    /// Shaped reference: top speed, m/s.
    pub shape_speed: S,
    /// Shaped reference: speed change per period (acceleration × Ts), m/s.
    pub shape_accel_ts: S,
    /// The control period, s (wide: the reference's step per period is `w·ts`).
    pub ts: S::Wide,
    /// Shaped reference: its largest lead on the carriage, m.
    pub shape_gap: S,
    /// Shaped reference: the lead toward the target before breakaway, m.
    pub shape_lead: S,
    /// Shaped reference: the carriage has broken away once this far from its start, m.
    pub shape_breakaway: S,
    /// The shaped reference snaps to the target within this, m.
    pub shape_snap: S,
    /// 1/`force_de_scale` (the force near field's rate per m/s).
    pub force_inv_de_scale: S,
    /// A reversal (a new target behind a carriage running faster than `reversal_speed`)
    /// holds where the carriage stops for this many periods before it goes (0: off).
    pub reversal_pause: u32,
    /// A carriage running faster than this (m/s) away from a new target reverses.
    pub reversal_speed: S,
}

/// A reversal's stop: a new target behind a running carriage is taken in two moves, to rest
/// where the braking stops it, then from rest to the target. Braking a carriage round leaves
/// the chambers' pressure difference at its top, which then threw it back at the new target
/// faster than the braking curve expects (docs/drive.md, *Retargets*); held at the stop for
/// `reversal_pause`, the force law brings that force down before the move starts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reversal<S> {
    /// No reversal under way.
    Off,
    /// Braking toward the new target until the carriage is (nearly) at rest.
    Braking,
    /// Held at this position for the periods counted.
    Holding(S, u32),
}

/// The shaped reference of a short move: position and speed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shaper<S: Scalar> {
    /// This move is shaped.
    active: bool,
    /// The carriage has broken away and the reference moves.
    started: bool,
    /// Where the move started, m.
    x0: S,
    /// The reference, m.
    r: S::Wide,
    /// Its speed, m/s.
    w: S::Wide,
}

/// The last `len ≤ W` values, for a difference over a window.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ring<S, const W: usize> {
    buf: [S; W],
    len: usize,
    next: usize,
    primed: bool,
}

impl<S: Scalar, const W: usize> Ring<S, W> {
    const fn new(len: u16) -> Self {
        let len = len as usize;
        Self {
            buf: [S::ZERO; W],
            len: if len == 0 {
                1
            } else if len > W {
                W
            } else {
                len
            },
            next: 0,
            primed: false,
        }
    }

    /// Adds `d` to every value held (once primed).
    #[inline]
    fn shift(&mut self, d: S) {
        if self.primed {
            for slot in self.buf.iter_mut().take(self.len) {
                *slot = slot.add(d);
            }
        }
    }

    /// Pushes `x` and returns the value `len` periods ago (`x` itself on the first call).
    #[inline]
    fn push(&mut self, x: S) -> S {
        if !self.primed {
            for slot in self.buf.iter_mut().take(self.len) {
                *slot = x;
            }
            self.primed = true;
        }
        // `next < len ≤ W` always; `get_mut` keeps the firmware path free of a panic branch.
        let old = match self.buf.get_mut(self.next) {
            Some(slot) => core::mem::replace(slot, x),
            None => x,
        };
        self.next = if self.next + 1 >= self.len {
            0
        } else {
            self.next + 1
        };
        old
    }
}

/// The hybrid (or fuzzy) drive law on its [`Parts`], with a rate window of at most `W`
/// periods.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveLaw<P: Parts, const W: usize> {
    parts: P,
    k: LawConstants<P::S>,
    errors: Ring<P::S, W>,
    speeds: Ring<P::S, W>,
    was_near: bool,
    last_u: P::S,
    last_applied: P::S,
    inputs: [P::S; 2],
    field: RegulatorField,
    /// The reference `e + x` of the last period (`None` before the first).
    reference: Option<P::S>,
    /// The supervisor's view of this move.
    watch: Watch,
    /// The shaped reference of the current move.
    shaper: Shaper<P::S>,
    /// The force near field's motion model moved last period.
    model_moving: bool,
    /// The target as given (`e + x`; the law's own reference differs while a reversal
    /// holds), the reversal's stage and last period's speed estimate.
    given: Option<P::S>,
    reversal: Reversal<P::S>,
    speed: P::S,
}

/// The supervisor's state for the current move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct Watch {
    /// The carriage has been inside ±`near_band` of this target.
    was_near: bool,
    /// The carriage has been away from both end stops during this move.
    left_stops: bool,
    /// The supervisor recovered this move: the valve near field acts until the next target.
    safe: bool,
    /// Recoveries since the start (saturating).
    recoveries: u16,
}

/// Why the supervisor stepped in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Divergence {
    /// The error grew past `threshold` after the carriage had been near the target.
    Diverged,
    /// The carriage reached an end stop the target is not at.
    EndStop,
}

impl<P: Parts, const W: usize> DriveLaw<P, W> {
    /// At rest before the first sample.
    pub const fn new(parts: P, k: LawConstants<P::S>) -> Self {
        Self {
            errors: Ring::new(k.rate_window),
            speeds: Ring::new(k.rate_window),
            parts,
            k,
            was_near: true,
            last_u: <P::S as Scalar>::ZERO,
            last_applied: <P::S as Scalar>::ZERO,
            inputs: [<P::S as Scalar>::ZERO; 2],
            field: RegulatorField::Valve,
            reference: None,
            model_moving: false,
            given: None,
            reversal: Reversal::Off,
            speed: <P::S as Scalar>::ZERO,
            shaper: Shaper {
                active: false,
                started: false,
                x0: <P::S as Scalar>::ZERO,
                r: <<P::S as Scalar>::Wide as Scalar>::ZERO,
                w: <<P::S as Scalar>::Wide as Scalar>::ZERO,
            },
            watch: Watch {
                was_near: false,
                left_stops: false,
                safe: false,
                recoveries: 0,
            },
        }
    }

    /// The regulator's inputs (normalised error, rate) of the last period, as the law computed
    /// them for the field the regulator serves: the force near field's scales while it is
    /// built and has not run out of patience, else the valve command's. Computed every period,
    /// also while the far field acts and the regulator is not evaluated.
    pub fn regulator_inputs(&self) -> [P::S; 2] {
        self.inputs
    }

    /// How often the supervisor has recovered a move since the start.
    pub fn recoveries(&self) -> u16 {
        self.watch.recoveries
    }

    /// Whether the current move is in the supervisor's safe mode (the valve near field until
    /// the next target).
    pub fn safe_mode(&self) -> bool {
        self.watch.safe
    }

    /// The supervisor, once per period on the error `e` and the filtered position `x`: what
    /// went wrong this period, if anything. A new target (the reference `e + x` moved by more
    /// than `new_target`; the first period is one) starts a new watch.
    fn supervise(&mut self, e: P::S, x: P::S, new_target: bool) -> Option<Divergence> {
        let k = self.k;
        let target = e.add(x);
        let w = &mut self.watch;
        if new_target {
            w.was_near = false;
            w.left_stops = false;
            w.safe = false;
        }
        let ae = e.abs();
        let band2 = k.stop_band.add(k.stop_band);
        let at_low = x <= k.stop_band;
        let at_high = x >= k.stroke.sub(k.stop_band);
        if !at_low && !at_high {
            w.left_stops = true;
        }
        let found = if w.was_near && ae > k.threshold {
            Some(Divergence::Diverged)
        } else if w.left_stops
            && ((at_low && target > band2) || (at_high && target < k.stroke.sub(band2)))
        {
            Some(Divergence::EndStop)
        } else {
            None
        };
        if ae <= k.near_band {
            w.was_near = true;
        }
        if found.is_some() {
            w.was_near = false;
            w.left_stops = false;
            w.safe = true;
            w.recoveries = w.recoveries.saturating_add(1);
        }
        found
    }

    /// The error the law works on: the given one, or while a reversal holds the error to
    /// where the carriage stopped ([`Reversal`]). Both changes of target are new targets to
    /// the rest of the law.
    fn reverse(&mut self, e: P::S, x: P::S) -> P::S {
        let k = self.k;
        let zero = <P::S as Scalar>::ZERO;
        if !k.hybrid || k.reversal_pause == 0 {
            return e;
        }
        let target = e.add(x);
        if let Some(given) = self.given
            && target.sub(given).abs() > k.new_target
        {
            let away = self.speed.abs() > k.reversal_speed && (self.speed < zero) != (e < zero);
            self.reversal = if away {
                Reversal::Braking
            } else {
                Reversal::Off
            };
        }
        self.given = Some(target);
        match self.reversal {
            Reversal::Off => e,
            Reversal::Braking if self.speed.abs() < k.restart_speed => {
                self.reversal = Reversal::Holding(x, 1);
                zero
            }
            Reversal::Braking => e,
            Reversal::Holding(_, n) if n > k.reversal_pause => {
                self.reversal = Reversal::Off;
                e
            }
            Reversal::Holding(at, n) => {
                self.reversal = Reversal::Holding(at, n.saturating_add(1));
                at.sub(x)
            }
        }
    }

    /// The shaped reference: on a new target at most `shape_max` from the carriage, a
    /// reference starts at the carriage and approaches the target at a bounded speed and
    /// acceleration (what the heaviest payload can follow), and the near field tracks it.
    /// Returns the near field's error and the reference's speed (`e` and 0 when unshaped).
    fn shape(&mut self, e: P::S, x: P::S, start: bool, moving: bool) -> (P::S, P::S) {
        let k = self.k;
        let zero = <P::S as Scalar>::ZERO;
        let s = &mut self.shaper;
        if start {
            s.active = k.hybrid && k.shape_max > zero && e.abs() <= k.shape_max;
            s.started = false;
            s.x0 = x;
            s.r = x.widen();
            s.w = zero.widen();
        }
        if !s.active {
            return (e, zero);
        }
        let target = e.add(x);
        // The reference starts once the carriage has broken away (its motion model moves, or
        // it has left its start by `shape_breakaway`); until then the near field sees a lead
        // of `shape_lead` toward the target, which ramps the force to breakaway.
        if !s.started {
            if moving || x.sub(s.x0).abs() >= k.shape_breakaway {
                s.started = true;
                s.r = x.widen();
            } else {
                let lead = if e < zero {
                    k.shape_lead.neg()
                } else {
                    k.shape_lead
                };
                return (lead, zero);
            }
        }
        let (speed, accel) = (k.shape_speed.widen(), k.shape_accel_ts.widen());
        let d = target.widen().sub(s.r);
        let want = d.mul(k.shape_gain.widen()).within(speed.neg(), speed);
        s.w = s.w.add(want.sub(s.w).within(accel.neg(), accel));
        // The reference leads the carriage by at most `shape_gap` (it waits for a carriage
        // that lags) and moves only toward the target, never past it.
        let (xw, gap, goal) = (x.widen(), k.shape_gap.widen(), target.widen());
        let r = s.r.add(s.w.mul(k.ts)).within(xw.sub(gap), xw.add(gap));
        s.r = if d > zero.widen() {
            r.within(s.r, goal)
        } else {
            r.within(goal, s.r)
        };
        if goal.sub(s.r).abs() <= k.shape_snap.widen() {
            s.r = goal;
            s.w = zero.widen();
        }
        (
            <P::S as Scalar>::narrow(s.r.sub(x.widen())),
            <P::S as Scalar>::narrow(s.w),
        )
    }

    /// The field whose scales [`Self::regulator_inputs`] are on: the law's own decision,
    /// recorded with the inputs.
    pub fn regulator_field(&self) -> RegulatorField {
        self.field
    }

    /// One period: `e` the error and `x` the filtered position (m), `gains` the gain schedules
    /// at `x`. Returns the valve command (after the dead-zone inverse).
    pub fn step(
        &mut self,
        e: P::S,
        x: P::S,
        gains: Gains<P::S>,
        regulator: &mut impl Regulator<P::S>,
    ) -> P::S {
        let k = self.k;
        let one = <P::S as Scalar>::ONE;
        let e = self.reverse(e, x);
        // The supervisor: on a divergence the far field's loop starts over from rest and the
        // rest of the move is the valve near field's (the force law's models failed it).
        let target = e.add(x);
        let new_target = match self.reference {
            Some(r) => target.sub(r).abs() > k.new_target,
            None => true,
        };
        // The error's change over the rate window is the carriage's: a new target shifts the
        // errors in the window by its step (unshifted, a 35 mm retarget read as 4 m/s and
        // 500 m/s², which set the braking curve's payload adaptation to its top).
        if let (true, Some(r)) = (new_target, self.reference) {
            self.errors.shift(target.sub(r));
        }
        let de = e.sub(self.errors.push(e));
        if new_target && self.reference.is_some() {
            self.parts.force_new_target();
        }
        self.reference = Some(target);
        let recovered = k.hybrid && self.supervise(e, x, new_target).is_some();
        let (e_near, w_ref) = self.shape(e, x, new_target || recovered, self.model_moving);
        if recovered {
            self.parts.far_restart();
            self.parts.force_leave();
            self.parts.near_reset();
        }
        let obs = if k.hybrid {
            self.parts.observe(x, self.last_u)
        } else {
            None
        };
        let rate = match obs {
            Some(m) if k.obs_near => m.v.sub(w_ref).mul(k.inv_de_scale).neg(),
            _ => de.mul(k.rate_gain),
        };
        let valve_near =
            !self.parts.has_force() || self.parts.force_valve_turn() || self.watch.safe;
        let uf = if valve_near {
            self.inputs = [e_near.mul(k.inv_e_scale), rate];
            self.field = RegulatorField::Valve;
            let valve = regulator.regulate(self.inputs[0], rate);
            P::scheduled(k.u_scale.mul(valve), gains.near, k.schedule_floor)
        } else {
            <P::S as Scalar>::ZERO
        };
        let avg = self.parts.average(e);
        let u = if k.hybrid {
            self.hybrid(
                e, e_near, w_ref, x, de, obs, uf, avg, gains.far, recovered, regulator,
            )
        } else {
            let c = self.parts.near_step(avg, uf, <P::S as Scalar>::ZERO);
            c.u.within(one.neg(), one)
        };
        self.last_u = u;
        let ramp = u.mul(k.inv_dz_eps).within(one.neg(), one);
        self.last_applied = u.add(k.dz_comp.mul(ramp)).within(one.neg(), one);
        self.last_applied
    }

    /// The hybrid's fields and switch: the command before the dead-zone inverse.
    #[allow(clippy::too_many_arguments)]
    fn hybrid(
        &mut self,
        e: P::S,
        e_near: P::S,
        w_ref: P::S,
        x: P::S,
        de: P::S,
        obs: Option<Motion<P::S>>,
        uf: P::S,
        avg: P::S,
        far_gain: P::S,
        recovered: bool,
        regulator: &mut impl Regulator<P::S>,
    ) -> P::S {
        let k = self.k;
        let zero = <P::S as Scalar>::ZERO;
        let near = if self.shaper.active {
            e_near.abs() <= k.threshold
        } else {
            e.abs() <= k.threshold
        };
        // Speed and acceleration over the rate window; a move starts on leaving the near
        // field or on a new target, and again while the carriage is (nearly) at rest outside
        // the near field.
        let v = de.mul(k.inv_window_ts).neg();
        let a = v.sub(self.speeds.push(v)).mul(k.inv_window_ts);
        let move_start = !near && self.was_near;
        let restart = move_start || recovered || (!near && v.abs() < k.restart_speed);
        let v_ref = self.parts.v_ref(e, a, restart);
        self.was_near = near;
        let m = obs.unwrap_or(Motion { v, a: zero });
        self.speed = m.v;
        let v_hold = if k.obs_near { m.v } else { v };
        let idle = NearCommand {
            u: zero,
            hold: false,
        };
        let cmd = if self.parts.has_force() {
            let rate = self
                .parts
                .force_observe(self.last_applied, x, m.v, move_start);
            self.model_moving = rate != zero;
            let rate = rate.add(w_ref.mul(k.force_inv_de_scale));
            let valve_turn = self.parts.force_valve_turn() || self.watch.safe;
            if !valve_turn {
                self.inputs = [e_near.mul(k.force_inv_e_scale), rate];
                self.field = RegulatorField::Force;
            }
            if near && valve_turn {
                // The drive differs from the force law's model: the valve near field's turn.
                self.parts.near_step(avg, uf, v_hold)
            } else if near {
                let out = regulator.regulate(self.inputs[0], rate);
                self.parts.force_command(e_near, avg, out)
            } else {
                self.parts.force_leave();
                self.parts.near_reset();
                idle
            }
        } else if near {
            self.parts.near_step(avg, uf, v_hold)
        } else {
            self.parts.near_reset();
            idle
        };
        let ve = v_ref.sub(m.v).sub(k.ka_over_kv.mul(m.a)).mul(far_gain);
        let u = self.parts.switch(near, ve, cmd.u);
        if cmd.hold {
            self.parts.switch_hold();
            zero
        } else {
            u
        }
    }
}

/// The valve near field's constants (see [`NearField`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearConstants {
    /// Integral gain times the period, 1/m.
    pub ki_ts: I32F32,
    /// The same where the valve near field is the force near field's fallback, 1/m.
    pub fallback_ki_ts: I32F32,
    /// Bound of the integral term.
    pub i_lim: I32F32,
    /// Hold band: entered inside ±hold, m.
    pub hold: I16F16,
    /// Left outside ±release, m.
    pub release: I16F16,
    /// The hold is only entered below this speed, m/s.
    pub hold_speed: I16F16,
    /// Periods after a release without pushes away from the target.
    pub release_guard: u16,
}

/// The force near field's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSetup {
    /// Motion model, payload fit, force law.
    pub force: ForceConstants,
    /// Chamber model.
    pub chambers: ChamberConstants,
    /// Chamber pressures when the controller starts, bar.
    pub p_start: [I32F32; 2],
    /// 1/`force_de_scale`: the regulator's rate per m/s of the motion model's speed.
    pub inv_de_scale: I32F32,
}

/// Every constant of the fixed-point law: what `fuzzyc firmware` writes for a scenario and
/// what the simulator's `backend = "fixed"` builds, so both instantiate one law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveConstants {
    /// The law's own.
    pub law: LawConstants<I16F16>,
    /// Speed observer (`None`: the speed is the difference over the rate window).
    pub observer: Option<ObserverGains>,
    /// Force near field (`None`: the valve near field only).
    pub force: Option<ForceSetup>,
    /// Valve near field.
    pub near: NearConstants,
    /// Slow average of the error: periods and snap band (m).
    pub avg_window: u32,
    /// Snap band of the slow average, m.
    pub snap: I16F16,
    /// Braking curve (its `two_a` is the highest deceleration's, before adaptation).
    pub curve: BrakingCurve,
    /// Payload adaptation: ratio, lowest and highest braking deceleration, m/s².
    pub brake: [I16F16; 3],
    /// The far field's velocity loop.
    pub pid: PidGains,
    /// Fraction of the transfer offset removed per period.
    pub decay: I16F16,
}

/// The parts in the firmware's arithmetic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedParts {
    observer: Option<SpeedObserver>,
    force: Option<(ForceField, I32F32)>,
    near: NearField,
    average: SlowAverage,
    curve: BrakingCurve,
    adapt: BrakeAdapt,
    pid: Pid,
    switch: HybridSwitch,
}

impl FixedParts {
    /// The parts at rest.
    pub const fn new(k: &DriveConstants) -> Self {
        let n = k.near;
        Self {
            observer: match k.observer {
                Some(g) => Some(SpeedObserver::new(g)),
                None => None,
            },
            force: match k.force {
                Some(f) => Some((
                    ForceField::new(f.force, f.chambers, f.p_start),
                    f.inv_de_scale,
                )),
                None => None,
            },
            near: NearField::new(n.ki_ts, n.i_lim, n.hold, n.release)
                .with_fallback_ki(n.fallback_ki_ts)
                .with_hold_speed(n.hold_speed)
                .with_release_guard(n.release_guard),
            average: SlowAverage::new(k.avg_window, k.snap),
            curve: k.curve,
            adapt: BrakeAdapt::new(k.brake[0], k.brake[1], k.brake[2]),
            pid: Pid::new(k.pid),
            switch: HybridSwitch::new(k.law.threshold, k.decay),
        }
    }

    /// The force near field's estimated pneumatic force and load (N), when it is built.
    pub fn force(&self) -> Option<(I32F32, I32F32)> {
        self.force.as_ref().map(|(f, _)| f.force())
    }
}

/// The firmware's law with a rate window of at most `W` periods.
pub type FixedLaw<const W: usize> = DriveLaw<FixedParts, W>;

impl<const W: usize> DriveLaw<FixedParts, W> {
    /// The law of `k`, at rest.
    pub const fn fixed(k: &DriveConstants) -> Self {
        Self::new(FixedParts::new(k), k.law)
    }

    /// The parts (for their estimates).
    pub fn parts(&self) -> &FixedParts {
        &self.parts
    }
}

impl Parts for FixedParts {
    type S = I16F16;

    #[inline]
    fn observe(&mut self, z: I16F16, u: I16F16) -> Option<Motion> {
        self.observer.as_mut().map(|o| o.update(z, u))
    }

    #[inline]
    fn average(&mut self, e: I16F16) -> I16F16 {
        self.average.update(e)
    }

    #[inline]
    fn near_step(&mut self, avg: I16F16, u: I16F16, speed: I16F16) -> NearCommand {
        // With the force near field built, the valve near field runs only as its fallback.
        if self.force.is_some() {
            self.near.step_fallback(avg, u, speed)
        } else {
            self.near.step_at(avg, u, speed)
        }
    }

    #[inline]
    fn near_reset(&mut self) {
        self.near.reset();
    }

    #[inline]
    fn scheduled(u: I16F16, gain: I16F16, floor: I16F16) -> I16F16 {
        scheduled(u, gain, floor)
    }

    #[inline]
    fn v_ref(&mut self, e: I16F16, accel: I16F16, restart: bool) -> I16F16 {
        let a_brake = self.adapt.update(accel, restart);
        self.curve.two_a = a_brake.saturating_add(a_brake);
        self.curve.v_ref(e)
    }

    #[inline]
    fn switch(&mut self, near: bool, ve: I16F16, u: I16F16) -> I16F16 {
        self.switch.step_on(near, ve, &mut self.pid, u)
    }

    #[inline]
    fn switch_hold(&mut self) {
        self.switch.set_last(I16F16::ZERO);
    }

    #[inline]
    fn has_force(&self) -> bool {
        self.force.is_some()
    }

    #[inline]
    fn force_observe(&mut self, applied: I16F16, z: I16F16, v: I16F16, start: bool) -> I16F16 {
        match &mut self.force {
            Some((f, inv_de_scale)) => {
                let speed = f.observe(applied, z, v, start);
                I16F16::saturating_from_num(speed.saturating_mul(*inv_de_scale).saturating_neg())
            }
            None => I16F16::ZERO,
        }
    }

    #[inline]
    fn force_valve_turn(&self) -> bool {
        self.force.as_ref().is_some_and(|(f, _)| f.valve_turn())
    }

    #[inline]
    fn force_command(&mut self, e: I16F16, avg: I16F16, regulator: I16F16) -> NearCommand {
        match &mut self.force {
            Some((f, _)) => {
                let c = f.command(e, avg, regulator);
                NearCommand {
                    u: c.u,
                    hold: c.hold,
                }
            }
            None => NearCommand {
                u: I16F16::ZERO,
                hold: false,
            },
        }
    }

    #[inline]
    fn force_leave(&mut self) {
        if let Some((f, _)) = &mut self.force {
            f.leave();
        }
    }

    #[inline]
    fn force_new_target(&mut self) {
        if let Some((f, _)) = &mut self.force {
            f.new_target();
        }
    }

    #[inline]
    fn far_restart(&mut self) {
        self.pid.reset();
        self.switch.set_last(I16F16::ZERO);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A regulator that returns its error input.
    struct Echo;

    impl Regulator<I16F16> for Echo {
        fn regulate(&mut self, error: I16F16, _rate: I16F16) -> I16F16 {
            error
        }
    }

    fn constants() -> DriveConstants {
        let f = |v: f64| I16F16::from_num(v);
        DriveConstants {
            law: LawConstants {
                hybrid: true,
                obs_near: false,
                rate_window: 8,
                inv_e_scale: f(33.3),
                rate_gain: f(781.25),
                inv_window_ts: f(125.0),
                inv_de_scale: f(6.25),
                force_inv_e_scale: f(45.7),
                u_scale: f(0.2),
                schedule_floor: f(0.01),
                threshold: f(0.015),
                restart_speed: f(0.05),
                ka_over_kv: f(0.0114),
                dz_comp: f(0.039),
                inv_dz_eps: f(500.0),
                new_target: f(0.0001),
                near_band: f(0.002),
                stroke: f(0.5),
                stop_band: f(0.002),
                shape_max: f(0.0),
                shape_gain: f(20.0),
                shape_speed: f(0.2),
                shape_accel_ts: f(0.004),
                ts: I32F32::from_num(0.001),
                shape_lead: f(0.001),
                shape_gap: f(0.003),
                shape_breakaway: f(0.0005),
                shape_snap: f(5e-5),
                reversal_pause: 0,
                reversal_speed: f(0.1),
                force_inv_de_scale: f(1.0),
            },
            observer: None,
            force: None,
            near: NearConstants {
                ki_ts: I32F32::ZERO,
                fallback_ki_ts: I32F32::ZERO,
                i_lim: I32F32::from_num(0.05),
                hold: f(0.0003),
                release: f(0.0008),
                hold_speed: f(0.06),
                release_guard: 30,
            },
            avg_window: 32,
            snap: f(0.001),
            curve: BrakingCurve {
                v_max: f(4.0),
                two_a: f(60.0),
                k_pos: f(100.0),
            },
            brake: [f(0.5), f(5.0), f(30.0)],
            pid: PidGains {
                kp: f(0.35),
                ki_ts: I16F16::ZERO,
                kd_over_ts: I16F16::ZERO,
                out_min: -I16F16::ONE,
                out_max: I16F16::ONE,
            },
            decay: f(0.1),
        }
    }

    /// A short move is led by the shaped reference: a lead toward the target until the
    /// carriage breaks away, then a reference that moves only toward the target, at most
    /// `shape_speed`, at most `shape_gap` ahead of the carriage, and ends on the target.
    #[test]
    fn a_short_move_follows_the_shaped_reference() {
        let mut k = constants();
        k.law.shape_max = I16F16::from_num(0.04);
        let inv_e_scale = k.law.inv_e_scale.to_num::<f64>();
        let mut law = FixedLaw::<8>::fixed(&k);
        let gains = Gains::UNITY;
        let target = 0.27;
        let near_error =
            |law: &FixedLaw<8>| law.regulator_inputs()[0].to_num::<f64>() / inv_e_scale;
        // At rest: the lead of 1 mm toward the target, whatever the distance.
        let x0 = I16F16::from_num(0.25);
        for _ in 0..10 {
            law.step(I16F16::from_num(target) - x0, x0, gains, &mut Echo);
            assert!(
                (near_error(&law) - 0.001).abs() < 1e-4,
                "{}",
                near_error(&law)
            );
        }
        // Broken away (0.6 mm): the reference starts at the carriage, which then follows it.
        let mut x = 0.2506;
        let mut last_r = x;
        for period in 0..600 {
            let xs = I16F16::from_num(x);
            law.step(I16F16::from_num(target) - xs, xs, gains, &mut Echo);
            let r = x + near_error(&law);
            assert!(
                r >= last_r - 1e-4 && r <= target + 1e-4,
                "{period}: r = {r}"
            );
            assert!(r - x <= 0.003 + 1e-4, "{period}: lead {}", r - x);
            assert!(
                r - last_r <= 0.2e-3 + 1e-4,
                "{period}: speed {}",
                (r - last_r) / 1e-3
            );
            last_r = r;
            x += 0.5 * (r - x);
        }
        assert!((last_r - target).abs() < 1e-4, "ends at {last_r}");
    }

    #[test]
    fn far_away_the_velocity_loop_drives_and_the_hold_closes_the_valve() {
        let mut law = FixedLaw::<8>::fixed(&constants());
        let x = I16F16::from_num(0.1);
        // 0.2 m short, at rest, a move starts: the braking curve at the lowest deceleration
        // (nothing measured yet) asks for √(2·5·0.2) = 1.41 m/s, the loop for 0.35 of it, the
        // dead-zone inverse adds its 0.039.
        let u = law.step(I16F16::from_num(0.2), x, Gains::UNITY, &mut Echo);
        let expected = 0.35 * 2f64.sqrt() + 0.039;
        assert!((u.to_num::<f64>() - expected).abs() < 1e-3, "{u}");
        // On the target at rest: the hold band closes the valve.
        for _ in 0..40 {
            law.step(I16F16::ZERO, x, Gains::UNITY, &mut Echo);
        }
        assert_eq!(
            law.step(I16F16::ZERO, x, Gains::UNITY, &mut Echo),
            I16F16::ZERO
        );
        let [e, de] = law.regulator_inputs();
        assert_eq!((e, de), (I16F16::ZERO, I16F16::ZERO));
    }

    #[test]
    fn the_supervisor_recovers_a_move_that_diverged_after_being_near() {
        let mut law = FixedLaw::<8>::fixed(&constants());
        let f = I16F16::from_num;
        // Target 0.2: near it for a while (no recovery), then 30 mm off (the same target).
        for _ in 0..20 {
            law.step(f(0.001), f(0.199), Gains::UNITY, &mut Echo);
        }
        assert_eq!((law.recoveries(), law.safe_mode()), (0, false));
        law.step(f(0.03), f(0.17), Gains::UNITY, &mut Echo);
        assert_eq!((law.recoveries(), law.safe_mode()), (1, true));
        // Staying off does not count again; a new target leaves the safe mode.
        law.step(f(0.03), f(0.17), Gains::UNITY, &mut Echo);
        assert_eq!(law.recoveries(), 1);
        law.step(f(0.13), f(0.17), Gains::UNITY, &mut Echo);
        assert_eq!((law.recoveries(), law.safe_mode()), (1, false));
    }

    #[test]
    fn the_supervisor_recovers_a_carriage_run_into_a_stop_it_was_not_sent_to() {
        let f = I16F16::from_num;
        // A move from a stop away from it is not a divergence.
        let mut law = FixedLaw::<8>::fixed(&constants());
        for _ in 0..20 {
            law.step(f(0.3), f(0.0005), Gains::UNITY, &mut Echo);
        }
        assert_eq!(law.recoveries(), 0);
        // Target 0.3 from mid stroke; the carriage ends up at the stop at 0.
        let mut law = FixedLaw::<8>::fixed(&constants());
        law.step(f(0.1), f(0.2), Gains::UNITY, &mut Echo);
        law.step(f(0.2), f(0.1), Gains::UNITY, &mut Echo);
        assert_eq!(law.recoveries(), 0);
        law.step(f(0.2995), f(0.0005), Gains::UNITY, &mut Echo);
        assert_eq!((law.recoveries(), law.safe_mode()), (1, true));
        // Sent to that stop: no recovery.
        let mut law = FixedLaw::<8>::fixed(&constants());
        law.step(f(-0.2), f(0.2), Gains::UNITY, &mut Echo);
        law.step(f(-0.0005), f(0.0005), Gains::UNITY, &mut Echo);
        assert_eq!(law.recoveries(), 0);
    }

    #[test]
    fn extreme_inputs_saturate() {
        // Tests run with overflow checks: an unchecked operation would panic here.
        let mut law = FixedLaw::<8>::fixed(&constants());
        for k in 0..400 {
            let big = if k % 3 == 0 { I16F16::MAX } else { I16F16::MIN };
            let u = law.step(big, big.saturating_neg(), Gains::UNITY, &mut Echo);
            assert!(u.abs() <= I16F16::ONE);
        }
    }
}
