//! `compile(fmt(x))` gives the same IR as `compile(x)` (spans and dialect aside) for every
//! corpus file, with no warning `x` did not have, and `fmt` is idempotent. The only IR changes
//! allowed are the renumbering of a repeated rule number (jFuzzyLogic accepts it, iec does
//! not) and a name for an unnamed rule block, which `fmt` announces. Files
//! that do not compile and files that are renumbered are listed by name below: the test fails
//! if the lists are out of date in either direction, so nothing is skipped silently.

mod common;

use common::{compile_bytes, constructs, corpus};
use fuzzyc::diag::{self, SourceFile};
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::ir::{Dialect, Module};

/// Corpus files that do not compile (known-defective peer files, `docs/language.md` §9).
const NOT_COMPILING: &[&str] = &[
    "fuzzylite/cpp/examples/takagi-sugeno/matlab/juggler.fcl",
    "jfuzzylogic/tests/junit1.fcl",
    "jfuzzylogic/tests/junit2.fcl",
];

/// Files that repeat a rule number (jFuzzyLogic accepts it), which `fmt` renumbers.
const RENUMBERED: &[&str] = &[
    "jfuzzylogic/fcl/qualify.fcl",
    "jfuzzylogic/fcl/qualify_optimized.fcl",
];

/// `module` with the renumberings `fmt` announces applied, after checking they touch only
/// repeated numbers and leave every number in each rule block unique.
fn renumbered(module: &Module) -> Module {
    let mut module = module.clone();
    // The names fmt gives unnamed rule blocks (after the renumberings, which name them as
    // the source does).
    let namings = fuzzyc::fmt::namings(&module);
    for r in fuzzyc::fmt::renumberings(&module) {
        let block = module
            .blocks
            .iter_mut()
            .find(|b| b.name == r.block)
            .expect("renumbering names a block");
        let handle = block
            .rule_blocks
            .handles()
            .find(|&h| block.rule_blocks[h].name == r.rule_block)
            .expect("renumbering names a rule block");
        let rules = &mut block.rule_blocks.get_mut(handle).rules;
        assert_eq!(rules[r.index].number, Some(r.from));
        assert!(
            rules[..r.index].iter().any(|x| x.number == Some(r.from)),
            "{r:?} renumbers a first use"
        );
        assert!(
            rules.iter().all(|x| x.number != Some(r.to)),
            "{r:?} reuses a number"
        );
        rules[r.index].number = Some(r.to);
    }
    for n in namings {
        let block = module
            .blocks
            .iter_mut()
            .find(|b| b.name == n.block)
            .expect("naming names a block");
        let handle = block
            .rule_blocks
            .handles()
            .nth(n.index)
            .expect("naming names a rule block");
        let rule_block = block.rule_blocks.get_mut(handle);
        assert_eq!(rule_block.name, None, "{n:?} renames a named block");
        rule_block.name = Some(n.name);
    }
    module
}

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
    Failed(String),
    Ok,
}

fn round_trip(name: &str, bytes: &[u8]) -> Outcome {
    let (_, result) = compile_bytes(name, bytes, &FrontOptions::default());
    let Ok(original) = result else {
        return Outcome::NotCompiling;
    };
    let formatted = fuzzyc::fmt::to_iec(&original.module);
    let source = SourceFile::new(format!("fmt({name})"), formatted.clone());
    let (again, iec_warnings) = match front::compile(&source, &iec()) {
        Ok(checked) => (checked.module, checked.warnings),
        Err(diagnostics) => {
            let shown = diag::render_text(&source, &diagnostics, &diag::RenderOptions::default());
            return Outcome::Failed(format!("fmt output does not compile:\n{shown}"));
        }
    };
    let renumbering = fuzzyc::fmt::renumberings(&original.module);
    assert_eq!(
        !renumbering.is_empty(),
        RENUMBERED.contains(&name),
        "{name}: RENUMBERED is out of date ({renumbering:?})"
    );
    let (a, b) = (
        comparable(&renumbered(&original.module)),
        comparable(&again),
    );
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
        return Outcome::Failed(format!("IR differs after fmt: {first}\n{formatted}"));
    }
    // Read without forcing the dialect, as a user's `fuzzyc check` would: the same IR, and no
    // warning the original did not have (read as iec or as detected).
    match front::compile(&source, &FrontOptions::default()) {
        Ok(detected) if comparable(&detected.module) == b => {
            let had: std::collections::BTreeSet<&str> =
                original.warnings.iter().map(|d| d.code).collect();
            let new: Vec<&str> = iec_warnings
                .iter()
                .chain(&detected.warnings)
                .map(|d| d.code)
                .filter(|c| !had.contains(c))
                .collect();
            if !new.is_empty() {
                return Outcome::Failed(format!("fmt output has new warnings {new:?}"));
            }
        }
        Ok(detected) => {
            return Outcome::Failed(format!(
                "IR differs when fmt output is read as {:?} (detected)",
                detected.module.dialect
            ));
        }
        Err(_) => {
            return Outcome::Failed("fmt output does not compile when detected".to_owned());
        }
    }
    let twice = fuzzyc::fmt::to_iec(&again);
    if twice != formatted {
        return Outcome::Failed("fmt is not idempotent".to_owned());
    }
    Outcome::Ok
}

#[test]
fn every_corpus_file_round_trips_through_fmt() {
    let mut not_compiling = Vec::new();
    let mut failed = Vec::new();
    let mut ok = 0;
    for (name, bytes) in corpus() {
        match round_trip(&name, &bytes) {
            Outcome::NotCompiling => not_compiling.push(name),
            Outcome::Failed(why) => failed.push((name, why)),
            Outcome::Ok => ok += 1,
        }
    }
    eprintln!(
        "fmt round trip: {ok} ok, {} failed, {} not compiling",
        failed.len(),
        not_compiling.len()
    );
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
    for (name, why) in &failed {
        problems.push(format!("{name}: {why}"));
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

/// Every construct of each dialect (the front end's IR fixtures, with the fuzzylite one made
/// representable in iec: a non-empty `RANGE`, a `METHOD` and an `ACCU` for its Takagi-Sugeno
/// output) survives `fmt` exactly.
#[test]
fn every_construct_round_trips() {
    let lite = constructs::FUZZYLITE
        .replace("RANGE := (0.000 .. 0.000)", "RANGE := (-2.000 .. 2.000)")
        .replace("METHOD :\n", "METHOD : COGS;\n  ACCU : MAX;\n");
    assert_ne!(
        lite,
        constructs::FUZZYLITE,
        "the fuzzylite fixture changed shape"
    );
    for (name, text) in [
        ("iec", constructs::IEC),
        ("jfl", constructs::JFL),
        ("lite", lite.as_str()),
    ] {
        match round_trip(name, text.as_bytes()) {
            Outcome::Ok => {}
            Outcome::NotCompiling => panic!("{name}: the fixture does not compile"),
            Outcome::Failed(why) => panic!("{name}: {why}"),
        }
    }
}

/// A `RULETABLE` of `n` × `n` cells (every cell filled, a rotation of the output terms), with
/// `n` triangles per input and `n` singletons on the output.
fn square_rule_table(n: usize) -> String {
    use std::fmt::Write as _;
    let mut text = String::from(
        "FUNCTION_BLOCK big\nVAR_INPUT e : REAL; d : REAL; END_VAR\nVAR_OUTPUT u : REAL; END_VAR\n",
    );
    for var in ["e", "d"] {
        let _ = writeln!(text, "FUZZIFY {var} RANGE := (0 .. {});", n - 1);
        for i in 0..n {
            let _ = writeln!(
                text,
                "TERM {var}{i} := TRIAN {} {i} {};",
                i as i64 - 1,
                i + 1
            );
        }
        text.push_str("END_FUZZIFY\n");
    }
    let _ = writeln!(text, "DEFUZZIFY u RANGE := (0 .. {});", n - 1);
    for i in 0..n {
        let _ = writeln!(text, "TERM u{i} := {i};");
    }
    text.push_str("METHOD : COGS; DEFAULT := 0; END_DEFUZZIFY\n");
    text.push_str("RULEBLOCK r AND : MIN; ACT : MIN; ACCU : MAX;\nRULETABLE IF e AND d THEN u\n");
    for j in 0..n {
        let _ = write!(text, " d{j}");
    }
    text.push_str(" ;\n");
    for i in 0..n {
        let _ = write!(text, "e{i} :");
        for j in 0..n {
            let _ = write!(text, " u{}", (i + j) % n);
        }
        text.push_str(" ;\n");
    }
    text.push_str("END_RULETABLE\nEND_RULEBLOCK\nEND_FUNCTION_BLOCK\n");
    text
}

/// A 200 × 200 table (40 000 rules) is written back as one `RULETABLE` that reads back to the
/// same IR. `fmt` finds the table in one pass over the rules (`Table::longest_prefix`, constant
/// work per rule), so this costs about what `check` does.
#[test]
fn a_200_by_200_rule_table_round_trips() {
    let text = square_rule_table(200);
    let checked = front::compile(&SourceFile::new("big.fcl", text), &iec())
        .unwrap_or_else(|d| panic!("{d:?}"));
    assert_eq!(
        checked.module.blocks[0]
            .rule_blocks
            .iter()
            .next()
            .map(|(_, rb)| rb.rules.len()),
        Some(40_000)
    );
    let formatted = fuzzyc::fmt::to_iec(&checked.module);
    assert_eq!(
        formatted.matches("RULETABLE IF e AND d THEN u").count(),
        1,
        "{formatted}"
    );
    let again = front::compile(&SourceFile::new("fmt(big.fcl)", formatted.as_str()), &iec())
        .unwrap_or_else(|d| panic!("{d:?}"));
    assert_eq!(comparable(&checked.module), comparable(&again.module));
    assert_eq!(fuzzyc::fmt::to_iec(&again.module), formatted);
}
