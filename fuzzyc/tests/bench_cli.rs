//! `fuzzyc bench` end to end: its report, `--passes` for instruction counters, and the errors
//! it shares with `fuzzyc eval` (exit 1 for the input, 2 for usage, nothing on stdout).

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

/// The small IEC tipper of `docs/speed.md`.
fn tipper() -> String {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../rules");
    root.join("tipper_basic.fcl").display().to_string()
}

/// Its three-rule sibling with `ACCU : MAX`, which the fixed-point backend computes too.
fn classic() -> String {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../rules");
    root.join("tipper_classic.fcl").display().to_string()
}

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fuzzyc-bench-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn run_in(command: &str, args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .arg(command)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
    child.wait_with_output().unwrap()
}

fn bench(args: &[&str], stdin: &str) -> Output {
    run_in("bench", args, stdin)
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// Exit `code`, empty stdout, and stderr containing `needle`.
fn fails(out: &Output, code: i32, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "stderr: {err}");
    assert!(
        out.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
}

/// The value of `checksum X` in `text`.
fn checksum(text: &str) -> f64 {
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("checksum "))
        .unwrap_or_else(|| panic!("no checksum in {text}"));
    line.parse().unwrap()
}

#[test]
fn reports_rates_and_ns_per_evaluation() {
    let out = ok(&bench(&[&tipper(), "--grid", "8"], ""));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4, "{out}");
    assert!(
        lines[0].starts_with("64 rows x ") && lines[0].ends_with(" passes per round, 7 rounds"),
        "{out}"
    );
    assert!(lines[1].starts_with("evaluations per second: "), "{out}");
    assert!(lines[1].contains("(median; rounds "), "{out}");
    let ns: f64 = lines[2]
        .strip_prefix("ns per evaluation: ")
        .and_then(|l| l.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(ns > 0.0 && ns < 1e6, "{out}");
    assert!(checksum(&out).is_finite());
}

#[test]
fn passes_print_only_the_checksum_of_exactly_k_passes() {
    let one = ok(&bench(&[&tipper(), "--grid", "16", "--passes", "1"], ""));
    let two = ok(&bench(&[&tipper(), "--grid", "16", "--passes", "2"], ""));
    let none = ok(&bench(&[&tipper(), "--grid", "16", "--passes", "0"], ""));
    assert_eq!(one.lines().count(), 1, "{one}");
    assert_eq!(none, "checksum 0\n");
    // Two passes over the same rows on the same (stateless) block: twice one pass, exactly.
    assert_eq!(checksum(&two), 2.0 * checksum(&one));
    // The rows `eval` evaluates, in its order: the sum of its output column.
    let csv = ok(&run_in("eval", &[&tipper(), "--grid", "16"], ""));
    let sum = csv
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
        .fold(0.0, |s, y| s + y);
    assert_eq!(checksum(&one), sum, "{one}");
}

#[test]
fn reads_csv_rows_and_takes_the_profile_and_backend() {
    let rows = "food,service\n1,2\n9,9\n5,5\n";
    let f64_iec = ok(&bench(&[&classic(), "--input", "-", "--passes", "1"], rows));
    let fl = ok(&bench(
        &[
            &classic(),
            "--input",
            "-",
            "--passes",
            "1",
            "--semantics",
            "fuzzylite",
        ],
        rows,
    ));
    let fixed = ok(&bench(
        &[
            &classic(),
            "--input",
            "-",
            "--passes",
            "1",
            "--backend",
            "fixed",
        ],
        rows,
    ));
    let eval = ok(&run_in("eval", &[&classic(), "--input", "-"], rows));
    let sum = eval
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
        .fold(0.0, |s, y| s + y);
    assert_eq!(checksum(&f64_iec), sum);
    assert_eq!(checksum(&fl), sum, "the profiles agree on this file");
    // The fixed-point engine rounds (I16F16): close, not equal.
    assert!((checksum(&fixed) - sum).abs() < 0.1, "{fixed} vs {sum}");
    // Timed on the fixed-point backend too.
    let timed = ok(&bench(
        &[&classic(), "--input", "-", "--backend", "fixed"],
        rows,
    ));
    assert!(timed.contains("ns per evaluation: "), "{timed}");
}

#[test]
fn input_errors_exit_1_like_eval() {
    fails(&bench(&[&tipper()], ""), 1, "nothing to evaluate");
    fails(
        &bench(&["/nonexistent/x.fcl", "--grid", "2"], ""),
        1,
        "cannot read",
    );
    let broken = write("broken.fcl", "FUNCTION_BLOCK b\nVAR_INPUT x : REAL;\n");
    fails(
        &bench(&[broken.to_str().unwrap(), "--grid", "2"], ""),
        1,
        "error",
    );
    fails(
        &bench(&[&tipper(), "--input", "-"], "service,food\n1,x\n"),
        1,
        "line 2",
    );
    fails(
        &bench(&[&tipper(), "--input", "-"], "service,food\n"),
        1,
        "no rows to evaluate",
    );
    fails(
        &bench(
            &[
                &tipper(),
                "--grid",
                "2",
                "--backend",
                "fixed",
                "--semantics",
                "jfuzzylogic",
            ],
            "",
        ),
        1,
        "the jfuzzylogic semantics profile",
    );
    fails(
        &bench(&[&tipper(), "--grid", "2", "--block", "nope"], ""),
        1,
        "no FUNCTION_BLOCK `nope`",
    );
}

#[test]
fn usage_errors_exit_2() {
    fails(
        &bench(&[&tipper(), "--grid", "0"], ""),
        2,
        "at least 1 point",
    );
    fails(
        &bench(&[&tipper(), "--grid", "2", "--input", "-"], ""),
        2,
        "cannot be used with",
    );
    fails(
        &bench(&[&tipper(), "--grid", "2", "--passes", "x"], ""),
        2,
        "--passes",
    );
    fails(
        &bench(&[&tipper(), "--grid", "100000"], ""),
        2,
        "more than 10000000 rows",
    );
}
