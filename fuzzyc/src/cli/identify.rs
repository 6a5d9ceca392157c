//! `fuzzyc identify STAND.toml -o MODEL.toml [--json REPORT.json] [--svg FIT.svg]` and
//! `fuzzyc identify plan STAND.toml -o PLAN.csv`: the drive model from the measuring stands'
//! recordings (`fuzzyc::identify`, `docs/identify.md`), and the open-loop excitation the
//! response fit wants.
//!
//! Every recording is read and checked and every stage run before anything is written; the
//! outputs are committed together (`cli::outputs`), so bad input writes nothing.

use super::outputs::Outputs;
use super::{FAILURE, SUCCESS, error_line, exit, warning_line};
use fuzzyc::identify::{self, stand::Stand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `fuzzyc identify`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    pub plan: Option<Sub>,
    /// The stand file (TOML): the drive's known data and the recordings (paths relative to it).
    #[arg(value_name = "STAND.toml", required = true)]
    pub stand: Option<PathBuf>,
    /// Write the identified drive model here (what `[controller] model = "…"` reads).
    #[arg(
        short = 'o',
        long = "output",
        value_name = "MODEL.toml",
        required = true
    )]
    pub output: Option<PathBuf>,
    /// Write the report as JSON: values, standard errors, residuals, the recordings used.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write an SVG figure: each recording against the identified model's prediction.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

/// `fuzzyc identify plan`.
#[derive(Debug, clap::Subcommand)]
pub enum Sub {
    /// Write the open-loop excitation the response fit wants (CSV `t,u` at the card's `Ts`).
    Plan(PlanArgs),
}

/// Arguments of `fuzzyc identify plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    /// The stand file (only its `[drive]` is used).
    #[arg(value_name = "STAND.toml")]
    pub stand: PathBuf,
    /// Write the plan here (CSV: t, u).
    #[arg(short = 'o', long = "output", value_name = "PLAN.csv")]
    pub output: PathBuf,
}

/// Runs `fuzzyc identify`.
pub fn run(args: &Args) -> ExitCode {
    if let Some(Sub::Plan(p)) = &args.plan {
        return run_plan(p);
    }
    let (Some(stand), Some(output)) = (&args.stand, &args.output) else {
        error_line("identify needs STAND.toml and -o MODEL.toml");
        return exit(super::USAGE);
    };
    let named = [
        ("-o", Some(output.as_path())),
        ("--json", args.json.as_deref()),
        ("--svg", args.svg.as_deref()),
    ];
    if let Err(e) = Outputs::distinct(named.into_iter().filter(|(_, p)| p.is_some())) {
        return e.report();
    }
    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(None, target);
    if let Ok(style) = ProgressStyle::with_template("{spinner} identify: {msg} [{elapsed}]") {
        bar.set_style(style);
    }
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let start = Instant::now();
    let progress = |m: String| bar.set_message(m);
    let result = identify::identify_file(stand, &progress);
    bar.finish_and_clear();
    let id = match result {
        Ok(id) => id,
        Err(e) => {
            error_line(&e.to_string());
            return exit(FAILURE);
        }
    };
    let elapsed = start.elapsed().as_secs_f64();
    for w in &id.warnings {
        warning_line(&w.to_string());
    }
    let model = match identify::report::model_toml(&id) {
        Ok(m) => m,
        Err(e) => {
            error_line(&format!("{}: {e}", stand.display()));
            return exit(FAILURE);
        }
    };
    let mut outputs = Outputs::default();
    outputs.add("-o", Some(output), model);
    if let Some(path) = &args.json {
        let json = identify::report::json(&id, Some(elapsed));
        let text = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
        outputs.add("--json", Some(path), text);
    }
    if let Some(path) = &args.svg {
        match identify::plot::svg(&id) {
            Ok(svg) => outputs.add("--svg", Some(path), svg),
            Err(e) => {
                error_line(&format!("cannot draw the figure: {e}"));
                return exit(FAILURE);
            }
        }
    }
    match outputs.commit() {
        Ok(()) => {
            let _ = super::stdout(&format!(
                "identified {} of the model's keys from {} in {elapsed:.1} s\n",
                id.sources
                    .values()
                    .filter(|s| matches!(s, identify::Source::Identified { .. }))
                    .count(),
                super::plural(id.used.len(), "recording"),
            ));
            exit(SUCCESS)
        }
        Err(e) => e.report(),
    }
}

fn run_plan(args: &PlanArgs) -> ExitCode {
    let stand = match Stand::load(&args.stand) {
        Ok(s) => s,
        Err(e) => {
            error_line(&e.to_string());
            return exit(FAILURE);
        }
    };
    let nominal = fuzzyc::drive::model::DriveModel::nominal().params().clone();
    let plan = identify::response::plan(&stand.drive, &nominal);
    let mut csv = String::from("t,u\n");
    for (t, u) in plan {
        csv.push_str(&format!("{},{}\n", fmt_t(t), u));
    }
    let mut outputs = Outputs::default();
    outputs.add("-o", Some(&args.output), csv);
    match outputs.commit() {
        Ok(()) => exit(SUCCESS),
        Err(e) => e.report(),
    }
}

/// A sample time without the rounding noise of `k·Ts`.
fn fmt_t(t: f64) -> String {
    let s = format!("{t:.9}");
    let s = s.trim_end_matches('0');
    s.strip_suffix('.')
        .map_or_else(|| s.to_owned(), |s| format!("{s}.0"))
}
