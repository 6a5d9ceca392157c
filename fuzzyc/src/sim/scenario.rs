//! Scenario files: TOML with the sections `[plant]`, `[initial]`, `[controller]`,
//! `[reference]` and `[run]`; unknown keys are errors, physically impossible values are errors
//! that name their key.
//!
//! | section | keys |
//! |---|---|
//! | `[plant]` | every parameter of `docs/drive-model.md` §8 except the PID gains, by name, SI units, omitted = default; this includes the sensor and timing keys `Ts`, `noise_sd`, `n_avg`, `seed`, and the optional `pot_resolution` (m) and `delay` (s, default 0); `F_c_ratio` (0–1) gives `F_c` as a share of `F_s` instead of `F_c` |
//! | `[initial]` | `x` (m, default 0), `v` (default 0), `p1`, `p2` (Pa, default `p_atm`), `spool` (default 0), `z` (LuGre, default 0); chamber temperatures start at `T_s` |
//! | `[controller]` | `kind` (default `"pid"`) and that kind's keys: `pid` takes the gains of `docs/drive-model.md` §8 (`Kp Ki Kd tau_d dz_comp dz_eps i_lim i_zone`), `open_loop` takes `u` or `steps = [[t, u], …]`; other kinds are registered (see [`super::controller`]) |
//! | `[reference]` | `x_ref` (m), `step` (m: the target is the initial `x` plus it) or `steps = [[t, x], …]` (each held from its time on; before the first step the reference is the initial `x`); omitted = the initial `x` |
//! | `[envelope]` | the robustness envelope `fuzzyc sweep --envelope` runs ([`super::envelope`]); ignored by a run |
//! | `[run]` | `duration` (s, required), `label` (legend/CSV name, default the file stem), `integrator` (`"ros34pw2"` default, or `"rk4"`), `rtol` (default 1e-7), `rk4_dt` (s, default 1e-6) |

use super::integrate::Method;
use super::params::{Bound, PlantParams, check};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A scenario file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file cannot be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not TOML, an unknown key, a wrong type (the message carries the line and column).
    #[error("{0}")]
    Toml(String),
    /// A value outside its physical domain.
    #[error("{section}.{key} = {value}: {reason}")]
    Invalid {
        /// Section of the key.
        section: String,
        /// The key.
        key: String,
        /// The value as given.
        value: String,
        /// What it must satisfy.
        reason: String,
    },
    /// A problem with a section as a whole (or a key of a controller table).
    #[error("[{section}]: {message}")]
    Section {
        /// The section.
        section: String,
        /// What is wrong.
        message: String,
    },
    /// A key of a section that cannot be read (a wrong type, a malformed value).
    #[error("{section}.{key}: {message}")]
    Key {
        /// The section.
        section: String,
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// `[controller] kind` names no registered controller.
    #[error("controller.kind = \"{kind}\": unknown controller kind (known: {known})")]
    UnknownKind {
        /// The kind given.
        kind: String,
        /// The kinds registered.
        known: String,
    },
    /// An error at a place in the scenario's text (1-based line and column).
    #[error("line {line}, column {column}: {error}")]
    At {
        /// Line of the value (or key, or section header) the error is about.
        line: usize,
        /// Column, in characters.
        column: usize,
        /// The error.
        error: Box<ScenarioError>,
    },
}

impl ScenarioError {
    /// The message for a user, prefixed with the scenario `file` unless it already names it
    /// (the file itself could not be read).
    pub fn in_file(&self, file: &Path) -> String {
        match self {
            Self::Io { path, .. } if path == file => self.to_string(),
            Self::At {
                line,
                column,
                error,
            } => format!("{}:{line}:{column}: {error}", file.display()),
            _ => format!("{}: {self}", file.display()),
        }
    }

    /// The error without its place in the text.
    pub fn without_place(&self) -> &ScenarioError {
        match self {
            Self::At { error, .. } => error,
            other => other,
        }
    }

    /// The section and key the error is about, where it names them.
    pub fn subject(&self) -> Option<(&str, Option<&str>)> {
        match self {
            Self::Invalid { section, key, .. } | Self::Key { section, key, .. } => {
                Some((section, Some(key)))
            }
            Self::Section { section, .. } => Some((section, None)),
            Self::UnknownKind { .. } => Some(("controller", Some("kind"))),
            Self::Io { .. } | Self::Toml(_) | Self::At { .. } => None,
        }
    }

    /// This error with its place in `text` (the scenario it came from): the value of the key
    /// it names, else its section's header, else (a section the text lacks, such as a
    /// missing `[run]`) the end of the text, where it would be added.
    pub fn located(self, text: &str) -> ScenarioError {
        let Some((section, key)) = self.subject() else {
            return self;
        };
        let (line, column) =
            locate(text, section, key).unwrap_or_else(|| line_column(text, text.len()));
        ScenarioError::At {
            line,
            column,
            error: Box::new(self),
        }
    }

    pub(crate) fn invalid(section: &str, key: &str, value: f64, reason: String) -> Self {
        Self::Invalid {
            section: section.to_owned(),
            key: key.to_owned(),
            value: number(value),
            reason,
        }
    }

    pub(crate) fn section(section: &str, message: &str) -> Self {
        Self::Section {
            section: section.to_owned(),
            message: message.to_owned(),
        }
    }
}

/// `x` as a person writes it: plain for everyday magnitudes, in exponent form otherwise
/// (`1e300`, not three hundred digits).
pub fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e7).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Initial state (`[initial]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Position, m.
    #[serde(default)]
    pub x: f64,
    /// Velocity, m/s.
    #[serde(default)]
    pub v: f64,
    /// Chamber 1 pressure, Pa (default `p_atm`).
    pub p1: Option<f64>,
    /// Chamber 2 pressure, Pa (default `p_atm`).
    pub p2: Option<f64>,
    /// Spool position, −1…1.
    #[serde(default)]
    pub spool: f64,
    /// LuGre bristle deflection, m.
    #[serde(default)]
    pub z: f64,
}

impl Default for Initial {
    fn default() -> Self {
        Self {
            x: 0.0,
            v: 0.0,
            p1: None,
            p2: None,
            spool: 0.0,
            z: 0.0,
        }
    }
}

/// The position reference.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// A constant set point, m.
    Constant(f64),
    /// `(t, x)` pairs in time order, each held from its time on.
    Steps {
        /// Reference before the first step (the initial position), m.
        before: f64,
        /// The steps.
        steps: Vec<(f64, f64)>,
    },
}

impl Reference {
    /// The reference at time `t` (a step at `t_i` counts from `t_i − tol` on).
    pub fn at(&self, t: f64, tol: f64) -> f64 {
        match self {
            Reference::Constant(x) => *x,
            Reference::Steps { before, steps } => held(steps, t, tol).unwrap_or(*before),
        }
    }
}

/// The `[controller]` table: a kind and its keys, interpreted by a
/// [`super::ControllerRegistry`].
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    /// Registered kind name.
    pub kind: String,
    /// The other keys.
    pub params: toml::Table,
}

/// `[run]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunParams {
    /// Simulated time, s (rounded to a whole number of control periods).
    pub duration: f64,
    /// Integrator and tolerance.
    pub method: Method,
}

/// Default relative tolerance of the adaptive integrator.
pub const DEFAULT_RTOL: f64 = 1e-7;
/// Default step of the RK4 reference integrator, s.
pub const DEFAULT_RK4_DT: f64 = 1e-6;

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name in legends and multi-scenario CSV/JSON.
    pub label: String,
    /// Plant, sensor and timing parameters.
    pub plant: PlantParams,
    /// Initial state.
    pub initial: Initial,
    /// Controller kind and keys.
    pub controller: ControllerSpec,
    /// Position reference.
    pub reference: Reference,
    /// Duration and integrator.
    pub run: RunParams,
    /// Folder the scenario was read from (relative paths in controller keys resolve here).
    pub base_dir: PathBuf,
    /// The text it was read from, which locates errors found later (building its
    /// controller); `None` for a scenario made from a table.
    pub source: Option<std::sync::Arc<str>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileForm {
    #[serde(default)]
    plant: PlantParams,
    #[serde(default)]
    initial: Initial,
    controller: Option<toml::Table>,
    reference: Option<RefForm>,
    /// Required; an `Option` so that its absence is reported as a missing section rather
    /// than as TOML's "missing field" at line 1.
    run: Option<RunForm>,
    /// The robustness envelope, run by `fuzzyc sweep --envelope` ([`super::envelope`]); its
    /// types are checked here, the run itself does not use it.
    #[allow(dead_code)]
    envelope: Option<super::envelope::EnvelopeForm>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RefForm {
    x_ref: Option<f64>,
    steps: Option<Vec<Vec<f64>>>,
    step: Option<f64>,
}

/// Most `[t, value]` steps a table of steps may hold.
pub const MAX_STEPS: usize = 100_000;
/// Most control periods a run may have (`duration / Ts`): its trace is kept in memory, 80
/// bytes a period.
pub const MAX_PERIODS: f64 = 1e7;
/// Shortest step of the RK4 reference integrator, s.
pub const MIN_RK4_DT: f64 = 1e-8;
/// Longest step of the RK4 reference integrator, s (beyond it the friction map's stiffness
/// makes the explicit method unstable).
pub const MAX_RK4_DT: f64 = 1e-5;
/// Most RK4 steps of one run (`duration / rk4_dt`).
pub const MAX_RK4_STEPS: f64 = 2e8;
/// The control period the controllers' default gains and scales are designed for, s.
pub const DESIGN_TS: f64 = 1e-3;
/// Largest initial speed, m/s (pneumatic drives move at up to a few m/s).
pub const MAX_INITIAL_SPEED: f64 = 10.0;

/// Checks a table of `[t, value]` steps (`section.key`): pairs, finite times from 0 on in
/// order, at most [`MAX_STEPS`]; `value` checks each value.
pub(crate) fn parse_steps(
    section: &str,
    key: &str,
    rows: Vec<Vec<f64>>,
    value: impl Fn(f64) -> Result<(), ScenarioError>,
) -> Result<Vec<(f64, f64)>, ScenarioError> {
    let bad = |message: String| ScenarioError::Key {
        section: section.to_owned(),
        key: key.to_owned(),
        message,
    };
    if rows.is_empty() {
        return Err(bad("must hold at least one [t, value] pair".into()));
    }
    if rows.len() > MAX_STEPS {
        return Err(bad(format!("{} steps; at most {MAX_STEPS}", rows.len())));
    }
    let mut prev = 0.0;
    let mut steps = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let &[t, v] = row.as_slice() else {
            return Err(bad(format!(
                "step {} has {} numbers; each step is one [t, value] pair",
                i + 1,
                row.len()
            )));
        };
        if !(t.is_finite() && t >= prev) {
            return Err(bad(format!(
                "step {}: t = {t}: step times must be finite, >= 0 and non-decreasing",
                i + 1
            )));
        }
        prev = t;
        value(v)?;
        steps.push((t, v));
    }
    Ok(steps)
}

/// The value of the last step at or before `t` (a step at `t_i` counts from `t_i − tol` on),
/// in time order as [`parse_steps`] checked them.
pub(crate) fn held(steps: &[(f64, f64)], t: f64, tol: f64) -> Option<f64> {
    let n = steps.partition_point(|(ti, _)| *ti <= t + tol);
    n.checked_sub(1).map(|i| steps[i].1)
}

#[derive(Debug, Deserialize, Default, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum IntegratorName {
    #[default]
    Ros34pw2,
    Rk4,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunForm {
    duration: f64,
    label: Option<String>,
    #[serde(default)]
    integrator: IntegratorName,
    rtol: Option<f64>,
    rk4_dt: Option<f64>,
}

impl Scenario {
    /// Reads and validates a scenario file; its label defaults to the file stem.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let bytes = crate::diag::read_source(path).map_err(|source| ScenarioError::Io {
            path: path.to_owned(),
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let bytes = e.as_bytes();
            let valid = e.utf8_error().valid_up_to();
            // The valid prefix is text, so the place can be given as line and column.
            let (line, column) = line_column(&String::from_utf8_lossy(&bytes[..valid]), valid);
            ScenarioError::At {
                line,
                column,
                error: Box::new(ScenarioError::Toml(format!(
                    "not UTF-8 text (byte {} of the file is 0x{:02x})",
                    valid + 1,
                    bytes[valid]
                ))),
            }
        })?;
        let stem = path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
        let dir = path.parent().unwrap_or(Path::new(".")).to_owned();
        Self::from_toml(&text, &stem, &dir)
    }

    /// Parses and validates scenario text; `label` is used unless `[run] label` is set.
    pub fn from_toml(text: &str, label: &str, base_dir: &Path) -> Result<Self, ScenarioError> {
        let form: FileForm = toml::from_str(text).map_err(|e| {
            let error = Box::new(ScenarioError::Toml(e.message().trim_end().to_owned()));
            match e.span() {
                Some(span) => {
                    let (line, column) = line_column(text, span.start);
                    ScenarioError::At {
                        line,
                        column,
                        error,
                    }
                }
                None => *error,
            }
        })?;
        // Valid TOML by now; whether `[plant]` gives `F_c` beside `F_c_ratio`.
        let f_c_given = text
            .parse::<toml::Table>()
            .is_ok_and(|t| plant_gives(&t, "F_c"));
        let mut scenario =
            Self::from_form(form, label, base_dir, f_c_given).map_err(|e| e.located(text))?;
        scenario.source = Some(text.into());
        Ok(scenario)
    }

    /// Validates an already parsed scenario table, e.g. one a parameter sweep has edited
    /// (`table["plant"]["m"] = 2.5`); errors name the key but, having no text, no line.
    pub fn from_table(
        table: toml::Table,
        label: &str,
        base_dir: &Path,
    ) -> Result<Self, ScenarioError> {
        let f_c_given = plant_gives(&table, "F_c");
        let form =
            FileForm::deserialize(toml::Value::Table(table)).map_err(|e| table_error(&e, None))?;
        Self::from_form(form, label, base_dir, f_c_given)
    }

    fn from_form(
        form: FileForm,
        label: &str,
        base_dir: &Path,
        f_c_given: bool,
    ) -> Result<Self, ScenarioError> {
        let mut plant = form.plant;
        plant.apply_f_c_ratio("plant", f_c_given)?;
        plant.validate()?;

        let initial = form.initial;
        validate_initial(&initial, &plant)?;

        let mut table = form.controller.unwrap_or_default();
        let kind = match table.remove("kind") {
            None => "pid".to_owned(),
            Some(toml::Value::String(s)) => s,
            Some(other) => {
                return Err(ScenarioError::Key {
                    section: "controller".into(),
                    key: "kind".into(),
                    message: format!("must be a string, found {}", other.type_str()),
                });
            }
        };

        let reference = match form.reference {
            None => Reference::Constant(initial.x),
            Some(r) => parse_reference(r, &plant, initial.x)?,
        };

        let Some(run) = form.run else {
            return Err(ScenarioError::Section {
                section: "run".into(),
                message: "missing: every scenario needs a `[run]` section with `duration = …` \
                          (seconds)"
                    .into(),
            });
        };
        check("run", "duration", run.duration, Bound::Positive)?;
        check_periods(run.duration, plant.ts)?;
        if run.integrator == IntegratorName::Ros34pw2 && run.rk4_dt.is_some() {
            return Err(ScenarioError::section(
                "run",
                "rk4_dt only applies to integrator = \"rk4\"",
            ));
        }
        if run.integrator == IntegratorName::Rk4 && run.rtol.is_some() {
            return Err(ScenarioError::section(
                "run",
                "rtol only applies to integrator = \"ros34pw2\"",
            ));
        }
        let method = match run.integrator {
            IntegratorName::Ros34pw2 => {
                let rtol = run.rtol.unwrap_or(DEFAULT_RTOL);
                check("run", "rtol", rtol, Bound::Open(1e-14, 0.1))?;
                Method::Ros34pw2 { rtol }
            }
            IntegratorName::Rk4 => {
                let dt = run.rk4_dt.unwrap_or(DEFAULT_RK4_DT);
                check_rk4(dt, run.duration)?;
                Method::Rk4 { dt }
            }
        };

        Ok(Self {
            label: run.label.unwrap_or_else(|| label.to_owned()),
            plant,
            initial,
            controller: ControllerSpec {
                kind,
                params: table,
            },
            reference,
            run: RunParams {
                duration: run.duration,
                method,
            },
            base_dir: base_dir.to_owned(),
            source: None,
        })
    }

    /// Checks the plant and the initial state again, for scenarios edited in code after
    /// loading (a sweep setting `scenario.plant.m`); [`super::run()`] calls it.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.plant.validate()?;
        validate_initial(&self.initial, &self.plant)?;
        check("run", "duration", self.run.duration, Bound::Positive)?;
        check_periods(self.run.duration, self.plant.ts)?;
        match self.run.method {
            Method::Ros34pw2 { rtol } => check("run", "rtol", rtol, Bound::Open(1e-14, 0.1)),
            Method::Rk4 { dt } => check_rk4(dt, self.run.duration),
        }
    }

    /// Values that are valid but make the result implausible, as errors to print as warnings
    /// (located like load errors): a control period far from the 1 ms the controllers'
    /// default gains and scales are designed for (a PID at `Ts = 1` s runs, and ends 0.4 m
    /// off).
    pub fn implausible(&self) -> Vec<ScenarioError> {
        let mut found = Vec::new();
        let ts = self.plant.ts;
        let ratio = ts / DESIGN_TS;
        if self.controller.kind != "open_loop" && !(0.1..=10.0).contains(&ratio) {
            found.push(ScenarioError::invalid(
                "plant",
                "Ts",
                ts,
                format!(
                    "{} the {} s control period the `{}` controller's defaults are designed for; expect a poor response unless its gains were tuned for this period",
                    if ratio > 1.0 {
                        format!("{ratio:.0} times")
                    } else {
                        format!("1/{:.0} of", 1.0 / ratio)
                    },
                    number(DESIGN_TS),
                    self.controller.kind
                ),
            ));
        }
        match &self.source {
            Some(text) => found.into_iter().map(|e| e.located(text)).collect(),
            None => found,
        }
    }

    /// Number of control periods simulated.
    pub fn periods(&self) -> usize {
        ((self.run.duration / self.plant.ts).round() as usize).max(1)
    }
}

/// Whether the scenario table's `[plant]` gives `key`.
fn plant_gives(table: &toml::Table, key: &str) -> bool {
    table
        .get("plant")
        .and_then(toml::Value::as_table)
        .is_some_and(|p| p.contains_key(key))
}

/// An error of a table without text, with the section and key it names: serde's rendering
/// ends in "in `a.b`" (the path below `section`, or from the scenario's root when `section`
/// is `None`), and an unknown key is the one the message quotes.
pub(crate) fn table_error(e: &toml::de::Error, section: Option<&str>) -> ScenarioError {
    // The key path is only in the error's rendering, not in its message.
    let rendered = e.to_string();
    let text = rendered.trim_end();
    let (message, path) = match text.rsplit_once("\nin `") {
        Some((message, path)) => (message.trim_end(), Some(path.trim_end_matches('`'))),
        None => (text, None),
    };
    let unknown = message
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split_once('`'))
        .map(|(key, _)| key);
    let mut names: Vec<&str> = section.into_iter().collect();
    names.extend(path.into_iter().flat_map(|p| p.split('.')));
    if names.len() == 1 {
        names.extend(unknown);
    }
    match names.as_slice() {
        [section, key, ..] => ScenarioError::Key {
            section: (*section).to_owned(),
            key: (*key).to_owned(),
            message: message.to_owned(),
        },
        [section] => ScenarioError::Section {
            section: (*section).to_owned(),
            message: message.to_owned(),
        },
        [] => ScenarioError::Toml(message.to_owned()),
    }
}

/// The run's period count within [`MAX_PERIODS`] (checked before its trace is allocated).
fn check_periods(duration: f64, ts: f64) -> Result<(), ScenarioError> {
    let periods = duration / ts;
    if periods > MAX_PERIODS {
        return Err(ScenarioError::invalid(
            "run",
            "duration",
            duration,
            format!(
                "{periods:.3e} control periods of Ts = {ts} s (a {:.1} GB trace); at most {MAX_PERIODS:e}",
                periods * size_of::<super::Sample>() as f64 / 1e9
            ),
        ));
    }
    Ok(())
}

/// The RK4 step within [[`MIN_RK4_DT`], [`MAX_RK4_DT`]] and the run within
/// [`MAX_RK4_STEPS`] of them.
fn check_rk4(dt: f64, duration: f64) -> Result<(), ScenarioError> {
    check("run", "rk4_dt", dt, Bound::Within(MIN_RK4_DT, MAX_RK4_DT))?;
    if duration / dt > MAX_RK4_STEPS {
        return Err(ScenarioError::invalid(
            "run",
            "rk4_dt",
            dt,
            format!(
                "{:.3e} RK4 steps over the {duration} s run; at most {MAX_RK4_STEPS:e}",
                duration / dt
            ),
        ));
    }
    Ok(())
}

/// Line and column (1-based) in `text` of the value of `section.key`, or of the `[section]`
/// header when there is no key or the text does not set it.
fn locate(text: &str, section: &str, key: Option<&str>) -> Option<(usize, usize)> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let (header, value) = root
        .get_ref()
        .iter()
        .find(|(k, _)| k.get_ref().as_ref() == section)?;
    let span = key
        .and_then(|key| match value.get_ref() {
            toml::de::DeValue::Table(t) => t
                .iter()
                .find(|(k, _)| k.get_ref().as_ref() == key)
                .map(|(_, v)| v.span()),
            _ => None,
        })
        .unwrap_or_else(|| header.span());
    Some(line_column(text, span.start))
}

/// Line and column (1-based, in characters) of byte `offset` of `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (
        before.matches('\n').count() + 1,
        before[line_start..].chars().count() + 1,
    )
}

fn validate_initial(i: &Initial, p: &PlantParams) -> Result<(), ScenarioError> {
    let s = "initial";
    check(s, "x", i.x, Bound::Finite)?;
    if !(0.0..=p.l).contains(&i.x) {
        return Err(ScenarioError::invalid(
            s,
            "x",
            i.x,
            format!("must lie in [0, L] = [0, {}] m", p.l),
        ));
    }
    check(
        s,
        "v",
        i.v,
        Bound::Within(-MAX_INITIAL_SPEED, MAX_INITIAL_SPEED),
    )?;
    for (key, v) in [("p1", i.p1), ("p2", i.p2)] {
        if let Some(v) = v
            && !(v.is_finite() && v >= p.p_atm && v <= p.p_s)
        {
            return Err(ScenarioError::invalid(
                s,
                key,
                v,
                format!("must lie in [p_atm, p_s] = [{}, {}] Pa", p.p_atm, p.p_s),
            ));
        }
    }
    if !(i.spool.is_finite() && (-1.0..=1.0).contains(&i.spool)) {
        return Err(ScenarioError::invalid(
            s,
            "spool",
            i.spool,
            "must lie in [-1, 1]".into(),
        ));
    }
    // LuGre's bristles deflect by about F_s / sigma0 (0.2 mm with the defaults).
    check(s, "z", i.z, Bound::Within(-1e-2, 1e-2))?;
    Ok(())
}

fn parse_reference(r: RefForm, p: &PlantParams, x0: f64) -> Result<Reference, ScenarioError> {
    let in_stroke = |key: &str, x: f64| {
        if x.is_finite() && (0.0..=p.l).contains(&x) {
            Ok(())
        } else {
            Err(ScenarioError::invalid(
                "reference",
                key,
                x,
                format!("must lie in [0, L] = [0, {}] m", p.l),
            ))
        }
    };
    match (r.x_ref, r.steps) {
        (None, None) if r.step.is_some() => {
            let d = r.step.unwrap_or_default();
            let x = x0 + d;
            if !(d.is_finite() && x.is_finite() && (0.0..=p.l).contains(&x)) {
                return Err(ScenarioError::invalid(
                    "reference",
                    "step",
                    d,
                    format!(
                        "the target, the initial x plus the step ({x0} + {d}), must lie in \
                         [0, L] = [0, {}] m",
                        p.l
                    ),
                ));
            }
            Ok(Reference::Constant(x))
        }
        (Some(x), None) if r.step.is_none() => {
            in_stroke("x_ref", x)?;
            Ok(Reference::Constant(x))
        }
        (None, Some(rows)) if r.step.is_none() => Ok(Reference::Steps {
            before: x0,
            steps: parse_steps("reference", "steps", rows, |x| in_stroke("steps", x))?,
        }),
        _ => Err(ScenarioError::section(
            "reference",
            "give exactly one of `x_ref`, `step` (m, from the initial x) or `steps = [[t, x], …]`",
        )),
    }
}
