//! Step-response metrics of a [`Trace`].
//!
//! The step analysed is the last change of the reference (or t = 0 for a constant one): it
//! starts at the true position at that sample and aims at the final reference.

use super::run::Trace;
use serde::Serialize;

/// Settling times for the two bands of the issue.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Settling {
    /// Into ±2 mm and staying there until the end, s after the step (None: not settled at the end).
    #[serde(rename = "2mm")]
    pub band_2mm: Option<f64>,
    /// Into ±0.5 mm and staying there, s after the step.
    #[serde(rename = "0.5mm")]
    pub band_0_5mm: Option<f64>,
}

/// The metrics of `fuzzyc sim --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// 10 % → 90 % of the step, linearly interpolated between samples, s (None: no step or
    /// 90 % never reached).
    pub rise_time_s: Option<f64>,
    /// Settling times, s after the step.
    pub settling_time_s: Settling,
    /// Largest excursion beyond the final reference in the direction of the step, m (≥ 0).
    pub overshoot_m: f64,
    /// `x_ref − x` of the true position at the end of the run, m (signed).
    pub steady_state_error_m: f64,
    /// Largest |x_ref − x| over the last 0.5 s, m.
    pub max_tail_error_m: f64,
    /// ∫ |x_ref − x| dt over the run (trapezoidal on the samples), m s.
    pub iae: f64,
    /// Largest |v| at the samples, m/s.
    pub peak_speed_mps: f64,
    /// Net air mass drawn from the supply, kg.
    pub air_mass_kg: f64,
    /// Direction changes of the valve: sign changes of the command between samples where it
    /// opens the valve (|u| > dz), so noise inside the dead zone is not counted.
    pub valve_reversals: u64,
    /// The quiet hold: from [`HOLD_DELAY`] after settling into ±0.5 mm to the end, the
    /// fraction of periods whose command opens the valve (|u| > dz) (None: not settled, or
    /// settled later than that before the end).
    pub hold_open_fraction: Option<f64>,
    /// The largest |u| over the same periods.
    pub hold_peak_u: Option<f64>,
    /// Periods in which the carriage is at an end stop (within [`STOP_BAND`]) that the
    /// reference is not at (more than 1 mm from it).
    pub stray_stop_periods: u64,
}

/// The quiet hold is judged from this long after settling into ±0.5 mm, s.
pub const HOLD_DELAY: f64 = 0.2;

/// A true position within this of 0 or the stroke is at an end stop, m.
pub const STOP_BAND: f64 = 1e-4;

/// Computes the metrics of a trace (an empty trace gives zeros and Nones).
pub fn metrics(trace: &Trace) -> Metrics {
    let s = &trace.samples;
    let Some(last) = s.last() else {
        return Metrics {
            rise_time_s: None,
            settling_time_s: Settling {
                band_2mm: None,
                band_0_5mm: None,
            },
            overshoot_m: 0.0,
            steady_state_error_m: 0.0,
            max_tail_error_m: 0.0,
            iae: 0.0,
            peak_speed_mps: 0.0,
            air_mass_kg: 0.0,
            valve_reversals: 0,
            hold_open_fraction: None,
            hold_peak_u: None,
            stray_stop_periods: 0,
        };
    };
    let k0 = (1..s.len())
        .rev()
        .find(|&k| s[k].x_ref != s[k - 1].x_ref)
        .unwrap_or(0);
    let x_start = s[k0].x;
    let target = last.x_ref;
    let amp = target - x_start;
    let dir = amp.signum();
    let after = &s[k0..];

    let crossing = |frac: f64| -> Option<f64> {
        let level = frac * amp.abs();
        let prog = |k: usize| dir * (after[k].x - x_start);
        (0..after.len()).find(|&k| prog(k) >= level).map(|k| {
            if k == 0 {
                after[0].t
            } else {
                let (a, b) = (prog(k - 1), prog(k));
                let w = if b > a { (level - a) / (b - a) } else { 1.0 };
                after[k - 1].t + w * (after[k].t - after[k - 1].t)
            }
        })
    };
    let rise_time_s = if amp.abs() > 1e-12 {
        match (crossing(0.1), crossing(0.9)) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        }
    } else {
        None
    };

    let settle = |band: f64| -> Option<f64> {
        if (last.x_ref - last.x).abs() > band {
            return None;
        }
        let k = after
            .iter()
            .rposition(|r| (r.x_ref - r.x).abs() > band)
            .map_or(0, |k| k + 1);
        // k whole periods after the step (exact multiples of Ts, not a difference of times).
        Some(k as f64 * trace.ts)
    };

    let overshoot_m = if amp.abs() > 1e-12 {
        after
            .iter()
            .map(|r| dir * (r.x - target))
            .fold(0.0, f64::max)
    } else {
        0.0
    };
    let t_tail = last.t - 0.5;
    let max_tail_error_m = s
        .iter()
        .filter(|r| r.t >= t_tail - 1e-9 * trace.ts)
        .map(|r| (r.x_ref - r.x).abs())
        .fold(0.0, f64::max);
    let iae = s
        .windows(2)
        .map(|w| {
            0.5 * ((w[0].x_ref - w[0].x).abs() + (w[1].x_ref - w[1].x).abs()) * (w[1].t - w[0].t)
        })
        .sum();
    let peak_speed_mps = s.iter().map(|r| r.v.abs()).fold(0.0, f64::max);

    let mut valve_reversals = 0;
    let mut open_dir = 0.0;
    for r in s {
        if r.u.abs() > trace.dz {
            let d = r.u.signum();
            if open_dir != 0.0 && d != open_dir {
                valve_reversals += 1;
            }
            open_dir = d;
        }
    }

    let band_0_5mm = settle(0.5e-3);
    let hold: Vec<f64> = band_0_5mm
        .map(|t| {
            let from = after[0].t + t + HOLD_DELAY - 1e-9 * trace.ts;
            after
                .iter()
                .filter(|r| r.t >= from)
                .map(|r| r.u.abs())
                .collect()
        })
        .unwrap_or_default();
    let (hold_open_fraction, hold_peak_u) = if hold.is_empty() {
        (None, None)
    } else {
        let open = hold.iter().filter(|u| **u > trace.dz).count();
        (
            Some(open as f64 / hold.len() as f64),
            Some(hold.iter().copied().fold(0.0, f64::max)),
        )
    };
    let stray_stop_periods = s
        .iter()
        .filter(|r| {
            let at = if r.x <= STOP_BAND {
                Some(0.0)
            } else if r.x >= trace.stroke - STOP_BAND {
                Some(trace.stroke)
            } else {
                None
            };
            at.is_some_and(|stop| (r.x_ref - stop).abs() > 1e-3)
        })
        .count() as u64;

    Metrics {
        rise_time_s,
        settling_time_s: Settling {
            band_2mm: settle(2e-3),
            band_0_5mm,
        },
        overshoot_m,
        steady_state_error_m: last.x_ref - last.x,
        max_tail_error_m,
        iae,
        peak_speed_mps,
        air_mass_kg: last.air_mass_kg,
        valve_reversals,
        hold_open_fraction,
        hold_peak_u,
        stray_stop_periods,
    }
}

/// The bar of the drive issue (docs/drive.md, *The bar*): largest final error, tail error
/// (over the last 0.5 s) and overshoot, m.
pub const BAR_ERROR: f64 = 0.5e-3;

/// The bar's settling limit into ±2 mm, s: 0.5 s for steps up to 300 mm with a moving mass up
/// to 2.5 kg, 1.2 s for steps over 500 mm (longer drives than the DGPL-25-500's), 0.8 s
/// otherwise.
pub fn bar_settle_limit(step_m: f64, mass_kg: f64) -> f64 {
    if step_m.abs() <= 0.3 + 1e-9 && mass_kg <= 2.5 {
        0.5
    } else if step_m.abs() > 0.5 + 1e-9 {
        1.2
    } else {
        0.8
    }
}

/// The bar's verdict on one run, criterion by criterion (`true`: met). The one
/// implementation of the bar: `fuzzyc sweep`'s `meets_bar` column, the envelope summary and
/// the tests use it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct BarVerdict {
    /// |final error| ≤ 0.5 mm.
    pub final_error: bool,
    /// Largest error over the last 0.5 s ≤ 0.5 mm.
    pub tail_error: bool,
    /// Overshoot ≤ 0.5 mm.
    pub overshoot: bool,
    /// Into ±2 mm (and staying there) within [`bar_settle_limit`].
    pub settling: bool,
}

impl BarVerdict {
    /// Every criterion met.
    pub fn meets(&self) -> bool {
        self.final_error && self.tail_error && self.overshoot && self.settling
    }

    /// The names of the criteria missed (`final`, `tail`, `overshoot`, `settling`), in that
    /// order.
    pub fn misses(&self) -> Vec<&'static str> {
        [
            (self.final_error, "final"),
            (self.tail_error, "tail"),
            (self.overshoot, "overshoot"),
            (self.settling, "settling"),
        ]
        .into_iter()
        .filter(|(ok, _)| !ok)
        .map(|(_, name)| name)
        .collect()
    }
}

/// The bar's verdict on a run with metrics `m`, a step of `step_m` (signed or not) and a
/// moving mass of `mass_kg`.
pub fn bar(m: &Metrics, step_m: f64, mass_kg: f64) -> BarVerdict {
    BarVerdict {
        final_error: m.steady_state_error_m.abs() <= BAR_ERROR,
        tail_error: m.max_tail_error_m <= BAR_ERROR,
        overshoot: m.overshoot_m <= BAR_ERROR,
        settling: m
            .settling_time_s
            .band_2mm
            .is_some_and(|t| t <= bar_settle_limit(step_m, mass_kg)),
    }
}
