//! Fixed-point arithmetic shared, bit for bit, by the code `fuzzy!` generates for firmware and by
//! the host-side emulation (`fuzzyc eval --backend fixed`).
#![no_std]
#![warn(missing_docs, rust_2018_idioms, unused_qualifications)]

/// The `fixed` crate, re-exported so firmware users need no second dependency.
pub use fixed;
