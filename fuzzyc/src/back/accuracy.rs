//! The measured error bound of the fixed-point controller against the f64 interpreter (the
//! oracle) at the same resolution, on a dense grid of the inputs' ranges.

use super::fixed::{FixedEngine, GenOptions};
use crate::diag::Diagnostic;
use crate::interp::{Engine, EngineOptions};
use crate::ir::FunctionBlock;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

/// Grid points per measurement: at least this many.
pub const GRID_POINTS: usize = 100_000;

/// The worst error of one output.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputError {
    /// The output variable.
    pub name: String,
    /// Max |fixed − f64| in the output's units.
    pub max_abs: f64,
    /// The same as a fraction of the output's range.
    pub max_rel: f64,
    /// Where it occurs (the inputs, as the fixed engine saw them).
    pub at: Vec<f64>,
}

/// The result of [`measure`].
#[derive(Debug, Clone, PartialEq)]
pub struct Accuracy {
    /// Points evaluated.
    pub points: usize,
    /// Points per input axis of the grid; 0 when the inputs were too many for a grid of at
    /// least two points per axis and the points are a seeded random sample instead.
    pub per_axis: usize,
    /// Per output.
    pub outputs: Vec<OutputError>,
}

/// Evaluates both engines on a grid of ≥ [`GRID_POINTS`] points spanning every input's
/// RANGE (inputs rounded to the fixed type first, so both see the same values), rows in
/// order on one engine each. With more inputs than a grid of two points per axis can cover
/// in [`GRID_POINTS`] (17 or more), the points are the grid's two corners and a seeded
/// uniform sample of the ranges instead (2^n points would never finish).
pub fn measure(block: &FunctionBlock, options: &GenOptions) -> Result<Accuracy, Vec<Diagnostic>> {
    measure_on(block, options, GRID_POINTS)
}

/// [`measure`] on at least `min_points` points (a grid, or the sample beyond 2^inputs).
pub fn measure_on(
    block: &FunctionBlock,
    options: &GenOptions,
    min_points: usize,
) -> Result<Accuracy, Vec<Diagnostic>> {
    let mut fixed = FixedEngine::new(block, options)?;
    let tables = fixed.tables().clone();
    let mut oracle = Engine::new(
        block,
        &EngineOptions {
            semantics: options.semantics.unwrap_or_default(),
            resolution: Some(tables.resolution),
        },
    )
    .map_err(|errs| errs.into_iter().map(Diagnostic::from).collect::<Vec<_>>())?;
    let fx = options.fixed;
    let ranges: Vec<(f64, f64)> = tables
        .input_vars
        .iter()
        .map(|&v| {
            block.variables[v]
                .range
                .map_or((-1.0, 1.0), |r| (r.min, r.max))
        })
        .collect();
    let spans: Vec<f64> = tables
        .outputs
        .iter()
        .map(|o| (o.span as f64 * fx.lsb()).max(f64::MIN_POSITIVE))
        .collect();
    let n_in = ranges.len();
    let grid = (2usize)
        .checked_pow(n_in as u32)
        .is_some_and(|p| p <= min_points);
    let per_axis = if n_in == 0 {
        1
    } else if grid {
        let mut k = (min_points as f64).powf(1.0 / n_in as f64).floor() as usize;
        while k.checked_pow(n_in as u32).is_some_and(|p| p < min_points) {
            k += 1;
        }
        k.max(2)
    } else {
        0
    };
    let points = if grid {
        per_axis.pow(n_in as u32)
    } else {
        min_points
    };
    let mut sample = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut outputs: Vec<OutputError> = tables
        .output_vars
        .iter()
        .map(|&v| OutputError {
            name: block.variables[v].name.clone(),
            max_abs: 0.0,
            max_rel: 0.0,
            at: Vec::new(),
        })
        .collect();
    let mut x = vec![0.0; n_in];
    let (mut a, mut b) = (vec![0.0; outputs.len()], vec![0.0; outputs.len()]);
    for p in 0..points {
        let mut rest = p;
        for (d, xd) in x.iter_mut().enumerate().rev() {
            let (lo, hi) = ranges[d];
            let t = if grid {
                let i = rest % per_axis;
                rest /= per_axis;
                i as f64 / (per_axis - 1) as f64
            } else if p < 2 {
                p as f64
            } else {
                sample.random::<f64>()
            };
            *xd = fx.from_raw(fx.to_raw(lo + (hi - lo) * t));
        }
        fixed.evaluate(&x, &mut a);
        oracle.evaluate(&x, &mut b);
        for (k, out) in outputs.iter_mut().enumerate() {
            let err = if b[k].is_finite() {
                (a[k] - b[k]).abs()
            } else {
                f64::INFINITY
            };
            if err > out.max_abs {
                out.max_abs = err;
                out.max_rel = err / spans[k];
                out.at = x.clone();
            }
        }
    }
    Ok(Accuracy {
        points,
        per_axis,
        outputs,
    })
}
