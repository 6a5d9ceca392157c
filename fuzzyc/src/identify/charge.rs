//! Stage 2: a chamber's dead volume from its charge test. The carriage is at the end stop of
//! the chamber (its working volume is zero), the chamber is vented, then charged through a flow
//! meter until pressure and temperature have settled. The air that entered, against the
//! pressure rise, gives the volume (`docs/identify.md`, "Dead volumes"):
//!
//! * mass balance (what the tool uses): `V0 = R T_s ρ0 V_n / (p_end − p_0)`, with `V_n` the flow
//!   meter's integral in standard m³ and the gas back at the wall temperature `T_s`;
//! * the study's eq. (2) as the tool reads it: `V0 = p_atm V_n / (p_end − p_0)`, the standard
//!   volume taken at atmospheric pressure (reported beside it for comparison).

use super::Problem;
use super::stand::Recording;
use serde::Serialize;

/// Fewest samples a charge recording must have.
pub const MIN_ROWS: usize = 20;

/// The share of the recording at its end over which it must have settled.
const TAIL: f64 = 0.1;

/// One chamber's charge test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Charge {
    /// The chamber (1 or 2).
    pub chamber: u8,
    /// Dead volume from the mass balance, m³.
    pub v0: f64,
    /// Its standard error from the sensors' noise, m³.
    pub se: f64,
    /// Dead volume from eq. (2) as the tool reads it (`p_atm V_n / Δp`), m³.
    pub v0_eq2: f64,
    /// Pressure before the charge, Pa absolute.
    pub p0: f64,
    /// Settled pressure at the end, Pa absolute.
    pub p_end: f64,
    /// Air that entered, standard litres (ANR).
    pub standard_litres: f64,
    /// Air that entered, kg.
    pub mass_kg: f64,
    /// Samples.
    pub n: usize,
}

/// Identifies a dead volume from `rec` (columns `t`, `q` in standard l/min, `p` Pa absolute).
pub fn identify(
    rec: &Recording,
    chamber: u8,
    rho0: f64,
    r_gas: f64,
    t_s: f64,
    p_atm: f64,
) -> Result<Charge, Problem> {
    let t = rec.col("t");
    let q = rec.col("q");
    let p = rec.col("p");
    let n = t.len();
    let q_peak = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if q_peak <= 0.0 {
        return Err(rec.problem_at(0, "q", "the flow meter reads 0 throughout: no charge"));
    }
    // Before the charge: the samples until the flow first exceeds 2 % of its peak.
    let start = q.iter().position(|v| v.abs() > 0.02 * q_peak).unwrap_or(0);
    let p0 = mean(&p[..start.max(1)]);
    let tail = ((n as f64 * TAIL).ceil() as usize).max(5).min(n);
    let k_tail = n - tail;
    let p_end = mean(&p[k_tail..]);
    let rise = p_end - p0;
    if rise <= 0.0 {
        return Err(rec.problem_at(
            k_tail,
            "p",
            format!(
                "the pressure did not rise ({} Pa at the start, {} Pa at the end)",
                p0.round(),
                p_end.round()
            ),
        ));
    }
    // Settled: the flow has fallen to under 2 % of its peak and the pressure's trend over the
    // tail moves it by under 0.5 % of the rise.
    let q_tail = mean(&q[k_tail..]).abs();
    if q_tail > 0.02 * q_peak {
        return Err(rec.problem_at(
            k_tail,
            "q",
            format!(
                "the charge never settles: the flow is still {:.3} l/min over the last {} \
                 samples ({:.0} % of its peak); record until it has fallen to zero",
                q_tail,
                tail,
                100.0 * q_tail / q_peak
            ),
        ));
    }
    let (_, slope) = super::noise::line_fit(&t[k_tail..], &p[k_tail..]);
    let drift = slope * (t[n - 1] - t[k_tail]);
    if drift.abs() > 0.005 * rise {
        return Err(rec.problem_at(
            k_tail,
            "p",
            format!(
                "the charge never settles: the pressure still moves by {:.0} Pa over the last {} \
                 samples ({:.1} % of the rise); record until it is steady",
                drift,
                tail,
                100.0 * drift / rise
            ),
        ));
    }
    // Standard litres: ∫ q dt, q in l/min (trapezoids).
    let litres: f64 = (1..n)
        .map(|k| 0.5 * (q[k] + q[k - 1]) * (t[k] - t[k - 1]) / 60.0)
        .sum();
    let vn = litres * 1e-3;
    let mass = rho0 * vn;
    let v0 = mass * r_gas * t_s / rise;
    let v0_eq2 = p_atm * vn / rise;
    // Noise: the pressure sensor's (first differences, MAD) on both means; the flow meter's
    // on the integral.
    let sp = diff_sd(p);
    let sq = diff_sd(q);
    let dt_mean = (t[n - 1] - t[0]) / (n - 1) as f64;
    let s_rise = (sp * sp / start.max(1) as f64 + sp * sp / tail as f64).sqrt();
    let s_litres = sq * dt_mean / 60.0 * (n as f64).sqrt();
    let rel = ((s_rise / rise).powi(2) + (s_litres / litres.max(1e-30)).powi(2)).sqrt();
    Ok(Charge {
        chamber,
        v0,
        se: v0 * rel,
        v0_eq2,
        p0,
        p_end,
        standard_litres: litres,
        mass_kg: mass,
        n,
    })
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// A robust estimate of white noise on a smooth signal: the median absolute first difference
/// over 0.6745·√2.
pub(crate) fn diff_sd(x: &[f64]) -> f64 {
    let mut d: Vec<f64> = x.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    if d.is_empty() {
        return 0.0;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2] / (0.6745 * std::f64::consts::SQRT_2)
}
