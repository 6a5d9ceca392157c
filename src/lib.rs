//! Facade for firmware users: the `fuzzy!` macro and the fixed-point runtime it targets.
//!
//! ```text
//! mod drive {
//!     fuzzy::fuzzy!(file = "rules/drive.fcl");      // relative to CARGO_MANIFEST_DIR
//! }
//! let mut ctl = drive::Drive::new();                 // `const fn`, `Default`
//! let out = ctl.step(&drive::DriveInputs { error, derror });
//! ```
//!
//! * Options: `resolution = N` (samples of the output universe for COG/COA/LM/RM/MM; default
//!   32, the MCU-cost choice, or the file's `OPTION RESOLUTION`), `fixed = "I16F16"` (any
//!   `fixed` alias of 8, 16, 32 or 64 bits), `block = "name"` (one `FUNCTION_BLOCK` of a file).
//! * Generated code is `no_std`, allocation-, panic- and float-free; `step` costs a number of
//!   instructions bounded by the tables (no loop depends on the input values). All arithmetic is
//!   in [`runtime`] (`fuzzy-runtime`), shared bit for bit with `fuzzyc eval --backend fixed`.
//! * `fuzzyc gen FILE` writes the same code for vendoring; `--report` prints the table sizes and
//!   the error measured against the f64 interpreter.
//!
//! Generated code names the runtime `::fuzzy_runtime` when the crate depends on
//! `fuzzy-runtime`, and `::fuzzy::runtime` otherwise (this facade).
#![no_std]
#![warn(missing_docs, rust_2018_idioms, unused_qualifications)]

pub use fuzzy_macros::fuzzy;
pub use fuzzy_runtime as runtime;
