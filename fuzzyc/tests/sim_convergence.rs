//! The integrator is converged on the reference scenarios of `docs/drive-model.md` §9: halving its tolerance
//! moves no sampled position by more than 1 µm, and an independent integration (classical
//! fixed-step RK4 at 1 µs, no Jacobian, no step control) agrees to well under 0.05 mm.

use fuzzyc::sim::scenario::DEFAULT_RTOL;
use fuzzyc::sim::{self, ControllerRegistry, Method, RunOptions, Scenario, Trace};
use std::path::Path;

const REFERENCE: [&str; 4] = ["open_loop", "pid_step", "pid_polytropic", "pid_isothermal"];

fn run(name: &str, method: Method) -> Trace {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/sim")
        .join(format!("{name}.toml"));
    let sc = Scenario::load(&path).unwrap();
    assert_eq!(sc.run.method, Method::Ros34pw2 { rtol: DEFAULT_RTOL });
    let mut c = ControllerRegistry::default().build(&sc).unwrap();
    let options = RunOptions {
        method: Some(method),
        ..RunOptions::default()
    };
    sim::run(&sc, &mut c, options).unwrap()
}

fn max_dx(a: &Trace, b: &Trace) -> f64 {
    assert_eq!(a.samples.len(), b.samples.len());
    a.samples
        .iter()
        .zip(&b.samples)
        .map(|(p, q)| (p.x - q.x).abs())
        .fold(0.0, f64::max)
}

#[test]
fn halving_the_tolerance_moves_no_position_by_more_than_a_micrometre() {
    for name in REFERENCE {
        let a = run(name, Method::Ros34pw2 { rtol: DEFAULT_RTOL });
        let b = run(
            name,
            Method::Ros34pw2 {
                rtol: DEFAULT_RTOL / 2.0,
            },
        );
        let d = max_dx(&a, &b);
        eprintln!(
            "{name}: rtol {DEFAULT_RTOL:e} vs {:e}: max |dx| = {d:.3e} m; work {:?}",
            DEFAULT_RTOL / 2.0,
            a.stats
        );
        assert!(d <= 1e-6, "{name}: max |dx| = {d:e} m");
    }
}

#[test]
fn an_independent_rk4_integration_agrees_to_well_under_50_micrometres() {
    for name in REFERENCE {
        let a = run(name, Method::Ros34pw2 { rtol: DEFAULT_RTOL });
        let b = run(name, Method::Rk4 { dt: 1e-6 });
        let d = max_dx(&a, &b);
        eprintln!("{name}: ROS34PW2 vs RK4(1 µs): max |dx| = {d:.3e} m");
        assert!(d <= 5e-6, "{name}: max |dx| = {d:e} m");
        // RK4 with a 4× larger step still agrees (it is itself converged).
        if name == "pid_step" {
            let c = run(name, Method::Rk4 { dt: 2e-6 });
            let d2 = max_dx(&b, &c);
            assert!(d2 <= 1e-6, "RK4 1 µs vs 2 µs: {d2:e} m");
        }
    }
}

#[test]
fn a_tight_tolerance_run_of_the_stiff_solver_agrees_to_a_micrometre() {
    for name in REFERENCE {
        let a = run(name, Method::Ros34pw2 { rtol: DEFAULT_RTOL });
        let b = run(name, Method::Ros34pw2 { rtol: 1e-10 });
        let d = max_dx(&a, &b);
        eprintln!(
            "{name}: rtol {DEFAULT_RTOL:e} vs 1e-10: max |dx| = {d:.3e} m; work {:?}",
            b.stats
        );
        assert!(d <= 1e-6, "{name}: max |dx| = {d:e} m");
    }
}

/// The same bound on a slow control card (Ts = 10 ms), where the carriage sticks and breaks
/// away between samples.
#[test]
fn converged_on_a_slow_control_card_too() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/sim/pid_step.toml");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("[initial]", "[plant]\nTs = 0.01\n[initial]");
    let sc = Scenario::from_toml(&text, "slow", Path::new(".")).unwrap();
    let go = |rtol: f64| {
        let mut c = ControllerRegistry::default().build(&sc).unwrap();
        let options = RunOptions {
            method: Some(Method::Ros34pw2 { rtol }),
            ..RunOptions::default()
        };
        sim::run(&sc, &mut c, options).unwrap()
    };
    let (a, b, tight) = (go(DEFAULT_RTOL), go(DEFAULT_RTOL / 2.0), go(1e-10));
    let (d, dt) = (max_dx(&a, &b), max_dx(&a, &tight));
    eprintln!("Ts = 10 ms: halving {d:.3e} m, vs 1e-10 {dt:.3e} m");
    assert!(d <= 1e-6 && dt <= 1e-6, "{d:e} {dt:e}");
}
