//! The weighted fast path: a plan for blocks whose outputs are all weighted (Takagi-Sugeno,
//! Tsukamoto) under the `fuzzylite` profile, every rule's condition on inputs only.
//!
//! Why: there the general loop's bookkeeping (activation lists, `seen`/`fired` flags, resets of
//! every output term, sparse-block checks, the defuzzifier dispatch) costs more than the fuzzy
//! arithmetic itself. Here every rule is evaluated (dense) and writes its degree straight into
//! its conclusions' term weights: the first conclusion on a term (in rule order) assigns, later
//! ones accumulate — what the general path computes when no rule is skipped, and skipping only
//! happens there when it changes nothing ([`RuleC::skip_zero`]). The weighted sums then run over
//! the same terms in the same order with the same operations, so results are bit-identical
//! (`fast_path_matches_general` checks every corpus weighted file, and a fixture with every
//! case this plan distinguishes, on a grid).
//!
//! Layout: one register file `reg` holds μ of every input term (fuzzification order) and then
//! the weight of every output term, so a rule is a few indices into one slice. Rules whose
//! single plain conclusion is the only one on its term (almost every Takagi-Sugeno rule) are
//! *direct*: the weight is the degree, whatever the skip rule says (a skipped rule's term weighs
//! 0, and its degree is ±0 then), so they need no `seen` flag and no per-conclusion loop.

use super::kern::Kern;
use super::norms::{self, snorm, tnorm};
use super::{
    Cond, DefaultValue, Engine, INPUT_BOUND, Method, RuleKind, Semantics, Z, degree, hedges,
    membership, reads_output, settle, z_other,
};
use crate::ir::{SNorm, TNorm};

#[derive(Debug, Clone)]
pub(super) struct Fast {
    /// The registers: the block's variable values (laid out as `Engine::values`), then μ of
    /// every input term, then the weight of every concluded output term.
    reg: Vec<f64>,
    /// Per register: some conclusion on that weight was not skipped (shared weights only).
    seen: Vec<bool>,
    /// Fuzzification, one per input term.
    mu: Vec<MuOp>,
    /// Direct rules on one input term: `(μ register, weight register, rule)`.
    input_rules: Vec<(usize, usize, usize)>,
    /// The other direct rules (any order: each writes its own register), then the shared ones
    /// in rule order.
    rules: Vec<RuleOp>,
    shared: Vec<SharedRule>,
    cons: Vec<FastCons>,
    /// Every rule of `shared` is plain.
    shared_plain: bool,
    /// Some rule walks its condition tree, which reads μ from `Engine::ts`.
    trees: bool,
    outs: Vec<FastOut>,
    /// Per output (`FastOut::z_start..z_end`): a term's register, the term and its [`Z`].
    z: Vec<(usize, usize, Z)>,
    /// The same for outputs whose terms are all [`Z::Const`]: register and value.
    zc: Vec<(usize, f64)>,
    /// Per term: its register (`usize::MAX`: none), for the trace.
    slot: Vec<usize>,
    /// Per register: written by a direct rule, and whether that rule may skip a zero degree.
    direct_skip_zero: Vec<Option<bool>>,
}

/// One input term to fuzzify: `reg[dst] = height · kern(reg[var])`.
#[derive(Debug, Clone, Copy)]
struct MuOp {
    var: usize,
    dst: usize,
    term: usize,
    height: f64,
    kern: Kern,
}

/// A rule: its degree from μ registers, into `rule_deg[rule]` and (direct rules) into the
/// weight register `dst`.
#[derive(Debug, Clone, Copy)]
enum RuleOp {
    Input {
        a: usize,
        dst: usize,
        rule: usize,
    },
    AndMin {
        a: usize,
        b: usize,
        dst: usize,
        rule: usize,
    },
    AndProd {
        a: usize,
        b: usize,
        dst: usize,
        rule: usize,
    },
    And {
        a: usize,
        b: usize,
        dst: usize,
        rule: usize,
        and: TNorm,
    },
    OrMax {
        a: usize,
        b: usize,
        dst: usize,
        rule: usize,
    },
    Or {
        a: usize,
        b: usize,
        dst: usize,
        rule: usize,
        or: SNorm,
    },
    /// `Engine::rules[rule].antecedent`, walked by [`degree`].
    Tree {
        dst: usize,
        rule: usize,
    },
    /// `Fast::shared[0]`.
    Shared(usize),
}

/// How a shared rule's degree is computed from registers `a`, `b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Degree {
    Input,
    AndMin,
    AndProd,
    And,
    OrMax,
    Or,
    Tree,
}

#[derive(Debug, Clone, Copy)]
struct SharedRule {
    degree: Degree,
    a: usize,
    b: usize,
    rule: usize,
    and: TNorm,
    or: SNorm,
    skip_zero: bool,
    /// [`super::RuleF::plain`]; otherwise the conclusions' weights and hedges apply.
    plain: bool,
    cons_start: usize,
    cons_end: usize,
}

#[derive(Debug, Clone, Copy)]
struct FastCons {
    dst: usize,
    accu: SNorm,
    /// The first conclusion on its term in rule order: assigns instead of accumulating.
    first: bool,
}

#[derive(Debug, Clone, Copy)]
struct FastOut {
    /// The output variable's register.
    var: usize,
    sum: bool,
    /// Every term is a [`Z::Const`]: its pairs are `Fast::zc[z_start..z_end]`, otherwise
    /// `Fast::z[z_start..z_end]`.
    all_const: bool,
    z_start: usize,
    z_end: usize,
    /// Neither `LOCK : PREVIOUS` nor `LOCK : RANGE`: [`settle`] reduces to replacing NaN by
    /// `on_nan` (the `DEFAULT`, when it is a value).
    simple: bool,
    on_nan: Option<f64>,
}

impl Fast {
    /// The plan for `engine`, when its block qualifies: the `fuzzylite` profile, every output
    /// enabled and weighted without activation lists ([`super::Out::need_acts`]), every
    /// rule's condition on input propositions only, no sparse rule block that could skip rules.
    pub(super) fn plan(engine: &Engine) -> Option<Fast> {
        let qualifies = engine.sem == Semantics::Fuzzylite
            && engine
                .outs
                .iter()
                .all(|o| o.enabled && !o.need_acts && matches!(o.method, Method::Weighted { .. }))
            && engine.rules.iter().all(|rule| !reads_output(&rule.antecedent))
            // Large tables keep their sparse evaluation (it skips most rules), unless every
            // input term is nowhere zero (Gaussian / Bell): then it skips nothing.
            && (engine.blocks.iter().all(|b| !b.sparse)
                || engine
                    .fuzz
                    .iter()
                    .all(|f| matches!(f.kern, Kern::Gaussian { .. } | Kern::Bell { .. })));
        if !qualifies {
            return None;
        }
        let n_vars = engine.values.len();
        let mut slot = vec![usize::MAX; engine.terms.len()];
        let mu: Vec<MuOp> = engine
            .fuzz
            .iter()
            .enumerate()
            .map(|(k, fz)| {
                slot[fz.term] = n_vars + k;
                MuOp {
                    var: fz.var,
                    dst: n_vars + k,
                    term: fz.term,
                    height: fz.height,
                    kern: fz.kern,
                }
            })
            .collect();
        let mut n_reg = n_vars + mu.len();
        let mut conclusions = vec![0usize; engine.terms.len()];
        for c in &engine.cons {
            conclusions[c.term] += 1;
            if slot[c.term] == usize::MAX {
                slot[c.term] = n_reg;
                n_reg += 1;
            }
        }
        let reg_of = |t: usize| slot[t];
        let (mut direct, mut shared, mut cons) = (Vec::new(), Vec::new(), Vec::new());
        let mut concluded = vec![false; engine.terms.len()];
        let mut direct_skip_zero = vec![None; n_reg];
        let mut trees = false;
        for (rule, (r, rc)) in engine.rf.iter().zip(&engine.rules).enumerate() {
            let (degree, a, b) = match r.kind {
                RuleKind::Input => (Degree::Input, reg_of(r.a), 0),
                RuleKind::AndMin => (Degree::AndMin, reg_of(r.a), reg_of(r.b)),
                RuleKind::AndProd => (Degree::AndProd, reg_of(r.a), reg_of(r.b)),
                RuleKind::And => (Degree::And, reg_of(r.a), reg_of(r.b)),
                RuleKind::Tree => match &rc.antecedent {
                    Cond::Or(l, rr) => match (&**l, &**rr) {
                        (Cond::Input(a), Cond::Input(b)) if rc.or == SNorm::Max => {
                            (Degree::OrMax, reg_of(*a), reg_of(*b))
                        }
                        (Cond::Input(a), Cond::Input(b)) => (Degree::Or, reg_of(*a), reg_of(*b)),
                        _ => (Degree::Tree, 0, 0),
                    },
                    _ => (Degree::Tree, 0, 0),
                },
            };
            trees |= degree == Degree::Tree;
            let own = &engine.cons[r.cons_start..r.cons_end];
            if r.plain && own.len() == 1 && conclusions[own[0].term] == 1 {
                let dst = reg_of(own[0].term);
                concluded[own[0].term] = true;
                direct_skip_zero[dst] = Some(r.skip_zero);
                direct.push(match degree {
                    Degree::Input => RuleOp::Input { a, dst, rule },
                    Degree::AndMin => RuleOp::AndMin { a, b, dst, rule },
                    Degree::AndProd => RuleOp::AndProd { a, b, dst, rule },
                    Degree::And => RuleOp::And {
                        a,
                        b,
                        dst,
                        rule,
                        and: r.and,
                    },
                    Degree::OrMax => RuleOp::OrMax { a, b, dst, rule },
                    Degree::Or => RuleOp::Or {
                        a,
                        b,
                        dst,
                        rule,
                        or: rc.or,
                    },
                    Degree::Tree => RuleOp::Tree { dst, rule },
                });
                continue;
            }
            let cons_start = cons.len();
            for c in own {
                cons.push(FastCons {
                    dst: reg_of(c.term),
                    accu: c.accu,
                    first: !concluded[c.term],
                });
                concluded[c.term] = true;
            }
            shared.push(SharedRule {
                degree,
                a,
                b,
                rule,
                and: r.and,
                or: rc.or,
                skip_zero: r.skip_zero,
                plain: r.plain,
                cons_start,
                cons_end: cons.len(),
            });
        }
        // The direct rules on one input term (the usual Takagi-Sugeno rule) need no dispatch.
        let (input_rules, mut rules): (Vec<RuleOp>, Vec<RuleOp>) = direct
            .into_iter()
            .partition(|op| matches!(op, RuleOp::Input { .. }));
        let input_rules = input_rules
            .into_iter()
            .filter_map(|op| match op {
                RuleOp::Input { a, dst, rule } => Some((a, dst, rule)),
                _ => None,
            })
            .collect();
        rules.extend((0..shared.len()).map(RuleOp::Shared));
        let (mut z, mut zc) = (Vec::new(), Vec::new());
        let outs = engine
            .outs
            .iter()
            .map(|o| {
                let range = o.order_start..o.order_start + o.order_len;
                let pairs = engine.order[range.clone()]
                    .iter()
                    .copied()
                    .zip(engine.wz[range.clone()].iter().copied());
                let all_const = engine.wz[range].iter().all(|z| matches!(z, Z::Const(_)));
                let z_start = if all_const { zc.len() } else { z.len() };
                for (t, zk) in pairs {
                    match zk {
                        Z::Const(v) if all_const => zc.push((reg_of(t), v)),
                        _ => z.push((reg_of(t), t, zk)),
                    }
                }
                FastOut {
                    var: o.var,
                    sum: matches!(o.method, Method::Weighted { sum: true }),
                    all_const,
                    z_start,
                    z_end: if all_const { zc.len() } else { z.len() },
                    simple: !o.lock_previous && !o.lock_range,
                    on_nan: match o.default {
                        DefaultValue::Value(d) => Some(d),
                        _ => None,
                    },
                }
            })
            .collect();
        // Every term of `order` is concluded by some rule (so it has a register); if one were
        // not, the general path evaluates the block rather than read an unwritten register.
        if z.iter().any(|&(s, ..)| s == usize::MAX) || zc.iter().any(|&(s, _)| s == usize::MAX) {
            return None;
        }
        let mut reg = vec![0.0; n_reg];
        reg[..n_vars].copy_from_slice(&engine.values);
        Some(Fast {
            reg,
            seen: vec![false; n_reg],
            mu,
            input_rules,
            rules,
            shared_plain: shared.iter().all(|r| r.plain),
            shared,
            cons,
            trees,
            outs,
            z,
            zc,
            slot,
            direct_skip_zero,
        })
    }

    /// The activation of output term `t` after the last evaluation (what the general path
    /// reports: the accumulated degree of a concluded term, 0 otherwise).
    pub(super) fn activation(&self, t: usize) -> f64 {
        let s = self.slot[t];
        if s == usize::MAX {
            return 0.0;
        }
        let w = self.reg[s];
        match self.direct_skip_zero[s] {
            Some(skip_zero) => {
                if skip_zero && w == 0.0 {
                    0.0
                } else {
                    w
                }
            }
            None if self.seen[s] => w,
            None => 0.0,
        }
    }

    /// Sets a variable's value (the `NC` / previous-value state after a reset).
    pub(super) fn set_value(&mut self, var: usize, v: f64) {
        self.reg[var] = v;
    }
}

/// Records a conclusion of degree `d` on a shared weight (the general path's `seen` / skip
/// logic, see the module doc): a skipped first conclusion leaves the term unseen (weight 0).
#[inline(always)]
fn conclude(w: &mut f64, seen: &mut bool, c: &FastCons, skip: bool, d: f64) {
    if skip {
        if c.first {
            *w = 0.0;
            *seen = false;
        }
    } else if *seen && !c.first {
        *w = snorm(c.accu, *w, d);
    } else {
        *w = d;
        *seen = true;
    }
}

impl Engine {
    /// Evaluates one row on the [`Fast`] plan (the caller checked the slice lengths).
    #[inline(never)]
    pub(super) fn run_fast(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        let sem = self.sem;
        let Some(f) = self.fast.as_mut() else {
            return;
        };
        let n_vars = self.values.len();
        let reg = &mut f.reg[..];
        let mut bounded = true;
        for (&vi, &x) in self.inputs.iter().zip(inputs) {
            bounded &= x.abs() <= INPUT_BOUND;
            reg[vi] = x;
        }
        self.inputs_bounded = bounded;
        for op in &f.mu {
            let x = reg[op.var];
            reg[op.dst] = if let Kern::Generic = op.kern {
                let shape = &self.terms[op.term].shape;
                op.height * membership(shape, x, &reg[..n_vars], op.var, sem)
            } else {
                op.height * op.kern.eval(x)
            };
        }
        if f.trees {
            for op in &f.mu {
                self.ts[op.term].mu = reg[op.dst];
            }
        }
        let (rules, ts, rule_deg) = (&self.rules[..], &self.ts[..], &mut self.rule_deg[..]);
        // No output propositions here (`plan`): the tree's `output` is never called.
        let tree = |rule: usize| {
            let r = &rules[rule];
            degree(&r.antecedent, r.and, r.or, ts, &|_, _| f64::NAN)
        };
        for &(a, dst, rule) in &f.input_rules {
            let d = reg[a];
            rule_deg[rule] = d;
            reg[dst] = d;
        }
        for op in &f.rules {
            let (d, dst, rule) = match *op {
                RuleOp::Input { a, dst, rule } => (reg[a], dst, rule),
                RuleOp::AndMin { a, b, dst, rule } => (norms::nmin(reg[a], reg[b]), dst, rule),
                RuleOp::AndProd { a, b, dst, rule } => (reg[a] * reg[b], dst, rule),
                RuleOp::And {
                    a,
                    b,
                    dst,
                    rule,
                    and,
                } => (tnorm(and, reg[a], reg[b]), dst, rule),
                RuleOp::OrMax { a, b, dst, rule } => (norms::nmax(reg[a], reg[b]), dst, rule),
                RuleOp::Or {
                    a,
                    b,
                    dst,
                    rule,
                    or,
                } => (snorm(or, reg[a], reg[b]), dst, rule),
                RuleOp::Tree { dst, rule } => (tree(rule), dst, rule),
                RuleOp::Shared(k) => {
                    let r = &f.shared[k];
                    let d = match r.degree {
                        Degree::Input => reg[r.a],
                        Degree::AndMin => norms::nmin(reg[r.a], reg[r.b]),
                        Degree::AndProd => reg[r.a] * reg[r.b],
                        Degree::And => tnorm(r.and, reg[r.a], reg[r.b]),
                        Degree::OrMax => norms::nmax(reg[r.a], reg[r.b]),
                        Degree::Or => snorm(r.or, reg[r.a], reg[r.b]),
                        Degree::Tree => tree(r.rule),
                    };
                    rule_deg[r.rule] = d;
                    let skip = d == 0.0 && r.skip_zero;
                    let cons = &f.cons[r.cons_start..r.cons_end];
                    if f.shared_plain || r.plain {
                        for c in cons {
                            conclude(&mut reg[c.dst], &mut f.seen[c.dst], c, skip, d);
                        }
                    } else {
                        // `Engine::fire`'s fuzzylite rule: the first conclusion's weight, then
                        // each conclusion's hedges applied to the degree carried on from the
                        // previous one.
                        let mut carried = f64::NAN;
                        let consequents = &rules[r.rule].consequents;
                        for (k, ((cc, _), c)) in consequents.iter().zip(cons).enumerate() {
                            if k == 0 {
                                carried = cc.weight * d;
                            }
                            carried = hedges(&cc.hedges, carried);
                            conclude(&mut reg[c.dst], &mut f.seen[c.dst], c, skip, carried);
                        }
                    }
                    continue;
                }
            };
            rule_deg[rule] = d;
            reg[dst] = d;
        }
        let lin = &self.lin[..];
        for ((fo, o), y_out) in f
            .outs
            .iter()
            .zip(self.outs.iter_mut())
            .zip(outputs.iter_mut())
        {
            // `Engine::weighted`'s sums, in its order, with its operations.
            let mut ws = if fo.z_start == fo.z_end {
                f64::NAN
            } else {
                0.0
            };
            let mut w_total = 0.0;
            if fo.all_const {
                // The general path skips zero weights; adding them changes nothing here, as
                // `w·z = ±0` for a finite `z` and neither sum is ever −0.
                for &(s, z) in &f.zc[fo.z_start..fo.z_end] {
                    let wt = reg[s];
                    ws += wt * z;
                    w_total += wt;
                }
            } else {
                for &(s, t, zk) in &f.z[fo.z_start..fo.z_end] {
                    let wt = reg[s];
                    match zk {
                        Z::Const(z) => {
                            ws += wt * z;
                            w_total += wt;
                        }
                        Z::Linear {
                            start,
                            len,
                            constant,
                            height,
                            bounded: finite,
                        } => {
                            if wt != 0.0 || !(finite && bounded) {
                                let (cs, xs) = (&lin[start..start + len], &reg[..len]);
                                let mut acc = 0.0;
                                for (c, x) in cs.iter().zip(xs) {
                                    acc += c * x;
                                }
                                let z = height * (acc + constant);
                                ws += wt * z;
                                w_total += wt;
                            }
                        }
                        Z::Other => {
                            let z = z_other(&self.terms[t], wt, &reg[..n_vars], sem);
                            ws += wt * z;
                            w_total += wt;
                        }
                    }
                }
            }
            let raw = if fo.sum {
                (ws / w_total) * w_total
            } else {
                ws / w_total
            };
            let y = if fo.simple {
                let y = match fo.on_nan {
                    Some(d) if raw.is_nan() => d,
                    _ => raw,
                };
                o.prev = y;
                y
            } else {
                settle(sem, o, raw, false)
            };
            reg[fo.var] = y;
            *y_out = y;
        }
    }
}

/// How many rules the plan evaluates directly and how many as shared (for the tests).
#[cfg(test)]
pub(super) fn rule_split(f: &Fast) -> (usize, usize) {
    (
        f.input_rules.len() + f.rules.len() - f.shared.len(),
        f.shared.len(),
    )
}
