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
//! `--sample N --seed S` runs N draws instead of the product: run k takes each varied key's
//! value uniformly from its values by SplitMix64 of (S, k), so shards agree; a draw whose
//! scenario is refused is drawn again (at most [`MAX_DRAWS`] times).
//! `--envelope` runs the scenario's `[envelope]` (its corners and random sample, see
//! [`fuzzyc::sim::envelope`]) times the product of the `--vary`s, with `--summary` (Markdown)
//! and `--svg` (the share meeting the bar per row) beside the CSV; `--seed S` draws its
//! sample from S instead of the file's seed.
//!
//! Every row ends with `meets_bar` (1 or 0: the bar of docs/drive.md, [`fuzzyc::sim::bar`]).
//! Progress goes to stderr: a bar on a terminal, otherwise a line at every tenth of a sweep of
//! at least [`PROGRESS_LINES`] runs.

use super::outputs::{OutputError, Outputs};
use super::{FAILURE, SUCCESS, USAGE, error_line, exit};
use fuzzyc::sim::envelope::{self, Envelope, Outcome, mix};
use fuzzyc::sim::{self, ControllerRegistry, Metrics, RunOptions, Scenario, ScenarioError};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `fuzzyc sweep`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("drawn").args(["sample", "envelope"])))]
pub struct Args {
    /// The base scenario (TOML).
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: PathBuf,
    /// A variation `KEY=a,b,c` or `KEY=from:to:n`; repeat for a Cartesian product (the last
    /// varies fastest; at most 100000 runs).
    ///
    /// KEY is `section.key` (`controller.Kp`, `initial.x`, `reference.x_ref`, `run.duration`);
    /// a bare key is a `[plant]` key (`m`, `Ts`, `noise_sd`). `a,b,c` are TOML values (numbers,
    /// or strings such as `fixed` without quotes); `from:to:n` is n evenly spaced numbers, both
    /// ends included, in exact decimals (`0.05:0.45:9`). A key may be varied once.
    #[arg(long, value_name = "KEY=VALUES")]
    pub vary: Vec<String>,
    /// Write the CSV here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Run only slice I of N (1-based), e.g. `--shard 2/8`. Only shard 1 writes the CSV
    /// header, so the shards' outputs concatenated in order (`cat s1.csv s2.csv … > all.csv`)
    /// are the full table.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Instead of the product, N runs each drawing every varied key's value uniformly from
    /// its values (a list, or a range's n points), from the seed of `--seed`; a draw whose
    /// scenario is refused (e.g. `reference.step` past the stroke) is drawn again.
    #[arg(long, value_name = "N", requires = "seed")]
    pub sample: Option<usize>,
    /// The seed of `--sample`'s draws (run k's draw depends only on the seed and k); with
    /// `--envelope`, the seed of its random sample instead of the `[envelope]`'s own `seed`
    /// (another sample of the same envelope; the corners stay as they are).
    #[arg(long, value_name = "S", requires = "drawn")]
    pub seed: Option<u64>,
    /// Run the scenario's `[envelope]`: its corners (nominal, each axis at an end, combined
    /// corners, each over its moves) and its seeded random sample, each run once for every
    /// combination of the `--vary`s (e.g. `--vary controller.backend=f64,fixed`).
    #[arg(long, conflicts_with_all = ["sample", "shard"])]
    pub envelope: bool,
    /// With `--envelope`: write the Markdown summary here (per row of the corners and of the
    /// sample's axis thirds, per group: runs meeting the bar, worst final error, overshoot,
    /// settling; misses by criterion; the worst runs by name).
    #[arg(long, value_name = "FILE", requires = "envelope")]
    pub summary: Option<PathBuf>,
    /// With `--envelope`: write the SVG summary here (the share meeting the bar per row).
    #[arg(long, value_name = "FILE", requires = "envelope")]
    pub svg: Option<PathBuf>,
}

/// Sweeps of at least this many runs report progress on a stderr that is not a terminal.
pub const PROGRESS_LINES: usize = 200;

/// Most draws `--sample` makes for one run before it reports the last draw's error.
pub const MAX_DRAWS: u64 = 1000;

/// Draw `draw` of run `k` of a sample with `seed`: one value of each variation.
fn drawn(vars: &[Variation], seed: u64, k: usize, draw: u64) -> Vec<&toml::Value> {
    let base = mix(mix(mix(seed) ^ k as u64) ^ draw);
    vars.iter()
        .enumerate()
        .map(|(j, v)| {
            let r = mix(base ^ (j as u64).wrapping_mul(0xA24B_AED4_963E_E407));
            // Multiply-shift: uniform over the values without a modulo's bias to speak of.
            let i = ((u128::from(r) * v.values.len() as u128) >> 64) as usize;
            &v.values[i]
        })
        .collect()
}

/// One `--vary`: a key path and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Variation {
    /// Section and key.
    pub path: (String, String),
    /// Values as written in the CSV.
    pub values: Vec<toml::Value>,
}

/// Most values one `--vary` may list or space.
pub const MAX_VALUES: usize = 100_000;
/// Most runs one sweep may have (the product of the variations' counts; every run's
/// scenario is built before any runs).
pub const MAX_RUNS: usize = 100_000;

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
    let values = if values.contains(':') {
        spaced(values).map_err(|e| format!("--vary `{text}`: {e}"))?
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
    if values.len() > MAX_VALUES {
        return Err(format!(
            "--vary `{text}`: {} values; at most {MAX_VALUES}",
            values.len()
        ));
    }
    Ok(Variation { path, values })
}

/// `from:to:n`: n evenly spaced numbers from `from` to `to`, both included, computed from the
/// decimals as written: exact wherever the spacing is a finite decimal (`0.05:0.45:9` gives
/// 0.1, `1e-14:4e-13:3` gives 2.05e-13), otherwise the nearest f64. Integers stay integers
/// when every value is one (`n_avg=1:8:8`).
fn spaced(values: &str) -> Result<Vec<toml::Value>, String> {
    let parts: Vec<&str> = values.split(':').map(str::trim).collect();
    let [from, to, n] = parts.as_slice() else {
        return Err("a range is from:to:n (n evenly spaced numbers, both ends included)".into());
    };
    let number = |s: &str| {
        s.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .map(|x| (x, Decimal::parse(s)))
            .ok_or_else(|| format!("`{s}` is not a finite number"))
    };
    let ((a, da), (b, db)) = (number(from)?, number(to)?);
    let n: usize = n
        .parse()
        .ok()
        .filter(|n| (1..=MAX_VALUES).contains(n))
        .ok_or_else(|| format!("the count `{n}` must be 1..={MAX_VALUES}"))?;
    let integers = [from, to].iter().all(|s| s.parse::<i64>().is_ok());
    let exact = da.zip(db).and_then(|(da, db)| Decimal::align(da, db));
    Ok((0..n)
        .map(|i| {
            let (i, last) = (i as i128, (n - 1) as i128);
            let decimal = exact.and_then(|(ma, mb, exp)| {
                let num = ma
                    .checked_mul(last.checked_sub(i)?)?
                    .checked_add(mb.checked_mul(i)?)?;
                Some((num, exp))
            });
            let x = match decimal {
                _ if last == 0 => Some(a),
                Some((num, exp)) if num % last == 0 => Decimal::to_f64(num / last, exp),
                Some((num, exp)) => Decimal::to_f64(num, exp).map(|x| x / last as f64),
                None => None,
            }
            // Weights instead of a + (b − a)·t, which overflows for ±1e308.
            .unwrap_or_else(|| {
                a * ((last - i) as f64 / last as f64) + b * (i as f64 / last as f64)
            });
            if integers && x.fract() == 0.0 && x.abs() < 9e15 {
                toml::Value::Integer(x as i64)
            } else {
                toml::Value::Float(x)
            }
        })
        .collect())
}

/// A number as written in decimal: `mantissa · 10^exp`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Decimal {
    mantissa: i128,
    exp: i32,
}

impl Decimal {
    /// `[+-]digits[.digits][e[+-]digits]`; `None` for anything else or past i128.
    fn parse(s: &str) -> Option<Self> {
        let (body, exp) = match s.find(['e', 'E']) {
            Some(i) => (&s[..i], s[i + 1..].parse::<i32>().ok()?),
            None => (s, 0),
        };
        let (negative, body) = match body.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, body.strip_prefix('+').unwrap_or(body)),
        };
        let (int, frac) = body.split_once('.').unwrap_or((body, ""));
        if int.is_empty() && frac.is_empty()
            || !int.chars().chain(frac.chars()).all(|c| c.is_ascii_digit())
        {
            return None;
        }
        let mut mantissa: i128 = 0;
        for c in int.chars().chain(frac.chars()) {
            mantissa = mantissa
                .checked_mul(10)?
                .checked_add(i128::from(c as u8 - b'0'))?;
        }
        let exp = exp.checked_sub(i32::try_from(frac.len()).ok()?)?;
        Some(Self {
            mantissa: if negative { -mantissa } else { mantissa },
            exp,
        })
    }

    /// Both mantissas at the smaller exponent, with room left for the spacing's products
    /// (`None` when that does not fit in i128).
    fn align(a: Self, b: Self) -> Option<(i128, i128, i32)> {
        let exp = a.exp.min(b.exp);
        let scale = |d: Self| -> Option<i128> {
            let shift = u32::try_from(d.exp - exp).ok()?;
            let m = d.mantissa.checked_mul(10i128.checked_pow(shift)?)?;
            // |m| · MAX_VALUES must fit too.
            (m.unsigned_abs() < i128::MAX as u128 / (2 * MAX_VALUES as u128)).then_some(m)
        };
        Some((scale(a)?, scale(b)?, exp))
    }

    /// The f64 nearest `mantissa · 10^exp` (Rust's parser rounds correctly).
    fn to_f64(mantissa: i128, exp: i32) -> Option<f64> {
        format!("{mantissa}e{exp}")
            .parse()
            .ok()
            .filter(|x: &f64| x.is_finite())
    }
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
    // In u128: `i · total` overflows usize for shard counts near usize::MAX.
    let at = |i: usize| (i as u128 * total as u128 / n as u128) as usize;
    at(i - 1)..at(i)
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

use envelope::show;

fn scenario_for(
    base: &toml::Table,
    vars: &[Variation],
    values: &[&toml::Value],
    dir: &Path,
) -> Result<Scenario, ScenarioError> {
    let mut table = base.clone();
    let mut label = Vec::new();
    for (var, value) in vars.iter().zip(values) {
        let (s, k) = &var.path;
        let section = table
            .entry(s.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let toml::Value::Table(section) = section else {
            return Err(ScenarioError::Section {
                section: s.clone(),
                message: "is not a section of the scenario".into(),
            });
        };
        section.insert(k.clone(), (*value).clone());
        label.push(format!("{s}.{k}={}", show(value)));
    }
    Scenario::from_table(table, &label.join(" "), dir)
}

/// Where a run's scenario came from, for [`blame`]: the base table, its folder, the
/// controller kinds.
struct Base<'a> {
    table: &'a toml::Table,
    dir: &'a Path,
    registry: &'a ControllerRegistry,
}

/// The message for run `k`'s scenario error: it names the `--vary` argument whose value the
/// error is about (the scenario file itself was checked before), or every value of the run.
/// A key unknown in its section but known in another gets a suggestion
/// (`Kp=3`: did you mean `controller.Kp`?).
fn blame(
    args: &Args,
    base: &Base<'_>,
    vars: &[Variation],
    values: &[&toml::Value],
    k: usize,
    e: &ScenarioError,
) -> String {
    let culprit = e.subject().and_then(|(section, key)| {
        vars.iter()
            .position(|v| v.path.0 == section && key.is_none_or(|key| v.path.1 == key))
    });
    match culprit {
        Some(i) => {
            let unknown = matches!(e.without_place(), ScenarioError::Key { message, .. }
                if message.starts_with("unknown field"));
            let hint = unknown
                .then(|| elsewhere(base, &vars[i], values[i]))
                .flatten()
                .map_or_else(String::new, |path| format!(" (did you mean `{path}`?)"));
            format!(
                "--vary `{}`: the value {} (run {k}): {e}{hint}",
                args.vary[i],
                show(values[i])
            )
        }
        None => {
            let run: Vec<String> = vars
                .iter()
                .zip(values)
                .map(|(v, x)| format!("{}.{}={}", v.path.0, v.path.1, show(x)))
                .collect();
            format!(
                "{}: run {k} ({}): {e}",
                args.scenario.display(),
                run.join(" ")
            )
        }
    }
}

/// The first other section in which `var`'s key with `value` makes a scenario that builds.
fn elsewhere(base: &Base<'_>, var: &Variation, value: &toml::Value) -> Option<String> {
    const SECTIONS: [&str; 5] = ["plant", "controller", "initial", "reference", "run"];
    let key = &var.path.1;
    SECTIONS
        .iter()
        .filter(|s| **s != var.path.0)
        .find(|s| {
            let moved = Variation {
                path: ((*s).to_string(), key.clone()),
                values: vec![value.clone()],
            };
            scenario_for(base.table, &[moved], &[value], base.dir)
                .is_ok_and(|sc| base.registry.build(&sc).is_ok())
        })
        .map(|s| format!("{s}.{key}"))
}

const METRICS: [&str; 14] = [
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
    "hold_open_fraction",
    "hold_peak_u",
    "stray_stop_periods",
    "meets_bar",
];

fn opt(x: Option<f64>) -> String {
    x.map_or_else(String::new, |x| format!("{x:.6}"))
}

/// Why a sweep stopped: the command line (exit 2) or its scenarios and runs (exit 1).
enum Stop {
    Usage(String),
    Failure(String),
}

impl From<String> for Stop {
    fn from(message: String) -> Self {
        Stop::Failure(message)
    }
}

/// Runs `fuzzyc sweep` with the controller kinds of `registry`.
pub fn run(args: &Args, registry: &ControllerRegistry) -> ExitCode {
    match sweep(args, registry) {
        Ok(code) => code,
        Err(Stop::Usage(message)) => {
            error_line(&message);
            exit(USAGE)
        }
        Err(Stop::Failure(message)) => {
            error_line(&message);
            exit(FAILURE)
        }
    }
}

/// The variations of the command line: parsed, no key twice, at most [`MAX_RUNS`] runs.
fn variations(args: &Args) -> Result<(Vec<Variation>, usize), String> {
    let mut vars: Vec<Variation> = Vec::new();
    for (text, var) in args
        .vary
        .iter()
        .zip(args.vary.iter().map(|v| parse_variation(v)))
    {
        let var = var?;
        if let Some(k) = vars.iter().position(|v| v.path == var.path) {
            return Err(format!(
                "--vary `{text}`: {}.{} is already varied by --vary `{}`; give each key one --vary",
                var.path.0, var.path.1, args.vary[k]
            ));
        }
        vars.push(var);
    }
    if let Some(n) = args.sample {
        if n == 0 || n > MAX_RUNS {
            return Err(format!("--sample {n}: must be 1..={MAX_RUNS}"));
        }
        if vars.is_empty() {
            return Err("--sample needs at least one --vary to draw from".into());
        }
        return Ok((vars, n));
    }
    let total = vars
        .iter()
        .try_fold(1usize, |n, v| n.checked_mul(v.values.len()))
        .filter(|&n| n <= MAX_RUNS)
        .ok_or_else(|| {
            let counts: Vec<String> = vars.iter().map(|v| v.values.len().to_string()).collect();
            format!(
                "{} runs; a sweep has at most {MAX_RUNS} (split it with --shard or vary fewer values)",
                counts.join(" x ")
            )
        })?;
    Ok((vars, total))
}

/// One run to make: its number, the values of its `--vary`s, its scenario, and for an
/// envelope sweep its case and group.
struct Job<'a> {
    k: usize,
    values: Vec<&'a toml::Value>,
    scenario: Scenario,
    case: Option<(usize, usize)>,
}

fn sweep(args: &Args, registry: &ControllerRegistry) -> Result<ExitCode, Stop> {
    let (vars, mut total) = variations(args).map_err(Stop::Usage)?;
    let shard = args
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()
        .map_err(Stop::Usage)?;
    let files = [("--summary", &args.summary), ("--svg", &args.svg)]
        .into_iter()
        .filter_map(|(flag, path)| path.as_deref().map(|p| (flag, Some(p))));
    Outputs::distinct(std::iter::once(("--csv", args.csv.as_deref())).chain(files)).map_err(
        |e| match e {
            OutputError::Usage(m) => Stop::Usage(m),
            OutputError::Io(m) => Stop::Failure(m),
        },
    )?;
    let file = &args.scenario;
    let name = file.display();
    // The scenario as written is checked first, so its errors point into the file.
    let base_scenario = Scenario::load(file).map_err(|e| e.in_file(file))?;
    registry
        .build(&base_scenario)
        .map_err(|e| e.in_file(file))?;
    for w in base_scenario.implausible() {
        super::warning_line(&w.in_file(file));
    }
    let text = base_scenario.source.as_deref().unwrap_or_default();
    let base: toml::Table = toml::from_str(text).map_err(|e| format!("{name}: {e}"))?;
    let dir = base_scenario.base_dir.clone();

    let env = if args.envelope {
        let mut env = Envelope::of_table(&base)
            .map_err(|e| e.located(text).in_file(file))?
            .ok_or_else(|| {
                Stop::Usage(format!(
                    "--envelope: {name} has no [envelope] section (see examples/drive/robust.toml)"
                ))
            })?;
        if let Some(seed) = args.seed {
            env.seed = seed;
        }
        for v in &vars {
            if env.axes.iter().any(|a| {
                (a.section.as_str(), a.key.as_str()) == (v.path.0.as_str(), v.path.1.as_str())
            }) || matches!(
                (v.path.0.as_str(), v.path.1.as_str()),
                ("initial", "x") | ("plant", "seed")
            ) || v.path.0 == "reference"
            {
                return Err(Stop::Usage(format!(
                    "--vary {}.{}: the envelope of {name} sets it",
                    v.path.0, v.path.1
                )));
            }
        }
        let combos = total;
        let cases = env.cases();
        total = cases
            .len()
            .checked_mul(combos)
            .filter(|&n| n <= MAX_RUNS)
            .ok_or_else(|| {
                Stop::Usage(format!(
                    "{} envelope runs x {combos}; a sweep has at most {MAX_RUNS}",
                    cases.len()
                ))
            })?;
        Some((env, cases, combos))
    } else {
        None
    };

    let range = shard.map_or(0..total, |s| shard_range(total, s));
    let mut jobs: Vec<Job<'_>> = Vec::with_capacity(range.len());
    for k in range {
        let build = |table: &toml::Table, values: &[&toml::Value]| {
            scenario_for(table, &vars, values, &dir).and_then(|s| registry.build(&s).map(|_| s))
        };
        let from = Base {
            table: &base,
            dir: &dir,
            registry,
        };
        if let Some((env, cases, combos)) = &env {
            let (ci, gi) = (k / combos, k % combos);
            let values = if vars.is_empty() {
                Vec::new()
            } else {
                combination(&vars, gi)
            };
            let table = env.apply(&base, &cases[ci]);
            let scenario = build(&table, &values)
                .map_err(|e| format!("{name}: envelope run {k} ({}): {e}", env.name(&cases[ci])))?;
            jobs.push(Job {
                k,
                values,
                scenario,
                case: Some((ci, gi)),
            });
            continue;
        }
        let (values, scenario) = match (args.sample, args.seed) {
            (Some(_), Some(seed)) => {
                let mut draw = 0;
                loop {
                    let values = drawn(&vars, seed, k, draw);
                    let scenario = build(&base, &values);
                    draw += 1;
                    if scenario.is_ok() || draw >= MAX_DRAWS {
                        break (values, scenario);
                    }
                }
            }
            _ => {
                let values = if vars.is_empty() {
                    Vec::new()
                } else {
                    combination(&vars, k)
                };
                let scenario = build(&base, &values);
                (values, scenario)
            }
        };
        let scenario = scenario.map_err(|e| blame(args, &from, &vars, &values, k, &e))?;
        jobs.push(Job {
            k,
            values,
            scenario,
            case: None,
        });
    }
    let progress = Progress::new(jobs.len());
    let rows: Vec<Result<(Vec<String>, Ran), String>> = jobs
        .par_iter()
        .map(|job| {
            let row = run_one(registry, &job.scenario).map(|(cells, ran)| {
                let mut row = vec![job.k.to_string()];
                if let (Some((env, cases, _)), Some((ci, _))) = (&env, job.case) {
                    row.push(env.name(&cases[ci]));
                }
                row.extend(job.values.iter().map(|v| show(v)));
                if let Some((env, cases, _)) = &env {
                    row.extend(envelope_cells(
                        env,
                        &cases[job.case.map_or(0, |c| c.0)],
                        &job.scenario,
                    ));
                }
                row.extend(cells);
                (row, ran)
            });
            progress.inc();
            row.map_err(|e| format!("{name}: run {} ({}): {e}", job.k, job.scenario.label))
        })
        .collect();
    progress.finish();

    let mut w = csv::Writer::from_writer(Vec::new());
    let io = |e: csv::Error| format!("cannot format the CSV: {e}");
    if shard.is_none_or(|(i, _)| i == 1) {
        let mut header = vec!["run".to_owned()];
        if env.is_some() {
            header.push("case".to_owned());
        }
        header.extend(vars.iter().map(|v| format!("{}.{}", v.path.0, v.path.1)));
        if let Some((env, _, _)) = &env {
            header.extend(env.axes.iter().map(|a| a.path()));
            header.extend(["plant.seed", "initial.x", "reference.step"].map(str::to_owned));
        }
        header.extend(METRICS.iter().map(|m| (*m).to_owned()));
        w.write_record(&header).map_err(io)?;
    }
    let mut outcomes = Vec::new();
    for (job, row) in jobs.iter().zip(rows) {
        let (cells, ran) = row?;
        w.write_record(cells).map_err(io)?;
        if let Some((case, group)) = job.case {
            outcomes.push(Outcome {
                case,
                group,
                verdict: sim::bar(&ran.metrics, ran.step, ran.mass),
                metrics: ran.metrics,
                step: ran.step,
                mass: ran.mass,
            });
        }
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    let mut outputs = Outputs::default();
    outputs.add("--csv", args.csv.as_deref(), bytes);
    if let Some((env, cases, combos)) = &env {
        let groups: Vec<String> = (0..*combos)
            .map(|g| {
                if vars.is_empty() {
                    "all".to_owned()
                } else {
                    combination(&vars, g)
                        .iter()
                        .map(|v| show(v))
                        .collect::<Vec<_>>()
                        .join(" ")
                }
            })
            .collect();
        if let Some(path) = &args.summary {
            let command = std::iter::once("fuzzyc".to_owned())
                .chain(std::env::args().skip(1))
                .map(|a| {
                    if a.contains([' ', '"', '\'']) {
                        format!("'{a}'")
                    } else {
                        a
                    }
                })
                .collect::<Vec<_>>()
                .join(" ");
            let md = envelope::summary(env, cases, &outcomes, &groups, &command);
            outputs.add("--summary", Some(path), md.into_bytes());
        }
        if let Some(path) = &args.svg {
            let [(corner_rows, corner_shares), (sample_rows, sample_shares)] =
                envelope::shares(env, cases, &outcomes, groups.len());
            let mut panels = Vec::new();
            if !env.moves.is_empty() {
                panels.push((format!("{name}: corners"), corner_rows, corner_shares));
            }
            if env.sample > 0 {
                panels.push((
                    format!("random sample of {} drives and moves", env.sample),
                    sample_rows,
                    sample_shares,
                ));
            }
            let svg =
                sim::plot::envelope::envelope_svg(&panels, &groups).map_err(|e| e.to_string())?;
            outputs.add("--svg", Some(path), svg.into_bytes());
        }
    }
    Ok(match outputs.commit() {
        Ok(()) => exit(SUCCESS),
        Err(e) => e.report(),
    })
}

/// An envelope run's axis values (its own or the nominal scenario's), noise seed and move.
fn envelope_cells(env: &Envelope, case: &envelope::Case, scenario: &Scenario) -> Vec<String> {
    let plant = toml::Table::try_from(&scenario.plant).unwrap_or_default();
    let mut cells: Vec<String> = env
        .axes
        .iter()
        .zip(&case.values)
        .map(|(a, v)| match v {
            Some(v) => show(v),
            None if a.section == "plant" => plant.get(&a.key).map(show).unwrap_or_default(),
            None => scenario
                .controller
                .params
                .get(&a.key)
                .filter(|_| a.section == "controller")
                .map(show)
                .unwrap_or_default(),
        })
        .collect();
    cells.push(scenario.plant.seed.to_string());
    cells.push(sim::number(case.mv.start));
    cells.push(sim::number(case.mv.step));
    cells
}

/// What a run gives the summary beside its CSV cells.
struct Ran {
    metrics: Metrics,
    step: f64,
    mass: f64,
}

/// Progress on stderr: indicatif's bar on a terminal, otherwise (a log) a line at every
/// tenth of a sweep of at least [`PROGRESS_LINES`] runs.
struct Progress {
    bar: Option<ProgressBar>,
    /// The total and the runs done; one lock for the count and its line, so the lines come
    /// out in order from the worker threads.
    lines: Option<(usize, std::sync::Mutex<usize>)>,
}

impl Progress {
    fn new(total: usize) -> Self {
        if std::io::stderr().is_terminal() {
            let bar =
                ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            if let Ok(style) =
                ProgressStyle::with_template("[{bar:40}] {pos}/{len} runs, {eta} left")
            {
                bar.set_style(style.progress_chars("=> "));
            }
            Self {
                bar: Some(bar),
                lines: None,
            }
        } else {
            Self {
                bar: None,
                lines: (total >= PROGRESS_LINES).then(|| (total, std::sync::Mutex::new(0))),
            }
        }
    }

    fn inc(&self) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
        if let Some((total, done)) = &self.lines {
            let mut done = done
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            *done += 1;
            let n = *done;
            if n * 10 / total != (n - 1) * 10 / total {
                eprintln!("fuzzyc sweep: {n}/{total} runs");
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

fn run_one(
    registry: &ControllerRegistry,
    scenario: &Scenario,
) -> Result<(Vec<String>, Ran), String> {
    let mut controller = registry.build(scenario).map_err(|e| e.to_string())?;
    let trace =
        sim::run(scenario, &mut controller, RunOptions::default()).map_err(|e| e.to_string())?;
    let m = sim::metrics(&trace);
    let step = trace
        .samples
        .last()
        .map_or(0.0, |l| l.x_ref - scenario.initial.x);
    let verdict = sim::bar(&m, step, scenario.plant.m);
    let cells = vec![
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
        m.hold_open_fraction
            .map_or_else(String::new, |f| format!("{f:.4}")),
        m.hold_peak_u
            .map_or_else(String::new, |u| format!("{u:.4}")),
        m.stray_stop_periods.to_string(),
        u8::from(verdict.meets()).to_string(),
    ];
    Ok((
        cells,
        Ran {
            metrics: m,
            step,
            mass: scenario.plant.m,
        },
    ))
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
