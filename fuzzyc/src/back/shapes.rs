//! f64 membership functions, used at build time to tabulate terms (never at run time).
//!
//! The formulas are the interpreter's, so the tables sample the functions the oracle evaluates.

use crate::interp;
use crate::ir::{Semantics, Shape, Value};

/// A shape whose parameters are all literals, or the name of what is not.
pub(crate) fn consts(values: &[Value]) -> Option<Vec<f64>> {
    values.iter().map(|v| v.as_const()).collect()
}

/// μ(x) before height scaling — the interpreter's own formula under the block's profile
/// `sem`, so the tables sample exactly what the oracle evaluates; `None` for shapes the code
/// generator cannot tabulate (Takagi-Sugeno outputs, formulas, variable parameters).
pub(crate) fn membership(shape: &Shape, x: f64, sem: Semantics) -> Option<f64> {
    let params: Vec<Value> = match shape {
        Shape::Points { points } => points.iter().flat_map(|&(a, b)| [a, b]).collect(),
        Shape::Singleton { x } => vec![*x],
        Shape::Triangle { a, b, c } => vec![*a, *b, *c],
        Shape::Trapezoid { a, b, c, d } => vec![*a, *b, *c, *d],
        Shape::Gaussian { mean, sigma } => vec![*mean, *sigma],
        Shape::Bell {
            center,
            width,
            slope,
        } => vec![*center, *width, *slope],
        Shape::Sigmoid { inflection, slope } => vec![*inflection, *slope],
        Shape::Cosine { center, width } => vec![*center, *width],
        Shape::Singletons { .. }
        | Shape::Discrete { .. }
        | Shape::Rectangle { .. }
        | Shape::GaussianProduct { .. }
        | Shape::SigmoidDifferenceJ { .. }
        | Shape::SigmoidDifference { .. }
        | Shape::SigmoidProduct { .. }
        | Shape::PiShape { .. }
        | Shape::Spike { .. }
        | Shape::Binary { .. }
        | Shape::Concave { .. }
        | Shape::Ramp { .. }
        | Shape::SShape { .. }
        | Shape::ZShape { .. }
        | Shape::Arc { .. }
        | Shape::SemiEllipse { .. } => Vec::new(),
        Shape::Constant { .. } | Shape::Linear { .. } | Shape::Function { .. } => return None,
    };
    consts(&params)?;
    Some(interp::membership(shape, x, &[], 0, sem))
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
