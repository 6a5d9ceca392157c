//! The `fuzzy!` proc-macro: compiles FCL into an allocation-, panic- and float-free fixed-point
//! `no_std` controller at build time. A thin shell: all the work is `fuzzyc::back::expand`.
//!
//! Firmware crates usually call it through the `fuzzy` facade (`fuzzy::fuzzy!`, documented
//! there with every argument and the generated items), which needs no other dependency. Used
//! directly, the generated code names the runtime `::fuzzy_runtime`, so the crate depends on
//! `fuzzy-macros` and `fuzzy-runtime`:
//!
//! ```text
//! fuzzy_macros::fuzzy!(file = "rules/drive.fcl");                  // relative to CARGO_MANIFEST_DIR
//! fuzzy_macros::fuzzy!(file = "designs/tipper.fis");               // a MATLAB .fis: the matlab profile
//! fuzzy_macros::fuzzy!(file = "rules/drive.fcl", resolution = 64, fixed = "I16F16", block = "drive");
//! fuzzy_macros::fuzzy!(file = "rules/drive.fcl", runtime = ::my_hal::fuzzy_runtime);
//! fuzzy_macros::fuzzy! { FUNCTION_BLOCK tiny … END_FUNCTION_BLOCK }  // inline FCL tokens
//! ```
//!
//! For `FUNCTION_BLOCK drive_ctl` it defines `DriveCtl` (with `const fn new`, `step` and
//! `Default`), `DriveCtlInputs` and `DriveCtlOutputs` (one `pub` field per variable, of the
//! chosen `fixed` type, default `I16F16`). The default `resolution` is 32 samples, 1024 for a
//! block with a COA output, 101 for a `.fis` (see `fuzzyc::back::fixed::resolution`). `runtime = path` names the
//! runtime crate or a re-export of it (the last one given wins). Inline FCL must be valid
//! Rust tokens: `//` and `/* */` comments vanish, `(* *)` comments must hold valid tokens, and
//! the line-based fuzzylite dialect is not available.
#![warn(missing_docs, rust_2018_idioms, unused_qualifications)]

use proc_macro::TokenStream;

/// Compiles FCL (a file or inline tokens) into a fixed-point controller; see the crate docs.
#[proc_macro]
pub fn fuzzy(input: TokenStream) -> TokenStream {
    let env = fuzzyc::back::expand::MacroEnv {
        manifest_dir: std::env::var_os("CARGO_MANIFEST_DIR")
            .map(Into::into)
            .unwrap_or_default(),
    };
    fuzzyc::back::expand::expand(input.into(), &env).into()
}
