//! Fuzzy controllers for firmware: [`fuzzy!`] compiles FCL (IEC 61131-7) at build time into a
//! fixed-point `no_std` controller, and [`runtime`] is the arithmetic it runs
//! on. One dependency is enough (`fuzzy` re-exports the runtime and its `fixed` crate):
//!
//! ```toml
//! [dependencies]
//! fuzzy = { path = "../fuzzyc" }   # the fuzzyc repository's root package
//! ```
//!
//! A controller from a file (`fuzzy!(file = "rules/drive_5x5.fcl")`, relative to the crate's
//! `CARGO_MANIFEST_DIR`) or from inline FCL, stepped on an input:
//!
//! ```
//! use fuzzy::runtime::fixed::types::I16F16;
//!
//! fuzzy::fuzzy! {
//!     FUNCTION_BLOCK level_ctl
//!     VAR_INPUT level : REAL; RANGE := (-1 .. 1); END_VAR
//!     VAR_OUTPUT valve : REAL; RANGE := (0 .. 1); END_VAR
//!     FUZZIFY level TERM low := (-1, 1) (1, 0); TERM high := (-1, 0) (1, 1); END_FUZZIFY
//!     DEFUZZIFY valve TERM shut := 0; TERM open := 1; METHOD : COGS; DEFAULT := 0; END_DEFUZZIFY
//!     RULEBLOCK rules AND : MIN; ACCU : MAX;
//!         RULE 1 : IF level IS low THEN valve IS shut;
//!         RULE 2 : IF level IS high THEN valve IS open;
//!     END_RULEBLOCK
//!     END_FUNCTION_BLOCK
//! }
//!
//! let mut ctl = LevelCtl::new(); // a `const fn`, so it can also initialise a `static`
//! let out: LevelCtlOutputs = ctl.step(&LevelCtlInputs { level: I16F16::from_num(0.5) });
//! let valve: f32 = out.valve.to_num(); // 0.75: `low` holds to 0.25, `high` to 0.75
//! assert!((valve - 0.75).abs() < 1e-3, "{valve}");
//! ```
//!
//! [`fuzzy!`] lists its arguments (`file`, `resolution`, `fixed`, `block`, `runtime`) and the
//! items it defines. The generated code is `no_std`, allocation-, panic- and float-free, and a
//! `step` costs a number of instructions bounded by the tables (no loop depends on the input
//! values). Its arithmetic is all in [`runtime`] (the `fuzzy-runtime` crate),
//! shared bit for bit with `fuzzyc eval --backend fixed` on the host.
//!
//! For vendoring, `fuzzyc gen FILE --runtime ::fuzzy::runtime -o src/ctl.rs` writes the same
//! code as a source file for a crate that depends on `fuzzy` (the default `--runtime
//! ::fuzzy_runtime` is for a crate that depends on `fuzzy-runtime`); `--report` prints the
//! table sizes and the error measured against the f64 interpreter.
#![no_std]
#![warn(missing_docs, rust_2018_idioms, unused_qualifications)]

/// The fixed-point runtime generated controllers call (the `fuzzy-runtime` crate). Its
/// `fixed` module is the `fixed` crate, whose types (`fixed::types::I16F16`, …) are those of
/// a controller's inputs and outputs.
#[doc(inline)]
pub use fuzzy_runtime as runtime;

/// Compiles FCL into a fixed-point `no_std` controller at build time.
///
/// ```toml
/// [dependencies]
/// fuzzy = { path = "../fuzzyc" }   # the fuzzyc repository's root package
/// ```
///
/// ```text
/// fuzzy::fuzzy!(file = "rules/drive_5x5.fcl");
/// fuzzy::fuzzy!(file = "rules/drive.fcl", resolution = 64, fixed = "I16F16", block = "drive");
/// fuzzy::fuzzy! { FUNCTION_BLOCK tiny … END_FUNCTION_BLOCK }             // inline FCL
/// fuzzy::fuzzy! { fixed = "I8F8", FUNCTION_BLOCK tiny … END_FUNCTION_BLOCK }
/// ```
///
/// # Arguments
///
/// Options are `name = value`, separated by commas; without `file`, the FCL follows them.
///
/// * `file = "path"`: the FCL file, relative to the crate's `CARGO_MANIFEST_DIR` (or
///   absolute), or a MATLAB Fuzzy Logic Toolbox `.fis` (`fuzzy!(file = "tipper.fis")`), which
///   compiles what MATLAB's `evalfis` computes (the `matlab` profile). The crate rebuilds when
///   the file changes. Errors show `path:line:col` and the source line.
/// * `resolution = N`: samples of the output universe for the integral defuzzifiers (COG,
///   COA, LM, RM, MM), 2 to 4096. Default: the file's `OPTION RESOLUTION`, else 101 for a
///   `.fis` (MATLAB's default, both ends of the range included), 1024 for a block with a COA
///   output and 32 otherwise.
/// * `fixed = "I16F16"`: the `fixed` type of inputs and outputs, `I<int>F<frac>` or
///   `U<int>F<frac>` of 8, 16, 32 or (signed only) 64 bits in all. Default `I16F16`.
/// * `block = "name"`: only this `FUNCTION_BLOCK` of the file. Default: every block.
/// * `runtime = path`: where the generated code finds the runtime. Default: this crate's
///   [`runtime`], so only `fuzzy` is needed; `runtime = ::fuzzy_runtime` for
///   a crate that depends on `fuzzy-runtime` itself.
///
/// Inline FCL must be valid Rust tokens: `//` and `/* */` comments vanish, `(* *)` comments
/// must hold valid tokens, and the line-based fuzzylite dialect is not available.
///
/// # Generated items
///
/// For each `FUNCTION_BLOCK`, three `pub` items in the module of the call, named after the
/// block in UpperCamelCase (words split at `_` and at case changes, each capitalised:
/// `drive_5x5` → `Drive5x5`, `level_ctl` → `LevelCtl`, `HTTPServer` → `HttpServer`; a name
/// starting with a digit gets `Fb`: `9x9` → `Fb9x9`):
///
/// * `Drive5x5`: the controller and its state (each output's previous value, which an output
///   with `DEFAULT := NC`, or no `DEFAULT`, keeps when no rule fires; 0 clamped to the RANGE
///   at first), with `const fn new()`, `Default`, and `fn step(&mut self, inputs: &Drive5x5Inputs) ->
///   Drive5x5Outputs`, one evaluation;
/// * `Drive5x5Inputs`: one `pub` field per `VAR_INPUT`, `Copy` and `Default` (all zero);
/// * `Drive5x5Outputs`: one `pub` field per `VAR_OUTPUT`.
///
/// Fields are the variable names in snake_case (`dError` → `d_error`, `type` → `r#type`,
/// `self` → `self_`), all of the `fixed` type. Build an input with
/// `I16F16::from_num(0.25)` (or `from_bits` for a raw sensor value) and read an output with
/// `out.valve.to_num::<f32>()`; the types are in `fuzzy::runtime::fixed::types`. Controllers
/// whose names could clash go in modules of their own (`mod drive { fuzzy::fuzzy!(…); }`).
///
/// The expansion is `static` tables plus one call to `runtime::step`, the function
/// `fuzzyc eval --backend fixed` runs, so the two agree bit for bit. Constructs the generator
/// cannot compile (Takagi-Sugeno functions, variable shape parameters, non-IEC norms, …) are
/// compile errors naming the construct and its line. See the [crate docs](crate) for a
/// complete example.
#[macro_export]
macro_rules! fuzzy {
    ($($args:tt)*) => {
        $crate::__private::fuzzy! { runtime = $crate::runtime, $($args)* }
    };
}

/// What [`fuzzy!`] expands to; not an API.
#[doc(hidden)]
pub mod __private {
    pub use fuzzy_macros::fuzzy;
}
