//! The hybrid controller with its defaults against the bar (seed 1, as in
//! docs/drive.md).
//!
//! `meets_the_bar`: runs of docs/bar.csv that meet it on every seed 1–5 in both backends (so
//! the test does not hinge on one noise sequence): both directions, 50–450 mm steps, 1 to 4 kg,
//! starts at both end stops. The bar: final and tail (last 0.5 s) error ≤ 0.5 mm, overshoot
//! ≤ 0.5 mm, into ±2 mm within 0.5 s (steps ≤ 300 mm with m ≤ 2.5 kg) or 0.8 s.
//!
//! `known_misses_stay_bounded`: the misses of seeds 1–5 (docs/drive.md says why) are all
//! overshoots, a carriage's arrival carrying it 0.65–0.93 mm past the target; this pins by how
//! much, and that it still ends on the target, so a regression there fails too.

use fuzzyc::drive;
use fuzzyc::sim::{self, RunOptions, Scenario};
use std::path::Path;

fn run(x0: f64, x_ref: f64, m: f64, backend: &str) -> sim::Metrics {
    run_seed(x0, x_ref, m, backend, 1)
}

fn run_seed(x0: f64, x_ref: f64, m: f64, backend: &str, seed: u64) -> sim::Metrics {
    let text = format!(
        "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\nseed = {seed}\nm = {m}\n[initial]\nx = {x0}\np1 = 4e5\np2 = 4e5\n\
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
        (0.025, 0.325, 1.0, "f64"),
        (0.475, 0.025, 1.0, "fixed"),
        (0.475, 0.175, 4.0, "f64"),
        (0.475, 0.325, 4.0, "fixed"),
        (0.025, 0.325, 4.0, "f64"),
        (0.475, 0.425, 2.5, "fixed"),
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
    // (x0, x_ref, m, backend, seed, tail cap (m), overshoot cap (m)): tail / overshoot
    // 0.08 / 0.65, 0.24 / 0.79, 0.26 / 0.79 and 0.23 / 0.93 mm.
    for (x0, x_ref, m, backend, seed, tail, over) in [
        (0.475, 0.325, 2.5, "f64", 2, 0.5e-3, 1.2e-3),
        (0.025, 0.075, 1.0, "fixed", 3, 0.5e-3, 1.2e-3),
        (0.025, 0.475, 1.0, "fixed", 3, 0.5e-3, 1.2e-3),
        (0.025, 0.475, 2.5, "fixed", 2, 0.5e-3, 1.2e-3),
    ] {
        let r = run_seed(x0, x_ref, m, backend, seed);
        let what = format!("{x0} -> {x_ref} m, m = {m} kg, {backend}, seed {seed}: {r:?}");
        assert!(r.max_tail_error_m <= tail, "{what}");
        assert!(r.overshoot_m <= over, "{what}");
        assert!(
            r.settling_time_s.band_2mm.is_some_and(|t| t <= 0.8),
            "{what}"
        );
    }
}
