// The firmware's control loop: integer-only, allocation-free and `no_std`, as it would be on
// the microcontroller. `examples/firmware.rs` includes it (and runs it on the simulated drive);
// `fuzzyc/tests/gen_nostd.rs` includes it in a `#![no_std]` library and proves that
// `Firmware::step`, the whole law included, has no floating-point arithmetic and cannot panic.
// It expects two sibling modules: `controller` (the `fuzzy!` regulator of `rules/drive.fcl`)
// and `constants` (what `fuzzyc firmware` writes).

use super::constants::{DRIVE, RATE_WINDOW};
use super::controller::{Drive as Fuzzy, DriveInputs as FuzzyInputs};
use fuzzy_runtime::fixed::types::I16F16;
use fuzzy_runtime::law::{FixedLaw, Gains, Regulator};

/// What the board provides.
pub trait Hal {
    /// Carriage position in metres.
    fn read_position(&mut self) -> I16F16;
    /// Valve command in [-1, 1].
    fn write_valve(&mut self, command: I16F16);
}

/// The generated regulator as the law's.
pub struct Generated(Fuzzy);

impl Regulator<I16F16> for Generated {
    fn regulate(&mut self, error: I16F16, derror: I16F16) -> I16F16 {
        self.0.step(&FuzzyInputs { error, derror }).valve
    }
}

/// The controller state: lives in a `static` on the MCU.
pub struct Firmware {
    fuzzy: Generated,
    law: FixedLaw<RATE_WINDOW>,
}

impl Firmware {
    /// At rest, with the constants of `constants::DRIVE`.
    pub const fn new() -> Self {
        Self {
            fuzzy: Generated(Fuzzy::new()),
            law: FixedLaw::fixed(&DRIVE),
        }
    }

    /// One control period.
    pub fn step(&mut self, hal: &mut impl Hal, reference: I16F16) {
        let x = hal.read_position();
        let e = reference.saturating_sub(x);
        let u = self.law.step(e, x, Gains::UNITY, &mut self.fuzzy);
        hal.write_valve(u);
    }
}
