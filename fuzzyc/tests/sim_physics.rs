//! Physics evidence: invariants of the plant model and the behaviour of its options.

use fuzzyc::sim::integrate::{Integrator, Method};
use fuzzyc::sim::plant::{self, Plant};
use fuzzyc::sim::{self, ControllerRegistry, PlantParams, RunOptions, Scenario, Thermo, Trace};
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/sim")
}

fn run_file(name: &str) -> Trace {
    let sc = Scenario::load(&examples().join(format!("{name}.toml"))).unwrap();
    run_scenario(&sc)
}

fn run_scenario(sc: &Scenario) -> Trace {
    let mut c = ControllerRegistry::default().build(sc).unwrap();
    sim::run(sc, &mut c, RunOptions::default()).unwrap()
}

fn scenario(text: &str) -> Scenario {
    Scenario::from_toml(text, "test", Path::new(".")).unwrap()
}

#[test]
fn pressures_stay_between_atmosphere_and_supply() {
    for name in ["open_loop", "pid_step", "pid_polytropic", "pid_isothermal"] {
        let tr = run_file(name);
        let p = PlantParams::default();
        for s in &tr.samples {
            for (which, v) in [("p1", s.p1), ("p2", s.p2)] {
                assert!(
                    v >= p.p_atm * (1.0 - 1e-9) && v <= p.p_s * (1.0 + 1e-9),
                    "{name}: {which} = {v} Pa at t = {} s",
                    s.t
                );
            }
        }
    }
}

/// Drives a plant with a varying valve command directly through the integrator and calls
/// `check` at every control period.
fn drive(
    p: &PlantParams,
    y: &mut plant::State,
    periods: usize,
    mut check: impl FnMut(&Plant, &plant::State),
) {
    let plant = Plant::new(p);
    let mut integ = Integrator::new(Method::Ros34pw2 { rtol: 1e-9 }, 1e-5);
    for k in 0..periods {
        let t = k as f64 * p.ts;
        let u = 0.6 * (2.0 * std::f64::consts::PI * 3.0 * t).sin();
        integ.advance(&plant, y, t, t + p.ts, u).unwrap();
        check(&plant, y);
    }
}

#[test]
fn isothermal_chambers_keep_the_ideal_gas_law() {
    let p = PlantParams {
        thermo: Thermo::Isothermal,
        ..PlantParams::default()
    };
    let plant = Plant::new(&p);
    let mut y = plant.initial_state(0.25, 0.0, 4e5, 4e5, 0.0);
    let mut worst: f64 = 0.0;
    drive(&p, &mut y, 800, |plant, y| {
        let [v1, v2] = plant.volumes(y[plant::X]);
        let rt = p.r_gas * p.t_s;
        worst = worst
            .max((y[plant::P1] * v1 / (y[plant::M1] * rt) - 1.0).abs())
            .max((y[plant::P2] * v2 / (y[plant::M2] * rt) - 1.0).abs());
    });
    assert!(worst < 1e-6, "p V / (m R T_s) deviates from 1 by {worst:e}");
    // The valve really moved air and the carriage.
    assert!((y[plant::X] - 0.25).abs() > 1e-3);
}

#[test]
fn closed_valve_without_friction_or_heat_conserves_energy_and_adiabats() {
    let p = PlantParams {
        h_w: 0.0,
        f_s: 0.0,
        f_c: 0.0,
        b_v: 0.0,
        ..PlantParams::default()
    };
    let plant = Plant::new(&p);
    let mut y = plant.initial_state(0.25, 0.0, 5e5, 3e5, 0.0);
    let k = p.k;
    let energy = |y: &plant::State| {
        let [v1, v2] = plant.volumes(y[plant::X]);
        0.5 * p.m * y[plant::V].powi(2) + (y[plant::P1] * v1 + y[plant::P2] * v2) / (k - 1.0)
    };
    let adiabats = |y: &plant::State| {
        let [v1, v2] = plant.volumes(y[plant::X]);
        [y[plant::P1] * v1.powf(k), y[plant::P2] * v2.powf(k)]
    };
    let (e0, a0) = (energy(&y), adiabats(&y));
    let mut integ = Integrator::new(Method::Ros34pw2 { rtol: 1e-9 }, 1e-5);
    let (mut x_min, mut x_max, mut worst_e, mut worst_a) = (1.0f64, 0.0f64, 0.0f64, 0.0f64);
    for step in 0..1000 {
        let t = step as f64 * p.ts;
        integ.advance(&plant, &mut y, t, t + p.ts, 0.0).unwrap();
        x_min = x_min.min(y[plant::X]);
        x_max = x_max.max(y[plant::X]);
        worst_e = worst_e.max((energy(&y) / e0 - 1.0).abs());
        let a = adiabats(&y);
        worst_a = worst_a
            .max((a[0] / a0[0] - 1.0).abs())
            .max((a[1] / a0[1] - 1.0).abs());
    }
    // It oscillated on the air springs, clear of the end stops.
    assert!(
        x_max - x_min > 0.05 && x_min > 0.0 && x_max < p.l,
        "{x_min} … {x_max}"
    );
    assert!(worst_e < 1e-6, "energy drift {worst_e:e}");
    assert!(worst_a < 1e-6, "p V^k drift {worst_a:e}");
}

#[test]
fn the_carriage_stops_at_the_end_stop() {
    let tr = run_file("open_loop");
    let l = PlantParams::default().l;
    let max_x = tr.samples.iter().map(|s| s.x).fold(0.0, f64::max);
    let last = tr.samples.last().unwrap();
    // The stop pushes back: a few tens of µm of penetration under ~300 N, then rest.
    assert!(max_x > l && max_x < l + 2e-4, "max x = {max_x}");
    assert!((last.x - l).abs() < 1e-4 && last.v.abs() < 1e-3, "{last:?}");
    assert!(tr.samples.iter().all(|s| s.x >= 0.25 - 1e-9));

    // And at end 1 when driven the other way.
    let sc = scenario(
        "[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n[controller]\nkind = \"open_loop\"\nu = -0.5\n[run]\nduration = 0.5\n",
    );
    let tr = run_scenario(&sc);
    let min_x = tr.samples.iter().map(|s| s.x).fold(1.0, f64::min);
    let last = tr.samples.last().unwrap();
    assert!(min_x < 0.0 && min_x > -2e-4, "min x = {min_x}");
    assert!(last.x.abs() < 1e-4 && last.v.abs() < 1e-3, "{last:?}");
}

/// The right-hand side against the equations of `docs/drive-model.md` §1–5 written out by hand for one state
/// with the valve open towards chamber 1, both chamber temperatures off `T_s`.
#[test]
fn right_hand_side_is_the_spec_equations() {
    for thermo in [Thermo::Energy, Thermo::Polytropic] {
        let p = PlantParams {
            thermo,
            ..PlantParams::default()
        };
        let plant = Plant::new(&p);
        let (x, v, p1, p2, s) = (0.2, 0.3, 4.5e5, 2.5e5, 0.5);
        let (rg, k, ts) = (p.r_gas, p.k, p.t_s);
        let a = std::f64::consts::PI * p.d * p.d / 4.0;
        let (v1, v2) = (p.v01 + a * x, p.v02 + a * (p.l - x));
        let (t1, t2) = match thermo {
            Thermo::Energy => (280.0, 300.0),
            _ => (ts, ts),
        };
        let mut y = plant.initial_state(x, v, p1, p2, s);
        y[plant::M1] = p1 * v1 / (rg * t1);
        y[plant::M2] = p2 * v2 / (rg * t2);
        let u = 0.7;

        let b_star = (2.0 / (k + 1.0)).powf(k / (k - 1.0));
        let psi = |r: f64| {
            if r <= b_star {
                (k / rg * (2.0 / (k + 1.0)).powf((k + 1.0) / (k - 1.0))).sqrt()
            } else {
                (2.0 * k / (rg * (k - 1.0))).sqrt()
                    * r.powf(1.0 / k)
                    * (1.0 - r.powf((k - 1.0) / k)).sqrt()
            }
        };
        let se = (s - p.dz) / (1.0 - p.dz);
        let area = p.k_conn * p.a_valve * se;
        let q_p1 = area * p.p_s / ts.sqrt() * psi(p1 / p.p_s); // supply → 1
        let q_2r = area * p2 / t2.sqrt() * psi(p.p_atm / p2); // 2 → exhaust
        let (dp1, dp2) = match thermo {
            Thermo::Energy => {
                let q = |vol: f64, t: f64| {
                    p.h_w * (2.0 * a + std::f64::consts::PI * p.d * vol / a) * (ts - t)
                };
                (
                    k * rg / v1 * q_p1 * ts - k * p1 / v1 * a * v + (k - 1.0) / v1 * q(v1, t1),
                    -k * rg / v2 * q_2r * t2 + k * p2 / v2 * a * v + (k - 1.0) / v2 * q(v2, t2),
                )
            }
            _ => (
                rg * ts / v1 * p.alpha_in * q_p1 - p.alpha_v * p1 / v1 * a * v,
                -rg * ts / v2 * p.alpha_out * q_2r + p.alpha_v * p2 / v2 * a * v,
            ),
        };
        let g = p.f_c + (p.f_s - p.f_c) * (-(v / p.v_s).powi(2)).exp();
        let ff = g * (v / p.v_eps).tanh() + p.b_v * v;
        let expected = [
            (plant::X, v),
            (plant::V, (a * (p1 - p2) - ff) / p.m),
            (plant::P1, dp1),
            (plant::P2, dp2),
            (plant::S, (u - s) / p.tau_v),
            (plant::M1, q_p1),
            (plant::M2, -q_2r),
            (plant::Z, 0.0),
            (plant::MSUP, q_p1),
        ];
        let dy = plant.rhs(&y, u);
        for (i, e) in expected {
            assert!(
                (dy[i] - e).abs() <= 1e-12 * e.abs().max(1e-300),
                "{thermo:?}: component {i}: {} vs {e}",
                dy[i]
            );
        }
    }
}

#[test]
fn lugre_friction_and_end_stops_are_the_spec_equations() {
    let p = PlantParams {
        friction: fuzzyc::sim::Friction::Lugre,
        ..PlantParams::default()
    };
    let plant = Plant::new(&p);
    let a = plant.area;
    for (x, v, z) in [
        (0.2, 0.05, 1e-4),
        (0.2, -0.02, -5e-5),
        (-1e-5, -0.1, 0.0),
        (p.l + 2e-5, 0.05, 1e-4),
    ] {
        let mut y = plant.initial_state(x, v, 3e5, 3e5, 0.0);
        y[plant::Z] = z;
        let dy = plant.rhs(&y, 0.0);
        let g = p.f_c + (p.f_s - p.f_c) * (-(v / p.v_s).powi(2)).exp();
        let dz = v - p.sigma0 * v.abs() * z / g;
        let ff = p.sigma0 * z + p.sigma1 * dz + p.b_v * v;
        let stop = if x < 0.0 {
            (-p.k_stop * x - p.c_stop * v).max(0.0)
        } else if x > p.l {
            (-p.k_stop * (x - p.l) - p.c_stop * v).min(0.0)
        } else {
            0.0
        };
        let dv = (a * (y[plant::P1] - y[plant::P2]) - ff + stop) / p.m;
        assert!((dy[plant::Z] - dz).abs() <= 1e-12 * dz.abs(), "{x} {v} {z}");
        assert!(
            (dy[plant::V] - dv).abs() <= 1e-9 * dv.abs().max(1.0),
            "{x} {v} {z}: {} vs {dv}",
            dy[plant::V]
        );
    }
}
