//! Back ends that turn the checked IR into fixed-point code.
//!
//! * [`fixed`]: builds the tables of a controller and runs them on the host
//!   ([`fixed::FixedEngine`], `fuzzyc eval --backend fixed`);
//! * [`rust`]: prints the same tables as `no_std` Rust (`fuzzy!`, `fuzzyc gen`).
//!
//! Both call `fuzzy_runtime::step`, the single implementation of the arithmetic.

#[cfg(feature = "toolchain")]
pub mod accuracy;
pub mod expand;
pub mod fixed;
pub mod rust;
pub(crate) mod shapes;

pub use fixed::{COA_RESOLUTION, DEFAULT_RESOLUTION, FixedEngine, FixedType, GenOptions, Tables};

#[cfg(test)]
mod tests;
