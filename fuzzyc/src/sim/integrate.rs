//! Time integration between control samples.
//!
//! The default is ROS34PW2 (Rang & Angermann 2005): a 4-stage, order-3, L-stable, stiffly
//! accurate Rosenbrock-W method with an embedded order-2 solution for step-size control. Why:
//! while the carriage sticks, the tanh friction map has the eigenvalue ≈ −F_s/(m v_eps) ≈ −1e6/s
//! (and the chambers near their dead volumes ≈ −1e4/s), so an explicit method would need
//! µs steps; an L-stable linearly implicit method damps those modes exactly and takes steps set
//! by the slow dynamics (pneumatic spring, spool lag) instead. Being a W-method it keeps its
//! order with an approximate Jacobian, so a cheap forward-difference Jacobian suffices: it is
//! evaluated at the start of a control period unless the last period took a single step (at
//! least every 8 periods), after 4 steps within a period, and when a step is rejected, with
//! columns of disjoint sparsity perturbed together (5 right-hand-side evaluations for the 7–8
//! active columns). `I − hγJ` (9×9) is factored by a small stack LU with constant loop
//! bounds. Each control period is integrated from sample to sample under its constant command,
//! so the zero-order hold introduces no error and the kinks at the samples are never stepped
//! over.
//!
//! Measured at the default `rtol = 1e-7`: 2–4 steps and 13–27 right-hand-side evaluations
//! per 1 ms period on the reference scenarios (the 2 s PID step: ~4600 steps, ~27 000
//! evaluations), against 8 million evaluations for RK4 at 1 µs; converged to < 1 µm also on
//! slow control cards (Ts = 5–20 ms).
//!
//! [`Method::Rk4`] (classical fixed-step Runge–Kutta) is the independent reference the tests
//! compare against; it needs `dt` ≲ 2 µs to stay stable while the carriage sticks.

use super::plant::{N, Plant, State};
use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};

/// Which integrator, with its accuracy knob.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Method {
    /// Adaptive ROS34PW2 with relative tolerance `rtol` (absolute tolerances are `rtol` times
    /// a typical magnitude of each state component).
    Ros34pw2 {
        /// Relative tolerance.
        rtol: f64,
    },
    /// Classical Runge–Kutta of order 4 with a fixed step of at most `dt` seconds.
    Rk4 {
        /// Step, s.
        dt: f64,
    },
}

/// Work counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations (Jacobian columns included).
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jacobians: u64,
}

/// Why integration stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// The step size fell below the smallest meaningful step.
    StepUnderflow {
        /// Time at which it happened, s.
        t: f64,
        /// The step, s.
        h: f64,
    },
    /// The state became NaN or infinite.
    NonFinite {
        /// Time at which it happened, s.
        t: f64,
    },
}

// ROS34PW2 coefficients (Hairer–Wanner form: α_ij, γ_ij, b, b̂).
const GAMMA: f64 = 4.358_665_215_084_59e-1;
const ALPHA: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [8.717_330_430_169_18e-1, 0.0, 0.0],
    [8.445_706_001_536_942e-1, -1.129_906_423_648_418_5e-1, 0.0],
    [0.0, 0.0, 1.0],
];
const GAMMA_OFF: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [-8.717_330_430_169_18e-1, 0.0, 0.0],
    [-9.033_805_701_304_408e-1, 5.418_067_238_809_533e-2, 0.0],
    [
        2.421_238_070_609_535e-1,
        -1.223_250_583_904_514_7,
        5.452_602_553_351_021e-1,
    ],
];
const B: [f64; 4] = [
    2.421_238_070_609_535e-1,
    -1.223_250_583_904_514_7,
    1.545_260_255_335_102,
    4.358_665_215_084_59e-1,
];
const B_HAT: [f64; 4] = [
    3.781_090_314_581_937e-1,
    -9.604_229_221_242_318e-2,
    0.5,
    2.179_332_607_542_295e-1,
];

type Mat = SMatrix<f64, N, N>;

/// Control periods a Jacobian is reused at most (while every period takes one step).
const JAC_MAX_AGE: u32 = 8;

/// Steps a Jacobian is used for at most.
const JAC_MAX_STEPS: u32 = 4;

/// Integrates a [`Plant`] from sample to sample; keeps the step size and Jacobian between calls.
#[derive(Debug, Clone)]
pub struct Integrator {
    method: Method,
    h: f64,
    jac: Mat,
    /// Whether `jac` was evaluated at the current state.
    jac_fresh: bool,
    have_jac: bool,
    /// Control periods since the Jacobian was evaluated.
    jac_age: u32,
    /// Steps accepted since the Jacobian was evaluated.
    jac_steps: u32,
    /// Whether the last period was done in one accepted step (the Jacobian may be reused).
    jac_reusable: bool,
    /// Work done so far.
    pub stats: Stats,
}

impl Integrator {
    /// A new integrator; `h0` is the first step tried.
    pub fn new(method: Method, h0: f64) -> Self {
        Self {
            method,
            h: h0,
            jac: Mat::zeros(),
            jac_fresh: false,
            have_jac: false,
            jac_age: 0,
            jac_steps: 0,
            jac_reusable: false,
            stats: Stats::default(),
        }
    }

    /// Advances `y` from `t0` to `t1` under the constant command `u`.
    pub fn advance(
        &mut self,
        plant: &Plant,
        y: &mut State,
        t0: f64,
        t1: f64,
        u: f64,
    ) -> Result<(), Failure> {
        match self.method {
            Method::Rk4 { dt } => self.advance_rk4(plant, y, t0, t1, u, dt),
            Method::Ros34pw2 { rtol } => self.advance_ros(plant, y, t0, t1, u, rtol),
        }
    }

    fn advance_rk4(
        &mut self,
        plant: &Plant,
        y: &mut State,
        t0: f64,
        t1: f64,
        u: f64,
        dt: f64,
    ) -> Result<(), Failure> {
        let n = ((t1 - t0) / dt).ceil().max(1.0) as usize;
        let h = (t1 - t0) / n as f64;
        for i in 0..n {
            let k1 = plant.rhs(y, u);
            let k2 = plant.rhs(&(*y + k1 * (0.5 * h)), u);
            let k3 = plant.rhs(&(*y + k2 * (0.5 * h)), u);
            let k4 = plant.rhs(&(*y + k3 * h), u);
            *y += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
            self.stats.steps += 1;
            self.stats.rhs_evals += 4;
            if !y.iter().all(|v| v.is_finite()) {
                return Err(Failure::NonFinite {
                    t: t0 + (i + 1) as f64 * h,
                });
            }
        }
        Ok(())
    }

    /// Forward-difference Jacobian, one right-hand-side evaluation per group of columns with
    /// disjoint rows. The row of the supply-air quadrature is left zero: nothing depends on
    /// it, and a W-method keeps its order with any approximate Jacobian.
    fn jacobian(&mut self, plant: &Plant, y: &State, f0: &State, u: f64) {
        let mut jac = Mat::zeros();
        for group in plant.column_groups() {
            let mut yp = *y;
            let mut delta = [0.0; N];
            for &j in *group {
                let d = f64::EPSILON.sqrt() * y[j].abs().max(plant.fd_floor[j]);
                yp[j] += d;
                delta[j] = yp[j] - y[j];
            }
            let fp = plant.rhs(&yp, u);
            self.stats.rhs_evals += 1;
            for &j in *group {
                for &r in plant.column_rows(j) {
                    jac[(r, j)] = (fp[r] - f0[r]) / delta[j];
                }
            }
        }
        self.stats.jacobians += 1;
        self.jac = jac;
        self.jac_fresh = true;
        self.have_jac = true;
        self.jac_age = 0;
        self.jac_steps = 0;
    }

    fn advance_ros(
        &mut self,
        plant: &Plant,
        y: &mut State,
        t0: f64,
        t1: f64,
        u: f64,
        rtol: f64,
    ) -> Result<(), Failure> {
        let span = t1 - t0;
        let h_min = 1e-13 * t1.abs().max(1e-3);
        let mut t = t0;
        let mut f0 = plant.rhs(y, u);
        self.stats.rhs_evals += 1;
        if !f0.iter().all(|v| v.is_finite()) {
            return Err(Failure::NonFinite { t });
        }
        // The Jacobian is kept across steps (a W-method keeps its order with any
        // approximation) and reused for the next period only while one step per period
        // sufficed; it is refreshed when a step is rejected, and at least every
        // JAC_MAX_AGE periods.
        if !self.have_jac || !self.jac_reusable || self.jac_age >= JAC_MAX_AGE {
            self.jacobian(plant, y, &f0, u);
        }
        self.jac_age += 1;
        let steps_before = self.stats.steps + self.stats.rejected;
        let atol = plant.scale * rtol;
        let mut h = self.h.min(span);
        while t < t1 {
            // Within a long period, a Jacobian older than a few steps is refreshed: a W-method
            // keeps its order with a stale one, but not its step sizes or its error estimate
            // through a stick–slip transition.
            if self.jac_steps >= JAC_MAX_STEPS {
                self.jacobian(plant, y, &f0, u);
            }
            let last = t + h >= t1 - 1e-12 * span;
            let h_step = if last { t1 - t } else { h };
            let (y_new, err) = self.ros_step(plant, y, &f0, u, h_step, rtol, &atol);
            let ok = err.is_finite() && y_new.iter().all(|v| v.is_finite());
            let fac = if ok {
                if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 5.0)
                }
            } else {
                0.1
            };
            if ok && err <= 1.0 {
                t = if last { t1 } else { t + h_step };
                *y = y_new;
                self.stats.steps += 1;
                self.jac_steps += 1;
                self.jac_fresh = false;
                // Do not let a short final step shrink the step proposed for the next period.
                h = if last {
                    (h_step * fac).max(h)
                } else {
                    h_step * fac
                };
                if t < t1 {
                    f0 = plant.rhs(y, u);
                    self.stats.rhs_evals += 1;
                }
            } else {
                self.stats.rejected += 1;
                h = h_step * fac.min(0.5);
                if h < h_min {
                    return Err(if ok {
                        Failure::StepUnderflow { t, h }
                    } else {
                        Failure::NonFinite { t }
                    });
                }
                if !self.jac_fresh {
                    self.jacobian(plant, y, &f0, u);
                }
            }
        }
        self.h = h;
        self.jac_reusable = self.stats.steps + self.stats.rejected == steps_before + 1;
        Ok(())
    }

    /// One ROS34PW2 step of size `h` from `y` (with `f0 = f(y)`); returns the new state and the
    /// scaled RMS norm of the local error estimate.
    #[allow(clippy::too_many_arguments)]
    fn ros_step(
        &mut self,
        plant: &Plant,
        y: &State,
        f0: &State,
        u: f64,
        h: f64,
        rtol: f64,
        atol: &State,
    ) -> (State, f64) {
        let act = plant.active_columns();
        let Some(lu) = DenseLu::new(&self.jac, h * GAMMA) else {
            return (*y, f64::NAN);
        };
        let mut k = [State::zeros(); 4];
        for i in 0..4 {
            let f = if i == 0 {
                *f0
            } else {
                let mut yi = *y;
                for (j, kj) in k.iter().enumerate().take(i) {
                    if ALPHA[i][j] != 0.0 {
                        yi += kj * ALPHA[i][j];
                    }
                }
                self.stats.rhs_evals += 1;
                plant.rhs(&yi, u)
            };
            let mut g = State::zeros();
            for (j, kj) in k.iter().enumerate().take(i) {
                g += kj * GAMMA_OFF[i][j];
            }
            let mut r = f * h;
            if i > 0 {
                for &c in act {
                    let gc = g[c] * h;
                    if gc != 0.0 {
                        r += self.jac.column(c) * gc;
                    }
                }
            }
            k[i] = lu.solve(&r);
        }
        let mut y1 = *y;
        let mut e = State::zeros();
        for i in 0..4 {
            y1 += k[i] * B[i];
            e += k[i] * (B[i] - B_HAT[i]);
        }
        let mut sum = 0.0;
        for i in 0..N {
            let sc = atol[i] + rtol * y[i].abs().max(y1[i].abs());
            let q = e[i] / sc;
            sum += q * q;
        }
        (y1, (sum / N as f64).sqrt())
    }
}

/// LU factors (partial pivoting) of `I − c·J`, on the stack. The loops have constant bounds
/// so the compiler unrolls them; the zero columns of inactive components cost little.
struct DenseLu {
    lu: [[f64; N]; N],
    perm: [usize; N],
}

impl DenseLu {
    #[allow(clippy::needless_range_loop)] // index arithmetic reads like the textbook here
    fn new(jac: &Mat, c: f64) -> Option<Self> {
        let mut lu = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                lu[i][j] = -c * jac[(i, j)];
            }
            lu[i][i] += 1.0;
        }
        let mut perm = [0; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        for col in 0..N {
            let mut piv = col;
            let mut best = lu[col][col].abs();
            for r in col + 1..N {
                if lu[r][col].abs() > best {
                    best = lu[r][col].abs();
                    piv = r;
                }
            }
            if best == 0.0 || !best.is_finite() {
                return None;
            }
            lu.swap(col, piv);
            perm.swap(col, piv);
            let d = 1.0 / lu[col][col];
            for r in col + 1..N {
                let f = lu[r][col] * d;
                lu[r][col] = f;
                if f != 0.0 {
                    for j in col + 1..N {
                        lu[r][j] -= f * lu[col][j];
                    }
                }
            }
        }
        Some(Self { lu, perm })
    }

    #[allow(clippy::needless_range_loop)]
    fn solve(&self, r: &State) -> State {
        let mut z = [0.0; N];
        for i in 0..N {
            let mut v = r[self.perm[i]];
            for j in 0..i {
                v -= self.lu[i][j] * z[j];
            }
            z[i] = v;
        }
        for i in (0..N).rev() {
            let mut v = z[i];
            for j in i + 1..N {
                v -= self.lu[i][j] * z[j];
            }
            z[i] = v / self.lu[i][i];
        }
        State::from_column_slice(&z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::params::{Friction, PlantParams, Thermo};
    use crate::sim::plant::{M1, MSUP, Z};

    #[test]
    fn ros34pw2_satisfies_its_order_conditions_and_is_stiffly_accurate() {
        let (g, alpha, gam, b, bh) = (GAMMA, ALPHA, GAMMA_OFF, B, B_HAT);
        let beta = |i: usize, j: usize| alpha[i][j] + gam[i][j];
        let beta_row = |i: usize| (0..i).map(|j| beta(i, j)).sum::<f64>();
        let alpha_row = |i: usize| (0..i).map(|j| alpha[i][j]).sum::<f64>();
        let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-14, "{a} vs {b}");
        close(b.iter().sum(), 1.0);
        close((0..4).map(|i| b[i] * beta_row(i)).sum(), 0.5 - g);
        close((0..4).map(|i| b[i] * alpha_row(i).powi(2)).sum(), 1.0 / 3.0);
        let s3: f64 = (0..4)
            .map(|i| b[i] * (0..i).map(|j| beta(i, j) * beta_row(j)).sum::<f64>())
            .sum();
        close(s3, 1.0 / 6.0 - g + g * g);
        // Embedded method of order 2.
        close(bh.iter().sum(), 1.0);
        close((0..4).map(|i| bh[i] * beta_row(i)).sum(), 0.5 - g);
        // Stiffly accurate: b_j = α_4j + γ_4j, b_4 = γ.
        for (j, &bj) in b.iter().enumerate().take(3) {
            close(bj, beta(3, j));
        }
        close(b[3], g);
    }

    #[test]
    fn grouped_jacobian_matches_column_by_column_differences() {
        for thermo in [Thermo::Energy, Thermo::Polytropic, Thermo::Isothermal] {
            for friction in [Friction::Tanh, Friction::Lugre] {
                let p = PlantParams {
                    thermo,
                    friction,
                    leak: 0.01,
                    ..PlantParams::default()
                };
                let plant = Plant::new(&p);
                let mut y = plant.initial_state(0.2, 3e-5, 4.5e5, 2.5e5, 0.3);
                y[M1] *= 1.05; // chamber 1 cooler than T_s
                y[Z] = 5e-5;
                let u = 0.4;
                let f0 = plant.rhs(&y, u);
                let mut integ = Integrator::new(Method::Ros34pw2 { rtol: 1e-7 }, 1e-4);
                integ.jacobian(&plant, &y, &f0, u);
                for j in 0..N {
                    let d = 1e-7 * y[j].abs().max(plant.fd_floor[j]);
                    let mut yp = y;
                    yp[j] += d;
                    let mut ym = y;
                    ym[j] -= d;
                    let col = (plant.rhs(&yp, u) - plant.rhs(&ym, u)) / (2.0 * d);
                    for r in (0..N).filter(|&r| r != MSUP) {
                        let (a, b) = (integ.jac[(r, j)], col[r]);
                        let tol = 1e-4 * b.abs().max(1e-6 * col.norm());
                        assert!(
                            (a - b).abs() <= tol.max(1e-9),
                            "{thermo:?}/{friction:?}: J[{r}][{j}] = {a} vs {b}"
                        );
                    }
                }
            }
        }
    }
}
