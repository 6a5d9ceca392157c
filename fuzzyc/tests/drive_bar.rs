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

/// From `x0` toward `a`, and at `t1` (s) a new target `b`: the metrics of the last move.
fn retarget(x0: f64, a: f64, t1: f64, b: f64, m: f64, seed: u64, backend: &str) -> sim::Metrics {
    retarget_with(x0, a, t1, b, m, seed, backend, "")
}

/// [`retarget`] with `keys` (TOML lines) added to `[controller]`.
#[allow(clippy::too_many_arguments)]
fn retarget_with(
    x0: f64,
    a: f64,
    t1: f64,
    b: f64,
    m: f64,
    seed: u64,
    backend: &str,
    keys: &str,
) -> sim::Metrics {
    let text = format!(
        "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\nseed = {seed}\nm = {m}\n[initial]\nx = {x0}\n\
         p1 = 4e5\np2 = 4e5\n[controller]\nkind = \"hybrid\"\nbackend = \"{backend}\"\n{keys}\n\
         [reference]\nsteps = [[0.0, {a}], [{t1}, {b}]]\n[run]\nduration = {}\n",
        t1 + 2.0
    );
    let s = Scenario::from_toml(&text, "retarget", Path::new(".")).unwrap();
    let mut c = drive::registry().build(&s).unwrap();
    sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap())
}

/// Each `(start, first target, retarget time, second target, m, seed)` meets the whole bar in
/// both backends.
fn retargets_meet_the_bar(draws: &[(f64, f64, f64, f64, f64, u64)]) {
    for &(x0, a, t1, b, m, seed) in draws {
        for backend in ["f64", "fixed"] {
            let r = retarget(x0, a, t1, b, m, seed, backend);
            let verdict = sim::bar(&r, b - x0, m);
            assert!(
                verdict.meets(),
                "{x0} -> {a}, at {t1} s -> {b}, {m} kg, {backend}: {verdict:?} {r:?}"
            );
        }
    }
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
        // The bar's one verdict (`sim::bar`, also the sweeps' `meets_bar`).
        let verdict = sim::bar(&r, x_ref - x0, m);
        assert!(verdict.meets(), "misses {:?}: {what}", verdict.misses());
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

/// Issue 15's short moves from rest, which ended 200–310 mm off against an end stop (a
/// switch to the far field from a saturated near-field command biased its velocity loop for
/// good) or overshot 13–66 mm: every one ends within 1 mm in both backends, never touches a
/// stop and overshoots by at most 0.5 mm (measured at most 0.25 mm; the 20 mm step with 4.5 kg
/// overshot 7.2 / 21.9 mm before the shaped reference and the fast breakaway ramp).
#[test]
fn short_moves_end_at_their_target_and_never_in_a_stop() {
    for (x0, x_ref, m, seed) in [
        (0.30, 0.295, 1.0, 4),
        (0.30, 0.29, 1.0, 2),
        (0.30, 0.29, 1.0, 4),
        (0.20, 0.19, 0.7, 11),
        (0.03, 0.05, 4.5, 3),
    ] {
        for backend in ["f64", "fixed"] {
            let r = run_seed(x0, x_ref, m, backend, seed);
            let at = format!("{x0} -> {x_ref}, {m} kg, seed {seed}, {backend}: {r:?}");
            assert!(r.steady_state_error_m.abs() < 1e-3, "{at}");
            assert!(r.max_tail_error_m < 1e-3, "{at}");
            assert_eq!(r.stray_stop_periods, 0, "{at}");
            assert!(r.overshoot_m <= 0.5e-3, "{at}");
        }
    }
}

/// Heavy payloads (4.4–5 kg, three times the model's 1.5 kg) on 70–300 mm moves of the
/// random-moves sample (seed 1, runs 139, 394 and 666): while the force law brakes, its demand
/// per unit of the regulator's output grows with `√(m̂/m)` of the fitted payload over the
/// model's mass, so the arrival brakes in time, and each meets the whole bar in both backends.
/// With the force per unit fixed they overshot by 0.91–1.39 mm in both.
#[test]
fn a_heavy_payload_brakes_in_time() {
    for (x0, step, m, seed) in [
        (0.258, 0.2, 5.0, 90643),
        (0.199, 0.07, 4.4, 40569),
        (0.118, 0.3, 5.0, 76632),
    ] {
        for backend in ["f64", "fixed"] {
            let r = run_seed(x0, x0 + step, m, backend, seed);
            let verdict = sim::bar(&r, step, m);
            assert!(
                verdict.meets(),
                "{x0} -> {}, {m} kg, seed {seed}, {backend}: {verdict:?} {r:?}",
                x0 + step
            );
        }
    }
}

/// A new target while the carriage moves (scripts/retarget.py's seed-7 draws): the law shifts
/// the errors of its rate window by the target's step, so the retarget is not a 4 m/s speed
/// (whose 500 m/s² set the braking curve's payload adaptation to its top, 30 m/s², for a
/// 4.7 kg carriage). Overshoots were 37.6 / 28.8 mm and 12.9 / 13.1 mm (f64 / fixed); measured
/// now 0.28 / 0.23 and 0.00 / 0.00 mm (0.00 / 3.94 on the first before the payload fit
/// counted a running start's coast).
#[test]
fn a_retarget_while_moving_brakes_for_the_payload() {
    // (start, first target, retarget time, second target, m, seed, overshoot cap)
    for (x0, a, t1, b, m, seed, cap) in [
        (0.2467, 0.2862, 0.113, 0.3217, 4.7, 45813, 0.5e-3),
        (0.2555, 0.1179, 0.093, 0.1496, 4.8, 10174, 0.5e-3),
    ] {
        for backend in ["f64", "fixed"] {
            let r = retarget(x0, a, t1, b, m, seed, backend);
            let at = format!("{x0} -> {a}, at {t1} s -> {b}, {m} kg, {backend}: {r:?}");
            assert!(r.overshoot_m <= cap, "{at}");
            assert!(r.steady_state_error_m.abs() <= 0.5e-3, "{at}");
            assert_eq!(r.stray_stop_periods, 0, "{at}");
        }
    }
}

/// A new target set while the force law still works on the last move is a new move with its
/// own `force_patience` (scripts/retarget.py's seed-7 draws): the first move's 0.2 s of
/// chatter near the end stop used to count toward the second's, which the valve near field
/// then took over 3 mm out at 0.23 m/s (3.63 / 0.86 mm overshoot, f64 / fixed; the second
/// draw 2.56 mm in f64, and it met the bar in fixed point). Both now meet it in both backends.
#[test]
fn a_new_target_is_given_the_force_laws_patience_again() {
    retargets_meet_the_bar(&[
        (0.4706, 0.4561, 0.207, 0.4255, 2.3, 93294),
        (0.4153, 0.3922, 0.236, 0.3977, 1.5, 51904),
    ]);
}

/// A new target the far field takes over while the carriage runs starts a move whose payload
/// fit counts the carriage's coast (scripts/retarget.py's seed-7 draws): fitted as from rest,
/// the coast read as a light payload and the force law braked softly (overshoot 2.56 / 3.22
/// and 1.28 / 0.91 mm, f64 / fixed). Both now meet the bar in both backends.
#[test]
fn a_move_started_at_speed_fits_its_payload() {
    retargets_meet_the_bar(&[
        (0.1034, 0.0717, 0.068, 0.0465, 4.2, 40547),
        (0.1992, 0.3165, 0.257, 0.4356, 3.4, 5740),
    ]);
}

/// A new target behind a running heavy carriage (scripts/retarget.py's seed-7 draws) is taken
/// in two moves, to rest and then to the target: turned round at once, the pressure
/// difference the braking built threw it back past the new target (`reversal_pause = 0`:
/// 27.7 / 29.2 and 14.3 / 14.5 mm, f64 / fixed). With the pause the first meets the bar in both
/// backends, the second overshoots 1.4 / 1.0 mm.
#[test]
fn a_reversal_stops_before_it_goes_back() {
    for backend in ["f64", "fixed"] {
        let (x0, a, t1, b, m, seed) = (0.4657, 0.1333, 0.118, 0.3807, 4.8, 3353);
        let r = retarget(x0, a, t1, b, m, seed, backend);
        let verdict = sim::bar(&r, b - x0, m);
        assert!(verdict.meets(), "{backend}: {verdict:?} {r:?}");
        let off = retarget_with(x0, a, t1, b, m, seed, backend, "reversal_pause = 0.0");
        assert!(off.overshoot_m > 0.02, "{backend}: {off:?}");
        let (x0, a, t1, b, m, seed) = (0.0549, 0.3072, 0.117, 0.0768, 4.2, 19648);
        let r = retarget(x0, a, t1, b, m, seed, backend);
        assert!(r.overshoot_m < 2e-3, "{backend}: {r:?}");
        assert!(r.steady_state_error_m.abs() < 0.5e-3, "{backend}: {r:?}");
        let off = retarget_with(x0, a, t1, b, m, seed, backend, "reversal_pause = 0.0");
        assert!(off.overshoot_m > 0.01, "{backend}: {off:?}");
    }
}

/// The quiet hold on the bar's table (docs/drive.md, *The quiet hold*): most runs keep the
/// valve in its dead zone from 0.2 s after settling into ±0.5 mm; pinned on runs that do.
#[test]
fn a_settled_carriage_holds_quietly() {
    for (x0, x_ref, m, backend) in [
        (0.025, 0.075, 2.5, "f64"),
        (0.475, 0.025, 4.0, "fixed"),
        (0.025, 0.175, 1.0, "fixed"),
        (0.475, 0.325, 4.0, "f64"),
    ] {
        let r = run(x0, x_ref, m, backend);
        let at = format!("{x0} -> {x_ref}, {m} kg, {backend}: {r:?}");
        assert!(r.hold_open_fraction.is_some_and(|f| f <= 0.02), "{at}");
        assert!(r.hold_peak_u.is_some_and(|u| u <= 0.3), "{at}");
    }
}

/// Random moves (`examples/drive/moves.toml`, `--seed 2`) whose carriage the force law held
/// 0.4–0.5 mm off, at the edge of the stall band: the noise of the averaged error crossed
/// ±`force_release` and released it, and the correction opened the valve at full scale
/// though the carriage never moved (docs/drive.md, *Every move*, cause 6). Each was loud in at
/// least one backend (run 471 in both); a hold now ends only when the carriage moves or rests
/// outside the bar, and each holds quietly and meets the bar in both.
#[test]
fn a_held_carriage_is_not_released_by_noise() {
    for (x0, step, m, seed) in [
        (0.096, 0.2, 0.9, 61926),
        (0.309, 0.1, 2.2, 29765),
        (0.417, -0.15, 2.2, 9567),
        (0.359, 0.001, 1.1, 35168),
    ] {
        for backend in ["f64", "fixed"] {
            let r = run_seed(x0, x0 + step, m, backend, seed);
            let at = format!(
                "{x0} -> {}, {m} kg, seed {seed}, {backend}: {r:?}",
                x0 + step
            );
            assert!(r.hold_open_fraction.is_some_and(|f| f <= 0.02), "{at}");
            assert!(r.hold_peak_u.is_some_and(|u| u <= 0.3), "{at}");
            assert!(sim::bar(&r, step, m).meets(), "{at}");
        }
    }
}
