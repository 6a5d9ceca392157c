//! fuzzylite's FuzzyLite Language (`.fll`, fuzzylite 6–8, pyfuzzylite 8) → the same syntax tree
//! the FCL reader builds, lowered by the same code with the fuzzylite dialect's meanings
//! (`docs/language.md` §10).
//!
//! An FLL file is line based: `key: value` lines, `#` to the end of a line is a comment, and the
//! section headers `Engine:`, `InputVariable:`, `OutputVariable:`, `RuleBlock:` open a section
//! (indentation is not significant). Each line is read on its own, so every problem of the file
//! is reported at once, at its line and column.
//!
//! What the syntax tree has no place for is returned beside it ([`Extras`]) and applied to the
//! lowered IR: the rule blocks' activation methods, an output's own integral resolution
//! (`defuzzifier: Centroid 200`; equal resolutions become the block's `OPTION RESOLUTION`), and
//! an input's `lock-range`.

use super::ast::*;
use super::codes;
use super::detect::FUZZYLITE_SHAPES;
use crate::diag::Diagnostic;
use crate::ir::{Activation, Comparison, Hedge, Span, VarKind};

/// fuzzylite's t-norm class names.
pub(crate) const TNORMS: &[&str] = &[
    "AlgebraicProduct",
    "BoundedDifference",
    "DrasticProduct",
    "EinsteinProduct",
    "HamacherProduct",
    "Minimum",
    "NilpotentMinimum",
];

/// fuzzylite's s-norm class names.
pub(crate) const SNORMS: &[&str] = &[
    "AlgebraicSum",
    "BoundedSum",
    "DrasticSum",
    "EinsteinSum",
    "HamacherSum",
    "Maximum",
    "NilpotentMaximum",
    "NormalizedSum",
    "UnboundedSum",
];

/// fuzzylite's defuzzifier class names.
pub(crate) const DEFUZZIFIERS: &[&str] = &[
    "Bisector",
    "Centroid",
    "LargestOfMaximum",
    "MeanOfMaximum",
    "SmallestOfMaximum",
    "WeightedAverage",
    "WeightedSum",
];

const ACTIVATIONS: &str = "General, First, Last, Highest, Lowest, Threshold, Proportional";

/// Whether `text` reads as FLL: its first line that is neither blank nor a `#` comment opens an
/// FLL section.
pub(crate) fn looks_like_fll(text: &str) -> bool {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .find(|l| !l.is_empty())
        .is_some_and(|l| {
            let key = l.split(':').next().unwrap_or("").trim();
            l.contains(':')
                && ["Engine", "InputVariable", "OutputVariable", "RuleBlock"].contains(&key)
        })
}

/// What the FLL says that the syntax tree cannot hold, with the span that says it.
#[derive(Debug, Default)]
pub(crate) struct Extras {
    /// Per rule block, in order: its `activation:` other than `General`.
    pub activations: Vec<Option<(Activation, Span)>>,
    /// Per output name (as written): the resolution of its integral defuzzifier.
    pub resolutions: Vec<(String, u32, Span)>,
    /// Inputs with `lock-range: true`.
    pub locked_inputs: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sect {
    None,
    Engine,
    Input,
    Output,
    Rules,
}

impl Sect {
    fn name(self) -> &'static str {
        match self {
            Sect::None => "the top of the file",
            Sect::Engine => "`Engine:`",
            Sect::Input => "`InputVariable:`",
            Sect::Output => "`OutputVariable:`",
            Sect::Rules => "`RuleBlock:`",
        }
    }
    fn keys(self) -> &'static [&'static str] {
        match self {
            Sect::None => &[],
            Sect::Engine => &["description"],
            Sect::Input => &["description", "enabled", "range", "lock-range", "term"],
            Sect::Output => &[
                "description",
                "enabled",
                "range",
                "lock-range",
                "aggregation",
                "accumulation",
                "defuzzifier",
                "default",
                "lock-previous",
                "lock-valid",
                "term",
            ],
            Sect::Rules => &[
                "description",
                "enabled",
                "conjunction",
                "disjunction",
                "implication",
                "activation",
                "rule",
            ],
        }
    }
}

/// A word of a line with its absolute span.
#[derive(Debug, Clone)]
struct Tok<'a> {
    text: &'a str,
    span: Span,
}

/// The words of `s` (which starts at byte `at` of the file); `(`, `)` and `,` are words of their
/// own when `punct`.
fn words(s: &str, at: usize, punct: bool) -> Vec<Tok<'_>> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in s.char_indices() {
        let p = punct && matches!(c, '(' | ')' | ',');
        if c.is_whitespace() || p {
            if let Some(b) = start.take() {
                out.push(Tok {
                    text: &s[b..i],
                    span: Span::new(at + b, at + i),
                });
            }
            if p {
                out.push(Tok {
                    text: &s[i..i + 1],
                    span: Span::new(at + i, at + i + 1),
                });
            }
        } else if start.is_none() {
            start = Some(i);
        }
    }
    if let Some(b) = start {
        out.push(Tok {
            text: &s[b..],
            span: Span::new(at + b, at + s.len()),
        });
    }
    out
}

/// An FLL number: a decimal, `nan`, `inf`, `-inf` (any case).
fn parse_number(s: &str) -> Option<f64> {
    let lower = s.to_ascii_lowercase();
    let (sign, body) = match lower.strip_prefix('-') {
        Some(b) => (-1.0, b),
        None => (1.0, lower.strip_prefix('+').unwrap_or(&lower)),
    };
    match body {
        "nan" => return Some(f64::NAN),
        "inf" | "infinity" => return Some(sign * f64::INFINITY),
        _ => {}
    }
    // Rust's parser also reads "infinity" spellings and "1e5"; it rejects "1.2.3".
    if !body.starts_with(|c: char| c.is_ascii_digit() || c == '.') {
        return None;
    }
    body.parse::<f64>().ok().map(|v| sign * v)
}

struct Reader<'d> {
    diags: &'d mut Vec<Diagnostic>,
    block: Block,
    extras: Extras,
    sect: Sect,
    /// Keys seen in the current section (for E0107), with where.
    seen: Vec<(&'static str, Span)>,
    any_section: bool,
}

/// Parses FLL text into one function block (`File::blocks` is empty when the file holds no
/// section at all) plus the [`Extras`]. Returns whether a problem makes lowering pointless.
pub(crate) fn parse(text: &str, diags: &mut Vec<Diagnostic>) -> (File, Extras) {
    let mut r = Reader {
        diags,
        block: Block {
            name: None,
            header: Span::new(0, 0),
            vars: Vec::new(),
            sections: Vec::new(),
            rule_blocks: Vec::new(),
            options: Vec::new(),
            skipped_names: Vec::new(),
        },
        extras: Extras::default(),
        sect: Sect::None,
        seen: Vec::new(),
        any_section: false,
    };
    let mut at = 0;
    for raw in text.split_inclusive('\n') {
        let line = raw.strip_suffix('\n').unwrap_or(raw);
        let line = line.strip_suffix('\r').unwrap_or(line);
        let code = match line.find('#') {
            Some(i) => &line[..i],
            None => line,
        };
        r.line(code, at);
        at += raw.len();
    }
    let Reader {
        block,
        extras,
        any_section,
        ..
    } = r;
    let mut file = File::default();
    if any_section {
        file.blocks.push(block);
    }
    (file, extras)
}

impl Reader<'_> {
    fn err(&mut self, code: &'static str, msg: impl Into<String>, span: Span) -> &mut Diagnostic {
        self.diags.push(Diagnostic::error(code, msg, span));
        self.diags.last_mut().expect("just pushed")
    }

    fn line(&mut self, code: &str, at: usize) {
        let trimmed = code.trim_start();
        if trimmed.trim_end().is_empty() {
            return;
        }
        let start = at + (code.len() - trimmed.len());
        let Some(colon) = trimmed.find(':') else {
            let end = start + trimmed.trim_end().len();
            self.err(
                codes::SYNTAX,
                format!("expected `key: value`, found `{}`", trimmed.trim_end()),
                Span::new(start, end),
            )
            .help = Some(
                "every FLL line is `key: value` or a section header such as `InputVariable: name`"
                    .into(),
            );
            return;
        };
        let key = trimmed[..colon].trim_end();
        let key_span = Span::new(start, start + key.len());
        let value_raw = &trimmed[colon + 1..];
        let value = value_raw.trim();
        let value_at = start + colon + 1 + (value_raw.len() - value_raw.trim_start().len());
        let line_span = Span::new(start, start + trimmed.trim_end().len());
        let new = match key {
            "Engine" => Some(Sect::Engine),
            "InputVariable" => Some(Sect::Input),
            "OutputVariable" => Some(Sect::Output),
            "RuleBlock" => Some(Sect::Rules),
            _ => None,
        };
        if let Some(sect) = new {
            self.open(sect, value, value_at, key_span, line_span);
            return;
        }
        let known = ALL_KEYS.contains(&key);
        if !self.sect.keys().contains(&key) {
            if known {
                let where_ = self.sect.name();
                let d = self.err(
                    codes::MISPLACED,
                    format!("`{key}:` is not allowed in {where_}"),
                    key_span,
                );
                d.help = Some(format!("`{key}:` belongs in {}", owners(key)));
            } else {
                let mut d =
                    Diagnostic::error(codes::FLL_KEY, format!("unknown FLL key `{key}`"), key_span);
                if self.sect != Sect::None {
                    d = d.with_help(format!(
                        "{} takes {}",
                        self.sect.name(),
                        self.sect
                            .keys()
                            .iter()
                            .map(|k| format!("`{k}:`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                } else {
                    d = d.with_help(
                        "an FLL file starts with `Engine: name`, `InputVariable: name`, \
                         `OutputVariable: name` or `RuleBlock: name`",
                    );
                }
                self.diags.push(d);
            }
            return;
        }
        let key: &'static str = ALL_KEYS.iter().find(|k| **k == key).copied().unwrap_or("");
        if !matches!(key, "term" | "rule" | "description") {
            let canonical = match key {
                "accumulation" => "aggregation",
                "lock-valid" => "lock-previous",
                k => k,
            };
            if let Some(&(_, prev)) = self.seen.iter().find(|(k, _)| *k == canonical) {
                let d = Diagnostic::error(
                    codes::DUPLICATE_SETTING,
                    format!("`{key}:` is given twice"),
                    key_span,
                )
                .with_secondary(prev, "first given here");
                self.diags.push(d);
                return;
            }
            self.seen.push((canonical, key_span));
        }
        let stmt_span = line_span;
        match key {
            "description" => {}
            "enabled" => {
                let Some(id) = self.one_word(value, value_at, key, line_span) else {
                    return;
                };
                match self.sect {
                    Sect::Rules => {
                        if let Some(rb) = self.block.rule_blocks.last_mut() {
                            rb.items.push(RbItem::Enabled { value: id });
                        }
                    }
                    _ => self.stmt(StmtKind::Enabled(id), stmt_span),
                }
            }
            "range" => {
                let toks = words(value, value_at, false);
                if toks.len() != 2 {
                    self.err(
                        codes::SYNTAX,
                        format!("`range:` takes two numbers, found {}", toks.len()),
                        if toks.is_empty() {
                            line_span
                        } else {
                            span_of(&toks)
                        },
                    )
                    .help = Some("write `range: min max`".into());
                    return;
                }
                let (Some(min), Some(max)) = (self.num(&toks[0]), self.num(&toks[1])) else {
                    return;
                };
                let range = RangeLit {
                    min,
                    max,
                    span: span_of(&toks),
                };
                if let Some(v) = self.block.vars.last_mut() {
                    v.range = Some(range);
                }
            }
            "lock-range" | "lock-previous" | "lock-valid" => {
                let Some(b) = self.boolean(value, value_at, key, line_span) else {
                    return;
                };
                if !b {
                    return;
                }
                if self.sect == Sect::Input {
                    let name = self.block.vars.last().map(|v| v.name.name.clone());
                    self.extras.locked_inputs.extend(name);
                    return;
                }
                let word = if key == "lock-range" {
                    "RANGE"
                } else {
                    "PREVIOUS"
                };
                let id = Ident {
                    name: word.into(),
                    span: Span::new(value_at, value_at + value.len()),
                };
                // `lock-range` and `lock-previous` are one FCL `LOCK : PREVIOUS, RANGE` (a
                // second `LOCK` statement is E0107).
                let earlier = self.block.sections.last_mut().and_then(|s| {
                    s.stmts.iter_mut().find_map(|st| match &mut st.kind {
                        StmtKind::Lock(ids) => Some(ids),
                        _ => None,
                    })
                });
                match earlier {
                    Some(ids) => ids.push(id),
                    None => self.stmt(StmtKind::Lock(vec![id]), stmt_span),
                }
            }
            "aggregation" | "accumulation" => {
                if let Some(id) = self.operator(value, value_at, key, SNORMS, line_span) {
                    self.stmt(StmtKind::Accu(id), stmt_span);
                }
            }
            "conjunction" | "disjunction" | "implication" => {
                let (names, kind) = match key {
                    "conjunction" => (TNORMS, OpKind::And),
                    "disjunction" => (SNORMS, OpKind::Or),
                    _ => (TNORMS, OpKind::Act),
                };
                if let Some(id) = self.operator(value, value_at, key, names, line_span)
                    && let Some(rb) = self.block.rule_blocks.last_mut()
                {
                    rb.items.push(RbItem::Op {
                        kind,
                        name: id,
                        span: stmt_span,
                    });
                }
            }
            "activation" => self.activation(value, value_at, line_span),
            "defuzzifier" => self.defuzzifier(value, value_at, line_span),
            "default" => {
                let toks = words(value, value_at, false);
                if toks.len() != 1 {
                    self.err(
                        codes::BAD_SETTING,
                        "`default:` takes one number (`nan` for none)",
                        if toks.is_empty() {
                            line_span
                        } else {
                            span_of(&toks)
                        },
                    );
                    return;
                }
                if let Some(n) = self.num(&toks[0]) {
                    self.stmt(
                        StmtKind::Default {
                            value: ValueAst::Num(n),
                            or: None,
                            plain_eq: false,
                        },
                        stmt_span,
                    );
                }
            }
            "term" => self.term(value, value_at, line_span),
            "rule" => {
                let rule = RuleParser {
                    toks: words(value, value_at, true),
                    pos: 0,
                    end: line_span,
                    depth: 0,
                }
                .rule(self.diags);
                if let (Some(rule), Some(rb)) = (rule, self.block.rule_blocks.last_mut()) {
                    rb.items.push(RbItem::Rule(rule));
                }
            }
            _ => {}
        }
    }

    fn open(&mut self, sect: Sect, value: &str, value_at: usize, key: Span, line: Span) {
        self.any_section = true;
        self.sect = sect;
        self.seen.clear();
        let toks = words(value, value_at, false);
        let name = toks.first().map(|t| Ident {
            name: t.text.to_string(),
            span: t.span,
        });
        if toks.len() > 1 {
            self.err(
                codes::SYNTAX,
                format!("a name is one word, found `{value}`"),
                span_of(&toks),
            )
            .help = Some("fuzzylite names are letters, digits and `_`".into());
        }
        match sect {
            Sect::Engine => {
                if self.block.name.is_some() || !self.block.vars.is_empty() {
                    self.err(
                        codes::DUPLICATE_SETTING,
                        "a second `Engine:` (an FLL file holds one engine)",
                        key,
                    );
                }
                self.block.name = name;
                self.block.header = line;
            }
            Sect::Input | Sect::Output => {
                let Some(name) = name else {
                    self.err(codes::SYNTAX, "expected the variable's name", line)
                        .help = Some("write `InputVariable: name`".into());
                    // Keep the section, so its keys are not reported as misplaced.
                    self.sect = Sect::Engine;
                    return;
                };
                let (kind, skind) = if sect == Sect::Input {
                    (VarKind::Input, SectionKind::Fuzzify)
                } else {
                    (VarKind::Output, SectionKind::Defuzzify)
                };
                self.block.vars.push(VarDecl {
                    kind,
                    name: name.clone(),
                    range: None,
                });
                self.block.sections.push(Section {
                    kind: skind,
                    var: name,
                    header: line,
                    stmts: Vec::new(),
                });
            }
            Sect::Rules => {
                self.block.rule_blocks.push(RuleBlockAst {
                    name,
                    header: line,
                    items: Vec::new(),
                });
                self.extras.activations.push(None);
            }
            Sect::None => {}
        }
    }

    fn stmt(&mut self, kind: StmtKind, span: Span) {
        if let Some(s) = self.block.sections.last_mut() {
            s.stmts.push(Stmt { kind, span });
        }
    }

    fn num(&mut self, t: &Tok<'_>) -> Option<Num> {
        match parse_number(t.text) {
            Some(value) => Some(Num {
                value,
                span: t.span,
            }),
            None => {
                self.err(
                    codes::BAD_NUMBER,
                    format!("expected a number, found `{}`", t.text),
                    t.span,
                );
                None
            }
        }
    }

    fn one_word(&mut self, value: &str, at: usize, key: &str, line: Span) -> Option<Ident> {
        let toks = words(value, at, false);
        if toks.len() != 1 {
            self.err(
                codes::BAD_SETTING,
                format!("`{key}:` takes one value, found {}", toks.len()),
                if toks.is_empty() {
                    line
                } else {
                    span_of(&toks)
                },
            );
            return None;
        }
        Some(Ident {
            name: toks[0].text.to_string(),
            span: toks[0].span,
        })
    }

    fn boolean(&mut self, value: &str, at: usize, key: &str, line: Span) -> Option<bool> {
        let id = self.one_word(value, at, key, line)?;
        match id.name.as_str() {
            "true" => Some(true),
            "false" => Some(false),
            _ => {
                self.err(
                    codes::BAD_SETTING,
                    format!("`{key}:` must be `true` or `false`, found `{}`", id.name),
                    id.span,
                );
                None
            }
        }
    }

    /// A norm class name or `none` (`None` then, and for an error).
    fn operator(
        &mut self,
        value: &str,
        at: usize,
        key: &str,
        names: &[&str],
        line: Span,
    ) -> Option<Ident> {
        let id = self.one_word(value, at, key, line)?;
        if id.name == "none" {
            return None;
        }
        // fuzzylite 5 wrote the implication as `activation:`; that case is routed here too.
        if !names.contains(&id.name.as_str()) {
            let d = Diagnostic::error(
                codes::UNKNOWN_OPERATOR,
                format!("unknown `{key}:` operator `{}`", id.name),
                id.span,
            )
            .with_help(format!("use `none` or one of {}", names.join(", ")));
            self.diags.push(d);
            return None;
        }
        Some(id)
    }

    fn defuzzifier(&mut self, value: &str, at: usize, line: Span) {
        let toks = words(value, at, false);
        let Some(class) = toks.first() else {
            self.err(
                codes::UNKNOWN_METHOD,
                "`defuzzifier:` needs a class name or `none`",
                line,
            );
            return;
        };
        if class.text == "none" && toks.len() == 1 {
            return;
        }
        if !DEFUZZIFIERS.contains(&class.text) {
            self.err(
                codes::UNKNOWN_METHOD,
                format!("unknown defuzzifier `{}`", class.text),
                class.span,
            )
            .help = Some(format!("use `none` or one of {}", DEFUZZIFIERS.join(", ")));
            return;
        }
        let weighted = class.text.starts_with("Weighted");
        if toks.len() > 2 {
            self.err(
                codes::SYNTAX,
                format!("`{}` takes at most one parameter", class.text),
                span_of(&toks[2..]),
            );
            return;
        }
        if let Some(p) = toks.get(1) {
            if weighted {
                if !["Automatic", "TakagiSugeno", "Tsukamoto"].contains(&p.text) {
                    self.err(
                        codes::UNKNOWN_METHOD,
                        format!("unknown weighted defuzzifier type `{}`", p.text),
                        p.span,
                    )
                    .help = Some("use Automatic, TakagiSugeno or Tsukamoto (the type follows from the terms)".into());
                    return;
                }
            } else {
                let n = p.text.parse::<f64>().ok().filter(|n| n.fract() == 0.0);
                match n {
                    Some(n) if (2.0..=1e7).contains(&n) => {
                        let var = self.block.vars.last().map(|v| v.name.name.clone());
                        if let Some(var) = var {
                            self.extras.resolutions.push((var, n as u32, p.span));
                        }
                    }
                    _ => {
                        self.err(
                            codes::BAD_OPTION,
                            format!("bad resolution `{}`", p.text),
                            p.span,
                        )
                        .help = Some("the resolution is a whole number in 2..=10000000".into());
                        return;
                    }
                }
            }
        }
        self.stmt(
            StmtKind::Method(Some(Ident {
                name: class.text.to_string(),
                span: class.span,
            })),
            line,
        );
    }

    fn activation(&mut self, value: &str, at: usize, line: Span) {
        let toks = words(value, at, false);
        let Some(class) = toks.first() else {
            self.err(
                codes::UNKNOWN_ACTIVATION,
                "`activation:` needs a class name",
                line,
            );
            return;
        };
        // fuzzylite 5 called the implication `activation:`.
        if TNORMS.contains(&class.text) && toks.len() == 1 {
            let id = Ident {
                name: class.text.to_string(),
                span: class.span,
            };
            if let Some(rb) = self.block.rule_blocks.last_mut() {
                rb.items.push(RbItem::Op {
                    kind: OpKind::Act,
                    name: id,
                    span: line,
                });
            }
            return;
        }
        let args = &toks[1..];
        let bad = |r: &mut Self, msg: String| {
            r.err(codes::UNKNOWN_ACTIVATION, msg, span_of(&toks)).help =
                Some(format!("use {ACTIVATIONS}"));
        };
        let count = |r: &mut Self, t: &Tok<'_>| -> Option<u32> {
            match t.text.parse::<u32>() {
                Ok(n) => Some(n),
                Err(_) => {
                    r.err(
                        codes::UNKNOWN_ACTIVATION,
                        format!("expected a number of rules, found `{}`", t.text),
                        t.span,
                    );
                    None
                }
            }
        };
        let activation = match class.text {
            "General" if args.is_empty() => Activation::General,
            "Proportional" if args.is_empty() => Activation::Proportional,
            "First" | "Last" if args.len() <= 2 => {
                let n = match args.first() {
                    Some(t) => match count(self, t) {
                        Some(n) => n,
                        None => return,
                    },
                    None => 1,
                };
                let threshold = match args.get(1) {
                    Some(t) => match self.num(t) {
                        Some(n) => n.value,
                        None => return,
                    },
                    None => 0.0,
                };
                if class.text == "First" {
                    Activation::First { n, threshold }
                } else {
                    Activation::Last { n, threshold }
                }
            }
            "Highest" | "Lowest" if args.len() <= 1 => {
                let n = match args.first() {
                    Some(t) => match count(self, t) {
                        Some(n) => n,
                        None => return,
                    },
                    None => 1,
                };
                if class.text == "Highest" {
                    Activation::Highest { n }
                } else {
                    Activation::Lowest { n }
                }
            }
            "Threshold" if args.len() <= 2 => {
                let (cmp, val) = match args {
                    [] => (Comparison::Ge, 0.0),
                    [v] => match parse_number(v.text) {
                        Some(x) => (Comparison::Ge, x),
                        None => match Comparison::parse(v.text) {
                            Some(c) => (c, 0.0),
                            None => {
                                bad(self, format!("bad `Threshold` parameter `{}`", v.text));
                                return;
                            }
                        },
                    },
                    [c, v] => {
                        let Some(cmp) = Comparison::parse(c.text) else {
                            self.err(
                                codes::UNKNOWN_ACTIVATION,
                                format!("unknown comparison `{}`", c.text),
                                c.span,
                            )
                            .help = Some("use <, <=, ==, !=, >= or >".into());
                            return;
                        };
                        match self.num(v) {
                            Some(n) => (cmp, n.value),
                            None => return,
                        }
                    }
                    _ => unreachable!("at most two arguments"),
                };
                if val.is_nan() {
                    self.err(
                        codes::NAN_PARAM,
                        "the threshold cannot be NaN",
                        span_of(&toks),
                    );
                    return;
                }
                Activation::Threshold {
                    comparison: cmp,
                    value: val,
                }
            }
            "General" | "Proportional" | "First" | "Last" | "Highest" | "Lowest" | "Threshold" => {
                bad(self, format!("wrong parameters for `{}`", class.text));
                return;
            }
            other => {
                bad(self, format!("unknown activation method `{other}`"));
                return;
            }
        };
        if let Some(slot) = self.extras.activations.last_mut()
            && activation != Activation::General
        {
            *slot = Some((activation, line));
        }
    }

    fn term(&mut self, value: &str, at: usize, line: Span) {
        let toks = words(value, at, false);
        if toks.len() < 2 {
            self.err(
                codes::SYNTAX,
                "expected `term: name Class parameters…`",
                if toks.is_empty() {
                    line
                } else {
                    span_of(&toks)
                },
            );
            return;
        }
        let name = Ident {
            name: toks[0].text.to_string(),
            span: toks[0].span,
        };
        let class = &toks[1];
        if !FUZZYLITE_SHAPES.contains(&class.text) {
            self.err(
                codes::UNKNOWN_SHAPE,
                format!("unknown term class `{}`", class.text),
                class.span,
            )
            .help = Some(format!("use one of {}", FUZZYLITE_SHAPES.join(", ")));
            return;
        }
        let shape = if class.text == "Function" {
            // The formula: the rest of the line after the class name.
            let from = class.span.end as usize - at;
            let formula = &value[from..];
            let ftoks = formula_tokens(formula, at + from);
            if ftoks.is_empty() {
                self.err(
                    codes::SYNTAX,
                    "a `Function` term needs a formula",
                    class.span,
                );
                return;
            }
            let mut p = FormulaParser {
                toks: &ftoks,
                pos: 0,
                end: Span::new(line.end as usize, line.end as usize),
                depth: 0,
            };
            let Some(expr) = p.formula(self.diags) else {
                return;
            };
            ShapeAst::Function { expr }
        } else {
            let mut args = Vec::with_capacity(toks.len() - 2);
            let mut ok = true;
            for t in &toks[2..] {
                match self.num(t) {
                    Some(n) => args.push(ArgAst::Value(ValueAst::Num(n))),
                    None => ok = false,
                }
            }
            if !ok {
                return;
            }
            ShapeAst::Call {
                name: Ident {
                    name: class.text.to_string(),
                    span: class.span,
                },
                args,
            }
        };
        self.stmt(StmtKind::Term(TermDef { name, shape }), line);
    }
}

/// Every key of every section.
const ALL_KEYS: &[&str] = &[
    "description",
    "enabled",
    "range",
    "lock-range",
    "term",
    "aggregation",
    "accumulation",
    "defuzzifier",
    "default",
    "lock-previous",
    "lock-valid",
    "conjunction",
    "disjunction",
    "implication",
    "activation",
    "rule",
];

fn owners(key: &str) -> &'static str {
    match key {
        "range" | "lock-range" | "term" => "`InputVariable:` or `OutputVariable:`",
        "enabled" => "`InputVariable:`, `OutputVariable:` or `RuleBlock:`",
        "description" => "a section",
        "aggregation" | "accumulation" | "defuzzifier" | "default" | "lock-previous"
        | "lock-valid" => "`OutputVariable:`",
        _ => "`RuleBlock:`",
    }
}

fn span_of(toks: &[Tok<'_>]) -> Span {
    match (toks.first(), toks.last()) {
        (Some(a), Some(b)) => a.span.to(b.span),
        _ => Span::new(0, 0),
    }
}

/// The most levels of parentheses in a rule or formula, and tokens in one.
const MAX_DEPTH: usize = 64;
const MAX_TOKENS: usize = 4096;

struct RuleParser<'a> {
    toks: Vec<Tok<'a>>,
    pos: usize,
    /// The line, for "expected … at the end".
    end: Span,
    depth: usize,
}

impl<'a> RuleParser<'a> {
    fn peek(&self) -> Option<&Tok<'a>> {
        self.toks.get(self.pos)
    }
    fn is(&self, word: &str) -> bool {
        self.peek().is_some_and(|t| t.text == word)
    }
    fn fail(&self, diags: &mut Vec<Diagnostic>, expected: &str) {
        let (span, found) = match self.peek() {
            Some(t) => (t.span, format!("`{}`", t.text)),
            None => (
                Span::new(self.end.end as usize, self.end.end as usize),
                "the end of the line".to_string(),
            ),
        };
        diags.push(Diagnostic::error(
            codes::SYNTAX,
            format!("expected {expected}, found {found}"),
            span,
        ));
    }
    fn ident(&mut self, diags: &mut Vec<Diagnostic>, what: &str) -> Option<Ident> {
        match self.peek() {
            Some(t) if is_name(t.text) && !KEYWORDS.contains(&t.text) => {
                let id = Ident {
                    name: t.text.to_string(),
                    span: t.span,
                };
                self.pos += 1;
                Some(id)
            }
            _ => {
                self.fail(diags, what);
                None
            }
        }
    }
    fn expect(&mut self, diags: &mut Vec<Diagnostic>, word: &str) -> Option<()> {
        if self.is(word) {
            self.pos += 1;
            Some(())
        } else {
            self.fail(diags, &format!("`{word}`"));
            None
        }
    }

    fn rule(mut self, diags: &mut Vec<Diagnostic>) -> Option<RuleAst> {
        if self.toks.len() > MAX_TOKENS {
            diags.push(Diagnostic::error(
                codes::TOO_COMPLEX,
                format!("a rule of more than {MAX_TOKENS} words"),
                self.end,
            ));
            return None;
        }
        let span = span_of(&self.toks);
        self.expect(diags, "if")?;
        let cond = self.condition(diags)?;
        self.expect(diags, "then")?;
        let mut concl = vec![self.conclusion(diags)?];
        while self.is("and") {
            self.pos += 1;
            concl.push(self.conclusion(diags)?);
        }
        if self.is("with") {
            self.pos += 1;
            let Some(t) = self.peek().cloned() else {
                self.fail(diags, "the rule's weight");
                return None;
            };
            let Some(value) = parse_number(t.text) else {
                diags.push(Diagnostic::error(
                    codes::BAD_NUMBER,
                    format!("expected the rule's weight, found `{}`", t.text),
                    t.span,
                ));
                return None;
            };
            self.pos += 1;
            if let Some(last) = concl.last_mut() {
                last.weight = Some(Num {
                    value,
                    span: t.span,
                });
            }
        }
        if self.peek().is_some() {
            self.fail(diags, "`and`, `with` or the end of the rule");
            return None;
        }
        Some(RuleAst {
            number: None,
            cond,
            concl,
            span,
        })
    }

    fn condition(&mut self, diags: &mut Vec<Diagnostic>) -> Option<CondAst> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let span = self.peek().map_or(self.end, |t| t.span);
            diags.push(Diagnostic::error(
                codes::TOO_COMPLEX,
                format!("condition nested deeper than {MAX_DEPTH} levels"),
                span,
            ));
            return None;
        }
        let mut ops = vec![self.operand(diags)?];
        let mut conns = Vec::new();
        loop {
            let conn = match self.peek().map(|t| t.text) {
                Some("and") => Conn::And,
                Some("or") => Conn::Or,
                _ => break,
            };
            self.pos += 1;
            conns.push(conn);
            ops.push(self.operand(diags)?);
        }
        self.depth -= 1;
        Some(if ops.len() == 1 {
            ops.pop().expect("one operand")
        } else {
            CondAst::Chain(ops, conns)
        })
    }

    fn operand(&mut self, diags: &mut Vec<Diagnostic>) -> Option<CondAst> {
        if self.is("(") {
            self.pos += 1;
            let c = self.condition(diags)?;
            self.expect(diags, ")")?;
            return Some(c);
        }
        let var = self.ident(diags, "a variable name or `(`")?;
        self.expect(diags, "is")?;
        let hedges = self.hedges();
        // `x is any`: no term.
        let term = if hedges.last().is_some_and(|(h, _)| *h == Hedge::Any)
            && !self
                .peek()
                .is_some_and(|t| is_name(t.text) && !KEYWORDS.contains(&t.text))
        {
            let (_, span) = hedges.last().copied().expect("checked");
            let mut hedges = hedges;
            hedges.pop();
            return Some(CondAst::Is {
                var,
                hedges,
                term: Ident {
                    name: "any".into(),
                    span,
                },
            });
        } else {
            self.ident(diags, "a term name")?
        };
        Some(CondAst::Is { var, hedges, term })
    }

    fn hedges(&mut self) -> Vec<(Hedge, Span)> {
        let mut out = Vec::new();
        while let Some(t) = self.peek() {
            let h = match t.text {
                "not" => Hedge::Not,
                "very" => Hedge::Very,
                "somewhat" => Hedge::Somewhat,
                "extremely" => Hedge::Extremely,
                "seldom" => Hedge::Seldom,
                "any" => Hedge::Any,
                _ => break,
            };
            // A hedge word followed by nothing that can be a term is the term itself, unless
            // it is `any`.
            let next = self.toks.get(self.pos + 1).map(|t| t.text);
            let more = next.is_some_and(|n| {
                (is_name(n) && !matches!(n, "and" | "or" | "then" | "with" | "is"))
                    || matches!(
                        n,
                        "not" | "very" | "somewhat" | "extremely" | "seldom" | "any"
                    )
            });
            if !more && h != Hedge::Any {
                break;
            }
            out.push((h, t.span));
            self.pos += 1;
        }
        out
    }

    fn conclusion(&mut self, diags: &mut Vec<Diagnostic>) -> Option<ConclAst> {
        let var = self.ident(diags, "an output variable")?;
        self.expect(diags, "is")?;
        let hedges = self.hedges();
        let term = self.ident(diags, "a term name")?;
        Some(ConclAst {
            var,
            hedges,
            term,
            weight: None,
        })
    }
}

const KEYWORDS: &[&str] = &["if", "then", "is", "and", "or", "with", "(", ")", ","];

fn is_name(s: &str) -> bool {
    s.chars()
        .next()
        .is_some_and(|c| c.is_alphabetic() || c == '_')
        && s.chars()
            .all(|c| c.is_alphanumeric() || c == '_' || c == '.')
}

// ---------- formulas (`Function` terms) ----------

#[derive(Debug, Clone, Copy, PartialEq)]
enum FTok {
    Num(f64),
    Name,
    Op(char),
    Open,
    Close,
    Comma,
    Bad,
}

fn formula_tokens(s: &str, at: usize) -> Vec<(FTok, Tok<'_>)> {
    let mut out = Vec::new();
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        let kind = if c.is_ascii_digit() || c == b'.' {
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                if j < b.len() && b[j].is_ascii_digit() {
                    i = j;
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            match s[start..i].parse::<f64>() {
                Ok(v) => FTok::Num(v),
                Err(_) => FTok::Bad,
            }
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_' || b[i] == b'.') {
                i += 1;
            }
            FTok::Name
        } else {
            i += 1;
            match c {
                b'+' | b'-' | b'*' | b'/' | b'%' | b'^' => FTok::Op(c as char),
                b'(' => FTok::Open,
                b')' => FTok::Close,
                b',' => FTok::Comma,
                _ => {
                    // A whole (possibly multi-byte) character.
                    while i < b.len() && !s.is_char_boundary(i) {
                        i += 1;
                    }
                    FTok::Bad
                }
            }
        };
        out.push((
            kind,
            Tok {
                text: &s[start..i],
                span: Span::new(at + start, at + i),
            },
        ));
    }
    out
}

struct FormulaParser<'t, 'a> {
    toks: &'t [(FTok, Tok<'a>)],
    pos: usize,
    end: Span,
    depth: usize,
}

impl FormulaParser<'_, '_> {
    fn fail(&self, diags: &mut Vec<Diagnostic>, expected: &str) {
        let (span, found) = match self.toks.get(self.pos) {
            Some((FTok::Bad, t)) => (t.span, format!("`{}`, which no formula has", t.text)),
            Some((_, t)) => (t.span, format!("`{}`", t.text)),
            None => (self.end, "the end of the line".to_string()),
        };
        diags.push(Diagnostic::error(
            codes::SYNTAX,
            format!("expected {expected}, found {found}"),
            span,
        ));
    }

    fn formula(&mut self, diags: &mut Vec<Diagnostic>) -> Option<ExprAst> {
        if self.toks.len() > MAX_TOKENS {
            diags.push(Diagnostic::error(
                codes::TOO_COMPLEX,
                format!("a formula of more than {MAX_TOKENS} tokens"),
                self.toks[0].1.span,
            ));
            return None;
        }
        let e = self.expr(diags, 0)?;
        if self.pos < self.toks.len() {
            self.fail(diags, "an operator or the end of the formula");
            return None;
        }
        Some(e)
    }

    fn prec(op: char) -> (u8, bool) {
        match op {
            '+' | '-' => (1, false),
            '*' | '/' | '%' => (2, false),
            _ => (4, true),
        }
    }

    fn expr(&mut self, diags: &mut Vec<Diagnostic>, min: u8) -> Option<ExprAst> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let span = self.toks.get(self.pos).map_or(self.end, |t| t.1.span);
            diags.push(Diagnostic::error(
                codes::TOO_COMPLEX,
                format!("formula nested deeper than {MAX_DEPTH} levels"),
                span,
            ));
            return None;
        }
        let mut lhs = self.prefix(diags)?;
        while let Some((FTok::Op(op), _)) = self.toks.get(self.pos) {
            let (p, right) = Self::prec(*op);
            if p < min || p == 0 {
                break;
            }
            let op = *op;
            self.pos += 1;
            let rhs = self.expr(diags, if right { p } else { p + 1 })?;
            let bin = match op {
                '+' => BinOpAst::Add,
                '-' => BinOpAst::Sub,
                '*' => BinOpAst::Mul,
                '/' => BinOpAst::Div,
                '%' => BinOpAst::Rem,
                _ => BinOpAst::Pow,
            };
            lhs = ExprAst::Bin(bin, Box::new(lhs), Box::new(rhs));
        }
        self.depth -= 1;
        Some(lhs)
    }

    fn prefix(&mut self, diags: &mut Vec<Diagnostic>) -> Option<ExprAst> {
        match self.toks.get(self.pos) {
            Some((FTok::Op('-'), _)) => {
                self.pos += 1;
                let e = self.expr(diags, 3)?;
                Some(ExprAst::Neg(Box::new(e)))
            }
            Some((FTok::Op('+'), _)) => {
                self.pos += 1;
                self.expr(diags, 3)
            }
            _ => self.primary(diags),
        }
    }

    fn primary(&mut self, diags: &mut Vec<Diagnostic>) -> Option<ExprAst> {
        let Some((kind, tok)) = self.toks.get(self.pos).cloned() else {
            self.fail(diags, "a number, a name or `(`");
            return None;
        };
        match kind {
            FTok::Num(v) => {
                self.pos += 1;
                Some(ExprAst::Num(v))
            }
            FTok::Open => {
                self.pos += 1;
                let e = self.expr(diags, 0)?;
                if !matches!(self.toks.get(self.pos), Some((FTok::Close, _))) {
                    self.fail(diags, "`)`");
                    return None;
                }
                self.pos += 1;
                Some(e)
            }
            FTok::Name => {
                self.pos += 1;
                let id = Ident {
                    name: tok.text.to_string(),
                    span: tok.span,
                };
                if !matches!(self.toks.get(self.pos), Some((FTok::Open, _))) {
                    return Some(ExprAst::Ident(id));
                }
                self.pos += 1;
                let mut args = Vec::new();
                if matches!(self.toks.get(self.pos), Some((FTok::Close, _))) {
                    self.pos += 1;
                    return Some(ExprAst::Call(id, args));
                }
                loop {
                    args.push(self.expr(diags, 0)?);
                    match self.toks.get(self.pos) {
                        Some((FTok::Comma, _)) => self.pos += 1,
                        Some((FTok::Close, _)) => {
                            self.pos += 1;
                            break;
                        }
                        _ => {
                            self.fail(diags, "`,` or `)`");
                            return None;
                        }
                    }
                }
                Some(ExprAst::Call(id, args))
            }
            _ => {
                self.fail(diags, "a number, a name or `(`");
                None
            }
        }
    }
}
