//! `fuzzyc identify`: the controller's drive model (`drive::model`) from the recordings of the
//! source study's measuring stands, for any drive size (`docs/identify.md`).
//!
//! ```text
//! STAND.toml ─► stand (drive, recordings) ─► noise      (standstill)          noise_sd
//!                                          ├► charge     (charge_1, charge_2)  V01, V02
//!                                          ├► friction   (force stand)         m, F_s, F_c, v_s, b_v
//!                                          └► response   (plan runs, others)   k_conn | C_iso, b_iso; dz, tau_v
//!                                             (the simulator fitted, 1–3 held)
//!            ─► report: MODEL.toml (what `[controller] model = …` reads), JSON, SVG
//! ```
//!
//! Every recording is read and checked before anything is computed; a problem with the input
//! is a [`Problem`] naming the file, line and column, and nothing is written. A recording the
//! stand file does not name leaves its keys at the nominal model's, with a warning.

pub mod charge;
pub mod friction;
pub mod lsq;
pub mod noise;
pub mod plot;
pub mod report;
pub mod response;
pub mod stand;

use crate::drive::model::DriveModel;
use crate::sim::PlantParams;
use serde::Serialize;
use stand::{Named, Recording, Stand};
use std::collections::BTreeMap;
use std::path::Path;

/// A problem with the input, at a place in a file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, thiserror::Error)]
#[error("{}", self.render())]
pub struct Problem {
    /// The file.
    pub file: String,
    /// 1-based line, where there is one.
    pub line: Option<usize>,
    /// 1-based column in characters, where there is one.
    pub column: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl Problem {
    /// A problem with a file as a whole.
    pub fn file(file: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_owned(),
            line: None,
            column: None,
            message: message.into(),
        }
    }

    /// A problem at a line and column of a file.
    pub fn at(file: &str, line: usize, column: usize, message: impl Into<String>) -> Self {
        Self {
            file: file.to_owned(),
            line: Some(line),
            column: Some(column),
            message: message.into(),
        }
    }

    fn render(&self) -> String {
        match (self.line, self.column) {
            (Some(l), Some(c)) => format!("{}:{l}:{c}: {}", self.file, self.message),
            (Some(l), None) => format!("{}:{l}: {}", self.file, self.message),
            _ => format!("{}: {}", self.file, self.message),
        }
    }
}

/// `n thing` or `n things`.
pub(crate) fn plural(n: usize, thing: &str) -> String {
    if n == 1 {
        format!("1 {thing}")
    } else {
        format!("{n} {thing}s")
    }
}

/// Where a key of the written model comes from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "source", rename_all = "lowercase")]
pub enum Source {
    /// Identified from a recording, with its standard error.
    Identified {
        /// Standard error (same unit as the value).
        se: f64,
        /// The recording(s).
        from: String,
    },
    /// Given in the stand file's `[drive]`.
    Stand,
    /// Not identified: the nominal model's.
    Nominal,
}

/// A recording used, for the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Used {
    /// Its key in `[recordings]`.
    pub key: String,
    /// The file as the stand file names it.
    pub file: String,
    /// Rows read.
    pub rows: usize,
}

/// Everything identification found.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The stand file.
    pub stand: Stand,
    /// The identified model, as plant parameters (the card's `Ts` from the stand file).
    pub model: PlantParams,
    /// Where each key of the model file comes from, by key.
    pub sources: BTreeMap<&'static str, Source>,
    /// Stage 1.
    pub noise: Option<noise::Noise>,
    /// Stage 2, chambers 1 and 2.
    pub charge: [Option<charge::Charge>; 2],
    /// Stage 3.
    pub friction: Option<friction::FrictionFit>,
    /// Stage 4.
    pub response: Option<response::ResponseFit>,
    /// The recordings read.
    pub used: Vec<Used>,
    /// The charge recordings (for the figure).
    pub charge_recs: [Option<Recording>; 2],
    /// The force-stand recording (for the figure).
    pub friction_rec: Option<Recording>,
    /// The response runs (for the figure).
    pub runs: Vec<response::Run>,
    /// What is not identified and why, and other warnings.
    pub warnings: Vec<Problem>,
}

/// The keys stage 4 identifies for a flow model.
fn response_keys(model: crate::sim::FlowModel) -> &'static [&'static str] {
    match model {
        crate::sim::FlowModel::Sanville => &["k_conn", "dz", "tau_v"],
        crate::sim::FlowModel::Iso6358 => &["C_iso", "b_iso", "dz", "tau_v"],
    }
}

/// Identifies the drive model of the stand file `path`; `progress` gets a line now and then.
pub fn identify_file(
    path: &Path,
    progress: &(dyn Fn(String) + Sync),
) -> Result<Identification, Problem> {
    identify(Stand::load(path)?, progress)
}

/// Identifies the drive model of a loaded stand file.
pub fn identify(
    stand: Stand,
    progress: &(dyn Fn(String) + Sync),
) -> Result<Identification, Problem> {
    let stand_name = stand.file.display().to_string();
    let nominal = DriveModel::nominal().params().clone();
    let d = &stand.drive;
    let mut model = PlantParams {
        d: d.d,
        l: d.l,
        p_s: d.p_s,
        p_atm: d.p_atm,
        t_s: d.t_s,
        a_valve: d.a_valve.unwrap_or(nominal.a_valve),
        flow_model: d.flow_model,
        ts: d.ts,
        n_avg: 1,
        noise_sd: 0.0,
        ..nominal.clone()
    };
    // The nominal sonic conductance is the nominal valve's; a valve of another rating starts
    // the fit (and stays, if not identified) in proportion to its area.
    model.c_iso = nominal.c_iso * model.a_valve / nominal.a_valve;
    let mut sources: BTreeMap<&'static str, Source> = BTreeMap::new();
    for key in ["D", "L", "p_s", "p_atm", "T_s"] {
        sources.insert(key, Source::Stand);
    }
    if d.a_valve.is_some() {
        sources.insert("A_valve", Source::Stand);
    }
    let mut warnings = Vec::new();
    let mut used = Vec::new();

    // Read everything first.
    let mut read = |key: &'static str,
                    named: Option<&Named>,
                    required: &[&str],
                    optional: &[&str],
                    min_rows: usize,
                    gives: &str|
     -> Result<Option<Recording>, Problem> {
        let Some(named) = named else {
            warnings.push(Problem::file(
                &stand_name,
                format!("no `{key}` recording in [recordings]: {gives} stay nominal"),
            ));
            return Ok(None);
        };
        if !named.path.is_file() {
            return Err(Problem::at(
                &stand_name,
                named.at.0,
                named.at.1,
                format!(
                    "recordings.{key} = \"{}\": no such file (`{}`)",
                    named.written,
                    named.path.display()
                ),
            ));
        }
        let rec = stand::read_recording(named, required, optional, min_rows)?;
        used.push(Used {
            key: key.to_owned(),
            file: named.written.clone(),
            rows: rec.len(),
        });
        Ok(Some(rec))
    };
    let standstill = read(
        "standstill",
        stand.single.get("standstill"),
        &["t", "x_meas"],
        &[],
        noise::MIN_ROWS,
        "`noise_sd`",
    )?;
    let charge_1 = read(
        "charge_1",
        stand.single.get("charge_1"),
        &["t", "q", "p"],
        &[],
        charge::MIN_ROWS,
        "`V01`",
    )?;
    let charge_2 = read(
        "charge_2",
        stand.single.get("charge_2"),
        &["t", "q", "p"],
        &[],
        charge::MIN_ROWS,
        "`V02`",
    )?;
    let friction_rec = read(
        "friction",
        stand.single.get("friction"),
        &["t", "v", "f"],
        &["x"],
        friction::MIN_ROWS,
        "`m`, `F_s`, `F_c`, `v_s`, `b_v`",
    )?;
    let mut runs = Vec::new();
    if stand.response.is_empty() {
        let keys = response_keys(d.flow_model).join("`, `");
        warnings.push(Problem::file(
            &stand_name,
            format!("no `response` recording in [recordings]: `{keys}` stay nominal"),
        ));
    }
    for named in &stand.response {
        if !named.path.is_file() {
            return Err(Problem::at(
                &stand_name,
                named.at.0,
                named.at.1,
                format!(
                    "recordings.response: \"{}\": no such file (`{}`)",
                    named.written,
                    named.path.display()
                ),
            ));
        }
        let rec = stand::read_recording(
            named,
            &["t", "u", "x_meas"],
            &["p1", "p2"],
            response::MIN_ROWS,
        )?;
        if rec.has("p1") != rec.has("p2") {
            warnings.push(Problem::file(
                &rec.name,
                "only one chamber pressure recorded: the pressures are not fitted",
            ));
        }
        used.push(Used {
            key: "response".into(),
            file: named.written.clone(),
            rows: rec.len(),
        });
        rec.check_on_stroke("x_meas", d.l)?;
        runs.push(response::Run::from_recording(&rec)?);
    }

    // Stage 1.
    let noise = match &standstill {
        Some(rec) => {
            rec.check_on_stroke("x_meas", d.l)?;
            let n = noise::identify(rec)?;
            model.noise_sd = n.noise_sd;
            sources.insert(
                "noise_sd",
                Source::Identified {
                    se: n.se,
                    from: file_of(&stand, "standstill"),
                },
            );
            Some(n)
        }
        None => {
            model.noise_sd = nominal.noise_sd;
            None
        }
    };
    progress("noise identified".into());
    // Stage 2.
    let mut charges = [None, None];
    for (i, rec) in [&charge_1, &charge_2].into_iter().enumerate() {
        if let Some(rec) = rec {
            let c = charge::identify(
                rec,
                i as u8 + 1,
                model.rho0,
                model.r_gas,
                model.t_s,
                model.p_atm,
            )?;
            let (key, rkey) = if i == 0 {
                ("V01", "charge_1")
            } else {
                ("V02", "charge_2")
            };
            if i == 0 {
                model.v01 = c.v0;
            } else {
                model.v02 = c.v0;
            }
            sources.insert(
                key,
                Source::Identified {
                    se: c.se,
                    from: file_of(&stand, rkey),
                },
            );
            charges[i] = Some(c);
        }
    }
    progress("dead volumes identified".into());
    // Stage 3.
    let friction_fit = match &friction_rec {
        Some(rec) => {
            let f = friction::identify(rec)?;
            let open = undetermined(&friction::KEYS, &f.se, &rec.name, &mut warnings);
            let [m, f_s, f_c, v_s, b_v] = f.values;
            let fitted = |i: usize| !open.contains(&friction::KEYS[i]);
            if fitted(0) {
                model.m = m;
            }
            if fitted(1) {
                model.f_s = f_s.max(0.0);
            }
            if fitted(2) {
                model.f_c = f_c.clamp(0.0, model.f_s);
            }
            if fitted(3) {
                model.v_s = v_s.clamp(1e-6, 10.0);
            }
            if fitted(4) {
                model.b_v = b_v.max(0.0);
            }
            model.f_c = model.f_c.min(model.f_s);
            if fitted(1) && fitted(2) && f_c > f_s {
                warnings.push(Problem::file(
                    &rec.name,
                    format!(
                        "the fit gives F_c = {f_c:.2} N above F_s = {f_s:.2} N (no Stribeck \
                         drop): F_c is written as F_s"
                    ),
                ));
            }
            let from = file_of(&stand, "friction");
            for (key, se) in friction::KEYS.iter().zip(f.se) {
                if open.contains(key) {
                    continue;
                }
                sources.insert(
                    key,
                    Source::Identified {
                        se,
                        from: from.clone(),
                    },
                );
            }
            Some(f)
        }
        None => None,
    };
    progress("friction identified".into());
    // Stage 4.
    let response_fit = if runs.is_empty() {
        None
    } else {
        let fit = response::identify(&model, &runs, model.noise_sd, progress)?;
        if !fit.converged {
            warnings.push(Problem::file(
                &stand_name,
                "the response fit stopped before converging; the valve's values are the best found",
            ));
        }
        let from = stand
            .response
            .iter()
            .map(|n| n.written.clone())
            .collect::<Vec<_>>()
            .join(", ");
        let open = undetermined(&fit.keys, &fit.se, &from, &mut warnings);
        for ((key, v), se) in fit.keys.iter().zip(&fit.values).zip(&fit.se) {
            if open.contains(key) {
                continue;
            }
            match *key {
                "k_conn" => model.k_conn = *v,
                "C_iso" => model.c_iso = *v,
                "b_iso" => model.b_iso = *v,
                "dz" => model.dz = *v,
                _ => model.tau_v = *v,
            }
            sources.insert(
                key,
                Source::Identified {
                    se: *se,
                    from: from.clone(),
                },
            );
        }
        Some(fit)
    };
    Ok(Identification {
        stand,
        model,
        sources,
        noise,
        charge: charges,
        friction: friction_fit,
        response: response_fit,
        used,
        charge_recs: [charge_1, charge_2],
        friction_rec,
        runs,
        warnings,
    })
}

/// The keys of a fit whose standard error is not finite: the recordings do not determine them
/// (a singular Jacobian: a valve that never opened, a carriage that never moved). Their fitted
/// values are wherever the minimiser stopped, so they stay the nominal model's, with a warning.
fn undetermined(
    keys: &[&'static str],
    se: &[f64],
    from: &str,
    warnings: &mut Vec<Problem>,
) -> Vec<&'static str> {
    let open: Vec<&'static str> = keys
        .iter()
        .zip(se)
        .filter(|(_, se)| !se.is_finite())
        .map(|(k, _)| *k)
        .collect();
    if !open.is_empty() {
        warnings.push(Problem::file(
            from,
            format!(
                "the recording does not determine `{}` (the fit's Jacobian is singular: did \
                 the valve open and the carriage move?): they stay nominal",
                open.join("`, `")
            ),
        ));
    }
    open
}

fn file_of(stand: &Stand, key: &str) -> String {
    stand
        .single
        .get(key)
        .map(|n| n.written.clone())
        .unwrap_or_default()
}
