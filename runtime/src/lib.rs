//! Fixed-point arithmetic shared, bit for bit, by the code `fuzzy!` generates for firmware and by
//! the host-side emulation (`fuzzyc eval --backend fixed`).
//!
//! A generated controller is a set of `static` tables (a [`model::Model`], computed at build
//! time by `fuzzyc`) plus a call to [`model::step`]. The host emulation builds the same tables
//! with the same builder code and calls the same function, so the two are one computation.
//!
//! Arithmetic conventions (the overflow policy lives here, nowhere else):
//! * membership degrees are [`Mu`] = `u32` in Q8.24 ([`ONE`] = 1.0 = `1 << 24`);
//! * crisp values are the raw bits of the user's `fixed` type, widened to `i64`;
//! * every operation is saturating or provably in range, every index goes through `get`, every
//!   division is guarded, so `step` has no panic path (checked by a `no-panic` test).
#![no_std]
#![warn(missing_docs, rust_2018_idioms, unused_qualifications)]

/// The `fixed` crate, re-exported so firmware users need no second dependency.
pub use fixed;

pub mod drive;
pub mod force;
pub mod law;
pub mod model;
pub mod ops;
pub mod pid;

pub use model::{Block, Input, Model, Output, Scratch, Table, step};
pub use ops::{Mu, ONE};
pub use pid::{HybridSwitch, Pid, PidGains};
