//! The `.fis` reader (`fuzzyc/src/front/fis.rs`): the toolkit's files and fuzzylite's exports
//! read clean; defective files give precise diagnostics, all at once, inside the file.

use fuzzyc::diag::{SourceFile, decode};
use fuzzyc::front::{FrontOptions, compile};
use fuzzyc::ir::{Antecedent, Dialect, Hedge, Shape};
use std::path::Path;

const TIPPER: &str = "[System]
Name='tip'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=3
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='service'
Range=[0 10]
NumMFs=2
MF1='poor':'gaussmf',[1.5 0]
MF2='good':'gaussmf',[1.5 10]

[Input2]
Name='food'
Range=[0 10]
NumMFs=2
MF1='rancid':'trapmf',[0 0 1 3]
MF2='delicious':'trapmf',[7 9 10 10]

[Output1]
Name='tip'
Range=[0 30]
NumMFs=2
MF1='cheap':'trimf',[0 5 10]
MF2='generous':'trimf',[20 25 30]

[Rules]
1 1, 1 (1) : 2
2 0, 2 (0.5) : 1
-1 2, 2 (1) : 1
";

fn read(name: &str, text: &str) -> Result<fuzzyc::front::Checked, Vec<fuzzyc::diag::Diagnostic>> {
    compile(&SourceFile::new(name, text), &FrontOptions::default())
}

fn codes(text: &str) -> Vec<&'static str> {
    read("x.fis", text)
        .err()
        .unwrap()
        .iter()
        .map(|d| d.code)
        .collect()
}

#[test]
fn a_tipper_lowers_to_the_ir() {
    let m = read("tip.fis", TIPPER).unwrap().module;
    assert_eq!(m.dialect, Dialect::Fis);
    let b = &m.blocks[0];
    assert_eq!(b.inputs().count(), 2);
    let rb = &b.rule_blocks.as_slice()[0];
    assert_eq!(rb.rules.len(), 3);
    assert!(matches!(rb.rules[0].antecedent, Antecedent::Or { .. }));
    // `2 0`: the don't-care input is left out.
    assert!(matches!(rb.rules[1].antecedent, Antecedent::Is { .. }));
    assert_eq!(rb.rules[1].consequents[0].weight, 0.5);
    let Antecedent::And { lhs, .. } = &rb.rules[2].antecedent else {
        panic!()
    };
    assert!(matches!(&**lhs, Antecedent::Is { hedges, .. } if hedges == &[Hedge::Not]));
    let t = &b.terms.as_slice()[0];
    assert!(matches!(t.shape, Shape::Gaussian { .. }));
}

#[test]
fn detected_by_content_and_forced_by_dialect() {
    assert!(read("noext", TIPPER).is_ok());
    assert_eq!(fuzzyc::front::detect_dialect(TIPPER), Dialect::Fis);
    let forced = compile(
        &SourceFile::new("x.txt", "% comment\n".to_owned() + TIPPER),
        &FrontOptions {
            dialect: Some(Dialect::Fis),
        },
    );
    assert!(forced.is_ok());
}

#[test]
fn every_toolkit_and_own_file_reads_or_is_refused_precisely() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/conformance/octave/fis");
    for dir in ["toolkit", "own"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            let text = std::fs::read_to_string(&p).unwrap();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            match read(&name, &text) {
                Ok(_) => {}
                Err(d) => assert!(
                    ["sugeno_tip_calculator.fis", "investment_portfolio.fis"].contains(&&*name)
                        && d.iter().all(|d| d.code == "E0121"),
                    "{name}: {d:?}"
                ),
            }
        }
    }
}

#[test]
fn fuzzylite_exports_read() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/conformance/fuzzylite/cpp/examples/mamdani/AllTerms.fis");
    let Ok(text) = std::fs::read_to_string(&root) else {
        return; // the shared corpus is not everywhere
    };
    let m = read("AllTerms.fis", &text).unwrap().module;
    assert_eq!(m.blocks[0].terms.len(), 40);
}

#[test]
fn truncated_files_report_what_is_missing() {
    let cut = &TIPPER[..TIPPER.find("[Rules]").unwrap()];
    assert_eq!(codes(cut), ["E0020"]);
    let cut = &TIPPER[..TIPPER.find("[Output1]").unwrap()];
    let c = codes(cut);
    assert!(c.contains(&"E0020"), "{c:?}");
    // A rule line cut short.
    let c = codes(&TIPPER.replace("-1 2, 2 (1) : 1", "-1 2, 2"));
    assert!(c.contains(&"E0001"), "{c:?}");
}

#[test]
fn binary_and_wrong_section_files() {
    let decoded = decode("x.fis", b"[System]\nName='a\0b'\n");
    assert!(decoded.error.is_some());
    assert_eq!(
        codes(&TIPPER.replace("[Input2]", "[Inputs2]")).first(),
        Some(&"E0020")
    );
    assert!(codes("FUNCTION_BLOCK x END_FUNCTION_BLOCK").contains(&"E0020"));
}

#[test]
fn out_of_range_indices_and_every_problem_at_once() {
    let bad = TIPPER
        .replace("1 1, 1 (1) : 2", "3 1, 1 (1) : 2")
        .replace("2 0, 2 (0.5) : 1", "2 0, 4 (1.5) : 3")
        .replace("'trimf',[0 5 10]", "'trimf',[10 5 0]")
        .replace("'gaussmf',[1.5 10]", "'mymf',[1.5 10]");
    let diags = read("x.fis", &bad).err().unwrap();
    let c: Vec<_> = diags.iter().map(|d| d.code).collect();
    for want in ["E0102", "E0207", "E0121", "E0201", "E0109"] {
        assert!(c.contains(&want), "{want} in {c:?}");
    }
    for d in &diags {
        assert!((d.span().end as usize) <= bad.len());
    }
    let custom = diags.iter().find(|d| d.code == "E0109").unwrap();
    assert!(custom.message.contains("mymf"));
}

#[test]
fn custom_methods_are_named() {
    let d = read("x.fis", &TIPPER.replace("'centroid'", "'mydefuzz'"))
        .err()
        .unwrap();
    assert_eq!(d[0].code, "E0301");
    assert!(d[0].message.contains("mydefuzz") && d[0].message.contains("M-file"));
}

/// `(code, line, column, text under the span)` of each diagnostic, 1-based.
fn places(text: &str) -> Vec<(&'static str, usize, usize, String)> {
    let diags = read("x.fis", text).err().unwrap();
    diags
        .iter()
        .map(|d| {
            let (s, e) = (d.span().start as usize, d.span().end as usize);
            assert!(e <= text.len(), "{d:?} outside the file");
            let line = text[..s].matches('\n').count() + 1;
            let col = s - text[..s].rfind('\n').map_or(0, |i| i + 1) + 1;
            (d.code, line, col, text[s..e].to_owned())
        })
        .collect()
}

/// Each kind of bad input of issue 17's "Done when", with every diagnostic at its place.
#[test]
fn bad_input_is_diagnosed_at_its_place() {
    let at = |code, line, col, text: &str| (code, line, col, text.to_owned());
    // Truncated in an MF line: the broken value, the count it leaves wrong, the missing
    // [Rules] at the end of the text.
    let cut = &TIPPER[..TIPPER.find("[0 5 10]").unwrap() + 3];
    assert_eq!(
        places(cut),
        [
            at("E0020", 31, 1, "NumMFs=2"),
            at("E0001", 32, 5, "'cheap':'trimf',[0"),
            at("E0020", 32, 24, ""),
        ]
    );
    let d = read("x.fis", cut).err().unwrap();
    assert!(
        d[2].message
            .contains("no [Rules] section (the file may be truncated)")
    );
    // Truncated before [Rules].
    let cut = &TIPPER[..TIPPER.find("[Rules]").unwrap()];
    assert_eq!(places(cut), [at("E0020", 35, 1, "")]);
    // Wrong section: a key in [System] that belongs to a variable; a misspelt section (its
    // input is then missing, so each rule has one number too many).
    let wrong = TIPPER
        .replace("[Input2]", "[Inputs2]")
        .replace("AggMethod='max'", "AggMethod='max'\nRange=[0 1]");
    assert_eq!(
        places(&wrong),
        [
            at("E0020", 5, 11, "2"),
            at("E0020", 12, 1, "Range=[0 1]"),
            at("E0020", 22, 1, "[Inputs2]"),
            at("E0001", 37, 1, "1 1, 1 (1) : 2"),
            at("E0001", 38, 1, "2 0, 2 (0.5) : 1"),
            at("E0001", 39, 1, "-1 2, 2 (1) : 1"),
        ]
    );
    let d = read("x.fis", &wrong).err().unwrap();
    assert_eq!(d[1].message, "unknown key `Range` in [System]");
    assert_eq!(d[2].message, "unknown section [Inputs2]");
    // FCL given as `.fis`: each line before a section, then the missing [System].
    assert_eq!(
        places("FUNCTION_BLOCK x\nEND_FUNCTION_BLOCK\n"),
        [
            at("E0001", 1, 1, "FUNCTION_BLOCK x"),
            at("E0001", 2, 1, "END_FUNCTION_BLOCK"),
            at("E0020", 3, 1, ""),
        ]
    );
    // Out-of-range indices: an input MF, an output MF, the weight, the connection.
    let bad = TIPPER
        .replace("1 1, 1 (1) : 2", "3 1, 1 (1) : 2")
        .replace("2 0, 2 (0.5) : 1", "2 0, 4 (1.5) : 3");
    assert_eq!(
        places(&bad),
        [
            at("E0102", 36, 1, "3"),
            at("E0102", 37, 6, "4"),
            at("E0207", 37, 9, "1.5"),
            at("E0121", 37, 16, "3"),
        ]
    );
    let d = read("x.fis", &bad).err().unwrap();
    assert_eq!(
        d[0].message,
        "MF index 3 out of range: input `service` has 2 MFs"
    );
    assert_eq!(
        d[1].message,
        "MF index 4 out of range: output `tip` has 2 MFs"
    );
    // Binary: the decoder names the byte and its place (line 2), before any parsing.
    let text = b"[System]\nName='a\xff\xfeb'\n";
    let d = decode("x.fis", text).error.unwrap();
    assert_eq!((d.code, d.span().start, d.span().end), ("E0003", 16, 19));
    assert!(d.labels[0].message.contains("0xFF"), "{d:?}");
}

/// The toolkit's hedge digits: in a condition μ^h (`k.3` μ³, `k.4` μ⁴), in a Sugeno conclusion
/// the degree^(1/h); on a Mamdani conclusion (where the toolkit raises the output MF itself)
/// not read, naming the index.
#[test]
fn toolkit_hedge_digits() {
    let sugeno = TIPPER
        .replace("Type='mamdani'", "Type='sugeno'")
        .replace("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'")
        .replace("'trimf',[0 5 10]", "'constant',[5]")
        .replace("'trimf',[20 25 30]", "'constant',[25]")
        .replace("1 1, 1 (1) : 2", "1.3 -1.4, 1.3 (1) : 2");
    let m = read("x.fis", &sugeno).unwrap().module;
    let rule = &m.blocks[0].rule_blocks.iter().next().unwrap().1.rules[0];
    let Antecedent::Or { lhs, rhs } = &rule.antecedent else {
        panic!("{:?}", rule.antecedent)
    };
    assert!(matches!(&**lhs, Antecedent::Is { hedges, .. } if hedges == &[Hedge::Power(30)]));
    assert!(
        matches!(&**rhs, Antecedent::Is { hedges, .. } if hedges == &[Hedge::Not, Hedge::Power(40)])
    );
    assert_eq!(rule.consequents[0].hedges, [Hedge::Root(30)]);
    // The writer gives the digits back.
    let fis = fuzzyc::export::to_fis(&m).unwrap();
    assert!(fis.contains("1.3 -1.4, 1.3 (1) : 2"), "{fis}");
    // FCL and FLL have no such hedge.
    let fll = fuzzyc::export::to_fll(&m).unwrap_err().join("\n");
    assert!(fll.contains("the toolbox's numeric hedge"), "{fll}");
    // A Mamdani conclusion's hedge.
    let d = read(
        "x.fis",
        &TIPPER.replace("1 1, 1 (1) : 2", "1 1, 1.2 (1) : 2"),
    )
    .err()
    .unwrap();
    assert_eq!(d[0].code, "E0121");
    assert!(
        d[0].message
            .contains("MF index `1.2` of output `tip`: a hedge on a Mamdani conclusion"),
        "{}",
        d[0].message
    );
}

/// A negated Mamdani conclusion (`-k` as an output index, MATLAB's NOT consequent) concludes
/// the complement of output MF k: the IR's `complement`, not a hedge on the rule's degree. The
/// `.fis` writer gives the negative index back; FCL and FLL have no such conclusion and refuse
/// it, naming it; a Sugeno NOT consequent stays an error (fis.c rejects it).
#[test]
fn negated_mamdani_conclusions_complement_the_output_mf() {
    let text = TIPPER.replace("2 0, 2 (0.5) : 1", "2 0, -2 (0.5) : 1");
    let m = read("x.fis", &text).unwrap().module;
    let b = &m.blocks[0];
    let rules = &b.rule_blocks.as_slice()[0].rules;
    let c = &rules[1].consequents[0];
    assert!(c.complement);
    assert!(c.hedges.is_empty());
    assert_eq!(b.terms[c.term].name, "generous");
    assert_eq!(c.weight, 0.5);
    assert!(rules.iter().all(|r| r.consequents.len() == 1));
    assert!(!rules[0].consequents[0].complement && !rules[2].consequents[0].complement);

    // fis → fis keeps it, and reads back to the same IR.
    let fis = fuzzyc::export::to_fis(&m).unwrap();
    assert!(fis.contains("2 0, -2 (0.5) : 1"), "{fis}");
    let again = read("y.fis", &fis).unwrap().module;
    assert_eq!(again.blocks[0].rule_blocks, b.rule_blocks);
    // fis → fcl and fis → fll are refused, naming the construct.
    let fcl = fuzzyc::export::fcl_refusals(&m);
    assert_eq!(fcl.len(), 1, "{fcl:?}");
    assert!(
        fcl[0].starts_with(
            "a negated conclusion on `tip` (the complement 1 − μ of its term `generous`"
        ),
        "{fcl:?}"
    );
    let fll = fuzzyc::export::to_fll(&m).unwrap_err();
    assert!(
        fll.iter()
            .any(|r| r.contains("a negated conclusion on `tip`") && r.contains("FLL")),
        "{fll:?}"
    );

    // The value: centroid (matlab: plain sums over 101 samples of [0, 30]) of
    // max(min(r1, cheap), min(0.5, 1 − generous)) at service = 10, food = 5 (rule 3 is 0).
    let mut e = fuzzyc::interp::Engine::new(
        b,
        &fuzzyc::interp::EngineOptions {
            semantics: fuzzyc::ir::Semantics::Matlab,
            resolution: None,
        },
    )
    .unwrap();
    let mut out = [0.0];
    e.evaluate(&[10.0, 5.0], &mut out);
    let tri = |x: f64, a: f64, b: f64, c: f64| ((x - a) / (b - a)).min((c - x) / (c - b)).max(0.0);
    let r1 = (-(10.0f64 * 10.0) / (2.0 * 1.5 * 1.5)).exp();
    let (mut s, mut sx) = (0.0, 0.0);
    for i in 0..101 {
        let x = 0.3 * i as f64;
        let mu = r1
            .min(tri(x, 0.0, 5.0, 10.0))
            .max(0.5f64.min(1.0 - tri(x, 20.0, 25.0, 30.0)));
        s += mu;
        sx += x * mu;
    }
    assert!((out[0] - sx / s).abs() < 1e-12, "{} vs {}", out[0], sx / s);
    // The complement is a term of the engine's own, and the trace shows its activation.
    assert_eq!(
        e.output_term_names(),
        ["tip.cheap", "tip.generous", "tip.NOT generous"]
    );
    let mut trace = fuzzyc::interp::Trace::new(&e);
    e.evaluate_traced(&[10.0, 5.0], &mut out, &mut trace);
    assert_eq!(trace.term_activations[1..], [0.0, 0.5]);
    // Not the plain conclusion, nor the IR's degree NOT (1 − 0.5 on `generous`).
    let plain = read("p.fis", TIPPER).unwrap().module;
    let mut p = fuzzyc::interp::Engine::new(
        &plain.blocks[0],
        &fuzzyc::interp::EngineOptions {
            semantics: fuzzyc::ir::Semantics::Matlab,
            resolution: None,
        },
    )
    .unwrap();
    let mut plain_out = [0.0];
    p.evaluate(&[10.0, 5.0], &mut plain_out);
    assert!((plain_out[0] - out[0]).abs() > 1.0, "{plain_out:?} {out:?}");

    // The resolve stage refuses a complement where nothing is sampled (a weighted output).
    let mut weighted = m.clone();
    let tip = weighted.blocks[0].outputs().next().unwrap().0;
    weighted.blocks[0]
        .variables
        .get_mut(tip)
        .defuzz
        .as_mut()
        .unwrap()
        .method = Some(fuzzyc::ir::DefuzzMethod::Cogs);
    let findings = fuzzyc::resolve::resolve(&weighted.blocks[0], &Default::default()).unwrap_err();
    assert!(
        findings.iter().any(|f| f.code == "E0603"
            && f.message
                .starts_with("the complement of term `generous` of `tip` cannot be used")),
        "{findings:?}"
    );

    // Sugeno: fis.c rejects a NOT consequent ("Rule %d has a 'NOT' consequent").
    let sugeno = text
        .replace("Type='mamdani'", "Type='sugeno'")
        .replace("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'")
        .replace("'trimf',[0 5 10]", "'constant',[5]")
        .replace("'trimf',[20 25 30]", "'constant',[25]");
    let d = read("s.fis", &sugeno).err().unwrap();
    assert_eq!(d.len(), 1, "{d:?}");
    assert_eq!(d[0].code, "E0121");
    assert_eq!(
        d[0].message,
        "a Sugeno conclusion cannot be negated (MATLAB rejects it)"
    );
}
