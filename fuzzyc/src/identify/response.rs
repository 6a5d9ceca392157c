//! Stage 4: the valve and flow from response recordings, by fitting the simulator itself (the
//! plant of `fuzzyc sim`, `sim::plant`, integrated by `sim::integrate`) to the recorded
//! positions and, where the stand has them, chamber pressures. The noise, dead volumes,
//! friction and mass of stages 1–3 are held; the fit moves the effective area (`k_conn`, or
//! `C_iso` and `b_iso` for `flow_model = "iso6358"`), the dead zone `dz` and the spool lag
//! `tau_v`. Each recording is replayed from its first sample: the command as sent, held for a
//! sample period (zero-order hold), from rest at the first reading's position with the first
//! recorded pressures (atmospheric where the recording has none). An open-loop replay drifts:
//! a small error in speed moves the carriage far, so the cost has minima far from the truth
//! and a narrow valley along which area and dead zone trade; the fit starts from the best
//! point of a grid over both and is made on a growing share of the recordings ([`HORIZONS`]),
//! each from the last one's solution.
//!
//! Also here: [`plan`], the open-loop excitation the fit wants.

use super::Problem;
use super::lsq;
use super::stand::{Drive, Recording};
use crate::sim::integrate::{Integrator, Method};
use crate::sim::plant::{self, Plant};
use crate::sim::{FlowModel, PlantParams};
use serde::Serialize;

/// Fewest samples a response recording must have.
pub const MIN_ROWS: usize = 50;

/// The shares of each recording the fit is made on in turn, the grid on the first. A replay
/// drifts the more the longer it runs, so the whole recording's cost is rough (on the
/// example's 19.5 s plan the fit from the grid's best point stopped at 2.4 mm RMS, five times
/// the noise); its first quarter's is smooth enough to reach the minimum near the truth, and
/// each longer horizon starts inside that minimum's basin.
const HORIZONS: [f64; 3] = [0.25, 0.5, 1.0];

/// Relative tolerance of the replays: on the example it gives the values of 1e-7 to four
/// digits in a third of the time (the forward differences need the replay smooth in the
/// parameters well under their steps' effect, which it still is).
const RTOL: f64 = 1e-5;

/// Smallest pressure noise the weights assume, Pa (a recording from a simulator has none).
const MIN_P_SD: f64 = 200.0;

/// One response recording, ready to replay.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The file.
    pub name: String,
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Commands, [−1, 1].
    pub u: Vec<f64>,
    /// Raw position readings, m.
    pub x: Vec<f64>,
    /// Chamber pressures, Pa absolute, where recorded.
    pub p: Option<(Vec<f64>, Vec<f64>)>,
}

impl Run {
    /// A run from a recording with `t`, `u`, `x_meas` and optionally `p1`, `p2`.
    pub fn from_recording(rec: &Recording) -> Result<Self, Problem> {
        let u = rec.col("u");
        if let Some(k) = u.iter().position(|v| v.abs() > 1.0 + 1e-9) {
            return Err(rec.problem_at(
                k,
                "u",
                format!("u = {}: the command must lie in [−1, 1]", u[k]),
            ));
        }
        let p = (rec.has("p1") && rec.has("p2"))
            .then(|| (rec.col("p1").to_vec(), rec.col("p2").to_vec()));
        let (t, x) = (rec.col("t"), rec.col("x_meas"));
        Ok(Self {
            name: rec.name.clone(),
            t: t.to_vec(),
            u: u.to_vec(),
            x: x.to_vec(),
            p,
        })
    }

    /// The run's first `share` of samples (at least [`MIN_ROWS`], at most all).
    fn prefix(&self, share: f64) -> Self {
        let n = self.t.len();
        let k = ((n as f64 * share).ceil() as usize).clamp(MIN_ROWS.min(n), n);
        Self {
            name: self.name.clone(),
            t: self.t[..k].to_vec(),
            u: self.u[..k].to_vec(),
            x: self.x[..k].to_vec(),
            p: self
                .p
                .as_ref()
                .map(|(a, b)| (a[..k].to_vec(), b[..k].to_vec())),
        }
    }
}

/// A replay of a run: positions and pressures at the run's sample times.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// Positions, m.
    pub x: Vec<f64>,
    /// Chamber 1 pressures, Pa.
    pub p1: Vec<f64>,
    /// Chamber 2 pressures, Pa.
    pub p2: Vec<f64>,
}

/// Replays `run` on the plant `p`.
pub fn replay(p: &PlantParams, run: &Run) -> Result<Replay, String> {
    let plant = Plant::new(p);
    let k0 = run.x.len().min(5);
    let x0 = (run.x[..k0].iter().sum::<f64>() / k0 as f64).clamp(0.0, p.l);
    let (p10, p20) = run
        .p
        .as_ref()
        .map_or((p.p_atm, p.p_atm), |(a, b)| (a[0], b[0]));
    let mut y = plant.initial_state(x0, 0.0, p10, p20, 0.0);
    let mut integ = Integrator::new(Method::Ros34pw2 { rtol: RTOL }, p.ts.min(p.tau_v) / 4.0);
    let n = run.t.len();
    let mut out = Replay {
        x: Vec::with_capacity(n),
        p1: Vec::with_capacity(n),
        p2: Vec::with_capacity(n),
    };
    for k in 0..n {
        out.x.push(y[plant::X]);
        out.p1.push(y[plant::P1]);
        out.p2.push(y[plant::P2]);
        if k + 1 < n {
            integ
                .advance(
                    &plant,
                    &mut y,
                    run.t[k],
                    run.t[k + 1],
                    run.u[k].clamp(-1.0, 1.0),
                )
                .map_err(|f| format!("{f:?}"))?;
        }
    }
    Ok(out)
}

/// What the fit moved, with the plant they were put into.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseFit {
    /// The keys fitted (`k_conn`, `dz`, `tau_v`, or `C_iso`, `b_iso`, `dz`, `tau_v`).
    pub keys: Vec<&'static str>,
    /// Their values.
    pub values: Vec<f64>,
    /// Their standard errors.
    pub se: Vec<f64>,
    /// Per recording: RMS of the position residual, m.
    pub rms_x_m: Vec<f64>,
    /// Per recording: RMS of the pressure residuals, Pa (where recorded).
    pub rms_p_pa: Vec<Option<f64>>,
    /// Simulator runs the fit made.
    pub evaluations: usize,
    /// Whether the minimiser converged.
    pub converged: bool,
    /// The replays with the fitted values (for the figure).
    #[serde(skip)]
    pub replays: Vec<Replay>,
}

/// One fitted key: its bounds, whether it is fitted on a log scale, its difference step.
struct Coord {
    key: &'static str,
    log: bool,
    lo: f64,
    hi: f64,
    step: f64,
}

fn coords(model: FlowModel) -> Vec<Coord> {
    let c = |key, log, lo, hi, step| Coord {
        key,
        log,
        lo,
        hi,
        step,
    };
    let mut v = match model {
        FlowModel::Sanville => vec![c("k_conn", true, 0.02, 1.0, 1e-4)],
        FlowModel::Iso6358 => vec![
            c("C_iso", true, 1e-11, 1e-5, 1e-3),
            c("b_iso", false, 0.05, 0.95, 1e-3),
        ],
    };
    v.push(c("dz", false, 0.0, 0.3, 1e-4));
    v.push(c("tau_v", true, 1e-4, 0.05, 1e-3));
    v
}

fn get(p: &PlantParams, key: &str) -> f64 {
    match key {
        "k_conn" => p.k_conn,
        "C_iso" => p.c_iso,
        "b_iso" => p.b_iso,
        "dz" => p.dz,
        _ => p.tau_v,
    }
}

fn set(p: &mut PlantParams, key: &str, v: f64) {
    match key {
        "k_conn" => p.k_conn = v,
        "C_iso" => p.c_iso = v,
        "b_iso" => p.b_iso = v,
        "dz" => p.dz = v,
        _ => p.tau_v = v,
    }
}

impl Coord {
    /// The value of fit coordinate `theta`: a logistic map onto (lo, hi) (of ln v for a
    /// logarithmic key), so the bounds hold without flat regions where the fit would stall.
    fn value(&self, theta: f64) -> f64 {
        let (lo, hi) = self.range();
        let w = lo + (hi - lo) / (1.0 + (-theta).exp());
        if self.log { w.exp() } else { w }
    }

    /// The fit coordinate of value `v` (inside the bounds).
    fn theta(&self, v: f64) -> f64 {
        let (lo, hi) = self.range();
        let w = if self.log { v.ln() } else { v };
        let f = ((w - lo) / (hi - lo)).clamp(1e-9, 1.0 - 1e-9);
        (f / (1.0 - f)).ln()
    }

    /// d value / d theta at `theta` (for the standard errors).
    fn slope(&self, theta: f64) -> f64 {
        let (lo, hi) = self.range();
        let s = 1.0 / (1.0 + (-theta).exp());
        let dw = (hi - lo) * s * (1.0 - s);
        if self.log { dw * self.value(theta) } else { dw }
    }

    fn range(&self) -> (f64, f64) {
        if self.log {
            (self.lo.ln(), self.hi.ln())
        } else {
            (self.lo, self.hi)
        }
    }
}

fn with(base: &PlantParams, cs: &[Coord], x: &[f64]) -> PlantParams {
    let mut p = base.clone();
    for (c, xi) in cs.iter().zip(x) {
        set(&mut p, c.key, c.value(*xi));
    }
    p
}

/// Fits the valve of `base` (everything else held) to `runs`; `sd_x` is the position noise.
/// `progress(message)` is called as the fit goes.
pub fn identify(
    base: &PlantParams,
    runs: &[Run],
    sd_x: f64,
    progress: &(dyn Fn(String) + Sync),
) -> Result<ResponseFit, Problem> {
    let cs = coords(base.flow_model);
    let mut x0: Vec<f64> = cs
        .iter()
        .map(|c| c.theta(get(base, c.key).clamp(c.lo, c.hi)))
        .collect();
    let steps: Vec<f64> = cs.iter().map(|c| c.step).collect();
    let sd_x = sd_x.max(1e-5);
    let sd_p: Vec<f64> = runs
        .iter()
        .map(|r| {
            r.p.as_ref().map_or(MIN_P_SD, |(a, b)| {
                super::charge::diff_sd(a)
                    .max(super::charge::diff_sd(b))
                    .max(MIN_P_SD)
            })
        })
        .collect();
    let residuals_on = |runs: &[Run], x: &[f64]| -> Vec<f64> {
        let p = with(base, &cs, x);
        let mut r = Vec::new();
        for (run, sp) in runs.iter().zip(&sd_p) {
            match replay(&p, run) {
                Ok(rep) => {
                    r.extend(rep.x.iter().zip(&run.x).map(|(s, m)| (s - m) / sd_x));
                    if let Some((p1, p2)) = &run.p {
                        r.extend(rep.p1.iter().zip(p1).map(|(s, m)| (s - m) / sp));
                        r.extend(rep.p2.iter().zip(p2).map(|(s, m)| (s - m) / sp));
                    }
                }
                Err(_) => {
                    let len = run.t.len() * if run.p.is_some() { 3 } else { 1 };
                    r.extend(std::iter::repeat_n(1e4, len));
                }
            }
        }
        r
    };
    let report = |evals: usize, cost: f64| {
        progress(format!(
            "response fit: {evals} simulator runs, cost {cost:.4e}"
        ));
    };
    // An open-loop replay's cost has local minima far from the truth (a wrong speed moves the
    // carriage into the wrong end stop), so the fit starts from the best of a coarse grid of
    // the effective area and the dead zone around the nominal values, the lag at its nominal,
    // each scored on the first horizon.
    let first: Vec<Run> = runs.iter().map(|r| r.prefix(HORIZONS[0])).collect();
    let cost = |x: &[f64]| residuals_on(&first, x).iter().map(|v| v * v).sum::<f64>();
    let area = 0usize;
    let dz_i = cs.iter().position(|c| c.key == "dz").unwrap_or(1);
    let area0 = get(base, cs[area].key);
    let mut grid = Vec::new();
    for fa in [0.5, 0.65, 0.8, 0.9, 1.0, 1.1, 1.25, 1.45] {
        for dz in [0.01, 0.025, 0.04, 0.055, 0.07, 0.09] {
            let mut x = x0.clone();
            x[area] = cs[area].theta((area0 * fa).clamp(cs[area].lo, cs[area].hi));
            x[dz_i] = cs[dz_i].theta(dz);
            grid.push(x);
        }
    }
    progress(format!(
        "response fit: a grid of {} starting points",
        grid.len()
    ));
    let costs: Vec<f64> = {
        use rayon::prelude::*;
        grid.par_iter().map(|x| cost(x)).collect()
    };
    if let Some(best) = costs
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_finite())
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
    {
        x0 = grid[best].clone();
    }
    // Each horizon's fit starts from the shorter one's solution; the last is the whole
    // recording, so the values and their standard errors are those of the full replay.
    let mut fit = lsq::fit(&|x: &[f64]| residuals_on(&first, x), &x0, &steps, &report);
    let mut evaluations = grid.len() + fit.evaluations;
    for share in &HORIZONS[1..] {
        let part: Vec<Run> = runs.iter().map(|r| r.prefix(*share)).collect();
        fit = lsq::fit(
            &|x: &[f64]| residuals_on(&part, x),
            &fit.params,
            &steps,
            &report,
        );
        evaluations += fit.evaluations;
    }
    let p = with(base, &cs, &fit.params);
    let mut replays = Vec::new();
    let mut rms_x = Vec::new();
    let mut rms_p = Vec::new();
    for run in runs {
        let rep = replay(&p, run).map_err(|e| {
            Problem::file(
                &run.name,
                format!("the identified model cannot replay this recording: {e}"),
            )
        })?;
        let n = run.x.len() as f64;
        rms_x.push(
            (rep.x
                .iter()
                .zip(&run.x)
                .map(|(s, m)| (s - m).powi(2))
                .sum::<f64>()
                / n)
                .sqrt(),
        );
        rms_p.push(run.p.as_ref().map(|(p1, p2)| {
            let s: f64 = rep
                .p1
                .iter()
                .zip(p1)
                .map(|(s, m)| (s - m).powi(2))
                .sum::<f64>()
                + rep
                    .p2
                    .iter()
                    .zip(p2)
                    .map(|(s, m)| (s - m).powi(2))
                    .sum::<f64>();
            (s / (2.0 * n)).sqrt()
        }));
        replays.push(rep);
    }
    let values: Vec<f64> = cs.iter().map(|c| get(&p, c.key)).collect();
    let se: Vec<f64> = cs
        .iter()
        .zip(&fit.se)
        .zip(&fit.params)
        .map(|((c, s), th)| s * c.slope(*th))
        .collect();
    Ok(ResponseFit {
        keys: cs.iter().map(|c| c.key).collect(),
        values,
        se,
        rms_x_m: rms_x,
        rms_p_pa: rms_p,
        evaluations,
        converged: fit.converged,
        replays,
    })
}

/// Longest plan, s.
pub const PLAN_MAX_S: f64 = 20.0;

/// The open-loop excitation the fit wants, as `(t, u)` at the card's period: into the end stop
/// at x = 0 (a known state: chamber 1 vented, chamber 2 at supply), then pairs of equal and
/// opposite commands from large to just above the nominal dead zone, each long enough to move
/// the carriage about a third of the stroke at the drive's estimated speed (and at most 1.5 s),
/// with short closed-valve holds between; at most [`PLAN_MAX_S`].
pub fn plan(drive: &Drive, nominal: &PlantParams) -> Vec<(f64, f64)> {
    let a_valve = drive.a_valve.unwrap_or(nominal.a_valve);
    let area = std::f64::consts::PI * drive.d * drive.d / 4.0;
    let k = nominal.k;
    let c1 = (k / nominal.r_gas * (2.0 / (k + 1.0)).powf((k + 1.0) / (k - 1.0))).sqrt();
    // Speed at opening s_e: the choked flow into a chamber at 70 % of supply, halved for the
    // exhaust side and the friction.
    let speed = |u: f64| {
        let se = ((u - nominal.dz) / (1.0 - nominal.dz)).max(0.0);
        let mdot = nominal.k_conn * a_valve * se * drive.p_s / drive.t_s.sqrt() * c1;
        0.5 * mdot * nominal.r_gas * drive.t_s / (0.7 * drive.p_s * area)
    };
    let levels = [0.3, 0.2, 0.12, 0.09, 0.07, 0.055];
    let hold = 0.15;
    let mut durations: Vec<f64> = levels
        .iter()
        .map(|&u| (0.35 * drive.l / speed(u).max(1e-9)).clamp(0.1, 1.5))
        .collect();
    let total = |d: &[f64]| 0.6 + d.iter().map(|t| 2.1 * t + 2.0 * hold).sum::<f64>();
    let budget = PLAN_MAX_S - 0.5;
    if total(&durations) > budget {
        let fixed = 0.6 + 2.0 * hold * levels.len() as f64;
        let scale = (budget - fixed) / (total(&durations) - fixed);
        for d in &mut durations {
            *d *= scale;
        }
    }
    let mut segments = vec![(0.5, -0.5)];
    for (&u, &d) in levels.iter().zip(&durations) {
        segments.push((d, u));
        segments.push((hold, 0.0));
        segments.push((1.1 * d, -u));
        segments.push((hold, 0.0));
    }
    segments.push((0.1, 0.0));
    let ts = drive.ts;
    let mut out = Vec::new();
    let mut t_end = 0.0;
    let mut k = 0usize;
    for (d, u) in segments {
        t_end += d;
        while (k as f64) * ts < t_end - 1e-9 * ts && (k as f64) * ts <= PLAN_MAX_S {
            out.push((k as f64 * ts, u));
            k += 1;
        }
    }
    out
}
