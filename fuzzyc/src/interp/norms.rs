//! T-norms, s-norms and hedges, with the NaN behaviour of each profile.
//!
//! fuzzylite (numpy `minimum`/`maximum`) and jFuzzyLogic (`Math.min`/`Math.max`) both propagate
//! NaN through MIN and MAX; Rust's `f64::min` does not, so the engine uses these helpers.

use crate::ir::{Hedge, SNorm, TNorm};

/// `min` that returns NaN when either operand is NaN (numpy / Java semantics).
#[inline]
pub fn nmin(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else if a < b {
        a
    } else {
        b
    }
}

/// `max` that returns NaN when either operand is NaN (numpy / Java semantics).
#[inline]
pub fn nmax(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else if a > b {
        a
    } else {
        b
    }
}

/// A t-norm applied to two degrees.
#[inline]
pub fn tnorm(op: TNorm, a: f64, b: f64) -> f64 {
    match op {
        TNorm::Min => nmin(a, b),
        TNorm::Prod => a * b,
        TNorm::BoundedDiff => nmax(0.0, a + b - 1.0),
        TNorm::DrasticProd => {
            if nmax(a, b) == 1.0 {
                nmin(a, b)
            } else {
                0.0
            }
        }
        TNorm::NilpotentMin => {
            if a + b > 1.0 {
                nmin(a, b)
            } else {
                0.0
            }
        }
        TNorm::HamacherProd => {
            if a + b != 0.0 {
                (a * b) / (a + b - a * b)
            } else {
                0.0
            }
        }
        TNorm::EinsteinProd => (a * b) / (2.0 - (a + b - a * b)),
    }
}

/// An s-norm applied to two degrees.
#[inline]
pub fn snorm(op: SNorm, a: f64, b: f64) -> f64 {
    match op {
        SNorm::Max => nmax(a, b),
        SNorm::ProbSum => a + b - (a * b),
        SNorm::BoundedSum => nmin(1.0, a + b),
        SNorm::NormalizedSum => (a + b) / nmax(1.0, a + b),
        SNorm::DrasticSum => {
            if nmin(a, b) == 0.0 {
                nmax(a, b)
            } else {
                1.0
            }
        }
        SNorm::NilpotentMax => {
            if a + b < 1.0 {
                nmax(a, b)
            } else {
                1.0
            }
        }
        SNorm::EinsteinSum => (a + b) / (1.0 + a * b),
        SNorm::HamacherSum => {
            if a * b != 1.0 {
                (a + b - 2.0 * a * b) / (1.0 - a * b)
            } else {
                1.0
            }
        }
        SNorm::Sum => a + b,
    }
}

/// One hedge, as fuzzylite defines it (`Extremely` and `Seldom` are fuzzylite's piecewise
/// contrast operators, not μ³).
#[inline]
pub fn hedge(h: Hedge, x: f64) -> f64 {
    match h {
        Hedge::Not => 1.0 - x,
        Hedge::Very => x * x,
        Hedge::Somewhat => x.sqrt(),
        // `2 * x**2` as pyfuzzylite writes it: the square first (2x·x differs when x² underflows).
        Hedge::Extremely => {
            if x <= 0.5 {
                2.0 * (x * x)
            } else {
                let d = 1.0 - x;
                1.0 - 2.0 * (d * d)
            }
        }
        Hedge::Seldom => {
            if x <= 0.5 {
                (x / 2.0).sqrt()
            } else {
                1.0 - ((1.0 - x) / 2.0).sqrt()
            }
        }
        Hedge::Any => 1.0,
        // As Octave computes `y .^ hedge` and `height ^ (1 / hedge)` (libm `pow`).
        Hedge::Power(n) => x.powf(f64::from(n) / 10.0),
        Hedge::Root(n) => x.powf(1.0 / (f64::from(n) / 10.0)),
    }
}

/// Applies `hedges` (outermost first, as in the IR) to `x`, innermost first. fuzzylite: when the
/// innermost hedge is `any`, the membership is not even looked at.
#[inline]
pub fn hedges(list: &[Hedge], x: f64) -> f64 {
    let mut y = x;
    for h in list.iter().rev() {
        y = hedge(*h, y);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norms_match_their_formulas() {
        assert_eq!(tnorm(TNorm::Min, 0.3, 0.6), 0.3);
        assert_eq!(tnorm(TNorm::Prod, 0.5, 0.5), 0.25);
        assert_eq!(tnorm(TNorm::BoundedDiff, 0.5, 0.4), 0.0);
        assert!((tnorm(TNorm::BoundedDiff, 0.7, 0.6) - 0.3).abs() < 1e-15);
        assert_eq!(tnorm(TNorm::DrasticProd, 1.0, 0.4), 0.4);
        assert_eq!(tnorm(TNorm::DrasticProd, 0.9, 0.4), 0.0);
        assert_eq!(tnorm(TNorm::NilpotentMin, 0.6, 0.5), 0.5);
        assert_eq!(tnorm(TNorm::NilpotentMin, 0.5, 0.5), 0.0);
        assert_eq!(tnorm(TNorm::HamacherProd, 0.0, 0.0), 0.0);
        assert!((tnorm(TNorm::HamacherProd, 0.5, 0.5) - 1.0 / 3.0).abs() < 1e-15);
        assert!((tnorm(TNorm::EinsteinProd, 0.5, 0.5) - 0.2).abs() < 1e-15);
        assert_eq!(snorm(SNorm::Max, 0.3, 0.6), 0.6);
        assert_eq!(snorm(SNorm::ProbSum, 0.5, 0.5), 0.75);
        assert_eq!(snorm(SNorm::BoundedSum, 0.7, 0.6), 1.0);
        assert_eq!(snorm(SNorm::NormalizedSum, 0.75, 0.75), 1.0);
        assert_eq!(snorm(SNorm::NormalizedSum, 0.25, 0.25), 0.5);
        assert_eq!(snorm(SNorm::DrasticSum, 0.0, 0.4), 0.4);
        assert_eq!(snorm(SNorm::DrasticSum, 0.1, 0.4), 1.0);
        assert_eq!(snorm(SNorm::NilpotentMax, 0.3, 0.4), 0.4);
        assert_eq!(snorm(SNorm::NilpotentMax, 0.6, 0.4), 1.0);
        assert!((snorm(SNorm::EinsteinSum, 0.5, 0.5) - 0.8).abs() < 1e-15);
        assert!((snorm(SNorm::HamacherSum, 0.5, 0.5) - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(snorm(SNorm::HamacherSum, 1.0, 1.0), 1.0);
        assert_eq!(snorm(SNorm::Sum, 0.75, 0.75), 1.5);
    }

    #[test]
    fn min_max_propagate_nan() {
        assert!(nmin(f64::NAN, 0.0).is_nan());
        assert!(nmax(0.0, f64::NAN).is_nan());
        assert!(tnorm(TNorm::Min, f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn hedges_apply_innermost_first() {
        assert_eq!(hedges(&[Hedge::Not, Hedge::Very], 0.5), 0.75);
        assert_eq!(hedges(&[Hedge::Very, Hedge::Not], 0.5), 0.25);
        assert_eq!(hedges(&[Hedge::Extremely], 0.25), 0.125);
        assert_eq!(hedges(&[Hedge::Extremely], 0.75), 0.875);
        assert_eq!(hedges(&[Hedge::Seldom], 0.5), 0.5);
        assert_eq!(hedges(&[Hedge::Somewhat], 0.25), 0.5);
        assert_eq!(hedges(&[Hedge::Any], f64::NAN), 1.0);
        assert_eq!(hedges(&[Hedge::Power(30)], 0.5), 0.125);
        assert_eq!(hedges(&[Hedge::Not, Hedge::Power(30)], 0.5), 0.875);
        assert_eq!(hedges(&[Hedge::Root(30)], 0.125), 0.125f64.powf(1.0 / 3.0));
        assert!((hedges(&[Hedge::Root(40)], 0.0625) - 0.5).abs() < 1e-15);
    }
}
