//! The other writers of `fuzzyc fmt --to`: fuzzylite's FLL ([`to_fll`]) and MATLAB's FIS
//! ([`to_fis`]), and what canonical FCL ([`crate::fmt::to_iec`]) cannot say ([`fcl_refusals`]).
//!
//! Each writer either writes a file that reads back to the same IR (rule numbers aside, which
//! FLL and FIS do not have) or refuses, naming every construct the target cannot express: it
//! never writes something that means less.

use crate::fmt::{class_name_form, expr_text, hedge_name, number};
use crate::ir::*;
use std::fmt::Write as _;

/// `module` with every rule of an `.fll` or `.fis` numbered in order (their rules have no
/// numbers; FCL would write a run of unnumbered rules that forms a table as a `RULETABLE`,
/// which reads back after the numbered rules, so in another order).
pub fn numbered_for_fcl(module: &Module) -> Module {
    let mut m = module.clone();
    if matches!(m.dialect, Dialect::Fll | Dialect::Fis) {
        for b in &mut m.blocks {
            for (_, rb) in b.rule_blocks.iter_mut() {
                for (i, r) in rb.rules.iter_mut().enumerate() {
                    r.number = Some(i as u32 + 1);
                }
            }
        }
    }
    m
}

/// FCL's reserved words (`front/fcl.pest`, `reserved`): no name may be one, in any case.
const FCL_RESERVED: &[&str] = &[
    "END_FUNCTION_BLOCK",
    "END_VAR",
    "END_FUZZIFY",
    "END_DEFUZZIFY",
    "END_RULEBLOCK",
    "END_OPTION",
    "END_RULETABLE",
    "VAR_INPUT",
    "VAR_OUTPUT",
    "FUNCTION_BLOCK",
    "FUZZIFY",
    "DEFUZZIFY",
    "DEFAULT",
    "RULEBLOCK",
    "RULETABLE",
    "RULE",
    "RANGE",
    "OPTION",
    "OR",
    "TERM",
    "THEN",
    "ACCU",
    "ACT",
    "AND",
    "IF",
    "IS",
    "METHOD",
    "WITH",
    "NOT",
    "LOCK",
    "ENABLED",
];

/// Whether FCL reads `name` as one identifier: an ASCII letter or `_`, then letters, digits
/// and `_`, not a reserved word.
fn fcl_name(name: &str) -> bool {
    name.chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !FCL_RESERVED.iter().any(|r| r.eq_ignore_ascii_case(name))
}

/// Whether FLL reads `name` as one name (`front/fll.rs`: a letter or `_`, then letters,
/// digits, `_` and `.`, not a rule keyword).
fn fll_name(name: &str) -> bool {
    name.chars()
        .next()
        .is_some_and(|c| c.is_alphabetic() || c == '_')
        && name
            .chars()
            .all(|c| c.is_alphanumeric() || c == '_' || c == '.')
        && !["if", "then", "is", "and", "or", "with"].contains(&name)
}

/// The names of `b` (block, variables, terms, named rule blocks) that `ok` rejects, each as a
/// refusal naming it (MATLAB's `.fis` quotes its names, so they may hold spaces or `-`).
fn name_refusals(b: &FunctionBlock, target: &str, ok: fn(&str) -> bool) -> Vec<String> {
    let mut out = Vec::new();
    let mut check = |what: &str, name: &str| {
        if !ok(name) {
            out.push(format!(
                "{what} `{name}` is not a name {target} can read (rename it)"
            ));
        }
    };
    check("function block", &b.name);
    for (_, v) in b.variables.iter() {
        check("variable", &v.name);
        for &t in &v.terms {
            check("term", &b.terms[t].name);
        }
    }
    for (_, rb) in b.rule_blocks.iter() {
        if let Some(n) = &rb.name {
            check("rule block", n);
        }
    }
    out
}

/// Whether a condition uses one of the toolbox's numeric hedges.
fn cond_toolbox_hedge(a: &Antecedent) -> bool {
    match a {
        Antecedent::Is { hedges, .. } => hedges.iter().any(|h| h.is_toolbox()),
        Antecedent::Not { arg } => cond_toolbox_hedge(arg),
        Antecedent::And { lhs, rhs } | Antecedent::Or { lhs, rhs } => {
            cond_toolbox_hedge(lhs) || cond_toolbox_hedge(rhs)
        }
    }
}

/// A refusal for the toolbox's numeric hedges (MF index `k.3`), which only a `.fis` says.
fn toolbox_hedge_refusals(b: &FunctionBlock, target: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (_, rb) in b.rule_blocks.iter() {
        for r in &rb.rules {
            if cond_toolbox_hedge(&r.antecedent)
                || r.consequents
                    .iter()
                    .any(|c| c.hedges.iter().any(|h| h.is_toolbox()))
            {
                out.push(format!(
                    "a rule with the toolbox's numeric hedge (MF index `k.3`: μ³), which {target} \
                     has no hedge for"
                ));
            }
        }
    }
    out.dedup();
    out
}

/// A refusal for each negated conclusion (`Consequent::complement`, a `.fis` negative output
/// index): FCL's and FLL's `out is not x` is `1 − degree` (a hedge on the rule's degree), not the
/// complement of the term, and neither has syntax for that.
fn complement_refusals(b: &FunctionBlock, target: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (_, rb) in b.rule_blocks.iter() {
        for c in rb.rules.iter().flat_map(|r| &r.consequents) {
            if c.complement {
                let refusal = format!(
                    "a negated conclusion on `{}` (the complement 1 − μ of its term `{}`, a \
                     `.fis` negative output index), which {target} has no syntax for (its `not` \
                     in a conclusion is 1 − the rule's degree)",
                    b.variables[c.var].name, b.terms[c.term].name
                );
                // Once per complemented term.
                if !out.contains(&refusal) {
                    out.push(refusal);
                }
            }
        }
    }
    out
}

/// What canonical FCL cannot express: what only an `.fll` says, and names and hedges only a
/// `.fis` can hold.
pub fn fcl_refusals(module: &Module) -> Vec<String> {
    let mut out = Vec::new();
    for b in &module.blocks {
        out.extend(name_refusals(b, "FCL", fcl_name));
        out.extend(toolbox_hedge_refusals(b, "FCL"));
        out.extend(complement_refusals(b, "FCL"));
        for (_, rb) in b.rule_blocks.iter() {
            if !rb.activation.is_general() {
                out.push(format!(
                    "rule block `{}` uses fuzzylite's `{}` activation, which FCL has no syntax for",
                    rb.name.as_deref().unwrap_or("(unnamed)"),
                    activation_text(&rb.activation)
                ));
            }
        }
        for (_, v) in b.variables.iter() {
            if v.lock_range {
                out.push(format!(
                    "input `{}` has `lock-range: true`, which FCL has no syntax for",
                    v.name
                ));
            }
            if let Some(n) = v.defuzz.as_ref().and_then(|d| d.resolution) {
                out.push(format!(
                    "output `{}` has its own resolution {n}; FCL has one `OPTION RESOLUTION` per function block",
                    v.name
                ));
            }
        }
    }
    out
}

fn activation_text(a: &Activation) -> String {
    match *a {
        Activation::General => "General".into(),
        Activation::Proportional => "Proportional".into(),
        Activation::First { n, threshold } => format!("First {n} {}", number(threshold)),
        Activation::Last { n, threshold } => format!("Last {n} {}", number(threshold)),
        Activation::Highest { n } => format!("Highest {n}"),
        Activation::Lowest { n } => format!("Lowest {n}"),
        Activation::Threshold { comparison, value } => {
            format!("Threshold {} {}", comparison.symbol(), number(value))
        }
    }
}

fn tnorm_class(t: TNorm) -> &'static str {
    match t {
        TNorm::Min => "Minimum",
        TNorm::Prod => "AlgebraicProduct",
        TNorm::BoundedDiff => "BoundedDifference",
        TNorm::DrasticProd => "DrasticProduct",
        TNorm::NilpotentMin => "NilpotentMinimum",
        TNorm::HamacherProd => "HamacherProduct",
        TNorm::EinsteinProd => "EinsteinProduct",
    }
}

fn snorm_class(s: SNorm) -> &'static str {
    match s {
        SNorm::Max => "Maximum",
        SNorm::ProbSum => "AlgebraicSum",
        SNorm::BoundedSum => "BoundedSum",
        SNorm::NormalizedSum => "NormalizedSum",
        SNorm::DrasticSum => "DrasticSum",
        SNorm::NilpotentMax => "NilpotentMaximum",
        SNorm::EinsteinSum => "EinsteinSum",
        SNorm::HamacherSum => "HamacherSum",
        SNorm::Sum => "UnboundedSum",
    }
}

/// The `ACCU` an output is aggregated with: its own, else the one of the rule blocks that
/// conclude it (`Err` when they differ).
fn output_accu(
    b: &FunctionBlock,
    h: Handle<Variable>,
    v: &Variable,
) -> Result<Option<SNorm>, String> {
    if let Some(a) = v.defuzz.as_ref().and_then(|d| d.accu) {
        return Ok(Some(a));
    }
    let mut found: Option<SNorm> = None;
    for (_, rb) in b.rule_blocks.iter() {
        let concludes = rb
            .rules
            .iter()
            .any(|r| r.consequents.iter().any(|c| c.var == h));
        if let (true, Some(a)) = (concludes, rb.accu) {
            if found.is_some_and(|f| f != a) {
                return Err(format!(
                    "output `{}` is accumulated differently by two rule blocks",
                    v.name
                ));
            }
            found = Some(a);
        }
    }
    Ok(found)
}

fn one_block<'m>(
    module: &'m Module,
    what: &str,
    refuse: &mut Vec<String>,
) -> Option<&'m FunctionBlock> {
    match module.blocks.as_slice() {
        [b] => Some(b),
        [] => {
            refuse.push("no function block".into());
            None
        }
        _ => {
            refuse.push(format!(
                "{} function blocks: {what} holds one (pick one with `--block`)",
                module.blocks.len()
            ));
            None
        }
    }
}

/// The shape in FLL (`Class p…`), or why FLL cannot hold it.
fn fll_shape(b: &FunctionBlock, t: &Term) -> Result<String, String> {
    let what = |s: &str| format!("term `{}` is {s}, which fuzzylite has no class for", t.name);
    let body = match &t.shape {
        Shape::Cosine {
            center: Value::Const(c),
            width: Value::Const(w),
        } => format!("Cosine {} {}", number(*c), number(*w)),
        Shape::Function { expr } => format!("Function {}", expr_text(b, expr)),
        Shape::Points { .. } => {
            return Err(what(
                "a piecewise-linear points term `(x, μ) …` (fuzzylite's `Discrete` differs at vertical edges)",
            ));
        }
        Shape::Singleton { .. } => return Err(what("an IEC singleton")),
        Shape::Singletons { .. } => return Err(what("a jFuzzyLogic `SINGLETONS` term")),
        Shape::SigmoidDifferenceJ { .. } => return Err(what("a jFuzzyLogic `DSIGM` term")),
        s => class_name_form(s)
            .ok_or_else(|| format!("term `{}` has a parameter that is a variable", t.name))?,
    };
    if t.height != 1.0 {
        if matches!(
            t.shape,
            Shape::Constant { .. } | Shape::Linear { .. } | Shape::Function { .. }
        ) {
            return Err(format!(
                "term `{}` has height {}, which a fuzzylite `{}` cannot carry",
                t.name,
                number(t.height),
                body.split(' ').next().unwrap_or("")
            ));
        }
        return Ok(format!("{body} {}", number(t.height)));
    }
    Ok(body)
}

fn fll_method(m: DefuzzMethod) -> Option<&'static str> {
    Some(match m {
        DefuzzMethod::Cog => "Centroid",
        DefuzzMethod::Coa => "Bisector",
        DefuzzMethod::Lm => "SmallestOfMaximum",
        DefuzzMethod::Rm => "LargestOfMaximum",
        DefuzzMethod::Mm => "MeanOfMaximum",
        DefuzzMethod::Cogs => "WeightedAverage",
        DefuzzMethod::WeightedSum => "WeightedSum",
        DefuzzMethod::Cogf => return None,
    })
}

fn fll_cond(b: &FunctionBlock, a: &Antecedent, top: bool, refuse: &mut Vec<String>) -> String {
    match a {
        Antecedent::Is { var, term, hedges } => {
            let mut s = format!("{} is", b.variables[*var].name);
            for h in hedges {
                s.push(' ');
                s.push_str(&hedge_name(*h).to_ascii_lowercase());
            }
            // `x is any` names no term in FLL: the reader takes the variable's first term.
            let first = b.variables[*var].terms.first() == Some(term);
            if !(hedges.last() == Some(&Hedge::Any) && first) {
                let _ = write!(s, " {}", b.terms[*term].name);
            }
            s
        }
        Antecedent::Not { .. } => {
            refuse.push(
                "a rule with `NOT (condition)`: FLL negates only propositions (`x is not t`)"
                    .into(),
            );
            String::new()
        }
        Antecedent::And { lhs, rhs } | Antecedent::Or { lhs, rhs } => {
            let op = if matches!(a, Antecedent::And { .. }) {
                "and"
            } else {
                "or"
            };
            // Parentheses around every compound operand: the reading is then the same
            // whatever the precedence.
            let side = |x: &Antecedent, r: &mut Vec<String>| match x {
                Antecedent::Is { .. } => fll_cond(b, x, false, r),
                _ => format!("({})", fll_cond(b, x, false, r)),
            };
            let text = format!("{} {op} {}", side(lhs, refuse), side(rhs, refuse));
            let _ = top;
            text
        }
    }
}

/// fuzzylite's FLL, as its `FllExporter` lays it out; `Err` names every construct FLL cannot
/// express.
pub fn to_fll(module: &Module) -> Result<String, Vec<String>> {
    let mut refuse = Vec::new();
    let Some(b) = one_block(module, "an .fll", &mut refuse) else {
        return Err(refuse);
    };
    refuse.extend(name_refusals(b, "FLL", fll_name));
    refuse.extend(toolbox_hedge_refusals(b, "FLL"));
    refuse.extend(complement_refusals(b, "FLL"));
    let mut out = String::new();
    let _ = writeln!(out, "Engine: {}", b.name);
    for (h, v) in b.variables.iter() {
        let input = v.kind == VarKind::Input;
        let _ = writeln!(
            out,
            "{}: {}",
            if input {
                "InputVariable"
            } else {
                "OutputVariable"
            },
            v.name
        );
        let _ = writeln!(out, "  enabled: {}", v.enabled);
        match v.range {
            Some(r) => {
                let _ = writeln!(out, "  range: {} {}", number(r.min), number(r.max));
            }
            None => refuse.push(format!(
                "variable `{}` has no RANGE; every fuzzylite variable has one",
                v.name
            )),
        }
        if input {
            let _ = writeln!(out, "  lock-range: {}", v.lock_range);
        } else {
            let d = v.defuzz.clone().unwrap_or(Defuzz {
                method: None,
                default: DefaultValue::Missing,
                accu: None,
                lock_previous: false,
                lock_range: false,
                resolution: None,
            });
            let _ = writeln!(out, "  lock-range: {}", d.lock_range);
            match output_accu(b, h, v) {
                Ok(a) => {
                    let _ = writeln!(out, "  aggregation: {}", a.map_or("none", snorm_class));
                }
                Err(e) => refuse.push(e),
            }
            match d.method {
                None => out.push_str("  defuzzifier: none\n"),
                Some(m) => match fll_method(m) {
                    Some(name) => {
                        let _ = write!(out, "  defuzzifier: {name}");
                        if m.is_integral()
                            && let Some(n) = d.resolution.or(b.options.resolution)
                        {
                            let _ = write!(out, " {n}");
                        }
                        out.push('\n');
                    }
                    None => refuse.push(format!(
                        "output `{}` uses `METHOD : COGF`, which fuzzylite has no defuzzifier for",
                        v.name
                    )),
                },
            }
            match d.default {
                DefaultValue::Value(x) => {
                    let _ = writeln!(out, "  default: {}", number(x));
                }
                DefaultValue::Missing => out.push_str("  default: nan\n"),
                DefaultValue::Nc => refuse.push(format!(
                    "output `{}` has `DEFAULT := NC` (keep the last value), which FLL cannot say \
                     (`lock-previous` keeps it only when nothing fired)",
                    v.name
                )),
            }
            let _ = writeln!(out, "  lock-previous: {}", d.lock_previous);
        }
        for &t in &v.terms {
            match fll_shape(b, &b.terms[t]) {
                Ok(s) => {
                    let _ = writeln!(out, "  term: {} {s}", b.terms[t].name);
                }
                Err(e) => refuse.push(e),
            }
        }
    }
    for (_, rb) in b.rule_blocks.iter() {
        let _ = writeln!(out, "RuleBlock: {}", rb.name.as_deref().unwrap_or(""));
        let _ = writeln!(out, "  enabled: {}", rb.enabled);
        let _ = writeln!(out, "  conjunction: {}", rb.and.map_or("none", tnorm_class));
        let _ = writeln!(out, "  disjunction: {}", rb.or.map_or("none", snorm_class));
        let _ = writeln!(out, "  implication: {}", rb.act.map_or("none", tnorm_class));
        let _ = writeln!(out, "  activation: {}", activation_text(&rb.activation));
        for r in &rb.rules {
            let mut text = format!(
                "  rule: if {} then ",
                fll_cond(b, &r.antecedent, true, &mut refuse)
            );
            let parts: Vec<String> = r
                .consequents
                .iter()
                .map(|c| {
                    let mut s = format!("{} is", b.variables[c.var].name);
                    for h in &c.hedges {
                        s.push(' ');
                        s.push_str(&hedge_name(*h).to_ascii_lowercase());
                    }
                    let _ = write!(s, " {}", b.terms[c.term].name);
                    s
                })
                .collect();
            text.push_str(&parts.join(" and "));
            let w = r.consequents.first().map_or(1.0, |c| c.weight);
            if r.consequents.iter().any(|c| c.weight != w) {
                refuse.push(
                    "a rule whose conclusions have different weights: an FLL rule has one weight"
                        .into(),
                );
            }
            if w != 1.0 {
                let _ = write!(text, " with {}", number(w));
            }
            out.push_str(&text);
            out.push('\n');
        }
    }
    if refuse.is_empty() {
        Ok(out)
    } else {
        Err(dedup(refuse))
    }
}

fn dedup(mut v: Vec<String>) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    v.retain(|s| seen.insert(s.clone()));
    v
}

/// The MATLAB membership function of a shape, `(name, params)`, or why `.fis` has none.
fn fis_mf(t: &Term, sugeno: bool) -> Result<(&'static str, Vec<f64>), String> {
    let c = |v: &Value| v.as_const();
    let none = |what: &str| {
        format!(
            "term `{}` is {what}, which `.fis` has no membership function for",
            t.name
        )
    };
    if t.height != 1.0 {
        return Err(format!(
            "term `{}` has height {}, which a `.fis` membership function cannot carry",
            t.name,
            number(t.height)
        ));
    }
    let var = || format!("term `{}` has a parameter that is a variable", t.name);
    Ok(match &t.shape {
        Shape::Triangle { a, b, c: cc } => (
            "trimf",
            vec![
                c(a).ok_or_else(var)?,
                c(b).ok_or_else(var)?,
                c(cc).ok_or_else(var)?,
            ],
        ),
        Shape::Trapezoid { a, b, c: cc, d } => (
            "trapmf",
            vec![
                c(a).ok_or_else(var)?,
                c(b).ok_or_else(var)?,
                c(cc).ok_or_else(var)?,
                c(d).ok_or_else(var)?,
            ],
        ),
        Shape::Gaussian { mean, sigma } => (
            "gaussmf",
            vec![c(sigma).ok_or_else(var)?, c(mean).ok_or_else(var)?],
        ),
        Shape::GaussianProduct {
            mean1,
            sigma1,
            mean2,
            sigma2,
        } => ("gauss2mf", vec![*sigma1, *mean1, *sigma2, *mean2]),
        Shape::Bell {
            center,
            width,
            slope,
        } => (
            "gbellmf",
            vec![
                c(width).ok_or_else(var)?,
                c(slope).ok_or_else(var)?,
                c(center).ok_or_else(var)?,
            ],
        ),
        Shape::Sigmoid { inflection, slope } => (
            "sigmf",
            vec![c(slope).ok_or_else(var)?, c(inflection).ok_or_else(var)?],
        ),
        Shape::SigmoidProduct {
            left,
            rising,
            falling,
            right,
        } => ("psigmf", vec![*rising, *left, *falling, *right]),
        Shape::PiShape {
            bottom_left,
            top_left,
            top_right,
            bottom_right,
        } => (
            "pimf",
            vec![*bottom_left, *top_left, *top_right, *bottom_right],
        ),
        Shape::SShape { start, end } => ("smf", vec![*start, *end]),
        Shape::ZShape { start, end } => ("zmf", vec![*start, *end]),
        Shape::Constant { value } if sugeno => ("constant", vec![*value]),
        Shape::Linear {
            coefficients,
            constant,
        } if sugeno => {
            let mut all = coefficients.clone();
            all.push(*constant);
            ("linear", all)
        }
        // MATLAB's `dsigmf` is the absolute difference too (fis.c, `dsigmf.m`); the toolkit
        // reads it clamped to [0, 1], its `octave` profile.
        Shape::SigmoidDifference {
            left,
            rising,
            falling,
            right,
        } => ("dsigmf", vec![*rising, *left, *falling, *right]),
        Shape::Cosine { .. } => return Err(none("a `Cosine`")),
        Shape::Rectangle { .. } => return Err(none("a `Rectangle`")),
        Shape::Discrete { .. } | Shape::Points { .. } => {
            return Err(none("a points / `Discrete` term"));
        }
        Shape::Singleton { .. } | Shape::Singletons { .. } => return Err(none("a singleton")),
        Shape::Spike { .. } => return Err(none("a `Spike`")),
        Shape::Binary { .. } => return Err(none("a `Binary`")),
        Shape::Concave { .. } => return Err(none("a `Concave`")),
        Shape::Ramp { .. } => return Err(none("a `Ramp`")),
        Shape::Arc { .. } => return Err(none("an `Arc`")),
        Shape::SemiEllipse { .. } => return Err(none("a `SemiEllipse`")),
        Shape::SigmoidDifferenceJ { .. } => return Err(none("a jFuzzyLogic `DSIGM`")),
        Shape::Function { .. } => return Err(none("a `Function` formula")),
        Shape::Constant { .. } | Shape::Linear { .. } => {
            return Err(none("a Takagi-Sugeno term on a Mamdani output"));
        }
    })
}

fn fis_nums(v: &[f64]) -> String {
    v.iter().map(|x| number(*x)).collect::<Vec<_>>().join(" ")
}

/// Flattens a condition into `(connective, propositions)`: one connective only.
fn flat<'a>(a: &'a Antecedent, out: &mut Vec<&'a Antecedent>, conn: &mut Option<bool>) -> bool {
    match a {
        Antecedent::Is { .. } => {
            out.push(a);
            true
        }
        Antecedent::And { lhs, rhs } | Antecedent::Or { lhs, rhs } => {
            let and = matches!(a, Antecedent::And { .. });
            if conn.is_some_and(|c| c != and) {
                return false;
            }
            *conn = Some(and);
            flat(lhs, out, conn) && flat(rhs, out, conn)
        }
        Antecedent::Not { .. } => false,
    }
}

/// MATLAB's Fuzzy Logic Toolbox `.fis` (Version 2.0); `Err` names every construct it cannot
/// express.
pub fn to_fis(module: &Module) -> Result<String, Vec<String>> {
    let mut refuse = Vec::new();
    let Some(b) = one_block(module, "a .fis", &mut refuse) else {
        return Err(refuse);
    };
    let rb = match b.rule_blocks.as_slice() {
        [] => None,
        [rb] => Some(rb),
        _ => {
            refuse.push(format!(
                "{} rule blocks: a `.fis` has one rule list",
                b.rule_blocks.len()
            ));
            None
        }
    };
    let outputs: Vec<(Handle<Variable>, &Variable)> = b.outputs().collect();
    let inputs: Vec<(Handle<Variable>, &Variable)> = b.inputs().collect();
    let weighted = |v: &Variable| {
        v.defuzz
            .as_ref()
            .and_then(|d| d.method)
            .is_some_and(|m| !m.is_integral())
    };
    let sugeno = outputs.first().is_some_and(|(_, v)| weighted(v));
    if outputs.iter().any(|(_, v)| weighted(v) != sugeno) {
        refuse.push(
            "weighted and integral outputs in one system: a `.fis` is Mamdani or Sugeno".into(),
        );
    }
    if b.options.resolution.is_some() {
        refuse.push(
            "`OPTION RESOLUTION`: a `.fis` has no resolution (evalfis samples 101 points)".into(),
        );
    }
    let mut agg: Option<Option<SNorm>> = None;
    let mut defuzz: Option<DefuzzMethod> = None;
    // An output whose file names no ACCU is aggregated as its own profile decides (resolve):
    // a `.fis` must name one, and writing `max` for fuzzylite's summed Sugeno output would
    // mean less (fuzzylite's own FIS exporter does that).
    let own = Semantics::from(module.dialect);
    let (resolved, findings) = crate::resolve::resolve_all(
        b,
        &crate::resolve::Options {
            semantics: own,
            resolution: None,
        },
    );
    for (oi, &(h, v)) in outputs.iter().enumerate() {
        let d = v.defuzz.as_ref();
        let accu = output_accu(b, h, v).map(|a| {
            a.or_else(|| {
                let no_default = findings.iter().any(|f| {
                    f.code == crate::codes::NO_ACCU && f.message.contains(&format!("`{}`", v.name))
                });
                if no_default {
                    refuse.push(format!(
                        "output `{}` has no ACCU and its profile gives none: a `.fis` names its \
                         AggMethod",
                        v.name
                    ));
                }
                resolved
                    .rule_blocks
                    .iter()
                    .find_map(|rb| rb.accu[oi])
                    .filter(|_| !no_default)
            })
        });
        match accu {
            Ok(a) => {
                if agg.is_some_and(|x| x != a) {
                    refuse
                        .push("outputs aggregated differently: a `.fis` has one AggMethod".into());
                }
                agg = Some(a);
            }
            Err(e) => refuse.push(e),
        }
        let m = d.and_then(|d| d.method);
        if let Some(m) = m {
            if defuzz.is_some_and(|x| x != m) {
                refuse
                    .push("outputs defuzzified differently: a `.fis` has one DefuzzMethod".into());
            }
            defuzz = Some(m);
        }
        if let Some(d) = d {
            if let DefaultValue::Value(x) = d.default
                && !x.is_nan()
            {
                refuse.push(format!(
                    "output `{}` has `DEFAULT := {}`: a `.fis` has no default value",
                    v.name,
                    number(x)
                ));
            }
            if d.default == DefaultValue::Nc || d.lock_previous {
                refuse.push(format!(
                    "output `{}` keeps its last value (NC / lock-previous): a `.fis` cannot say so",
                    v.name
                ));
            }
            if d.lock_range {
                refuse.push(format!(
                    "output `{}` has `LOCK : RANGE`: a `.fis` cannot say so",
                    v.name
                ));
            }
            if d.resolution.is_some() {
                refuse.push(format!(
                    "output `{}` has its own resolution: a `.fis` has none",
                    v.name
                ));
            }
        }
    }
    for (_, v) in b.variables.iter() {
        if !v.enabled {
            refuse.push(format!(
                "variable `{}` is disabled: a `.fis` cannot say so",
                v.name
            ));
        }
        if v.lock_range {
            refuse.push(format!(
                "input `{}` has `lock-range: true`: a `.fis` cannot say so",
                v.name
            ));
        }
    }
    let and_name = |t: Option<TNorm>, r: &mut Vec<String>, what: &str| match t {
        None | Some(TNorm::Min) => "min",
        Some(TNorm::Prod) => "prod",
        Some(other) => {
            r.push(format!(
                "the {what} `{}`: a `.fis` has `min` and `prod`",
                crate::fmt::tnorm_name(other)
            ));
            "min"
        }
    };
    let or_name = |s: Option<SNorm>, r: &mut Vec<String>, what: &str| match s {
        None | Some(SNorm::Max) => "max",
        Some(SNorm::ProbSum) => "probor",
        Some(SNorm::Sum) if what == "aggregation" => "sum",
        Some(other) => {
            r.push(format!(
                "the {what} `{}`: a `.fis` has `max`, `probor`{}",
                crate::fmt::snorm_name(other),
                if what == "aggregation" {
                    " and `sum`"
                } else {
                    ""
                }
            ));
            "max"
        }
    };
    let and_m = and_name(rb.and_then(|r| r.and), &mut refuse, "AND");
    let or_m = or_name(rb.and_then(|r| r.or), &mut refuse, "OR");
    let imp_m = and_name(rb.and_then(|r| r.act), &mut refuse, "implication");
    let agg_m = or_name(agg.flatten(), &mut refuse, "aggregation");
    if let Some(rb) = rb {
        if !rb.enabled {
            refuse.push("a disabled rule block: a `.fis` cannot say so".into());
        }
        if !rb.activation.is_general() {
            refuse.push(format!(
                "fuzzylite's `{}` activation: a `.fis` fires every rule",
                activation_text(&rb.activation)
            ));
        }
    }
    let defuzz_m = match defuzz {
        None | Some(DefuzzMethod::Cog) => "centroid",
        Some(DefuzzMethod::Coa) => "bisector",
        Some(DefuzzMethod::Mm) => "mom",
        Some(DefuzzMethod::Lm) => "som",
        Some(DefuzzMethod::Rm) => "lom",
        Some(DefuzzMethod::Cogs) => "wtaver",
        Some(DefuzzMethod::WeightedSum) => "wtsum",
        Some(DefuzzMethod::Cogf) => {
            refuse.push("`METHOD : COGF`: a `.fis` has no such method".into());
            "centroid"
        }
    };
    let n_rules = rb.map_or(0, |r| r.rules.len());
    let mut out = String::new();
    let _ = writeln!(out, "[System]");
    let _ = writeln!(out, "Name='{}'", b.name);
    let _ = writeln!(out, "Type='{}'", if sugeno { "sugeno" } else { "mamdani" });
    let _ = writeln!(out, "Version=2.0");
    let _ = writeln!(out, "NumInputs={}", inputs.len());
    let _ = writeln!(out, "NumOutputs={}", outputs.len());
    let _ = writeln!(out, "NumRules={n_rules}");
    let _ = writeln!(out, "AndMethod='{and_m}'");
    let _ = writeln!(out, "OrMethod='{or_m}'");
    let _ = writeln!(out, "ImpMethod='{imp_m}'");
    let _ = writeln!(out, "AggMethod='{agg_m}'");
    let _ = writeln!(out, "DefuzzMethod='{defuzz_m}'");
    for (section, vars) in [("Input", &inputs), ("Output", &outputs)] {
        for (k, (_, v)) in vars.iter().enumerate() {
            let _ = writeln!(out, "\n[{section}{}]", k + 1);
            let _ = writeln!(out, "Name='{}'", v.name);
            match v.range {
                Some(r) => {
                    let _ = writeln!(out, "Range=[{} {}]", number(r.min), number(r.max));
                }
                None => refuse.push(format!(
                    "variable `{}` has no RANGE: a `.fis` needs one",
                    v.name
                )),
            }
            let _ = writeln!(out, "NumMFs={}", v.terms.len());
            for (i, &t) in v.terms.iter().enumerate() {
                let term = &b.terms[t];
                match fis_mf(term, section == "Output" && sugeno) {
                    Ok((name, params)) => {
                        let _ = writeln!(
                            out,
                            "MF{}='{}':'{name}',[{}]",
                            i + 1,
                            term.name,
                            fis_nums(&params)
                        );
                    }
                    Err(e) => refuse.push(e),
                }
            }
        }
    }
    out.push_str("\n[Rules]\n");
    for r in rb.map_or(&[][..], |rb| &rb.rules[..]) {
        let mut props = Vec::new();
        let mut conn = None;
        if !flat(&r.antecedent, &mut props, &mut conn) {
            refuse.push(
                "a rule that mixes `and` and `or` or negates a condition: a `.fis` rule has one \
                 connective over propositions"
                    .into(),
            );
            continue;
        }
        let mut cells = vec![0f64; inputs.len()];
        let mut ok = true;
        for p in props {
            let Antecedent::Is { var, term, hedges } = p else {
                continue;
            };
            let Some(k) = inputs.iter().position(|(h, _)| h == var) else {
                refuse.push(
                    "a condition on an output variable: a `.fis` rule reads inputs only".into(),
                );
                ok = false;
                continue;
            };
            let idx = b.variables[*var]
                .terms
                .iter()
                .position(|t| t == term)
                .map_or(0, |i| i + 1);
            // The reader's hedges, written back: `k.2` μ², `k.05` √μ, `k.3` μ³ …
            let (neg, rest) = match hedges.as_slice() {
                [Hedge::Not, rest @ ..] => (true, rest),
                rest => (false, rest),
            };
            let tenths = match rest {
                [] => Some(0),
                [Hedge::Very] => Some(20),
                [Hedge::Somewhat] => Some(5),
                [Hedge::Power(n)] => Some(*n),
                _ => None,
            };
            let Some(tenths) = tenths else {
                refuse.push(format!(
                    "the hedge `{}` in a condition: a `.fis` rule has NOT (a negative index) and \
                     the toolkit's powers (`k.2`, `k.05`, `k.3`, …)",
                    rest.iter()
                        .map(|h| hedge_name(*h))
                        .collect::<Vec<_>>()
                        .join(" ")
                ));
                ok = false;
                continue;
            };
            if cells[k] != 0.0 {
                refuse.push(format!(
                    "a rule that names input `{}` twice: a `.fis` rule has one cell per input",
                    b.variables[*var].name
                ));
                ok = false;
            }
            let v = idx as f64 + f64::from(tenths) / 100.0;
            cells[k] = if neg { -v } else { v };
        }
        let mut outs = vec![0f64; outputs.len()];
        for c in &r.consequents {
            let Some(k) = outputs.iter().position(|(h, _)| *h == c.var) else {
                continue;
            };
            let idx = b.variables[c.var]
                .terms
                .iter()
                .position(|t| *t == c.term)
                .map_or(0, |i| i + 1);
            // A Sugeno conclusion's hedge acts on the rule's degree, as the IR's does: the
            // toolkit's `degree ^ (1 / h)`. MATLAB's negative output index complements a
            // Mamdani output MF (`Consequent::complement`; an error on a Sugeno one): not the
            // IR's NOT, which is refused here like any other hedge on the degree.
            let tenths = match c.hedges.as_slice() {
                [] => Some(0),
                [Hedge::Very] if sugeno => Some(5),
                [Hedge::Somewhat] if sugeno => Some(20),
                [Hedge::Root(n)] if sugeno => Some(*n),
                _ => None,
            };
            let Some(tenths) = tenths else {
                refuse.push(format!(
                    "the hedge `{}` in a conclusion: a `.fis` conclusion has only the toolkit's \
                     powers of a Sugeno rule's degree",
                    c.hedges
                        .iter()
                        .map(|h| hedge_name(*h))
                        .collect::<Vec<_>>()
                        .join(" ")
                ));
                ok = false;
                continue;
            };
            if c.complement && sugeno {
                refuse.push(format!(
                    "a negated conclusion on the weighted output `{}`: fis.c rejects a Sugeno \
                     NOT consequent",
                    b.variables[c.var].name
                ));
                ok = false;
            }
            if outs[k] != 0.0 {
                refuse.push("a rule that concludes one output twice".into());
                ok = false;
            }
            let v = idx as f64 + f64::from(tenths) / 100.0;
            outs[k] = if c.complement { -v } else { v };
        }
        let w = r.consequents.first().map_or(1.0, |c| c.weight);
        if r.consequents.iter().any(|c| c.weight != w) {
            refuse.push(
                "a rule whose conclusions have different weights: a `.fis` rule has one".into(),
            );
            ok = false;
        }
        if !ok {
            continue;
        }
        let join = |v: &[f64]| v.iter().map(|x| number(*x)).collect::<Vec<_>>().join(" ");
        let _ = writeln!(
            out,
            "{}, {} ({}) : {}",
            join(&cells),
            join(&outs),
            number(w),
            if conn == Some(false) { 2 } else { 1 }
        );
    }
    if refuse.is_empty() {
        Ok(out)
    } else {
        Err(dedup(refuse))
    }
}
