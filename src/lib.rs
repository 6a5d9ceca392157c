//! Facade for firmware users: the `fuzzy!` macro and the fixed-point runtime it targets.
#![no_std]
#![warn(missing_docs, rust_2018_idioms, unused_qualifications)]

pub use fuzzy_macros::fuzzy;
pub use fuzzy_runtime as runtime;
