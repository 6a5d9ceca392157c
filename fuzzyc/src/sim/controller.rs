//! The controller boundary: the simulator drives any [`Controller`], and scenario files name
//! one by `[controller] kind = "…"`, looked up in a [`ControllerRegistry`].
//!
//! # Adding a controller kind (how `fuzzy` and `hybrid` plug in)
//!
//! Write a type that implements [`Controller`], and a constructor that reads its keys from the
//! `[controller]` table (every key except `kind`), e.g. with [`parse_table`] into a
//! `#[serde(deny_unknown_fields)]` struct so unknown keys are errors. Then register it:
//!
//! ```
//! use fuzzyc::sim::{ControlInput, Controller, ControllerRegistry};
//! struct Bang;
//! impl Controller for Bang {
//!     fn step(&mut self, i: &ControlInput) -> f64 { (i.x_ref - i.x_meas).signum() }
//! }
//! let mut registry = ControllerRegistry::default(); // open_loop, pid
//! registry.register("bang", |_cfg| Ok(Box::new(Bang)));
//! assert!(registry.kinds().any(|k| k == "bang"));
//! ```
//!
//! The command line builds its registry in one place (`main.rs`) and passes it to
//! `fuzzyc sim`, so a new kind needs no change to the plant, the run loop or the scenario
//! parser. [`ControllerConfig::base_dir`] is the scenario file's folder, for keys such as
//! `file = "rules/drive.fcl"`.

use super::params::PlantParams;
use super::pid::{Pid, PidParams};
use super::scenario::{Scenario, ScenarioError, held, parse_steps, table_error};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::path::Path;

/// What a controller sees at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlInput {
    /// Sample time `k · Ts`, s.
    pub t: f64,
    /// Position reference, m.
    pub x_ref: f64,
    /// Filtered position measurement, m.
    pub x_meas: f64,
    /// Control period, s.
    pub ts: f64,
}

/// A discrete-time controller, called once per control period in time order.
pub trait Controller {
    /// The valve command for this sample, nominally in [−1, 1] (the simulator clamps it and
    /// rejects a non-finite command with an error).
    fn step(&mut self, input: &ControlInput) -> f64;

    /// The inputs of the controller's fuzzy regulator in the last `step` (normalised error and
    /// rate, as the controller computed them), for the trace; `None`: no regulator.
    fn regulator_inputs(&self) -> Option<[f64; 2]> {
        None
    }

    /// What the last [`Self::regulator_inputs`] are normalised by: the error (m) and the rate
    /// (m/s) at full scale of the field the law served (they can change during a run, e.g.
    /// when a hybrid's force near field hands over to the valve near field); `None`: no
    /// regulator.
    fn regulator_scales(&self) -> Option<[f64; 2]> {
        None
    }
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn step(&mut self, input: &ControlInput) -> f64 {
        (**self).step(input)
    }

    fn regulator_inputs(&self) -> Option<[f64; 2]> {
        (**self).regulator_inputs()
    }

    fn regulator_scales(&self) -> Option<[f64; 2]> {
        (**self).regulator_scales()
    }
}

/// Everything a constructor may use to build a controller of a scenario.
#[derive(Debug, Clone, Copy)]
pub struct ControllerConfig<'a> {
    /// The `kind` key.
    pub kind: &'a str,
    /// The other keys of `[controller]`.
    pub table: &'a toml::Table,
    /// The control card's settings; a controller never sees the simulated plant's physics.
    pub card: Card,
    /// Folder of the scenario file, to resolve relative paths.
    pub base_dir: &'a Path,
    /// Chamber pressures at the start of the run (`[initial]`), Pa, where given: the state a
    /// controller that models the chambers starts from (firmware knows it from its pre-charge);
    /// otherwise the model's atmosphere.
    pub initial: [Option<f64>; 2],
}

/// What a controller knows of the scenario's `[plant]`: the settings of its own card.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Card {
    /// Control period, s.
    pub ts: f64,
    /// Length of the sensor's moving-average filter, samples.
    pub n_avg: usize,
}

impl Card {
    /// The card of a plant's timing keys.
    pub fn of(plant: &PlantParams) -> Self {
        Self {
            ts: plant.ts,
            n_avg: plant.n_avg,
        }
    }
}

/// Builds a controller from its `[controller]` table.
pub type Constructor =
    Box<dyn Fn(&ControllerConfig<'_>) -> Result<Box<dyn Controller>, ScenarioError> + Send + Sync>;

/// Controller kinds by name. [`Default`] holds `open_loop` and `pid`.
pub struct ControllerRegistry {
    kinds: BTreeMap<String, Constructor>,
}

impl std::fmt::Debug for ControllerRegistry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.kinds.keys()).finish()
    }
}

impl Default for ControllerRegistry {
    fn default() -> Self {
        let mut r = Self::empty();
        r.register("open_loop", |cfg| {
            Ok(Box::new(OpenLoop::from_config(cfg)?) as Box<dyn Controller>)
        });
        r.register("pid", |cfg| {
            let params: PidParams = parse_table(cfg.table, "controller")?;
            params.validate()?;
            Ok(Box::new(Pid::new(params, cfg.card.ts)) as Box<dyn Controller>)
        });
        r
    }
}

impl ControllerRegistry {
    /// A registry without any kind.
    pub fn empty() -> Self {
        Self {
            kinds: BTreeMap::new(),
        }
    }

    /// Adds (or replaces) the constructor of `kind`.
    pub fn register<F>(&mut self, kind: &str, ctor: F)
    where
        F: Fn(&ControllerConfig<'_>) -> Result<Box<dyn Controller>, ScenarioError>
            + Send
            + Sync
            + 'static,
    {
        self.kinds.insert(kind.to_owned(), Box::new(ctor));
    }

    /// The registered kind names, sorted.
    pub fn kinds(&self) -> impl Iterator<Item = &str> {
        self.kinds.keys().map(String::as_str)
    }

    /// Builds the controller a scenario asks for; an error is located in the scenario's text
    /// where it has one.
    pub fn build(&self, scenario: &Scenario) -> Result<Box<dyn Controller>, ScenarioError> {
        self.build_unlocated(scenario)
            .map_err(|e| match &scenario.source {
                Some(text) => e.located(text),
                None => e,
            })
    }

    fn build_unlocated(&self, scenario: &Scenario) -> Result<Box<dyn Controller>, ScenarioError> {
        let spec = &scenario.controller;
        let ctor = self
            .kinds
            .get(&spec.kind)
            .ok_or_else(|| ScenarioError::UnknownKind {
                kind: spec.kind.clone(),
                known: self.kinds().collect::<Vec<_>>().join(", "),
            })?;
        ctor(&ControllerConfig {
            kind: &spec.kind,
            table: &spec.params,
            card: Card::of(&scenario.plant),
            base_dir: &scenario.base_dir,
            initial: [scenario.initial.p1, scenario.initial.p2],
        })
    }
}

/// Deserialises a table (e.g. `[controller]` without `kind`) into `T`; the error names the
/// section and the offending key.
pub fn parse_table<T: DeserializeOwned>(
    table: &toml::Table,
    section: &str,
) -> Result<T, ScenarioError> {
    T::deserialize(toml::Value::Table(table.clone())).map_err(|e| table_error(&e, Some(section)))
}

/// `kind = "open_loop"`: a constant command `u`, or a table of `[t, u]` steps (each command
/// held from its time on; 0 before the first).
#[derive(Debug, Clone)]
pub struct OpenLoop {
    steps: Vec<(f64, f64)>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OpenLoopKeys {
    u: Option<f64>,
    steps: Option<Vec<Vec<f64>>>,
}

impl OpenLoop {
    /// A constant command.
    pub fn constant(u: f64) -> Self {
        Self {
            steps: vec![(0.0, u)],
        }
    }

    fn from_config(cfg: &ControllerConfig<'_>) -> Result<Self, ScenarioError> {
        let keys: OpenLoopKeys = parse_table(cfg.table, "controller")?;
        let command = |key: &'static str| {
            move |u: f64| {
                if u.is_finite() && (-1.0..=1.0).contains(&u) {
                    Ok(())
                } else {
                    Err(ScenarioError::invalid(
                        "controller",
                        key,
                        u,
                        "the command must lie in [-1, 1]".into(),
                    ))
                }
            }
        };
        let steps = match (keys.u, keys.steps) {
            (Some(u), None) => {
                command("u")(u)?;
                vec![(0.0, u)]
            }
            (None, Some(rows)) => parse_steps("controller", "steps", rows, command("steps"))?,
            _ => {
                return Err(ScenarioError::section(
                    "controller",
                    "open_loop needs exactly one of `u` or `steps = [[t, u], …]`",
                ));
            }
        };
        Ok(Self { steps })
    }
}

impl Controller for OpenLoop {
    fn step(&mut self, input: &ControlInput) -> f64 {
        held(&self.steps, input.t, 1e-9 * input.ts).unwrap_or(0.0)
    }
}
