//! The reader of MATLAB Fuzzy Logic Toolbox `.fis` files (`docs/language.md` §10).
//!
//! The format is line based: sections `[System]`, `[Input1]` … `[InputN]`, `[Output1]` …
//! `[OutputM]` and `[Rules]`; `Key=Value` lines in the first three; one rule per line in the
//! last (`1 2, 1 (1) : 1`: the input MF indices, a comma, the output MF indices, the weight in
//! parentheses, `:` and the connection, 1 = AND, 2 = OR). Lines starting with `%` or `#` are
//! comments (MATLAB writes `%`, fuzzylite's exporter `#`). `Version=2.0` (or fuzzylite's `6.0`)
//! is read and ignored; files written before the toolbox had it are read the same.
//!
//! Every problem is reported at once, at its line and column. What the file names that no
//! built-in function computes (a user M-file MF, AND, OR, implication, aggregation or
//! defuzzification) is an error naming it: fuzzyc has no MATLAB to run it.
//!
//! # Lowering
//!
//! | `.fis` | IR |
//! |---|---|
//! | `trimf [a b c]` | `Triangle { a, b, c }` |
//! | `trapmf [a b c d]` | `Trapezoid { a, b, c, d }` |
//! | `gaussmf [σ c]` | `Gaussian { mean: c, sigma: \|σ\| }` |
//! | `gauss2mf [σ1 c1 σ2 c2]` | `GaussianProduct { mean1: c1, sigma1: \|σ1\|, mean2: c2, sigma2: \|σ2\| }` |
//! | `gbellmf [a b c]` | `Bell { center: c, width: \|a\|, slope: b }` |
//! | `sigmf [a c]` | `Sigmoid { inflection: c, slope: a }` |
//! | `dsigmf [a1 c1 a2 c2]` | `SigmoidDifference { left: c1, rising: a1, falling: a2, right: c2 }` (\|s1 − s2\|, as `fis.c`; under `octave` clamped to [0, 1], as the toolkit's) |
//! | `psigmf [a1 c1 a2 c2]` | `SigmoidProduct { left: c1, rising: a1, falling: a2, right: c2 }` |
//! | `pimf [a b c d]` | `PiShape` |
//! | `smf [a b]`, `zmf [a b]` | `SShape`, `ZShape` `{ start: a, end: b }` |
//! | `constant [k]` | `Constant { value: k }` |
//! | `linear [c1 … cn k]` | `Linear { coefficients: [c1 … cn], constant: k }` |
//! | fuzzylite's `rampmf rectmf concavemf spikemf binarymf [p q]`, `cosinemf [c w]`, `discretemf [x y …]` | `Ramp`, `Rectangle`, `Concave`, `Spike`, `Binary`, `Cosine`, `Discrete` (fuzzylite's order) |
//! | `AndMethod` `min prod` (+ the toolkit's and fuzzylite's t-norm names) | rule block `AND` |
//! | `OrMethod` `max probor` (`algebraic_sum`, …) | rule block `OR` |
//! | `ImpMethod` `min prod` | `ACT` |
//! | `AggMethod` `max sum probor` | the rule block's `ACCU` |
//! | `DefuzzMethod` `centroid bisector mom som lom wtaver wtsum` | `COG COA MM LM RM COGS` and the weighted sum |
//! | rule index `k > 0` / `−k` / `0` | `var IS term_k` / `var IS NOT term_k` / nothing (MATLAB's "don't care") |
//! | output index `k > 0` / `−k` / `0` (Mamdani) | `out IS term_k` / the same with `complement` (1 − μ at the output's samples, before the implication) / no conclusion |
//! | the toolkit's hedge digits `k.dd` (h = dd/10) | in a condition `Very` (h = 2), `Somewhat` (h = 0.5), else `Power(dd)`: μ^h; in a Sugeno conclusion `Very` (h = 0.5), `Somewhat` (h = 2), else `Root(dd)`: degree^(1/h) |
//! | rule weight `(w)` | `WITH w` on each conclusion |
//!
//! `som` and `lom` are `LM` and `RM`: under the `matlab` profile they pick the maximising sample
//! smallest and largest in magnitude, as `fis.c` does (`defuzzSmallestOfMax`); under `octave`
//! the leftmost and rightmost, as the toolkit's `defuzz` does. No `DEFAULT` is set: what an
//! output takes when nothing fired is the profile's decision (§6).

use super::{Checked, codes};
use crate::codes as reg;
use crate::diag::{Diagnostic, SourceFile};
use crate::ir::{
    self, Antecedent, Arena, Consequent, DefaultValue, Defuzz, DefuzzMethod, Dialect,
    FunctionBlock, Hedge, Module, Options, Range, Rule, RuleBlock, SNorm, Shape, Span, SpanTable,
    TNorm, Term, Value, VarKind, Variable,
};

/// Whether a file is read as `.fis`: its name ends in `.fis`, or its first section is
/// `[System]`.
pub fn looks_like_fis(name: &str, text: &str) -> bool {
    if name.to_ascii_lowercase().ends_with(".fis") {
        return true;
    }
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('%') && !l.starts_with('#'))
        .is_some_and(|l| l.eq_ignore_ascii_case("[System]"))
}

/// One `Key=Value` line.
#[derive(Debug, Clone)]
struct Entry {
    key: String,
    value: String,
    /// The whole line (trimmed).
    line: Span,
    /// Byte offset of the value's first character.
    at: usize,
}

/// One `[Section]` with its lines.
#[derive(Debug, Clone)]
struct Section {
    name: String,
    header: Span,
    entries: Vec<Entry>,
    /// Rule lines (the `[Rules]` section): text and offset.
    lines: Vec<(String, usize)>,
}

/// Errors collected while reading.
struct Sink(Vec<Diagnostic>);

impl Sink {
    fn err(&mut self, code: &'static str, msg: impl Into<String>, span: Span) {
        self.0.push(Diagnostic::error(code, msg, span));
    }
    fn err_help(
        &mut self,
        code: &'static str,
        msg: impl Into<String>,
        span: Span,
        help: impl Into<String>,
    ) {
        self.0
            .push(Diagnostic::error(code, msg, span).with_help(help));
    }
}

fn split_sections(text: &str, sink: &mut Sink) -> Vec<Section> {
    let mut sections: Vec<Section> = Vec::new();
    let mut offset = 0;
    for raw in text.split_inclusive('\n') {
        let start = offset;
        offset += raw.len();
        let body = raw.trim_end_matches(['\n', '\r']);
        let lead = body.len() - body.trim_start().len();
        let line = body.trim();
        if line.is_empty() || line.starts_with('%') || line.starts_with('#') {
            continue;
        }
        let s = start + lead;
        let span = Span::new(s, s + line.len());
        if line.starts_with('[') {
            let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) else {
                sink.err(
                    codes::SYNTAX,
                    format!("expected a section header `[Name]`, found `{line}`"),
                    span,
                );
                continue;
            };
            sections.push(Section {
                name: name.trim().to_owned(),
                header: span,
                entries: Vec::new(),
                lines: Vec::new(),
            });
            continue;
        }
        let Some(sec) = sections.last_mut() else {
            sink.err_help(
                codes::SYNTAX,
                format!("expected the section header `[System]`, found `{line}`"),
                span,
                "a `.fis` file starts with `[System]`",
            );
            continue;
        };
        if sec.name.eq_ignore_ascii_case("Rules") {
            sec.lines.push((line.to_owned(), s));
            continue;
        }
        let Some(eq) = line.find('=') else {
            sink.err(
                codes::SYNTAX,
                format!(
                    "expected `Key=Value` in section [{}], found `{line}`",
                    sec.name
                ),
                span,
            );
            continue;
        };
        let key = line[..eq].trim().to_owned();
        let rest = &line[eq + 1..];
        let vlead = rest.len() - rest.trim_start().len();
        sec.entries.push(Entry {
            key,
            value: rest.trim().to_owned(),
            line: span,
            at: s + eq + 1 + vlead,
        });
    }
    sections
}

/// The value of a string key: `'text'` (the quotes are optional).
fn unquote(v: &str) -> &str {
    let v = v.trim();
    v.strip_prefix('\'')
        .and_then(|v| v.strip_suffix('\''))
        .unwrap_or(v)
}

/// Numbers separated by spaces (or commas), each with its span.
fn numbers(text: &str, at: usize, sink: &mut Sink) -> Option<Vec<(f64, Span)>> {
    let mut out = Vec::new();
    let mut ok = true;
    let mut i = 0;
    let b = text.as_bytes();
    while i < b.len() {
        if b[i].is_ascii_whitespace() || b[i] == b',' || b[i] == b';' {
            i += 1;
            continue;
        }
        let s = i;
        while i < b.len() && !b[i].is_ascii_whitespace() && b[i] != b',' && b[i] != b';' {
            i += 1;
        }
        let tok = &text[s..i];
        let span = Span::new(at + s, at + i);
        match tok.parse::<f64>() {
            Ok(v) if v.is_nan() => {
                sink.err(codes::NAN_PARAM, "NaN where a number is required", span);
                ok = false;
            }
            Ok(v) => out.push((v, span)),
            Err(_) => {
                sink.err(
                    codes::BAD_NUMBER,
                    format!("expected a number, found `{tok}`"),
                    span,
                );
                ok = false;
            }
        }
    }
    ok.then_some(out)
}

/// `[a b …]` as numbers.
fn array(e: &Entry, sink: &mut Sink) -> Option<Vec<(f64, Span)>> {
    let v = e.value.trim();
    let (Some(inner), true) = (v.strip_prefix('['), v.ends_with(']')) else {
        sink.err(
            codes::SYNTAX,
            format!("expected `[numbers]` after `{}=`, found `{v}`", e.key),
            Span::new(e.at, e.at + v.len()),
        );
        return None;
    };
    let inner = &inner[..inner.len() - 1];
    numbers(inner, e.at + 1, sink)
}

/// The message for a method name the toolbox does not have (a user's M-file).
fn custom(what: &str, n: &str) -> String {
    format!("a custom {what} `{n}` (a user M-file) cannot be read: fuzzyc has no MATLAB to run it")
}

/// A `[System]` operator entry parsed by `parse`: `None` when it is missing or empty (fuzzylite
/// 5's exporter writes `''` for a norm its engine does not have: not given), an error naming
/// the built-in ones when `parse` does not know it.
fn operator<T>(
    entry: Option<(String, Span)>,
    parse: fn(&str) -> Option<T>,
    what: &str,
    builtins: &str,
    sink: &mut Sink,
) -> Option<T> {
    let (n, s) = entry.filter(|(n, _)| !n.is_empty())?;
    let op = parse(&n);
    if op.is_none() {
        sink.err_help(codes::UNKNOWN_OPERATOR, custom(what, &n), s, builtins);
    }
    op
}

fn tnorm(name: &str) -> Option<TNorm> {
    Some(match name {
        "min" | "minimum" => TNorm::Min,
        "prod" | "algebraic_product" => TNorm::Prod,
        "bounded_difference" => TNorm::BoundedDiff,
        "drastic_product" => TNorm::DrasticProd,
        "nilpotent_minimum" => TNorm::NilpotentMin,
        "hamacher_product" => TNorm::HamacherProd,
        "einstein_product" => TNorm::EinsteinProd,
        _ => return None,
    })
}

fn snorm(name: &str) -> Option<SNorm> {
    Some(match name {
        "max" | "maximum" => SNorm::Max,
        "probor" | "algebraic_sum" => SNorm::ProbSum,
        "sum" => SNorm::Sum,
        "bounded_sum" => SNorm::BoundedSum,
        "normalized_sum" => SNorm::NormalizedSum,
        "drastic_sum" => SNorm::DrasticSum,
        "nilpotent_maximum" => SNorm::NilpotentMax,
        "einstein_sum" => SNorm::EinsteinSum,
        "hamacher_sum" => SNorm::HamacherSum,
        _ => return None,
    })
}

fn defuzz_method(name: &str) -> Option<DefuzzMethod> {
    Some(match name {
        "centroid" => DefuzzMethod::Cog,
        "bisector" => DefuzzMethod::Coa,
        "mom" => DefuzzMethod::Mm,
        "som" => DefuzzMethod::Lm,
        "lom" => DefuzzMethod::Rm,
        "wtaver" => DefuzzMethod::Cogs,
        "wtsum" => DefuzzMethod::WeightedSum,
        _ => return None,
    })
}

/// The FIS type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FisType {
    Mamdani,
    Sugeno,
    /// fuzzylite's exports: Tsukamoto terms under `wtaver`.
    Tsukamoto,
    /// fuzzylite's exports: Mamdani and Takagi-Sugeno outputs in one file.
    Hybrid,
}

/// A variable section, read.
struct VarSec {
    name: String,
    name_span: Span,
    range: Option<Range>,
    /// fuzzylite 5's `Enabled=0|1` (1 when absent).
    enabled: bool,
    /// fuzzylite 5's output keys `Default=` (`nan`: none), `LockPrevious=0|1`, `LockRange=0|1`.
    default: DefaultValue,
    lock_previous: bool,
    lock_range: bool,
    /// label, type, params, line span, index k of `MFk`.
    mfs: Vec<(String, Shape, Span)>,
}

fn find_sections<'a>(sections: &'a [Section], name: &'a str) -> impl Iterator<Item = &'a Section> {
    sections
        .iter()
        .filter(move |s| s.name.eq_ignore_ascii_case(name))
}

fn key<'a>(sec: &'a Section, k: &str) -> Option<&'a Entry> {
    sec.entries.iter().find(|e| e.key.eq_ignore_ascii_case(k))
}

/// Reads a `.fis` file into a one-block module.
pub fn compile(source: &SourceFile) -> Result<Checked, Vec<Diagnostic>> {
    let text = &source.text;
    let mut sink = Sink(Vec::new());
    let sections = split_sections(text, &mut sink);
    let end = Span::new(text.len(), text.len());
    let find = |name: &'static str| find_sections(&sections, name);

    // [System]
    let system = find("System").next();
    if find("System").count() > 1 {
        let second = find("System").nth(1).map(|s| s.header).unwrap_or(end);
        sink.err(
            codes::DUPLICATE_SETTING,
            "a second [System] section",
            second,
        );
    }
    let Some(system) = system else {
        let at = sections.first().map_or(end, |s| s.header);
        sink.err_help(
            reg::FIS_STRUCTURE,
            "no [System] section: this is not a `.fis` file",
            at,
            "a `.fis` file starts with `[System]`; pass `--dialect iec` (or another FCL \
             dialect) for FCL",
        );
        sink.0.sort_by_key(|d| (d.span().start, d.span().end));
        return Err(sink.0);
    };
    for (i, e) in system.entries.iter().enumerate() {
        if system.entries[..i]
            .iter()
            .any(|p| p.key.eq_ignore_ascii_case(&e.key))
        {
            sink.err(
                codes::DUPLICATE_SETTING,
                format!("`{}` given twice in [System]", e.key),
                e.line,
            );
        }
    }
    const SYSTEM_KEYS: &[&str] = &[
        "Name",
        "Type",
        "Version",
        "NumInputs",
        "NumOutputs",
        "NumRules",
        "AndMethod",
        "OrMethod",
        "ImpMethod",
        "AggMethod",
        "DefuzzMethod",
    ];
    for e in &system.entries {
        if !SYSTEM_KEYS.iter().any(|k| k.eq_ignore_ascii_case(&e.key)) {
            sink.err_help(
                reg::FIS_STRUCTURE,
                format!("unknown key `{}` in [System]", e.key),
                e.line,
                format!("[System] has the keys {}", SYSTEM_KEYS.join(" ")),
            );
        }
    }
    let name =
        key(system, "Name").map_or_else(|| "fis".to_owned(), |e| unquote(&e.value).to_owned());
    let fis_type = match key(system, "Type") {
        None => {
            sink.err(
                reg::FIS_STRUCTURE,
                "[System] has no `Type=` ('mamdani' or 'sugeno')",
                system.header,
            );
            FisType::Mamdani
        }
        Some(e) => match unquote(&e.value).to_ascii_lowercase().as_str() {
            "mamdani" => FisType::Mamdani,
            "sugeno" => FisType::Sugeno,
            "tsukamoto" => FisType::Tsukamoto,
            "hybrid" => FisType::Hybrid,
            other => {
                sink.err(
                    reg::FIS_STRUCTURE,
                    format!("unknown FIS type `{other}` (expected 'mamdani' or 'sugeno')"),
                    Span::new(e.at, e.at + e.value.len()),
                );
                FisType::Mamdani
            }
        },
    };
    let count = |k: &str, sink: &mut Sink| -> Option<(usize, Span)> {
        let e = key(system, k)?;
        let span = Span::new(e.at, e.at + e.value.len());
        match e.value.trim().parse::<f64>() {
            Ok(v) if v >= 0.0 && v.fract() == 0.0 && v <= 1e6 => Some((v as usize, span)),
            _ => {
                sink.err(
                    codes::BAD_NUMBER,
                    format!("`{k}` must be a whole number, found `{}`", e.value),
                    span,
                );
                None
            }
        }
    };
    let num_inputs = count("NumInputs", &mut sink);
    let num_outputs = count("NumOutputs", &mut sink);
    let num_rules = count("NumRules", &mut sink);
    let method = |k: &str, sink: &mut Sink| -> Option<(String, Span)> {
        match key(system, k) {
            Some(e) => Some((
                unquote(&e.value).to_owned(),
                Span::new(e.at, e.at + e.value.len()),
            )),
            None => {
                sink.err(
                    reg::FIS_STRUCTURE,
                    format!("[System] has no `{k}=`"),
                    system.header,
                );
                None
            }
        }
    };
    let and = operator(
        method("AndMethod", &mut sink),
        tnorm,
        "AND method",
        "the built-in ones are `min` and `prod`",
        &mut sink,
    );
    let or = operator(
        method("OrMethod", &mut sink),
        snorm,
        "OR method",
        "the built-in ones are `max` and `probor`",
        &mut sink,
    );
    let imp = operator(
        method("ImpMethod", &mut sink),
        tnorm,
        "implication method",
        "the built-in ones are `min` and `prod`",
        &mut sink,
    );
    let agg_entry = method("AggMethod", &mut sink);
    let agg_span = agg_entry.as_ref().map(|(_, s)| *s);
    let agg = operator(
        agg_entry,
        snorm,
        "aggregation method",
        "the built-in ones are `max`, `sum` and `probor`",
        &mut sink,
    );
    let defuzz = method("DefuzzMethod", &mut sink).and_then(|(n, s)| {
        let m = defuzz_method(&n);
        match m {
            None => sink.err_help(
                codes::UNKNOWN_METHOD,
                custom("defuzzification method", &n),
                s,
                "the built-in ones are `centroid`, `bisector`, `mom`, `som`, `lom` (Mamdani) \
                 and `wtaver`, `wtsum` (Sugeno)",
            ),
            Some(m) if fis_type == FisType::Sugeno && m.is_integral() => sink.err(
                codes::UNKNOWN_METHOD,
                format!("`{n}` is not a Sugeno defuzzification method (`wtaver` or `wtsum`)"),
                s,
            ),
            Some(m) if fis_type == FisType::Mamdani && !m.is_integral() => sink.err(
                codes::UNKNOWN_METHOD,
                format!(
                    "`{n}` is not a Mamdani defuzzification method (`centroid`, `bisector`, \
                     `mom`, `som` or `lom`)"
                ),
                s,
            ),
            _ => {}
        }
        m
    });

    // [InputN] / [OutputN]
    let numbered = |prefix: &str| -> Vec<(usize, &Section)> {
        let mut v: Vec<(usize, &Section)> = sections
            .iter()
            .filter_map(|s| {
                let n = s.name.get(..prefix.len())?;
                if !n.eq_ignore_ascii_case(prefix) {
                    return None;
                }
                s.name[prefix.len()..].parse::<usize>().ok().map(|k| (k, s))
            })
            .collect();
        v.sort_by_key(|(k, s)| (*k, s.header.start));
        v
    };
    for s in &sections {
        let lower = s.name.to_ascii_lowercase();
        let known = lower == "system"
            || lower == "rules"
            || ["input", "output"].iter().any(|p| {
                lower
                    .strip_prefix(p)
                    .is_some_and(|k| k.parse::<usize>().is_ok_and(|k| k >= 1))
            });
        if !known {
            sink.err_help(
                reg::FIS_STRUCTURE,
                format!("unknown section [{}]", s.name),
                s.header,
                "a `.fis` file has [System], [Input1] …, [Output1] … and [Rules]",
            );
        }
    }
    let read_vars =
        |prefix: &str, declared: Option<(usize, Span)>, kind: VarKind, sink: &mut Sink| {
            let secs = numbered(prefix);
            let mut out = Vec::new();
            for (i, (k, s)) in secs.iter().enumerate() {
                if *k != i + 1 {
                    let msg = if i > 0 && secs[i - 1].0 == *k {
                        format!("a second [{prefix}{k}] section")
                    } else {
                        format!("[{prefix}{k}] where [{prefix}{}] was expected", i + 1)
                    };
                    sink.err(reg::FIS_STRUCTURE, msg, s.header);
                    continue;
                }
                out.push(read_var(s, kind, fis_type, sink));
            }
            if let Some((n, span)) = declared
                && n != secs.len()
            {
                sink.err(
                    reg::FIS_STRUCTURE,
                    format!(
                        "Num{prefix}s={n} but the file has {} [{prefix}N] section{}",
                        secs.len(),
                        if secs.len() == 1 { "" } else { "s" }
                    ),
                    span,
                );
            }
            out
        };
    let inputs = read_vars("Input", num_inputs, VarKind::Input, &mut sink);
    let outputs = read_vars("Output", num_outputs, VarKind::Output, &mut sink);
    let n_in = inputs.len();
    // Linear terms have one coefficient per input and a constant.
    for (v, _) in &outputs {
        for (label, shape, span) in &v.mfs {
            if let Shape::Linear { coefficients, .. } = shape
                && coefficients.len() != n_in
            {
                sink.err(
                    codes::SHAPE_ARITY,
                    format!(
                        "linear MF `{label}` has {} parameters; this system has {n_in} inputs, \
                         so it needs {} (one coefficient per input and a constant)",
                        coefficients.len() + 1,
                        n_in + 1
                    ),
                    *span,
                );
            }
        }
    }

    // [Rules]
    let rules_sec = find("Rules").next();
    if let Some(second) = find("Rules").nth(1) {
        sink.err(
            codes::DUPLICATE_SETTING,
            "a second [Rules] section",
            second.header,
        );
    }
    let mut rules = Vec::new();
    if let Some(rs) = rules_sec {
        if let Some((n, span)) = num_rules
            && n != rs.lines.len()
        {
            sink.err(
                reg::FIS_STRUCTURE,
                format!(
                    "NumRules={n} but [Rules] has {} rule line{}",
                    rs.lines.len(),
                    if rs.lines.len() == 1 { "" } else { "s" }
                ),
                span,
            );
        }
        for (line, at) in &rs.lines {
            if let Some(r) = read_rule(line, *at, &inputs, &outputs, fis_type, &mut sink) {
                rules.push(r);
            }
        }
    } else if num_rules.is_some_and(|(n, _)| n > 0) {
        sink.err(
            reg::FIS_STRUCTURE,
            "no [Rules] section (the file may be truncated)",
            end,
        );
    }

    if sink.0.iter().any(Diagnostic::is_error) {
        sink.0.sort_by_key(|d| (d.span().start, d.span().end));
        return Err(sink.0);
    }

    // Lowering.
    let mut variables = Arena::default();
    let mut terms = Arena::default();
    let mut spans = SpanTable {
        block: system.header,
        ..SpanTable::default()
    };
    let all: Vec<(&(VarSec, VarKind), usize)> = inputs
        .iter()
        .chain(&outputs)
        .enumerate()
        .map(|(i, v)| (v, i))
        .collect();
    for ((v, kind), _) in &all {
        let h = variables.push(Variable {
            name: v.name.clone(),
            kind: *kind,
            range: v.range,
            terms: Vec::new(),
            enabled: v.enabled,
            defuzz: None,
            lock_range: false,
        });
        spans.variables.push(v.name_span);
        for (label, shape, span) in &v.mfs {
            let t = terms.push(Term {
                name: label.clone(),
                variable: h,
                shape: shape.clone(),
                height: 1.0,
            });
            spans.terms.push(*span);
            variables.get_mut(h).terms.push(t);
        }
        if *kind == VarKind::Output {
            // Sugeno conclusions (fuzzylite's exporter writes `constant`, `linear`; a monotonic
            // `rampmf` output of a hybrid export is a Mamdani one: its `.fll` says Centroid).
            let all_weighted = !v.mfs.is_empty()
                && v.mfs.iter().all(|(_, s, _)| {
                    matches!(
                        s,
                        Shape::Constant { .. } | Shape::Linear { .. } | Shape::Singleton { .. }
                    )
                });
            let method = match defuzz {
                // fuzzylite's hybrid exports give one method for every output.
                Some(m) if fis_type == FisType::Hybrid && m.is_integral() && all_weighted => {
                    Some(DefuzzMethod::Cogs)
                }
                m => m,
            };
            variables.get_mut(h).defuzz = Some(Defuzz {
                method,
                default: v.default,
                accu: None,
                lock_previous: v.lock_previous,
                lock_range: v.lock_range,
                resolution: None,
            });
        }
    }
    spans.defuzz_accu = vec![None; variables.len()];
    let mut rule_spans = Vec::new();
    let mut ir_rules = Vec::new();
    for r in rules {
        rule_spans.push(r.span);
        let var_of = |j: usize| ir::Handle::<Variable>::new(j as u32);
        let term_of = |vars: &Arena<Variable>, j: usize, k: usize| vars[var_of(j)].terms[k - 1];
        let mut cond: Option<Antecedent> = None;
        for (j, &(k, hedge)) in r.inputs.iter().enumerate() {
            if k == 0 {
                continue;
            }
            // The toolkit: 1 − μ^h (the hedge inside the NOT).
            let mut hedges: Vec<Hedge> = (k < 0).then_some(Hedge::Not).into_iter().collect();
            hedges.extend(hedge);
            let is = Antecedent::Is {
                var: var_of(j),
                term: term_of(&variables, j, k.unsigned_abs() as usize),
                hedges,
            };
            cond = Some(match cond {
                None => is,
                Some(prev) if r.or => Antecedent::Or {
                    lhs: Box::new(prev),
                    rhs: Box::new(is),
                },
                Some(prev) => Antecedent::And {
                    lhs: Box::new(prev),
                    rhs: Box::new(is),
                },
            });
        }
        let consequents = r
            .outputs
            .iter()
            .enumerate()
            .filter(|(_, (k, _))| *k != 0)
            .map(|(o, &(k, hedge))| Consequent {
                var: var_of(n_in + o),
                term: term_of(&variables, n_in + o, k.unsigned_abs() as usize),
                hedges: hedge.into_iter().collect(),
                // `−k` in a Mamdani system: the complement of MF k (`read_rule` refuses it
                // elsewhere).
                complement: k < 0,
                weight: r.weight,
            })
            .collect();
        ir_rules.push(Rule {
            number: None,
            antecedent: cond.expect("read_rule rejects a rule without a condition"),
            consequents,
        });
    }
    let mut rule_blocks = Arena::default();
    rule_blocks.push(RuleBlock {
        name: None,
        and,
        or,
        act: imp,
        accu: agg,
        enabled: true,
        rules: ir_rules,
        activation: ir::Activation::General,
    });
    spans
        .rule_blocks
        .push(rules_sec.map_or(system.header, |s| s.header));
    spans.rules.push(rule_spans);
    spans.rule_block_accu.push(agg_span);
    let block = FunctionBlock {
        name,
        variables,
        terms,
        rule_blocks,
        options: Options::default(),
    };
    let module = Module {
        dialect: Dialect::Fis,
        blocks: vec![block],
        spans: vec![spans],
    };
    Ok(Checked {
        module,
        warnings: Vec::new(),
        dialect_note: None,
    })
}

/// Reads one `[InputN]` / `[OutputN]` section.
fn read_var(s: &Section, kind: VarKind, fis_type: FisType, sink: &mut Sink) -> (VarSec, VarKind) {
    let name_e = s
        .entries
        .iter()
        .find(|e| e.key.eq_ignore_ascii_case("Name"));
    let name = name_e.map_or_else(|| s.name.clone(), |e| unquote(&e.value).to_owned());
    if name_e.is_none() {
        sink.err(
            reg::FIS_STRUCTURE,
            format!("[{}] has no `Name=`", s.name),
            s.header,
        );
    }
    let name_span = name_e.map_or(s.header, |e| e.line);
    let mut range = None;
    match s
        .entries
        .iter()
        .find(|e| e.key.eq_ignore_ascii_case("Range"))
    {
        None => sink.err(
            reg::FIS_STRUCTURE,
            format!("[{}] has no `Range=[min max]`", s.name),
            s.header,
        ),
        Some(e) => {
            if let Some(v) = array(e, sink) {
                if v.len() != 2 {
                    sink.err(
                        codes::SHAPE_ARITY,
                        format!("`Range` needs two numbers, found {}", v.len()),
                        e.line,
                    );
                } else if v[0].0 >= v[1].0 {
                    sink.err(
                        codes::BAD_RANGE,
                        format!("`Range=[{} {}]`: min must be below max", v[0].0, v[1].0),
                        e.line,
                    );
                } else if !v[0].0.is_finite() || !v[1].0.is_finite() {
                    sink.err(codes::TOO_WIDE, "a `Range` end is not finite", e.line);
                } else {
                    range = Some(Range {
                        min: v[0].0,
                        max: v[1].0,
                    });
                }
            }
        }
    }
    let mut mfs: Vec<(usize, String, Shape, Span)> = Vec::new();
    let mut n_declared = None;
    let mut enabled = true;
    let (mut default, mut lock_previous, mut lock_range) = (DefaultValue::Missing, false, false);
    for e in &s.entries {
        let k = e.key.to_ascii_lowercase();
        if k == "name" || k == "range" {
            continue;
        }
        let vspan = Span::new(e.at, e.at + e.value.len());
        let flag = |sink: &mut Sink| match e.value.trim() {
            "1" => Some(true),
            "0" => Some(false),
            other => {
                sink.err(
                    codes::BAD_NUMBER,
                    format!("`{}` is 0 or 1, found `{other}`", e.key),
                    vspan,
                );
                None
            }
        };
        // fuzzylite 5's exporter writes these; MATLAB has none of them.
        if k == "enabled" {
            enabled = flag(sink).unwrap_or(true);
            continue;
        }
        if kind == VarKind::Output && (k == "lockprevious" || k == "lockrange") {
            let on = flag(sink).unwrap_or(false);
            if k == "lockprevious" {
                lock_previous = on;
            } else {
                lock_range = on;
            }
            continue;
        }
        if kind == VarKind::Output && k == "default" {
            match e.value.trim().to_ascii_lowercase().as_str() {
                "nan" | "-nan" => default = DefaultValue::Missing,
                v => match v.parse::<f64>() {
                    Ok(x) if x.is_finite() => default = DefaultValue::Value(x),
                    _ => sink.err(
                        codes::BAD_NUMBER,
                        format!("`Default` is a number or nan, found `{}`", e.value),
                        vspan,
                    ),
                },
            }
            continue;
        }
        if k == "nummfs" {
            match e.value.trim().parse::<f64>() {
                Ok(v) if v >= 0.0 && v.fract() == 0.0 => n_declared = Some((v as usize, e.line)),
                _ => sink.err(
                    codes::BAD_NUMBER,
                    format!("`NumMFs` must be a whole number, found `{}`", e.value),
                    e.line,
                ),
            }
            continue;
        }
        if let Some(idx) = k.strip_prefix("mf").and_then(|n| n.parse::<usize>().ok()) {
            if let Some((label, shape)) = read_mf(e, kind, fis_type, sink) {
                mfs.push((idx, label, shape, e.line));
            }
            continue;
        }
        sink.err(
            reg::FIS_STRUCTURE,
            format!("unknown key `{}` in [{}]", e.key, s.name),
            e.line,
        );
    }
    mfs.sort_by_key(|m| m.0);
    let mut ordered = Vec::new();
    for (i, (idx, label, shape, span)) in mfs.into_iter().enumerate() {
        if idx != i + 1 {
            sink.err(
                reg::FIS_STRUCTURE,
                format!(
                    "MF{idx} where MF{} was expected (MFs are numbered 1, 2, …)",
                    i + 1
                ),
                span,
            );
        }
        ordered.push((label, shape, span));
    }
    match n_declared {
        None => sink.err(
            reg::FIS_STRUCTURE,
            format!("[{}] has no `NumMFs=`", s.name),
            s.header,
        ),
        Some((n, span)) if n != ordered.len() => sink.err(
            reg::FIS_STRUCTURE,
            format!(
                "NumMFs={n} but [{}] defines {} MF{}",
                s.name,
                ordered.len(),
                if ordered.len() == 1 { "" } else { "s" }
            ),
            span,
        ),
        _ => {}
    }
    (
        VarSec {
            name,
            name_span,
            range,
            enabled,
            default,
            lock_previous,
            lock_range,
            mfs: ordered,
        },
        kind,
    )
}

/// Reads `MFk='label':'type',[params]`.
fn read_mf(
    e: &Entry,
    kind: VarKind,
    fis_type: FisType,
    sink: &mut Sink,
) -> Option<(String, Shape)> {
    let v = &e.value;
    let vspan = Span::new(e.at, e.at + v.len());
    let bad = |sink: &mut Sink| {
        sink.err_help(
            codes::SYNTAX,
            format!(
                "expected `{}='label':'type',[parameters]`, found `{}={v}`",
                e.key, e.key
            ),
            vspan,
            "for example `MF1='cold':'trimf',[0 10 20]`",
        );
        None
    };
    // 'label' : 'type' , [ ... ]
    let rest = v.trim_start();
    let Some(rest) = rest.strip_prefix('\'') else {
        return bad(sink);
    };
    let Some(q) = rest.find('\'') else {
        return bad(sink);
    };
    let label = rest[..q].to_owned();
    let rest = rest[q + 1..].trim_start();
    let Some(rest) = rest.strip_prefix(':') else {
        return bad(sink);
    };
    let rest = rest.trim_start();
    let Some(rest) = rest.strip_prefix('\'') else {
        return bad(sink);
    };
    let Some(q) = rest.find('\'') else {
        return bad(sink);
    };
    let ty = rest[..q].to_owned();
    let type_at = e.at + (v.len() - rest.len());
    let type_span = Span::new(type_at, type_at + ty.len());
    let rest = rest[q + 1..].trim_start();
    let Some(rest) = rest.strip_prefix(',') else {
        return bad(sink);
    };
    let rest = rest.trim_start();
    let (Some(inner), true) = (rest.strip_prefix('['), rest.trim_end().ends_with(']')) else {
        return bad(sink);
    };
    let inner = inner.trim_end();
    let inner = &inner[..inner.len() - 1];
    let params_at = e.at + (v.len() - rest.len()) + 1;
    let params_span = Span::new(params_at - 1, e.at + v.len());
    let mut p: Vec<f64> = numbers(inner, params_at, sink)?
        .into_iter()
        .map(|(x, _)| x)
        .collect();
    // Older toolbox versions keep a variable's MF parameters in one matrix, padded with zeros
    // to its longest row, and write the padding (`'trimf',[-10 0 10 0]`); the MF functions
    // read their first parameters only, as fis.c does. Extra zeros are dropped; anything else
    // extra is an arity error.
    if let Some(n) = fixed_arity(&ty)
        && p.len() > n
        && p[n..].iter().all(|x| *x == 0.0)
    {
        p.truncate(n);
    }
    let arity = |n: usize, sink: &mut Sink| {
        if p.len() == n {
            true
        } else {
            sink.err(
                codes::SHAPE_ARITY,
                format!("`{ty}` takes {n} parameters, found {}", p.len()),
                params_span,
            );
            false
        }
    };
    let order = |xs: &[f64], sink: &mut Sink| {
        if xs.windows(2).all(|w| w[0] <= w[1]) {
            true
        } else {
            sink.err(
                codes::SHAPE_ORDER,
                format!("`{ty}` parameters must be in increasing order, found {xs:?}"),
                params_span,
            );
            false
        }
    };
    let nonzero = |x: f64, what: &str, sink: &mut Sink| {
        if x != 0.0 {
            true
        } else {
            sink.err(
                codes::NOT_POSITIVE,
                format!("`{ty}`: {what} must not be 0"),
                params_span,
            );
            false
        }
    };
    let c = Value::Const;
    let sugeno_only = matches!(ty.as_str(), "constant" | "linear");
    if sugeno_only && (kind == VarKind::Input || fis_type == FisType::Mamdani) {
        sink.err(
            codes::UNKNOWN_SHAPE,
            format!(
                "`{ty}` is a Sugeno output MF; it cannot be used {}",
                if kind == VarKind::Input {
                    "by an input"
                } else {
                    "in a Mamdani system"
                }
            ),
            type_span,
        );
        return None;
    }
    if fis_type == FisType::Sugeno && kind == VarKind::Output && !sugeno_only {
        sink.err(
            codes::UNKNOWN_SHAPE,
            format!("a Sugeno output MF is `constant` or `linear`, found `{ty}`"),
            type_span,
        );
        return None;
    }
    let shape = match ty.as_str() {
        "trimf" => (arity(3, sink) && order(&p, sink)).then(|| Shape::Triangle {
            a: c(p[0]),
            b: c(p[1]),
            c: c(p[2]),
        })?,
        "trapmf" => (arity(4, sink) && order(&p, sink)).then(|| Shape::Trapezoid {
            a: c(p[0]),
            b: c(p[1]),
            c: c(p[2]),
            d: c(p[3]),
        })?,
        "gaussmf" => (arity(2, sink) && nonzero(p[0], "σ", sink)).then(|| Shape::Gaussian {
            mean: c(p[1]),
            sigma: c(p[0].abs()),
        })?,
        "gauss2mf" => (arity(4, sink) && nonzero(p[0], "σ1", sink) && nonzero(p[2], "σ2", sink))
            .then(|| Shape::GaussianProduct {
                mean1: p[1],
                sigma1: p[0].abs(),
                mean2: p[3],
                sigma2: p[2].abs(),
            })?,
        "gbellmf" => {
            (arity(3, sink) && nonzero(p[0], "the width a", sink)).then(|| Shape::Bell {
                center: c(p[2]),
                width: c(p[0].abs()),
                slope: c(p[1]),
            })?
        }
        "sigmf" => arity(2, sink).then(|| Shape::Sigmoid {
            inflection: c(p[1]),
            slope: c(p[0]),
        })?,
        "dsigmf" => arity(4, sink).then(|| Shape::SigmoidDifference {
            left: p[1],
            rising: p[0],
            falling: p[2],
            right: p[3],
        })?,
        "psigmf" => arity(4, sink).then(|| Shape::SigmoidProduct {
            left: p[1],
            rising: p[0],
            falling: p[2],
            right: p[3],
        })?,
        "pimf" => arity(4, sink).then(|| Shape::PiShape {
            bottom_left: p[0],
            top_left: p[1],
            top_right: p[2],
            bottom_right: p[3],
        })?,
        "smf" => arity(2, sink).then(|| Shape::SShape {
            start: p[0],
            end: p[1],
        })?,
        "zmf" => arity(2, sink).then(|| Shape::ZShape {
            start: p[0],
            end: p[1],
        })?,
        "constant" => arity(1, sink).then(|| Shape::Constant { value: p[0] })?,
        "linear" => {
            if p.is_empty() {
                arity(1, sink);
                return None;
            }
            Shape::Linear {
                coefficients: p[..p.len() - 1].to_vec(),
                constant: p[p.len() - 1],
            }
        }
        // fuzzylite's FisExporter names for its own terms, parameters in its order.
        "rampmf" => arity(2, sink).then(|| Shape::Ramp {
            start: p[0],
            end: p[1],
        })?,
        "rectmf" => arity(2, sink).then(|| Shape::Rectangle {
            start: p[0],
            end: p[1],
        })?,
        "concavemf" => arity(2, sink).then(|| Shape::Concave {
            inflection: p[0],
            end: p[1],
        })?,
        "spikemf" => arity(2, sink).then(|| Shape::Spike {
            center: p[0],
            width: p[1],
        })?,
        "binarymf" => arity(2, sink).then(|| Shape::Binary {
            start: p[0],
            direction: p[1],
        })?,
        "cosinemf" => {
            (arity(2, sink) && nonzero(p[1], "the width", sink)).then(|| Shape::Cosine {
                center: c(p[0]),
                width: c(p[1].abs()),
            })?
        }
        "discretemf" => {
            if p.len() < 2 || !p.len().is_multiple_of(2) {
                sink.err(
                    codes::SHAPE_ARITY,
                    format!(
                        "`discretemf` takes pairs `x y …`, found {} numbers",
                        p.len()
                    ),
                    params_span,
                );
                return None;
            }
            let pts: Vec<(f64, f64)> = p.chunks(2).map(|c| (c[0], c[1])).collect();
            if !pts.windows(2).all(|w| w[0].0 <= w[1].0) {
                sink.err(
                    codes::POINTS_UNSORTED,
                    "`discretemf` points not sorted by x",
                    params_span,
                );
                return None;
            }
            Shape::Discrete { points: pts }
        }
        other => {
            let help = "the built-in MF types are trimf trapmf gaussmf gauss2mf gbellmf sigmf \
                        dsigmf psigmf pimf smf zmf (constant and linear for Sugeno outputs)";
            sink.err_help(
                codes::UNKNOWN_SHAPE,
                if other == "function" {
                    "fuzzylite's `function` MF (a formula) is not read from `.fis` files; \
                     use its FCL or FLL export"
                        .to_owned()
                } else {
                    format!(
                        "a custom MF type `{other}` (a user M-file) cannot be read: fuzzyc has \
                         no MATLAB to run it"
                    )
                },
                type_span,
                help,
            );
            return None;
        }
    };
    Some((label, shape))
}

/// The number of parameters of an MF type with a fixed number of them.
fn fixed_arity(ty: &str) -> Option<usize> {
    Some(match ty {
        "constant" => 1,
        "gaussmf" | "sigmf" | "smf" | "zmf" | "rampmf" | "rectmf" | "concavemf" | "spikemf"
        | "binarymf" | "cosinemf" => 2,
        "trimf" | "gbellmf" => 3,
        "trapmf" | "gauss2mf" | "dsigmf" | "psigmf" | "pimf" => 4,
        _ => return None,
    })
}

/// One rule line, read.
struct FisRule {
    inputs: Vec<(i64, Option<Hedge>)>,
    outputs: Vec<(i64, Option<Hedge>)>,
    weight: f64,
    or: bool,
    span: Span,
}

/// Reads `i1 … in, o1 … om (w) : c` (the separators as `fis.c` reads them: optional).
fn read_rule(
    line: &str,
    at: usize,
    inputs: &[(VarSec, VarKind)],
    outputs: &[(VarSec, VarKind)],
    fis_type: FisType,
    sink: &mut Sink,
) -> Option<FisRule> {
    let span = Span::new(at, at + line.len());
    let cleaned: String = line
        .chars()
        .map(|ch| {
            if matches!(ch, ',' | '(' | ')' | ':') {
                ' '
            } else {
                ch
            }
        })
        .collect();
    let nums = numbers(&cleaned, at, sink)?;
    let (n_in, n_out) = (inputs.len(), outputs.len());
    if nums.len() != n_in + n_out + 2 {
        sink.err_help(
            codes::SYNTAX,
            format!(
                "a rule of this system has {} numbers ({n_in} input indices, {n_out} output \
                 indices, the weight and the connection), found {}",
                n_in + n_out + 2,
                nums.len()
            ),
            span,
            format!(
                "for example `{}, {} (1) : 1`",
                vec!["1"; n_in].join(" "),
                vec!["1"; n_out].join(" ")
            ),
        );
        return None;
    }
    let mut ok = true;
    // The toolkit's hedges: index `k.h` is MF k with hedge `round(100·0.h)/10` (`1.2`: μ²).
    let mut index = |(v, s): (f64, Span), var: &VarSec, output: bool, sink: &mut Sink| {
        let what = if output { "output" } else { "input" };
        let n = var.mfs.len() as f64;
        if v.abs().trunc() > n {
            sink.err(
                codes::UNDEFINED_TERM,
                format!(
                    "MF index {v} out of range: {what} `{}` has {} MF{}",
                    var.name,
                    var.mfs.len(),
                    if var.mfs.len() == 1 { "" } else { "s" }
                ),
                s,
            );
            ok = false;
            return (0, None);
        }
        let k = v.trunc() as i64;
        // The toolkit's `round (100 * (index - fix (index))) / 10`, in tenths.
        let tenths = (100.0 * (v.abs() - v.abs().trunc())).round() as u8;
        let h = f64::from(tenths) / 10.0;
        let sugeno_conclusion = output && fis_type != FisType::Mamdani;
        let hedge = match (tenths, output, sugeno_conclusion) {
            (0 | 10, _, _) => None,
            // In a condition μ^h; in a Sugeno conclusion the toolkit takes degree^(1/h).
            (20, false, _) | (5, true, true) => Some(Hedge::Very),
            (5, false, _) | (20, true, true) => Some(Hedge::Somewhat),
            (n, false, _) => Some(Hedge::Power(n)),
            (n, true, true) => Some(Hedge::Root(n)),
            (_, true, false) => {
                sink.err_help(
                    reg::FIS_RULE,
                    format!(
                        "MF index `{v}` of output `{}`: a hedge on a Mamdani conclusion is not \
                         read",
                        var.name
                    ),
                    s,
                    format!(
                        "the toolkit raises the output MF itself to the power {h} before the \
                         implication; the IR's conclusion hedges act on the rule's degree"
                    ),
                );
                ok = false;
                None
            }
        };
        if k == 0 && hedge.is_some() {
            sink.err(reg::FIS_RULE, format!("a hedge on index 0 (`{v}`)"), s);
            ok = false;
        }
        (k, hedge)
    };
    let ins: Vec<(i64, Option<Hedge>)> = (0..n_in)
        .map(|j| index(nums[j], &inputs[j].0, false, sink))
        .collect();
    let outs: Vec<(i64, Option<Hedge>)> = (0..n_out)
        .map(|o| index(nums[n_in + o], &outputs[o].0, true, sink))
        .collect();
    let (weight, wspan) = nums[n_in + n_out];
    if !(0.0..=1.0).contains(&weight) {
        sink.err(
            codes::BAD_WEIGHT,
            format!("rule weight {weight} outside [0, 1]"),
            wspan,
        );
        ok = false;
    }
    let (conn, cspan) = nums[n_in + n_out + 1];
    let or = if conn == 1.0 {
        false
    } else if conn == 2.0 {
        true
    } else {
        sink.err(
            reg::FIS_RULE,
            format!("connection `{conn}`: 1 is AND, 2 is OR"),
            cspan,
        );
        ok = false;
        false
    };
    if ok && ins.iter().all(|&(k, _)| k == 0) {
        sink.err_help(
            reg::FIS_RULE,
            "rule with no condition: every input index is 0",
            span,
            "MATLAB's evalfis rejects it too (\"Rule has no premise part\")",
        );
        ok = false;
    }
    // A negative output index in a Mamdani system concludes the complement of the output MF
    // (`Consequent::complement`); fis.c rejects it in a Sugeno system ("Rule %d has a 'NOT'
    // consequent"), and a hybrid export's weighted outputs have no MF to complement.
    if fis_type != FisType::Mamdani {
        for (o, &(k, _)) in outs.iter().enumerate() {
            if k < 0 {
                sink.err(
                    reg::FIS_RULE,
                    "a Sugeno conclusion cannot be negated (MATLAB rejects it)",
                    nums[n_in + o].1,
                );
                ok = false;
            }
        }
    }
    ok.then_some(FisRule {
        inputs: ins,
        outputs: outs,
        weight,
        or,
        span,
    })
}
