//! Scenario files: TOML with the sections `[plant]`, `[initial]`, `[controller]`,
//! `[reference]` and `[run]`; unknown keys are errors, physically impossible values are errors
//! that name their key.
//!
//! | section | keys |
//! |---|---|
//! | `[plant]` | every parameter of spec §7 except the PID gains, by name, SI units, omitted = default; this includes the sensor and timing keys `Ts`, `noise_sd`, `n_avg`, `seed`, and the optional `pot_resolution` (m) and `delay` (s, default 0) |
//! | `[initial]` | `x` (m, default 0), `v` (default 0), `p1`, `p2` (Pa, default `p_atm`), `spool` (default 0), `z` (LuGre, default 0); chamber temperatures start at `T_s` |
//! | `[controller]` | `kind` (default `"pid"`) and that kind's keys: `pid` takes the gains of spec §7 (`Kp Ki Kd tau_d dz_comp dz_eps i_lim i_zone`), `open_loop` takes `u` or `steps = [[t, u], …]`; other kinds are registered (see [`super::controller`]) |
//! | `[reference]` | `x_ref` (m) or `steps = [[t, x], …]` (each held from its time on; before the first step the reference is the initial `x`); omitted = the initial `x` |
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
    /// `[controller] kind` names no registered controller.
    #[error("controller.kind = \"{kind}\": unknown controller kind (known: {known})")]
    UnknownKind {
        /// The kind given.
        kind: String,
        /// The kinds registered.
        known: String,
    },
}

impl ScenarioError {
    /// The message for a user, prefixed with the scenario `file` unless it already names it
    /// (the file itself could not be read).
    pub fn in_file(&self, file: &Path) -> String {
        match self {
            Self::Io { path, .. } if path == file => self.to_string(),
            _ => format!("{}: {self}", file.display()),
        }
    }

    pub(crate) fn invalid(section: &str, key: &str, value: f64, reason: String) -> Self {
        Self::Invalid {
            section: section.to_owned(),
            key: key.to_owned(),
            value: format!("{value}"),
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
            Reference::Steps { before, steps } => steps
                .iter()
                .take_while(|(ti, _)| *ti <= t + tol)
                .last()
                .map_or(*before, |&(_, x)| x),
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
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RefForm {
    x_ref: Option<f64>,
    steps: Option<Vec<[f64; 2]>>,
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
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_owned(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
        let dir = path.parent().unwrap_or(Path::new(".")).to_owned();
        Self::from_toml(&text, &stem, &dir)
    }

    /// Parses and validates scenario text; `label` is used unless `[run] label` is set.
    pub fn from_toml(text: &str, label: &str, base_dir: &Path) -> Result<Self, ScenarioError> {
        let form: FileForm =
            toml::from_str(text).map_err(|e| ScenarioError::Toml(e.to_string()))?;
        Self::from_form(form, label, base_dir)
    }

    /// Validates an already parsed scenario table, e.g. one a parameter sweep has edited
    /// (`table["plant"]["m"] = 2.5`); errors name the key but, having no text, no line.
    pub fn from_table(
        table: toml::Table,
        label: &str,
        base_dir: &Path,
    ) -> Result<Self, ScenarioError> {
        let form = FileForm::deserialize(toml::Value::Table(table))
            .map_err(|e| ScenarioError::Toml(e.to_string().trim_end().to_owned()))?;
        Self::from_form(form, label, base_dir)
    }

    fn from_form(form: FileForm, label: &str, base_dir: &Path) -> Result<Self, ScenarioError> {
        let plant = form.plant;
        plant.validate()?;

        let initial = form.initial;
        validate_initial(&initial, &plant)?;

        let mut table = form.controller.unwrap_or_default();
        let kind = match table.remove("kind") {
            None => "pid".to_owned(),
            Some(toml::Value::String(s)) => s,
            Some(other) => {
                return Err(ScenarioError::Section {
                    section: "controller".into(),
                    message: format!("`kind` must be a string, found {}", other.type_str()),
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
        if run.duration / plant.ts > 1e9 {
            return Err(ScenarioError::invalid(
                "run",
                "duration",
                run.duration,
                "more than 1e9 control periods".into(),
            ));
        }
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
                check("run", "rk4_dt", dt, Bound::Positive)?;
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
        })
    }

    /// Checks the plant and the initial state again, for scenarios edited in code after
    /// loading (a sweep setting `scenario.plant.m`); [`super::run()`] calls it.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.plant.validate()?;
        validate_initial(&self.initial, &self.plant)?;
        check("run", "duration", self.run.duration, Bound::Positive)?;
        match self.run.method {
            Method::Ros34pw2 { rtol } => check("run", "rtol", rtol, Bound::Open(1e-14, 0.1)),
            Method::Rk4 { dt } => check("run", "rk4_dt", dt, Bound::Positive),
        }
    }

    /// Number of control periods simulated.
    pub fn periods(&self) -> usize {
        ((self.run.duration / self.plant.ts).round() as usize).max(1)
    }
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
    check(s, "v", i.v, Bound::Finite)?;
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
    check(s, "z", i.z, Bound::Finite)?;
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
        (Some(x), None) => {
            in_stroke("x_ref", x)?;
            Ok(Reference::Constant(x))
        }
        (None, Some(steps)) => {
            if steps.is_empty() {
                return Err(ScenarioError::section(
                    "reference",
                    "steps must hold at least one [t, x] pair",
                ));
            }
            let mut prev = 0.0;
            for [t, x] in &steps {
                if !(t.is_finite() && *t >= prev) {
                    return Err(ScenarioError::invalid(
                        "reference",
                        "steps",
                        *t,
                        "step times must be finite, >= 0 and non-decreasing".into(),
                    ));
                }
                prev = *t;
                in_stroke("steps", *x)?;
            }
            Ok(Reference::Steps {
                before: x0,
                steps: steps.into_iter().map(|[t, x]| (t, x)).collect(),
            })
        }
        _ => Err(ScenarioError::section(
            "reference",
            "give exactly one of `x_ref` or `steps = [[t, x], …]`",
        )),
    }
}
