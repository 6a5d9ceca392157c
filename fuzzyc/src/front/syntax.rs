//! Text → syntax tree: comment stripping, the pest grammar (`fcl.pest`), error recovery and
//! the translation of pest errors into diagnostics that name keywords, not grammar rules.

use super::ast::*;
use super::codes;
use crate::diag::Diagnostic;
use crate::ir::{Dialect, Hedge, Span, VarKind};
use pest::Parser;
use pest::iterators::Pair;

#[derive(pest_derive::Parser)]
#[grammar = "front/fcl.pest"]
struct FclParser;

/// Replaces every comment (and a leading BOM) by spaces, keeping newlines, so byte offsets are
/// unchanged. `(* *)` and `/* */` may span lines; `//` and `#` run to the end of the line, and so
/// does `%` when it is the first non-blank character of a line (fuzzylite). An unterminated block
/// comment is reported at its opening.
pub(crate) fn strip_comments(text: &str, diags: &mut Vec<Diagnostic>) -> String {
    let src = text.as_bytes();
    let mut out = src.to_vec();
    let mut i = 0;
    let mut line_start = true;
    if src.starts_with("\u{FEFF}".as_bytes()) {
        out[..3].fill(b' ');
        i = 3;
    }
    let blank = |out: &mut [u8], from: usize, to: usize| {
        for b in &mut out[from..to] {
            if *b != b'\n' {
                *b = b' ';
            }
        }
    };
    while i < src.len() {
        let c = src[i];
        let next = src.get(i + 1).copied();
        let to_eol = |from: usize| {
            src[from..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(src.len(), |p| from + p)
        };
        match (c, next) {
            (b'/', Some(b'/')) | (b'#', _) => {
                let end = to_eol(i);
                blank(&mut out, i, end);
                i = end;
            }
            (b'%', _) if line_start => {
                let end = to_eol(i);
                blank(&mut out, i, end);
                i = end;
            }
            (b'(', Some(b'*')) | (b'/', Some(b'*')) => {
                let close: &[u8] = if c == b'(' { b"*)" } else { b"*/" };
                match src[i + 2..].windows(2).position(|w| w == close) {
                    Some(p) => {
                        let end = i + 2 + p + 2;
                        blank(&mut out, i, end);
                        i = end;
                    }
                    None => {
                        let closer = if c == b'(' { "*)" } else { "*/" };
                        diags.push(
                            Diagnostic::error(
                                codes::UNTERMINATED_COMMENT,
                                "unterminated comment",
                                Span::new(i, i + 2),
                            )
                            .with_label("this comment is never closed")
                            .with_help(format!("close it with `{closer}`")),
                        );
                        blank(&mut out, i, src.len());
                        i = src.len();
                    }
                }
            }
            _ => {
                if c == b'\n' {
                    line_start = true;
                } else if !c.is_ascii_whitespace() {
                    line_start = false;
                }
                i += 1;
            }
        }
    }
    // Only ASCII bytes were written over whole UTF-8 sequences (comment delimiters are ASCII),
    // so the result is still valid UTF-8.
    String::from_utf8(out).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

struct Builder<'t, 'd> {
    text: &'t str,
    dialect: Dialect,
    diags: &'d mut Vec<Diagnostic>,
    /// Set when a whole section could not be read (later checks would only cascade).
    fatal: bool,
    /// Current nesting of parentheses / `NOT` in a condition or formula.
    depth: usize,
    /// Names declared by statements that were skipped (see [`Block::skipped_names`]).
    skipped: Vec<String>,
    /// The last "never closed" error, which enclosing sections ending at the same place join.
    open_end: Option<OpenEnd>,
}

/// See [`Builder::open_end`].
struct OpenEnd {
    /// Index of the error in the diagnostics.
    index: usize,
    /// Where the missing keywords were expected.
    at: u32,
    /// The missing keywords, innermost first.
    keywords: Vec<&'static str>,
}

/// Nesting limit for conditions and formulas: deeper trees would endanger the stack of every
/// later pass (and no controller needs them).
const MAX_DEPTH: usize = 64;
/// Most tokens in one condition or formula (bounds the size and depth of its tree).
const MAX_TOKENS: usize = 4096;

/// Punctuation rules: named so that "expected `:=`" can be said, skipped when reading children.
fn is_punct(rule: Rule) -> bool {
    matches!(
        rule,
        Rule::colon | Rule::becomes | Rule::comma | Rule::dotdot | Rule::lparen | Rule::rparen
    )
}

/// The children of a pair, without punctuation.
fn kids(pair: Pair<'_, Rule>) -> impl Iterator<Item = Pair<'_, Rule>> {
    pair.into_inner().filter(|p| !is_punct(p.as_rule()))
}

/// The pair's span without the whitespace pest may have skipped after its last token.
fn span_of(pair: &Pair<'_, Rule>) -> Span {
    let s = pair.as_span();
    let trimmed = s.as_str().trim_end().len();
    Span::new(s.start(), s.start() + trimmed)
}

fn ident(pair: Pair<'_, Rule>) -> Ident {
    Ident {
        name: pair.as_str().to_string(),
        span: span_of(&pair),
    }
}

/// Human names of grammar rules, for "expected …" messages.
fn describe(rule: Rule) -> Option<&'static str> {
    use Rule::*;
    Some(match rule {
        kw_function_block => "`FUNCTION_BLOCK`",
        kw_end_function_block => "`END_FUNCTION_BLOCK`",
        kw_var_input | var_input => "`VAR_INPUT`",
        kw_var_output | var_output => "`VAR_OUTPUT`",
        kw_end_var => "`END_VAR`",
        kw_fuzzify | fuzzify => "`FUZZIFY`",
        kw_end_fuzzify => "`END_FUZZIFY`",
        kw_defuzzify | defuzzify => "`DEFUZZIFY`",
        kw_end_defuzzify => "`END_DEFUZZIFY`",
        kw_ruleblock | ruleblock => "`RULEBLOCK`",
        kw_end_ruleblock => "`END_RULEBLOCK`",
        kw_option | option_block => "`OPTION`",
        kw_end_option => "`END_OPTION`",
        kw_ruletable | ruletable => "`RULETABLE`",
        kw_end_ruletable => "`END_RULETABLE`",
        kw_term | term_def => "`TERM`",
        kw_range | range_stmt | var_range => "`RANGE`",
        kw_method | method_stmt => "`METHOD`",
        kw_default | default_stmt => "`DEFAULT`",
        kw_accu | accu_stmt => "`ACCU`",
        kw_act => "`ACT`",
        kw_and => "`AND`",
        kw_or => "`OR`",
        op_kw | op_stmt => "an operator setting (`AND`, `OR`, `ACT`, `ACCU`)",
        kw_rule | rule_stmt => "`RULE`",
        kw_if => "`IF`",
        kw_then => "`THEN`",
        kw_is => "`IS`",
        kw_with => "`WITH`",
        kw_not | not_cond => "`NOT`",
        kw_lock | lock_stmt => "`LOCK`",
        kw_enabled | enabled_stmt => "`ENABLED`",
        kw_function | func_shape => "`FUNCTION`",
        conn => "`AND` or `OR`",
        ident | call_shape | rt_header | rt_row | word => "a name",
        var_decl => "a variable declaration `name : REAL;`",
        number | bad_number | unumber => "a number",
        point | points => "a point `(x, y)`",
        range_lit => "a range `(min .. max)`",
        shape => "a membership function",
        expr | call | neg | pos => "an expression",
        add | sub | mul | div | rem | pow => "an operator",
        condition | is_cond | paren_cond => "a condition `variable IS term`",
        conclusion | conclusions => "a conclusion `variable IS term`",
        hedge => "a hedge",
        semi => "`;`",
        colon => "`:`",
        becomes => "`:=`",
        comma => "`,`",
        dotdot => "`..`",
        lparen => "`(`",
        rparen => "`)`",
        assign => "`:=`",
        option_stmt => "an option `name := value;`",
        rule_num => "a rule number",
        EOI => "end of file",
        strict_top => "`FUNCTION_BLOCK`",
        strict_item => {
            "a section (`VAR_INPUT`, `VAR_OUTPUT`, `FUZZIFY`, `DEFUZZIFY`, `RULEBLOCK`, `OPTION`) or `END_FUNCTION_BLOCK`"
        }
        strict_var => "a declaration `name : REAL;` or `END_VAR`",
        strict_sect => {
            "a statement (`TERM`, `RANGE`, `METHOD`, `DEFAULT`, `ACCU`, …) or the section's `END_…`"
        }
        strict_rb => {
            "a rule `RULE n : IF … THEN …;`, an operator setting (`AND : MIN;` …) or `END_RULEBLOCK`"
        }
        strict_option => "an option `name := value;` or `END_OPTION`",
        strict_rt_row => "a table row `term : cell cell … ;` or `END_RULETABLE`",
        _ => return None,
    })
}

/// The token found at `pos`, for "found …": a word, a number, one character or end of file.
fn found_at(text: &str, pos: usize) -> (Span, String) {
    let rest = &text[pos..];
    let Some(first) = rest.chars().next() else {
        return (Span::new(pos, pos), "end of file".to_string());
    };
    let len = if rest.starts_with(":=") || rest.starts_with("..") {
        2
    } else if first.is_ascii_alphanumeric() || first == '_' || first == '.' {
        rest.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.'))
            .unwrap_or(rest.len())
    } else {
        first.len_utf8()
    };
    let tok = &rest[..len];
    let shown = if first.is_control() {
        format!("{first:?}")
    } else {
        format!("`{tok}`")
    };
    (Span::new(pos, pos + len), shown)
}

/// Turns a pest error (positions relative to `offset`) into a diagnostic.
/// How many parentheses are open at the end of `text`.
fn paren_depth(text: &str) -> usize {
    text.bytes().fold(0usize, |d, b| match b {
        b'(' => d + 1,
        b')' => d.saturating_sub(1),
        _ => d,
    })
}

fn pest_error(text: &str, offset: usize, e: &pest::error::Error<Rule>) -> Diagnostic {
    let pos = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    };
    let pos = (offset + pos).min(text.len());
    let (span, found) = found_at(text, pos);
    // Parentheses nested far beyond the limit make the parser give up inside them: say why
    // rather than only where (the depth counted from where this parse started).
    if paren_depth(&text[offset.min(pos)..pos]) > MAX_DEPTH {
        return Diagnostic::error(
            codes::TOO_COMPLEX,
            format!("parentheses nested more than {MAX_DEPTH} levels deep"),
            span,
        )
        .with_help("split it into several rules or terms");
    }
    let mut expected: Vec<&'static str> = Vec::new();
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = &e.variant {
        for r in positives {
            if let Some(d) = describe(*r)
                && !expected.contains(&d)
            {
                expected.push(d);
            }
        }
    }
    let message = match expected.len() {
        0 => format!("unexpected {found}"),
        1 => format!("expected {}, found {found}", expected[0]),
        n if n <= 6 => format!(
            "expected {} or {}, found {found}",
            expected[..n - 1].join(", "),
            expected[n - 1]
        ),
        _ => format!(
            "expected {}, … or {}, found {found}",
            expected[..4].join(", "),
            expected[expected.len() - 1]
        ),
    };
    let label = match expected.first() {
        Some(first) if expected.len() == 1 => format!("expected {first}"),
        _ => "unexpected here".to_string(),
    };
    let mut d = Diagnostic::error(codes::SYNTAX, message, span).with_label(label);
    if let Some(help) = keyword_hint(&text[span.range()], &expected) {
        d = d.with_help(help);
    }
    d
}

const KEYWORDS: &[&str] = &[
    "FUNCTION_BLOCK",
    "END_FUNCTION_BLOCK",
    "VAR_INPUT",
    "VAR_OUTPUT",
    "END_VAR",
    "FUZZIFY",
    "END_FUZZIFY",
    "DEFUZZIFY",
    "END_DEFUZZIFY",
    "RULEBLOCK",
    "END_RULEBLOCK",
    "OPTION",
    "END_OPTION",
    "RULETABLE",
    "END_RULETABLE",
    "TERM",
    "RANGE",
    "METHOD",
    "DEFAULT",
    "ACCU",
    "ACT",
    "RULE",
    "THEN",
    "WITH",
    "LOCK",
    "ENABLED",
];

/// `did you mean` for a word that is one or two edits from a keyword.
fn keyword_hint(found: &str, expected: &[&str]) -> Option<String> {
    if found.is_empty() || !found.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return None;
    }
    let upper = found.to_ascii_uppercase();
    let candidates = expected
        .iter()
        .filter_map(|e| e.strip_prefix('`').and_then(|e| e.strip_suffix('`')))
        .filter(|k| k.chars().all(|c| c.is_ascii_alphabetic() || c == '_'))
        .chain(KEYWORDS.iter().copied());
    let mut best: Option<(usize, &str)> = None;
    for k in candidates {
        if k == upper {
            continue;
        }
        let d = edit_distance(&upper, k);
        let limit = if k.len() <= 3 { 1 } else { 2 };
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, k));
        }
    }
    best.map(|(_, k)| format!("did you mean `{k}`?"))
}

fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len().abs_diff(b.len()) > 2 {
        return 3;
    }
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

impl Builder<'_, '_> {
    /// Explains a skipped `bad_*` node by re-parsing it with the strict rule.
    fn bad(&mut self, pair: &Pair<'_, Rule>, strict: Rule) {
        let start = pair.as_span().start();
        // The strict parse fails inside the skipped text or at the token after it; giving it
        // only a little more than that keeps pest's error construction (which scans to the end
        // of its input) from making many errors quadratic.
        let mut limit = (pair.as_span().end() + 256).min(self.text.len());
        while !self.text.is_char_boundary(limit) {
            limit += 1;
        }
        let d = match FclParser::parse(strict, &self.text[start..limit]) {
            Err(e) => pest_error(self.text, start, &e),
            Ok(_) => {
                let (span, found) = found_at(self.text, start);
                Diagnostic::error(codes::SYNTAX, format!("unexpected {found}"), span)
            }
        };
        if matches!(strict, Rule::strict_top | Rule::strict_item) {
            self.fatal = true;
        }
        // Remember what the skipped statement would have declared.
        let mut words = self.text[start..pair.as_span().end()]
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .filter(|w| !w.is_empty());
        let declared = match strict {
            Rule::strict_var => words.next(),
            Rule::strict_sect => match words.next() {
                Some(w) if w.eq_ignore_ascii_case("TERM") => words.next(),
                _ => None,
            },
            _ => None,
        };
        if let Some(name) = declared {
            self.skipped.push(name.to_ascii_lowercase());
        }
        self.diags.push(d);
    }

    /// Reports a condition or formula that is nested too deeply or too long.
    fn too_complex(&mut self, pair: &Pair<'_, Rule>, what: &str) {
        let span = span_of(pair);
        let start = span.start as usize;
        let (first, _) = found_at(self.text, start);
        let d = Diagnostic::error(
            codes::TOO_COMPLEX,
            format!("this {what} is too complex (more than {MAX_DEPTH} levels of nesting or {MAX_TOKENS} tokens)"),
            Span::new(start, first.end as usize),
        )
        .with_help("split it into several rules or terms");
        self.diags.push(d);
    }

    fn needs_semi(&self) -> bool {
        self.dialect != Dialect::Fuzzylite
    }

    /// Reports a statement without its `;` (where the dialect requires one).
    fn check_semi(&mut self, pair: &Pair<'_, Rule>) {
        if !self.needs_semi() {
            return;
        }
        let has = kids(pair.clone()).any(|p| p.as_rule() == Rule::semi);
        if !has {
            let span = span_of(pair);
            let end = Span::new(span.end as usize, span.end as usize);
            // jFuzzyLogic's parser (ANTLR 3) inserts a missing `;`, says so and reads on.
            let d = if self.dialect == Dialect::Jfuzzylogic {
                Diagnostic::warning(
                    codes::MISSING_SEMI_INSERTED,
                    "missing `;` after this statement",
                    span,
                )
                .with_help("jFuzzyLogic inserts it and reads on; iec requires it")
            } else {
                Diagnostic::error(
                    codes::MISSING_SEMI,
                    "missing `;` after this statement",
                    span,
                )
                .with_help("statements end with `;`")
            };
            self.diags.push(
                d.with_label("this statement is not ended by `;`")
                    .with_secondary(end, "add `;` here"),
            );
        }
    }

    fn check_end(&mut self, pair: &Pair<'_, Rule>, end: Rule, what: &str, header: Span) {
        if !kids(pair.clone()).any(|p| p.as_rule() == end) {
            let span = span_of(pair);
            let at = Span::new(span.end as usize, span.end as usize);
            let kw = describe(end).unwrap_or("the end keyword");
            // Sections are checked innermost first. An enclosing section that stops at the same
            // place (a truncated file) joins the inner one's error instead of adding its own.
            if let Some(open) = &mut self.open_end
                && open.at == at.start
                && let Some(d) = self.diags.get_mut(open.index)
                && d.code == codes::MISSING_END
            {
                open.keywords.push(kw);
                d.help = Some(format!("add {}", open.keywords.join(", then ")));
                d.labels.push(crate::diag::Label {
                    span: header,
                    message: format!("this {what} is not closed either"),
                    primary: false,
                });
                return;
            }
            self.open_end = Some(OpenEnd {
                index: self.diags.len(),
                at: at.start,
                keywords: vec![kw],
            });
            self.diags.push(
                Diagnostic::error(
                    codes::MISSING_END,
                    format!("{what} is never closed"),
                    header,
                )
                .with_label(format!("this {what} has no {kw}"))
                .with_secondary(at, format!("expected {kw} here"))
                .with_help(format!("add {kw}")),
            );
        }
    }

    fn num(&mut self, pair: Pair<'_, Rule>) -> Num {
        let span = span_of(&pair);
        let s = pair.as_str();
        if pair.as_rule() == Rule::bad_number {
            self.diags.push(
                Diagnostic::error(codes::BAD_NUMBER, format!("malformed number `{s}`"), span)
                    .with_label("a number has at most one decimal point"),
            );
            return Num { value: 0.0, span };
        }
        let lower = s.to_ascii_lowercase();
        let (neg, body) = match lower.strip_prefix('-') {
            Some(b) => (true, b.trim_start()),
            None => (
                false,
                lower.strip_prefix('+').unwrap_or(&lower).trim_start(),
            ),
        };
        let v = match body {
            "nan" => Some(f64::NAN),
            "inf" | "infinity" => Some(f64::INFINITY),
            _ => body.parse::<f64>().ok(),
        };
        match v {
            Some(v)
                if v.is_finite() || !body.chars().next().is_some_and(|c| c.is_ascii_digit()) =>
            {
                Num {
                    value: if neg { -v } else { v },
                    span,
                }
            }
            _ => {
                self.diags.push(
                    Diagnostic::error(
                        codes::BAD_NUMBER,
                        format!("number `{s}` is out of range"),
                        span,
                    )
                    .with_label("too large for a 64-bit float"),
                );
                Num { value: 0.0, span }
            }
        }
    }

    fn value(&mut self, pair: Pair<'_, Rule>) -> ValueAst {
        match pair.as_rule() {
            Rule::ident => ValueAst::Ident(ident(pair)),
            _ => ValueAst::Num(self.num(pair)),
        }
    }

    fn range(&mut self, pair: Pair<'_, Rule>) -> RangeLit {
        let span = span_of(&pair);
        let mut inner = kids(pair);
        let (Some(a), Some(b)) = (inner.next(), inner.next()) else {
            let n = Num { value: 0.0, span };
            return RangeLit {
                min: n,
                max: n,
                span,
            };
        };
        let min = self.num(a);
        let max = self.num(b);
        RangeLit { min, max, span }
    }

    fn block(&mut self, pair: Pair<'_, Rule>) -> Block {
        let full = span_of(&pair);
        let mut block = Block {
            name: None,
            header: full,
            vars: Vec::new(),
            sections: Vec::new(),
            rule_blocks: Vec::new(),
            options: Vec::new(),
            skipped_names: Vec::new(),
        };
        let skipped_before = self.skipped.len();
        let mut header_end = full.start;
        let p2 = pair.clone();
        for item in kids(pair) {
            match item.as_rule() {
                Rule::kw_function_block => header_end = span_of(&item).end,
                Rule::ident => {
                    header_end = span_of(&item).end;
                    block.name = Some(ident(item));
                }
                Rule::var_input => self.vars(item, VarKind::Input, &mut block.vars),
                Rule::var_output => self.vars(item, VarKind::Output, &mut block.vars),
                Rule::fuzzify => block
                    .sections
                    .push(self.section(item, SectionKind::Fuzzify)),
                Rule::defuzzify => block
                    .sections
                    .push(self.section(item, SectionKind::Defuzzify)),
                Rule::ruleblock => block.rule_blocks.push(self.rule_block(item)),
                Rule::option_block => block.options.push(self.option_block(item)),
                Rule::bad_item => self.bad(&item, Rule::strict_item),
                _ => {}
            }
        }
        block.header = Span {
            start: full.start,
            end: header_end,
        };
        self.check_end(
            &p2,
            Rule::kw_end_function_block,
            "FUNCTION_BLOCK",
            block.header,
        );
        block.skipped_names = self.skipped.split_off(skipped_before);
        block
    }

    fn vars(&mut self, pair: Pair<'_, Rule>, kind: VarKind, out: &mut Vec<VarDecl>) {
        let first = out.len();
        let p2 = pair.clone();
        let mut header = span_of(&pair);
        for item in kids(pair) {
            match item.as_rule() {
                Rule::kw_var_input | Rule::kw_var_output => header = span_of(&item),
                Rule::var_decl => {
                    self.check_semi(&item);
                    let mut inner = kids(item);
                    let name = inner.next().map(ident);
                    let _ty = inner.next();
                    let range = inner
                        .find(|p| p.as_rule() == Rule::range_lit)
                        .map(|p| self.range(p));
                    if let Some(name) = name {
                        out.push(VarDecl { kind, name, range });
                    }
                }
                Rule::var_range => {
                    self.check_semi(&item);
                    let span = span_of(&item);
                    let r = item
                        .into_inner()
                        .find(|p| p.as_rule() == Rule::range_lit)
                        .map(|p| self.range(p));
                    match (out.len() > first, r) {
                        (true, Some(r)) => {
                            if let Some(last) = out.last_mut() {
                                last.range = Some(r);
                            }
                        }
                        _ => self.diags.push(
                            Diagnostic::error(
                                codes::MISPLACED,
                                "`RANGE` before any variable declaration",
                                span,
                            )
                            .with_help("write `RANGE := (min .. max);` after `name : REAL;`"),
                        ),
                    }
                }
                Rule::bad_stmt => self.bad(&item, Rule::strict_var),
                _ => {}
            }
        }
        self.check_end(&p2, Rule::kw_end_var, "variable block", header);
    }

    fn section(&mut self, pair: Pair<'_, Rule>, kind: SectionKind) -> Section {
        let p2 = pair.clone();
        let mut inner = kids(pair);
        let kw = inner.next().map_or(Span::default(), |p| span_of(&p));
        let var = inner.next().map_or(
            Ident {
                name: String::new(),
                span: kw,
            },
            ident,
        );
        let header = kw.to(var.span);
        let mut stmts = Vec::new();
        for item in inner {
            if item.as_rule() == Rule::bad_stmt {
                self.bad(&item, Rule::strict_sect);
            } else if let Some(s) = self.stmt(item) {
                stmts.push(s);
            }
        }
        let (end, what) = match kind {
            SectionKind::Fuzzify => (Rule::kw_end_fuzzify, "FUZZIFY"),
            SectionKind::Defuzzify => (Rule::kw_end_defuzzify, "DEFUZZIFY"),
        };
        self.check_end(&p2, end, what, header);
        Section {
            kind,
            var,
            header,
            stmts,
        }
    }

    fn stmt(&mut self, pair: Pair<'_, Rule>) -> Option<Stmt> {
        let span = span_of(&pair);
        let rule = pair.as_rule();
        if matches!(
            rule,
            Rule::kw_end_fuzzify | Rule::kw_end_defuzzify | Rule::kw_fuzzify | Rule::kw_defuzzify
        ) {
            return None;
        }
        let plain_default = rule == Rule::default_stmt
            && pair
                .clone()
                .into_inner()
                .any(|p| p.as_rule() == Rule::assign && p.as_str() == "=");
        if !plain_default {
            // `DEFAULT = v` without `;` is jFuzzyLogic's recoverable typo (W0009 says so).
            self.check_semi(&pair);
        }
        let mut inner = kids(pair).filter(|p| p.as_rule() != Rule::semi);
        let kind = match rule {
            Rule::term_def => {
                inner.next(); // TERM
                let name = ident(inner.next()?);
                let shape = self.shape(inner.next()?)?;
                StmtKind::Term(TermDef { name, shape })
            }
            Rule::range_stmt => {
                let r = inner.find(|p| p.as_rule() == Rule::range_lit)?;
                StmtKind::Range(self.range(r))
            }
            Rule::method_stmt => {
                StmtKind::Method(inner.find(|p| p.as_rule() == Rule::ident).map(ident))
            }
            Rule::default_stmt => {
                inner.next(); // DEFAULT
                let plain_eq = inner.next()?.as_str() == "=";
                let value = self.value(inner.next()?);
                let or = inner.next().map(ident);
                StmtKind::Default {
                    value,
                    or,
                    plain_eq,
                }
            }
            Rule::accu_stmt => StmtKind::Accu(ident(inner.nth(1)?)),
            Rule::lock_stmt => StmtKind::Lock(inner.skip(1).map(ident).collect()),
            Rule::enabled_stmt => StmtKind::Enabled(ident(inner.nth(1)?)),
            Rule::op_stmt => StmtKind::Op(op_kind(inner.next()?)),
            _ => return None,
        };
        Some(Stmt { kind, span })
    }

    fn shape(&mut self, pair: Pair<'_, Rule>) -> Option<ShapeAst> {
        let inner = kids(pair).next()?;
        Some(match inner.as_rule() {
            Rule::func_shape => {
                let e = kids(inner).nth(1)?;
                ShapeAst::Function {
                    expr: self.expr(e)?,
                }
            }
            Rule::points => {
                let mut pts = Vec::new();
                for p in kids(inner) {
                    let mut xy = kids(p);
                    let x = self.value(xy.next()?);
                    let y = self.value(xy.next()?);
                    pts.push((x, y));
                }
                ShapeAst::Points(pts)
            }
            Rule::call_shape => {
                let mut it = kids(inner);
                let name = ident(it.next()?);
                let mut args = Vec::new();
                for a in it {
                    if a.as_rule() == Rule::point {
                        let s = span_of(&a);
                        let mut xy = kids(a);
                        let x = self.value(xy.next()?);
                        let y = self.value(xy.next()?);
                        args.push(ArgAst::Point(x, y, s));
                    } else {
                        args.push(ArgAst::Value(self.value(a)));
                    }
                }
                ShapeAst::Call { name, args }
            }
            _ => ShapeAst::Number(self.num(inner)),
        })
    }

    fn expr(&mut self, pair: Pair<'_, Rule>) -> Option<ExprAst> {
        use pest::pratt_parser::{Assoc, Op, PrattParser};
        let pratt = PrattParser::new()
            .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
            .op(Op::infix(Rule::mul, Assoc::Left)
                | Op::infix(Rule::div, Assoc::Left)
                | Op::infix(Rule::rem, Assoc::Left))
            .op(Op::prefix(Rule::neg) | Op::prefix(Rule::pos))
            .op(Op::infix(Rule::pow, Assoc::Right));
        self.expr_with(&pratt, pair)
    }

    fn expr_with(
        &mut self,
        pratt: &pest::pratt_parser::PrattParser<Rule>,
        pair: Pair<'_, Rule>,
    ) -> Option<ExprAst> {
        if self.depth >= MAX_DEPTH
            || (self.depth == 0 && pair.clone().into_inner().flatten().count() > MAX_TOKENS)
        {
            self.too_complex(&pair, "formula");
            return None;
        }
        self.depth += 1;
        let result = self.expr_inner(pratt, pair);
        self.depth -= 1;
        result
    }

    fn expr_inner(
        &mut self,
        pratt: &pest::pratt_parser::PrattParser<Rule>,
        pair: Pair<'_, Rule>,
    ) -> Option<ExprAst> {
        let mut failed = false;
        let result = pratt
            .map_primary(|p| match p.as_rule() {
                Rule::unumber => ExprAst::Num(p.as_str().parse().unwrap_or(f64::NAN)),
                Rule::ident => ExprAst::Ident(ident(p)),
                Rule::expr => self.expr_with(pratt, p).unwrap_or_else(|| {
                    failed = true;
                    ExprAst::Num(0.0)
                }),
                Rule::call => {
                    let mut it = p.into_inner();
                    let name = it.next().map(ident);
                    let args: Vec<ExprAst> = it
                        .map(|a| {
                            self.expr_with(pratt, a).unwrap_or_else(|| {
                                failed = true;
                                ExprAst::Num(0.0)
                            })
                        })
                        .collect();
                    match name {
                        Some(n) => ExprAst::Call(n, args),
                        None => {
                            failed = true;
                            ExprAst::Num(0.0)
                        }
                    }
                }
                _ => {
                    failed = true;
                    ExprAst::Num(0.0)
                }
            })
            .map_prefix(|op, arg| match op.as_rule() {
                Rule::neg => ExprAst::Neg(Box::new(arg)),
                _ => arg,
            })
            .map_infix(|lhs, op, rhs| {
                let op = match op.as_rule() {
                    Rule::add => BinOpAst::Add,
                    Rule::sub => BinOpAst::Sub,
                    Rule::mul => BinOpAst::Mul,
                    Rule::div => BinOpAst::Div,
                    Rule::rem => BinOpAst::Rem,
                    _ => BinOpAst::Pow,
                };
                ExprAst::Bin(op, Box::new(lhs), Box::new(rhs))
            })
            .parse(pair.into_inner());
        (!failed).then_some(result)
    }

    fn rule_block(&mut self, pair: Pair<'_, Rule>) -> RuleBlockAst {
        let p2 = pair.clone();
        let mut rb = RuleBlockAst {
            name: None,
            header: span_of(&pair),
            items: Vec::new(),
        };
        for item in kids(pair) {
            let span = span_of(&item);
            match item.as_rule() {
                Rule::kw_ruleblock => rb.header = span,
                Rule::ident => {
                    rb.header = rb.header.to(span);
                    rb.name = Some(ident(item));
                }
                Rule::op_stmt => {
                    self.check_semi(&item);
                    let mut it = kids(item);
                    if let (Some(k), Some(n)) = (it.next(), it.next()) {
                        rb.items.push(RbItem::Op {
                            kind: op_kind(k),
                            name: ident(n),
                            span,
                        });
                    }
                }
                Rule::enabled_stmt => {
                    self.check_semi(&item);
                    if let Some(v) = kids(item).nth(1) {
                        rb.items.push(RbItem::Enabled { value: ident(v) });
                    }
                }
                Rule::rule_stmt => {
                    self.check_semi(&item);
                    if let Some(r) = self.rule(item) {
                        rb.items.push(RbItem::Rule(r));
                    }
                }
                Rule::ruletable => {
                    if let Some(t) = self.table(item) {
                        rb.items.push(RbItem::Table(t));
                    }
                }
                Rule::bad_stmt => self.bad(&item, Rule::strict_rb),
                _ => {}
            }
        }
        self.check_end(&p2, Rule::kw_end_ruleblock, "RULEBLOCK", rb.header);
        rb
    }

    fn rule(&mut self, pair: Pair<'_, Rule>) -> Option<RuleAst> {
        let span = span_of(&pair);
        let mut number = None;
        let mut cond = None;
        let mut concl = Vec::new();
        for p in kids(pair) {
            match p.as_rule() {
                Rule::rule_num => number = Some((p.as_str().to_string(), span_of(&p))),
                Rule::condition => cond = Some(self.condition(p)?),
                Rule::conclusions => {
                    for c in kids(p).filter(|c| c.as_rule() == Rule::conclusion) {
                        concl.push(self.conclusion(c)?);
                    }
                }
                _ => {}
            }
        }
        Some(RuleAst {
            number,
            cond: cond?,
            concl,
            span,
        })
    }

    fn condition(&mut self, pair: Pair<'_, Rule>) -> Option<CondAst> {
        if self.depth >= MAX_DEPTH
            || (self.depth == 0 && pair.clone().into_inner().flatten().count() > MAX_TOKENS)
        {
            self.too_complex(&pair, "condition");
            return None;
        }
        self.depth += 1;
        let result = self.condition_inner(pair);
        self.depth -= 1;
        result
    }

    fn condition_inner(&mut self, pair: Pair<'_, Rule>) -> Option<CondAst> {
        let mut operands = Vec::new();
        let mut conns = Vec::new();
        for p in kids(pair) {
            match p.as_rule() {
                Rule::conn => conns.push(conn_of(&p)),
                _ => operands.push(self.cond_term(p)?),
            }
        }
        if operands.len() == 1 {
            operands.pop()
        } else {
            Some(CondAst::Chain(operands, conns))
        }
    }

    fn cond_term(&mut self, pair: Pair<'_, Rule>) -> Option<CondAst> {
        match pair.as_rule() {
            Rule::not_cond => {
                if self.depth >= MAX_DEPTH {
                    self.too_complex(&pair, "condition");
                    return None;
                }
                let arg = kids(pair).nth(1)?;
                self.depth += 1;
                let inner = self.cond_term(arg);
                self.depth -= 1;
                Some(CondAst::Not(Box::new(inner?)))
            }
            Rule::paren_cond => self.condition(kids(pair).next()?),
            Rule::is_cond => {
                let mut it = kids(pair);
                let var = ident(it.next()?);
                it.next(); // IS
                let hedges = hedges(it.next()?);
                let term = ident(it.next()?);
                Some(CondAst::Is { var, hedges, term })
            }
            _ => None,
        }
    }

    fn conclusion(&mut self, pair: Pair<'_, Rule>) -> Option<ConclAst> {
        let mut it = kids(pair);
        let var = ident(it.next()?);
        it.next(); // IS
        let hedges = hedges(it.next()?);
        let term = ident(it.next()?);
        let weight = match (it.next(), it.next()) {
            (Some(_with), Some(n)) => Some(self.num(n)),
            _ => None,
        };
        Some(ConclAst {
            var,
            hedges,
            term,
            weight,
        })
    }

    fn table(&mut self, pair: Pair<'_, Rule>) -> Option<TableAst> {
        let mut idents = Vec::new();
        let mut conn = Conn::And;
        let mut weight = None;
        let mut columns = Vec::new();
        let mut rows = Vec::new();
        for p in kids(pair) {
            match p.as_rule() {
                Rule::ident => idents.push(ident(p)),
                Rule::conn => conn = conn_of(&p),
                Rule::number | Rule::bad_number => weight = Some(self.num(p)),
                Rule::rt_header => {
                    columns = kids(p)
                        .filter(|c| c.as_rule() == Rule::ident)
                        .map(ident)
                        .collect();
                }
                Rule::rt_row => {
                    let rs = span_of(&p);
                    let mut it = kids(p);
                    let term = ident(it.next()?);
                    rows.push(TableRow {
                        term,
                        cells: it
                            .filter(|c| c.as_rule() == Rule::ident)
                            .map(ident)
                            .collect(),
                        span: rs,
                    });
                }
                Rule::bad_rt_row => self.bad(&p, Rule::strict_rt_row),
                _ => {}
            }
        }
        let mut idents = idents.into_iter();
        Some(TableAst {
            row_var: idents.next()?,
            conn,
            col_var: idents.next()?,
            out_var: idents.next()?,
            weight,
            columns,
            rows,
        })
    }

    fn option_block(&mut self, pair: Pair<'_, Rule>) -> OptionBlock {
        let p2 = pair.clone();
        let mut header = span_of(&pair);
        let mut items = Vec::new();
        for p in kids(pair) {
            match p.as_rule() {
                Rule::kw_option => header = span_of(&p),
                Rule::option_stmt => {
                    self.check_semi(&p);
                    let span = span_of(&p);
                    let mut it = kids(p);
                    if let (Some(n), Some(v)) = (it.next(), it.next()) {
                        let name = ident(n);
                        let value = self.value(v);
                        items.push((name, value, span));
                    }
                }
                Rule::bad_stmt => self.bad(&p, Rule::strict_option),
                _ => {}
            }
        }
        self.check_end(&p2, Rule::kw_end_option, "OPTION block", header);
        OptionBlock { items }
    }
}

/// Parses and also says whether a whole section was lost (so later checks would only cascade).
pub(crate) fn parse_file(
    text: &str,
    dialect: Dialect,
    diags: &mut Vec<Diagnostic>,
) -> (File, bool) {
    let mut b = Builder {
        text,
        dialect,
        diags,
        fatal: false,
        depth: 0,
        skipped: Vec::new(),
        open_end: None,
    };
    let file = match FclParser::parse(Rule::file, text) {
        Ok(pairs) => {
            let mut file = File::default();
            for pair in pairs.filter(|p| p.as_rule() == Rule::file) {
                for item in kids(pair) {
                    match item.as_rule() {
                        Rule::function_block => file.blocks.push(b.block(item)),
                        Rule::bad_top => b.bad(&item, Rule::strict_top),
                        _ => {}
                    }
                }
            }
            file
        }
        Err(e) => {
            b.diags.push(pest_error(text, 0, &e));
            b.fatal = true;
            File::default()
        }
    };
    let fatal = b.fatal;
    (file, fatal)
}

fn op_kind(pair: Pair<'_, Rule>) -> OpKind {
    let kw = kids(pair).next().map(|p| p.as_rule());
    match kw {
        Some(Rule::kw_and) => OpKind::And,
        Some(Rule::kw_or) => OpKind::Or,
        Some(Rule::kw_act) => OpKind::Act,
        _ => OpKind::Accu,
    }
}

fn conn_of(pair: &Pair<'_, Rule>) -> Conn {
    if pair.as_str().eq_ignore_ascii_case("or") {
        Conn::Or
    } else {
        Conn::And
    }
}

fn hedges(pair: Pair<'_, Rule>) -> Vec<(Hedge, Span)> {
    kids(pair)
        .filter_map(|h| {
            let hedge = match h.as_str().to_ascii_lowercase().as_str() {
                "not" => Hedge::Not,
                "very" => Hedge::Very,
                "somewhat" => Hedge::Somewhat,
                "extremely" => Hedge::Extremely,
                "seldom" => Hedge::Seldom,
                "any" => Hedge::Any,
                _ => return None,
            };
            Some((hedge, span_of(&h)))
        })
        .collect()
}
