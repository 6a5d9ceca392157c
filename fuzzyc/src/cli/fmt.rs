//! `fuzzyc fmt`: rewrite any input (FCL in any dialect, `.fll`) as canonical IEC FCL, fuzzylite
//! FLL or MATLAB FIS; a construct the target cannot express is named and nothing is written.

use super::{DialectArg, FAILURE, FormatArg, JsonTo, SUCCESS, error_line, exit, load, report};
use fuzzyc::front::{self, FrontOptions};
use std::path::PathBuf;
use std::process::ExitCode;

/// The dialect `fmt` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Target {
    /// Canonical IEC 61131-7 FCL.
    #[default]
    #[value(alias = "fcl")]
    Iec,
    /// fuzzylite's FuzzyLite Language (`.fll`).
    Fll,
    /// MATLAB Fuzzy Logic Toolbox `.fis` (Version 2.0).
    Fis,
}

/// Pretty-print an FCL file (any dialect) as canonical IEC FCL.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Read the file as this dialect instead of detecting it.
    #[arg(long, value_enum)]
    pub dialect: Option<DialectArg>,
    /// The dialect to write.
    #[arg(long, value_enum, default_value_t = Target::Iec)]
    pub to: Target,
    /// Write nothing; exit 1 if the file is not already formatted.
    #[arg(long, conflicts_with = "output")]
    pub check: bool,
    /// Write here (atomically) instead of stdout; may be the input file.
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// The file to format (`-` reads stdin).
    pub file: PathBuf,
}

/// Runs the subcommand.
pub fn run(args: &Args) -> ExitCode {
    let (bytes, decoded) = match load(&args.file) {
        Ok(loaded) => (loaded.bytes, loaded.decoded),
        Err(message) => {
            error_line(&message);
            return exit(FAILURE);
        }
    };
    let source = decoded.source;
    if let Some(error) = decoded.error {
        report(&source, &[error], FormatArg::Text, JsonTo::Stderr);
        return exit(FAILURE);
    }
    let options = FrontOptions {
        dialect: args.dialect.map(Into::into),
    };
    let checked = match front::compile(&source, &options) {
        Ok(checked) => checked,
        Err(diagnostics) => {
            report(&source, &diagnostics, FormatArg::Text, JsonTo::Stderr);
            error_line(&format!(
                "`{}` has errors; fix them before formatting",
                source.name
            ));
            return exit(FAILURE);
        }
    };
    let module = &checked.module;
    let written = match args.to {
        Target::Iec => {
            let refusals = fuzzyc::export::fcl_refusals(module);
            if refusals.is_empty() {
                Ok(fuzzyc::fmt::to_iec(&fuzzyc::export::numbered_for_fcl(
                    module,
                )))
            } else {
                Err(refusals)
            }
        }
        Target::Fll => fuzzyc::export::to_fll(module),
        Target::Fis => fuzzyc::export::to_fis(module),
    };
    let formatted = match written {
        Ok(text) => text,
        Err(refusals) => {
            let target = match args.to {
                Target::Iec => "FCL",
                Target::Fll => "FLL",
                Target::Fis => "FIS",
            };
            for r in &refusals {
                error_line(&format!("cannot write as {target}: {r}"));
            }
            error_line(&format!(
                "`{}` not written: {target} would mean less than the input",
                source.name
            ));
            return exit(FAILURE);
        }
    };
    if args.to != Target::Iec {
        let mut outputs = super::outputs::Outputs::default();
        outputs.add("-o", args.output.as_deref(), formatted);
        return match outputs.commit() {
            Ok(()) => exit(SUCCESS),
            Err(e) => e.report(),
        };
    }
    // The two changes fmt makes to the IR: say where, with the front end's own warnings.
    for n in fuzzyc::fmt::namings(module) {
        note_line(&format!(
            "the unnamed RULEBLOCK {} of `{}` is written as `RULEBLOCK {}` (iec names every rule block)",
            n.index + 1,
            n.block,
            n.name
        ));
    }
    let renumbered = fuzzyc::fmt::renumberings(module);
    if !renumbered.is_empty() {
        let duplicates: Vec<_> = checked
            .warnings
            .iter()
            .filter(|d| d.code == front::codes::DUPLICATE_RULE_ACCEPTED)
            .cloned()
            .collect();
        report(&source, &duplicates, FormatArg::Text, JsonTo::Stderr);
        for r in &renumbered {
            let rule_block = r.rule_block.as_deref().map_or_else(
                || "the unnamed RULEBLOCK".to_owned(),
                |n| format!("RULEBLOCK {n}"),
            );
            note_line(&format!(
                "the repeated `RULE {}` in {rule_block} of `{}` is written as `RULE {}` (iec numbers each rule once)",
                r.from, r.block, r.to
            ));
        }
    }
    if args.check {
        // Compare with the bytes as read: a BOM or any other difference means "not formatted".
        if bytes != formatted.as_bytes() {
            let what = if source.text == formatted {
                "it starts with a UTF-8 BOM".to_owned()
            } else {
                format!(
                    "first difference at line {}",
                    first_difference(&source.text, &formatted)
                )
            };
            error_line(&format!(
                "`{}` is not formatted ({what}); run `fuzzyc fmt -o {0} {0}`",
                source.name
            ));
            return exit(FAILURE);
        }
        return exit(SUCCESS);
    }
    let mut outputs = super::outputs::Outputs::default();
    outputs.add("-o", args.output.as_deref(), formatted);
    match outputs.commit() {
        Ok(()) => exit(SUCCESS),
        Err(e) => e.report(),
    }
}

fn note_line(message: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "note: {message}");
}

/// 1-based number of the first line where `a` and `b` differ.
fn first_difference(a: &str, b: &str) -> usize {
    let mut la = a.split_inclusive('\n');
    let mut lb = b.split_inclusive('\n');
    let mut n = 1;
    loop {
        match (la.next(), lb.next()) {
            (Some(x), Some(y)) if x == y => n += 1,
            _ => return n,
        }
    }
}
