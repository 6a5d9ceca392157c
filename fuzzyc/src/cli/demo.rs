//! `fuzzyc demo [--svg FILE]`: the project's main job on its defaults, in one command. The
//! drive's 9×9 rule table (`rules/drive.fcl`, built in) is checked, compiled to fixed point
//! and measured against the f64 interpreter, then the hybrid drive controller runs on the
//! simulated default drive (the default DGPL-25-500, 0.5 mm sensor noise over 8 samples) in
//! both backends, and the metrics are printed as a table. A figure is written only with
//! `--svg`.

use super::outputs::Outputs;
use super::{FAILURE, SUCCESS, error_line, exit};
use fuzzyc::back::{GenOptions, accuracy};
use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::sim::{self, RunOptions, Scenario};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `fuzzyc demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Also write the runs' figure (position, error, command, pressures) as SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

/// The moves simulated: (from, to, payload) in m, m, kg. A long and a short step of the bar's
/// kind and a heavy carriage.
const MOVES: [(f64, f64, f64); 3] = [
    (0.025, 0.475, 1.0),
    (0.300, 0.250, 1.5),
    (0.475, 0.175, 4.0),
];

/// The default drive under the hybrid controller, as `examples/drive/bar.toml` has it.
fn scenario(from: f64, to: f64, m: f64, backend: &str) -> String {
    format!(
        "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\nm = {m}\n[initial]\nx = {from}\np1 = 4.0e5\np2 = 4.0e5\n\
         [controller]\nkind = \"hybrid\"\nbackend = \"{backend}\"\n[reference]\nx_ref = {to}\n\
         [run]\nduration = 2.0\nlabel = \"{backend} {:.0} -> {:.0} mm, {m} kg\"\n",
        from * 1e3,
        to * 1e3
    )
}

/// Runs `fuzzyc demo`.
pub fn run(args: &Args) -> ExitCode {
    match demo(args) {
        Ok(code) => code,
        Err(message) => {
            error_line(&message);
            exit(FAILURE)
        }
    }
}

fn demo(args: &Args) -> Result<ExitCode, String> {
    let mut text = String::new();
    // 1. The rule table, checked and compiled.
    let source = SourceFile::new("rules/drive.fcl", fuzzyc::drive::DRIVE_FCL);
    let checked = front::compile(&source, &FrontOptions::default())
        .map_err(|d| format!("rules/drive.fcl does not compile ({} errors)", d.len()))?;
    let block = checked
        .module
        .blocks
        .first()
        .ok_or("rules/drive.fcl holds no FUNCTION_BLOCK")?;
    let rules: usize = block.rule_blocks.iter().map(|(_, b)| b.rules.len()).sum();
    let _ = writeln!(
        text,
        "rules/drive.fcl: block `{}`, {} inputs, {} output, {rules} rules: checked",
        block.name,
        block.inputs().count(),
        block.outputs().count()
    );
    // 2. Fixed point against f64.
    let acc = accuracy::measure(block, &GenOptions::default())
        .map_err(|d| format!("rules/drive.fcl cannot be generated ({} errors)", d.len()))?;
    for o in &acc.outputs {
        let _ = writeln!(
            text,
            "fixed point (I16F16) against f64, {} grid points: max |error| of `{}` {:.2e} ({:.3} % of its range)",
            acc.points,
            o.name,
            o.max_abs,
            100.0 * o.max_rel
        );
    }
    // 3. The hybrid on the simulated drive, both backends.
    let registry = fuzzyc::drive::registry();
    let _ = writeln!(
        text,
        "\nhybrid controller on the simulated DGPL-25-500 (0.5 mm sensor noise, 8-sample filter):\n"
    );
    let _ = writeln!(
        text,
        "| backend | move | payload | final error | overshoot | into ±2 mm | into ±0.5 mm |"
    );
    let _ = writeln!(text, "|---|---|---:|---:|---:|---:|---:|");
    let mut traces = Vec::new();
    for backend in ["f64", "fixed"] {
        for (from, to, m) in MOVES {
            let scenario =
                Scenario::from_toml(&scenario(from, to, m, backend), "demo", Path::new("."))
                    .map_err(|e| e.to_string())?;
            let mut controller = registry.build(&scenario).map_err(|e| e.to_string())?;
            let trace = sim::run(&scenario, &mut controller, RunOptions::default())
                .map_err(|e| format!("{}: {e}", scenario.label))?;
            let metrics = sim::metrics(&trace);
            let settle =
                |t: Option<f64>| t.map_or_else(|| "never".to_owned(), |t| format!("{t:.2} s"));
            let _ = writeln!(
                text,
                "| {backend} | {:.0} → {:.0} mm | {m} kg | {:.2} mm | {:.2} mm | {} | {} |",
                from * 1e3,
                to * 1e3,
                metrics.steady_state_error_m.abs() * 1e3,
                metrics.overshoot_m * 1e3,
                settle(metrics.settling_time_s.band_2mm),
                settle(metrics.settling_time_s.band_0_5mm),
            );
            traces.push(trace);
        }
    }
    let _ = writeln!(
        text,
        "\nthe bar: final error and overshoot <= 0.5 mm, into ±2 mm within 0.5 s (0.8 s for heavy or long moves)"
    );
    let mut outputs = Outputs::default();
    if let Some(path) = &args.svg {
        let svg = sim::plot::svg(&traces).map_err(|e| e.to_string())?;
        outputs.add("--svg", Some(path), svg);
    }
    outputs.add("the table", None, text);
    Ok(match outputs.commit() {
        Ok(()) => exit(SUCCESS),
        Err(e) => e.report(),
    })
}
