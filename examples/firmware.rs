//! A firmware-style control loop: read the carriage position, compute the valve command with
//! the hybrid controller (fixed-point PID far from the set point, the generated fuzzy
//! controller near it, bumpless switch), write the command. Everything in `Firmware` is
//! integer-only and allocation-free, as it would be on the microcontroller; only `main`
//! (a crude stand-in plant so the example runs on the host) uses `std` and floats.
//!
//! The fuzzy regulator is `rules/drive.fcl`, the file the simulator's `kind = "hybrid"` runs;
//! the scales below are its defaults (`e_scale` 0.06 m, `de_scale` 0.5 m/s at 1 ms, `u_scale`
//! 0.3). The PID gains here are illustrative; the tuned ones are in `docs/drive.md`.
//!
//! `cargo run --example firmware`

use fuzzy_runtime::fixed::types::I16F16;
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

/// The controller state: lives in a `static` on the MCU.
struct Firmware {
    fuzzy: Fuzzy,
    pid: Pid,
    switch: HybridSwitch,
    last_error: I16F16,
    /// Full-scale error and error change per period that map to ±1 at the fuzzy inputs.
    error_scale: I16F16,
    rate_scale: I16F16,
    /// Valve command at full fuzzy output.
    output_scale: I16F16,
}

impl Firmware {
    const fn new() -> Self {
        Self {
            fuzzy: Fuzzy::new(),
            pid: Pid::new(PidGains {
                kp: I16F16::lit("8"),
                ki_ts: I16F16::lit("0.002"),
                kd_over_ts: I16F16::lit("20"),
                out_min: I16F16::lit("-1"),
                out_max: I16F16::lit("1"),
            }),
            switch: HybridSwitch::new(I16F16::lit("0.01"), I16F16::lit("0.1")),
            last_error: I16F16::ZERO,
            error_scale: I16F16::lit("0.06"),
            rate_scale: I16F16::lit("0.0005"),
            output_scale: I16F16::lit("0.3"),
        }
    }

    /// One control period.
    fn step(&mut self, hal: &mut impl Hal, reference: I16F16) {
        let error = reference.saturating_sub(hal.read_position());
        let rate = error.saturating_sub(self.last_error);
        self.last_error = error;
        let inputs = FuzzyInputs {
            error: error.saturating_div(self.error_scale),
            derror: rate.saturating_div(self.rate_scale),
        };
        let fuzzy_u = self
            .fuzzy
            .step(&inputs)
            .valve
            .saturating_mul(self.output_scale);
        let u = self.switch.step(error, &mut self.pid, fuzzy_u);
        hal.write_valve(u);
    }
}

/// A first-order stand-in for the drive: speed proportional to the valve command.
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
        self.x += 0.001 * 0.5 * self.u;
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
