//! The front end: FCL text in any dialect → checked [`crate::ir::Module`] plus every diagnostic.
//!
//! Pipeline: [`decode`] (bytes → text, BOM stripped) → comment stripping (offsets kept) →
//! dialect detection → one pest grammar (`fcl.pest`) with per-statement recovery → syntax tree
//! → lowering into the IR with every check. [`compile`] runs it all.
//!
//! Spans are byte offsets into [`SourceFile::text`]: a caller that builds the text from other
//! material (the `fuzzy!` macro rebuilds it from Rust tokens) maps them back with its own span
//! map. A space after a number's sign is accepted (`- 1`) for that reason.
//!
//! Errors stop nothing: a statement that does not parse is skipped up to its `;` or the next
//! statement keyword and explained by re-parsing it strictly, so every problem of the file is
//! reported at once. Names declared by a skipped statement are not reported again as undefined.
//! Warnings are dropped once the file has syntax errors (they would mostly be echoes).
//!
//! # Dialect differences handled here
//!
//! * Keywords are case-insensitive in every dialect; identifiers compare case-insensitively.
//! * `;` ends statements in iec and jFuzzyLogic (a missing one is [`codes::MISSING_SEMI`]);
//!   fuzzylite is line based and `;` is optional.
//! * `AND` binds tighter than `OR` in iec and fuzzylite; jFuzzyLogic reads them with equal
//!   precedence, left to right.
//! * A `WITH w` after the last conclusion weighs the whole rule (IEC 61131-7, jFuzzyLogic and
//!   fuzzylite all put it there): it applies to every conclusion that has no `WITH` of its own.
//!   A `WITH` between conclusions applies to the one before it.
//! * `ACCU : NONE;` (written by `fuzzyc fmt`) means "no ACCU given" and satisfies the iec check.
//! * Hedges may be mixed with `NOT` in any order: `x IS very NOT cold` is `[Very, Not]`.
//! * `METHOD : COGSS` (fuzzylite's spelling) or `WS` is the weighted sum.
//! * A bare number is a [`Shape::Singleton`](crate::ir::Shape::Singleton) in iec/jFuzzyLogic and
//!   a [`Shape::Constant`](crate::ir::Shape::Constant) in fuzzylite.
//! * `x IS any` (fuzzylite, no term) becomes the hedge [`Hedge::Any`](crate::ir::Hedge::Any)
//!   applied to the variable's first term (μ = 1 whatever the term).
//! * In a `Function` formula, `x` (when no variable is called `x`) is the point where the
//!   membership is evaluated; it is lowered to [`Expr::Var`](crate::ir::Expr::Var) of the term's
//!   own variable. `pi` and `e` are constants.
//! * A missing `METHOD` in iec/jFuzzyLogic means `COG` (IEC 61131-7, jFuzzyLogic) for the
//!   singleton check; the IR keeps `None`.
//!
//! # Shape parameter order (source → [`Shape`](crate::ir::Shape))
//!
//! | source | IR |
//! |---|---|
//! | `TRIAN a b c`, `Triangle a b c [h]` | `Triangle { a, b, c }` |
//! | `TRAPE a b c d`, `Trapezoid a b c d [h]` | `Trapezoid { a, b, c, d }` |
//! | `GAUSS m σ`, `Gaussian m σ [h]` | `Gaussian { mean, sigma }` |
//! | `GAUSS2 m1 σ1 m2 σ2`, `GaussianProduct m1 σ1 m2 σ2 [h]` | `GaussianProduct` |
//! | `GBELL a b m` | `Bell { center: m, width: a, slope: b }` |
//! | `Bell c w s [h]` | `Bell { center: c, width: w, slope: s }` |
//! | `SIGM g c` | `Sigmoid { inflection: c, slope: g }` |
//! | `Sigmoid c g [h]` | `Sigmoid { inflection: c, slope: g }` |
//! | `DSIGM g1 c1 g2 c2` | `SigmoidDifferenceJ { slope1: g1, inflection1: c1, slope2: g2, inflection2: c2 }` |
//! | `COSINE w c` | `Cosine { center: c, width: 2·w }` |
//! | `Cosine c w [h]` | `Cosine { center: c, width: w }` |
//! | `SINGLETONS (x, μ) …` | `Singletons` |
//! | `Discrete x y x y … [h]` | `Discrete` |
//! | `FUNCTION expr`, `Function expr` | `Function { expr }` |
//! | `Rectangle`, `PiShape`, `SigmoidDifference`, `SigmoidProduct`, `Spike`, `Binary`, `Concave`, `Ramp`, `SShape`, `ZShape`, `Arc`, `SemiEllipse` | same name, fuzzylite order |
//! | `Constant v`, fuzzylite bare number | `Constant { value }` |
//! | `Linear c1 … cn [k]` (n = number of inputs) | `Linear { coefficients, constant: k or 0 }` |
//!
//! # Diagnostic codes
//!
//! | code | severity | meaning |
//! |---|---|---|
//! | E0001 | error | syntax error (`expected …, found …`) |
//! | E0002 | error | unterminated comment (points at its opening) |
//! | E0003 | error | invalid UTF-8 |
//! | E0004 | error | no `FUNCTION_BLOCK` in the file (empty file) |
//! | E0005 | error | missing `;` (iec, jFuzzyLogic) |
//! | E0006 | error | malformed number (`1.2.3`) or out of range |
//! | E0007 | error | section never closed (`END_…` missing) |
//! | E0008 | error | statement in the wrong section |
//! | E0009 | error | condition or formula nested deeper than 64 levels or longer than 4096 tokens |
//! | E0101 | error | undefined variable |
//! | E0102 | error | undefined term |
//! | E0103 | error | duplicate variable |
//! | E0104 | error | duplicate term |
//! | E0105 | error | duplicate rule number |
//! | E0106 | error | `FUZZIFY` of an output / `DEFUZZIFY` of an input |
//! | E0107 | error | a section or setting given twice |
//! | E0108 | error | conclusion about an input variable |
//! | E0109 | error | unknown shape or function name |
//! | E0110 | error | wrong number or kind of shape parameters |
//! | E0201 | error | shape parameters out of order |
//! | E0202 | error | point degree outside [0, 1] |
//! | E0203 | error | points not sorted by x |
//! | E0204 | error | σ, width or slope must be positive |
//! | E0205 | error | `RANGE` with min ≥ max |
//! | E0206 | error | NaN where a number is required |
//! | E0207 | error | `WITH` weight outside [0, 1] |
//! | E0301 | error | unknown `METHOD` |
//! | E0302 | error | unknown operator name (`AND`, `OR`, `ACT`, `ACCU`) |
//! | E0303 | error | `COGS` with continuous terms (monotonic Tsukamoto terms are allowed) |
//! | E0304 | error | integral method (`COG` …) with singleton-only terms |
//! | E0305 | error | missing `ACCU` (iec; `ACCU : NONE;` says so on purpose) |
//! | E0306 | error | bad `DEFAULT`, `LOCK` or `ENABLED` value |
//! | E0401 | error | rule-table row with the wrong number of cells |
//! | E0402 | error | duplicate rule-table row or column term |
//! | E0501 | error | bad `OPTION` value |
//! | W0001 | warning | output without `DEFAULT` |
//! | W0002 | warning | term no rule uses |
//! | W0003 | warning | input term that peaks outside its `RANGE` |
//! | W0004 | warning | part of an input's `RANGE` where every term is 0 |
//! | W0005 | warning | output no rule assigns |
//! | W0006 | warning | unknown `OPTION` name |
//! | W0007 | warning | the only empty cell of a rule table |
//! | W0008 | warning | `RULEBLOCK` without a name (iec, jFuzzyLogic) |
//! | W0009 | warning | `DEFAULT = v` instead of `DEFAULT := v` (jFuzzyLogic recovers; `;` may be missing) |
//! | W0010 | warning | duplicate rule number in the jFuzzyLogic dialect (jFuzzyLogic accepts it) |

use crate::diag::{Diagnostic, SourceFile};
use crate::ir::{Dialect, Module, Span};

mod ast;
mod detect;
mod lower;
mod syntax;

/// The stable diagnostic codes of the front end (table in the module docs).
pub mod codes {
    #![allow(missing_docs)]
    pub const SYNTAX: &str = "E0001";
    pub const UNTERMINATED_COMMENT: &str = "E0002";
    pub const INVALID_UTF8: &str = "E0003";
    pub const EMPTY: &str = "E0004";
    pub const MISSING_SEMI: &str = "E0005";
    pub const BAD_NUMBER: &str = "E0006";
    pub const MISSING_END: &str = "E0007";
    pub const MISPLACED: &str = "E0008";
    pub const TOO_COMPLEX: &str = "E0009";
    pub const UNDEFINED_VAR: &str = "E0101";
    pub const UNDEFINED_TERM: &str = "E0102";
    pub const DUPLICATE_VAR: &str = "E0103";
    pub const DUPLICATE_TERM: &str = "E0104";
    pub const DUPLICATE_RULE: &str = "E0105";
    pub const WRONG_KIND: &str = "E0106";
    pub const DUPLICATE_SETTING: &str = "E0107";
    pub const CONCLUDES_INPUT: &str = "E0108";
    pub const UNKNOWN_SHAPE: &str = "E0109";
    pub const SHAPE_ARITY: &str = "E0110";
    pub const SHAPE_ORDER: &str = "E0201";
    pub const DEGREE_RANGE: &str = "E0202";
    pub const POINTS_UNSORTED: &str = "E0203";
    pub const NOT_POSITIVE: &str = "E0204";
    pub const BAD_RANGE: &str = "E0205";
    pub const NAN_PARAM: &str = "E0206";
    pub const BAD_WEIGHT: &str = "E0207";
    pub const UNKNOWN_METHOD: &str = "E0301";
    pub const UNKNOWN_OPERATOR: &str = "E0302";
    pub const COGS_CONTINUOUS: &str = "E0303";
    pub const INTEGRAL_SINGLETONS: &str = "E0304";
    pub const MISSING_ACCU: &str = "E0305";
    pub const BAD_SETTING: &str = "E0306";
    pub const TABLE_ROW_LEN: &str = "E0401";
    pub const TABLE_DUPLICATE: &str = "E0402";
    pub const BAD_OPTION: &str = "E0501";
    pub const MISSING_DEFAULT: &str = "W0001";
    pub const UNUSED_TERM: &str = "W0002";
    pub const TERM_OUTSIDE_RANGE: &str = "W0003";
    pub const RANGE_GAP: &str = "W0004";
    pub const OUTPUT_UNASSIGNED: &str = "W0005";
    pub const UNKNOWN_OPTION: &str = "W0006";
    pub const TABLE_EMPTY_CELL: &str = "W0007";
    pub const UNNAMED_RULEBLOCK: &str = "W0008";
    pub const DEFAULT_PLAIN_EQ: &str = "W0009";
    pub const DUPLICATE_RULE_ACCEPTED: &str = "W0010";
}

/// How to read a file.
#[derive(Debug, Clone, Default)]
pub struct FrontOptions {
    /// Force a dialect instead of detecting it from the text.
    pub dialect: Option<Dialect>,
}

/// A file that checked without errors: its IR and any warnings.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The lowered, checked IR.
    pub module: Module,
    /// Warnings (never errors).
    pub warnings: Vec<Diagnostic>,
}

/// Bytes → [`SourceFile`]: checks UTF-8 (an error names the first bad byte) and strips a
/// UTF-8 byte-order mark, so spans index the text after it.
pub fn decode(bytes: &[u8], name: impl Into<String>) -> Result<SourceFile, Diagnostic> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(text) => Ok(SourceFile {
            name: name.into(),
            text: text.to_string(),
        }),
        Err(e) => {
            let at = e.valid_up_to();
            // Point at the valid text just before the bad byte (the span must index the text
            // the renderer will show, which is the valid prefix).
            let line_start = bytes[..at]
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |p| p + 1);
            Err(Diagnostic::error(
                codes::INVALID_UTF8,
                format!("invalid UTF-8 at byte {at}"),
                Span::new(line_start, at),
            )
            .with_label(format!("byte {at} (0x{:02X}) follows", bytes[at]))
            .with_help("FCL files must be UTF-8 (or ASCII) text"))
        }
    }
}

/// The dialect [`compile`] would read `text` as when none is forced.
pub fn detect_dialect(text: &str) -> Dialect {
    let mut sink = Vec::new();
    detect::detect(&syntax::strip_comments(text, &mut sink))
}

/// Parses, lowers and checks `source`. On failure returns every diagnostic found (errors and
/// warnings, in source order).
pub fn compile(source: &SourceFile, options: &FrontOptions) -> Result<Checked, Vec<Diagnostic>> {
    let mut diags = Vec::new();
    let text = syntax::strip_comments(&source.text, &mut diags);
    let dialect = options.dialect.unwrap_or_else(|| detect::detect(&text));
    let (file, fatal) = syntax::parse_file(&text, dialect, &mut diags);
    let syntax_errors = diags.iter().any(Diagnostic::is_error);
    if file.blocks.is_empty() && !syntax_errors {
        let len = text.len();
        let first = text.find(|c: char| !c.is_whitespace()).unwrap_or(len);
        diags.push(
            Diagnostic::error(
                codes::EMPTY,
                "no `FUNCTION_BLOCK` in this file",
                Span::new(first, first),
            )
            .with_help("an FCL file holds `FUNCTION_BLOCK name … END_FUNCTION_BLOCK`"),
        );
    }
    let mut module = Module {
        dialect,
        blocks: Vec::new(),
        spans: Vec::new(),
    };
    if !fatal {
        let mut sem = Vec::new();
        for block in &file.blocks {
            let (b, spans) = lower::lower_block(block, dialect, &mut sem);
            module.blocks.push(b);
            module.spans.push(spans);
        }
        if syntax_errors {
            // Warnings after a syntax error are mostly echoes of the skipped text.
            sem.retain(Diagnostic::is_error);
        }
        diags.extend(sem);
    }
    if diags.iter().any(Diagnostic::is_error) {
        diags.sort_by_key(|d| (d.span().start, d.span().end));
        Err(diags)
    } else {
        diags.sort_by_key(|d| (d.span().start, d.span().end));
        Ok(Checked {
            module,
            warnings: diags,
        })
    }
}
