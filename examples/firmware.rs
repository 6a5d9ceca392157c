//! A firmware-style control loop: read the carriage position, compute the valve command with
//! the hybrid drive law, write the command. Everything in `Firmware` is integer-only and
//! allocation-free, as it would be on the microcontroller; only `main` (which runs it on
//! `fuzzyc`'s simulated drive, the bar's scenario, so the example runs on the host) uses `std`
//! and floats.
//!
//! The law is the simulator's `kind = "hybrid"`, `backend = "fixed"` with its defaults
//! (docs/drive.md): far from the set point a braking-curve speed reference, its deceleration
//! adapted to the payload, and a velocity loop (`fuzzy_runtime::drive::BrakingCurve`,
//! `BrakeAdapt` and `Pid`) on the speed and acceleration of a model-based observer that knows
//! the valve command (`SpeedObserver`), near it the generated fuzzy regulator `rules/drive.fcl`
//! on a force demand tracked with a model of the chambers (`fuzzy_runtime::force::ForceField`;
//! after 0.4 s without a hold, the valve-command near field with its hold band, `SlowAverage`
//! and `NearField`), a bumpless `HybridSwitch`, then the valve dead-zone inverse. The observer's
//! and the force near field's constants are `firmware/drive_constants.rs`, written by
//! `fuzzyc firmware examples/drive/bar.toml -o examples/firmware/drive_constants.rs` (exact
//! bits of what the simulator's fixed backend runs). Only the two gain schedules (tables over
//! the position of the pneumatic stiffness, for the regulator's output, applied through
//! `fuzzy_runtime::drive::scheduled`, and for the far field's velocity loop) are left out
//! here.
//!
//! `cargo run --example firmware`

use fuzzy_runtime::drive::{BrakeAdapt, BrakingCurve, NearField, SlowAverage, SpeedObserver};
use fuzzy_runtime::fixed::types::{I16F16, I32F32};
use fuzzy_runtime::force::ForceField;
use fuzzy_runtime::{HybridSwitch, Pid, PidGains};

mod controller {
    fuzzy::fuzzy!(file = "rules/drive.fcl");
}
mod constants {
    include!("firmware/drive_constants.rs");
}
use constants::{CHAMBERS, FORCE, OBSERVER, P_START};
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
    force: ForceField,
    last_u: I16F16,
    last_applied: I16F16,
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
/// The force near field: 1/`force_e_scale`, 1/`force_de_scale`.
const INV_FORCE_E_SCALE: I16F16 = I16F16::lit("45.714286");
const INV_FORCE_DE_SCALE: I32F32 = I32F32::lit("1.1428571");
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
            force: ForceField::new(FORCE, CHAMBERS, P_START),
            last_u: I16F16::ZERO,
            last_applied: I16F16::ZERO,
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

        let avg = self.average.update(e);
        let near = e.saturating_abs() <= THRESHOLD;
        // A move starts on leaving the near field, and again while the carriage is (nearly)
        // at rest outside it: the braking deceleration is re-learnt.
        let move_start = !near && self.was_near;
        let restart = move_start || (!near && v.saturating_abs() < RESTART_SPEED);
        let a_brake = self.adapt.update(a, restart);
        self.curve.two_a = a_brake.saturating_add(a_brake);
        self.was_near = near;
        // The chamber and motion models follow every period.
        let speed = self
            .force
            .observe(self.last_applied, x, motion.v, move_start);
        let cmd = if near && !self.force.valve_turn() {
            let inputs = FuzzyInputs {
                error: e.saturating_mul(INV_FORCE_E_SCALE),
                derror: I16F16::saturating_from_num(
                    speed.saturating_mul(INV_FORCE_DE_SCALE).saturating_neg(),
                ),
            };
            let c = self.force.command(e, avg, self.fuzzy.step(&inputs).valve);
            fuzzy_runtime::drive::NearCommand {
                u: c.u,
                hold: c.hold,
            }
        } else if near {
            // The valve near field: the regulator on the valve command's scales.
            let inputs = FuzzyInputs {
                error: e.saturating_mul(INV_E_SCALE),
                derror: motion.v.saturating_mul(INV_DE_SCALE).saturating_neg(),
            };
            let uf = U_SCALE.saturating_mul(self.fuzzy.step(&inputs).valve);
            self.near.step_at(avg, uf, motion.v)
        } else {
            self.force.leave();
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
        self.last_applied = u;
        hal.write_valve(u);
    }
}

/// The board for one period of the simulated drive: the filtered position the simulator
/// measured, and the command the firmware wrote.
struct Board {
    x_meas: f64,
    u: f64,
}

impl Hal for Board {
    fn read_position(&mut self) -> I16F16 {
        I16F16::saturating_from_num(self.x_meas)
    }
    fn write_valve(&mut self, command: I16F16) {
        self.u = command.to_num();
    }
}

/// The firmware as a controller of `fuzzyc`'s simulated drive (the host side only).
struct OnTheBench(Firmware);

impl fuzzyc::sim::Controller for OnTheBench {
    fn step(&mut self, input: &fuzzyc::sim::ControlInput) -> f64 {
        let mut board = Board {
            x_meas: input.x_meas,
            u: 0.0,
        };
        self.0
            .step(&mut board, I16F16::saturating_from_num(input.x_ref));
        board.u
    }
}

fn main() {
    // The bar's scenario (0.5 mm of sensor noise over an 8-sample filter), 25 → 475 mm.
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/drive/bar.toml");
    let scenario = fuzzyc::sim::Scenario::load(&file).expect("examples/drive/bar.toml");
    let mut firmware = OnTheBench(Firmware::new());
    let trace = fuzzyc::sim::run(&scenario, &mut firmware, fuzzyc::sim::RunOptions::default())
        .expect("the simulated run");
    for s in trace.samples.iter().step_by(200) {
        println!("t = {:.3} s  x = {:.4} m  u = {:+.3}", s.t, s.x, s.u);
    }
    let m = fuzzyc::sim::metrics(&trace);
    let settled = m
        .settling_time_s
        .band_2mm
        .map_or_else(|| "never".to_owned(), |t| format!("at {t:.3} s"));
    println!(
        "final error {:.2} mm, overshoot {:.2} mm, into ±2 mm {settled}",
        m.steady_state_error_m.abs() * 1e3,
        m.overshoot_m * 1e3,
    );
}
