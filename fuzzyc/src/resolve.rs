//! The resolve stage: what a checked block means under a semantics profile, decided once.
//!
//! Lowering leaves open what the file leaves open (an operator not named, a `METHOD` missing,
//! an output without `RANGE`); the profile supplies it, or says it cannot. [`resolve`] makes
//! every such decision and every back end ([`crate::interp`], the fixed-point builder and the
//! code generator, `check`) reads them from [`Resolved`] instead of deciding again:
//!
//! * **operators** of each rule block: `AND`, `OR`, `ACT`, and the `ACCU` of each output the
//!   block concludes. `ACCU` may be written in `DEFUZZIFY` (per output, fuzzylite's place) and in
//!   the `RULEBLOCK` (per block, IEC's place); the output's own setting is the more specific one
//!   and wins, and where both are given and differ the block gets warning
//!   [`codes::ACCU_OVERRIDDEN`] naming both. Unnamed, the profile's default applies: `SUM`
//!   under jfuzzylogic, `SUM` for a weighted output under fuzzylite, none (an error) under iec.
//! * **defuzzifier** of each output: its `METHOD`, else the weighted mean when every term is
//!   weighted (singletons, constants, …), else COG where the profile has that default
//!   (jfuzzylogic) or an error;
//! * **universe** of each integral output: its `RANGE`, else jFuzzyLogic's estimate from the
//!   terms, else fuzzylite's unbounded one; an output no rule concludes needs none (it always
//!   takes its `DEFAULT`);
//! * **resolution**: the caller's, else the file's `OPTION RESOLUTION`; each back end has its own
//!   default sample count (the interpreter's measures, the generator's costs cycles);
//! * **negated conclusions** (`Consequent::complement`, a `.fis` negative output index): only
//!   on an integral output, where the complement `1 − μ` is sampled; on a weighted one E0603;
//! * **rule weights**: per conclusion, or per rule under jfuzzylogic (its `WITH` weighs the whole
//!   rule, the last one written wins).

use crate::diag::{Diagnostic, Severity};
use crate::fmt::snorm_name;
use crate::ir::{
    self, DefaultValue, DefuzzMethod, FunctionBlock, Handle, Rule, SNorm, Semantics, Span,
    SpanTable, TNorm, Variable,
};

/// The stable codes of what [`resolve`] reports (E06xx; the registry is [`crate::codes`]).
pub mod codes {
    pub use crate::codes::ACCU_OVERRIDDEN;
    pub use crate::codes::{
        NO_ACCU, NO_ACT, NO_AND, NO_METHOD, NO_OR, NO_RANGE, NOT_AN_OUTPUT, NOT_WEIGHTED,
        RESOLUTION, TSUKAMOTO_MIX,
    };
}

/// The samples of an output universe under the `matlab` and `octave` profiles when neither the
/// caller nor the file gives a resolution: `evalfis`'s default `NumSamplePoints` (fis.c's
/// `MF_POINT_N`), from the range's minimum to its maximum inclusive.
pub const TOOLBOX_RESOLUTION: u32 = 101;

/// How to resolve a block.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Options {
    /// The semantics profile (`docs/language.md`, "Semantics profiles").
    pub semantics: Semantics,
    /// Samples of the output universe for integral defuzzifiers; overrides `OPTION RESOLUTION`.
    /// Outside [`crate::ir::RESOLUTION_LIMITS`] it is E0601.
    pub resolution: Option<u32>,
}

/// What a [`Finding`] is about, to find its span in a [`SpanTable`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Item {
    /// The function block as a whole.
    Block,
    /// A variable (arena index).
    Variable(usize),
    /// A term (arena index).
    Term(usize),
    /// A rule block (arena index).
    RuleBlock(usize),
    /// A rule: rule block index, rule index within it.
    Rule(usize, usize),
    /// The `ACCU` setting in the `DEFUZZIFY` of a variable (arena index).
    DefuzzAccu(usize),
    /// The `ACCU` setting of a rule block (arena index).
    RuleBlockAccu(usize),
}

impl Item {
    fn span(self, s: &SpanTable) -> Option<Span> {
        match self {
            Item::Block => Some(s.block),
            Item::Variable(i) => s.variables.get(i).copied(),
            Item::Term(i) => s.terms.get(i).copied(),
            Item::RuleBlock(i) => s.rule_blocks.get(i).copied(),
            Item::Rule(b, r) => s.rules.get(b).and_then(|v| v.get(r)).copied(),
            Item::DefuzzAccu(v) => s
                .defuzz_accu
                .get(v)
                .copied()
                .flatten()
                .or_else(|| Item::Variable(v).span(s)),
            Item::RuleBlockAccu(b) => s
                .rule_block_accu
                .get(b)
                .copied()
                .flatten()
                .or_else(|| Item::RuleBlock(b).span(s)),
        }
    }
}

/// Something [`resolve`] reports: an error (the block cannot be evaluated under the profile)
/// or a warning (it can, and the reader should know how).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Finding {
    /// Stable code (`E0601`…, see [`codes`]).
    pub code: &'static str,
    /// Error or warning.
    pub severity: Severity,
    /// What is wrong.
    pub message: String,
    /// Where.
    pub item: Item,
    /// Another place the finding is about, with what it is.
    pub secondary: Option<(Item, &'static str)>,
}

impl Finding {
    fn error(code: &'static str, message: impl Into<String>, item: Item) -> Self {
        Self {
            code,
            severity: Severity::Error,
            message: message.into(),
            item,
            secondary: None,
        }
    }

    /// Whether it stops evaluation.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// As a diagnostic, with the spans of its items when `spans` is given.
    pub fn to_diagnostic(&self, spans: Option<&SpanTable>) -> Diagnostic {
        let span = spans.and_then(|s| self.item.span(s)).unwrap_or_default();
        let mut d = Diagnostic::error(self.code, self.message.clone(), span);
        d.severity = self.severity;
        if let (Some((item, label)), Some(s)) = (self.secondary, spans)
            && let Some(at) = item.span(s)
        {
            d = d.with_secondary(at, label);
        }
        d
    }
}

impl From<Finding> for Diagnostic {
    fn from(e: Finding) -> Self {
        e.to_diagnostic(None)
    }
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = if self.is_error() { "error" } else { "warning" };
        write!(f, "{kind}[{}]: {}", self.code, self.message)
    }
}

/// How an output turns its activated terms into a number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Over samples of the output universe (COG, COA, MM, LM, RM, …).
    Integral(DefuzzMethod),
    /// Over the terms' values: the weighted mean (COGS), or the weighted sum with `sum`.
    Weighted {
        /// `WeightedSum`: no division by the total degree.
        sum: bool,
    },
}

/// One output variable, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// The variable.
    pub var: Handle<Variable>,
    /// Its defuzzifier.
    pub method: Method,
    /// The universe an integral defuzzifier samples (`RANGE` or the profile's estimate);
    /// `None` for a weighted output without `RANGE` and an output no rule concludes.
    pub universe: Option<(f64, f64)>,
    /// Whether any enabled rule concludes it.
    pub concluded: bool,
    /// `DEFAULT`.
    pub default: DefaultValue,
    /// fuzzylite `LOCK : PREVIOUS`.
    pub lock_previous: bool,
    /// fuzzylite `LOCK : RANGE`.
    pub lock_range: bool,
    /// Neither terms nor `METHOD`: a declared output nothing defines (jFuzzyLogic's `noRules`).
    pub bare: bool,
    /// This output's own resolution (an `.fll` output whose `defuzzifier:` gives another
    /// resolution than the block's), unless the caller set one; `None`: [`Resolved::resolution`].
    pub resolution: Option<u32>,
}

/// One rule block's operators, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleBlock {
    /// `AND`.
    pub and: TNorm,
    /// `OR`.
    pub or: SNorm,
    /// `ACT`.
    pub act: TNorm,
    /// The `ACCU` of each output (by output index) this block concludes; `None` where it
    /// concludes none.
    pub accu: Vec<Option<SNorm>>,
}

/// Every decision a back end needs about one block under one profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The profile.
    pub semantics: Semantics,
    /// The caller's resolution, else `OPTION RESOLUTION`; `None`: the back end's default.
    pub resolution: Option<u32>,
    /// The outputs, in declaration order.
    pub outputs: Vec<Output>,
    /// Output index of each variable (by arena index); `None` for inputs.
    pub output_of_var: Vec<Option<usize>>,
    /// Per rule block, in order (disabled ones too).
    pub rule_blocks: Vec<RuleBlock>,
}

impl Resolved {
    /// The output that variable `var` is.
    pub fn output(&self, var: Handle<Variable>) -> Option<&Output> {
        self.output_of_var
            .get(var.index())
            .copied()
            .flatten()
            .map(|o| &self.outputs[o])
    }

    /// The accumulation of conclusions of rule block `rb` on output `out`.
    pub fn accu(&self, rb: usize, out: usize) -> SNorm {
        self.rule_blocks[rb].accu[out].unwrap_or(SNorm::Max)
    }

    /// The weight of conclusion `c` of `rule`: its own `WITH`, or under jfuzzylogic the rule's
    /// (the last `WITH` other than 1 written in it).
    pub fn weight(&self, rule: &Rule, c: usize) -> f64 {
        if self.semantics == Semantics::Jfuzzylogic {
            rule.consequents
                .iter()
                .rev()
                .map(|c| c.weight)
                .find(|w| *w != 1.0)
                .unwrap_or(1.0)
        } else {
            rule.consequents[c].weight
        }
    }
}

/// Resolves `block` under `options`: every decision of the module docs, or every reason the
/// profile cannot evaluate the block.
pub fn resolve(block: &FunctionBlock, options: &Options) -> Result<Resolved, Vec<Finding>> {
    let (resolved, errors) = resolve_all(block, options);
    if errors.is_empty() {
        Ok(resolved)
    } else {
        Err(errors)
    }
}

/// [`resolve`] that also returns the decisions when there are errors, each missing one
/// replaced by the iec choice (`MIN`, `MAX`, COG, no universe), so that a back end can go on
/// and report its own problems with the profile's, all at once.
pub fn resolve_all(block: &FunctionBlock, options: &Options) -> (Resolved, Vec<Finding>) {
    let mut errors = Vec::new();
    // The toolbox's `evalfis` samples 101 points (`NumSamplePoints`, fis.c's `MF_POINT_N`).
    let resolution = options
        .resolution
        .or(block.options.resolution)
        .or(options.semantics.is_toolbox().then_some(TOOLBOX_RESOLUTION));
    if let Some(n) = resolution
        && let Err(message) = ir::check_resolution(n)
    {
        errors.push(Finding::error(codes::RESOLUTION, message, Item::Block));
    }
    let sem = options.semantics;
    let mut output_of_var = vec![None; block.variables.len()];
    for (o, (h, _)) in block.outputs().enumerate() {
        output_of_var[h.index()] = Some(o);
    }
    let concluded = concluded_outputs(block, &output_of_var);
    let mut outputs: Vec<Output> = block
        .outputs()
        .enumerate()
        .map(|(o, (h, v))| output(block, sem, h, v, concluded[o], &mut errors))
        .collect();
    for out in &mut outputs {
        if options.resolution.is_some() {
            out.resolution = None;
        } else if let Some(n) = out.resolution
            && let Err(message) = ir::check_resolution(n)
        {
            errors.push(Finding::error(codes::RESOLUTION, message, Item::Block));
        }
    }
    let rule_blocks = block
        .rule_blocks
        .iter()
        .map(|(bh, rb)| {
            let ops = Operators {
                sem,
                block,
                outputs: &outputs,
                output_of_var: &output_of_var,
            };
            ops.rule_block(bh.index(), rb, &mut errors)
        })
        .collect();
    // fuzzylite names no ACCU in the rule block: a missing one repeats per rule; keep one.
    errors.dedup();
    let resolved = Resolved {
        semantics: sem,
        resolution,
        outputs,
        output_of_var,
        rule_blocks,
    };
    (resolved, errors)
}

/// Per output: whether an enabled rule concludes it.
fn concluded_outputs(block: &FunctionBlock, output_of_var: &[Option<usize>]) -> Vec<bool> {
    let mut concluded = vec![false; block.outputs().count()];
    for (_, rb) in block.rule_blocks.iter().filter(|(_, rb)| rb.enabled) {
        for c in rb.rules.iter().flat_map(|r| &r.consequents) {
            if let Some(o) = output_of_var[c.var.index()] {
                concluded[o] = true;
            }
        }
    }
    concluded
}

fn output(
    block: &FunctionBlock,
    sem: Semantics,
    h: Handle<Variable>,
    v: &Variable,
    concluded: bool,
    errors: &mut Vec<Finding>,
) -> Output {
    let item = Item::Variable(h.index());
    let defuzz = v.defuzz.as_ref();
    let method_given = defuzz.and_then(|d| d.method);
    let all_weighted =
        !v.terms.is_empty() && v.terms.iter().all(|t| block.terms[*t].shape.is_weighted());
    let method = match method_given {
        Some(m) if m.is_integral() => Method::Integral(m),
        Some(DefuzzMethod::WeightedSum) => Method::Weighted { sum: true },
        Some(_) => Method::Weighted { sum: false },
        None if all_weighted => Method::Weighted { sum: false },
        None => {
            // jFuzzyLogic defaults to COG (`FunctionBlock.fclTreeDefuzzify`).
            if concluded && sem != Semantics::Jfuzzylogic {
                errors.push(Finding::error(
                    codes::NO_METHOD,
                    format!("output `{}` has no defuzzification METHOD", v.name),
                    item,
                ));
            }
            Method::Integral(DefuzzMethod::Cog)
        }
    };
    if let Method::Weighted { .. } = method {
        weighted_terms(block, sem, v, item, errors);
    }
    let range = v.range.map(|r| (r.min, r.max));
    let universe = match method {
        Method::Weighted { .. } => range,
        // Never sampled: it always takes its DEFAULT.
        Method::Integral(_) if !concluded => range,
        Method::Integral(_) => match (range, sem) {
            (Some(r), _) => Some(r),
            (None, Semantics::Iec | Semantics::Matlab | Semantics::Octave) => {
                errors.push(Finding::error(
                    codes::NO_RANGE,
                    format!(
                        "output `{}` uses an integral defuzzifier but has no RANGE",
                        v.name
                    ),
                    item,
                ));
                None
            }
            (None, Semantics::Fuzzylite) => Some((f64::NEG_INFINITY, f64::INFINITY)),
            (None, Semantics::Jfuzzylogic) => Some(estimated_universe(block, v)),
        },
    };
    Output {
        var: h,
        method,
        universe,
        concluded,
        default: defuzz.map_or(DefaultValue::Missing, |d| d.default),
        lock_previous: defuzz.is_some_and(|d| d.lock_previous),
        lock_range: defuzz.is_some_and(|d| d.lock_range),
        bare: v.terms.is_empty() && method_given.is_none(),
        resolution: defuzz.and_then(|d| d.resolution),
    }
}

/// A weighted defuzzifier needs weighted terms, and under fuzzylite one kind of them.
fn weighted_terms(
    block: &FunctionBlock,
    sem: Semantics,
    v: &Variable,
    item: Item,
    errors: &mut Vec<Finding>,
) {
    for t in &v.terms {
        if !block.terms[*t].shape.is_weighted() {
            errors.push(Finding::error(
                codes::NOT_WEIGHTED,
                format!(
                    "term `{}` of `{}` cannot be used with a singleton/weighted defuzzifier \
                     (needs a singleton, constant, linear, function or monotonic term)",
                    block.terms[*t].name, v.name
                ),
                Item::Term(t.index()),
            ));
        }
    }
    let monotonic = |t: &Handle<ir::Term>| block.terms[*t].shape.is_monotonic();
    if sem == Semantics::Fuzzylite
        && v.terms.iter().any(monotonic)
        && !v.terms.iter().all(monotonic)
    {
        errors.push(Finding::error(
            codes::TSUKAMOTO_MIX,
            format!(
                "output `{}` mixes Tsukamoto and Takagi-Sugeno terms",
                v.name
            ),
            item,
        ));
    }
}

/// What operator resolution reads.
struct Operators<'a> {
    sem: Semantics,
    block: &'a FunctionBlock,
    outputs: &'a [Output],
    output_of_var: &'a [Option<usize>],
}

impl Operators<'_> {
    fn rule_block(&self, bi: usize, rb: &ir::RuleBlock, errors: &mut Vec<Finding>) -> RuleBlock {
        let fl = self.sem == Semantics::Fuzzylite;
        let mut accu = vec![None; self.outputs.len()];
        let bname = rb
            .name
            .clone()
            .unwrap_or_else(|| format!("block{}", bi + 1));
        for (ri, r) in rb.rules.iter().enumerate().filter(|_| rb.enabled) {
            let (mut uses_and, mut uses_or) = (false, false);
            uses_ops(&r.antecedent, &mut uses_and, &mut uses_or);
            if fl && uses_and && rb.and.is_none() {
                errors.push(Finding::error(
                    codes::NO_AND,
                    "rule uses `and` but the rule block has no conjunction (AND : …)",
                    Item::Rule(bi, ri),
                ));
            }
            if fl && uses_or && rb.or.is_none() {
                errors.push(Finding::error(
                    codes::NO_OR,
                    "rule uses `or` but the rule block has no disjunction (OR : …)",
                    Item::Rule(bi, ri),
                ));
            }
            for c in &r.consequents {
                let Some(o) = self.output_of_var[c.var.index()] else {
                    errors.push(Finding::error(
                        codes::NOT_AN_OUTPUT,
                        format!(
                            "`{}` is not an output variable",
                            self.block.variables[c.var].name
                        ),
                        Item::Rule(bi, ri),
                    ));
                    continue;
                };
                if c.complement && !matches!(self.outputs[o].method, Method::Integral(_)) {
                    errors.push(Finding::error(
                        codes::NOT_WEIGHTED,
                        format!(
                            "the complement of term `{}` of `{}` cannot be used with a \
                             weighted defuzzifier (a negated conclusion needs an output MF \
                             sampled over the range)",
                            self.block.terms[c.term].name, self.block.variables[c.var].name
                        ),
                        Item::Rule(bi, ri),
                    ));
                }
                if accu[o].is_none() {
                    accu[o] = Some(self.accu(bi, &bname, rb, o, errors));
                }
            }
        }
        RuleBlock {
            and: rb.and.unwrap_or(TNorm::Min),
            or: rb.or.unwrap_or(SNorm::Max),
            act: rb.act.unwrap_or(TNorm::Min),
            accu,
        }
    }

    /// The `ACCU` of rule block `bi`'s conclusions on output `o` (module docs), and the `ACT`
    /// fuzzylite needs for an integral output.
    fn accu(
        &self,
        bi: usize,
        bname: &str,
        rb: &ir::RuleBlock,
        o: usize,
        errors: &mut Vec<Finding>,
    ) -> SNorm {
        let out = &self.outputs[o];
        let var = &self.block.variables[out.var];
        let integral = matches!(out.method, Method::Integral(_));
        let own = var.defuzz.as_ref().and_then(|d| d.accu);
        let fl = self.sem == Semantics::Fuzzylite;
        if fl && integral && rb.act.is_none() {
            errors.push(Finding::error(
                codes::NO_ACT,
                format!("rule block `{bname}` has no ACT for output `{}`", var.name),
                Item::RuleBlock(bi),
            ));
        }
        match (own.or(rb.accu), self.sem) {
            // fis.c sums every rule's w·z for a Sugeno output whatever `AggMethod` says.
            (_, Semantics::Matlab) if !integral => SNorm::Sum,
            (Some(a), _) => a,
            (None, Semantics::Jfuzzylogic) => SNorm::Sum,
            (None, Semantics::Fuzzylite) if !integral => SNorm::Sum,
            (None, _) => {
                errors.push(Finding::error(
                    codes::NO_ACCU,
                    format!(
                        "no ACCU for output `{}` in rule block `{bname}` (the {} profile has no default)",
                        var.name,
                        match self.sem {
                            Semantics::Fuzzylite => "fuzzylite",
                            Semantics::Matlab => "matlab",
                            Semantics::Octave => "octave",
                            _ => "iec",
                        }
                    ),
                    Item::RuleBlock(bi),
                ));
                SNorm::Max
            }
        }
    }
}

/// Warnings about how `block` is read under every profile: each output whose `DEFUZZIFY` gives
/// an `ACCU` that a rule block concluding it contradicts (the output's own wins, module docs).
/// The front end reports them with its own warnings, so every command shows them.
pub fn reading_warnings(block: &FunctionBlock) -> Vec<Finding> {
    let mut warnings = Vec::new();
    for (bh, rb) in block.rule_blocks.iter() {
        let Some(theirs) = rb.accu else { continue };
        let mut seen = Vec::new();
        for c in rb.rules.iter().flat_map(|r| &r.consequents) {
            let var = &block.variables[c.var];
            let own = var.defuzz.as_ref().and_then(|d| d.accu);
            if seen.contains(&c.var) || own.is_none_or(|own| own == theirs) {
                continue;
            }
            seen.push(c.var);
            let bname = rb
                .name
                .clone()
                .unwrap_or_else(|| format!("block{}", bh.index() + 1));
            warnings.push(Finding {
                code: codes::ACCU_OVERRIDDEN,
                severity: Severity::Warning,
                message: format!(
                    "`{}` accumulates by its own `ACCU : {}`, not by rule block `{bname}`'s `ACCU : {}`",
                    var.name,
                    own.map_or("", snorm_name),
                    snorm_name(theirs)
                ),
                item: Item::DefuzzAccu(c.var.index()),
                secondary: Some((Item::RuleBlockAccu(bh.index()), "not used for this output")),
            });
        }
    }
    warnings
}

fn uses_ops(a: &ir::Antecedent, and: &mut bool, or: &mut bool) {
    match a {
        ir::Antecedent::And { lhs, rhs } => {
            *and = true;
            uses_ops(lhs, and, or);
            uses_ops(rhs, and, or);
        }
        ir::Antecedent::Or { lhs, rhs } => {
            *or = true;
            uses_ops(lhs, and, or);
            uses_ops(rhs, and, or);
        }
        ir::Antecedent::Not { arg } => uses_ops(arg, and, or),
        ir::Antecedent::Is { .. } => {}
    }
}

/// jFuzzyLogic's estimate of a variable's universe when it has no `RANGE`
/// (`Variable.estimateUniverse`): the hull of its terms' estimates (GAUSS m ± 4σ, GBELL where
/// μ = 0.001, SIGM c ± 9/|g|, the points' x …); (0, 0) without terms.
pub fn estimated_universe(block: &FunctionBlock, v: &Variable) -> (f64, f64) {
    if v.terms.is_empty() {
        return (0.0, 0.0);
    }
    let zeros = vec![0.0; block.variables.len()];
    v.terms
        .iter()
        .filter_map(|t| crate::interp::shapes::jfl_universe(&block.terms[*t].shape, &zeros))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (a, b)| {
            (lo.min(a), hi.max(b))
        })
}
