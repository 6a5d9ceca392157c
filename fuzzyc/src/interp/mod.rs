//! The f64 inference engine: evaluates a checked [`ir::FunctionBlock`] under one of the three
//! semantics profiles of `docs/language.md` §6.
//!
//! # Profiles, where they differ
//!
//! | | `iec` | `jfuzzylogic` | `fuzzylite` |
//! |---|---|---|---|
//! | samples of integral defuzzifiers | midpoints `min + (i+½)·Δ` | `x₀ = min`, `x += Δ` (accumulated) | midpoints |
//! | membership formulas | fuzzylite's | jFuzzyLogic's | fuzzylite's |
//! | missing `ACCU` | build error | `SUM` | build error when an integral output needs it |
//! | missing `ACT` / `AND` / `OR` | `MIN` / `MIN` / `MAX` | same | build error when needed |
//! | nothing fired | `DEFAULT`; `NC` or no `DEFAULT`: previous value | same | `nan` (`LOCK : PREVIOUS`: previous value) |
//! | output in a condition | its activation so far | μ of its crisp value (previous evaluation, or `DEFAULT`) | as `iec` |
//! | input outside `RANGE` | clamped into `RANGE` | used as is | used as is |
//! | NaN input | its terms have μ = 0 (nothing fires on it) | propagates (Java `Math.min`…): the output keeps its value | propagates: outputs `nan` |
//! | ±inf input | clamped into `RANGE` (evaluated as is without one) | evaluated as is | evaluated as is |
//!
//! In `iec` a NaN membership (only possible from an ill-formed formula) counts as 0, so an `iec`
//! engine never outputs NaN: before any rule has fired, `NC` holds the IEC 61131-3 initial value
//! `0.0`. In the peer profiles the first "previous value" is `nan`, as in the peers.
//!
//! # Speed without changing results
//!
//! Samples of every term with literal parameters are tabulated at construction, together with
//! the index range where the term can be non-zero; an activation only touches that range. This is
//! exact: outside it every t-norm gives `ACT(d, 0) = 0` and every s-norm `ACCU(y, 0) = y`
//! (checked at run time for the degree at hand; otherwise the whole universe is sampled).
//! Evaluation allocates nothing: every buffer is sized at construction.
//!
//! Construction also compiles a flat plan: membership kernels with unpacked literal parameters
//! for input terms (`kern.rs`), pointer-free rule and conclusion records for `x IS a [AND y IS
//! b]` rules, and per weighted-output term the way its value is computed (so that zero weights
//! of provably finite terms are skipped: `w·z = ±0` changes no sum). Each of these performs the
//! same floating-point operations as the general path. Measured against fuzzylite's C++ engine
//! in `docs/speed.md`.

#![allow(clippy::needless_range_loop)] // index loops read best in numeric kernels

mod fast;
mod kern;
mod libm;
mod norms;
pub(crate) mod shapes;

use fast::Fast;
use kern::Kern;

pub use norms::{hedge, hedges, snorm, tnorm};
pub use shapes::{eval_expr, membership, tsukamoto};

use crate::ir::{
    self, Antecedent, DefaultValue, DefuzzMethod, Hedge, Range, SNorm, Semantics, Shape, TNorm,
};

/// How to build an engine: the profile and resolution [`resolve()`] reads the block under.
pub type EngineOptions = crate::resolve::Options;

pub use crate::resolve::{Finding, Item, Method, Resolved, codes, estimated_universe, resolve};

/// Per-evaluation detail: the degree of every rule (all rule blocks, in order) and the
/// aggregated activation of every output term. Make one with [`Trace::new`] and reuse it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Antecedent degree of each rule (before `WITH`), in [`Engine::rule_names`] order.
    pub rule_degrees: Vec<f64>,
    /// Activation of each output term (ACCU over its activations; 0 when none), in
    /// [`Engine::output_term_names`] order.
    pub term_activations: Vec<f64>,
}

impl Trace {
    /// A trace sized for `engine`.
    pub fn new(engine: &Engine) -> Self {
        Self {
            rule_degrees: vec![0.0; engine.rules.len()],
            term_activations: vec![0.0; engine.out_term_list.len()],
        }
    }
}

#[derive(Debug, Clone)]
struct Out {
    var: usize,
    method: Method,
    range: (f64, f64),
    xs: Vec<f64>,
    buf: Vec<f64>,
    default: DefaultValue,
    lock_previous: bool,
    lock_range: bool,
    enabled: bool,
    acts_start: usize,
    acts_len: usize,
    order_start: usize,
    order_len: usize,
    prev: f64,
    /// Declared without `DEFUZZIFY` (jFuzzyLogic then reports 0).
    bare: bool,
    /// Some activation of this evaluation has a degree ≠ 0.
    fired: bool,
    /// Its defuzzifier reads `Engine::acts` (integral, jFuzzyLogic's, or a `Singletons` term);
    /// otherwise only the per-term degrees are kept.
    need_acts: bool,
    /// jFuzzyLogic COGS with literal singletons: the distinct x in the iteration order of its
    /// `HashMap<Double, Double>`, so the sums add up in the same order (bit-exact).
    java_order: Vec<f64>,
    /// `matlab`, a weighted output: the rules (index, weight) that do not conclude it. fis.c's
    /// `fisEvaluate` divides `wtaver` by the firing strengths of all rules (`total_w`), these
    /// adding theirs with z = 0, and decides "nothing fired" on that total.
    others: Vec<(usize, f64)>,
}

#[derive(Debug, Clone)]
struct TermC {
    shape: Shape,
    height: f64,
    var: usize,
    /// Offset of its samples in `Engine::tables`, and the non-zero index range `lo..hi`.
    table: Option<(usize, usize, usize)>,
    /// The table holds no NaN (so MIN/MAX need no NaN checks on it).
    table_nan_free: bool,
    /// Every tabulated value is in [0, 1] (see [`unit_preserving`]).
    table_unit: bool,
    /// The complement `1 − μ` of the block's term with this shape: an engine term of its own
    /// (after the block's terms), concluded by negated conclusions (`Consequent::complement`).
    complement: bool,
}

#[derive(Debug, Clone)]
struct ConsC {
    out: usize,
    term: usize,
    hedges: Vec<Hedge>,
    weight: f64,
}

#[derive(Debug, Clone)]
struct RuleC {
    antecedent: Cond,
    and: TNorm,
    or: SNorm,
    act: TNorm,
    consequents: Vec<(ConsC, SNorm)>,
    /// A zero degree changes nothing (no hedges, weights in [0, 1], outputs whose result does
    /// not depend on zero activations): the rule's conclusions are skipped when it is 0.
    skip_zero: bool,
    /// No hedges and every weight 1: each conclusion's degree is the rule's (`1·d = d`).
    plain: bool,
    /// Its conclusions in `Engine::cons`.
    cons_start: usize,
    cons_end: usize,
}

/// How a rule's degree is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RuleKind {
    /// μ of input term `a`.
    Input,
    /// `MIN(μa, μb)` of two input terms.
    AndMin,
    /// `PROD(μa, μb)` of two input terms.
    AndProd,
    /// `AND(μa, μb)` of two input terms.
    And,
    /// Walk the condition tree.
    Tree,
}

/// What the evaluation loop needs of a rule, flattened (no pointers to chase).
#[derive(Debug, Clone, Copy)]
struct RuleF {
    kind: RuleKind,
    a: usize,
    b: usize,
    and: TNorm,
    act: TNorm,
    skip_zero: bool,
    plain: bool,
    /// Activation degrees as pyfuzzylite sets them ([`activation_degree`]): the fuzzylite
    /// profile.
    sanitize: bool,
    cons_start: usize,
    cons_end: usize,
}

/// A conclusion, flattened for the evaluation loop.
#[derive(Debug, Clone, Copy)]
struct ConsF {
    out: usize,
    term: usize,
    accu: SNorm,
    /// The output reads `Engine::acts` ([`Out::need_acts`]) / its `fired` flag (`iec`).
    acts: bool,
    fired: bool,
}

/// A rule condition with every name resolved (what `Antecedent` becomes at construction).
#[derive(Debug, Clone)]
enum Cond {
    /// μ of an input term.
    Input(usize),
    /// An output term: its activation so far (iec, fuzzylite) or μ of its crisp value
    /// (jFuzzyLogic).
    Output {
        term: usize,
        var: usize,
    },
    /// Hedges (outermost first) over a proposition.
    Hedged(Box<Cond>, Vec<Hedge>),
    /// A proposition on a disabled variable (fuzzylite `ENABLED : FALSE`).
    Zero,
    Not(Box<Cond>),
    And(Box<Cond>, Box<Cond>),
    Or(Box<Cond>, Box<Cond>),
    /// `a IS x AND b IS y` on two inputs: the rule-table cell, evaluated without recursion.
    AndInputs(usize, usize),
}

fn compile_cond(a: &Antecedent, block: &ir::FunctionBlock, out_of_var: &[Option<usize>]) -> Cond {
    match a {
        Antecedent::Is { var, term, hedges } => {
            let vi = var.index();
            if !block.variables[*var].enabled {
                return Cond::Zero;
            }
            let base = if out_of_var[vi].is_some() {
                Cond::Output {
                    term: term.index(),
                    var: vi,
                }
            } else {
                Cond::Input(term.index())
            };
            if hedges.is_empty() {
                base
            } else {
                Cond::Hedged(Box::new(base), hedges.clone())
            }
        }
        Antecedent::Not { arg } => Cond::Not(Box::new(compile_cond(arg, block, out_of_var))),
        Antecedent::And { lhs, rhs } => {
            let (l, r) = (
                compile_cond(lhs, block, out_of_var),
                compile_cond(rhs, block, out_of_var),
            );
            match (&l, &r) {
                (Cond::Input(a), Cond::Input(b)) => Cond::AndInputs(*a, *b),
                _ => Cond::And(Box::new(l), Box::new(r)),
            }
        }
        Antecedent::Or { lhs, rhs } => Cond::Or(
            Box::new(compile_cond(lhs, block, out_of_var)),
            Box::new(compile_cond(rhs, block, out_of_var)),
        ),
    }
}

/// Evaluation state of one term (one bounds check for all three).
#[derive(Debug, Clone, Copy, Default)]
struct TermState {
    mu: f64,
    deg: f64,
    seen: bool,
}

/// One input term to fuzzify: its compiled kernel.
#[derive(Debug, Clone, Copy)]
struct Fz {
    term: usize,
    var: usize,
    height: f64,
    kern: Kern,
}

/// What a weighted defuzzifier multiplies a term's weight by, compiled at construction.
#[derive(Debug, Clone, Copy)]
enum Z {
    /// A finite value known at construction (a constant or a literal singleton): a zero weight
    /// adds exactly nothing (`w·z = ±0`, and the sums are never −0).
    Const(f64),
    /// `height · (Σ cᵢ·xᵢ + constant)`, coefficients `lin[start..start + len]` over the inputs.
    /// `bounded`: finite whenever every input is within ±[`INPUT_BOUND`], so a zero weight may
    /// be skipped then.
    Linear {
        start: usize,
        len: usize,
        constant: f64,
        height: f64,
        bounded: bool,
    },
    /// Anything else: evaluated by the general path, whatever its weight.
    Other,
}

/// Inputs within ± this bound keep a bounded linear term finite (see [`Z::Linear`]).
const INPUT_BOUND: f64 = 1e100;

/// Rule blocks with fewer rules are evaluated densely: collecting and sorting the candidates
/// costs more than it saves there.
const SPARSE_MIN_RULES: usize = 24;

#[derive(Debug, Clone, Copy)]
struct Act {
    term: usize,
    degree: f64,
    act: TNorm,
    accu: SNorm,
}

/// A compiled function block, ready to evaluate. Holds the `NC` / `LOCK : PREVIOUS` state.
#[derive(Debug, Clone)]
pub struct Engine {
    sem: Semantics,
    input_names: Vec<String>,
    output_names: Vec<String>,
    rule_names: Vec<String>,
    out_term_names: Vec<String>,
    /// Variable index of each input, declaration order.
    inputs: Vec<usize>,
    input_ranges: Vec<Option<Range>>,
    /// Variable index → output index.
    out_of_var: Vec<Option<usize>>,
    terms: Vec<TermC>,
    tables: Vec<f64>,
    rules: Vec<RuleC>,
    outs: Vec<Out>,
    out_term_list: Vec<usize>,
    /// Output terms some rule of a `General` block concludes: every such rule fires, at
    /// degree 0 too, so pyfuzzylite's weighted defuzzifiers always see the term; a term only
    /// other activation methods conclude is seen only when one of them picks its rule.
    general_terms: Vec<bool>,
    /// Terms of input variables (fuzzified each evaluation).
    input_terms: Vec<usize>,
    /// The same terms with their compiled kernels.
    fuzz: Vec<Fz>,
    /// Every rule's conclusions, flattened (`RuleC::cons_start..cons_end`).
    cons: Vec<ConsF>,
    /// Every rule, flattened (same order as `rules`).
    rf: Vec<RuleF>,
    /// Per entry of `order`: how its weighted value is computed.
    wz: Vec<Z>,
    /// Linear coefficients of the [`Z::Linear`] entries.
    lin: Vec<f64>,
    /// Every input of this evaluation is within ±[`INPUT_BOUND`] (general path only).
    inputs_bounded: bool,
    // Per-evaluation state, sized at construction.
    values: Vec<f64>,
    /// Per term: μ (input terms), accumulated degree and whether any rule concluded it (output
    /// terms).
    ts: Vec<TermState>,
    acts: Vec<Act>,
    order: Vec<usize>,
    rule_deg: Vec<f64>,
    /// Activation degrees (weight × antecedent) of the rules of a block with a fuzzylite
    /// activation method other than `General`, and the order it fires them in.
    act_deg: Vec<f64>,
    act_order: Vec<usize>,
    /// Inputs with fuzzylite's `lock-range: true`: clamped into `RANGE` under every profile.
    input_locked: Vec<bool>,
    /// jFuzzyLogic's discrete defuzzifier: distinct x → accumulated degree (`n_points` used).
    /// Fixed length, not capacity, so that a cloned engine keeps its room.
    points: Vec<(f64, f64)>,
    n_points: usize,
    blocks: Vec<BlockC>,
    /// Per term: the slice of `sparse_rules` whose first proposition is that term.
    sparse_start: Vec<(usize, usize)>,
    sparse_rules: Vec<usize>,
    /// Rules that may fire in a sparse block this evaluation (`n_candidates` used).
    candidates: Vec<usize>,
    n_candidates: usize,
    /// The weighted fast path, when the block qualifies (see [`Fast`]).
    fast: Option<Fast>,
    /// The last row was handed from the fast path to the general one (read by the trace).
    redone: bool,
    /// That row's inputs (one per input variable, made at construction).
    redo_inputs: Vec<f64>,
}

/// A rule block's rules (`start..end` in `Engine::rules`).
#[derive(Debug, Clone, Copy)]
struct BlockC {
    start: usize,
    end: usize,
    sparse: bool,
    /// fuzzylite's activation method (`.fll`); not `General`: [`Engine::run_activation`].
    activation: ir::Activation,
}

/// `ys[i] = ACCU(ys[i], ACT(d, tab[i]))`, with the operator pair fixed at compile time (one
/// specialised loop per pair instead of two `match`es per sample; the same operations).
fn accumulate(ys: &mut [f64], tab: &[f64], d: f64, act: TNorm, accu: SNorm) {
    #[inline(always)]
    fn go(ys: &mut [f64], tab: &[f64], f: impl Fn(f64, f64) -> f64) {
        for (y, &m) in ys.iter_mut().zip(tab) {
            *y = f(*y, m);
        }
    }
    match (act, accu) {
        (TNorm::Min, SNorm::Max) => go(ys, tab, |y, m| {
            snorm(SNorm::Max, y, tnorm(TNorm::Min, d, m))
        }),
        (TNorm::Min, SNorm::ProbSum) => go(ys, tab, |y, m| {
            snorm(SNorm::ProbSum, y, tnorm(TNorm::Min, d, m))
        }),
        (TNorm::Min, SNorm::BoundedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::BoundedSum, y, tnorm(TNorm::Min, d, m))
        }),
        (TNorm::Min, SNorm::NormalizedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::NormalizedSum, y, tnorm(TNorm::Min, d, m))
        }),
        (TNorm::Min, SNorm::DrasticSum) => go(ys, tab, |y, m| {
            snorm(SNorm::DrasticSum, y, tnorm(TNorm::Min, d, m))
        }),
        (TNorm::Min, SNorm::NilpotentMax) => go(ys, tab, |y, m| {
            snorm(SNorm::NilpotentMax, y, tnorm(TNorm::Min, d, m))
        }),
        (TNorm::Min, SNorm::EinsteinSum) => go(ys, tab, |y, m| {
            snorm(SNorm::EinsteinSum, y, tnorm(TNorm::Min, d, m))
        }),
        (TNorm::Min, SNorm::HamacherSum) => go(ys, tab, |y, m| {
            snorm(SNorm::HamacherSum, y, tnorm(TNorm::Min, d, m))
        }),
        (TNorm::Min, SNorm::Sum) => go(ys, tab, |y, m| {
            snorm(SNorm::Sum, y, tnorm(TNorm::Min, d, m))
        }),
        (TNorm::Prod, SNorm::Max) => go(ys, tab, |y, m| {
            snorm(SNorm::Max, y, tnorm(TNorm::Prod, d, m))
        }),
        (TNorm::Prod, SNorm::ProbSum) => go(ys, tab, |y, m| {
            snorm(SNorm::ProbSum, y, tnorm(TNorm::Prod, d, m))
        }),
        (TNorm::Prod, SNorm::BoundedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::BoundedSum, y, tnorm(TNorm::Prod, d, m))
        }),
        (TNorm::Prod, SNorm::NormalizedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::NormalizedSum, y, tnorm(TNorm::Prod, d, m))
        }),
        (TNorm::Prod, SNorm::DrasticSum) => go(ys, tab, |y, m| {
            snorm(SNorm::DrasticSum, y, tnorm(TNorm::Prod, d, m))
        }),
        (TNorm::Prod, SNorm::NilpotentMax) => go(ys, tab, |y, m| {
            snorm(SNorm::NilpotentMax, y, tnorm(TNorm::Prod, d, m))
        }),
        (TNorm::Prod, SNorm::EinsteinSum) => go(ys, tab, |y, m| {
            snorm(SNorm::EinsteinSum, y, tnorm(TNorm::Prod, d, m))
        }),
        (TNorm::Prod, SNorm::HamacherSum) => go(ys, tab, |y, m| {
            snorm(SNorm::HamacherSum, y, tnorm(TNorm::Prod, d, m))
        }),
        (TNorm::Prod, SNorm::Sum) => go(ys, tab, |y, m| {
            snorm(SNorm::Sum, y, tnorm(TNorm::Prod, d, m))
        }),
        (TNorm::BoundedDiff, SNorm::Max) => go(ys, tab, |y, m| {
            snorm(SNorm::Max, y, tnorm(TNorm::BoundedDiff, d, m))
        }),
        (TNorm::BoundedDiff, SNorm::ProbSum) => go(ys, tab, |y, m| {
            snorm(SNorm::ProbSum, y, tnorm(TNorm::BoundedDiff, d, m))
        }),
        (TNorm::BoundedDiff, SNorm::BoundedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::BoundedSum, y, tnorm(TNorm::BoundedDiff, d, m))
        }),
        (TNorm::BoundedDiff, SNorm::NormalizedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::NormalizedSum, y, tnorm(TNorm::BoundedDiff, d, m))
        }),
        (TNorm::BoundedDiff, SNorm::DrasticSum) => go(ys, tab, |y, m| {
            snorm(SNorm::DrasticSum, y, tnorm(TNorm::BoundedDiff, d, m))
        }),
        (TNorm::BoundedDiff, SNorm::NilpotentMax) => go(ys, tab, |y, m| {
            snorm(SNorm::NilpotentMax, y, tnorm(TNorm::BoundedDiff, d, m))
        }),
        (TNorm::BoundedDiff, SNorm::EinsteinSum) => go(ys, tab, |y, m| {
            snorm(SNorm::EinsteinSum, y, tnorm(TNorm::BoundedDiff, d, m))
        }),
        (TNorm::BoundedDiff, SNorm::HamacherSum) => go(ys, tab, |y, m| {
            snorm(SNorm::HamacherSum, y, tnorm(TNorm::BoundedDiff, d, m))
        }),
        (TNorm::BoundedDiff, SNorm::Sum) => go(ys, tab, |y, m| {
            snorm(SNorm::Sum, y, tnorm(TNorm::BoundedDiff, d, m))
        }),
        (TNorm::DrasticProd, SNorm::Max) => go(ys, tab, |y, m| {
            snorm(SNorm::Max, y, tnorm(TNorm::DrasticProd, d, m))
        }),
        (TNorm::DrasticProd, SNorm::ProbSum) => go(ys, tab, |y, m| {
            snorm(SNorm::ProbSum, y, tnorm(TNorm::DrasticProd, d, m))
        }),
        (TNorm::DrasticProd, SNorm::BoundedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::BoundedSum, y, tnorm(TNorm::DrasticProd, d, m))
        }),
        (TNorm::DrasticProd, SNorm::NormalizedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::NormalizedSum, y, tnorm(TNorm::DrasticProd, d, m))
        }),
        (TNorm::DrasticProd, SNorm::DrasticSum) => go(ys, tab, |y, m| {
            snorm(SNorm::DrasticSum, y, tnorm(TNorm::DrasticProd, d, m))
        }),
        (TNorm::DrasticProd, SNorm::NilpotentMax) => go(ys, tab, |y, m| {
            snorm(SNorm::NilpotentMax, y, tnorm(TNorm::DrasticProd, d, m))
        }),
        (TNorm::DrasticProd, SNorm::EinsteinSum) => go(ys, tab, |y, m| {
            snorm(SNorm::EinsteinSum, y, tnorm(TNorm::DrasticProd, d, m))
        }),
        (TNorm::DrasticProd, SNorm::HamacherSum) => go(ys, tab, |y, m| {
            snorm(SNorm::HamacherSum, y, tnorm(TNorm::DrasticProd, d, m))
        }),
        (TNorm::DrasticProd, SNorm::Sum) => go(ys, tab, |y, m| {
            snorm(SNorm::Sum, y, tnorm(TNorm::DrasticProd, d, m))
        }),
        (TNorm::NilpotentMin, SNorm::Max) => go(ys, tab, |y, m| {
            snorm(SNorm::Max, y, tnorm(TNorm::NilpotentMin, d, m))
        }),
        (TNorm::NilpotentMin, SNorm::ProbSum) => go(ys, tab, |y, m| {
            snorm(SNorm::ProbSum, y, tnorm(TNorm::NilpotentMin, d, m))
        }),
        (TNorm::NilpotentMin, SNorm::BoundedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::BoundedSum, y, tnorm(TNorm::NilpotentMin, d, m))
        }),
        (TNorm::NilpotentMin, SNorm::NormalizedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::NormalizedSum, y, tnorm(TNorm::NilpotentMin, d, m))
        }),
        (TNorm::NilpotentMin, SNorm::DrasticSum) => go(ys, tab, |y, m| {
            snorm(SNorm::DrasticSum, y, tnorm(TNorm::NilpotentMin, d, m))
        }),
        (TNorm::NilpotentMin, SNorm::NilpotentMax) => go(ys, tab, |y, m| {
            snorm(SNorm::NilpotentMax, y, tnorm(TNorm::NilpotentMin, d, m))
        }),
        (TNorm::NilpotentMin, SNorm::EinsteinSum) => go(ys, tab, |y, m| {
            snorm(SNorm::EinsteinSum, y, tnorm(TNorm::NilpotentMin, d, m))
        }),
        (TNorm::NilpotentMin, SNorm::HamacherSum) => go(ys, tab, |y, m| {
            snorm(SNorm::HamacherSum, y, tnorm(TNorm::NilpotentMin, d, m))
        }),
        (TNorm::NilpotentMin, SNorm::Sum) => go(ys, tab, |y, m| {
            snorm(SNorm::Sum, y, tnorm(TNorm::NilpotentMin, d, m))
        }),
        (TNorm::HamacherProd, SNorm::Max) => go(ys, tab, |y, m| {
            snorm(SNorm::Max, y, tnorm(TNorm::HamacherProd, d, m))
        }),
        (TNorm::HamacherProd, SNorm::ProbSum) => go(ys, tab, |y, m| {
            snorm(SNorm::ProbSum, y, tnorm(TNorm::HamacherProd, d, m))
        }),
        (TNorm::HamacherProd, SNorm::BoundedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::BoundedSum, y, tnorm(TNorm::HamacherProd, d, m))
        }),
        (TNorm::HamacherProd, SNorm::NormalizedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::NormalizedSum, y, tnorm(TNorm::HamacherProd, d, m))
        }),
        (TNorm::HamacherProd, SNorm::DrasticSum) => go(ys, tab, |y, m| {
            snorm(SNorm::DrasticSum, y, tnorm(TNorm::HamacherProd, d, m))
        }),
        (TNorm::HamacherProd, SNorm::NilpotentMax) => go(ys, tab, |y, m| {
            snorm(SNorm::NilpotentMax, y, tnorm(TNorm::HamacherProd, d, m))
        }),
        (TNorm::HamacherProd, SNorm::EinsteinSum) => go(ys, tab, |y, m| {
            snorm(SNorm::EinsteinSum, y, tnorm(TNorm::HamacherProd, d, m))
        }),
        (TNorm::HamacherProd, SNorm::HamacherSum) => go(ys, tab, |y, m| {
            snorm(SNorm::HamacherSum, y, tnorm(TNorm::HamacherProd, d, m))
        }),
        (TNorm::HamacherProd, SNorm::Sum) => go(ys, tab, |y, m| {
            snorm(SNorm::Sum, y, tnorm(TNorm::HamacherProd, d, m))
        }),
        (TNorm::EinsteinProd, SNorm::Max) => go(ys, tab, |y, m| {
            snorm(SNorm::Max, y, tnorm(TNorm::EinsteinProd, d, m))
        }),
        (TNorm::EinsteinProd, SNorm::ProbSum) => go(ys, tab, |y, m| {
            snorm(SNorm::ProbSum, y, tnorm(TNorm::EinsteinProd, d, m))
        }),
        (TNorm::EinsteinProd, SNorm::BoundedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::BoundedSum, y, tnorm(TNorm::EinsteinProd, d, m))
        }),
        (TNorm::EinsteinProd, SNorm::NormalizedSum) => go(ys, tab, |y, m| {
            snorm(SNorm::NormalizedSum, y, tnorm(TNorm::EinsteinProd, d, m))
        }),
        (TNorm::EinsteinProd, SNorm::DrasticSum) => go(ys, tab, |y, m| {
            snorm(SNorm::DrasticSum, y, tnorm(TNorm::EinsteinProd, d, m))
        }),
        (TNorm::EinsteinProd, SNorm::NilpotentMax) => go(ys, tab, |y, m| {
            snorm(SNorm::NilpotentMax, y, tnorm(TNorm::EinsteinProd, d, m))
        }),
        (TNorm::EinsteinProd, SNorm::EinsteinSum) => go(ys, tab, |y, m| {
            snorm(SNorm::EinsteinSum, y, tnorm(TNorm::EinsteinProd, d, m))
        }),
        (TNorm::EinsteinProd, SNorm::HamacherSum) => go(ys, tab, |y, m| {
            snorm(SNorm::HamacherSum, y, tnorm(TNorm::EinsteinProd, d, m))
        }),
        (TNorm::EinsteinProd, SNorm::Sum) => go(ys, tab, |y, m| {
            snorm(SNorm::Sum, y, tnorm(TNorm::EinsteinProd, d, m))
        }),
    }
}

/// ACCU operators that keep values in [0, 1 + 1e-9] when both operands are: the bound grows by
/// a few ulps per operation at most (a + b − a·b, (a + b)/(1 + a·b) …), so no NaN or inf can
/// appear. Not `SUM` (unbounded) and not `HSUM` ((a + b − 2ab)/(1 − ab) is unbounded when
/// a·b is within rounding of 1).
fn unit_preserving(accu: SNorm) -> bool {
    !matches!(accu, SNorm::Sum | SNorm::HamacherSum)
}

/// The iteration order of the `HashMap<Double, Double>` that jFuzzyLogic fills with the
/// singleton points of output `o`: every rule, in order, puts each point of each of its
/// conclusions (whatever its degree), so the key set and insertion order are fixed. Java iterates
/// buckets in index order (`hash ^ hash >>> 16` masked by the final capacity, which doubles from
/// 16 whenever the size passes ¾ of it) and each bucket in insertion order. Empty when a point is
/// not a literal (its key would change between evaluations).
fn java_key_order(o: usize, rules: &[RuleC], terms: &[TermC]) -> Vec<f64> {
    let mut keys: Vec<f64> = Vec::new();
    for r in rules {
        for (c, _) in &r.consequents {
            if c.out != o {
                continue;
            }
            let xs: Vec<f64> = match &terms[c.term].shape {
                Shape::Singleton {
                    x: ir::Value::Const(x),
                } => vec![*x],
                Shape::Singletons { points } => points.iter().map(|p| p.0).collect(),
                _ => return Vec::new(),
            };
            for x in xs {
                if !keys.iter().any(|k| k.to_bits() == x.to_bits()) {
                    keys.push(x);
                }
            }
        }
    }
    let mut cap = 16usize;
    while keys.len() * 4 > cap * 3 {
        cap *= 2;
    }
    let bucket = |x: f64| {
        let bits = x.to_bits();
        let h = (bits ^ (bits >> 32)) as u32;
        ((h ^ (h >> 16)) as usize) & (cap - 1)
    };
    // Stable: equal buckets keep insertion order.
    keys.sort_by_key(|x| bucket(*x));
    keys
}

/// The panic of [`Engine::evaluate`] on slices of the wrong lengths (a caller bug), kept out
/// of the evaluation's code.
#[cold]
#[inline(never)]
fn wrong_lengths(inputs: usize, outputs: usize, n_inputs: usize, n_outputs: usize) -> ! {
    panic!(
        "evaluate: {inputs} inputs and {outputs} outputs given, the block has \
         {n_inputs} input and {n_outputs} output variables (one value per input variable, \
         one slot per output variable)"
    )
}

/// The profile's handling of a defuzzified value: `NC` / `DEFAULT`, `LOCK : PREVIOUS`,
/// `LOCK : RANGE` (`fired`: some activation had a degree ≠ 0, read by `iec` only). Remembers the
/// result as the output's previous value.
#[inline]
fn settle(sem: Semantics, o: &mut Out, raw: f64, fired: bool) -> f64 {
    let prev = o.prev;
    let value = match sem {
        Semantics::Iec => {
            let mut v = if !fired || raw.is_nan() {
                match o.default {
                    DefaultValue::Value(d) if !d.is_nan() => d,
                    _ => prev,
                }
            } else {
                raw
            };
            if o.lock_range {
                v = v.clamp(o.range.0, o.range.1);
            }
            v
        }
        Semantics::Fuzzylite => {
            let mut v = raw;
            if o.lock_previous && v.is_nan() {
                v = prev;
            }
            if v.is_nan()
                && let DefaultValue::Value(d) = o.default
            {
                v = d;
            }
            if o.lock_range && !v.is_nan() {
                v = v.clamp(o.range.0, o.range.1);
            }
            v
        }
        Semantics::Jfuzzylogic => {
            if raw.is_nan() {
                match o.default {
                    DefaultValue::Value(d) if !d.is_nan() => d,
                    _ => prev,
                }
            } else {
                raw
            }
        }
        // fis.c `fisEvaluate` / `defuzzCentroid`: "Average of the range of this output
        // variable is used as the output value" (a `DEFAULT` the file gives still wins).
        Semantics::Matlab => {
            if !fired || raw.is_nan() {
                match o.default {
                    DefaultValue::Value(d) if !d.is_nan() => d,
                    _ => 0.5 * (o.range.0 + o.range.1),
                }
            } else {
                raw
            }
        }
        // The toolkit returns what its defuzzifier computes (0/0 = NaN when nothing fired).
        Semantics::Octave => match o.default {
            DefaultValue::Value(d) if raw.is_nan() && !d.is_nan() => d,
            _ => raw,
        },
    };
    o.prev = value;
    value
}

/// A weighted term's value `z` when it is not a [`Z::Const`] / [`Z::Linear`] (a singleton at a
/// variable, a Tsukamoto term, a function): what the weighted defuzzifiers multiply `w` by.
fn z_other(tc: &TermC, w: f64, values: &[f64], sem: Semantics) -> f64 {
    match &tc.shape {
        Shape::Singleton { x } => shapes::val(*x, values),
        s if s.is_monotonic() => tsukamoto(s, tc.height, w, values),
        s => tc.height * membership(s, w, values, tc.var, sem),
    }
}

/// A rule condition's degree over the fuzzified inputs `ts`; `output(term, var)` is the degree
/// of a proposition on an output variable ([`Cond::Output`]).
fn degree<F: Fn(usize, usize) -> f64>(
    c: &Cond,
    and: TNorm,
    or: SNorm,
    ts: &[TermState],
    output: &F,
) -> f64 {
    let sub = |c: &Cond| degree(c, and, or, ts, output);
    match c {
        Cond::AndInputs(a, b) => tnorm(and, ts[*a].mu, ts[*b].mu),
        Cond::Input(t) => ts[*t].mu,
        Cond::Output { term, var } => output(*term, *var),
        Cond::Hedged(inner, hs) => hedges(hs, sub(inner)),
        Cond::Zero => 0.0,
        Cond::Not(arg) => 1.0 - sub(arg),
        Cond::And(l, r) => tnorm(and, sub(l), sub(r)),
        Cond::Or(l, r) => snorm(or, sub(l), sub(r)),
    }
}

/// The condition reads an output variable.
fn reads_output(c: &Cond) -> bool {
    match c {
        Cond::Output { .. } => true,
        Cond::Hedged(inner, _) | Cond::Not(inner) => reads_output(inner),
        Cond::And(l, r) | Cond::Or(l, r) => reads_output(l) || reads_output(r),
        Cond::AndInputs(..) | Cond::Input(_) | Cond::Zero => false,
    }
}

/// Evaluates a plain rule on input terms (not [`RuleKind::Tree`]) and records its conclusions;
/// returns its degree. The hot loop of small systems: every buffer is a local slice.
#[inline(always)]
fn fire_plain(
    r: &RuleF,
    cons: &[ConsF],
    ts: &mut [TermState],
    outs: &mut [Out],
    acts: &mut [Act],
) -> f64 {
    let d = match r.kind {
        RuleKind::AndMin => norms::nmin(ts[r.a].mu, ts[r.b].mu),
        RuleKind::AndProd => ts[r.a].mu * ts[r.b].mu,
        RuleKind::And => tnorm(r.and, ts[r.a].mu, ts[r.b].mu),
        _ => ts[r.a].mu,
    };
    if d == 0.0 && r.skip_zero {
        return d;
    }
    let rule_degree = d;
    let d = if r.sanitize { activation_degree(d) } else { d };
    for c in &cons[r.cons_start..r.cons_end] {
        if c.acts || c.fired {
            let o = &mut outs[c.out];
            if c.acts {
                acts[o.acts_start + o.acts_len] = Act {
                    term: c.term,
                    degree: d,
                    act: r.act,
                    accu: c.accu,
                };
                o.acts_len += 1;
            }
            o.fired |= d != 0.0;
        }
        let st = &mut ts[c.term];
        st.deg = if st.seen { snorm(c.accu, st.deg, d) } else { d };
        st.seen = true;
    }
    rule_degree
}

/// pyfuzzylite's `Activated.degree` setter (`np.nan_to_num(nan=0, neginf=0, posinf=1)`): a rule
/// whose degree is NaN (a NaN input, `seldom` of a degree above 1) activates nothing, in the
/// fuzzylite profile.
#[inline]
fn activation_degree(d: f64) -> f64 {
    if d.is_finite() {
        d
    } else if d == f64::INFINITY {
        1.0
    } else {
        0.0
    }
}

/// The interpreter's samples of an integral output when neither the caller nor the file sets a
/// resolution.
pub const DEFAULT_RESOLUTION: u32 = 1000;

/// Per block term: the index of the engine term that is its complement, if a negated
/// conclusion names it ([`ir::FunctionBlock::complement_terms`]).
fn complements(block: &ir::FunctionBlock) -> Vec<Option<usize>> {
    block
        .complement_terms()
        .into_iter()
        .map(|t| t.map(|t| t.index()))
        .collect()
}

/// The outputs as the evaluation loop keeps them, with their sample points; and the sizes of
/// the activation and term-order buffers they index.
fn compile_outputs(
    block: &ir::FunctionBlock,
    resolved: &Resolved,
    n_samples: usize,
) -> (Vec<Out>, usize, usize) {
    let jfl = resolved.semantics == Semantics::Jfuzzylogic;
    let complement_of = complements(block);
    // Conclusions per output, to size the activation buffers.
    let mut n_acts = vec![0usize; resolved.outputs.len()];
    for c in block
        .rule_blocks
        .iter()
        .flat_map(|(_, rb)| &rb.rules)
        .flat_map(|r| &r.consequents)
    {
        if let Some(o) = resolved.output_of_var[c.var.index()] {
            n_acts[o] += 1;
        }
    }
    let mut outs = Vec::new();
    let (mut acts_start, mut order_start) = (0, 0);
    for (o, out) in resolved.outputs.iter().enumerate() {
        let v = &block.variables[out.var];
        let mut xs = Vec::new();
        if let (Method::Integral(_), Some((lo, hi))) = (out.method, out.universe)
            && lo.is_finite()
            && hi.is_finite()
        {
            let n_samples = out.resolution.map_or(n_samples, |n| n as usize);
            let step = (hi - lo) / n_samples as f64;
            if resolved.semantics.is_toolbox() {
                // fis.c `fisEvaluate`: `X[j] = min + step*j`, step = (max − min)/(n − 1).
                let step = (hi - lo) / (n_samples - 1) as f64;
                xs.extend((0..n_samples).map(|i| lo + step * i as f64));
            } else if jfl {
                let mut x = lo;
                for _ in 0..n_samples {
                    xs.push(x);
                    x += step;
                }
            } else {
                xs.extend((0..n_samples).map(|i| lo + (i as f64 + 0.5) * step));
            }
        }
        outs.push(Out {
            var: out.var.index(),
            method: out.method,
            range: out.universe.unwrap_or((f64::NEG_INFINITY, f64::INFINITY)),
            buf: vec![0.0; xs.len()],
            xs,
            default: out.default,
            lock_previous: out.lock_previous,
            lock_range: out.lock_range,
            enabled: v.enabled,
            acts_start,
            acts_len: 0,
            order_start,
            order_len: 0,
            prev: 0.0,
            bare: out.bare,
            fired: false,
            need_acts: true,
            java_order: Vec::new(),
            others: Vec::new(),
        });
        acts_start += n_acts[o];
        // Room for the complements of its terms too (negated conclusions are terms of their own).
        let complemented = v
            .terms
            .iter()
            .filter(|t| complement_of[t.index()].is_some());
        order_start += v.terms.len() + complemented.count();
    }
    (outs, acts_start, order_start)
}

/// The enabled rules, in evaluation order, with the operators `resolved` gives them; their
/// names; and each rule block's range of them.
fn compile_rules(
    block: &ir::FunctionBlock,
    resolved: &Resolved,
    complement_of: &[Option<usize>],
) -> (Vec<RuleC>, Vec<String>, Vec<(usize, usize)>) {
    let mut rules = Vec::new();
    let mut rule_names = Vec::new();
    let mut block_ranges = Vec::new();
    for (bh, rb) in block.rule_blocks.iter() {
        let bi = bh.index();
        let ops = &resolved.rule_blocks[bi];
        let block_start = rules.len();
        let bname = rb
            .name
            .clone()
            .unwrap_or_else(|| format!("block{}", bi + 1));
        for (ri, r) in rb.rules.iter().enumerate().filter(|_| rb.enabled) {
            let consequents = r
                .consequents
                .iter()
                .enumerate()
                .filter_map(|(ci, c)| {
                    let o = resolved.output_of_var[c.var.index()]?;
                    let term = match complement_of[c.term.index()] {
                        Some(t) if c.complement => t,
                        _ => c.term.index(),
                    };
                    let cons = ConsC {
                        out: o,
                        term,
                        hedges: c.hedges.clone(),
                        weight: resolved.weight(r, ci),
                    };
                    Some((cons, resolved.accu(bi, o)))
                })
                .collect();
            rule_names.push(match r.number {
                Some(n) => format!("{bname}.{n}"),
                None => format!("{bname}.#{}", ri + 1),
            });
            rules.push(RuleC {
                antecedent: compile_cond(&r.antecedent, block, &resolved.output_of_var),
                and: ops.and,
                or: ops.or,
                act: ops.act,
                consequents,
                skip_zero: false,
                plain: false,
                cons_start: 0,
                cons_end: 0,
            });
        }
        block_ranges.push((block_start, rules.len()));
    }
    (rules, rule_names, block_ranges)
}

/// `matlab`: each weighted output's [`Out::others`], the enabled rules that do not conclude it,
/// with the weight fis.c gives the rule's firing strength (a `.fis` rule has one weight, on
/// each of its conclusions; the first one's is taken). A rule without any conclusion is not in
/// the IR's rules with a weight: it adds nothing.
fn matlab_others(outs: &mut [Out], rules: &[RuleC]) {
    for (o, out) in outs.iter_mut().enumerate() {
        if !matches!(out.method, Method::Weighted { .. }) {
            continue;
        }
        out.others = rules
            .iter()
            .enumerate()
            .filter(|(_, r)| r.consequents.iter().all(|(c, _)| c.out != o))
            .filter_map(|(ri, r)| r.consequents.first().map(|(c, _)| (ri, c.weight)))
            .collect();
    }
}

/// The order in which each weighted output sums its terms: the order the rules first name
/// them (pyfuzzylite's grouping order, which includes zero activations); fixed, so computed
/// here.
fn weighted_order(outs: &mut [Out], rules: &[RuleC], len: usize) -> Vec<usize> {
    let mut order = vec![0usize; len];
    for (o, out) in outs.iter_mut().enumerate() {
        for r in rules {
            for (c, _) in &r.consequents {
                let seen =
                    order[out.order_start..out.order_start + out.order_len].contains(&c.term);
                if c.out == o && !seen {
                    order[out.order_start + out.order_len] = c.term;
                    out.order_len += 1;
                }
            }
        }
    }
    order
}

/// Marks the rules whose zero degree changes nothing ([`RuleC::skip_zero`]).
fn mark_skips(rules: &mut [RuleC], outs: &[Out], sem: Semantics) {
    let (fl, jfl) = (sem == Semantics::Fuzzylite, sem == Semantics::Jfuzzylogic);
    for r in rules.iter_mut() {
        r.skip_zero = r.consequents.iter().all(|(c, accu)| {
            let out = &outs[c.out];
            // pyfuzzylite adds every activation, even of degree 0; these accumulations
            // change a degree above 1 (a term height > 1, an unbounded OR) when adding 0.
            let zero_changes = fl
                && matches!(
                    accu,
                    SNorm::BoundedSum | SNorm::NormalizedSum | SNorm::NilpotentMax
                );
            c.hedges.is_empty()
                && !zero_changes
                && (0.0..=1.0).contains(&c.weight)
                && match out.method {
                    Method::Integral(_) => true,
                    Method::Weighted { .. } => !jfl || !out.java_order.is_empty(),
                }
        });
    }
}

/// Marks the outputs whose defuzzifier reads the activations ([`Out::need_acts`]).
fn mark_need_acts(
    outs: &mut [Out],
    block: &ir::FunctionBlock,
    out_of_var: &[Option<usize>],
    jfl: bool,
) {
    for (o, out) in outs.iter_mut().enumerate() {
        out.need_acts = match out.method {
            Method::Integral(_) => true,
            Method::Weighted { .. } => {
                jfl || block.terms.iter().any(|(_, t)| {
                    out_of_var[t.variable.index()] == Some(o)
                        && matches!(t.shape, Shape::Singletons { .. })
                })
            }
        };
    }
}

/// Every rule's conclusions on enabled outputs, flattened for the evaluation loop (rules
/// record their range of them and whether they are plain).
fn flatten_conclusions(rules: &mut [RuleC], outs: &[Out], sem: Semantics) -> Vec<ConsF> {
    let mut cons = Vec::new();
    for r in rules.iter_mut() {
        r.plain = r
            .consequents
            .iter()
            .all(|(c, _)| c.hedges.is_empty() && c.weight == 1.0);
        r.cons_start = cons.len();
        // Conclusions on disabled outputs change nothing: left out.
        cons.extend(
            r.consequents
                .iter()
                .filter(|(c, _)| outs[c.out].enabled)
                .map(|(c, accu)| ConsF {
                    out: c.out,
                    term: c.term,
                    accu: *accu,
                    acts: outs[c.out].need_acts,
                    fired: sem == Semantics::Iec || sem == Semantics::Matlab,
                }),
        );
        r.cons_end = cons.len();
    }
    cons
}

/// The sparse index: rule blocks made only of `x IS a [AND y IS b]` rules that may skip a zero
/// degree are evaluated sparsely, only the rules whose first term has μ ≠ 0. Returns the
/// blocks, each term's range in the list of rules it starts, that list, and the largest block.
#[allow(clippy::type_complexity)]
fn sparse_index(
    n_terms: usize,
    rules: &[RuleC],
    block_ranges: &[(usize, usize)],
) -> (Vec<BlockC>, Vec<(usize, usize)>, Vec<usize>, usize) {
    let mut blocks = Vec::new();
    let mut by_term: Vec<Vec<usize>> = vec![Vec::new(); n_terms];
    for &(start, end) in block_ranges {
        let sparse = end - start >= SPARSE_MIN_RULES
            && rules[start..end].iter().all(|r| {
                r.skip_zero && matches!(r.antecedent, Cond::AndInputs(..) | Cond::Input(_))
            });
        if sparse {
            for (ri, r) in rules.iter().enumerate().take(end).skip(start) {
                let first = match r.antecedent {
                    Cond::AndInputs(a, _) | Cond::Input(a) => a,
                    _ => unreachable!("checked above"),
                };
                by_term[first].push(ri);
            }
        }
        blocks.push(BlockC {
            start,
            end,
            sparse,
            activation: ir::Activation::General,
        });
    }
    let mut sparse_start = vec![(0usize, 0usize); n_terms];
    let mut sparse_rules = Vec::new();
    for (t, list) in by_term.iter().enumerate() {
        sparse_start[t] = (sparse_rules.len(), list.len());
        sparse_rules.extend_from_slice(list);
    }
    let max_block = block_ranges.iter().map(|(a, b)| b - a).max().unwrap_or(0);
    (blocks, sparse_start, sparse_rules, max_block)
}

/// The value of each weighted term, in `order`: a constant, a linear function of the inputs
/// (its coefficients in the returned list), or computed per evaluation.
fn weighted_values(terms: &[TermC], order: &[usize], inputs: &[usize]) -> (Vec<Z>, Vec<f64>) {
    // The inputs are the first variables (what `shapes::linear` reads).
    let inputs_first = inputs.iter().enumerate().all(|(k, &v)| k == v);
    let mut lin = Vec::new();
    let wz: Vec<Z> = order
        .iter()
        .map(|&t| {
            let tc = &terms[t];
            match &tc.shape {
                Shape::Singleton {
                    x: ir::Value::Const(x),
                } if x.is_finite() => Z::Const(*x),
                Shape::Constant { value } if (tc.height * value).is_finite() => {
                    Z::Const(tc.height * value)
                }
                Shape::Linear {
                    coefficients,
                    constant,
                } if inputs_first && coefficients.len() <= inputs.len() => {
                    let start = lin.len();
                    lin.extend_from_slice(coefficients);
                    let sum: f64 = coefficients.iter().map(|c| c.abs()).sum();
                    let bound = (sum + constant.abs() + 1.0) * tc.height.abs().max(1.0);
                    Z::Linear {
                        start,
                        len: coefficients.len(),
                        constant: *constant,
                        height: tc.height,
                        bounded: bound.is_finite() && bound * INPUT_BOUND < 1e300,
                    }
                }
                _ => Z::Other,
            }
        })
        .collect();
    (wz, lin)
}

/// The rules as the evaluation loop reads them.
fn flat_rules(rules: &[RuleC], fl: bool) -> Vec<RuleF> {
    rules
        .iter()
        .map(|r| {
            let (kind, a, b) = match r.antecedent {
                Cond::Input(a) => (RuleKind::Input, a, 0),
                Cond::AndInputs(a, b) if r.and == TNorm::Min => (RuleKind::AndMin, a, b),
                Cond::AndInputs(a, b) if r.and == TNorm::Prod => (RuleKind::AndProd, a, b),
                Cond::AndInputs(a, b) => (RuleKind::And, a, b),
                _ => (RuleKind::Tree, 0, 0),
            };
            RuleF {
                kind,
                a,
                b,
                and: r.and,
                act: r.act,
                skip_zero: r.skip_zero,
                plain: r.plain,
                sanitize: fl,
                cons_start: r.cons_start,
                cons_end: r.cons_end,
            }
        })
        .collect()
}

/// Records an activation of output term `term` with `degree` (under `act`, accumulated by
/// `accu`): in the output's activation list and into the term's accumulated degree.
#[inline(always)]
fn record_act(
    acts: &mut [Act],
    o: &mut Out,
    st: &mut TermState,
    term: usize,
    degree: f64,
    act: TNorm,
    accu: SNorm,
) {
    acts[o.acts_start + o.acts_len] = Act {
        term,
        degree,
        act,
        accu,
    };
    o.acts_len += 1;
    o.fired |= degree != 0.0;
    st.deg = if st.seen {
        snorm(accu, st.deg, degree)
    } else {
        degree
    };
    st.seen = true;
}

impl Engine {
    /// Compiles `block` for evaluation under `options`. Fails, with every problem found, when the
    /// block needs something the profile does not supply (a missing `ACCU` in `iec`, an integral
    /// defuzzifier without a usable `RANGE`, …): [`resolve()`]'s errors.
    pub fn new(block: &ir::FunctionBlock, options: &EngineOptions) -> Result<Engine, Vec<Finding>> {
        let resolved = resolve(block, options)?;
        Ok(Engine::from_resolved(block, &resolved))
    }

    /// Compiles `block` as `resolved` reads it (which must have been resolved from `block`).
    pub fn from_resolved(block: &ir::FunctionBlock, resolved: &Resolved) -> Engine {
        let sem = resolved.semantics;
        let jfl = sem == Semantics::Jfuzzylogic;
        let fl = sem == Semantics::Fuzzylite;
        let n_samples = resolved.resolution.unwrap_or(DEFAULT_RESOLUTION) as usize;
        let nvars = block.variables.len();
        let inputs: Vec<usize> = block.inputs().map(|(h, _)| h.index()).collect();
        let input_names = block.inputs().map(|(_, v)| v.name.clone()).collect();
        let input_ranges = block.inputs().map(|(_, v)| v.range).collect();
        let output_names = block.outputs().map(|(_, v)| v.name.clone()).collect();

        let mut terms: Vec<TermC> = block
            .terms
            .iter()
            .map(|(_, t)| TermC {
                shape: t.shape.clone(),
                height: t.height,
                var: t.variable.index(),
                table: None,
                table_nan_free: false,
                table_unit: false,
                complement: false,
            })
            .collect();
        // Negated conclusions: one engine term per complemented output term, after the
        // block's terms (its table is 1 − μ at the output's samples, `tabulate`).
        let complement_of = complements(block);
        for (t, c) in complement_of.iter().enumerate() {
            if c.is_some() {
                let mut tc = terms[t].clone();
                tc.complement = true;
                terms.push(tc);
            }
        }

        let out_of_var = resolved.output_of_var.clone();
        let mut out_term_list = Vec::new();
        let mut out_term_names = Vec::new();
        for (_, v) in block.outputs() {
            for t in &v.terms {
                out_term_list.push(t.index());
                out_term_names.push(format!("{}.{}", v.name, block.terms[*t].name));
            }
            for t in &v.terms {
                if let Some(c) = complement_of[t.index()] {
                    out_term_list.push(c);
                    out_term_names.push(format!("{}.NOT {}", v.name, block.terms[*t].name));
                }
            }
        }
        let (mut compiled_outs, acts_start, order_start) =
            compile_outputs(block, resolved, n_samples);
        let (mut rules, rule_names, block_ranges) = compile_rules(block, resolved, &complement_of);
        if jfl {
            for (o, out) in compiled_outs.iter_mut().enumerate() {
                if matches!(out.method, Method::Weighted { .. }) {
                    out.java_order = java_key_order(o, &rules, &terms);
                }
            }
        }
        if sem == Semantics::Matlab {
            matlab_others(&mut compiled_outs, &rules);
        }
        let order = weighted_order(&mut compiled_outs, &rules, order_start);
        mark_skips(&mut rules, &compiled_outs, sem);
        mark_need_acts(&mut compiled_outs, block, &out_of_var, jfl);
        let cons = flatten_conclusions(&mut rules, &compiled_outs, sem);
        let (mut blocks, sparse_start, sparse_rules, max_block) =
            sparse_index(block.terms.len(), &rules, &block_ranges);
        for (b, (_, rb)) in blocks.iter_mut().zip(block.rule_blocks.iter()) {
            if !rb.activation.is_general() {
                b.activation = rb.activation;
                b.sparse = false;
            }
        }
        let mut general_terms = vec![false; terms.len()];
        for b in blocks.iter().filter(|b| b.activation.is_general()) {
            for r in &rules[b.start..b.end] {
                for (c, _) in &r.consequents {
                    general_terms[c.term] = true;
                }
            }
        }

        let input_terms: Vec<usize> = (0..block.terms.len())
            .filter(|&t| out_of_var[block.terms.as_slice()[t].variable.index()].is_none())
            .collect();
        let fuzz = input_terms
            .iter()
            .map(|&t| Fz {
                term: t,
                var: terms[t].var,
                height: terms[t].height,
                kern: Kern::compile(&terms[t].shape, sem),
            })
            .collect();
        let (wz, lin) = weighted_values(&terms, &order, &inputs);
        let rf = flat_rules(&rules, fl);
        let n_inputs_for_redo = inputs.len();
        let n_terms = terms.len();
        let mut engine = Engine {
            sem,
            input_names,
            output_names,
            rule_names,
            out_term_names,
            inputs,
            input_ranges,
            out_of_var,
            terms,
            tables: Vec::new(),
            rules,
            outs: compiled_outs,
            out_term_list,
            general_terms,
            input_terms,
            rf,
            cons,
            fuzz,
            wz,
            lin,
            inputs_bounded: false,
            values: vec![f64::NAN; nvars],
            ts: vec![TermState::default(); n_terms],
            acts: vec![
                Act {
                    term: 0,
                    degree: 0.0,
                    act: TNorm::Min,
                    accu: SNorm::Max
                };
                acts_start
            ],
            order,
            rule_deg: Vec::new(),
            act_deg: Vec::new(),
            act_order: Vec::new(),
            input_locked: block.inputs().map(|(_, v)| v.lock_range).collect(),
            points: Vec::new(),
            n_points: 0,
            blocks,
            sparse_start,
            sparse_rules,
            candidates: vec![0; max_block],
            n_candidates: 0,
            fast: None,
            redone: false,
            redo_inputs: vec![0.0; n_inputs_for_redo],
        };
        // jFuzzyLogic's discrete defuzzifier keeps one point per singleton of an output.
        let cap = block
            .outputs()
            .map(|(_, v)| {
                v.terms
                    .iter()
                    .map(|t| match &block.terms[*t].shape {
                        Shape::Singletons { points } => points.len(),
                        _ => 1,
                    })
                    .sum::<usize>()
            })
            .max()
            .unwrap_or(0);
        engine.points = vec![(0.0, 0.0); cap];
        engine.rule_deg = vec![0.0; engine.rules.len()];
        engine.act_deg = vec![0.0; engine.rules.len()];
        engine.act_order = vec![0; engine.rules.len()];
        engine.tabulate();
        engine.fast = Fast::plan(&engine);
        engine.reset();
        engine
    }

    /// Samples every constant-parameter output term at its output's sample points.
    fn tabulate(&mut self) {
        let zeros = vec![0.0; self.values.len()];
        for ti in 0..self.terms.len() {
            let Some(o) = self.out_of_var[self.terms[ti].var] else {
                continue;
            };
            let out = &self.outs[o];
            if !matches!(out.method, Method::Integral(_)) || out.xs.is_empty() {
                continue;
            }
            let t = &self.terms[ti];
            if !shapes::is_constant(&t.shape) {
                continue;
            }
            let start = self.tables.len();
            let (mut lo, mut hi) = (usize::MAX, 0);
            let mut nan_free = true;
            for (i, &x) in out.xs.iter().enumerate() {
                let m = t.height * membership(&t.shape, x, &zeros, t.var, self.sem);
                let m = if t.complement { 1.0 - m } else { m };
                if m != 0.0 {
                    lo = lo.min(i);
                    hi = i + 1;
                }
                nan_free &= !m.is_nan();
                self.tables.push(m);
            }
            self.terms[ti].table_nan_free = nan_free;
            self.terms[ti].table_unit =
                self.tables[start..].iter().all(|m| (0.0..=1.0).contains(m));
            if lo == usize::MAX {
                lo = 0;
                hi = 0;
            }
            self.terms[ti].table = Some((start, lo, hi));
        }
    }

    /// Input variable names, declaration order.
    pub fn input_names(&self) -> &[String] {
        &self.input_names
    }

    /// Output variable names, declaration order.
    pub fn output_names(&self) -> &[String] {
        &self.output_names
    }

    /// One name per rule (`block.number`, or `block.#k` for unnumbered rules), in evaluation
    /// order: the order of [`Trace::rule_degrees`].
    pub fn rule_names(&self) -> &[String] {
        &self.rule_names
    }

    /// `output.term` for every output term, each output's terms followed by `output.NOT term`
    /// for those a negated conclusion names (`Consequent::complement`): the order of
    /// [`Trace::term_activations`].
    pub fn output_term_names(&self) -> &[String] {
        &self.out_term_names
    }

    /// The degree of every rule in the last evaluation ([`Engine::rule_names`] order).
    pub fn last_rule_degrees(&self) -> &[f64] {
        match &self.fast {
            Some(f) => f.rule_degrees(),
            None => &self.rule_deg,
        }
    }

    /// The profile this engine evaluates.
    pub fn semantics(&self) -> Semantics {
        self.sem
    }

    /// Forgets the `NC` / `LOCK : PREVIOUS` state (and jFuzzyLogic's previous crisp outputs).
    pub fn reset(&mut self) {
        let initial = if self.sem == Semantics::Iec {
            0.0
        } else {
            f64::NAN
        };
        for o in &mut self.outs {
            o.prev = if o.bare && self.sem == Semantics::Jfuzzylogic {
                0.0
            } else {
                initial
            };
            self.values[o.var] = o.prev;
            if let Some(f) = &mut self.fast {
                f.set_value(o.var, o.prev);
            }
        }
    }

    /// Evaluates one row: `inputs` in [`Engine::input_names`] order, `outputs` in
    /// [`Engine::output_names`] order. Allocates nothing.
    ///
    /// # Panics
    /// When the slice lengths do not match the block's variables (a caller bug).
    #[inline]
    pub fn evaluate(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        self.run(inputs, outputs);
    }

    /// As [`Engine::evaluate`], and fills `trace` (made with [`Trace::new`] for this engine).
    pub fn evaluate_traced(&mut self, inputs: &[f64], outputs: &mut [f64], trace: &mut Trace) {
        self.redone = false;
        self.run(inputs, outputs);
        let on_fast = !self.redone;
        trace.rule_degrees.copy_from_slice(self.last_rule_degrees());
        for (k, &t) in self.out_term_list.iter().enumerate() {
            trace.term_activations[k] = match &self.fast {
                Some(f) if on_fast => f.activation(t),
                _ if self.ts[t].seen => self.ts[t].deg,
                _ => 0.0,
            };
        }
    }

    /// Evaluates consecutive rows in order on this engine (so `NC` state carries over):
    /// `rows` is row-major with one column per input, `out` one column per output.
    ///
    /// # Panics
    /// When the lengths are not whole rows of matching count.
    pub fn evaluate_batch(&mut self, rows: &[f64], out: &mut [f64]) {
        let ni = self.inputs.len();
        let no = self.outs.len();
        assert!(
            rows.len().is_multiple_of(ni.max(1)) && rows.len() / ni.max(1) * no == out.len(),
            "evaluate_batch: {} inputs and {} outputs per row",
            ni,
            no
        );
        if ni == 0 {
            for o in out.chunks_mut(no.max(1)) {
                self.run(&[], o);
            }
            return;
        }
        for (row, o) in rows.chunks(ni).zip(out.chunks_mut(no.max(1))) {
            self.run(row, o);
        }
    }

    fn run(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        // One test for both lengths, the message out of line: `assert_eq!` spills both sides
        // of each comparison to the stack on every call, for the message.
        let (ni, no) = (self.inputs.len(), self.outs.len());
        if (inputs.len() ^ ni) | (outputs.len() ^ no) != 0 {
            wrong_lengths(inputs.len(), outputs.len(), ni, no);
        }
        if self.fast.is_some() {
            self.run_fast(inputs, outputs);
        } else {
            self.run_general(inputs, outputs);
        }
    }

    /// A row the fast path handed back (a weight that is not finite): evaluated on the general
    /// path, with the output values the fast path keeps in its registers (a formula may read
    /// them) synchronised both ways.
    #[cold]
    #[inline(never)]
    pub(super) fn redo_on_general(&mut self, outputs: &mut [f64]) {
        self.redone = true;
        // The row's inputs from the fast path's registers (keeping the caller's slice alive
        // through the fast path for this cold call cost its registers).
        let mut inputs = std::mem::take(&mut self.redo_inputs);
        if let Some(f) = &self.fast {
            f.inputs_into(&mut inputs);
            // The previous value too (`NC`, `LOCK : PREVIOUS`): the hot loop keeps it there.
            for o in &mut self.outs {
                self.values[o.var] = f.value(o.var);
                o.prev = f.value(o.var);
            }
        }
        self.run_general(&inputs, outputs);
        self.redo_inputs = inputs;
        if let Some(f) = &mut self.fast {
            for (o, &y) in self.outs.iter().zip(outputs.iter()) {
                f.set_value(o.var, y);
            }
            // `last_rule_degrees` reads them there (`iec` gives a NaN input's terms 0).
            f.set_rule_degrees(&self.rule_deg);
        }
    }

    /// Evaluates one row on the general path (the caller checked the slice lengths). Not
    /// inlined into `run`, so that the fast path does not pay for its stack frame.
    #[inline(never)]
    fn run_general(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        let sem = self.sem;
        // 1. Inputs.
        let mut bounded = true;
        for (k, &vi) in self.inputs.iter().enumerate() {
            let mut x = inputs[k];
            if (sem == Semantics::Iec || self.input_locked[k])
                && let Some(r) = self.input_ranges[k]
                && !x.is_nan()
            {
                x = x.clamp(r.min, r.max);
            }
            bounded &= x.abs() <= INPUT_BOUND;
            self.values[vi] = x;
        }
        self.inputs_bounded = bounded;
        // jFuzzyLogic resets outputs that have a DEFAULT to it before the rules run.
        if sem == Semantics::Jfuzzylogic {
            for o in &self.outs {
                if let DefaultValue::Value(d) = o.default
                    && !d.is_nan()
                {
                    self.values[o.var] = d;
                }
            }
        }
        // 2. Fuzzify inputs; forget the output activations of the last evaluation.
        let iec = sem == Semantics::Iec;
        let mut sparse_ok = true;
        {
            let (values, ts, terms) = (&self.values[..], &mut self.ts[..], &self.terms[..]);
            for f in &self.fuzz {
                let x = values[f.var];
                let m = if iec && x.is_nan() {
                    0.0
                } else if let Kern::Generic = f.kern {
                    f.height * membership(&terms[f.term].shape, x, values, f.var, sem)
                } else {
                    f.height * f.kern.eval(x)
                };
                let m = if iec && m.is_nan() { 0.0 } else { m };
                sparse_ok &= (0.0..=1.0).contains(&m);
                ts[f.term].mu = m;
            }
            for &ti in &self.out_term_list {
                ts[ti].seen = false;
                ts[ti].deg = 0.0;
            }
        }
        for o in &mut self.outs {
            o.acts_len = 0;
            o.fired = false;
        }
        // 3. Rules, in block order.
        for bi in 0..self.blocks.len() {
            let b = self.blocks[bi];
            if !b.activation.is_general() {
                self.run_activation(b);
            } else if b.sparse && sparse_ok {
                // Rules whose first term has μ = 0 have degree exactly 0 (every t-norm maps
                // (0, y ∈ [0, 1]) to 0) and skip_zero says their conclusions change nothing.
                self.rule_deg[b.start..b.end].fill(0.0);
                let mut n_c = 0;
                for &t in &self.input_terms {
                    if self.ts[t].mu != 0.0 {
                        let (s0, n) = self.sparse_start[t];
                        for &ri in &self.sparse_rules[s0..s0 + n] {
                            // Each rule is listed once (under its first term): n_c ≤ block size.
                            // The second term must be non-zero too.
                            let live = match self.rules[ri].antecedent {
                                Cond::AndInputs(_, second) => self.ts[second].mu != 0.0,
                                _ => true,
                            };
                            if live && (b.start..b.end).contains(&ri) {
                                self.candidates[n_c] = ri;
                                n_c += 1;
                            }
                        }
                    }
                }
                self.n_candidates = n_c;
                // Rule order (accumulation is not associative in floating point).
                self.candidates[..n_c].sort_unstable();
                for k in 0..n_c {
                    let ri = self.candidates[k];
                    self.fire(ri);
                }
            } else {
                for ri in b.start..b.end {
                    let r = self.rf[ri];
                    if r.plain && r.kind != RuleKind::Tree {
                        self.rule_deg[ri] = fire_plain(
                            &r,
                            &self.cons,
                            &mut self.ts,
                            &mut self.outs,
                            &mut self.acts,
                        );
                    } else {
                        self.fire(ri);
                    }
                }
            }
        }
        // 4. Defuzzify, declaration order (a later output's formula may read an earlier one).
        for oi in 0..self.outs.len() {
            let y = if self.outs[oi].enabled {
                self.defuzzify(oi)
            } else {
                self.values[self.outs[oi].var]
            };
            self.values[self.outs[oi].var] = y;
            outputs[oi] = y;
        }
    }

    /// The rules of a block with a fuzzylite activation method other than `General`
    /// (pyfuzzylite's `Activation` classes): every rule's activation degree (its weight × its
    /// antecedent), then the rules the method picks fire with the degree it gives.
    fn run_activation(&mut self, b: BlockC) {
        use ir::Activation as A;
        let mut n_sel = 0;
        for ri in b.start..b.end {
            let d = self.rule_degree(ri);
            self.rule_deg[ri] = d;
            let w = self.rules[ri]
                .consequents
                .first()
                .map_or(1.0, |(c, _)| c.weight);
            self.act_deg[ri] = w * d;
        }
        let mut pick = |this: &mut Self, ri: usize| {
            this.act_order[n_sel] = ri;
            n_sel += 1;
        };
        match b.activation {
            A::General => (b.start..b.end).for_each(|ri| pick(self, ri)),
            A::Proportional => {
                // Only the rules of a positive degree are normalised and fire (pyfuzzylite's
                // `Proportional`): a rule of degree 0 concludes nothing, even through a NOT
                // hedge on its conclusion, which `General` would make 1.
                let sum: f64 = self.act_deg[b.start..b.end]
                    .iter()
                    .filter(|&&a| a > 0.0)
                    .sum();
                for ri in b.start..b.end {
                    if self.act_deg[ri] > 0.0 {
                        self.act_deg[ri] /= sum;
                        pick(self, ri);
                    }
                }
            }
            A::First { n, threshold } | A::Last { n, threshold } => {
                let first = matches!(b.activation, A::First { .. });
                let mut count = 0u32;
                for k in 0..b.end - b.start {
                    let ri = if first { b.start + k } else { b.end - 1 - k };
                    let a = self.act_deg[ri];
                    if count < n && a > 0.0 && a >= threshold {
                        pick(self, ri);
                        count += 1;
                    }
                }
            }
            A::Highest { n } | A::Lowest { n } => {
                for ri in b.start..b.end {
                    if self.act_deg[ri] > 0.0 {
                        pick(self, ri);
                    }
                }
                let high = matches!(b.activation, A::Highest { .. });
                let deg = &self.act_deg;
                // Stable: of equal degrees, the earlier rule first.
                self.act_order[..n_sel].sort_by(|&x, &y| {
                    let o = deg[x].total_cmp(&deg[y]);
                    if high { o.reverse() } else { o }
                });
                n_sel = n_sel.min(n as usize);
            }
            A::Threshold { comparison, value } => {
                for ri in b.start..b.end {
                    if comparison.holds(self.act_deg[ri], value) {
                        pick(self, ri);
                    }
                }
            }
        }
        for k in 0..n_sel {
            let ri = self.act_order[k];
            let a = self.act_deg[ri];
            self.conclude(ri, a);
        }
    }

    /// Rule `ri`'s antecedent degree.
    fn rule_degree(&self, ri: usize) -> f64 {
        let r = self.rf[ri];
        match r.kind {
            RuleKind::Input => self.ts[r.a].mu,
            RuleKind::AndMin => norms::nmin(self.ts[r.a].mu, self.ts[r.b].mu),
            RuleKind::AndProd => self.ts[r.a].mu * self.ts[r.b].mu,
            RuleKind::And => tnorm(r.and, self.ts[r.a].mu, self.ts[r.b].mu),
            RuleKind::Tree => {
                let rule = &self.rules[ri];
                self.antecedent(&rule.antecedent, rule.and, rule.or)
            }
        }
    }

    /// Records the conclusions of rule `ri` fired with activation degree `a` (its weight
    /// already applied), as pyfuzzylite's `Consequent.modify` does.
    fn conclude(&mut self, ri: usize, a: f64) {
        let sem = self.sem;
        let rule = &self.rules[ri];
        let mut carried = a;
        for (c, accu) in &rule.consequents {
            let o = &mut self.outs[c.out];
            if !o.enabled {
                continue;
            }
            let degree = if sem == Semantics::Fuzzylite {
                carried = hedges(&c.hedges, carried);
                activation_degree(carried)
            } else {
                hedges(&c.hedges, a)
            };
            record_act(
                &mut self.acts,
                o,
                &mut self.ts[c.term],
                c.term,
                degree,
                rule.act,
                *accu,
            );
        }
    }

    /// Evaluates rule `ri` and records its conclusions.
    fn fire(&mut self, ri: usize) {
        let sem = self.sem;
        let r = self.rf[ri];
        // The rule-table shapes inline; anything else walks the condition tree.
        let d = match r.kind {
            RuleKind::Input => self.ts[r.a].mu,
            RuleKind::AndMin => norms::nmin(self.ts[r.a].mu, self.ts[r.b].mu),
            RuleKind::AndProd => self.ts[r.a].mu * self.ts[r.b].mu,
            RuleKind::And => tnorm(r.and, self.ts[r.a].mu, self.ts[r.b].mu),
            RuleKind::Tree => {
                let rule = &self.rules[ri];
                self.antecedent(&rule.antecedent, rule.and, rule.or)
            }
        };
        self.rule_deg[ri] = d;
        if d == 0.0 && r.skip_zero {
            return;
        }
        if r.plain {
            let act = r.act;
            let d = if r.sanitize { activation_degree(d) } else { d };
            for c in &self.cons[r.cons_start..r.cons_end] {
                let o = &mut self.outs[c.out];
                if !o.enabled {
                    continue;
                }
                if o.need_acts {
                    self.acts[o.acts_start + o.acts_len] = Act {
                        term: c.term,
                        degree: d,
                        act,
                        accu: c.accu,
                    };
                    o.acts_len += 1;
                }
                o.fired |= d != 0.0;
                let st = &mut self.ts[c.term];
                st.deg = if st.seen { snorm(c.accu, st.deg, d) } else { d };
                st.seen = true;
            }
            return;
        }
        // pyfuzzylite 8 applies each conclusion's hedges to a degree it carries on to the
        // next conclusion (`Consequent.modify` reassigns it): the fuzzylite profile does too.
        // A disabled output's conclusion is skipped and leaves the carried degree alone.
        let rule = &self.rules[ri];
        let mut carried = rule.consequents.first().map_or(d, |(c, _)| c.weight * d);
        for (c, accu) in &rule.consequents {
            let o = &mut self.outs[c.out];
            if !o.enabled {
                continue;
            }
            let degree = if sem == Semantics::Fuzzylite {
                carried = hedges(&c.hedges, carried);
                activation_degree(carried)
            } else {
                hedges(&c.hedges, c.weight * d)
            };
            record_act(
                &mut self.acts,
                o,
                &mut self.ts[c.term],
                c.term,
                degree,
                rule.act,
                *accu,
            );
        }
    }

    fn antecedent(&self, c: &Cond, and: TNorm, or: SNorm) -> f64 {
        degree(c, and, or, &self.ts, &|term, var| {
            if self.sem == Semantics::Jfuzzylogic {
                let tc = &self.terms[term];
                tc.height * membership(&tc.shape, self.values[var], &self.values, var, self.sem)
            } else if self.ts[term].seen {
                self.ts[term].deg
            } else {
                0.0
            }
        })
    }

    fn defuzzify(&mut self, oi: usize) -> f64 {
        let sem = self.sem;
        let mut fired = self.outs[oi].fired;
        let raw = match self.outs[oi].method {
            Method::Integral(m) => self.integral(oi, m),
            Method::Weighted { .. } if sem == Semantics::Jfuzzylogic => self.weighted_jfl(oi),
            Method::Weighted { sum } if sem == Semantics::Matlab => {
                let (raw, total) = self.weighted_matlab(oi, sum);
                fired = total != 0.0;
                raw
            }
            Method::Weighted { sum } => self.weighted(oi, sum),
        };
        settle(sem, &mut self.outs[oi], raw, fired)
    }

    fn integral(&mut self, oi: usize, method: DefuzzMethod) -> f64 {
        let sem = self.sem;
        let o = &self.outs[oi];
        let n = o.xs.len();
        if n == 0 {
            return f64::NAN;
        }
        let (a0, alen) = (o.acts_start, o.acts_len);
        let mut touched_lo = n;
        let mut touched_hi = 0;
        // No NaN in the buffer yet: MIN/MAX may use the plain (branch-free) instructions.
        let mut buf_nan_free = true;
        // Every buffer value is in [0, 1 + 1e-9] (see `unit_preserving`): then so is the result
        // of the next activation whose degree and table are in [0, 1], and it is NaN-free
        // without looking.
        let mut buf_unit = true;
        for k in 0..alen {
            let a = self.acts[a0 + k];
            if a.degree == 0.0 {
                continue;
            }
            let t = &self.terms[a.term];
            let exact_skip = tnorm(a.act, a.degree, 0.0) == 0.0;
            let (lo, hi) = match t.table {
                Some((_, lo, hi)) if exact_skip => (lo, hi),
                _ => (0, n),
            };
            if lo >= hi {
                continue;
            }
            touched_lo = touched_lo.min(lo);
            touched_hi = touched_hi.max(hi);
            let o = &mut self.outs[oi];
            let plain = buf_nan_free && t.table_nan_free && !a.degree.is_nan();
            let unit = buf_unit
                && t.table_unit
                && (0.0..=1.0).contains(&a.degree)
                && unit_preserving(a.accu);
            buf_unit = unit;
            match t.table {
                Some((start, _, _)) if plain && a.act == TNorm::Min && a.accu == SNorm::Max => {
                    let tab = &self.tables[start + lo..start + hi];
                    let d = a.degree;
                    for (y, &m) in o.buf[lo..hi].iter_mut().zip(tab) {
                        // No NaN anywhere: the same values as nmin/nmax, as single minsd/maxsd.
                        let v = if m < d { m } else { d };
                        *y = if v > *y { v } else { *y };
                    }
                }
                Some((start, _, _)) if plain && a.act == TNorm::Prod && a.accu == SNorm::Max => {
                    let tab = &self.tables[start + lo..start + hi];
                    let d = a.degree;
                    for (y, &m) in o.buf[lo..hi].iter_mut().zip(tab) {
                        let v = d * m;
                        *y = if v > *y { v } else { *y };
                    }
                }
                Some((start, _, _)) => {
                    let tab = &self.tables[start + lo..start + hi];
                    accumulate(&mut o.buf[lo..hi], tab, a.degree, a.act, a.accu);
                    if !unit {
                        buf_nan_free &= o.buf[lo..hi].iter().all(|y| !y.is_nan());
                    }
                }
                None => {
                    buf_nan_free = false;
                    for i in lo..hi {
                        let m = t.height * membership(&t.shape, o.xs[i], &self.values, t.var, sem);
                        let m = if t.complement { 1.0 - m } else { m };
                        let v = tnorm(a.act, a.degree, m);
                        o.buf[i] = snorm(a.accu, o.buf[i], v);
                    }
                }
            }
        }
        if sem.is_toolbox() {
            return self.integral_toolbox(oi, method);
        }
        let o = &mut self.outs[oi];
        if touched_lo >= touched_hi {
            return f64::NAN;
        }
        let (lo, hi) = (touched_lo, touched_hi);
        let xs = &o.xs;
        if method == DefuzzMethod::Cog {
            // The buffer is zeroed in the same pass (a separate one costs a memset).
            let (mut s, mut ws) = (0.0, 0.0);
            for (&x, y) in xs[lo..hi].iter().zip(&mut o.buf[lo..hi]) {
                let v = *y;
                *y = 0.0;
                s += v;
                ws += x * v;
            }
            let jfl = sem == Semantics::Jfuzzylogic;
            return if jfl && s <= 0.0 { f64::NAN } else { ws / s };
        }
        let ys = &o.buf;
        let jfl = sem == Semantics::Jfuzzylogic;
        let result = match method {
            DefuzzMethod::Coa if jfl => {
                let (mut sl, mut sh) = (0.0, 0.0);
                let (mut low, mut high) = (0usize, n - 1);
                while low < high {
                    if sl <= sh {
                        low += 1;
                        sl += ys[low];
                    } else {
                        high -= 1;
                        sh += ys[high];
                    }
                }
                if sl <= 0.0 {
                    f64::NAN
                } else {
                    o.range.0 + (o.range.1 - o.range.0) / n as f64 * low as f64
                }
            }
            DefuzzMethod::Coa => {
                let mut total = 0.0;
                for y in ys.iter() {
                    if !y.is_nan() {
                        total += y;
                    }
                }
                // fuzzylite's Bisector: the samples where |cumsum/total − ½| is smallest.
                let mut best = f64::INFINITY;
                let mut cum = 0.0;
                for y in ys.iter() {
                    if !y.is_nan() {
                        cum += y;
                    }
                    let d = (cum / total - 0.5).abs();
                    if d < best {
                        best = d;
                    }
                }
                let (mut sx, mut cnt) = (0.0, 0usize);
                cum = 0.0;
                for i in 0..n {
                    if !ys[i].is_nan() {
                        cum += ys[i];
                    }
                    if (cum / total - 0.5).abs() == best {
                        sx += xs[i];
                        cnt += 1;
                    }
                }
                if cnt == 0 { f64::NAN } else { sx / cnt as f64 }
            }
            DefuzzMethod::Lm | DefuzzMethod::Rm | DefuzzMethod::Mm => {
                let mut max = 0.0f64;
                let mut any_nan = false;
                for &y in &ys[lo..hi] {
                    if y.is_nan() {
                        any_nan = true;
                    } else if y > max {
                        max = y;
                    }
                }
                let fail = any_nan && !jfl || max <= 0.0;
                // jFuzzyLogic's LeftMostMax / RightMostMax / MeanMax place sample i at
                // `min + stepSize * i` (not at the accumulated x its sampling used); the first /
                // last sample equal to the maximum, or the mean of all of them summed left to
                // right (`DefuzzifierLeftMostMax.java` etc.).
                let (r0, step) = (o.range.0, (o.range.1 - o.range.0) / n as f64);
                let (mut first, mut last, mut sx, mut cnt) = (f64::NAN, f64::NAN, 0.0, 0usize);
                // This pass also zeroes the buffer (a separate one costs a memset).
                for i in lo..hi {
                    let y = o.buf[i];
                    o.buf[i] = 0.0;
                    if y == max {
                        let x = if jfl { r0 + step * i as f64 } else { o.xs[i] };
                        if cnt == 0 {
                            first = x;
                        }
                        last = x;
                        sx += x;
                        cnt += 1;
                    }
                }
                return if fail {
                    f64::NAN
                } else {
                    match method {
                        DefuzzMethod::Lm => first,
                        DefuzzMethod::Rm => last,
                        _ => sx / cnt as f64,
                    }
                };
            }
            _ => f64::NAN,
        };
        for y in &mut o.buf[lo..hi] {
            *y = 0.0;
        }
        result
    }

    /// The integral defuzzifiers of the `matlab` and `octave` profiles over the aggregated
    /// samples `x_i = min + i·(max − min)/(n − 1)`, i = 0 … n − 1 (the buffer is zeroed here).
    ///
    /// * centroid: `matlab` Σ x·μ / Σ μ (fis.c `defuzzCentroid`); `octave` the trapezoid rule,
    ///   `trapz(x, x.*μ) / trapz(x, μ)` (the toolkit's `defuzz`), half weight at both ends.
    /// * bisector: the first sample where the running Σ μ reaches half the total (fis.c
    ///   `defuzzBisector`), under both profiles (the toolkit's own returns a sample index).
    /// * mom: the mean of the samples at the maximum.
    /// * som / lom (`LM` / `RM`): `matlab` the maximising sample smallest / largest in
    ///   magnitude, the first such (fis.c `defuzzSmallestOfMax`, `defuzzLargestOfMax`);
    ///   `octave` the leftmost / rightmost (the toolkit's `min` / `max` of them).
    ///
    /// An all-zero aggregate gives NaN for centroid and bisector (`matlab` then takes the middle
    /// of the range in `settle`); the maximum methods read it as every sample at the maximum 0.
    fn integral_toolbox(&mut self, oi: usize, method: DefuzzMethod) -> f64 {
        let matlab = self.sem == Semantics::Matlab;
        let o = &mut self.outs[oi];
        let n = o.xs.len();
        let (xs, ys) = (&o.xs, &mut o.buf);
        let result = match method {
            DefuzzMethod::Cog => {
                let (mut s, mut ws) = (0.0, 0.0);
                for (&x, &y) in xs.iter().zip(ys.iter()) {
                    s += y;
                    ws += x * y;
                }
                if !matlab {
                    s -= 0.5 * (ys[0] + ys[n - 1]);
                    ws -= 0.5 * (xs[0] * ys[0] + xs[n - 1] * ys[n - 1]);
                }
                if s == 0.0 { f64::NAN } else { ws / s }
            }
            DefuzzMethod::Coa => {
                let total: f64 = ys.iter().sum();
                if total == 0.0 || total.is_nan() {
                    f64::NAN
                } else {
                    let mut run = 0.0;
                    let mut at = n - 1;
                    for (i, &y) in ys.iter().enumerate() {
                        run += y;
                        if run >= total / 2.0 {
                            at = i;
                            break;
                        }
                    }
                    xs[at]
                }
            }
            _ => {
                let max = ys
                    .iter()
                    .fold(f64::NEG_INFINITY, |m, &y| if y > m { y } else { m });
                let (mut sx, mut cnt) = (0.0, 0usize);
                let (mut first, mut last) = (f64::NAN, f64::NAN);
                let (mut small, mut large) = (f64::NAN, f64::NAN);
                for (&x, &y) in xs.iter().zip(ys.iter()) {
                    if y == max {
                        if cnt == 0 {
                            first = x;
                            small = x;
                            large = x;
                        }
                        if x.abs() < small.abs() {
                            small = x;
                        }
                        if x.abs() > large.abs() {
                            large = x;
                        }
                        last = x;
                        sx += x;
                        cnt += 1;
                    }
                }
                match (method, matlab) {
                    _ if cnt == 0 => f64::NAN,
                    (DefuzzMethod::Lm, true) => small,
                    (DefuzzMethod::Rm, true) => large,
                    (DefuzzMethod::Lm, false) => first,
                    (DefuzzMethod::Rm, false) => last,
                    _ => sx / cnt as f64,
                }
            }
        };
        ys.fill(0.0);
        result
    }

    /// fis.c's Sugeno output (`fisEvaluate`): Σ w·z over the rules concluding it, divided for
    /// `wtaver` by the firing strengths of every rule, those that leave the output out (index 0,
    /// z = 0) included; and that total, on which fis.c decides that nothing fired (the middle
    /// of the range, in `settle`). A rule concluding the output adds the degree it gave its term
    /// (its firing strength; with the toolkit's hedge digits, which fis.c does not have, the
    /// hedged one).
    fn weighted_matlab(&self, oi: usize, sum: bool) -> (f64, f64) {
        let (ws, w_total) = self.weighted_sums(oi);
        let o = &self.outs[oi];
        let mut total = w_total;
        for &(ri, w) in &o.others {
            total += w * self.rule_deg[ri];
        }
        // No rule concludes the output: fis.c's Σ w·z is 0.
        let ws = if o.order_len == 0 { 0.0 } else { ws };
        let raw = if sum { ws } else { ws / total };
        (raw, total)
    }

    fn weighted(&self, oi: usize, sum: bool) -> f64 {
        let sem = self.sem;
        let (ws, w_total) = self.weighted_sums(oi);
        match (sem, sum) {
            (Semantics::Fuzzylite, true) => (ws / w_total) * w_total,
            (_, true) => ws,
            (Semantics::Jfuzzylogic, false) => {
                if w_total != 0.0 {
                    ws / w_total
                } else {
                    f64::NAN
                }
            }
            (_, false) => ws / w_total,
        }
    }

    /// Σ w·z and Σ w over a weighted output's terms, in their order (NaN for Σ w·z when no rule
    /// concludes the output).
    fn weighted_sums(&self, oi: usize) -> (f64, f64) {
        let o = &self.outs[oi];
        let order = &self.order[o.order_start..o.order_start + o.order_len];
        let sem = self.sem;
        let mut ws = if order.is_empty() { f64::NAN } else { 0.0 };
        let mut w_total = 0.0;
        let wz = &self.wz[o.order_start..o.order_start + o.order_len];
        let (ts, lin, values) = (&self.ts[..], &self.lin[..], &self.values[..]);
        let skip_linear = self.inputs_bounded;
        for (&t, &zk) in order.iter().zip(wz) {
            let st = ts[t];
            let w = if st.seen { st.deg } else { 0.0 };
            match zk {
                Z::Const(z) => {
                    if w != 0.0 {
                        ws += w * z;
                        w_total += w;
                    }
                    continue;
                }
                Z::Linear {
                    start,
                    len,
                    constant,
                    height,
                    bounded,
                } => {
                    if w != 0.0 || !(bounded && skip_linear) {
                        // `shapes::linear`'s sum, in its order, over equal-length slices.
                        let (cs, xs) = (&lin[start..start + len], &values[..len]);
                        let mut acc = 0.0;
                        for i in 0..cs.len() {
                            acc += cs[i] * xs[i];
                        }
                        let z = height * (acc + constant);
                        ws += w * z;
                        w_total += w;
                    }
                    continue;
                }
                Z::Other => {}
            }
            let tc = &self.terms[t];
            match &tc.shape {
                Shape::Singletons { points } => {
                    let act = self.first_act(oi, t);
                    for &(x, y) in points {
                        let wi = tnorm(act, w, tc.height * y);
                        ws += wi * x;
                        w_total += wi;
                    }
                    continue;
                }
                // A term no rule concluded this time (pyfuzzylite's activation methods other
                // than `General` leave untriggered rules out) adds nothing, not 0 · z(0).
                _ if !st.seen && !self.general_terms[t] => {}
                _ => {
                    let z = z_other(tc, w, &self.values, sem);
                    ws += w * z;
                    w_total += w;
                }
            }
        }
        (ws, w_total)
    }

    /// jFuzzyLogic's COGS/COGF: every activation (even of degree 0) puts its points into a map
    /// keyed by x, combining equal x with ACCU; then Σx·y / Σy over the distinct points.
    fn weighted_jfl(&mut self, oi: usize) -> f64 {
        let o = &self.outs[oi];
        let mut n_points = 0;
        let room = self.points.len();
        for k in 0..o.acts_len {
            let a = self.acts[o.acts_start + k];
            let tc = &self.terms[a.term];
            let mut put = |x: f64, mu: f64| {
                let y = tnorm(a.act, a.degree, mu);
                // Java `Double.equals`: bit equality (NaN equals NaN, 0.0 ≠ −0.0).
                match self.points[..n_points]
                    .iter_mut()
                    .find(|p| p.0.to_bits() == x.to_bits())
                {
                    Some(p) => p.1 = snorm(a.accu, p.1, y),
                    // At most one slot per point of the output's terms: always room.
                    None if n_points < room => {
                        self.points[n_points] = (x, snorm(a.accu, 0.0, y));
                        n_points += 1;
                    }
                    None => {}
                }
            };
            match &tc.shape {
                Shape::Singletons { points } => {
                    for &(x, mu) in points {
                        put(x, tc.height * mu);
                    }
                }
                Shape::Singleton { x } => put(shapes::val(*x, &self.values), tc.height),
                shape => put(
                    membership(
                        shape,
                        f64::NAN,
                        &self.values,
                        tc.var,
                        Semantics::Jfuzzylogic,
                    ),
                    tc.height,
                ),
            }
        }
        self.n_points = n_points;
        let points = &self.points[..n_points];
        let (mut sum, mut sw) = (0.0, 0.0);
        let order = &self.outs[oi].java_order;
        if order.is_empty() {
            for &(x, y) in points {
                sw += x * y;
                sum += y;
            }
        } else {
            for &x in order {
                if let Some(&(_, y)) = points.iter().find(|p| p.0.to_bits() == x.to_bits()) {
                    sw += x * y;
                    sum += y;
                }
            }
        }
        if sum != 0.0 { sw / sum } else { f64::NAN }
    }

    fn first_act(&self, oi: usize, term: usize) -> TNorm {
        let o = &self.outs[oi];
        self.acts[o.acts_start..o.acts_start + o.acts_len]
            .iter()
            .find(|a| a.term == term)
            .map_or(TNorm::Min, |a| a.act)
    }
}

#[cfg(test)]
mod tests;
