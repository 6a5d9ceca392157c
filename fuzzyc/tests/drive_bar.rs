//! The hybrid controller with its defaults against the bar, on a representative subset
//! (both directions, short and long steps, light and heavy payloads).
//!
//! The bar itself (0.5 mm final and tail error, 0.5 mm overshoot, settle 0.5 s / 0.8 s) is not
//! met everywhere yet: docs/drive.md has the full table and why. This test pins what the
//! defaults achieve today, so a regression fails it: 2 mm final and tail error, 2 mm
//! overshoot, settling into ±2 mm within 1 s.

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
fn hybrid_defaults_on_a_subset_of_the_bar() {
    for (x0, x_ref, m, backend) in [
        (0.025, 0.075, 1.0, "f64"),
        (0.475, 0.325, 2.5, "f64"),
        (0.025, 0.325, 4.0, "fixed"),
        (0.475, 0.075, 1.0, "fixed"),
    ] {
        let r = run(x0, x_ref, m, backend);
        let what = format!("{x0} -> {x_ref} m, m = {m} kg, {backend}: {r:?}");
        assert!(r.steady_state_error_m.abs() <= 2e-3, "{what}");
        assert!(r.max_tail_error_m <= 2e-3, "{what}");
        assert!(r.overshoot_m <= 2e-3, "{what}");
        assert!(
            r.settling_time_s.band_2mm.is_some_and(|t| t <= 1.0),
            "{what}"
        );
    }
}
