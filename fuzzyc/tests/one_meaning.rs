//! One file, one meaning: the cases where commands used to read the same file differently give
//! one answer in `eval`, `--backend fixed` (the generated code's arithmetic) and `check`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures/one_meaning").join(name)
}

fn fuzzyc(args: &[&str], stdin: &str) -> Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
    child.wait_with_output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The output column of `eval` over `rows`, with `extra` flags.
fn outputs(file: &Path, rows: &str, extra: &[&str]) -> Vec<f64> {
    let mut args = vec!["eval", file.to_str().unwrap(), "--input", "-"];
    args.extend_from_slice(extra);
    let out = fuzzyc(&args, rows);
    assert!(out.status.success(), "{}", text(&out.stderr));
    text(&out.stdout)
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn accu_in_both_places_means_the_outputs_own_everywhere() {
    let f = fixture("accu_both_places.fcl");
    let check = fuzzyc(&["check", f.to_str().unwrap()], "");
    let err = text(&check.stderr);
    assert!(check.status.success(), "{err}");
    assert!(err.contains("warning[W0014]"), "{err}");
    assert!(
        err.contains("ACCU : BSUM") && err.contains("not used for this output"),
        "{err}"
    );
    let rows = "x\n0\n2\n3\n5\n7.5\n10\n";
    let f64s = outputs(&f, rows, &[]);
    let fixed = outputs(&f, rows, &["--backend", "fixed", "--resolution", "1000"]);
    // Read as iec too (the profiles' arithmetic differs in the last bits only here), the
    // output's own BSUM wins.
    let as_iec = outputs(&f, rows, &["--dialect", "iec"]);
    for (a, b) in f64s.iter().zip(&as_iec) {
        assert!((a - b).abs() <= 1e-12, "{f64s:?} vs {as_iec:?}");
    }
    // BSUM, not MAX: at x = 5 rules 1 and 2 conclude `b` with 0.5 each, which add up to 1:
    // b's full triangle (centroid 7) against a's half (centroid 2), not b at 0.5.
    let (a, b) = (0.5 * 4.0 / 2.0, 6.0 / 2.0);
    let bsum = (a * 2.0 + b * 7.0) / (a + b);
    assert!((f64s[3] - bsum).abs() < 1e-3, "{} vs {bsum}", f64s[3]);
    for (a, b) in f64s.iter().zip(&fixed) {
        assert!(
            (a - b).abs() <= 1e-3 * 10.0,
            "f64 {f64s:?} vs fixed {fixed:?}"
        );
    }
}

#[test]
fn jfuzzylogic_shape_keywords_are_iec() {
    let f = fixture("jfl_shapes_iec.fcl");
    let check = fuzzyc(&["check", f.to_str().unwrap()], "");
    let err = text(&check.stderr);
    assert!(check.status.success(), "{err}");
    assert!(err.contains("(iec dialect)"), "{err}");
    assert!(!err.contains("note["), "no guess to explain: {err}");
    let rows = "a,b,c\n1,2,3\n5,5,5\n8,9,7\n2,8,1\n";
    let detected = outputs(&f, rows, &[]);
    let iec = outputs(&f, rows, &["--semantics", "iec"]);
    let jfl = outputs(&f, rows, &["--semantics", "jfuzzylogic"]);
    assert_eq!(detected, iec);
    assert_ne!(
        detected, jfl,
        "the profiles sample differently, so the test can tell"
    );
    let fixed = outputs(&f, rows, &["--backend", "fixed", "--resolution", "1000"]);
    for (a, b) in detected.iter().zip(&fixed) {
        assert!(
            (a - b).abs() <= 1e-3 * 100.0,
            "f64 {detected:?} vs fixed {fixed:?}"
        );
    }
}

/// jFuzzyLogic's own test files with an output no rule concludes: it always takes its DEFAULT,
/// so it needs no RANGE.
#[test]
fn outputs_no_rule_concludes_need_no_range() {
    for name in ["noRules.fcl", "membershipWithVariables.fcl"] {
        let f = root()
            .join("tests/conformance/jfuzzylogic/tests")
            .join(name);
        let check = fuzzyc(&["check", f.to_str().unwrap()], "");
        let err = text(&check.stderr);
        assert!(check.status.success(), "{name}: {err}");
        assert!(!err.contains("error"), "{name}: {err}");
    }
}

/// A dialect guessed from the text is said, with the reason and where, by `check`, `eval` and
/// `gen`; `--dialect` silences it.
#[test]
fn a_guessed_dialect_is_named_with_its_reason() {
    let f = root().join("tests/conformance/fuzzylite/cpp/examples/mamdani/SimpleDimmer.fcl");
    let p = f.to_str().unwrap();
    let check = fuzzyc(&["check", p], "");
    let err = text(&check.stderr);
    assert!(check.status.success(), "{err}");
    assert!(
        err.contains("note[N0001]: read as the fuzzylite dialect"),
        "{err}"
    );
    assert!(
        err.contains("SimpleDimmer.fcl:"),
        "the note is placed: {err}"
    );
    let eval = fuzzyc(&["eval", p, "--grid", "2"], "");
    assert!(
        text(&eval.stderr).contains("fuzzylite"),
        "{}",
        text(&eval.stderr)
    );
    let gen_ = fuzzyc(&["gen", p], "");
    assert!(
        text(&gen_.stderr).contains("N0001"),
        "{}",
        text(&gen_.stderr)
    );
    let forced = fuzzyc(&["check", p, "--dialect", "fuzzylite"], "");
    assert!(
        !text(&forced.stderr).contains("N0001"),
        "{}",
        text(&forced.stderr)
    );
}

/// Read as IEC, `AND` binds tighter than `OR`; jFuzzyLogic groups them left to right. A file
/// that uses jFuzzyLogic's shape keywords and an unparenthesised mix gets a warning (W0015).
#[test]
fn a_condition_jfuzzylogic_groups_otherwise_is_a_warning() {
    use fuzzyc::diag::SourceFile;
    use fuzzyc::front::{self, FrontOptions};
    let text = |condition: &str| {
        format!(
            "FUNCTION_BLOCK t\nVAR_INPUT x : REAL; END_VAR\nVAR_OUTPUT y : REAL; END_VAR\n\
             FUZZIFY x TERM lo := (0,1) (1,0); TERM hi := (0,0) (1,1); END_FUZZIFY\n\
             DEFUZZIFY y TERM lo := TRIAN 0 0.25 0.5; TERM hi := TRIAN 0.5 0.75 1;\n\
             METHOD : COG; DEFAULT := 0; RANGE := (0 .. 1); END_DEFUZZIFY\n\
             RULEBLOCK r AND : MIN; ACT : MIN; ACCU : MAX;\n\
             RULE 1 : IF {condition} THEN y IS lo;\nEND_RULEBLOCK\nEND_FUNCTION_BLOCK\n"
        )
    };
    let codes = |condition: &str| -> Vec<&'static str> {
        let checked = front::compile(
            &SourceFile::new("t.fcl", text(condition)),
            &FrontOptions::default(),
        )
        .unwrap();
        checked.warnings.iter().map(|d| d.code).collect()
    };
    assert!(codes("x IS lo OR x IS NOT hi AND x IS hi").contains(&"W0015"));
    assert!(!codes("x IS lo OR (x IS NOT hi AND x IS hi)").contains(&"W0015"));
    assert!(!codes("x IS lo AND x IS hi").contains(&"W0015"));
}
