//! The bar on the corners of the robustness envelope (issue 15 point 4; docs/drive.md,
//! *Robustness*): every corner run of `examples/drive/robust.toml` (the nominal drive, each
//! axis at an end with the others nominal, the combined corners; each over the envelope's
//! moves) in both backends, judged by the bar's one verdict (`sim::bar`).
//!
//! A run that misses the bar must be in [`KNOWN_MISSES`] with its measured final error, tail
//! error, overshoot and settling time, and may not get worse than those (a run that now
//! settles later, overshoots more, or no longer settles fails); a run not in the list that
//! misses fails. A listed run that now meets the bar is reported, not failed. After a change of
//! the law, the list is regenerated with
//!
//!     FUZZYC_KNOWN_MISSES=1 cargo test -p fuzzyc --test drive_robust -- --nocapture
//!
//! which prints it as Rust to paste over the one below.

use fuzzyc::drive;
use fuzzyc::sim::envelope::{self, Envelope};
use fuzzyc::sim::{self, BarVerdict, Metrics, RunOptions, Scenario, Settling};
use rayon::prelude::*;
use std::path::Path;

/// How much worse than its recorded figure a known miss may get before the test fails: 0.01
/// mm of error or overshoot, 2 control periods of settling (the runs are deterministic; the
/// slack absorbs the last digit of the printed figures).
const SLACK_M: f64 = 1e-5;
const SLACK_S: f64 = 2e-3;

/// The corner runs that miss the bar with the current law: name (backend and case), final
/// error (|·|), tail error, overshoot (mm) and settling into ±2 mm (s; `None`: never).
#[rustfmt::skip]
const KNOWN_MISSES: &[(&str, f64, f64, f64, Option<f64>)] = &[
];

fn robust() -> (toml::Table, Envelope, std::path::PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/drive/robust.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let table: toml::Table = text.parse().unwrap();
    let env = Envelope::of_table(&table).unwrap().unwrap();
    (table, env, path.parent().unwrap().to_owned())
}

struct Run {
    name: String,
    metrics: Metrics,
    verdict: BarVerdict,
}

fn corner_runs() -> Vec<Run> {
    let (table, env, dir) = robust();
    let cases = env.corners();
    let jobs: Vec<(&str, &envelope::Case)> = cases
        .iter()
        .flat_map(|c| ["f64", "fixed"].map(|b| (b, c)))
        .collect();
    jobs.par_iter()
        .map(|(backend, case)| {
            let mut t = env.apply(&table, case);
            envelope::set(
                &mut t,
                "controller",
                "backend",
                toml::Value::String((*backend).into()),
            );
            let name = format!("{backend} {}", env.name(case));
            let s = Scenario::from_table(t, &name, &dir).unwrap();
            let mut c = drive::registry().build(&s).unwrap();
            let metrics = sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap());
            let verdict = sim::bar(&metrics, case.mv.step, s.plant.m);
            Run {
                name,
                metrics,
                verdict,
            }
        })
        .collect()
}

fn mm(x: f64) -> f64 {
    (x * 1e5).round() / 1e2
}

#[test]
fn the_corners_meet_the_bar_or_are_known_misses() {
    let runs = corner_runs();
    let (_, env, _) = robust();
    // Nominal, every axis end, the combined corners; each over every move; both backends.
    assert_eq!(runs.len(), 2 * env.corners().len());
    assert!(runs.len() >= 2 * 30 * env.moves.len(), "{}", runs.len());
    if std::env::var_os("FUZZYC_KNOWN_MISSES").is_some() {
        println!("const KNOWN_MISSES: &[(&str, f64, f64, f64, Option<f64>)] = &[");
        for r in runs.iter().filter(|r| !r.verdict.meets()) {
            let m = &r.metrics;
            // Rounded up to the 0.01 mm / 1 ms printed.
            let up = |x: f64| (x * 1e5).ceil() / 1e2;
            println!(
                "    ({:?}, {:.2}, {:.2}, {:.2}, {}),",
                r.name,
                up(m.steady_state_error_m.abs()),
                up(m.max_tail_error_m),
                up(m.overshoot_m),
                m.settling_time_s
                    .band_2mm
                    .map_or("None".into(), |t| format!("Some({t:.3})"))
            );
        }
        println!("];");
    }
    let mut failures = Vec::new();
    let mut now_met = Vec::new();
    for (name, ..) in KNOWN_MISSES {
        if !runs.iter().any(|r| r.name == *name) {
            failures.push(format!("{name}: in KNOWN_MISSES but not a corner run"));
        }
    }
    for r in &runs {
        let m = &r.metrics;
        let known = KNOWN_MISSES.iter().find(|k| k.0 == r.name);
        match (r.verdict.meets(), known) {
            (true, None) => {}
            (true, Some(_)) => now_met.push(r.name.clone()),
            (false, None) => failures.push(format!(
                "{}: misses the bar ({}): final {} mm, tail {} mm, overshoot {} mm, settling {:?} s",
                r.name,
                r.verdict.misses().join(", "),
                mm(m.steady_state_error_m.abs()),
                mm(m.max_tail_error_m),
                mm(m.overshoot_m),
                m.settling_time_s.band_2mm
            )),
            (false, Some(&(_, fin, tail, over, settle))) => {
                let worse = |now: f64, was_mm: f64| now > was_mm * 1e-3 + SLACK_M;
                let mut what = Vec::new();
                if worse(m.steady_state_error_m.abs(), fin) {
                    what.push(format!("final {} mm (was {fin})", mm(m.steady_state_error_m)));
                }
                if worse(m.max_tail_error_m, tail) {
                    what.push(format!("tail {} mm (was {tail})", mm(m.max_tail_error_m)));
                }
                if worse(m.overshoot_m, over) {
                    what.push(format!("overshoot {} mm (was {over})", mm(m.overshoot_m)));
                }
                match (m.settling_time_s.band_2mm, settle) {
                    (None, Some(was)) => what.push(format!("never settles (was {was} s)")),
                    (Some(t), Some(was)) if t > was + SLACK_S => {
                        what.push(format!("settling {t:.3} s (was {was})"));
                    }
                    _ => {}
                }
                if !what.is_empty() {
                    failures.push(format!("{}: worse: {}", r.name, what.join(", ")));
                }
            }
        }
    }
    if !now_met.is_empty() {
        eprintln!(
            "known misses that now meet the bar (regenerate KNOWN_MISSES): {}",
            now_met.join("; ")
        );
    }
    assert!(
        failures.is_empty(),
        "{} of {} corner runs fail:\n{}",
        failures.len(),
        runs.len(),
        failures.join("\n")
    );
}

fn metrics(final_m: f64, tail: f64, over: f64, settle: Option<f64>) -> Metrics {
    Metrics {
        rise_time_s: None,
        settling_time_s: Settling {
            band_2mm: settle,
            band_0_5mm: None,
        },
        overshoot_m: over,
        steady_state_error_m: final_m,
        max_tail_error_m: tail,
        iae: 0.0,
        peak_speed_mps: 0.0,
        air_mass_kg: 0.0,
        valve_reversals: 0,
        hold_open_fraction: None,
        hold_peak_u: None,
        stray_stop_periods: 0,
    }
}

/// The bar's verdict at its limits: 0.5 mm of final error (either sign), tail error and
/// overshoot; into ±2 mm within 0.5 s for steps up to 300 mm with up to 2.5 kg, else 0.8 s.
#[test]
fn the_bar_at_its_limits() {
    let ok = metrics(-0.5e-3, 0.5e-3, 0.5e-3, Some(0.5));
    assert!(sim::bar(&ok, -0.3, 2.5).meets());
    let v = sim::bar(&metrics(-0.51e-3, 0.2e-3, 0.0, Some(0.1)), 0.1, 1.0);
    assert_eq!(v.misses(), ["final"]);
    let v = sim::bar(&metrics(0.0, 0.51e-3, 0.51e-3, Some(0.1)), 0.1, 1.0);
    assert_eq!(v.misses(), ["tail", "overshoot"]);
    // 0.6 s: late for 300 mm with 2.5 kg, in time for 301 mm or 2.6 kg.
    let late = metrics(0.0, 0.0, 0.0, Some(0.6));
    assert_eq!(sim::bar(&late, 0.3, 2.5).misses(), ["settling"]);
    assert!(sim::bar(&late, 0.301, 2.5).meets());
    assert!(sim::bar(&late, -0.2, 2.6).meets());
    assert!(!sim::bar(&metrics(0.0, 0.0, 0.0, Some(0.81)), 0.45, 4.0).meets());
    assert!(!sim::bar(&metrics(0.0, 0.0, 0.0, None), 0.45, 4.0).meets());
}

/// `[plant] F_c_ratio` gives `F_c` as a share of `F_s`, in a scenario and in a drive model;
/// with `F_c` beside it, or outside 0–1, it is an error naming the key.
#[test]
fn f_c_ratio_sets_the_coulomb_force() {
    let scenario = |plant: &str| {
        Scenario::from_toml(
            &format!("[plant]\n{plant}\n[run]\nduration = 0.01\n"),
            "t",
            Path::new("."),
        )
    };
    let s = scenario("F_s = 12\nF_c_ratio = 0.5").unwrap();
    assert_eq!(s.plant.f_c, 6.0);
    let mut table: toml::Table = "[plant]\nF_c_ratio = 0.8\n[run]\nduration = 0.01\n"
        .parse()
        .unwrap();
    envelope::set(&mut table, "plant", "F_s", toml::Value::Float(28.0));
    let s = Scenario::from_table(table, "t", Path::new(".")).unwrap();
    assert!((s.plant.f_c - 22.4).abs() < 1e-12);
    let both = scenario("F_c = 10\nF_c_ratio = 0.5").unwrap_err().to_string();
    assert!(both.contains("line 3") && both.contains("F_c_ratio"), "{both}");
    let e = scenario("F_c_ratio = 1.5").unwrap_err().to_string();
    assert!(e.contains("plant.F_c_ratio") && e.contains("[0, 1]"), "{e}");
    // In the controller's model.
    let model = Scenario::from_toml(
        "[controller]\nkind = \"hybrid\"\n[controller.model]\nF_s = 10\nF_c_ratio = 0.6\n\
         [run]\nduration = 0.01\n",
        "t",
        Path::new("."),
    )
    .unwrap();
    let m = fuzzyc::drive::model::DriveModel::of_controller(&model.controller.params, Path::new("."))
        .unwrap();
    assert!((m.params().f_c - 6.0).abs() < 1e-12);
}
