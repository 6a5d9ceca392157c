//! Membership kernels compiled at engine construction: the shape's literal parameters unpacked
//! (and the differences the formula divides by computed once), so that fuzzifying a term costs
//! a few instructions instead of a walk through [`super::membership`]'s `match` on `Value`s.
//!
//! Every kernel evaluates the same floating-point operations, in the same order, as
//! `membership` does for the `iec` and `fuzzylite` profiles (pyfuzzylite's expressions):
//! `b − a` computed at construction is the same `f64` as `b − a` computed per call. The
//! `jfuzzylogic` profile, shapes with variable parameters and rare shapes use
//! [`Kern::Generic`] (the full `membership`). `kern_matches_membership` in `tests.rs` checks the
//! equality bit for bit on dense grids.

use super::shapes::gaussian;
use crate::ir::{BinOp, Expr, Func, Semantics, Shape, Value};

/// A compiled membership function (without the term's height).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Kern {
    /// Evaluate with [`super::membership`].
    Generic,
    Triangle {
        a: f64,
        b: f64,
        c: f64,
        /// `b − a`, `c − b`.
        ba: f64,
        cb: f64,
        /// `a == −inf && x < b` / `c == +inf && x > b` give 1.
        inf_a: bool,
        inf_c: bool,
    },
    Trapezoid {
        a: f64,
        b: f64,
        c: f64,
        d: f64,
        ba: f64,
        dc: f64,
        inf_a: bool,
        inf_d: bool,
    },
    Gaussian {
        m: f64,
        /// `2·(σ·σ)`.
        den: f64,
    },
    Bell {
        c: f64,
        w: f64,
        /// `2·slope`.
        p: f64,
    },
    Sigmoid {
        i: f64,
        s: f64,
    },
    /// The S-curve rising over `bl..tl` times the Z-curve falling over `tr..br`.
    PiShape {
        s: Curve,
        z: Curve,
    },
    SShape(Curve),
    ZShape(Curve),
    GaussianProduct {
        m1: f64,
        s1: f64,
        m2: f64,
        s2: f64,
    },
    /// A rising ramp (`s < e`), with `e − s`.
    RampUp {
        s: f64,
        e: f64,
        es: f64,
    },
    /// A falling ramp (`s > e`), with `s − e`.
    RampDown {
        s: f64,
        e: f64,
        se: f64,
    },
}

impl Kern {
    /// The kernel for `shape` under `sem`, or [`Kern::Generic`].
    pub(super) fn compile(shape: &Shape, sem: Semantics) -> Kern {
        if sem == Semantics::Jfuzzylogic {
            return Kern::Generic;
        }
        let k = |v: &Value| v.as_const();
        match shape {
            Shape::Triangle { a, b, c } => match (k(a), k(b), k(c)) {
                (Some(a), Some(b), Some(c)) => Kern::Triangle {
                    a,
                    b,
                    c,
                    ba: b - a,
                    cb: c - b,
                    inf_a: a == f64::NEG_INFINITY,
                    inf_c: c == f64::INFINITY,
                },
                _ => Kern::Generic,
            },
            Shape::Trapezoid { a, b, c, d } => match (k(a), k(b), k(c), k(d)) {
                (Some(a), Some(b), Some(c), Some(d)) => Kern::Trapezoid {
                    a,
                    b,
                    c,
                    d,
                    ba: b - a,
                    dc: d - c,
                    inf_a: a == f64::NEG_INFINITY,
                    inf_d: d == f64::INFINITY,
                },
                _ => Kern::Generic,
            },
            Shape::Gaussian { mean, sigma } => match (k(mean), k(sigma)) {
                (Some(m), Some(sd)) => Kern::Gaussian {
                    m,
                    den: 2.0 * (sd * sd),
                },
                _ => Kern::Generic,
            },
            Shape::Bell {
                center,
                width,
                slope,
            } => match (k(center), k(width), k(slope)) {
                (Some(c), Some(w), Some(s)) => Kern::Bell { c, w, p: 2.0 * s },
                _ => Kern::Generic,
            },
            Shape::Sigmoid { inflection, slope } => match (k(inflection), k(slope)) {
                (Some(i), Some(s)) => Kern::Sigmoid { i, s },
                _ => Kern::Generic,
            },
            Shape::PiShape {
                bottom_left,
                top_left,
                top_right,
                bottom_right,
            } => Kern::PiShape {
                s: Curve::new(*bottom_left, *top_left),
                z: Curve::new(*top_right, *bottom_right),
            },
            &Shape::SShape { start, end } => Kern::SShape(Curve::new(start, end)),
            &Shape::ZShape { start, end } => Kern::ZShape(Curve::new(start, end)),
            Shape::GaussianProduct {
                mean1,
                sigma1,
                mean2,
                sigma2,
            } => Kern::GaussianProduct {
                m1: *mean1,
                s1: *sigma1,
                m2: *mean2,
                s2: *sigma2,
            },
            // `s == e` (or a NaN end) is NaN everywhere: left to `membership`.
            &Shape::Ramp { start: s, end: e } if s < e => Kern::RampUp { s, e, es: e - s },
            &Shape::Ramp { start: s, end: e } if s > e => Kern::RampDown { s, e, se: s - e },
            _ => Kern::Generic,
        }
    }

    /// μ(x); must not be called on [`Kern::Generic`] (returns NaN there).
    #[inline(always)]
    pub(super) fn eval(&self, x: f64) -> f64 {
        match *self {
            Kern::Generic => f64::NAN,
            Kern::Triangle {
                a,
                b,
                c,
                ba,
                cb,
                inf_a,
                inf_c,
            } => {
                // NaN fails every comparison and ends in `(c − x) / cb` = NaN.
                if x < a || x > c {
                    0.0
                } else if x == b || (inf_a && x < b) || (inf_c && x > b) {
                    1.0
                } else if x < b {
                    (x - a) / ba
                } else {
                    (c - x) / cb
                }
            }
            Kern::Trapezoid {
                a,
                b,
                c,
                d,
                ba,
                dc,
                inf_a,
                inf_d,
            } => {
                if x.is_nan() {
                    f64::NAN
                } else if x < a || x > d {
                    0.0
                } else if (b <= x && x <= c) || (inf_a && x < b) || (inf_d && x > c) {
                    1.0
                } else if x < b {
                    (x - a) / ba
                } else if x > c {
                    (d - x) / dc
                } else {
                    f64::NAN
                }
            }
            Kern::Gaussian { m, den } => {
                let d = x - m;
                (-(d * d) / den).exp()
            }
            Kern::Bell { c, w, p } => {
                if x.is_nan() {
                    f64::NAN
                } else {
                    1.0 / (1.0 + ((x - c) / w).abs().powf(p))
                }
            }
            Kern::Sigmoid { i, s } => 1.0 / (1.0 + (-s * (x - i)).exp()),
            Kern::PiShape { s, z } => s.pi(z, x),
            Kern::SShape(c) => c.s(x),
            Kern::ZShape(c) => c.z(x),
            Kern::GaussianProduct { m1, s1, m2, s2 } => {
                let a = if x < m1 { gaussian(m1, s1, x) } else { 1.0 };
                let b = if x > m2 { gaussian(m2, s2, x) } else { 1.0 };
                if x.is_nan() { f64::NAN } else { a * b }
            }
            // `membership`'s tests reordered: every branch but the last excludes NaN.
            Kern::RampUp { s, e, es } => {
                if x >= e {
                    1.0
                } else if x > s {
                    (x - s) / es
                } else if x <= s {
                    0.0
                } else {
                    f64::NAN
                }
            }
            Kern::RampDown { s, e, se } => {
                if x <= e {
                    1.0
                } else if x < s {
                    (s - x) / se
                } else if x >= s {
                    0.0
                } else {
                    f64::NAN
                }
            }
        }
    }
}

/// An S- or Z-curve over `s..e` (fuzzylite's `SShape` / `ZShape`, without height), with what
/// `shapes::s_shape` / `z_shape` compute per call from its ends computed once: the midpoint
/// `0.5·(s + e)` and the span `e − s` (the same `f64`s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Curve {
    s: f64,
    e: f64,
    mid: f64,
    es: f64,
}

impl Curve {
    pub(super) fn new(s: f64, e: f64) -> Curve {
        Curve {
            s,
            e,
            mid: 0.5 * (s + e),
            es: e - s,
        }
    }

    /// The curve over `−e..−s`, whose S-shape at `−x` is this Z-shape at `x` (see
    /// `fast::CurveOp`) when `s < mid` (so that `x ≤ s` and `x ≥ mid` never both hold; not
    /// for degenerate or NaN ends).
    pub(super) fn mirrored(self) -> Option<Curve> {
        (self.s < self.mid).then(|| Curve::new(-self.e, -self.s))
    }

    /// The start and the end it was made with.
    pub(super) fn start(&self) -> f64 {
        self.s
    }

    pub(super) fn end(&self) -> f64 {
        self.e
    }

    /// `s_shape(s, e, x)`, and NaN at NaN (its tests in order: NaN fails them all).
    #[inline(always)]
    pub(super) fn s(&self, x: f64) -> f64 {
        if x <= self.s {
            0.0
        } else if x <= self.mid {
            let t = (x - self.s) / self.es;
            2.0 * (t * t)
        } else if x < self.e {
            let t = (x - self.e) / self.es;
            1.0 - 2.0 * (t * t)
        } else if x.is_nan() {
            f64::NAN
        } else {
            1.0
        }
    }

    /// `z_shape(s, e, x)`, and NaN at NaN.
    #[inline(always)]
    pub(super) fn z(&self, x: f64) -> f64 {
        if x <= self.s {
            1.0
        } else if x < self.mid {
            let t = (x - self.s) / self.es;
            1.0 - 2.0 * (t * t)
        } else if x < self.e {
            let t = (x - self.e) / self.es;
            2.0 * (t * t)
        } else if x.is_nan() {
            f64::NAN
        } else {
            0.0
        }
    }

    /// A Pi-shape, this S-curve times the Z-curve `z`: both factors are finite and ≥ 0 (or
    /// NaN at NaN, which the S-part passes on), so a zero S-part makes the product +0.
    #[inline(always)]
    pub(super) fn pi(&self, z: Curve, x: f64) -> f64 {
        let s = self.s(x);
        if s == 0.0 { 0.0 } else { s * z.z(x) }
    }
}

/// An operation of a [`Step`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Neg,
    Bin(BinOp),
    /// A built-in (the unary ones ignore `b`).
    Call(Func),
}

/// `reg[dst] = op(reg[a], reg[b])`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Step {
    op: Op,
    a: u8,
    b: u8,
    dst: u8,
}

/// A `Function` formula compiled to three-address steps on the fast path's register file:
/// `shapes::eval_expr`'s operations in its order (left operand, right operand, operator),
/// without its recursion and `match` on boxed nodes. Variables are their registers, the term's
/// own variable (the point where the formula is evaluated) is a register set on each
/// evaluation, literals (and a missing argument's NaN) are registers set once, and every
/// step writes a register of its own. Checked bit for bit against `eval_expr` by
/// `prog_matches_eval_expr`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Prog {
    own: u8,
    steps: Box<[Step]>,
    result: u8,
}

/// What [`Prog::compile`] needs from the register file.
pub(super) struct ProgRegs<'a> {
    /// The registers of the variables (`< vars`, a variable's index is its register).
    pub(super) vars: usize,
    /// The next free register, and the register file's size.
    pub(super) next: &'a mut usize,
    pub(super) size: usize,
    /// The literals' registers and values, to set once.
    pub(super) consts: &'a mut Vec<(u8, f64)>,
}

impl ProgRegs<'_> {
    fn alloc(&mut self) -> Option<u8> {
        let r = u8::try_from(*self.next)
            .ok()
            .filter(|_| *self.next < self.size)?;
        *self.next += 1;
        Some(r)
    }
}

impl Prog {
    /// `e` compiled, with `own` the term's variable; `None` when it reads a variable without
    /// a register or the registers run out.
    pub(super) fn compile(e: &Expr, own: usize, regs: &mut ProgRegs<'_>) -> Option<Prog> {
        let own_reg = regs.alloc()?;
        let mut steps = Vec::new();
        let result = Self::push(e, own, own_reg, regs, &mut steps)?;
        Some(Prog {
            own: own_reg,
            steps: steps.into(),
            result,
        })
    }

    /// Appends `reg[dst] = op(reg[a], reg[b])` with a new `dst`, and returns it.
    fn emit(steps: &mut Vec<Step>, regs: &mut ProgRegs<'_>, op: Op, a: u8, b: u8) -> Option<u8> {
        let dst = regs.alloc()?;
        steps.push(Step { op, a, b, dst });
        Some(dst)
    }

    /// Appends `e`'s steps; returns the register of its value.
    fn push(
        e: &Expr,
        own: usize,
        own_reg: u8,
        regs: &mut ProgRegs<'_>,
        steps: &mut Vec<Step>,
    ) -> Option<u8> {
        match e {
            Expr::Num { value } => {
                let r = regs.alloc()?;
                regs.consts.push((r, *value));
                Some(r)
            }
            Expr::Var { var } if var.index() == own => Some(own_reg),
            Expr::Var { var } if var.index() < regs.vars => u8::try_from(var.index()).ok(),
            Expr::Var { .. } => None,
            Expr::Neg { arg } => {
                let a = Self::push(arg, own, own_reg, regs, steps)?;
                Self::emit(steps, regs, Op::Neg, a, a)
            }
            Expr::Binary { op, lhs, rhs } => {
                let a = Self::push(lhs, own, own_reg, regs, steps)?;
                let b = Self::push(rhs, own, own_reg, regs, steps)?;
                Self::emit(steps, regs, Op::Bin(*op), a, b)
            }
            Expr::Call { func, args } => {
                let two = matches!(
                    func,
                    Func::Atan2
                        | Func::Pow
                        | Func::Fmod
                        | Func::Min
                        | Func::Max
                        | Func::Eq
                        | Func::Neq
                        | Func::Lt
                        | Func::Le
                        | Func::Gt
                        | Func::Ge
                );
                let mut arg = |i: usize, regs: &mut ProgRegs<'_>| match args.get(i) {
                    Some(x) => Self::push(x, own, own_reg, regs, steps),
                    None => {
                        let r = regs.alloc()?;
                        regs.consts.push((r, f64::NAN));
                        Some(r)
                    }
                };
                let a = arg(0, regs)?;
                let b = if two { arg(1, regs)? } else { a };
                Self::emit(steps, regs, Op::Call(*func), a, b)
            }
        }
    }

    /// The formula's value at `x` for the term's own variable, over the registers `reg` (the
    /// variables' values, and the literals set at construction).
    pub(super) fn eval(&self, reg: &mut [f64; 256], x: f64) -> f64 {
        reg[usize::from(self.own)] = x;
        for s in &self.steps {
            let (a, b) = (reg[usize::from(s.a)], reg[usize::from(s.b)]);
            reg[usize::from(s.dst)] = match s.op {
                Op::Neg => -a,
                Op::Bin(BinOp::Add) => a + b,
                Op::Bin(BinOp::Sub) => a - b,
                Op::Bin(BinOp::Mul) => a * b,
                Op::Bin(BinOp::Div) => a / b,
                Op::Bin(BinOp::Rem) => a % b,
                Op::Bin(BinOp::Pow) => a.powf(b),
                Op::Call(func) => call(func, a, b),
            };
        }
        reg[usize::from(self.result)]
    }
}

/// `eval_expr`'s built-ins on their arguments `a`, `b` (`b` unused by the unary ones).
#[inline(always)]
fn call(func: Func, a: f64, b: f64) -> f64 {
    let b2f = |t: bool| if t { 1.0 } else { 0.0 };
    // numpy isclose(rtol=0, atol=0, equal_nan=True), as fuzzylite compares.
    let eq = |x: f64, y: f64| x == y || (x.is_nan() && y.is_nan());
    match func {
        Func::Sin => a.sin(),
        Func::Cos => a.cos(),
        Func::Tan => a.tan(),
        Func::Asin => a.asin(),
        Func::Acos => a.acos(),
        Func::Atan => a.atan(),
        Func::Atan2 => a.atan2(b),
        Func::Sinh => a.sinh(),
        Func::Cosh => a.cosh(),
        Func::Tanh => a.tanh(),
        Func::Exp => a.exp(),
        Func::Log => a.ln(),
        Func::Log10 => a.log10(),
        Func::Sqrt => a.sqrt(),
        Func::Abs => a.abs(),
        Func::Floor => a.floor(),
        Func::Ceil => a.ceil(),
        Func::Round => a.round(),
        Func::Pow => a.powf(b),
        Func::Fmod => a % b,
        Func::Min => super::norms::nmin(a, b),
        Func::Max => super::norms::nmax(a, b),
        Func::Eq => b2f(eq(a, b)),
        Func::Neq => b2f(!eq(a, b)),
        Func::Lt => b2f(a < b),
        Func::Le => b2f(a <= b || eq(a, b)),
        Func::Gt => b2f(a > b),
        Func::Ge => b2f(a >= b || eq(a, b)),
    }
}
