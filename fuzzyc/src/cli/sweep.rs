//! `fuzzyc sweep SCENARIO.toml --vary KEY=VALUES … [--csv FILE] [--shard I/N]`: runs the
//! Cartesian product of the variations of one scenario in parallel (rayon), one CSV row of
//! metrics per run.
//!
//! A key is `section.key` (`reference.x_ref`, `controller.Kp`, `initial.x`); a bare key is a
//! `[plant]` key (`m`, `Ts`, `noise_sd`). Values are `a,b,c` (TOML values: numbers, or strings
//! such as `"fixed"` without quotes) or `from:to:n` (n evenly spaced numbers). Runs are numbered
//! in the order of the product (the last `--vary` varies fastest); `--shard I/N` (1-based) runs
//! the I-th of N contiguous slices and writes the header only for shard 1, so the shards' CSVs
//! concatenate into the full table in order. Every scenario is built before any runs.

use super::outputs::Outputs;
use super::{FAILURE, SUCCESS, error_line, exit};
use fuzzyc::sim::{self, ControllerRegistry, RunOptions, Scenario};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `fuzzyc sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The base scenario (TOML).
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: PathBuf,
    /// A variation `KEY=a,b,c` or `KEY=from:to:n`; repeat for a Cartesian product.
    #[arg(long, value_name = "KEY=VALUES")]
    pub vary: Vec<String>,
    /// Write the CSV here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Run only slice I of N (1-based), e.g. `--shard 2/8`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

/// One `--vary`: a key path and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Variation {
    /// Section and key.
    pub path: (String, String),
    /// Values as written in the CSV.
    pub values: Vec<toml::Value>,
}

/// Parses `KEY=VALUES`.
pub fn parse_variation(text: &str) -> Result<Variation, String> {
    let (key, values) = text
        .split_once('=')
        .ok_or_else(|| format!("--vary `{text}`: expected KEY=VALUES"))?;
    let key = key.trim();
    let path = match key.split_once('.') {
        Some((s, k)) if !s.is_empty() && !k.is_empty() && !k.contains('.') => {
            (s.to_owned(), k.to_owned())
        }
        None if !key.is_empty() => ("plant".to_owned(), key.to_owned()),
        _ => return Err(format!("--vary `{text}`: bad key `{key}`")),
    };
    let values = values.trim();
    let parts: Vec<&str> = values.split(':').collect();
    let values = if parts.len() == 3 {
        let num = |s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("--vary `{text}`: `{s}` is not a finite number"))
        };
        let (a, b) = (num(parts[0])?, num(parts[1])?);
        let n: usize = parts[2]
            .trim()
            .parse()
            .ok()
            .filter(|n| (1..=100_000).contains(n))
            .ok_or_else(|| format!("--vary `{text}`: the count must be 1..=100000"))?;
        (0..n)
            .map(|i| {
                let x = if n == 1 {
                    a
                } else {
                    a + (b - a) * i as f64 / (n - 1) as f64
                };
                // Rounded to 12 digits so 0.05:0.45:9 gives 0.1, not 0.10000000000000002.
                toml::Value::Float((x * 1e12).round() / 1e12)
            })
            .collect()
    } else {
        values
            .split(',')
            .map(|v| parse_value(v.trim()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("--vary `{text}`: {e}"))?
    };
    if values.is_empty() {
        return Err(format!("--vary `{text}`: no values"));
    }
    Ok(Variation { path, values })
}

fn parse_value(v: &str) -> Result<toml::Value, String> {
    if v.is_empty() {
        return Err("empty value".into());
    }
    match toml::from_str::<toml::Table>(&format!("v = {v}")) {
        Ok(mut t) => Ok(t.remove("v").unwrap_or(toml::Value::String(v.to_owned()))),
        Err(_) => Ok(toml::Value::String(v.to_owned())),
    }
}

/// Parses `I/N` (1 ≤ I ≤ N).
pub fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard `{text}`: expected I/N with 1 <= I <= N");
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// The runs `[lo, hi)` of shard `i` of `n` over `total` runs.
pub fn shard_range(total: usize, (i, n): (usize, usize)) -> std::ops::Range<usize> {
    (i - 1) * total / n..i * total / n
}

/// The values of run `k` (the last variation varies fastest).
fn combination(vars: &[Variation], mut k: usize) -> Vec<&toml::Value> {
    let mut out = vec![&vars[0].values[0]; vars.len()];
    for (j, v) in vars.iter().enumerate().rev() {
        out[j] = &v.values[k % v.values.len()];
        k /= v.values.len();
    }
    out
}

fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn scenario_for(
    base: &toml::Table,
    vars: &[Variation],
    values: &[&toml::Value],
    dir: &Path,
) -> Result<Scenario, String> {
    let mut table = base.clone();
    let mut label = Vec::new();
    for (var, value) in vars.iter().zip(values) {
        let (s, k) = &var.path;
        let section = table
            .entry(s.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let toml::Value::Table(section) = section else {
            return Err(format!("`{s}` is not a section of the scenario"));
        };
        section.insert(k.clone(), (*value).clone());
        label.push(format!("{s}.{k}={}", show(value)));
    }
    let text = toml::to_string(&table).map_err(|e| e.to_string())?;
    Scenario::from_toml(&text, &label.join(" "), dir).map_err(|e| e.to_string())
}

const METRICS: [&str; 10] = [
    "step_m",
    "rise_time_s",
    "settle_2mm_s",
    "settle_0_5mm_s",
    "overshoot_m",
    "steady_state_error_m",
    "max_tail_error_m",
    "iae",
    "peak_speed_mps",
    "valve_reversals",
];

fn opt(x: Option<f64>) -> String {
    x.map_or_else(String::new, |x| format!("{x:.6}"))
}

/// Runs `fuzzyc sweep` with the controller kinds of `registry`.
pub fn run(args: &Args, registry: &ControllerRegistry) -> ExitCode {
    match sweep(args, registry) {
        Ok(code) => code,
        Err(message) => {
            error_line(&message);
            exit(FAILURE)
        }
    }
}

fn sweep(args: &Args, registry: &ControllerRegistry) -> Result<ExitCode, String> {
    let vars = args
        .vary
        .iter()
        .map(|v| parse_variation(v))
        .collect::<Result<Vec<_>, _>>()?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let name = args.scenario.display();
    let text = std::fs::read_to_string(&args.scenario)
        .map_err(|e| format!("cannot read `{name}`: {e}"))?;
    let base: toml::Table = toml::from_str(&text).map_err(|e| format!("{name}: {e}"))?;
    let dir = args.scenario.parent().unwrap_or(Path::new(".")).to_owned();

    let total = vars.iter().map(|v| v.values.len()).product::<usize>();
    let range = shard.map_or(0..total, |s| shard_range(total, s));
    let mut jobs = Vec::with_capacity(range.len());
    for k in range {
        let values = if vars.is_empty() {
            Vec::new()
        } else {
            combination(&vars, k)
        };
        let scenario = scenario_for(&base, &vars, &values, &dir)
            .map_err(|e| format!("{name}: run {k}: {e}"))?;
        registry
            .build(&scenario)
            .map_err(|e| format!("{name}: run {k}: {e}"))?;
        jobs.push((k, values, scenario));
    }

    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(jobs.len() as u64), target);
    if let Ok(style) = ProgressStyle::with_template("[{bar:40}] {pos}/{len} runs, {eta} left") {
        bar.set_style(style.progress_chars("=> "));
    }
    let rows: Vec<Result<Vec<String>, String>> = jobs
        .par_iter()
        .map(|(k, values, scenario)| {
            let row = run_one(registry, scenario).map(|metrics| {
                let mut row = vec![k.to_string()];
                row.extend(values.iter().map(|v| show(v)));
                row.extend(metrics);
                row
            });
            bar.inc(1);
            row.map_err(|e| format!("{name}: run {k} ({}): {e}", scenario.label))
        })
        .collect();
    bar.finish_and_clear();

    let mut w = csv::Writer::from_writer(Vec::new());
    let io = |e: csv::Error| format!("cannot format the CSV: {e}");
    if shard.is_none_or(|(i, _)| i == 1) {
        let mut header = vec!["run".to_owned()];
        header.extend(vars.iter().map(|v| format!("{}.{}", v.path.0, v.path.1)));
        header.extend(METRICS.iter().map(|m| (*m).to_owned()));
        w.write_record(&header).map_err(io)?;
    }
    for row in rows {
        w.write_record(row?).map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    let mut outputs = Outputs::default();
    outputs.add("--csv", args.csv.as_deref(), bytes);
    Ok(match outputs.commit() {
        Ok(()) => exit(SUCCESS),
        Err(e) => e.report(),
    })
}

fn run_one(registry: &ControllerRegistry, scenario: &Scenario) -> Result<Vec<String>, String> {
    let mut controller = registry.build(scenario).map_err(|e| e.to_string())?;
    let trace =
        sim::run(scenario, &mut controller, RunOptions::default()).map_err(|e| e.to_string())?;
    let m = sim::metrics(&trace);
    let step = trace
        .samples
        .last()
        .map_or(0.0, |l| l.x_ref - scenario.initial.x);
    Ok(vec![
        format!("{step:.6}"),
        opt(m.rise_time_s),
        opt(m.settling_time_s.band_2mm),
        opt(m.settling_time_s.band_0_5mm),
        format!("{:.6e}", m.overshoot_m),
        format!("{:.6e}", m.steady_state_error_m),
        format!("{:.6e}", m.max_tail_error_m),
        format!("{:.6e}", m.iae),
        format!("{:.4}", m.peak_speed_mps),
        m.valve_reversals.to_string(),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variations_and_shards() {
        let v = parse_variation("reference.x_ref=0.05:0.45:9").unwrap();
        assert_eq!(v.path, ("reference".into(), "x_ref".into()));
        assert_eq!(v.values.len(), 9);
        assert_eq!(v.values[1], toml::Value::Float(0.1));
        let m = parse_variation("m=1,2.5,4").unwrap();
        assert_eq!(m.path.0, "plant");
        let b = parse_variation("controller.backend=f64,fixed").unwrap();
        assert_eq!(b.values[1], toml::Value::String("fixed".into()));
        assert!(parse_variation("m").is_err());
        assert!(parse_variation("m=1:2:0").is_err());
        assert!(parse_shard("0/3").is_err() && parse_shard("4/3").is_err());
        // Shards cover every run once, in order.
        let all: Vec<usize> = (1..=3).flat_map(|i| shard_range(10, (i, 3))).collect();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        let combos: Vec<Vec<String>> = (0..27)
            .map(|k| {
                combination(&[m.clone(), b.clone()], k % 6)
                    .iter()
                    .map(|v| show(v))
                    .collect()
            })
            .collect();
        assert_eq!(combos[1], ["1", "fixed"]);
        assert_eq!(combos[2], ["2.5", "f64"]);
    }
}
