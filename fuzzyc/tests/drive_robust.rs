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
/// (Measured figures: a 3.14 mm overshoot is not π.)
#[rustfmt::skip]
#[allow(clippy::approx_constant)]
const KNOWN_MISSES: &[(&str, f64, f64, f64, Option<f64>)] = &[
    ("fixed F_s=12 x=0.25 step=-0.05", 0.22, 0.22, 0.71, Some(0.713)),
    ("f64 F_s=12 x=0.3 step=-0.02", 0.10, 0.10, 1.20, Some(0.168)),
    ("fixed F_s=12 x=0.3 step=-0.02", 0.20, 0.20, 1.41, Some(0.182)),
    ("f64 F_s=12 x=0.25 step=0.005", 0.28, 0.28, 0.90, Some(0.365)),
    ("fixed F_s=12 x=0.25 step=0.005", 0.06, 0.06, 1.20, Some(0.043)),
    ("fixed F_s=28 x=0.475 step=-0.3", 0.57, 0.57, 0.57, Some(0.352)),
    ("f64 F_s=28 x=0.25 step=0.005", 0.97, 1.00, 0.68, Some(0.099)),
    ("fixed F_s=28 x=0.25 step=0.005", 0.11, 1.10, 0.65, Some(0.098)),
    ("f64 b_v=20 x=0.025 step=0.45", 0.06, 0.06, 0.00, Some(0.944)),
    ("fixed b_v=20 x=0.025 step=0.45", 0.29, 0.29, 0.29, Some(1.002)),
    ("f64 b_v=20 x=0.475 step=-0.3", 0.03, 0.03, 0.03, Some(0.727)),
    ("fixed b_v=20 x=0.475 step=-0.3", 0.41, 0.41, 0.41, Some(0.704)),
    ("f64 b_v=20 x=0.25 step=-0.05", 0.03, 0.03, 1.46, Some(0.170)),
    ("fixed b_v=20 x=0.25 step=-0.05", 0.28, 0.28, 1.40, Some(0.214)),
    ("f64 b_v=80 x=0.25 step=-0.05", 0.19, 0.19, 1.61, Some(0.172)),
    ("fixed b_v=80 x=0.25 step=-0.05", 0.16, 0.16, 1.57, Some(0.172)),
    ("f64 V01=2e-5 x=0.025 step=0.45", 0.18, 0.18, 3.42, Some(0.956)),
    ("f64 k_conn=0.45 x=0.025 step=0.45", 0.37, 0.37, 0.37, Some(0.818)),
    ("fixed k_conn=0.45 x=0.025 step=0.45", 0.42, 0.42, 0.42, Some(0.817)),
    ("f64 k_conn=0.45 x=0.475 step=-0.3", 0.33, 0.34, 0.00, Some(0.595)),
    ("fixed k_conn=0.45 x=0.475 step=-0.3", 0.24, 0.24, 0.00, Some(0.595)),
    ("fixed k_conn=0.45 x=0.3 step=-0.02", 0.65, 0.65, 0.65, Some(0.199)),
    ("f64 k_conn=0.45 x=0.25 step=0.005", 0.27, 0.28, 1.15, Some(0.092)),
    ("f64 k_conn=0.75 x=0.025 step=0.45", 0.07, 0.07, 0.51, Some(0.612)),
    ("f64 dz=0.02 x=0.025 step=0.45", 0.56, 0.56, 0.56, Some(0.633)),
    ("fixed dz=0.02 x=0.025 step=0.45", 0.56, 0.57, 0.57, Some(0.633)),
    ("fixed dz=0.02 x=0.475 step=-0.3", 0.60, 0.60, 0.60, Some(0.318)),
    ("fixed dz=0.06 x=0.25 step=-0.05", 0.67, 0.67, 0.67, Some(0.181)),
    ("f64 p_s=601300 x=0.025 step=0.45", 0.30, 0.34, 1.46, Some(0.519)),
    ("f64 p_s=601300 x=0.475 step=-0.3", 0.34, 0.34, 0.98, Some(0.414)),
    ("fixed p_s=601300 x=0.475 step=-0.3", 0.38, 0.38, 1.05, Some(0.415)),
    ("f64 thermo=polytropic x=0.475 step=-0.3", 0.02, 0.02, 0.02, Some(0.864)),
    ("fixed thermo=polytropic x=0.475 step=-0.3", 0.48, 0.48, 0.48, Some(0.886)),
    ("f64 thermo=polytropic x=0.3 step=-0.02", 0.20, 1.52, 1.52, Some(0.118)),
    ("fixed thermo=polytropic x=0.3 step=-0.02", 0.30, 0.30, 0.61, Some(0.122)),
    ("f64 thermo=isothermal x=0.025 step=0.45", 0.17, 0.17, 2.55, Some(0.961)),
    ("fixed thermo=isothermal x=0.025 step=0.45", 0.11, 0.11, 3.13, Some(0.964)),
    ("f64 F_load=-20 x=0.3 step=-0.02", 0.08, 0.09, 0.58, Some(0.112)),
    ("fixed F_load=-20 x=0.3 step=-0.02", 0.31, 0.31, 1.62, Some(0.104)),
    ("f64 F_load=-20 x=0.25 step=0.005", 0.31, 0.31, 0.31, Some(0.631)),
    ("fixed F_load=-20 x=0.25 step=0.005", 0.27, 0.27, 0.00, Some(0.627)),
    ("f64 F_load=20 x=0.3 step=-0.02", 0.55, 0.99, 0.99, Some(0.576)),
    ("fixed F_load=20 x=0.3 step=-0.02", 0.28, 0.29, 0.00, Some(0.545)),
    ("f64 F_load=20 x=0.25 step=0.005", 0.32, 0.32, 0.64, Some(0.030)),
    ("fixed F_load=20 x=0.25 step=0.005", 0.55, 0.55, 0.57, Some(0.030)),
    ("f64 corner 1 x=0.025 step=0.45", 0.24, 0.24, 0.00, Some(0.813)),
    ("fixed corner 1 x=0.025 step=0.45", 0.23, 0.23, 0.00, Some(0.811)),
    ("f64 corner 1 x=0.475 step=-0.3", 0.21, 0.21, 0.00, Some(0.841)),
    ("fixed corner 1 x=0.475 step=-0.3", 0.22, 0.22, 0.00, Some(0.850)),
    ("fixed corner 1 x=0.25 step=0.005", 0.37, 0.37, 0.67, Some(0.044)),
    ("f64 corner 2 x=0.475 step=-0.3", 0.19, 0.19, 5.61, Some(0.450)),
    ("fixed corner 2 x=0.475 step=-0.3", 0.18, 0.18, 5.60, Some(0.450)),
    ("f64 corner 2 x=0.25 step=-0.05", 0.21, 2.08, 2.77, Some(1.565)),
    ("fixed corner 2 x=0.25 step=-0.05", 0.44, 0.44, 3.22, Some(0.445)),
    ("f64 corner 2 x=0.3 step=-0.02", 0.08, 0.08, 0.00, Some(0.677)),
    ("f64 corner 2 x=0.25 step=0.005", 0.05, 0.05, 1.82, Some(0.056)),
    ("fixed corner 2 x=0.25 step=0.005", 0.58, 0.58, 1.90, Some(0.057)),
    ("f64 corner 3 x=0.025 step=0.45", 0.12, 0.12, 2.40, Some(0.304)),
    ("fixed corner 3 x=0.025 step=0.45", 0.01, 0.01, 2.38, Some(0.303)),
    ("f64 corner 3 x=0.475 step=-0.3", 0.29, 0.29, 15.14, Some(0.945)),
    ("fixed corner 3 x=0.475 step=-0.3", 0.22, 0.22, 3.33, Some(0.329)),
    ("f64 corner 3 x=0.3 step=-0.02", 0.27, 0.27, 0.00, Some(0.542)),
    ("fixed corner 3 x=0.3 step=-0.02", 0.24, 0.24, 0.00, Some(0.593)),
    ("f64 corner 3 x=0.25 step=0.005", 0.23, 0.23, 3.14, Some(0.534)),
    ("fixed corner 3 x=0.25 step=0.005", 0.27, 0.27, 3.15, Some(0.568)),
    ("f64 corner 4 x=0.025 step=0.45", 0.51, 0.73, 0.00, Some(0.336)),
    ("fixed corner 4 x=0.025 step=0.45", 0.63, 0.96, 0.00, Some(0.336)),
    ("f64 corner 4 x=0.475 step=-0.3", 0.22, 0.22, 9.39, Some(0.561)),
    ("fixed corner 4 x=0.475 step=-0.3", 0.18, 0.18, 9.42, Some(0.558)),
    ("f64 corner 4 x=0.25 step=-0.05", 0.28, 0.28, 1.53, Some(0.136)),
    ("fixed corner 4 x=0.25 step=-0.05", 0.39, 0.39, 1.45, Some(0.136)),
    ("fixed corner 4 x=0.3 step=-0.02", 0.39, 0.39, 1.43, Some(0.116)),
    ("f64 corner 5 x=0.025 step=0.45", 0.35, 0.89, 0.00, Some(1.034)),
    ("fixed corner 5 x=0.025 step=0.45", 0.36, 0.87, 0.00, Some(1.033)),
    ("f64 corner 5 x=0.475 step=-0.3", 0.10, 0.11, 5.76, Some(0.495)),
    ("fixed corner 5 x=0.475 step=-0.3", 0.07, 0.07, 5.76, Some(0.495)),
    ("f64 corner 5 x=0.25 step=-0.05", 0.27, 0.28, 3.72, Some(0.228)),
    ("fixed corner 5 x=0.25 step=-0.05", 0.15, 0.18, 3.52, Some(0.224)),
    ("f64 corner 5 x=0.3 step=-0.02", 0.32, 0.32, 9.15, Some(0.332)),
    ("fixed corner 5 x=0.3 step=-0.02", 0.47, 0.47, 8.94, Some(0.339)),
    ("f64 corner 6 x=0.025 step=0.45", 0.10, 0.21, 0.00, Some(0.979)),
    ("fixed corner 6 x=0.025 step=0.45", 0.13, 0.23, 0.00, Some(0.975)),
    ("f64 corner 6 x=0.475 step=-0.3", 0.41, 0.41, 0.00, Some(0.660)),
    ("fixed corner 6 x=0.475 step=-0.3", 0.39, 0.39, 0.00, Some(0.660)),
    ("f64 corner 6 x=0.25 step=-0.05", 0.43, 0.58, 0.00, Some(0.422)),
    ("fixed corner 6 x=0.25 step=-0.05", 0.58, 0.58, 0.00, Some(0.420)),
    ("f64 corner 6 x=0.3 step=-0.02", 0.37, 0.37, 0.00, Some(0.574)),
    ("f64 corner 6 x=0.25 step=0.005", 0.39, 0.39, 2.71, Some(0.427)),
    ("fixed corner 6 x=0.25 step=0.005", 0.31, 0.31, 5.98, Some(0.557)),
    ("f64 corner 7 x=0.025 step=0.45", 0.12, 0.12, 0.00, Some(1.116)),
    ("fixed corner 7 x=0.025 step=0.45", 0.12, 0.12, 0.00, Some(1.110)),
    ("f64 corner 7 x=0.25 step=-0.05", 0.43, 0.43, 7.63, Some(0.847)),
    ("fixed corner 7 x=0.25 step=-0.05", 0.16, 0.16, 7.68, Some(0.824)),
    ("f64 corner 7 x=0.3 step=-0.02", 0.11, 0.11, 6.14, Some(0.507)),
    ("fixed corner 7 x=0.3 step=-0.02", 0.08, 0.08, 6.06, Some(0.514)),
    ("f64 corner 8 x=0.025 step=0.45", 0.01, 0.81, 0.00, Some(1.330)),
    ("fixed corner 8 x=0.025 step=0.45", 0.02, 0.78, 0.00, Some(1.328)),
    ("f64 corner 8 x=0.475 step=-0.3", 0.25, 1.45, 1.80, Some(1.005)),
    ("fixed corner 8 x=0.475 step=-0.3", 0.24, 1.45, 1.81, Some(1.004)),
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
    // Over 500 mm (a longer drive): 1.2 s, whatever the mass.
    let long = metrics(0.0, 0.0, 0.0, Some(1.1));
    assert!(sim::bar(&long, 0.501, 1.0).meets());
    assert!(!sim::bar(&long, 0.5, 1.0).meets());
    assert!(!sim::bar(&metrics(0.0, 0.0, 0.0, Some(1.21)), -0.8, 4.0).meets());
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
    let both = scenario("F_c = 10\nF_c_ratio = 0.5")
        .unwrap_err()
        .to_string();
    assert!(
        both.contains("line 2") && both.contains("plant.F_c:") && both.contains("F_c_ratio"),
        "{both}"
    );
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
    let m =
        fuzzyc::drive::model::DriveModel::of_controller(&model.controller.params, Path::new("."))
            .unwrap();
    assert!((m.params().f_c - 6.0).abs() < 1e-12);
}

/// The motion model's speed check (`fuzzy_runtime::force::ModelTrust`; docs/drive.md,
/// *Robustness*, cause 1 and cause 4): on a drive whose viscous friction is twice the
/// model's, or whose valve is 25 % wider, the whole-stroke move's motion model entered the
/// near field far below the carriage's speed and the force law pushed on: 9.7 and 1.7 mm past
/// the target. The check gives those moves the valve near field, and they meet the bar in
/// both backends; with the check off (`trust_ratio = 0`) they still overshoot by over 1 mm.
/// The valve near field runs without its fallback integral here (`fallback_ki = 0`, the next
/// test's), so the check alone is what is measured.
#[test]
fn a_model_whose_speed_is_wrong_hands_the_near_field_to_the_valve() {
    let (table, _, dir) = robust();
    for (key, value) in [("b_v", 80.0), ("k_conn", 0.75)] {
        for backend in ["f64", "fixed"] {
            let run = |trust_ratio: f64| {
                let mut t = table.clone();
                envelope::set(&mut t, "plant", key, toml::Value::Float(value));
                envelope::set(&mut t, "initial", "x", toml::Value::Float(0.025));
                envelope::set(&mut t, "reference", "step", toml::Value::Float(0.45));
                for (k, v) in [
                    ("backend", toml::Value::String(backend.into())),
                    ("trust_ratio", toml::Value::Float(trust_ratio)),
                    ("fallback_ki", toml::Value::Float(0.0)),
                ] {
                    envelope::set(&mut t, "controller", k, v);
                }
                let s = Scenario::from_table(t, "trust", &dir).unwrap();
                let mut c = drive::registry().build(&s).unwrap();
                sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap())
            };
            let checked = run(drive::DriveParams::default().trust_ratio);
            let at = format!("{key} = {value}, {backend}: {checked:?}");
            assert!(sim::bar(&checked, 0.45, 2.5).meets(), "{at}");
            let trusted = run(0.0);
            assert!(
                trusted.overshoot_m > 1e-3,
                "{key} = {value}, {backend}: {trusted:?}"
            );
        }
    }
}

/// The valve near field's integral where it is the force near field's fallback
/// (`fallback_ki`; docs/drive.md, *Robustness*): two moves of the envelope's sample that the
/// speed check hands to the valve near field, against a load of 14 and 17 N on a narrow valve
/// with isothermal or polytropic chambers. Without the integral (`fallback_ki = 0`) the
/// carriage stopped 0.8–2.1 mm short; with it both meet the bar in both backends.
#[test]
fn the_fallback_brings_a_loaded_carriage_in() {
    let (table, _, dir) = robust();
    let sample_17 = "F_s=25.09 F_c_ratio=0.6091 v_s=0.01002 b_v=74.44 V01=1.008e-5 V02=1.619e-5 \
                     k_conn=0.494 dz=0.05578 p_s=622900 thermo=isothermal leak=0.009878 \
                     F_load=-13.51 m=2.882 seed=18409";
    let sample_426 = "F_s=22.59 F_c_ratio=0.5572 v_s=0.02995 b_v=41.82 V01=8.132e-6 V02=6.201e-6 \
                      k_conn=0.499 dz=0.04152 p_s=642300 thermo=polytropic leak=0.01331 \
                      F_load=-16.97 m=1.128 seed=14935";
    for (plant, x0, step) in [(sample_17, 0.2056, -0.1269), (sample_426, 0.4702, -0.4235)] {
        for backend in ["f64", "fixed"] {
            let run = |fallback_ki: f64| {
                let mut t = table.clone();
                for kv in plant.split_whitespace() {
                    let (k, v) = kv.split_once('=').unwrap();
                    let v = v.parse::<f64>().map_or_else(
                        |_| toml::Value::String(v.into()),
                        |f| {
                            if k == "seed" {
                                toml::Value::Integer(f as i64)
                            } else {
                                toml::Value::Float(f)
                            }
                        },
                    );
                    envelope::set(&mut t, "plant", k, v);
                }
                envelope::set(&mut t, "initial", "x", toml::Value::Float(x0));
                envelope::set(&mut t, "reference", "step", toml::Value::Float(step));
                for (k, v) in [
                    ("backend", toml::Value::String(backend.into())),
                    ("fallback_ki", toml::Value::Float(fallback_ki)),
                ] {
                    envelope::set(&mut t, "controller", k, v);
                }
                let s = Scenario::from_table(t, "fallback", &dir).unwrap();
                let mut c = drive::registry().build(&s).unwrap();
                let m = sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap());
                (sim::bar(&m, step, s.plant.m).meets(), m)
            };
            let (meets, with) = run(drive::DriveParams::default().fallback_ki);
            assert!(meets, "{x0} {step} {backend}: {with:?}");
            let (_, without) = run(0.0);
            assert!(
                without.steady_state_error_m.abs() > 0.7e-3,
                "{x0} {step} {backend}: {without:?}"
            );
        }
    }
}

/// The fallback integral is dropped once the averaged error changes sign: what it wound up
/// short of the target must not push the carriage on past it. A retarget on the nominal drive
/// (examples/drive/moves.toml's drive, draw 223 of `scripts/retarget.py --seed 8`: 264 →
/// 299 mm, at 0.135 s → 336 mm, 2.7 kg) with `force_patience = 0.1` s, so that the valve near
/// field, the fallback, brings the second move in: with the integral kept across the target
/// (the rule removed) it ends 0.67 mm past; with the rule 0.20 mm short.
#[test]
fn the_fallback_integral_stops_at_the_target() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/drive");
    let text = "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\nm = 2.7\nseed = 59530\n\
                [initial]\nx = 0.2637\np1 = 4.0e5\np2 = 4.0e5\n\
                [controller]\nkind = \"hybrid\"\nbackend = \"f64\"\nmodel = \"nominal_model.toml\"\n\
                force_patience = 0.1\n\
                [reference]\nsteps = [[0.0, 0.2992], [0.135, 0.3357]]\n[run]\nduration = 2.135\n";
    let s = Scenario::from_table(text.parse().unwrap(), "retarget", &dir).unwrap();
    let mut c = drive::registry().build(&s).unwrap();
    let r = sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap());
    assert!(r.steady_state_error_m.abs() < 0.5e-3, "{r:?}");
    assert!(r.max_tail_error_m < 0.5e-3, "{r:?}");
}
