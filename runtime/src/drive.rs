//! The rest of the hybrid drive law beside the PID and the switch: the far field's braking
//! curve, the slow position average used at rest, and the near field's integrator with its
//! hold band. Integer-only, saturating, no panic path; the simulator's `backend = "fixed"`
//! runs exactly these.

use fixed::types::{I16F16, I32F32};

/// `floor(sqrt(n))`, bit by bit (32 iterations, no division, no overflow).
#[inline]
pub const fn isqrt(n: u64) -> u64 {
    let mut rem = n;
    let mut root = 0u64;
    let mut bit = 1u64 << 62;
    while bit > rem {
        bit >>= 2;
    }
    while bit != 0 {
        if rem >= root + bit {
            rem -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    root
}

/// Widens losslessly to the 32-fraction-bit accumulator type.
#[inline]
pub(crate) fn wide(x: I16F16) -> I32F32 {
    I32F32::from_bits(i64::from(x.to_bits()) << 16)
}

/// Rounds back to `I16F16`, saturating.
#[inline]
pub(crate) fn narrow(x: I32F32) -> I16F16 {
    let bits = x.to_bits().saturating_add(1 << 15) >> 16;
    I16F16::from_bits(bits.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32)
}

/// A regulator command `u` through a gain schedule: `gain` scales only the part beyond `floor`,
/// `sign(u)·(min(|u|, floor) + gain·max(|u| − floor, 0))`. The schedule lowers the loop gain
/// where the air spring is stiff (near the end stops); scaling the whole command pushed the
/// small commands that move the carriage the last millimetre into the valve's dead band.
#[inline]
pub fn scheduled(u: I16F16, gain: I16F16, floor: I16F16) -> I16F16 {
    let m = u.saturating_abs();
    let beyond = m.saturating_sub(floor).max(I16F16::ZERO);
    let s = m.min(floor).saturating_add(beyond.saturating_mul(gain));
    if u.is_negative() {
        s.saturating_neg()
    } else {
        s
    }
}

/// The speed at which the carriage can still stop in the remaining distance:
/// `v_ref = sign(e)·min(v_max, √(2·a_brake·|e|), k_pos·|e|)` (m/s, for an error `e` in m).
/// The linear part keeps the loop gain finite near the target, where the root's is not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakingCurve {
    /// Top speed, m/s.
    pub v_max: I16F16,
    /// Twice the braking deceleration, m/s².
    pub two_a: I16F16,
    /// Slope of the linear part near the target, 1/s.
    pub k_pos: I16F16,
}

impl BrakingCurve {
    /// The reference speed for error `e`.
    #[inline]
    pub fn v_ref(&self, e: I16F16) -> I16F16 {
        let q = self.two_a.saturating_mul(e.saturating_abs());
        // √(b/2¹⁶) = √(b·2¹⁶)/2¹⁶; b < 2³¹ so b·2¹⁶ < 2⁴⁷ and the root < 2²⁴.
        let bits = u64::try_from(q.to_bits()).unwrap_or(0) << 16;
        let root = i32::try_from(isqrt(bits)).unwrap_or(i32::MAX);
        let lin = self.k_pos.saturating_mul(e.saturating_abs());
        let v = I16F16::from_bits(root).min(self.v_max).min(lin);
        if e.is_negative() {
            v.saturating_neg()
        } else {
            v
        }
    }
}

/// Payload adaptation of the braking curve: the carriage's acceleration (from the speed
/// estimate, averaged over about 8 periods) peaks early in a move at a value that falls with
/// the payload, so the braking deceleration is set to `ratio` × that peak, within
/// `[a_min, a_max]`. A heavy carriage then brakes earlier and does not overshoot, a light one
/// later and settles sooner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeAdapt {
    ratio: I16F16,
    a_min: I16F16,
    a_max: I16F16,
    accel: I32F32,
    peak: I16F16,
}

impl BrakeAdapt {
    /// `ratio` 0 turns the adaptation off (`a_max` always).
    pub const fn new(ratio: I16F16, a_min: I16F16, a_max: I16F16) -> Self {
        Self {
            ratio,
            a_min,
            a_max,
            accel: I32F32::ZERO,
            peak: I16F16::ZERO,
        }
    }

    /// One period: `accel` is this period's acceleration estimate (m/s²), `restart` true on
    /// the first period of a move. Returns the braking deceleration to use (m/s²).
    #[inline]
    pub fn update(&mut self, accel: I16F16, restart: bool) -> I16F16 {
        if restart {
            self.peak = I16F16::ZERO;
        }
        let d = wide(accel).saturating_sub(self.accel);
        self.accel = self.accel.saturating_add(d >> 3);
        self.peak = self.peak.max(narrow(self.accel).saturating_abs());
        if self.ratio == I16F16::ZERO {
            return self.a_max;
        }
        let lo = self.a_min.min(self.a_max);
        self.ratio.saturating_mul(self.peak).clamp(lo, self.a_max)
    }
}

/// A first-order average of a measurement over about `window` periods that snaps to the
/// sample when the two differ by more than `snap`: while the carriage moves it follows the
/// measurement, once stiction holds it the noise averages out far below the sensor's.
/// The state keeps 32 fraction bits so that slow averages do not stall on rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlowAverage {
    alpha: I32F32,
    snap: I16F16,
    state: I32F32,
    primed: bool,
}

impl SlowAverage {
    /// An average over `window` (≥ 1) periods that snaps beyond `snap`.
    pub const fn new(window: u32, snap: I16F16) -> Self {
        let window = if window == 0 { 1 } else { window };
        Self {
            alpha: I32F32::from_bits((1i64 << 32) / window as i64),
            snap,
            state: I32F32::ZERO,
            primed: false,
        }
    }

    /// Takes a sample, returns the average.
    #[inline]
    pub fn update(&mut self, x: I16F16) -> I16F16 {
        let x = wide(x);
        let d = x.saturating_sub(self.state);
        if !self.primed || d.saturating_abs() > wide(self.snap) {
            self.state = x;
            self.primed = true;
        } else {
            self.state = self.state.saturating_add(d.saturating_mul(self.alpha));
        }
        narrow(self.state)
    }
}

/// Near the set point: the fuzzy command plus an integral of the slowly averaged error (to
/// break stiction and push the last fraction of a millimetre; dropped when the averaged error
/// changes sign, so that what it wound up short of the target cannot push the carriage on
/// past it), and a hold band: once the averaged error is inside ±`hold` the valve stays
/// closed, so that stiction keeps the carriage where it is, until the averaged error leaves
/// ±`release` (hysteresis, so the noise cannot open the valve). With
/// [`NearField::with_hold_speed`] the hold is only entered while the carriage is (nearly) at
/// rest; with [`NearField::with_release_guard`] the command may not push away from the target
/// for a while after a release.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearField {
    ki_ts: I32F32,
    fallback_ki_ts: I32F32,
    i_lim: I32F32,
    hold: I16F16,
    release: I16F16,
    hold_speed: I16F16,
    release_guard: u16,
    since_release: u16,
    holding: bool,
    integral: I32F32,
}

/// One period of [`NearField`]: the command, and whether the hold band closed the valve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearCommand<S = I16F16> {
    /// The command.
    pub u: S,
    /// True when the averaged error is inside the hold band (`u` is then 0).
    pub hold: bool,
}

impl NearField {
    /// `ki_ts`: integral gain times the period (1/m), `i_lim`: bound of the integral term,
    /// `hold`, `release`: half-widths of the hold band (m), entered inside `hold`, left
    /// outside `release` (≥ `hold`).
    pub const fn new(ki_ts: I32F32, i_lim: I32F32, hold: I16F16, release: I16F16) -> Self {
        Self {
            ki_ts,
            fallback_ki_ts: ki_ts,
            i_lim,
            hold,
            release,
            hold_speed: I16F16::MAX,
            release_guard: 0,
            since_release: u16::MAX,
            holding: false,
            integral: I32F32::ZERO,
        }
    }

    /// For `periods` after the hold releases, a command that pushes away from the target is
    /// dropped. The hold releases because the carriage moved with the valve closed (it crept
    /// as the trapped air cooled, or was pushed), so it rests at breakaway in that direction,
    /// and a push that way, which can only come from the noise on the speed, hops it.
    /// Default: 0 (no guard).
    pub const fn with_release_guard(mut self, periods: u16) -> Self {
        self.release_guard = periods;
        self
    }

    /// The hold is only entered while the speed given to [`NearField::step_at`] is within
    /// ±`hold_speed` (m/s): an average that lags a slowly moving carriage must not close the
    /// valve as the carriage passes the target. Default: no limit.
    pub const fn with_hold_speed(mut self, hold_speed: I16F16) -> Self {
        self.hold_speed = hold_speed;
        self
    }

    /// The integral gain times the period (1/m) of [`NearField::step_fallback`]. Default: the
    /// gain of [`NearField::new`].
    pub const fn with_fallback_ki(mut self, fallback_ki_ts: I32F32) -> Self {
        self.fallback_ki_ts = fallback_ki_ts;
        self
    }

    /// Drops the integral and the hold (on leaving the near field).
    #[inline]
    pub fn reset(&mut self) {
        self.integral = I32F32::ZERO;
        self.holding = false;
    }

    /// One period: `avg_error` is the slowly averaged error (m), `fuzzy_u` the regulator's
    /// command.
    #[inline]
    pub fn step(&mut self, avg_error: I16F16, fuzzy_u: I16F16) -> NearCommand {
        self.step_at(avg_error, fuzzy_u, I16F16::ZERO)
    }

    /// [`NearField::step`] for a carriage moving at `speed` (m/s, the speed estimate).
    #[inline]
    pub fn step_at(&mut self, avg_error: I16F16, fuzzy_u: I16F16, speed: I16F16) -> NearCommand {
        self.step_with(avg_error, fuzzy_u, speed, self.ki_ts)
    }

    /// [`NearField::step_at`] where this near field is the fallback of a force near field
    /// (its model of the drive found wrong, or out of patience): its integral runs with the
    /// fallback gain ([`NearField::with_fallback_ki`]).
    #[inline]
    pub fn step_fallback(
        &mut self,
        avg_error: I16F16,
        fuzzy_u: I16F16,
        speed: I16F16,
    ) -> NearCommand {
        self.step_with(avg_error, fuzzy_u, speed, self.fallback_ki_ts)
    }

    #[inline]
    fn step_with(
        &mut self,
        avg_error: I16F16,
        fuzzy_u: I16F16,
        speed: I16F16,
        ki_ts: I32F32,
    ) -> NearCommand {
        let a = avg_error.saturating_abs();
        self.holding = if self.holding {
            a <= self.release.max(self.hold)
        } else {
            a <= self.hold && speed.saturating_abs() <= self.hold_speed
        };
        if self.holding {
            self.since_release = 0;
            return NearCommand {
                u: I16F16::ZERO,
                hold: true,
            };
        }
        self.since_release = self.since_release.saturating_add(1);
        let away = (fuzzy_u < I16F16::ZERO) != (avg_error < I16F16::ZERO)
            && fuzzy_u != I16F16::ZERO
            && avg_error != I16F16::ZERO;
        let fuzzy_u = if self.since_release <= self.release_guard && away {
            I16F16::ZERO
        } else {
            fuzzy_u
        };
        if (self.integral < I32F32::ZERO && avg_error > I16F16::ZERO)
            || (self.integral > I32F32::ZERO && avg_error < I16F16::ZERO)
        {
            self.integral = I32F32::ZERO;
        }
        let lim = self.i_lim.saturating_abs();
        self.integral = self
            .integral
            .saturating_add(ki_ts.saturating_mul(wide(avg_error)))
            .clamp(-lim, lim);
        NearCommand {
            u: fuzzy_u.saturating_add(narrow(self.integral)),
            hold: false,
        }
    }
}

/// The constants of [`SpeedObserver`], computed off line from a model of the drive (the
/// simulator's `ObserverDesign`): period `t`, `t2h` = t²/2, the acceleration's response to
/// speed `f_av`, to itself `f_aa` and to the command `g_u` (per period), the filter's lag `d`
/// (s) and the correction gains `l_x`, `l_v`, `l_a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverGains {
    /// Control period, s.
    pub t: I32F32,
    /// t²/2, s².
    pub t2h: I32F32,
    /// Change of the acceleration per period per m/s of speed (the air spring), 1/s.
    pub f_av: I32F32,
    /// Change of the acceleration per period per m/s² of itself (viscous friction).
    pub f_aa: I32F32,
    /// Change of the acceleration per period per unit command (the valve's flow), m/s².
    pub g_u: I32F32,
    /// Lag of the filtered position behind the position, s.
    pub d: I32F32,
    /// Correction of the position per m of innovation.
    pub l_x: I32F32,
    /// Correction of the speed per m of innovation, 1/s.
    pub l_v: I32F32,
    /// Correction of the acceleration per m of innovation, 1/s².
    pub l_a: I32F32,
}

/// A speed and acceleration estimate from the filtered position and the controller's own valve
/// command: a steady-state Kalman filter on the state `[x, v, a]` whose model knows that the
/// command drives the pneumatic force. Its speed lags the carriage far less than a difference
/// of the filtered position (about the same noise), and its acceleration, feedback of the
/// pneumatic force, lets the far field's velocity loop damp the air spring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedObserver {
    k: ObserverGains,
    x: I32F32,
    v: I32F32,
    a: I32F32,
    primed: bool,
}

/// One period of [`SpeedObserver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<S = I16F16> {
    /// Speed estimate, m/s.
    pub v: S,
    /// Acceleration estimate, m/s².
    pub a: S,
}

impl SpeedObserver {
    /// At rest at the first sample.
    pub const fn new(k: ObserverGains) -> Self {
        Self {
            k,
            x: I32F32::ZERO,
            v: I32F32::ZERO,
            a: I32F32::ZERO,
            primed: false,
        }
    }

    /// One period: `z` the filtered position (m), `u` the command applied since the last
    /// sample (before the dead-zone inverse).
    #[inline]
    pub fn update(&mut self, z: I16F16, u: I16F16) -> Motion {
        let k = &self.k;
        if self.primed {
            let x = self
                .x
                .saturating_add(k.t.saturating_mul(self.v))
                .saturating_add(k.t2h.saturating_mul(self.a));
            let v = self.v.saturating_add(k.t.saturating_mul(self.a));
            let a = self
                .a
                .saturating_add(k.f_av.saturating_mul(self.v))
                .saturating_add(k.f_aa.saturating_mul(self.a))
                .saturating_add(k.g_u.saturating_mul(wide(u)));
            (self.x, self.v, self.a) = (x, v, a);
        } else {
            self.x = wide(z);
            self.primed = true;
        }
        let r = wide(z)
            .saturating_sub(self.x)
            .saturating_add(k.d.saturating_mul(self.v));
        self.x = self.x.saturating_add(k.l_x.saturating_mul(r));
        self.v = self.v.saturating_add(k.l_v.saturating_mul(r));
        self.a = self.a.saturating_add(k.l_a.saturating_mul(r));
        Motion {
            v: narrow(self.v),
            a: narrow(self.a),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isqrt_is_the_floor_root() {
        for n in [
            0u64,
            1,
            2,
            3,
            4,
            15,
            16,
            17,
            1 << 40,
            (1 << 47) - 1,
            u64::MAX,
        ] {
            let r = isqrt(n);
            assert!(r * r <= n, "{n}");
            assert!((r + 1).checked_mul(r + 1).is_none_or(|s| s > n), "{n}");
        }
    }

    #[test]
    fn braking_curve_limits_and_signs() {
        let c = BrakingCurve {
            v_max: I16F16::from_num(1.5),
            two_a: I16F16::from_num(20),
            k_pos: I16F16::from_num(50),
        };
        // Linear near the target: 50·0.001 = 0.05 < √(20·0.001) = 0.14.
        let v = c.v_ref(I16F16::from_num(0.001)).to_num::<f64>();
        assert!((v - 0.05).abs() < 5e-4, "{v}");
        // √(20·0.05) = 1.
        let v = c.v_ref(I16F16::from_num(0.05)).to_num::<f64>();
        assert!((v - 1.0).abs() < 1e-4, "{v}");
        // √(20·0.02) = 0.632 < 50·0.02 = 1.
        let v = c.v_ref(I16F16::from_num(-0.02)).to_num::<f64>();
        assert!((v + 0.4f64.sqrt()).abs() < 1e-3, "{v}");
        assert_eq!(c.v_ref(I16F16::from_num(0.4)), I16F16::from_num(1.5));
        assert_eq!(c.v_ref(I16F16::MIN), I16F16::from_num(-1.5));
        assert_eq!(c.v_ref(I16F16::ZERO), I16F16::ZERO);
    }

    #[test]
    fn brake_adapt_follows_the_peak_acceleration() {
        let mut b = BrakeAdapt::new(
            I16F16::from_num(0.5),
            I16F16::from_num(5),
            I16F16::from_num(30),
        );
        // Before anything is measured: the floor.
        assert_eq!(b.update(I16F16::ZERO, true), I16F16::from_num(5));
        // 40 m/s² held: the average approaches 40, the result 0.5·40 = 20.
        let mut a = I16F16::ZERO;
        for _ in 0..100 {
            a = b.update(I16F16::from_num(40), false);
        }
        assert!((a.to_num::<f64>() - 20.0).abs() < 0.01, "{a}");
        // The peak is kept while the acceleration falls, and dropped on a new move.
        for _ in 0..100 {
            a = b.update(I16F16::from_num(-5), false);
        }
        assert!((a.to_num::<f64>() - 20.0).abs() < 0.01, "{a}");
        let a = b.update(I16F16::from_num(-5), true);
        assert!(a < I16F16::from_num(6), "{a}");
        // A light carriage's 200 m/s² is capped at a_max; ratio 0 is off.
        for _ in 0..100 {
            b.update(I16F16::from_num(200), false);
        }
        assert_eq!(b.update(I16F16::from_num(200), false), I16F16::from_num(30));
        let mut off = BrakeAdapt::new(I16F16::ZERO, I16F16::from_num(5), I16F16::from_num(30));
        assert_eq!(off.update(I16F16::from_num(1), true), I16F16::from_num(30));
        // Saturation instead of overflow.
        assert_eq!(b.update(I16F16::MAX, false), I16F16::from_num(30));
        assert_eq!(b.update(I16F16::MIN, false), I16F16::from_num(30));
    }

    #[test]
    fn slow_average_averages_at_rest_and_snaps_on_motion() {
        let mut a = SlowAverage::new(64, I16F16::from_num(0.001));
        assert_eq!(a.update(I16F16::from_num(0.2)), I16F16::from_num(0.2));
        // ±0.3 mm alternating around 0.2 m: the average stays near 0.2 m.
        let mut y = I16F16::ZERO;
        for k in 0..500 {
            let n = if k % 2 == 0 { 0.0003 } else { -0.0003 };
            y = a.update(I16F16::from_num(0.2 + n));
        }
        assert!((y.to_num::<f64>() - 0.2).abs() < 2e-5, "{y}");
        // A step of 0.2 mm is followed slowly but without stalling on rounding.
        for _ in 0..1000 {
            y = a.update(I16F16::from_num(0.2002));
        }
        assert!((y.to_num::<f64>() - 0.2002).abs() < 2e-5, "{y}");
        // Beyond the snap band it jumps.
        assert_eq!(
            a.update(I16F16::from_num(0.21)),
            I16F16::from_num(0.21),
            "snap"
        );
    }

    #[test]
    fn speed_observer_follows_a_ramp_and_saturates() {
        let t = 1e-3;
        let g = |v: f64| I32F32::from_num(v);
        let gains = ObserverGains {
            t: g(t),
            t2h: g(t * t / 2.0),
            f_av: g(-0.8),
            f_aa: g(-0.016),
            g_u: g(3.0),
            d: g(3.5 * t),
            l_x: g(0.05),
            l_v: g(2.0),
            l_a: g(40.0),
        };
        // A position ramp at 0.5 m/s with the command that holds that speed in the model
        // (f_av·v + g_u·u = 0): the estimate converges to 0.5 m/s.
        let mut o = SpeedObserver::new(gains);
        let u = I16F16::from_num(0.8 * 0.5 / 3.0);
        let mut m = o.update(I16F16::from_num(0.1), u);
        for k in 1..3000 {
            m = o.update(I16F16::from_num(0.1 + 0.5 * t * f64::from(k)), u);
        }
        assert!((m.v.to_num::<f64>() - 0.5).abs() < 0.01, "{m:?}");
        // Extreme inputs saturate instead of overflowing: an unchecked operation would panic
        // here (tests run with overflow checks).
        for k in 0..200 {
            let big = if k < 100 { I16F16::MAX } else { I16F16::MIN };
            o.update(big, big);
        }
    }

    #[test]
    fn the_schedule_scales_only_beyond_its_floor() {
        let f = |v: f64| I16F16::from_num(v);
        // Within two LSBs of the exact value (the constants are rounded to I16F16).
        let near = |a: I16F16, b: f64| (a - f(b)).abs() <= 2 * I16F16::DELTA;
        let (half, floor) = (f(0.5), f(0.01));
        assert_eq!(scheduled(f(0.008), half, floor), f(0.008));
        assert_eq!(scheduled(f(-0.008), half, floor), f(-0.008));
        assert!(near(scheduled(f(0.03), half, floor), 0.02));
        assert!(near(scheduled(f(-0.03), half, floor), -0.02));
        assert_eq!(scheduled(f(0.03), I16F16::ONE, floor), f(0.03));
        assert!(near(scheduled(f(0.03), half, I16F16::ZERO), 0.015));
        // Saturating at the ends of the range, never wrapping.
        assert_eq!(scheduled(I16F16::MIN, I16F16::ONE, floor), -I16F16::MAX);
        assert!(scheduled(I16F16::MAX, half, floor) > f(16000.0));
    }

    #[test]
    fn near_field_holds_integrates_and_saturates() {
        let mut n = NearField::new(
            I32F32::from_num(0.4),
            I32F32::from_num(0.05),
            I16F16::from_num(0.0002),
            I16F16::from_num(0.0004),
        );
        let held = n.step(I16F16::from_num(0.0001), I16F16::from_num(0.3));
        assert!(held.hold && held.u == I16F16::ZERO);
        // Hysteresis: 0.3 mm stays held, 0.5 mm releases.
        assert!(n.step(I16F16::from_num(0.0003), I16F16::ONE).hold);
        assert!(!n.step(I16F16::from_num(0.0005), I16F16::ZERO).hold);
        assert!(!n.step(I16F16::from_num(0.0003), I16F16::ZERO).hold);
        n.reset();
        // 0.5 mm error: the integral grows by 0.4·0.0005 = 2e-4 per period.
        let mut u = I16F16::ZERO;
        for _ in 0..10 {
            u = n.step(I16F16::from_num(0.0005), I16F16::ZERO).u;
        }
        assert!((u.to_num::<f64>() - 0.002).abs() < 1e-4, "{u}");
        for _ in 0..1000 {
            u = n.step(I16F16::from_num(0.0005), I16F16::ZERO).u;
        }
        assert!((u.to_num::<f64>() - 0.05).abs() < 1e-4, "{u}");
        n.reset();
        let u = n.step(I16F16::from_num(-0.0005), I16F16::ZERO).u;
        assert!(u.is_negative() && u > I16F16::from_num(-0.001), "{u}");
        // With a speed limit the hold is not entered while the carriage moves, but once
        // entered it is kept whatever the speed estimate says.
        let mut n = n.with_hold_speed(I16F16::from_num(0.06));
        n.reset();
        let fast = I16F16::from_num(0.1);
        assert!(!n.step_at(I16F16::ZERO, I16F16::ZERO, fast).hold);
        assert!(!n.step_at(I16F16::ZERO, I16F16::ZERO, -fast).hold);
        assert!(
            n.step_at(I16F16::ZERO, I16F16::ZERO, I16F16::from_num(0.05))
                .hold
        );
        assert!(n.step_at(I16F16::ZERO, I16F16::ZERO, fast).hold);
        assert!(n.step_at(I16F16::ZERO, I16F16::ZERO, I16F16::MIN).hold);
    }

    #[test]
    fn after_a_release_the_guard_drops_pushes_away_from_the_target() {
        let mut n = NearField::new(
            I32F32::ZERO,
            I32F32::ZERO,
            I16F16::from_num(0.0003),
            I16F16::from_num(0.0008),
        )
        .with_release_guard(6);
        let (away, toward) = (I16F16::from_num(-0.05), I16F16::from_num(0.05));
        // Held, then the carriage creeps out past the release band (error +0.9 mm).
        assert!(n.step(I16F16::ZERO, away).hold);
        let e = I16F16::from_num(0.0009);
        for _ in 0..3 {
            assert_eq!(n.step(e, away).u, I16F16::ZERO);
            assert_eq!(n.step(e, toward).u, toward);
        }
        // Six periods on, the guard is over.
        assert_eq!(n.step(e, away).u, away);
        // Without a hold first there is nothing to guard.
        let mut fresh = NearField::new(I32F32::ZERO, I32F32::ZERO, I16F16::ZERO, I16F16::ZERO)
            .with_release_guard(3);
        assert_eq!(fresh.step(e, away).u, away);
    }
}
