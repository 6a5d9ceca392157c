//! Stage 1: the potentiometer's noise from the standstill recording (carriage at rest, valve
//! closed): the standard deviation of the raw reading about a straight line (a slow drift is
//! not noise), and the quantisation step where the readings show one.

use super::Problem;
use super::stand::Recording;
use serde::Serialize;

/// Fewest samples a standstill recording must have.
pub const MIN_ROWS: usize = 20;

/// The noise of the position reading.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Noise {
    /// Standard deviation of the reading about its trend, m.
    pub noise_sd: f64,
    /// Standard error of `noise_sd` (Gaussian: sd / √(2(n − 2))), m.
    pub se: f64,
    /// Mean reading, m.
    pub mean: f64,
    /// Drift of the reading, m/s (the trend's slope).
    pub drift: f64,
    /// The quantisation step, m, when the readings take few distinct values on a common grid.
    pub resolution: Option<f64>,
    /// Samples used.
    pub n: usize,
}

/// Identifies the noise from `rec` (columns `t`, `x_meas`).
pub fn identify(rec: &Recording) -> Result<Noise, Problem> {
    let t = rec.col("t");
    let x = rec.col("x_meas");
    let n = x.len();
    let (a, b) = line_fit(t, x);
    let ss: f64 = t
        .iter()
        .zip(x)
        .map(|(ti, xi)| (xi - a - b * ti).powi(2))
        .sum();
    let sd = (ss / (n - 2) as f64).sqrt();
    if sd == 0.0 {
        return Err(rec.problem_at(
            0,
            "x_meas",
            "the reading never changes: no noise to measure (a held or simulated value?)",
        ));
    }
    Ok(Noise {
        noise_sd: sd,
        se: sd / (2.0 * (n - 2) as f64).sqrt(),
        mean: x.iter().sum::<f64>() / n as f64,
        drift: b,
        resolution: resolution(x, sd),
        n,
    })
}

/// Least-squares line `x = a + b t`.
pub(crate) fn line_fit(t: &[f64], x: &[f64]) -> (f64, f64) {
    let n = t.len() as f64;
    let tm = t.iter().sum::<f64>() / n;
    let xm = x.iter().sum::<f64>() / n;
    let stt: f64 = t.iter().map(|ti| (ti - tm).powi(2)).sum();
    let stx: f64 = t.iter().zip(x).map(|(ti, xi)| (ti - tm) * (xi - xm)).sum();
    let b = if stt > 0.0 { stx / stt } else { 0.0 };
    (xm - b * tm, b)
}

/// The quantisation step: the smallest gap between distinct readings, if every gap is a whole
/// multiple of it and the readings take at most a quarter as many values as there are samples.
fn resolution(x: &[f64], sd: f64) -> Option<f64> {
    let mut v: Vec<f64> = x.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup();
    if v.len() < 2 || v.len() * 4 > x.len() {
        return None;
    }
    let gaps: Vec<f64> = v.windows(2).map(|w| w[1] - w[0]).collect();
    let q = gaps.iter().copied().fold(f64::INFINITY, f64::min);
    let on_grid = gaps.iter().all(|g| {
        let r = g / q;
        (r - r.round()).abs() < 0.05
    });
    (on_grid && q < 4.0 * sd.max(q / 4.0)).then_some(q)
}
