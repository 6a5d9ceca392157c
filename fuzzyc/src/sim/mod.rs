//! Simulator of the pneumatic drive of `docs/drive-model.md`: a rodless cylinder moved by one
//! proportional 5/3 valve, a noisy potentiometer with a moving-average filter, and any
//! [`Controller`].
//!
//! ```text
//! Scenario (TOML) ─► Plant (ODE) ◄─ valve command (ZOH) ◄─ Controller ◄─ Sensor/filter ◄─ x
//!                    └─ integrate (ROS34PW2) sample to sample ─► Trace ─► metrics / CSV / SVG
//! ```
//!
//! The library API used by `fuzzyc sim`, the drive controllers and sweeps:
//!
//! ```
//! use fuzzyc::sim::{self, ControllerRegistry, RunOptions, Scenario};
//! let scenario = Scenario::from_toml(
//!     "[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n[reference]\nx_ref = 0.3\n[run]\nduration = 0.05\n",
//!     "doc",
//!     std::path::Path::new("."),
//! )?;
//! let mut controller = ControllerRegistry::default().build(&scenario)?; // kind = "pid"
//! let trace = sim::run(&scenario, &mut controller, RunOptions::default())?;
//! let m = sim::metrics(&trace);
//! assert!(trace.samples.last().unwrap().x > 0.1 && m.peak_speed_mps > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! * [`Scenario`] — a validated scenario file (see [`scenario`] for the keys);
//!   [`Scenario::from_table`] revalidates a table a sweep has edited.
//! * [`ControllerRegistry`] — controller kinds by name (`open_loop`, `pid`; more are
//!   registered by the caller, see [`controller`]).
//! * [`run()`] — the closed loop; a [`Trace`] with one [`Sample`] per control period, or a
//!   [`SimError`] (never NaN in a trace).
//! * [`metrics()`] — the step-response [`Metrics`] of a trace; [`output`] formats CSV and JSON,
//!   [`plot::svg`] draws one or several traces.
//!
//! Physics notes: pressures stay within [p_atm, p_s] on the reference scenarios, but a heavy
//! payload braking into a small chamber compresses it above the supply pressure (air then
//! flows back into the supply), as in a real drive; nothing clips it.

pub mod controller;
pub mod envelope;
pub mod flow;
pub mod friction;
pub mod integrate;
pub mod metrics;
pub mod output;
pub mod params;
pub mod pid;
pub mod plant;
pub mod plot;
pub mod run;
pub mod scenario;
pub mod sensor;

pub use controller::{
    Card, ControlInput, Controller, ControllerConfig, ControllerRegistry, OpenLoop, parse_table,
};
pub use integrate::{Method, Stats};
pub use metrics::{BAR_ERROR, BarVerdict, Metrics, Settling, bar, bar_settle_limit, metrics};
pub use params::{FlowModel, Friction, PlantParams, Thermo};
pub use pid::{Pid, PidParams};
pub use run::{RunOptions, Sample, SimError, Trace, run};
pub use scenario::{Initial, Reference, Scenario, ScenarioError, number};
