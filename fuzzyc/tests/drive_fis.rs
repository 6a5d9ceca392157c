//! A drive regulator given as a MATLAB `.fis` (`[controller] file = "….fis"`): it is read by the
//! `.fis` front end under its `matlab` profile, as `fuzzyc eval` reads it, and drives the
//! simulated carriage in both backends; a defect in it is reported at its place in the file.

use fuzzyc::drive;
use fuzzyc::sim::{self, RunOptions, Scenario};
use std::path::Path;

/// A 5×5 PD table in `.fis` form: cell (error r, rate c) concludes term clamp(r + c − 2) of the
/// valve command, as `rules/drive.fcl`'s 9×9 table does.
fn regulator() -> String {
    let terms = |shoulder: f64| {
        format!(
            "NumMFs=5\nMF1='NB':'trapmf',[{s} -1 -1 -0.5]\nMF2='NS':'trimf',[-1 -0.5 0]\n\
             MF3='ZE':'trimf',[-0.5 0 0.5]\nMF4='PS':'trimf',[0 0.5 1]\n\
             MF5='PB':'trapmf',[0.5 1 1 {e}]\n",
            s = -shoulder,
            e = shoulder
        )
    };
    let mut rules = String::new();
    for r in 0..5i32 {
        for c in 0..5i32 {
            let o = (r + c - 2).clamp(0, 4);
            rules.push_str(&format!("{} {}, {} (1) : 1\n", r + 1, c + 1, o + 1));
        }
    }
    format!(
        "[System]\nName='drive5'\nType='mamdani'\nVersion=2.0\nNumInputs=2\nNumOutputs=1\n\
         NumRules=25\nAndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\n\
         DefuzzMethod='centroid'\n\n[Input1]\nName='error'\nRange=[-1 1]\n{in_terms}\n\
         [Input2]\nName='derror'\nRange=[-1 1]\n{in_terms}\n[Output1]\nName='valve'\n\
         Range=[-1 1]\n{out_terms}\n[Rules]\n{rules}",
        in_terms = terms(1e3),
        out_terms = terms(1.5),
    )
}

fn scenario(dir: &Path, controller: &str) -> Scenario {
    let text = format!(
        "[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\n[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n\
         [controller]\n{controller}\n[reference]\nx_ref = 0.3\n[run]\nduration = 1.5\n"
    );
    let mut s = Scenario::from_toml(&text, "t", dir).unwrap();
    s.base_dir = dir.to_owned();
    s
}

#[test]
fn a_fis_regulator_drives_the_carriage_in_both_backends() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("reg.fis"), regulator()).unwrap();
    let mut finals = Vec::new();
    for backend in ["f64", "fixed"] {
        let s = scenario(
            dir.path(),
            &format!("kind = \"fuzzy\"\nfile = \"reg.fis\"\nbackend = \"{backend}\""),
        );
        let mut c = drive::registry()
            .build(&s)
            .unwrap_or_else(|e| panic!("{backend}: {e}"));
        let trace = sim::run(&s, &mut c, RunOptions::default()).unwrap();
        let x = trace.samples.last().unwrap().x;
        assert!(
            x > 0.25 && x < 0.35,
            "{backend}: ends at {x} m, the target is 0.3 m"
        );
        finals.push(x);
    }
    assert!((finals[0] - finals[1]).abs() < 3e-3, "{finals:?}");
}

/// The drive's loader reads the file by its name as `.fis`: the block it hands the regulator is
/// the one `fuzzyc eval` reads (and so evaluates under `matlab`, the `.fis` dialect's profile).
#[test]
fn the_loader_reads_the_fis_as_eval_does() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("reg.fis"), regulator()).unwrap();
    let (source, loaded) = drive::load_block(Some("reg.fis"), dir.path()).unwrap();
    let checked = fuzzyc::front::compile(&source, &Default::default()).unwrap();
    assert_eq!(checked.module.dialect, fuzzyc::ir::Dialect::Fis);
    assert_eq!(
        fuzzyc::ir::Semantics::from(checked.module.dialect),
        fuzzyc::ir::Semantics::Matlab
    );
    assert_eq!(loaded, checked.module.blocks[0]);
    assert_eq!(loaded.rule_blocks.iter().next().unwrap().1.rules.len(), 25);
}

#[test]
fn a_defect_in_the_fis_is_reported_at_its_place() {
    let dir = tempfile::tempdir().unwrap();
    let bad = regulator().replace("5 5, 5 (1) : 1", "5 6, 5 (1) : 1");
    std::fs::write(dir.path().join("reg.fis"), &bad).unwrap();
    let s = scenario(dir.path(), "kind = \"fuzzy\"\nfile = \"reg.fis\"");
    let e = drive::registry().build(&s).err().unwrap().to_string();
    let line = bad.lines().position(|l| l == "5 6, 5 (1) : 1").unwrap() + 1;
    assert!(
        e.contains("reg.fis") && e.contains(&format!(":{line}:3")) && e.contains("E0102"),
        "{e}"
    );
    assert!(e.contains("MF index 6 out of range"), "{e}");
}

/// `fuzzyc sim` on a scenario file whose `[controller] file` is a `.fis` next to it: exit 0,
/// metrics written; the same scenario with a broken `.fis` exits 1 naming the file's line.
#[test]
fn fuzzyc_sim_runs_a_scenario_with_a_fis_regulator() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("reg.fis"), regulator()).unwrap();
    let scenario = "[initial]\nx = 0.1\np1 = 4e5\np2 = 4e5\n[controller]\nkind = \"fuzzy\"\n\
                    file = \"reg.fis\"\n[reference]\nx_ref = 0.3\n[run]\nduration = 0.5\n";
    std::fs::write(dir.path().join("s.toml"), scenario).unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap()
    };
    let out = run(&["sim", "s.toml", "--json", "m.json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let metrics = std::fs::read_to_string(dir.path().join("m.json")).unwrap();
    assert!(metrics.contains("steady_state_error_m"), "{metrics}");
    let bad = regulator().replace(
        "MF3='ZE':'trimf',[-0.5 0 0.5]",
        "MF3='ZE':'trimf',[0.5 0 -0.5]",
    );
    std::fs::write(dir.path().join("reg.fis"), &bad).unwrap();
    let line = bad.lines().position(|l| l.starts_with("MF3='ZE'")).unwrap() + 1;
    let out = run(&["sim", "s.toml", "--json", "m2.json"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("reg.fis:{line}:")) && err.contains("E0201"),
        "{err}"
    );
    assert!(!dir.path().join("m2.json").exists());
}
