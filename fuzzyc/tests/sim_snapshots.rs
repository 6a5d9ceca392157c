//! Golden responses of the reference scenarios of `docs/drive-model.md` §9 (`examples/sim/*.toml`): the
//! metrics and a decimated trace, with limited digits (positions to 1 µm, the convergence
//! bound; pressures to 10 Pa) so that the snapshots do not depend on the last bits of the
//! platform's libm or on the integrator's step choices. CI fails on drift.

use fuzzyc::sim::{self, ControllerRegistry, RunOptions, Scenario};
use std::fmt::Write;
use std::path::Path;

/// Fixed decimals, without a sign on a rounded zero.
fn f(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_owned()
    } else {
        s
    }
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "null".into(), |v| f(v, decimals))
}

fn golden(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/sim")
        .join(format!("{name}.toml"));
    let sc = Scenario::load(&path).unwrap();
    let mut c = ControllerRegistry::default().build(&sc).unwrap();
    let tr = sim::run(&sc, &mut c, RunOptions::default()).unwrap();
    let m = sim::metrics(&tr);
    let mut out = String::new();
    let w = &mut out;
    writeln!(w, "rise_time_s            {}", opt(m.rise_time_s, 4)).unwrap();
    writeln!(
        w,
        "settling_time_s.2mm    {}",
        opt(m.settling_time_s.band_2mm, 3)
    )
    .unwrap();
    writeln!(
        w,
        "settling_time_s.0.5mm  {}",
        opt(m.settling_time_s.band_0_5mm, 3)
    )
    .unwrap();
    writeln!(w, "overshoot_m            {}", f(m.overshoot_m, 6)).unwrap();
    writeln!(w, "steady_state_error_m   {}", f(m.steady_state_error_m, 6)).unwrap();
    writeln!(w, "max_tail_error_m       {}", f(m.max_tail_error_m, 6)).unwrap();
    writeln!(w, "iae                    {}", f(m.iae, 6)).unwrap();
    writeln!(w, "peak_speed_mps         {}", f(m.peak_speed_mps, 4)).unwrap();
    writeln!(w, "air_mass_kg            {}", f(m.air_mass_kg, 8)).unwrap();
    writeln!(w, "valve_reversals        {}", m.valve_reversals).unwrap();
    writeln!(
        w,
        "\n    t     x_ref         x    x_meas         v   p1 (kPa)  p2 (kPa)    spool        u"
    )
    .unwrap();
    let every = (tr.samples.len() / 40).max(1);
    for s in tr.samples.iter().step_by(every).chain(tr.samples.last()) {
        writeln!(
            w,
            "{:>5} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>8} {:>8}",
            f(s.t, 3),
            f(s.x_ref, 6),
            f(s.x, 6),
            f(s.x_meas, 6),
            f(s.v, 4),
            f(s.p1 / 1e3, 2),
            f(s.p2 / 1e3, 2),
            f(s.spool, 4),
            f(s.u, 4)
        )
        .unwrap();
    }
    out
}

#[test]
fn open_loop() {
    insta::assert_snapshot!(golden("open_loop"));
}

#[test]
fn pid_step() {
    insta::assert_snapshot!(golden("pid_step"));
}

#[test]
fn pid_polytropic() {
    insta::assert_snapshot!(golden("pid_polytropic"));
}

#[test]
fn pid_isothermal() {
    insta::assert_snapshot!(golden("pid_isothermal"));
}

/// Every scenario under `examples/sim/` loads, runs and gives finite metrics.
#[test]
fn every_example_scenario_runs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/sim");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let sc = Scenario::load(&path).unwrap();
            let mut c = ControllerRegistry::default().build(&sc).unwrap();
            let tr = sim::run(&sc, &mut c, RunOptions::default()).unwrap();
            let m = sim::metrics(&tr);
            assert!(
                m.iae.is_finite() && m.air_mass_kg.is_finite(),
                "{}",
                path.display()
            );
            n += 1;
        }
    }
    assert!(n >= 7, "{n} scenarios");
}
