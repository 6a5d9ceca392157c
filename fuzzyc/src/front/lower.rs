//! Syntax tree → IR: name resolution, shape normalisation, rule trees, table expansion, and
//! every semantic check of issue 2.

use super::ast::*;
use super::codes;
use super::detect::{FUZZYLITE_SHAPES, JFL_SHAPES};
use crate::diag::{Diagnostic, Severity};
use crate::ir::*;
use std::collections::{HashMap, HashSet};

/// The largest |end| of a `RANGE` (E0208): up to 10^7 samples of x·μ (COG's numerator) then
/// stay below 1e307, and the width below 2e300, both finite in f64.
pub const MAX_RANGE_MAGNITUDE: f64 = 1e300;

/// Finite breakpoints whose distance is not finite in f64 (E0208); an infinite end is a
/// shoulder that extends for ever (fuzzylite's `Triangle -inf -1 0`), not an overflow.
fn overflows(first: f64, last: f64) -> bool {
    first.is_finite() && last.is_finite() && !(last - first).is_finite()
}

/// One block's lowering state.
struct Lower<'d> {
    dialect: Dialect,
    diags: &'d mut Vec<Diagnostic>,
    vars: Arena<Variable>,
    var_spans: Vec<Span>,
    var_by_name: HashMap<String, Handle<Variable>>,
    terms: Arena<Term>,
    term_spans: Vec<Span>,
    /// Per variable: lower-case term name → handle.
    term_by_name: Vec<HashMap<String, Handle<Term>>>,
    term_used: Vec<bool>,
    /// Whether each output is concluded by some rule.
    assigned: Vec<bool>,
    /// Where each variable's RANGE was written.
    range_spans: Vec<Option<Span>>,
    /// Where each output's DEFUZZIFY header is.
    section_spans: Vec<Option<Span>>,
    method_spans: Vec<Option<Span>>,
    accu_spans: Vec<Option<Span>>,
    /// Names whose declaration was a syntax error: no "undefined" echo for them.
    skipped: Vec<String>,
    /// Rule blocks (by index) that say `ACCU : NONE;`.
    no_accu: Vec<usize>,
    rule_block_count: usize,
    /// Term names (lower case) mentioned by rules that had errors: such a term may be the one
    /// the broken rule meant, so no "unused term" echo for it.
    loose_terms: HashSet<String>,
    /// Set when a conclusion names an undefined output: that may be the one no rule assigns.
    loose_output: bool,
}

fn key(s: &str) -> String {
    s.to_ascii_lowercase()
}

fn c(v: f64) -> Value {
    Value::Const(v)
}

pub(crate) fn lower_block(
    block: &Block,
    dialect: Dialect,
    diags: &mut Vec<Diagnostic>,
) -> (FunctionBlock, SpanTable) {
    let mut l = Lower {
        dialect,
        diags,
        vars: Arena::default(),
        var_spans: Vec::new(),
        var_by_name: HashMap::new(),
        terms: Arena::default(),
        term_spans: Vec::new(),
        term_by_name: Vec::new(),
        term_used: Vec::new(),
        assigned: Vec::new(),
        range_spans: Vec::new(),
        section_spans: Vec::new(),
        method_spans: Vec::new(),
        accu_spans: Vec::new(),
        skipped: block.skipped_names.clone(),
        no_accu: Vec::new(),
        rule_block_count: 0,
        loose_terms: HashSet::new(),
        loose_output: false,
    };
    l.declare(block);
    l.sections(block);
    let mut spans = SpanTable {
        block: block.header,
        ..SpanTable::default()
    };
    let mut rule_blocks = Arena::default();
    for rb in &block.rule_blocks {
        let (r, rule_spans, accu_span) = l.rule_block(rb);
        rule_blocks.push(r);
        spans.rule_blocks.push(rb.header);
        spans.rules.push(rule_spans);
        spans.rule_block_accu.push(accu_span);
    }
    let options = l.options(block);
    l.check_block(&rule_blocks, block);
    if l.vars.is_empty() && block.rule_blocks.is_empty() {
        let name = block.name.as_ref().map_or("", |n| n.name.as_str());
        l.warn(
            codes::EMPTY_BLOCK,
            format!("`FUNCTION_BLOCK {name}` is empty: it declares no variables and no rules"),
            block.header,
        )
        .help = Some(
            "declare its inputs and outputs (VAR_INPUT, VAR_OUTPUT) and a RULEBLOCK, or remove it"
                .into(),
        );
    }
    spans.variables = l.var_spans.clone();
    spans.terms = l.term_spans.clone();
    spans.defuzz_accu = l.accu_spans.clone();
    let fb = FunctionBlock {
        name: block
            .name
            .as_ref()
            .map_or_else(String::new, |n| n.name.clone()),
        variables: l.vars,
        terms: l.terms,
        rule_blocks,
        options,
    };
    (fb, spans)
}

/// An operator's FCL name, or its fuzzylite class name (fuzzylite's FclExporter writes the class
/// name of an operator FCL has no name for, e.g. `ACCU : UnboundedSum`; its importer reads both).
fn tnorm(name: &str) -> Option<TNorm> {
    Some(match name.to_ascii_uppercase().as_str() {
        "MIN" | "MINIMUM" => TNorm::Min,
        "PROD" | "ALGEBRAICPRODUCT" => TNorm::Prod,
        "BDIF" | "BOUNDEDDIFFERENCE" => TNorm::BoundedDiff,
        "DMIN" | "DPROD" | "DRASTICPRODUCT" => TNorm::DrasticProd,
        "NIPMIN" | "NMIN" | "NILPOTENTMINIMUM" => TNorm::NilpotentMin,
        "HAMACHER" | "HPROD" | "HAMACHERPRODUCT" => TNorm::HamacherProd,
        "EPROD" | "EINSTEINPRODUCT" => TNorm::EinsteinProd,
        _ => return None,
    })
}

fn snorm(name: &str) -> Option<SNorm> {
    Some(match name.to_ascii_uppercase().as_str() {
        "MAX" | "MAXIMUM" => SNorm::Max,
        "ASUM" | "PROBOR" | "ALGEBRAICSUM" => SNorm::ProbSum,
        "BSUM" | "BOUNDEDSUM" => SNorm::BoundedSum,
        "NSUM" | "NORMALIZEDSUM" => SNorm::NormalizedSum,
        "DMAX" | "DSUM" | "DRASTICSUM" => SNorm::DrasticSum,
        "NIPMAX" | "NMAX" | "NILPOTENTMAXIMUM" => SNorm::NilpotentMax,
        "EINSTEIN" | "ESUM" | "EINSTEINSUM" => SNorm::EinsteinSum,
        "HSUM" | "HAMACHERSUM" => SNorm::HamacherSum,
        "SUM" | "UNBOUNDEDSUM" => SNorm::Sum,
        _ => return None,
    })
}

fn dual_of_t(t: TNorm) -> SNorm {
    match t {
        TNorm::Min => SNorm::Max,
        TNorm::Prod => SNorm::ProbSum,
        TNorm::BoundedDiff => SNorm::BoundedSum,
        TNorm::DrasticProd => SNorm::DrasticSum,
        TNorm::NilpotentMin => SNorm::NilpotentMax,
        TNorm::HamacherProd => SNorm::HamacherSum,
        TNorm::EinsteinProd => SNorm::EinsteinSum,
    }
}

fn dual_of_s(s: SNorm) -> Option<TNorm> {
    Some(match s {
        SNorm::Max => TNorm::Min,
        SNorm::ProbSum => TNorm::Prod,
        SNorm::BoundedSum => TNorm::BoundedDiff,
        SNorm::DrasticSum => TNorm::DrasticProd,
        SNorm::NilpotentMax => TNorm::NilpotentMin,
        SNorm::HamacherSum => TNorm::HamacherProd,
        SNorm::EinsteinSum => TNorm::EinsteinProd,
        SNorm::NormalizedSum | SNorm::Sum => return None,
    })
}

fn method(name: &str) -> Option<DefuzzMethod> {
    Some(match name.to_ascii_uppercase().as_str() {
        "COG" | "CENTROID" => DefuzzMethod::Cog,
        "COGS" | "WEIGHTEDAVERAGE" => DefuzzMethod::Cogs,
        "COGF" => DefuzzMethod::Cogf,
        "COA" | "BISECTOR" => DefuzzMethod::Coa,
        "LM" | "SMALLESTOFMAXIMUM" => DefuzzMethod::Lm,
        "RM" | "LARGESTOFMAXIMUM" => DefuzzMethod::Rm,
        "MM" | "MEANOFMAXIMUM" => DefuzzMethod::Mm,
        "WS" | "COGSS" | "WEIGHTEDSUM" => DefuzzMethod::WeightedSum,
        _ => return None,
    })
}

fn func(name: &str) -> Option<(Func, usize)> {
    Some(match name.to_ascii_lowercase().as_str() {
        "sin" => (Func::Sin, 1),
        "cos" => (Func::Cos, 1),
        "tan" => (Func::Tan, 1),
        "asin" => (Func::Asin, 1),
        "acos" => (Func::Acos, 1),
        "atan" => (Func::Atan, 1),
        "atan2" => (Func::Atan2, 2),
        "sinh" => (Func::Sinh, 1),
        "cosh" => (Func::Cosh, 1),
        "tanh" => (Func::Tanh, 1),
        "exp" => (Func::Exp, 1),
        "log" | "ln" => (Func::Log, 1),
        "log10" => (Func::Log10, 1),
        "sqrt" => (Func::Sqrt, 1),
        "abs" | "fabs" => (Func::Abs, 1),
        "floor" => (Func::Floor, 1),
        "ceil" => (Func::Ceil, 1),
        "round" => (Func::Round, 1),
        "pow" => (Func::Pow, 2),
        "fmod" => (Func::Fmod, 2),
        "min" => (Func::Min, 2),
        "max" => (Func::Max, 2),
        "eq" => (Func::Eq, 2),
        "neq" => (Func::Neq, 2),
        "lt" => (Func::Lt, 2),
        "le" => (Func::Le, 2),
        "gt" => (Func::Gt, 2),
        "ge" => (Func::Ge, 2),
        _ => return None,
    })
}

/// Is this shape a singleton-like (discrete) output term?
fn is_discrete(shape: &Shape) -> bool {
    matches!(
        shape,
        Shape::Singleton { .. }
            | Shape::Singletons { .. }
            | Shape::Constant { .. }
            | Shape::Linear { .. }
    )
}

fn fmt_num(v: f64) -> String {
    format!("{v}")
}

impl Lower<'_> {
    fn err(&mut self, code: &'static str, msg: impl Into<String>, span: Span) -> &mut Diagnostic {
        self.diags.push(Diagnostic::error(code, msg, span));
        self.diags.last_mut().expect("just pushed")
    }

    fn warn(&mut self, code: &'static str, msg: impl Into<String>, span: Span) -> &mut Diagnostic {
        self.diags.push(Diagnostic::warning(code, msg, span));
        self.diags.last_mut().expect("just pushed")
    }

    // ---------- declarations ----------

    fn declare(&mut self, block: &Block) {
        let mut first_span: HashMap<String, Span> = HashMap::new();
        for kind in [VarKind::Input, VarKind::Output] {
            for d in block.vars.iter().filter(|d| d.kind == kind) {
                let k = key(&d.name.name);
                if let Some(&prev) = first_span.get(&k) {
                    let d2 = Diagnostic::error(
                        codes::DUPLICATE_VAR,
                        format!("variable `{}` is declared twice", d.name.name),
                        d.name.span,
                    )
                    .with_label("declared again here")
                    .with_secondary(prev, "first declared here");
                    self.diags.push(d2);
                    continue;
                }
                first_span.insert(k.clone(), d.name.span);
                let range = d.range.and_then(|r| self.range(r, kind == VarKind::Output));
                let h = self.vars.push(Variable {
                    name: d.name.name.clone(),
                    kind,
                    range,
                    terms: Vec::new(),
                    enabled: true,
                    defuzz: (kind == VarKind::Output).then_some(Defuzz {
                        method: None,
                        default: DefaultValue::Missing,
                        accu: None,
                        lock_previous: false,
                        lock_range: false,
                        resolution: None,
                    }),
                    lock_range: false,
                });
                self.var_spans.push(d.name.span);
                self.var_by_name.insert(k, h);
                self.term_by_name.push(HashMap::new());
                self.assigned.push(false);
                self.range_spans.push(d.range.map(|r| r.span));
                self.section_spans.push(None);
                self.method_spans.push(None);
                self.accu_spans.push(None);
            }
        }
    }

    /// A degenerate `(v .. v)` is kept for outputs (fuzzylite writes `(0 .. 0)` for
    /// Takagi-Sugeno outputs); [`Self::check_method`] rejects it for integral methods.
    fn range(&mut self, r: RangeLit, output: bool) -> Option<Range> {
        let (min, max) = (r.min.value, r.max.value);
        let degenerate_ok = output && min == max;
        if min.is_nan() || max.is_nan() || (min >= max && !degenerate_ok) {
            self.err(
                codes::BAD_RANGE,
                format!(
                    "`RANGE` must have min < max, found ({} .. {})",
                    fmt_num(min),
                    fmt_num(max)
                ),
                r.span,
            )
            .labels[0]
                .message = "empty or reversed range".into();
            return None;
        }
        // Every sampler (integral defuzzifiers, `eval --grid`, `plot`) steps by a fraction of
        // the width, and COG sums up to 10^7 samples x·μ: within ±MAX_RANGE_MAGNITUDE neither
        // the width nor those sums overflow. An infinite end is fuzzylite's unbounded variable
        // (`-inf .. inf`), which nothing samples.
        let sampled_end_ok = |x: f64| x.is_infinite() || x.abs() <= MAX_RANGE_MAGNITUDE;
        if !(sampled_end_ok(min) && sampled_end_ok(max)) {
            let d = self.err(
                codes::TOO_WIDE,
                format!(
                    "`RANGE` reaches beyond ±{MAX_RANGE_MAGNITUDE:e}: its width and the sums \
                     over its samples would overflow an f64"
                ),
                r.span,
            );
            d.help = Some(format!(
                "keep both ends within ±{MAX_RANGE_MAGNITUDE:e}; scale the variable"
            ));
            d.labels[0].message = "too wide for f64 sampling".into();
            return None;
        }
        Some(Range { min, max })
    }

    fn lookup_var(&self, name: &str) -> Option<Handle<Variable>> {
        self.var_by_name.get(&key(name)).copied()
    }

    fn undefined_var(&mut self, id: &Ident) {
        if self.skipped.contains(&key(&id.name)) {
            return;
        }
        let d = Diagnostic::error(
            codes::UNDEFINED_VAR,
            format!("undefined variable `{}`", id.name),
            id.span,
        )
        .with_label("not declared in VAR_INPUT or VAR_OUTPUT")
        .with_help(format!(
            "declare it: `VAR_INPUT {} : REAL; END_VAR`",
            id.name
        ));
        self.diags.push(d);
    }

    // ---------- FUZZIFY / DEFUZZIFY ----------

    fn sections(&mut self, block: &Block) {
        let mut seen: HashMap<usize, Span> = HashMap::new();
        for sec in &block.sections {
            let Some(var) = self.lookup_var(&sec.var.name) else {
                if !sec.var.name.is_empty() {
                    self.undefined_var(&sec.var);
                }
                continue;
            };
            let kind = self.vars[var].kind;
            match (sec.kind, kind) {
                (SectionKind::Fuzzify, VarKind::Output)
                | (SectionKind::Defuzzify, VarKind::Input) => {
                    let (what, should) = if kind == VarKind::Output {
                        ("an output", "DEFUZZIFY")
                    } else {
                        ("an input", "FUZZIFY")
                    };
                    let d = Diagnostic::error(
                        codes::WRONG_KIND,
                        format!("`{}` is {what} variable", sec.var.name),
                        sec.var.span,
                    )
                    .with_help(format!("use `{should} {}`", sec.var.name))
                    .with_secondary(self.var_spans[var.index()], "declared here");
                    self.diags.push(d);
                    continue;
                }
                _ => {}
            }
            if let Some(&prev) = seen.get(&var.index()) {
                let d = Diagnostic::error(
                    codes::DUPLICATE_SETTING,
                    format!("second section for variable `{}`", sec.var.name),
                    sec.header,
                )
                .with_secondary(prev, "first section here")
                .with_help("put all of a variable's terms in one section");
                self.diags.push(d);
                continue;
            }
            seen.insert(var.index(), sec.header);
            self.section_spans[var.index()] = Some(sec.header);
            self.section(sec, var);
        }
    }

    fn section(&mut self, sec: &Section, var: Handle<Variable>) {
        let is_out = sec.kind == SectionKind::Defuzzify;
        let mut set: HashMap<&'static str, Span> = HashMap::new();
        for st in &sec.stmts {
            let what: &'static str = match &st.kind {
                StmtKind::Term(_) => "",
                StmtKind::Range(_) => "RANGE",
                StmtKind::Method(_) => "METHOD",
                StmtKind::Default { .. } => "DEFAULT",
                StmtKind::Accu(_) => "ACCU",
                StmtKind::Lock(_) => "LOCK",
                StmtKind::Enabled(_) => "ENABLED",
                StmtKind::Op(OpKind::And) => "AND",
                StmtKind::Op(OpKind::Or) => "OR",
                StmtKind::Op(OpKind::Act) => "ACT",
                StmtKind::Op(OpKind::Accu) => "ACCU",
            };
            if !what.is_empty() && !matches!(st.kind, StmtKind::Op(_)) {
                if let Some(&prev) = set.get(what) {
                    let d = Diagnostic::error(
                        codes::DUPLICATE_SETTING,
                        format!("`{what}` is given twice"),
                        st.span,
                    )
                    .with_secondary(prev, "first given here");
                    self.diags.push(d);
                    continue;
                }
                set.insert(what, st.span);
            }
            let misplaced = match &st.kind {
                StmtKind::Op(_) => Some("`AND`, `OR` and `ACT` belong in a RULEBLOCK"),
                StmtKind::Method(_)
                | StmtKind::Default { .. }
                | StmtKind::Accu(_)
                | StmtKind::Lock(_)
                    if !is_out =>
                {
                    Some("this setting belongs in DEFUZZIFY")
                }
                _ => None,
            };
            if let Some(m) = misplaced {
                self.err(
                    codes::MISPLACED,
                    format!("`{what}` is not allowed here"),
                    st.span,
                )
                .help = Some(m.to_string());
                continue;
            }
            match &st.kind {
                StmtKind::Term(t) => self.term(t, var, st.span),
                StmtKind::Range(r) => {
                    let r2 = self.range(*r, is_out);
                    if let Some(r2) = r2 {
                        self.vars.get_mut(var).range = Some(r2);
                        self.range_spans[var.index()] = Some(r.span);
                    }
                }
                StmtKind::Method(m) => {
                    self.method_spans[var.index()] = Some(st.span);
                    let Some(m) = m else { continue };
                    match method(&m.name) {
                        Some(mm) => self.defuzz(var).method = Some(mm),
                        None => {
                            let d = Diagnostic::error(
                                codes::UNKNOWN_METHOD,
                                format!("unknown defuzzification method `{}`", m.name),
                                m.span,
                            )
                            .with_help("use one of COG, COGS, COGF, COA, LM, RM, MM");
                            self.diags.push(d);
                        }
                    }
                }
                StmtKind::Default {
                    value,
                    or,
                    plain_eq,
                } => {
                    if *plain_eq {
                        self.warn(
                            codes::DEFAULT_PLAIN_EQ,
                            "`DEFAULT = v` is not FCL; read as `DEFAULT := v;`",
                            st.span,
                        )
                        .help = Some("write `DEFAULT := value;` (read as if it were)".into());
                    }
                    let v = match value {
                        ValueAst::Num(n) => Some(DefaultValue::Value(n.value)),
                        ValueAst::Ident(i) if i.name.eq_ignore_ascii_case("NC") => {
                            Some(DefaultValue::Nc)
                        }
                        ValueAst::Ident(i) => {
                            self.err(
                                codes::BAD_SETTING,
                                format!("`DEFAULT` must be a number or `NC`, found `{}`", i.name),
                                i.span,
                            );
                            None
                        }
                    };
                    if let Some(v) = v {
                        self.defuzz(var).default = v;
                    }
                    if let Some(or) = or {
                        if or.name.eq_ignore_ascii_case("NC") {
                            self.defuzz(var).lock_previous = true;
                        } else {
                            self.err(
                                codes::BAD_SETTING,
                                format!("expected `NC` after `|`, found `{}`", or.name),
                                or.span,
                            );
                        }
                    }
                }
                StmtKind::Accu(a) => match snorm(&a.name) {
                    Some(s) => {
                        self.defuzz(var).accu = Some(s);
                        self.accu_spans[var.index()] = Some(st.span);
                    }
                    None => self.unknown_operator("ACCU", a),
                },
                StmtKind::Lock(items) => {
                    for i in items {
                        match i.name.to_ascii_uppercase().as_str() {
                            "PREVIOUS" => self.defuzz(var).lock_previous = true,
                            "RANGE" => self.defuzz(var).lock_range = true,
                            "NONE" => {}
                            _ => {
                                self.err(
                                    codes::BAD_SETTING,
                                    format!("unknown `LOCK` value `{}`", i.name),
                                    i.span,
                                )
                                .help = Some("use `PREVIOUS`, `RANGE` or both".into());
                            }
                        }
                    }
                }
                StmtKind::Enabled(e) => {
                    if let Some(b) = self.boolean(e) {
                        self.vars.get_mut(var).enabled = b;
                    }
                }
                StmtKind::Op(_) => {}
            }
        }
    }

    fn boolean(&mut self, e: &Ident) -> Option<bool> {
        match e.name.to_ascii_uppercase().as_str() {
            "TRUE" => Some(true),
            "FALSE" => Some(false),
            _ => {
                self.err(
                    codes::BAD_SETTING,
                    format!("`ENABLED` must be TRUE or FALSE, found `{}`", e.name),
                    e.span,
                );
                None
            }
        }
    }

    fn defuzz(&mut self, var: Handle<Variable>) -> &mut Defuzz {
        self.vars.get_mut(var).defuzz.get_or_insert(Defuzz {
            method: None,
            default: DefaultValue::Missing,
            accu: None,
            lock_previous: false,
            lock_range: false,
            resolution: None,
        })
    }

    fn unknown_operator(&mut self, what: &str, id: &Ident) {
        let known = match what {
            "AND" | "ACT" => "MIN, PROD, BDIF, DMIN, NIPMIN, HAMACHER, EPROD",
            _ => {
                "MAX, ASUM, BSUM, NSUM, DMAX, NIPMAX, EINSTEIN, HSUM, PROBOR, SUM (ACCU also NONE)"
            }
        };
        let d = Diagnostic::error(
            codes::UNKNOWN_OPERATOR,
            format!("unknown `{what}` operator `{}`", id.name),
            id.span,
        )
        .with_help(format!("use one of {known}"));
        self.diags.push(d);
    }

    // ---------- terms and shapes ----------

    fn term(&mut self, t: &TermDef, var: Handle<Variable>, span: Span) {
        let k = key(&t.name.name);
        if let Some(&prev) = self.term_by_name[var.index()].get(&k) {
            let d = Diagnostic::error(
                codes::DUPLICATE_TERM,
                format!(
                    "term `{}` is defined twice for variable `{}`",
                    t.name.name, self.vars[var].name
                ),
                t.name.span,
            )
            .with_label("defined again here")
            .with_secondary(self.term_spans[prev.index()], "first defined here")
            .with_help("give every term of a variable its own name");
            self.diags.push(d);
            return;
        }
        let Some((shape, height)) = self.shape(&t.shape, var, span) else {
            return;
        };
        let h = self.terms.push(Term {
            name: t.name.name.clone(),
            variable: var,
            shape,
            height,
        });
        self.term_spans.push(span);
        self.term_used.push(false);
        self.term_by_name[var.index()].insert(k, h);
        self.vars.get_mut(var).terms.push(h);
    }

    fn value(&mut self, v: &ValueAst) -> Option<Value> {
        match v {
            ValueAst::Num(n) => {
                if n.value.is_nan() {
                    self.err(codes::NAN_PARAM, "a shape parameter cannot be NaN", n.span);
                    return None;
                }
                Some(Value::Const(n.value))
            }
            ValueAst::Ident(i) => match self.lookup_var(&i.name) {
                Some(h) => Some(Value::Var(h)),
                None => {
                    self.undefined_var(i);
                    None
                }
            },
        }
    }

    fn number(&mut self, v: &ArgAst, shape: &str) -> Option<f64> {
        match v {
            ArgAst::Value(ValueAst::Num(n)) if !n.value.is_nan() => Some(n.value),
            ArgAst::Value(ValueAst::Num(n)) => {
                self.err(codes::NAN_PARAM, "a shape parameter cannot be NaN", n.span);
                None
            }
            other => {
                self.err(
                    codes::SHAPE_ARITY,
                    format!("the parameters of `{shape}` must be numbers"),
                    other.span(),
                );
                None
            }
        }
    }

    fn shape(&mut self, s: &ShapeAst, var: Handle<Variable>, span: Span) -> Option<(Shape, f64)> {
        match s {
            ShapeAst::Number(n) => {
                if n.value.is_nan() {
                    self.err(codes::NAN_PARAM, "a singleton cannot be NaN", n.span);
                    return None;
                }
                if self.dialect == Dialect::Fuzzylite {
                    Some((Shape::Constant { value: n.value }, 1.0))
                } else {
                    Some((Shape::Singleton { x: c(n.value) }, 1.0))
                }
            }
            ShapeAst::Points(pts) => {
                let mut out = Vec::with_capacity(pts.len());
                let mut ok = true;
                for (x, y) in pts {
                    match (self.value(x), self.value(y)) {
                        (Some(xv), Some(yv)) => out.push((xv, yv)),
                        _ => ok = false,
                    }
                }
                if !ok {
                    return None;
                }
                self.check_points(pts, &out);
                // fuzzylite's FCL importer makes points a `Discrete` term (numpy's `interp`:
                // at a vertical edge, the later point's degree).
                let constants: Option<Vec<(f64, f64)>> = out
                    .iter()
                    .map(|(x, y)| Some((x.as_const()?, y.as_const()?)))
                    .collect();
                match constants {
                    Some(points) if self.dialect == Dialect::Fuzzylite => {
                        Some((Shape::Discrete { points }, 1.0))
                    }
                    _ => Some((Shape::Points { points: out }, 1.0)),
                }
            }
            ShapeAst::Function { expr } => {
                let e = self.expr(expr, var)?;
                Some((Shape::Function { expr: e }, 1.0))
            }
            ShapeAst::Call { name, args } => self.call_shape(name, args, var, span),
        }
    }

    /// E0208 for a shape whose first and last breakpoints are farther apart than an f64 holds:
    /// its slopes and the samples between them would be NaN.
    fn too_wide(&mut self, what: &str, span: Span) {
        let d = self.err(
            codes::TOO_WIDE,
            format!(
                "the points of {what} are farther apart than an f64 can hold: last - first \
                 overflows to infinity"
            ),
            span,
        );
        d.help = Some("the distance between the first and last point must be below 1.7e308".into());
        d.labels[0].message = "last - first is infinite".into();
    }

    fn check_points(&mut self, pts: &[(ValueAst, ValueAst)], vals: &[(Value, Value)]) {
        let xs = || vals.iter().filter_map(|(x, _)| x.as_const());
        if let (Some(first), Some(last)) = (xs().next(), xs().next_back())
            && overflows(first, last)
            && let (Some((a, _)), Some((b, _))) = (pts.first(), pts.last())
        {
            self.too_wide("the term", a.span().to(b.span()));
        }
        let mut prev_x: Option<f64> = None;
        for ((xa, ya), (x, y)) in pts.iter().zip(vals) {
            if let Some(y) = y.as_const()
                && !(0.0..=1.0).contains(&y)
            {
                self.err(
                    codes::DEGREE_RANGE,
                    format!("membership degree {} is outside [0, 1]", fmt_num(y)),
                    ya.span(),
                )
                .labels[0]
                    .message = "must be between 0 and 1".into();
            }
            if let Some(x) = x.as_const() {
                if let Some(p) = prev_x
                    && x < p
                {
                    self.err(
                        codes::POINTS_UNSORTED,
                        format!(
                            "points are not sorted by x: {} comes after {}",
                            fmt_num(x),
                            fmt_num(p)
                        ),
                        xa.span(),
                    )
                    .help = Some("list the points from left to right".into());
                }
                prev_x = Some(x);
            }
        }
    }

    fn call_shape(
        &mut self,
        name: &Ident,
        args: &[ArgAst],
        var: Handle<Variable>,
        span: Span,
    ) -> Option<(Shape, f64)> {
        let n = name.name.as_str();
        let fl = FUZZYLITE_SHAPES.contains(&n);
        let jfl = JFL_SHAPES.iter().any(|k| k.eq_ignore_ascii_case(n));
        // `COSINE` (jFuzzyLogic) and `Cosine` (fuzzylite) differ: the exact spelling decides,
        // and in the fuzzylite dialect class names win.
        let use_fl =
            fl && (self.dialect == Dialect::Fuzzylite || !jfl || n != n.to_ascii_uppercase());
        if use_fl {
            return self.fuzzylite_shape(name, args);
        }
        if jfl {
            return self.jfl_shape(name, args);
        }
        if args.is_empty()
            && let Some(h) = self.lookup_var(n)
        {
            return Some((Shape::Singleton { x: Value::Var(h) }, 1.0));
        }
        let _ = (var, span);
        let d = Diagnostic::error(codes::UNKNOWN_SHAPE, format!("unknown membership function `{n}`"), name.span)
            .with_help(
                "use points `(x, y) …`, a number, a jFuzzyLogic shape (TRIAN TRAPE GAUSS GAUSS2 GBELL SIGM DSIGM COSINE SINGLETONS FUNCTION) or a fuzzylite class name",
            );
        self.diags.push(d);
        None
    }

    fn arity(&mut self, name: &Ident, args: &[ArgAst], want: usize, params: &str) -> bool {
        if args.len() == want {
            return true;
        }
        let span = args.iter().fold(name.span, |s, a| s.to(a.span()));
        self.err(
            codes::SHAPE_ARITY,
            format!(
                "`{}` takes {want} parameters ({params}), found {}",
                name.name,
                args.len()
            ),
            span,
        );
        false
    }

    /// The `want` parameters of shape `name`, or `None` once the wrong count or a bad value
    /// is reported.
    fn exact_values(
        &mut self,
        name: &Ident,
        args: &[ArgAst],
        want: usize,
        params: &str,
    ) -> Option<Vec<Value>> {
        if !self.arity(name, args, want, params) {
            return None;
        }
        self.values(args)
    }

    fn values(&mut self, args: &[ArgAst]) -> Option<Vec<Value>> {
        let mut out = Vec::with_capacity(args.len());
        let mut ok = true;
        for a in args {
            match a {
                ArgAst::Value(v) => match self.value(v) {
                    Some(v) => out.push(v),
                    None => ok = false,
                },
                ArgAst::Point(_, _, s) => {
                    self.err(codes::SHAPE_ARITY, "a point is not allowed here", *s);
                    ok = false;
                }
            }
        }
        ok.then_some(out)
    }

    fn numbers(&mut self, args: &[ArgAst], shape: &str) -> Option<Vec<f64>> {
        let mut out = Vec::with_capacity(args.len());
        let mut ok = true;
        for a in args {
            match self.number(a, shape) {
                Some(v) => out.push(v),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    fn order(&mut self, name: &Ident, args: &[ArgAst], vals: &[Value], rule: &str) {
        let consts: Option<Vec<f64>> = vals.iter().map(|v| v.as_const()).collect();
        let Some(cs) = consts else { return };
        let span = || args.iter().fold(name.span, |s, a| s.to(a.span()));
        if let (Some(first), Some(last)) = (cs.first(), cs.last())
            && overflows(*first, *last)
        {
            let span = span();
            self.too_wide(&format!("`{}`", name.name), span);
        }
        if cs.windows(2).any(|w| w[0] > w[1]) {
            let span = span();
            let shown: Vec<String> = cs.iter().map(|v| fmt_num(*v)).collect();
            self.err(
                codes::SHAPE_ORDER,
                format!(
                    "`{}` parameters out of order: {rule} required, found {}",
                    name.name,
                    shown.join(" ")
                ),
                span,
            );
        }
    }

    fn positive(&mut self, v: Value, arg: &ArgAst, what: &str) {
        if let Some(x) = v.as_const()
            && x <= 0.0
        {
            self.err(
                codes::NOT_POSITIVE,
                format!("{what} must be positive, found {}", fmt_num(x)),
                arg.span(),
            );
        }
    }

    fn jfl_shape(&mut self, name: &Ident, args: &[ArgAst]) -> Option<(Shape, f64)> {
        let kw = name.name.to_ascii_uppercase();
        let shape = match kw.as_str() {
            "TRIAN" => {
                let v = self.exact_values(name, args, 3, "a b c")?;
                self.order(name, args, &v, "a ≤ b ≤ c");
                Shape::Triangle {
                    a: v[0],
                    b: v[1],
                    c: v[2],
                }
            }
            "TRAPE" => {
                let v = self.exact_values(name, args, 4, "a b c d")?;
                self.order(name, args, &v, "a ≤ b ≤ c ≤ d");
                Shape::Trapezoid {
                    a: v[0],
                    b: v[1],
                    c: v[2],
                    d: v[3],
                }
            }
            "GAUSS" => {
                let v = self.exact_values(name, args, 2, "mean sigma")?;
                self.positive(v[1], &args[1], "σ");
                Shape::Gaussian {
                    mean: v[0],
                    sigma: v[1],
                }
            }
            "GAUSS2" => {
                if !self.arity(name, args, 4, "mean1 sigma1 mean2 sigma2") {
                    return None;
                }
                let v = self.numbers(args, &name.name)?;
                self.positive(c(v[1]), &args[1], "σ1");
                self.positive(c(v[3]), &args[3], "σ2");
                Shape::GaussianProduct {
                    mean1: v[0],
                    sigma1: v[1],
                    mean2: v[2],
                    sigma2: v[3],
                }
            }
            "GBELL" => {
                let v = self.exact_values(name, args, 3, "a b m")?;
                self.positive(v[0], &args[0], "the width `a` of `GBELL`");
                Shape::Bell {
                    center: v[2],
                    width: v[0],
                    slope: v[1],
                }
            }
            "SIGM" => {
                let v = self.exact_values(name, args, 2, "gain center")?;
                Shape::Sigmoid {
                    inflection: v[1],
                    slope: v[0],
                }
            }
            "DSIGM" => {
                if !self.arity(name, args, 4, "gain1 center1 gain2 center2") {
                    return None;
                }
                let v = self.numbers(args, &name.name)?;
                Shape::SigmoidDifferenceJ {
                    slope1: v[0],
                    inflection1: v[1],
                    slope2: v[2],
                    inflection2: v[3],
                }
            }
            "COSINE" => {
                let v = self.exact_values(name, args, 2, "half_width center")?;
                let Some(w) = v[0].as_const() else {
                    self.err(
                        codes::SHAPE_ARITY,
                        "the half width of `COSINE` must be a number",
                        args[0].span(),
                    );
                    return None;
                };
                self.positive(v[0], &args[0], "the half width of `COSINE`");
                Shape::Cosine {
                    center: v[1],
                    width: c(2.0 * w),
                }
            }
            "SINGLETONS" => {
                let mut pts = Vec::with_capacity(args.len());
                for a in args {
                    match a {
                        ArgAst::Point(x, y, _) => {
                            let xs = self.number(&ArgAst::Value(x.clone()), "SINGLETONS");
                            let ys = self.number(&ArgAst::Value(y.clone()), "SINGLETONS");
                            let (Some(x2), Some(y2)) = (xs, ys) else {
                                return None;
                            };
                            if !(0.0..=1.0).contains(&y2) {
                                self.err(
                                    codes::DEGREE_RANGE,
                                    format!("membership degree {} is outside [0, 1]", fmt_num(y2)),
                                    y.span(),
                                );
                            }
                            pts.push((x2, y2));
                        }
                        ArgAst::Value(v) => {
                            self.err(
                                codes::SHAPE_ARITY,
                                "`SINGLETONS` takes points `(x, μ)`",
                                v.span(),
                            );
                            return None;
                        }
                    }
                }
                if pts.is_empty() {
                    self.err(
                        codes::SHAPE_ARITY,
                        "`SINGLETONS` needs at least one point",
                        name.span,
                    );
                    return None;
                }
                Shape::Singletons { points: pts }
            }
            _ => {
                // FUNCTION is parsed as a formula; reaching here means `FUNCTION` had no formula.
                self.err(
                    codes::SHAPE_ARITY,
                    format!("`{}` needs a formula", name.name),
                    name.span,
                );
                return None;
            }
        };
        Some((shape, 1.0))
    }

    fn fuzzylite_shape(&mut self, name: &Ident, args: &[ArgAst]) -> Option<(Shape, f64)> {
        let n = name.name.as_str();
        let fixed: Option<(usize, &str)> = match n {
            "Triangle" => Some((3, "a b c")),
            "Trapezoid" | "PiShape" | "SigmoidDifference" | "SigmoidProduct"
            | "GaussianProduct" => Some((
                4,
                match n {
                    "Trapezoid" => "a b c d",
                    "PiShape" => "bottomLeft topLeft topRight bottomRight",
                    "GaussianProduct" => "meanA standardDeviationA meanB standardDeviationB",
                    _ => "left rising falling right",
                },
            )),
            "Bell" => Some((3, "center width slope")),
            "Rectangle" | "Ramp" | "SShape" | "ZShape" | "Arc" | "SemiEllipse" => {
                Some((2, "start end"))
            }
            "Cosine" | "Spike" => Some((2, "center width")),
            "Gaussian" => Some((2, "mean standardDeviation")),
            "Binary" => Some((2, "start direction")),
            "Concave" => Some((2, "inflection end")),
            "Sigmoid" => Some((2, "inflection slope")),
            "Constant" => Some((1, "value")),
            _ => None,
        };
        if let Some((want, params)) = fixed {
            let with_height = n != "Constant" && args.len() == want + 1;
            if !with_height && args.len() != want {
                self.arity(name, args, want, &format!("{params}, optional height"));
                return None;
            }
            let (main, height) = args.split_at(want);
            let height = match height.first() {
                Some(h) => self.number(h, n)?,
                None => 1.0,
            };
            let v = self.numbers(main, n)?;
            let cv: Vec<Value> = v.iter().map(|x| c(*x)).collect();
            let shape = match n {
                "Triangle" => {
                    self.order(name, main, &cv, "a ≤ b ≤ c");
                    Shape::Triangle {
                        a: cv[0],
                        b: cv[1],
                        c: cv[2],
                    }
                }
                "Trapezoid" => {
                    self.order(name, main, &cv, "a ≤ b ≤ c ≤ d");
                    Shape::Trapezoid {
                        a: cv[0],
                        b: cv[1],
                        c: cv[2],
                        d: cv[3],
                    }
                }
                "PiShape" => {
                    self.order(name, &main[..2], &cv[..2], "bottomLeft ≤ topLeft");
                    self.order(name, &main[2..], &cv[2..], "topRight ≤ bottomRight");
                    Shape::PiShape {
                        bottom_left: v[0],
                        top_left: v[1],
                        top_right: v[2],
                        bottom_right: v[3],
                    }
                }
                "SigmoidDifference" => Shape::SigmoidDifference {
                    left: v[0],
                    rising: v[1],
                    falling: v[2],
                    right: v[3],
                },
                "SigmoidProduct" => Shape::SigmoidProduct {
                    left: v[0],
                    rising: v[1],
                    falling: v[2],
                    right: v[3],
                },
                "GaussianProduct" => {
                    self.positive(cv[1], &main[1], "standardDeviationA");
                    self.positive(cv[3], &main[3], "standardDeviationB");
                    Shape::GaussianProduct {
                        mean1: v[0],
                        sigma1: v[1],
                        mean2: v[2],
                        sigma2: v[3],
                    }
                }
                "Bell" => {
                    self.positive(cv[1], &main[1], "the width");
                    Shape::Bell {
                        center: cv[0],
                        width: cv[1],
                        slope: cv[2],
                    }
                }
                "Rectangle" => {
                    self.order(name, main, &cv, "start ≤ end");
                    Shape::Rectangle {
                        start: v[0],
                        end: v[1],
                    }
                }
                "Ramp" => Shape::Ramp {
                    start: v[0],
                    end: v[1],
                },
                "SShape" => {
                    self.order(name, main, &cv, "start ≤ end");
                    Shape::SShape {
                        start: v[0],
                        end: v[1],
                    }
                }
                "ZShape" => {
                    self.order(name, main, &cv, "start ≤ end");
                    Shape::ZShape {
                        start: v[0],
                        end: v[1],
                    }
                }
                "Arc" => Shape::Arc {
                    start: v[0],
                    end: v[1],
                },
                "SemiEllipse" => {
                    self.order(name, main, &cv, "start ≤ end");
                    Shape::SemiEllipse {
                        start: v[0],
                        end: v[1],
                    }
                }
                "Cosine" => {
                    self.positive(cv[1], &main[1], "the width");
                    Shape::Cosine {
                        center: cv[0],
                        width: cv[1],
                    }
                }
                "Spike" => {
                    self.positive(cv[1], &main[1], "the width");
                    Shape::Spike {
                        center: v[0],
                        width: v[1],
                    }
                }
                "Gaussian" => {
                    self.positive(cv[1], &main[1], "the standard deviation");
                    Shape::Gaussian {
                        mean: cv[0],
                        sigma: cv[1],
                    }
                }
                "Binary" => Shape::Binary {
                    start: v[0],
                    direction: v[1],
                },
                "Concave" => Shape::Concave {
                    inflection: v[0],
                    end: v[1],
                },
                "Sigmoid" => Shape::Sigmoid {
                    inflection: cv[0],
                    slope: cv[1],
                },
                _ => Shape::Constant { value: v[0] },
            };
            return Some((shape, height));
        }
        match n {
            "Discrete" => {
                let v = self.numbers(args, n)?;
                if v.len() < 2 {
                    self.err(
                        codes::SHAPE_ARITY,
                        "`Discrete` needs pairs `x y …`",
                        name.span,
                    );
                    return None;
                }
                let height = if v.len() % 2 == 1 {
                    v[v.len() - 1]
                } else {
                    1.0
                };
                let pairs: Vec<(f64, f64)> = v.chunks_exact(2).map(|p| (p[0], p[1])).collect();
                for (i, w) in pairs.windows(2).enumerate() {
                    if w[1].0 < w[0].0 {
                        self.err(
                            codes::POINTS_UNSORTED,
                            format!(
                                "`Discrete` pairs are not sorted by x: {} comes after {}",
                                fmt_num(w[1].0),
                                fmt_num(w[0].0)
                            ),
                            args[2 * (i + 1)].span(),
                        );
                    }
                }
                for (i, p) in pairs.iter().enumerate() {
                    if !(0.0..=1.0).contains(&p.1) {
                        self.err(
                            codes::DEGREE_RANGE,
                            format!("membership degree {} is outside [0, 1]", fmt_num(p.1)),
                            args[2 * i + 1].span(),
                        );
                    }
                }
                Some((Shape::Discrete { points: pairs }, height))
            }
            "Linear" => {
                let v = self.numbers(args, n)?;
                let inputs = self
                    .vars
                    .iter()
                    .filter(|(_, v)| v.kind == VarKind::Input)
                    .count();
                let (coefficients, constant) = if v.len() == inputs + 1 {
                    (v[..inputs].to_vec(), v[inputs])
                } else if v.len() == inputs {
                    (v.clone(), 0.0)
                } else {
                    let span = args.iter().fold(name.span, |s, a| s.to(a.span()));
                    self.err(
                        codes::SHAPE_ARITY,
                        format!(
                            "`Linear` takes one coefficient per input ({inputs}) and an optional constant, found {} numbers",
                            v.len()
                        ),
                        span,
                    );
                    return None;
                };
                Some((
                    Shape::Linear {
                        coefficients,
                        constant,
                    },
                    1.0,
                ))
            }
            _ => {
                self.err(
                    codes::SHAPE_ARITY,
                    format!("`{n}` needs a formula"),
                    name.span,
                );
                None
            }
        }
    }

    fn expr(&mut self, e: &ExprAst, own: Handle<Variable>) -> Option<Expr> {
        Some(match e {
            ExprAst::Num(v) => Expr::Num { value: *v },
            ExprAst::Ident(i) => match self.lookup_var(&i.name) {
                Some(var) => Expr::Var { var },
                None if i.name == "x" => Expr::Var { var: own },
                None if i.name.eq_ignore_ascii_case("pi") => Expr::Num {
                    value: std::f64::consts::PI,
                },
                None if i.name == "e" => Expr::Num {
                    value: std::f64::consts::E,
                },
                None => {
                    self.undefined_var(i);
                    return None;
                }
            },
            ExprAst::Neg(a) => Expr::Neg {
                arg: Box::new(self.expr(a, own)?),
            },
            ExprAst::Bin(op, a, b) => {
                let lhs = self.expr(a, own);
                let rhs = self.expr(b, own);
                Expr::Binary {
                    op: match op {
                        BinOpAst::Add => BinOp::Add,
                        BinOpAst::Sub => BinOp::Sub,
                        BinOpAst::Mul => BinOp::Mul,
                        BinOpAst::Div => BinOp::Div,
                        BinOpAst::Rem => BinOp::Rem,
                        BinOpAst::Pow => BinOp::Pow,
                    },
                    lhs: Box::new(lhs?),
                    rhs: Box::new(rhs?),
                }
            }
            ExprAst::Call(name, args) => {
                let Some((f, n)) = func(&name.name) else {
                    let d = Diagnostic::error(
                        codes::UNKNOWN_SHAPE,
                        format!("unknown function `{}`", name.name),
                        name.span,
                    )
                    .with_help("known: sin cos tan asin acos atan atan2 sinh cosh tanh exp log log10 sqrt abs fabs floor ceil round pow fmod min max eq neq lt le gt ge");
                    self.diags.push(d);
                    return None;
                };
                if args.len() != n {
                    self.err(
                        codes::SHAPE_ARITY,
                        format!(
                            "`{}` takes {n} argument(s), found {}",
                            name.name,
                            args.len()
                        ),
                        name.span,
                    );
                    return None;
                }
                let mut out = Vec::with_capacity(n);
                for a in args {
                    out.push(self.expr(a, own)?);
                }
                Expr::Call { func: f, args: out }
            }
        })
    }

    // ---------- rule blocks ----------

    /// Lowers a rule block: the block, each rule's span, and the span of its `ACCU` setting.
    fn rule_block(&mut self, rb: &RuleBlockAst) -> (RuleBlock, Vec<Span>, Option<Span>) {
        if rb.name.is_none() && self.dialect != Dialect::Fuzzylite {
            self.warn(
                codes::UNNAMED_RULEBLOCK,
                "`RULEBLOCK` has no name",
                rb.header,
            )
            .help = Some("name it: `RULEBLOCK rules`".into());
        }
        let mut out = RuleBlock {
            name: rb.name.as_ref().map(|n| n.name.clone()),
            and: None,
            or: None,
            act: None,
            accu: None,
            enabled: true,
            activation: Activation::General,
            rules: Vec::new(),
        };
        let mut set: HashMap<&'static str, Span> = HashMap::new();
        let mut spans = Vec::new();
        let mut numbers: HashMap<u32, Span> = HashMap::new();
        let mut explicit_no_accu = false;
        for item in &rb.items {
            match item {
                RbItem::Op { kind, name, span } => {
                    let what = match kind {
                        OpKind::And => "AND",
                        OpKind::Or => "OR",
                        OpKind::Act => "ACT",
                        OpKind::Accu => "ACCU",
                    };
                    if let Some(&prev) = set.get(what) {
                        let d = Diagnostic::error(
                            codes::DUPLICATE_SETTING,
                            format!("`{what}` is given twice"),
                            *span,
                        )
                        .with_secondary(prev, "first given here");
                        self.diags.push(d);
                        continue;
                    }
                    set.insert(what, *span);
                    match kind {
                        OpKind::And | OpKind::Act => match tnorm(&name.name) {
                            Some(t) if *kind == OpKind::And => out.and = Some(t),
                            Some(t) => out.act = Some(t),
                            None => self.unknown_operator(what, name),
                        },
                        OpKind::Accu if name.name.eq_ignore_ascii_case("NONE") => {
                            // Written by `fuzzyc fmt` for "no ACCU given" (the profile decides).
                            explicit_no_accu = true;
                        }
                        OpKind::Or | OpKind::Accu => match snorm(&name.name) {
                            Some(s) if *kind == OpKind::Or => out.or = Some(s),
                            Some(s) => out.accu = Some(s),
                            None => self.unknown_operator(what, name),
                        },
                    }
                }
                RbItem::Enabled { value, .. } => {
                    if let Some(b) = self.boolean(value) {
                        out.enabled = b;
                    }
                }
                RbItem::Rule(r) => {
                    if let Some((num, nspan)) = &r.number {
                        match num.parse::<u32>() {
                            Ok(n) => {
                                if let Some(&prev) = numbers.get(&n) {
                                    // jFuzzyLogic itself accepts repeated numbers (qualify.fcl).
                                    let (code, sev, help) = if self.dialect == Dialect::Jfuzzylogic
                                    {
                                        (
                                            codes::DUPLICATE_RULE_ACCEPTED,
                                            Severity::Warning,
                                            "jFuzzyLogic accepts this, iec does not: number each rule once (`fuzzyc fmt` gives the later rule a new number)",
                                        )
                                    } else {
                                        (
                                            codes::DUPLICATE_RULE,
                                            Severity::Error,
                                            "number the rules 1, 2, 3, … without repeats",
                                        )
                                    };
                                    let mut d = Diagnostic::error(
                                        code,
                                        format!("rule number {n} is used twice in this rule block"),
                                        *nspan,
                                    )
                                    .with_secondary(prev, "first used here")
                                    .with_help(help);
                                    d.severity = sev;
                                    self.diags.push(d);
                                } else {
                                    numbers.insert(n, *nspan);
                                }
                            }
                            Err(_) => {
                                self.err(codes::BAD_NUMBER, "rule number is too large", *nspan);
                            }
                        }
                    }
                    if let Some(rule) = self.rule(r) {
                        out.rules.push(rule);
                        spans.push(r.span);
                    }
                }
                RbItem::Table(_) => {}
            }
        }
        for item in &rb.items {
            if let RbItem::Table(t) = item {
                self.table(t, &mut out.rules, &mut spans);
            }
        }
        if explicit_no_accu {
            self.no_accu.push(self.rule_block_count);
        }
        self.rule_block_count += 1;
        match (out.and, out.or) {
            (Some(a), None) => out.or = Some(dual_of_t(a)),
            (None, Some(o)) => out.and = dual_of_s(o),
            _ => {}
        }
        let accu_span = out.accu.and(set.get("ACCU").copied());
        (out, spans, accu_span)
    }

    fn find_term(&mut self, var: Handle<Variable>, id: &Ident) -> Option<Handle<Term>> {
        if let Some(&t) = self.term_by_name[var.index()].get(&key(&id.name)) {
            self.term_used[t.index()] = true;
            return Some(t);
        }
        if self.skipped.contains(&key(&id.name)) {
            return None;
        }
        let names: Vec<&str> = self.vars[var]
            .terms
            .iter()
            .map(|t| self.terms[*t].name.as_str())
            .collect();
        let help = if names.is_empty() {
            format!("`{}` has no terms", self.vars[var].name)
        } else {
            format!(
                "the terms of `{}` are: {}",
                self.vars[var].name,
                names.join(", ")
            )
        };
        let d = Diagnostic::error(
            codes::UNDEFINED_TERM,
            format!(
                "undefined term `{}` of variable `{}`",
                id.name, self.vars[var].name
            ),
            id.span,
        )
        .with_label("no such term")
        .with_help(help);
        self.diags.push(d);
        None
    }

    fn cond(&mut self, c: &CondAst) -> Option<Antecedent> {
        match c {
            CondAst::Is { var, hedges, term } => {
                let Some(v) = self.lookup_var(&var.name) else {
                    self.undefined_var(var);
                    return None;
                };
                let mut hs: Vec<Hedge> = hedges.iter().map(|h| h.0).collect();
                let t = if term.name.eq_ignore_ascii_case("any")
                    && !self.term_by_name[v.index()].contains_key("any")
                    && let Some(&first) = self.vars[v].terms.first()
                {
                    hs.push(Hedge::Any);
                    first
                } else {
                    self.find_term(v, term)?
                };
                Some(Antecedent::Is {
                    var: v,
                    term: t,
                    hedges: hs,
                })
            }
            CondAst::Not(a) => Some(Antecedent::Not {
                arg: Box::new(self.cond(a)?),
            }),
            CondAst::Chain(ops, conns) => {
                let mut lowered = Vec::with_capacity(ops.len());
                let mut ok = true;
                for o in ops {
                    match self.cond(o) {
                        Some(a) => lowered.push(a),
                        None => ok = false,
                    }
                }
                if !ok {
                    return None;
                }
                self.combine(lowered, conns)
            }
        }
    }

    /// Applies the dialect's precedence to `a op b op c …`.
    fn combine(&self, ops: Vec<Antecedent>, conns: &[Conn]) -> Option<Antecedent> {
        let join = |conn: Conn, lhs: Antecedent, rhs: Antecedent| match conn {
            Conn::And => Antecedent::And {
                lhs: Box::new(lhs),
                rhs: Box::new(rhs),
            },
            Conn::Or => Antecedent::Or {
                lhs: Box::new(lhs),
                rhs: Box::new(rhs),
            },
        };
        let mut it = ops.into_iter();
        let first = it.next()?;
        if self.dialect == Dialect::Jfuzzylogic {
            return Some(
                it.zip(conns)
                    .fold(first, |acc, (rhs, &conn)| join(conn, acc, rhs)),
            );
        }
        // AND binds tighter: fold AND runs, then join the runs with OR, left to right.
        let mut groups: Vec<Antecedent> = Vec::new();
        let mut cur = first;
        for (rhs, &conn) in it.zip(conns) {
            match conn {
                Conn::And => cur = join(Conn::And, cur, rhs),
                Conn::Or => groups.push(std::mem::replace(&mut cur, rhs)),
            }
        }
        groups.push(cur);
        let mut g = groups.into_iter();
        let head = g.next()?;
        Some(g.fold(head, |acc, rhs| join(Conn::Or, acc, rhs)))
    }

    fn output_var(&mut self, id: &Ident) -> Option<Handle<Variable>> {
        let Some(v) = self.lookup_var(&id.name) else {
            self.undefined_var(id);
            return None;
        };
        if self.vars[v].kind != VarKind::Output {
            let d = Diagnostic::error(
                codes::CONCLUDES_INPUT,
                format!(
                    "`{}` is an input variable; a conclusion must name an output",
                    id.name
                ),
                id.span,
            )
            .with_secondary(self.var_spans[v.index()], "declared as an input here")
            .with_help("declare it in VAR_OUTPUT");
            self.diags.push(d);
            return None;
        }
        Some(v)
    }

    fn weight(&mut self, n: Option<Num>) -> Option<f64> {
        let Some(n) = n else { return Some(1.0) };
        if !(0.0..=1.0).contains(&n.value) {
            self.err(
                codes::BAD_WEIGHT,
                format!("`WITH` weight {} is outside [0, 1]", fmt_num(n.value)),
                n.span,
            );
            return None;
        }
        Some(n.value)
    }

    fn rule(&mut self, r: &RuleAst) -> Option<Rule> {
        let antecedent = self.cond(&r.cond);
        let mut consequents = Vec::with_capacity(r.concl.len());
        let mut ok = antecedent.is_some();
        // A `WITH` after the last conclusion weighs the whole rule (IEC 61131-7, jFuzzyLogic and
        // fuzzylite all put it there): it applies to every conclusion without its own.
        let rule_weight = r.concl.last().and_then(|c| c.weight);
        let n_concl = r.concl.len();
        for (i, cc) in r.concl.iter().enumerate() {
            let var = self.output_var(&cc.var);
            match var {
                // Even when the rule is broken: no "output no rule assigns" echo.
                Some(v) => self.assigned[v.index()] = true,
                None => self.loose_output = true,
            }
            let term = match var {
                Some(v) => self.find_term(v, &cc.term),
                None => None,
            };
            let weight = match (cc.weight, rule_weight) {
                (Some(_), _) => self.weight(cc.weight),
                // Checked (and reported) once, at the last conclusion.
                (None, Some(w)) if i + 1 < n_concl => {
                    (0.0..=1.0).contains(&w.value).then_some(w.value)
                }
                _ => Some(1.0),
            };
            match (var, term, weight) {
                (Some(var), Some(term), Some(weight)) => {
                    consequents.push(Consequent {
                        var,
                        term,
                        hedges: cc.hedges.iter().map(|h| h.0).collect(),
                        complement: false,
                        weight,
                    });
                }
                _ => ok = false,
            }
        }
        let number = r.number.as_ref().and_then(|(n, _)| n.parse().ok());
        match antecedent {
            Some(antecedent) if ok => Some(Rule {
                number,
                antecedent,
                consequents,
            }),
            _ => {
                self.loosen_cond(&r.cond);
                for cc in &r.concl {
                    self.loose_terms.insert(key(&cc.term.name));
                }
                None
            }
        }
    }

    /// Records the term names of a broken rule's condition (see [`Lower::loose_terms`]).
    fn loosen_cond(&mut self, c: &CondAst) {
        match c {
            CondAst::Is { term, .. } => {
                self.loose_terms.insert(key(&term.name));
            }
            CondAst::Not(a) => self.loosen_cond(a),
            CondAst::Chain(ops, _) => ops.iter().for_each(|o| self.loosen_cond(o)),
        }
    }

    fn table(&mut self, t: &TableAst, rules: &mut Vec<Rule>, spans: &mut Vec<Span>) {
        let row_var = self.lookup_var(&t.row_var.name);
        let col_var = self.lookup_var(&t.col_var.name);
        if row_var.is_none() {
            self.undefined_var(&t.row_var);
        }
        if col_var.is_none() {
            self.undefined_var(&t.col_var);
        }
        let out_var = self.output_var(&t.out_var);
        let weight = self.weight(t.weight);
        match out_var {
            Some(ov) => self.assigned[ov.index()] = true,
            None => self.loose_output = true,
        }
        let (Some(rv), Some(cv), Some(ov), Some(weight)) = (row_var, col_var, out_var, weight)
        else {
            // The table's terms are not resolved: no "unused term" echo for them.
            let names = t.columns.iter().chain(
                t.rows
                    .iter()
                    .flat_map(|r| std::iter::once(&r.term).chain(r.cells.iter())),
            );
            self.loose_terms.extend(names.map(|n| key(&n.name)));
            return;
        };
        let cols = self.table_terms(cv, t.columns.iter(), "column");
        let total_cells: usize = t.rows.iter().map(|r| r.cells.len()).sum();
        let empty_cells: Vec<Span> = t
            .rows
            .iter()
            .flat_map(|r| r.cells.iter())
            .filter(|c| c.name == "_")
            .map(|c| c.span)
            .collect();
        let rows = self.table_terms(rv, t.rows.iter().map(|r| &r.term), "row");
        for (row, rterm) in t.rows.iter().zip(rows) {
            if row.cells.len() != t.columns.len() {
                let d = Diagnostic::error(
                    codes::TABLE_ROW_LEN,
                    format!(
                        "rule-table row `{}` has {} cells, the header has {} columns",
                        row.term.name,
                        row.cells.len(),
                        t.columns.len()
                    ),
                    row.span,
                )
                .with_label(format!("expected {} cells", t.columns.len()));
                self.diags.push(d);
                continue;
            }
            for (cell, cterm) in row.cells.iter().zip(&cols) {
                if cell.name == "_" {
                    continue;
                }
                let out = self.find_term(ov, cell);
                let (Some(rt), Some(ct), Some(out)) = (rterm, *cterm, out) else {
                    continue;
                };
                let lhs = Antecedent::Is {
                    var: rv,
                    term: rt,
                    hedges: Vec::new(),
                };
                let rhs = Antecedent::Is {
                    var: cv,
                    term: ct,
                    hedges: Vec::new(),
                };
                let antecedent = match t.conn {
                    Conn::And => Antecedent::And {
                        lhs: Box::new(lhs),
                        rhs: Box::new(rhs),
                    },
                    Conn::Or => Antecedent::Or {
                        lhs: Box::new(lhs),
                        rhs: Box::new(rhs),
                    },
                };
                self.assigned[ov.index()] = true;
                rules.push(Rule {
                    number: None,
                    antecedent,
                    consequents: vec![Consequent {
                        var: ov,
                        term: out,
                        hedges: Vec::new(),
                        complement: false,
                        weight,
                    }],
                });
                spans.push(cell.span);
            }
        }
        if empty_cells.len() == 1 && total_cells > 1 {
            self.warn(
                codes::TABLE_EMPTY_CELL,
                "the only empty cell of this rule table",
                empty_cells[0],
            )
            .help =
                Some("fill it, or write the missing rule on purpose as an explicit comment".into());
        }
    }

    fn table_terms<'a>(
        &mut self,
        var: Handle<Variable>,
        ids: impl Iterator<Item = &'a Ident>,
        what: &str,
    ) -> Vec<Option<Handle<Term>>> {
        let mut seen: HashMap<String, Span> = HashMap::new();
        let mut out = Vec::new();
        for id in ids {
            let k = key(&id.name);
            if let Some(&prev) = seen.get(&k) {
                let d = Diagnostic::error(
                    codes::TABLE_DUPLICATE,
                    format!("term `{}` is a {what} of this table twice", id.name),
                    id.span,
                )
                .with_secondary(prev, "first here");
                self.diags.push(d);
                out.push(None);
                continue;
            }
            seen.insert(k, id.span);
            out.push(self.find_term(var, id));
        }
        out
    }

    // ---------- OPTION ----------

    fn options(&mut self, block: &Block) -> Options {
        let mut o = Options::default();
        for ob in &block.options {
            for (name, value, span) in &ob.items {
                if name.name.eq_ignore_ascii_case("RESOLUTION") {
                    // A whole number that fits a u32 (the cast is then exact), in the limits.
                    let resolution = match value {
                        ValueAst::Num(n)
                            if n.value.fract() == 0.0
                                && (0.0..=f64::from(u32::MAX)).contains(&n.value) =>
                        {
                            check_resolution(n.value as u32).ok()
                        }
                        _ => None,
                    };
                    match resolution {
                        Some(r) => o.resolution = Some(r),
                        None => {
                            self.err(
                                codes::BAD_OPTION,
                                format!(
                                    "`RESOLUTION` must be a whole number from {} to {}",
                                    RESOLUTION_LIMITS.start(),
                                    RESOLUTION_LIMITS.end()
                                ),
                                value.span(),
                            );
                        }
                    }
                } else {
                    self.warn(
                        codes::UNKNOWN_OPTION,
                        format!("unknown option `{}`", name.name),
                        *span,
                    )
                    .help = Some("known options: RESOLUTION".into());
                }
            }
        }
        o
    }

    // ---------- whole-block checks ----------

    fn check_block(&mut self, rbs: &Arena<RuleBlock>, block: &Block) {
        let any_rules = rbs.iter().any(|(_, rb)| !rb.rules.is_empty());
        let handles: Vec<Handle<Variable>> = self.vars.handles().collect();
        for v in handles {
            let var = &self.vars[v];
            let name = var.name.clone();
            let decl = self.var_spans[v.index()];
            let at = self.section_spans[v.index()].unwrap_or(decl);
            if var.kind == VarKind::Output {
                let defuzz = var.defuzz.clone();
                let terms: Vec<Shape> = var
                    .terms
                    .iter()
                    .map(|t| self.terms[*t].shape.clone())
                    .collect();
                if let Some(d) = &defuzz {
                    if d.default == DefaultValue::Missing {
                        self.warn(codes::MISSING_DEFAULT, format!("output `{name}` has no `DEFAULT`"), at)
                            .help = Some("add `DEFAULT := 0;` (or `NC` to keep the last value); without it the output keeps its previous value when no rule fires".into());
                    }
                    self.check_method(v, d, &terms, at);
                }
                if !self.assigned[v.index()] && !self.loose_output {
                    self.warn(
                        codes::OUTPUT_UNASSIGNED,
                        format!("no rule assigns output `{name}`"),
                        decl,
                    )
                    .help = Some(format!("add a rule `… THEN {name} IS …`"));
                }
            } else {
                self.check_input_range(v);
            }
        }
        if any_rules {
            for (t, term) in self.terms.iter() {
                if !self.term_used[t.index()] && !self.loose_terms.contains(&key(&term.name)) {
                    let d = Diagnostic::warning(
                        codes::UNUSED_TERM,
                        format!(
                            "term `{}` of `{}` is not used by any rule",
                            term.name, self.vars[term.variable].name
                        ),
                        self.term_spans[t.index()],
                    );
                    self.diags.push(d);
                }
            }
        }
        if self.dialect == Dialect::Iec {
            for (i, ((_, rb), ast)) in rbs.iter().zip(&block.rule_blocks).enumerate() {
                if rb.accu.is_some() || rb.rules.is_empty() || self.no_accu.contains(&i) {
                    continue;
                }
                let needs = rb.rules.iter().flat_map(|r| &r.consequents).any(|c| {
                    self.vars[c.var]
                        .defuzz
                        .as_ref()
                        .is_none_or(|d| d.accu.is_none())
                });
                if needs {
                    let d = Diagnostic::error(
                        codes::MISSING_ACCU,
                        "rule block has no `ACCU`",
                        ast.header,
                    )
                    .with_label("how are the conclusions of these rules combined?")
                    .with_help("add `ACCU : MAX;` to the rule block");
                    self.diags.push(d);
                }
            }
        }
    }

    fn check_method(&mut self, v: Handle<Variable>, d: &Defuzz, terms: &[Shape], at: Span) {
        if terms.is_empty() {
            return;
        }
        let name = self.vars[v].name.clone();
        let mspan = self.method_spans[v.index()].unwrap_or(at);
        let implicit = d.method.is_none()
            && self.dialect != Dialect::Fuzzylite
            && self.method_spans[v.index()].is_none();
        let method = match d.method {
            Some(m) => m,
            None if implicit => DefuzzMethod::Cog,
            None => return,
        };
        // Monotonic terms are fine too: fuzzylite's weighted average reads them as Tsukamoto.
        if method.is_integral()
            && let Some(r) = self.vars[v].range
            && r.min == r.max
        {
            let span = self.range_spans[v.index()].unwrap_or(at);
            let diag = Diagnostic::error(
                codes::BAD_RANGE,
                format!("`RANGE` of `{name}` is a single point, but its method samples the range"),
                span,
            )
            .with_secondary(mspan, "integral method here")
            .with_help("give the output a RANGE with min < max");
            self.diags.push(diag);
        }
        // What COGS cannot use: the interpreter's own test (a copy of its list missed Arc).
        let continuous = |s: &Shape| !s.is_weighted();
        if method == DefuzzMethod::Cogs
            && let Some(i) = terms.iter().position(continuous)
        {
            let t = self.vars[v].terms[i];
            let diag = Diagnostic::error(
                codes::COGS_CONTINUOUS,
                format!(
                    "`COGS` cannot defuzzify the continuous term `{}` of `{name}`",
                    self.terms[t].name
                ),
                self.term_spans[t.index()],
            )
            .with_secondary(mspan, "singleton defuzzifier chosen here")
            .with_help(
                "use singleton terms (`TERM t := 5;`) with COGS, or an integral method such as COG",
            );
            self.diags.push(diag);
        }
        if method.is_integral() && terms.iter().all(is_discrete) {
            let mut diag = Diagnostic::error(
                codes::INTEGRAL_SINGLETONS,
                format!(
                    "`{method:?}` needs continuous terms, but every term of `{name}` is a singleton"
                )
                .replace("`Cog`", "`COG`")
                .replace("`Coa`", "`COA`")
                .replace("`Lm`", "`LM`")
                .replace("`Rm`", "`RM`")
                .replace("`Mm`", "`MM`"),
                mspan,
            )
            .with_help("use `METHOD : COGS;` for singleton outputs");
            if implicit {
                diag = diag
                    .with_label("no METHOD given")
                    .with_note("without `METHOD`, IEC 61131-7 and jFuzzyLogic use COG");
            }
            self.diags.push(diag);
        }
    }

    fn check_input_range(&mut self, v: Handle<Variable>) {
        let Some(range) = self.vars[v].range else {
            return;
        };
        let terms = self.vars[v].terms.clone();
        let mut supports: Vec<(f64, f64)> = Vec::with_capacity(terms.len());
        let mut complete = true;
        for t in terms {
            let shape = &self.terms[t].shape;
            if let Some((lo, hi)) = peak(shape)
                && (hi < range.min || lo > range.max)
            {
                let d = Diagnostic::warning(
                    codes::TERM_OUTSIDE_RANGE,
                    format!(
                        "term `{}` peaks outside the RANGE ({} .. {}) of `{}`",
                        self.terms[t].name,
                        fmt_num(range.min),
                        fmt_num(range.max),
                        self.vars[v].name
                    ),
                    self.term_spans[t.index()],
                );
                let d = match self.range_spans[v.index()] {
                    Some(rs) => d.with_secondary(rs, "range given here"),
                    None => d,
                };
                self.diags.push(d);
            }
            match support(shape) {
                Some(s) => supports.extend(s),
                None => complete = false,
            }
        }
        if !complete {
            return;
        }
        supports.retain(|s| s.0 < s.1);
        supports.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut reach = range.min;
        let mut gaps = Vec::new();
        for (lo, hi) in supports {
            if lo > reach && reach < range.max {
                gaps.push((reach, lo.min(range.max)));
            }
            reach = reach.max(hi);
        }
        if reach < range.max {
            gaps.push((reach, range.max));
        }
        if let Some(&(a, b)) = gaps.first() {
            let span = self.range_spans[v.index()].unwrap_or(self.var_spans[v.index()]);
            let d = Diagnostic::warning(
                codes::RANGE_GAP,
                format!(
                    "every term of `{}` is 0 on ({} .. {}) inside its RANGE",
                    self.vars[v].name,
                    fmt_num(a),
                    fmt_num(b)
                ),
                span,
            )
            .with_help("no rule can fire there; widen a term or add one");
            self.diags.push(d);
        }
    }
}

/// Where a shape reaches its maximum (an interval), when that is simple to say.
fn peak(shape: &Shape) -> Option<(f64, f64)> {
    let k = |v: &Value| v.as_const();
    Some(match shape {
        Shape::Triangle { b, .. } => (k(b)?, k(b)?),
        Shape::Trapezoid { b, c, .. } => (k(b)?, k(c)?),
        Shape::Gaussian { mean, .. } => (k(mean)?, k(mean)?),
        Shape::Bell { center, .. } => (k(center)?, k(center)?),
        Shape::Cosine { center, .. } => (k(center)?, k(center)?),
        Shape::Singleton { x } => (k(x)?, k(x)?),
        Shape::Points { points } => {
            let mut best = f64::NEG_INFINITY;
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for (x, y) in points {
                let (x, y) = (k(x)?, k(y)?);
                if y > best {
                    best = y;
                    lo = x;
                    hi = x;
                } else if y == best {
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
            }
            if best <= 0.0 {
                return None;
            }
            // Constant beyond the ends.
            if let Some((_, y)) = points.first()
                && k(y)? == best
            {
                lo = f64::NEG_INFINITY;
            }
            if let Some((_, y)) = points.last()
                && k(y)? == best
            {
                hi = f64::INFINITY;
            }
            (lo, hi)
        }
        _ => return None,
    })
}

/// The open intervals where a shape is non-zero; `None` when unknown (variable parameters,
/// formulas), so no gap is claimed.
fn support(shape: &Shape) -> Option<Vec<(f64, f64)>> {
    let k = |v: &Value| v.as_const();
    const INF: f64 = f64::INFINITY;
    Some(match shape {
        Shape::Triangle { a, c, .. } => vec![(k(a)?, k(c)?)],
        Shape::Trapezoid { a, d, .. } => vec![(k(a)?, k(d)?)],
        Shape::Cosine { center, width } => {
            let (cc, w) = (k(center)?, k(width)?);
            vec![(cc - w / 2.0, cc + w / 2.0)]
        }
        Shape::Rectangle { start, end } => vec![(*start, *end)],
        Shape::Points { points } => {
            let pts: Option<Vec<(f64, f64)>> =
                points.iter().map(|(x, y)| Some((k(x)?, k(y)?))).collect();
            let pts = pts?;
            let mut out = Vec::new();
            if let Some(&(x0, y0)) = pts.first()
                && y0 > 0.0
            {
                out.push((-INF, x0));
            }
            for w in pts.windows(2) {
                if w[0].1 > 0.0 || w[1].1 > 0.0 {
                    out.push((w[0].0, w[1].0));
                }
            }
            if let Some(&(xn, yn)) = pts.last()
                && yn > 0.0
            {
                out.push((xn, INF));
            }
            if pts.len() == 1 && pts[0].1 > 0.0 {
                out.push((-INF, INF));
            }
            out
        }
        Shape::Gaussian { .. } | Shape::Bell { .. } | Shape::GaussianProduct { .. } => {
            vec![(-INF, INF)]
        }
        Shape::Sigmoid { .. }
        | Shape::SigmoidDifferenceJ { .. }
        | Shape::SigmoidDifference { .. }
        | Shape::SigmoidProduct { .. } => vec![(-INF, INF)],
        _ => return None,
    })
}
