//! Dialect detection from comment-free text (`docs/language.md` §3), in one linear scan of words.

use crate::ir::{Dialect, Span};

/// fuzzylite's class-name shapes (case-sensitive: jFuzzyLogic's `COSINE` is not `Cosine`).
pub(crate) const FUZZYLITE_SHAPES: &[&str] = &[
    "Triangle",
    "Trapezoid",
    "Rectangle",
    "Discrete",
    "Bell",
    "Cosine",
    "Gaussian",
    "GaussianProduct",
    "PiShape",
    "SigmoidDifference",
    "SigmoidProduct",
    "Spike",
    "Binary",
    "Concave",
    "Ramp",
    "Sigmoid",
    "SShape",
    "ZShape",
    "Constant",
    "Linear",
    "Function",
    "Arc",
    "SemiEllipse",
];

/// jFuzzyLogic's shape keywords (case-insensitive).
pub(crate) const JFL_SHAPES: &[&str] = &[
    "TRIAN",
    "TRAPE",
    "GAUSS",
    "GAUSS2",
    "GBELL",
    "SIGM",
    "DSIGM",
    "COSINE",
    "SINGLETONS",
    "FUNCTION",
];

/// Guesses the dialect from what only one dialect needs: fuzzylite class-name shapes or `ACCU`
/// inside `DEFUZZIFY` mean fuzzylite; this project's extensions (`RULETABLE`, `OPTION`) mean
/// iec; several `FUNCTION_BLOCK`s mean jFuzzyLogic; lower-case rule keywords (`if … then`) mean
/// fuzzylite; anything else is iec, and [`Guess::by_default`] says so. jFuzzyLogic's shape
/// keywords (`TRIAN`, `GAUSS`, …) are iec too: the iec dialect reads them with the same meaning,
/// so they never change how a file evaluates.
pub(crate) fn detect(text: &str) -> Guess {
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut after_assign = false;
    let mut in_defuzzify = false;
    let mut blocks = 0usize;
    let mut second_block = None;
    let mut jfl_shapes = false;
    let mut lower_rules = None;
    let mut extensions = false;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            let word = &text[start..i];
            if after_assign {
                if FUZZYLITE_SHAPES.contains(&word) {
                    return Guess::found(
                        Dialect::Fuzzylite,
                        Reason::FuzzyliteShape,
                        Span::new(start, i),
                    );
                }
                jfl_shapes |= JFL_SHAPES.iter().any(|k| k.eq_ignore_ascii_case(word));
            }
            after_assign = false;
            if word.eq_ignore_ascii_case("DEFUZZIFY") {
                in_defuzzify = true;
            } else if word.eq_ignore_ascii_case("END_DEFUZZIFY") {
                in_defuzzify = false;
            } else if word.eq_ignore_ascii_case("ACCU") && in_defuzzify {
                return Guess::found(
                    Dialect::Fuzzylite,
                    Reason::AccuInDefuzzify,
                    Span::new(start, i),
                );
            } else if word.eq_ignore_ascii_case("FUNCTION_BLOCK") {
                blocks += 1;
                if blocks == 2 {
                    second_block = Some(Span::new(start, i));
                }
            } else if word.eq_ignore_ascii_case("RULETABLE") || word.eq_ignore_ascii_case("OPTION")
            {
                extensions = true;
            } else if (word == "if" || word == "then") && lower_rules.is_none() {
                lower_rules = Some(Span::new(start, i));
            }
            continue;
        }
        if c == b':' && bytes.get(i + 1) == Some(&b'=') {
            after_assign = true;
            i += 2;
            continue;
        }
        if !c.is_ascii_whitespace() {
            after_assign = false;
        }
        i += 1;
    }
    if extensions {
        Guess {
            dialect: Dialect::Iec,
            by_default: false,
            reason: None,
            jfl_shapes,
        }
    } else if let Some(at) = second_block {
        Guess::found(Dialect::Jfuzzylogic, Reason::SeveralBlocks, at)
    } else if let Some(at) = lower_rules {
        Guess::found(Dialect::Fuzzylite, Reason::LowerCaseRules, at)
    } else {
        Guess {
            dialect: Dialect::Iec,
            by_default: true,
            reason: None,
            jfl_shapes,
        }
    }
}

/// What in the text chose a dialect other than iec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Reason {
    /// A fuzzylite term class (`Triangle`, …).
    FuzzyliteShape,
    /// `ACCU` inside `DEFUZZIFY`, where only fuzzylite puts it.
    AccuInDefuzzify,
    /// A second `FUNCTION_BLOCK`.
    SeveralBlocks,
    /// Lower-case `if`/`then`, as fuzzylite writes rules.
    LowerCaseRules,
}

impl Reason {
    /// Why the text reads as its dialect, for the note `check` prints.
    pub(crate) fn explain(self) -> &'static str {
        match self {
            Reason::FuzzyliteShape => "this term class is fuzzylite's",
            Reason::AccuInDefuzzify => "`ACCU` inside `DEFUZZIFY` is where fuzzylite puts it",
            Reason::SeveralBlocks => "several `FUNCTION_BLOCK`s in one file are jFuzzyLogic's",
            Reason::LowerCaseRules => "lower-case `if … then` rules are fuzzylite's",
        }
    }
}

/// What [`detect`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Guess {
    pub dialect: Dialect,
    /// Nothing in the text points at a dialect (plain IEC syntax, which jFuzzyLogic reads too).
    pub by_default: bool,
    /// What chose a dialect other than iec, and where.
    pub reason: Option<(Reason, Span)>,
    /// jFuzzyLogic's shape keywords occur (read as iec, the file may have been written for
    /// jFuzzyLogic, whose parser groups `AND`/`OR` differently).
    pub jfl_shapes: bool,
}

impl Guess {
    fn found(dialect: Dialect, reason: Reason, at: Span) -> Self {
        Self {
            dialect,
            by_default: false,
            reason: Some((reason, at)),
            jfl_shapes: false,
        }
    }
}
