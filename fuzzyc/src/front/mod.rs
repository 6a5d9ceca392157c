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
//! Every code, with its meaning, is in the registry [`crate::codes`] (and in `docs/language.md`
//! §8); [`codes`] re-exports the front end's.

use crate::diag::{Diagnostic, SourceFile};
use crate::ir::{Dialect, Module, Span};

mod ast;
mod detect;
pub mod fis;
pub(crate) mod fll;
mod lower;
pub use lower::MAX_RANGE_MAGNITUDE;
mod syntax;

/// The stable diagnostic codes of the front end, re-exported from the registry [`crate::codes`].
pub mod codes {
    pub use crate::codes::{
        BAD_NUMBER, BAD_OPTION, BAD_RANGE, BAD_SETTING, BAD_WEIGHT, BINARY, COGS_CONTINUOUS,
        CONCLUDES_INPUT, DEFAULT_PLAIN_EQ, DEGREE_RANGE, DUPLICATE_RULE, DUPLICATE_RULE_ACCEPTED,
        DUPLICATE_SETTING, DUPLICATE_TERM, DUPLICATE_VAR, EMPTY, EMPTY_BLOCK, FLL_KEY,
        INTEGRAL_SINGLETONS, INVALID_UTF8, MISPLACED, MISSING_ACCU, MISSING_DEFAULT, MISSING_END,
        MISSING_SEMI, MISSING_SEMI_INSERTED, NAN_PARAM, NOT_POSITIVE, OUTPUT_UNASSIGNED,
        POINTS_UNSORTED, RANGE_GAP, READ_AS_JFUZZYLOGIC, SHAPE_ARITY, SHAPE_ORDER, SYNTAX,
        TABLE_DUPLICATE, TABLE_EMPTY_CELL, TABLE_ROW_LEN, TERM_OUTSIDE_RANGE, TOO_COMPLEX,
        TOO_WIDE, UNDEFINED_TERM, UNDEFINED_VAR, UNKNOWN_ACTIVATION, UNKNOWN_METHOD,
        UNKNOWN_OPERATOR, UNKNOWN_OPTION, UNKNOWN_SHAPE, UNNAMED_RULEBLOCK, UNTERMINATED_COMMENT,
        UNUSED_TERM, WRONG_KIND,
    };
    pub use crate::codes::{DIALECT_DETECTED, GROUPED_OTHERWISE};
    pub use crate::codes::{FIS_RULE, FIS_STRUCTURE};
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

/// The dialect the text points at when none is forced (`docs/language.md` §3). [`compile`] reads a file that points
/// at none (plain IEC syntax) as jFuzzyLogic instead when only jFuzzyLogic can use it (W0011).
pub fn detect_dialect(text: &str) -> Dialect {
    if fis::looks_like_fis("", text) {
        return Dialect::Fis;
    }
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
    if is_fll(source, options) {
        return compile_fll(source);
    }
    let fis = match options.dialect {
        Some(d) => d == Dialect::Fis,
        None => fis::looks_like_fis(&source.name, &source.text),
    };
    if fis {
        return fis::compile(source);
    }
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
        Dialect::Fis => "fis",
        Dialect::Fll => "fll",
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

/// Whether `source` is read as FLL: forced with `--dialect fll`, or (no dialect forced) named
/// `*.fll` or starting with an FLL section header (`docs/language.md` §10).
pub fn is_fll(source: &SourceFile, options: &FrontOptions) -> bool {
    match options.dialect {
        Some(d) => d == Dialect::Fll,
        None => {
            let name = source.name.to_ascii_lowercase();
            name.ends_with(".fll") || fll::looks_like_fll(&source.text)
        }
    }
}

/// [`compile`] of an `.fll` file: its lines into the syntax tree, lowered with the fuzzylite
/// dialect's meanings, then what only FLL says (activation, per-output resolution, input
/// `lock-range`) set on the IR.
fn compile_fll(source: &SourceFile) -> Result<Checked, Vec<Diagnostic>> {
    let mut diags = Vec::new();
    let (file, extras) = fll::parse(&source.text, &mut diags);
    let syntax_errors = diags.iter().any(Diagnostic::is_error);
    if file.blocks.is_empty() && !syntax_errors {
        let len = source.text.len();
        let first = source
            .text
            .find(|c: char| !c.is_whitespace())
            .unwrap_or(len);
        diags.push(
            Diagnostic::error(
                codes::EMPTY,
                "no `Engine:`, variable or rule block in this `.fll` file",
                Span::new(first, first),
            )
            .with_help("an FLL file holds `Engine: name`, `InputVariable: name` … sections"),
        );
    }
    let mut module = Module {
        dialect: Dialect::Fll,
        blocks: Vec::new(),
        spans: Vec::new(),
    };
    let mut sem = Vec::new();
    for block in &file.blocks {
        let (mut b, spans) = lower::lower_block(block, Dialect::Fuzzylite, &mut sem);
        fll_extras(&mut b, &extras);
        module.blocks.push(b);
        module.spans.push(spans);
    }
    if syntax_errors {
        sem.retain(Diagnostic::is_error);
    }
    diags.extend(sem);
    finish(module, diags)
}

/// Sets on the lowered block what the syntax tree of an `.fll` could not hold.
fn fll_extras(b: &mut crate::ir::FunctionBlock, extras: &fll::Extras) {
    for ((_, rb), a) in b.rule_blocks.iter_mut().zip(&extras.activations) {
        if let Some((a, _)) = a {
            rb.activation = *a;
        }
    }
    for (_, v) in b.variables.iter_mut() {
        if v.kind == crate::ir::VarKind::Input
            && extras
                .locked_inputs
                .iter()
                .any(|n| n.eq_ignore_ascii_case(&v.name))
        {
            v.lock_range = true;
        }
    }
    // One resolution for every integral output becomes the block's; otherwise each output that
    // gives one keeps its own.
    let given = |name: &str| {
        extras
            .resolutions
            .iter()
            .find(|(n, _, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, r, _)| *r)
    };
    let integral: Vec<Option<u32>> = b
        .variables
        .iter()
        .filter(|(_, v)| {
            v.defuzz
                .as_ref()
                .and_then(|d| d.method)
                .is_some_and(|m| m.is_integral())
        })
        .map(|(_, v)| given(&v.name))
        .collect();
    if let Some(&Some(first)) = integral.first()
        && integral.iter().all(|r| *r == Some(first))
    {
        b.options.resolution = Some(first);
        return;
    }
    for (_, v) in b.variables.iter_mut() {
        if let (Some(r), Some(d)) = (given(&v.name), v.defuzz.as_mut()) {
            d.resolution = Some(r);
        }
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
    finish(module, diags)
}

/// The end of every reading: errors, or the module with its reading warnings, sorted.
fn finish(module: Module, mut diags: Vec<Diagnostic>) -> Result<Checked, Vec<Diagnostic>> {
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
