//! fuzzyc: one front end for the three FCL dialects, one checked IR, and the back ends that
//! consume it.
//!
//! ```text
//! .fcl text ─► front (pest, 3 dialects) ─► AST + spans ─► check/lower ─► ir ─┬─► interp  (f64 engine)
//!                                           diag (all of them)               ├─► back    (fixed-point no_std Rust)
//!                                                                            └─► fmt     (canonical IEC FCL)
//! sim: plant (ODE) + valve + sensor/filter + controller (PID | fuzzy | hybrid) ─► traces, metrics, plots
//! ```
//!
//! Without the default feature `toolchain` the crate is the compiler alone (front end, IR,
//! interpreter, fixed-point generator), which is all `fuzzy!` needs; `toolchain` adds the
//! simulator (`sim`), the drive controllers (`drive`), the CSV row reader (`rows`), the
//! accuracy measurement (`back::accuracy`) and the `fuzzyc` command.
#![warn(missing_docs, rust_2018_idioms, unused_qualifications)]

pub mod back;
pub mod codes;
pub mod diag;
#[cfg(feature = "toolchain")]
pub mod drive;
pub mod export;
pub mod fmt;
pub mod front;
#[cfg(feature = "toolchain")]
pub mod identify;
pub mod interp;
pub mod ir;
pub mod resolve;
#[cfg(feature = "toolchain")]
pub mod rows;
#[cfg(feature = "toolchain")]
pub mod sim;
