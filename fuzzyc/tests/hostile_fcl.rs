//! Hostile input on the FCL-facing commands: every bad value is an error that says where and
//! what (exit 2 for a flag, exit 1 for a file), never a panic, an abort or NaN/inf printed as
//! a result.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const JFL_TIPPER: &str = "tests/conformance/jfuzzylogic/fcl/tipper.fcl";

/// One input, one output: `plot --surface` cannot draw it.
const ONE_INPUT: &str = r#"
FUNCTION_BLOCK tipper
VAR_INPUT service : REAL; END_VAR
VAR_OUTPUT tip : REAL; END_VAR
FUZZIFY service RANGE := (0 .. 10); TERM poor := (0, 1) (10, 0); TERM good := (0, 0) (10, 1); END_FUZZIFY
DEFUZZIFY tip RANGE := (0 .. 30); TERM low := TRIAN 0 5 10; TERM high := TRIAN 20 25 30;
    METHOD : COG; DEFAULT := 0; END_DEFUZZIFY
RULEBLOCK r AND : MIN; ACT : MIN; ACCU : MAX;
    RULE 1 : IF service IS poor THEN tip IS low;
    RULE 2 : IF service IS good THEN tip IS high;
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;

/// `ONE_INPUT` with a RANGE whose width (2e308) overflows f64.
fn too_wide() -> String {
    ONE_INPUT.replace(
        "service RANGE := (0 .. 10)",
        "service RANGE := (-1e308 .. 1e308)",
    )
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the workspace root")
        .to_path_buf()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn fuzzyc(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .args(args)
        .current_dir(repo_root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write as _;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// Asserts exit `code`, nothing on stdout, and every `needle` on stderr; returns stderr.
fn fails(out: &Output, code: i32, needles: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{stderr}");
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    for needle in needles {
        assert!(stderr.contains(needle), "`{needle}` not in:\n{stderr}");
    }
    stderr
}

#[test]
fn resolution_flags_outside_the_limits_are_usage_errors() {
    for value in ["4294967295", "0", "1", "10000001", "-3", "x"] {
        for command in [
            &["eval", "rules/drive.fcl", "--grid", "2"][..],
            &["gen", "rules/drive.fcl"][..],
            &["plot", "rules/drive.fcl", "--surface"][..],
        ] {
            let flag = format!("--resolution={value}");
            let mut args = command.to_vec();
            args.push(&flag);
            fails(
                &fuzzyc(&args, ""),
                2,
                &["--resolution", "from 2 to 10000000"],
            );
        }
    }
    // The limits themselves are accepted.
    let out = fuzzyc(
        &[
            "eval",
            "rules/drive.fcl",
            "--grid",
            "2",
            "--resolution",
            "2",
        ],
        "",
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn grid_rows_are_bounded() {
    // drive.fcl has 2 inputs: 4294967295² rows overflows usize on 32-bit and 10^7 anywhere.
    for n in ["4294967295", "3163"] {
        fails(
            &fuzzyc(&["eval", "rules/drive.fcl", "--grid", n], ""),
            2,
            &["--grid", "more than 10000000 rows"],
        );
    }
    fails(
        &fuzzyc(&["eval", "rules/drive.fcl", "--grid", "0"], ""),
        2,
        &["--grid", "at least 1 point"],
    );
}

#[test]
fn a_range_wider_than_f64_is_rejected_with_its_span() {
    let dir = tempfile::tempdir().unwrap();
    let fcl = write(dir.path(), "wide.fcl", &too_wide());
    let path = fcl.to_str().unwrap();
    let stderr = fails(
        &fuzzyc(&["check", path], ""),
        1,
        &["error[E0208]", "wide.fcl:5:26", "^^^^^^^^^^^^^^^^^"],
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    // No command reads it as a block: eval prints no NaN, plot does not sample it.
    for args in [
        &["eval", path, "--grid", "3"][..],
        &["plot", path, "--terms"][..],
        &["plot", path, "--surface"][..],
    ] {
        fails(&fuzzyc(args, ""), 1, &["error[E0208]"]);
    }
    // Shape breakpoints farther apart than an f64 holds.
    let wide_term = ONE_INPUT.replace(
        "TERM low := TRIAN 0 5 10",
        "TERM low := TRIAN -1e308 5 1e308",
    );
    let fcl = write(dir.path(), "wide_term.fcl", &wide_term);
    fails(
        &fuzzyc(&["check", fcl.to_str().unwrap()], ""),
        1,
        &["error[E0208]", "`TRIAN`", "wide_term.fcl:6:47"],
    );
}

#[test]
fn plot_terms_works_on_any_block_and_surface_says_what_it_needs() {
    let dir = tempfile::tempdir().unwrap();
    let fcl = write(dir.path(), "one.fcl", ONE_INPUT);
    let path = fcl.to_str().unwrap();
    let out = fuzzyc(&["plot", path, "--terms"], "");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("<svg"));
    let stderr = fails(
        &fuzzyc(&["plot", path, "--surface"], ""),
        1,
        &["plot --surface needs a block with exactly 2 inputs; `tipper` has 1"],
    );
    assert!(!stderr.contains("[controller]"), "{stderr}");
}

#[test]
fn plot_reads_a_jfuzzylogic_file_with_its_semantics() {
    for figure in ["--terms", "--surface"] {
        let out = fuzzyc(&["plot", JFL_TIPPER, figure], "");
        assert!(
            out.status.success(),
            "{figure}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stdout).starts_with("<svg"));
    }
    // Under iec the output has no RANGE: one diagnostic, with its place, not a doubled line.
    let stderr = fails(
        &fuzzyc(&["plot", JFL_TIPPER, "--surface", "--semantics", "iec"], ""),
        1,
        &["error[E0605]", "tipper.fcl:21:2"],
    );
    assert!(!stderr.contains("error: "), "{stderr}");
}

#[test]
fn generator_errors_carry_their_place_in_eval_and_sim() {
    // The file reads as jFuzzyLogic only (W0011: its output has no RANGE), whose profile the
    // generator does not compute: refused at the block; read as IEC, the missing RANGE is
    // placed at the output.
    let gen_out = fuzzyc(&["gen", JFL_TIPPER], "");
    fails(
        &gen_out,
        1,
        &["error[E0701]", "jfuzzylogic", "tipper.fcl:13:1"],
    );
    let gen_iec = fuzzyc(&["gen", JFL_TIPPER, "--dialect", "iec"], "");
    fails(&gen_iec, 1, &["error[E0605]", "tipper.fcl:21:2"]);
    fails(
        &fuzzyc(
            &["eval", JFL_TIPPER, "--grid", "2", "--backend", "fixed"],
            "",
        ),
        1,
        &["error[E0701]", "tipper.fcl:13:1"],
    );
    let dir = tempfile::tempdir().unwrap();
    let tipper = std::fs::read_to_string(repo_root().join(JFL_TIPPER)).unwrap();
    write(dir.path(), "tipper.fcl", &tipper);
    let scenario = write(
        dir.path(),
        "s.toml",
        "[controller]\nkind = \"fuzzy\"\nfile = \"tipper.fcl\"\nbackend = \"fixed\"\n\
         [reference]\nx_ref = 0.2\n[run]\nduration = 0.02\n",
    );
    fails(
        &fuzzyc(&["sim", scenario.to_str().unwrap()], ""),
        1,
        &["error[E0701]", "jfuzzylogic", "tipper.fcl:13:1"],
    );
}

#[test]
fn a_scenario_resolution_names_its_key() {
    let dir = tempfile::tempdir().unwrap();
    for value in ["0", "5000"] {
        let scenario = write(
            dir.path(),
            "r.toml",
            &format!(
                "[controller]\nkind = \"fuzzy\"\nbackend = \"fixed\"\nresolution = {value}\n\
                 [reference]\nx_ref = 0.2\n[run]\nduration = 0.02\n"
            ),
        );
        let stderr = fails(
            &fuzzyc(&["sim", scenario.to_str().unwrap()], ""),
            1,
            &[&format!("controller.resolution = {value}")],
        );
        assert!(!stderr.contains("built in"), "{stderr}");
    }
}

#[test]
fn input_cells_must_be_finite_numbers_in_both_backends() {
    for backend in ["f64", "fixed"] {
        for (cell, why) in [
            ("nan", "`nan` is not a finite number"),
            ("inf", "`inf` is not a finite number"),
            ("-inf", "`-inf` is not a finite number"),
            ("", "empty cell"),
            ("warm", "cannot read `warm` as a number"),
        ] {
            let csv = format!("derror,error\n0,0\n0.1,{cell}\n");
            fails(
                &fuzzyc(
                    &[
                        "eval",
                        "rules/drive.fcl",
                        "--input",
                        "-",
                        "--backend",
                        backend,
                    ],
                    &csv,
                ),
                1,
                &["<stdin>: line 3, column 2 (`error`)", why],
            );
        }
    }
}

#[test]
fn eval_help_documents_the_cells_and_limits() {
    let out = fuzzyc(&["eval", "--help"], "");
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("must be a finite number"), "{help}");
    assert!(help.contains("2 to 10000000"), "{help}");
    assert!(help.contains("10000000 rows"), "{help}");
}
