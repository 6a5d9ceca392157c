//! Membership functions, exactly as each peer computes them.
//!
//! The `fuzzylite` and `iec` profiles use pyfuzzylite 8.0.6's expressions (operation for
//! operation, so results agree to the last bit wherever numpy does not reorder a sum); the
//! `jfuzzylogic` profile uses jFuzzyLogic 3.3's, which differ in rounding (e.g. the falling edge
//! of a triangle is `1 − (x − b)/(c − b)` there and `(c − x)/(c − b)` in fuzzylite).

use crate::ir::{BinOp, Expr, Func, Semantics, Shape, Value};
use std::f64::consts::PI;

/// Reads shape parameters and formula variables from the engine's current variable values.
#[inline]
pub fn val(v: Value, values: &[f64]) -> f64 {
    match v {
        Value::Const(c) => c,
        Value::Var(h) => values[h.index()],
    }
}

/// True when the shape's parameters are all literals, so its samples can be tabulated.
pub fn is_constant(shape: &Shape) -> bool {
    let c = |v: &Value| matches!(v, Value::Const(_));
    match shape {
        Shape::Points { points } => points.iter().all(|(x, y)| c(x) && c(y)),
        Shape::Singleton { x } => c(x),
        Shape::Triangle { a, b, c: cc } => c(a) && c(b) && c(cc),
        Shape::Trapezoid { a, b, c: cc, d } => c(a) && c(b) && c(cc) && c(d),
        Shape::Gaussian { mean, sigma } => c(mean) && c(sigma),
        Shape::Bell {
            center,
            width,
            slope,
        } => c(center) && c(width) && c(slope),
        Shape::Sigmoid { inflection, slope } => c(inflection) && c(slope),
        Shape::Cosine { center, width } => c(center) && c(width),
        Shape::Linear { .. } | Shape::Function { .. } => false,
        _ => true,
    }
}

/// fuzzylite's `SShape` (without height).
pub(super) fn s_shape(s: f64, e: f64, x: f64) -> f64 {
    if x <= s {
        0.0
    } else if x <= 0.5 * (s + e) {
        let t = (x - s) / (e - s);
        2.0 * (t * t)
    } else if x < e {
        let t = (x - e) / (e - s);
        1.0 - 2.0 * (t * t)
    } else {
        1.0
    }
}

/// fuzzylite's `ZShape` (without height).
pub(super) fn z_shape(s: f64, e: f64, x: f64) -> f64 {
    if x <= s {
        1.0
    } else if x < 0.5 * (s + e) {
        let t = (x - s) / (e - s);
        1.0 - 2.0 * (t * t)
    } else if x < e {
        let t = (x - e) / (e - s);
        2.0 * (t * t)
    } else {
        0.0
    }
}

#[inline]
fn sigmoid(i: f64, s: f64, x: f64) -> f64 {
    1.0 / (1.0 + (-s * (x - i)).exp())
}

#[inline]
pub(super) fn gaussian(m: f64, sd: f64, x: f64) -> f64 {
    let d = x - m;
    (-(d * d) / (2.0 * (sd * sd))).exp()
}

/// numpy's `interp` (what fuzzylite's `Discrete` calls).
fn np_interp(points: &[(f64, f64)], x: f64) -> f64 {
    let n = points.len();
    if n == 0 {
        return f64::NAN;
    }
    if x.is_nan() {
        return f64::NAN;
    }
    if x < points[0].0 {
        return points[0].1;
    }
    if x > points[n - 1].0 {
        return points[n - 1].1;
    }
    if x == points[n - 1].0 {
        return points[n - 1].1;
    }
    // j with xp[j] <= x < xp[j+1]
    let j = points.partition_point(|p| p.0 <= x) - 1;
    let (x0, y0) = points[j];
    let (x1, y1) = points[j + 1];
    let slope = (y1 - y0) / (x1 - x0);
    let mut r = slope * (x - x0) + y0;
    if r.is_nan() {
        r = slope * (x - x1) + y1;
        if r.is_nan() && y0 == y1 {
            r = y0;
        }
    }
    r
}

/// jFuzzyLogic's piecewise-linear membership (also used for IEC points in every profile).
fn points_membership(points: &[(Value, Value)], x: f64, values: &[f64]) -> f64 {
    let n = points.len();
    if n == 0 {
        return 0.0;
    }
    let px = |i: usize| val(points[i].0, values);
    let py = |i: usize| val(points[i].1, values);
    if x <= px(0) {
        return py(0);
    }
    if x > px(n - 1) {
        return py(n - 1);
    }
    for i in 1..n {
        if x <= px(i) {
            return py(i - 1) + (py(i) - py(i - 1)) * ((x - px(i - 1)) / (px(i) - px(i - 1)));
        }
    }
    f64::NAN
}

/// μ(x) of `shape` (before the term's height), for profile `sem`. `values` holds the current
/// value of every variable (for parameters and formulas that name one); a formula's own variable
/// `own` (fuzzylite's `x`) reads `x` instead.
pub fn membership(shape: &Shape, x: f64, values: &[f64], own: usize, sem: Semantics) -> f64 {
    let jfl = sem == Semantics::Jfuzzylogic;
    let v = |p: Value| val(p, values);
    let nan_guard = |y: f64| if x.is_nan() { f64::NAN } else { y };
    match shape {
        Shape::Points { points } => points_membership(points, x, values),
        Shape::Singleton { x: s } => {
            if x == v(*s) {
                1.0
            } else {
                nan_guard(0.0)
            }
        }
        Shape::Singletons { points } => {
            for &(px, py) in points {
                if px == x {
                    return py;
                }
            }
            nan_guard(0.0)
        }
        Shape::Discrete { points } => np_interp(points, x),
        Shape::Triangle { a, b, c } => {
            let (a, b, c) = (v(*a), v(*b), v(*c));
            if jfl {
                if x < a || x > c {
                    0.0
                } else if x == b {
                    1.0
                } else if x < b {
                    (x - a) / (b - a)
                } else {
                    1.0 - ((x - b) / (c - b))
                }
            } else if x.is_nan() {
                f64::NAN
            } else if x < a || x > c {
                0.0
            } else if x == b || (a == f64::NEG_INFINITY && x < b) || (c == f64::INFINITY && x > b) {
                1.0
            } else if x < b {
                (x - a) / (b - a)
            } else {
                (c - x) / (c - b)
            }
        }
        Shape::Trapezoid { a, b, c, d } => {
            let (a, b, c, d) = (v(*a), v(*b), v(*c), v(*d));
            if jfl {
                if x < a || x > d {
                    0.0
                } else if x >= b && x <= c {
                    1.0
                } else if x < b {
                    (x - a) / (b - a)
                } else {
                    1.0 - ((x - c) / (d - c))
                }
            } else if x.is_nan() {
                f64::NAN
            } else if x < a || x > d {
                0.0
            } else if (b <= x && x <= c)
                || (a == f64::NEG_INFINITY && x < b)
                || (d == f64::INFINITY && x > c)
            {
                1.0
            } else if x < b {
                (x - a) / (b - a)
            } else if x > c {
                (d - x) / (d - c)
            } else {
                f64::NAN
            }
        }
        Shape::Rectangle { start, end } => {
            let (s, e) = (start.min(*end), start.max(*end));
            nan_guard(if s <= x && x <= e { 1.0 } else { 0.0 })
        }
        Shape::Gaussian { mean, sigma } => {
            let (m, sd) = (v(*mean), v(*sigma));
            if jfl {
                (-((x - m) * (x - m)) / (2.0 * sd * sd)).exp()
            } else {
                gaussian(m, sd, x)
            }
        }
        Shape::GaussianProduct {
            mean1,
            sigma1,
            mean2,
            sigma2,
        } => {
            let a = if x < *mean1 {
                gaussian(*mean1, *sigma1, x)
            } else {
                1.0
            };
            let b = if x > *mean2 {
                gaussian(*mean2, *sigma2, x)
            } else {
                1.0
            };
            nan_guard(a * b)
        }
        Shape::Bell {
            center,
            width,
            slope,
        } => {
            let (c, w, s) = (v(*center), v(*width), v(*slope));
            if jfl {
                let t = ((x - c) / w).abs().powf(2.0 * s);
                1.0 / (1.0 + t)
            } else {
                nan_guard(1.0 / (1.0 + ((x - c) / w).abs().powf(2.0 * s)))
            }
        }
        Shape::Sigmoid { inflection, slope } => sigmoid(v(*inflection), v(*slope), x),
        Shape::SigmoidDifferenceJ {
            slope1,
            inflection1,
            slope2,
            inflection2,
        } => {
            let y = sigmoid(*inflection1, *slope1, x) - sigmoid(*inflection2, *slope2, x);
            if y.is_nan() { y } else { y.clamp(0.0, 1.0) }
        }
        Shape::SigmoidDifference {
            left,
            rising,
            falling,
            right,
        } => {
            let a = sigmoid(*left, *rising, x);
            let b = sigmoid(*right, *falling, x);
            if sem == Semantics::Octave {
                // The toolkit's `dsigmf`: max(0, min(1, s1 − s2)); fis.c and fuzzylite take
                // |s1 − s2|.
                nan_guard((a - b).clamp(0.0, 1.0))
            } else {
                nan_guard((a - b).abs())
            }
        }
        Shape::SigmoidProduct {
            left,
            rising,
            falling,
            right,
        } => {
            let a = sigmoid(*left, *rising, x);
            let b = sigmoid(*right, *falling, x);
            nan_guard(a * b)
        }
        Shape::Cosine { center, width } => {
            let (c, w) = (v(*center), v(*width));
            if jfl {
                let half = w / 2.0;
                if x < c - half || x > c + half {
                    0.0
                } else {
                    0.5 * (1.0 + ((x - c) / half * PI).cos())
                }
            } else if x.is_nan() {
                f64::NAN
            } else if x.is_finite() && x >= c - 0.5 * w && x <= c + 0.5 * w {
                0.5 * (1.0 + (2.0 / w * PI * (x - c)).cos())
            } else {
                0.0
            }
        }
        Shape::PiShape {
            bottom_left,
            top_left,
            top_right,
            bottom_right,
        } => nan_guard(s_shape(*bottom_left, *top_left, x) * z_shape(*top_right, *bottom_right, x)),
        Shape::Spike { center, width } => nan_guard((-(10.0 / width * (x - center)).abs()).exp()),
        Shape::Binary { start, direction } => {
            let right = *direction > *start && x >= *start;
            let left = *direction < *start && x <= *start;
            nan_guard(if right || left { 1.0 } else { 0.0 })
        }
        Shape::Concave { inflection, end } => {
            let (i, e) = (*inflection, *end);
            nan_guard(if i <= e && x < e {
                (e - i) / (2.0 * e - i - x)
            } else if i >= e && x > e {
                (i - e) / (i - 2.0 * e + x)
            } else {
                1.0
            })
        }
        Shape::Ramp { start, end } => {
            let (s, e) = (*start, *end);
            let inc = s < e;
            let dec = s > e;
            if x.is_nan() || inc == dec {
                return f64::NAN;
            }
            if inc && e > x && x > s {
                (x - s) / (e - s)
            } else if dec && e < x && x < s {
                (s - x) / (s - e)
            } else if (inc && x >= e) || (dec && x <= e) {
                1.0
            } else {
                0.0
            }
        }
        Shape::SShape { start, end } => nan_guard(s_shape(*start, *end, x)),
        Shape::ZShape { start, end } => nan_guard(z_shape(*start, *end, x)),
        Shape::Arc { start, end } => {
            let (s, e) = (*start, *end);
            let r = e - s;
            let c = s + r;
            let left = s > e;
            let right = s < e;
            nan_guard(
                if (left && c <= x && x <= s) || (right && s <= x && x <= c) {
                    let d = x - c;
                    (r * r - d * d).sqrt() / r.abs()
                } else if (left && x < e) || (right && x > e) {
                    1.0
                } else {
                    0.0
                },
            )
        }
        Shape::SemiEllipse { start, end } => {
            let (s, e) = (start.min(*end), start.max(*end));
            let r = (e - s) / 2.0;
            let c = s + r;
            nan_guard(if x >= s && x <= e {
                let d = x - c;
                (r * r - d * d).sqrt() / r
            } else {
                0.0
            })
        }
        Shape::Constant { value } => *value,
        Shape::Linear {
            coefficients,
            constant,
        } => linear(coefficients, *constant, values),
        Shape::Function { expr } => eval_expr(expr, values, Some((own, x))),
    }
}

/// Σ cᵢ·inputᵢ + constant, over the first `coefficients.len()` variables (the inputs, which come
/// first in the variable arena).
pub fn linear(coefficients: &[f64], constant: f64, values: &[f64]) -> f64 {
    let mut s = 0.0;
    for (c, x) in coefficients.iter().zip(values) {
        s += c * x;
    }
    s + constant
}

/// fuzzylite's `tsukamoto(y)`: the x where the monotonic term reaches degree `y`.
pub fn tsukamoto(shape: &Shape, h: f64, y: f64, values: &[f64]) -> f64 {
    match shape {
        Shape::Arc { start, end } => {
            let (s, e) = (*start, *end);
            let r = e - s;
            let c = s + r;
            let sign = if s < e { -1.0 } else { 1.0 };
            let t = y * r / h;
            c + sign * (r * r - t * t).sqrt()
        }
        Shape::Concave { inflection, end } => h * (inflection - end) / y + 2.0 * end - inflection,
        Shape::Ramp { start, end } => start + (end - start) * y / h,
        Shape::Sigmoid { inflection, slope } => {
            let (i, s) = (val(*inflection, values), val(*slope, values));
            i + (h / y - 1.0).ln() / -s
        }
        Shape::SShape { start, end } => {
            let (s, e) = (*start, *end);
            if y <= h / 2.0 {
                s + (e - s) * (y / (2.0 * h)).sqrt()
            } else {
                e - (e - s) * ((h - y) / (2.0 * h)).sqrt()
            }
        }
        Shape::ZShape { start, end } => {
            let (s, e) = (*start, *end);
            if y <= h / 2.0 {
                e - (e - s) * (y / (2.0 * h)).sqrt()
            } else {
                s + (e - s) * ((h - y) / (2.0 * h)).sqrt()
            }
        }
        _ => f64::NAN,
    }
}

/// jFuzzyLogic's estimate of a term's universe, used when an output has no `RANGE`.
pub fn jfl_universe(shape: &Shape, values: &[f64]) -> Option<(f64, f64)> {
    let v = |p: Value| val(p, values);
    Some(match shape {
        Shape::Points { points } if !points.is_empty() => {
            (v(points[0].0), v(points[points.len() - 1].0))
        }
        Shape::Singleton { x } => (v(*x), v(*x)),
        Shape::Singletons { points } | Shape::Discrete { points } if !points.is_empty() => {
            let lo = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
            let hi = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
            (lo, hi)
        }
        Shape::Triangle { a, c, .. } => (v(*a), v(*c)),
        Shape::Trapezoid { a, d, .. } => (v(*a), v(*d)),
        Shape::Gaussian { mean, sigma } => {
            let (m, s) = (v(*mean), v(*sigma));
            (m - 4.0 * s, m + 4.0 * s)
        }
        Shape::GaussianProduct {
            mean1,
            sigma1,
            mean2,
            sigma2,
        } => (mean1 - 4.0 * sigma1, mean2 + 4.0 * sigma2),
        Shape::Bell {
            center,
            width,
            slope,
        } => {
            let delta = 999f64.powf(1.0 / (2.0 * v(*slope))) * v(*width);
            (v(*center) - delta, v(*center) + delta)
        }
        Shape::Sigmoid { inflection, slope } => {
            let (c, g) = (v(*inflection), v(*slope));
            (c - 9.0 / g.abs(), c + 9.0 / g.abs())
        }
        Shape::SigmoidDifferenceJ {
            slope1,
            inflection1,
            slope2,
            inflection2,
        } => (
            inflection1 - 9.0 / slope1.abs(),
            inflection2 + 9.0 / slope2.abs(),
        ),
        Shape::Cosine { center, width } => {
            let half = v(*width) / 2.0;
            (v(*center) - half, v(*center) + half)
        }
        _ => return None,
    })
}

/// Evaluates a `Function`/`FUNCTION` formula over the current variable values, with `own`
/// = `(variable, x)` overriding one of them (the term's argument). Never panics: a wrong arity
/// gives NaN.
pub fn eval_expr(e: &Expr, values: &[f64], own: Option<(usize, f64)>) -> f64 {
    match e {
        Expr::Num { value } => *value,
        Expr::Var { var } => match own {
            Some((v, x)) if v == var.index() => x,
            _ => values[var.index()],
        },
        Expr::Neg { arg } => -eval_expr(arg, values, own),
        Expr::Binary { op, lhs, rhs } => {
            let a = eval_expr(lhs, values, own);
            let b = eval_expr(rhs, values, own);
            match op {
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Mul => a * b,
                BinOp::Div => a / b,
                BinOp::Rem => a % b,
                BinOp::Pow => a.powf(b),
            }
        }
        Expr::Call { func, args } => {
            let a = |i: usize| args.get(i).map_or(f64::NAN, |x| eval_expr(x, values, own));
            let b2f = |b: bool| if b { 1.0 } else { 0.0 };
            // numpy isclose(rtol=0, atol=0, equal_nan=True), as fuzzylite compares.
            let eq = |x: f64, y: f64| x == y || (x.is_nan() && y.is_nan());
            match func {
                Func::Sin => a(0).sin(),
                Func::Cos => a(0).cos(),
                Func::Tan => a(0).tan(),
                Func::Asin => a(0).asin(),
                Func::Acos => a(0).acos(),
                Func::Atan => a(0).atan(),
                Func::Atan2 => a(0).atan2(a(1)),
                Func::Sinh => a(0).sinh(),
                Func::Cosh => a(0).cosh(),
                Func::Tanh => a(0).tanh(),
                Func::Exp => a(0).exp(),
                Func::Log => a(0).ln(),
                Func::Log10 => a(0).log10(),
                Func::Sqrt => a(0).sqrt(),
                Func::Abs => a(0).abs(),
                Func::Floor => a(0).floor(),
                Func::Ceil => a(0).ceil(),
                Func::Round => a(0).round(),
                Func::Pow => a(0).powf(a(1)),
                Func::Fmod => a(0) % a(1),
                Func::Min => super::norms::nmin(a(0), a(1)),
                Func::Max => super::norms::nmax(a(0), a(1)),
                Func::Eq => b2f(eq(a(0), a(1))),
                Func::Neq => b2f(!eq(a(0), a(1))),
                Func::Lt => b2f(a(0) < a(1)),
                Func::Le => b2f(a(0) <= a(1) || eq(a(0), a(1))),
                Func::Gt => b2f(a(0) > a(1)),
                Func::Ge => b2f(a(0) >= a(1) || eq(a(0), a(1))),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::Value::Const as C;

    const FL: Semantics = Semantics::Fuzzylite;
    const JF: Semantics = Semantics::Jfuzzylogic;

    #[test]
    fn triangle_edges_per_profile() {
        let t = Shape::Triangle {
            a: C(0.0),
            b: C(1.0),
            c: C(3.0),
        };
        assert_eq!(membership(&t, 0.5, &[], 0, FL), 0.5);
        assert_eq!(membership(&t, 2.0, &[], 0, FL), 0.5);
        assert_eq!(membership(&t, 1.0, &[], 0, JF), 1.0);
        assert_eq!(membership(&t, 3.5, &[], 0, JF), 0.0);
        // fuzzylite (c−x)/(c−b) vs jFuzzyLogic 1 − (x−b)/(c−b): different rounding.
        let x = 2.9;
        assert_eq!(membership(&t, x, &[], 0, FL), (3.0 - x) / 2.0);
        assert_eq!(membership(&t, x, &[], 0, JF), 1.0 - (x - 1.0) / 2.0);
        assert!(membership(&t, f64::NAN, &[], 0, FL).is_nan());
    }

    #[test]
    fn shoulders_with_infinite_feet() {
        let t = Shape::Trapezoid {
            a: C(f64::NEG_INFINITY),
            b: C(0.0),
            c: C(1.0),
            d: C(2.0),
        };
        assert_eq!(membership(&t, -1e300, &[], 0, FL), 1.0);
        assert_eq!(membership(&t, 1.5, &[], 0, FL), 0.5);
        assert_eq!(membership(&t, f64::INFINITY, &[], 0, FL), 0.0);
    }

    #[test]
    fn smooth_shapes() {
        let b = Shape::Bell {
            center: C(0.0),
            width: C(2.0),
            slope: C(1.0),
        };
        assert_eq!(membership(&b, 2.0, &[], 0, FL), 0.5);
        let g = Shape::Gaussian {
            mean: C(0.0),
            sigma: C(1.0),
        };
        assert_eq!(membership(&g, 0.0, &[], 0, FL), 1.0);
        let c = Shape::Cosine {
            center: C(0.0),
            width: C(2.0),
        };
        assert!((membership(&c, 0.5, &[], 0, FL) - 0.5).abs() < 1e-15);
        assert!((membership(&c, 0.5, &[], 0, JF) - 0.5).abs() < 1e-15);
        assert_eq!(membership(&c, 1.5, &[], 0, JF), 0.0);
        let s = Shape::SShape {
            start: 0.0,
            end: 2.0,
        };
        assert_eq!(membership(&s, 0.5, &[], 0, FL), 0.125);
        assert_eq!(membership(&s, 1.5, &[], 0, FL), 0.875);
        let z = Shape::ZShape {
            start: 0.0,
            end: 2.0,
        };
        assert_eq!(membership(&z, 0.5, &[], 0, FL), 0.875);
        let spike = Shape::Spike {
            center: 0.0,
            width: 10.0,
        };
        assert_eq!(membership(&spike, 0.0, &[], 0, FL), 1.0);
        let r = Shape::Ramp {
            start: 1.0,
            end: 0.0,
        };
        assert_eq!(membership(&r, 0.25, &[], 0, FL), 0.75);
        let d = Shape::Discrete {
            points: vec![(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)],
        };
        assert_eq!(membership(&d, 1.5, &[], 0, FL), 0.5);
        assert_eq!(membership(&d, 5.0, &[], 0, FL), 0.0);
        let p = Shape::Points {
            points: vec![(C(0.0), C(0.0)), (C(1.0), C(1.0))],
        };
        assert_eq!(membership(&p, -3.0, &[], 0, FL), 0.0);
        assert_eq!(membership(&p, 3.0, &[], 0, FL), 1.0);
        assert_eq!(membership(&p, 0.25, &[], 0, FL), 0.25);
        let arc = Shape::Arc {
            start: 0.0,
            end: 1.0,
        };
        assert_eq!(membership(&arc, 1.0, &[], 0, FL), 1.0);
        assert_eq!(membership(&arc, 0.0, &[], 0, FL), 0.0);
        let se = Shape::SemiEllipse {
            start: 0.0,
            end: 2.0,
        };
        assert_eq!(membership(&se, 1.0, &[], 0, FL), 1.0);
        let cv = Shape::Concave {
            inflection: 0.5,
            end: 1.0,
        };
        assert_eq!(membership(&cv, 0.5, &[], 0, FL), 0.5);
        assert_eq!(membership(&cv, 1.0, &[], 0, FL), 1.0);
    }

    #[test]
    fn tsukamoto_inverts_monotonic_terms() {
        for shape in [
            Shape::Ramp {
                start: 0.0,
                end: 2.0,
            },
            Shape::SShape {
                start: 0.0,
                end: 2.0,
            },
            Shape::ZShape {
                start: 0.0,
                end: 2.0,
            },
            Shape::Sigmoid {
                inflection: C(1.0),
                slope: C(3.0),
            },
            Shape::Concave {
                inflection: 0.5,
                end: 1.0,
            },
        ] {
            for y in [0.2, 0.5, 0.8] {
                let x = tsukamoto(&shape, 1.0, y, &[]);
                assert!(
                    (membership(&shape, x, &[], 0, FL) - y).abs() < 1e-12,
                    "{shape:?}"
                );
            }
        }
    }
}
