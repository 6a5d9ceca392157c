//! `fuzzyc sim SCENARIO.toml… [--csv FILE] [--json FILE] [--svg FILE]`: runs scenarios of the
//! pneumatic drive and writes their traces, metrics and an overlaid figure.
//!
//! Every scenario is loaded and every controller built before anything runs, and every output
//! is rendered in memory before any file is written (each atomically), so bad input or a
//! failed run leaves no output file behind. Without `--json` the metrics go to stdout.

use super::{FAILURE, SUCCESS, error_line, exit, stdout};
use fuzzyc::sim::{self, ControllerRegistry, RunOptions, Scenario, output};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `fuzzyc sim`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario files (TOML); several are overlaid in the figure.
    #[arg(required = true, value_name = "SCENARIO.toml")]
    pub scenarios: Vec<PathBuf>,
    /// Write the traces as CSV (t,x_ref,x,x_meas,v,p1,p2,spool,u; a leading `scenario` column
    /// when several are given).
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
    let mut jobs = Vec::new();
    let mut failed = false;
    for path in &args.scenarios {
        let built = Scenario::load(path).and_then(|s| registry.build(&s).map(|c| (s, c)));
        match built {
            Ok(job) => jobs.push(job),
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
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if let Some(path) = &args.csv {
        let mut buf = Vec::new();
        if let Err(e) = output::write_csv(&traces, &mut buf) {
            error_line(&format!("cannot format the CSV: {e}"));
            return exit(FAILURE);
        }
        files.push((path.clone(), buf));
    }
    let json = output::metrics_json(&traces);
    if let Some(path) = &args.svg {
        match sim::plot::svg(&traces) {
            Ok(svg) => files.push((path.clone(), svg.into_bytes())),
            Err(e) => {
                error_line(&e.to_string());
                return exit(FAILURE);
            }
        }
    }
    match &args.json {
        Some(path) => files.push((path.clone(), json.into_bytes())),
        None => {
            if !stdout(&json) {
                return exit(FAILURE);
            }
        }
    }
    // Stage every file as a complete temporary file next to its target, then rename them all:
    // a failure while staging (a missing folder, a full disk) leaves no output at all.
    let mut staged = Vec::new();
    for (path, bytes) in &files {
        match stage(path, bytes) {
            Ok(tmp) => staged.push((tmp, path)),
            Err(e) => {
                error_line(&format!("cannot write `{}`: {e}", path.display()));
                return exit(FAILURE);
            }
        }
    }
    for (tmp, path) in staged {
        if let Err(e) = tmp.persist(path) {
            error_line(&format!("cannot write `{}`: {}", path.display(), e.error));
            return exit(FAILURE);
        }
    }
    exit(SUCCESS)
}

/// Writes `bytes` to a temporary file in the folder of `path` (readable like a normal output
/// file, not 0600), flushed to disk, ready to be renamed over `path`.
fn stage(path: &Path, bytes: &[u8]) -> std::io::Result<tempfile::NamedTempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir)?;
    tmp.write_all(bytes)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    tmp.as_file().sync_all()?;
    Ok(tmp)
}
