//! The least-squares fits of every stage, on the `levenberg-marquardt` crate (MINPACK's
//! trust-region Levenberg–Marquardt): a residual function of a parameter vector, a
//! forward-difference Jacobian (its columns evaluated in parallel), and the standard errors
//! from the Jacobian at the solution.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rayon::prelude::*;

/// What a fit found.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The parameters at the solution.
    pub params: Vec<f64>,
    /// Their standard errors: √diag(s² (JᵀJ)⁻¹), s² the residual variance (∞ where JᵀJ is
    /// singular).
    pub se: Vec<f64>,
    /// Root mean square of the residuals at the solution.
    pub rms: f64,
    /// Residual evaluations (Jacobian columns included).
    pub evaluations: usize,
    /// Whether the minimiser stopped on a convergence criterion.
    pub converged: bool,
}

struct Problem<'a, F: Fn(&[f64]) -> Vec<f64> + Sync> {
    f: &'a F,
    x: DVector<f64>,
    r: Vec<f64>,
    steps: &'a [f64],
    evals: std::cell::Cell<usize>,
    on_eval: &'a (dyn Fn(usize, f64) + Sync),
}

impl<F: Fn(&[f64]) -> Vec<f64> + Sync> LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, F> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
        self.r = (self.f)(x.as_slice());
        self.evals.set(self.evals.get() + 1);
        let cost = self.r.iter().map(|v| v * v).sum::<f64>();
        (self.on_eval)(self.evals.get(), cost);
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.r
            .iter()
            .all(|v| v.is_finite())
            .then(|| DVector::from_column_slice(&self.r))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let n = self.x.len();
        let m = self.r.len();
        let base = self.x.as_slice().to_vec();
        let (f, steps, r0) = (self.f, self.steps, &self.r);
        let cols: Vec<Vec<f64>> = (0..n)
            .into_par_iter()
            .map(|j| {
                let mut xp = base.clone();
                xp[j] += steps[j];
                let rp = f(&xp);
                rp.iter().zip(r0).map(|(a, b)| (a - b) / steps[j]).collect()
            })
            .collect();
        self.evals.set(self.evals.get() + n);
        let mut jac = DMatrix::zeros(m, n);
        for (j, col) in cols.iter().enumerate() {
            if col.len() != m {
                return None;
            }
            for (i, v) in col.iter().enumerate() {
                jac[(i, j)] = *v;
            }
        }
        jac.iter().all(|v| v.is_finite()).then_some(jac)
    }
}

/// Minimises Σ f(x)² from `x0`, with forward-difference steps `steps` (one per parameter);
/// `on_eval(evaluations, cost)` is called after each residual evaluation (progress).
pub fn fit<F: Fn(&[f64]) -> Vec<f64> + Sync>(
    f: &F,
    x0: &[f64],
    steps: &[f64],
    on_eval: &(dyn Fn(usize, f64) + Sync),
) -> Fit {
    let r0 = f(x0);
    let problem = Problem {
        f,
        x: DVector::from_column_slice(x0),
        r: r0,
        steps,
        evals: std::cell::Cell::new(1),
        on_eval,
    };
    let (problem, report) = LevenbergMarquardt::new()
        .with_patience(60)
        .with_stepbound(1.0)
        .minimize(problem);
    let x = problem.x.as_slice().to_vec();
    let r = problem.r.clone();
    let m = r.len();
    let n = x.len();
    let ssr: f64 = r.iter().map(|v| v * v).sum();
    let se = match problem.jacobian() {
        Some(jac) if m > n => {
            let s2 = ssr / (m - n) as f64;
            let jtj = jac.transpose() * &jac;
            match jtj.try_inverse() {
                Some(inv) => (0..n).map(|i| (s2 * inv[(i, i)]).max(0.0).sqrt()).collect(),
                None => vec![f64::INFINITY; n],
            }
        }
        _ => vec![f64::INFINITY; n],
    };
    Fit {
        params: x,
        se,
        rms: (ssr / m.max(1) as f64).sqrt(),
        evaluations: problem.evals.get(),
        converged: report.termination.was_successful(),
    }
}
