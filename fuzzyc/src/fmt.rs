//! The canonical writer: any [`Module`] back to IEC 61131-7 FCL (`fuzzyc fmt`).
//!
//! The output reads back to the same IR (spans and dialect aside), so it is the migration path
//! from the peer dialects. The layout is fixed — one statement per line, four-space indents,
//! upper-case keywords, lower-case hedges — so `fuzzyc fmt --check` can tell formatted files
//! apart.
//!
//! Shapes are written with their jFuzzyLogic/IEC keyword and the IR's normalised parameters
//! mapped back to that keyword's order (`Bell` → `GBELL width slope center`, `Sigmoid` →
//! `SIGM slope inflection`, `Cosine` → `COSINE width/2 center`). Shapes that have no IEC or
//! jFuzzyLogic keyword (fuzzylite's `Ramp`, `SShape`, `Concave` …), and terms whose height is
//! not 1, are written with fuzzylite's class name, parameter order and trailing height, which
//! the iec dialect accepts too. Rules without a number (expanded rule tables) are written back
//! as `RULETABLE`s.
//!
//! jFuzzyLogic accepts a rule number used twice in one rule block (W0010); iec does not
//! (E0105). The writer keeps the first use and gives each later one the next number above the
//! block's largest, in order ([`renumberings`] lists them so `fuzzyc fmt` can say so). A rule
//! block without a name (fuzzylite writes them; iec warns, W0008) is given one, `rules`, or
//! `rules2`, `rules3` … where that is taken ([`namings`] lists them). Those are the two places
//! where the output's IR differs from the input's.

use crate::ir::{
    Antecedent, BinOp, Consequent, DefaultValue, Defuzz, DefuzzMethod, Expr, Func, FunctionBlock,
    Handle, Hedge, Module, Rule, RuleBlock, SNorm, Shape, TNorm, Term, Value, VarKind, Variable,
};
use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;

const INDENT: &str = "    ";

/// Writes `module` as canonical IEC FCL.
pub fn to_iec(module: &Module) -> String {
    let mut out = String::new();
    for (i, block) in module.blocks.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        write_block(&mut out, block);
    }
    out
}

/// Formats a number so that it parses back to the same `f64`: the shortest round-trip decimal,
/// switching to exponent form for very large or small magnitudes; `nan`, `inf`, `-inf`.
pub fn number(value: f64) -> String {
    if value.is_nan() {
        return "nan".into();
    }
    if value.is_infinite() {
        return if value > 0.0 { "inf" } else { "-inf" }.into();
    }
    let plain = format!("{value}");
    if plain.len() > 16 {
        format!("{value:e}")
    } else {
        plain
    }
}

fn write_block(out: &mut String, block: &FunctionBlock) {
    let _ = writeln!(out, "FUNCTION_BLOCK {}", block.name);
    for (kind, keyword) in [
        (VarKind::Input, "VAR_INPUT"),
        (VarKind::Output, "VAR_OUTPUT"),
    ] {
        let vars: Vec<&Variable> = block
            .variables
            .iter()
            .map(|(_, v)| v)
            .filter(|v| v.kind == kind)
            .collect();
        if vars.is_empty() {
            continue;
        }
        let _ = writeln!(out, "\n{keyword}");
        for var in vars {
            let _ = write!(out, "{INDENT}{} : REAL;", var.name);
            if let Some(range) = var.range {
                let _ = write!(
                    out,
                    " RANGE := ({} .. {});",
                    number(range.min),
                    number(range.max)
                );
            }
            out.push('\n');
        }
        out.push_str("END_VAR\n");
    }
    // Sections in the order their terms were declared, so the term arena reads back the same.
    let mut sections: Vec<&Variable> = block.variables.iter().map(|(_, v)| v).collect();
    sections.sort_by_key(|v| v.terms.first().map_or(usize::MAX, |t| t.index()));
    for var in sections {
        match var.kind {
            VarKind::Input => {
                if var.terms.is_empty() && var.enabled {
                    continue;
                }
                let _ = writeln!(out, "\nFUZZIFY {}", var.name);
                write_terms(out, block, var);
                if !var.enabled {
                    let _ = writeln!(out, "{INDENT}ENABLED : FALSE;");
                }
                out.push_str("END_FUZZIFY\n");
            }
            VarKind::Output => {
                if var.terms.is_empty() && var.enabled && var.defuzz.is_none() {
                    continue;
                }
                let _ = writeln!(out, "\nDEFUZZIFY {}", var.name);
                write_terms(out, block, var);
                if let Some(defuzz) = &var.defuzz {
                    write_defuzz(out, defuzz);
                }
                if !var.enabled {
                    let _ = writeln!(out, "{INDENT}ENABLED : FALSE;");
                }
                out.push_str("END_DEFUZZIFY\n");
            }
        }
    }
    let given: HashMap<usize, String> = block_namings(block).into_iter().collect();
    for (index, (_, rule_block)) in block.rule_blocks.iter().enumerate() {
        let name = rule_block
            .name
            .as_deref()
            .or_else(|| given.get(&index).map(String::as_str))
            .unwrap_or_default();
        write_rule_block(out, block, rule_block, name);
    }
    if let Some(resolution) = block.options.resolution {
        let _ = writeln!(
            out,
            "\nOPTION\n{INDENT}RESOLUTION := {resolution};\nEND_OPTION"
        );
    }
    out.push_str("\nEND_FUNCTION_BLOCK\n");
}

fn write_terms(out: &mut String, block: &FunctionBlock, var: &Variable) {
    for &handle in &var.terms {
        let term = &block.terms[handle];
        let _ = writeln!(
            out,
            "{INDENT}TERM {} := {};",
            term.name,
            shape_text(block, term)
        );
    }
}

fn write_defuzz(out: &mut String, defuzz: &Defuzz) {
    if let Some(method) = defuzz.method {
        let _ = writeln!(out, "{INDENT}METHOD : {};", method_name(method));
    }
    match defuzz.default {
        DefaultValue::Missing => {}
        DefaultValue::Nc => {
            let _ = writeln!(out, "{INDENT}DEFAULT := NC;");
        }
        DefaultValue::Value(v) => {
            let _ = writeln!(out, "{INDENT}DEFAULT := {};", number(v));
        }
    }
    if let Some(accu) = defuzz.accu {
        let _ = writeln!(out, "{INDENT}ACCU : {};", snorm_name(accu));
    }
    let locks: Vec<&str> = [
        (defuzz.lock_previous, "PREVIOUS"),
        (defuzz.lock_range, "RANGE"),
    ]
    .into_iter()
    .filter_map(|(on, name)| on.then_some(name))
    .collect();
    if !locks.is_empty() {
        let _ = writeln!(out, "{INDENT}LOCK : {};", locks.join(", "));
    }
}

fn value(block: &FunctionBlock, value: Value) -> String {
    match value {
        Value::Const(v) => number(v),
        Value::Var(h) => block.variables[h].name.clone(),
    }
}

fn nums(values: &[f64]) -> String {
    values
        .iter()
        .map(|&v| number(v))
        .collect::<Vec<_>>()
        .join(" ")
}

fn points(pairs: impl Iterator<Item = (String, String)>) -> String {
    pairs
        .map(|(x, y)| format!("({x}, {y})"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The fuzzylite class-name spelling of a shape whose parameters are all constants
/// (`Triangle a b c`), when fuzzylite has one.
pub(crate) fn class_name_form(shape: &Shape) -> Option<String> {
    let c = |v: &Value| v.as_const();
    Some(match shape {
        Shape::Triangle { a, b, c: cc } => format!("Triangle {}", nums(&[c(a)?, c(b)?, c(cc)?])),
        Shape::Trapezoid { a, b, c: cc, d } => {
            format!("Trapezoid {}", nums(&[c(a)?, c(b)?, c(cc)?, c(d)?]))
        }
        Shape::Gaussian { mean, sigma } => format!("Gaussian {}", nums(&[c(mean)?, c(sigma)?])),
        Shape::GaussianProduct {
            mean1,
            sigma1,
            mean2,
            sigma2,
        } => format!(
            "GaussianProduct {}",
            nums(&[*mean1, *sigma1, *mean2, *sigma2])
        ),
        Shape::Bell {
            center,
            width,
            slope,
        } => format!("Bell {}", nums(&[c(center)?, c(width)?, c(slope)?])),
        Shape::Sigmoid { inflection, slope } => {
            format!("Sigmoid {}", nums(&[c(inflection)?, c(slope)?]))
        }
        // `Cosine` would read as jFuzzyLogic's `COSINE` (keywords are case-insensitive).
        Shape::Cosine { .. } => return None,
        Shape::Discrete { points } => format!(
            "Discrete {}",
            nums(&points.iter().flat_map(|&(x, y)| [x, y]).collect::<Vec<_>>())
        ),
        Shape::Rectangle { start, end } => format!("Rectangle {}", nums(&[*start, *end])),
        Shape::SigmoidDifference {
            left,
            rising,
            falling,
            right,
        } => format!(
            "SigmoidDifference {}",
            nums(&[*left, *rising, *falling, *right])
        ),
        Shape::SigmoidProduct {
            left,
            rising,
            falling,
            right,
        } => format!(
            "SigmoidProduct {}",
            nums(&[*left, *rising, *falling, *right])
        ),
        Shape::PiShape {
            bottom_left,
            top_left,
            top_right,
            bottom_right,
        } => format!(
            "PiShape {}",
            nums(&[*bottom_left, *top_left, *top_right, *bottom_right])
        ),
        Shape::Spike { center, width } => format!("Spike {}", nums(&[*center, *width])),
        Shape::Binary { start, direction } => format!("Binary {}", nums(&[*start, *direction])),
        Shape::Concave { inflection, end } => format!("Concave {}", nums(&[*inflection, *end])),
        Shape::Ramp { start, end } => format!("Ramp {}", nums(&[*start, *end])),
        Shape::SShape { start, end } => format!("SShape {}", nums(&[*start, *end])),
        Shape::ZShape { start, end } => format!("ZShape {}", nums(&[*start, *end])),
        Shape::Arc { start, end } => format!("Arc {}", nums(&[*start, *end])),
        Shape::SemiEllipse { start, end } => format!("SemiEllipse {}", nums(&[*start, *end])),
        Shape::Constant { value } => format!("Constant {}", number(*value)),
        Shape::Linear {
            coefficients,
            constant,
        } => {
            let mut all = coefficients.clone();
            all.push(*constant);
            format!("Linear {}", nums(&all))
        }
        Shape::Points { .. }
        | Shape::Singleton { .. }
        | Shape::Singletons { .. }
        | Shape::SigmoidDifferenceJ { .. }
        | Shape::Function { .. } => return None,
    })
}

fn shape_text(block: &FunctionBlock, term: &Term) -> String {
    let v = |x: &Value| value(block, *x);
    let keyword_form = match &term.shape {
        Shape::Points { points: pts } => Some(points(pts.iter().map(|(x, y)| (v(x), v(y))))),
        Shape::Singleton { x } => Some(v(x)),
        Shape::Singletons { points: pts } => Some(format!(
            "SINGLETONS {}",
            points(pts.iter().map(|&(x, y)| (number(x), number(y))))
        )),
        Shape::Triangle { a, b, c } => Some(format!("TRIAN {} {} {}", v(a), v(b), v(c))),
        Shape::Trapezoid { a, b, c, d } => {
            Some(format!("TRAPE {} {} {} {}", v(a), v(b), v(c), v(d)))
        }
        Shape::Gaussian { mean, sigma } => Some(format!("GAUSS {} {}", v(mean), v(sigma))),
        Shape::GaussianProduct {
            mean1,
            sigma1,
            mean2,
            sigma2,
        } => Some(format!(
            "GAUSS2 {}",
            nums(&[*mean1, *sigma1, *mean2, *sigma2])
        )),
        Shape::Bell {
            center,
            width,
            slope,
        } => Some(format!("GBELL {} {} {}", v(width), v(slope), v(center))),
        Shape::Sigmoid { inflection, slope } => {
            Some(format!("SIGM {} {}", v(slope), v(inflection)))
        }
        Shape::SigmoidDifferenceJ {
            slope1,
            inflection1,
            slope2,
            inflection2,
        } => Some(format!(
            "DSIGM {}",
            nums(&[*slope1, *inflection1, *slope2, *inflection2])
        )),
        Shape::Cosine { center, width } => {
            let half = match width {
                Value::Const(w) => number(w / 2.0),
                // A variable width cannot be halved in the text; the front end only produces
                // this from jFuzzyLogic's `COSINE var c`, which is already a half width.
                Value::Var(_) => v(width),
            };
            Some(format!("COSINE {half} {}", v(center)))
        }
        Shape::Function { expr } => Some(format!("FUNCTION {}", expr_text(block, expr))),
        _ => None,
    };
    if term.height != 1.0
        && let Some(form) = class_name_form(&term.shape)
    {
        return format!("{form} {}", number(term.height));
    }
    keyword_form
        .or_else(|| class_name_form(&term.shape))
        .unwrap_or_default()
}

pub(crate) fn expr_text(block: &FunctionBlock, expr: &Expr) -> String {
    fn atom(block: &FunctionBlock, expr: &Expr) -> String {
        match expr {
            Expr::Num { value } if *value >= 0.0 || value.is_nan() => number(*value),
            Expr::Var { .. } | Expr::Call { .. } => expr_text(block, expr),
            _ => format!("({})", expr_text(block, expr)),
        }
    }
    match expr {
        Expr::Num { value } => number(*value),
        Expr::Var { var } => block.variables[*var].name.clone(),
        Expr::Neg { arg } => format!("-{}", atom(block, arg)),
        Expr::Binary { op, lhs, rhs } => {
            let op = match op {
                BinOp::Add => "+",
                BinOp::Sub => "-",
                BinOp::Mul => "*",
                BinOp::Div => "/",
                BinOp::Rem => "%",
                BinOp::Pow => "^",
            };
            format!("{} {op} {}", atom(block, lhs), atom(block, rhs))
        }
        Expr::Call { func, args } => {
            let args: Vec<String> = args.iter().map(|a| expr_text(block, a)).collect();
            format!("{}({})", func_name(*func), args.join(", "))
        }
    }
}

fn func_name(func: Func) -> &'static str {
    match func {
        Func::Sin => "sin",
        Func::Cos => "cos",
        Func::Tan => "tan",
        Func::Asin => "asin",
        Func::Acos => "acos",
        Func::Atan => "atan",
        Func::Atan2 => "atan2",
        Func::Sinh => "sinh",
        Func::Cosh => "cosh",
        Func::Tanh => "tanh",
        Func::Exp => "exp",
        Func::Log => "log",
        Func::Log10 => "log10",
        Func::Sqrt => "sqrt",
        Func::Abs => "abs",
        Func::Floor => "floor",
        Func::Ceil => "ceil",
        Func::Round => "round",
        Func::Pow => "pow",
        Func::Fmod => "fmod",
        Func::Min => "min",
        Func::Max => "max",
        Func::Eq => "eq",
        Func::Neq => "neq",
        Func::Lt => "lt",
        Func::Le => "le",
        Func::Gt => "gt",
        Func::Ge => "ge",
    }
}

/// The IEC spelling of a defuzzification method (`COGSS` is fuzzylite's `WeightedSum`).
pub fn method_name(method: DefuzzMethod) -> &'static str {
    match method {
        DefuzzMethod::Cog => "COG",
        DefuzzMethod::Cogs => "COGS",
        DefuzzMethod::Cogf => "COGF",
        DefuzzMethod::Coa => "COA",
        DefuzzMethod::Lm => "LM",
        DefuzzMethod::Rm => "RM",
        DefuzzMethod::Mm => "MM",
        DefuzzMethod::WeightedSum => "COGSS",
    }
}

/// The IEC spelling of a t-norm.
pub fn tnorm_name(norm: TNorm) -> &'static str {
    match norm {
        TNorm::Min => "MIN",
        TNorm::Prod => "PROD",
        TNorm::BoundedDiff => "BDIF",
        TNorm::DrasticProd => "DMIN",
        TNorm::NilpotentMin => "NIPMIN",
        TNorm::HamacherProd => "HAMACHER",
        TNorm::EinsteinProd => "EPROD",
    }
}

/// The IEC spelling of an s-norm (`ASUM` for the probabilistic sum, `ESUM` for Einstein's).
pub fn snorm_name(norm: SNorm) -> &'static str {
    match norm {
        SNorm::Max => "MAX",
        SNorm::ProbSum => "ASUM",
        SNorm::BoundedSum => "BSUM",
        SNorm::NormalizedSum => "NSUM",
        SNorm::DrasticSum => "DMAX",
        SNorm::NilpotentMax => "NIPMAX",
        SNorm::EinsteinSum => "ESUM",
        SNorm::HamacherSum => "HSUM",
        SNorm::Sum => "SUM",
    }
}

pub(crate) fn hedge_name(hedge: Hedge) -> &'static str {
    match hedge {
        Hedge::Not => "NOT",
        Hedge::Very => "very",
        Hedge::Somewhat => "somewhat",
        Hedge::Extremely => "extremely",
        Hedge::Seldom => "seldom",
        Hedge::Any => "any",
        // Only a `.fis` says these; the writers of FCL and FLL refuse them first.
        Hedge::Power(_) => "power",
        Hedge::Root(_) => "root",
    }
}

/// A rule block without a name, and the name `fmt` writes for it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Naming {
    /// The function block.
    pub block: String,
    /// The rule block's index in [`FunctionBlock::rule_blocks`].
    pub index: usize,
    /// The name written.
    pub name: String,
}

/// Every unnamed rule block [`to_iec`] names, in source order.
pub fn namings(module: &Module) -> Vec<Naming> {
    module
        .blocks
        .iter()
        .flat_map(|block| {
            block_namings(block)
                .into_iter()
                .map(|(index, name)| Naming {
                    block: block.name.clone(),
                    index,
                    name,
                })
        })
        .collect()
}

/// `(index, name)` for each unnamed rule block of `block`: `rules`, then `rules2`, `rules3` …,
/// skipping the names its other rule blocks have (case-insensitively, as FCL compares them).
fn block_namings(block: &FunctionBlock) -> Vec<(usize, String)> {
    let mut taken: HashSet<String> = block
        .rule_blocks
        .iter()
        .filter_map(|(_, rb)| rb.name.as_ref().map(|n| n.to_ascii_lowercase()))
        .collect();
    let mut next = 1;
    let mut out = Vec::new();
    for (index, (_, rb)) in block.rule_blocks.iter().enumerate() {
        if rb.name.is_some() {
            continue;
        }
        let name = loop {
            let candidate = if next == 1 {
                "rules".to_owned()
            } else {
                format!("rules{next}")
            };
            next += 1;
            if taken.insert(candidate.clone()) {
                break candidate;
            }
        };
        out.push((index, name));
    }
    out
}

/// A rule whose number `fmt` changes because an earlier rule in its block already uses it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Renumbering {
    /// The function block.
    pub block: String,
    /// The rule block's name, if it has one.
    pub rule_block: Option<String>,
    /// The rule's index in [`RuleBlock::rules`].
    pub index: usize,
    /// The number in the source.
    pub from: u32,
    /// The number `fmt` writes.
    pub to: u32,
}

/// Every rule number [`to_iec`] changes, in source order.
pub fn renumberings(module: &Module) -> Vec<Renumbering> {
    let mut all = Vec::new();
    for block in module.blocks.iter() {
        for (_, rb) in block.rule_blocks.iter() {
            for (index, from, to) in duplicate_numbers(rb) {
                all.push(Renumbering {
                    block: block.name.clone(),
                    rule_block: rb.name.clone(),
                    index,
                    from,
                    to,
                });
            }
        }
    }
    all
}

/// `(index, number, new number)` for each later use of a number already used in `rb`.
fn duplicate_numbers(rb: &RuleBlock) -> Vec<(usize, u32, u32)> {
    let mut seen = HashSet::new();
    let mut next = rb.rules.iter().filter_map(|r| r.number).max().unwrap_or(0);
    let mut changes = Vec::new();
    for (index, rule) in rb.rules.iter().enumerate() {
        if let Some(n) = rule.number
            && !seen.insert(n)
        {
            // Saturating: a block whose largest number is u32::MAX keeps the duplicate, and the
            // output then fails to read back with E0105 rather than wrapping silently.
            next = next.saturating_add(1);
            changes.push((index, n, next));
        }
    }
    changes
}

fn write_rule_block(out: &mut String, block: &FunctionBlock, rb: &RuleBlock, name: &str) {
    let _ = writeln!(out, "\nRULEBLOCK {name}");
    if let Some(and) = rb.and {
        let _ = writeln!(out, "{INDENT}AND : {};", tnorm_name(and));
    }
    if let Some(or) = rb.or {
        let _ = writeln!(out, "{INDENT}OR : {};", snorm_name(or));
    }
    if let Some(act) = rb.act {
        let _ = writeln!(out, "{INDENT}ACT : {};", tnorm_name(act));
    }
    match rb.accu {
        Some(accu) => {
            let _ = writeln!(out, "{INDENT}ACCU : {};", snorm_name(accu));
        }
        // An output of this block has no ACCU here or in its DEFUZZIFY (Takagi-Sugeno files of
        // fuzzylite, jFuzzyLogic files relying on its default): say so, as iec wants an `ACCU`.
        None if rb.rules.iter().flat_map(|r| &r.consequents).any(|c| {
            block.variables[c.var]
                .defuzz
                .as_ref()
                .is_none_or(|d| d.accu.is_none())
        }) || rb.rules.is_empty() =>
        {
            let _ = writeln!(out, "{INDENT}ACCU : NONE;");
        }
        None => {}
    }
    if !rb.enabled {
        let _ = writeln!(out, "{INDENT}ENABLED : FALSE;");
    }
    let renumbered: HashMap<usize, u32> = duplicate_numbers(rb)
        .into_iter()
        .map(|(index, _, to)| (index, to))
        .collect();
    let mut rest = &rb.rules[..];
    while let Some(first) = rest.first() {
        if first.number.is_some() {
            let index = rb.rules.len() - rest.len();
            let number = renumbered.get(&index).copied().or(first.number);
            let _ = writeln!(out, "{INDENT}{};", rule_text(block, first, number));
            rest = &rest[1..];
        } else if let Some((table, used)) = Table::longest_prefix(rest) {
            table.write(out, block);
            rest = &rest[used..];
        } else {
            let _ = writeln!(out, "{INDENT}{};", rule_text(block, first, first.number));
            rest = &rest[1..];
        }
    }
    out.push_str("END_RULEBLOCK\n");
}

/// `rule` as one statement, numbered `written_as` (which differs from the rule's own number
/// only when [`duplicate_numbers`] renumbers it).
fn rule_text(block: &FunctionBlock, rule: &Rule, written_as: Option<u32>) -> String {
    let mut text = String::new();
    if let Some(n) = written_as {
        let _ = write!(text, "RULE {n} : ");
    }
    let _ = write!(
        text,
        "IF {} THEN ",
        antecedent_text(block, &rule.antecedent, 0)
    );
    // `WITH` after each conclusion, as soon as one weight is not 1: readers differ on whether a
    // final `WITH` weighs the whole rule or only its last conclusion, so never rely on either.
    let weighted = rule.consequents.iter().any(|c| c.weight != 1.0);
    let parts: Vec<String> = rule
        .consequents
        .iter()
        .map(|c| {
            let mut part = consequent_text(block, c);
            if weighted {
                let _ = write!(part, " WITH {}", number(c.weight));
            }
            part
        })
        .collect();
    text.push_str(&parts.join(", "));
    text
}

fn is_text(block: &FunctionBlock, var: Handle<Variable>, hedges: &[Hedge]) -> String {
    let mut text = format!("{} IS", block.variables[var].name);
    for &hedge in hedges {
        text.push(' ');
        text.push_str(hedge_name(hedge));
    }
    text
}

fn consequent_text(block: &FunctionBlock, c: &Consequent) -> String {
    format!(
        "{} {}",
        is_text(block, c.var, &c.hedges),
        block.terms[c.term].name
    )
}

/// Writes a condition so that it reads back the same under both precedence rules in use: iec
/// (`AND` binds tighter) and jFuzzyLogic (equal, left to right) — a plain IEC file is detected
/// as jFuzzyLogic. So `AND` and `OR` are never mixed without parentheses; chains of one operator
/// associate to the left, and a right operand of the same operator is parenthesised.
fn antecedent_text(block: &FunctionBlock, a: &Antecedent, min_prec: u8) -> String {
    let (text, prec) = match a {
        Antecedent::Is { var, term, hedges } => (
            format!(
                "{} {}",
                is_text(block, *var, hedges),
                block.terms[*term].name
            ),
            3,
        ),
        Antecedent::Not { arg } => (format!("NOT ({})", antecedent_text(block, arg, 0)), 3),
        Antecedent::And { lhs, rhs } => (
            format!(
                "{} AND {}",
                antecedent_text(block, lhs, 2),
                antecedent_text(block, rhs, 3)
            ),
            2,
        ),
        Antecedent::Or { lhs, rhs } => {
            let side = |a: &Antecedent, min: u8| match a {
                Antecedent::And { .. } => format!("({})", antecedent_text(block, a, 0)),
                _ => antecedent_text(block, a, min),
            };
            (format!("{} OR {}", side(lhs, 1), side(rhs, 2)), 1)
        }
    };
    if prec < min_prec {
        format!("({text})")
    } else {
        text
    }
}

/// An unnumbered run of rules that is exactly the expansion of one `RULETABLE`.
struct Table<'a> {
    row_var: Handle<Variable>,
    col_var: Handle<Variable>,
    out_var: Handle<Variable>,
    and: bool,
    weight: f64,
    rows: Vec<Handle<Term>>,
    cols: Vec<Handle<Term>>,
    rules: &'a [Rule],
}

/// The parts of a rule a table cell can express: `IF r IS a (AND|OR) c IS b THEN o IS t`.
type Cell = (
    Handle<Variable>,
    Handle<Term>,
    Handle<Variable>,
    Handle<Term>,
    bool,
    Handle<Variable>,
    Handle<Term>,
    u64,
);

fn cell_of(rule: &Rule) -> Option<Cell> {
    if rule.number.is_some() || rule.consequents.len() != 1 {
        return None;
    }
    let c = &rule.consequents[0];
    if !c.hedges.is_empty() {
        return None;
    }
    let (lhs, rhs, and) = match &rule.antecedent {
        Antecedent::And { lhs, rhs } => (lhs, rhs, true),
        Antecedent::Or { lhs, rhs } => (lhs, rhs, false),
        _ => return None,
    };
    match (&**lhs, &**rhs) {
        (
            Antecedent::Is {
                var: rv,
                term: rt,
                hedges: rh,
            },
            Antecedent::Is {
                var: cv,
                term: ct,
                hedges: ch,
            },
        ) if rh.is_empty() && ch.is_empty() && rv != cv => {
            Some((*rv, *rt, *cv, *ct, and, c.var, c.term, c.weight.to_bits()))
        }
        _ => None,
    }
}

impl<'a> Table<'a> {
    /// The longest prefix of `rules` that one table expands to, with its length.
    ///
    /// One pass, constant work per rule: a prefix is a table's row-by-row expansion when each
    /// row term occupies one contiguous run of cells and, within a row, the cells follow the
    /// column order (the order in which column terms first appear), each column at most once.
    /// A column's position is fixed when it first appears, so once a cell breaks either rule
    /// every longer prefix breaks it too: the longest table ends just before that cell.
    fn longest_prefix(rules: &'a [Rule]) -> Option<(Self, usize)> {
        let first = cell_of(rules.first()?)?;
        let mut rows = Vec::new();
        let mut cols = Vec::new();
        let mut col_index: HashMap<Handle<Term>, usize> = HashMap::new();
        let mut seen_rows: HashSet<Handle<Term>> = HashSet::new();
        let mut prev_col: Option<usize> = None;
        let mut used = 0;
        for rule in rules {
            let Some(cell) = cell_of(rule) else { break };
            if (cell.0, cell.2, cell.4, cell.5, cell.7)
                != (first.0, first.2, first.4, first.5, first.7)
            {
                break;
            }
            let new_row = rows.last() != Some(&cell.1);
            if new_row && seen_rows.contains(&cell.1) {
                break;
            }
            let col = match col_index.get(&cell.3) {
                Some(&c) => c,
                None => cols.len(),
            };
            if !new_row && prev_col.is_some_and(|p| p >= col) {
                break;
            }
            if new_row {
                seen_rows.insert(cell.1);
                rows.push(cell.1);
            }
            if col == cols.len() {
                col_index.insert(cell.3, col);
                cols.push(cell.3);
            }
            prev_col = Some(col);
            used += 1;
        }
        if used == 0 {
            return None;
        }
        let table = Self {
            row_var: first.0,
            col_var: first.2,
            out_var: first.5,
            and: first.4,
            weight: f64::from_bits(first.7),
            rows,
            cols,
            rules: &rules[..used],
        };
        Some((table, used))
    }

    fn write(&self, out: &mut String, block: &FunctionBlock) {
        let name = |t: Handle<Term>| block.terms[t].name.as_str();
        let _ = write!(
            out,
            "{INDENT}RULETABLE IF {} {} {} THEN {}",
            block.variables[self.row_var].name,
            if self.and { "AND" } else { "OR" },
            block.variables[self.col_var].name,
            block.variables[self.out_var].name
        );
        if self.weight != 1.0 {
            let _ = write!(out, " WITH {}", number(self.weight));
        }
        out.push('\n');
        let row_index: HashMap<Handle<Term>, usize> =
            self.rows.iter().enumerate().map(|(i, &t)| (t, i)).collect();
        let col_index: HashMap<Handle<Term>, usize> =
            self.cols.iter().enumerate().map(|(i, &t)| (t, i)).collect();
        let mut grid: Vec<Vec<&str>> = vec![vec!["_"; self.cols.len()]; self.rows.len()];
        for rule in self.rules {
            if let Some(cell) = cell_of(rule)
                && let (Some(&r), Some(&c)) = (row_index.get(&cell.1), col_index.get(&cell.3))
            {
                grid[r][c] = name(cell.6);
            }
        }
        let row_width = self.rows.iter().map(|&t| name(t).len()).max().unwrap_or(0);
        let mut widths: Vec<usize> = self.cols.iter().map(|&t| name(t).len()).collect();
        for row in &grid {
            for (w, cell) in widths.iter_mut().zip(row) {
                *w = (*w).max(cell.len());
            }
        }
        let line = |lead: String, cells: Vec<&str>| {
            let cells: Vec<String> = cells
                .iter()
                .zip(&widths)
                .map(|(c, w)| format!("{c:<w$}"))
                .collect();
            let body = format!("{INDENT}{INDENT}{lead} {}", cells.join(" "));
            format!("{} ;\n", body.trim_end())
        };
        out.push_str(&line(
            " ".repeat(row_width + 2),
            self.cols.iter().map(|&t| name(t)).collect(),
        ));
        for (r, row) in grid.iter().enumerate() {
            let lead = format!("{:<row_width$} :", name(self.rows[r]));
            out.push_str(&line(lead, row.clone()));
        }
        let _ = writeln!(out, "{INDENT}END_RULETABLE");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Arena, Dialect, Options, Range, SpanTable};

    fn is(var: u32, term: u32, hedges: Vec<Hedge>) -> Antecedent {
        Antecedent::Is {
            var: Handle::new(var),
            term: Handle::new(term),
            hedges,
        }
    }
    fn then(var: u32, term: u32, weight: f64) -> Consequent {
        Consequent {
            var: Handle::new(var),
            term: Handle::new(term),
            hedges: vec![],
            complement: false,
            weight,
        }
    }
    fn and(l: Antecedent, r: Antecedent) -> Antecedent {
        Antecedent::And {
            lhs: Box::new(l),
            rhs: Box::new(r),
        }
    }
    fn or(l: Antecedent, r: Antecedent) -> Antecedent {
        Antecedent::Or {
            lhs: Box::new(l),
            rhs: Box::new(r),
        }
    }

    /// Two inputs (e, de) with terms N Z P, one output u with terms N Z P.
    fn module(rules: Vec<Rule>, shapes: Vec<(Shape, f64)>) -> Module {
        let mut variables = Arena::default();
        let mut terms = Arena::default();
        let names = ["N", "Z", "P"];
        for (v, (name, kind)) in [
            ("e", VarKind::Input),
            ("de", VarKind::Input),
            ("u", VarKind::Output),
        ]
        .into_iter()
        .enumerate()
        {
            let mut handles = Vec::new();
            for (t, term) in names.iter().enumerate() {
                let (shape, height) = shapes.get(v * 3 + t).cloned().unwrap_or((
                    Shape::Triangle {
                        a: Value::Const(t as f64 - 2.0),
                        b: Value::Const(t as f64 - 1.0),
                        c: Value::Const(t as f64),
                    },
                    1.0,
                ));
                handles.push(terms.push(Term {
                    name: (*term).into(),
                    variable: Handle::new(v as u32),
                    shape,
                    height,
                }));
            }
            variables.push(Variable {
                name: name.into(),
                kind,
                range: Some(Range {
                    min: -1.0,
                    max: 1.5,
                }),
                terms: handles,
                enabled: true,
                defuzz: (kind == VarKind::Output).then_some(Defuzz {
                    method: Some(DefuzzMethod::Cog),
                    default: DefaultValue::Value(0.0),
                    accu: None,
                    lock_previous: false,
                    lock_range: false,
                    resolution: None,
                }),
                lock_range: false,
            });
        }
        let mut rule_blocks = Arena::default();
        rule_blocks.push(RuleBlock {
            name: Some("rb".into()),
            and: Some(TNorm::Min),
            or: Some(SNorm::Max),
            act: Some(TNorm::Min),
            accu: Some(SNorm::Max),
            enabled: true,
            activation: crate::ir::Activation::General,
            rules,
        });
        Module {
            dialect: Dialect::Fuzzylite,
            blocks: vec![FunctionBlock {
                name: "ctl".into(),
                variables,
                terms,
                rule_blocks,
                options: Options {
                    resolution: Some(500),
                },
            }],
            spans: vec![SpanTable::default()],
        }
    }

    fn rule(number: Option<u32>, antecedent: Antecedent, consequents: Vec<Consequent>) -> Rule {
        Rule {
            number,
            antecedent,
            consequents,
        }
    }

    #[test]
    fn writes_the_whole_block() {
        let rules = vec![
            rule(
                Some(1),
                or(
                    and(is(0, 0, vec![]), is(1, 3, vec![Hedge::Very])),
                    is(0, 2, vec![]),
                ),
                vec![then(2, 6, 1.0)],
            ),
            rule(
                Some(2),
                and(
                    is(0, 0, vec![Hedge::Not, Hedge::Somewhat]),
                    or(is(1, 3, vec![]), is(1, 4, vec![])),
                ),
                vec![then(2, 7, 0.5), then(2, 8, 0.5)],
            ),
            rule(
                Some(3),
                Antecedent::Not {
                    arg: Box::new(and(
                        is(0, 1, vec![]),
                        and(is(1, 4, vec![]), is(1, 5, vec![])),
                    )),
                },
                vec![then(2, 7, 0.25), then(2, 8, 1.0)],
            ),
        ];
        let out = to_iec(&module(rules, vec![]));
        let expected = "\
FUNCTION_BLOCK ctl

VAR_INPUT
    e : REAL; RANGE := (-1 .. 1.5);
    de : REAL; RANGE := (-1 .. 1.5);
END_VAR

VAR_OUTPUT
    u : REAL; RANGE := (-1 .. 1.5);
END_VAR

FUZZIFY e
    TERM N := TRIAN -2 -1 0;
    TERM Z := TRIAN -1 0 1;
    TERM P := TRIAN 0 1 2;
END_FUZZIFY

FUZZIFY de
    TERM N := TRIAN -2 -1 0;
    TERM Z := TRIAN -1 0 1;
    TERM P := TRIAN 0 1 2;
END_FUZZIFY

DEFUZZIFY u
    TERM N := TRIAN -2 -1 0;
    TERM Z := TRIAN -1 0 1;
    TERM P := TRIAN 0 1 2;
    METHOD : COG;
    DEFAULT := 0;
END_DEFUZZIFY

RULEBLOCK rb
    AND : MIN;
    OR : MAX;
    ACT : MIN;
    ACCU : MAX;
    RULE 1 : IF (e IS N AND de IS very N) OR e IS P THEN u IS N;
    RULE 2 : IF e IS NOT somewhat N AND (de IS N OR de IS Z) THEN u IS Z WITH 0.5, u IS P WITH 0.5;
    RULE 3 : IF NOT (e IS Z AND (de IS Z AND de IS P)) THEN u IS Z WITH 0.25, u IS P WITH 1;
END_RULEBLOCK

OPTION
    RESOLUTION := 500;
END_OPTION

END_FUNCTION_BLOCK
";
        assert_eq!(out, expected, "\n{out}");
    }

    #[test]
    fn and_and_or_are_never_mixed_without_parentheses() {
        let rules = vec![
            rule(
                Some(1),
                or(is(0, 0, vec![]), and(is(1, 3, vec![]), is(1, 4, vec![]))),
                vec![then(2, 6, 1.0)],
            ),
            rule(
                Some(2),
                or(or(is(0, 0, vec![]), is(0, 1, vec![])), is(0, 2, vec![])),
                vec![then(2, 6, 1.0)],
            ),
            rule(
                Some(3),
                and(is(0, 0, vec![]), and(is(0, 1, vec![]), is(0, 2, vec![]))),
                vec![then(2, 6, 1.0)],
            ),
        ];
        let out = to_iec(&module(rules, vec![]));
        for line in [
            "RULE 1 : IF e IS N OR (de IS N AND de IS Z) THEN u IS N;",
            "RULE 2 : IF e IS N OR e IS Z OR e IS P THEN u IS N;",
            "RULE 3 : IF e IS N AND (e IS Z AND e IS P) THEN u IS N;",
        ] {
            assert!(out.contains(line), "missing {line:?} in\n{out}");
        }
    }

    #[test]
    fn repeated_rule_numbers_get_new_ones_above_the_largest() {
        let numbers = [Some(3), Some(3), Some(7), None, Some(7), Some(3)];
        let rules = numbers
            .iter()
            .map(|&n| rule(n, is(0, 0, vec![]), vec![then(2, 6, 1.0)]))
            .collect();
        let module = module(rules, vec![]);
        let out = to_iec(&module);
        let written: Vec<&str> = out
            .lines()
            .filter_map(|l| l.trim().strip_prefix("RULE "))
            .filter_map(|l| l.split(' ').next())
            .collect();
        assert_eq!(written, ["3", "8", "7", "9", "10"], "{out}");
        let moved: Vec<(usize, u32, u32)> = renumberings(&module)
            .iter()
            .map(|r| (r.index, r.from, r.to))
            .collect();
        assert_eq!(moved, [(1, 3, 8), (4, 7, 9), (5, 3, 10)]);
    }

    #[test]
    fn unnumbered_rules_become_tables() {
        // A 2×3 table with one empty cell, then a rule that starts a second table because its
        // row term repeats.
        let cells = [(0, 3, 6), (0, 4, 7), (1, 3, 7), (1, 5, 8), (0, 5, 8)];
        let rules = cells
            .iter()
            .map(|&(r, c, o)| {
                rule(
                    None,
                    and(is(0, r, vec![]), is(1, c, vec![])),
                    vec![then(2, o, 1.0)],
                )
            })
            .collect();
        let out = to_iec(&module(rules, vec![]));
        let table = &out[out.find("    RULETABLE").unwrap()..out.find("END_RULEBLOCK").unwrap()];
        let expected = "    RULETABLE IF e AND de THEN u
            N Z P ;
        N : N Z _ ;
        Z : Z _ P ;
    END_RULETABLE
    RULETABLE IF e AND de THEN u
            P ;
        N : P ;
    END_RULETABLE
";
        assert_eq!(table, expected, "\n{out}");
    }

    #[test]
    fn shapes_map_back_to_keyword_order() {
        let c = Value::Const;
        let shapes = vec![
            (
                Shape::Bell {
                    center: c(5.0),
                    width: c(2.0),
                    slope: c(4.0),
                },
                1.0,
            ),
            (
                Shape::Sigmoid {
                    inflection: c(3.0),
                    slope: c(-2.0),
                },
                1.0,
            ),
            (
                Shape::Cosine {
                    center: c(1.0),
                    width: c(4.0),
                },
                1.0,
            ),
            (
                Shape::Ramp {
                    start: 0.0,
                    end: 1.0,
                },
                1.0,
            ),
            (
                Shape::Triangle {
                    a: c(0.0),
                    b: c(0.5),
                    c: c(1.0),
                },
                0.75,
            ),
            (
                Shape::Points {
                    points: vec![(c(0.0), c(0.0)), (Value::Var(Handle::new(1)), c(1.0))],
                },
                1.0,
            ),
            (Shape::Singleton { x: c(1e-7) }, 1.0),
            (
                Shape::Linear {
                    coefficients: vec![1.0, -2.5],
                    constant: 0.1,
                },
                1.0,
            ),
            (
                Shape::GaussianProduct {
                    mean1: 1.0,
                    sigma1: 0.5,
                    mean2: 2.0,
                    sigma2: 0.25,
                },
                1.0,
            ),
        ];
        let out = to_iec(&module(vec![], shapes));
        for line in [
            "TERM N := GBELL 2 4 5;",
            "TERM Z := SIGM -2 3;",
            "TERM P := COSINE 2 1;",
            "TERM N := Ramp 0 1;",
            "TERM Z := Triangle 0 0.5 1 0.75;",
            "TERM P := (0, 0) (de, 1);",
            "TERM N := 0.0000001;",
            "TERM Z := Linear 1 -2.5 0.1;",
            "TERM P := GAUSS2 1 0.5 2 0.25;",
        ] {
            assert!(out.contains(line), "missing {line:?} in\n{out}");
        }
    }

    #[test]
    fn numbers_round_trip() {
        for v in [
            0.0,
            -0.5,
            1e-300,
            1e300,
            123456789.125,
            f64::MIN_POSITIVE,
            0.1 + 0.2,
        ] {
            let s = number(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
            assert!(s.len() <= 24, "{s}");
        }
        assert_eq!(number(f64::NAN), "nan");
        assert_eq!(number(f64::NEG_INFINITY), "-inf");
    }
}
