//! The controller's model of the drive is its own input, never the simulated plant:
//! `fuzzyc firmware` on scenarios that differ only in `[plant]` physics prints the same
//! constants, the model (`[controller] model = FILE` or `[controller.model]`) changes them, and
//! a bad model is an error naming its file and key, with nothing written.

use fuzzyc::drive::model::DriveModel;
use fuzzyc::sim::PlantParams;
use std::path::Path;
use std::process::Command;

const SCENARIO: &str = r#"
[plant]
noise_sd = 0.5e-3
n_avg = 8
[initial]
x = 0.1
p1 = 4e5
p2 = 4e5
[controller]
kind = "hybrid"
[reference]
x_ref = 0.2
[run]
duration = 0.02
"#;

fn fuzzyc(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// `fuzzyc firmware` of `scenario`, written into `dir`.
fn constants(dir: &Path, scenario: &str) -> String {
    std::fs::write(dir.join("s.toml"), scenario).unwrap();
    let out = fuzzyc(&["firmware", "s.toml"], dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn the_plants_physics_never_reach_the_controller() {
    let dir = tempfile::tempdir().unwrap();
    let nominal = constants(dir.path(), SCENARIO);
    let physics = "[plant]\nF_s = 28.0\nF_c = 19.0\nv_s = 0.035\nb_v = 70.0\nV01 = 2e-5\nV02 = 0.5e-5\n\
                   k_conn = 0.45\ndz = 0.06\np_s = 6.013e5\nthermo = \"isothermal\"\nleak = 0.02\n\
                   F_load = 15.0\nm = 4.0\nfriction = \"lugre\"\nA_valve = 1.0e-5\n";
    let other = constants(dir.path(), &SCENARIO.replace("[plant]\n", physics));
    assert_eq!(
        nominal, other,
        "a [plant] physics key changed the controller's constants"
    );
}

#[test]
fn the_model_changes_the_constants_from_a_file_or_inline() {
    let dir = tempfile::tempdir().unwrap();
    let nominal = constants(dir.path(), SCENARIO);
    let inline = constants(
        dir.path(),
        &SCENARIO.replace(
            "kind = \"hybrid\"\n",
            "kind = \"hybrid\"\n[controller.model]\nF_s = 26.0\nV01 = 2e-5\n",
        ),
    );
    assert_ne!(nominal, inline);
    std::fs::write(dir.path().join("drive.toml"), "F_s = 26.0\nV01 = 2e-5\n").unwrap();
    let file = constants(
        dir.path(),
        &SCENARIO.replace(
            "kind = \"hybrid\"\n",
            "kind = \"hybrid\"\nmodel = \"drive.toml\"\n",
        ),
    );
    assert_eq!(
        inline, file,
        "a model file and the same inline table are one model"
    );
    // The nominal model named explicitly is the default.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/drive/nominal_model.toml");
    let named = constants(
        dir.path(),
        &SCENARIO.replace(
            "kind = \"hybrid\"\n",
            &format!(
                "kind = \"hybrid\"\nmodel = {:?}\n",
                root.display().to_string()
            ),
        ),
    );
    assert_eq!(nominal, named);
}

/// Every physics key of a model that the chamber model or the load fit uses changes the
/// constants (none is silently replaced by a nominal one); the friction map does not, since the
/// controller's friction model is the steady-state characteristic both maps share.
#[test]
fn the_models_gas_law_flow_law_leak_and_load_reach_the_controller() {
    let dir = tempfile::tempdir().unwrap();
    let with = |keys: &str| {
        constants(
            dir.path(),
            &SCENARIO.replace(
                "kind = \"hybrid\"\n",
                &format!("kind = \"hybrid\"\n[controller.model]\n{keys}"),
            ),
        )
    };
    let nominal = constants(dir.path(), SCENARIO);
    for keys in [
        "thermo = \"polytropic\"\n",
        "thermo = \"isothermal\"\n",
        "leak = 0.01\n",
        "flow_model = \"iso6358\"\nC_iso = 1.8e-8\nb_iso = 0.3\n",
        "F_load = -15.0\n",
    ] {
        assert_ne!(
            nominal,
            with(keys),
            "the model's {keys} did not reach the controller"
        );
    }
    assert_eq!(
        nominal,
        with("thermo = \"energy\"\nflow_model = \"sanville\"\n")
    );
    assert_eq!(nominal, with("friction = \"lugre\"\n"));
}

#[test]
fn bad_models_name_their_file_and_key_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "[controller.model]\nV01 = 0.0\n",
            "",
            &["controller.model.V01"],
        ),
        (
            "[controller.model]\nk_conn = 2.0\n",
            "",
            &["controller.model.k_conn"],
        ),
        (
            "[controller.model]\nF_s = 10.0\nF_c = 12.0\n",
            "",
            &["F_c", "F_s"],
        ),
        (
            "[controller.model]\nfriction_typo = 1.0\n",
            "",
            &["friction_typo"],
        ),
        (
            "[controller.model]\nTs = 2e-3\n",
            "",
            &["Ts", "control card"],
        ),
        ("model = \"missing.toml\"\n", "", &["missing.toml", "model"]),
        ("model = \"m.toml\"\n", "V02 = -1.0\n", &["m.toml", "V02"]),
        ("model = \"m.toml\"\n", "F_s = \n", &["m.toml"]),
        ("f_static = 25.0\n", "", &["f_static", "F_s"]),
    ];
    for (keys, file, needles) in cases {
        std::fs::write(dir.path().join("m.toml"), file).unwrap();
        let text = SCENARIO.replace("kind = \"hybrid\"\n", &format!("kind = \"hybrid\"\n{keys}"));
        std::fs::write(dir.path().join("bad.toml"), text).unwrap();
        for command in [
            &["firmware", "bad.toml", "-o", "out.rs"][..],
            &["sim", "bad.toml", "--csv", "out.csv"][..],
        ] {
            let out = fuzzyc(command, dir.path());
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{keys}: {err}");
            for needle in *needles {
                assert!(err.contains(needle), "{keys}: `{needle}` not in {err}");
            }
            assert!(out.stdout.is_empty());
            assert!(!dir.path().join("out.rs").exists() && !dir.path().join("out.csv").exists());
        }
    }
}

/// The shipped nominal model is the simulator's default drive (with the study's sensor
/// noise): one set of datasheet numbers, written once and checked against the other.
#[test]
fn the_nominal_model_is_the_default_drive() {
    let nominal = DriveModel::nominal();
    let expected = PlantParams {
        noise_sd: 0.5e-3,
        ..PlantParams::default()
    };
    assert_eq!(nominal.params(), &expected);
}

/// Drives of other sizes with the true drive as the controller's model (docs/drive.md, *Other
/// sizes*; `scripts/sizes.py`): the 18 mm / 250 mm and 32 mm / 750 mm drives of
/// docs/identify.md, 28 moves each (starts at 5, 50 and 95 % of the stroke, targets at 10–90
/// %, both backends) against the bar. Measured with the defaults derived from the model
/// (`fuzzyc::drive::size`) and the drive law of docs/drive.md: 18 mm 14 + 14 of 28, 32 mm
/// 13 + 13 (its 712.5 → 225 mm overshoots 1.84 mm in f64; in fixed point it is held 0.54 mm
/// past, inside the hold's "outside the bar" bound of 0.51 mm, until 1.6 s); with the
/// DGPL-25-500's numbers and an earlier law 14 + 14 and 13 + 12. A change that loses a move
/// fails here.
#[test]
fn other_sizes_meet_the_bar_with_their_own_model() {
    use fuzzyc::sim::{self, RunOptions, Scenario};
    use rayon::prelude::*;
    let drives: [(&str, &str, [usize; 2]); 2] = [
        (
            "18mm",
            "D = 0.018\nL = 0.25\nA_valve = 0.58e-5\np_s = 7.013e5\nm = 1.0\nF_s = 14.0\n\
             F_c = 9.0\nv_s = 0.02\nb_v = 25.0\nV01 = 0.5e-5\nV02 = 0.6e-5\nk_conn = 0.5\n\
             dz = 0.045\ntau_v = 1.6e-3\n",
            [14, 14],
        ),
        (
            "32mm",
            "D = 0.032\nL = 0.75\nA_valve = 1.66e-5\np_s = 7.013e5\nm = 2.0\nF_s = 24.0\n\
             F_c = 16.0\nv_s = 0.02\nb_v = 45.0\nV01 = 2e-5\nV02 = 2.4e-5\nk_conn = 0.62\n\
             dz = 0.035\ntau_v = 1.6e-3\n",
            [13, 13],
        ),
    ];
    let mut jobs = Vec::new();
    for (name, keys, _) in &drives {
        let l: f64 = keys
            .lines()
            .find_map(|k| k.strip_prefix("L = "))
            .unwrap()
            .parse()
            .unwrap();
        for backend in ["f64", "fixed"] {
            for s in [0.05, 0.5, 0.95] {
                // The 0 mm move (mid stroke to mid stroke) is a hold, not a move.
                for t in [0.1, 0.3, 0.5, 0.7, 0.9].into_iter().filter(|t| *t != s) {
                    jobs.push((*name, *keys, backend, s * l, t * l));
                }
            }
        }
    }
    let runs: Vec<(&str, &str, String, bool)> = jobs
        .par_iter()
        .map(|&(name, keys, backend, x0, x_ref)| {
            let text = format!(
                "[plant]\n{keys}noise_sd = 0.5e-3\nn_avg = 8\n[initial]\nx = {x0}\np1 = 4.013e5\n\
                 p2 = 4.013e5\n[controller]\nkind = \"hybrid\"\nbackend = \"{backend}\"\n\
                 [controller.model]\n{keys}noise_sd = 0.5e-3\n[reference]\nx_ref = {x_ref}\n\
                 [run]\nduration = 2.0\n"
            );
            let label = format!("{name} {backend} {x0:.4} -> {x_ref:.4}");
            let s = Scenario::from_toml(&text, &label, Path::new(".")).unwrap();
            let mut c = fuzzyc::drive::registry().build(&s).unwrap();
            let m = sim::metrics(&sim::run(&s, &mut c, RunOptions::default()).unwrap());
            (
                name,
                backend,
                label,
                sim::bar(&m, x_ref - x0, s.plant.m).meets(),
            )
        })
        .collect();
    let mut short = Vec::new();
    for (name, _, want) in &drives {
        for (backend, want) in ["f64", "fixed"].into_iter().zip(want) {
            let moves: Vec<_> = runs
                .iter()
                .filter(|r| r.0 == *name && r.1 == backend)
                .collect();
            assert_eq!(moves.len(), 14, "{name} {backend}");
            let met = moves.iter().filter(|r| r.3).count();
            let missed: Vec<&str> = moves
                .iter()
                .filter(|r| !r.3)
                .map(|r| r.2.as_str())
                .collect();
            if met < *want {
                short.push(format!(
                    "{name} {backend}: {met} of 14 meet the bar (measured {want}); missed {missed:?}"
                ));
            }
        }
    }
    assert!(short.is_empty(), "{short:#?}");
}
