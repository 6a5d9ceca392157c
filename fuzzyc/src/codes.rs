//! The registry of diagnostic codes: every code any stage of `fuzzyc` reports is defined here,
//! once, and [`ALL`] lists them with a one-line summary (`docs/language.md` §8 prints the same
//! table; `tests/docs_codes.rs` keeps the two equal and fails on a code literal elsewhere).
//!
//! `E` codes are errors, `W` codes warnings, `N` codes notes. The hundreds group them by stage: E00xx syntax,
//! E01xx names and structure, E02xx numbers and shapes, E03xx methods and operators, E04xx rule
//! tables, E05xx `OPTION`, E06xx what a semantics profile needs (from
//! [`crate::interp::Engine::new`]), E07xx the fixed-point generator, E09xx the file's bytes,
//! W00xx the front end's warnings. The stage modules re-export their codes under the names they
//! use ([`crate::front::codes`], [`crate::interp::codes`], [`crate::back::fixed::codes`]).
//! A code, once given, keeps its meaning.

/// Syntax error (`expected …, found …`).
pub const SYNTAX: &str = "E0001";
/// Unterminated comment (points at its opening).
pub const UNTERMINATED_COMMENT: &str = "E0002";
/// Invalid UTF-8 (from `diag::decode`, naming the bad bytes).
pub const INVALID_UTF8: &str = "E0003";
/// No `FUNCTION_BLOCK` in the file (empty file).
pub const EMPTY: &str = "E0004";
/// Missing `;` (iec; W0012 in jFuzzyLogic).
pub const MISSING_SEMI: &str = "E0005";
/// Malformed number (`1.2.3`) or out of range.
pub const BAD_NUMBER: &str = "E0006";
/// Section never closed (`END_…` missing).
pub const MISSING_END: &str = "E0007";
/// Statement in the wrong section.
pub const MISPLACED: &str = "E0008";
/// Condition or formula nested deeper than 64 levels or longer than 4096 tokens.
pub const TOO_COMPLEX: &str = "E0009";
/// An `.fll` key fuzzylite does not have (`docs/language.md` §10).
pub const FLL_KEY: &str = "E0010";
/// A `.fis` file's structure: a section or key missing or unknown, or a count that disagrees.
pub const FIS_STRUCTURE: &str = "E0020";
/// Undefined variable.
pub const UNDEFINED_VAR: &str = "E0101";
/// Undefined term.
pub const UNDEFINED_TERM: &str = "E0102";
/// Duplicate variable.
pub const DUPLICATE_VAR: &str = "E0103";
/// Duplicate term.
pub const DUPLICATE_TERM: &str = "E0104";
/// Duplicate rule number.
pub const DUPLICATE_RULE: &str = "E0105";
/// `FUZZIFY` of an output or `DEFUZZIFY` of an input.
pub const WRONG_KIND: &str = "E0106";
/// A section or setting given twice.
pub const DUPLICATE_SETTING: &str = "E0107";
/// Conclusion about an input variable.
pub const CONCLUDES_INPUT: &str = "E0108";
/// Unknown shape or function name.
pub const UNKNOWN_SHAPE: &str = "E0109";
/// Wrong number or kind of shape parameters.
pub const SHAPE_ARITY: &str = "E0110";
/// A `.fis` rule the toolbox rejects or fuzzyc cannot read.
pub const FIS_RULE: &str = "E0121";
/// Shape parameters out of order.
pub const SHAPE_ORDER: &str = "E0201";
/// Point degree outside [0, 1].
pub const DEGREE_RANGE: &str = "E0202";
/// Points not sorted by x.
pub const POINTS_UNSORTED: &str = "E0203";
/// Σ, width or slope must be positive.
pub const NOT_POSITIVE: &str = "E0204";
/// `RANGE` with min ≥ max.
pub const BAD_RANGE: &str = "E0205";
/// NaN where a number is required.
pub const NAN_PARAM: &str = "E0206";
/// `WITH` weight outside [0, 1].
pub const BAD_WEIGHT: &str = "E0207";
/// A finite `RANGE` end beyond ±1e300 (±inf is an unbounded variable; its width or COG's sums would
/// overflow f64), or the breakpoints of a shape (`TRIAN`, `TRAPE`, points …) farther apart than an
/// f64 holds (`last − first` overflows to ∞; sampling would give NaN).
pub const TOO_WIDE: &str = "E0208";
/// Unknown `METHOD`.
pub const UNKNOWN_METHOD: &str = "E0301";
/// Unknown operator name (`AND`, `OR`, `ACT`, `ACCU`).
pub const UNKNOWN_OPERATOR: &str = "E0302";
/// `COGS` with continuous terms (monotonic Tsukamoto terms are allowed).
pub const COGS_CONTINUOUS: &str = "E0303";
/// Integral method (`COG` …) with singleton-only terms.
pub const INTEGRAL_SINGLETONS: &str = "E0304";
/// Missing `ACCU` (iec; `ACCU : NONE;` says so on purpose).
pub const MISSING_ACCU: &str = "E0305";
/// Bad `DEFAULT`, `LOCK` or `ENABLED` value.
pub const BAD_SETTING: &str = "E0306";
/// Unknown fuzzylite activation method, or bad parameters of one (`.fll` `activation:`).
pub const UNKNOWN_ACTIVATION: &str = "E0307";
/// Rule-table row with the wrong number of cells.
pub const TABLE_ROW_LEN: &str = "E0401";
/// Duplicate rule-table row or column term.
pub const TABLE_DUPLICATE: &str = "E0402";
/// Bad `OPTION` value.
pub const BAD_OPTION: &str = "E0501";
/// The resolution is outside [`crate::ir::RESOLUTION_LIMITS`] (E06xx: what the semantics profile
/// needs and the block does not give, from [`crate::resolve`]; `check` and `eval`
/// report them).
pub const RESOLUTION: &str = "E0601";
/// An output with rules but no `METHOD` (iec, fuzzylite; jFuzzyLogic takes `COG`).
pub const NO_METHOD: &str = "E0602";
/// A continuous term on a weighted (COGS, weighted sum) output.
pub const NOT_WEIGHTED: &str = "E0603";
/// Tsukamoto and Takagi-Sugeno terms on one output (fuzzylite).
pub const TSUKAMOTO_MIX: &str = "E0604";
/// An integral defuzzifier without `RANGE` (iec; jFuzzyLogic estimates it from the terms).
pub const NO_RANGE: &str = "E0605";
/// `and` in a rule whose block has no `AND` (fuzzylite).
pub const NO_AND: &str = "E0606";
/// `or` in a rule whose block has no `OR` (fuzzylite).
pub const NO_OR: &str = "E0607";
/// A conclusion about a variable that is not an output.
pub const NOT_AN_OUTPUT: &str = "E0608";
/// No `ACCU` for an output (iec; fuzzylite with an integral defuzzifier; jFuzzyLogic takes `SUM`).
pub const NO_ACCU: &str = "E0609";
/// No `ACT` for an integral output (fuzzylite).
pub const NO_ACT: &str = "E0610";
/// A construct the fixed-point code generator cannot compile (E07xx: `fuzzyc gen`, `fuzzy!`,
/// `eval --backend fixed`).
pub const GEN_UNSUPPORTED: &str = "E0701";
/// A bad generator option (`fixed`, `resolution` outside 2..=4096, `block`, the runtime path).
pub const GEN_BAD_OPTION: &str = "E0702";
/// A limit of the generated tables (terms, rules, samples) exceeded.
pub const GEN_LIMIT: &str = "E0703";
/// A value that does not fit the chosen fixed-point type.
pub const GEN_RANGE: &str = "E0704";
/// NUL byte: a binary file, not text (from `diag::decode`).
pub const BINARY: &str = "E0901";
/// Output without `DEFAULT`.
pub const MISSING_DEFAULT: &str = "W0001";
/// Term no rule uses.
pub const UNUSED_TERM: &str = "W0002";
/// Input term that peaks outside its `RANGE`.
pub const TERM_OUTSIDE_RANGE: &str = "W0003";
/// Part of an input's `RANGE` where every term is 0.
pub const RANGE_GAP: &str = "W0004";
/// Output no rule assigns.
pub const OUTPUT_UNASSIGNED: &str = "W0005";
/// Unknown `OPTION` name.
pub const UNKNOWN_OPTION: &str = "W0006";
/// The only empty cell of a rule table.
pub const TABLE_EMPTY_CELL: &str = "W0007";
/// `RULEBLOCK` without a name (iec, jFuzzyLogic).
pub const UNNAMED_RULEBLOCK: &str = "W0008";
/// `DEFAULT = v` instead of `DEFAULT := v` (jFuzzyLogic recovers; `;` may be missing).
pub const DEFAULT_PLAIN_EQ: &str = "W0009";
/// Duplicate rule number in the jFuzzyLogic dialect (jFuzzyLogic accepts it).
pub const DUPLICATE_RULE_ACCEPTED: &str = "W0010";
/// A file in plain IEC syntax read as jFuzzyLogic, because only jFuzzyLogic can use it (no `ACCU`,
/// a rule number twice, an integral output without `RANGE`).
pub const READ_AS_JFUZZYLOGIC: &str = "W0011";
/// Missing `;` in the jFuzzyLogic dialect (its parser inserts it and reads on).
pub const MISSING_SEMI_INSERTED: &str = "W0012";
/// A `FUNCTION_BLOCK` that declares no variables and no rules.
pub const EMPTY_BLOCK: &str = "W0013";
/// `ACCU` given in `DEFUZZIFY` and, differently, in a rule block concluding that output.
pub const ACCU_OVERRIDDEN: &str = "W0014";
/// A condition read as IEC that jFuzzyLogic, whose shape keywords the file uses, groups
/// differently.
pub const GROUPED_OTHERWISE: &str = "W0015";
/// The dialect was detected from something only it writes (a note, not a warning).
pub const DIALECT_DETECTED: &str = "N0001";

/// Every code with its one-line summary, in code order.
pub const ALL: &[(&str, &str)] = &[
    (SYNTAX, "syntax error (`expected …, found …`)"),
    (
        UNTERMINATED_COMMENT,
        "unterminated comment (points at its opening)",
    ),
    (
        INVALID_UTF8,
        "invalid UTF-8 (from `diag::decode`, naming the bad bytes)",
    ),
    (EMPTY, "no `FUNCTION_BLOCK` in the file (empty file)"),
    (MISSING_SEMI, "missing `;` (iec; W0012 in jFuzzyLogic)"),
    (BAD_NUMBER, "malformed number (`1.2.3`) or out of range"),
    (MISSING_END, "section never closed (`END_…` missing)"),
    (MISPLACED, "statement in the wrong section"),
    (
        TOO_COMPLEX,
        "condition or formula nested deeper than 64 levels or longer than 4096 tokens",
    ),
    (FLL_KEY, "an `.fll` key fuzzylite does not have"),
    (
        FIS_STRUCTURE,
        "`.fis`: a section or key missing or unknown, or a count (`NumInputs`, `NumMFs`, `NumRules` …) that disagrees with the file",
    ),
    (UNDEFINED_VAR, "undefined variable"),
    (UNDEFINED_TERM, "undefined term"),
    (DUPLICATE_VAR, "duplicate variable"),
    (DUPLICATE_TERM, "duplicate term"),
    (DUPLICATE_RULE, "duplicate rule number"),
    (
        WRONG_KIND,
        "`FUZZIFY` of an output or `DEFUZZIFY` of an input",
    ),
    (DUPLICATE_SETTING, "a section or setting given twice"),
    (CONCLUDES_INPUT, "conclusion about an input variable"),
    (UNKNOWN_SHAPE, "unknown shape or function name"),
    (SHAPE_ARITY, "wrong number or kind of shape parameters"),
    (
        FIS_RULE,
        "`.fis` rule with no condition, a connection other than 1 or 2, a hedge on a Mamdani conclusion, or a negated Sugeno conclusion",
    ),
    (SHAPE_ORDER, "shape parameters out of order"),
    (DEGREE_RANGE, "point degree outside [0, 1]"),
    (POINTS_UNSORTED, "points not sorted by x"),
    (NOT_POSITIVE, "σ, width or slope must be positive"),
    (BAD_RANGE, "`RANGE` with min ≥ max"),
    (NAN_PARAM, "NaN where a number is required"),
    (BAD_WEIGHT, "`WITH` weight outside [0, 1]"),
    (
        TOO_WIDE,
        "a finite `RANGE` end beyond ±1e300, or shape breakpoints farther apart than an f64 holds",
    ),
    (UNKNOWN_METHOD, "unknown `METHOD`"),
    (
        UNKNOWN_OPERATOR,
        "unknown operator name (`AND`, `OR`, `ACT`, `ACCU`)",
    ),
    (
        COGS_CONTINUOUS,
        "`COGS` with continuous terms (monotonic Tsukamoto terms are allowed)",
    ),
    (
        INTEGRAL_SINGLETONS,
        "integral method (`COG` …) with singleton-only terms",
    ),
    (
        MISSING_ACCU,
        "missing `ACCU` (iec; `ACCU : NONE;` says so on purpose)",
    ),
    (BAD_SETTING, "bad `DEFAULT`, `LOCK` or `ENABLED` value"),
    (
        UNKNOWN_ACTIVATION,
        "unknown fuzzylite activation method, or bad parameters of one (`.fll` `activation:`)",
    ),
    (
        TABLE_ROW_LEN,
        "rule-table row with the wrong number of cells",
    ),
    (TABLE_DUPLICATE, "duplicate rule-table row or column term"),
    (BAD_OPTION, "bad `OPTION` value"),
    (RESOLUTION, "the resolution is outside 2..=10⁷"),
    (
        NO_METHOD,
        "an output with rules but no `METHOD` (iec, fuzzylite; jFuzzyLogic takes `COG`)",
    ),
    (
        NOT_WEIGHTED,
        "a continuous term on a weighted (COGS, weighted sum) output",
    ),
    (
        TSUKAMOTO_MIX,
        "Tsukamoto and Takagi-Sugeno terms on one output (fuzzylite)",
    ),
    (
        NO_RANGE,
        "an integral defuzzifier without `RANGE` (iec; jFuzzyLogic estimates it from the terms)",
    ),
    (
        NO_AND,
        "`and` in a rule whose block has no `AND` (fuzzylite)",
    ),
    (NO_OR, "`or` in a rule whose block has no `OR` (fuzzylite)"),
    (
        NOT_AN_OUTPUT,
        "a conclusion about a variable that is not an output",
    ),
    (
        NO_ACCU,
        "no `ACCU` for an output (iec; fuzzylite with an integral defuzzifier; jFuzzyLogic takes `SUM`)",
    ),
    (NO_ACT, "no `ACT` for an integral output (fuzzylite)"),
    (
        GEN_UNSUPPORTED,
        "a construct the fixed-point code generator cannot compile",
    ),
    (
        GEN_BAD_OPTION,
        "a bad generator option (`fixed`, `resolution` outside 2..=4096, `block`, the runtime path)",
    ),
    (
        GEN_LIMIT,
        "a limit of the generated tables (terms, rules, samples) exceeded",
    ),
    (
        GEN_RANGE,
        "a value that does not fit the chosen fixed-point type",
    ),
    (
        BINARY,
        "NUL byte: a binary file, not text (from `diag::decode`)",
    ),
    (
        DIALECT_DETECTED,
        "note: the dialect, and so the semantics profile, was detected from something only it writes",
    ),
    (MISSING_DEFAULT, "output without `DEFAULT`"),
    (UNUSED_TERM, "term no rule uses"),
    (
        TERM_OUTSIDE_RANGE,
        "input term that peaks outside its `RANGE`",
    ),
    (
        RANGE_GAP,
        "part of an input's `RANGE` where every term is 0",
    ),
    (OUTPUT_UNASSIGNED, "output no rule assigns"),
    (UNKNOWN_OPTION, "unknown `OPTION` name"),
    (TABLE_EMPTY_CELL, "the only empty cell of a rule table"),
    (
        UNNAMED_RULEBLOCK,
        "`RULEBLOCK` without a name (iec, jFuzzyLogic)",
    ),
    (
        DEFAULT_PLAIN_EQ,
        "`DEFAULT = v` instead of `DEFAULT := v` (jFuzzyLogic recovers; `;` may be missing)",
    ),
    (
        DUPLICATE_RULE_ACCEPTED,
        "duplicate rule number in the jFuzzyLogic dialect (jFuzzyLogic accepts it)",
    ),
    (
        READ_AS_JFUZZYLOGIC,
        "a file in plain IEC syntax read as jFuzzyLogic, because only jFuzzyLogic can use it",
    ),
    (
        MISSING_SEMI_INSERTED,
        "missing `;` in the jFuzzyLogic dialect (its parser inserts it and reads on)",
    ),
    (
        EMPTY_BLOCK,
        "a `FUNCTION_BLOCK` that declares no variables and no rules",
    ),
    (
        ACCU_OVERRIDDEN,
        "`ACCU` in `DEFUZZIFY` and a different one in a rule block concluding that output: the output's own is used",
    ),
    (
        GROUPED_OTHERWISE,
        "a condition jFuzzyLogic would group otherwise (the file uses its shape keywords; IEC binds `AND` tighter than `OR`)",
    ),
];

#[cfg(test)]
mod tests {
    use super::ALL;

    #[test]
    fn codes_are_unique_sorted_and_well_formed() {
        for pair in ALL.windows(2) {
            assert!(pair[0].0 < pair[1].0, "{} before {}", pair[0].0, pair[1].0);
        }
        for (code, summary) in ALL {
            assert!(
                code.len() == 5
                    && (code.starts_with('E') || code.starts_with('W') || code.starts_with('N'))
            );
            assert!(code[1..].bytes().all(|b| b.is_ascii_digit()), "{code}");
            assert!(!summary.is_empty() && !summary.contains('|') && !summary.contains('\n'));
        }
    }
}
