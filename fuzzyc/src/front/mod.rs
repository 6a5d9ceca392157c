//! The front end: FCL text in any dialect → checked [`crate::ir::Module`] plus every diagnostic.
//!
//! Pipeline: [`crate::diag::decode`] (bytes → text, BOM stripped; invalid UTF-8 and NUL bytes
//! are reported there) → comment stripping (offsets kept) →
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
//! Warnings are dropped once the file has syntax errors (they would mostly be echoes). A block
//! comment that runs to the end of the file is reported alone (with any syntax error before
//! it): the sections it swallowed would only add "never closed" and "undefined" echoes. A rule
//! with an error does not make the terms it names "unused" or its output "unassigned".
//! Diagnostics come sorted by the position of their primary span.
//!
//! # Dialect differences handled here
//!
//! * Keywords are case-insensitive in every dialect; identifiers compare case-insensitively.
//! * `;` ends statements in iec and jFuzzyLogic (a missing one is [`codes::MISSING_SEMI`]; a
//!   warning, [`codes::MISSING_SEMI_INSERTED`], in jFuzzyLogic, whose parser inserts it);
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
//! | `(x, μ) …` points | `Points` (iec, jFuzzyLogic); `Discrete` in fuzzylite (its FCL importer's reading: numpy's `interp`, the later point at a vertical edge) |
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
//! | E0003 | error | invalid UTF-8 (from [`crate::diag::decode`], naming the bad bytes) |
//! | E0004 | error | no `FUNCTION_BLOCK` in the file (empty file) |
//! | E0005 | error | missing `;` (iec; W0012 in jFuzzyLogic) |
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
//! | E0208 | error | a finite `RANGE` end beyond ±1e300 (±inf is an unbounded variable; its width or COG's sums would overflow f64), or the breakpoints of a shape (`TRIAN`, `TRAPE`, points …) farther apart than an f64 holds (`last − first` overflows to ∞; sampling would give NaN) |
//! | E0301 | error | unknown `METHOD` |
//! | E0302 | error | unknown operator name (`AND`, `OR`, `ACT`, `ACCU`) |
//! | E0303 | error | `COGS` with continuous terms (monotonic Tsukamoto terms are allowed) |
//! | E0304 | error | integral method (`COG` …) with singleton-only terms |
//! | E0305 | error | missing `ACCU` (iec; `ACCU : NONE;` says so on purpose) |
//! | E0306 | error | bad `DEFAULT`, `LOCK` or `ENABLED` value |
//! | E0401 | error | rule-table row with the wrong number of cells |
//! | E0402 | error | duplicate rule-table row or column term |
//! | E0501 | error | bad `OPTION` value |
//! | E0601 | error | the resolution is outside 2..=10⁷ ([`crate::ir::RESOLUTION_LIMITS`]; E06xx: what the semantics profile needs and the block does not give, from [`crate::interp::Engine::new`]; `check` and `eval` report them) |
//! | E0602 | error | an output with rules but no `METHOD` (iec, fuzzylite; jFuzzyLogic takes `COG`) |
//! | E0603 | error | a continuous term on a weighted (COGS, weighted sum) output |
//! | E0604 | error | Tsukamoto and Takagi-Sugeno terms on one output (fuzzylite) |
//! | E0605 | error | an integral defuzzifier without `RANGE` (iec; jFuzzyLogic estimates it from the terms) |
//! | E0606 | error | `and` in a rule whose block has no `AND` (fuzzylite) |
//! | E0607 | error | `or` in a rule whose block has no `OR` (fuzzylite) |
//! | E0608 | error | a conclusion about a variable that is not an output |
//! | E0609 | error | no `ACCU` for an output (iec; fuzzylite with an integral defuzzifier; jFuzzyLogic takes `SUM`) |
//! | E0610 | error | no `ACT` for an integral output (fuzzylite) |
//! | E0701 | error | a construct the fixed-point code generator cannot compile (E07xx: `fuzzyc gen`, `fuzzy!`, `eval --backend fixed`) |
//! | E0702 | error | a bad generator option (`fixed`, `resolution` outside 2..=4096, `block`) |
//! | E0703 | error | a limit of the generated tables (terms, rules, samples) exceeded |
//! | E0704 | error | a value that does not fit the chosen fixed-point type |
//! | E0901 | error | NUL byte: a binary file, not text (from [`crate::diag::decode`]) |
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
//! | W0011 | warning | a file in plain IEC syntax read as jFuzzyLogic, because only jFuzzyLogic can use it (no `ACCU`, a rule number twice, an integral output without `RANGE`) |
//! | W0012 | warning | missing `;` in the jFuzzyLogic dialect (its parser inserts it and reads on) |
//! | W0013 | warning | a `FUNCTION_BLOCK` that declares no variables and no rules |
//! | W0014 | warning | `ACCU` given in `DEFUZZIFY` and, differently, in a rule block concluding that output: the output's own is used ([`crate::resolve`]) |

use crate::diag::{Diagnostic, SourceFile};
use crate::ir::{Dialect, Module, Span};

mod ast;
mod detect;
mod lower;
pub use lower::MAX_RANGE_MAGNITUDE;
mod syntax;

/// The stable diagnostic codes of the front end (table in the module docs).
pub mod codes {
    #![allow(missing_docs)]
    pub const SYNTAX: &str = "E0001";
    pub const UNTERMINATED_COMMENT: &str = "E0002";
    pub const INVALID_UTF8: &str = "E0003";
    pub const BINARY: &str = "E0901";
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
    pub const TOO_WIDE: &str = "E0208";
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
    pub const READ_AS_JFUZZYLOGIC: &str = "W0011";
    pub const MISSING_SEMI_INSERTED: &str = "W0012";
    /// A `FUNCTION_BLOCK` with nothing in it.
    pub const EMPTY_BLOCK: &str = "W0013";
    /// The dialect was detected from something only it writes (a note, not a warning).
    pub const DIALECT_DETECTED: &str = "N0001";
    /// A condition read as IEC that jFuzzyLogic, whose shape keywords the file uses, groups
    /// differently.
    pub const GROUPED_OTHERWISE: &str = "W0015";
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
    /// Which dialect, and so which profile, the text was read as and why, when something in it
    /// chose a dialect other than iec (a note, N0001).
    pub dialect_note: Option<Diagnostic>,
}

impl Checked {
    /// What a command shows of the reading: the warnings and the dialect note, in source order.
    pub fn reported(&self) -> Vec<Diagnostic> {
        let mut all = self.warnings.clone();
        all.extend(self.dialect_note.clone());
        all.sort_by_key(|d| (d.span().start, d.span().end));
        all
    }
}

/// The dialect the text points at when none is forced (§1). [`compile`] reads a file that points
/// at none (plain IEC syntax) as jFuzzyLogic instead when only jFuzzyLogic can use it (W0011).
pub fn detect_dialect(text: &str) -> Dialect {
    let mut sink = Vec::new();
    detect::detect(&syntax::strip_comments(text, &mut sink)).dialect
}

/// Parses, lowers and checks `source`. On failure returns every diagnostic found (errors and
/// warnings, in source order).
///
/// Without a forced dialect, a file in plain IEC syntax is read as iec, unless iec rejects it
/// for what jFuzzyLogic supplies (a missing `ACCU`, a rule number used twice, an integral
/// output without `RANGE`) and jFuzzyLogic reads it without errors: most such files in the
/// wild were written for jFuzzyLogic. Then it is read as jFuzzyLogic, with warning W0011.
pub fn compile(source: &SourceFile, options: &FrontOptions) -> Result<Checked, Vec<Diagnostic>> {
    if let Some(dialect) = options.dialect {
        return compile_as(source, dialect);
    }
    let mut sink = Vec::new();
    let guess = detect::detect(&syntax::strip_comments(&source.text, &mut sink));
    let iec = compile_as(source, guess.dialect);
    if let Some((reason, at)) = guess.reason {
        return iec.map(|mut checked| {
            checked.dialect_note = Some(dialect_note(guess.dialect, reason, at));
            checked
        });
    }
    if !guess.by_default {
        return iec;
    }
    let Some((why, fix, span)) = only_jfuzzylogic_reads(&iec) else {
        return match iec {
            Ok(mut checked) if guess.jfl_shapes => {
                checked.warnings.extend(grouped_otherwise(&checked, source));
                Ok(checked)
            }
            other => other,
        };
    };
    match compile_as(source, Dialect::Jfuzzylogic) {
        Ok(mut checked) => {
            checked.warnings.push(
                Diagnostic::warning(
                    codes::READ_AS_JFUZZYLOGIC,
                    format!("read as jFuzzyLogic: {why}"),
                    span,
                )
                .with_help(format!(
                    "nothing in the file is specific to one dialect; {fix} to read it as IEC, \
                     or pass `--dialect jfuzzylogic`"
                )),
            );
            checked
                .warnings
                .sort_by_key(|d| (d.span().start, d.span().end));
            Ok(checked)
        }
        Err(_) => iec,
    }
}

/// The first rule of a file read as iec that jFuzzyLogic, whose shape keywords the file uses,
/// would group differently (it gives `AND` and `OR` one precedence): a warning, since the two
/// readings mean different things.
fn grouped_otherwise(iec: &Checked, source: &SourceFile) -> Option<Diagnostic> {
    let jfl = compile_as(source, Dialect::Jfuzzylogic).ok()?;
    for ((a, b), spans) in iec
        .module
        .blocks
        .iter()
        .zip(&jfl.module.blocks)
        .zip(&iec.module.spans)
    {
        for ((bi, (_, ra)), (_, rb)) in a.rule_blocks.iter().enumerate().zip(b.rule_blocks.iter()) {
            for (ri, (x, y)) in ra.rules.iter().zip(&rb.rules).enumerate() {
                if x.antecedent != y.antecedent {
                    let at = spans.rules.get(bi).and_then(|r| r.get(ri)).copied()?;
                    return Some(
                        Diagnostic::warning(
                            codes::GROUPED_OTHERWISE,
                            "jFuzzyLogic groups this condition differently: read as IEC, `AND` \
                             binds tighter than `OR`",
                            at,
                        )
                        .with_help(
                            "add parentheses to say which is meant, or pass `--dialect \
                             jfuzzylogic` if the file was written for jFuzzyLogic",
                        ),
                    );
                }
            }
        }
    }
    None
}

/// Says which dialect, and so which semantics profile, a file is read under and why.
fn dialect_note(dialect: Dialect, reason: detect::Reason, at: Span) -> Diagnostic {
    let name = match dialect {
        Dialect::Iec => "iec",
        Dialect::Jfuzzylogic => "jfuzzylogic",
        Dialect::Fuzzylite => "fuzzylite",
    };
    Diagnostic::note(
        codes::DIALECT_DETECTED,
        format!("read as the {name} dialect and evaluated under its profile"),
        at,
    )
    .with_label(reason.explain())
    .with_help(format!(
        "`--dialect` chooses the dialect, `--semantics` the profile (here `{name}`)"
    ))
}

/// Why the iec reading fails where jFuzzyLogic would not, what would make it IEC, and where:
/// errors only of the kinds jFuzzyLogic accepts, or an integral output without `RANGE` (which
/// the iec profile cannot evaluate and jFuzzyLogic estimates from the terms).
fn only_jfuzzylogic_reads(
    iec: &Result<Checked, Vec<Diagnostic>>,
) -> Option<(String, String, Span)> {
    match iec {
        Err(diags) => {
            let mut errors = diags.iter().filter(|d| d.is_error());
            let first = errors.clone().next()?;
            if !errors.all(|d| [codes::MISSING_ACCU, codes::DUPLICATE_RULE].contains(&d.code)) {
                return None;
            }
            let (why, fix) = if first.code == codes::MISSING_ACCU {
                (
                    "a rule block has no `ACCU` (jFuzzyLogic takes `SUM`)",
                    "give every rule block an `ACCU`",
                )
            } else {
                (
                    "a rule number is used twice in one rule block (jFuzzyLogic accepts it)",
                    "number each rule once",
                )
            };
            Some((why.to_owned(), fix.to_owned(), first.span()))
        }
        Ok(checked) => checked
            .module
            .blocks
            .iter()
            .zip(&checked.module.spans)
            .find_map(|(block, spans)| {
                let (h, v) = block.outputs().find(|(h, v)| {
                    let method = v.defuzz.as_ref().and_then(|d| d.method);
                    let integral = match method {
                        Some(m) => m.is_integral(),
                        None => !v.terms.iter().all(|t| block.terms[*t].shape.is_weighted()),
                    };
                    let concluded = block.rule_blocks.iter().any(|(_, rb)| {
                        rb.rules
                            .iter()
                            .any(|r| r.consequents.iter().any(|c| c.var == *h))
                    });
                    v.range.is_none() && integral && concluded
                })?;
                Some((
                    format!(
                        "output `{}` has no RANGE (jFuzzyLogic estimates it from the terms)",
                        v.name
                    ),
                    format!("give `{}` a `RANGE := (min .. max);`", v.name),
                    spans.variables.get(h.index()).copied()?,
                ))
            }),
    }
}

/// [`compile`] in a given dialect.
fn compile_as(source: &SourceFile, dialect: Dialect) -> Result<Checked, Vec<Diagnostic>> {
    let mut diags = Vec::new();
    let text = syntax::strip_comments(&source.text, &mut diags);
    // A block comment that never closes blanks out the rest of the file.
    let open_comment = diags
        .iter()
        .find(|d| d.code == codes::UNTERMINATED_COMMENT)
        .map(|d| d.span().start as usize);
    let (file, mut fatal) = syntax::parse_file(&text, dialect, &mut diags);
    if let Some(at) = open_comment {
        // Keep the comment's error and the syntax errors before it; drop the echoes of the
        // swallowed text: errors at the end of the file and sections that run into the comment.
        // Lowering is skipped, its errors would be echoes too (terms and rules lost).
        diags.retain(|d| {
            if d.code == codes::UNTERMINATED_COMMENT {
                return true;
            }
            if d.code == codes::MISSING_END {
                let end = d.labels.iter().map(|l| l.span.start as usize).max();
                return end.is_some_and(|e| e <= at && !text[e..at].trim().is_empty());
            }
            (d.span().start as usize) < at
        });
        fatal = true;
    }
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
        for (block, spans) in module.blocks.iter().zip(&module.spans) {
            diags.extend(
                crate::resolve::reading_warnings(block)
                    .iter()
                    .map(|w| w.to_diagnostic(Some(spans))),
            );
        }
        diags.sort_by_key(|d| (d.span().start, d.span().end));
        Ok(Checked {
            module,
            warnings: diags,
            dialect_note: None,
        })
    }
}
