//! The table-driven controller: the data a generated controller consists of ([`Model`]) and
//! the one function that evaluates it ([`step`]).
//!
//! The tables are built by `fuzzyc::back::fixed` at build time; this module only reads them.
//! Cost per step is bounded by the table sizes, never by the input values: every loop runs a
//! number of times fixed by the tables (the interval search has a fixed number of halvings).
//!
//! Index conventions: terms are numbered by their index in the IR's term arena (`u8`, at most
//! 255 terms; [`NONE`] marks an empty slot); crisp values are raw bits widened to `i64`.

use crate::ops::{self, Mu, ONE, snorm, tnorm};

/// Marks an empty slot in `u8` index tables.
pub const NONE: u8 = u8::MAX;

/// Fixed-point position scale of defuzzified results: a result is
/// `min + span · q / 2^Q_BITS` with `0 ≤ q ≤ 2^Q_BITS`.
pub const Q_BITS: u32 = 20;

/// Largest number of samples of an integral defuzzifier (keeps `u64` accumulators exact).
pub const MAX_SAMPLES: u16 = 4096;

/// Defuzzification method codes ([`Output::method`]).
pub mod method {
    /// Centre of gravity over the samples.
    pub const COG: u8 = 0;
    /// Centre of area (median sample).
    pub const COA: u8 = 1;
    /// Left-most maximum.
    pub const LM: u8 = 2;
    /// Right-most maximum.
    pub const RM: u8 = 3;
    /// Mean of maximum.
    pub const MM: u8 = 4;
    /// Centre of gravity of singletons.
    pub const COGS: u8 = 5;
    /// The MATLAB toolbox's (fis.c) centroid: `Σ x·μ / Σ μ` over the samples
    /// `x_i = min + span · i/(n − 1)`, i = 0 … n − 1, both ends included. Every `TB_*` method
    /// samples that grid (the others sample midpoints `min + span · (i + ½)/n`).
    pub const TB_COG: u8 = 6;
    /// Octave's fuzzy-logic-toolkit centroid: the trapezoid rule over the same grid (half
    /// weight at both ends).
    pub const TB_TRAPZ: u8 = 7;
    /// fis.c's bisector: the first sample where the running sum reaches half the total.
    pub const TB_BISECTOR: u8 = 8;
    /// Mean of the samples at the maximum (for an all-zero aggregate see [`TB_ZERO_MAX`]).
    pub const TB_MOM: u8 = 9;
    /// fis.c's smallest of maximum: the maximising sample smallest in magnitude (the first
    /// such).
    pub const TB_SOM: u8 = 10;
    /// fis.c's largest of maximum: the maximising sample largest in magnitude (the first
    /// such).
    pub const TB_LOM: u8 = 11;
    /// The toolkit's smallest of maximum: the leftmost maximising sample.
    pub const TB_LEFT: u8 = 12;
    /// The toolkit's largest of maximum: the rightmost maximising sample.
    pub const TB_RIGHT: u8 = 13;
    /// Weighted sum of singletons (`wtsum`): `Σ w·z`, no division (the builder proves the sum
    /// fits the output's fixed type).
    pub const WTSUM: u8 = 14;
    /// Weighted average of Sugeno `linear` (and constant) terms, `z = Σ c_j·x_j + k` of the
    /// raw inputs ([`Output::lin_coef`], [`Output::lin_const`]), saturated into
    /// [`Output::sat_min`]`..=`[`Output::sat_max`].
    pub const LIN_WTAVER: u8 = 15;
    /// Weighted sum of Sugeno `linear` terms, saturated likewise.
    pub const LIN_WTSUM: u8 = 16;
    /// Flag added to `TB_MOM`, `TB_SOM`, `TB_LOM`, `TB_LEFT`, `TB_RIGHT`: an all-zero
    /// aggregate has every sample at its maximum 0 even when no term fired (the toolkit's
    /// `defuzz`); without it an all-zero aggregate is "nothing fired" unless some term of the
    /// output has a non-zero degree (fis.c: then every sample is at the maximum).
    pub const TB_ZERO_MAX: u8 = 0x80;
}

/// Rule-program opcodes ([`Block::program`]); each is followed by its operand byte, if any.
pub mod op {
    /// `LOAD t`: push the degree of term `t`.
    pub const LOAD: u8 = 0;
    /// `HEDGE h`: apply hedge `h` (see [`crate::ops::hedge`]) to the top.
    pub const HEDGE: u8 = 1;
    /// `AND`: pop two, push their t-norm.
    pub const AND: u8 = 2;
    /// `OR`: pop two, push their s-norm.
    pub const OR: u8 = 3;
    /// `FIRE c`: conclude consequent `c` with the degree on top (the top stays).
    pub const FIRE: u8 = 4;
    /// `POP`: drop the top (end of a rule).
    pub const POP: u8 = 5;
}

/// Depth of the rule-program stack (the builder rejects deeper antecedents).
pub const STACK: usize = 16;

/// Fuzzification table of one input: its terms as one piecewise-linear partition.
///
/// The sorted `breaks` cut the axis into `breaks.len() + 1` intervals. In each interval every
/// term is linear; the (at most `width`) terms that are non-zero there are listed in its slots,
/// each as `mu + slope · (x − anchor) / 2^shift`.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// Interval boundaries (raw bits), ascending, distinct.
    pub breaks: &'a [i64],
    /// Per interval: the x at which the slots' `mu` hold.
    pub anchors: &'a [i64],
    /// Slots per interval.
    pub width: u8,
    /// Right shift of the slopes.
    pub shift: u8,
    /// Per slot: the term (arena index) or [`NONE`].
    pub slot_term: &'a [u8],
    /// Per slot: the term's position among its variable's terms (for rule tables).
    pub slot_local: &'a [u8],
    /// Per slot: μ at the interval's anchor.
    pub slot_mu: &'a [Mu],
    /// Per slot: dμ/dx scaled by `2^shift`.
    pub slot_slope: &'a [i64],
    /// `false` when the builder proved that every slot stays inside `0..=ONE` on its
    /// interval (then the clamp is skipped); `true` clamps.
    pub clamp: bool,
}

/// A dense two-input rule table (`RULETABLE`, or rules of that form): only the cells of the
/// non-zero terms of both inputs are visited.
#[derive(Debug, Clone, Copy)]
pub struct Table<'a> {
    /// Input index of the rows.
    pub row: u8,
    /// Input index of the columns.
    pub col: u8,
    /// Number of columns (terms of the column input).
    pub cols: u8,
    /// `rows × cols` cells: the consequent index, or [`NONE`] (the output term's index
    /// instead when `direct`).
    pub cells: &'a [u8],
    /// Every consequent of the table concludes with weight 1, so the cells hold the output
    /// terms themselves and a firing is one `max` (or add) into the accumulator.
    pub direct: bool,
    /// With `direct`: the output accumulates by (bounded) sum, not `MAX`.
    pub sum: bool,
}

/// One rule block.
#[derive(Debug, Clone, Copy)]
pub struct Block<'a> {
    /// `AND` ([`crate::ops::tnorm`]).
    pub and: u8,
    /// `OR` ([`crate::ops::snorm`]).
    pub or: u8,
    /// Rules evaluated through tables (first).
    pub tables: &'a [Table<'a>],
    /// The other rules, as a postfix program (see [`op`]).
    pub program: &'a [u8],
}

/// Defuzzification of one output.
///
/// For the integral methods each term is stored as its μ at the samples of its support
/// (`mu[offsets[k]..offsets[k + 1]]`, starting at sample `starts[k]`): a step visits only the
/// supports of the terms that fired, so its cost is bounded by the tables, not the inputs.
#[derive(Debug, Clone, Copy)]
pub struct Output<'a> {
    /// [`method`] code.
    pub method: u8,
    /// `ACT` ([`crate::ops::tnorm`]: `MIN` or `PROD`).
    pub act: u8,
    /// `ACCU`: [`crate::ops::snorm::MAX`], `BSUM` (also used for `NSUM`), `ASUM` (sample by
    /// sample across terms) or `SUM` (unbounded: the samples are not clamped to 1).
    pub accu: u8,
    /// Raw bits of `RANGE` min.
    pub min: i64,
    /// Raw `max − min`.
    pub span: u64,
    /// Samples of an integral method.
    pub samples: u16,
    /// The output's terms (arena indices).
    pub terms: &'a [u8],
    /// Per term: its first sample.
    pub starts: &'a [u16],
    /// Per term, and one past the last: where its samples begin in `mu`.
    pub offsets: &'a [u16],
    /// μ of every term at the samples of its support.
    pub mu: &'a [Mu],
    /// `COGS`: the singleton terms.
    pub cogs_term: &'a [u8],
    /// `COGS`, `WTSUM`: their positions `(x − min)/span` in Q20. `TB_SOM`, `TB_LOM`: per
    /// sample, the rank of `|x_i|` among the samples' magnitudes (equal magnitudes, equal rank).
    pub cogs_pos: &'a [u32],
    /// `LIN_*`: per term of `cogs_term`, one coefficient per input in Q32 (`c · 2^32`): the
    /// term's value in raw output units is `Σ_j c_j · x_j / 2^32 + k` for raw inputs `x_j`.
    pub lin_coef: &'a [i64],
    /// `LIN_*`: per term of `cogs_term`, the constant `k` in raw output units × 2^16.
    pub lin_const: &'a [i64],
    /// `LIN_*`: smallest raw result (the fixed type's minimum).
    pub sat_min: i64,
    /// `LIN_*`: largest raw result (the fixed type's maximum).
    pub sat_max: i64,
    /// Raw `DEFAULT` value (used unless `hold`).
    pub default: i64,
    /// `DEFAULT := NC` (or missing): keep the previous value when nothing fired.
    pub hold: bool,
}

/// Everything a controller is.
#[derive(Debug, Clone, Copy)]
pub struct Model<'a> {
    /// Inputs in declaration order.
    pub inputs: &'a [Input<'a>],
    /// Rule blocks in evaluation order.
    pub blocks: &'a [Block<'a>],
    /// Outputs in declaration order.
    pub outputs: &'a [Output<'a>],
    /// Per consequent: its term.
    pub cons_term: &'a [u8],
    /// Per consequent: its `WITH` weight.
    pub cons_weight: &'a [Mu],
    /// Per consequent: `true` when its output accumulates by (bounded) sum, not `MAX`.
    pub cons_sum: &'a [bool],
    /// Some rule reads the degree of an output term, so a firing also updates `deg`.
    pub reads_outputs: bool,
}

/// Working memory of one step, sized by the generated code (`deg`/`acc`: one per term,
/// `cur`: one per input). Contents on entry do not matter, except that
/// `agg_zeroed` may be `true` only for an all-zero `agg`.
#[derive(Debug)]
pub struct Scratch<'s> {
    /// Degree of every term: fuzzified inputs, aggregated output activations.
    pub deg: &'s mut [Mu],
    /// Unclamped activation accumulators of output terms.
    pub acc: &'s mut [u32],
    /// Interval of each input.
    pub cur: &'s mut [u16],
    /// Aggregated μ of the samples of one output (at least the largest `samples`).
    pub agg: &'s mut [Mu],
    /// `agg` is all zeros on entry (the generated code's fresh array), so the first integral
    /// output need not clear it again (at 1024 samples that is a 4 KiB `memset`).
    pub agg_zeroed: bool,
}

#[inline(always)]
fn at<T: Copy + Default>(s: &[T], i: usize) -> T {
    s.get(i).copied().unwrap_or_default()
}

/// Number of `breaks` that are `≤ x`. `partition_point` halves a fixed number of times for a
/// given length (a branch-free binary search), so the cost does not depend on `x`.
#[inline]
pub fn interval(breaks: &[i64], x: i64) -> usize {
    breaks.partition_point(|&b| b <= x)
}

/// μ of one slot at `dx = x − anchor`, unclamped. The builder guarantees `0 ≤ dx < next
/// break − anchor` wherever the slope is not 0, and `|slope| · (next − anchor) ≤ 2^56`, so the
/// wrapping operations cannot wrap.
#[inline(always)]
pub fn slot_value(mu: Mu, slope: i64, shift: u32, dx: i64) -> i64 {
    let round = (1i64 << shift) >> 1;
    let delta = dx.wrapping_mul(slope).wrapping_add(round) >> shift;
    i64::from(mu).wrapping_add(delta)
}

/// μ of one slot; `clamp: false` only where the builder proved the value in `0..=ONE`.
#[inline(always)]
fn slot_mu(mu: Mu, slope: i64, shift: u32, dx: i64, clamp: bool) -> Mu {
    let v = slot_value(mu, slope, shift, dx);
    if clamp {
        v.clamp(0, i64::from(ONE)) as Mu
    } else {
        v as Mu
    }
}

/// Fuzzifies every input into `deg` and records each input's interval in `cur`.
#[inline]
fn fuzzify(model: &Model<'_>, inputs: &[i64], scratch: &mut Scratch<'_>) {
    for (j, input) in model.inputs.iter().enumerate() {
        let x = at(inputs, j);
        let k = interval(input.breaks, x);
        if let Some(c) = scratch.cur.get_mut(j) {
            *c = k as u16;
        }
        let anchor = at(input.anchors, k);
        let width = usize::from(input.width);
        let slots = k * width..k * width + width;
        let (Some(terms), Some(mus), Some(slopes)) = (
            input.slot_term.get(slots.clone()),
            input.slot_mu.get(slots.clone()),
            input.slot_slope.get(slots),
        ) else {
            continue;
        };
        let shift = u32::from(input.shift).min(62);
        for ((&t, &mu), &slope) in terms.iter().zip(mus).zip(slopes) {
            if let Some(d) = scratch.deg.get_mut(usize::from(t)) {
                *d = slot_mu(mu, slope, shift, x.wrapping_sub(anchor), input.clamp);
            }
        }
    }
}

/// Concludes consequent `c` with degree `d`.
#[inline(always)]
fn fire(model: &Model<'_>, scratch: &mut Scratch<'_>, c: usize, d: Mu) {
    let t = usize::from(at(model.cons_term, c));
    let w = model.cons_weight.get(c).copied().unwrap_or(ONE);
    let d = if w == ONE { d } else { ops::mul(d, w) };
    accumulate(model, scratch, t, d, at(model.cons_sum, c));
}

/// Accumulates degree `d` (`≤ ONE`) into output term `t`. Under `MAX` the accumulator stays
/// `≤ ONE`; under a sum it is clamped where it is read.
#[inline(always)]
fn accumulate(model: &Model<'_>, scratch: &mut Scratch<'_>, t: usize, d: Mu, sum: bool) {
    if let Some(a) = scratch.acc.get_mut(t) {
        *a = if sum {
            a.saturating_add(d)
        } else {
            (*a).max(d)
        };
        if model.reads_outputs
            && let Some(g) = scratch.deg.get_mut(t)
        {
            *g = (*a).min(ONE);
        }
    }
}

/// Evaluates a rule table from the non-zero slots of its two inputs.
#[inline]
fn run_table(model: &Model<'_>, and: u8, table: &Table<'_>, scratch: &mut Scratch<'_>) {
    let (Some(ri), Some(ci)) = (
        model.inputs.get(usize::from(table.row)),
        model.inputs.get(usize::from(table.col)),
    ) else {
        return;
    };
    let rk = usize::from(at(scratch.cur, usize::from(table.row)));
    let ck = usize::from(at(scratch.cur, usize::from(table.col)));
    let (rw, cw) = (usize::from(ri.width), usize::from(ci.width));
    let (Some(r_terms), Some(r_local), Some(c_terms), Some(c_local)) = (
        ri.slot_term.get(rk * rw..rk * rw + rw),
        ri.slot_local.get(rk * rw..rk * rw + rw),
        ci.slot_term.get(ck * cw..ck * cw + cw),
        ci.slot_local.get(ck * cw..ck * cw + cw),
    ) else {
        return;
    };
    let cols = usize::from(table.cols);
    // Empty slots have local index NONE, which selects no row and no cell.
    for (&rt, &rl) in r_terms.iter().zip(r_local) {
        let rmu = at(scratch.deg, usize::from(rt));
        let Some(row) = table
            .cells
            .get(usize::from(rl) * cols..usize::from(rl) * cols + cols)
        else {
            continue;
        };
        for (&ct, &cl) in c_terms.iter().zip(c_local) {
            let cell = row.get(usize::from(cl)).copied().unwrap_or(NONE);
            if cell != NONE {
                let d = ops::and(and, rmu, at(scratch.deg, usize::from(ct)));
                if table.direct {
                    accumulate(model, scratch, usize::from(cell), d, table.sum);
                } else {
                    fire(model, scratch, usize::from(cell), d);
                }
            }
        }
    }
}

/// Runs a block's rule program.
#[inline]
fn run_program(model: &Model<'_>, block: &Block<'_>, scratch: &mut Scratch<'_>) {
    let mut stack: [Mu; STACK] = [0; STACK];
    let mut sp = 0usize;
    let mut pc = 0usize;
    let program = block.program;
    while let Some(&code) = program.get(pc) {
        let arg = at(program, pc + 1);
        pc += 1;
        match code {
            op::LOAD => {
                pc += 1;
                if let Some(slot) = stack.get_mut(sp) {
                    *slot = at(scratch.deg, usize::from(arg));
                    sp += 1;
                }
            }
            op::HEDGE => {
                pc += 1;
                if let Some(top) = sp.checked_sub(1).and_then(|i| stack.get_mut(i)) {
                    *top = ops::apply_hedge(arg, *top);
                }
            }
            op::AND | op::OR => {
                if sp >= 2 {
                    let b = at(&stack, sp - 1);
                    let a = at(&stack, sp - 2);
                    let v = if code == op::AND {
                        ops::and(block.and, a, b)
                    } else {
                        ops::or(block.or, a, b)
                    };
                    sp -= 1;
                    if let Some(top) = stack.get_mut(sp - 1) {
                        *top = v;
                    }
                }
            }
            op::FIRE => {
                pc += 1;
                let top = sp.checked_sub(1).map_or(0, |i| at(&stack, i));
                fire(model, scratch, usize::from(arg), top);
            }
            _ => sp = sp.saturating_sub(1),
        }
    }
}

/// Aggregates the activated terms of `output` into `agg` (its samples).
#[inline]
fn aggregate(output: &Output<'_>, acc: &[u32], agg: &mut [Mu], zeroed: bool) {
    if !zeroed {
        agg.fill(0);
    }
    let sum = output.accu != snorm::MAX;
    let prob = output.accu == snorm::ASUM;
    let prod = output.act == tnorm::PROD;
    for (k, &t) in output.terms.iter().enumerate() {
        let a = at(acc, usize::from(t));
        if a == 0 {
            continue;
        }
        let start = usize::from(at(output.starts, k));
        let (o0, o1) = (
            usize::from(at(output.offsets, k)),
            usize::from(at(output.offsets, k + 1)),
        );
        let (Some(mus), Some(dst)) = (
            output.mu.get(o0..o1),
            agg.get_mut(start..start + o1.saturating_sub(o0)),
        ) else {
            continue;
        };
        let pairs = dst.iter_mut().zip(mus);
        if prob {
            // `d + v − d·v` with both ≤ ONE: stays ≤ ONE.
            pairs.for_each(|(d, &m)| {
                let v = if prod {
                    (u64::from(m) * u64::from(a.min(ONE)) + (1 << 23)) >> 24
                } else {
                    u64::from(m.min(a))
                };
                let dv = u64::from(*d);
                let p = (dv * v + (1 << 23)) >> 24;
                *d = (dv + v).saturating_sub(p).min(u64::from(ONE)) as Mu;
            });
            continue;
        }
        match (prod, sum) {
            (false, false) => pairs.for_each(|(d, &m)| *d = (*d).max(m.min(a))),
            (false, true) => pairs.for_each(|(d, &m)| *d = d.saturating_add(m.min(a))),
            (true, false) => pairs.for_each(|(d, &m)| {
                *d = (*d).max(((u64::from(m) * u64::from(a) + (1 << 23)) >> 24) as Mu)
            }),
            (true, true) => pairs.for_each(|(d, &m)| {
                let v = (u64::from(m) * u64::from(a) + (1 << 23)) >> 24;
                *d = d.saturating_add(v.min(u64::from(u32::MAX)) as Mu)
            }),
        }
    }
    if sum && output.accu != snorm::SUM {
        agg.iter_mut().for_each(|d| *d = (*d).min(ONE));
    }
}

/// `min + span · num / den` for `0 ≤ num ≤ den`, rounded; `None` when `den == 0`.
#[inline(always)]
fn place(output: &Output<'_>, num: u64, den: u64) -> Option<i64> {
    if den == 0 {
        return None;
    }
    // Both scaled down until `num << Q_BITS` fits u64 (relative precision stays ≥ 2^-43), so
    // the one division per output is a 64-bit one.
    let shift = (64 - den.leading_zeros()).saturating_sub(43);
    let (num, den) = (num >> shift, (den >> shift).max(1));
    let q = ((num.min(den) << Q_BITS) / den).min(1 << Q_BITS);
    let off = (u128::from(output.span) * u128::from(q) + (1 << (Q_BITS - 1))) >> Q_BITS;
    Some(
        output
            .min
            .saturating_add(off.min(u128::from(output.span)) as i64),
    )
}

/// Samples per block of the COA search.
const COA_BLOCK: usize = 32;

/// COA over the samples `agg` (at most [`MAX_SAMPLES`]): the samples whose running sum is
/// nearest half the total, as (twice the sum of their indices, their number); `None` when the
/// total is 0.
///
/// With `v_i = 2·run_i − total` non-decreasing, the nearest samples are the block of equal `v`
/// just below 0 (ending at `c − 1`, `c` = the first sample with `v ≥ 0`), the block of equal `v`
/// from `c` on, or both at a tie; equal `v` means the samples between are 0. So: block sums
/// (one vectorisable pass over the samples) locate the block holding `c`, one block-long scan
/// finds `c` and the non-zero samples next to it, and at most two more block-long scans find
/// the nearest non-zero samples beyond that block. Every trip count is fixed by `agg.len()`.
#[inline]
pub fn coa(agg: &[Mu]) -> Option<(u64, u64)> {
    const BLOCKS: usize = MAX_SAMPLES as usize / COA_BLOCK;
    let agg = agg.get(..agg.len().min(usize::from(MAX_SAMPLES)))?;
    let n = agg.len();
    let at = |i: usize| u64::from(agg.get(i).copied().unwrap_or(0));
    // Block sums in u32 (512 bytes of stack): exact for samples ≤ ONE, all that aggregation
    // produces (32 · ONE < 2^32); larger samples saturate and give some sample, not a panic.
    let mut sums = [0u32; BLOCKS];
    for (s, chunk) in sums.iter_mut().zip(agg.chunks(COA_BLOCK)) {
        let sum: u64 = chunk.iter().map(|&m| u64::from(m)).sum();
        *s = sum.min(u64::from(u32::MAX)) as u32;
    }
    let sums = sums.get(..n.div_ceil(COA_BLOCK)).unwrap_or_default();
    let total: u64 = sums.iter().map(|&s| u64::from(s)).sum();
    if total == 0 {
        return None;
    }
    // The block holding c, the run before it, and the nearest non-zero blocks on either side.
    let (mut run, mut cb, mut before) = (0u64, None, 0u64);
    let (mut nz_left, mut nz_right) = (None, None);
    for (b, &sum) in sums.iter().enumerate() {
        let sum = u64::from(sum);
        match cb {
            None if 2 * (run + sum) >= total => (cb, before) = (Some(b), run),
            None if sum > 0 => nz_left = Some(b),
            Some(_) if nz_right.is_none() && sum > 0 => nz_right = Some(b),
            _ => {}
        }
        run += sum;
    }
    // The last sample has 2·total ≥ total, so some block holds c.
    let cb = cb?;
    let base = cb * COA_BLOCK;
    let (mut run, mut c, mut neg, mut pos) = (before, None, before, 0u64);
    let (mut left, mut right) = (None, None);
    for i in base..base + COA_BLOCK {
        let m = at(i);
        run += m;
        match c {
            None if 2 * run >= total => (c, pos) = (Some(i), run),
            None => {
                neg = run;
                if m > 0 {
                    left = Some(i);
                }
            }
            Some(_) if right.is_none() && m > 0 => right = Some(i),
            _ => {}
        }
    }
    let c = c?;
    // Beyond the block: the last non-zero sample of the nearest non-zero block on the left,
    // the first of the one on the right (`max`/`min` visit the whole block: a fixed count).
    let last_nonzero = |b: usize| {
        (b * COA_BLOCK..(b + 1) * COA_BLOCK)
            .filter(|&i| at(i) > 0)
            .max()
    };
    let first_nonzero = |b: usize| {
        (b * COA_BLOCK..(b + 1) * COA_BLOCK)
            .filter(|&i| at(i) > 0)
            .min()
    };
    let left = left.or_else(|| nz_left.and_then(last_nonzero));
    let right = right.or_else(|| nz_right.and_then(first_nonzero));
    let c = c as u64;
    // Below c: the samples from the last non-zero one (or 0) share `neg`; from c: up to the
    // next non-zero one (or the end) share `pos`.
    let neg_first = left.map_or(0, |l| l as u64);
    let pos_end = right.map_or(n as u64, |r| r as u64);
    let block = |first: u64, len: u64| ((2 * first + len - 1) * len, len);
    let (ps, pc) = block(c, pos_end - c);
    let d_pos = 2 * pos - total;
    if c == 0 {
        return Some((ps, pc));
    }
    let d_neg = total - 2 * neg;
    let (ns, nc) = block(neg_first, c - neg_first);
    Some(match d_neg.cmp(&d_pos) {
        core::cmp::Ordering::Less => (ns, nc),
        core::cmp::Ordering::Greater => (ps, pc),
        core::cmp::Ordering::Equal => (ns + ps, nc + pc),
    })
}

/// Defuzzifies one output; `None` when nothing fired.
#[inline]
fn defuzzify(output: &Output<'_>, scratch: &mut Scratch<'_>, inputs: &[i64]) -> Option<i64> {
    if output.method == method::COGS {
        let (mut sw, mut swp) = (0u64, 0u64);
        // Under MAX an accumulator never exceeds ONE; a bounded sum is clamped, a plain SUM is
        // the degree itself.
        let sum = output.accu != snorm::MAX && output.accu != snorm::SUM;
        for (&t, &pos) in output.cogs_term.iter().zip(output.cogs_pos) {
            let a = at(scratch.acc, usize::from(t));
            let w = u64::from(if sum { a.min(ONE) } else { a });
            sw += w;
            swp += w * u64::from(pos);
        }
        if sw == 0 {
            return None;
        }
        let q = ((swp + sw / 2) / sw).min(1 << Q_BITS);
        return place(output, q, 1 << Q_BITS);
    }
    if output.method == method::WTSUM {
        return weighted_sum(output, scratch.acc);
    }
    if matches!(output.method, method::LIN_WTAVER | method::LIN_WTSUM) {
        return linear(output, scratch.acc, inputs);
    }
    let n = usize::from(output.samples.min(MAX_SAMPLES)).min(scratch.agg.len());
    let agg = scratch.agg.get_mut(..n)?;
    aggregate(output, scratch.acc, agg, scratch.agg_zeroed);
    scratch.agg_zeroed = false;
    if output.method & !method::TB_ZERO_MAX >= method::TB_COG {
        let fired = output
            .terms
            .iter()
            .any(|&t| at(scratch.acc, usize::from(t)) > 0);
        return toolbox(output, agg, fired);
    }
    let two_n = 2 * n as u64;
    match output.method {
        method::COA => {
            let (sum2, cnt) = coa(agg)?;
            place(output, sum2 + cnt, two_n * cnt)
        }
        method::LM | method::RM | method::MM => {
            let (mut best, mut first, mut last, mut idx, mut cnt) = (0u32, 0u64, 0u64, 0u64, 0u64);
            for (i, &m) in agg.iter().enumerate() {
                if m > best {
                    (best, first, last, idx, cnt) = (m, i as u64, i as u64, i as u64, 1);
                } else if m == best {
                    last = i as u64;
                    idx += i as u64;
                    cnt += 1;
                }
            }
            if best == 0 {
                return None;
            }
            match output.method {
                method::LM => place(output, 2 * first + 1, two_n),
                method::RM => place(output, 2 * last + 1, two_n),
                _ => place(output, 2 * idx + cnt, two_n * cnt),
            }
        }
        _ => {
            // Σ i·m_i = n·T − Σ_i P_i with P_i the running sum: two additions per sample.
            let (mut total, mut prefixes) = (0u64, 0u64);
            for &m in agg.iter() {
                total += u64::from(m);
                prefixes += total;
            }
            let moment = (n as u64 * total).saturating_sub(prefixes);
            place(output, 2 * moment + total, two_n * total)
        }
    }
}

/// `wtsum`: `Σ_t acc_t · z_t` with `z_t = min + span · cogs_pos_t / 2^Q_BITS`, rounded once;
/// `None` when no term fired. The builder proves the sum inside the output's fixed type.
#[inline]
fn weighted_sum(output: &Output<'_>, acc: &[u32]) -> Option<i64> {
    let (mut sw, mut swp) = (0u64, 0u128);
    for (&t, &pos) in output.cogs_term.iter().zip(output.cogs_pos) {
        let w = u64::from(at(acc, usize::from(t)));
        sw += w;
        swp += u128::from(w) * u128::from(pos);
    }
    if sw == 0 {
        return None;
    }
    // Σ w·z · ONE · 2^Q = Σw · min · 2^Q + span · Σ w·pos; |·| < 2^(32 + 8 + 63 + 20).
    let num = i128::from(sw) * (i128::from(output.min) << Q_BITS)
        + (i128::from(output.span) * (swp as i128));
    let shift = 24 + Q_BITS;
    let v = (num + (1i128 << (shift - 1))) >> shift;
    Some(v.clamp(i128::from(i64::MIN), i128::from(i64::MAX)) as i64)
}

/// `LIN_WTAVER` / `LIN_WTSUM`: `Σ w·z / Σ w` or `Σ w·z` over the fired terms, `z` linear in
/// the raw `inputs`; saturating arithmetic, so no input can wrap it; `None` when no term fired.
#[inline]
fn linear(output: &Output<'_>, acc: &[u32], inputs: &[i64]) -> Option<i64> {
    let n_in = output
        .lin_coef
        .len()
        .checked_div(output.cogs_term.len())
        .unwrap_or(0);
    let (mut sw, mut num) = (0u64, 0i128);
    for (k, &t) in output.cogs_term.iter().enumerate() {
        let w = at(acc, usize::from(t));
        if w == 0 {
            continue;
        }
        // z · 2^32 in raw units.
        let mut z = i128::from(at(output.lin_const, k)) << 16;
        for j in 0..n_in {
            let c = i128::from(at(output.lin_coef, k * n_in + j));
            z = z.saturating_add(c.saturating_mul(i128::from(at(inputs, j))));
        }
        // z · 2^16, times w (ONE = 2^24).
        sw += u64::from(w);
        num = num.saturating_add((z >> 16).saturating_mul(i128::from(w)));
    }
    if sw == 0 {
        return None;
    }
    let den = if output.method == method::LIN_WTSUM {
        1i128 << 40
    } else {
        i128::from(sw) << 16
    };
    // Rounded to the nearest (floor of num/den + ½).
    let v = num
        .saturating_add(den / 2)
        .checked_div_euclid(den)
        .unwrap_or(0);
    // `max` then `min`, not `clamp` (which asserts its bounds are ordered).
    Some(
        v.max(i128::from(output.sat_min))
            .min(i128::from(output.sat_max)) as i64,
    )
}

/// The integral defuzzifiers of the MATLAB toolbox and Octave's toolkit (`method::TB_*`) over
/// the samples `agg`, at `x_i = min + span · i/(n − 1)`; `fired`: some term of the output has
/// a non-zero degree. `None`: nothing to report (the output takes its `default`).
#[inline]
fn toolbox(output: &Output<'_>, agg: &[Mu], fired: bool) -> Option<i64> {
    let n = agg.len() as u64;
    let last = n.checked_sub(1).filter(|&l| l > 0)?;
    let code = output.method & !method::TB_ZERO_MAX;
    match code {
        method::TB_COG | method::TB_TRAPZ => {
            // Σ i·m_i = n·T − Σ_i P_i with P_i the running sum.
            let (mut total, mut prefixes) = (0u64, 0u64);
            for &m in agg {
                total += u64::from(m);
                prefixes += total;
            }
            let moment = (n * total).saturating_sub(prefixes);
            if code == method::TB_COG {
                return place(output, moment, last * total);
            }
            // Doubled: interior samples weigh 2, the two ends 1.
            let (m0, ml) = (
                u64::from(agg.first().copied().unwrap_or(0)),
                u64::from(agg.last().copied().unwrap_or(0)),
            );
            let total2 = (2 * total).saturating_sub(m0 + ml);
            let moment2 = (2 * moment).saturating_sub(last * ml);
            place(output, moment2, last * total2)
        }
        method::TB_BISECTOR => {
            let total: u64 = agg.iter().map(|&m| u64::from(m)).sum();
            if total == 0 {
                return None;
            }
            let (mut run, mut c) = (0u64, last);
            let mut found = false;
            for (i, &m) in agg.iter().enumerate() {
                run += u64::from(m);
                if !found && 2 * run >= total {
                    (c, found) = (i as u64, true);
                }
            }
            place(output, c, last)
        }
        _ => {
            let mut best = 0u32;
            for &m in agg {
                best = best.max(m);
            }
            if best == 0 && !fired && output.method & method::TB_ZERO_MAX == 0 {
                return None;
            }
            // `cogs_pos` holds the rank of |x_i| among the samples' magnitudes as the toolbox
            // computes them (in f64, where mirrored samples may differ in the last bit).
            let rank = |i: u64| at(output.cogs_pos, i as usize);
            let (mut first, mut end, mut idx, mut cnt) = (None, 0u64, 0u64, 0u64);
            let (mut small, mut large) = (0u64, 0u64);
            for (i, &m) in agg.iter().enumerate() {
                if m != best {
                    continue;
                }
                let i = i as u64;
                if first.is_none() {
                    (first, small, large) = (Some(i), i, i);
                } else if code == method::TB_SOM && rank(i) < rank(small) {
                    small = i;
                } else if code == method::TB_LOM && rank(i) > rank(large) {
                    large = i;
                }
                end = i;
                idx += i;
                cnt += 1;
            }
            let first = first?;
            match code {
                method::TB_SOM => place(output, small, last),
                method::TB_LOM => place(output, large, last),
                method::TB_LEFT => place(output, first, last),
                method::TB_RIGHT => place(output, end, last),
                _ => place(output, idx, last * cnt),
            }
        }
    }
}

/// Evaluates the controller once: raw `inputs` in, raw `outputs` out; `prev` holds each
/// output's previous value (the `NC` state).
#[inline]
pub fn step(
    model: &Model<'_>,
    inputs: &[i64],
    mut scratch: Scratch<'_>,
    prev: &mut [i64],
    outputs: &mut [i64],
) {
    scratch.deg.fill(0);
    scratch.acc.fill(0);
    fuzzify(model, inputs, &mut scratch);
    for block in model.blocks {
        for table in block.tables {
            run_table(model, block.and, table, &mut scratch);
        }
        run_program(model, block, &mut scratch);
    }
    for (o, output) in model.outputs.iter().enumerate() {
        let last = at(prev, o);
        let value = match defuzzify(output, &mut scratch, inputs) {
            Some(v) => v,
            None if output.hold => last,
            None => output.default,
        };
        if let Some(p) = prev.get_mut(o) {
            *p = value;
        }
        if let Some(out) = outputs.get_mut(o) {
            *out = value;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_counts_breaks_at_or_below() {
        let b = [10, 20, 30, 40, 50];
        for (x, k) in [
            (i64::MIN, 0),
            (9, 0),
            (10, 1),
            (25, 2),
            (40, 4),
            (50, 5),
            (i64::MAX, 5),
        ] {
            assert_eq!(interval(&b, x), k, "x = {x}");
        }
        assert_eq!(interval(&[], 3), 0);
        assert_eq!(interval(&[7], 7), 1);
        assert_eq!(interval(&[7], 6), 0);
    }

    /// The straightforward COA (every sample's distance, all ties kept) that [`coa`] must
    /// reproduce.
    fn coa_reference(agg: &[Mu]) -> Option<(u64, u64)> {
        let total: u64 = agg.iter().map(|&m| u64::from(m)).sum();
        if total == 0 {
            return None;
        }
        let (mut run, mut best, mut idx, mut cnt) = (0u64, u64::MAX, 0u64, 0u64);
        for (i, &m) in agg.iter().enumerate() {
            run += u64::from(m);
            let dist = (2 * run).abs_diff(total);
            if dist < best {
                (best, idx, cnt) = (dist, i as u64, 1);
            } else if dist == best {
                idx += i as u64;
                cnt += 1;
            }
        }
        Some((2 * idx, cnt))
    }

    #[test]
    fn coa_matches_the_reference_on_ties_and_plateaus() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let mut ties = 0;
        for case in 0..20_000 {
            // Short sequences, and long ones whose zero runs cross block boundaries.
            let n = if case % 4 == 0 {
                1 + (next() % 300) as usize
            } else {
                1 + (next() % 12) as usize
            };
            // Few distinct small values and many zeros make exact ties and plateaus common.
            let mut buf = [0 as Mu; 300];
            let sparse = n > 12;
            for m in &mut buf[..n] {
                *m = match next() % 4 {
                    _ if sparse && next() % 16 != 0 => 0,
                    0 | 1 => 0,
                    2 => (next() % 3) as Mu,
                    _ if case % 2 == 0 => ONE,
                    _ => (next() % u64::from(ONE)) as Mu,
                };
            }
            let agg = &buf[..n];
            let want = coa_reference(agg);
            assert_eq!(coa(agg), want, "{agg:?}");
            ties += usize::from(want.is_some_and(|w| w.1 > 1));
        }
        assert!(ties > 1000, "{ties}");
        assert_eq!(coa(&[0, 0]), None);
        assert_eq!(coa(&[0, 5, 0, 0, 5, 0]), Some((2 + 4 + 6, 3)));
    }

    /// An integral output over raw `[-200, 200]` (5 samples at −200, −100, 0, 100, 200).
    fn toolbox_output(method: u8, ranks: &'static [u32]) -> Output<'static> {
        Output {
            method,
            act: tnorm::MIN,
            accu: snorm::MAX,
            min: -200,
            span: 400,
            samples: 5,
            terms: &[0],
            starts: &[0],
            offsets: &[0, 5],
            mu: &[ONE; 5],
            cogs_term: &[],
            cogs_pos: ranks,
            lin_coef: &[],
            lin_const: &[],
            sat_min: 0,
            sat_max: 0,
            default: 7,
            hold: false,
        }
    }

    #[test]
    fn toolbox_defuzzifiers_on_the_grid_with_both_ends() {
        let h = ONE / 2;
        let run = |method: u8, agg: &[Mu], fired: bool| {
            // |x| ranks of −200, −100, 0, 100, 200.
            toolbox(&toolbox_output(method, &[2, 1, 0, 1, 2]), agg, fired)
        };
        // Centroid: plain sums at x_i = −200 + 100 i; the trapezoid rule halves the ends.
        assert_eq!(
            run(method::TB_COG, &[ONE, 0, 0, 0, h], true),
            Some(-200 + 400 / 3)
        );
        assert_eq!(
            run(method::TB_TRAPZ, &[ONE, 0, 0, 0, h], true),
            Some(-200 + 400 / 3)
        );
        assert_eq!(run(method::TB_COG, &[ONE, ONE, 0, 0, 0], true), Some(-150));
        // Trapezoid: weights ½, 1 → (−200·½ − 100) / 1.5.
        assert_eq!(
            run(method::TB_TRAPZ, &[ONE, ONE, 0, 0, 0], true),
            Some(-133)
        );
        assert_eq!(run(method::TB_COG, &[0; 5], true), None);
        // Bisector: the first sample whose running sum reaches half the total.
        assert_eq!(
            run(method::TB_BISECTOR, &[0, ONE, 0, ONE, 0], true),
            Some(-100)
        );
        assert_eq!(
            run(method::TB_BISECTOR, &[0, h, 0, ONE, 0], true),
            Some(100)
        );
        // Maxima: mom the mean; som / lom by magnitude (ties: the first); left / right.
        let agg = [ONE, h, ONE, ONE, h];
        assert_eq!(run(method::TB_MOM, &agg, true), Some(-33));
        assert_eq!(run(method::TB_SOM, &agg, true), Some(0));
        assert_eq!(run(method::TB_LOM, &agg, true), Some(-200));
        assert_eq!(run(method::TB_LEFT, &agg, true), Some(-200));
        assert_eq!(run(method::TB_RIGHT, &agg, true), Some(100));
        let agg = [0, ONE, 0, ONE, 0];
        assert_eq!(run(method::TB_SOM, &agg, true), Some(-100));
        assert_eq!(run(method::TB_LOM, &agg, true), Some(-100));
        // An all-zero aggregate: nothing fired gives no value (the default), a fired term
        // whose samples are all 0 has every sample at the maximum (fis.c), and so does the
        // toolkit's always.
        assert_eq!(run(method::TB_MOM, &[0; 5], false), None);
        assert_eq!(run(method::TB_MOM, &[0; 5], true), Some(0));
        assert_eq!(run(method::TB_LOM, &[0; 5], true), Some(-200));
        let zero_max = method::TB_RIGHT | method::TB_ZERO_MAX;
        assert_eq!(run(zero_max, &[0; 5], false), Some(200));
    }

    #[test]
    fn weighted_sum_is_not_divided() {
        let output = Output {
            method: method::WTSUM,
            cogs_term: &[0, 1],
            // z = −200 and 200.
            cogs_pos: &[0, 1 << Q_BITS],
            ..toolbox_output(method::WTSUM, &[])
        };
        assert_eq!(weighted_sum(&output, &[ONE, ONE]), Some(0));
        assert_eq!(weighted_sum(&output, &[0, ONE + ONE / 2]), Some(300));
        assert_eq!(weighted_sum(&output, &[ONE / 4, 0]), Some(-50));
        assert_eq!(weighted_sum(&output, &[0, 0]), None);
    }

    #[test]
    fn linear_terms_of_the_raw_inputs() {
        // z0 = 0.5·x0 − 2·x1 + 10, z1 = x1 (raw units); saturated into −1000..=1000.
        let output = Output {
            method: method::LIN_WTAVER,
            cogs_term: &[0, 1],
            lin_coef: &[1 << 31, -(2i64 << 32), 0, 1 << 32],
            lin_const: &[10 << 16, 0],
            sat_min: -1000,
            sat_max: 1000,
            ..toolbox_output(method::LIN_WTAVER, &[])
        };
        assert_eq!(linear(&output, &[ONE, 0], &[40, 3]), Some(24));
        assert_eq!(linear(&output, &[ONE, ONE], &[40, 3]), Some(14)); // (24 + 3) / 2 = 13.5
        assert_eq!(linear(&output, &[ONE / 4, 0], &[40, 3]), Some(24));
        assert_eq!(linear(&output, &[0, ONE], &[i64::MAX, -5_000]), Some(-1000));
        assert_eq!(
            linear(&output, &[ONE, 0], &[i64::MAX, i64::MIN]),
            Some(1000)
        );
        assert_eq!(linear(&output, &[0, 0], &[1, 1]), None);
        let sum = Output {
            method: method::LIN_WTSUM,
            ..output
        };
        assert_eq!(linear(&sum, &[ONE, ONE], &[40, 3]), Some(27));
        assert_eq!(linear(&sum, &[ONE / 2, 0], &[40, 3]), Some(12));
    }

    /// One input with a triangle (0, 100, 200) and one output with two singletons:
    /// the hand-built tables exercise fuzzify, a program rule and COGS.
    #[test]
    fn hand_built_singleton_controller() {
        let input = Input {
            breaks: &[0, 100, 200],
            anchors: &[0, 0, 100, 200],
            width: 1,
            shift: 8,
            slot_term: &[NONE, 0, 0, NONE],
            slot_local: &[NONE, 0, 0, NONE],
            slot_mu: &[0, 0, ONE, 0],
            // ONE/100 per raw unit, scaled by 2^8.
            slot_slope: &[0, (ONE as i64 * 256) / 100, -(ONE as i64 * 256) / 100, 0],
            clamp: true,
        };
        let output = Output {
            method: method::COGS,
            act: tnorm::MIN,
            accu: snorm::MAX,
            min: 0,
            span: 1000,
            samples: 0,
            terms: &[1, 2],
            starts: &[],
            offsets: &[],
            mu: &[],
            cogs_term: &[1, 2],
            cogs_pos: &[0, 1 << Q_BITS],
            lin_coef: &[],
            lin_const: &[],
            sat_min: 0,
            sat_max: 0,
            default: 123,
            hold: false,
        };
        let inputs = [input];
        // RULE 1: IF x IS tri THEN y IS right;  RULE 2: IF x IS NOT tri THEN y IS left.
        let blocks = [Block {
            and: tnorm::MIN,
            or: snorm::MAX,
            tables: &[],
            program: &[
                op::LOAD,
                0,
                op::FIRE,
                0,
                op::POP,
                op::LOAD,
                0,
                op::HEDGE,
                ops::hedge::NOT,
                op::FIRE,
                1,
                op::POP,
            ],
        }];
        let outputs = [output];
        let model = Model {
            inputs: &inputs,
            blocks: &blocks,
            outputs: &outputs,
            cons_term: &[2, 1],
            cons_weight: &[ONE, ONE],
            cons_sum: &[false, false],
            reads_outputs: false,
        };
        let run = |x: i64| {
            let (mut deg, mut acc, mut cur, mut agg) = ([0; 3], [0; 3], [0; 1], [0; 1]);
            let (mut prev, mut out) = ([0; 1], [0; 1]);
            step(
                &model,
                &[x],
                Scratch {
                    deg: &mut deg,
                    acc: &mut acc,
                    cur: &mut cur,
                    agg: &mut agg,
                    agg_zeroed: true,
                },
                &mut prev,
                &mut out,
            );
            out[0]
        };
        assert_eq!(run(100), 1000);
        assert_eq!(run(-5), 0);
        assert_eq!(run(50), 500);
        assert_eq!(run(150), 500);
        assert_eq!(run(25), 250);
    }
}
