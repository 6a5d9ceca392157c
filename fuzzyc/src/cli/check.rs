//! `fuzzyc check`: parse and check FCL files, print every diagnostic, optionally the IR.

use super::eval::SemanticsArg;
use super::{
    DialectArg, FAILURE, FormatArg, JsonTo, SUCCESS, error_line, exit, load, plural, report,
};
use fuzzyc::diag::Severity;
use fuzzyc::front::{self, Checked, FrontOptions};
use fuzzyc::ir::Semantics;
use fuzzyc::resolve::{Options, resolve};
use std::path::PathBuf;
use std::process::ExitCode;

/// What `--emit` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Emit {
    /// The checked IR as pretty JSON on stdout (only when no file has errors).
    Ir,
}

/// Parse and check FCL files; report every error and warning.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Read the files as this dialect instead of detecting it.
    #[arg(long, value_enum)]
    pub dialect: Option<DialectArg>,
    /// Also check that every block can be evaluated under this semantics profile (default: the
    /// dialect's), as `fuzzyc eval` would.
    #[arg(long, value_enum)]
    pub semantics: Option<SemanticsArg>,
    /// Also print this on stdout when there are no errors.
    #[arg(long, value_enum)]
    pub emit: Option<Emit>,
    /// How to print diagnostics: text on stderr, or JSON Lines on stdout (on stderr with
    /// `--emit`, so stdout holds only the IR).
    #[arg(long, value_enum, default_value_t = FormatArg::Text)]
    pub format: FormatArg,
    /// The files to check (`-` reads stdin).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: &Args) -> ExitCode {
    let options = FrontOptions {
        dialect: args.dialect.map(Into::into),
    };
    let mut failed = false;
    let mut modules = Vec::new();
    for path in &args.files {
        let decoded = match load(path) {
            Ok(loaded) => loaded.decoded,
            Err(message) => {
                error_line(&message);
                failed = true;
                continue;
            }
        };
        let source = decoded.source;
        let diagnostics = match decoded.error {
            Some(error) => vec![error],
            None => match front::compile(&source, &options) {
                Ok(checked) => {
                    let mut diagnostics = checked.reported();
                    diagnostics.extend(evaluation_errors(&checked, args.semantics));
                    modules.push(checked.module);
                    diagnostics
                }
                Err(diagnostics) => {
                    if !diagnostics.iter().any(|d| d.is_error()) {
                        // The front end failed without saying why: never report success.
                        error_line(&format!("`{}` could not be checked", source.name));
                    }
                    failed = true;
                    diagnostics
                }
            },
        };
        let json_to = match args.emit {
            Some(_) => JsonTo::Stderr,
            None => JsonTo::Stdout,
        };
        if !report(&source, &diagnostics, args.format, json_to) {
            return exit(FAILURE);
        }
        if args.format == FormatArg::Text {
            let clean = diagnostics.is_empty().then(|| modules.last()).flatten();
            summary(&source.name, &diagnostics, clean);
        }
        if diagnostics.iter().any(|d| d.is_error()) {
            failed = true;
        }
    }
    if failed {
        return exit(FAILURE);
    }
    if args.emit == Some(Emit::Ir) {
        for module in &modules {
            match serde_json::to_string_pretty(module) {
                Ok(json) => {
                    if !super::stdout(&(json + "\n")) {
                        return exit(FAILURE);
                    }
                }
                Err(e) => {
                    error_line(&format!("cannot serialise the IR: {e}"));
                    return exit(FAILURE);
                }
            }
        }
    }
    exit(SUCCESS)
}

/// What keeps the blocks of `checked` from being evaluated under `semantics` (or the dialect's
/// profile): the errors `fuzzyc eval` would stop on (E06xx).
fn evaluation_errors(
    checked: &Checked,
    semantics: Option<SemanticsArg>,
) -> Vec<fuzzyc::diag::Diagnostic> {
    let module = &checked.module;
    let options = Options {
        semantics: semantics.map_or_else(|| Semantics::from(module.dialect), Into::into),
        resolution: None,
    };
    let mut errors = Vec::new();
    for (index, block) in module.blocks.iter().enumerate() {
        if let Err(e) = resolve(block, &options) {
            let spans = module.spans.get(index);
            errors.extend(e.iter().map(|e| e.to_diagnostic(spans)));
        }
    }
    errors.sort_by_key(|d| (d.span().start, d.span().end));
    errors
}

fn summary(
    name: &str,
    diagnostics: &[fuzzyc::diag::Diagnostic],
    clean: Option<&fuzzyc::ir::Module>,
) {
    let count = |severity| {
        diagnostics
            .iter()
            .filter(|d| d.severity == severity)
            .count()
    };
    let (errors, warnings) = (count(Severity::Error), count(Severity::Warning));
    let message = match (errors, warnings) {
        (0, 0) => match clean {
            Some(module) => format!(
                "checked `{name}`: {} ({} dialect), no errors or warnings",
                plural(module.blocks.len(), "function block"),
                dialect_name(module.dialect)
            ),
            None => return,
        },
        (0, w) => format!("warning: `{name}`: {} emitted", plural(w, "warning")),
        (e, 0) => format!(
            "error: could not check `{name}` due to {}",
            plural(e, "error")
        ),
        (e, w) => format!(
            "error: could not check `{name}` due to {}; {} emitted",
            plural(e, "error"),
            plural(w, "warning")
        ),
    };
    let end = if diagnostics.is_empty() { "\n" } else { "\n\n" };
    let _ = std::io::Write::write_all(&mut std::io::stderr().lock(), (message + end).as_bytes());
}

/// The dialect as `--dialect` spells it.
fn dialect_name(dialect: fuzzyc::ir::Dialect) -> &'static str {
    match dialect {
        fuzzyc::ir::Dialect::Iec => "iec",
        fuzzyc::ir::Dialect::Jfuzzylogic => "jfuzzylogic",
        fuzzyc::ir::Dialect::Fuzzylite => "fuzzylite",
        fuzzyc::ir::Dialect::Fis => "fis",
        fuzzyc::ir::Dialect::Fll => "fll",
    }
}
