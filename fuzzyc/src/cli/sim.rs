//! `fuzzyc sim SCENARIO.toml… [--csv FILE] [--json FILE] [--svg FILE]`: runs scenarios of the
//! pneumatic drive and writes their traces, metrics and an overlaid figure.
//!
//! Every scenario is loaded and every controller built before anything runs, and every output
//! is rendered in memory and committed together (`cli::outputs`), so bad input or a failed run
//! leaves no output file behind. Without `--json` the metrics go to stdout.

use super::outputs::Outputs;
use super::{FAILURE, SUCCESS, error_line, exit};
use fuzzyc::sim::{self, ControllerRegistry, RunOptions, Scenario, output};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `fuzzyc sim`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario files (TOML); several are overlaid in the figure.
    #[arg(required = true, value_name = "SCENARIO.toml")]
    pub scenarios: Vec<PathBuf>,
    /// Write the traces as CSV (t,x_ref,x,x_meas,v,p1,p2,spool,u, then reg_error,reg_rate for a
    /// fuzzy or hybrid controller: its regulator's inputs; a leading `scenario` column when
    /// several are given).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the metrics as JSON (an object, or an array for several scenarios); without it
    /// they go to stdout.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write an SVG figure: position, error, valve command, chamber pressures.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

/// Runs `fuzzyc sim` with the controller kinds of `registry`.
pub fn run(args: &Args, registry: &ControllerRegistry) -> ExitCode {
    // The metrics always go somewhere (stdout without --json); the CSV and SVG only if asked.
    let named = [
        ("--csv", args.csv.as_deref()),
        ("--json", args.json.as_deref()),
        ("--svg", args.svg.as_deref()),
    ];
    let written = named
        .into_iter()
        .filter(|(flag, path)| path.is_some() || *flag == "--json");
    if let Err(e) = Outputs::distinct(written) {
        return e.report();
    }
    let mut jobs = Vec::new();
    let mut failed = false;
    for path in &args.scenarios {
        let built = Scenario::load(path).and_then(|s| registry.build(&s).map(|c| (s, c)));
        match built {
            Ok(job) => {
                for w in job.0.implausible() {
                    super::warning_line(&w.in_file(path));
                }
                jobs.push(job);
            }
            Err(e) => {
                error_line(&e.in_file(path));
                failed = true;
            }
        }
    }
    if failed {
        return exit(FAILURE);
    }

    let total: u64 = jobs.iter().map(|(s, _)| s.periods() as u64).sum();
    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} periods") {
        bar.set_style(style.progress_chars("=> "));
    }
    let mut traces = Vec::new();
    let mut done = 0u64;
    for ((scenario, controller), path) in jobs.iter_mut().zip(&args.scenarios) {
        bar.set_message(scenario.label.clone());
        let n = scenario.periods() as u64;
        let mut progress = |f: f64| bar.set_position(done + (f * n as f64) as u64);
        let result = sim::run(
            scenario,
            controller,
            RunOptions {
                progress: Some(&mut progress),
                ..RunOptions::default()
            },
        );
        done += n;
        match result {
            Ok(trace) => traces.push(trace),
            Err(e) => {
                bar.finish_and_clear();
                error_line(&format!("{}: {e}", path.display()));
                return exit(FAILURE);
            }
        }
    }
    bar.finish_and_clear();

    // Render everything first, then write.
    let mut outputs = Outputs::default();
    if let Some(path) = &args.csv {
        let mut buf = Vec::new();
        if let Err(e) = output::write_csv(&traces, &mut buf) {
            error_line(&format!("cannot format the CSV: {e}"));
            return exit(FAILURE);
        }
        outputs.add("--csv", Some(path), buf);
    }
    if let Some(path) = &args.svg {
        match sim::plot::svg(&traces) {
            Ok(svg) => outputs.add("--svg", Some(path), svg),
            Err(e) => {
                error_line(&e.to_string());
                return exit(FAILURE);
            }
        }
    }
    outputs.add(
        "--json",
        args.json.as_deref(),
        output::metrics_json(&traces),
    );
    match outputs.commit() {
        Ok(()) => exit(SUCCESS),
        Err(e) => e.report(),
    }
}
