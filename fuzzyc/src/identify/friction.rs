//! Stage 3: friction and moving mass from the force stand. A motor moves the carriage through
//! a force sensor (ports open to atmosphere), so the sensor reads `f = m·dv/dt + F_f(v)` with
//! the simulator's Stribeck map `F_f(v) = sgn(v)·(F_c + (F_s − F_c)·exp(−(v/v_s)²)) + b_v·v`
//! (`docs/drive-model.md` §5). Every sample moving faster than [`V_MIN`] in either direction is
//! fitted — the quasi-steady segments give the map, the speed changes between them the
//! inertial part `m·dv/dt` (and so `m`) — together with each direction's breakaway peak, the
//! largest force while the carriage starts, which is `F_s`.
//!
//! The fit is linear in `m`, `F_c`, `F_s − F_c` and `b_v` for a given `v_s`: a scan over `v_s`
//! with linear least squares starts the nonlinear fit of all five.

use super::Problem;
use super::lsq;
use super::stand::Recording;
use serde::Serialize;

/// Fewest samples a force-stand recording must have.
pub const MIN_ROWS: usize = 50;

/// Slowest speed fitted, m/s: below it the carriage may still stick (the force is anywhere
/// within ±F_s).
pub const V_MIN: f64 = 2e-3;

/// The friction characteristic and the moving mass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrictionFit {
    /// `[m, F_s, F_c, v_s, b_v]`.
    pub values: [f64; 5],
    /// Their standard errors.
    pub se: [f64; 5],
    /// RMS of the force residuals, N.
    pub rms_n: f64,
    /// The force sensor's noise (robust estimate), N.
    pub force_sd_n: f64,
    /// The breakaway peaks `[+x, −x]` seen, N (absent for a direction never started).
    pub breakaway_n: [Option<f64>; 2],
    /// Samples fitted.
    pub n_fitted: usize,
}

/// Names of [`FrictionFit::values`].
pub const KEYS: [&str; 5] = ["m", "F_s", "F_c", "v_s", "b_v"];

/// The model's force at speed `v`, acceleration `a`, parameters `[m, F_s, F_c, v_s, b_v]`.
pub fn force(p: &[f64], v: f64, a: f64) -> f64 {
    let q = v / p[3];
    p[0] * a + v.signum() * (p[2] + (p[1] - p[2]) * (-q * q).exp()) + p[4] * v
}

/// Identifies friction and mass from `rec` (columns `t`, `v`, `f`; `x` is not needed).
pub fn identify(rec: &Recording) -> Result<FrictionFit, Problem> {
    let t = rec.col("t");
    let v = rec.col("v");
    let f = rec.col("f");
    let n = t.len();
    // Acceleration: central differences over ±w samples (about ±2 ms).
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    let w = ((2e-3 / dt).round() as usize).clamp(1, 20);
    let a: Vec<f64> = (0..n)
        .map(|k| {
            let (i, j) = (k.saturating_sub(w), (k + w).min(n - 1));
            if j > i {
                (v[j] - v[i]) / (t[j] - t[i])
            } else {
                0.0
            }
        })
        .collect();
    let used: Vec<usize> = (0..n).filter(|&k| v[k].abs() > V_MIN).collect();
    let dirs = [
        used.iter().any(|&k| v[k] > 0.0),
        used.iter().any(|&k| v[k] < 0.0),
    ];
    if !dirs[0] || !dirs[1] {
        return Err(rec.problem_at(
            0,
            "v",
            format!(
                "the carriage moved faster than {V_MIN} m/s only towards {}: the stand must \
                 run both directions",
                if dirs[0] { "+x" } else { "−x" }
            ),
        ));
    }
    if used.len() < MIN_ROWS {
        return Err(rec.problem_at(
            0,
            "v",
            format!(
                "only {} samples faster than {V_MIN} m/s (at least {MIN_ROWS})",
                used.len()
            ),
        ));
    }
    // Breakaway peaks: in each run from rest, the largest force in the direction of motion
    // until the speed first exceeds 5·V_MIN.
    let mut peaks: [Option<f64>; 2] = [None, None];
    let mut k = 0;
    while k < n {
        if v[k].abs() <= V_MIN / 4.0 {
            // At rest: find the start of the next run.
            let Some(start) = (k..n).find(|&i| v[i].abs() > V_MIN / 4.0) else {
                break;
            };
            let dir = v[start].signum();
            let end = (start..n)
                .find(|&i| v[i].abs() > 5.0 * V_MIN || v[i] * dir < 0.0)
                .unwrap_or(n);
            let peak = (start.saturating_sub(1)..end)
                .map(|i| f[i] * dir)
                .fold(f64::NEG_INFINITY, f64::max);
            let slot = usize::from(dir < 0.0);
            if peak.is_finite() {
                peaks[slot] = Some(peaks[slot].map_or(peak, |p: f64| p.max(peak)));
            }
            k = end;
        } else {
            k += 1;
        }
    }
    let sd = super::charge::diff_sd(f).max(0.02);
    // Scan v_s with the linear fit of [m, F_c, ΔF, b_v].
    let mut vs0 = 0.02;
    let mut best_ssr = f64::INFINITY;
    for i in 0..=40 {
        let vs = 1e-3 * 10f64.powf(i as f64 * 2.5 / 40.0);
        if let Some((ssr, _)) = linear(&used, v, &a, f, vs)
            && ssr < best_ssr
        {
            best_ssr = ssr;
            vs0 = vs;
        }
    }
    let Some((_, c)) = linear(&used, v, &a, f, vs0) else {
        return Err(rec.problem_at(0, "f", "the force recording cannot be fitted"));
    };
    // Parameters of the nonlinear fit: m, F_s, F_c, ln v_s, b_v.
    let x0 = [c[0], c[1] + c[2], c[1], vs0.ln(), c[3]];
    let residuals = |x: &[f64]| -> Vec<f64> {
        let p = [x[0], x[1], x[2], x[3].exp(), x[4]];
        let mut r: Vec<f64> = used
            .iter()
            .map(|&k| (force(&p, v[k], a[k]) - f[k]) / sd)
            .collect();
        for peak in peaks.iter().flatten() {
            r.push((p[1] - peak) / sd);
        }
        r
    };
    let steps = [1e-4, 1e-4, 1e-4, 1e-4, 1e-4];
    let fit = lsq::fit(&residuals, &x0, &steps, &|_, _| {});
    let x = &fit.params;
    let values = [x[0], x[1], x[2], x[3].exp(), x[4]];
    let se = [
        fit.se[0],
        fit.se[1],
        fit.se[2],
        fit.se[3] * values[3],
        fit.se[4],
    ];
    if !values.iter().all(|v| v.is_finite()) || values[0] <= 0.0 {
        return Err(rec.problem_at(
            0,
            "f",
            format!(
                "the fit gives no physical drive (m = {:.3} kg): the recording needs speed \
                 changes (for the mass) and constant-speed segments in both directions",
                values[0]
            ),
        ));
    }
    Ok(FrictionFit {
        values,
        se,
        rms_n: fit.rms * sd,
        force_sd_n: sd,
        breakaway_n: peaks,
        n_fitted: used.len(),
    })
}

/// Linear least squares of `f = m a + sgn(v) (F_c + ΔF e^{−(v/vs)²}) + b_v v` over `used`:
/// the residual sum of squares and `[m, F_c, ΔF, b_v]`.
fn linear(used: &[usize], v: &[f64], a: &[f64], f: &[f64], vs: f64) -> Option<(f64, [f64; 4])> {
    let mut ata = nalgebra::Matrix4::<f64>::zeros();
    let mut atb = nalgebra::Vector4::<f64>::zeros();
    let row = |k: usize| {
        let q = v[k] / vs;
        nalgebra::Vector4::new(a[k], v[k].signum(), v[k].signum() * (-q * q).exp(), v[k])
    };
    for &k in used {
        let r = row(k);
        ata += r * r.transpose();
        atb += r * f[k];
    }
    let c = ata.try_inverse()? * atb;
    let ssr: f64 = used.iter().map(|&k| (row(k).dot(&c) - f[k]).powi(2)).sum();
    Some((ssr, [c[0], c[1], c[2], c[3]]))
}
