//! The subcommands of the `fuzzyc` command, one module each: a clap `Args` struct and a
//! `run(&Args) -> ExitCode`. To add one, add its module here and its variant and match arm to
//! `main.rs`.
//!
//! Exit status: 0 success (warnings allowed), 1 the input has errors (or a file could not be
//! read or written), 2 usage errors (clap's own). Nothing here may panic: write errors on stdout
//! (a closed pipe) are reported as failures, not unwrapped.

pub mod bench;
pub mod check;
pub mod demo;
pub mod eval;
pub mod firmware;
pub mod fmt;
pub mod r#gen;
pub mod identify;
pub mod outputs;
pub mod plot;
pub mod sim;
pub mod sweep;

use fuzzyc::diag::{self, Decoded, Diagnostic, RenderOptions, SourceFile};
use fuzzyc::ir::Dialect;
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::process::ExitCode;

/// The input is fine.
pub const SUCCESS: u8 = 0;
/// The input has errors, or I/O failed.
pub const FAILURE: u8 = 1;
/// The command line itself is wrong (clap's own code for usage errors).
pub const USAGE: u8 = 2;

/// `--dialect` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DialectArg {
    /// IEC 61131-7 with this project's extensions.
    Iec,
    /// jFuzzyLogic 3.3.
    Jfuzzylogic,
    /// fuzzylite 6–8.
    Fuzzylite,
    /// MATLAB Fuzzy Logic Toolbox `.fis`.
    Fis,
    /// fuzzylite's FuzzyLite Language (`.fll`).
    Fll,
}

impl From<DialectArg> for Dialect {
    fn from(arg: DialectArg) -> Self {
        match arg {
            DialectArg::Iec => Dialect::Iec,
            DialectArg::Jfuzzylogic => Dialect::Jfuzzylogic,
            DialectArg::Fuzzylite => Dialect::Fuzzylite,
            DialectArg::Fis => Dialect::Fis,
            DialectArg::Fll => Dialect::Fll,
        }
    }
}

/// `--format` values for diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum FormatArg {
    /// rustc-like text on stderr.
    #[default]
    Text,
    /// JSON Lines on stdout, one object per diagnostic.
    Json,
}

/// A file as read: its bytes and their decoding.
pub struct Loaded {
    /// The raw bytes (for `fmt --check`, which must see a BOM as a difference).
    pub bytes: Vec<u8>,
    /// The decoded text, or why it is not text.
    pub decoded: Decoded,
}

/// Reads and decodes `path` (`-` is stdin). A read failure is a message for stderr.
pub fn load(path: &Path) -> Result<Loaded, String> {
    let (name, bytes) = if path.as_os_str() == "-" {
        let bytes = diag::read_limited(std::io::stdin(), diag::MAX_SOURCE_BYTES)
            .map_err(|e| format!("cannot read standard input: {e}"))?;
        ("<stdin>".to_owned(), bytes)
    } else {
        let name = path.display().to_string();
        let bytes = diag::read_source(path).map_err(|e| format!("cannot read `{name}`: {e}"))?;
        (name, bytes)
    };
    let decoded = diag::decode(name, &bytes);
    Ok(Loaded { bytes, decoded })
}

/// Prints a one-line error about the command itself (not about a file's contents).
pub fn error_line(message: &str) {
    let _ = writeln!(std::io::stderr().lock(), "error: {message}");
}

/// Prints a one-line warning about the command's input (it still succeeds).
pub fn warning_line(message: &str) {
    let _ = writeln!(std::io::stderr().lock(), "warning: {message}");
}

/// Where JSON diagnostics go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JsonTo {
    /// The usual place, for tools.
    Stdout,
    /// When stdout carries something else (`--emit ir`), so each stream stays parseable.
    Stderr,
}

/// Renders diagnostics in `format`: text to stderr (coloured on a terminal), JSON to `json_to`.
/// False if writing failed.
pub fn report(
    source: &SourceFile,
    diagnostics: &[Diagnostic],
    format: FormatArg,
    json_to: JsonTo,
) -> bool {
    if diagnostics.is_empty() {
        return true;
    }
    match (format, json_to) {
        (FormatArg::Text, _) => {
            let options = RenderOptions {
                color: std::io::stderr().is_terminal(),
            };
            let text = diag::render_text(source, diagnostics, &options);
            std::io::stderr().lock().write_all(text.as_bytes()).is_ok()
        }
        (FormatArg::Json, JsonTo::Stdout) => stdout(&diag::render_json(source, diagnostics)),
        (FormatArg::Json, JsonTo::Stderr) => std::io::stderr()
            .lock()
            .write_all(diag::render_json(source, diagnostics).as_bytes())
            .is_ok(),
    }
}

/// Writes `text` to stdout; false if that failed (for example a closed pipe).
pub fn stdout(text: &str) -> bool {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .is_ok()
}

/// `n thing` or `n things`.
pub fn plural(n: usize, thing: &str) -> String {
    if n == 1 {
        format!("1 {thing}")
    } else {
        format!("{n} {thing}s")
    }
}

/// Exit code helper.
pub fn exit(code: u8) -> ExitCode {
    ExitCode::from(code)
}
