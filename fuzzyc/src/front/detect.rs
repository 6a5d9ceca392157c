//! Dialect detection from comment-free text (`docs/language.md` §3), in one linear scan of words.

use crate::ir::Dialect;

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

/// Guesses the dialect: fuzzylite class-name shapes or `ACCU` inside `DEFUZZIFY` mean
/// fuzzylite; this project's extensions (`RULETABLE`, `OPTION`) mean iec; jFuzzyLogic shape
/// keywords or several `FUNCTION_BLOCK`s mean jFuzzyLogic; lower-case rule keywords
/// (`if … then`) mean fuzzylite; anything else is iec, and [`Guess::by_default`] says so.
pub(crate) fn detect(text: &str) -> Guess {
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut after_assign = false;
    let mut in_defuzzify = false;
    let mut blocks = 0usize;
    let mut jfl_shape = false;
    let mut lower_rules = false;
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
                    return Guess::found(Dialect::Fuzzylite);
                }
                if JFL_SHAPES.iter().any(|k| k.eq_ignore_ascii_case(word)) {
                    jfl_shape = true;
                }
            }
            after_assign = false;
            if word.eq_ignore_ascii_case("DEFUZZIFY") {
                in_defuzzify = true;
            } else if word.eq_ignore_ascii_case("END_DEFUZZIFY") {
                in_defuzzify = false;
            } else if word.eq_ignore_ascii_case("ACCU") && in_defuzzify {
                return Guess::found(Dialect::Fuzzylite);
            } else if word.eq_ignore_ascii_case("FUNCTION_BLOCK") {
                blocks += 1;
            } else if word.eq_ignore_ascii_case("RULETABLE") || word.eq_ignore_ascii_case("OPTION")
            {
                extensions = true;
            } else if word == "if" || word == "then" {
                lower_rules = true;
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
        Guess::found(Dialect::Iec)
    } else if jfl_shape || blocks > 1 {
        Guess::found(Dialect::Jfuzzylogic)
    } else if lower_rules {
        Guess::found(Dialect::Fuzzylite)
    } else {
        Guess {
            dialect: Dialect::Iec,
            by_default: true,
        }
    }
}

/// What [`detect`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Guess {
    pub dialect: Dialect,
    /// Nothing in the text points at a dialect (plain IEC syntax, which jFuzzyLogic reads too).
    pub by_default: bool,
}

impl Guess {
    fn found(dialect: Dialect) -> Self {
        Self {
            dialect,
            by_default: false,
        }
    }
}
