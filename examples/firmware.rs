//! A firmware-style control loop: read the carriage position, compute the valve command with
//! the hybrid drive law, write the command. Everything in `Firmware` is integer-only and
//! allocation-free, as it would be on the microcontroller (`firmware/control.rs`, which
//! `fuzzyc/tests/gen_nostd.rs` builds `#![no_std]` and proves free of floating-point arithmetic
//! and of panics); only `main` (which runs it on `fuzzyc`'s simulated drive, the bar's scenario,
//! so the example runs on the host) uses `std` and floats.
//!
//! The law is the runtime's `fuzzy_runtime::law::FixedLaw`, the one the simulator's
//! `kind = "hybrid"`, `backend = "fixed"` runs (docs/drive.md): far from the set point a
//! braking-curve speed reference, its deceleration adapted to the payload, and a velocity loop on
//! the speed and acceleration of a model-based observer that knows the valve command, near it
//! the generated fuzzy regulator `rules/drive.fcl` on a force demand tracked with a model of the
//! chambers (after 0.4 s without a hold, the valve-command near field with its hold band), a
//! bumpless switch, then the valve dead-zone inverse. Every constant, the period-derived ones
//! included, is `firmware/drive_constants.rs`, written by
//! `fuzzyc firmware examples/drive/bar.toml -o examples/firmware/drive_constants.rs` (exact
//! bits of what the simulator's fixed backend runs). Only the two gain schedules (tables over
//! the position of the pneumatic stiffness, for the regulator's output and for the far field's
//! velocity loop) are left out here: the law runs with `Gains::UNITY`.
//!
//! `cargo run --example firmware`

use fuzzy_runtime::fixed::types::I16F16;

mod controller {
    fuzzy::fuzzy!(file = "rules/drive.fcl");
}
mod constants {
    include!("firmware/drive_constants.rs");
}
/// The loop itself (`Hal`, `Firmware`): `firmware/control.rs`, which `fuzzyc/tests/gen_nostd.rs`
/// also builds `#![no_std]` and proves float-free and panic-free.
mod firmware {
    include!("firmware/control.rs");
}
use firmware::{Firmware, Hal};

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
