//! The fixed-point PID and the bumpless hybrid (PID far from the set point, fuzzy near it)
//! switch that sit beside a generated controller in firmware, and that the simulator's
//! `backend = "fixed"` runs too. All arithmetic is saturating `I16F16`.

use fixed::types::I16F16;

/// PID gains with the control period folded in, so that `step` needs no division.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: I16F16,
    /// Integral gain times the control period (`ki · Ts`).
    pub ki_ts: I16F16,
    /// Derivative gain over the control period (`kd / Ts`).
    pub kd_over_ts: I16F16,
    /// Lowest command (also the integrator's anti-windup bound).
    pub out_min: I16F16,
    /// Highest command.
    pub out_max: I16F16,
}

/// A discrete PID: `u = kp·e + Σ ki·Ts·e + kd·(e − e_prev)/Ts`, clamped, with a clamped
/// integrator (anti-windup). The first sample sets `e_prev`, so there is no derivative kick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// The gains.
    pub gains: PidGains,
    integral: I16F16,
    prev_error: I16F16,
    primed: bool,
}

impl Pid {
    /// A PID at rest.
    pub const fn new(gains: PidGains) -> Self {
        Self {
            gains,
            integral: I16F16::ZERO,
            prev_error: I16F16::ZERO,
            primed: false,
        }
    }

    /// Back to rest: zero integral, and the next sample sets `e_prev` again.
    #[inline]
    pub fn reset(&mut self) {
        self.integral = I16F16::ZERO;
        self.primed = false;
    }

    #[inline]
    fn clamp(&self, v: I16F16) -> I16F16 {
        v.max(self.gains.out_min).min(self.gains.out_max)
    }

    #[inline]
    fn p_and_d(&mut self, error: I16F16) -> I16F16 {
        if !self.primed {
            self.prev_error = error;
            self.primed = true;
        }
        let g = &self.gains;
        let p = g.kp.saturating_mul(error);
        let d = g
            .kd_over_ts
            .saturating_mul(error.saturating_sub(self.prev_error));
        p.saturating_add(d)
    }

    /// One control period: the command for `error`.
    #[inline]
    pub fn step(&mut self, error: I16F16) -> I16F16 {
        let pd = self.p_and_d(error);
        self.integral = self.clamp(
            self.integral
                .saturating_add(self.gains.ki_ts.saturating_mul(error)),
        );
        self.prev_error = error;
        self.clamp(pd.saturating_add(self.integral))
    }

    /// Removes the fraction `decay` of the integral: on a loop without integral action
    /// (`ki = 0`) the integral holds only a bumpless transfer's offset, which must fade.
    #[inline]
    pub fn bleed(&mut self, decay: I16F16) {
        self.integral = self
            .integral
            .saturating_sub(self.integral.saturating_mul(decay));
    }

    /// Follows a command `u` applied by another controller, so that a later `step` continues
    /// from `u` without a jump (bumpless transfer by integrator tracking).
    #[inline]
    pub fn track(&mut self, error: I16F16, u: I16F16) {
        let pd = self.p_and_d(error);
        self.integral = self.clamp(u.saturating_sub(pd));
        self.prev_error = error;
    }
}

/// Chooses PID while `|error| > threshold` and the fuzzy controller otherwise. Bumpless both
/// ways: the PID tracks the fuzzy command while the fuzzy controller acts, and on the switch to
/// fuzzy the difference between the two commands is carried as an offset that decays by
/// `decay` (a fraction per period) to zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridSwitch {
    /// Error magnitude above which the PID acts.
    pub threshold: I16F16,
    /// Fraction of the transfer offset removed per period (0 < decay ≤ 1).
    pub decay: I16F16,
    fuzzy_active: bool,
    offset: I16F16,
    last: I16F16,
}

impl HybridSwitch {
    /// A switch that starts on the PID.
    pub const fn new(threshold: I16F16, decay: I16F16) -> Self {
        Self {
            threshold,
            decay,
            fuzzy_active: false,
            offset: I16F16::ZERO,
            last: I16F16::ZERO,
        }
    }

    /// True while the fuzzy controller acts.
    #[inline]
    pub fn fuzzy_active(&self) -> bool {
        self.fuzzy_active
    }

    /// One control period: `fuzzy_u` is the fuzzy controller's command for this period; the
    /// PID acts on `error` while `|error| > threshold`.
    #[inline]
    pub fn step(&mut self, error: I16F16, pid: &mut Pid, fuzzy_u: I16F16) -> I16F16 {
        let near = error.saturating_abs() <= self.threshold;
        self.step_on(near, error, pid, fuzzy_u)
    }

    /// One control period with the choice made by the caller: the fuzzy command while `near`,
    /// else the PID on `pid_input` (e.g. a velocity error, for a braking-curve far field).
    #[inline]
    pub fn step_on(
        &mut self,
        near: bool,
        pid_input: I16F16,
        pid: &mut Pid,
        fuzzy_u: I16F16,
    ) -> I16F16 {
        let error = pid_input;
        let u = if near {
            if !self.fuzzy_active {
                self.offset = self.last.saturating_sub(fuzzy_u);
            } else {
                self.offset = self
                    .offset
                    .saturating_sub(self.offset.saturating_mul(self.decay));
            }
            let u = pid.clamp(fuzzy_u.saturating_add(self.offset));
            pid.track(error, u);
            u
        } else {
            let u = pid.step(error);
            // Without integral action the tracked integral is only the transfer offset from
            // the fuzzy command: it decays as the offset the other way does (else a switch
            // away from a saturated fuzzy command biases the PID for good).
            if pid.gains.ki_ts == I16F16::ZERO {
                pid.bleed(self.decay);
            }
            u
        };
        self.fuzzy_active = near;
        self.last = u;
        u
    }

    /// Overrides this period's command (e.g. a hold band's closed valve): the decaying offset
    /// is dropped and the next changeover starts from `u`.
    #[inline]
    pub fn set_last(&mut self, u: I16F16) {
        self.offset = I16F16::ZERO;
        self.last = u;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> PidGains {
        PidGains {
            kp: I16F16::from_num(2),
            ki_ts: I16F16::from_num(0.5),
            kd_over_ts: I16F16::from_num(1),
            out_min: I16F16::from_num(-1),
            out_max: I16F16::from_num(1),
        }
    }

    #[test]
    fn pid_terms_and_saturation() {
        let mut pid = Pid::new(gains());
        // The first sample sets e_prev: p = 0.2, i = 0.05, no derivative kick.
        let u = pid.step(I16F16::from_num(0.1));
        assert!((u.to_num::<f64>() - 0.25).abs() < 1e-4, "{u}");
        // p = 0.4, i = 0.15, d = 0.1.
        let u = pid.step(I16F16::from_num(0.2));
        assert!((u.to_num::<f64>() - 0.65).abs() < 1e-4, "{u}");
        assert_eq!(pid.step(I16F16::MAX), I16F16::from_num(1));
        assert_eq!(pid.step(I16F16::MIN), I16F16::from_num(-1));
    }

    #[test]
    fn reset_drops_the_integral_and_re_primes_the_derivative() {
        let mut pid = Pid::new(gains());
        pid.step(I16F16::from_num(0.1));
        pid.step(I16F16::from_num(0.2));
        pid.reset();
        // As on the first sample: p = 0.6, i = 0.15, no derivative from the old error.
        let u = pid.step(I16F16::from_num(0.3));
        assert!((u.to_num::<f64>() - 0.75).abs() < 1e-4, "{u}");
    }

    #[test]
    fn switch_is_bumpless_both_ways() {
        let mut pid = Pid::new(gains());
        let mut sw = HybridSwitch::new(I16F16::from_num(0.05), I16F16::from_num(0.25));
        let far = sw.step(I16F16::from_num(0.2), &mut pid, I16F16::ZERO);
        assert!(!sw.fuzzy_active());
        // Switching to fuzzy with a very different fuzzy command: no jump.
        let near = sw.step(I16F16::from_num(0.04), &mut pid, I16F16::from_num(-0.5));
        assert!(sw.fuzzy_active());
        assert_eq!(near, far);
        // The offset decays towards the fuzzy command.
        let mut u = near;
        for _ in 0..60 {
            u = sw.step(I16F16::from_num(0.04), &mut pid, I16F16::from_num(-0.5));
        }
        assert!((u.to_num::<f64>() + 0.5).abs() < 1e-3, "{u}");
        // Back to PID: continues from the last command (same error as the tracking step).
        let back = sw.step(I16F16::from_num(0.04) + I16F16::from_num(0.02), &mut pid, u);
        assert!((back - u).abs() < I16F16::from_num(0.1), "{back} vs {u}");
    }

    #[test]
    fn a_p_only_loop_forgets_the_transfer_offset() {
        let g = PidGains {
            ki_ts: I16F16::ZERO,
            ..gains()
        };
        let mut pid = Pid::new(g);
        let mut sw = HybridSwitch::new(I16F16::from_num(0.05), I16F16::from_num(0.1));
        // The fuzzy command was saturated the other way when the PID takes over.
        for _ in 0..200 {
            sw.step(I16F16::from_num(0.04), &mut pid, -I16F16::ONE);
        }
        let first = sw.step(I16F16::from_num(0.2), &mut pid, I16F16::ZERO);
        assert!(first < I16F16::ZERO, "bumpless: {first}");
        let mut u = first;
        for _ in 0..100 {
            u = sw.step(I16F16::from_num(0.2), &mut pid, I16F16::ZERO);
        }
        // Back to the proportional command kp·e alone.
        let p = g.kp.saturating_mul(I16F16::from_num(0.2));
        assert!((u - p).abs() < I16F16::from_num(0.01), "{u} vs {p}");
    }
}
