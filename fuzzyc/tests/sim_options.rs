//! Every option of the model, sensor and controllers does what `docs/drive-model.md` says.

use fuzzyc::sim::flow::FlowLaw;
use fuzzyc::sim::{
    self, ControllerRegistry, FlowModel, Pid, PidParams, PlantParams, RunOptions, Sample, Scenario,
    Trace,
};
use std::path::Path;

fn run(text: &str) -> Trace {
    let sc = Scenario::from_toml(text, "t", Path::new(".")).unwrap();
    let mut c = ControllerRegistry::default().build(&sc).unwrap();
    sim::run(&sc, &mut c, RunOptions::default()).unwrap()
}

const PID_STEP: &str =
    "[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n[reference]\nx_ref = 0.4\n[run]\nduration = 1.5\n";

fn open_loop(plant: &str, u: &str, duration: f64) -> String {
    format!(
        "[plant]\n{plant}\n[initial]\nx = 0.25\np1 = 3e5\np2 = 3e5\n[controller]\nkind = \"open_loop\"\n{u}\n[run]\nduration = {duration}\n"
    )
}

fn within_pressure_bounds(tr: &Trace) -> bool {
    let p = PlantParams::default();
    tr.samples.iter().all(|s| {
        [s.p1, s.p2]
            .iter()
            .all(|&v| v >= p.p_atm * 0.999 && v <= p.p_s * 1.001)
    })
}

#[test]
fn lugre_and_iso6358_drive_the_same_step_to_the_target() {
    for plant in [
        "friction = \"lugre\"",
        "flow_model = \"iso6358\"",
        "friction = \"lugre\"\nflow_model = \"iso6358\"\nthermo = \"polytropic\"",
    ] {
        let tr = run(&format!("[plant]\n{plant}\n{PID_STEP}"));
        let m = sim::metrics(&tr);
        assert!(m.steady_state_error_m.abs() < 5e-3, "{plant}: {m:?}");
        assert!(m.rise_time_s.unwrap() < 0.4, "{plant}: {m:?}");
        assert!(within_pressure_bounds(&tr), "{plant}");
    }
}

#[test]
fn iso6358_parameters_match_the_nozzle_law_when_choked_and_both_patch_laminar_flow() {
    let p = PlantParams::default();
    let a_e = p.k_conn * p.a_valve;
    let sanville = FlowLaw::new(&p);
    let iso = FlowLaw::new(&PlantParams {
        flow_model: FlowModel::Iso6358,
        ..p.clone()
    });
    let q_s = sanville.mass_flow(a_e, p.p_s, p.t_s, p.p_atm, p.t_s);
    let q_i = iso.mass_flow(a_e, p.p_s, p.t_s, p.p_atm, p.t_s);
    assert!((q_s / q_i - 1.0).abs() < 0.01, "{q_s} vs {q_i}");
    for law in [sanville, iso] {
        // Reversing the nodes reverses the flow.
        let q = law.mass_flow(a_e, 5e5, 300.0, 4e5, 290.0);
        assert_eq!(law.mass_flow(a_e, 4e5, 290.0, 5e5, 300.0), -q);
        // Continuous at the laminar patch, zero at Δp = 0, monotone in p_d.
        let r_lam = p.r_lam;
        let below = law.psi(r_lam - 1e-12);
        let above = law.psi(r_lam + 1e-12);
        assert!((below - above).abs() <= 1e-6 * below, "{below} vs {above}");
        assert_eq!(law.psi(1.0), 0.0);
        let mut last = f64::INFINITY;
        for i in 0..=1000 {
            let pd = p.p_atm + (p.p_s - p.p_atm) * i as f64 / 1000.0;
            let q = law.mass_flow(a_e, p.p_s, p.t_s, pd, p.t_s);
            assert!(q <= last && q >= 0.0);
            last = q;
        }
        assert_eq!(last, 0.0);
    }
}

#[test]
fn dead_zone_blocks_small_commands_and_leakage_passes_air_at_null() {
    let inside = run(&open_loop("", "u = 0.035", 0.2));
    let last = inside.samples.last().unwrap();
    assert_eq!((last.p1, last.p2, last.x), (3e5, 3e5, 0.25), "{last:?}");
    assert!(last.spool > 0.034);

    let leaky = run(&open_loop("leak = 0.02", "u = 0.0", 0.2));
    let last = leaky.samples.last().unwrap();
    // Null leakage fills both chambers towards a pressure between exhaust and supply.
    assert!(last.p1 > 3.2e5 && last.p2 > 3.2e5, "{last:?}");
    assert!(last.air_mass_kg > 0.0);
}

#[test]
fn the_delay_holds_the_command_back() {
    let on = |tr: &Trace| tr.samples.iter().find(|s| s.spool != 0.0).unwrap().t;
    let now = run(&open_loop("", "u = 0.3", 0.05));
    assert!((on(&now) - 0.001).abs() < 1e-12);
    let late = run(&open_loop("delay = 0.0105", "u = 0.3", 0.05));
    assert!((on(&late) - 0.011).abs() < 1e-12, "{}", on(&late));
    // Spool response 0.5 ms after the delayed command arrives: 1 − exp(−0.5 ms/τ_v).
    let s = late.samples[11].spool;
    let expected = 0.3 * (1.0 - (-0.0005 / PlantParams::default().tau_v).exp());
    assert!((s - expected).abs() < 1e-6, "{s} vs {expected}");
}

fn sd(xs: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = xs.collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn sensor_noise_is_seeded_and_filtered() {
    let text = |extra: &str| open_loop(&format!("noise_sd = 1e-3\n{extra}"), "u = 0.0", 2.0);
    let a = run(&text("seed = 7"));
    let b = run(&text("seed = 7"));
    let c = run(&text("seed = 8"));
    assert_eq!(a, b);
    assert_ne!(a.samples[5].x_meas, c.samples[5].x_meas);
    // The carriage does not move (u = 0), so x_meas − x is the (filtered) noise.
    let raw = sd(a.samples.iter().map(|s| s.x_meas - s.x));
    assert!((raw / 1e-3 - 1.0).abs() < 0.1, "sd {raw}");
    let f = run(&text("seed = 7\nn_avg = 8"));
    let filtered = sd(f.samples.iter().skip(8).map(|s| s.x_meas - s.x));
    assert!(
        (filtered * 8f64.sqrt() / 1e-3 - 1.0).abs() < 0.15,
        "sd {filtered}"
    );
    // Same seed, same raw samples: the filtered value is their moving average.
    let mean8: f64 = a.samples[100..108].iter().map(|s| s.x_meas).sum::<f64>() / 8.0;
    assert!((f.samples[107].x_meas - mean8).abs() < 1e-15);
}

#[test]
fn quantisation_rounds_to_the_potentiometer_resolution() {
    let tr = run(&format!("[plant]\npot_resolution = 1e-3\n{PID_STEP}"));
    for s in &tr.samples {
        let q = s.x_meas / 1e-3;
        assert!((q - q.round()).abs() < 1e-9 && (s.x_meas - s.x).abs() <= 0.5e-3 + 1e-12);
    }
}

#[test]
fn reference_and_command_step_tables() {
    let tr = run(
        "[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n[reference]\nsteps = [[0.0, 0.2], [0.8, 0.3]]\n[run]\nduration = 1.6\n",
    );
    let at = |t: f64| tr.samples.iter().find(|s| (s.t - t).abs() < 1e-9).unwrap();
    assert_eq!((at(0.799).x_ref, at(0.8).x_ref), (0.2, 0.3));
    assert!((at(0.799).x - 0.2).abs() < 3e-3);
    let m = sim::metrics(&tr);
    // Rise time of the last step, 0.2 → 0.3 m, from t = 0.8 s on.
    assert!(m.rise_time_s.unwrap() < 0.2);
    assert!(m.settling_time_s.band_2mm.unwrap() < 0.8);

    let ol = run(&open_loop(
        "",
        "steps = [[0.0, 0.0], [0.01, 0.5], [0.02, -0.5]]",
        0.03,
    ));
    let u: Vec<f64> = ol.samples.iter().map(|s| s.u).collect();
    assert_eq!(
        (u[9], u[10], u[19], u[20], u[30]),
        (0.0, 0.5, 0.5, -0.5, -0.5)
    );
}

#[test]
fn a_load_force_pushes_the_carriage() {
    for (load, dir) in [(60.0, 1.0), (-60.0, -1.0)] {
        let tr = run(&open_loop(&format!("F_load = {load}"), "u = 0.0", 0.3));
        let dx = tr.samples.last().unwrap().x - 0.25;
        assert!(dir * dx > 1e-3, "F_load = {load}: dx = {dx}");
    }
}

#[test]
fn pid_follows_the_spec_formulas() {
    let p = PidParams::default();
    let ts = 1e-3;
    let mut pid = Pid::new(p, ts);
    let a = p.tau_d / (p.tau_d + ts);
    let shape = |u: f64| (u + p.dz_comp * (u / p.dz_eps).tanh()).clamp(-1.0, 1.0);
    // First sample: d = 0, |e| ≥ i_zone so no integration.
    assert_eq!(pid.update(0.2, 0.19), shape(p.kp * (0.2 - 0.19)));
    // Second: derivative on measurement, integration inside i_zone.
    let d = (1.0 - a) * (0.198 - 0.19) / ts;
    let e = 0.2 - 0.198;
    let i = p.ki * e * ts;
    let u = pid.update(0.2, 0.198);
    assert!((u - shape(p.kp * e + i - p.kd * d)).abs() < 1e-15, "{u}");
    // Saturation.
    assert_eq!(pid.update(0.5, 0.0), 1.0);
    // The integrator is clamped to ±i_lim.
    let mut pid = Pid::new(p, ts);
    for _ in 0..100_000 {
        pid.update(0.2, 0.1999);
    }
    let u = pid.update(0.2, 0.1999);
    assert!((u - shape(p.kp * 1e-4 + p.i_lim)).abs() < 1e-12, "{u}");
    assert_eq!(pid.integral(), p.i_lim);
    pid.set_integral(-1.0);
    assert_eq!(pid.integral(), -p.i_lim);
}

#[test]
fn metrics_of_a_known_trace() {
    let mk = |t: f64, x: f64, u: f64| Sample {
        t,
        x_ref: 0.3,
        x,
        x_meas: x,
        v: 0.0,
        p1: 1e5,
        p2: 1e5,
        spool: 0.0,
        u,
        air_mass_kg: t * 1e-3,
        regulator: None,
        regulator_scales: None,
    };
    // 0.1 → 0.3 m: linear rise over 1 s, overshoot 1 mm, then 0.4 mm off at the end.
    let mut samples = Vec::new();
    for k in 0..=100 {
        samples.push(mk(k as f64 * 0.01, 0.1 + 0.2 * k as f64 / 100.0, 0.5));
    }
    samples.push(mk(1.01, 0.301, -0.5));
    samples.push(mk(1.02, 0.3, 0.01));
    samples.push(mk(1.03, 0.2996, 0.5));
    let tr = Trace {
        label: "x".into(),
        ts: 0.01,
        dz: 0.04,
        stroke: 0.5,
        samples,
        stats: Default::default(),
    };
    let m = sim::metrics(&tr);
    assert!((m.rise_time_s.unwrap() - 0.8).abs() < 1e-9, "{m:?}");
    assert!((m.overshoot_m - 1e-3).abs() < 1e-12);
    assert_eq!(m.settling_time_s.band_2mm, Some(0.99));
    assert_eq!(m.settling_time_s.band_0_5mm, Some(1.02));
    assert!((m.steady_state_error_m - 0.4e-3).abs() < 1e-12);
    assert!((m.max_tail_error_m - 0.094).abs() < 1e-9, "{m:?}"); // at t = 1.03 − 0.5 s
    assert_eq!(m.valve_reversals, 2);
    // Settled into ±0.5 mm at 1.02 s: the hold starts 0.2 s later, past the end.
    assert_eq!((m.hold_open_fraction, m.hold_peak_u), (None, None));
    assert_eq!(m.stray_stop_periods, 0);
    assert!((m.air_mass_kg - 1.03e-3).abs() < 1e-15);
    assert_eq!(m.peak_speed_mps, 0.0);
}

#[test]
fn quiet_hold_and_stray_stop_metrics_of_a_known_trace() {
    let mk = |t: f64, x: f64, u: f64| Sample {
        t,
        x_ref: 0.3,
        x,
        x_meas: x,
        v: 0.0,
        p1: 1e5,
        p2: 1e5,
        spool: 0.0,
        u,
        air_mass_kg: 0.0,
        regulator: None,
        regulator_scales: None,
    };
    // At the stop at 0 for two periods (the target is at 0.3), then on the target from
    // t = 0.03 s; the hold is judged from 0.23 s: 78 periods, 3 of them open (one at 0.25).
    let mut samples = vec![mk(0.0, 0.0, 1.0), mk(0.01, 0.0, 1.0), mk(0.02, 0.2, 1.0)];
    for k in 3..=100 {
        let u = match k {
            30 | 40 => 0.05,
            50 => -0.25,
            60 => 0.03, // inside the dead zone
            _ => 0.0,
        };
        samples.push(mk(k as f64 * 0.01, 0.3, u));
    }
    let tr = Trace {
        label: "hold".into(),
        ts: 0.01,
        dz: 0.04,
        stroke: 0.5,
        samples,
        stats: Default::default(),
    };
    let m = sim::metrics(&tr);
    assert_eq!(m.settling_time_s.band_0_5mm, Some(0.03));
    let open = m.hold_open_fraction.unwrap();
    assert!((open - 3.0 / 78.0).abs() < 1e-12, "{m:?}");
    assert_eq!(m.hold_peak_u, Some(0.25));
    assert_eq!(m.stray_stop_periods, 2);
}
