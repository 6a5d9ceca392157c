//! IR snapshots of small fixtures that together use every construct of each dialect.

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

const IEC: &str = r#"
(* iec: points, singletons, hedges, NOT, IS NOT, parentheses, WITH, several conclusions,
   RANGE in the declaration, OPTION, RULETABLE *)
FUNCTION_BLOCK iec_all
VAR_INPUT
    err : REAL RANGE := (-1 .. 1);
    rate : REAL;
END_VAR
VAR_OUTPUT
    valve : REAL;
    lamp : REAL;
END_VAR
FUZZIFY err
    TERM neg := (-1, 1) (0, 0);
    TERM zero := (-1, 0) (0, 1) (1, 0);
    TERM pos := (0, 0) (1, 1);
END_FUZZIFY
FUZZIFY rate
    RANGE := (-2 .. 2);
    TERM slow := TRAPE -2 -2 -1 1;
    TERM fast := TRIAN -1 2 2;
END_FUZZIFY
DEFUZZIFY valve
    RANGE := (0 .. 1);
    TERM shut := (0, 1) (0.5, 0);
    TERM half := TRIAN 0 0.5 1;
    TERM open := (0.5, 0) (1, 1);
    METHOD : COA;
    DEFAULT := NC;
END_DEFUZZIFY
DEFUZZIFY lamp
    TERM off := 0;
    TERM on := 1;
    METHOD : COGS;
    DEFAULT := 0;
END_DEFUZZIFY
RULEBLOCK main
    AND : PROD;
    ACT : MIN;
    ACCU : MAX;
    RULE 1 : IF err IS neg OR err IS zero AND rate IS slow THEN valve IS shut, lamp IS on;
    RULE 2 : IF NOT (err IS pos OR rate IS fast) THEN valve IS half WITH 0.5;
    RULE 3 : IF err IS NOT very neg AND rate IS somewhat fast THEN valve IS open;
    RULE 4 : IF err IS extremely pos OR err IS seldom zero OR rate IS any slow THEN lamp IS off;
    RULETABLE IF err AND rate THEN valve WITH 0.8
             slow  fast ;
        neg  : shut  half ;
        pos  : open  _ ;
    END_RULETABLE
END_RULEBLOCK
OPTION
    RESOLUTION := 200;
END_OPTION
END_FUNCTION_BLOCK
"#;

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

const JFL: &str = r#"
/* jFuzzyLogic: every shape keyword, lower-case keywords, term points naming a variable,
   RANGE after a declaration, COGF, several blocks, equal AND/OR precedence */
function_block shapes
var_input
    x : real; RANGE := (0 .. 10);
    knee : real;
end_var
var_output
    y : real;
    z : real;
end_var
fuzzify x
    term a := trian 0 1 2;
    term b := trape 1 2 3 4;
    term c := gauss 5 1;
    term d := gauss2 4 1 6 2;
    term e := gbell 2 4 5;      // a b m
    term f := sigm 3 7;         // gain centre
    term g := dsigm 4 2 4 8;
    term h := cosine 2 5;       // half width, centre
    term i := (0, 0) (knee, 1) (10, 0);
    term j := 5;
end_fuzzify
defuzzify y
    range := (0 .. 10);
    term lo := singletons (1, 1) (2, 0.5);
    term hi := 8;
    method : cogs;
    default := 0;
end_defuzzify
defuzzify z
    term f1 := function (x * 0.5) + 2 * sin(knee) - 3 ^ 2;
    method : cogf;
    default := 0;
end_defuzzify
ruleblock r
    or : max;
    accu : sum;
    rule 1 : if x is a or x is b and x is c then y is lo;
    rule 2 : if x is d or x is e or x is f or x is g or x is h or x is i or x is j then y is hi, z is f1;
end_ruleblock
end_function_block

FUNCTION_BLOCK second
VAR_INPUT u : REAL; END_VAR
VAR_OUTPUT v : REAL; END_VAR
FUZZIFY u TERM t := TRIAN 0 1 2; END_FUZZIFY
DEFUZZIFY v TERM s := TRIAN 0 1 2; METHOD : MM; DEFAULT := 1; RANGE := (0 .. 2); END_DEFUZZIFY
RULEBLOCK r2 AND : MIN; ACCU : MAX; RULE 1 : IF u IS t THEN v IS s; END_RULEBLOCK
END_FUNCTION_BLOCK
"#;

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

const FUZZYLITE: &str = r#"# fuzzylite: class-name shapes with heights, ACCU in DEFUZZIFY, lower-case rules
% a percent comment line
FUNCTION_BLOCK lite

VAR_INPUT
  in1: REAL;
  in2: REAL;
END_VAR

VAR_OUTPUT
  out: REAL;
  ts: REAL;
END_VAR

FUZZIFY in1
  ENABLED : TRUE;
  RANGE := (0.000 .. 1.000);
  TERM a := Triangle 0.000 0.250 0.500 0.800;
  TERM b := Trapezoid 0.250 0.500 0.750 1.000
  TERM c := Rectangle 0.1 0.2;
  TERM d := Discrete 0.0 0.0 0.5 1.0 1.0 0.0;
  TERM e := Bell 0.5 0.2 3.0;
  TERM f := Cosine 0.5 0.4;
  TERM g := Gaussian 0.5 0.1;
  TERM h := GaussianProduct 0.4 0.1 0.6 0.1;
  TERM i := PiShape 0.1 0.3 0.6 0.9;
  TERM j := SigmoidDifference 0.2 20.0 20.0 0.8;
  TERM k := SigmoidProduct 0.2 20.0 -20.0 0.8;
  TERM l := Spike 0.5 1.0;
  TERM m := Binary 0.5 inf;
  TERM n := Concave 0.5 0.8;
  TERM o := Ramp 0.0 1.0;
  TERM p := Sigmoid 0.5 -20.0;
  TERM q := SShape 0.2 0.8;
  TERM r := ZShape 0.2 0.8;
  TERM s := Arc 0.0 1.0;
  TERM t := SemiEllipse 0.2 0.8 0.5;
END_FUZZIFY

FUZZIFY in2
  RANGE := (-inf .. inf);
  TERM low := Ramp 1.0 0.0;
  TERM high := Ramp 0.0 1.0;
END_FUZZIFY

DEFUZZIFY out
  ENABLED : TRUE;
  RANGE := (0.000 .. 1.000);
  LOCK : PREVIOUS, RANGE;
  TERM small := Triangle 0.0 0.0 0.5;
  TERM big := Function lt(x, 0.5) * 0 + ge(x, 0.5) * (2 * x - 1);
  METHOD : MM;
  ACCU : MAX;
  DEFAULT := nan;
END_DEFUZZIFY

DEFUZZIFY ts
  RANGE := (0.000 .. 0.000);
  TERM k := 0.5;
  TERM c := Constant -1.5;
  TERM lin := Linear 1.0 -2.0 0.5;
  METHOD :
  DEFAULT := nan | NC;
END_DEFUZZIFY

RULEBLOCK
  AND : MIN;
  OR : MAX;
  ACT : MIN;
  RULE 1 : if in1 is a or in1 is b and in2 is low then out is very small and ts is k with 0.5
  RULE 2 : if in1 is not c or in1 is extremely d or in1 is somewhat e or in1 is seldom f then out is big
  RULE 3 : if in1 is g or in1 is h or in1 is i or in1 is j or in1 is k or in1 is l then ts is c
  RULE 4 : if in1 is m or in1 is n or in1 is o or in1 is p or in1 is q or in1 is r then ts is lin
  RULE 5 : if in1 is s or in1 is t or in2 is high then out is small
  RULE 6 : if in2 is any then ts is k
END_RULEBLOCK

END_FUNCTION_BLOCK
"#;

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
