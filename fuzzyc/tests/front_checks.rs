//! Every check of the front end: its code, severity and primary span.

use fuzzyc::diag::{Diagnostic, Severity, SourceFile};
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::ir::Dialect;

const GOOD: &str = r#"FUNCTION_BLOCK t
VAR_INPUT x : REAL; END_VAR
VAR_OUTPUT y : REAL; END_VAR
FUZZIFY x
  RANGE := (0 .. 10);
  TERM lo := TRIAN 0 0 6;
  TERM hi := (5, 0) (10, 1);
END_FUZZIFY
DEFUZZIFY y
  RANGE := (0 .. 1);
  TERM a := TRIAN 0 0 1;
  TERM b := TRIAN 0 1 1;
  METHOD : COG;
  DEFAULT := 0;
END_DEFUZZIFY
RULEBLOCK r
  AND : MIN;
  ACCU : MAX;
  RULE 1 : IF x IS lo THEN y IS a;
  RULE 2 : IF x IS hi THEN y IS b;
END_RULEBLOCK
END_FUNCTION_BLOCK
"#;

/// Diagnostics of `text` read as iec (the fixture's TRIAN alone would make it jFuzzyLogic).
fn diagnostics(text: &str) -> Vec<Diagnostic> {
    diagnostics_in(text, Some(Dialect::Iec))
}

fn diagnostics_in(text: &str, dialect: Option<Dialect>) -> Vec<Diagnostic> {
    let source = SourceFile {
        name: "t.fcl".into(),
        text: text.into(),
    };
    match front::compile(&source, &FrontOptions { dialect }) {
        Ok(c) => c.warnings,
        Err(ds) => ds,
    }
}

/// Replaces `from` (which must occur) by `to` in the good fixture.
fn edit(pairs: &[(&str, &str)]) -> String {
    let mut text = GOOD.to_string();
    for (from, to) in pairs {
        assert!(text.contains(from), "fixture lacks {from:?}");
        text = text.replacen(from, to, 1);
    }
    text
}

/// Asserts that `text` reports `code` with its primary span on `spanned`.
#[track_caller]
fn expect(text: &str, code: &str, severity: Severity, spanned: &str) {
    expect_in(text, Some(Dialect::Iec), code, severity, spanned);
}

#[track_caller]
fn expect_in(text: &str, dialect: Option<Dialect>, code: &str, severity: Severity, spanned: &str) {
    let ds = diagnostics_in(text, dialect);
    let found = ds
        .iter()
        .any(|d| d.code == code && d.severity == severity && &text[d.span().range()] == spanned);
    assert!(
        found,
        "expected {code} on {spanned:?}, got:\n{}",
        ds.iter()
            .map(|d| format!(
                "{} {:?} {} on {:?}",
                d.code,
                d.severity,
                d.message,
                &text[d.span().range()]
            ))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

use Severity::{Error as E, Warning as W};

#[test]
fn good_fixture_is_clean() {
    assert!(diagnostics(GOOD).is_empty(), "{:?}", diagnostics(GOOD));
}

#[test]
fn syntax_errors() {
    expect(&edit(&[("x IS hi", "x IZ hi")]), "E0001", E, "IZ");
    let t = edit(&[("RULE 2", "(* RULE 2")]);
    expect(&t, "E0002", E, "(*");
    expect(
        &edit(&[("TRIAN 0 0 6;", "TRIAN 0 0 6")]),
        "E0005",
        E,
        "TERM lo := TRIAN 0 0 6",
    );
    // jFuzzyLogic's parser inserts the `;` and reads on: a warning, and the same IR.
    expect_in(
        &edit(&[("TRIAN 0 0 6;", "TRIAN 0 0 6")]),
        Some(Dialect::Jfuzzylogic),
        "W0012",
        W,
        "TERM lo := TRIAN 0 0 6",
    );
    let jfl = |text: &str| {
        let source = SourceFile {
            name: "t.fcl".into(),
            text: text.into(),
        };
        let options = FrontOptions {
            dialect: Some(Dialect::Jfuzzylogic),
        };
        front::compile(&source, &options).unwrap().module.blocks
    };
    assert_eq!(jfl(&edit(&[("TRIAN 0 0 6;", "TRIAN 0 0 6")])), jfl(GOOD));
    expect(
        &edit(&[("TRIAN 0 1 1", "TRIAN 0 1.2.3 1")]),
        "E0006",
        E,
        "1.2.3",
    );
    expect(&edit(&[("END_RULEBLOCK\n", "")]), "E0007", E, "RULEBLOCK r");
    expect(
        &edit(&[("END_FUZZIFY", "END_FUZIFY")]),
        "E0001",
        E,
        "END_FUZIFY",
    );
    expect(
        &edit(&[("METHOD : COG;", "")])
            .replace("RANGE := (0 .. 10);", "RANGE := (0 .. 10); METHOD : COG;"),
        "E0008",
        E,
        "METHOD : COG;",
    );
    expect("", "E0004", E, "");
    expect("\u{1}\u{2}\u{3}", "E0001", E, "\u{1}");
}

#[test]
fn misspelt_keyword_gets_a_hint() {
    let t = edit(&[("x IS hi", "x IZ hi")]);
    let ds = diagnostics(&t);
    let d = ds.iter().find(|d| d.code == "E0001").expect("syntax error");
    assert_eq!(d.message, "expected `IS`, found `IZ`");
}

#[test]
fn name_errors() {
    expect(&edit(&[("IF x IS lo", "IF z IS lo")]), "E0101", E, "z");
    expect(&edit(&[("y IS b", "y IS c")]), "E0102", E, "c");
    expect(
        &edit(&[("VAR_OUTPUT y : REAL;", "VAR_OUTPUT y : REAL; x : REAL;")]),
        "E0103",
        E,
        "x",
    );
    expect(
        &edit(&[("TERM b := TRIAN 0 1 1", "TERM a := TRIAN 0 1 1")]),
        "E0104",
        E,
        "a",
    );
    expect(&edit(&[("RULE 2", "RULE 1")]), "E0105", E, "1");
    expect(&edit(&[("DEFUZZIFY y", "DEFUZZIFY x")]), "E0106", E, "x");
    expect(
        &edit(&[(
            "END_FUNCTION_BLOCK",
            "FUZZIFY x TERM z := 1; END_FUZZIFY END_FUNCTION_BLOCK",
        )]),
        "E0107",
        E,
        "FUZZIFY x",
    );
    expect(&edit(&[("THEN y IS a", "THEN x IS lo")]), "E0108", E, "x");
    expect(
        &edit(&[("TRIAN 0 0 1", "TRIANGLE 0 0 1")]),
        "E0109",
        E,
        "TRIANGLE",
    );
    expect(
        &edit(&[("TRIAN 0 0 1", "TRIAN 0 1")]),
        "E0110",
        E,
        "TRIAN 0 1",
    );
}

#[test]
fn shape_errors() {
    expect(
        &edit(&[("TRIAN 0 0 6", "TRIAN 6 0 1")]),
        "E0201",
        E,
        "TRIAN 6 0 1",
    );
    expect(&edit(&[("(10, 1)", "(10, 1.5)")]), "E0202", E, "1.5");
    expect(
        &edit(&[("(5, 0) (10, 1)", "(5, 0) (10, 1) (9, 1)")]),
        "E0203",
        E,
        "9",
    );
    expect(&edit(&[("TRIAN 0 0 6", "GAUSS 3 0")]), "E0204", E, "0");
    expect(
        &edit(&[("(0 .. 10)", "(10 .. 0)")]),
        "E0205",
        E,
        "(10 .. 0)",
    );
    expect(
        &edit(&[("TRIAN 0 0 6", "TRIAN 0 nan 6")]),
        "E0206",
        E,
        "nan",
    );
    expect(&edit(&[("y IS b;", "y IS b WITH 1.5;")]), "E0207", E, "1.5");
}

#[test]
fn method_and_operator_errors() {
    expect(&edit(&[("COG;", "COGX;")]), "E0301", E, "COGX");
    expect(&edit(&[("AND : MIN", "AND : MEAN")]), "E0302", E, "MEAN");
    expect(
        &edit(&[("METHOD : COG;", "METHOD : COGS;")]),
        "E0303",
        E,
        "TERM a := TRIAN 0 0 1;",
    );
    let singletons = edit(&[("TRIAN 0 0 1", "0"), ("TRIAN 0 1 1", "1")]);
    expect(&singletons, "E0304", E, "METHOD : COG;");
    let implicit = edit(&[
        ("TRIAN 0 0 1", "0"),
        ("TRIAN 0 1 1", "1"),
        ("METHOD : COG;", ""),
    ]);
    expect(&implicit, "E0304", E, "DEFUZZIFY y");
    expect(&edit(&[("ACCU : MAX;", "")]), "E0305", E, "RULEBLOCK r");
    expect(
        &edit(&[("DEFAULT := 0", "DEFAULT := zero")]),
        "E0306",
        E,
        "zero",
    );
}

#[test]
fn rule_table_errors() {
    let table = |body: &str| {
        edit(&[(
            "RULE 2 : IF x IS hi THEN y IS b;",
            &format!("RULETABLE IF x AND x THEN y\n lo hi ;\n{body}\nEND_RULETABLE"),
        )])
    };
    expect(&table(" lo : a b ;\n hi : b ;"), "E0401", E, "hi : b ;");
    expect(&table(" lo : a b ;\n lo : a b ;"), "E0402", E, "lo");
    expect(&table(" lo : a b ;\n hi : b z ;"), "E0102", E, "z");
    expect(&table(" lo : a b ;\n hi : b _ ;"), "W0007", W, "_");
    // A table whose cells are all filled reads clean, with its rules after the explicit one.
    assert!(diagnostics(&table(" lo : a b ;\n hi : b a ;")).is_empty());
}

#[test]
fn option_checks() {
    let with = |opt: &str| {
        edit(&[(
            "END_FUNCTION_BLOCK",
            &format!("OPTION {opt} END_OPTION\nEND_FUNCTION_BLOCK"),
        )])
    };
    expect(&with("RESOLUTION := 0.5;"), "E0501", E, "0.5");
    expect(&with("COLOUR := 3;"), "W0006", W, "COLOUR := 3;");
    assert!(diagnostics(&with("RESOLUTION := 500;")).is_empty());
}

#[test]
fn warnings() {
    expect(&edit(&[("DEFAULT := 0;", "")]), "W0001", W, "DEFUZZIFY y");
    expect(
        &edit(&[(
            "TERM hi := (5, 0) (10, 1);",
            "TERM hi := (5, 0) (10, 1); TERM far := TRIAN 20 30 40;",
        )]),
        "W0002",
        W,
        "TERM far := TRIAN 20 30 40;",
    );
    expect(
        &edit(&[(
            "TERM hi := (5, 0) (10, 1);",
            "TERM hi := (5, 0) (10, 1); TERM far := TRIAN 20 30 40;",
        )]),
        "W0003",
        W,
        "TERM far := TRIAN 20 30 40;",
    );
    expect(
        &edit(&[("TRIAN 0 0 6", "TRIAN 0 0 4")]),
        "W0004",
        W,
        "(0 .. 10)",
    );
    expect(
        &edit(&[(
            "RULE 1 : IF x IS lo THEN y IS a;\n  RULE 2 : IF x IS hi THEN y IS b;",
            "",
        )]),
        "W0005",
        W,
        "y",
    );
    expect(
        &edit(&[("RULEBLOCK r", "RULEBLOCK")]),
        "W0008",
        W,
        "RULEBLOCK",
    );
    expect(
        &edit(&[("DEFAULT := 0;", "DEFAULT = 0")]),
        "W0009",
        W,
        "DEFAULT = 0",
    );
    // jFuzzyLogic accepts repeated rule numbers, so its dialect only warns (detected from GAUSS).
    let jfl = edit(&[("TRIAN 0 0 6", "GAUSS 0 2"), ("RULE 2", "RULE 1")]);
    expect_in(&jfl, None, "W0010", W, "1");
}

/// The codes of `text`'s diagnostics, in the order reported.
fn codes_of(text: &str) -> Vec<&'static str> {
    diagnostics(text).iter().map(|d| d.code).collect()
}

#[test]
fn a_broken_rule_causes_no_warning_echoes() {
    // `lo` and `a` are only named by rule 1; its variable is misspelt.
    let t = edit(&[("IF x IS lo THEN", "IF xx IS lo THEN")]);
    assert_eq!(codes_of(&t), ["E0101"]);
    // Misspelt output: `a` of `y` is named only there, and `y` still counts as assigned.
    let t = edit(&[
        ("THEN y IS a;", "THEN yy IS a;"),
        ("THEN y IS b;", "THEN yy IS b;"),
    ]);
    assert_eq!(codes_of(&t), ["E0101", "E0101"]);
    // A term no rule names is still reported next to the error.
    let t = edit(&[
        ("IF x IS lo THEN", "IF xx IS lo THEN"),
        (
            "TERM b := TRIAN 0 1 1;",
            "TERM b := TRIAN 0 1 1; TERM c := TRIAN 0 1 1;",
        ),
    ]);
    assert_eq!(codes_of(&t), ["W0002", "E0101"]);
    // A rule table on an undefined variable: its terms are not unused either.
    let t = edit(&[(
        "RULE 1 : IF x IS lo THEN y IS a;\n  RULE 2 : IF x IS hi THEN y IS b;",
        "RULETABLE IF x AND z THEN y\n lo hi ;\n lo : a b ;\n hi : b a ;\nEND_RULETABLE",
    )]);
    assert_eq!(codes_of(&t), ["E0101"]);
}

#[test]
fn an_unterminated_comment_is_reported_alone() {
    for (from, opening) in [
        ("RULEBLOCK r", "(* rules"),
        ("RULE 2", "/* RULE 2"),
        ("TERM b := TRIAN 0 1 1;", "TERM b := (* TRIAN 0 1 1;"),
        ("FUNCTION_BLOCK t", "(*FUNCTION_BLOCK t"),
    ] {
        let t = edit(&[(from, opening)]);
        let ds = diagnostics(&t);
        let at = t.find("(*").or_else(|| t.find("/*")).expect("opening");
        assert_eq!(
            ds.iter().map(|d| d.code).collect::<Vec<_>>(),
            ["E0002"],
            "{opening}: {ds:#?}"
        );
        assert_eq!(ds[0].span().start as usize, at);
    }
    // A syntax error before the comment is still reported, first.
    let t = edit(&[("IF x IS lo", "IF x IZ lo"), ("RULE 2", "(* RULE 2")]);
    assert_eq!(codes_of(&t), ["E0001", "E0002"]);
    // So is a section that is closed neither before the comment nor by it.
    let t = edit(&[("END_FUZZIFY", ""), ("RULE 2", "(* RULE 2")]);
    assert_eq!(codes_of(&t), ["E0007", "E0002"]);
}

#[test]
fn every_problem_is_reported() {
    let t = edit(&[
        ("IF x IS lo", "IF x IZ lo"),
        ("TRIAN 0 0 1", "TRIAN 1 0 0"),
        ("y IS b", "y IS c"),
        ("COG;", "CG;"),
    ]);
    let codes: Vec<&str> = diagnostics(&t).iter().map(|d| d.code).collect();
    for code in ["E0001", "E0201", "E0102", "E0301"] {
        assert!(codes.contains(&code), "{code} missing from {codes:?}");
    }
}

#[test]
fn invalid_utf8_names_the_byte() {
    let mut bytes = GOOD.as_bytes().to_vec();
    bytes.insert(20, 0xFF);
    let decoded = fuzzyc::diag::decode("t.fcl", &bytes);
    let d = decoded.error.expect("invalid");
    assert_eq!(d.code, "E0003");
    assert_eq!(d.message, "file is not valid UTF-8");
    assert_eq!(d.span().start, 20);
    assert!(d.labels[0].message.contains("0xFF"), "{d:?}");
}

#[test]
fn bom_is_accepted() {
    let bytes = [b"\xEF\xBB\xBF".as_slice(), GOOD.as_bytes()].concat();
    let decoded = fuzzyc::diag::decode("t.fcl", &bytes);
    assert!(decoded.error.is_none());
    let source = decoded.source;
    assert!(front::compile(&source, &FrontOptions::default()).is_ok());
    // A BOM left in the text is blank space too.
    let source = SourceFile {
        name: "t.fcl".into(),
        text: format!("\u{FEFF}{GOOD}"),
    };
    assert!(front::compile(&source, &FrontOptions::default()).is_ok());
}

#[test]
fn fuzzylite_needs_no_semicolons_but_iec_does() {
    let lite = "FUNCTION_BLOCK f\nVAR_INPUT\n x: REAL\nEND_VAR\nVAR_OUTPUT\n y: REAL\nEND_VAR\nFUZZIFY x\n RANGE := (0 .. 1)\n TERM a := Triangle 0 0.5 1\nEND_FUZZIFY\nDEFUZZIFY y\n RANGE := (0 .. 1)\n TERM b := Triangle 0 0.5 1\n METHOD : COG\n ACCU : MAX\n DEFAULT := nan\nEND_DEFUZZIFY\nRULEBLOCK\n ACT : MIN\n RULE 1 : if x is a then y is b\nEND_RULEBLOCK\nEND_FUNCTION_BLOCK\n";
    assert!(
        diagnostics_in(lite, None).is_empty(),
        "{:?}",
        diagnostics_in(lite, None)
    );
    let as_iec = diagnostics(lite);
    assert!(
        as_iec.iter().filter(|d| d.code == "E0005").count() >= 10,
        "{as_iec:?}"
    );
}

#[test]
fn truncations_never_panic_and_stay_in_bounds() {
    for end in (0..=GOOD.len()).filter(|&i| GOOD.is_char_boundary(i)) {
        let text = &GOOD[..end];
        for d in diagnostics(text) {
            for l in &d.labels {
                assert!(
                    l.span.start <= l.span.end && l.span.end as usize <= text.len(),
                    "{d:?} at {end}"
                );
                assert!(
                    text.is_char_boundary(l.span.start as usize)
                        && text.is_char_boundary(l.span.end as usize)
                );
            }
        }
    }
}

#[test]
fn too_deep_or_too_long_is_an_error_not_a_crash() {
    let deep = edit(&[(
        "IF x IS lo",
        &format!("IF {}x IS lo{}", "(".repeat(200), ")".repeat(200)),
    )]);
    expect(&deep, "E0009", E, "(");
    // So deep that the parser gives up inside the parentheses: still E0009, not "unexpected".
    let deeper = edit(&[(
        "IF x IS lo",
        &format!("IF {}x IS lo{}", "(".repeat(100_000), ")".repeat(100_000)),
    )]);
    expect(&deeper, "E0009", E, "(");
    let long = edit(&[(
        "IF x IS lo",
        &format!("IF x IS lo{}", " OR x IS lo".repeat(3000)),
    )]);
    expect(&long, "E0009", E, "x");
}

#[test]
fn settings_in_the_wrong_place_or_twice() {
    expect(
        &edit(&[("AND : MIN;", "AND : MIN; AND : PROD;")]),
        "E0107",
        E,
        "AND : PROD;",
    );
    expect(
        &edit(&[("METHOD : COG;", "METHOD : COG; METHOD : COA;")]),
        "E0107",
        E,
        "METHOD : COA;",
    );
    expect(
        &edit(&[("RANGE := (0 .. 1);", "RANGE := (0 .. 1); AND : MIN;")]),
        "E0008",
        E,
        "AND : MIN;",
    );
    expect(
        &edit(&[("DEFAULT := 0;", "DEFAULT := 0; LOCK : SOMETIMES;")]),
        "E0306",
        E,
        "SOMETIMES",
    );
}

#[test]
fn token_spacing_is_accepted() {
    // Text rebuilt from Rust tokens (the `fuzzy!` macro) may space `- 1` and `: =`.
    let t = edit(&[
        ("TRIAN 0 0 6", "TRIAN - 1 0 6"),
        ("TERM hi :=", "TERM hi : ="),
        ("DEFAULT :=", "DEFAULT : ="),
    ]);
    assert!(diagnostics(&t).is_empty(), "{:?}", diagnostics(&t));
}

#[test]
fn punctuation_is_named_and_skipped_declarations_do_not_echo() {
    let t = edit(&[("TERM lo :=", "TERM lo =")]);
    let ds = diagnostics(&t);
    assert_eq!(ds.len(), 1, "{ds:?}");
    assert_eq!(ds[0].message, "expected `:=`, found `=`");
    assert_eq!(&t[ds[0].span().range()], "=");
    let t = edit(&[("(0 .. 10)", "(0 , 10)")]);
    assert_eq!(diagnostics(&t)[0].message, "expected `..`, found `,`");
    let t = edit(&[("AND : MIN", "AND := MIN")]);
    assert_eq!(diagnostics(&t)[0].message, "expected `:`, found `:=`");
    // The variable whose declaration is broken is not reported again where it is used.
    let t = edit(&[("VAR_INPUT x : REAL;", "VAR_INPUT x REAL;")]);
    let ds = diagnostics(&t);
    assert_eq!(
        ds.iter().map(|d| d.code).collect::<Vec<_>>(),
        ["E0001"],
        "{ds:?}"
    );
}
