//! fuzzyc: one front end for the three FCL dialects, one checked IR, and the back ends that
//! consume it.
//!
//! ```text
//! .fcl text ─► front (pest, 3 dialects) ─► AST + spans ─► check/lower ─► ir ─┬─► interp  (f64 engine)
//!                                           diag (all of them)               ├─► back    (fixed-point no_std Rust)
//!                                                                            └─► fmt     (canonical IEC FCL)
//! sim: plant (ODE) + valve + sensor/filter + controller (PID | fuzzy | hybrid) ─► traces, metrics, plots
//! ```
#![warn(missing_docs, rust_2018_idioms, unused_qualifications)]

pub mod back;
pub mod diag;
pub mod drive;
pub mod fmt;
pub mod front;
pub mod interp;
pub mod ir;
pub mod rows;
pub mod sim;
