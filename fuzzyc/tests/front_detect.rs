//! Dialect detection (`docs/language.md` §3) and the byte-level entry point.

use fuzzyc::diag::{Diagnostic, SourceFile};
use fuzzyc::front::{Checked, FrontOptions, detect_dialect};
use fuzzyc::ir::Dialect;

const POINTS: &str = "FUNCTION_BLOCK a VAR_INPUT x : REAL; END_VAR FUZZIFY x TERM t := (0, 0) (1, 1); END_FUZZIFY END_FUNCTION_BLOCK";

#[test]
fn detection_follows_the_spec() {
    assert_eq!(detect_dialect(POINTS), Dialect::Iec);
    assert_eq!(
        detect_dialect(&POINTS.replace("(0, 0) (1, 1)", "TRIAN 0 1 2")),
        Dialect::Iec
    );
    assert_eq!(
        detect_dialect(&POINTS.replace("(0, 0) (1, 1)", "trian 0 1 2")),
        Dialect::Iec
    );
    assert_eq!(
        detect_dialect(&POINTS.replace("(0, 0) (1, 1)", "Triangle 0 1 2")),
        Dialect::Fuzzylite
    );
    assert_eq!(
        detect_dialect(&POINTS.replace("(0, 0) (1, 1)", "COSINE 1 2")),
        Dialect::Iec
    );
    assert_eq!(
        detect_dialect(&POINTS.replace("(0, 0) (1, 1)", "Cosine 1 2")),
        Dialect::Fuzzylite
    );
    assert_eq!(
        detect_dialect(&format!("{POINTS}\n{POINTS}")),
        Dialect::Jfuzzylogic
    );
    let accu = POINTS.replace(
        "END_FUNCTION_BLOCK",
        "DEFUZZIFY y ACCU : MAX; END_DEFUZZIFY END_FUNCTION_BLOCK",
    );
    assert_eq!(detect_dialect(&accu), Dialect::Fuzzylite);
    let lower = POINTS.replace(
        "END_FUNCTION_BLOCK",
        "RULEBLOCK r RULE 1 : if x is t then y is u END_RULEBLOCK END_FUNCTION_BLOCK",
    );
    assert_eq!(detect_dialect(&lower), Dialect::Fuzzylite);
    // This project's extensions mark iec even next to jFuzzyLogic shape keywords.
    let table = POINTS.replace("(0, 0) (1, 1)", "TRIAN 0 1 2").replace(
        "END_FUNCTION_BLOCK",
        "OPTION RESOLUTION := 10; END_OPTION END_FUNCTION_BLOCK",
    );
    assert_eq!(detect_dialect(&table), Dialect::Iec);
    // Words in comments do not count.
    let commented = POINTS.replace(
        "FUZZIFY x",
        "(* Triangle if then TRIAN *) // Gaussian\nFUZZIFY x",
    );
    assert_eq!(detect_dialect(&commented), Dialect::Iec);
}

#[test]
fn decode_strips_the_bom_and_keeps_the_name() {
    let bytes = [b"\xEF\xBB\xBF".as_slice(), POINTS.as_bytes()].concat();
    let decoded = fuzzyc::diag::decode("a.fcl", &bytes);
    assert!(decoded.error.is_none());
    assert_eq!(decoded.source.name, "a.fcl");
    assert_eq!(decoded.source.text, POINTS);
    let bad = fuzzyc::diag::decode("b.fcl", b"FUNCTION_BLOCK \xC3\x28");
    let err = bad.error.expect("invalid");
    assert_eq!(err.span().start, 15);
    assert!(err.labels[0].message.contains("0xC3"), "{err:?}");
}

/// A tipper in plain IEC syntax (points, `METHOD : COG`): what jFuzzyLogic's tutorials write.
const PLAIN: &str = "FUNCTION_BLOCK tipper
VAR_INPUT service : REAL; END_VAR
VAR_OUTPUT tip : REAL; END_VAR
FUZZIFY service TERM poor := (0, 1) (4, 0); TERM good := (6, 0) (9, 1); END_FUZZIFY
DEFUZZIFY tip TERM cheap := (0, 0) (5, 1) (10, 0); TERM generous := (20, 0) (25, 1) (30, 0);
    METHOD : COG; DEFAULT := 0; RANGE := (0 .. 30); END_DEFUZZIFY
RULEBLOCK No1 AND : MIN; ACT : MIN; ACCU : MAX;
    RULE 1 : IF service IS poor THEN tip IS cheap;
    RULE 2 : IF service IS good THEN tip IS generous;
END_RULEBLOCK
END_FUNCTION_BLOCK
";

fn compile(text: &str, dialect: Option<Dialect>) -> Result<Checked, Vec<Diagnostic>> {
    let source = SourceFile::new("t.fcl", text);
    fuzzyc::front::compile(&source, &FrontOptions { dialect })
}

fn error_codes(d: &[Diagnostic]) -> Vec<&str> {
    d.iter().filter(|d| d.is_error()).map(|d| d.code).collect()
}

#[test]
fn plain_files_only_jfuzzylogic_can_use_are_read_as_jfuzzylogic() {
    let iec = compile(PLAIN, None).unwrap();
    assert_eq!(iec.module.dialect, Dialect::Iec);
    assert!(iec.warnings.is_empty(), "{:?}", iec.warnings);

    for (edit, why, at) in [
        (
            ("RANGE := (0 .. 30);", ""),
            "output `tip` has no RANGE",
            "tip : REAL",
        ),
        (
            ("ACCU : MAX;", ""),
            "a rule block has no `ACCU`",
            "RULEBLOCK No1",
        ),
        (
            ("RULE 2 :", "RULE 1 :"),
            "a rule number is used twice",
            "1 : IF service IS good",
        ),
    ] {
        let text = PLAIN.replace(edit.0, edit.1);
        let read = compile(&text, None).unwrap_or_else(|d| panic!("{why}: {d:?}"));
        assert_eq!(read.module.dialect, Dialect::Jfuzzylogic, "{why}");
        let w = read
            .warnings
            .iter()
            .find(|d| d.code == "W0011")
            .unwrap_or_else(|| panic!("{why}: {:?}", read.warnings));
        assert!(!w.is_error());
        assert!(w.message.contains(why), "{}", w.message);
        assert!(
            text[w.span().start as usize..].starts_with(at),
            "{why}: span at {:?}",
            &text[w.span().start as usize..]
        );
        // Forced, iec still says no (the RANGE is missing only for evaluation: no front error).
        let forced = compile(&text, Some(Dialect::Iec));
        if edit.0 != "RANGE := (0 .. 30);" {
            assert!(forced.is_err(), "{why}");
        } else {
            assert!(forced.unwrap().warnings.iter().all(|d| d.code != "W0011"));
        }
    }

    // A real error besides the missing ACCU keeps the iec reading and all its errors.
    let broken = PLAIN
        .replace("ACCU : MAX;", "")
        .replace("tip IS cheap", "tip IS stingy");
    let errors = compile(&broken, None).unwrap_err();
    assert_eq!(error_codes(&errors), ["E0305", "E0102"], "{errors:?}");
    // A file that points at a dialect is not second-guessed: fuzzylite's lower-case rules.
    let fl = PLAIN
        .replace("RANGE := (0 .. 30);", "")
        .replace("IF service IS poor THEN", "if service is poor then");
    assert_eq!(
        compile(&fl, None).unwrap().module.dialect,
        Dialect::Fuzzylite
    );
}
