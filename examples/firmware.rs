//! A firmware-style control loop: read the carriage position, compute the valve command with
//! the hybrid drive law, write the command. Everything in `Firmware` is integer-only and
//! allocation-free, as it would be on the microcontroller; only `main` (a crude stand-in plant
//! so the example runs on the host) uses `std` and floats.
//!
//! The law is the simulator's `kind = "hybrid"`, `backend = "fixed"` with its defaults but
//! `near = "valve"` (docs/drive.md; the default force near field, `fuzzy_runtime::force`, needs
//! some 90 constants from `fuzzyc`'s builder, which no command writes out yet): far from the
//! set point a braking-curve speed reference, its deceleration
//! adapted to the payload, and a velocity loop (`fuzzy_runtime::drive::BrakingCurve`,
//! `BrakeAdapt` and `Pid`) on the speed and acceleration of a model-based observer that knows
//! the valve command (`SpeedObserver`), near it the generated fuzzy
//! regulator `rules/drive.fcl` with the hold band (`SlowAverage`, `NearField`), a bumpless
//! `HybridSwitch`, then the valve dead-zone inverse. Only the two gain schedules (tables over
//! the position of the pneumatic stiffness, for the regulator's output, applied through
//! `fuzzy_runtime::drive::scheduled`, and for the far field's velocity loop) are left out
//! here.
//!
//! `cargo run --example firmware`

use fuzzy_runtime::drive::{
    BrakeAdapt, BrakingCurve, NearField, ObserverGains, SlowAverage, SpeedObserver,
};
use fuzzy_runtime::fixed::types::{I16F16, I32F32};
use fuzzy_runtime::{HybridSwitch, Pid, PidGains};

mod controller {
    fuzzy::fuzzy!(file = "rules/drive.fcl");
}
use controller::{Drive as Fuzzy, DriveInputs as FuzzyInputs};

/// What the board provides.
trait Hal {
    /// Carriage position in metres.
    fn read_position(&mut self) -> I16F16;
    /// Valve command in [-1, 1].
    fn write_valve(&mut self, command: I16F16);
}

/// Periods over which the rate is taken (`rate_window`).
const RATE_WINDOW: usize = 8;

/// The controller state: lives in a `static` on the MCU.
struct Firmware {
    fuzzy: Fuzzy,
    curve: BrakingCurve,
    adapt: BrakeAdapt,
    pid: Pid,
    switch: HybridSwitch,
    average: SlowAverage,
    near: NearField,
    observer: SpeedObserver,
    last_u: I16F16,
    history: [I16F16; RATE_WINDOW],
    speeds: [I16F16; RATE_WINDOW],
    next: usize,
    primed: bool,
    was_near: bool,
}

/// `threshold` (m), the changeover to the fuzzy regulator.
const THRESHOLD: I16F16 = I16F16::lit("0.015");
/// 1/`e_scale`, 1/(`rate_window`·Ts), `u_scale`.
const INV_E_SCALE: I16F16 = I16F16::lit("33.333333");
const INV_WINDOW_TS: I16F16 = I16F16::lit("125");
const U_SCALE: I16F16 = I16F16::lit("0.2");
/// `restart_speed` (m/s): below it outside the near field a move (the adaptation) restarts.
const RESTART_SPEED: I16F16 = I16F16::lit("0.05");
/// 1/`de_scale`: the regulator's rate input from the observer's speed.
const INV_DE_SCALE: I16F16 = I16F16::lit("6.25");
/// `Ka`/`Kv`: the velocity loop's feedback of the observer's acceleration.
const KA_OVER_KV: I16F16 = I16F16::lit("0.0114286");
/// The observer's constants: what `fuzzyc`'s `ObserverDesign` computes for the default plant
/// (1 ms, 8-sample filter, 0.5 mm noise) with `obs_q = 1500`, `obs_mass = 2.5`.
const OBSERVER: ObserverGains = ObserverGains {
    t: I32F32::lit("0.001"),
    t2h: I32F32::lit("0.0000005"),
    f_av: I32F32::lit("-0.816010"),
    f_aa: I32F32::lit("-0.016"),
    g_u: I32F32::lit("3.165058"),
    d: I32F32::lit("0.0035"),
    l_x: I32F32::lit("0.5735355"),
    l_v: I32F32::lit("73.908583"),
    l_a: I32F32::lit("4114.3204"),
};
/// The dead-zone inverse: `dz_comp` and 1/`dz_eps`.
const DZ_COMP: I16F16 = I16F16::lit("0.039");
const INV_DZ_EPS: I16F16 = I16F16::lit("500");

impl Firmware {
    const fn new() -> Self {
        let one = I16F16::lit("1");
        Self {
            fuzzy: Fuzzy::new(),
            curve: BrakingCurve {
                v_max: I16F16::lit("4"),
                two_a: I16F16::lit("60"),
                k_pos: I16F16::lit("100"),
            },
            adapt: BrakeAdapt::new(I16F16::lit("0.5"), I16F16::lit("5"), I16F16::lit("30")),
            pid: Pid::new(PidGains {
                kp: I16F16::lit("0.35"),
                ki_ts: I16F16::ZERO,
                kd_over_ts: I16F16::ZERO,
                out_min: I16F16::lit("-1"),
                out_max: one,
            }),
            switch: HybridSwitch::new(THRESHOLD, I16F16::lit("0.1")),
            average: SlowAverage::new(32, I16F16::lit("0.001")),
            near: NearField::new(
                I32F32::ZERO,
                I32F32::lit("0.05"),
                I16F16::lit("0.0003"),
                I16F16::lit("0.0008"),
            )
            // `hold_speed` (m/s): the hold is only entered below it.
            .with_hold_speed(I16F16::lit("0.06"))
            // `release_guard` (periods): no push away from the target just after a release.
            .with_release_guard(30),
            observer: SpeedObserver::new(OBSERVER),
            last_u: I16F16::ZERO,
            history: [I16F16::ZERO; RATE_WINDOW],
            speeds: [I16F16::ZERO; RATE_WINDOW],
            next: 0,
            primed: false,
            was_near: true,
        }
    }

    /// One control period.
    fn step(&mut self, hal: &mut impl Hal, reference: I16F16) {
        let one = I16F16::ONE;
        let x = hal.read_position();
        let e = reference.saturating_sub(x);
        // Speed and acceleration from the model that knows the last command.
        let motion = self.observer.update(x, self.last_u);
        if !self.primed {
            self.history = [e; RATE_WINDOW];
            self.primed = true;
        }
        let slot = self.next % RATE_WINDOW;
        let de = e.saturating_sub(self.history[slot]);
        self.history[slot] = e;
        // Speed v̂ = −Δe/(rate_window·Ts) and acceleration over the same window.
        let v = de.saturating_mul(INV_WINDOW_TS).saturating_neg();
        let a = v
            .saturating_sub(self.speeds[slot])
            .saturating_mul(INV_WINDOW_TS);
        self.speeds[slot] = v;
        self.next = (slot + 1) % RATE_WINDOW;

        let inputs = FuzzyInputs {
            error: e.saturating_mul(INV_E_SCALE),
            derror: motion.v.saturating_mul(INV_DE_SCALE).saturating_neg(),
        };
        let uf = U_SCALE.saturating_mul(self.fuzzy.step(&inputs).valve);
        let avg = self.average.update(e);
        let near = e.saturating_abs() <= THRESHOLD;
        // A move starts on leaving the near field, and again while the carriage is (nearly)
        // at rest outside it: the braking deceleration is re-learnt.
        let restart = !near && (self.was_near || v.saturating_abs() < RESTART_SPEED);
        let a_brake = self.adapt.update(a, restart);
        self.curve.two_a = a_brake.saturating_add(a_brake);
        self.was_near = near;
        let cmd = if near {
            self.near.step_at(avg, uf, motion.v)
        } else {
            self.near.reset();
            fuzzy_runtime::drive::NearCommand {
                u: I16F16::ZERO,
                hold: false,
            }
        };
        let ve = self
            .curve
            .v_ref(e)
            .saturating_sub(motion.v)
            .saturating_sub(KA_OVER_KV.saturating_mul(motion.a));
        let mut u = self.switch.step_on(near, ve, &mut self.pid, cmd.u);
        if cmd.hold {
            self.switch.set_last(I16F16::ZERO);
            u = I16F16::ZERO;
        }
        self.last_u = u;
        let ramp = u.saturating_mul(INV_DZ_EPS).clamp(-one, one);
        let u = u
            .saturating_add(DZ_COMP.saturating_mul(ramp))
            .clamp(-one, one);
        hal.write_valve(u);
    }
}

/// A first-order stand-in for the drive: speed proportional to the valve command (3 m/s at
/// full opening, about what the simulated drive reaches).
struct SimBoard {
    x: f64,
    u: f64,
}

impl Hal for SimBoard {
    fn read_position(&mut self) -> I16F16 {
        I16F16::from_num(self.x)
    }
    fn write_valve(&mut self, command: I16F16) {
        self.u = command.to_num();
        self.x += 0.001 * 3.0 * self.u;
    }
}

fn main() {
    let mut fw = Firmware::new();
    let mut board = SimBoard { x: 0.10, u: 0.0 };
    let reference = I16F16::from_num(0.30);
    for k in 0..2000 {
        fw.step(&mut board, reference);
        if k % 200 == 0 {
            println!(
                "t = {:.3} s  x = {:.4} m  u = {:+.3}  fuzzy = {}",
                k as f64 * 1e-3,
                board.x,
                board.u,
                fw.switch.fuzzy_active()
            );
        }
    }
}
