//! The `fuzzyc` command. Each subcommand lives in `cli/<name>.rs` with its clap `Args` and a
//! `run` returning the exit code; add a variant and a match arm here to add one.

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// FCL compiler, interpreter, code generator and drive simulator.
#[derive(Debug, Parser)]
#[command(name = "fuzzyc", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The main job on its defaults: the drive's rule table checked, compiled to fixed point
    /// and measured, and the hybrid drive controller simulated in both backends.
    Demo(cli::demo::Args),
    /// Parse and check FCL files; report every error and warning.
    Check(cli::check::Args),
    /// Rewrite an FCL file (any dialect) as canonical IEC FCL.
    Fmt(cli::fmt::Args),
    /// Generate fixed-point no_std Rust (what `fuzzy!` expands to).
    Gen(cli::r#gen::Args),
    /// Evaluate a function block on CSV rows or a grid; print CSV.
    Eval(cli::eval::Args),
    /// Measure a function block's evaluation speed on CSV rows or a grid (evaluations per
    /// second, ns per evaluation; `--passes K` for instruction counters).
    Bench(cli::bench::Args),
    /// Simulate the pneumatic drive: scenario files → CSV traces, JSON metrics, SVG plots.
    Sim(cli::sim::Args),
    /// Run a scenario over the Cartesian product of parameter variations; CSV of metrics.
    Sweep(cli::sweep::Args),
    /// Identify the drive model from measuring-stand recordings (`identify plan`: the
    /// excitation to record).
    Identify(cli::identify::Args),
    /// Design figures (SVG): membership functions, control surface, phase plane of a run.
    Plot(cli::plot::Args),
    /// Write the hybrid drive law's constants for a scenario as Rust, for firmware.
    Firmware(cli::firmware::Args),
}

fn main() -> ExitCode {
    // clap exits 2 on usage errors and 0 for --help/--version.
    let cli = Cli::parse();
    match &cli.command {
        Command::Demo(args) => cli::demo::run(args),
        Command::Check(args) => cli::check::run(args),
        Command::Fmt(args) => cli::fmt::run(args),
        Command::Gen(args) => cli::r#gen::run(args),
        Command::Eval(args) => cli::eval::run(args),
        Command::Bench(args) => cli::bench::run(args),
        // The one place where controller kinds are registered (fuzzy/hybrid go here).
        Command::Sim(args) => cli::sim::run(args, &fuzzyc::drive::registry()),
        Command::Sweep(args) => cli::sweep::run(args, &fuzzyc::drive::registry()),
        Command::Identify(args) => cli::identify::run(args),
        Command::Plot(args) => cli::plot::run(args),
        Command::Firmware(args) => cli::firmware::run(args),
    }
}
