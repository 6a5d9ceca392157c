//! `compile(fmt(x))` gives the same IR as `compile(x)` (spans and dialect aside) for every
//! corpus file, and `fmt` is idempotent. The only IR change allowed is the renumbering of a
//! repeated rule number (jFuzzyLogic accepts it, iec does not), which `fmt` announces. Files
//! that do not compile and files that are renumbered are listed by name below: the test fails
//! if the lists are out of date in either direction, so nothing is skipped silently.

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

/// Files that repeat a rule number (jFuzzyLogic accepts it), which `fmt` renumbers.
const RENUMBERED: &[&str] = &[
    "jfuzzylogic/fcl/qualify.fcl",
    "jfuzzylogic/fcl/qualify_optimized.fcl",
];

/// `module` with the renumberings `fmt` announces applied, after checking they touch only
/// repeated numbers and leave every number in each rule block unique.
fn renumbered(module: &Module) -> Module {
    let mut module = module.clone();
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
    let again = match front::compile(&source, &iec()) {
        Ok(checked) => checked.module,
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
    // Read without forcing the dialect, as a user's `fuzzyc check` would: the same IR.
    match front::compile(&source, &FrontOptions::default()) {
        Ok(detected) if comparable(&detected.module) == b => {}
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
    for (name, text) in [
        ("iec", CONSTRUCTS_IEC),
        ("jfl", CONSTRUCTS_JFL),
        ("lite", CONSTRUCTS_LITE),
    ] {
        match round_trip(name, text.as_bytes()) {
            Outcome::Ok => {}
            Outcome::NotCompiling => panic!("{name}: the fixture does not compile"),
            Outcome::Failed(why) => panic!("{name}: {why}"),
        }
    }
}

const CONSTRUCTS_IEC: &str = r#"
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

const CONSTRUCTS_JFL: &str = r#"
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

const CONSTRUCTS_LITE: &str = r#"# fuzzylite: class-name shapes with heights, ACCU in DEFUZZIFY, lower-case rules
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
  RANGE := (-2.000 .. 2.000);
  TERM k := 0.5;
  TERM c := Constant -1.5;
  TERM lin := Linear 1.0 -2.0 0.5;
  METHOD : COGS;
  ACCU : MAX;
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
