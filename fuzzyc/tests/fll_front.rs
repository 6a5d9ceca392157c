//! The FLL front end on bad input: every problem of a file at once, each at its line and
//! column, with the code of the registry; truncated, binary and wrong-section files; and
//! the activation methods evaluated as pyfuzzylite's `Activation` classes define them.

use fuzzyc::diag::{self, Diagnostic, SourceFile};
use fuzzyc::front::{self, FrontOptions};
use fuzzyc::interp::{Engine, EngineOptions};
use fuzzyc::ir::{Dialect, Semantics};

fn errors(name: &str, text: &str) -> Vec<Diagnostic> {
    front::compile(&SourceFile::new(name, text), &FrontOptions::default()).unwrap_err()
}

/// `(code, line, column)` of each diagnostic, 1-based.
fn places(text: &str, d: &[Diagnostic]) -> Vec<(&'static str, usize, usize)> {
    d.iter()
        .map(|d| {
            let at = d.span().start as usize;
            let line = text[..at].matches('\n').count() + 1;
            let col = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
            (d.code, line, col)
        })
        .collect()
}

const GOOD: &str = "Engine: e
InputVariable: a
  enabled: true
  range: 0.000 1.000
  lock-range: false
  term: lo Triangle 0.000 0.000 1.000
  term: hi Triangle 0.000 1.000 1.000
OutputVariable: y
  enabled: true
  range: 0.000 1.000
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid 100
  default: nan
  lock-previous: false
  term: s Triangle 0.000 0.000 1.000
  term: b Triangle 0.000 1.000 1.000
RuleBlock: r
  enabled: true
  conjunction: none
  disjunction: none
  implication: Minimum
  activation: General
  rule: if a is lo then y is s
  rule: if a is hi then y is b with 0.5
";

#[test]
fn a_good_file_reads_as_fll_by_name_content_or_flag() {
    for name in ["x.fll", "x.txt"] {
        let c = front::compile(&SourceFile::new(name, GOOD), &FrontOptions::default()).unwrap();
        assert_eq!(c.module.dialect, Dialect::Fll);
        assert_eq!(c.module.blocks[0].options.resolution, Some(100));
    }
    let forced = FrontOptions {
        dialect: Some(Dialect::Fll),
    };
    let c = front::compile(&SourceFile::new("x.fcl", format!("# c\n{GOOD}")), &forced).unwrap();
    assert_eq!(Semantics::from(c.module.dialect), Semantics::Fuzzylite);
}

#[test]
fn every_problem_at_once_at_its_place() {
    let bad = GOOD
        .replace(
            "  lock-range: false\n  term: lo",
            "  lock-rnge: false\n  term: lo",
        )
        .replace(
            "Triangle 0.000 1.000 1.000\nOutputVariable",
            "Triangel 0.000 1.000 1.000\nOutputVariable",
        )
        .replace("aggregation: Maximum", "aggregation: Maximal")
        .replace("activation: General", "activation: Highest x")
        .replace("then y is b with 0.5", "then y is b wiht 0.5")
        .replace(
            "  default: nan\n",
            "  default: nan\n  conjunction: Minimum\n",
        );
    let d = errors("bad.fll", &bad);
    let p = places(&bad, &d);
    assert_eq!(
        p,
        vec![
            ("E0010", 5, 3),
            ("E0109", 7, 12),
            ("E0302", 12, 16),
            ("E0008", 15, 3),
            ("E0307", 24, 23),
            ("E0001", 26, 32),
        ],
        "{d:#?}"
    );
}

#[test]
fn truncated_binary_empty_and_out_of_range() {
    // Truncated in the middle of a term and of a rule.
    let cut = &GOOD[..GOOD.find("0.000 1.000 1.000\nOutputVariable").unwrap()];
    let d = errors("cut.fll", &format!("{cut}\nRuleBlock: r\n  rule: if a is"));
    let p = places(&format!("{cut}\nRuleBlock: r\n  rule: if a is"), &d);
    // The term cut after its class (line 7, at `Triangle`), the rule cut after `is`.
    assert_eq!(p, [("E0110", 7, 12), ("E0001", 9, 16)], "{d:#?}");
    assert_eq!(
        d[0].message,
        "`Triangle` takes 3 parameters (a b c, optional height), found 0"
    );
    assert_eq!(
        d[1].message,
        "expected a term name, found the end of the line"
    );
    // Binary.
    let decoded = diag::decode("b.fll".to_string(), b"Engine: e\n\0\x01\x02");
    assert_eq!(decoded.error.unwrap().code, "E0901");
    // Empty.
    assert_eq!(errors("e.fll", "# nothing\n")[0].code, "E0004");
    // Out of range: min ≥ max, a term of another variable, an undefined variable, weight > 1.
    let bad = GOOD
        .replace(
            "range: 0.000 1.000\n  lock-range: false\n  term: lo",
            "range: 1.000 0.000\n  lock-range: false\n  term: lo",
        )
        .replace("if a is lo then y is s", "if a is s then z is s")
        .replace("with 0.5", "with 1.5");
    let d = errors("r.fll", &bad);
    assert_eq!(
        places(&bad, &d),
        [
            ("E0205", 4, 10),
            ("E0102", 24, 17),
            ("E0101", 24, 24),
            ("E0207", 25, 37)
        ]
    );
    assert_eq!(d[1].message, "undefined term `s` of variable `a`");
    assert_eq!(d[2].message, "undefined variable `z`");
    let codes: Vec<&str> = d.iter().map(|d| d.code).collect();
    for c in ["E0205", "E0102", "E0101", "E0207"] {
        assert!(codes.contains(&c), "{c} missing: {codes:?}");
    }
    // Every span lies inside the text.
    for d in &d {
        assert!(d.span().end as usize <= bad.len());
    }
}

fn eval(activation: &str, x: f64) -> f64 {
    let text = GOOD
        .replace("activation: General", &format!("activation: {activation}"))
        .replace("defuzzifier: Centroid 100", "defuzzifier: WeightedAverage")
        .replace("aggregation: Maximum", "aggregation: none")
        .replace("implication: Minimum", "implication: none")
        .replace(
            "term: s Triangle 0.000 0.000 1.000",
            "term: s Constant 0.000",
        )
        .replace(
            "term: b Triangle 0.000 1.000 1.000",
            "term: b Constant 1.000",
        );
    let c = front::compile(&SourceFile::new("a.fll", &text), &FrontOptions::default()).unwrap();
    let mut e = Engine::new(
        &c.module.blocks[0],
        &EngineOptions {
            semantics: Semantics::Fuzzylite,
            resolution: None,
        },
    )
    .unwrap();
    let mut out = [0.0];
    e.evaluate(&[x], &mut out);
    out[0]
}

/// At a = 0.8: rule 1 has degree 0.2, rule 2 has 0.5 × 0.8 = 0.4 (its weight applied).
#[test]
fn activation_methods() {
    let x = 0.8;
    // General: (0.2·0 + 0.4·1) / 0.6.
    assert!((eval("General", x) - 0.4 / 0.6).abs() < 1e-15);
    // Highest 1: rule 2 alone → 1; Lowest 1: rule 1 alone → 0.
    assert_eq!(eval("Highest 1", x), 1.0);
    assert_eq!(eval("Lowest", x), 0.0);
    // First 1 → rule 1; Last 1 → rule 2; First with threshold 0.3 → rule 2.
    assert_eq!(eval("First 1", x), 0.0);
    assert_eq!(eval("Last 1", x), 1.0);
    assert_eq!(eval("First 1 0.3", x), 1.0);
    // Threshold > 0.3 → rule 2 only; < 0.3 → rule 1 only.
    assert_eq!(eval("Threshold > 0.3", x), 1.0);
    assert_eq!(eval("Threshold < 0.3", x), 0.0);
    // Proportional scales both degrees by their sum: the weighted average is unchanged.
    assert!((eval("Proportional", x) - 0.4 / 0.6).abs() < 1e-15);
    // The fixed back end refuses a non-General activation.
    let text = GOOD.replace("activation: General", "activation: Highest 1");
    let c = front::compile(&SourceFile::new("a.fll", &text), &FrontOptions::default()).unwrap();
    let fixed = fuzzyc::back::fixed::build(
        &c.module.blocks[0],
        Some(&c.module.spans[0]),
        &fuzzyc::back::fixed::GenOptions::default(),
    );
    let e = fixed.unwrap_err();
    assert!(
        e.iter()
            .any(|d| d.code == "E0701" && d.message.contains("Highest")),
        "{e:#?}"
    );
}
