//! The `fuzzyc` binary: exit codes (0 clean, 1 errors, 2 usage — never 101), text and JSON
//! diagnostics, `--emit ir`, and `fuzzyc fmt`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const TIPPER: &str = r#"FUNCTION_BLOCK tipper
VAR_INPUT
    service : REAL;
END_VAR
VAR_OUTPUT
    tip : REAL;
END_VAR
FUZZIFY service
    TERM poor := (0, 1) (4, 0);
    TERM good := (1, 0) (4, 1) (6, 1) (9, 0);
END_FUZZIFY
DEFUZZIFY tip
    TERM cheap := TRIAN 0 5 10;
    TERM generous := TRIAN 10 15 20;
    METHOD : COG;
    DEFAULT := 0;
    RANGE := (0 .. 20);
END_DEFUZZIFY
RULEBLOCK No1
    AND : MIN;
    ACT : MIN;
    ACCU : MAX;
    RULE 1 : IF service IS poor THEN tip IS cheap;
    RULE 2 : IF service IS good THEN tip IS generous WITH 0.5;
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;

/// fuzzylite's layout: class-name shapes, lower-case rules, ACCU in DEFUZZIFY.
const DIMMER: &str = r#"FUNCTION_BLOCK SimpleDimmer

VAR_INPUT
  Ambient: REAL;
END_VAR

VAR_OUTPUT
  Power: REAL;
END_VAR

FUZZIFY Ambient
  RANGE := (0.000 .. 1.000);
  TERM DARK := Triangle 0.000 0.250 0.500;
  TERM MEDIUM := Triangle 0.250 0.500 0.750;
  TERM BRIGHT := Ramp 0.500 1.000;
END_FUZZIFY

DEFUZZIFY Power
  RANGE := (0.000 .. 1.000);
  TERM LOW := Triangle 0.000 0.250 0.500;
  TERM MEDIUM := Gaussian 0.500 0.100;
  TERM HIGH := Bell 0.750 0.200 2.000;
  METHOD : COG;
  ACCU : MAX;
  DEFAULT := nan;
END_DEFUZZIFY

RULEBLOCK 
  AND : MIN;
  ACT : MIN;
  RULE 1 : if Ambient is DARK then Power is HIGH
  RULE 2 : if Ambient is very MEDIUM then Power is MEDIUM
  RULE 3 : if Ambient is not BRIGHT and Ambient is not DARK then Power is LOW
END_RULEBLOCK

END_FUNCTION_BLOCK
"#;

/// Two mistakes: an undefined term and an undefined variable.
const BROKEN: &str = r#"FUNCTION_BLOCK broken
VAR_INPUT
    service : REAL;
END_VAR
VAR_OUTPUT
    tip : REAL;
END_VAR
FUZZIFY service
    TERM poor := (0, 1) (4, 0);
END_FUZZIFY
DEFUZZIFY tip
    TERM cheap := TRIAN 0 5 10;
    METHOD : COG;
    DEFAULT := 0;
    RANGE := (0 .. 20);
END_DEFUZZIFY
RULEBLOCK No1
    AND : MIN;
    ACT : MIN;
    ACCU : MAX;
    RULE 1 : IF service IS awful THEN tip IS cheap;
    RULE 2 : IF servce IS poor THEN tip IS cheap;
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;

struct Dir(tempfile::TempDir);

impl Dir {
    fn new() -> Self {
        Self(tempfile::tempdir().expect("temp dir"))
    }
    fn file(&self, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
        let path = self.0.path().join(name);
        std::fs::write(&path, contents).expect("write fixture");
        path
    }
    fn path(&self, name: &str) -> PathBuf {
        self.0.path().join(name)
    }
}

fn fuzzyc(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let output = Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .args(args.iter().map(|a| a.as_ref()))
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("run fuzzyc");
    assert_ne!(
        output.status.code(),
        Some(101),
        "fuzzyc panicked:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn code(output: &Output) -> i32 {
    output.status.code().expect("exited normally")
}
fn stdout(output: &Output) -> String {
    String::from_utf8(output.stdout.clone()).expect("UTF-8 stdout")
}
fn stderr(output: &Output) -> String {
    String::from_utf8(output.stderr.clone()).expect("UTF-8 stderr")
}

/// Replaces the temp dir in messages so snapshots are stable.
fn scrub(text: &str, dir: &Path) -> String {
    text.replace(&dir.display().to_string(), "<dir>")
}

#[test]
fn clean_file_exits_0_and_prints_nothing_on_stdout() {
    let dir = Dir::new();
    let out = fuzzyc(&[&"check", &dir.file("tipper.fcl", TIPPER)]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert_eq!(stdout(&out), "");
    // One line on stderr says it was checked.
    assert_eq!(
        scrub(&stderr(&out), dir.0.path()),
        "checked `<dir>/tipper.fcl`: 1 function block (iec dialect), no errors or warnings\n"
    );
}

#[test]
fn an_empty_function_block_is_a_warning() {
    let dir = Dir::new();
    let file = dir.file("empty.fcl", "FUNCTION_BLOCK empty\nEND_FUNCTION_BLOCK\n");
    let out = fuzzyc(&[&"check", &file]);
    assert_eq!(code(&out), 0);
    let err = stderr(&out);
    assert!(
        err.starts_with(
            "warning[W0013]: `FUNCTION_BLOCK empty` is empty: it declares no variables and no rules"
        ),
        "{err}"
    );
    assert!(err.contains("empty.fcl:1:1"), "{err}");
}

/// fuzzylite writes unnamed rule blocks; `fmt` names them, so its output is clean for iec.
#[test]
fn fmt_output_of_an_unnamed_rule_block_checks_clean_as_iec() {
    let dir = Dir::new();
    let dimmer = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/conformance/fuzzylite/cpp/examples/mamdani/SimpleDimmer.fcl");
    let out = fuzzyc(&[&"fmt", &dimmer]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stderr(&out).contains(
            "note: the unnamed RULEBLOCK 1 of `SimpleDimmer` is written as `RULEBLOCK rules`"
        ),
        "{}",
        stderr(&out)
    );
    let formatted = dir.file("dimmer.fcl", stdout(&out));
    let out = fuzzyc(&[&"check", &"--dialect", &"iec", &formatted]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no errors or warnings"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn errors_exit_1_with_rustc_like_text_on_stderr() {
    let dir = Dir::new();
    let out = fuzzyc(&[&"check", &dir.file("broken.fcl", BROKEN)]);
    assert_eq!(code(&out), 1);
    let err = scrub(&stderr(&out), dir.0.path());
    assert!(err.contains("error["), "{err}");
    assert!(err.contains("--> <dir>/broken.fcl:21:"), "{err}");
    assert!(err.contains("^"), "{err}");
    assert!(
        !err.contains('\x1b'),
        "no colour when stderr is not a terminal"
    );
    assert_eq!(stdout(&out), "");
    insta::assert_snapshot!(err);
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(code(&fuzzyc(&[&"check"])), 2, "no FILE");
    assert_eq!(code(&fuzzyc(&[&"check", &"--bogus", &"x.fcl"])), 2);
    assert_eq!(
        code(&fuzzyc(&[&"check", &"--dialect", &"klingon", &"x.fcl"])),
        2
    );
    assert_eq!(code(&fuzzyc(&[&"check", &"--format", &"xml", &"x.fcl"])), 2);
    assert_eq!(code(&fuzzyc(&[&"frobnicate"])), 2);
    assert_eq!(code(&fuzzyc(&[])), 2);
    assert_eq!(
        code(&fuzzyc(&[&"fmt", &"--check", &"-o", &"o.fcl", &"x.fcl"])),
        2
    );
    assert_eq!(code(&fuzzyc(&[&"--help"])), 0);
}

#[test]
fn missing_file_is_a_clear_error() {
    let dir = Dir::new();
    let out = fuzzyc(&[&"check", &dir.path("nope.fcl")]);
    assert_eq!(code(&out), 1);
    let err = scrub(&stderr(&out), dir.0.path());
    assert!(
        err.starts_with("error: cannot read `<dir>/nope.fcl`: "),
        "{err}"
    );
}

#[test]
fn invalid_utf8_is_located() {
    let dir = Dir::new();
    let mut bytes = TIPPER.as_bytes().to_vec();
    bytes[TIPPER.find("cheap").unwrap()] = 0xC0;
    let out = fuzzyc(&[&"check", &dir.file("latin1.fcl", bytes)]);
    assert_eq!(code(&out), 1);
    let err = scrub(&stderr(&out), dir.0.path());
    assert!(
        err.contains("error[E0003]: file is not valid UTF-8"),
        "{err}"
    );
    assert!(err.contains("--> <dir>/latin1.fcl:13:10"), "{err}");
}

#[test]
fn json_format_is_one_object_per_diagnostic_on_stdout() {
    let dir = Dir::new();
    let out = fuzzyc(&[
        &"check",
        &"--format",
        &"json",
        &dir.file("broken.fcl", BROKEN),
    ]);
    assert_eq!(code(&out), 1);
    let text = stdout(&out);
    let objects: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("each line is JSON"))
        .collect();
    assert!(objects.len() >= 2, "both mistakes reported: {text}");
    for o in &objects {
        for key in [
            "file",
            "line",
            "column",
            "byte_start",
            "byte_end",
            "code",
            "severity",
            "message",
            "help",
        ] {
            assert!(o.get(key).is_some(), "{key} missing in {o}");
        }
    }
    let errors: Vec<_> = objects
        .iter()
        .filter(|o| o["severity"] == "error")
        .collect();
    assert!(errors.iter().any(|o| o["line"] == 21), "{text}");
    assert!(errors.iter().any(|o| o["line"] == 22), "{text}");
    let first = errors[0];
    let (s, e) = (
        first["byte_start"].as_u64().unwrap() as usize,
        first["byte_end"].as_u64().unwrap() as usize,
    );
    assert!(s <= e && e <= BROKEN.len());
}

#[test]
fn emit_ir_prints_pretty_json_for_clean_files() {
    let dir = Dir::new();
    for (name, text) in [("tipper.fcl", TIPPER), ("dimmer.fcl", DIMMER)] {
        let out = fuzzyc(&[&"check", &"--emit", &"ir", &dir.file(name, text)]);
        assert_eq!(code(&out), 0, "{}", stderr(&out));
        let json = stdout(&out);
        let value: serde_json::Value = serde_json::from_str(&json).expect("IR is JSON");
        assert!(value.get("blocks").is_some());
        insta::assert_snapshot!(format!("emit_ir_{name}"), json);
    }
}

#[test]
fn emit_ir_prints_nothing_when_any_file_has_errors() {
    let dir = Dir::new();
    let good = dir.file("tipper.fcl", TIPPER);
    let bad = dir.file("broken.fcl", BROKEN);
    let out = fuzzyc(&[&"check", &"--emit", &"ir", &good, &bad]);
    assert_eq!(code(&out), 1);
    assert_eq!(stdout(&out), "");
}

#[test]
fn dialect_can_be_forced() {
    let dir = Dir::new();
    let file = dir.file("dimmer.fcl", DIMMER);
    let out = fuzzyc(&[
        &"check",
        &"--dialect",
        &"fuzzylite",
        &"--emit",
        &"ir",
        &file,
    ]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let value: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(value["dialect"], "fuzzylite");
}

#[test]
fn check_reports_what_the_semantics_profile_cannot_evaluate() {
    let dir = Dir::new();
    // jFuzzyLogic syntax (TRIAN), no RANGE on the COG output: jFuzzyLogic estimates it.
    let file = dir.file(
        "tipper.fcl",
        TIPPER.replace("    RANGE := (0 .. 20);\n", ""),
    );
    let out = fuzzyc(&[&"check", &file]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    // The iec profile cannot: `check` says so as `eval` would (before, only `eval` did).
    for forced in [["--semantics", "iec"], ["--dialect", "iec"]] {
        let out = fuzzyc(&[&"check", &forced[0], &forced[1], &file]);
        let err = stderr(&out);
        assert_eq!(code(&out), 1, "{forced:?}: {err}");
        assert!(
            err.contains(
                "error[E0605]: output `tip` uses an integral defuzzifier but has no RANGE"
            ) && err.contains("tipper.fcl:6:5"),
            "{forced:?}: {err}"
        );
        let eval = fuzzyc(&[&"eval", &forced[0], &forced[1], &"--grid", &"2", &file]);
        assert!(stderr(&eval).contains("E0605"), "{}", stderr(&eval));
    }
}

#[test]
fn fmt_writes_canonical_iec_that_checks_clean() {
    let dir = Dir::new();
    let input = dir.file("dimmer.fcl", DIMMER);
    let out = fuzzyc(&[&"fmt", &input]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let formatted = stdout(&out);
    insta::assert_snapshot!(formatted);

    // The canonical text is formatted; the fuzzylite original is not.
    let canonical = dir.file("canonical.fcl", &formatted);
    assert_eq!(code(&fuzzyc(&[&"fmt", &"--check", &canonical])), 0);
    let not = fuzzyc(&[&"fmt", &"--check", &input]);
    assert_eq!(code(&not), 1);
    assert!(
        stderr(&not).contains("is not formatted"),
        "{}",
        stderr(&not)
    );

    // -o writes the same text, atomically (no temp file left behind).
    let target = dir.path("out.fcl");
    assert_eq!(code(&fuzzyc(&[&"fmt", &"-o", &target, &input])), 0);
    assert_eq!(std::fs::read_to_string(&target).unwrap(), formatted);
    let leftovers: Vec<_> = std::fs::read_dir(dir.0.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !["dimmer.fcl", "canonical.fcl", "out.fcl"].contains(&n.as_str()))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    let out = fuzzyc(&[&"check", &canonical]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
}

#[test]
fn fmt_renumbers_a_repeated_rule_number_and_says_so() {
    let dir = Dir::new();
    let input = dir.file(
        "twice.fcl",
        r#"FUNCTION_BLOCK twice
VAR_INPUT x : REAL; END_VAR
VAR_OUTPUT y : REAL; END_VAR
FUZZIFY x TERM lo := TRIAN 0 0 1; TERM hi := TRIAN 0 1 1; END_FUZZIFY
DEFUZZIFY y TERM lo := TRIAN 0 0 1; TERM hi := TRIAN 0 1 1;
  METHOD : COG; DEFAULT := 0; RANGE := (0 .. 1); END_DEFUZZIFY
RULEBLOCK r AND : MIN; ACT : MIN; ACCU : MAX;
  RULE 1 : IF x IS lo THEN y IS lo;
  RULE 1 : IF x IS hi THEN y IS hi;
END_RULEBLOCK
END_FUNCTION_BLOCK
"#,
    );
    // TRIAN makes this jFuzzyLogic, which accepts the repeat; iec refuses it.
    assert_eq!(code(&fuzzyc(&[&"check", &"--dialect", &"iec", &input])), 1);
    let out = fuzzyc(&[&"fmt", &input]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let formatted = stdout(&out);
    assert!(formatted.contains("RULE 1 : IF x IS lo"), "{formatted}");
    assert!(formatted.contains("RULE 2 : IF x IS hi"), "{formatted}");
    let err = stderr(&out);
    assert!(err.contains("warning[W0010]"), "{err}");
    assert!(
        err.contains(
            "note: the repeated `RULE 1` in RULEBLOCK r of `twice` is written as `RULE 2`"
        ),
        "{err}"
    );
    let canonical = dir.file("canonical.fcl", &formatted);
    let out = fuzzyc(&[&"check", &"--dialect", &"iec", &canonical]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
}

#[test]
fn fmt_refuses_files_with_errors_and_writes_nothing() {
    let dir = Dir::new();
    let target = dir.path("out.fcl");
    let out = fuzzyc(&[&"fmt", &"-o", &target, &dir.file("broken.fcl", BROKEN)]);
    assert_eq!(code(&out), 1);
    assert!(stderr(&out).contains("error["), "{}", stderr(&out));
    assert!(!target.exists());
}

#[test]
fn fmt_missing_file_and_unwritable_output() {
    let dir = Dir::new();
    assert_eq!(code(&fuzzyc(&[&"fmt", &dir.path("nope.fcl")])), 1);
    let input = dir.file("tipper.fcl", TIPPER);
    let out = fuzzyc(&[&"fmt", &"-o", &dir.path("no/such/dir/out.fcl"), &input]);
    assert_eq!(code(&out), 1);
    assert!(stderr(&out).contains("cannot write"), "{}", stderr(&out));
}

#[test]
fn warnings_alone_exit_0() {
    let dir = Dir::new();
    // `lavish` is never used by a rule: a warning, not an error.
    let text = TIPPER.replace(
        "    TERM generous := TRIAN 10 15 20;\n",
        "    TERM generous := TRIAN 10 15 20;\n    TERM lavish := TRIAN 15 20 20;\n",
    );
    let out = fuzzyc(&[&"check", &dir.file("warn.fcl", text)]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("warning[W0002]"), "{err}");
    assert!(err.contains("1 warning emitted"), "{err}");
    assert!(!err.contains("error"), "{err}");
}

#[test]
fn stdin_is_read_with_a_dash() {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_fuzzyc"))
        .args(["check", "--format", "json", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn fuzzyc");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(BROKEN.as_bytes())
        .expect("write stdin");
    let out = child.wait_with_output().expect("fuzzyc output");
    assert_eq!(code(&out), 1);
    let first: serde_json::Value =
        serde_json::from_str(stdout(&out).lines().next().expect("a diagnostic")).unwrap();
    assert_eq!(first["file"], "<stdin>");
}

#[test]
fn fmt_check_sees_a_bom() {
    let dir = Dir::new();
    let formatted = stdout(&fuzzyc(&[&"fmt", &dir.file("t.fcl", TIPPER)]));
    let mut bytes = b"\xEF\xBB\xBF".to_vec();
    bytes.extend_from_slice(formatted.as_bytes());
    let out = fuzzyc(&[&"fmt", &"--check", &dir.file("bom.fcl", bytes)]);
    assert_eq!(code(&out), 1);
    assert!(stderr(&out).contains("UTF-8 BOM"), "{}", stderr(&out));
}

#[test]
fn json_diagnostics_go_to_stderr_when_stdout_carries_the_ir() {
    let dir = Dir::new();
    let text = TIPPER.replace(
        "    TERM generous := TRIAN 10 15 20;\n",
        "    TERM generous := TRIAN 10 15 20;\n    TERM lavish := TRIAN 15 20 20;\n",
    );
    let file = dir.file("warn.fcl", text);
    let out = fuzzyc(&[&"check", &"--format", &"json", &"--emit", &"ir", &file]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let ir: serde_json::Value =
        serde_json::from_str(&stdout(&out)).expect("stdout is the IR alone");
    assert!(ir.get("blocks").is_some());
    let warning: serde_json::Value =
        serde_json::from_str(stderr(&out).lines().next().expect("a warning")).unwrap();
    assert_eq!(warning["code"], "W0002");
}
