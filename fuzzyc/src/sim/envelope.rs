//! The robustness envelope of a scenario: its `[envelope]` section, which `fuzzyc sweep
//! --envelope` runs (docs/drive.md, *Robustness*; `examples/drive/robust.toml`).
//!
//! ```toml
//! [envelope]
//! axes = [["F_s", 12.0, 28.0], ["thermo", "energy", "polytropic", "isothermal"]]
//! moves = [[0.025, 0.45], [0.25, 0.005]]   # the corners' moves: [initial x, step], m
//! combined = 8                             # combined corners
//! corner_seed = 1
//! sample = 500                             # random draws
//! seed = 1
//! span = [0.01, 0.49]                      # the sample's starts and targets, m
//! steps = [0.005, 0.45]                    # the sample's step sizes, m
//! ```
//!
//! An axis is a key as `fuzzyc sweep --vary` names it (a bare key is a `[plant]` key,
//! otherwise `section.key`) with either two numbers, its low and high end, or a list of
//! strings, its choices (the first the nominal, as in the scenario). The scenario outside
//! `[envelope]` is the nominal point. The runs, in this order:
//!
//! * **corners**, each over every move of `moves`: the nominal scenario; every axis at each
//!   end (a range) or at each choice but the first (a list), the others nominal; then
//!   `combined` corners with every axis at once at an end or a non-nominal choice, drawn from
//!   `corner_seed`;
//! * **the sample**: `sample` draws from `seed`, each axis uniform over its range (rounded to
//!   4 significant digits) or over all its choices, the step's size log-uniform over `steps`
//!   (rounded to 0.1 mm) with either sign, the start uniform over the starts in `span` from
//!   which the target lies in `span` too, and the sensor's noise seed (`plant.seed`) drawn
//!   from 1–100 000.
//!
//! Draw k depends only on the seed and k (SplitMix64, the same on every platform).

use super::metrics::{BarVerdict, Metrics, bar_settle_limit};
use super::scenario::ScenarioError;
use serde::Deserialize;

/// SplitMix64: the draws of `fuzzyc sweep --sample` and of the envelope.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// `[envelope]` as written (types checked whenever a scenario is read; the rest by
/// [`Envelope::from_form`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeForm {
    axes: Vec<Vec<toml::Value>>,
    #[serde(default)]
    moves: Vec<[f64; 2]>,
    #[serde(default)]
    combined: usize,
    #[serde(default = "one")]
    corner_seed: u64,
    #[serde(default)]
    sample: usize,
    #[serde(default = "one")]
    seed: u64,
    span: Option<[f64; 2]>,
    steps: Option<[f64; 2]>,
}

fn one() -> u64 {
    1
}

/// The values of one axis.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValues {
    /// Low and high end.
    Range(f64, f64),
    /// The choices, the nominal first.
    Choices(Vec<String>),
}

/// One axis of the envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Section of the scenario.
    pub section: String,
    /// Key in it.
    pub key: String,
    /// Its values.
    pub values: AxisValues,
}

impl Axis {
    /// The key as `--vary` and the CSV header name it (`plant.F_s`).
    pub fn path(&self) -> String {
        format!("{}.{}", self.section, self.key)
    }

    /// The key as a person writes it in `--vary` (bare for `[plant]`).
    pub fn name(&self) -> String {
        if self.section == "plant" {
            self.key.clone()
        } else {
            self.path()
        }
    }

    /// The corner values: both ends, or every choice but the first.
    fn ends(&self) -> Vec<toml::Value> {
        match &self.values {
            AxisValues::Range(lo, hi) => vec![toml::Value::Float(*lo), toml::Value::Float(*hi)],
            AxisValues::Choices(c) => c
                .iter()
                .skip(1)
                .map(|s| toml::Value::String(s.clone()))
                .collect(),
        }
    }
}

/// A move: the initial position and the step from it, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    /// Initial x, m.
    pub start: f64,
    /// Step (target − start), m.
    pub step: f64,
}

/// Which part of the envelope a case belongs to, for the summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The nominal scenario.
    Nominal,
    /// Axis `axis` at its corner value `end` (an index into its ends), the others nominal.
    Axis {
        /// Index of the axis.
        axis: usize,
        /// Index of the end.
        end: usize,
    },
    /// Combined corner `k`.
    Combined(usize),
    /// Draw `k` of the random sample.
    Sample(usize),
}

/// One run of the envelope (before the sweep's own `--vary` product).
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// What it is.
    pub part: Part,
    /// Each axis' value (`None`: the scenario's own).
    pub values: Vec<Option<toml::Value>>,
    /// The noise seed (`plant.seed`; `None`: the scenario's).
    pub noise_seed: Option<u64>,
    /// The move.
    pub mv: Move,
}

/// The envelope of a scenario, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// The axes, in the order written.
    pub axes: Vec<Axis>,
    /// The corners' moves.
    pub moves: Vec<Move>,
    /// Combined corners.
    pub combined: usize,
    /// Their seed.
    pub corner_seed: u64,
    /// Random draws.
    pub sample: usize,
    /// Their seed.
    pub seed: u64,
    /// The sample's starts and targets, m.
    pub span: (f64, f64),
    /// The sample's step sizes, m.
    pub steps: (f64, f64),
}

/// Most runs an envelope may have before the sweep's product.
pub const MAX_CASES: usize = 100_000;

fn bad(key: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Key {
        section: "envelope".into(),
        key: key.into(),
        message: message.into(),
    }
}

/// `x` rounded to `digits` significant digits.
fn significant(x: f64, digits: usize) -> f64 {
    format!("{x:.*e}", digits.saturating_sub(1))
        .parse()
        .unwrap_or(x)
}

/// A uniform number in [0, 1) from a 64-bit draw.
fn unit(r: u64) -> f64 {
    (r >> 11) as f64 / (1u64 << 53) as f64
}

impl Envelope {
    /// The `[envelope]` of a scenario table, if it has one (types as [`EnvelopeForm`]).
    pub fn of_table(table: &toml::Table) -> Result<Option<Self>, ScenarioError> {
        let Some(value) = table.get("envelope") else {
            return Ok(None);
        };
        let form = EnvelopeForm::deserialize(value.clone())
            .map_err(|e| super::scenario::table_error(&e, Some("envelope")))?;
        Self::from_form(form).map(Some)
    }

    /// Checks the form: axes with a key and two increasing numbers or at least one string,
    /// no key twice; moves, span and steps present where needed and ordered.
    pub fn from_form(f: EnvelopeForm) -> Result<Self, ScenarioError> {
        let mut axes: Vec<Axis> = Vec::new();
        for (i, row) in f.axes.iter().enumerate() {
            let what = format!("axis {} of `axes`", i + 1);
            let Some((toml::Value::String(key), values)) = row.split_first() else {
                return Err(bad(
                    "axes",
                    format!("{what}: [KEY, values…] with KEY a string"),
                ));
            };
            let (section, key) = match key.split_once('.') {
                Some((s, k)) if !s.is_empty() && !k.is_empty() && !k.contains('.') => {
                    (s.to_owned(), k.to_owned())
                }
                None if !key.is_empty() => ("plant".to_owned(), key.clone()),
                _ => return Err(bad("axes", format!("{what}: bad key `{key}`"))),
            };
            let values = if values.iter().all(toml::Value::is_str) && !values.is_empty() {
                AxisValues::Choices(
                    values
                        .iter()
                        .filter_map(|v| v.as_str().map(str::to_owned))
                        .collect(),
                )
            } else {
                let numbers: Vec<f64> = values
                    .iter()
                    .filter_map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                    .collect();
                match numbers.as_slice() {
                    [lo, hi] if numbers.len() == values.len() && lo.is_finite() && lo < hi => {
                        AxisValues::Range(*lo, *hi)
                    }
                    _ => {
                        return Err(bad(
                            "axes",
                            format!(
                                "{what} ({key}): two numbers, low < high, or a list of strings"
                            ),
                        ));
                    }
                }
            };
            if axes.iter().any(|a| a.section == section && a.key == key) {
                return Err(bad(
                    "axes",
                    format!("{what}: {section}.{key} is given twice"),
                ));
            }
            if (section == "initial" && key == "x") || section == "reference" {
                return Err(bad(
                    "axes",
                    format!(
                        "{what}: the moves set {section}.{key}; vary them with `moves`, `span`, `steps`"
                    ),
                ));
            }
            axes.push(Axis {
                section,
                key,
                values,
            });
        }
        let moves: Vec<Move> = f
            .moves
            .iter()
            .map(|[start, step]| Move {
                start: *start,
                step: *step,
            })
            .collect();
        if moves.is_empty() && (f.combined > 0 || !axes.is_empty()) && f.sample == 0 {
            return Err(bad(
                "moves",
                "the corners need at least one [initial x, step]",
            ));
        }
        let (span, steps) = match (f.span, f.steps) {
            (Some([a, b]), Some([s0, s1])) => {
                if !(a.is_finite() && b.is_finite() && a < b) {
                    return Err(bad("span", "[low, high] with low < high, m"));
                }
                if !(s0 > 0.0 && s0 <= s1 && s1 <= b - a) {
                    return Err(bad(
                        "steps",
                        "[smallest, largest] with 0 < smallest <= largest <= the span's width, m",
                    ));
                }
                ((a, b), (s0, s1))
            }
            _ if f.sample > 0 => {
                return Err(bad("sample", "a sample needs `span` and `steps`"));
            }
            _ => ((0.0, 0.0), (0.0, 0.0)),
        };
        let envelope = Self {
            axes,
            moves,
            combined: f.combined,
            corner_seed: f.corner_seed,
            sample: f.sample,
            seed: f.seed,
            span,
            steps,
        };
        let n = envelope.corner_count().saturating_add(envelope.sample);
        if n > MAX_CASES {
            return Err(bad(
                "sample",
                format!("{n} runs; an envelope has at most {MAX_CASES}"),
            ));
        }
        Ok(envelope)
    }

    fn corner_count(&self) -> usize {
        let ends: usize = self.axes.iter().map(|a| a.ends().len()).sum();
        (1 + ends)
            .saturating_add(self.combined)
            .saturating_mul(self.moves.len())
    }

    /// The corner cases: nominal, one axis at a time, combined; each over every move.
    pub fn corners(&self) -> Vec<Case> {
        let mut heads: Vec<(Part, Vec<Option<toml::Value>>)> =
            vec![(Part::Nominal, vec![None; self.axes.len()])];
        for (i, axis) in self.axes.iter().enumerate() {
            for (e, v) in axis.ends().into_iter().enumerate() {
                let mut values = vec![None; self.axes.len()];
                values[i] = Some(v);
                heads.push((Part::Axis { axis: i, end: e }, values));
            }
        }
        for k in 0..self.combined {
            let base = mix(mix(self.corner_seed) ^ k as u64);
            let values = self
                .axes
                .iter()
                .enumerate()
                .map(|(j, a)| {
                    let r = mix(base ^ (j as u64).wrapping_mul(0xA24B_AED4_963E_E407));
                    let ends = a.ends();
                    (!ends.is_empty()).then(|| {
                        ends[((u128::from(r) * ends.len() as u128) >> 64) as usize].clone()
                    })
                })
                .collect();
            heads.push((Part::Combined(k), values));
        }
        heads
            .into_iter()
            .flat_map(|(part, values)| {
                self.moves.iter().map(move |mv| Case {
                    part,
                    values: values.clone(),
                    noise_seed: None,
                    mv: *mv,
                })
            })
            .collect()
    }

    /// The random sample's cases.
    pub fn samples(&self) -> Vec<Case> {
        (0..self.sample)
            .map(|k| {
                let base = mix(mix(self.seed) ^ k as u64);
                let draw = |j: u64| mix(base ^ j.wrapping_mul(0xA24B_AED4_963E_E407));
                let values = self
                    .axes
                    .iter()
                    .enumerate()
                    .map(|(j, a)| {
                        let r = draw(j as u64);
                        Some(match &a.values {
                            AxisValues::Range(lo, hi) => {
                                let x = lo + (hi - lo) * unit(r);
                                toml::Value::Float(significant(x, 4).clamp(*lo, *hi))
                            }
                            AxisValues::Choices(c) => toml::Value::String(
                                c[((u128::from(r) * c.len() as u128) >> 64) as usize].clone(),
                            ),
                        })
                    })
                    .collect();
                let n = self.axes.len() as u64;
                let (s0, s1) = self.steps;
                let (lo, hi) = self.span;
                let size = (s0 * (s1 / s0).powf(unit(draw(n)))).clamp(s0, s1);
                let size = ((size * 1e4).round() / 1e4).clamp(s0, s1);
                let up = draw(n + 1) >> 63 == 1;
                let (from, to) = if up { (lo, hi - size) } else { (lo + size, hi) };
                let start = from + (to - from) * unit(draw(n + 2));
                let start = ((start * 1e4).round() / 1e4).clamp(from, to);
                let noise_seed = 1 + ((u128::from(draw(n + 3)) * 100_000) >> 64) as u64;
                Case {
                    part: Part::Sample(k),
                    values,
                    noise_seed: Some(noise_seed),
                    mv: Move {
                        start,
                        step: if up { size } else { -size },
                    },
                }
            })
            .collect()
    }

    /// Every case: the corners, then the sample.
    pub fn cases(&self) -> Vec<Case> {
        let mut all = self.corners();
        all.extend(self.samples());
        all
    }

    /// The scenario table of `case`: `base` without `[envelope]`, with the case's axis
    /// values, noise seed, initial x and `[reference] step`.
    pub fn apply(&self, base: &toml::Table, case: &Case) -> toml::Table {
        let mut table = base.clone();
        table.remove("envelope");
        for (axis, value) in self.axes.iter().zip(&case.values) {
            if let Some(v) = value {
                set(&mut table, &axis.section, &axis.key, v.clone());
            }
        }
        if let Some(seed) = case.noise_seed {
            set(
                &mut table,
                "plant",
                "seed",
                toml::Value::Integer(seed as i64),
            );
        }
        set(
            &mut table,
            "initial",
            "x",
            toml::Value::Float(case.mv.start),
        );
        let mut reference = toml::Table::new();
        reference.insert("step".into(), toml::Value::Float(case.mv.step));
        table.insert("reference".into(), toml::Value::Table(reference));
        table
    }

    /// The case's name: what differs from the nominal scenario and the move, as keys
    /// (`F_s=12 x=0.025 step=0.45`; the sample's `sample 17 … seed=…`).
    pub fn name(&self, case: &Case) -> String {
        let mut parts = Vec::new();
        match case.part {
            Part::Nominal => parts.push("nominal".to_owned()),
            Part::Axis { axis, .. } => {
                let a = &self.axes[axis];
                if let Some(v) = &case.values[axis] {
                    parts.push(format!("{}={}", a.name(), show(v)));
                }
            }
            Part::Combined(k) => parts.push(format!("corner {}", k + 1)),
            Part::Sample(k) => parts.push(format!("sample {}", k + 1)),
        }
        parts.push(format!(
            "x={} step={}",
            super::number(case.mv.start),
            super::number(case.mv.step)
        ));
        parts.join(" ")
    }

    /// The keys a case sets beside the move, as `key=value` (bare for `[plant]`): what
    /// reproduces it on the nominal scenario.
    pub fn keys(&self, case: &Case) -> Vec<String> {
        let mut out: Vec<String> = self
            .axes
            .iter()
            .zip(&case.values)
            .filter_map(|(a, v)| v.as_ref().map(|v| format!("{}={}", a.name(), show(v))))
            .collect();
        if let Some(s) = case.noise_seed {
            out.push(format!("seed={s}"));
        }
        out
    }

    /// The summary's rows for `case`: which row of the corners' table (`Some(index)` into
    /// [`Envelope::corner_rows`]) or which rows of the sample's table (indices into
    /// [`Envelope::sample_rows`]) it counts in.
    fn rows_of(&self, case: &Case) -> (Option<usize>, Vec<usize>) {
        match case.part {
            Part::Nominal => (Some(0), Vec::new()),
            Part::Axis { axis, end } => {
                let before: usize = self.axes[..axis].iter().map(|a| a.ends().len()).sum();
                (Some(1 + before + end), Vec::new())
            }
            Part::Combined(_) => (Some(self.corner_rows().len() - 1), Vec::new()),
            Part::Sample(_) => {
                let mut rows = vec![0];
                let mut at = 1;
                for (a, v) in self.axes.iter().zip(&case.values) {
                    let bins = sample_bins(a);
                    if let Some(b) = v
                        .as_ref()
                        .and_then(|v| bins.iter().position(|bin| bin.holds(v)))
                    {
                        rows.push(at + b);
                    }
                    at += bins.len();
                }
                (None, rows)
            }
        }
    }

    /// The corners' table rows: nominal, each axis end, the combined corners.
    pub fn corner_rows(&self) -> Vec<String> {
        let mut rows = vec!["nominal".to_owned()];
        for a in &self.axes {
            for v in a.ends() {
                rows.push(format!("{} = {}", a.name(), show(&v)));
            }
        }
        if self.combined > 0 {
            rows.push(format!("{} combined corners", self.combined));
        }
        rows
    }

    /// The sample's table rows: all, then each axis' low and high third (or each choice).
    pub fn sample_rows(&self) -> Vec<String> {
        let mut rows = vec!["all".to_owned()];
        for a in &self.axes {
            for b in sample_bins(a) {
                rows.push(format!("{} {}", a.name(), b.label()));
            }
        }
        rows
    }
}

/// A bin of an axis in the sample's table.
enum Bin {
    Between(f64, f64),
    Is(String),
}

impl Bin {
    fn holds(&self, v: &toml::Value) -> bool {
        match (self, v) {
            (Bin::Between(lo, hi), v) => v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .is_some_and(|x| x >= *lo && x <= *hi),
            (Bin::Is(s), toml::Value::String(t)) => s == t,
            _ => false,
        }
    }

    fn label(&self) -> String {
        match self {
            Bin::Between(lo, hi) => format!("{}–{}", short(*lo), short(*hi)),
            Bin::Is(s) => format!("= {s}"),
        }
    }
}

/// The sample bins of an axis: the low and the high third of a range, each choice.
fn sample_bins(a: &Axis) -> Vec<Bin> {
    match &a.values {
        AxisValues::Range(lo, hi) => {
            let third = (hi - lo) / 3.0;
            vec![Bin::Between(*lo, lo + third), Bin::Between(hi - third, *hi)]
        }
        AxisValues::Choices(c) => c.iter().map(|s| Bin::Is(s.clone())).collect(),
    }
}

/// A number with 3 significant digits, as a person writes it.
fn short(x: f64) -> String {
    super::number(significant(x, 3))
}

/// A value as the CSV and names show it.
pub fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(x) => super::number(*x),
        other => other.to_string(),
    }
}

/// Sets `section.key` of a scenario table (making the section if needed; a key that is not
/// a table's is overwritten by a table).
pub fn set(table: &mut toml::Table, section: &str, key: &str, value: toml::Value) {
    let entry = table
        .entry(section.to_owned())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if !entry.is_table() {
        *entry = toml::Value::Table(toml::Table::new());
    }
    if let toml::Value::Table(t) = entry {
        t.insert(key.to_owned(), value);
    }
}

/// One finished run of an envelope sweep, for the summary.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Index into [`Envelope::cases`].
    pub case: usize,
    /// The sweep's group (its `--vary` values, e.g. the backend), an index into the groups.
    pub group: usize,
    /// The run's metrics.
    pub metrics: Metrics,
    /// The bar's verdict.
    pub verdict: BarVerdict,
    /// The step, m.
    pub step: f64,
    /// The moving mass, kg.
    pub mass: f64,
}

impl Outcome {
    /// How far the run is from the bar: the largest of final error, tail error and overshoot
    /// over 0.5 mm and settling time over its limit; ≤ 1 meets the bar. A run that never
    /// settles into ±2 mm ranks above every run that does (1000 plus its final error over
    /// 0.5 mm).
    pub fn badness(&self) -> f64 {
        let m = &self.metrics;
        let Some(t) = m.settling_time_s.band_2mm else {
            return 1000.0 + m.steady_state_error_m.abs() / super::BAR_ERROR;
        };
        let settle = t / bar_settle_limit(self.step, self.mass);
        [
            m.steady_state_error_m.abs() / super::BAR_ERROR,
            m.max_tail_error_m / super::BAR_ERROR,
            m.overshoot_m / super::BAR_ERROR,
            settle,
        ]
        .into_iter()
        .fold(0.0, f64::max)
    }
}

/// The worst figures of a set of runs.
#[derive(Debug, Clone, Default)]
struct Tally {
    runs: usize,
    meet: usize,
    final_m: f64,
    overshoot_m: f64,
    settle_s: Option<f64>,
    unsettled: usize,
}

impl Tally {
    fn add(&mut self, o: &Outcome) {
        self.runs += 1;
        self.meet += usize::from(o.verdict.meets());
        self.final_m = self.final_m.max(o.metrics.steady_state_error_m.abs());
        self.overshoot_m = self.overshoot_m.max(o.metrics.overshoot_m);
        match o.metrics.settling_time_s.band_2mm {
            Some(t) => self.settle_s = Some(self.settle_s.map_or(t, |s: f64| s.max(t))),
            None => self.unsettled += 1,
        }
    }

    fn cells(&self) -> [String; 4] {
        if self.runs == 0 {
            return ["—".into(), "—".into(), "—".into(), "—".into()];
        }
        let worst = self.settle_s.map_or("—".into(), |t| format!("{t:.2}"));
        let settle = if self.unsettled > 0 {
            format!("{worst}, {} never", self.unsettled)
        } else {
            worst
        };
        [
            format!("{} / {}", self.meet, self.runs),
            format!("{:.2}", self.final_m * 1e3),
            format!("{:.2}", self.overshoot_m * 1e3),
            settle,
        ]
    }
}

/// The tallies of one table: `rows × groups`.
fn tallies(
    env: &Envelope,
    cases: &[Case],
    outcomes: &[Outcome],
    groups: usize,
    corners: bool,
) -> Vec<Vec<Tally>> {
    let n = if corners {
        env.corner_rows().len()
    } else {
        env.sample_rows().len()
    };
    let mut t = vec![vec![Tally::default(); groups]; n];
    for o in outcomes {
        let (corner, sample) = env.rows_of(&cases[o.case]);
        if corners {
            if let Some(r) = corner {
                t[r][o.group].add(o);
            }
        } else {
            for r in sample {
                t[r][o.group].add(o);
            }
        }
    }
    t
}

/// A table's row names and, per row and group, the share of runs meeting the bar (`None`:
/// no runs).
pub type Shares = (Vec<String>, Vec<Vec<Option<f64>>>);

/// The shares of runs meeting the bar per row and group, for the figure: the corners' rows,
/// then the sample's.
pub fn shares(env: &Envelope, cases: &[Case], outcomes: &[Outcome], groups: usize) -> [Shares; 2] {
    let share = |t: &Vec<Vec<Tally>>| -> Vec<Vec<Option<f64>>> {
        t.iter()
            .map(|row| {
                row.iter()
                    .map(|g| (g.runs > 0).then(|| g.meet as f64 / g.runs as f64))
                    .collect()
            })
            .collect()
    };
    [
        (
            env.corner_rows(),
            share(&tallies(env, cases, outcomes, groups, true)),
        ),
        (
            env.sample_rows(),
            share(&tallies(env, cases, outcomes, groups, false)),
        ),
    ]
}

/// How many of the worst runs per group the summary names.
pub const WORST: usize = 10;

/// The Markdown summary: per group (`groups[i]`, e.g. `backend = f64`) the bar met and the
/// worst final error, overshoot and settling time on each row of the corners' table and of
/// the sample's table, the misses by criterion, and the worst runs by name.
pub fn summary(
    env: &Envelope,
    cases: &[Case],
    outcomes: &[Outcome],
    groups: &[String],
    command: &str,
) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let g = groups.len();
    let _ = writeln!(s, "Made by\n\n    {command}\n");
    let corner_runs = outcomes
        .iter()
        .filter(|o| !matches!(cases[o.case].part, Part::Sample(_)))
        .count();
    let _ = writeln!(
        s,
        "{} corner runs ({} moves each) and {} sample runs per {}; \"meet\": runs meeting the \
         whole bar / runs; worst final error and overshoot in mm, worst settling into ±2 mm in s \
         (\"n never\": runs not inside ±2 mm at the end).\n",
        corner_runs / g.max(1),
        env.moves.len(),
        env.sample,
        if g > 1 { "group" } else { "sweep" },
    );
    let header = |s: &mut String, first: &str| {
        let mut h = format!("| {first} |");
        let mut rule = String::from("|---|");
        for name in groups {
            let _ = write!(h, " {name}: meet | final | overshoot | settling |");
            rule.push_str("---:|---:|---:|---:|");
        }
        let _ = writeln!(s, "{h}\n{rule}");
    };
    let _ = writeln!(
        s,
        "| group | part | runs | meet the bar | end > 1 mm off | never into ±2 mm | worst final (mm) | worst overshoot (mm) |\n|---|---|---:|---:|---:|---:|---:|---:|"
    );
    for (gi, name) in groups.iter().enumerate() {
        for (part, sample) in [("corners", false), ("sample", true)] {
            let mine: Vec<&Outcome> = outcomes
                .iter()
                .filter(|o| {
                    o.group == gi && matches!(cases[o.case].part, Part::Sample(_)) == sample
                })
                .collect();
            if mine.is_empty() {
                continue;
            }
            let mut t = Tally::default();
            mine.iter().for_each(|o| t.add(o));
            let far = mine
                .iter()
                .filter(|o| o.metrics.steady_state_error_m.abs() > 1e-3)
                .count();
            let _ = writeln!(
                s,
                "| {name} | {part} | {} | {} ({:.1} %) | {far} | {} | {:.2} | {:.2} |",
                t.runs,
                t.meet,
                100.0 * t.meet as f64 / t.runs as f64,
                t.unsettled,
                t.final_m * 1e3,
                t.overshoot_m * 1e3
            );
        }
    }
    let _ = writeln!(s);
    for (title, corners, rows) in [
        (
            "Corners: each axis at an end, the others nominal",
            true,
            env.corner_rows(),
        ),
        (
            "Random sample: all, and the runs in each axis' low and high third",
            false,
            env.sample_rows(),
        ),
    ] {
        let t = tallies(env, cases, outcomes, g, corners);
        if t.iter().all(|row| row.iter().all(|c| c.runs == 0)) {
            continue;
        }
        let _ = writeln!(s, "**{title}**\n");
        header(&mut s, if corners { "corner" } else { "sample" });
        for (name, row) in rows.iter().zip(&t) {
            let mut line = format!("| {name} |");
            for c in row {
                for cell in c.cells() {
                    let _ = write!(line, " {cell} |");
                }
            }
            let _ = writeln!(s, "{line}");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "**Misses by criterion** (corners / sample)\n");
    let _ = writeln!(
        s,
        "| group | final | tail | overshoot | settling |\n|---|---:|---:|---:|---:|"
    );
    for (gi, name) in groups.iter().enumerate() {
        let count = |sample: bool, f: fn(&BarVerdict) -> bool| {
            outcomes
                .iter()
                .filter(|o| {
                    o.group == gi
                        && matches!(cases[o.case].part, Part::Sample(_)) == sample
                        && !f(&o.verdict)
                })
                .count()
        };
        let pair = |f: fn(&BarVerdict) -> bool| format!("{} / {}", count(false, f), count(true, f));
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} |",
            pair(|v| v.final_error),
            pair(|v| v.tail_error),
            pair(|v| v.overshoot),
            pair(|v| v.settling)
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "**Worst runs** (by the largest of final error, tail error, overshoot over 0.5 mm and \
         settling time over its limit); the keys reproduce a run on the nominal scenario.\n"
    );
    let _ = writeln!(
        s,
        "| group | run | keys | final (mm) | tail (mm) | overshoot (mm) | settling (s) | misses |\n|---|---|---|---:|---:|---:|---:|---|"
    );
    for (gi, name) in groups.iter().enumerate() {
        let mut mine: Vec<&Outcome> = outcomes
            .iter()
            .filter(|o| o.group == gi && !o.verdict.meets())
            .collect();
        mine.sort_by(|a, b| b.badness().total_cmp(&a.badness()));
        for o in mine.iter().take(WORST) {
            let case = &cases[o.case];
            let m = &o.metrics;
            let mut keys = env.keys(case);
            keys.push(format!("initial.x={}", super::number(case.mv.start)));
            keys.push(format!("reference.step={}", super::number(case.mv.step)));
            let _ = writeln!(
                s,
                "| {name} | {} | `{}` | {:.2} | {:.2} | {:.2} | {} | {} |",
                env.name(case),
                keys.join(" "),
                m.steady_state_error_m * 1e3,
                m.max_tail_error_m * 1e3,
                m.overshoot_m * 1e3,
                m.settling_time_s
                    .band_2mm
                    .map_or("—".into(), |t| format!("{t:.2}")),
                o.verdict.misses().join(", ")
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn envelope(text: &str) -> Result<Option<Envelope>, ScenarioError> {
        Envelope::of_table(&text.parse::<toml::Table>().unwrap())
    }

    #[test]
    fn corners_and_samples() {
        let e = envelope(
            "[envelope]\naxes = [[\"F_s\", 12, 28], [\"thermo\", \"energy\", \"isothermal\"]]\n\
             moves = [[0.1, 0.05], [0.3, -0.2]]\ncombined = 2\nsample = 50\nspan = [0.01, 0.49]\n\
             steps = [0.005, 0.45]\n",
        )
        .unwrap()
        .unwrap();
        let c = e.corners();
        // nominal, F_s at both ends, thermo = isothermal, two combined: 6 × 2 moves.
        assert_eq!(c.len(), 12);
        assert_eq!(e.corner_rows().len(), 5);
        assert_eq!(e.name(&c[2]), "F_s=12 x=0.1 step=0.05");
        assert_eq!(c[2].values[0], Some(toml::Value::Float(12.0)));
        assert_eq!(c[10].part, Part::Combined(1));
        assert!(c[10].values.iter().all(Option::is_some));
        let s = e.samples();
        assert_eq!(s, e.samples());
        assert_eq!(s.len(), 50);
        let mut thermo = [false; 2];
        for case in &s {
            let target = case.mv.start + case.mv.step;
            assert!((0.01 - 1e-12..=0.49 + 1e-12).contains(&target), "{case:?}");
            assert!((0.005..=0.45).contains(&case.mv.step.abs()), "{case:?}");
            let f = case.values[0].as_ref().unwrap().as_float().unwrap();
            assert!((12.0..=28.0).contains(&f));
            thermo[usize::from(case.values[1] == Some(toml::Value::String("isothermal".into())))] =
                true;
            // The sample's rows: all, and one bin per axis at most.
            let (corner, rows) = e.rows_of(case);
            assert!(corner.is_none() && rows[0] == 0 && rows.len() <= 3);
        }
        assert_eq!(thermo, [true, true]);
        let table: toml::Table =
            "[plant]\nm = 2\n[reference]\nx_ref = 0.3\n[envelope]\naxes = []\n"
                .parse()
                .unwrap();
        let t = e.apply(&table, &s[0]);
        assert!(t.get("envelope").is_none());
        assert!(t["reference"].get("x_ref").is_none());
        assert!(t["plant"].get("seed").is_some() && t["plant"].get("F_s").is_some());
    }

    #[test]
    fn bad_envelopes_name_the_key() {
        for (text, key) in [
            ("axes = [[\"F_s\", 28, 12]]\nmoves = [[0.1, 0.1]]", "axes"),
            ("axes = [[\"F_s\", 12]]\nmoves = [[0.1, 0.1]]", "axes"),
            ("axes = [[3, 12, 28]]\nmoves = [[0.1, 0.1]]", "axes"),
            (
                "axes = [[\"m\", 1, 2], [\"m\", 1, 3]]\nmoves = [[0.1, 0.1]]",
                "axes",
            ),
            (
                "axes = [[\"initial.x\", 0.1, 0.2]]\nmoves = [[0.1, 0.1]]",
                "axes",
            ),
            ("axes = [[\"m\", 1, 2]]", "moves"),
            ("axes = []\nsample = 3", "sample"),
            (
                "axes = []\nsample = 3\nspan = [0.4, 0.1]\nsteps = [0.01, 0.1]",
                "span",
            ),
            (
                "axes = []\nsample = 3\nspan = [0.1, 0.4]\nsteps = [0.01, 0.5]",
                "steps",
            ),
            ("axes = []\nwhat = 3", "what"),
        ] {
            let e = envelope(&format!("[envelope]\n{text}\n")).unwrap_err();
            assert_eq!(e.subject(), Some(("envelope", Some(key))), "{text}: {e}");
        }
        assert_eq!(envelope("[plant]\nm = 1\n").unwrap(), None);
    }
}
