//! The weighted fast path: a plan for blocks whose outputs are all weighted (Takagi-Sugeno,
//! Tsukamoto) under the `fuzzylite` and `iec` profiles, every rule's condition on inputs only.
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
//! Layout: one register file `reg` holds the variables' values, μ of every input term, every
//! rule's degree (in rule order, so that it is also [`Engine::last_rule_degrees`]), the weight
//! of every concluded output term and the derived registers of hedged / negated propositions,
//! so a rule is a few indices into one array. Register indices are `u8` into a `[f64; 256]`,
//! so indexing needs no bounds check (blocks with more registers stay on the general path).
//! Plain rules whose every conclusion is the only one on its term (almost every Takagi-Sugeno
//! rule) are *direct*: the weight is the degree, whatever the skip rule says (a skipped rule's
//! term weighs 0, and its degree is ±0 then), so they need no `seen` flag and no
//! per-conclusion loop; the first conclusion's weight register is the degree register, the
//! others are the same rule evaluated again into theirs; a term read by nothing but one direct
//! rule on it alone is fuzzified straight into that register.
//!
//! The common work (finite triangles and trapezoids, compiled kernels, one-term, AND / OR and
//! chain rules on propositions, simple shared rules, outputs of constant and linear terms) runs
//! in dispatch-free loops, the rarer lists behind one test per group; the rest (other shared
//! rules, condition trees, Tsukamoto and other terms, LOCK) in out-of-line functions, so that
//! the hot loops do not pay for it in registers.
//!
//! Gaussian and Bell terms, where the host's libm is glibc's (on x86-64 with FMA), run two at a
//! time on packed ports of its `exp` and `pow` ([`super::libm`]): the same operations lane by
//! lane, so the same bits, for a third to a half of the instructions of the calls.

use super::kern::{Curve, Kern, Prog, ProgRegs};
use super::libm;
use super::norms::{self, snorm, tnorm};
use super::{
    Cond, DefaultValue, Engine, INPUT_BOUND, Method, RuleKind, Semantics, Z, degree, hedges,
    membership, reads_output, settle, z_other,
};
use crate::ir::{Hedge, SNorm, Shape, TNorm};

/// A register index: below [`REGS`] by its type.
type R = u8;

/// The size of the register file.
const REGS: usize = 256;

/// `s` as a register index, if it is one.
fn reg(s: usize) -> Option<R> {
    R::try_from(s).ok()
}

#[derive(Debug, Clone)]
pub(super) struct Fast {
    /// The registers: the block's variable values (laid out as `Engine::values`), then μ of
    /// every input term, then every rule's degree (`deg..deg + rules`, the weight of a direct
    /// rule's term), then the other concluded output terms' weights.
    reg: Box<[f64; REGS]>,
    /// The first rule's degree register, and the number of rules.
    deg: usize,
    n_rules: usize,
    /// The `iec` profile (else `fuzzylite`): inputs clamped to their `RANGE`, NaN μ read as 0,
    /// an output that no rule fired settles to its `DEFAULT` (or `NC`: its previous value).
    iec: bool,
    /// The input variables' registers, in input order.
    inputs: Vec<R>,
    /// Per input: its `RANGE` (±∞ without one), which the `iec` profile clamps it to.
    clamp: Vec<(f64, f64)>,
    /// `iec`: some input needs the clamp ([`Fast::clamp_changes_nothing`] is false for it).
    clamps: bool,
    /// Input terms that are triangles with finite feet. A term read by one direct rule on that
    /// term alone and by nothing else is *fused*: μ is that rule's degree and goes straight to
    /// its degree register.
    tri: Vec<TriOp>,
    /// Input terms that are trapezoids with finite feet (fused likewise).
    trap: Vec<TrapOp>,
    /// Input terms given by one to four literal points (`(x, μ) …`, fused likewise).
    pts: Vec<PtsOp>,
    /// `tri`, `trap` or `pts` is not empty.
    pieces: bool,
    /// The S-, Z- and Pi-shapes of a variable with many, whose supports form a chain,
    /// evaluated only where they can be non-zero.
    partitions: Vec<Partition>,
    /// S-shape and Z-shape input terms, then Pi-shape ones (fused likewise), one list per
    /// kind (no dispatch per term), behind one test.
    curves: Vec<CurveOp>,
    pi_curves: Vec<PiOp>,
    some_curves: bool,
    /// Gaussian and Bell input terms (fused likewise), one list per kind, then the other
    /// input terms with a compiled kernel; the three behind one test.
    gauss: Vec<GaussOp>,
    bell: Vec<BellOp>,
    mu: Vec<MuOp>,
    kernels: bool,
    /// `gauss` is not empty and the host's `exp` is [`libm::exp()`]: the terms run two by two
    /// from `gauss_pairs` ([`gauss_ported`]).
    ported_exp: bool,
    gauss_pairs: Vec<GaussPair>,
    /// `bell` is not empty, every exponent is in the port's range and the host's `pow` is
    /// [`libm::pow()`]: the terms run four by four from `bell_quads` ([`bell_ported`]).
    ported_pow: bool,
    bell_quads: Vec<BellQuad>,
    /// Input terms evaluated by [`membership`] (no compiled kernel; never fused).
    mu_generic: Vec<MuOp>,
    /// Hedged and negated propositions, in dependency order.
    hedged: Vec<HedgeOp>,
    /// `iec`: the μ registers of the kernels that may give NaN on a number (every kind but
    /// `tri`, `trap` and `pts` with parameters within ±[`PIECE_BOUND`]), which the profile reads
    /// as 0 (`Engine::run_general`'s fuzzification).
    nan_to_zero: Vec<R>,
    /// `mu_generic`, `hedged` or (`iec`) `nan_to_zero` is not empty.
    rare_terms: bool,
    /// Some list of rules below is not empty.
    rules: bool,
    /// How many terms are fused (for the tests).
    #[cfg(test)]
    fused: usize,
    /// Direct rules on one input term: `(μ register, weight register)`.
    input_rules: Vec<(R, R)>,
    /// Direct rules `a AND b` under MIN and PROD, `a OR b` under MAX (`iec`: MIN and MAX on
    /// two μ registers, [`RuleLists::push_two`]).
    and_min: Vec<Pair>,
    and_prod: Vec<Pair>,
    or_max: Vec<Pair>,
    /// The other direct rules on two input terms or on AND / OR chains of more
    /// ([`Degree::AndChain`]).
    pair_rules: Vec<PairOp>,
    /// The registers of every chain.
    chains: Vec<R>,
    /// Shared rules on input terms with one conclusion each, without hedges (plain, or
    /// `WITH` a weight), when every shared rule is one (else they are all in `Cold::shared`),
    /// in rule order, each with its conclusion. Their degrees are computed by the lists
    /// above, into their degree registers (no rule reads another's degree), so this loop
    /// only concludes (and copies the μ of a rule on one term).
    /// The register the degree is read from: μ for a rule on one term, else its own.
    shared_simple: Vec<(SharedRule, FastCons, R)>,
    /// Some rule walks its condition tree (`Cold::tree_rules`).
    trees: bool,
    /// `trees`, or some rule is in `Cold::shared`: [`cold_rules`] runs.
    cold_rules: bool,
    /// Every output is a [`HotOut`] (otherwise every output is evaluated by
    /// [`Engine::fast_outputs_cold`], in order).
    hot_outs: Vec<HotOut>,
    all_hot: bool,
    cold: Cold,
}

/// What the rare cases need, kept out of the hot loops.
#[derive(Debug, Clone)]
struct Cold {
    /// Some output has Tsukamoto Sigmoid terms and the host's `log` is [`libm::log()`]: the
    /// outputs run on [`Engine::fast_outputs_fma`].
    ported_log: bool,
    /// Per register: some conclusion on that weight was not skipped (shared weights only).
    seen: Box<[bool; REGS]>,
    /// The conclusions' hedges (`FastCons::hedges`).
    hedges: Vec<Hedge>,
    /// `(register, term)` of every input term (to copy μ into `Engine::ts` for the trees).
    mu_terms: Vec<(R, usize)>,
    /// Rules walked by [`degree`]: `(degree register, rule)` (first, so that the shared ones
    /// among them read their degree from it).
    tree_rules: Vec<(R, usize)>,
    /// `(degree, weight)`: the other conclusions of direct rules in `tree_rules` (copies of
    /// their degree).
    tree_copies: Vec<(R, R)>,
    /// The shared rules, in rule order, and their conclusions.
    shared: Vec<SharedRule>,
    cons: Vec<FastCons>,
    /// Every output, in order (used when not every one is a [`HotOut`]).
    outs: Vec<FastOut>,
    /// The Tsukamoto terms of `outs` (`FastOut::tsu`) and their weight registers.
    zt: Vec<(R, Tsu)>,
    /// Per output of `outs` (`FastOut::z_start..z_end`): a term's register, the term and its
    /// [`Z`].
    z: Vec<(R, usize, Z)>,
    /// Per entry of `z`: a `Function` term's height and compiled formula.
    funcs: Vec<Option<(f64, Prog)>>,
    /// Per term: its register (`usize::MAX`: none), for the trace.
    slot: Vec<usize>,
    /// Per register: written by a direct rule, and whether that rule may skip a zero degree.
    direct_skip_zero: Vec<Option<bool>>,
}

/// A triangle with finite feet: `reg[dst] = height · μ(reg[var])`, [`Kern::Triangle`]'s
/// operations.
#[derive(Debug, Clone, Copy)]
struct TriOp {
    var: R,
    /// Its μ register, or when fused ([`Fast::tri`]) the degree (and weight) register of the
    /// one direct rule that reads it.
    dst: R,
    a: f64,
    b: f64,
    c: f64,
    ba: f64,
    cb: f64,
    height: f64,
}

/// A direct rule `a AND b` on registers into its degree register. Four bytes apart, so that a
/// list's length is a shift rather than a division by three.
#[derive(Debug, Clone, Copy)]
#[repr(align(4))]
struct Pair {
    a: R,
    b: R,
    dst: R,
}

/// A trapezoid with finite feet: `reg[dst] = height · μ(reg[var])`, [`Kern::Trapezoid`]'s
/// operations (as [`TriOp`]).
#[derive(Debug, Clone, Copy)]
struct TrapOp {
    var: R,
    dst: R,
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    ba: f64,
    dc: f64,
    height: f64,
}

/// The most points a [`PtsOp`] holds.
const PTS: usize = 4;

/// Parameters of [`TriOp`], [`TrapOp`] and [`PtsOp`] within this bound keep every difference
/// and quotient of their kernels finite for every number `x`, so they never give NaN but for a
/// NaN `x` (which the `iec` profile hands to the general path): they need no NaN test.
const PIECE_BOUND: f64 = 1e300;

/// A term of one to [`PTS`] literal points: `reg[dst] = height · μ(reg[var])`, with
/// `shapes::points_membership`'s operations in its order; the differences `yᵢ − yᵢ₋₁` and
/// `xᵢ − xᵢ₋₁` of its constants computed once. Fewer points are padded with copies of the
/// last one: the scan reaches a padded point only when `x > xₙ₋₁`, which returned `yₙ₋₁`
/// before, so the loop has a fixed length.
#[derive(Debug, Clone, Copy)]
struct PtsOp {
    var: R,
    dst: R,
    height: f64,
    x: [f64; PTS],
    y: [f64; PTS],
    dy: [f64; PTS],
    dx: [f64; PTS],
}

impl PtsOp {
    /// The op of a `Points` shape of literal points, 1 to [`PTS`] of them.
    fn new(shape: &Shape, var: R, dst: R, height: f64) -> Option<PtsOp> {
        use crate::ir::Value;
        let Shape::Points { points } = shape else {
            return None;
        };
        if points.is_empty() || points.len() > PTS {
            return None;
        }
        let mut op = PtsOp {
            var,
            dst,
            height,
            x: [0.0; PTS],
            y: [0.0; PTS],
            dy: [0.0; PTS],
            dx: [0.0; PTS],
        };
        for i in 0..PTS {
            let (Value::Const(x), Value::Const(y)) = points[i.min(points.len() - 1)] else {
                return None;
            };
            op.x[i] = x;
            op.y[i] = y;
            if i > 0 {
                op.dy[i] = op.y[i] - op.y[i - 1];
                op.dx[i] = op.x[i] - op.x[i - 1];
            }
        }
        Some(op)
    }

    /// Every parameter is within ±[`PIECE_BOUND`] (see there).
    fn bounded(&self) -> bool {
        let ok = |v: &f64| v.abs() <= PIECE_BOUND;
        self.x.iter().all(ok) && self.y.iter().all(ok) && ok(&self.height)
    }
}

/// An S- or Z-shape input term: `reg[dst] = height · c.s(sign · reg[var])` (as [`MuOp`]).
///
/// A Z-shape over `s..e` is the S-shape over `−e..−s` at `−x`, operation for operation:
/// negation is exact, `(−x) − (−e)` is `e − x`, `(−s) − (−e)` is `e − s`, `0.5·((−e) + (−s))`
/// is `−0.5·(s + e)`, and the squares of `x − s` and `s − x` are the same; every test
/// `x' ≤ s'`, `x' ≤ mid'`, `x' < e'` is `x ≥ e`, `x ≥ mid`, `x > s`, which picks the same
/// branch of `z_shape` when `s < mid` (and NaN stays NaN; [`Curve::mirrored`]). So both kinds
/// are one list (a degenerate Z-shape keeps its kernel in `Fast::mu`).
#[derive(Debug, Clone, Copy)]
struct CurveOp {
    var: R,
    dst: R,
    /// 1 for an S-shape, −1 for a Z-shape.
    sign: f64,
    height: f64,
    c: Curve,
}

/// A Pi-shape input term: `reg[dst] = height · (s · z)(reg[var])` ([`Curve::pi`]).
#[derive(Debug, Clone, Copy)]
struct PiOp {
    var: R,
    dst: R,
    height: f64,
    s: Curve,
    z: Curve,
}

/// A term of a [`Partition`]: its list's operation.
#[derive(Debug, Clone, Copy)]
enum PartTerm {
    Curve(CurveOp),
    Pi(PiOp),
}

impl PartTerm {
    fn dst(&self) -> R {
        match self {
            PartTerm::Curve(op) => op.dst,
            PartTerm::Pi(op) => op.dst,
        }
    }

    /// The closed interval outside which μ is `height · 0` (for any x but NaN), from each
    /// kernel's first tests: an S-shape's start (a Z-shape's end), a Pi-shape's S start and Z
    /// end (beyond `max(start, end)` of its Z part the Z factor is 0, and the S factor is never
    /// negative).
    fn support(&self) -> (f64, f64) {
        match self {
            // A Z-shape is the S-shape of its mirror at −x.
            PartTerm::Curve(op) if op.sign > 0.0 => (op.c.start(), f64::INFINITY),
            PartTerm::Curve(op) => (f64::NEG_INFINITY, -op.c.start()),
            PartTerm::Pi(op) => (op.s.start(), op.z.start().max(op.z.end())),
        }
    }

    /// μ at `x`: the operations of the term's own list.
    #[inline(always)]
    fn eval(&self, x: f64) -> f64 {
        match self {
            PartTerm::Curve(op) => op.height * op.c.s(op.sign * x),
            PartTerm::Pi(op) => op.height * op.s.pi(op.z, x),
        }
    }
}

/// The bounded input terms of one variable, when it has at least [`Partition::MIN_TERMS`] and
/// their supports form a chain (sorted by start, the ends rise too, as in a fuzzy partition):
/// then the terms whose support holds x are a run found by a binary search and a short scan
/// back, and only they are evaluated. Every other μ register holds its `height · 0`, which is what its kernel
/// gives there: the registers of the run evaluated last time are reset to it first.
#[derive(Debug, Clone)]
struct Partition {
    var: R,
    /// Sorted by `starts`; `ends` is non-decreasing in the same order.
    terms: Vec<PartTerm>,
    starts: Vec<f64>,
    ends: Vec<f64>,
    /// Each term's μ outside its support: `height · 0` (−0 for a negative height).
    zeros: Vec<f64>,
    /// The run evaluated last (the only registers that may not hold their zero).
    active: (usize, usize),
}

impl Partition {
    /// Below this, the searches cost more than the kernels' own first tests.
    const MIN_TERMS: usize = 6;

    /// The terms of `var` as a partition, if their supports form a chain (finite and NaN-free
    /// bounds apart from a Z- or S-shape's open side).
    fn new(var: R, mut terms: Vec<PartTerm>) -> Option<Partition> {
        if terms.len() < Self::MIN_TERMS {
            return None;
        }
        let supports: Vec<(f64, f64)> = terms.iter().map(PartTerm::support).collect();
        if supports
            .iter()
            .any(|&(a, b)| a.is_nan() || b.is_nan() || a > b)
        {
            return None;
        }
        let mut order: Vec<usize> = (0..terms.len()).collect();
        order.sort_by(|&i, &j| supports[i].0.total_cmp(&supports[j].0));
        let ends: Vec<f64> = order.iter().map(|&i| supports[i].1).collect();
        if ends.windows(2).any(|w| w[0] > w[1]) {
            return None;
        }
        let starts = order.iter().map(|&i| supports[i].0).collect();
        let sorted: Vec<PartTerm> = order.iter().map(|&i| terms[i]).collect();
        terms = sorted;
        let zeros = terms
            .iter()
            .map(|t| match t {
                PartTerm::Curve(op) => op.height * 0.0,
                PartTerm::Pi(op) => op.height * 0.0,
            })
            .collect();
        Some(Partition {
            var,
            terms,
            starts,
            ends,
            zeros,
            active: (0, 0),
        })
    }

    /// Moves the S-, Z- and Pi-shapes of every variable whose terms of those kinds form a
    /// partition out of their lists. (Not triangles or trapezoids: their kernels' first test
    /// costs less than the searches.)
    fn extract(curves: &mut Vec<CurveOp>, pi_curves: &mut Vec<PiOp>) -> Vec<Partition> {
        let mut vars: Vec<R> = (curves.iter().map(|op| op.var))
            .chain(pi_curves.iter().map(|op| op.var))
            .collect();
        vars.sort_unstable();
        vars.dedup();
        let mut partitions = Vec::new();
        for var in vars {
            let terms: Vec<PartTerm> = (curves.iter().filter(|op| op.var == var))
                .map(|&op| PartTerm::Curve(op))
                .chain(
                    pi_curves
                        .iter()
                        .filter(|op| op.var == var)
                        .map(|&op| PartTerm::Pi(op)),
                )
                .collect();
            if let Some(p) = Partition::new(var, terms) {
                curves.retain(|op| op.var != var);
                pi_curves.retain(|op| op.var != var);
                partitions.push(p);
            }
        }
        partitions
    }

    /// Sets every term's μ register (in `reg`, where the others hold their zeros).
    #[inline(always)]
    fn fuzzify(&mut self, reg: &mut [f64; REGS]) {
        let x = reg[usize::from(self.var)];
        let (a, b) = self.active;
        for (t, &zero) in self.terms[a..b].iter().zip(&self.zeros[a..b]) {
            reg[usize::from(t.dst())] = zero;
        }
        let run = if x.is_nan() {
            (0, self.terms.len())
        } else {
            // Every term starting after x is last (starts rise), and of the others those ending
            // before x come first (ends rise): the run between, found backwards, holds x.
            let end = self.starts.partition_point(|&s| s <= x);
            let mut first = end;
            while first > 0 && self.ends[first - 1] >= x {
                first -= 1;
            }
            (first, end)
        };
        for t in &self.terms[run.0..run.1] {
            reg[usize::from(t.dst())] = t.eval(x);
        }
        self.active = run;
    }
}

/// A Gaussian input term: [`Kern::Gaussian`]'s operations (as [`MuOp`]).
#[derive(Debug, Clone, Copy)]
struct GaussOp {
    var: R,
    dst: R,
    height: f64,
    m: f64,
    den: f64,
}

/// A Bell input term with `p ≠ 0`: [`Kern::Bell`]'s operations (as [`MuOp`]), without its NaN
/// test (a NaN `x` gives `pow(NaN, p) = NaN`, so NaN).
#[derive(Debug, Clone, Copy)]
struct BellOp {
    var: R,
    dst: R,
    height: f64,
    c: f64,
    w: f64,
    p: f64,
}

/// One input term to fuzzify: `reg[dst] = height · kern(reg[var])`.
#[derive(Debug, Clone, Copy)]
struct MuOp {
    /// As [`TriOp`]'s.
    var: R,
    dst: R,
    term: usize,
    height: f64,
    kern: Kern,
}

/// A rule on input terms: `and` / `or` of `reg[a]`, `reg[b]` (or a chain) into its degree
/// register `dst`.
#[derive(Debug, Clone, Copy)]
struct PairOp {
    degree: Degree,
    a: R,
    b: R,
    /// A chain's registers: `Fast::chains[chain.0..chain.1]`.
    chain: (u32, u32),
    dst: R,
    and: TNorm,
    or: SNorm,
}

/// How a rule's degree is computed from registers `a`, `b` (chains: from their registers,
/// folded left to right as the condition tree nests them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Degree {
    Input,
    AndMin,
    AndProd,
    And,
    OrMax,
    Or,
    /// `((μ₁ AND μ₂) AND μ₃) …` over three or more input terms.
    AndChain,
    /// `((μ₁ OR μ₂) OR μ₃) …`.
    OrChain,
    Tree,
}

/// A rule whose conclusions share their terms with other rules: its degree's operands (as a
/// direct rule's, without a weight register), then [`conclude`] on each conclusion.
#[derive(Debug, Clone, Copy)]
struct SharedRule {
    op: PairOp,
    /// The first conclusion's weight (1 when `plain`).
    weight: f64,
    skip_zero: bool,
    /// [`super::RuleF::plain`]; otherwise the conclusions' weights and hedges apply.
    plain: bool,
    cons_start: usize,
    cons_end: usize,
}

#[derive(Debug, Clone, Copy)]
struct FastCons {
    dst: R,
    /// Its hedges: `Cold::hedges[hedges.0..hedges.1]`.
    hedges: (u32, u32),
    accu: SNorm,
    /// The first conclusion on its term in rule order: assigns instead of accumulating.
    first: bool,
    /// Its `WITH` weight (the `iec` profile weighs each conclusion by its own).
    weight: f64,
}

/// A term of a [`HotOut`] with linear terms: its weight register and `height · (Σ cᵢ·xᵢ +
/// constant)` over its nonzero coefficients on inputs (a constant `z` is `1 · (+0 + z)`, the
/// same `z` but for the sign of a zero, which changes no sum: see below).
///
/// A linear term's sum needs only its nonzero coefficients on inputs while every input is
/// within ±[`INPUT_BOUND`]: then every `0·x` is ±0, the sum starts at +0 and is never −0
/// (`a + b` is −0 only when both are), so adding ±0 leaves it unchanged bit for bit. The
/// hot loop runs only then (else [`Engine::fast_outputs_cold`] evaluates the outputs).
#[derive(Debug, Clone)]
struct LinZ {
    w: R,
    /// A zero weight adds nothing while the inputs are bounded (a constant, or a bounded
    /// linear term): it is skipped.
    skip_zero: bool,
    constant: f64,
    height: f64,
    /// The nonzero coefficients and their input registers, in order, in pairs: the first
    /// pair, then the rest. Missing ones are `0 · z` of a register `z` that holds +0, which
    /// adds +0: nothing, as above. (A loop over single coefficients costs LLVM's unrolled
    /// set-up on every term.)
    first: [(f64, R); 2],
    rest: Box<[[(f64, R); 2]]>,
}

/// An output's terms in the hot loop: all constant (a weight register and its value), or
/// some linear.
#[derive(Debug, Clone)]
enum HotTerms {
    Const(Box<[(R, f64)]>),
    Linear(Box<[LinZ]>),
}

/// An output whose terms are all [`Z::Const`] or [`Z::Linear`] and whose value needs no
/// [`settle`] (no LOCK): the weighted sums over its terms, then NaN → `on_nan` (NaN when
/// there is no `DEFAULT` value: a NaN stays NaN). `Fast::hot_outs` is in output order.
#[derive(Debug, Clone)]
struct HotOut {
    /// Its index among the block's outputs.
    out: usize,
    var: R,
    /// The weighted sum's start: +0, or NaN for an output without terms.
    ws0: f64,
    sum: bool,
    on_nan: f64,
    terms: HotTerms,
    /// Every linear term (and constant) skips a zero weight.
    all_skip: bool,
}

/// A term of a [`HotOut`] with Tsukamoto terms, as [`z_other`] evaluates it at weight `y`:
/// `shapes::tsukamoto`'s operations in its order, with the subexpressions that do not read
/// `y` (`end − start`, `h·(i − e)`, `2·e`, `h / 2`, `2·h`, `−slope`) computed once. (An
/// output does not mix them with other terms: `Engine::new` rejects that.)
#[derive(Debug, Clone, Copy)]
enum Tsu {
    Ramp { s: f64, es: f64, h: f64 },
    Concave { i: f64, hie: f64, e2: f64 },
    Sigmoid { i: f64, ns: f64, h: f64 },
    SShape(SCurve),
    ZShape(SCurve),
}

/// The constants an S- or Z-shape's inversion shares: its ends, their distance, and the
/// height with its half and double.
#[derive(Debug, Clone, Copy)]
struct SCurve {
    s: f64,
    e: f64,
    es: f64,
    h: f64,
    h_2: f64,
    h2: f64,
}

impl SCurve {
    fn new(start: f64, end: f64, h: f64) -> Self {
        Self {
            s: start,
            e: end,
            es: end - start,
            h,
            h_2: h / 2.0,
            h2: 2.0 * h,
        }
    }
}

impl Tsu {
    /// The compiled form of `term`, if it is a monotonic term with literal parameters.
    fn new(term: &super::TermC, zk: Z) -> Option<Tsu> {
        use crate::ir::Value;
        let h = term.height;
        Some(match (zk, &term.shape) {
            (Z::Other, &Shape::Ramp { start, end }) => Tsu::Ramp {
                s: start,
                es: end - start,
                h,
            },
            (Z::Other, &Shape::Concave { inflection, end }) => Tsu::Concave {
                i: inflection,
                hie: h * (inflection - end),
                e2: 2.0 * end,
            },
            (
                Z::Other,
                &Shape::Sigmoid {
                    inflection: Value::Const(i),
                    slope: Value::Const(s),
                },
            ) => Tsu::Sigmoid { i, ns: -s, h },
            (Z::Other, &Shape::SShape { start, end }) => Tsu::SShape(SCurve::new(start, end, h)),
            (Z::Other, &Shape::ZShape { start, end }) => Tsu::ZShape(SCurve::new(start, end, h)),
            _ => return None,
        })
    }

    /// The term's value at weight `y` (`shapes::tsukamoto`), on the port of glibc's `log` if
    /// `PORTED_LOG`.
    #[inline(always)]
    fn eval<const PORTED_LOG: bool>(&self, y: f64) -> f64 {
        match *self {
            Tsu::Ramp { s, es, h } => s + es * y / h,
            Tsu::Concave { i, hie, e2 } => hie / y + e2 - i,
            Tsu::Sigmoid { i, ns, h } if PORTED_LOG => i + libm::log(h / y - 1.0) / ns,
            Tsu::Sigmoid { i, ns, h } => i + (h / y - 1.0).ln() / ns,
            Tsu::SShape(c) => {
                if y <= c.h_2 {
                    c.s + c.es * (y / c.h2).sqrt()
                } else {
                    c.e - c.es * ((c.h - y) / c.h2).sqrt()
                }
            }
            Tsu::ZShape(c) => {
                if y <= c.h_2 {
                    c.e - c.es * (y / c.h2).sqrt()
                } else {
                    c.s + c.es * ((c.h - y) / c.h2).sqrt()
                }
            }
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct FastOut {
    /// Its index among the block's outputs.
    out: usize,
    /// The output variable's register.
    var: R,
    sum: bool,
    z_start: usize,
    z_end: usize,
    /// Neither `LOCK : PREVIOUS` nor `LOCK : RANGE`: [`settle`] reduces to replacing NaN by
    /// `on_nan` (the `DEFAULT`, when it is a value).
    simple: bool,
    on_nan: Option<f64>,
    /// Every term is a Tsukamoto term with a [`Tsu`]: `Cold::zt[tsu.0..tsu.1]`, the same
    /// terms as `z_start..z_end`.
    tsu: Option<(usize, usize)>,
}

impl FastOut {
    /// Every weight of this output is finite (the terms `z_start..z_end` list all of them).
    #[cold]
    fn weights_finite(&self, c: &Cold, reg: &[f64; REGS]) -> bool {
        c.z[self.z_start..self.z_end]
            .iter()
            .all(|&(s, _, _)| reg[usize::from(s)].is_finite())
    }
}

impl HotOut {
    /// Every weight of this output is finite.
    #[cold]
    fn weights_finite(&self, reg: &[f64; REGS]) -> bool {
        match &self.terms {
            HotTerms::Const(zc) => zc.iter().all(|&(s, _)| reg[usize::from(s)].is_finite()),
            HotTerms::Linear(zl) => zl.iter().all(|t| reg[usize::from(t.w)].is_finite()),
        }
    }
}

/// A rule's degree from its registers. [`Degree::Tree`] is the caller's (it walks the tree).
#[inline(always)]
fn rule_degree(r: &PairOp, chains: &[R], reg: &[f64; REGS]) -> f64 {
    let (a, b) = (usize::from(r.a), usize::from(r.b));
    match r.degree {
        Degree::Input => reg[a],
        Degree::AndMin => norms::nmin(reg[a], reg[b]),
        Degree::AndProd => reg[a] * reg[b],
        Degree::And => tnorm(r.and, reg[a], reg[b]),
        Degree::OrMax => norms::nmax(reg[a], reg[b]),
        Degree::Or => snorm(r.or, reg[a], reg[b]),
        Degree::AndChain | Degree::OrChain => chain_degree(r, chains, reg),
        Degree::Tree => f64::NAN,
    }
}

/// A chain's degree: [`degree`]'s left-nested `tnorm` / `snorm` calls, in the same order.
#[inline(always)]
fn chain_degree(r: &PairOp, chains: &[R], reg: &[f64; REGS]) -> f64 {
    let regs = &chains[r.chain.0 as usize..r.chain.1 as usize];
    let d = regs.first().map_or(f64::NAN, |&k| reg[usize::from(k)]);
    let rest = regs.iter().skip(1).map(|&k| reg[usize::from(k)]);
    // The connective chosen once per chain, not per operand (`tnorm(Prod, a, b)` is `a · b`).
    match (r.degree, r.and) {
        (Degree::AndChain, TNorm::Prod) => rest.fold(d, |d, x| d * x),
        (Degree::AndChain, TNorm::Min) => rest.fold(d, norms::nmin),
        (Degree::AndChain, and) => rest.fold(d, |d, x| tnorm(and, d, x)),
        _ => rest.fold(d, |d, x| snorm(r.or, d, x)),
    }
}

/// An operand of a chain: an input term, or a proposition on one ([`is_prop`]).
enum Leaf<'c> {
    Term(usize),
    Prop(&'c Cond),
}

/// `c` is a proposition on one input term, hedged or negated any number of times.
fn is_prop(c: &Cond) -> bool {
    match c {
        Cond::Input(_) => true,
        Cond::Hedged(inner, _) | Cond::Not(inner) => is_prop(inner),
        _ => false,
    }
}

/// Collects the operands of a left-nested chain of one connective (`AND`: `and`), innermost
/// first — `((a ∘ b) ∘ c) ∘ d` gives `[a, b, c, d]` — and says whether `c` is such a chain (a
/// single proposition is a chain of one).
fn chain_leaves<'c>(c: &'c Cond, and: bool, out: &mut Vec<Leaf<'c>>) -> bool {
    match (c, and) {
        (Cond::AndInputs(a, b), true) => {
            out.extend([Leaf::Term(*a), Leaf::Term(*b)]);
            true
        }
        (Cond::And(l, r), true) | (Cond::Or(l, r), false) => {
            let ok = is_prop(r) && chain_leaves(l, and, out);
            if ok {
                out.push(Leaf::Prop(r));
            }
            ok
        }
        _ if is_prop(c) => {
            out.push(Leaf::Prop(c));
            true
        }
        _ => false,
    }
}

/// A hedge (or `NOT`, as [`Hedge::Not`]: the same `1 − x`) applied to a register:
/// `reg[dst] = hedge(hedge, reg[src])`. A list of hedges is a chain of these, innermost
/// first: [`hedges`]' operations in its order.
#[derive(Debug, Clone, Copy)]
struct HedgeOp {
    src: R,
    dst: R,
    hedge: Hedge,
}

/// The register of proposition `c` (see [`is_prop`]): an input term's μ, or a derived
/// register of a [`HedgeOp`] (one per distinct source and hedge, allocated from `n_reg`).
/// `None` when `c` is not a proposition or the registers run out.
fn prop_reg(c: &Cond, slot: &[usize], derived: &mut Vec<HedgeOp>, n_reg: &mut usize) -> Option<R> {
    let (inner, hs) = match c {
        Cond::Input(t) => return reg(slot[*t]),
        Cond::Hedged(inner, hs) => (inner, &hs[..]),
        Cond::Not(inner) => (inner, &[Hedge::Not][..]),
        _ => return None,
    };
    let mut src = prop_reg(inner, slot, derived, n_reg)?;
    for &hedge in hs.iter().rev() {
        src = match derived.iter().find(|op| op.src == src && op.hedge == hedge) {
            Some(op) => op.dst,
            None => {
                let dst = reg(*n_reg)?;
                *n_reg += 1;
                derived.push(HedgeOp { src, dst, hedge });
                dst
            }
        };
    }
    Some(src)
}

/// The block qualifies for a plan: the `fuzzylite` or `iec` profile, every output enabled and
/// weighted without activation lists ([`super::Out::need_acts`]), every rule's condition on
/// input propositions only, no sparse rule block that could skip rules.
fn qualifies(engine: &Engine) -> bool {
    matches!(engine.sem, Semantics::Fuzzylite | Semantics::Iec)
        && engine.blocks.iter().all(|b| b.activation.is_general())
        && !engine.input_locked.iter().any(|&l| l)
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
                .all(|f| matches!(f.kern, Kern::Gaussian { .. } | Kern::Bell { .. })))
}

/// The plan's register layout ([`Fast::reg`]) as far as the block fixes it: the variables,
/// μ of every input term, every rule's degree, the other concluded terms' weights; the
/// registers allocated later (derived propositions, the zero pad, formulas) start at `n_reg`.
struct Layout {
    n_vars: usize,
    /// Per term: its register (`usize::MAX`: none).
    slot: Vec<usize>,
    /// `(register, term)` of every input term.
    mu_terms: Vec<(R, usize)>,
    /// The first rule's degree register, and the number of rules.
    deg: usize,
    n_rules: usize,
    /// Per rule: it is direct (see the module doc).
    direct: Vec<bool>,
    /// The next free register.
    n_reg: usize,
}

impl Layout {
    fn new(engine: &Engine) -> Option<Layout> {
        let n_vars = engine.values.len();
        let mut slot = vec![usize::MAX; engine.terms.len()];
        let mut mu_terms = Vec::new();
        for (k, fz) in engine.fuzz.iter().enumerate() {
            slot[fz.term] = n_vars + k;
            mu_terms.push((reg(n_vars + k)?, fz.term));
        }
        let deg = n_vars + engine.fuzz.len();
        let n_rules = engine.rules.len();
        let mut conclusions = vec![0usize; engine.terms.len()];
        for c in &engine.cons {
            conclusions[c.term] += 1;
        }
        // A direct rule (see the module doc) weighs its term with its degree register.
        // A plain rule whose every conclusion is the only one on its term is direct too: its
        // other terms' weights are the same rule evaluated again (or, for a tree, copied).
        let direct: Vec<bool> = engine
            .rf
            .iter()
            .map(|r| {
                let own = &engine.cons[r.cons_start..r.cons_end];
                r.plain && !own.is_empty() && own.iter().all(|c| conclusions[c.term] == 1)
            })
            .collect();
        for (rule, r) in engine.rf.iter().enumerate() {
            if direct[rule] {
                slot[engine.cons[r.cons_start].term] = deg + rule;
            }
        }
        let mut n_reg = deg + n_rules;
        for c in &engine.cons {
            if slot[c.term] == usize::MAX {
                slot[c.term] = n_reg;
                n_reg += 1;
            }
        }
        if n_reg > REGS {
            return None;
        }
        Some(Layout {
            n_vars,
            slot,
            mu_terms,
            deg,
            n_rules,
            direct,
            n_reg,
        })
    }

    /// Term `t`'s register. Every register below `n_reg` is an `R`; `usize::MAX` (no
    /// register) is not.
    fn reg_of(&self, t: usize) -> Option<R> {
        reg(self.slot[t])
    }
}

/// The rules of a plan in its lists (the fields of [`Fast`] and [`Cold`] of the same names).
#[derive(Default)]
struct RuleLists {
    input_rules: Vec<(R, R)>,
    and_min: Vec<Pair>,
    and_prod: Vec<Pair>,
    or_max: Vec<Pair>,
    pair_rules: Vec<PairOp>,
    chains: Vec<R>,
    tree_rules: Vec<(R, usize)>,
    tree_copies: Vec<(R, R)>,
    trees: bool,
    shared: Vec<SharedRule>,
    cons: Vec<FastCons>,
    cons_hedges: Vec<Hedge>,
    shared_simple: Vec<(SharedRule, FastCons, R)>,
    hedged: Vec<HedgeOp>,
    direct_skip_zero: Vec<Option<bool>>,
    /// The `iec` profile, and its μ registers (`Layout::n_vars..Layout::deg`), which it
    /// never leaves NaN ([`RuleLists::push_two`]).
    iec: bool,
    mu: std::ops::Range<usize>,
}

impl RuleLists {
    /// Every rule of `engine` in the lists, in rule order; `None` when the registers run out
    /// or a rule does not fit the plan.
    fn new(engine: &Engine, lay: &mut Layout) -> Option<RuleLists> {
        let mut lists = RuleLists {
            direct_skip_zero: vec![None; lay.n_reg],
            iec: engine.sem == Semantics::Iec,
            mu: lay.n_vars..lay.deg,
            ..RuleLists::default()
        };
        let mut concluded = vec![false; engine.terms.len()];
        for rule in 0..engine.rf.len().min(engine.rules.len()) {
            let op = lists.op(engine, lay, rule)?;
            lists.trees |= op.degree == Degree::Tree;
            if lay.direct[rule] {
                lists.push_direct(engine, lay, rule, op, &mut concluded)?;
            } else {
                lists.push_shared(engine, lay, rule, op, &mut concluded)?;
            }
        }
        lists.take_simple_shared();
        lists.direct_skip_zero.resize(lay.n_reg, None);
        Some(lists)
    }

    /// How rule `rule`'s degree is computed, from which registers, into its degree register.
    fn op(&mut self, engine: &Engine, lay: &mut Layout, rule: usize) -> Option<PairOp> {
        let (r, rc) = (&engine.rf[rule], &engine.rules[rule]);
        let (degree, a, b, chain) = match r.kind {
            RuleKind::Input => (Degree::Input, lay.reg_of(r.a)?, 0, (0, 0)),
            RuleKind::AndMin => (Degree::AndMin, lay.reg_of(r.a)?, lay.reg_of(r.b)?, (0, 0)),
            RuleKind::AndProd => (Degree::AndProd, lay.reg_of(r.a)?, lay.reg_of(r.b)?, (0, 0)),
            RuleKind::And => (Degree::And, lay.reg_of(r.a)?, lay.reg_of(r.b)?, (0, 0)),
            RuleKind::Tree => self.tree_degree(lay, rc)?,
        };
        Some(PairOp {
            degree,
            a,
            b,
            chain,
            dst: reg(lay.deg + rule)?,
            and: r.and,
            or: rc.or,
        })
    }

    /// A condition tree's degree: one proposition, an OR or AND of two, a chain of more (its
    /// registers onto `chains`), else [`Degree::Tree`] (walked by [`degree`]). Hedged and
    /// negated propositions get derived registers ([`prop_reg`]).
    fn tree_degree(
        &mut self,
        lay: &mut Layout,
        rc: &super::RuleC,
    ) -> Option<(Degree, R, R, (u32, u32))> {
        let c = &rc.antecedent;
        let mut leaves = Vec::new();
        let or_chain = chain_leaves(c, false, &mut leaves);
        if !or_chain {
            leaves.clear();
        }
        let and_chain = !or_chain && chain_leaves(c, true, &mut leaves);
        let mut regs = Vec::new();
        for leaf in &leaves {
            regs.push(match leaf {
                Leaf::Term(t) => lay.reg_of(*t)?,
                Leaf::Prop(p) => prop_reg(p, &lay.slot, &mut self.hedged, &mut lay.n_reg)?,
            });
        }
        Some(match (or_chain, and_chain, &regs[..]) {
            (true, _, &[a]) => (Degree::Input, a, 0, (0, 0)),
            (true, _, &[a, b]) if rc.or == SNorm::Max => (Degree::OrMax, a, b, (0, 0)),
            (true, _, &[a, b]) => (Degree::Or, a, b, (0, 0)),
            (_, true, &[a, b]) => (Degree::And, a, b, (0, 0)),
            (true, _, [_, _, ..]) | (_, true, [_, _, ..]) => {
                let start = u32::try_from(self.chains.len()).ok()?;
                self.chains.extend(&regs);
                let d = if or_chain {
                    Degree::OrChain
                } else {
                    Degree::AndChain
                };
                (d, 0, 0, (start, u32::try_from(self.chains.len()).ok()?))
            }
            _ => (Degree::Tree, 0, 0, (0, 0)),
        })
    }

    /// A rule's degree on two registers or a chain (not [`Degree::Input`] nor
    /// [`Degree::Tree`]) into `op.dst`: onto the list of its kind.
    ///
    /// Under `iec`, `and_min` and `or_max` hold only rules on two μ registers: the profile
    /// hands a NaN input to the general path and reads a NaN μ as 0 (`Fast::nan_to_zero`), so
    /// μ is never NaN there and `nmin` / `nmax` reduce to their last test (a derived
    /// register, a hedge of μ, may be NaN: such a rule is in `pair_rules`, which tests).
    fn push_two(&mut self, op: PairOp) {
        let (a, b, dst) = (op.a, op.b, op.dst);
        let mu = |r: R| self.mu.contains(&usize::from(r));
        let num = !self.iec || (mu(a) && mu(b));
        match op.degree {
            Degree::AndMin if num => self.and_min.push(Pair { a, b, dst }),
            Degree::AndProd => self.and_prod.push(Pair { a, b, dst }),
            Degree::OrMax if num => self.or_max.push(Pair { a, b, dst }),
            _ => self.pair_rules.push(op),
        }
    }

    /// A direct rule: its degree into its degree register (the first conclusion's weight);
    /// its other conclusions the same rule again into their weights (the same operations on
    /// the same registers), a copy after the trees for a tree.
    fn push_direct(
        &mut self,
        engine: &Engine,
        lay: &Layout,
        rule: usize,
        op: PairOp,
        concluded: &mut [bool],
    ) -> Option<()> {
        let r = &engine.rf[rule];
        let own = &engine.cons[r.cons_start..r.cons_end];
        concluded[own[0].term] = true;
        self.direct_skip_zero[lay.deg + rule] = Some(r.skip_zero);
        for c in &own[1..] {
            concluded[c.term] = true;
            self.direct_skip_zero[lay.slot[c.term]] = Some(r.skip_zero);
            let w = lay.reg_of(c.term)?;
            match op.degree {
                Degree::Input => self.input_rules.push((op.a, w)),
                Degree::Tree => self.tree_copies.push((op.dst, w)),
                _ => self.push_two(PairOp { dst: w, ..op }),
            }
        }
        match op.degree {
            Degree::Input => self.input_rules.push((op.a, op.dst)),
            Degree::Tree => self.tree_rules.push((op.dst, rule)),
            _ => self.push_two(op),
        }
        Some(())
    }

    /// A shared rule (some conclusion's term is another rule's too): onto `shared`, its
    /// conclusions onto `cons` (the first on its term in rule order assigns).
    fn push_shared(
        &mut self,
        engine: &Engine,
        lay: &Layout,
        rule: usize,
        op: PairOp,
        concluded: &mut [bool],
    ) -> Option<()> {
        let (r, rc) = (&engine.rf[rule], &engine.rules[rule]);
        if op.degree == Degree::Tree {
            self.tree_rules.push((op.dst, rule));
        }
        let own = &engine.cons[r.cons_start..r.cons_end];
        // Every output is enabled (`qualifies`): one `ConsF` per consequent.
        if own.len() != rc.consequents.len() {
            return None;
        }
        let cons_start = self.cons.len();
        for (c, (cc, _)) in own.iter().zip(&rc.consequents) {
            let h0 = u32::try_from(self.cons_hedges.len()).ok()?;
            self.cons_hedges.extend(&cc.hedges);
            self.cons.push(FastCons {
                dst: lay.reg_of(c.term)?,
                hedges: (h0, u32::try_from(self.cons_hedges.len()).ok()?),
                accu: c.accu,
                first: !concluded[c.term],
                weight: cc.weight,
            });
            concluded[c.term] = true;
        }
        self.shared.push(SharedRule {
            op,
            weight: rc.consequents.first().map_or(1.0, |(cc, _)| cc.weight),
            skip_zero: r.skip_zero,
            plain: r.plain,
            cons_start,
            cons_end: self.cons.len(),
        });
        Some(())
    }

    /// Shared rules with one conclusion without hedges, when every shared rule is one, move
    /// to `shared_simple`: their degrees join the lists of the direct ones (into their degree
    /// registers).
    fn take_simple_shared(&mut self) {
        let cons = &self.cons;
        let simple = |r: &SharedRule| {
            r.cons_end - r.cons_start == 1
                && cons[r.cons_start].hedges.0 == cons[r.cons_start].hedges.1
                && r.op.degree != Degree::Tree
        };
        if self.trees || self.shared.is_empty() || !self.shared.iter().all(simple) {
            return;
        }
        let rules = std::mem::take(&mut self.shared);
        for r in &rules {
            // A rule on one term is read by the loop itself (`SharedRule::op.a`).
            if r.op.degree != Degree::Input {
                self.push_two(r.op);
            }
        }
        let src = |r: &SharedRule| match r.op.degree {
            Degree::Input => r.op.a,
            _ => r.op.dst,
        };
        self.shared_simple = rules
            .into_iter()
            .map(|r| (r, self.cons[r.cons_start], src(&r)))
            .collect();
    }

    /// Fuses a μ read by exactly one rule, a direct one on that term alone, into it (not when
    /// trees read μ from `Engine::ts`): that rule leaves `input_rules`. Per register, the
    /// degree register its μ is fused into.
    fn fuse(&mut self, engine: &Engine, lay: &Layout) -> Vec<Option<R>> {
        let (n_vars, deg) = (lay.n_vars, lay.deg);
        let mut readers = vec![0usize; lay.n_reg];
        let two = |op: &PairOp| !matches!(op.degree, Degree::AndChain | Degree::OrChain);
        for &(a, _) in &self.input_rules {
            readers[usize::from(a)] += 1;
        }
        for op in self
            .pair_rules
            .iter()
            .chain(self.shared.iter().map(|r| &r.op))
        {
            if two(op) {
                readers[usize::from(op.a)] += 1;
                readers[usize::from(op.b)] += 1;
            }
        }
        let pairs = self
            .and_min
            .iter()
            .chain(&self.and_prod)
            .chain(&self.or_max);
        for &Pair { a, b, .. } in pairs {
            readers[usize::from(a)] += 1;
            readers[usize::from(b)] += 1;
        }
        for &k in self
            .chains
            .iter()
            .chain(self.hedged.iter().map(|op| &op.src))
        {
            readers[usize::from(k)] += 1;
        }
        // A simple shared rule on one term reads its μ in its own loop (on no list above).
        for (r, _, src) in &self.shared_simple {
            if r.op.degree == Degree::Input {
                readers[usize::from(*src)] += 1;
            }
        }
        let mut fused_into = vec![None; lay.n_reg];
        if !self.trees {
            self.input_rules.retain(|&(a, dst)| {
                let a = usize::from(a);
                // Only μ registers (not derived ones) are fused.
                let fuse = (n_vars..deg).contains(&a) && readers[a] == 1 && {
                    let fz = &engine.fuzz[a - n_vars];
                    !matches!(fz.kern, Kern::Generic)
                        || PtsOp::new(&engine.terms[fz.term].shape, 0, 0, fz.height).is_some()
                };
                if fuse {
                    fused_into[a] = Some(dst);
                }
                !fuse
            });
        }
        fused_into
    }
}

/// The input terms of a plan in its lists, one per kind (the fields of [`Fast`] of the same
/// names).
#[derive(Default)]
struct TermLists {
    tri: Vec<TriOp>,
    trap: Vec<TrapOp>,
    pts: Vec<PtsOp>,
    curves: Vec<CurveOp>,
    pi_curves: Vec<PiOp>,
    gauss: Vec<GaussOp>,
    bell: Vec<BellOp>,
    mu: Vec<MuOp>,
    mu_generic: Vec<MuOp>,
    partitions: Vec<Partition>,
    nan_to_zero: Vec<R>,
    /// How many terms are fused.
    #[cfg(test)]
    fused: usize,
}

impl TermLists {
    /// Every input term of `engine`, in order, into its μ register or the degree register
    /// it is fused into (`fused_into`, per register); then (`iec`) the μ registers read as 0
    /// when NaN, and the partitions taken out of the curves.
    fn new(engine: &Engine, lay: &Layout, fused_into: &[Option<R>]) -> Option<TermLists> {
        let mut lists = TermLists::default();
        for (k, fz) in engine.fuzz.iter().enumerate() {
            let dst = match fused_into[lay.n_vars + k] {
                Some(dst) => dst,
                None => reg(lay.n_vars + k)?,
            };
            let var = reg(fz.var)?;
            if !lists.push_piece(engine, fz, var, dst) {
                lists.push_other(fz, var, dst)?;
            }
        }
        if engine.sem == Semantics::Iec {
            lists.nan_to_zero = lists.nan_prone();
        }
        lists.partitions = Partition::extract(&mut lists.curves, &mut lists.pi_curves);
        #[cfg(test)]
        {
            lists.fused = fused_into.iter().flatten().count();
        }
        Some(lists)
    }

    /// A triangle or trapezoid with finite feet, or a term of literal points: onto its list
    /// (else false).
    fn push_piece(&mut self, engine: &Engine, fz: &super::Fz, var: R, dst: R) -> bool {
        let height = fz.height;
        match fz.kern {
            Kern::Triangle {
                a,
                b,
                c,
                ba,
                cb,
                inf_a: false,
                inf_c: false,
            } => self.tri.push(TriOp {
                var,
                dst,
                a,
                b,
                c,
                ba,
                cb,
                height,
            }),
            Kern::Trapezoid {
                a,
                b,
                c,
                d,
                ba,
                dc,
                inf_a: false,
                inf_d: false,
            } => self.trap.push(TrapOp {
                var,
                dst,
                a,
                b,
                c,
                d,
                ba,
                dc,
                height,
            }),
            Kern::Generic
                if let Some(op) = PtsOp::new(&engine.terms[fz.term].shape, var, dst, height) =>
            {
                self.pts.push(op)
            }
            _ => return false,
        }
        true
    }

    /// Any other input term: onto the list of its curve or kernel, else `mu` (a compiled
    /// kernel) or `mu_generic` ([`membership`]).
    fn push_other(&mut self, fz: &super::Fz, var: R, dst: R) -> Option<()> {
        let height = fz.height;
        match fz.kern {
            Kern::SShape(c) => self.curves.push(CurveOp {
                var,
                dst,
                sign: 1.0,
                height,
                c,
            }),
            Kern::ZShape(z) if z.mirrored().is_some() => self.curves.push(CurveOp {
                var,
                dst,
                sign: -1.0,
                height,
                c: z.mirrored()?,
            }),
            Kern::Gaussian { m, den } => self.gauss.push(GaussOp {
                var,
                dst,
                height,
                m,
                den,
            }),
            // `pow(NaN, p)` is NaN but for `p = 0`: the list needs no NaN test.
            Kern::Bell { c, w, p } if p != 0.0 => self.bell.push(BellOp {
                var,
                dst,
                height,
                c,
                w,
                p,
            }),
            Kern::PiShape { s, z } => self.pi_curves.push(PiOp {
                var,
                dst,
                height,
                s,
                z,
            }),
            kern => {
                let op = MuOp {
                    var,
                    dst,
                    term: fz.term,
                    height,
                    kern,
                };
                match kern {
                    Kern::Generic => self.mu_generic.push(op),
                    _ => self.mu.push(op),
                }
            }
        }
        Some(())
    }

    /// The μ registers that the `iec` profile reads as 0 when NaN: every μ but those of the
    /// pieces with parameters within ±[`PIECE_BOUND`].
    fn nan_prone(&self) -> Vec<R> {
        let piece_ok = |p: [f64; 5]| p.iter().all(|v| v.abs() <= PIECE_BOUND);
        self.tri
            .iter()
            .filter(|o: &&TriOp| !piece_ok([o.a, o.b, o.c, o.height, 0.0]))
            .map(|o| o.dst)
            .chain(
                self.trap
                    .iter()
                    .filter(|o| !piece_ok([o.a, o.b, o.c, o.d, o.height]))
                    .map(|o| o.dst),
            )
            .chain(self.pts.iter().filter(|o| !o.bounded()).map(|o| o.dst))
            .chain(self.curves.iter().map(|o| o.dst))
            .chain(self.pi_curves.iter().map(|o| o.dst))
            .chain(self.gauss.iter().map(|o| o.dst))
            .chain(self.bell.iter().map(|o| o.dst))
            .chain(self.mu.iter().chain(&self.mu_generic).map(|o| o.dst))
            .collect()
    }
}

/// The outputs of a plan: every one as a [`FastOut`], the simple constant / linear ones as
/// [`HotOut`]s too (the fields of [`Fast`] and [`Cold`] of the same names).
#[derive(Default)]
struct OutLists {
    z: Vec<(R, usize, Z)>,
    outs: Vec<FastOut>,
    hot_outs: Vec<HotOut>,
    funcs: Vec<Option<(f64, Prog)>>,
    /// The registers of the formulas' constants and their values.
    consts: Vec<(R, f64)>,
    zt: Vec<(R, Tsu)>,
    /// The register of +0 that pads linear terms' coefficients (allocated when first
    /// needed; no step writes it).
    zero: Option<R>,
}

/// A term's [`Z`] in the hot loop (inputs bounded): a bounded linear term without a nonzero
/// coefficient is the constant `height · (+0 + constant)`, as each `0 · x` is ±0.
fn hot_z(engine: &Engine, zk: Z) -> Z {
    match zk {
        Z::Linear {
            start,
            len,
            constant,
            height,
            bounded: true,
        } if engine.lin[start..start + len].iter().all(|&c| c == 0.0) => {
            Z::Const(height * (0.0 + constant))
        }
        _ => zk,
    }
}

impl OutLists {
    fn new(engine: &Engine, lay: &mut Layout, iec: bool) -> Option<OutLists> {
        let mut lists = OutLists::default();
        for out in 0..engine.outs.len() {
            lists.push(engine, lay, iec, out)?;
        }
        Some(lists)
    }

    /// Output `out`: its [`FastOut`] and, when its terms allow, its [`HotOut`].
    fn push(&mut self, engine: &Engine, lay: &mut Layout, iec: bool, out: usize) -> Option<()> {
        let o = &engine.outs[out];
        let range = o.order_start..o.order_start + o.order_len;
        // Every term of `order` is concluded by some rule (so it has a register); if one
        // were not, the general path evaluates the block rather than read an unwritten
        // register.
        let mut pairs = Vec::new();
        for (&t, &zk) in engine.order[range.clone()].iter().zip(&engine.wz[range]) {
            pairs.push((lay.reg_of(t)?, t, zk));
        }
        let sum = matches!(o.method, Method::Weighted { sum: true });
        let on_nan = match o.default {
            // The `iec` profile reads a NaN `DEFAULT` as `NC` (the previous value).
            DefaultValue::Value(d) if !(iec && d.is_nan()) => Some(d),
            _ => None,
        };
        let simple = !o.lock_previous && !o.lock_range;
        let var = reg(o.var)?;
        let linear = pairs.iter().any(|(.., z)| matches!(z, Z::Linear { .. }));
        if simple
            && pairs
                .iter()
                .all(|(.., z)| matches!(z, Z::Const(_) | Z::Linear { .. }))
        {
            let terms = self.hot_terms(engine, &mut lay.n_reg, &pairs)?;
            self.hot_outs.push(HotOut {
                out,
                var,
                ws0: if pairs.is_empty() { f64::NAN } else { 0.0 },
                sum,
                on_nan: on_nan.unwrap_or(f64::NAN),
                all_skip: match &terms {
                    HotTerms::Linear(zl) => zl.iter().all(|t| t.skip_zero),
                    HotTerms::Const(_) => true,
                },
                terms,
            });
        }
        let tsu = self.tsu_terms(engine, &pairs, linear);
        let z_start = self.z.len();
        self.compile_funcs(engine, lay, &pairs);
        self.z.extend(pairs);
        self.outs.push(FastOut {
            out,
            var,
            sum,
            z_start,
            z_end: self.z.len(),
            simple,
            on_nan,
            tsu,
        });
        Some(())
    }

    /// The hot loop's form of an output's terms `(weight register, term, Z)`, all constant or
    /// linear: constants, or (if some term is linear after [`hot_z`]) linear terms.
    fn hot_terms(
        &mut self,
        engine: &Engine,
        n_reg: &mut usize,
        pairs: &[(R, usize, Z)],
    ) -> Option<HotTerms> {
        let linear = pairs
            .iter()
            .any(|&(.., z)| matches!(hot_z(engine, z), Z::Linear { .. }));
        if !linear {
            let mut zc = Vec::new();
            for &(s, _, zk) in pairs {
                let Z::Const(v) = hot_z(engine, zk) else {
                    return None;
                };
                zc.push((s, v));
            }
            return Some(HotTerms::Const(zc.into()));
        }
        let mut zl = Vec::new();
        for &(s, _, zk) in pairs {
            zl.push(self.lin_z(engine, n_reg, s, hot_z(engine, zk))?);
        }
        Some(HotTerms::Linear(zl.into()))
    }

    /// The zero pad's register, allocated from `n_reg` the first time.
    fn zero_reg(&mut self, n_reg: &mut usize) -> Option<R> {
        if self.zero.is_none() && *n_reg < REGS {
            self.zero = reg(*n_reg);
            *n_reg += 1;
        }
        self.zero
    }

    /// A constant or linear term of weight register `w` as a [`LinZ`].
    fn lin_z(&mut self, engine: &Engine, n_reg: &mut usize, w: R, zk: Z) -> Option<LinZ> {
        match zk {
            Z::Const(v) => {
                let z = self.zero_reg(n_reg)?;
                Some(LinZ {
                    w,
                    skip_zero: true,
                    constant: v,
                    height: 1.0,
                    first: [(0.0, z); 2],
                    rest: Box::new([]),
                })
            }
            Z::Linear {
                start,
                len,
                constant,
                height,
                bounded,
            } => {
                let mut coef = Vec::new();
                for (i, &c) in engine.lin[start..start + len].iter().enumerate() {
                    // Only inputs are known finite (`INPUT_BOUND`).
                    if c != 0.0 || !engine.inputs.contains(&i) {
                        coef.push((c, reg(i)?));
                    }
                }
                let z = self.zero_reg(n_reg)?;
                while coef.len() < 2 || coef.len() % 2 == 1 {
                    coef.push((0.0, z));
                }
                let rest = coef[2..].chunks_exact(2).map(|p| [p[0], p[1]]);
                Some(LinZ {
                    w,
                    skip_zero: bounded,
                    constant,
                    height,
                    first: [coef[0], coef[1]],
                    rest: rest.collect(),
                })
            }
            Z::Other => None,
        }
    }

    /// An output of Tsukamoto terms: their [`Tsu`]s onto `zt`, and where they are.
    /// `fast_outputs_cold` inverts them (there rather than among the hot outputs, whose loop
    /// the calls of `ln` / `sqrt` would cost registers on every block).
    fn tsu_terms(
        &mut self,
        engine: &Engine,
        pairs: &[(R, usize, Z)],
        linear: bool,
    ) -> Option<(usize, usize)> {
        let tsu_start = self.zt.len();
        let tsu: Option<Vec<_>> = pairs
            .iter()
            .map(|&(s, t, zk)| Some((s, Tsu::new(&engine.terms[t], zk)?)))
            .collect();
        match tsu {
            Some(ks) if !linear && !ks.is_empty() => {
                self.zt.extend(ks);
                Some((tsu_start, self.zt.len()))
            }
            _ => None,
        }
    }

    /// Per term of an output: its compiled formula, if it is a `Function` term (its
    /// registers allocated from `lay.n_reg`).
    fn compile_funcs(&mut self, engine: &Engine, lay: &mut Layout, pairs: &[(R, usize, Z)]) {
        for &(_, t, zk) in pairs {
            let tc = &engine.terms[t];
            let func = match (zk, &tc.shape) {
                (Z::Other, Shape::Function { expr }) => {
                    let mut regs = ProgRegs {
                        vars: lay.n_vars,
                        next: &mut lay.n_reg,
                        size: REGS,
                        consts: &mut self.consts,
                    };
                    Prog::compile(expr, tc.var, &mut regs).map(|p| (tc.height, p))
                }
                _ => None,
            };
            self.funcs.push(func);
        }
    }
}

impl Fast {
    /// The plan for `engine`, when its block qualifies ([`qualifies`]): the register layout,
    /// the rules in their lists, the fusions of μ into rules, the input terms in their lists,
    /// the outputs, then the plan itself.
    pub(super) fn plan(engine: &Engine) -> Option<Fast> {
        if !qualifies(engine) {
            return None;
        }
        let mut lay = Layout::new(engine)?;
        let mut rules = RuleLists::new(engine, &mut lay)?;
        let fused_into = rules.fuse(engine, &lay);
        let terms = TermLists::new(engine, &lay, &fused_into)?;
        let outs = OutLists::new(engine, &mut lay, engine.sem == Semantics::Iec)?;
        Fast::assemble(engine, lay, rules, terms, outs)
    }

    /// The plan from its parts: the registers' initial values, the inputs' registers and
    /// clamps, the flags of the groups of lists, the packed Gaussian and Bell lanes when the
    /// host's `exp` / `pow` are the ported ones.
    fn assemble(
        engine: &Engine,
        lay: Layout,
        r: RuleLists,
        t: TermLists,
        o: OutLists,
    ) -> Option<Fast> {
        let iec = engine.sem == Semantics::Iec;
        let mut inputs = Vec::new();
        for &v in &engine.inputs {
            inputs.push(reg(v)?);
        }
        let clamp: Vec<(f64, f64)> = engine
            .input_ranges
            .iter()
            .map(|r| r.map_or((f64::NEG_INFINITY, f64::INFINITY), |r| (r.min, r.max)))
            .collect();
        let clamps = iec
            && !(t.mu_generic.is_empty()
                && o.outs.iter().all(|f| c_z_known(&o.z[f.z_start..f.z_end]))
                && inputs.iter().zip(&clamp).all(|(&v, &(lo, hi))| {
                    clamp_changes_nothing(v, lo, hi, &engine.fuzz, &t.tri, &t.trap, &t.pts)
                }));
        let ported_exp = !t.gauss.is_empty() && libm::exp_matches_host();
        let ported_pow = !t.bell.is_empty()
            && t.bell.iter().all(|b| libm::pow::exponent_in_range(b.p))
            && libm::pow_matches_host();
        Some(Fast {
            reg: initial_registers(engine, &t.partitions, &o.consts),
            deg: lay.deg,
            n_rules: lay.n_rules,
            iec,
            inputs,
            clamp,
            clamps,
            cold_rules: r.trees || !r.shared.is_empty(),
            #[cfg(test)]
            fused: t.fused,
            pieces: !(t.tri.is_empty() && t.trap.is_empty() && t.pts.is_empty()),
            some_curves: !(t.curves.is_empty()
                && t.pi_curves.is_empty()
                && t.partitions.is_empty()),
            kernels: !(t.gauss.is_empty() && t.bell.is_empty() && t.mu.is_empty()),
            ported_exp,
            gauss_pairs: if ported_exp {
                in_lanes(&t.gauss, GaussPair::new)
            } else {
                Vec::new()
            },
            ported_pow,
            bell_quads: if ported_pow {
                in_lanes(&t.bell, BellQuad::new)
            } else {
                Vec::new()
            },
            rare_terms: !(t.mu_generic.is_empty()
                && r.hedged.is_empty()
                && t.nan_to_zero.is_empty()),
            rules: !(r.input_rules.is_empty()
                && r.and_min.is_empty()
                && r.and_prod.is_empty()
                && r.or_max.is_empty()
                && r.pair_rules.is_empty()
                && r.shared_simple.is_empty()),
            all_hot: o.hot_outs.len() == o.outs.len(),
            tri: t.tri,
            trap: t.trap,
            pts: t.pts,
            partitions: t.partitions,
            curves: t.curves,
            pi_curves: t.pi_curves,
            gauss: t.gauss,
            bell: t.bell,
            mu: t.mu,
            mu_generic: t.mu_generic,
            hedged: r.hedged,
            nan_to_zero: t.nan_to_zero,
            input_rules: r.input_rules,
            and_min: r.and_min,
            and_prod: r.and_prod,
            or_max: r.or_max,
            pair_rules: r.pair_rules,
            chains: r.chains,
            trees: r.trees,
            shared_simple: r.shared_simple,
            hot_outs: o.hot_outs,
            cold: Cold {
                ported_log: o.zt.iter().any(|(_, k)| matches!(k, Tsu::Sigmoid { .. }))
                    && libm::log_matches_host(),
                zt: o.zt,
                seen: Box::new([false; REGS]),
                hedges: r.cons_hedges,
                mu_terms: lay.mu_terms,
                tree_rules: r.tree_rules,
                tree_copies: r.tree_copies,
                shared: r.shared,
                cons: r.cons,
                outs: o.outs,
                z: o.z,
                funcs: o.funcs,
                slot: lay.slot,
                direct_skip_zero: r.direct_skip_zero,
            },
        })
    }
}

/// The registers' values before the first evaluation: the variables' (as `Engine::values`),
/// the zero of every partition term (which the partition does not write where it is zero),
/// the formulas' constants; 0 elsewhere.
fn initial_registers(
    engine: &Engine,
    partitions: &[Partition],
    consts: &[(R, f64)],
) -> Box<[f64; REGS]> {
    let mut regs = Box::new([0.0; REGS]);
    regs[..engine.values.len()].copy_from_slice(&engine.values);
    for p in partitions {
        for (t, &zero) in p.terms.iter().zip(&p.zeros) {
            regs[usize::from(t.dst())] = zero;
        }
    }
    for &(r, v) in consts {
        regs[usize::from(r)] = v;
    }
    regs
}

impl Fast {
    /// Every rule's degree in the last evaluation, in rule order.
    pub(super) fn rule_degrees(&self) -> &[f64] {
        &self.reg[self.deg..self.deg + self.n_rules]
    }

    /// The activation of output term `t` after the last evaluation (what the general path
    /// reports: the accumulated degree of a concluded term, 0 otherwise).
    pub(super) fn activation(&self, t: usize) -> f64 {
        let s = self.cold.slot[t];
        if s == usize::MAX {
            return 0.0;
        }
        let w = self.reg[s];
        match self.cold.direct_skip_zero[s] {
            Some(skip_zero) => {
                if skip_zero && w == 0.0 {
                    0.0
                } else {
                    w
                }
            }
            None if self.cold.seen[s] => w,
            None => 0.0,
        }
    }

    /// Sets a variable's value (the `NC` / previous-value state after a reset).
    pub(super) fn set_value(&mut self, var: usize, v: f64) {
        self.reg[var] = v;
    }

    /// Sets every rule's degree (after a row the general path evaluated).
    pub(super) fn set_rule_degrees(&mut self, degrees: &[f64]) {
        self.reg[self.deg..self.deg + self.n_rules].copy_from_slice(degrees);
    }

    pub(super) fn value(&self, var: usize) -> f64 {
        self.reg[var]
    }

    /// The current row's inputs, in input order, from their registers.
    pub(super) fn inputs_into(&self, inputs: &mut [f64]) {
        for (x, &vi) in inputs.iter_mut().zip(&self.inputs) {
            *x = self.reg[usize::from(vi)];
        }
    }
}

/// The rules that walk their condition trees (which read μ from `Engine::ts`), then the
/// shared rules.
#[cold]
#[inline(never)]
fn cold_rules(f: &mut Fast, rules: &[super::RuleC], ts: &mut [super::TermState]) {
    if f.trees {
        let (c, reg) = (&f.cold, &mut *f.reg);
        for &(s, t) in &c.mu_terms {
            ts[t].mu = reg[usize::from(s)];
        }
        for &(dst, rule) in &c.tree_rules {
            let r = &rules[rule];
            // No output propositions here (`plan`): the tree's `output` is never called.
            reg[usize::from(dst)] = degree(&r.antecedent, r.and, r.or, ts, &|_, _| f64::NAN);
        }
        for &(d, w) in &c.tree_copies {
            reg[usize::from(w)] = reg[usize::from(d)];
        }
    }
    if !f.cold.shared.is_empty() {
        shared_rules(f);
    }
}

/// The shared rules, in rule order (after the trees, which leave the degree of those that
/// walk one in their degree register).
#[inline(always)]
fn shared_rules(f: &mut Fast) {
    let (c, reg) = (&mut f.cold, &mut *f.reg);
    for r in &c.shared {
        let d = match r.op.degree {
            Degree::Tree => reg[usize::from(r.op.dst)],
            _ => rule_degree(&r.op, &f.chains, reg),
        };
        reg[usize::from(r.op.dst)] = d;
        let skip = d == 0.0 && r.skip_zero;
        let cons = &c.cons[r.cons_start..r.cons_end];
        if r.plain {
            for k in cons {
                let dst = usize::from(k.dst);
                conclude(&mut reg[dst], &mut c.seen[dst], k, skip, d);
            }
        } else if f.iec {
            // `Engine::fire`'s `iec` rule: each conclusion's hedges over its weight times d.
            for k in cons {
                let hs = &c.hedges[k.hedges.0 as usize..k.hedges.1 as usize];
                let dst = usize::from(k.dst);
                conclude(
                    &mut reg[dst],
                    &mut c.seen[dst],
                    k,
                    skip,
                    hedges(hs, k.weight * d),
                );
            }
        } else {
            // `Engine::fire`'s fuzzylite rule: the first conclusion's weight, then each
            // conclusion's hedges applied to the degree carried on from the previous one.
            let mut carried = r.weight * d;
            for k in cons {
                let hs = &c.hedges[k.hedges.0 as usize..k.hedges.1 as usize];
                carried = hedges(hs, carried);
                let dst = usize::from(k.dst);
                conclude(&mut reg[dst], &mut c.seen[dst], k, skip, carried);
            }
        }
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

/// Two Gaussian terms, for [`gauss_pairs_fma`]: the lanes of one packed computation.
#[derive(Debug, Clone, Copy)]
struct GaussPair {
    var: [R; 2],
    dst: [R; 2],
    height: [f64; 2],
    m: [f64; 2],
    den: [f64; 2],
}

impl GaussPair {
    fn new([a, b]: [GaussOp; 2]) -> Self {
        GaussPair {
            var: [a.var, b.var],
            dst: [a.dst, b.dst],
            height: [a.height, b.height],
            m: [a.m, b.m],
            den: [a.den, b.den],
        }
    }
}

/// `ops` `N` at a time, for the packed loops; the last group is padded with copies of its last
/// term (which write the same value again).
fn in_lanes<T: Copy, P, const N: usize>(ops: &[T], group: impl Fn([T; N]) -> P) -> Vec<P> {
    ops.chunks(N)
        .map(|c| group(std::array::from_fn(|i| c[i.min(c.len() - 1)])))
        .collect()
}

#[cfg(test)]
impl Fast {
    /// Whether the Gaussian terms run on the port of glibc's `exp`.
    pub(super) fn ported_exp(&self) -> bool {
        self.ported_exp
    }

    /// Whether the Bell terms run on the port of glibc's `pow`.
    pub(super) fn ported_pow(&self) -> bool {
        self.ported_pow
    }

    /// Whether the `iec` profile clamps the inputs (see [`clamp_changes_nothing`]).
    pub(super) fn clamps(&self) -> bool {
        self.clamps
    }

    /// How many terms each [`Partition`] has.
    pub(super) fn partition_sizes(&self) -> Vec<usize> {
        self.partitions.iter().map(|p| p.terms.len()).collect()
    }
}

/// The Gaussian terms on the port of glibc's `exp` (where `ported_exp` is set), two at a time
/// in a loop compiled with FMA: a call into libm costs a term ~50 instructions (the call,
/// glibc's errno wrapper, the registers spilled around it), a pair of terms costs ~45 here.
#[inline(always)]
fn gauss_ported(pairs: &[GaussPair], ops: &[GaussOp], reg: &mut [f64; REGS]) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `ported_exp` is set only where the CPU has FMA (`libm::exp_matches_host`).
    unsafe {
        gauss_pairs_fma(pairs, ops, reg);
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = pairs;
        for op in ops {
            let d = reg[usize::from(op.var)] - op.m;
            reg[usize::from(op.dst)] = op.height * libm::exp(-(d * d) / op.den);
        }
    }
}

/// `Kern::Gaussian`'s operations lane by lane, on [`libm::exp::exp_in_range_x2`]. Without a
/// call in the loop (which would cost the loop its registers): an argument outside the port's
/// range (x beyond 32 standard deviations, NaN) has the whole list redone on libm.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn gauss_pairs_fma(pairs: &[GaussPair], ops: &[GaussOp], reg: &mut [f64; REGS]) {
    use std::arch::x86_64::*;
    let mut out_of_range = _mm_setzero_pd();
    for p in pairs {
        let [v0, v1] = p.var.map(usize::from);
        let x = _mm_set_pd(reg[v1], reg[v0]);
        let d = _mm_sub_pd(x, _mm_set_pd(p.m[1], p.m[0]));
        let neg_d2 = _mm_xor_pd(_mm_mul_pd(d, d), _mm_set1_pd(-0.0));
        let a = _mm_div_pd(neg_d2, _mm_set_pd(p.den[1], p.den[0]));
        let (e, out) = libm::exp::exp_in_range_x2(a);
        out_of_range = _mm_or_pd(out_of_range, out);
        let mu = _mm_mul_pd(_mm_set_pd(p.height[1], p.height[0]), e);
        let [d0, d1] = p.dst.map(usize::from);
        reg[d0] = _mm_cvtsd_f64(mu);
        reg[d1] = _mm_cvtsd_f64(_mm_unpackhi_pd(mu, mu));
    }
    if _mm_movemask_pd(out_of_range) != 0 {
        gauss_libm(ops, reg);
    }
}

/// Four Bell terms, for [`bell_quads_fma`]: the lanes of one packed computation.
#[derive(Debug, Clone, Copy)]
struct BellQuad {
    var: [R; 4],
    dst: [R; 4],
    height: [f64; 4],
    c: [f64; 4],
    w: [f64; 4],
    p: [f64; 4],
}

impl BellQuad {
    fn new(t: [BellOp; 4]) -> Self {
        BellQuad {
            var: t.map(|op| op.var),
            dst: t.map(|op| op.dst),
            height: t.map(|op| op.height),
            c: t.map(|op| op.c),
            w: t.map(|op| op.w),
            p: t.map(|op| op.p),
        }
    }
}

/// The Bell terms on the port of glibc's `pow` (where `ported_pow` is set), four at a time
/// in a loop compiled with AVX2 and FMA: a call into libm costs a term ~130 instructions, four
/// terms cost ~150 here, and one chain of dependent operations instead of four (two pairs
/// took 25 % longer in wall time).
#[inline(always)]
fn bell_ported(quads: &[BellQuad], ops: &[BellOp], reg: &mut [f64; REGS]) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `ported_pow` is set only where the CPU has AVX2 and FMA
    // (`libm::pow_matches_host`).
    unsafe {
        bell_quads_fma(quads, ops, reg);
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = quads;
        bell_libm(ops, reg);
    }
}

/// `Kern::Bell`'s operations lane by lane, on [`libm::pow::pow_in_common_range_x4`]. Without a
/// call in the loop (which would cost the loop its registers): an argument outside the port's
/// range (x subnormal, NaN, …) has the whole list redone on libm.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn bell_quads_fma(quads: &[BellQuad], ops: &[BellOp], reg: &mut [f64; REGS]) {
    use std::arch::x86_64::*;
    let mut out_of_range = _mm256_setzero_pd();
    let lanes = |v: [f64; 4]| _mm256_set_pd(v[3], v[2], v[1], v[0]);
    for q in quads {
        let x = lanes(q.var.map(|v| reg[usize::from(v)]));
        let t = _mm256_div_pd(_mm256_sub_pd(x, lanes(q.c)), lanes(q.w));
        let u = _mm256_andnot_pd(_mm256_set1_pd(-0.0), t);
        let (pow, out) = libm::pow::pow_in_common_range_x4(u, lanes(q.p));
        out_of_range = _mm256_or_pd(out_of_range, out);
        let one = _mm256_set1_pd(1.0);
        let mu = _mm256_mul_pd(lanes(q.height), _mm256_div_pd(one, _mm256_add_pd(one, pow)));
        let [d0, d1, d2, d3] = q.dst.map(usize::from);
        let (low, high) = (_mm256_castpd256_pd128(mu), _mm256_extractf128_pd::<1>(mu));
        reg[d0] = _mm_cvtsd_f64(low);
        reg[d1] = _mm_cvtsd_f64(_mm_unpackhi_pd(low, low));
        reg[d2] = _mm_cvtsd_f64(high);
        reg[d3] = _mm_cvtsd_f64(_mm_unpackhi_pd(high, high));
    }
    if _mm256_movemask_pd(out_of_range) != 0 {
        bell_libm(ops, reg);
    }
}

/// The Bell terms on libm's `pow`.
#[inline(never)]
fn bell_libm(ops: &[BellOp], reg: &mut [f64; REGS]) {
    for op in ops {
        let x = reg[usize::from(op.var)];
        reg[usize::from(op.dst)] = op.height * (1.0 / (1.0 + ((x - op.c) / op.w).abs().powf(op.p)));
    }
}

/// The Gaussian terms on libm's `exp`.
#[cold]
#[inline(never)]
fn gauss_libm(ops: &[GaussOp], reg: &mut [f64; REGS]) {
    for op in ops {
        let d = reg[usize::from(op.var)] - op.m;
        reg[usize::from(op.dst)] = op.height * (-(d * d) / op.den).exp();
    }
}

impl Engine {
    /// Evaluates one row on the [`Fast`] plan (the caller checked the slice lengths). Inlined
    /// into `Engine::run`: the call is a measurable part of a small block's evaluation.
    ///
    /// A row with a weight that is not finite (a NaN input, `seldom` of a degree above 1) is
    /// handed to the general path, which sets such an activation to 0 (1 for +∞) as
    /// pyfuzzylite does (`activation_degree`). An output settled before the hand-over is
    /// settled again from the same sums, which gives the same value (`settle` of a value it
    /// already settled changes nothing).
    #[inline(always)]
    pub(super) fn run_fast(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        match &self.fast {
            Some(f) if f.iec => self.run_plan::<true>(inputs, outputs),
            _ => self.run_plan::<false>(inputs, outputs),
        }
    }

    /// [`Engine::run_fast`] under the `iec` profile (`IEC`) or the `fuzzylite` one.
    ///
    /// `iec` differs in four places: the inputs are clamped to their `RANGE` (a NaN input is
    /// handed to the general path, which reads its terms as 0); a NaN μ is 0
    /// (`Fast::nan_to_zero`); the weighted sum is `ws` itself; and an output settles to its
    /// `DEFAULT` (or, for `NC`, its previous value, which its register holds) when its value
    /// is NaN or no rule fired. Some activation ≠ 0 is what "fired" means on the general path:
    /// a sum of weights ≠ 0 says so (each weight is 0 when its activations are); a sum of 0
    /// asks [`iec_fired`], which reads the rules' degrees as the general path does.
    #[inline(always)]
    fn run_plan<const IEC: bool>(&mut self, inputs: &[f64], outputs: &mut [f64]) {
        let Some(f) = self.fast.as_mut() else {
            return;
        };
        let reg = &mut *f.reg;
        // Every input within ±INPUT_BOUND (read by linear terms), in the same pass (branch-free:
        // cheaper than a second loop, and than testing whether a block reads it). A sum of
        // |x| is at least every |x| (NaN fails the test): a large sum of bounded inputs only
        // takes the general sums, which give the same result.
        let mut size = 0.0;
        if IEC && f.clamps {
            for ((&vi, &x), &(lo, hi)) in f.inputs.iter().zip(inputs).zip(&f.clamp) {
                let x = clamp(x, lo, hi);
                reg[usize::from(vi)] = x;
                size += x.abs();
            }
        } else {
            for (&vi, &x) in f.inputs.iter().zip(inputs) {
                reg[usize::from(vi)] = x;
                size += x.abs();
            }
        }
        let bounded = size <= INPUT_BOUND;
        if IEC && size.is_nan() {
            self.redo_on_general(outputs);
            return;
        }
        if f.pieces {
            for op in &f.tri {
                reg[usize::from(op.dst)] = op.height * triangle(op, reg[usize::from(op.var)]);
            }
            for op in &f.trap {
                reg[usize::from(op.dst)] = op.height * trapezoid(op, reg[usize::from(op.var)]);
            }
            for op in &f.pts {
                reg[usize::from(op.dst)] = op.height * points(op, reg[usize::from(op.var)]);
            }
        }
        if f.some_curves {
            for p in &mut f.partitions {
                p.fuzzify(reg);
            }
            for op in &f.curves {
                reg[usize::from(op.dst)] = op.height * op.c.s(op.sign * reg[usize::from(op.var)]);
            }
            for op in &f.pi_curves {
                reg[usize::from(op.dst)] = op.height * op.s.pi(op.z, reg[usize::from(op.var)]);
            }
        }
        if f.kernels {
            if f.ported_exp {
                gauss_ported(&f.gauss_pairs, &f.gauss, reg);
            } else {
                for op in &f.gauss {
                    let d = reg[usize::from(op.var)] - op.m;
                    reg[usize::from(op.dst)] = op.height * (-(d * d) / op.den).exp();
                }
            }
            if f.ported_pow {
                bell_ported(&f.bell_quads, &f.bell, reg);
            } else {
                bell_libm(&f.bell, reg);
            }
            for op in &f.mu {
                reg[usize::from(op.dst)] = op.height * op.kern.eval(reg[usize::from(op.var)]);
            }
        }
        // Rarer lists behind one test each, so that a block that has none (a one-input
        // Takagi-Sugeno block whose terms are all fused into their rules) skips them at once.
        if f.rare_terms {
            let (terms, sem, n_vars) = (&self.terms[..], self.sem, self.values.len());
            fuzzify_generic(&f.mu_generic, reg, terms, sem, n_vars);
            if IEC {
                for &r in &f.nan_to_zero {
                    let m = &mut reg[usize::from(r)];
                    if m.is_nan() {
                        *m = 0.0;
                    }
                }
            }
            for op in &f.hedged {
                reg[usize::from(op.dst)] = norms::hedge(op.hedge, reg[usize::from(op.src)]);
            }
        }
        if f.rules {
            for &(a, dst) in &f.input_rules {
                reg[usize::from(dst)] = reg[usize::from(a)];
            }
            // `iec`: no NaN operand (`RuleLists::push_two`), so `nmin` / `nmax` are their last
            // test (`minsd` / `maxsd`).
            for &Pair { a, b, dst } in &f.and_min {
                let (a, b) = (reg[usize::from(a)], reg[usize::from(b)]);
                reg[usize::from(dst)] = match IEC {
                    true if a < b => a,
                    true => b,
                    false => norms::nmin(a, b),
                };
            }
            for &Pair { a, b, dst } in &f.and_prod {
                reg[usize::from(dst)] = reg[usize::from(a)] * reg[usize::from(b)];
            }
            for &Pair { a, b, dst } in &f.or_max {
                let (a, b) = (reg[usize::from(a)], reg[usize::from(b)]);
                reg[usize::from(dst)] = match IEC {
                    true if a > b => a,
                    true => b,
                    false => norms::nmax(a, b),
                };
            }
            for r in &f.pair_rules {
                reg[usize::from(r.dst)] = rule_degree(r, &f.chains, reg);
            }
            for (r, k, src) in &f.shared_simple {
                // Its degree: μ for a rule on one term, else from the lists above.
                let d = reg[usize::from(*src)];
                reg[usize::from(r.op.dst)] = d;
                let skip = d == 0.0 && r.skip_zero;
                let dst = usize::from(k.dst);
                // `Engine::fire`: `WITH w` makes the activation `w · d` (no hedges here).
                let a = if r.plain { d } else { r.weight * d };
                conclude(&mut reg[dst], &mut f.cold.seen[dst], k, skip, a);
            }
        }
        if f.cold_rules {
            cold_rules(f, &self.rules, &mut self.ts);
        }
        // Unbounded inputs (rare) take the general sums, which test every zero weight.
        if !(f.all_hot && bounded) {
            let ported_log = f.cold.ported_log;
            let done = !size.is_nan() && self.fast_outputs_any::<IEC>(outputs, bounded, ported_log);
            if !done {
                self.redo_on_general(outputs);
            }
            return;
        }
        let reg = &mut *f.reg;
        let mut handed_back = false;
        for (o, y_out) in f.hot_outs.iter().zip(outputs.iter_mut()) {
            // `Engine::weighted`'s sums, in its order, with its operations. It skips zero
            // weights; adding them changes nothing, as `w·z = ±0` for a finite `z` and neither
            // sum is ever −0.
            let mut ws = o.ws0;
            let mut w_total = 0.0;
            match &o.terms {
                // Without the per-term flag when every term skips a zero weight.
                HotTerms::Linear(zl) if o.all_skip => {
                    linear_sums::<true>(zl, reg, &mut ws, &mut w_total)
                }
                HotTerms::Linear(zl) => linear_sums::<false>(zl, reg, &mut ws, &mut w_total),
                HotTerms::Const(zc) => {
                    for &(s, z) in zc.iter() {
                        let wt = reg[usize::from(s)];
                        ws += wt * z;
                        w_total += wt;
                    }
                }
            }
            let raw = match (IEC, o.sum) {
                (true, true) => ws,
                (false, true) => (ws / w_total) * w_total,
                (_, false) => ws / w_total,
            };
            // No `settle`: without LOCK the previous value is read only by `iec`'s `NC`, and
            // the output's register holds it.
            let y = if raw.is_nan() {
                if !o.weights_finite(reg) {
                    handed_back = true;
                    break;
                }
                if IEC && o.on_nan.is_nan() {
                    reg[usize::from(o.var)]
                } else {
                    o.on_nan
                }
            } else if IEC
                && w_total == 0.0
                && !iec_fired(&self.rules, &reg[f.deg..f.deg + f.n_rules], o.out)
            {
                if o.on_nan.is_nan() {
                    reg[usize::from(o.var)]
                } else {
                    o.on_nan
                }
            } else {
                raw
            };
            reg[usize::from(o.var)] = y;
            *y_out = y;
        }
        if handed_back {
            self.redo_on_general(outputs);
        }
    }

    /// The cold outputs, on the ported `log` where it is used; false when a row is handed back.
    #[inline(always)]
    fn fast_outputs_any<const IEC: bool>(
        &mut self,
        outputs: &mut [f64],
        bounded: bool,
        ported_log: bool,
    ) -> bool {
        if IEC {
            return self.fast_outputs_iec(outputs, bounded);
        }
        #[cfg(target_arch = "x86_64")]
        if ported_log {
            // SAFETY: `ported_log` is set only where the CPU has FMA
            // (`libm::log_matches_host`).
            return unsafe { self.fast_outputs_fma(outputs, bounded) };
        }
        let _ = ported_log;
        self.fast_outputs_cold(outputs, bounded)
    }

    /// [`Engine::fast_outputs_cold`] under the `iec` profile (`log` from libm).
    #[cold]
    #[inline(never)]
    fn fast_outputs_iec(&mut self, outputs: &mut [f64], bounded: bool) -> bool {
        self.fast_outputs::<false, true>(outputs, bounded)
    }

    /// Every output, in order, when some has Tsukamoto or other terms, or a LOCK, or an input
    /// may be beyond ±[`INPUT_BOUND`] (`bounded` false).
    #[cold]
    #[inline(never)]
    fn fast_outputs_cold(&mut self, outputs: &mut [f64], bounded: bool) -> bool {
        self.fast_outputs::<false, false>(outputs, bounded)
    }

    /// [`Engine::fast_outputs`] with the Tsukamoto inversions of Sigmoid terms on the port of
    /// glibc's `log`, compiled with FMA (where `Cold::ported_log` is set; inlined, it saves ~9
    /// of glibc's ~50 instructions per call).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    #[cold]
    #[inline(never)]
    fn fast_outputs_fma(&mut self, outputs: &mut [f64], bounded: bool) -> bool {
        self.fast_outputs::<true, false>(outputs, bounded)
    }

    /// The body of [`Engine::fast_outputs_cold`] and [`Engine::fast_outputs_fma`].
    #[inline(always)]
    fn fast_outputs<const PORTED_LOG: bool, const IEC: bool>(
        &mut self,
        outputs: &mut [f64],
        bounded: bool,
    ) -> bool {
        let Some(f) = self.fast.as_mut() else {
            return false;
        };
        let (c, reg) = (&f.cold, &mut *f.reg);
        let (sem, n_vars) = (self.sem, self.values.len());
        for fo in &c.outs {
            // `Engine::weighted`'s sums, in its order, with its operations.
            let mut ws = if fo.z_start == fo.z_end {
                f64::NAN
            } else {
                0.0
            };
            let mut w_total = 0.0;
            if let Some((a, b)) = fo.tsu {
                (ws, w_total) = tsukamoto_sums::<PORTED_LOG>(&c.zt[a..b], reg, ws, w_total);
            } else {
                for (k, &(s, t, zk)) in c.z[fo.z_start..fo.z_end].iter().enumerate() {
                    let wt = reg[usize::from(s)];
                    let z = match zk {
                        // `z_other`'s `height · membership(…)` of a `Function` term, compiled.
                        Z::Other => Some(match c.funcs.get(fo.z_start + k) {
                            Some(Some((height, prog))) => height * prog.eval(reg, wt),
                            _ => z_other(&self.terms[t], wt, &reg[..n_vars], sem),
                        }),
                        _ => known_z(zk, wt, &self.lin, reg, bounded),
                    };
                    if let Some(z) = z {
                        ws += wt * z;
                        w_total += wt;
                    }
                }
            }
            let raw = match (IEC, fo.sum) {
                (true, true) => ws,
                (false, true) => (ws / w_total) * w_total,
                (_, false) => ws / w_total,
            };
            if raw.is_nan() && !fo.weights_finite(c, reg) {
                return false;
            }
            let o = &mut self.outs[fo.out];
            let y = if IEC {
                // The previous value is the output's register (the hot loop keeps no other).
                o.prev = reg[usize::from(fo.var)];
                let fired = w_total != 0.0
                    || iec_fired(&self.rules, &reg[f.deg..f.deg + f.n_rules], fo.out);
                settle(sem, o, raw, fired)
            } else if fo.simple {
                match fo.on_nan {
                    Some(d) if raw.is_nan() => d,
                    _ => raw,
                }
            } else {
                settle(sem, o, raw, false)
            };
            reg[usize::from(fo.var)] = y;
            outputs[fo.out] = y;
        }
        true
    }
}

/// Whether some activation of output `out` is ≠ 0 (`Out::fired`, read by the `iec` profile's
/// [`settle`]), from every rule's degree as [`Engine::fire`] computes the activations: `w · d`
/// with the conclusion's hedges, nothing for a rule skipped at degree 0.
#[cold]
#[inline(never)]
fn iec_fired(rules: &[super::RuleC], degrees: &[f64], out: usize) -> bool {
    rules.iter().zip(degrees).any(|(r, &d)| {
        !(d == 0.0 && r.skip_zero)
            && r.consequents
                .iter()
                .any(|(c, _)| c.out == out && hedges(&c.hedges, c.weight * d) != 0.0)
    })
}

/// `z_other`'s `tsukamoto` over an output's [`Tsu`] terms, compiled, from the sums so far:
/// every term is added, whatever its weight.
#[inline(always)]
fn tsukamoto_sums<const PORTED_LOG: bool>(
    terms: &[(R, Tsu)],
    reg: &[f64; REGS],
    mut ws: f64,
    mut w_total: f64,
) -> (f64, f64) {
    // By reference: copying each 64-byte term out of the slice cost 8 instructions a term.
    for (s, k) in terms {
        let wt = reg[usize::from(*s)];
        ws += wt * k.eval::<PORTED_LOG>(wt);
        w_total += wt;
    }
    (ws, w_total)
}

/// The weighted sums over the terms of a [`HotOut`] with linear terms (the inputs bounded):
/// a zero weight is skipped when the term says so, or when `ALL_SKIP` says every term does.
#[inline(always)]
fn linear_sums<const ALL_SKIP: bool>(
    zl: &[LinZ],
    reg: &[f64; REGS],
    ws: &mut f64,
    w_total: &mut f64,
) {
    for t in zl {
        let wt = reg[usize::from(t.w)];
        if wt == 0.0 && (ALL_SKIP || t.skip_zero) {
            continue;
        }
        let pair = |acc: f64, &[(c0, x0), (c1, x1)]: &[(f64, R); 2]| {
            (acc + c0 * reg[usize::from(x0)]) + c1 * reg[usize::from(x1)]
        };
        let acc = t.rest.iter().fold(pair(0.0, &t.first), pair);
        *ws += wt * (t.height * (acc + t.constant));
        *w_total += wt;
    }
}

/// What a constant or linear term of weight `wt` adds to the weighted sums (`None`: nothing,
/// as the general path skips it): zero weights of constants are added, which changes nothing
/// (`w·z = ±0` for a finite `z`, and neither sum is ever −0); a linear term is skipped at
/// weight 0 only while it is provably finite. [`Z::Other`] is the caller's.
#[inline(always)]
fn known_z(zk: Z, wt: f64, lin: &[f64], reg: &[f64], bounded: bool) -> Option<f64> {
    match zk {
        Z::Const(z) => Some(z),
        Z::Linear {
            start,
            len,
            constant,
            height,
            bounded: finite,
        } => (wt != 0.0 || !(finite && bounded))
            .then(|| height * (linear_sum(&lin[start..start + len], reg) + constant)),
        Z::Other => None,
    }
}

/// `Σ cᵢ·xᵢ` over the first inputs' registers, `shapes::linear`'s sum in its order.
#[inline(always)]
fn linear_sum(coefficients: &[f64], reg: &[f64]) -> f64 {
    let mut acc = 0.0;
    for (c, x) in coefficients.iter().zip(reg) {
        acc += c * x;
    }
    acc
}

/// [`Kern::Triangle`] with finite feet (NaN fails every comparison and ends in NaN).
#[inline(always)]
fn triangle(op: &TriOp, x: f64) -> f64 {
    if x < op.a || x > op.c {
        0.0
    } else if x == op.b {
        1.0
    } else if x < op.b {
        (x - op.a) / op.ba
    } else {
        (op.c - x) / op.cb
    }
}

/// The output terms read no variable (constants): a linear or other term may read an input.
fn c_z_known(z: &[(R, usize, Z)]) -> bool {
    z.iter().all(|&(.., zk)| matches!(zk, Z::Const(_)))
}

/// Clamping input register `var` to `lo..hi` changes no μ of its terms (so `iec` may skip it
/// when nothing else reads the register: no generic membership, only constant outputs): every
/// term of the variable is a triangle, trapezoid or points op that is constant below its first
/// breakpoint and above its last, with `lo` at or below the first and `hi` at or above the
/// last, and μ(lo), μ(hi) bit for bit μ(−∞), μ(+∞). Then for `x < lo`, μ(x) = μ(−∞) = μ(lo),
/// and likewise above `hi`; NaN is not clamped anyway.
fn clamp_changes_nothing(
    var: R,
    lo: f64,
    hi: f64,
    fuzz: &[super::Fz],
    tri: &[TriOp],
    trap: &[TrapOp],
    pts: &[PtsOp],
) -> bool {
    let (ninf, inf) = (f64::NEG_INFINITY, f64::INFINITY);
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
    let n_ops = tri.iter().filter(|o| o.var == var).count()
        + trap.iter().filter(|o| o.var == var).count()
        + pts.iter().filter(|o| o.var == var).count();
    let n_terms = fuzz.iter().filter(|f| usize::from(var) == f.var).count();
    n_ops == n_terms
        && tri.iter().filter(|o| o.var == var).all(|o| {
            let mu = |x| o.height * triangle(o, x);
            lo <= o.a && hi >= o.c && same(mu(lo), mu(ninf)) && same(mu(hi), mu(inf))
        })
        && trap.iter().filter(|o| o.var == var).all(|o| {
            let mu = |x| o.height * trapezoid(o, x);
            lo <= o.a && hi >= o.d && same(mu(lo), mu(ninf)) && same(mu(hi), mu(inf))
        })
        && pts.iter().filter(|o| o.var == var).all(|o| {
            let mu = |x| o.height * points(o, x);
            lo <= o.x[0] && hi >= o.x[PTS - 1] && same(mu(lo), mu(ninf)) && same(mu(hi), mu(inf))
        })
}

/// `f64::clamp(x, lo, hi)` for `lo ≤ hi` (NaN stays NaN; `x` itself unless strictly beyond
/// a bound), without its test of the bounds: on x86-64 SSE2's `minsd` / `maxsd`, which return
/// their second operand when the first is not strictly smaller / greater (so a NaN `x`, and
/// an `x` equal to a bound, whatever the sign of a zero).
#[inline(always)]
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of x86-64.
        unsafe {
            let t = _mm_min_sd(_mm_set_sd(hi), _mm_set_sd(x));
            _mm_cvtsd_f64(_mm_max_sd(_mm_set_sd(lo), t))
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        if x < lo {
            lo
        } else if x > hi {
            hi
        } else {
            x
        }
    }
}

/// `shapes::points_membership` over a [`PtsOp`]'s points (NaN fails every comparison and ends
/// in NaN, as there).
#[inline(always)]
fn points(op: &PtsOp, x: f64) -> f64 {
    if x <= op.x[0] {
        return op.y[0];
    }
    if x > op.x[PTS - 1] {
        return op.y[PTS - 1];
    }
    for i in 1..PTS {
        if x <= op.x[i] {
            return op.y[i - 1] + op.dy[i] * ((x - op.x[i - 1]) / op.dx[i]);
        }
    }
    f64::NAN
}

/// [`Kern::Trapezoid`] with finite feet (NaN fails every comparison and ends in NaN).
#[inline(always)]
fn trapezoid(op: &TrapOp, x: f64) -> f64 {
    if x < op.a || x > op.d {
        0.0
    } else if op.b <= x && x <= op.c {
        1.0
    } else if x < op.b {
        (x - op.a) / op.ba
    } else if x > op.c {
        (op.d - x) / op.dc
    } else {
        f64::NAN
    }
}

/// Fuzzifies the input terms without a compiled kernel (out of line: `membership` is large).
#[inline(never)]
fn fuzzify_generic(
    ops: &[MuOp],
    reg: &mut [f64; REGS],
    terms: &[super::TermC],
    sem: Semantics,
    n_vars: usize,
) {
    for op in ops {
        let var = usize::from(op.var);
        let shape = &terms[op.term].shape;
        reg[usize::from(op.dst)] =
            op.height * membership(shape, reg[var], &reg[..n_vars], var, sem);
    }
}

/// How many outputs have compiled Tsukamoto terms, and whether every output is hot (for the
/// tests).
#[cfg(test)]
pub(super) fn tsukamoto_split(f: &Fast) -> (usize, bool) {
    (
        f.cold.outs.iter().filter(|o| o.tsu.is_some()).count(),
        f.all_hot,
    )
}

/// How many rules the plan evaluates directly and how many as shared (for the tests).
#[cfg(test)]
pub(super) fn rule_split(f: &Fast) -> (usize, usize) {
    (
        f.input_rules.len()
            + f.fused
            + f.and_min.len()
            + f.and_prod.len()
            + f.or_max.len()
            + f.pair_rules.len()
            + f.cold.tree_rules.len()
            - f.cold
                .shared
                .iter()
                .filter(|r| r.op.degree == Degree::Tree)
                .count()
            - f.shared_simple.len(),
        f.cold.shared.len() + f.shared_simple.len(),
    )
}
