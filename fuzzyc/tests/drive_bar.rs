//! The hybrid controller with its defaults against the bar (seed 1, as in
//! docs/drive.md).
//!
//! `meets_the_bar`: six of the runs of docs/bar.csv that meet it in all 10 runs over seeds 1–5
//! and both backends (so the test does not hinge on one noise sequence): both directions,
//! 50–450 mm steps, 1 to 4 kg, both backends. The bar: final and tail (last 0.5 s) error
//! ≤ 0.5 mm, overshoot ≤ 0.5 mm, into ±2 mm within 0.5 s (steps ≤ 300 mm with m ≤ 2.5 kg) or
//! 0.8 s.
//!
//! `known_misses_stay_bounded`: the last stick-slip hop can carry a carriage 1–2 mm past the
//! target, short steps with 4 kg stop 0.6–0.7 mm off, the −300 mm step with 2.5 kg settles just
//! after 0.5 s and the −450 mm step with 4 kg just after 0.8 s (docs/drive.md says why); this
//! pins by how much, so a regression there fails too.

use fuzzyc::drive;
use fuzzyc::sim::{self, RunOptions, Scenario};
use std::path::Path;

fn run(x0: f64, x_ref: f64, m: f64, backend: &str) -> sim::Metrics {
    let text = format!(
        "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\nm = {m}\n[initial]\nx = {x0}\np1 = 4e5\np2 = 4e5\n\
         [controller]\nkind = \"hybrid\"\nbackend = \"{backend}\"\n[reference]\nx_ref = {x_ref}\n\
         [run]\nduration = 2.0\n"
    );
    let s = Scenario::from_toml(&text, "bar", Path::new(".")).unwrap();
    let mut c = drive::registry().build(&s).unwrap();
    sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap())
}

#[test]
fn meets_the_bar() {
    for (x0, x_ref, m, backend) in [
        (0.025, 0.075, 2.5, "f64"),
        (0.025, 0.425, 4.0, "fixed"),
        (0.025, 0.475, 1.0, "f64"),
        (0.475, 0.025, 2.5, "fixed"),
        (0.475, 0.175, 4.0, "f64"),
        (0.475, 0.325, 2.5, "fixed"),
    ] {
        let r = run(x0, x_ref, m, backend);
        let what = format!("{x0} -> {x_ref} m, m = {m} kg, {backend}: {r:?}");
        let step = (x_ref - x0).abs();
        let settle = if step <= 0.3 + 1e-9 && m <= 2.5 {
            0.5
        } else {
            0.8
        };
        assert!(r.steady_state_error_m.abs() <= 0.5e-3, "{what}");
        assert!(r.max_tail_error_m <= 0.5e-3, "{what}");
        assert!(r.overshoot_m <= 0.5e-3, "{what}");
        assert!(
            r.settling_time_s.band_2mm.is_some_and(|t| t <= settle),
            "{what}"
        );
    }
}

#[test]
fn known_misses_stay_bounded() {
    // (x0, x_ref, m, backend, tail and overshoot cap (m), settling cap (s)): seed 1 gives
    // tail / overshoot / settling 0.15 / 1.13 mm / 0.27 s, 0.40 / 1.09 mm / 0.27 s,
    // 0.67 / 0.67 mm / 0.38 s, 0.04 / 0.04 mm / 0.59 s and 0.10 / 0.10 mm / 0.88 s.
    for (x0, x_ref, m, backend, cap, settle) in [
        (0.475, 0.325, 4.0, "f64", 1.3e-3, 0.3),
        (0.025, 0.325, 1.0, "fixed", 1.3e-3, 0.3),
        (0.025, 0.075, 4.0, "fixed", 0.8e-3, 0.45),
        (0.475, 0.175, 2.5, "f64", 0.5e-3, 0.65),
        (0.475, 0.025, 4.0, "f64", 0.5e-3, 0.95),
    ] {
        let r = run(x0, x_ref, m, backend);
        let what = format!("{x0} -> {x_ref} m, m = {m} kg, {backend}: {r:?}");
        assert!(r.max_tail_error_m <= cap, "{what}");
        assert!(r.overshoot_m <= cap, "{what}");
        assert!(
            r.settling_time_s.band_2mm.is_some_and(|t| t <= settle),
            "{what}"
        );
    }
}
