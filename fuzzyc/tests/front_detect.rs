//! Dialect detection (`fcl-language.md` §1) and the byte-level entry point.

use fuzzyc::front::{self, detect_dialect};
use fuzzyc::ir::Dialect;

const POINTS: &str = "FUNCTION_BLOCK a VAR_INPUT x : REAL; END_VAR FUZZIFY x TERM t := (0, 0) (1, 1); END_FUZZIFY END_FUNCTION_BLOCK";

#[test]
fn detection_follows_the_spec() {
    assert_eq!(detect_dialect(POINTS), Dialect::Iec);
    assert_eq!(
        detect_dialect(&POINTS.replace("(0, 0) (1, 1)", "TRIAN 0 1 2")),
        Dialect::Jfuzzylogic
    );
    assert_eq!(
        detect_dialect(&POINTS.replace("(0, 0) (1, 1)", "trian 0 1 2")),
        Dialect::Jfuzzylogic
    );
    assert_eq!(
        detect_dialect(&POINTS.replace("(0, 0) (1, 1)", "Triangle 0 1 2")),
        Dialect::Fuzzylite
    );
    assert_eq!(
        detect_dialect(&POINTS.replace("(0, 0) (1, 1)", "COSINE 1 2")),
        Dialect::Jfuzzylogic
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
    let source = front::decode(&bytes, "a.fcl").expect("utf-8");
    assert_eq!(source.name, "a.fcl");
    assert_eq!(source.text, POINTS);
    let bad = front::decode(b"FUNCTION_BLOCK \xC3\x28", "b.fcl").expect_err("invalid");
    assert_eq!(bad.message, "invalid UTF-8 at byte 15");
}
