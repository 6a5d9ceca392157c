//! f64 membership functions, used at build time to tabulate terms (never at run time).
//!
//! The formulas are those of `crate::ir::Shape`'s docs (fuzzylite's definitions), so the tables
//! sample the same functions the f64 interpreter evaluates.

use crate::ir::{Shape, Value};

/// A shape whose parameters are all literals, or the name of what is not.
pub(crate) fn consts(values: &[Value]) -> Option<Vec<f64>> {
    values.iter().map(|v| v.as_const()).collect()
}

fn sigmoid(x: f64, inflection: f64, slope: f64) -> f64 {
    1.0 / (1.0 + (-slope * (x - inflection)).exp())
}

fn gauss(x: f64, mean: f64, sigma: f64) -> f64 {
    (-(x - mean) * (x - mean) / (2.0 * sigma * sigma)).exp()
}

fn pwl(points: &[(f64, f64)], x: f64) -> f64 {
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return 0.0;
    };
    if x <= first.0 {
        return first.1;
    }
    if x >= last.0 {
        return last.1;
    }
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x >= x0 && x <= x1 {
            if x1 == x0 {
                return y1;
            }
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
        }
    }
    last.1
}

fn s_shape(x: f64, start: f64, end: f64) -> f64 {
    if x <= start {
        0.0
    } else if x <= 0.5 * (start + end) {
        2.0 * ((x - start) / (end - start)).powi(2)
    } else if x < end {
        1.0 - 2.0 * ((x - end) / (end - start)).powi(2)
    } else {
        1.0
    }
}

/// μ(x) before height scaling; `None` for shapes the code generator cannot tabulate.
pub(crate) fn membership(shape: &Shape, x: f64) -> Option<f64> {
    Some(match shape {
        Shape::Points { points } => {
            let pts: Option<Vec<(f64, f64)>> = points
                .iter()
                .map(|(a, b)| Some((a.as_const()?, b.as_const()?)))
                .collect();
            pwl(&pts?, x)
        }
        Shape::Discrete { points } => pwl(points, x),
        Shape::Singleton { x: at } => f64::from(u8::from(x == at.as_const()?)),
        Shape::Singletons { points } => points
            .iter()
            .filter(|p| p.0 == x)
            .map(|p| p.1)
            .fold(0.0, f64::max),
        Shape::Triangle { a, b, c } => {
            let [a, b, c] = consts(&[*a, *b, *c])?[..] else {
                return None;
            };
            if x < a || x > c {
                0.0
            } else if x == b {
                1.0
            } else if x < b {
                (x - a) / (b - a)
            } else {
                (c - x) / (c - b)
            }
        }
        Shape::Trapezoid { a, b, c, d } => {
            let [a, b, c, d] = consts(&[*a, *b, *c, *d])?[..] else {
                return None;
            };
            if x < a || x > d {
                0.0
            } else if x < b {
                if b == a { 1.0 } else { (x - a) / (b - a) }
            } else if x <= c {
                1.0
            } else if d == c {
                1.0
            } else {
                (d - x) / (d - c)
            }
        }
        Shape::Rectangle { start, end } => f64::from(u8::from(x >= *start && x <= *end)),
        Shape::Gaussian { mean, sigma } => gauss(x, mean.as_const()?, sigma.as_const()?),
        Shape::GaussianProduct {
            mean1,
            sigma1,
            mean2,
            sigma2,
        } => {
            let a = if x < *mean1 {
                gauss(x, *mean1, *sigma1)
            } else {
                1.0
            };
            let b = if x > *mean2 {
                gauss(x, *mean2, *sigma2)
            } else {
                1.0
            };
            a * b
        }
        Shape::Bell {
            center,
            width,
            slope,
        } => {
            let [c, w, s] = consts(&[*center, *width, *slope])?[..] else {
                return None;
            };
            1.0 / (1.0 + ((x - c) / w).abs().powf(2.0 * s))
        }
        Shape::Sigmoid { inflection, slope } => {
            sigmoid(x, inflection.as_const()?, slope.as_const()?)
        }
        Shape::SigmoidDifferenceJ {
            slope1,
            inflection1,
            slope2,
            inflection2,
        } => {
            (sigmoid(x, *inflection1, *slope1) - sigmoid(x, *inflection2, *slope2)).clamp(0.0, 1.0)
        }
        Shape::SigmoidDifference {
            left,
            rising,
            falling,
            right,
        } => (sigmoid(x, *left, *rising) - sigmoid(x, *right, *falling)).abs(),
        Shape::SigmoidProduct {
            left,
            rising,
            falling,
            right,
        } => sigmoid(x, *left, *rising) * sigmoid(x, *right, *falling),
        Shape::Cosine { center, width } => {
            let [c, w] = consts(&[*center, *width])?[..] else {
                return None;
            };
            if x < c - 0.5 * w || x > c + 0.5 * w {
                0.0
            } else {
                0.5 * (1.0 + (2.0 * std::f64::consts::PI / w * (x - c)).cos())
            }
        }
        Shape::Spike { center, width } => (-(10.0 / width * (x - center)).abs()).exp(),
        Shape::Ramp { start, end } => {
            if start == end {
                0.0
            } else if start < end {
                ((x - start) / (end - start)).clamp(0.0, 1.0)
            } else {
                ((start - x) / (start - end)).clamp(0.0, 1.0)
            }
        }
        Shape::SShape { start, end } => s_shape(x, *start, *end),
        Shape::ZShape { start, end } => 1.0 - s_shape(x, *start, *end),
        Shape::PiShape {
            bottom_left,
            top_left,
            top_right,
            bottom_right,
        } => s_shape(x, *bottom_left, *top_left) * (1.0 - s_shape(x, *top_right, *bottom_right)),
        Shape::Binary { .. }
        | Shape::Concave { .. }
        | Shape::Arc { .. }
        | Shape::SemiEllipse { .. }
        | Shape::Constant { .. }
        | Shape::Linear { .. }
        | Shape::Function { .. } => return None,
    })
}

/// The exact breakpoints of a piecewise-linear shape, `None` for smooth ones.
pub(crate) fn breakpoints(shape: &Shape) -> Option<Vec<(f64, f64)>> {
    Some(match shape {
        Shape::Points { points } => points
            .iter()
            .map(|(a, b)| Some((a.as_const()?, b.as_const()?)))
            .collect::<Option<_>>()?,
        Shape::Discrete { points } => points.clone(),
        Shape::Triangle { a, b, c } => {
            let [a, b, c] = consts(&[*a, *b, *c])?[..] else {
                return None;
            };
            vec![(a, 0.0), (b, 1.0), (c, 0.0)]
        }
        Shape::Trapezoid { a, b, c, d } => {
            let [a, b, c, d] = consts(&[*a, *b, *c, *d])?[..] else {
                return None;
            };
            vec![(a, 0.0), (b, 1.0), (c, 1.0), (d, 0.0)]
        }
        Shape::Rectangle { start, end } => {
            vec![(*start, 0.0), (*start, 1.0), (*end, 1.0), (*end, 0.0)]
        }
        Shape::Ramp { start, end } if start < end => vec![(*start, 0.0), (*end, 1.0)],
        Shape::Ramp { start, end } if start > end => vec![(*end, 1.0), (*start, 0.0)],
        _ => return None,
    })
}

/// Name of a shape for diagnostics.
pub(crate) fn name(shape: &Shape) -> &'static str {
    match shape {
        Shape::Points { .. } => "points",
        Shape::Singleton { .. } => "singleton",
        Shape::Singletons { .. } => "SINGLETONS",
        Shape::Discrete { .. } => "Discrete",
        Shape::Triangle { .. } => "TRIAN",
        Shape::Trapezoid { .. } => "TRAPE",
        Shape::Rectangle { .. } => "Rectangle",
        Shape::Gaussian { .. } => "GAUSS",
        Shape::GaussianProduct { .. } => "GAUSS2",
        Shape::Bell { .. } => "GBELL",
        Shape::Sigmoid { .. } => "SIGM",
        Shape::SigmoidDifferenceJ { .. } => "DSIGM",
        Shape::SigmoidDifference { .. } => "SigmoidDifference",
        Shape::SigmoidProduct { .. } => "SigmoidProduct",
        Shape::Cosine { .. } => "COSINE",
        Shape::PiShape { .. } => "PiShape",
        Shape::Spike { .. } => "Spike",
        Shape::Binary { .. } => "Binary",
        Shape::Concave { .. } => "Concave",
        Shape::Ramp { .. } => "Ramp",
        Shape::SShape { .. } => "SShape",
        Shape::ZShape { .. } => "ZShape",
        Shape::Arc { .. } => "Arc",
        Shape::SemiEllipse { .. } => "SemiEllipse",
        Shape::Constant { .. } => "Constant",
        Shape::Linear { .. } => "Linear (Takagi-Sugeno)",
        Shape::Function { .. } => "FUNCTION",
    }
}
