//! The `fuzzy` and `hybrid` controller kinds: key handling, bumpless switch, both backends.

use fuzzyc::drive::{self, DRIVE_FCL};
use fuzzyc::sim::{self, ControlInput, RunOptions, Scenario};
use std::path::Path;

fn scenario(controller: &str, extra: &str) -> Scenario {
    let text = format!(
        "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\n{extra}\n[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n\
         [controller]\n{controller}\n[reference]\nx_ref = 0.3\n[run]\nduration = 1.0\n"
    );
    Scenario::from_toml(&text, "t", Path::new(".")).unwrap()
}

fn build_err(controller: &str) -> String {
    match drive::registry().build(&scenario(controller, "")) {
        Ok(_) => panic!("`{controller}` was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_default_file_is_a_9x9_table() {
    let source = fuzzyc::diag::SourceFile::new("drive.fcl", DRIVE_FCL);
    let checked = fuzzyc::front::compile(&source, &Default::default()).unwrap();
    assert!(checked.warnings.is_empty(), "{:?}", checked.warnings);
    let block = &checked.module.blocks[0];
    let rules: usize = block.rule_blocks.iter().map(|(_, b)| b.rules.len()).sum();
    assert_eq!(rules, 81);
}

#[test]
fn bad_keys_are_errors_naming_the_key() {
    assert!(build_err("kind = \"hybrid\"\nthreshhold = 0.01").contains("threshhold"));
    assert!(build_err("kind = \"hybrid\"\ne_scale = 0").contains("e_scale"));
    assert!(build_err("kind = \"hybrid\"\ndecay = 1.5").contains("decay"));
    assert!(build_err("kind = \"hybrid\"\nbackend = \"f32\"").contains("f32"));
    assert!(build_err("kind = \"fuzzy\"\nKv = 3").contains("only applies"));
    assert!(build_err("kind = \"hybrid\"\nKp = 3").contains("Kp"));
    // A value of the wrong type names its key, though the table has left the file.
    assert!(build_err("kind = \"hybrid\"\nKv = \"fast\"").contains("controller.Kv: invalid type"));
    assert!(build_err("kind = \"hybrid\"\nfar_schedule = -1").contains("far_schedule"));
    assert!(build_err("kind = \"hybrid\"\nfar_schedule = 5").contains("[0, 2]"));
    assert!(build_err("kind = \"fuzzy\"\nschedule_floor = -0.01").contains("schedule_floor"));
    assert!(build_err("kind = \"hybrid\"\navg_window = 0").contains("avg_window"));
    assert!(build_err("kind = \"hybrid\"\nhold = -1e-3").contains("hold"));
    assert!(build_err("kind = \"hybrid\"\nhold = 1e-3\nrelease = 5e-4").contains("release"));
    assert!(build_err("kind = \"hybrid\"\na_brake = 0").contains("a_brake"));
    assert!(build_err("kind = \"hybrid\"\nobs_mass = 0").contains("obs_mass"));
    assert!(build_err("kind = \"hybrid\"\nobs_q = -1").contains("obs_q"));
    assert!(build_err("kind = \"hybrid\"\nKv = 0").contains("Ka"));
    assert!(build_err("kind = \"fuzzy\"\nobs_near = false").contains("only applies"));
    assert!(build_err("kind = \"hybrid\"\nfile = \"no/such.fcl\"").contains("no/such.fcl"));
    // A fixed-point constant that does not fit I16F16.
    assert!(
        build_err("kind = \"hybrid\"\nbackend = \"fixed\"\nKv = 40000").contains("I16F16"),
        "Kv = 40000 does not fit"
    );
}

#[test]
fn a_broken_fcl_file_is_reported_with_its_location() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.fcl"),
        "FUNCTION_BLOCK x\nVAR_INPUT a : REAL;\n",
    )
    .unwrap();
    let mut s = scenario("kind = \"fuzzy\"\nfile = \"bad.fcl\"", "");
    s.base_dir = dir.path().to_owned();
    let e = drive::registry().build(&s).err().unwrap().to_string();
    assert!(e.contains("bad.fcl") && e.contains("error"), "{e}");
}

/// The commands along a slow approach: the error falls from 30 mm to 0 over 3 s.
fn approach(controller: &str) -> Vec<f64> {
    let s = scenario(controller, "");
    let mut c = drive::registry().build(&s).unwrap();
    (0..3000)
        .map(|k| {
            let e = 0.030 - 1e-5 * k as f64;
            c.step(&ControlInput {
                t: k as f64 * 1e-3,
                x_ref: 0.3,
                x_meas: 0.3 - e,
                ts: 1e-3,
            })
        })
        .collect()
}

#[test]
fn the_switch_is_bumpless() {
    for backend in ["f64", "fixed"] {
        // The regulator's rate from the window difference in both kinds (`obs_near = false`),
        // so that long after the changeover the hybrid's command is the fuzzy kind's. The
        // approach starts 30 mm off, inside `shape_max`: without the shaped reference
        // (`shape_max = 0`) so that the far field acts until the changeover.
        let hybrid = approach(&format!(
            "kind = \"hybrid\"\nbackend = \"{backend}\"\nobs_near = false\nnear = \"valve\"\nshape_max = 0.0"
        ));
        // The force near field's command differs from the fuzzy kind's, but changes over
        // without a jump as well.
        let force = approach(&format!(
            "kind = \"hybrid\"\nbackend = \"{backend}\"\nshape_max = 0.0"
        ));
        // threshold = 0: the far field (braking curve) alone; and the regulator alone.
        let pid = approach(&format!(
            "kind = \"hybrid\"\nbackend = \"{backend}\"\nthreshold = 0.0\nobs_near = false\nshape_max = 0.0"
        ));
        let fuzzy = approach(&format!("kind = \"fuzzy\"\nbackend = \"{backend}\""));
        // The changeover is at |e| = threshold = 15 mm, k = 1500.
        let k = 1500;
        let naive = (pid[k] - fuzzy[k]).abs();
        assert!(
            naive > 0.005,
            "{backend}: the test needs a real difference, {naive}"
        );
        for (near, u) in [("valve", &hybrid), ("force", &force)] {
            let jump = (u[k] - u[k - 1]).abs();
            assert!(
                jump < 0.1 * naive,
                "{backend}, near = {near}: jump {jump}, naive switch {naive}"
            );
        }
        // Before the changeover the hybrid is the far field; long after it, the regulator.
        assert!((hybrid[k - 5] - pid[k - 5]).abs() < 1e-9, "{backend}");
        let late = 1650;
        assert!(
            (hybrid[late] - fuzzy[late]).abs() < 0.1 * naive,
            "{backend}"
        );
    }
}

#[test]
fn both_backends_reach_the_target_and_agree() {
    let mut finals = Vec::new();
    for backend in ["f64", "fixed"] {
        let s = scenario(&format!("kind = \"hybrid\"\nbackend = \"{backend}\""), "");
        let mut c = drive::registry().build(&s).unwrap();
        let trace = sim::run(&s, &mut c, RunOptions::default()).unwrap();
        let m = sim::metrics(&trace);
        assert!(m.steady_state_error_m.abs() < 3e-3, "{backend}: {m:?}");
        assert!(m.overshoot_m < 5e-3, "{backend}: {m:?}");
        finals.push(trace.samples.last().unwrap().x);
    }
    assert!((finals[0] - finals[1]).abs() < 3e-3, "{finals:?}");
}

#[test]
fn fuzzy_alone_moves_towards_the_target() {
    let s = scenario("kind = \"fuzzy\"", "");
    let mut c = drive::registry().build(&s).unwrap();
    let trace = sim::run(&s, &mut c, RunOptions::default()).unwrap();
    assert!(trace.samples.last().unwrap().x > 0.2);
}

/// Near an end stop the small chamber stiffens the air spring about threefold. Without the
/// far field's schedule (`far_schedule`) a light carriage leaving the stop, or a 2 ms control
/// period, excited the spring and the velocity loop drove the carriage into the stop, where
/// it stayed 50–75 mm from the target.
#[test]
fn a_light_carriage_leaving_an_end_stop_is_not_driven_into_it() {
    for backend in ["f64", "fixed"] {
        for (x0, x_ref, plant) in [
            (0.025, 0.075, "m = 0.5"),
            (0.475, 0.425, "m = 0.5"),
            (0.025, 0.075, "m = 0.75\nTs = 0.002"),
            (0.475, 0.425, "m = 1.0\nTs = 0.002"),
        ] {
            let text = format!(
                "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\n{plant}\n[initial]\nx = {x0}\np1 = 4e5\n\
                 p2 = 4e5\n[controller]\nkind = \"hybrid\"\nbackend = \"{backend}\"\n\
                 [reference]\nx_ref = {x_ref}\n[run]\nduration = 2.0\n"
            );
            let s = Scenario::from_toml(&text, "t", Path::new(".")).unwrap();
            let mut c = drive::registry().build(&s).unwrap();
            let trace = sim::run(&s, &mut c, RunOptions::default()).unwrap();
            let m = sim::metrics(&trace);
            let case = format!("{backend}, {x0} -> {x_ref}, {plant}");
            assert!(m.steady_state_error_m.abs() < 2e-3, "{case}: {m:?}");
            let (lo, hi) = trace
                .samples
                .iter()
                .fold((f64::MAX, f64::MIN), |(lo, hi), s| {
                    (lo.min(s.x), hi.max(s.x))
                });
            assert!(lo > 0.005 && hi < 0.495, "{case}: reached {lo} .. {hi}");
        }
    }
}

/// With a quiet sensor (the plant's default: no noise) nothing chatters the last small
/// commands out of the valve's dead band. Near the end stops a gain schedule that scaled those
/// commands too would push them into it, and carriages would stop short (on these three by
/// 0.9–1.4 mm); `schedule_floor` leaves the small commands unscaled and `dz_eps = 0.002` lifts
/// them over the dead band sooner.
#[test]
fn with_a_quiet_sensor_the_carriage_still_reaches_a_target_near_an_end_stop() {
    for backend in ["f64", "fixed"] {
        for (x_ref, m) in [(0.47, 1.0), (0.47, 2.5), (0.03, 4.0)] {
            let text = format!(
                "[plant]\nm = {m}\n[initial]\nx = 0.25\np1 = 4e5\np2 = 4e5\n[controller]\n\
                 kind = \"hybrid\"\nbackend = \"{backend}\"\n[reference]\nx_ref = {x_ref}\n\
                 [run]\nduration = 2.0\n"
            );
            let s = Scenario::from_toml(&text, "t", Path::new(".")).unwrap();
            let mut c = drive::registry().build(&s).unwrap();
            let m = sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap());
            let case = format!("{backend}, 0.25 -> {x_ref}, {m:?}");
            assert!(m.steady_state_error_m.abs() <= 0.5e-3, "{case}");
            assert!(m.max_tail_error_m <= 0.5e-3, "{case}");
        }
    }
}

/// A raw noisy sensor (`n_avg = 1`) gets the 8-sample average the defaults were tuned behind,
/// in front of the controller: the same run, bit for bit, as the plant's own 8-sample filter
/// (without it, 5 of 42 such runs met the bar against 30; `sensor_window = 1` turns it off).
#[test]
fn a_raw_noisy_sensor_is_averaged_like_the_tuned_filter() {
    let run = |backend: &str, n_avg: u32, extra: &str| {
        let text = format!(
            "[plant]\nnoise_sd = 0.5e-3\nn_avg = {n_avg}\nm = 2.5\nseed = 3\n[initial]\nx = 0.025\n\
             p1 = 4e5\np2 = 4e5\n[controller]\nkind = \"hybrid\"\nbackend = \"{backend}\"\n\
             {extra}\n[reference]\nx_ref = 0.325\n[run]\nduration = 1.0\n"
        );
        let s = Scenario::from_toml(&text, "t", Path::new(".")).unwrap();
        let mut c = drive::registry().build(&s).unwrap();
        let trace = sim::run(&s, &mut c, RunOptions::default()).unwrap();
        trace.samples.iter().map(|s| s.x).collect::<Vec<f64>>()
    };
    for backend in ["f64", "fixed"] {
        let filtered = run(backend, 8, "");
        assert_eq!(run(backend, 1, ""), filtered, "{backend}");
        assert_ne!(run(backend, 1, "sensor_window = 1"), filtered, "{backend}");
    }
    assert!(build_err("kind = \"hybrid\"\nsensor_window = 0").contains("sensor_window"));
}

/// A drive whose chambers are not the controller's model (polytropic, not the energy
/// equation): the force near field alone stopped 4.6–5.4 mm off and never settled (bias in its
/// force estimate); after `force_patience` the valve near field takes over and brings it in
/// (the motion model's speed check, which can hand such a move over before the near field, is
/// off here: `trust_ratio = 0`).
#[test]
fn a_drive_unlike_the_model_is_handed_to_the_valve_near_field() {
    for (backend, x0, x_ref, m) in [("f64", 0.025, 0.45, 2.5), ("fixed", 0.475, 0.2, 1.0)] {
        let run = |patience: f64| {
            let text = format!(
                "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\nm = {m}\nthermo = \"polytropic\"\n\
                 [initial]\nx = {x0}\np1 = 4e5\np2 = 4e5\n[controller]\nkind = \"hybrid\"\n\
                 backend = \"{backend}\"\nforce_patience = {patience}\ntrust_ratio = 0\n\
                 [reference]\nx_ref = {x_ref}\n[run]\nduration = 2.0\n"
            );
            let s = Scenario::from_toml(&text, "t", Path::new(".")).unwrap();
            let mut c = drive::registry().build(&s).unwrap();
            sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap())
        };
        let alone = run(100.0);
        let handed = run(0.4);
        assert!(
            alone.steady_state_error_m.abs() > 1.5e-3,
            "{backend}: {alone:?}"
        );
        assert!(
            handed.steady_state_error_m.abs() < 0.6e-3,
            "{backend}: {handed:?}"
        );
        assert!(
            handed.settling_time_s.band_2mm.is_some(),
            "{backend}: {handed:?}"
        );
    }
}

/// At a 3 ms control period the hybrid uses the valve near field (the force near field's
/// inner loop and chamber model need 2 ms or less): `near = "force"` and `"valve"` are then
/// the same controller.
#[test]
fn a_slow_card_gets_the_valve_near_field() {
    let traces: Vec<Vec<f64>> = ["force", "valve"]
        .iter()
        .map(|near| {
            let s = scenario(
                &format!("kind = \"hybrid\"\nbackend = \"fixed\"\nnear = \"{near}\""),
                "Ts = 3e-3",
            );
            let mut c = drive::registry().build(&s).unwrap();
            let trace = sim::run(&s, &mut c, RunOptions::default()).unwrap();
            trace.samples.iter().map(|x| x.u).collect()
        })
        .collect();
    assert_eq!(traces[0], traces[1]);
}

/// A control period in the wrong unit (`Ts = 1`, meant as 1 ms) leaves the hybrid's speed
/// observer without a finite design: an error naming `Ts`, in both backends, never a
/// controller running on NaN gains.
#[test]
fn a_control_period_in_the_wrong_unit_is_an_error() {
    for backend in ["f64", "fixed"] {
        let s = scenario(
            &format!("kind = \"hybrid\"\nbackend = \"{backend}\""),
            "Ts = 1.0",
        );
        let err = match drive::registry().build(&s) {
            Ok(_) => panic!("{backend}: Ts = 1 s was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            err.contains("Ts") && err.contains("finite"),
            "{backend}: {err}"
        );
    }
}

/// A measurement noise of 50 mm (sd), unfiltered, puts the measured position beyond the
/// stroke; the force near field's chamber model limits it there in both backends, so neither
/// returns NaN (seeds 2–8 would stop at 0.27–0.54 s).
#[test]
fn a_measurement_beyond_the_stroke_gives_a_finite_command_in_both_backends() {
    for backend in ["f64", "fixed"] {
        for seed in [2, 4, 7] {
            let mut sc = scenario(
                &format!("kind = \"hybrid\"\nbackend = \"{backend}\""),
                &format!("seed = {seed}"),
            );
            sc.plant.noise_sd = 0.05;
            sc.plant.n_avg = 1;
            sc.initial.x = 0.025;
            sc.reference = sim::Reference::Constant(0.475);
            sc.run.duration = 0.7;
            let mut c = drive::registry().build(&sc).unwrap();
            let trace = sim::run(&sc, &mut c, RunOptions::default())
                .unwrap_or_else(|e| panic!("{backend}, seed {seed}: {e}"));
            assert!(trace.samples.iter().all(|s| s.u.is_finite()));
        }
    }
}
