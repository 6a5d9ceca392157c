//! `fuzzyc eval` end to end: CSV in and out, grid, trace, and every bad input giving a clear
//! error, exit 1 and nothing on stdout.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

const TINY: &str = r#"
FUNCTION_BLOCK tiny
VAR_INPUT a : REAL; b : REAL; END_VAR
VAR_OUTPUT y : REAL; END_VAR
FUZZIFY a RANGE := (0 .. 10); TERM lo := (0, 1) (10, 0); TERM hi := (0, 0) (10, 1); END_FUZZIFY
FUZZIFY b RANGE := (0 .. 10); TERM lo := (0, 1) (10, 0); TERM hi := (0, 0) (10, 1); END_FUZZIFY
DEFUZZIFY y
    RANGE := (0 .. 100);
    TERM zero := 0; TERM hundred := 100;
    METHOD : COGS;
    DEFAULT := 50;
END_DEFUZZIFY
RULEBLOCK r
    AND : MIN; ACT : MIN; ACCU : MAX;
    RULE 1 : IF a IS lo AND b IS lo THEN y IS zero;
    RULE 2 : IF a IS hi OR b IS hi THEN y IS hundred;
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;

const TWO_BLOCKS: &str = r#"
FUNCTION_BLOCK one
VAR_INPUT a : REAL; END_VAR
VAR_OUTPUT y : REAL; END_VAR
FUZZIFY a RANGE := (0 .. 1); TERM t := (0, 0) (1, 1); END_FUZZIFY
DEFUZZIFY y RANGE := (0 .. 1); TERM t := 1; METHOD : COGS; DEFAULT := 0; END_DEFUZZIFY
RULEBLOCK r AND : MIN; ACCU : MAX; RULE 1 : IF a IS t THEN y IS t; END_RULEBLOCK
END_FUNCTION_BLOCK
FUNCTION_BLOCK two
VAR_INPUT a : REAL; END_VAR
VAR_OUTPUT z : REAL; END_VAR
FUZZIFY a RANGE := (0 .. 1); TERM t := (0, 0) (1, 1); END_FUZZIFY
DEFUZZIFY z RANGE := (0 .. 1); TERM t := 1; METHOD : COGS; DEFAULT := 0; END_DEFUZZIFY
RULEBLOCK r AND : MIN; ACCU : MAX; RULE 1 : IF a IS t THEN z IS t; END_RULEBLOCK
END_FUNCTION_BLOCK
"#;

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fuzzyc-eval-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn run(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .arg("eval")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The command may exit before reading stdin (a closed pipe is fine here).
    let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
    child.wait_with_output().unwrap()
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// Exit 1, empty stdout, and stderr containing `needle`.
fn fails(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {err}");
    assert!(
        out.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
}

#[test]
fn csv_rows_in_any_column_order() {
    let fcl = write("tiny.fcl", TINY);
    let out = run(
        &[fcl.to_str().unwrap(), "--input", "-"],
        "b,a\n0,0\n10,0\n5,5\n",
    );
    assert_eq!(ok(&out), "b,a,y\n0,0,0\n10,0,100\n5,5,50\n");
}

#[test]
fn trace_adds_rule_degrees() {
    let fcl = write("tiny_trace.fcl", TINY);
    let out = run(
        &[fcl.to_str().unwrap(), "--input", "-", "--trace"],
        "a,b\n2,4\n",
    );
    assert_eq!(ok(&out), "a,b,y,rule:r.1,rule:r.2\n2,4,40,0.6,0.4\n");
}

#[test]
fn grid_spans_each_range() {
    let fcl = write("tiny_grid.fcl", TINY);
    let out = ok(&run(&[fcl.to_str().unwrap(), "--grid", "3"], ""));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 10);
    assert_eq!(lines[0], "a,b,y");
    assert_eq!(lines[1], "0,0,0");
    assert_eq!(lines[2], "0,5,50");
    assert_eq!(lines[9], "10,10,100");
}

#[test]
fn grid_spans_the_estimated_universe_under_jfuzzylogic() {
    // Inputs without RANGE: jFuzzyLogic's universe of `a` is its terms' points, [2, 8].
    let text = TINY.replace(
        "FUZZIFY a RANGE := (0 .. 10); TERM lo := (0, 1) (10, 0); TERM hi := (0, 0) (10, 1);",
        "FUZZIFY a TERM lo := (2, 1) (8, 0); TERM hi := (2, 0) (8, 1);",
    );
    let fcl = write("tiny_no_range.fcl", &text);
    let path = fcl.to_str().unwrap();
    let out = ok(&run(
        &[path, "--grid", "3", "--semantics", "jfuzzylogic"],
        "",
    ));
    let a: Vec<&str> = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(a, ["2", "2", "2", "5", "5", "5", "8", "8", "8"], "{out}");
    fails(
        &run(&[path, "--grid", "3", "--semantics", "iec"], ""),
        "input `a` has no RANGE, so `--grid` cannot span it",
    );
}

#[test]
fn several_blocks_need_block() {
    let fcl = write("two.fcl", TWO_BLOCKS);
    let path = fcl.to_str().unwrap();
    fails(&run(&[path, "--input", "-"], "a\n1\n"), "--block");
    assert_eq!(
        ok(&run(&[path, "--block", "two", "--input", "-"], "a\n1\n")),
        "a,z\n1,1\n"
    );
    fails(
        &run(&[path, "--block", "three", "--input", "-"], "a\n1\n"),
        "no FUNCTION_BLOCK `three`",
    );
}

#[test]
fn bad_csv_is_an_error_with_nothing_on_stdout() {
    let fcl = write("tiny_bad.fcl", TINY);
    let path = fcl.to_str().unwrap();
    fails(
        &run(&[path, "--input", "-"], "a,b,c\n1,2,3\n"),
        "unknown column `c`",
    );
    fails(
        &run(&[path, "--input", "-"], "a\n1\n"),
        "missing input column(s): b",
    );
    // An error on the last row: the good rows before it are not printed either.
    fails(
        &run(&[path, "--input", "-"], "a,b\n1,2\n3,4\n5,zz\n"),
        "line 4, column 2",
    );
    fails(&run(&[path, "--input", "-"], ""), "empty input");
    fails(
        &run(&[path, "--input", "/nonexistent/rows.csv"], ""),
        "cannot read",
    );
    fails(&run(&[path], ""), "nothing to evaluate");
}

#[test]
fn bad_fcl_is_reported() {
    let fcl = write("broken.fcl", "FUNCTION_BLOCK x\nVAR_INPUT a : REAL;\n");
    let out = run(&[fcl.to_str().unwrap(), "--grid", "2"], "");
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("error"));
    fails(
        &run(&["/nonexistent.fcl", "--grid", "2"], ""),
        "cannot read",
    );
}

#[test]
fn engine_build_errors_are_diagnostics() {
    // No ACCU: an error in the iec profile, fine under jfuzzylogic (SUM).
    let text = TINY.replace("ACCU : MAX;", "");
    let fcl = write("noaccu.fcl", &text);
    let path = fcl.to_str().unwrap();
    let jfl = ["--dialect", "jfuzzylogic", "--grid", "2"];
    let out = run(&[&[path][..], &jfl, &["--semantics", "iec"]].concat(), "");
    fails(&out, "E0609");
    assert!(String::from_utf8_lossy(&out.stderr).contains("ACCU"));
    ok(&run(
        &[&[path][..], &jfl, &["--semantics", "jfuzzylogic"]].concat(),
        "",
    ));
}

/// `--backend fixed` runs the firmware's arithmetic: the same columns, values within the
/// fixed-point error of the interpreter's, and outputs on the I16F16 grid.
#[test]
fn fixed_backend_tracks_the_interpreter() {
    let path = write("fixed.fcl", TINY);
    let p = path.to_str().unwrap();
    let input = "a,b\n0,0\n2.5,7\n10,10\n6,1\n";
    let f64_out = ok(&run(&[p, "--input", "-"], input));
    let fixed_out = ok(&run(&[p, "--input", "-", "--backend", "fixed"], input));
    let f64_lines: Vec<&str> = f64_out.lines().collect();
    let fixed_lines: Vec<&str> = fixed_out.lines().collect();
    assert_eq!(f64_lines.len(), 5);
    assert_eq!(f64_lines[0], fixed_lines[0], "same header");
    for (a, b) in f64_lines[1..].iter().zip(&fixed_lines[1..]) {
        let ya: f64 = a.rsplit(',').next().unwrap().parse().unwrap();
        let yb: f64 = b.rsplit(',').next().unwrap().parse().unwrap();
        assert!((ya - yb).abs() <= 0.1, "f64 {a} vs fixed {b}");
        assert_eq!((yb * 65536.0).fract(), 0.0, "{yb} is not an I16F16 value");
    }
}

#[test]
fn fixed_backend_refuses_what_it_cannot_do() {
    let path = write("fixed_refuse.fcl", TINY);
    let p = path.to_str().unwrap();
    fails(
        &run(&[p, "--grid", "2", "--backend", "fixed", "--trace"], ""),
        "--trace",
    );
    fails(
        &run(
            &[
                p,
                "--grid",
                "2",
                "--backend",
                "fixed",
                "--semantics",
                "jfuzzylogic",
            ],
            "",
        ),
        "the jfuzzylogic semantics profile",
    );
    fails(
        &run(
            &[p, "--grid", "2", "--backend", "fixed", "--fixed", "F32"],
            "",
        ),
        "--fixed",
    );
}

/// An input outside its RANGE is evaluated, with one warning per column (not per row).
#[test]
fn inputs_outside_their_range_are_counted_once_per_column() {
    let f = write("range.fcl", TINY);
    let out = run(
        &["--input", "-", f.to_str().unwrap()],
        "a,b\n5,5\n-1,5\n20,12\n3,4\n",
    );
    ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err,
        "warning: input `a`: 2 of 4 rows lie outside its RANGE (0 .. 10)\n\
         warning: input `b`: 1 of 4 rows lie outside its RANGE (0 .. 10)\n"
    );
    let out = run(&["--input", "-", f.to_str().unwrap()], "a,b\n5,5\n");
    ok(&out);
    assert!(out.stderr.is_empty());
}
