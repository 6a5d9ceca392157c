//! `compile(fmt(x))` gives the same IR as `compile(x)` (spans and dialect aside) for every
//! corpus file, and `fmt` is idempotent. Files that do not compile, and files whose round trip
//! is pending a grammar addition in the front end, are listed by name below: the test fails if
//! the lists are out of date in either direction, so nothing is skipped silently.

mod common;

use common::{compile_bytes, corpus};
use fuzzyc::diag::{self, SourceFile};
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::ir::{Dialect, Module};

/// Corpus files that do not compile (known-defective peer files, `fcl-language.md` §1).
const NOT_COMPILING: &[&str] = &[
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/juggler.fcl",
    "jfuzzylogic/tests/junit1.fcl",
    "jfuzzylogic/tests/junit2.fcl",
];

/// Files whose round trip is pending a decision or grammar addition requested in
/// `NOTES-diagfmt-to-front.md` (items 11 and 12), with the reason.
const PENDING: &[&str] = &[
    // No ACCU anywhere (IR `accu: None`), which iec rejects (E0305); the writer emits
    // `ACCU : NONE;`, which the iec dialect does not accept yet.
    "fuzzylite/cpp/examples/hybrid/tipper.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/SimpleDimmer.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/approximation.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/fpeaks.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/invkine1.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/invkine2.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/membrn1.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/membrn2.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/slbb.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/slcp.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/slcp1.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/slcpp1.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/sltbu_fl.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/sugeno1.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/tanksg.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/tippersg.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/octave/cubic_approximator.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/octave/heart_disease_risk.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/octave/linear_tip_calculator.fcl",
    "fuzzylite/cpp/examples/takagi-sugeno/octave/sugeno_tip_calculator.fcl",
    "fuzzylite/cpp/examples/tsukamoto/tsukamoto.fcl",
    "fuzzylite/derived/terms/constant.fcl",
    "fuzzylite/derived/terms/linear.fcl",
    "jfuzzylogic/fcl/cinthia.fcl",
    "jfuzzylogic/tests/junit_functions.fcl",
    // `RULE 12` twice: jFuzzyLogic accepts it, iec rejects it (E0105); renumbering would
    // change the IR.
    "jfuzzylogic/fcl/qualify.fcl",
    "jfuzzylogic/fcl/qualify_optimized.fcl",
];

/// The IR with spans and dialect erased, as JSON (which also makes NaN comparable).
fn comparable(module: &Module) -> serde_json::Value {
    let mut module = module.clone();
    module.dialect = Dialect::Iec;
    module.spans.clear();
    serde_json::to_value(&module).expect("the IR serialises")
}

fn iec() -> FrontOptions {
    FrontOptions {
        dialect: Some(Dialect::Iec),
    }
}

enum Outcome {
    NotCompiling,
    Pending(String),
    Ok,
}

fn round_trip(name: &str, bytes: &[u8]) -> Outcome {
    let (_, result) = compile_bytes(name, bytes, &FrontOptions::default());
    let Ok(original) = result else {
        return Outcome::NotCompiling;
    };
    let formatted = fuzzyc::fmt::to_iec(&original.module);
    let source = SourceFile::new(format!("fmt({name})"), formatted.clone());
    let again = match front::compile(&source, &iec()) {
        Ok(checked) => checked.module,
        Err(diagnostics) => {
            let shown = diag::render_text(&source, &diagnostics, &diag::RenderOptions::default());
            return Outcome::Pending(format!("fmt output does not compile:\n{shown}"));
        }
    };
    let (a, b) = (comparable(&original.module), comparable(&again));
    if a != b {
        let a = serde_json::to_string_pretty(&a).unwrap_or_default();
        let b = serde_json::to_string_pretty(&b).unwrap_or_default();
        let first = a
            .lines()
            .zip(b.lines())
            .enumerate()
            .find(|(_, (x, y))| x != y)
            .map(|(i, (x, y))| format!("IR line {}: `{}` became `{}`", i + 1, x.trim(), y.trim()))
            .unwrap_or_else(|| "IR lengths differ".to_owned());
        return Outcome::Pending(format!("IR differs after fmt: {first}\n{formatted}"));
    }
    // Read without forcing the dialect, as a user's `fuzzyc check` would: the same IR.
    match front::compile(&source, &FrontOptions::default()) {
        Ok(detected) if comparable(&detected.module) == b => {}
        Ok(detected) => {
            return Outcome::Pending(format!(
                "IR differs when fmt output is read as {:?} (detected)",
                detected.module.dialect
            ));
        }
        Err(_) => {
            return Outcome::Pending("fmt output does not compile when detected".to_owned());
        }
    }
    let twice = fuzzyc::fmt::to_iec(&again);
    if twice != formatted {
        return Outcome::Pending("fmt is not idempotent".to_owned());
    }
    Outcome::Ok
}

#[test]
fn every_corpus_file_round_trips_through_fmt() {
    let mut not_compiling = Vec::new();
    let mut pending = Vec::new();
    let mut ok = 0;
    for (name, bytes) in corpus() {
        match round_trip(&name, &bytes) {
            Outcome::NotCompiling => not_compiling.push(name),
            Outcome::Pending(why) => pending.push((name, why)),
            Outcome::Ok => ok += 1,
        }
    }
    eprintln!(
        "fmt round trip: {ok} ok, {} pending, {} not compiling",
        pending.len(),
        not_compiling.len()
    );
    for (name, why) in &pending {
        let reason = why
            .lines()
            .find(|l| l.starts_with("error") || l.starts_with("IR") || l.starts_with("fmt is"))
            .unwrap_or_default();
        eprintln!("pending: {name}: {reason}");
    }
    for name in &not_compiling {
        eprintln!("not compiling: {name}");
    }
    let mut problems = Vec::new();
    for name in &not_compiling {
        if !NOT_COMPILING.contains(&name.as_str()) {
            problems.push(format!(
                "{name} does not compile (not listed in NOT_COMPILING)"
            ));
        }
    }
    for name in NOT_COMPILING {
        if !not_compiling.iter().any(|n| n == name) {
            problems.push(format!("{name} compiles now: remove it from NOT_COMPILING"));
        }
    }
    for (name, why) in &pending {
        if !PENDING.contains(&name.as_str()) {
            problems.push(format!("{name}: {why}"));
        }
    }
    for name in PENDING {
        if !pending.iter().any(|(n, _)| n == name) {
            problems.push(format!("{name} round-trips now: remove it from PENDING"));
        }
    }
    assert!(
        problems.is_empty(),
        "{} problem(s):\n{}",
        problems.len(),
        problems.join("\n\n")
    );
    assert!(ok >= 1, "no file round-trips at all");
}

#[test]
fn formatted_text_is_a_fixed_point() {
    let text = r#"FUNCTION_BLOCK t
VAR_INPUT x : REAL; END_VAR
VAR_OUTPUT y : REAL; END_VAR
FUZZIFY x TERM lo := (0,1) (1,0); TERM hi := (0,0) (1,1); END_FUZZIFY
DEFUZZIFY y TERM lo := TRIAN 0 0.25 0.5; TERM hi := TRIAN 0.5 0.75 1;
  METHOD : COG; DEFAULT := 0; RANGE := (0 .. 1); END_DEFUZZIFY
RULEBLOCK r AND : MIN; ACT : MIN; ACCU : MAX;
  RULE 1 : IF x IS lo OR x IS NOT hi AND x IS hi THEN y IS lo;
  RULE 2 : IF NOT (x IS hi) THEN y IS hi WITH 0.5;
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;
    let checked = front::compile(&SourceFile::new("t.fcl", text), &FrontOptions::default())
        .unwrap_or_else(|d| panic!("{d:?}"));
    let once = fuzzyc::fmt::to_iec(&checked.module);
    insta::assert_snapshot!(once);
    let again = front::compile(&SourceFile::new("once.fcl", once.as_str()), &iec())
        .unwrap_or_else(|d| panic!("{d:?}"));
    assert_eq!(comparable(&checked.module), comparable(&again.module));
    assert_eq!(fuzzyc::fmt::to_iec(&again.module), once);
}
