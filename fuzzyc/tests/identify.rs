//! `fuzzyc identify`: each stage on recordings with a known truth — made here by `fuzzyc sim`
//! (standstill, response) and by small charge and force-stand simulations on the simulator's
//! own flow law and friction map — the whole identification on the recordings of an
//! independent model of the same physics (`scripts/stand_sim.py`, committed under
//! `tests/fixtures/identify_independent/`) against the tolerances, bad input through
//! the command, and a snapshot of the example's report.

use fuzzyc::identify::{self, Problem, charge, friction, noise, response, stand};
use fuzzyc::sim::{self, ControllerRegistry, PlantParams, RunOptions, Scenario};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn rec(text: &str, required: &[&str], optional: &[&str]) -> stand::Recording {
    stand::parse_recording(text, "test.csv", required, optional, 10).expect("a recording")
}

fn csv(header: &str, rows: impl Iterator<Item = Vec<f64>>) -> String {
    let mut s = format!("{header}\n");
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

fn run_open_loop(plant: &str, x0: f64, steps: &str, duration: f64) -> sim::Trace {
    let text = format!(
        "[plant]\n{plant}\n[initial]\nx = {x0}\n[controller]\nkind = \"open_loop\"\n\
         steps = {steps}\n[run]\nduration = {duration}\n"
    );
    let scenario = Scenario::from_toml(&text, "test", Path::new(".")).expect("scenario");
    let mut c = ControllerRegistry::default()
        .build(&scenario)
        .expect("controller");
    sim::run(&scenario, &mut c, RunOptions::default()).expect("run")
}

#[test]
fn noise_from_a_standstill_made_by_fuzzyc_sim() {
    let tr = run_open_loop(
        "noise_sd = 0.5e-3\nn_avg = 1\nseed = 3",
        0.2,
        "[[0.0, 0.0]]",
        2.0,
    );
    let text = csv("t,x_meas", tr.samples.iter().map(|s| vec![s.t, s.x_meas]));
    let n = noise::identify(&rec(&text, &["t", "x_meas"], &[])).expect("noise");
    assert!((n.noise_sd / 0.5e-3 - 1.0).abs() < 0.05, "{n:?}");
    assert!(n.resolution.is_none());
    // A quantised potentiometer shows its step.
    let tr = run_open_loop(
        "noise_sd = 0.5e-3\nn_avg = 1\nseed = 3\npot_resolution = 0.25e-3",
        0.2,
        "[[0.0, 0.0]]",
        2.0,
    );
    let text = csv("t,x_meas", tr.samples.iter().map(|s| vec![s.t, s.x_meas]));
    let n = noise::identify(&rec(&text, &["t", "x_meas"], &[])).expect("noise");
    let q = n.resolution.expect("a quantisation step");
    assert!((q / 0.25e-3 - 1.0).abs() < 1e-6, "{q}");
}

/// A chamber of volume `v0` charged from `p_s` through an orifice of the simulator's flow
/// law, energy equation with wall heat transfer; flow meter 1 % and pressure 0.5 kPa noise.
fn charge_recording(v0: f64, duration: f64, seed: u64) -> String {
    let p = PlantParams::default();
    let law = sim::flow::FlowLaw::new(&p);
    let a = 2e-7;
    let (hw, wall) = (30.0, 0.02);
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
    let unit = Normal::new(0.0, 1.0).expect("normal");
    let (mut pr, mut m) = (p.p_atm, p.p_atm * v0 / (p.r_gas * p.t_s));
    let dt = 1e-4;
    let mut rows = Vec::new();
    let deriv = |pr: f64, m: f64, open: bool| {
        let temp = pr * v0 / (m * p.r_gas);
        let q = if open {
            law.mass_flow(a, p.p_s, p.t_s, pr, temp)
        } else {
            0.0
        };
        let heat = hw * wall * (p.t_s - temp);
        ((p.k * p.r_gas * p.t_s * q + (p.k - 1.0) * heat) / v0, q)
    };
    let steps = (duration / dt).round() as usize;
    for i in 0..=steps {
        let t = i as f64 * dt;
        let open = t >= 0.1;
        let (dp, q) = deriv(pr, m, open);
        if i % 10 == 0 {
            let slpm = q / p.rho0 * 60_000.0;
            rows.push(vec![
                t,
                slpm * (1.0 + 0.01 * unit.sample(&mut rng)),
                pr + 500.0 * unit.sample(&mut rng),
            ]);
        }
        let (k2p, k2m) = deriv(pr + 0.5 * dt * dp, m + 0.5 * dt * q, open);
        let (k3p, k3m) = deriv(pr + 0.5 * dt * k2p, m + 0.5 * dt * k2m, open);
        let (k4p, k4m) = deriv(pr + dt * k3p, m + dt * k3m, open);
        pr += dt / 6.0 * (dp + 2.0 * k2p + 2.0 * k3p + k4p);
        m += dt / 6.0 * (q + 2.0 * k2m + 2.0 * k3m + k4m);
    }
    csv("t,q,p", rows.into_iter())
}

#[test]
fn dead_volumes_from_charge_tests() {
    let p = PlantParams::default();
    for v0 in [0.6e-5, 1e-5, 4e-5] {
        let text = charge_recording(v0, 5.0, 7);
        let r = rec(&text, &["t", "q", "p"], &[]);
        let c = charge::identify(&r, 1, p.rho0, p.r_gas, p.t_s, p.p_atm).expect("charge");
        assert!((c.v0 / v0 - 1.0).abs() < 0.01, "V0 {} for {v0}", c.v0);
        // Eq. (2) as the tool reads it takes the standard volume at p_atm: 1.6 % high.
        let ratio = c.v0_eq2 / c.v0;
        assert!(
            (ratio - p.p_atm / (p.rho0 * p.r_gas * p.t_s)).abs() < 1e-9,
            "{ratio}"
        );
    }
}

#[test]
fn a_charge_that_never_settles_is_an_error_at_its_tail() {
    let p = PlantParams::default();
    let text = charge_recording(4e-5, 0.4, 7);
    let r = rec(&text, &["t", "q", "p"], &[]);
    let e = charge::identify(&r, 1, p.rho0, p.r_gas, p.t_s, p.p_atm).expect_err("unsettled");
    assert!(e.message.contains("never settles"), "{e}");
    assert_eq!(e.column, Some(1 + "t,".len()), "{e}");
    assert!(e.line.expect("a line") > 30, "{e}");
}

/// The force stand with a rigid coupling: `f = m a + F_f(v)` of the simulator's tanh map,
/// 0.2 N noise; the motor ramps slowly through the Stribeck region, then steps through
/// speeds, in both directions.
fn friction_recording(p: &PlantParams, seed: u64) -> String {
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.2).expect("normal");
    let dt = 1e-3;
    // (duration, v at start, v at end) per direction.
    let seg: [(f64, f64, f64); 9] = [
        (0.2, 0.0, 0.0),
        (1.0, 0.0, 0.04),
        (0.3, 0.04, 0.04),
        (0.03, 0.04, 0.1),
        (0.3, 0.1, 0.1),
        (0.05, 0.1, 0.2),
        (0.3, 0.2, 0.2),
        (0.1, 0.2, 0.0),
        (0.2, 0.0, 0.0),
    ];
    let mut rows = Vec::new();
    let mut t = 0.0;
    let mut x = 0.1;
    for dir in [1.0, -1.0] {
        for (d, va, vb) in seg {
            let n = (d / dt).round() as usize;
            for j in 0..n {
                let s = j as f64 / n as f64;
                let v = dir * (va + (vb - va) * s);
                let a = dir * (vb - va) / d;
                let f = p.m * a + sim::friction::friction(p, v, 0.0).force;
                rows.push(vec![t, x, v, f + noise.sample(&mut rng)]);
                x += v * dt;
                t += dt;
            }
        }
    }
    csv("t,x,v,f", rows.into_iter())
}

#[test]
fn friction_and_mass_from_the_force_stand() {
    let truth = PlantParams {
        m: 2.2,
        f_s: 24.0,
        f_c: 15.0,
        v_s: 0.012,
        b_v: 35.0,
        ..PlantParams::default()
    };
    let r = rec(&friction_recording(&truth, 5), &["t", "v", "f"], &["x"]);
    let f = friction::identify(&r).expect("friction");
    let [m, f_s, f_c, v_s, b_v] = f.values;
    assert!((m / truth.m - 1.0).abs() < 0.05, "m {m}");
    assert!((f_s / truth.f_s - 1.0).abs() < 0.05, "F_s {f_s}");
    assert!((f_c / truth.f_c - 1.0).abs() < 0.05, "F_c {f_c}");
    assert!((v_s / truth.v_s - 1.0).abs() < 0.2, "v_s {v_s}");
    assert!((b_v / truth.b_v - 1.0).abs() < 0.1, "b_v {b_v}");
    let peak = f.breakaway_n[0].expect("a breakaway in +x");
    assert!((peak / truth.f_s - 1.0).abs() < 0.05, "{peak}");
    // One direction only is refused.
    let one_way: String = friction_recording(&truth, 5)
        .lines()
        .take(2500)
        .collect::<Vec<_>>()
        .join("\n");
    let e = friction::identify(&rec(&one_way, &["t", "v", "f"], &[])).expect_err("one way");
    assert!(e.message.contains("both directions"), "{e}");
}

#[test]
fn valve_from_an_open_loop_run_made_by_fuzzyc_sim() {
    // The nominal drive with another valve; 4 s of the plan's kind of commands.
    let truth = "k_conn = 0.48\ndz = 0.03\ntau_v = 2.5e-3\nnoise_sd = 0.5e-3\nn_avg = 1";
    let steps = "[[0.0, -0.5], [0.4, 0.25], [0.7, 0.0], [0.85, -0.25], [1.2, 0.0], \
                 [1.35, 0.08], [2.0, 0.0], [2.15, -0.08], [2.9, 0.0], [3.05, 0.05], \
                 [3.6, -0.05]]";
    let tr = run_open_loop(truth, 0.2, steps, 4.0);
    let text = csv(
        "t,u,x_meas,p1,p2",
        tr.samples
            .iter()
            .map(|s| vec![s.t, s.u, s.x_meas, s.p1, s.p2]),
    );
    let r = rec(&text, &["t", "u", "x_meas"], &["p1", "p2"]);
    let run = response::Run::from_recording(&r).expect("run");
    let base = PlantParams {
        noise_sd: 0.5e-3,
        ..PlantParams::default()
    };
    let fit = response::identify(&base, std::slice::from_ref(&run), 0.5e-3, &|_| {}).expect("fit");
    let get = |k: &str| fit.values[fit.keys.iter().position(|x| *x == k).expect("key")];
    assert!((get("k_conn") / 0.48 - 1.0).abs() < 0.10, "{fit:?}");
    assert!((get("dz") - 0.03).abs() < 0.005, "{fit:?}");
    assert!(fit.rms_x_m[0] < 1e-3, "{fit:?}");
    // The same run read with the ISO 6358 law: its critical ratio comes out near the
    // nozzle's 0.528, and the dead zone is the same.
    let iso = PlantParams {
        flow_model: sim::FlowModel::Iso6358,
        ..base
    };
    let fit = response::identify(&iso, std::slice::from_ref(&run), 0.5e-3, &|_| {}).expect("fit");
    let get = |k: &str| fit.values[fit.keys.iter().position(|x| *x == k).expect("key")];
    assert!((get("dz") - 0.03).abs() < 0.005, "{fit:?}");
    assert!((get("b_iso") - 0.528).abs() < 0.08, "{fit:?}");
    assert!(fit.rms_x_m[0] < 1.5e-3, "{fit:?}");
}

#[test]
fn the_plan_fits_any_size_and_stays_within_20_s() {
    let nominal = fuzzyc::drive::model::DriveModel::nominal().params().clone();
    for (d, l) in [(0.018, 0.25), (0.025, 0.5), (0.04, 1.0)] {
        let text = format!("[drive]\nD = {d}\nL = {l}\np_s = 7e5\nTs = 1e-3\n");
        let s = stand::Stand::parse(&text, "stand.toml", Path::new(".")).expect("stand");
        let plan = response::plan(&s.drive, &nominal);
        let last = plan.last().expect("a plan").0;
        assert!(last <= response::PLAN_MAX_S, "{last}");
        assert!(plan.iter().all(|(_, u)| (-1.0..=1.0).contains(u)));
        // Every level of both signs is in it.
        for u in [0.3, -0.3, 0.055, -0.055] {
            assert!(plan.iter().any(|(_, v)| *v == u), "{u} for D {d} L {l}");
        }
    }
}

/// The truth the independent stand simulation wrote.
fn truth(dir: &Path) -> toml::Table {
    std::fs::read_to_string(dir.join("truth.toml"))
        .expect("truth")
        .parse()
        .expect("TOML")
}

#[test]
fn independent_recordings_meet_the_tolerances() {
    let dir = root().join("tests/fixtures/identify_independent");
    let id = identify::identify_file(&dir.join("stand.toml"), &|_| {}).expect("identified");
    let t = truth(&dir);
    let want = |k: &str| t[k].as_float().expect("a number");
    let p = &id.model;
    let rel = [
        ("V01", p.v01, 0.05),
        ("V02", p.v02, 0.05),
        ("F_s", p.f_s, 0.10),
        ("F_c", p.f_c, 0.10),
        ("b_v", p.b_v, 0.20),
        ("m", p.m, 0.05),
        ("k_conn", p.k_conn, 0.10),
        ("noise_sd", p.noise_sd, 0.10),
    ];
    for (k, got, tol) in rel {
        let err = got / want(k) - 1.0;
        assert!(
            err.abs() <= tol,
            "{k}: {got} against {} ({err:+.3})",
            want(k)
        );
    }
    assert!((p.dz - want("dz")).abs() <= 0.005, "dz {}", p.dz);
    // The response fit reaches the noise floor (the replay within 1.2 × the sensor's noise;
    // a fit that stops in the area–dead-zone valley's local minimum leaves several times
    // that), and with it the lag the issue sets no tolerance for (within 8 %).
    let fit = id.response.as_ref().expect("a response fit");
    let noise = want("noise_sd");
    for rms in &fit.rms_x_m {
        assert!(
            *rms < 1.2 * noise,
            "response residual {rms} m, noise {noise} m"
        );
    }
    let tau_err = p.tau_v / want("tau_v") - 1.0;
    assert!(tau_err.abs() <= 0.08, "tau_v {} ({tau_err:+.3})", p.tau_v);
    // The model file is what the controller reads.
    let text = identify::report::model_toml(&id).expect("model");
    assert!(text.contains("V01 = ") && text.contains("identified from charge1.csv"));
}

fn fuzzyc(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("fuzzyc runs")
}

/// `fuzzyc identify` on the stand file of [`stand_dir`], writing the model and the report.
const IDENTIFY: [&str; 6] = [
    "identify",
    "stand.toml",
    "-o",
    "model.toml",
    "--json",
    "r.json",
];

/// A temporary folder with `stand` as `stand.toml` and the named recordings beside it.
fn stand_dir(stand: &str, files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("dir");
    std::fs::write(dir.path().join("stand.toml"), stand).expect("write");
    for (name, text) in files {
        std::fs::write(dir.path().join(name), text).expect("write");
    }
    dir
}

/// A stand file in a temporary folder with the given recordings; the identification is run
/// and must fail with `expect` in its message, at `place`, writing nothing.
fn refused(stand: &str, files: &[(&str, &str)], expect: &str, place: &str) {
    let dir = stand_dir(stand, files);
    let out = fuzzyc(&IDENTIFY, dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains(expect), "{err}");
    assert!(err.contains(place), "expected {place} in {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.path().join("model.toml").exists());
    assert!(!dir.path().join("r.json").exists());
}

const DRIVE: &str = "[drive]\nD = 0.025\nL = 0.5\np_s = 7.013e5\nTs = 1e-3\n";

fn standstill_text(rows: usize) -> String {
    (0..rows)
        .map(|k| {
            format!(
                "{},{}\n",
                k as f64 * 1e-3,
                0.1 + 1e-4 * ((k * 7919) % 13) as f64
            )
        })
        .fold("t,x_meas\n".to_owned(), |a, b| a + &b)
}

#[test]
fn bad_input_is_an_error_naming_file_line_and_column() {
    // A recording the stand file names but that does not exist: the stand file's line.
    refused(
        &format!("{DRIVE}[recordings]\nstandstill = \"gone.csv\"\n"),
        &[],
        "no such file",
        "stand.toml:7:14",
    );
    // An unknown key in the stand file.
    refused(
        &format!("{DRIVE}bore = 3\n"),
        &[],
        "unknown field `bore`",
        "stand.toml:6:1",
    );
    // Too few samples.
    refused(
        &format!("{DRIVE}[recordings]\nstandstill = \"s.csv\"\n"),
        &[("s.csv", &standstill_text(5))],
        "too few",
        "s.csv:6:1",
    );
    // Time that goes back.
    let mut text = standstill_text(40);
    text = text.replacen("0.01,", "0.001,", 1);
    refused(
        &format!("{DRIVE}[recordings]\nstandstill = \"s.csv\"\n"),
        &[("s.csv", &text)],
        "time must increase",
        "s.csv:12:1",
    );
    // A NaN cell.
    let text = standstill_text(40).replacen("0.1003", "NaN", 1);
    refused(
        &format!("{DRIVE}[recordings]\nstandstill = \"s.csv\"\n"),
        &[("s.csv", &text)],
        "`x_meas` = `NaN`: not a finite number",
        "s.csv:",
    );
    // Positions in millimetres: refused at the first reading off the stroke, not fitted.
    let text = standstill_text(40)
        .lines()
        .map(|l| match l.split_once(',') {
            Some((t, x)) if t != "t" => format!("{t},{}\n", x.parse::<f64>().unwrap() * 1e3),
            _ => format!("{l}\n"),
        })
        .collect::<String>();
    refused(
        &format!("{DRIVE}[recordings]\nstandstill = \"s.csv\"\n"),
        &[("s.csv", &text)],
        "off the stroke of the stand file (0 to 0.5 m); positions are in metres",
        "s.csv:2:3",
    );
    // A missing column.
    refused(
        &format!("{DRIVE}[recordings]\nfriction = \"f.csv\"\n"),
        &[("f.csv", "t,x,v\n0,0,0\n")],
        "no `f` column",
        "f.csv:1:1",
    );
    // A charge test that never settles.
    refused(
        &format!("{DRIVE}[recordings]\ncharge_1 = \"c.csv\"\n"),
        &[("c.csv", &charge_recording(4e-5, 0.4, 1))],
        "never settles",
        "c.csv:",
    );
}

/// `fuzzyc identify stand.toml -o model.toml --json r.json` and `extra` in `dir`, which must
/// succeed: its stderr (the warnings) and the JSON report.
fn identify_with_report(dir: &Path, extra: &[&str]) -> (String, serde_json::Value) {
    let mut args = IDENTIFY.to_vec();
    args.extend_from_slice(extra);
    let out = fuzzyc(&args, dir);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    let text = std::fs::read_to_string(dir.join("r.json")).expect("json");
    (err, serde_json::from_str(&text).expect("JSON"))
}

#[test]
fn a_missing_recording_leaves_its_keys_nominal_with_a_warning() {
    let dir = stand_dir(
        &format!("{DRIVE}[recordings]\nstandstill = \"s.csv\"\n"),
        &[("s.csv", &standstill_text(200))],
    );
    let (err, report) = identify_with_report(dir.path(), &["--svg", "f.svg"]);
    assert_eq!(report["values"]["F_s"]["source"], "nominal", "{report}");
    assert_eq!(
        report["values"]["noise_sd"]["source"], "identified",
        "{report}"
    );
    let svg = std::fs::read_to_string(dir.path().join("f.svg")).expect("svg");
    // No recording with a prediction to draw: an empty, valid figure.
    assert!(
        svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
        "{svg}"
    );
    assert!(
        err.contains("no `friction` recording") && err.contains("stay nominal"),
        "{err}"
    );
    let model = std::fs::read_to_string(dir.path().join("model.toml")).expect("model");
    assert!(
        model.contains("F_s = 20.0  # N, nominal (not identified)"),
        "{model}"
    );
    assert!(model.contains("identified from s.csv"), "{model}");
    // The controller reads it.
    let scenario =
        "[controller]\nkind = \"hybrid\"\nmodel = \"model.toml\"\n[run]\nduration = 0.01\n";
    std::fs::write(dir.path().join("s.toml"), scenario).expect("write");
    let out = fuzzyc(&["sim", "s.toml"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The plan is written too.
    let out = fuzzyc(
        &["identify", "plan", "stand.toml", "-o", "plan.csv"],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan = std::fs::read_to_string(dir.path().join("plan.csv")).expect("plan");
    assert!(plan.starts_with("t,u\n0.0,-0.5\n"), "{}", &plan[..40]);
}

#[test]
fn a_recording_that_determines_nothing_leaves_its_keys_nominal_with_a_warning() {
    // A response run with the valve closed throughout: the carriage rests, so no valve key
    // changes the replay and the fit's standard errors are infinite.
    let rows = (0..2000).map(|k| {
        format!(
            "{},0.0,{}\n",
            k as f64 * 1e-3,
            0.25 + 1e-4 * ((k * 7919) % 13) as f64
        )
    });
    let text = rows.fold("t,u,x_meas\n".to_owned(), |a, b| a + &b);
    let dir = stand_dir(
        &format!("{DRIVE}[recordings]\nresponse = [\"r.csv\"]\n"),
        &[("r.csv", &text)],
    );
    let (err, report) = identify_with_report(dir.path(), &[]);
    assert_eq!(report["values"]["k_conn"]["source"], "nominal", "{report}");
    assert_eq!(
        report["response"]["undetermined"],
        serde_json::json!(["k_conn", "dz", "tau_v"]),
        "{report}"
    );
    assert!(
        err.contains("r.csv: the recording does not determine `k_conn`, `dz`, `tau_v`"),
        "{err}"
    );
    let model = std::fs::read_to_string(dir.path().join("model.toml")).expect("model");
    assert!(model.contains("k_conn = 0.6  # –, nominal"), "{model}");
    assert!(model.contains("dz = 0.04  # –, nominal"), "{model}");
    assert!(!model.contains("∞"), "{model}");
}

/// The report with its numbers to 3 significant digits (the snapshot's tolerance for
/// floating-point differences between machines) and the run time left out.
fn rounded(v: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Number(n) => {
            let x = n.as_f64().unwrap_or(0.0);
            if x == 0.0 || n.is_i64() || n.is_u64() {
                Value::Number(n)
            } else {
                let s = format!("{x:.2e}");
                serde_json::json!(s.parse::<f64>().unwrap_or(x))
            }
        }
        Value::Array(a) => Value::Array(a.into_iter().map(rounded).collect()),
        Value::Object(o) => Value::Object(
            o.into_iter()
                .filter(|(k, _)| k != "elapsed_s")
                .map(|(k, v)| (k, rounded(v)))
                .collect(),
        ),
        other => other,
    }
}

#[test]
fn the_example_report() {
    let dir = root().join("examples/identify");
    let id = identify::identify_file(&dir.join("stand.toml"), &|_| {}).expect("identified");
    let mut json = identify::report::json(&id, None);
    json["stand"] = serde_json::json!("examples/identify/stand.toml");
    insta::assert_json_snapshot!("identify_example_report", rounded(json));
    // The figure has a panel for each recording with a prediction.
    let svg = identify::plot::svg(&id).expect("svg");
    for title in [
        "charge test, chamber 1",
        "charge test, chamber 2",
        "force stand",
        "response (",
    ] {
        assert!(svg.contains(title), "no panel `{title}`");
    }
    // The shipped model is what identification writes.
    let shipped = std::fs::read_to_string(dir.join("model.toml")).expect("model.toml");
    let written = identify::report::model_toml(&id).expect("model");
    let body = |s: &str| {
        s.lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(body(&shipped), body(&written));
}

#[test]
fn problems_render_as_file_line_column() {
    let p = Problem::at("a.csv", 3, 7, "bad");
    assert_eq!(p.to_string(), "a.csv:3:7: bad");
    assert_eq!(Problem::file("a.csv", "bad").to_string(), "a.csv: bad");
}

/// The closed loop of docs/identify.md (*The example*): the hybrid designed from the shipped
/// identified model (`examples/identify/closed_loop.toml`, its `[controller] model`), on the
/// example's drive, 28 moves (from 50, 500 and 950 mm to 100–900 mm, both backends) against
/// the bar. Measured with the model fitted on growing horizons: 13 of 14 in f64 and 14 of 14
/// in fixed point (27 of 28; the miss is f64 50 → 500 mm, 0.505 mm overshoot). A change that
/// loses a move fails here.
#[test]
fn the_identified_model_meets_the_bar_on_the_examples_moves() {
    use rayon::prelude::*;
    let dir = root().join("examples/identify");
    let text = std::fs::read_to_string(dir.join("closed_loop.toml")).unwrap();
    let base: toml::Table = text.parse().unwrap();
    let mut jobs = Vec::new();
    for backend in ["f64", "fixed"] {
        for x0 in [0.05, 0.5, 0.95] {
            for x_ref in [0.1, 0.3, 0.5, 0.7, 0.9] {
                if x0 != x_ref {
                    jobs.push((backend, x0, x_ref));
                }
            }
        }
    }
    let runs: Vec<(&str, String, bool)> = jobs
        .par_iter()
        .map(|&(backend, x0, x_ref)| {
            let mut t = base.clone();
            let set = |t: &mut toml::Table, section: &str, key: &str, v: toml::Value| {
                t.get_mut(section)
                    .and_then(toml::Value::as_table_mut)
                    .unwrap()
                    .insert(key.into(), v);
            };
            set(&mut t, "controller", "backend", backend.into());
            set(&mut t, "initial", "x", x0.into());
            set(&mut t, "reference", "x_ref", x_ref.into());
            let name = format!("{backend} {x0} -> {x_ref}");
            let s = Scenario::from_table(t, &name, &dir).unwrap();
            let mut c = fuzzyc::drive::registry().build(&s).unwrap();
            let m = sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap());
            let verdict = sim::bar(&m, x_ref - x0, s.plant.m);
            (backend, name, verdict.meets())
        })
        .collect();
    for (backend, want) in [("f64", 13), ("fixed", 14)] {
        let of: Vec<_> = runs.iter().filter(|r| r.0 == backend).collect();
        let met = of.iter().filter(|r| r.2).count();
        let missed: Vec<&str> = of.iter().filter(|r| !r.2).map(|r| r.1.as_str()).collect();
        assert!(
            met >= want,
            "{backend}: {met} of {} meet the bar (measured {want}); missed {missed:?}",
            of.len()
        );
    }
}
