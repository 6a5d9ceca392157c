//! IR snapshots of small fixtures that together use every construct of each dialect.

mod common;

use common::constructs::{FUZZYLITE, IEC, JFL};
use fuzzyc::diag::SourceFile;
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::ir::{Antecedent, Dialect, Module, Shape, Value};

fn compile(text: &str) -> (Module, Vec<&'static str>) {
    let source = SourceFile {
        name: "fixture.fcl".into(),
        text: text.into(),
    };
    match front::compile(&source, &FrontOptions::default()) {
        Ok(c) => (c.module, c.warnings.iter().map(|d| d.code).collect()),
        Err(ds) => panic!(
            "fixture does not compile:\n{}",
            ds.iter()
                .map(|d| format!("{} {} {:?}", d.code, d.message, &text[d.span().range()]))
                .collect::<Vec<_>>()
                .join("\n")
        ),
    }
}

#[test]
fn iec_constructs() {
    let (m, warnings) = compile(IEC);
    assert_eq!(m.dialect, Dialect::Iec);
    assert_eq!(warnings, ["W0007"], "only the lone empty table cell warns");
    let rb = &m.blocks[0].rule_blocks.as_slice()[0];
    // AND binds tighter than OR in iec: rule 1 is `neg OR (zero AND slow)`.
    assert!(
        matches!(&rb.rules[0].antecedent, Antecedent::Or { rhs, .. } if matches!(**rhs, Antecedent::And { .. }))
    );
    // Table rules come after the explicit ones and keep their cell spans.
    assert_eq!(rb.rules.len(), 7);
    assert_eq!(m.spans[0].rules[0].len(), 7);
    let cell = m.spans[0].rules[0][6];
    assert_eq!(&IEC[cell.range()], "open");
    insta::assert_json_snapshot!(m);
}

#[test]
fn jfuzzylogic_constructs() {
    let (m, warnings) = compile(JFL);
    assert_eq!(m.dialect, Dialect::Jfuzzylogic);
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(m.blocks.len(), 2);
    let b = &m.blocks[0];
    let shape = |name: &str| {
        b.terms
            .iter()
            .find(|(_, t)| t.name == name)
            .map(|(_, t)| t.shape.clone())
            .expect("term")
    };
    assert_eq!(
        shape("e"),
        Shape::Bell {
            center: Value::Const(5.0),
            width: Value::Const(2.0),
            slope: Value::Const(4.0)
        }
    );
    assert_eq!(
        shape("f"),
        Shape::Sigmoid {
            inflection: Value::Const(7.0),
            slope: Value::Const(3.0)
        }
    );
    assert_eq!(
        shape("h"),
        Shape::Cosine {
            center: Value::Const(5.0),
            width: Value::Const(4.0)
        }
    );
    // Equal precedence, left to right: rule 1 is `(a OR b) AND c`.
    let rb = &b.rule_blocks.as_slice()[0];
    assert!(
        matches!(&rb.rules[0].antecedent, Antecedent::And { lhs, .. } if matches!(**lhs, Antecedent::Or { .. }))
    );
    insta::assert_json_snapshot!(m);
}

#[test]
fn fuzzylite_constructs() {
    let (m, warnings) = compile(FUZZYLITE);
    assert_eq!(m.dialect, Dialect::Fuzzylite);
    assert!(warnings.is_empty(), "{warnings:?}");
    let b = &m.blocks[0];
    let rb = &b.rule_blocks.as_slice()[0];
    // The rule-level `with` weighs both conclusions.
    assert!(rb.rules[0].consequents.iter().all(|c| c.weight == 0.5));
    insta::assert_json_snapshot!(m);
}

#[test]
fn forced_dialect_changes_precedence() {
    let text = IEC.replace(
        "RULETABLE IF err AND rate THEN valve WITH 0.8",
        "RULETABLE IF err AND rate THEN valve",
    );
    let source = SourceFile {
        name: "f.fcl".into(),
        text,
    };
    let options = FrontOptions {
        dialect: Some(Dialect::Jfuzzylogic),
    };
    let m = front::compile(&source, &options).expect("compiles").module;
    assert_eq!(m.dialect, Dialect::Jfuzzylogic);
    let rb = &m.blocks[0].rule_blocks.as_slice()[0];
    assert!(
        matches!(&rb.rules[0].antecedent, Antecedent::And { lhs, .. } if matches!(**lhs, Antecedent::Or { .. }))
    );
}

#[test]
fn final_with_weighs_the_rule_and_hedges_mix_with_not() {
    let text = r#"FUNCTION_BLOCK w
VAR_INPUT x : REAL; END_VAR
VAR_OUTPUT a : REAL; b : REAL; c : REAL; END_VAR
FUZZIFY x TERM t := (0, 0) (1, 1); END_FUZZIFY
DEFUZZIFY a TERM p := 1; METHOD : COGS; DEFAULT := 0; END_DEFUZZIFY
DEFUZZIFY b TERM p := 1; METHOD : COGS; DEFAULT := 0; END_DEFUZZIFY
DEFUZZIFY c TERM p := 1; METHOD : COGSS; DEFAULT := 0; END_DEFUZZIFY
RULEBLOCK r
    ACCU : NONE;
    RULE 1 : IF x IS very NOT t THEN a IS p, b IS p WITH 0.5;
    RULE 2 : IF x IS NOT somewhat t THEN a IS p WITH 0.25, b IS p, c IS p WITH 0.75;
    IF x IS t THEN c IS p;
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;
    let (m, warnings) = compile(text);
    assert!(warnings.is_empty(), "{warnings:?}");
    let b = &m.blocks[0];
    let rb = &b.rule_blocks.as_slice()[0];
    assert_eq!(rb.accu, None, "ACCU : NONE is no ACCU");
    let weights = |i: usize| {
        rb.rules[i]
            .consequents
            .iter()
            .map(|c| c.weight)
            .collect::<Vec<_>>()
    };
    assert_eq!(weights(0), [0.5, 0.5]);
    assert_eq!(weights(1), [0.25, 0.75, 0.75]);
    assert_eq!(rb.rules[2].number, None);
    use fuzzyc::ir::{DefuzzMethod, Hedge};
    let hedges = |i: usize| match &rb.rules[i].antecedent {
        Antecedent::Is { hedges, .. } => hedges.clone(),
        other => panic!("{other:?}"),
    };
    assert_eq!(hedges(0), [Hedge::Very, Hedge::Not]);
    assert_eq!(hedges(1), [Hedge::Not, Hedge::Somewhat]);
    let c = b.variable("c").expect("c");
    assert_eq!(
        b.variables[c].defuzz.as_ref().and_then(|d| d.method),
        Some(DefuzzMethod::WeightedSum)
    );
}
