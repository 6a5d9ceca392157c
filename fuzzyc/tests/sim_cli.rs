//! `fuzzyc sim` end to end: outputs, several scenarios, bad input (exit 1, clear message,
//! no output file left behind), silence when piped.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fuzzyc(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/sim")
        .join(name)
        .display()
        .to_string()
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

const SHORT: &str =
    "[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n[reference]\nx_ref = 0.3\n[run]\nduration = 0.05\n";

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn writes_csv_json_and_svg() {
    let d = tmp();
    let sc = write(d.path(), "short.toml", SHORT);
    let out = fuzzyc(
        &[
            "sim",
            sc.to_str().unwrap(),
            "--csv",
            "t.csv",
            "--json",
            "m.json",
            "--svg",
            "f.svg",
        ],
        d.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Piped: no progress bar, nothing on stdout when --json is given.
    assert!(out.stderr.is_empty() && out.stdout.is_empty());

    let csv = std::fs::read_to_string(d.path().join("t.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,x_ref,x,x_meas,v,p1,p2,spool,u"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 51);
    for (k, r) in rows.iter().enumerate() {
        assert!((r[0] - k as f64 * 1e-3).abs() < 1e-12 && r.iter().all(|v| v.is_finite()));
    }
    assert_eq!(&rows[0][1..], &[0.3, 0.1, 0.1, 0.0, 4e5, 4e5, 0.0, 1.0]);

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("m.json")).unwrap()).unwrap();
    for key in [
        "scenario",
        "rise_time_s",
        "settling_time_s",
        "overshoot_m",
        "steady_state_error_m",
        "max_tail_error_m",
        "iae",
        "peak_speed_mps",
        "air_mass_kg",
        "valve_reversals",
        "hold_open_fraction",
        "hold_peak_u",
        "stray_stop_periods",
    ] {
        assert!(json.get(key).is_some(), "{key} missing in {json}");
    }
    assert_eq!(json["scenario"], "short");
    assert!(json["settling_time_s"]["2mm"].is_null());

    let svg = std::fs::read_to_string(d.path().join("f.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Chamber pressures"));
}

#[test]
fn several_scenarios_are_overlaid_and_labelled() {
    let d = tmp();
    let out = fuzzyc(
        &[
            "sim",
            &example("pid_step.toml"),
            &example("pid_isothermal.toml"),
            "--csv",
            "all.csv",
            "--svg",
            "all.svg",
        ],
        d.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Metrics on stdout: an array, one object per scenario.
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let labels: Vec<_> = json
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["scenario"].clone())
        .collect();
    assert_eq!(labels, ["pid_step", "pid_isothermal"]);
    let csv = std::fs::read_to_string(d.path().join("all.csv")).unwrap();
    assert!(csv.starts_with("scenario,t,x_ref,x,x_meas,v,p1,p2,spool,u\npid_step,0,"));
    assert_eq!(csv.lines().count(), 1 + 2 * 2001);
    let svg = std::fs::read_to_string(d.path().join("all.svg")).unwrap();
    for legend in [
        "pid_step x",
        "pid_isothermal x",
        "pid_step p1",
        "pid_isothermal p2",
    ] {
        assert!(svg.contains(legend), "legend {legend}");
    }
}

#[test]
fn bad_input_exits_1_and_leaves_no_file() {
    let d = tmp();
    let good = write(d.path(), "good.toml", SHORT);
    let cases = [
        ("missing.toml", None, "cannot read"),
        (
            "syntax.toml",
            Some("[plant]\nm = = 2\n"),
            "syntax.toml:2:5: ",
        ),
        (
            "unknown.toml",
            Some(&*SHORT.replace("[run]", "[run]\nspeed = 2")),
            "unknown field `speed`",
        ),
        (
            "heavy.toml",
            Some(&*SHORT.replace("[initial]", "[plant]\nm = -1\n[initial]")),
            "heavy.toml:2:5: plant.m = -1: must lie in [0.001, 10000]",
        ),
        (
            "kind.toml",
            Some(&*SHORT.replace("[initial]", "[controller]\nkind = \"bang_bang\"\n[initial]")),
            "unknown controller kind",
        ),
    ];
    for (name, text, expected) in cases {
        let path = match text {
            Some(t) => write(d.path(), name, t),
            None => d.path().join(name),
        };
        let out = fuzzyc(
            &[
                "sim",
                good.to_str().unwrap(),
                path.to_str().unwrap(),
                "--csv",
                "o.csv",
                "--json",
                "o.json",
                "--svg",
                "o.svg",
            ],
            d.path(),
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(name) && err.contains(expected),
            "{name}: {err}"
        );
        assert_eq!(err.matches(name).count(), 1, "the file named once: {err}");
        for f in ["o.csv", "o.json", "o.svg"] {
            assert!(!d.path().join(f).exists(), "{name}: {f} written");
        }
    }
    // Exactly the three files were asked for; no temporary file is left either.
    let left: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        left.iter().all(|n| n.to_string_lossy().ends_with(".toml")),
        "{left:?}"
    );
}

#[test]
fn usage_errors_exit_2() {
    let d = tmp();
    assert_eq!(fuzzyc(&["sim"], d.path()).status.code(), Some(2));
}

#[test]
fn an_unwritable_output_leaves_no_other_output() {
    let d = tmp();
    let sc = write(d.path(), "short.toml", SHORT);
    let out = fuzzyc(
        &[
            "sim",
            sc.to_str().unwrap(),
            "--csv",
            "t.csv",
            "--svg",
            "no/such/dir/f.svg",
        ],
        d.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write `no/such/dir/f.svg`"), "{err}");
    assert!(!d.path().join("t.csv").exists());
    let left: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
}

#[cfg(unix)]
#[test]
fn outputs_are_readable_files() {
    use std::os::unix::fs::PermissionsExt;
    let d = tmp();
    let sc = write(d.path(), "short.toml", SHORT);
    let out = fuzzyc(&["sim", sc.to_str().unwrap(), "--json", "m.json"], d.path());
    assert!(out.status.success());
    let mode = std::fs::metadata(d.path().join("m.json"))
        .unwrap()
        .permissions()
        .mode();
    assert_eq!(mode & 0o777, 0o644);
}

/// A valid but implausible control period runs, with a warning at its key.
#[test]
fn a_control_period_far_from_the_design_is_a_warning() {
    let d = tmp();
    let sc = write(
        d.path(),
        "slow.toml",
        &SHORT.replace("[initial]", "[plant]\nTs = 1\n[initial]"),
    );
    let out = fuzzyc(&["sim", sc.to_str().unwrap()], d.path());
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with(&format!(
            "warning: {}:2:6: plant.Ts = 1: 1000 times the 0.001 s control period",
            sc.display()
        )),
        "{err}"
    );
    let sc = write(d.path(), "fine.toml", SHORT);
    let out = fuzzyc(&["sim", sc.to_str().unwrap()], d.path());
    assert!(out.status.success() && out.stderr.is_empty());
}
