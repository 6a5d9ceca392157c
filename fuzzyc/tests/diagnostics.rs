//! Bad input gets a clear error saying where and what: each case asserts where the primary
//! span points, and snapshots the rendered text, carets included.

mod common;

use common::{compile_bytes, render_all, result_problems};
use fuzzyc::diag::{Diagnostic, SourceFile};
use fuzzyc::front::{Checked, FrontOptions};

/// A small valid iec controller; the cases below break it in one place.
const VALID: &str = r#"FUNCTION_BLOCK tipper

VAR_INPUT
    service : REAL;
END_VAR

VAR_OUTPUT
    tip : REAL;
END_VAR

FUZZIFY service
    TERM poor := (0, 1) (4, 0);
    TERM good := (1, 0) (4, 1) (6, 1) (9, 0);
END_FUZZIFY

DEFUZZIFY tip
    TERM cheap := TRIAN 0 5 10;
    TERM generous := TRIAN 10 15 20;
    METHOD : COG;
    DEFAULT := 0;
    RANGE := (0 .. 20);
END_DEFUZZIFY

RULEBLOCK No1
    AND : MIN;
    ACT : MIN;
    ACCU : MAX;
    RULE 1 : IF service IS poor THEN tip IS cheap;
    RULE 2 : IF service IS good THEN tip IS generous;
END_RULEBLOCK

END_FUNCTION_BLOCK
"#;

struct Case {
    source: SourceFile,
    result: Result<Checked, Vec<Diagnostic>>,
}

impl Case {
    fn new(bytes: &[u8]) -> Self {
        let (source, result) = compile_bytes("case.fcl", bytes, &FrontOptions::default());
        let problems = result_problems(&source, &result);
        assert!(problems.is_empty(), "{problems:?}");
        Self { source, result }
    }
    fn text(text: &str) -> Self {
        Self::new(text.as_bytes())
    }
    fn errors(&self) -> Vec<&Diagnostic> {
        match &self.result {
            Ok(checked) => panic!(
                "expected errors, got Ok with warnings:\n{}",
                render_all(&self.source, &Ok(checked.clone()))
            ),
            Err(d) => d.iter().filter(|d| d.is_error()).collect(),
        }
    }
    /// The first error, in source order.
    fn first(&self) -> &Diagnostic {
        self.errors()[0]
    }
    /// The error whose primary span starts at byte `at`.
    fn error_at(&self, at: usize) -> &Diagnostic {
        self.errors()
            .into_iter()
            .find(|d| self.source.clamp(d.span()).start == at)
            .unwrap_or_else(|| panic!("no error starts at byte {at}:\n{}", self.rendered()))
    }
    /// The error whose primary span is exactly `text`, the first time it occurs after `after`.
    fn error_on(&self, text: &str, after: usize) -> &Diagnostic {
        let at = after
            + self.source.text[after..]
                .find(text)
                .expect("text in the case");
        let d = self.error_at(at);
        assert_eq!(&self.source.text[self.source.clamp(d.span())], text);
        d
    }
    /// Every diagnostic, warnings included ("a clear error and nothing else" is one).
    fn count(&self) -> usize {
        match &self.result {
            Ok(checked) => checked.warnings.len(),
            Err(d) => d.len(),
        }
    }
    fn line(&self, d: &Diagnostic) -> usize {
        self.source.location(d.span().start as usize).line
    }
    fn primary_line(&self) -> usize {
        self.line(self.first())
    }
    fn rendered(&self) -> String {
        render_all(&self.source, &self.result)
    }
}

/// Every text the user reads for a diagnostic: message, labels, help, notes.
fn words(d: &Diagnostic) -> String {
    let mut all = vec![d.message.clone()];
    all.extend(d.labels.iter().map(|l| l.message.clone()));
    all.extend(d.help.clone());
    all.extend(d.notes.clone());
    all.join(" | ")
}

fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).expect("needle in fixture");
    text[..at].matches('\n').count() + 1
}

#[test]
fn the_fixture_is_valid() {
    let case = Case::text(VALID);
    let checked = case
        .result
        .as_ref()
        .unwrap_or_else(|_| panic!("{}", case.rendered()));
    assert_eq!(checked.module.blocks.len(), 1);
}

#[test]
fn empty_file() {
    let case = Case::text("");
    let loc = case.source.location(case.first().span().start as usize);
    assert_eq!((loc.line, loc.column), (1, 1));
    assert_eq!(case.count(), 1, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn whitespace_and_comments_only() {
    let case = Case::text("  // nothing here\n(* nor here *)\n");
    assert!(!case.errors().is_empty());
    assert_eq!(case.count(), 1, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn binary_garbage() {
    let case = Case::new(b"\x7fELF\x02\x01\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00\x03\x00>\x00");
    assert!(
        words(case.first()).contains("binary"),
        "{}",
        case.rendered()
    );
    assert_eq!(case.count(), 1, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn printable_garbage() {
    let case = Case::text("@@@ ### !!! ~~~\n");
    assert_eq!(case.primary_line(), 1);
    assert_eq!(case.count(), 1, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn invalid_utf8_says_so() {
    let mut bytes = VALID.as_bytes().to_vec();
    let at = VALID.find("cheap").unwrap();
    bytes[at] = 0xFF;
    let case = Case::new(&bytes);
    let d = case.error_at(at);
    assert!(words(d).contains("UTF-8"), "{}", case.rendered());
    assert_eq!(case.line(d), line_of(VALID, "cheap"));
    assert_eq!(case.count(), 1, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn bom_is_accepted() {
    let mut bytes = b"\xEF\xBB\xBF".to_vec();
    bytes.extend_from_slice(VALID.as_bytes());
    let case = Case::new(&bytes);
    assert!(case.result.is_ok(), "{}", case.rendered());
}

#[test]
fn truncated_file() {
    let cut = VALID.find("    RULE 2").unwrap();
    let case = Case::text(&VALID[..cut]);
    // Some label points at the end of the text, where more was expected.
    let end = case.source.location(cut).line;
    let at_end = case
        .errors()
        .iter()
        .flat_map(|d| &d.labels)
        .any(|l| case.source.location(l.span.start as usize).line + 1 >= end);
    assert!(
        at_end,
        "no label at the end (line {end}):\n{}",
        case.rendered()
    );
    // One error for the truncation, naming every section left open.
    assert_eq!(case.count(), 1, "{}", case.rendered());
    let help = case.first().help.clone().unwrap_or_default();
    assert!(
        help.contains("END_RULEBLOCK") && help.contains("END_FUNCTION_BLOCK"),
        "{help}"
    );
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn unterminated_comment_points_at_its_opening() {
    let text = VALID.replace("RULEBLOCK No1", "(* the rules\nRULEBLOCK No1");
    let case = Case::text(&text);
    let d = case.error_on("(*", 0);
    assert!(words(d).contains("comment"), "{}", case.rendered());
    assert_eq!(case.count(), 1, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn unterminated_c_comment_points_at_its_opening() {
    let text = VALID.replace("RULE 2", "/* RULE 2");
    let case = Case::text(&text);
    let d = case.error_on("/*", 0);
    assert!(words(d).contains("comment"), "{}", case.rendered());
    assert_eq!(case.count(), 1, "{}", case.rendered());
}

#[test]
fn missing_semicolon_points_at_the_statement() {
    // The fixture reads as iec (TRIAN is iec too): error E0005; jFuzzyLogic's parser inserts
    // the `;`, and its warning W0012 has the same labels.
    let text = VALID.replace("TERM cheap := TRIAN 0 5 10;", "TERM cheap := TRIAN 0 5 10");
    let case = Case::text(&text);
    let statement = line_of(&text, "TERM cheap");
    let all: Vec<&Diagnostic> = match &case.result {
        Ok(checked) => checked.warnings.iter().collect(),
        Err(d) => d.iter().collect(),
    };
    let d = all
        .into_iter()
        .find(|d| ["E0005", "W0012"].contains(&d.code) && words(d).contains(';'))
        .unwrap_or_else(|| panic!("no warning about `;`:\n{}", case.rendered()));
    // The primary span is the statement (or its end); at least a label is on its line.
    let lines: Vec<usize> = d
        .labels
        .iter()
        .map(|l| case.source.location(l.span.start as usize).line)
        .collect();
    assert!(
        lines.contains(&statement),
        "labels on lines {lines:?}, statement on {statement}:\n{}",
        case.rendered()
    );
    assert_eq!(case.count(), 1, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn misspelt_keyword_iz_expects_is() {
    let text = VALID.replace("IF service IS poor", "IF service IZ poor");
    let case = Case::text(&text);
    let d = case.error_on("IZ", 0);
    assert!(words(d).contains("`IS`"), "{}", case.rendered());
    assert_eq!(case.count(), 1, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn malformed_number() {
    let text = VALID.replace("TRIAN 0 5 10", "TRIAN 0 1.2.3 10");
    let case = Case::text(&text);
    let d = case.error_on("1.2.3", 0);
    assert!(words(d).contains("number"), "{}", case.rendered());
    assert_eq!(case.count(), 1, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn several_errors_are_all_reported() {
    let text = VALID
        .replace(
            "IF service IS poor THEN tip IS cheap",
            "IF service IS awful THEN tip IS cheap",
        )
        .replace("THEN tip IS generous", "THEN tipp IS generous");
    let case = Case::text(&text);
    assert!(case.errors().len() >= 2, "{}", case.rendered());
    insta::assert_snapshot!(case.rendered());
}

#[test]
fn multibyte_text_around_an_error() {
    let text = VALID.replace(
        "RULE 1 : IF service IS poor",
        "RULE 1 : (* très *) IF servic IS poor",
    );
    let case = Case::text(&text);
    let at = text.find("servic IS").unwrap();
    case.error_on("servic", at);
    // The broken rule's term `poor` is not reported as unused.
    assert_eq!(case.count(), 1, "{}", case.rendered());
    let loc = case.source.location(at);
    // Columns count characters: `è` is one column although it is two bytes.
    assert_eq!(
        loc.column,
        text[..at].rsplit('\n').next().unwrap().chars().count() + 1
    );
    insta::assert_snapshot!(case.rendered());
}
