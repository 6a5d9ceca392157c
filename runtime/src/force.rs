//! The hybrid's force near field in fixed point (the simulator's `near = "force"`): a model of
//! the two chambers driven by the applied valve command and the measured position gives the
//! pneumatic force; a friction model on that force gives the carriage's speed and whether it
//! sticks; a payload and load fit per move; and the law that turns the regulator's force demand
//! into a valve command. Integer-only, saturating, no panic path, like the rest of the runtime.
//!
//! Units: pressures in bar, volumes in cm³, air masses in mg, temperatures in K, forces in N,
//! positions in m, all `I32F32`. The constants (including the flow function's and the Stribeck
//! curve's tables) are computed off line by `fuzzyc` from the drive's hardware.

use crate::drive::{isqrt, narrow, wide};
use fixed::types::{I16F16, I32F32};

/// Points of the flow-function table (over `√(1 − p_d/p_u)` up to the critical ratio).
pub const FLOW_POINTS: usize = 33;
/// Points of the Stribeck table (`exp(−q²)` for `q = v/v_s` in `[0, STRIBECK_SPAN]`).
pub const STRIBECK_POINTS: usize = 33;
/// The Stribeck table's span in units of the Stribeck speed (beyond it the term is 0).
pub const STRIBECK_SPAN: i32 = 3;
/// Longest measurement filter the motion model can mirror (samples).
pub const MAX_AVG: usize = 32;

/// `x` limited to `[lo, hi]` (`hi` wins if the bounds cross; `Ord::clamp` would panic).
#[inline]
fn within(x: I32F32, lo: I32F32, hi: I32F32) -> I32F32 {
    x.max(lo).min(hi)
}

/// `a / b`, or `fallback` when `b` is zero or the quotient overflows.
#[inline]
fn div_or(a: I32F32, b: I32F32, fallback: I32F32) -> I32F32 {
    a.checked_div(b).unwrap_or(fallback)
}

/// `√x` for `x ≥ 0` (0 for negative `x`).
#[inline]
fn sqrt(x: I32F32) -> I32F32 {
    let bits = x.to_bits();
    if bits <= 0 {
        return I32F32::ZERO;
    }
    // √(X·2⁻³²) = √X·2⁻¹⁶, i.e. I32F32 bits isqrt(X)·2¹⁶ (X < 2⁶³, so the root < 2³²).
    I32F32::from_bits((isqrt(bits as u64) as i64) << 16)
}

/// `√x` for `0 ≤ x ≤ 1` at full precision (`isqrt(X·2³²)`).
#[inline]
fn sqrt_unit(x: I32F32) -> I32F32 {
    let bits = x.to_bits().clamp(0, (1i64 << 32) - 1) as u64;
    I32F32::from_bits(isqrt(bits << 32) as i64)
}

/// Linear interpolation in a table over `[0, (N − 1)/scale]`: `table[i] + frac·(table[i+1] −
/// table[i])` at `t = x·scale`; the last entry beyond it.
#[inline]
fn lookup<const N: usize>(table: &[I32F32; N], scale: I32F32, x: I32F32) -> I32F32 {
    let t = x.saturating_mul(scale).max(I32F32::ZERO);
    let i = t.to_bits() >> 32;
    let last = table.last().copied().unwrap_or(I32F32::ZERO);
    if i >= (N as i64) - 1 {
        return last;
    }
    let frac = t.frac();
    let i = i as usize;
    match (table.get(i), table.get(i + 1)) {
        (Some(&a), Some(&b)) => a.saturating_add(frac.saturating_mul(b.saturating_sub(a))),
        _ => last,
    }
}

/// The chamber model's constants (see the module's units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberConstants {
    /// Euler substeps per control period (at least 1).
    pub steps: u8,
    /// 1/`steps`.
    pub inv_steps: I32F32,
    /// Substep, s.
    pub h: I32F32,
    /// Substep over the spool's time constant.
    pub h_over_tau: I32F32,
    /// Spool dead zone (fraction of full travel) and 1/(1 − dead zone).
    pub dz: I32F32,
    /// 1/(1 − `dz`).
    pub inv_open: I32F32,
    /// Piston area as cm³ of chamber volume per m of travel.
    pub area: I32F32,
    /// Dead volumes, cm³.
    pub v0: [I32F32; 2],
    /// Stroke, m.
    pub stroke: I32F32,
    /// Supply and exhaust pressure, bar.
    pub p_supply: I32F32,
    /// Exhaust (ambient) pressure, bar.
    pub p_exhaust: I32F32,
    /// Supply (and wall) temperature, K, and 1/√ of it.
    pub t_supply: I32F32,
    /// 1/√`t_supply`.
    pub inv_sqrt_t_supply: I32F32,
    /// Mass flow at full opening and choked flow per bar/√K of upstream state, mg/s.
    pub flow_gain: I32F32,
    /// The flow function over its choked value at `s = √(1 − r)`, `s = j·s_crit/(N − 1)`.
    pub flow: [I32F32; FLOW_POINTS],
    /// `(FLOW_POINTS − 1)/s_crit`.
    pub flow_scale: I32F32,
    /// Below `1 − r_lam` (of `1 − r`) the flow function is the laminar patch
    /// `lam_slope·(1 − r)`.
    pub one_minus_r_lam: I32F32,
    /// Slope of the laminar patch.
    pub lam_slope: I32F32,
    /// Null leakage: the opening (as a share of the full one) every metering edge has
    /// whatever the spool does.
    pub leak: I32F32,
    /// The chambers' gas law: the energy equation (temperatures from the state, heat exchange
    /// with the wall); `false`, a polytropic law at the supply temperature (Richer &
    /// Hurmuzlu; isothermal is its exponents all 1).
    pub energy: bool,
    /// Bar per (mg·K/cm³) of inflow: `k·R·1e-5` (energy: of inflow and outflow), polytropic
    /// `α_in·R·1e-5`.
    pub c_flow: I32F32,
    /// Polytropic only: bar per (mg·K/cm³) of outflow, `α_out·R·1e-5`.
    pub c_out: I32F32,
    /// The compression's exponent: the heat-capacity ratio `k` (energy), `α_v` (polytropic).
    pub k: I32F32,
    /// `(k − 1)·10`: bar per (J/cm³).
    pub c_heat: I32F32,
    /// Wall heat transfer, W/K: `heat[0] + heat[1]·V` (V in cm³).
    pub heat: [I32F32; 2],
    /// `1e5/R`: T = `c_temp`·p·V/m.
    pub c_temp: I32F32,
    /// Force per bar of pressure difference, N.
    pub force_per_bar: I32F32,
}

/// The two chambers of the drive, integrated from the applied command and the position (the
/// volume change comes from the position change, so a corrected position compresses the
/// model's air as a real move would).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberModel {
    k: ChamberConstants,
    p: [I32F32; 2],
    m: [I32F32; 2],
    s: I32F32,
    x: I32F32,
    primed: bool,
}

impl ChamberModel {
    /// Chambers at pressures `p_start` (bar), at the supply temperature, at the first call's
    /// position.
    #[inline]
    pub const fn new(k: ChamberConstants, p_start: [I32F32; 2]) -> Self {
        Self {
            k,
            p: p_start,
            m: [I32F32::ZERO; 2],
            s: I32F32::ZERO,
            x: I32F32::ZERO,
            primed: false,
        }
    }

    #[inline]
    fn volumes(&self, x: I32F32) -> [I32F32; 2] {
        let k = &self.k;
        [
            k.v0[0].saturating_add(k.area.saturating_mul(x)),
            k.v0[1].saturating_add(k.area.saturating_mul(k.stroke.saturating_sub(x))),
        ]
    }

    /// Mass flow through an edge opened `open` (0…1) from upstream `(p_u, 1/√T_u)` to `p_d`,
    /// mg/s.
    #[inline]
    fn flow(&self, open: I32F32, p_u: I32F32, inv_sqrt_t: I32F32, p_d: I32F32) -> I32F32 {
        let k = &self.k;
        if open <= I32F32::ZERO {
            return I32F32::ZERO;
        }
        let r = div_or(p_d, p_u, I32F32::ONE);
        let one_minus_r = I32F32::ONE
            .saturating_sub(r)
            .clamp(I32F32::ZERO, I32F32::ONE);
        let g = if one_minus_r < k.one_minus_r_lam {
            k.lam_slope.saturating_mul(one_minus_r)
        } else {
            lookup(&k.flow, k.flow_scale, sqrt_unit(one_minus_r))
        };
        k.flow_gain
            .saturating_mul(open)
            .saturating_mul(p_u)
            .saturating_mul(g)
            .saturating_mul(inv_sqrt_t)
    }

    /// One period: `u` the command applied over it, `x` the position at its end (m, limited to
    /// the stroke). Returns the pneumatic force `A·(p1 − p2)`, N.
    #[inline]
    pub fn update(&mut self, u: I16F16, x: I32F32) -> I32F32 {
        let k = self.k;
        // A measurement beyond the stroke is noise (the carriage cannot be there); outside it
        // a chamber's volume would be negative.
        let x = within(x, I32F32::ZERO, k.stroke);
        if !self.primed {
            let vol = self.volumes(x);
            let p = self.p;
            self.m = core::array::from_fn(|i| {
                div_or(
                    k.c_temp.saturating_mul(p[i]).saturating_mul(vol[i]),
                    k.t_supply,
                    I32F32::ZERO,
                )
            });
            self.x = x;
            self.primed = true;
        }
        let u = wide(u);
        let x0 = self.x;
        let dx = x.saturating_sub(x0).saturating_mul(k.inv_steps);
        let dvol = k.area.saturating_mul(dx);
        let half = I32F32::from_bits(1 << 31);
        let tiny = I32F32::from_bits(1 << 12);
        for j in 0..k.steps {
            let xj = x0.saturating_add(
                dx.saturating_mul(I32F32::from_bits(i64::from(j) << 32).saturating_add(half)),
            );
            let vol = self.volumes(xj);
            let (p, m) = (self.p, self.m);
            let temp: [I32F32; 2] = core::array::from_fn(|i| {
                if k.energy {
                    div_or(
                        k.c_temp.saturating_mul(p[i]).saturating_mul(vol[i]),
                        m[i],
                        k.t_supply,
                    )
                } else {
                    k.t_supply
                }
            });
            let inv_sqrt_t: [I32F32; 2] =
                core::array::from_fn(|i| div_or(I32F32::ONE, sqrt(temp[i]), k.inv_sqrt_t_supply));
            // The spool past its dead zone: positive fills chamber 1 and exhausts chamber 2.
            let past = self
                .s
                .saturating_abs()
                .saturating_sub(k.dz)
                .max(I32F32::ZERO);
            let open = past.saturating_mul(k.inv_open);
            // Edges P→1 and 2→R open with a positive spool, P→2 and 1→R with a negative
            // one; the leak keeps every edge open by `leak`.
            let (pos, neg) = if self.s.is_negative() {
                (k.leak, open.saturating_add(k.leak))
            } else {
                (open.saturating_add(k.leak), k.leak)
            };
            let supply = [pos, neg];
            let exhaust = [neg, pos];
            let inflow: [I32F32; 2] = core::array::from_fn(|i| {
                self.flow(supply[i], k.p_supply, k.inv_sqrt_t_supply, self.p[i])
            });
            let outflow: [I32F32; 2] = core::array::from_fn(|i| {
                self.flow(exhaust[i], self.p[i], inv_sqrt_t[i], k.p_exhaust)
            });
            let dvols = [dvol, dvol.saturating_neg()];
            let next: [(I32F32, I32F32); 2] = core::array::from_fn(|i| {
                let rate = if k.energy {
                    let heat = k.heat[0]
                        .saturating_add(k.heat[1].saturating_mul(vol[i]))
                        .saturating_mul(k.t_supply.saturating_sub(temp[i]));
                    k.c_flow
                        .saturating_mul(
                            inflow[i]
                                .saturating_mul(k.t_supply)
                                .saturating_sub(outflow[i].saturating_mul(temp[i])),
                        )
                        .saturating_add(k.c_heat.saturating_mul(heat))
                } else {
                    k.c_flow
                        .saturating_mul(inflow[i])
                        .saturating_sub(k.c_out.saturating_mul(outflow[i]))
                        .saturating_mul(k.t_supply)
                };
                let compression = div_or(
                    k.k.saturating_mul(p[i]).saturating_mul(dvols[i]),
                    vol[i],
                    I32F32::ZERO,
                );
                let dp = div_or(rate.saturating_mul(k.h), vol[i], I32F32::ZERO)
                    .saturating_sub(compression);
                let dm = inflow[i].saturating_sub(outflow[i]).saturating_mul(k.h);
                (
                    within(p[i].saturating_add(dp), k.p_exhaust, k.p_supply),
                    m[i].saturating_add(dm).max(tiny),
                )
            });
            self.p = next.map(|(p, _)| p);
            self.m = next.map(|(_, m)| m);
            self.s = self
                .s
                .saturating_add(k.h_over_tau.saturating_mul(u.saturating_sub(self.s)));
        }
        self.x = x;
        self.force()
    }

    /// The model's pneumatic force, N.
    #[inline]
    pub fn force(&self) -> I32F32 {
        self.k
            .force_per_bar
            .saturating_mul(self.p[0].saturating_sub(self.p[1]))
    }

    /// The chamber pressures, bar.
    #[inline]
    pub fn pressures(&self) -> [I32F32; 2] {
        self.p
    }
}

/// The motion model's and force law's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceConstants {
    /// Control period, s.
    pub ts: I32F32,
    /// Motion model: substeps per period and the substep, s.
    pub steps: u8,
    /// Motion model substep, s.
    pub h: I32F32,
    /// Friction: breakaway and Coulomb force, N.
    pub f_static: I32F32,
    /// Coulomb friction, N.
    pub f_coulomb: I32F32,
    /// `f_static − f_coulomb`, N.
    pub f_stribeck: I32F32,
    /// `STRIBECK_POINTS − 1` over `STRIBECK_SPAN` Stribeck speeds: table index per m/s.
    pub stribeck_scale: I32F32,
    /// `exp(−q²)` at `q = j·STRIBECK_SPAN/(STRIBECK_POINTS − 1)`.
    pub stribeck: [I32F32; STRIBECK_POINTS],
    /// Viscous friction, N s/m.
    pub b_viscous: I32F32,
    /// Correction gains: position (fraction), speed (1/s).
    pub l_x: I32F32,
    /// Speed correction, 1/s.
    pub l_v: I32F32,
    /// Length of the measurement's moving average (1…`MAX_AVG`) and 1/length.
    pub n_avg: u8,
    /// 1/`n_avg`.
    pub inv_n_avg: I32F32,
    /// Lag of that average, s.
    pub lag: I32F32,
    /// Payload: initial guess and bounds, kg.
    pub mass: I32F32,
    /// Lower bound, kg.
    pub mass_min: I32F32,
    /// Upper bound, kg.
    pub mass_max: I32F32,
    /// Periods of each move the payload and load are fitted over.
    pub mass_window: u16,
    /// The fitted load within ±`load_band` is dropped; bound `load_max`, N.
    pub load_band: I32F32,
    /// Bound of the load, N.
    pub load_max: I32F32,
    /// The drive model's load, N: the load until the first move's fit measures one.
    pub load: I32F32,
    /// Force demand per unit regulator output, N (for a payload up to the model's).
    pub f_scale: I32F32,
    /// 1 / the model's moving mass, 1/kg: a fitted payload `m̂` above it raises the force per
    /// unit of the regulator's output by `√(m̂/m)` while the regulator brakes.
    pub inv_model_mass: I32F32,
    /// Valve command per newton of force error.
    pub force_gain: I32F32,
    /// Rise of the force demand per period while sticking, N.
    pub force_step: I32F32,
    /// Hold band on the averaged error, m.
    pub hold: I16F16,
    /// In the hold the force is brought within ±this before the valve closes, N.
    pub hold_force: I32F32,
    /// The largest valve command of that adjustment (the hold is entered gently).
    pub hold_u: I16F16,
    /// A hold lasts while the averaged error stays inside ±this, m.
    pub release: I16F16,
    /// A carriage that has stuck for `stall` periods inside ±this is held too, m.
    pub stall_band: I16F16,
    /// Periods of sticking after which a carriage inside ±`release` is held.
    pub stall: u32,
    /// Below this model speed the carriage counts as sticking, m/s.
    pub stick_speed: I32F32,
    /// Near-field periods without a hold, counted while the averaged error is outside the
    /// stall band, after which the valve near field takes over until the carriage leaves the
    /// near field (`force_patience`). A carriage creeping in inside the band is left to the
    /// stall's hold: the valve near field's own hold would close the valve on the trapped
    /// force, which then breaks the carriage away past its target.
    pub patience: u32,
    /// The speed estimate beyond which its sign is the direction of motion in the fit, m/s.
    pub sure_speed: I32F32,
    /// The model's speed is checked against the speed observer's above this observed speed
    /// (m/s), where the observer's noise is a few per cent of it ([`ModelTrust`]).
    pub trust_speed: I32F32,
    /// The motion model is not trusted for a move's near field once its speed has been off
    /// the observer's by more than this share of it, on average over [`TRUST_PERIODS`]
    /// periods (0: always trusted).
    pub trust_ratio: I32F32,
}

impl ForceConstants {
    #[inline]
    fn stribeck(&self, v: I32F32) -> I32F32 {
        let e = lookup(&self.stribeck, self.stribeck_scale, v.saturating_abs());
        self.f_coulomb
            .saturating_add(self.f_stribeck.saturating_mul(e))
    }
}

/// Sign of `x` as ±1 (+1 for 0), `I32F32`.
#[inline]
fn sign(x: I32F32) -> I32F32 {
    if x.is_negative() {
        I32F32::NEG_ONE
    } else {
        I32F32::ONE
    }
}

/// The carriage under a force and the friction model, corrected by the filtered measurement
/// (against the same moving average of the model's positions). Its speed is exactly 0 while
/// the model says the carriage sticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionModel {
    x: I32F32,
    v: I32F32,
    ring: [I32F32; MAX_AVG],
    next: u8,
    primed: bool,
}

impl Default for MotionModel {
    #[inline]
    fn default() -> Self {
        Self::new()
    }
}

impl MotionModel {
    /// At rest at the first sample.
    #[inline]
    pub const fn new() -> Self {
        Self {
            x: I32F32::ZERO,
            v: I32F32::ZERO,
            ring: [I32F32::ZERO; MAX_AVG],
            next: 0,
            primed: false,
        }
    }

    /// One period under force `f` (N) with 1/payload `inv_m` (1/kg), then the correction by
    /// `z` (the filtered measurement, m). Returns the speed, m/s.
    #[inline]
    pub fn update(&mut self, k: &ForceConstants, z: I32F32, f: I32F32, inv_m: I32F32) -> I32F32 {
        let n = usize::from(k.n_avg).clamp(1, MAX_AVG);
        if !self.primed {
            self.x = z;
            self.ring = [z; MAX_AVG];
            self.primed = true;
            return I32F32::ZERO;
        }
        let half_h = I32F32::from_bits(k.h.to_bits() >> 1);
        let nudge = I32F32::from_bits(4);
        for _ in 0..k.steps {
            if self.v == I32F32::ZERO {
                if f.saturating_abs() > k.f_static {
                    self.v = if f.is_negative() { -nudge } else { nudge };
                }
            } else {
                let a = f
                    .saturating_sub(sign(self.v).saturating_mul(k.stribeck(self.v)))
                    .saturating_sub(k.b_viscous.saturating_mul(self.v))
                    .saturating_mul(inv_m);
                let v = self.v.saturating_add(a.saturating_mul(k.h));
                self.x = self
                    .x
                    .saturating_add(half_h.saturating_mul(self.v.saturating_add(v)));
                let reversed = v.is_negative() != self.v.is_negative() || v == I32F32::ZERO;
                self.v = if reversed && f.saturating_abs() <= k.f_static {
                    I32F32::ZERO
                } else {
                    v
                };
            }
        }
        let slot = usize::from(self.next) % n;
        if let Some(x) = self.ring.get_mut(slot) {
            *x = self.x;
        }
        self.next = ((slot + 1) % n) as u8;
        let mean = self
            .ring
            .iter()
            .take(n)
            .fold(I32F32::ZERO, |s, x| s.saturating_add(*x))
            .saturating_mul(k.inv_n_avg);
        let corr = k.l_x.saturating_mul(z.saturating_sub(mean));
        self.x = self.x.saturating_add(corr);
        for x in self.ring.iter_mut().take(n) {
            *x = x.saturating_add(corr);
        }
        if self.v != I32F32::ZERO {
            self.v = self
                .v
                .saturating_add(k.l_v.saturating_mul(z.saturating_sub(mean)));
        }
        self.v
    }
}

/// The payload and a constant load force, fitted over the first `mass_window` periods of a
/// move by least squares on `∬(F − F_f) dt² = m·Δx − F_load·t²/2` (displacement and time from
/// breakaway; the double integral and `t²/2` averaged like the measurement).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassEstimate {
    i1: I32F32,
    i2: I32F32,
    t: I32F32,
    ring: [(I32F32, I32F32); MAX_AVG],
    next: u8,
    x0: I32F32,
    sums: [I32F32; 5],
    moving: bool,
    /// The speed the move started at (0: from rest).
    v0: I32F32,
    periods: u16,
    mass: I32F32,
    load: I32F32,
}

/// The fit's current values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// Payload, kg.
    pub mass: I32F32,
    /// 1/payload, 1/kg.
    pub inv_mass: I32F32,
    /// Load along +x, N.
    pub load: I32F32,
}

impl MassEstimate {
    /// No move yet: the initial guess and the model's load.
    #[inline]
    pub const fn new(k: &ForceConstants) -> Self {
        Self {
            i1: I32F32::ZERO,
            i2: I32F32::ZERO,
            t: I32F32::ZERO,
            ring: [(I32F32::ZERO, I32F32::ZERO); MAX_AVG],
            next: 0,
            x0: I32F32::ZERO,
            sums: [I32F32::ZERO; 5],
            moving: false,
            v0: I32F32::ZERO,
            periods: u16::MAX,
            mass: k.mass,
            load: k.load,
        }
    }

    /// Whether this move's fit is done (and so the payload the motion model runs on).
    #[inline]
    pub const fn fitted(&self, k: &ForceConstants) -> bool {
        self.periods >= k.mass_window
    }

    /// A move starts at filtered position `z` (m) with the carriage at speed `v0` (m/s; 0: at
    /// rest, and the fit starts at breakaway).
    #[inline]
    pub fn restart(&mut self, z: I32F32, v0: I32F32) {
        self.i1 = I32F32::ZERO;
        self.i2 = I32F32::ZERO;
        self.t = I32F32::ZERO;
        self.ring = [(I32F32::ZERO, I32F32::ZERO); MAX_AVG];
        self.next = 0;
        self.x0 = z;
        self.sums = [I32F32::ZERO; 5];
        self.moving = v0 != I32F32::ZERO;
        self.v0 = v0;
        self.periods = 0;
    }

    /// One period: the force over it (N), a speed estimate (m/s, for the friction), the
    /// filtered position (m).
    #[inline]
    pub fn update(&mut self, k: &ForceConstants, f: I32F32, v: I32F32, z: I32F32) -> Payload {
        if self.periods < k.mass_window {
            self.fit(k, f, v, z);
        }
        Payload {
            mass: self.mass,
            inv_mass: div_or(I32F32::ONE, self.mass, I32F32::ONE),
            load: self.load,
        }
    }

    #[inline]
    fn fit(&mut self, k: &ForceConstants, f: I32F32, v: I32F32, z: I32F32) {
        let n = usize::from(k.n_avg).clamp(1, MAX_AVG);
        self.periods = self.periods.saturating_add(1);
        let was_moving = self.moving;
        self.moving |= f.saturating_add(self.load).saturating_abs() > k.f_static;
        if self.moving && !was_moving {
            // The integrals start at breakaway, and so does the displacement: the rest before
            // it says nothing of the payload, and the position at the move's start is the
            // sensor filter's first (unaveraged) sample when the move starts with the run.
            self.x0 = z;
            self.sums = [I32F32::ZERO; 5];
        }
        if self.moving {
            let dir = if v.saturating_abs() > k.sure_speed {
                sign(v)
            } else {
                sign(f)
            };
            let net = f
                .saturating_sub(k.f_coulomb.saturating_mul(dir))
                .saturating_sub(k.b_viscous.saturating_mul(v));
            let i1 = self.i1.saturating_add(net.saturating_mul(k.ts));
            let half_ts = I32F32::from_bits(k.ts.to_bits() >> 1);
            self.i2 = self
                .i2
                .saturating_add(half_ts.saturating_mul(self.i1.saturating_add(i1)));
            self.i1 = i1;
            self.t = self.t.saturating_add(k.ts);
        }
        let tau = I32F32::from_bits(self.t.saturating_mul(self.t).to_bits() >> 1).saturating_neg();
        let slot = usize::from(self.next) % n;
        if let Some(e) = self.ring.get_mut(slot) {
            *e = (self.i2, tau);
        }
        self.next = ((slot + 1) % n) as u8;
        let (y, tau) = self
            .ring
            .iter()
            .take(n)
            .fold((I32F32::ZERO, I32F32::ZERO), |(a, b), (y, t)| {
                (a.saturating_add(*y), b.saturating_add(*t))
            });
        let (y, tau) = (
            y.saturating_mul(k.inv_n_avg),
            tau.saturating_mul(k.inv_n_avg),
        );
        // A move that starts at speed v0 coasts v0·t of its displacement.
        let dx = z
            .saturating_sub(self.x0)
            .saturating_sub(self.v0.saturating_mul(self.t));
        let s = &mut self.sums;
        s[0] = s[0].saturating_add(dx.saturating_mul(dx));
        s[1] = s[1].saturating_add(dx.saturating_mul(tau));
        s[2] = s[2].saturating_add(tau.saturating_mul(tau));
        s[3] = s[3].saturating_add(dx.saturating_mul(y));
        s[4] = s[4].saturating_add(tau.saturating_mul(y));
        // Fit once the carriage has moved a few millimetres (10 mm² summed).
        if s[0] > I32F32::from_bits(42_950) {
            let scale = s[0].saturating_mul(s[2]);
            let det = scale.saturating_sub(s[1].saturating_mul(s[1]));
            if det > I32F32::from_bits(scale.to_bits() >> 20) && det > I32F32::ZERO {
                let mass = div_or(
                    s[3].saturating_mul(s[2])
                        .saturating_sub(s[4].saturating_mul(s[1])),
                    det,
                    self.mass,
                );
                self.mass = within(mass, k.mass_min, k.mass_max);
                let load = div_or(
                    s[0].saturating_mul(s[4])
                        .saturating_sub(s[1].saturating_mul(s[3])),
                    det,
                    I32F32::ZERO,
                );
                let beyond = load
                    .saturating_abs()
                    .saturating_sub(k.load_band)
                    .max(I32F32::ZERO);
                self.load = sign(load).saturating_mul(beyond);
                self.load = within(self.load, k.load_max.saturating_neg(), k.load_max);
            } else {
                self.mass = within(div_or(s[3], s[0], self.mass), k.mass_min, k.mass_max);
            }
        }
    }
}

/// Periods of the motion model's speed check ([`ModelTrust`]).
pub const TRUST_PERIODS: usize = 32;

/// Whether the force law may brake on the motion model in this move's near field. The model's
/// speed comes from the chamber model's force; on a drive unlike the model (other chamber
/// thermodynamics, a wider or narrower valve, leakage) that force is wrong by tens of newtons,
/// and the model enters the near field at a third of the carriage's speed: the force law then
/// pushes on where it should brake. The speed observer reads the true speed to a few per cent
/// above `trust_speed`. Over the last [`TRUST_PERIODS`] such periods after the move's payload
/// fit, a model whose speed was off by more than `trust_ratio` of the observer's on average
/// is not trusted: the valve near field, which needs no model, takes the near field until
/// the next move. Judged in the far field only, so the near field keeps one field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelTrust {
    /// |observer − model| and |observer| of the last periods checked, m/s.
    ring: [(I32F32, I32F32); TRUST_PERIODS],
    next: u8,
    filled: u8,
    distrusted: bool,
}

impl Default for ModelTrust {
    fn default() -> Self {
        Self::new()
    }
}

impl ModelTrust {
    /// Nothing checked yet: trusted.
    #[inline]
    pub const fn new() -> Self {
        Self {
            ring: [(I32F32::ZERO, I32F32::ZERO); TRUST_PERIODS],
            next: 0,
            filled: 0,
            distrusted: false,
        }
    }

    /// One period: the observer's and the motion model's speed (m/s), and whether the move's
    /// payload fit is done (before it the model runs on a guessed payload).
    #[inline]
    pub fn update(&mut self, k: &ForceConstants, v_obs: I32F32, v_model: I32F32, fitted: bool) {
        let speed = v_obs.saturating_abs();
        if !fitted || speed <= k.trust_speed {
            return;
        }
        let slot = usize::from(self.next) % TRUST_PERIODS;
        if let Some(e) = self.ring.get_mut(slot) {
            *e = (v_obs.saturating_sub(v_model).saturating_abs(), speed);
        }
        self.next = ((slot + 1) % TRUST_PERIODS) as u8;
        self.filled = self.filled.saturating_add(1).min(TRUST_PERIODS as u8);
    }

    /// In the far field, each period: the verdict the next near field keeps.
    #[inline]
    pub fn judge(&mut self, k: &ForceConstants) {
        let (off, speed) = self
            .ring
            .iter()
            .fold((I32F32::ZERO, I32F32::ZERO), |(a, b), (o, v)| {
                (a.saturating_add(*o), b.saturating_add(*v))
            });
        self.distrusted = k.trust_ratio > I32F32::ZERO
            && usize::from(self.filled) == TRUST_PERIODS
            && off > k.trust_ratio.saturating_mul(speed);
    }

    /// Whether the motion model is not to be trusted.
    #[inline]
    pub const fn distrusted(&self) -> bool {
        self.distrusted
    }
}

/// The near field's command: the valve command before the dead-zone inverse, and whether it
/// holds (valve closed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceCommand {
    /// Valve command.
    pub u: I16F16,
    /// Holding (the carriage sticks inside the hold band).
    pub hold: bool,
}

/// A hold that lasts a quarter of `stall` means the carriage has settled at its target.
#[inline]
pub const fn settle_periods(stall: u32) -> u32 {
    stall / 4
}

/// Periods at the start of a hold whose mean error says where the carriage was held (0.5 mm /
/// √64 ≈ 0.06 mm of sensor noise): a carriage the trapped air pushes creeps away from it, and
/// a longer mean would follow it.
pub const HOLD_REF_PERIODS: u32 = 64;

/// Periods at the start of a hold whose mean error says where the carriage rests (≈ 0.02 mm
/// of sensor noise); its sums stay far inside `i64`.
pub const HOLD_MEAN_PERIODS: u32 = 1024;

/// Periods after a settled carriage's hold ends whose command, while the motion model moves,
/// stays within ±`hold_u`: long enough for the force law's first answer to a drift out of the
/// hold band (the Coulomb step), short enough that a carriage that really moves is corrected
/// with full authority after it (a cap on every later correction, tried, left a low-friction
/// drive oscillating ±1 mm at the cap).
pub const GENTLE_PERIODS: u32 = 5;

/// The force law: while the carriage sticks, the force demand rises from the present force
/// toward the target until it breaks away; while it moves, the demand is Coulomb friction plus
/// the regulator's output; an inner loop tracks the demand with the valve.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForceNear {
    sticking: bool,
    holding: bool,
    /// Settled at this move's target once (held for [`settle_periods`]): the first
    /// [`GENTLE_PERIODS`] of a later correction stay within ±`hold_u` while the model moves.
    held: bool,
    /// Periods of the present hold.
    hold_periods: u32,
    /// Sums of the error's raw bits over the present hold's first [`HOLD_MEAN_PERIODS`] and
    /// first [`HOLD_REF_PERIODS`] periods, and the periods summed: where the carriage rests,
    /// and where it was held.
    hold_sum: i64,
    hold_ref: i64,
    hold_n: u32,
    /// Periods since the last hold.
    since_hold: u32,
    stalled: u32,
    settled_at: I16F16,
    demand: I32F32,
}

impl ForceNear {
    /// Leaves the near field.
    #[inline]
    pub fn reset(&mut self) {
        self.sticking = false;
        self.holding = false;
        self.held = false;
        self.hold_periods = 0;
        self.since_hold = 0;
        self.stalled = 0;
        self.demand = I32F32::ZERO;
    }

    /// `e` the error, `avg` its slow average (m), `v` the motion model's speed (m/s), `f` the
    /// force (N), `regulator` the regulator's output for (e, −v).
    #[inline]
    pub fn step(
        &mut self,
        k: &ForceConstants,
        e: I16F16,
        avg: I16F16,
        v: I32F32,
        f: I32F32,
        regulator: I16F16,
    ) -> ForceCommand {
        let a = avg.saturating_abs();
        // A hold ends when the averaged error leaves ±release and the carriage has either
        // moved (the average is more than the stall band from where it was held, the mean
        // error of the hold's first HOLD_REF_PERIODS) or rests outside the bar (the mean
        // error of its first HOLD_MEAN_PERIODS beyond halfway from the stall band to release);
        // a carriage held inside the bar is not released by the average's noise alone.
        // |avg·r − Σe| and |Σe| against bounds × periods: no division.
        if self.holding && a >= k.release {
            let n = i64::from(self.hold_n);
            let r = i64::from(self.hold_n.min(HOLD_REF_PERIODS));
            let band = i64::from(k.stall_band.to_bits());
            let moved = i64::from(avg.to_bits())
                .saturating_mul(r)
                .saturating_sub(self.hold_ref)
                .saturating_abs()
                >= band.saturating_mul(r);
            let outside = self.hold_sum.saturating_abs().saturating_mul(2)
                >= band
                    .saturating_add(i64::from(k.release.to_bits()))
                    .saturating_mul(n);
            self.holding = !(moved || outside);
        }
        // Settled: the average has stayed inside ±stall_band for `stall` periods without
        // drifting by ±hold since the count began, whatever the motion model says (the chamber
        // model's force can break it away while the carriage rests; a carriage the trapped air
        // breaks away drifts, and is not settled). A hold lasts until it ends as above: the
        // valve stays closed while the motion model sticks or the carriage is settled, and
        // the force law acts in between.
        if a < k.stall_band
            && (self.stalled == 0 || avg.saturating_sub(self.settled_at).saturating_abs() < k.hold)
        {
            if self.stalled == 0 {
                self.settled_at = avg;
            }
            self.stalled = self.stalled.saturating_add(1);
        } else {
            self.stalled = 0;
        }
        let sticks = v.saturating_abs() < k.stick_speed;
        if sticks && !self.sticking {
            self.demand = f;
        }
        self.sticking = sticks;
        if (sticks && (self.holding || a < k.hold)) || self.stalled >= k.stall {
            // After the hold the demand starts from the force then; and the force is first
            // brought within ±hold_force (well inside static friction) before the valve
            // closes, or the air's thermal drift breaks the carriage away. Once held, the
            // valve stays closed until the hold ends (the force estimate's noise would
            // otherwise chatter the valve).
            self.demand = f;
            if !self.holding && f.saturating_abs() > k.hold_force {
                let target = sign(f).saturating_mul(k.hold_force);
                let u = narrow(k.force_gain.saturating_mul(target.saturating_sub(f)));
                return ForceCommand {
                    // `min`/`max`, not `clamp`: no panic branch for bounds out of order.
                    u: u.max(k.hold_u.saturating_neg()).min(k.hold_u),
                    hold: false,
                };
            }
            if !self.holding {
                (self.hold_sum, self.hold_ref, self.hold_n) = (0, 0, 0);
            }
            if self.hold_n < HOLD_MEAN_PERIODS {
                let bits = i64::from(e.to_bits());
                self.hold_sum = self.hold_sum.saturating_add(bits);
                if self.hold_n < HOLD_REF_PERIODS {
                    self.hold_ref = self.hold_ref.saturating_add(bits);
                }
                self.hold_n = self.hold_n.saturating_add(1);
            }
            self.holding = true;
            self.hold_periods = self.hold_periods.saturating_add(1);
            self.since_hold = 0;
            self.held |= self.hold_periods >= settle_periods(k.stall);
            return ForceCommand {
                u: I16F16::ZERO,
                hold: true,
            };
        }
        self.hold_periods = 0;
        let demand = if sticks {
            let step = if e.is_negative() {
                k.force_step.saturating_neg()
            } else {
                k.force_step
            };
            self.demand = self.demand.saturating_add(step);
            self.demand
        } else {
            sign(v)
                .saturating_mul(k.f_coulomb)
                .saturating_add(k.f_scale.saturating_mul(wide(regulator)))
        };
        let u = narrow(k.force_gain.saturating_mul(demand.saturating_sub(f)));
        // The first periods after a settled carriage's hold ends stay within ±hold_u while the
        // motion model moves (its Coulomb step is 0.84 of full scale for a 0.6 mm drift); the
        // breakaway ramp is not capped (a carriage the trapped air pushes away needs it).
        self.since_hold = self.since_hold.saturating_add(1);
        ForceCommand {
            u: if self.held && !sticks && self.since_hold <= GENTLE_PERIODS {
                u.max(k.hold_u.saturating_neg()).min(k.hold_u)
            } else {
                u
            },
            hold: false,
        }
    }
}

/// The chamber model, the motion model, the fit and the law together, as the hybrid uses
/// them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceField {
    k: ForceConstants,
    chambers: ChamberModel,
    motion: MotionModel,
    mass: MassEstimate,
    near: ForceNear,
    force: I32F32,
    speed: I32F32,
    load: I32F32,
    /// Near-field periods outside the stall band since the last hold.
    waited: u32,
    /// The fit's payload, kg.
    payload: I32F32,
    trust: ModelTrust,
}

impl ForceField {
    /// Chambers at `p_start` (bar) when the controller starts.
    #[inline]
    pub const fn new(k: ForceConstants, chambers: ChamberConstants, p_start: [I32F32; 2]) -> Self {
        Self {
            chambers: ChamberModel::new(chambers, p_start),
            motion: MotionModel::new(),
            mass: MassEstimate::new(&k),
            near: ForceNear {
                sticking: false,
                holding: false,
                held: false,
                hold_periods: 0,
                hold_sum: 0,
                hold_ref: 0,
                hold_n: 0,
                since_hold: 0,
                stalled: 0,
                settled_at: I16F16::ZERO,
                demand: I32F32::ZERO,
            },
            force: I32F32::ZERO,
            speed: I32F32::ZERO,
            load: I32F32::ZERO,
            waited: 0,
            payload: k.mass,
            trust: ModelTrust::new(),
            k,
        }
    }

    /// Every period, before the law: `u` the command applied over the last period, `z` the
    /// filtered measurement (m), `v_obs` the speed observer's estimate (m/s), `move_start`
    /// whether a move begins now. Returns the motion model's speed (m/s).
    #[inline]
    pub fn observe(&mut self, u: I16F16, z: I16F16, v_obs: I16F16, move_start: bool) -> I32F32 {
        let k = self.k;
        let (z, v_obs) = (wide(z), wide(v_obs));
        self.force = self
            .chambers
            .update(u, z.saturating_add(k.lag.saturating_mul(v_obs)));
        if move_start {
            // A move that starts while the carriage runs (a new target the far field takes
            // from the near field) fits from that speed, not from rest.
            let v0 = if v_obs.saturating_abs() > k.sure_speed {
                v_obs
            } else {
                I32F32::ZERO
            };
            self.mass.restart(z, v0);
            self.near.held = false;
            self.trust = ModelTrust::new();
        }
        let fit = self.mass.update(&k, self.force, v_obs, z);
        self.load = fit.load;
        self.payload = fit.mass;
        self.speed = self
            .motion
            .update(&k, z, self.force.saturating_add(fit.load), fit.inv_mass);
        self.trust
            .update(&k, v_obs, self.speed, self.mass.fitted(&k));
        self.speed
    }

    /// The near field's command for error `e`, its slow average `avg` (m) and the regulator's
    /// output.
    #[inline]
    pub fn command(&mut self, e: I16F16, avg: I16F16, regulator: I16F16) -> ForceCommand {
        let f = self.force.saturating_add(self.load);
        // Braking a payload heavier than the model's takes more force (its momentum); speeding
        // it up toward the target does not need more, and raising that too fed limit cycles.
        let braking = regulator != I16F16::ZERO
            && self.speed != I32F32::ZERO
            && regulator.is_negative() != self.speed.is_negative();
        let regulator = if braking {
            // √(m̂/m), at least 1, only while braking.
            let heavier = sqrt(
                self.payload
                    .saturating_mul(self.k.inv_model_mass)
                    .max(I32F32::ONE),
            );
            narrow(heavier.saturating_mul(wide(regulator)))
        } else {
            regulator
        };
        let c = self.near.step(&self.k, e, avg, self.speed, f, regulator);
        self.waited = if c.hold {
            0
        } else if avg.saturating_abs() < self.k.stall_band {
            self.waited
        } else {
            self.waited.saturating_add(1)
        };
        c
    }

    /// Whether the valve near field has the turn: the force law has had its `patience`
    /// without bringing the carriage to a hold (until [`ForceField::leave`]), or the motion
    /// model's speed did not match the observer's before this near field ([`ModelTrust`]):
    /// in both the drive differs from the model.
    #[inline]
    pub fn valve_turn(&self) -> bool {
        self.waited > self.k.patience || self.trust.distrusted()
    }

    /// A new target: the patience starts over. It is the force law's time for one move; a
    /// new target set while the force law still worked on the last one (a retarget inside the
    /// near field, where the law does not [`ForceField::leave`]) would otherwise hand the new
    /// move to the valve near field part way in.
    #[inline]
    pub fn new_target(&mut self) {
        self.waited = 0;
    }

    /// Outside the near field, each period.
    #[inline]
    pub fn leave(&mut self) {
        self.near.reset();
        self.waited = 0;
        self.trust.judge(&self.k);
    }

    /// The estimated pneumatic force (N) and load (N).
    #[inline]
    pub fn force(&self) -> (I32F32, I32F32) {
        (self.force, self.load)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_and_lookup() {
        for x in [0.0, 1e-6, 0.25, 0.5, 0.999_999] {
            let s = sqrt_unit(I32F32::from_num(x)).to_num::<f64>();
            // The input itself rounds to 2⁻³²: 1e-6 is 1.0000037e-6.
            assert!((s - f64::sqrt(x)).abs() < 1e-8, "{x}: {s}");
        }
        for t in [200.0, 293.15, 450.0] {
            let s = sqrt(I32F32::from_num(t)).to_num::<f64>();
            assert!((s - f64::sqrt(t)).abs() < 1e-4, "{t}: {s}");
        }
        let table: [I32F32; 3] = [0.0, 1.0, 4.0].map(I32F32::from_num);
        let at =
            |x: f64| lookup(&table, I32F32::from_num(2.0), I32F32::from_num(x)).to_num::<f64>();
        assert_eq!(at(-1.0), 0.0);
        assert!((at(0.25) - 0.5).abs() < 1e-9);
        assert!((at(0.75) - 2.5).abs() < 1e-9);
        assert_eq!(at(5.0), 4.0);
    }
}
