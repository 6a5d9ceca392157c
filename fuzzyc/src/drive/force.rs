//! The hybrid's force near field in f64 (`near = "force"`): a model of the chambers gives the
//! pneumatic force, a friction model on it gives the speed and whether the carriage sticks, and
//! the regulator's output is a force demand that an inner loop tracks with the valve.
//!
//! Why: the carriage's last millimetre is decided at breakaway (20 N static against 14 N
//! Coulomb friction). A valve command cannot say how close the force is to breakaway; a force
//! estimate can, so the law raises the force slowly while the carriage sticks and drops it to
//! the regulator's demand the moment the model says it moves.
//!
//! The chamber model is the simulator's equations (`sim::plant`) on the controller's drive
//! model (its flow law, gas law and leak), driven by the controller's applied commands and the
//! lag-compensated measurement; it starts from the chamber pressures the controller is built
//! with ([`ForceParams::p_start`]). Nothing here reads the simulated state.

use crate::sim::PlantParams;
use crate::sim::plant::{self, Plant, State};
use fuzzy_runtime::force::{HOLD_MEAN_PERIODS, HOLD_REF_PERIODS, TRUST_PERIODS};

/// Longest Euler substep of the chamber model, s.
pub(crate) const CHAMBER_STEP: f64 = 125e-6;
/// Longest Euler substep of the motion model, s.
pub(crate) const MOTION_STEP: f64 = 250e-6;

/// Substeps of at most `longest` seconds per period `ts`.
pub(crate) fn substeps(ts: f64, longest: f64) -> usize {
    ((ts / longest - 1e-9).ceil() as usize).max(1)
}

/// The constants of the force near field (from `DriveParams` and the plant's hardware).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ForceParams {
    /// Chamber pressures when the controller starts, Pa.
    pub p_start: [f64; 2],
    /// Force per unit of the regulator's output, N (for a payload up to the model's).
    pub f_scale: f64,
    /// 1 / the model's moving mass, 1/kg: a fitted payload `m̂` above it raises the force per
    /// unit of the regulator's output by `√(m̂/m)` while the regulator brakes.
    pub inv_model_mass: f64,
    /// Inner loop: valve command per newton of force error.
    pub force_gain: f64,
    /// While the carriage sticks the force demand rises at this rate toward the target, N/s.
    pub force_rate: f64,
    /// Friction model: static (breakaway) and Coulomb force, N; Stribeck speed, m/s; viscous
    /// coefficient, N s/m.
    pub f_static: f64,
    pub f_coulomb: f64,
    pub v_stribeck: f64,
    pub b_viscous: f64,
    /// Motion model's correction gains on the measurement residual (position: fraction,
    /// speed: 1/s).
    pub l_x: f64,
    pub l_v: f64,
    /// Payload estimate: assumed mass before the first estimate, kg, and its bounds.
    pub mass: f64,
    pub mass_min: f64,
    pub mass_max: f64,
    /// Payload estimate: periods of each move it is fitted over.
    pub mass_window: u32,
    /// Load estimate: the part of the fitted load within ±this is dropped, N; and its bound, N.
    pub load_band: f64,
    pub load_max: f64,
    /// The model's load (`F_load`), N: the load until the first move's fit measures one.
    pub load: f64,
    /// Inside ±hold (averaged error, m) a sticking carriage is held: its force brought within
    /// ±`hold_force` (N), then the valve closed.
    pub hold: f64,
    pub hold_force: f64,
    /// The largest valve command of that adjustment: the hold is entered gently, not with a
    /// full-scale jolt.
    pub hold_u: f64,
    /// A hold lasts while the averaged error stays inside ±this, m.
    pub release: f64,
    /// A carriage stuck for `stall` periods inside ±this is held too, m.
    pub stall_band: f64,
    /// Periods of sticking after which a carriage inside ±`release` is held.
    pub stall: u32,
    /// Below this model speed the carriage counts as sticking, m/s.
    pub stick_speed: f64,
    /// Near-field periods without a hold, counted while the averaged error is outside the
    /// stall band, after which the valve near field takes over until the carriage leaves the
    /// near field (`force_patience`). A carriage creeping in inside the band is left to the
    /// stall's hold: the valve near field's own hold would close the valve on the trapped
    /// force, which then breaks the carriage away past its target.
    pub patience: u32,
    /// The motion model's speed check ([`ModelTrust`]): above this observed speed, m/s, and
    /// the share of it the model's speed may be off on average (0: always trusted).
    pub trust_speed: f64,
    pub trust_ratio: f64,
    /// Length of the measurement's moving average (periods).
    pub n_avg: usize,
    /// Lag of that average, s.
    pub lag: f64,
    /// Control period, s.
    pub ts: f64,
}

impl ForceParams {
    /// The Stribeck curve of the controller's friction model.
    pub fn stribeck(&self, v: f64) -> f64 {
        let q = v / self.v_stribeck;
        self.f_coulomb + (self.f_static - self.f_coulomb) * (-q * q).exp()
    }
}

/// The speed estimate beyond which its sign is the direction of motion in the payload fit
/// (below it, the force's sign is), and beyond which a move starts running (its fit counts
/// the coast), m/s.
pub(crate) const SURE_SPEED: f64 = 0.05;

/// The chambers of the plant model, integrated from the applied command and the position.
#[derive(Debug, Clone)]
pub(crate) struct ChamberModel {
    plant: Plant,
    y: State,
    primed: bool,
    p_start: [f64; 2],
}

impl ChamberModel {
    /// The chambers of the controller's drive model: its geometry, valve and flow law, gas
    /// law and leak, the simulator's equations (`sim::plant`).
    pub fn new(model: &PlantParams, p_start: [f64; 2]) -> Self {
        let plant = Plant::new(model);
        Self {
            y: State::zeros(),
            plant,
            primed: false,
            p_start,
        }
    }

    /// One period: `u` the command applied over it, `x` the position at its end (limited to
    /// the stroke). The volume
    /// change comes from the position change (not from a speed), so a correction of the
    /// position estimate compresses the model's air as a real move would. Returns the force
    /// `A·(p1 − p2)`, N.
    pub fn update(&mut self, u: f64, x: f64) -> f64 {
        use plant::{M1, M2, P1, P2, S, V, X};
        // A measurement beyond the stroke is noise (the carriage cannot be there); outside it
        // a chamber's volume would be negative and the model's pressures NaN.
        let x = x.clamp(0.0, self.plant.p.l);
        if !self.primed {
            self.y = self
                .plant
                .initial_state(x, 0.0, self.p_start[0], self.p_start[1], 0.0);
            self.primed = true;
        }
        let p = &self.plant.p;
        let (lo, hi) = (p.p_atm, p.p_s);
        let x0 = self.y[X];
        let n = substeps(p.ts, CHAMBER_STEP);
        let h = p.ts / n as f64;
        self.y[V] = (x - x0) / p.ts;
        for k in 0..n {
            self.y[X] = x0 + (x - x0) * (k as f64 + 0.5) / n as f64;
            let dy = self.plant.rhs(&self.y, u);
            for i in [S, P1, P2, M1, M2] {
                self.y[i] += h * dy[i];
            }
            self.y[P1] = self.y[P1].clamp(lo, hi);
            self.y[P2] = self.y[P2].clamp(lo, hi);
            self.y[M1] = self.y[M1].max(1e-12);
            self.y[M2] = self.y[M2].max(1e-12);
        }
        self.y[X] = x;
        self.force()
    }

    /// The model's pneumatic force, N.
    pub fn force(&self) -> f64 {
        self.plant.area * (self.y[plant::P1] - self.y[plant::P2])
    }
}

/// The carriage under the estimated force and the friction model, corrected by the filtered
/// measurement: speed, and exactly 0 while the model says the carriage sticks.
#[derive(Debug, Clone)]
pub(crate) struct MotionModel {
    x: f64,
    v: f64,
    ring: Vec<f64>,
    next: usize,
    primed: bool,
}

impl MotionModel {
    pub fn new(n_avg: usize) -> Self {
        Self {
            x: 0.0,
            v: 0.0,
            ring: vec![0.0; n_avg.max(1)],
            next: 0,
            primed: false,
        }
    }

    /// One period under force `f` with payload `m`, then the correction by `z` (the moving
    /// average of the measurement, compared with the same average of the model's positions).
    pub fn update(&mut self, k: &ForceParams, z: f64, f: f64, m: f64) -> f64 {
        if !self.primed {
            self.x = z;
            self.ring.fill(z);
            self.primed = true;
            return 0.0;
        }
        let n = substeps(k.ts, MOTION_STEP);
        let h = k.ts / n as f64;
        for _ in 0..n {
            if self.v == 0.0 {
                if f.abs() > k.f_static {
                    // Breakaway: the model starts moving the way the force pushes.
                    self.v = 1e-9 * f.signum();
                }
            } else {
                let a = (f - self.v.signum() * k.stribeck(self.v) - k.b_viscous * self.v) / m;
                let v = self.v + a * h;
                self.x += 0.5 * (self.v + v) * h;
                // Friction stops the carriage where the speed would change sign, unless the
                // force breaks it away at once.
                self.v = if v * self.v <= 0.0 && f.abs() <= k.f_static {
                    0.0
                } else {
                    v
                };
            }
        }
        self.ring[self.next] = self.x;
        self.next = (self.next + 1) % self.ring.len();
        let mean = self.ring.iter().sum::<f64>() / self.ring.len() as f64;
        let r = z - mean;
        self.x += k.l_x * r;
        for x in &mut self.ring {
            *x += k.l_x * r;
        }
        if self.v != 0.0 {
            self.v += k.l_v * r;
        }
        self.v
    }
}

/// The payload and a constant load force, fitted over the first `mass_window` periods of a
/// move: from `m·ẍ = F − F_f + F_load`, the position change since breakaway against the double
/// integral of the net force and the time (`∬(F − F_f) dt² = m·Δx − F_load·t²/2`), least
/// squares on both.
#[derive(Debug, Clone)]
pub(crate) struct MassEstimate {
    i1: f64,
    i2: f64,
    t: f64,
    ring: Vec<(f64, f64)>,
    next: usize,
    x0: f64,
    /// Normal equations: Σ[Δx², Δx·τ, τ²] and Σ[Δx·y, τ·y] with τ = −t²/2.
    sums: [f64; 5],
    moving: bool,
    /// The speed the move started at (0: from rest, the fit starts at breakaway).
    v0: f64,
    periods: u32,
    mass: f64,
    load: f64,
}

impl MassEstimate {
    pub fn new(k: &ForceParams) -> Self {
        Self {
            i1: 0.0,
            i2: 0.0,
            t: 0.0,
            ring: vec![(0.0, 0.0); k.n_avg.max(1)],
            next: 0,
            x0: 0.0,
            sums: [0.0; 5],
            moving: false,
            v0: 0.0,
            periods: u32::MAX,
            mass: k.mass,
            load: k.load,
        }
    }

    /// Whether this move's fit is done.
    pub fn fitted(&self, k: &ForceParams) -> bool {
        self.periods >= k.mass_window
    }

    /// A move starts at filtered position `z` with the carriage at speed `v0` (0: at rest).
    pub fn restart(&mut self, z: f64, v0: f64) {
        self.i1 = 0.0;
        self.i2 = 0.0;
        self.t = 0.0;
        self.ring.fill((0.0, 0.0));
        self.x0 = z;
        self.sums = [0.0; 5];
        self.moving = v0 != 0.0;
        self.v0 = v0;
        self.periods = 0;
    }

    /// One period: the force over it, a speed estimate (for the friction), the filtered
    /// position. Returns the current estimates (mass, load).
    pub fn update(&mut self, k: &ForceParams, f: f64, v: f64, z: f64) -> (f64, f64) {
        if self.periods >= k.mass_window {
            return (self.mass, self.load);
        }
        self.periods += 1;
        let was_moving = self.moving;
        self.moving |= (f + self.load).abs() > k.f_static;
        if self.moving && !was_moving {
            // The integrals start at breakaway, and so does the displacement: the rest before
            // it says nothing of the payload, and the position at the move's start is the
            // sensor filter's first (unaveraged) sample when the move starts with the run.
            self.x0 = z;
            self.sums = [0.0; 5];
        }
        if self.moving {
            // Until the speed estimate is clear of its noise, the carriage moves the way the
            // force pushes.
            let dir = if v.abs() > SURE_SPEED {
                v.signum()
            } else {
                f.signum()
            };
            let net = f - k.f_coulomb * dir - k.b_viscous * v;
            let i1 = self.i1 + net * k.ts;
            self.i2 += 0.5 * (self.i1 + i1) * k.ts;
            self.i1 = i1;
            self.t += k.ts;
        }
        self.ring[self.next] = (self.i2, -0.5 * self.t * self.t);
        self.next = (self.next + 1) % self.ring.len();
        let n = self.ring.len() as f64;
        let (y, tau) = self
            .ring
            .iter()
            .fold((0.0, 0.0), |(a, b), (y, t)| (a + y / n, b + t / n));
        // A move that starts at speed v0 coasts v0·t of its displacement.
        let dx = z - self.x0 - self.v0 * self.t;
        let s = &mut self.sums;
        s[0] += dx * dx;
        s[1] += dx * tau;
        s[2] += tau * tau;
        s[3] += dx * y;
        s[4] += tau * y;
        // Fit only once the carriage has moved a few millimetres (above the sensor's noise).
        if s[0] > 1e-5 {
            let det = s[0] * s[2] - s[1] * s[1];
            // As in the firmware: a determinant above 2⁻²⁰ of its scale.
            if det > s[0] * s[2] / 1_048_576.0 && det > 0.0 {
                self.mass = ((s[3] * s[2] - s[4] * s[1]) / det).clamp(k.mass_min, k.mass_max);
                // Without a load the fit scatters by a few newtons (the friction model's
                // error); only what lies beyond that counts as a load.
                let load = (s[0] * s[4] - s[1] * s[3]) / det;
                self.load = (load.signum() * (load.abs() - k.load_band).max(0.0))
                    .clamp(-k.load_max, k.load_max);
            } else {
                self.mass = (s[3] / s[0]).clamp(k.mass_min, k.mass_max);
            }
        }
        (self.mass, self.load)
    }
}

/// `fuzzy_runtime::force::ModelTrust`: whether the force law may brake on the motion model
/// in this move's near field, from the model's speed against the observer's over the last
/// `TRUST_PERIODS` periods above `trust_speed` after the payload fit.
#[derive(Debug, Clone, Default)]
pub(crate) struct ModelTrust {
    /// |observer − model| and |observer| of the periods checked, m/s.
    ring: [(f64, f64); TRUST_PERIODS],
    next: usize,
    filled: usize,
    distrusted: bool,
}

impl ModelTrust {
    /// One period: the observer's and the model's speed, and whether the move's fit is done.
    pub fn update(&mut self, k: &ForceParams, v_obs: f64, v_model: f64, fitted: bool) {
        if !fitted || v_obs.abs() <= k.trust_speed {
            return;
        }
        self.ring[self.next] = ((v_obs - v_model).abs(), v_obs.abs());
        self.next = (self.next + 1) % TRUST_PERIODS;
        self.filled = (self.filled + 1).min(TRUST_PERIODS);
    }

    /// In the far field, each period: the verdict the next near field keeps.
    pub fn judge(&mut self, k: &ForceParams) {
        let (off, speed) = self
            .ring
            .iter()
            .fold((0.0, 0.0), |(a, b), (o, v)| (a + o, b + v));
        self.distrusted =
            k.trust_ratio > 0.0 && self.filled == TRUST_PERIODS && off > k.trust_ratio * speed;
    }
}

/// The near field's force law: returns the valve command (before the dead-zone inverse) and
/// whether it holds.
#[derive(Debug, Clone, Default)]
pub(crate) struct ForceNear {
    sticking: bool,
    holding: bool,
    /// Settled at this move's target once (held for `fuzzy_runtime::force::settle_periods`):
    /// the first periods of a later correction stay within ±`hold_u` while the model moves.
    held: bool,
    /// Periods of the present hold.
    hold_periods: u32,
    /// Sums of the error over the present hold's first `HOLD_MEAN_PERIODS` and first
    /// `HOLD_REF_PERIODS` periods (m), and the periods summed: where the carriage rests, and
    /// where it was held.
    hold_sum: f64,
    hold_ref: f64,
    hold_n: u32,
    /// Periods since the last hold.
    since_hold: u32,
    stalled: u32,
    settled_at: f64,
    demand: f64,
}

impl ForceNear {
    pub fn reset(&mut self) {
        self.sticking = false;
        self.holding = false;
        self.held = false;
        self.hold_periods = 0;
        self.since_hold = 0;
        self.stalled = 0;
        self.demand = 0.0;
    }

    /// `e` the error, `avg` its slow average, `v` the motion model's speed, `f` the force
    /// estimate, `regulator` the regulator's output for (e, −v) (a force demand per `f_scale`).
    pub fn step(
        &mut self,
        k: &ForceParams,
        e: f64,
        avg: f64,
        v: f64,
        f: f64,
        regulator: f64,
    ) -> (f64, bool) {
        let a = avg.abs();
        // A hold ends when the averaged error leaves ±release and the carriage has either
        // moved (the average is more than the stall band from where it was held, the mean
        // error of the hold's first `HOLD_REF_PERIODS`) or rests outside the bar (the mean
        // error of its first `HOLD_MEAN_PERIODS` is beyond halfway from the stall band to
        // release: a hold the average's lag let begin past the target). A carriage held inside
        // the bar near the edge of the band is not released by the average's noise alone,
        // which would correct it at full scale though it never moved.
        if self.holding && a >= k.release {
            let (n, r) = (
                f64::from(self.hold_n),
                f64::from(self.hold_n.min(HOLD_REF_PERIODS)),
            );
            let moved = (avg * r - self.hold_ref).abs() >= k.stall_band * r;
            let outside = self.hold_sum.abs() >= 0.5 * (k.stall_band + k.release) * n;
            self.holding = !(moved || outside);
        }
        // Settled: the average has stayed inside ±stall_band for `stall` periods without
        // drifting by ±hold since the count began, whatever the motion model says (the chamber
        // model's force can break it away while the carriage rests; a carriage the trapped air
        // breaks away drifts, and is not settled). A hold lasts until it ends as above: the
        // valve stays closed while the motion model sticks or the carriage is settled, and
        // the force law acts in between.
        if a < k.stall_band && (self.stalled == 0 || (avg - self.settled_at).abs() < k.hold) {
            if self.stalled == 0 {
                self.settled_at = avg;
            }
            self.stalled = self.stalled.saturating_add(1);
        } else {
            self.stalled = 0;
        }
        let sticks = v.abs() < k.stick_speed;
        if sticks && !self.sticking {
            self.demand = f;
        }
        self.sticking = sticks;
        if (sticks && (self.holding || a < k.hold)) || self.stalled >= k.stall {
            // After the hold the demand starts from the force then, not from before it.
            self.demand = f;
            // The carriage stopped near breakaway: bring the force well inside static
            // friction first, or the air's drift (it relaxes to the wall temperature)
            // breaks it away with the valve closed. Held, the valve stays closed until
            // the hold ends.
            if !self.holding && f.abs() > k.hold_force {
                let u = k.force_gain * (f.signum() * k.hold_force - f);
                return (u.clamp(-k.hold_u, k.hold_u), false);
            }
            if !self.holding {
                (self.hold_sum, self.hold_ref, self.hold_n) = (0.0, 0.0, 0);
            }
            if self.hold_n < HOLD_MEAN_PERIODS {
                self.hold_sum += e;
                if self.hold_n < HOLD_REF_PERIODS {
                    self.hold_ref += e;
                }
                self.hold_n += 1;
            }
            self.holding = true;
            self.hold_periods = self.hold_periods.saturating_add(1);
            self.since_hold = 0;
            self.held |= self.hold_periods >= fuzzy_runtime::force::settle_periods(k.stall);
            return (0.0, true);
        }
        self.hold_periods = 0;
        let u = if sticks {
            self.demand += e.signum() * k.force_rate * k.ts;
            k.force_gain * (self.demand - f)
        } else {
            let demand = k.f_coulomb * v.signum() + k.f_scale * regulator;
            k.force_gain * (demand - f)
        };
        // The first periods after a settled carriage's hold ends stay within ±hold_u while the
        // motion model says it moves: the force law's first answer to a drift out of the hold
        // band (noise in the averaged error, the chamber model's thermal drift breaking the
        // model away) is the Coulomb step, 0.84 of full scale for a 0.6 mm correction. The
        // breakaway ramp is not capped: a carriage the trapped air pushes away while the model
        // sticks (a drive with less friction than the model) needs it at once.
        self.since_hold = self.since_hold.saturating_add(1);
        if self.held && !sticks && self.since_hold <= fuzzy_runtime::force::GENTLE_PERIODS {
            (u.clamp(-k.hold_u, k.hold_u), false)
        } else {
            (u, false)
        }
    }
}

/// The three models and the law together, as the hybrid uses them.
#[derive(Debug, Clone)]
pub(crate) struct ForceField {
    pub k: ForceParams,
    chambers: ChamberModel,
    motion: MotionModel,
    mass: MassEstimate,
    near: ForceNear,
    force: f64,
    speed: f64,
    load: f64,
    /// Near-field periods outside the stall band since the last hold.
    waited: u32,
    /// The fit's payload, kg.
    payload: f64,
    trust: ModelTrust,
}

impl ForceField {
    pub fn new(k: ForceParams, hardware: &PlantParams) -> Self {
        Self {
            chambers: ChamberModel::new(hardware, k.p_start),
            motion: MotionModel::new(k.n_avg),
            mass: MassEstimate::new(&k),
            near: ForceNear::default(),
            force: 0.0,
            speed: 0.0,
            load: 0.0,
            waited: 0,
            payload: k.mass,
            trust: ModelTrust::default(),
            k,
        }
    }

    /// Every period, before the law: `u` the command applied over the last period, `z` the
    /// filtered measurement, `v_obs` the speed observer's estimate, `move_start` whether a
    /// move begins now. Returns the motion model's speed.
    pub fn observe(&mut self, u: f64, z: f64, v_obs: f64, move_start: bool) -> f64 {
        let k = &self.k;
        self.force = self.chambers.update(u, z + k.lag * v_obs);
        if move_start {
            // A move that starts while the carriage runs (a new target the far field takes
            // from the near field) fits from that speed, not from rest.
            let v0 = if v_obs.abs() > SURE_SPEED { v_obs } else { 0.0 };
            self.mass.restart(z, v0);
            self.near.held = false;
            self.trust = ModelTrust::default();
        }
        let (m, load) = self.mass.update(k, self.force, v_obs, z);
        self.load = load;
        self.payload = m;
        self.speed = self.motion.update(k, z, self.force + load, m);
        self.trust.update(k, v_obs, self.speed, self.mass.fitted(k));
        self.speed
    }

    /// The near field's command for error `e` (slow average `avg`) and the regulator's output.
    pub fn command(&mut self, e: f64, avg: f64, regulator: f64) -> (f64, bool) {
        // Braking a payload heavier than the model's takes more force (its momentum); speeding
        // it up toward the target does not need more, and raising that too fed limit cycles.
        let braking = regulator * self.speed < 0.0;
        let (u, hold) = self.near.step(
            &self.k,
            e,
            avg,
            self.speed,
            self.force + self.load,
            if braking {
                regulator * (self.payload * self.k.inv_model_mass).max(1.0).sqrt()
            } else {
                regulator
            },
        );
        self.waited = if hold {
            0
        } else if avg.abs() < self.k.stall_band {
            self.waited
        } else {
            self.waited.saturating_add(1)
        };
        (u, hold)
    }

    /// `fuzzy_runtime::force::ForceField::valve_turn`: the force law has had its patience, or
    /// the motion model is not trusted.
    pub fn valve_turn(&self) -> bool {
        self.waited > self.k.patience || self.trust.distrusted
    }

    /// A new target: the patience starts over (`fuzzy_runtime::force::ForceField::new_target`).
    pub fn new_target(&mut self) {
        self.waited = 0;
    }

    /// Outside the near field, each period.
    pub fn leave(&mut self) {
        self.near.reset();
        self.waited = 0;
        self.trust.judge(&self.k);
    }
}

#[cfg(test)]
mod tests {
    //! The chamber model against the simulated plant, the payload fit against a known
    //! carriage, and each f64 part against the firmware's fixed-point original on the same
    //! inputs.
    use super::*;
    use crate::drive::{DriveParams, Mode, ObserverDesign};
    use fuzzy_runtime::fixed::types::{I16F16, I32F32};
    use fuzzy_runtime::force as rt;

    fn bar_plant() -> PlantParams {
        super::super::tests::bar_plant()
    }

    fn params(plant: &PlantParams) -> ForceParams {
        let p = DriveParams::default();
        let design = ObserverDesign::new(&p, plant);
        super::super::force_params(&p, Mode::Hybrid, plant, [4e5, 4e5], &design).unwrap()
    }

    fn fixed(k: &ForceParams, plant: &PlantParams) -> (rt::ForceConstants, rt::ChamberConstants) {
        let (f, c, _) = super::super::fixed::force_constants(k, plant).unwrap();
        (f, c)
    }

    /// The constants with the bands as the firmware rounds them (to 15 µm): an error within a
    /// rounding of a band's edge would otherwise be decided both ways by the twins.
    fn params_as_rounded(plant: &PlantParams) -> (ForceParams, rt::ForceConstants) {
        let mut k = params(plant);
        let (kf, _) = fixed(&k, plant);
        k.hold = kf.hold.to_num();
        k.release = kf.release.to_num();
        k.stall_band = kf.stall_band.to_num();
        (k, kf)
    }

    fn w(x: f64) -> I32F32 {
        I32F32::from_num(x)
    }

    /// The firmware's force law on the f64 twin's inputs (as the firmware rounds them).
    fn runtime_step(
        near: &mut rt::ForceNear,
        k: &rt::ForceConstants,
        e: f64,
        avg: f64,
        v: f64,
        f: f64,
        regulator: f64,
    ) -> rt::ForceCommand {
        near.step(
            k,
            I16F16::from_num(e),
            I16F16::from_num(avg),
            w(v),
            w(f),
            I16F16::from_num(regulator),
        )
    }

    use super::super::tests::sequence;

    /// Hybrid runs on the bar's plant and on plants of every gas law, both flow laws and a
    /// leak: the model of that plant, fed the commands the valve got and the true position,
    /// follows the simulated chambers' force in both twins.
    #[test]
    fn the_chamber_model_follows_the_simulated_plant() {
        use crate::sim::{self, RunOptions, Scenario};
        let runs = [
            ("", 0.025, 0.425, 2.5),
            ("", 0.475, 0.175, 1.0),
            ("", 0.3, 0.05, 4.0),
            ("thermo = \"polytropic\"\n", 0.025, 0.425, 2.5),
            ("thermo = \"isothermal\"\n", 0.475, 0.175, 1.0),
            ("leak = 0.02\n", 0.3, 0.05, 4.0),
            (
                "flow_model = \"iso6358\"\nC_iso = 1.8e-8\nb_iso = 0.3\n",
                0.025,
                0.425,
                2.5,
            ),
        ];
        for (physics, x0, x_ref, m) in runs {
            let text = format!(
                "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\nm = {m}\n{physics}[initial]\nx = {x0}\n\
                 p1 = 4e5\np2 = 4e5\n[controller]\nkind = \"hybrid\"\n[reference]\n\
                 x_ref = {x_ref}\n[run]\nduration = 1.0\n"
            );
            let s = Scenario::from_toml(&text, "t", std::path::Path::new(".")).unwrap();
            let mut c = crate::drive::registry().build(&s).unwrap();
            let trace = sim::run(&s, &mut c, RunOptions::default()).unwrap();
            let plant = &s.plant;
            let mut model = ChamberModel::new(plant, [4e5, 4e5]);
            let area = plant.area();
            let (mut worst, mut sum) = (0.0f64, 0.0);
            let mut fx = rt::ChamberModel::new(fixed(&params(plant), plant).1, [w(4.0), w(4.0)]);
            let mut worst_fixed = 0.0f64;
            for pair in trace.samples.windows(2) {
                // The command of sample k acts until sample k + 1.
                let f = model.update(pair[0].u, pair[1].x);
                let truth = area * (pair[1].p1 - pair[1].p2);
                worst = worst.max((f - truth).abs());
                sum += (f - truth).abs();
                let ff = fx
                    .update(I16F16::from_num(pair[0].u), w(pair[1].x))
                    .to_num::<f64>();
                worst_fixed = worst_fixed.max((ff - f).abs());
            }
            let mean = sum / (trace.samples.len() - 1) as f64;
            assert!(
                mean < 1.0 && worst < 5.0,
                "{physics}{x0} -> {x_ref}: mean {mean} N, worst {worst} N"
            );
            // The firmware's tables and rounding against the f64 model.
            assert!(
                worst_fixed < 0.5,
                "{physics}{x0} -> {x_ref}: fixed vs f64 {worst_fixed} N"
            );
        }
    }

    /// A carriage of mass `m` under load `load` and the force `force(t)`, at 0.1 m with speed
    /// `v0` (which it has had for the 8 ms before), seen through the bar's sensor (noise,
    /// 8-sample average): both twins' fits, which start at `start` (the filtered position
    /// when the move began) with the speed `told` (the observer's, 0 from rest). Returns the
    /// f64 fit's (mass, load) of every period after checking the firmware's against it.
    fn fit_run(
        m: f64,
        load: f64,
        start: f64,
        (v0, told): (f64, f64),
        force: impl Fn(f64) -> f64,
    ) -> Vec<(f64, f64)> {
        let plant = bar_plant();
        let k = params(&plant);
        let (kf, _) = fixed(&k, &plant);
        let mut fit = MassEstimate::new(&k);
        let mut fit_rt = rt::MassEstimate::new(&kf);
        fit.restart(start, told);
        fit_rt.restart(w(start), w(told));
        let (mut x, mut v): (f64, f64) = (0.1, v0);
        let mut window: [f64; 8] = core::array::from_fn(|j| x + v0 * (j as f64 - 7.0) * 1e-3);
        let noise = sequence(400, 7);
        let mut fits = Vec::with_capacity(noise.len());
        for (i, n) in noise.iter().enumerate() {
            let f = force(i as f64 * 1e-3);
            for _ in 0..10 {
                let fr = 14.0 * v.signum() + 40.0 * v;
                let a = if v == 0.0 && (f + load).abs() <= 20.0 {
                    0.0
                } else if v == 0.0 {
                    (f + load - 14.0 * (f + load).signum()) / m
                } else {
                    (f + load - fr) / m
                };
                x += v * 1e-4 + 0.5 * a * 1e-8;
                v += a * 1e-4;
            }
            window[i % 8] = x + 8.66e-4 * n;
            let z = window.iter().sum::<f64>() / 8.0;
            // The fit sees the true speed (the observer's would be noisier).
            let est = fit.update(&k, f, v, z);
            fits.push(est);
            let p = fit_rt.update(&kf, w(f), w(v), w(z));
            // Early in the move the two regressors are nearly collinear and the fits jump
            // about with the rounding; what the near field uses is the final one.
            if i >= 150 {
                let (pm, pl) = (p.mass.to_num::<f64>(), p.load.to_num::<f64>());
                assert!((pm - est.0).abs() < 0.02 * m, "{i}: {p:?} {est:?}");
                assert!((pl - est.1).abs() < 0.5, "{i}: {p:?} {est:?}");
            }
        }
        fits
    }

    /// The payload fit on a force that rises, holds and reverses (a move and its braking), in
    /// both twins.
    #[test]
    fn the_payload_fit_finds_mass_and_load() {
        let k = params(&bar_plant());
        for (m, load) in [(1.0, 0.0f64), (2.5, 15.0), (4.0, -12.0)] {
            let fits = fit_run(m, load, 0.1, (0.0, 0.0), |t| {
                if t < 0.08 { 80.0 } else { -40.0 }
            });
            let est = fits[fits.len() - 1];
            assert!((est.0 - m).abs() < 0.1 * m, "m = {m}: {est:?}");
            let expected = load.signum() * (load.abs() - k.load_band).max(0.0);
            assert!((est.1 - expected).abs() < 2.0, "load = {load}: {est:?}");
        }
    }

    /// The displacement counts from breakaway: a move that starts with the run starts from the
    /// sensor filter's first sample, 1.2 mm off here (2.4 sd of the bar's sensor), and the
    /// force takes 10 ms to break the carriage away; from 80 ms into the move (where a move of
    /// a few centimetres enters the near field) the fit is within 15 % of the payload and finds
    /// no load. Counted from the move's start, the 4 kg fit was 1.6 kg and a −18 N load then.
    #[test]
    fn the_payload_fit_counts_from_breakaway() {
        for m in [1.0, 4.0] {
            let fits = fit_run(m, 0.0, 0.1012, (0.0, 0.0), |t| {
                if t < 0.08 {
                    (2000.0 * t).min(80.0)
                } else {
                    -40.0
                }
            });
            for (i, est) in fits.iter().enumerate().skip(80) {
                assert!((est.0 - m).abs() < 0.15 * m, "m = {m}, {i} ms: {est:?}");
                assert!(est.1.abs() < 2.0, "m = {m}, {i} ms: {est:?}");
            }
        }
    }

    /// A move that starts while the carriage runs (a new target the far field takes from the
    /// near field) fits from that speed: the carriage coasts `v0·t` of its displacement, which
    /// a fit from rest takes for a light payload pushed by the force.
    #[test]
    fn the_payload_fit_of_a_running_start_counts_its_coast() {
        let v0 = -0.3;
        // The filtered position when the move begins: the mean of the last 8 samples.
        let start = 0.1 + v0 * -3.5e-3;
        for m in [1.0, 4.0] {
            let force = |t: f64| if t < 0.08 { -60.0 } else { 40.0 };
            let fits = fit_run(m, 0.0, start, (v0, v0), force);
            // The fit the near field uses, once its window is done (3.91 kg for 4 kg).
            let est = fits[fits.len() - 1];
            assert!((est.0 - m).abs() < 0.1 * m, "m = {m}: {est:?}");
            assert!(est.1.abs() < 2.0, "m = {m}: {est:?}");
            // Fitted as if from rest, the coast reads as a light payload (2.08 kg for 4 kg).
            let from_rest = fit_run(m, 0.0, start, (v0, 0.0), force);
            let last = from_rest[from_rest.len() - 1];
            assert!(m - last.0 > 0.2 * m, "m = {m}: {last:?}");
        }
    }

    /// The model's load is the load fit's until the first move measures one, in both twins:
    /// a carriage on a vertical axis is not taken for an unloaded one before it has moved.
    #[test]
    fn the_load_fit_starts_from_the_models_load() {
        let plant = PlantParams {
            f_load: -15.0,
            ..bar_plant()
        };
        let k = params(&plant);
        let (kf, _) = fixed(&k, &plant);
        let mut fit = MassEstimate::new(&k);
        let mut fit_rt = rt::MassEstimate::new(&kf);
        fit.restart(0.1, 0.0);
        fit_rt.restart(w(0.1), w(0.0));
        // The carriage rests: the fit sees no breakaway and keeps its start.
        let (_, load) = fit.update(&k, 3.0, 0.0, 0.1);
        let p = fit_rt.update(&kf, w(3.0), w(0.0), w(0.1));
        assert_eq!(load, -15.0);
        assert_eq!(p.load.to_num::<f64>(), -15.0);
        // Without a load in the model the fit starts from none.
        let k0 = params(&bar_plant());
        assert_eq!(MassEstimate::new(&k0).update(&k0, 3.0, 0.0, 0.1).1, 0.0);
    }

    /// A carriage that stops near the target with a large force is held after the force is
    /// brought down, and that adjustment never opens the valve beyond `hold_u`, in both twins.
    #[test]
    fn the_hold_is_entered_gently() {
        let plant = bar_plant();
        let k = params(&plant);
        let (kf, _) = fixed(&k, &plant);
        assert!(
            k.force_gain * (60.0 - k.hold_force) > 2.0 * k.hold_u,
            "the cap must act"
        );
        let mut near = ForceNear::default();
        let mut near_rt = rt::ForceNear::default();
        let e = 0.5 * k.hold;
        for f in [60.0, -45.0] {
            let (u, hold) = near.step(&k, e, e, 0.0, f, 0.0);
            let c = runtime_step(&mut near_rt, &kf, e, e, 0.0, f, 0.0);
            assert!(!hold && !c.hold);
            assert!(
                (u.abs() - k.hold_u).abs() < 1e-12 && u * f < 0.0,
                "{f}: {u}"
            );
            assert!(
                (c.u.to_num::<f64>() - u).abs() < 1e-4,
                "{f}: {u} vs {}",
                c.u
            );
        }
        // Within ±hold_force the valve closes.
        assert_eq!(
            near.step(&k, e, e, 0.0, 0.5 * k.hold_force, 0.0),
            (0.0, true)
        );
    }

    /// A carriage resting inside the stall band is held after `stall` periods even while the
    /// motion model says it moves (its force estimate broke it away), and a carriage that
    /// drifts by more than `hold` is not settled, in both twins.
    #[test]
    fn a_settled_carriage_is_held_whatever_the_motion_model_says() {
        let plant = bar_plant();
        let k = params(&plant);
        let (kf, _) = fixed(&k, &plant);
        let e = 0.5 * (k.stall_band + k.hold);
        assert!(e > k.hold, "the test needs an error outside the hold band");
        let moving = 0.01;
        let run = |drift: f64| {
            let mut near = ForceNear::default();
            let mut near_rt = rt::ForceNear::default();
            let mut held = None;
            for i in 0..k.stall + 10 {
                let avg = e - drift * i as f64 / k.stall as f64;
                let (_, hold) = near.step(&k, avg, avg, moving, 5.0, 0.1);
                let c = runtime_step(&mut near_rt, &kf, avg, avg, moving, 5.0, 0.1);
                assert_eq!(hold, c.hold, "period {i}");
                if hold && held.is_none() {
                    held = Some(i);
                }
            }
            held
        };
        assert_eq!(run(0.0), Some(k.stall - 1));
        assert_eq!(run(2.0 * k.hold), None);
    }

    /// The patience runs only while the averaged error is outside the stall band: a carriage
    /// creeping in on its target (a payload heavier than the model's, before any fit) is
    /// left to the stall's hold instead of being handed to the valve near field, whose hold
    /// would close the valve on the trapped force; outside the band the turn comes after
    /// `patience` periods; in both twins.
    #[test]
    fn the_patience_waits_while_the_carriage_creeps_in() {
        let plant = bar_plant();
        let mut k = params(&plant);
        k.patience = 5;
        let (mut kf, chambers, p_start) = super::super::fixed::force_constants(&k, &plant).unwrap();
        kf.patience = 5;
        let mut field = ForceField::new(k.clone(), &plant);
        let mut field_rt = rt::ForceField::new(kf, chambers, p_start);
        let creeping = 0.5 * (k.hold + k.stall_band);
        let away = 2.0 * k.release;
        assert!(creeping > k.hold && creeping < k.stall_band && away > k.stall_band);
        let mut period = |avg: f64| {
            let (_, hold) = field.command(avg, avg, 0.0);
            let c = field_rt.command(I16F16::from_num(avg), I16F16::from_num(avg), I16F16::ZERO);
            assert!(!hold && !c.hold, "{avg}");
            (field.valve_turn(), field_rt.valve_turn())
        };
        for _ in 0..3 * k.patience {
            assert_eq!(period(creeping), (false, false));
        }
        for i in 0..=k.patience {
            let turn = i == k.patience;
            assert_eq!(period(away), (turn, turn), "period {i} away");
        }
    }

    /// The speed check in both twins: a model within `trust_ratio` of the observer's speed is
    /// trusted, one beyond it is not, but only once `TRUST_PERIODS` periods above
    /// `trust_speed` after the payload fit have been checked; slower periods, periods before
    /// the fit and `trust_ratio = 0` never count against it; a new check starts trusted.
    #[test]
    fn the_motion_model_is_trusted_while_its_speed_matches_the_observers() {
        let plant = bar_plant();
        let k = params(&plant);
        let (kf, _) = fixed(&k, &plant);
        let run = |k: &ForceParams, kf: &rt::ForceConstants, periods: &[(f64, f64, bool)]| {
            let (mut t, mut t_rt) = (ModelTrust::default(), rt::ModelTrust::new());
            for &(v_obs, v_model, fitted) in periods {
                t.update(k, v_obs, v_model, fitted);
                t_rt.update(kf, w(v_obs), w(v_model), fitted);
            }
            t.judge(k);
            t_rt.judge(kf);
            assert_eq!(t.distrusted, t_rt.distrusted(), "{periods:?}");
            t.distrusted
        };
        let fast = 2.0 * k.trust_speed;
        let off = |share: f64, n: usize| vec![(-fast, -fast * (1.0 - share), true); n];
        assert!(!run(&k, &kf, &off(0.5 * k.trust_ratio, 3 * TRUST_PERIODS)));
        assert!(run(&k, &kf, &off(2.0 * k.trust_ratio, TRUST_PERIODS)));
        assert!(!run(&k, &kf, &off(2.0 * k.trust_ratio, TRUST_PERIODS - 1)));
        // Only the last periods count: a model that was off and has caught up is trusted.
        let mut caught_up = off(2.0 * k.trust_ratio, 2 * TRUST_PERIODS);
        caught_up.extend(off(0.0, TRUST_PERIODS));
        assert!(!run(&k, &kf, &caught_up));
        let slow = vec![(0.9 * k.trust_speed, 0.0, true); 2 * TRUST_PERIODS];
        assert!(!run(&k, &kf, &slow));
        let unfitted = vec![(fast, 0.0, false); 2 * TRUST_PERIODS];
        assert!(!run(&k, &kf, &unfitted));
        let (mut k0, mut kf0) = (k.clone(), kf);
        (k0.trust_ratio, kf0.trust_ratio) = (0.0, I32F32::ZERO);
        assert!(!run(&k0, &kf0, &off(1.0, 2 * TRUST_PERIODS)));
    }

    /// A carriage settled at its target whose averaged error then leaves ±release while the
    /// motion model says it moves is corrected within ±hold_u for `GENTLE_PERIODS` (the
    /// Coulomb step alone would open the valve to `force_gain · F_c`), then with full
    /// authority; after leaving the near field the step is whole again; in both twins.
    #[test]
    fn a_held_carriage_is_corrected_gently() {
        let plant = bar_plant();
        let k = params(&plant);
        let (kf, _) = fixed(&k, &plant);
        assert!(
            k.force_gain * k.f_coulomb > 2.0 * k.hold_u,
            "the cap must act"
        );
        let mut near = ForceNear::default();
        let mut near_rt = rt::ForceNear::default();
        let step = |near: &mut ForceNear, near_rt: &mut rt::ForceNear, e: f64, v: f64| {
            let (u, hold) = near.step(&k, e, e, v, 0.0, 0.0);
            let c = runtime_step(near_rt, &kf, e, e, v, 0.0, 0.0);
            assert_eq!(hold, c.hold, "{e}");
            assert!(
                (c.u.to_num::<f64>() - u).abs() < 1e-4,
                "{e}: {u} vs {}",
                c.u
            );
            (u, hold)
        };
        // The motion model says the carriage moves (its force estimate broke it away): the
        // force law's answer is the Coulomb step.
        let (drifted, moving) = (1.5 * k.release, 0.01);
        let (u, _) = step(&mut near, &mut near_rt, drifted, moving);
        assert!(u > 2.0 * k.hold_u, "{u}");
        // Settled at the target (held for `stall` periods), then the average drifts out of
        // the release band.
        for _ in 0..k.stall {
            assert_eq!(step(&mut near, &mut near_rt, 0.0, 0.0), (0.0, true));
        }
        for _ in 0..rt::GENTLE_PERIODS {
            let (u, hold) = step(&mut near, &mut near_rt, drifted, moving);
            assert!(!hold && u > 0.0 && u <= k.hold_u + 1e-12, "{u}");
        }
        // Then with full authority (a carriage the air pushes away is brought back).
        let (u, _) = step(&mut near, &mut near_rt, drifted, moving);
        assert!(u > 2.0 * k.hold_u, "{u}");
        // Leaving the near field (or a new move) ends it.
        for _ in 0..k.stall {
            step(&mut near, &mut near_rt, 0.0, 0.0);
        }
        near.reset();
        near_rt.reset();
        let (u, _) = step(&mut near, &mut near_rt, drifted, moving);
        assert!(u > 2.0 * k.hold_u, "{u}");
    }

    /// A hold ends when the carriage moves or rests outside the bar, not when the averaged
    /// error's noise crosses ±release: a carriage held near the edge of the stall band (the
    /// average lagged while it came to rest) was released by the noise and corrected at full
    /// scale though it never moved. Both twins, the same decisions.
    #[test]
    fn a_held_carriage_is_released_by_motion_not_by_noise() {
        let (k, kf) = params_as_rounded(&bar_plant());
        let run = |rests: f64, moves_to: f64| {
            let mut near = ForceNear::default();
            let mut near_rt = rt::ForceNear::default();
            let mut step = |e: f64, avg: f64| {
                let (u, hold) = near.step(&k, e, avg, 0.0, 0.0, 0.0);
                let c = runtime_step(&mut near_rt, &kf, e, avg, 0.0, 0.0, 0.0);
                assert_eq!(hold, c.hold, "e {e} avg {avg}");
                assert!((c.u.to_num::<f64>() - u).abs() < 1e-4, "{u} vs {}", c.u);
                hold
            };
            // The hold begins while the slow average still lags (inside ±hold); the error
            // itself says where the carriage rests.
            assert!(step(rests, 0.0));
            // The noise: the error's ±0.05 mm from period to period, the average's slow
            // swings of ±0.2 mm about the rest, beyond ±release.
            let noisy = (0..2000).all(|i| {
                let jitter = if i % 2 == 0 { 5e-5 } else { -5e-5 };
                let swing = if i % 50 < 25 { 2e-4 } else { -2e-4 };
                step(rests + jitter, rests + swing)
            });
            // Then the carriage moves.
            let after = step(moves_to, moves_to);
            (noisy, after)
        };
        let inside = k.stall_band + 0.2 * (k.release - k.stall_band);
        assert!(inside + 0.0002 > k.release, "the noise must cross ±release");
        assert_eq!(run(inside, 2.0 * k.release), (true, false));
        // Held beyond half way from the stall band to release: outside the bar, corrected.
        let outside = k.stall_band + 0.7 * (k.release - k.stall_band);
        assert!(!run(outside, outside).0);
    }

    /// The motion model and the force law in f64 and in fixed point on the same sequence of
    /// forces and measurements: the same sticking decisions, speeds and commands.
    #[test]
    fn motion_model_and_force_law_match_the_runtime() {
        let plant = bar_plant();
        let (k, kf) = params_as_rounded(&plant);
        let mut motion = MotionModel::new(k.n_avg);
        let mut motion_rt = rt::MotionModel::new();
        let mut near = ForceNear::default();
        let mut near_rt = rt::ForceNear::default();
        let r = sequence(3000, 11);
        let (mut sticking, mut agree) = (0, 0);
        // A 2.5 kg carriage with the model's friction, seen through the bar's filter.
        let (mut x, mut xv): (f64, f64) = (0.2, 0.0);
        let mut window = [x; 8];
        for (i, q) in r.iter().enumerate() {
            // A force that sweeps through breakaway both ways.
            let f = 26.0 * (i as f64 * 0.004).sin() + 2.0 * q;
            for _ in 0..20 {
                let a = if xv == 0.0 && f.abs() <= k.f_static {
                    0.0
                } else {
                    let dir = if xv == 0.0 { f.signum() } else { xv.signum() };
                    (f - dir * k.stribeck(xv) - k.b_viscous * xv) / 2.5
                };
                let nv = xv + a * 5e-5;
                x += 0.5 * (xv + nv) * 5e-5;
                xv = if nv * xv < 0.0 && f.abs() <= k.f_static {
                    0.0
                } else {
                    nv
                };
            }
            window[i % 8] = x + 8.66e-4 * r[(i * 7 + 3) % r.len()];
            let z = window.iter().sum::<f64>() / 8.0;
            let v = motion.update(&k, z, f, 2.5);
            let v_rt = motion_rt
                .update(&kf, w(z), w(f), w(1.0 / 2.5))
                .to_num::<f64>();
            sticking += usize::from(v == 0.0);
            // A breakaway a period apart puts the speeds apart for a few periods.
            agree += usize::from((v - v_rt).abs() < 2e-3 + 0.02 * v.abs());
            // The error as the firmware sees it (I16F16), so a band's edge is decided alike.
            let e = I16F16::from_num(0.003 * q).to_num::<f64>();
            let (u, hold) = near.step(&k, e, e, v, f, 0.5 * q);
            let c = runtime_step(&mut near_rt, &kf, e, e, v, f, 0.5 * q);
            assert_eq!(hold, c.hold, "{i}");
            assert!(
                (u - c.u.to_num::<f64>()).abs() < 1e-3,
                "{i}: {u} vs {:?}",
                c.u
            );
        }
        // The sequence exercises both states, and the two agree on nearly every period.
        assert!(sticking > 300 && sticking < 2700, "{sticking}");
        assert!(agree > 2900, "{agree} of 3000");
    }
}
