//! `fuzzyc eval`: evaluate a function block on CSV rows or on a grid, print CSV.
//!
//! Everything is computed and buffered before anything is printed, so an error half-way through
//! the input leaves stdout empty.

use super::{
    DialectArg, FAILURE, FormatArg, JsonTo, SUCCESS, USAGE, error_line, exit, load, report,
};
use fuzzyc::back::GenOptions;
use fuzzyc::back::fixed::{FixedEngine, FixedType};
use fuzzyc::diag::{self, Diagnostic, SourceFile};
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::interp::{Engine, EngineOptions, estimated_universe};
use fuzzyc::ir::{
    FunctionBlock, Module, RESOLUTION_LIMITS, Range, Semantics, SpanTable, check_resolution,
};
use fuzzyc::rows::{self, Rows, parse_rows};
use std::path::PathBuf;
use std::process::ExitCode;

/// `--semantics` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SemanticsArg {
    /// The project default (`docs/language.md` §6).
    Iec,
    /// As jFuzzyLogic 3.3.
    Jfuzzylogic,
    /// As pyfuzzylite 8.0.6.
    Fuzzylite,
    /// As MATLAB's classic `evalfis` (`fis.c`).
    Matlab,
    /// As Octave's fuzzy-logic-toolkit 0.4.6.
    Octave,
}

impl From<SemanticsArg> for Semantics {
    fn from(arg: SemanticsArg) -> Self {
        match arg {
            SemanticsArg::Iec => Semantics::Iec,
            SemanticsArg::Jfuzzylogic => Semantics::Jfuzzylogic,
            SemanticsArg::Fuzzylite => Semantics::Fuzzylite,
            SemanticsArg::Matlab => Semantics::Matlab,
            SemanticsArg::Octave => Semantics::Octave,
        }
    }
}

/// Evaluate a function block on CSV rows (or a grid) and print CSV.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub source: Source,
    /// Add one column per rule with its degree.
    #[arg(long)]
    pub trace: bool,
}

/// What `fuzzyc eval` and `fuzzyc bench` evaluate: a block of a file, on CSV rows or a grid,
/// under a profile, on a backend.
#[derive(Debug, clap::Args)]
pub struct Source {
    /// The FCL file.
    pub file: PathBuf,
    /// The FUNCTION_BLOCK to evaluate (required when the file has several).
    #[arg(long)]
    pub block: Option<String>,
    /// Read the file as this dialect instead of detecting it.
    #[arg(long, value_enum)]
    pub dialect: Option<DialectArg>,
    /// Semantics profile (default: the dialect's peer).
    #[arg(long, value_enum)]
    pub semantics: Option<SemanticsArg>,
    /// CSV of input rows, header = input variable names in any order (`-` reads stdin). Every
    /// cell must be a finite number: an empty cell, `nan`, `inf` or text is an error naming its
    /// line and column (a missing measurement has no single meaning across the profiles, so
    /// it is not guessed).
    #[arg(long, conflicts_with = "grid")]
    pub input: Option<PathBuf>,
    /// Evaluate an N-point grid over each input's RANGE (the last input varies fastest; at most
    /// 10000000 rows in all, N^inputs).
    #[arg(long, value_name = "N")]
    pub grid: Option<usize>,
    /// Samples of the output universe for integral defuzzifiers (overrides OPTION RESOLUTION;
    /// 2 to 10000000).
    #[arg(long, value_name = "N", value_parser = resolution_arg)]
    pub resolution: Option<u32>,
    /// How to print diagnostics: text on stderr, or JSON Lines on stdout.
    #[arg(long, value_enum, default_value_t = FormatArg::Text)]
    pub format: FormatArg,
    /// `f64`: the interpreter; `fixed`: the fixed-point computation of the generated firmware
    /// (bit-exact with `fuzzy!`/`fuzzyc gen`; it computes the `iec`, `fuzzylite`, `matlab` and
    /// `octave` profiles where its tables can, and refuses, naming the construct, where they
    /// cannot).
    #[arg(long, value_enum, default_value_t = BackendArg::F64)]
    pub backend: BackendArg,
    /// The fixed-point type of `--backend fixed` (as `fuzzyc gen --fixed`).
    #[arg(long, value_name = "TYPE", default_value = "I16F16")]
    pub fixed: String,
}

/// `--backend` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendArg {
    /// The f64 interpreter.
    F64,
    /// The firmware's fixed-point arithmetic, emulated on the host.
    Fixed,
}

/// Most rows `--grid` will make (N^inputs, computed with checked arithmetic): the rows, their
/// echoed text and the CSV are all held in memory before printing.
const MAX_GRID_ROWS: usize = 10_000_000;

/// The value parser of every `--resolution` flag (`eval`, `gen`, `plot`): a whole number in
/// [`RESOLUTION_LIMITS`], else a usage error naming the flag (clap adds the flag's name).
pub fn resolution_arg(text: &str) -> Result<u32, String> {
    let limits = || {
        format!(
            "the resolution must be a whole number from {} to {}",
            RESOLUTION_LIMITS.start(),
            RESOLUTION_LIMITS.end()
        )
    };
    let n: u32 = text.trim().parse().map_err(|_| limits())?;
    check_resolution(n)
}

/// Runs the subcommand.
pub fn run(args: &Args) -> ExitCode {
    finish(run_inner(args))
}

/// Prints `result` (the text on stdout, or the error) and gives the exit code.
pub(super) fn finish(result: Result<String, Failure>) -> ExitCode {
    match result {
        Ok(text) => {
            if super::stdout(&text) {
                exit(SUCCESS)
            } else {
                exit(FAILURE)
            }
        }
        Err(Failure::Message(m)) => {
            error_line(&m);
            exit(FAILURE)
        }
        Err(Failure::Usage(m)) => {
            error_line(&m);
            exit(USAGE)
        }
        Err(Failure::Reported) => exit(FAILURE),
    }
}

pub(super) enum Failure {
    /// Print this line.
    Message(String),
    /// Print this line: a flag's value the command cannot use (exit 2).
    Usage(String),
    /// Already reported as diagnostics.
    Reported,
}

impl From<String> for Failure {
    fn from(m: String) -> Self {
        Failure::Message(m)
    }
}

fn diagnostics(source: &SourceFile, d: &[Diagnostic], format: FormatArg) -> Failure {
    // stdout carries the CSV: JSON diagnostics go to stderr.
    report(source, d, format, JsonTo::Stderr);
    Failure::Reported
}

fn run_inner(args: &Args) -> Result<String, Failure> {
    let (mut engine, header, rows) = prepare(&args.source, args.trace)?;
    Ok(evaluate(engine.as_dyn(), &header, &rows, args.trace))
}

/// The evaluator of a [`Source`]: the f64 interpreter or the fixed-point host engine.
pub(super) enum Built {
    F64(Box<Engine>),
    Fixed(Box<FixedRows>),
}

impl Built {
    fn as_dyn(&mut self) -> &mut dyn RowEvaluator {
        match self {
            Built::F64(e) => e.as_mut(),
            Built::Fixed(e) => e.as_mut(),
        }
    }
}

/// Loads, checks and compiles the source's block, then makes its rows (`--input` or `--grid`;
/// a warning per input column outside its RANGE): everything `eval` and `bench` do before
/// evaluating. `trace`: `--trace` was given (the fixed-point engine has no rule degrees).
pub(super) fn prepare(args: &Source, trace: bool) -> Result<(Built, Vec<String>, Rows), Failure> {
    if args.input.is_none() && args.grid.is_none() {
        return Err(
            "nothing to evaluate: give `--input FILE` (or `--input -` for stdin) or `--grid N`"
                .to_string()
                .into(),
        );
    }
    let decoded = load(&args.file)?.decoded;
    let source = decoded.source;
    if let Some(e) = decoded.error {
        return Err(diagnostics(&source, &[e], args.format));
    }
    let options = FrontOptions {
        dialect: args.dialect.map(Into::into),
    };
    let checked = match front::compile(&source, &options) {
        Ok(c) => c,
        Err(d) => {
            if !d.iter().any(|x| x.is_error()) {
                error_line(&format!("`{}` could not be checked", source.name));
            }
            return Err(diagnostics(&source, &d, args.format));
        }
    };
    if !checked.reported().is_empty() && args.format == FormatArg::Text {
        report(&source, &checked.reported(), args.format, JsonTo::Stderr);
    }
    let module = checked.module;
    let (index, block) = pick_block(&module, args.block.as_deref())?;
    let semantics = args
        .semantics
        .map(Semantics::from)
        .unwrap_or_else(|| module.dialect.into());
    let engine_options = EngineOptions {
        semantics,
        resolution: args.resolution,
    };
    let spans: Option<&SpanTable> = module.spans.get(index);
    let engine = match args.backend {
        BackendArg::F64 => Built::F64(Box::new(Engine::new(block, &engine_options).map_err(
            |errs| {
                let d: Vec<Diagnostic> = errs.iter().map(|e| e.to_diagnostic(spans)).collect();
                diagnostics(&source, &d, args.format)
            },
        )?)),
        BackendArg::Fixed => {
            if trace {
                return Err(
                    "`--trace` needs `--backend f64` (the fixed-point engine keeps no \
                            per-rule degrees)"
                        .to_string()
                        .into(),
                );
            }
            let fixed = FixedType::parse(&args.fixed).map_err(|e| format!("--fixed: {e}"))?;
            let options = GenOptions {
                resolution: args.resolution,
                fixed,
                block: Some(block.name.clone()),
                semantics: Some(semantics),
                ..GenOptions::default()
            };
            let engine = FixedEngine::with_spans(block, spans, &options)
                .map_err(|d| diagnostics(&source, &d, args.format))?;
            Built::Fixed(Box::new(FixedRows::new(block, engine)))
        }
    };
    let mut engine = engine;
    let inputs = engine.as_dyn().input_names().to_vec();
    let (header, rows) = match (&args.input, args.grid) {
        (Some(path), _) => {
            let (header, rows) = read_rows(path, &inputs)?;
            for warning in outside_range(block, &inputs, &rows) {
                super::warning_line(&warning);
            }
            (header, rows)
        }
        (None, Some(n)) => grid_rows(block, n, semantics).map_err(|e| match e {
            GridError::Usage(m) => Failure::Usage(m),
            GridError::Block(m) => Failure::Message(m),
        })?,
        (None, None) => unreachable!("checked above"),
    };
    Ok((engine, header, rows))
}

/// One warning per input column with values outside the input's `RANGE` (the terms are still
/// evaluated there, but the file says the input never goes there: a unit or scaling slip).
fn outside_range(block: &FunctionBlock, inputs: &[String], rows: &Rows) -> Vec<String> {
    let n = inputs.len();
    let mut warnings = Vec::new();
    for (k, name) in inputs.iter().enumerate() {
        let Some(range) = block
            .inputs()
            .find(|(_, v)| v.name.eq_ignore_ascii_case(name))
            .and_then(|(_, v)| v.range)
        else {
            continue;
        };
        let outside = (0..rows.n)
            .map(|r| rows.inputs[r * n + k])
            .filter(|x| *x < range.min || *x > range.max)
            .count();
        if outside > 0 {
            warnings.push(format!(
                "input `{name}`: {outside} of {} rows lie outside its RANGE ({} .. {})",
                rows.n,
                fuzzyc::fmt::number(range.min),
                fuzzyc::fmt::number(range.max)
            ));
        }
    }
    warnings
}

/// The fixed-point host engine with the variable names `fuzzyc eval` prints.
pub(super) struct FixedRows {
    pub(super) engine: FixedEngine,
    inputs: Vec<String>,
    pub(super) outputs: Vec<String>,
}

impl FixedRows {
    fn new(block: &FunctionBlock, engine: FixedEngine) -> Self {
        Self {
            engine,
            inputs: block.inputs().map(|(_, v)| v.name.clone()).collect(),
            outputs: block.outputs().map(|(_, v)| v.name.clone()).collect(),
        }
    }
}

impl RowEvaluator for FixedRows {
    fn input_names(&self) -> &[String] {
        &self.inputs
    }
    fn output_names(&self) -> &[String] {
        &self.outputs
    }
    fn rule_names(&self) -> &[String] {
        &[]
    }
    fn evaluate_row(&mut self, inputs: &[f64], outputs: &mut [f64], _: Option<&mut [f64]>) {
        self.engine.evaluate(inputs, outputs);
    }
}

pub(super) fn pick_block<'m>(
    module: &'m Module,
    name: Option<&str>,
) -> Result<(usize, &'m FunctionBlock), String> {
    let names = || {
        module
            .blocks
            .iter()
            .map(|b| format!("`{}`", b.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match name {
        Some(n) => module
            .block(n)
            .ok_or_else(|| format!("no FUNCTION_BLOCK `{n}` in the file (it has {})", names())),
        None => match module.blocks.len() {
            0 => Err("the file has no FUNCTION_BLOCK".into()),
            1 => Ok((0, &module.blocks[0])),
            _ => Err(format!(
                "the file has several FUNCTION_BLOCKs ({}): choose one with `--block NAME`",
                names()
            )),
        },
    }
}

/// Reads the rows of `--input` (`-` is stdin), at most [`rows::MAX_INPUT_BYTES`].
fn read_rows(path: &PathBuf, inputs: &[String]) -> Result<(Vec<String>, Rows), String> {
    let limit = rows::MAX_INPUT_BYTES;
    let (name, bytes) = if path.as_os_str() == "-" {
        let b = diag::read_limited(std::io::stdin(), limit)
            .map_err(|e| format!("cannot read standard input: {e}"))?;
        ("<stdin>".to_string(), b)
    } else {
        let name = path.display().to_string();
        let b = std::fs::File::open(path)
            .and_then(|f| diag::read_limited(f, limit))
            .map_err(|e| format!("cannot read `{name}`: {e}"))?;
        (name, b)
    };
    parse_rows(&name, &bytes, inputs)
}

/// Why [`grid_rows`] makes no grid.
enum GridError {
    /// `--grid N` itself is unusable (0, or too many rows).
    Usage(String),
    /// The block gives an input nothing to span.
    Block(String),
}

/// An `n`-point grid over each input's RANGE; under the jFuzzyLogic profile an input without
/// one spans the universe jFuzzyLogic estimates from its terms.
fn grid_rows(
    block: &FunctionBlock,
    n: usize,
    semantics: Semantics,
) -> Result<(Vec<String>, Rows), GridError> {
    if n == 0 {
        return Err(GridError::Usage(
            "`--grid` needs at least 1 point per input".into(),
        ));
    }
    let mut header = Vec::new();
    let mut ranges = Vec::new();
    for (_, v) in block.inputs() {
        let r = match v.range {
            Some(r) => r,
            None if semantics == Semantics::Jfuzzylogic => {
                let (min, max) = estimated_universe(block, v);
                if !(max - min).is_finite() {
                    return Err(GridError::Block(format!(
                        "input `{}` has no RANGE and its terms give no universe to span with \
                         `--grid`",
                        v.name
                    )));
                }
                Range { min, max }
            }
            None => {
                return Err(GridError::Block(format!(
                    "input `{}` has no RANGE, so `--grid` cannot span it (the jfuzzylogic \
                     profile estimates one from the terms)",
                    v.name
                )));
            }
        };
        header.push(v.name.clone());
        ranges.push(r);
    }
    let ni = ranges.len();
    let total = (0..ni).try_fold(1usize, |acc, _| acc.checked_mul(n));
    let total = match total {
        Some(t) if t <= MAX_GRID_ROWS => t,
        _ => {
            return Err(GridError::Usage(format!(
                "`--grid {n}` over {ni} inputs makes more than {MAX_GRID_ROWS} rows \
                 (N^inputs may be at most {MAX_GRID_ROWS})"
            )));
        }
    };
    let mut rows = Rows {
        inputs: Vec::with_capacity(total * ni),
        echo: Vec::with_capacity(total * ni),
        n: total,
    };
    let mut idx = vec![0usize; ni];
    for _ in 0..total {
        for (k, r) in ranges.iter().enumerate() {
            // The width times a fraction ≤ 1, so no intermediate exceeds the width; the last
            // point is the RANGE's end exactly.
            let x = if n == 1 {
                r.min
            } else if idx[k] == n - 1 {
                r.max
            } else {
                r.min + (r.max - r.min) * (idx[k] as f64 / (n - 1) as f64)
            };
            rows.inputs.push(x);
            rows.echo.push(fmt_f64(x));
        }
        for k in (0..ni).rev() {
            idx[k] += 1;
            if idx[k] < n {
                break;
            }
            idx[k] = 0;
        }
    }
    Ok((header, rows))
}

/// `{}` (shortest round trip), with `nan`, `inf`, `-inf`.
pub fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else {
        format!("{x}")
    }
}

/// What `fuzzyc eval` needs from an evaluator: the f64 [`Engine`] today; the fixed-point host
/// engine of the code generator can implement it for a later `--backend fixed`.
pub trait RowEvaluator {
    /// Input names, the order of `inputs`.
    fn input_names(&self) -> &[String];
    /// Output names, the order of `outputs`.
    fn output_names(&self) -> &[String];
    /// One name per rule, the order of the trace's degrees.
    fn rule_names(&self) -> &[String];
    /// Evaluates one row; with `rule_degrees`, also fills one degree per rule.
    fn evaluate_row(
        &mut self,
        inputs: &[f64],
        outputs: &mut [f64],
        rule_degrees: Option<&mut [f64]>,
    );
}

impl RowEvaluator for Engine {
    fn input_names(&self) -> &[String] {
        Engine::input_names(self)
    }
    fn output_names(&self) -> &[String] {
        Engine::output_names(self)
    }
    fn rule_names(&self) -> &[String] {
        Engine::rule_names(self)
    }
    fn evaluate_row(
        &mut self,
        inputs: &[f64],
        outputs: &mut [f64],
        rule_degrees: Option<&mut [f64]>,
    ) {
        self.evaluate(inputs, outputs);
        if let Some(degrees) = rule_degrees {
            degrees.copy_from_slice(self.last_rule_degrees());
        }
    }
}

fn evaluate(engine: &mut dyn RowEvaluator, header: &[String], rows: &Rows, trace: bool) -> String {
    let ni = engine.input_names().len();
    let no = engine.output_names().len();
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    let mut head: Vec<String> = header.to_vec();
    head.extend(engine.output_names().iter().cloned());
    if trace {
        head.extend(engine.rule_names().iter().map(|r| format!("rule:{r}")));
    }
    // Writing into a Vec cannot fail.
    let _ = w.write_record(&head);
    let mut out = vec![0.0; no];
    let mut degrees = vec![0.0; engine.rule_names().len()];
    let cols = header.len();
    let mut record: Vec<String> = Vec::with_capacity(head.len());
    for r in 0..rows.n {
        let inputs = &rows.inputs[r * ni..(r + 1) * ni];
        engine.evaluate_row(inputs, &mut out, trace.then_some(&mut degrees[..]));
        record.clear();
        record.extend(rows.echo[r * cols..(r + 1) * cols].iter().cloned());
        record.extend(out.iter().map(|&y| fmt_f64(y)));
        if trace {
            record.extend(degrees.iter().map(|&y| fmt_f64(y)));
        }
        let _ = w.write_record(&record);
    }
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_as_rust_writes_them() {
        assert_eq!(fmt_f64(f64::NAN), "nan");
        assert_eq!(fmt_f64(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(fmt_f64(f64::NEG_INFINITY), "-inf");
    }
}
