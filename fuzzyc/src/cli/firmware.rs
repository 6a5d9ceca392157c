//! `fuzzyc firmware`: the hybrid drive law's constants for a scenario, as Rust source that
//! firmware includes next to the `fuzzy!` regulator (see `examples/firmware.rs`).

use super::outputs::Outputs;
use super::{FAILURE, SUCCESS, error_line, exit};
use fuzzyc::sim::Scenario;
use std::path::PathBuf;
use std::process::ExitCode;

/// Write the hybrid controller's constants (observer, force near field) as Rust.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario (TOML) whose `[controller] kind = "hybrid"` and `[plant]` the firmware is
    /// for.
    pub scenario: PathBuf,
    /// Write the code here instead of stdout (atomically).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: &Args) -> ExitCode {
    let file = &args.scenario;
    let code = Scenario::load(file)
        .map_err(|e| e.in_file(file).to_string())
        .and_then(|s| {
            fuzzyc::drive::firmware::constants(&s).map_err(|e| format!("{}: {e}", file.display()))
        });
    let code = match code {
        Ok(c) => c,
        Err(message) => {
            error_line(&message);
            return exit(FAILURE);
        }
    };
    let mut outputs = Outputs::default();
    outputs.add("-o", args.output.as_deref(), code);
    match outputs.commit() {
        Ok(()) => exit(SUCCESS),
        Err(e) => e.report(),
    }
}
