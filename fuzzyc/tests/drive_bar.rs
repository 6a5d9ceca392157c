//! The hybrid controller with its defaults against the bar (seed 1, as in
//! docs/drive.md).
//!
//! `meets_the_bar`: a subset of the runs that meet it in docs/bar.csv, chosen among those that
//! meet it in all 10 runs over seeds 1–5 and both backends (so the test does not hinge on one
//! noise sequence): both
//! directions, short, medium and long steps, light and heavy payloads, both backends. The
//! bar: final and tail (last 0.5 s) error ≤ 0.5 mm, overshoot ≤ 0.5 mm, into ±2 mm within
//! 0.5 s (steps ≤ 300 mm with m ≤ 2.5 kg) or 0.8 s.
//!
//! `known_misses_stay_bounded`: the 450 mm step with 4 kg settles just after 0.8 s, the
//! −300 mm step with 2.5 kg just after 0.5 s, and short steps near the ends can hop past the
//! target by about 1 mm (docs/drive.md says why); this pins by how much, so a regression there
//! fails too.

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
        (0.025, 0.475, 1.0, "f64"),
        (0.475, 0.025, 2.5, "fixed"),
        (0.025, 0.425, 4.0, "fixed"),
        (0.475, 0.075, 4.0, "f64"),
        (0.475, 0.325, 1.0, "fixed"),
        (0.025, 0.175, 4.0, "fixed"),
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
    // 0.13 / 0.13 mm / 0.81 s, 0.07 / 0.07 mm / 0.54 s, 0.12 / 0.98 mm / 0.13 s and
    // 0.08 / 1.08 mm / 0.24 s.
    for (x0, x_ref, m, backend, cap, settle) in [
        (0.025, 0.475, 4.0, "f64", 0.5e-3, 0.85),
        (0.475, 0.175, 2.5, "fixed", 0.5e-3, 0.6),
        (0.475, 0.425, 2.5, "f64", 1.2e-3, 0.3),
        (0.025, 0.325, 1.0, "fixed", 1.3e-3, 0.3),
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
