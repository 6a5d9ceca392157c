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
