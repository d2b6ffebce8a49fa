//! Levenberg-Marquardt: `x <- x - (J^T J + lambda diag(J^T J))^-1 J^T r`,
//! `lambda` divided by 3 after a step that lowers `|r|` and multiplied by 4
//! (the step refused) otherwise. The Jacobian is by central differences with
//! step `1e-6 max(1, |x_i|)` (f64; `3e-3` scale in f32).
//!
//! Stops when `|r| <= residual_tolerance` (converged), or when a step
//! shorter than `step_tolerance (1 + |x|)` (or lowering `|r|` by less than
//! the fraction `cost_tolerance`) no longer lowers `|r|` (then
//! converged only if `|r|` is within tolerance), or after `max_iterations`:
//! [`SolveError::NonConvergence`] with the count and the residual.
//! Cost per iteration: one Jacobian (by central differences `2N`
//! evaluations of the residual, or the caller's) and, per damping trial,
//! one solve of the damped normal equations ([`NormalEquations`]: a dense
//! `N x N` Cholesky, or the caller's structure) and one residual.

use super::linear::solve_spd;
use crate::real::Real;
use nalgebra::{SMatrix, SVector};

/// Settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LmOptions {
    /// Iterations at most.
    pub max_iterations: u32,
    /// Converged when the residual's norm is at most this.
    pub residual_tolerance: f64,
    /// Relative step below which the iteration has stalled.
    pub step_tolerance: f64,
    /// Initial damping.
    pub initial_lambda: f64,
    /// A least-squares minimum (the gradient `J^T r` below
    /// `gradient_tolerance (1 + |r|)`, or no step lowering `|r|`) is accepted
    /// when `|r|` is at most this; an overdetermined or linearised system
    /// (the tracker's) has a small nonzero residual at its solution.
    pub acceptable_residual: f64,
    /// See `acceptable_residual`.
    pub gradient_tolerance: f64,
    /// A least-squares minimum is also reached when an accepted step
    /// lowers `|r|` by less than this fraction (0 disables the test). In
    /// `f32` the gradient test cannot be met at a nonzero residual: this is
    /// the test that ends such a solve.
    pub cost_tolerance: f64,
    /// Damping trials per iteration at most (each a factorisation and a
    /// residual): the iteration ends as a stall when none lowers `|r|`.
    pub max_trials: u32,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions {
            max_iterations: 100,
            residual_tolerance: 1e-9,
            step_tolerance: 1e-14,
            initial_lambda: 1e-3,
            acceptable_residual: 1e-9,
            gradient_tolerance: 1e-12,
            cost_tolerance: 0.0,
            max_trials: 16,
        }
    }
}

/// How a solve went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LmReport {
    /// Iterations used.
    pub iterations: u32,
    /// Final residual norm.
    pub residual: f64,
}

/// Why a solve failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolveError {
    /// No convergence within the limits.
    NonConvergence {
        /// Iterations used.
        iterations: u32,
        /// Residual norm reached.
        residual: f64,
    },
    /// The residual is not finite at the start.
    NotFinite,
}

impl core::fmt::Display for SolveError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SolveError::NonConvergence {
                iterations,
                residual,
            } => {
                write!(
                    f,
                    "no convergence after {iterations} iterations (residual {residual:e})"
                )
            }
            SolveError::NotFinite => write!(f, "the residual is not finite at the initial guess"),
        }
    }
}

impl core::error::Error for SolveError {}

fn norm<T: Real, const M: usize>(r: &SVector<T, M>) -> T {
    r.norm_squared().square_root()
}

/// Adds the upper triangle of `J^T J` (all that [`solve_spd`] reads) to
/// `jtj` (zero on entry), row by
/// row over each row's non-zero entries: a sparse Jacobian (the tracker's
/// finger rows touch 12 of its 24 columns) costs its non-zeros squared, not
/// `M N^2`.
fn normal_matrix<T: Real, const M: usize, const N: usize>(
    jacobian: &SMatrix<T, M, N>,
    jtj: &mut SMatrix<T, N, N>,
) {
    let entries = jacobian.as_slice();
    let out = jtj.as_mut_slice();
    let mut nonzero = [(0usize, T::zero()); N];
    for row in 0..M {
        let mut count = 0;
        for column in 0..N {
            let v = entries
                .get(column * M + row)
                .copied()
                .unwrap_or_else(T::zero);
            if v != T::zero()
                && let Some(slot) = nonzero.get_mut(count)
            {
                *slot = (column, v);
                count += 1;
            }
        }
        let used = nonzero.get(..count).unwrap_or(&[]);
        for (k, &(cj, vj)) in used.iter().enumerate() {
            // Column cj of the output, rows ci <= cj.
            for &(ci, vi) in used.get(..=k).unwrap_or(&[]) {
                if let Some(slot) = out.get_mut(cj * N + ci) {
                    *slot += vi * vj;
                }
            }
        }
    }
}

/// What Levenberg-Marquardt needs of a Jacobian `J`: the gradient `J^T r`
/// and the damped Gauss-Newton step. A dense matrix is one (its normal
/// equations by [`solve_spd`]); a structured Jacobian solves them its own
/// way ([`super::arrow::ArrowJacobian`]).
pub trait NormalEquations<T: Real, const M: usize, const N: usize> {
    /// `J^T r`.
    fn gradient(&self, residual: &SVector<T, M>) -> SVector<T, N>;
    /// `(J^T J + lambda D)^-1 g`, `D` the diagonal of `J^T J`, each entry
    /// at least `1e-12`; `None` when that matrix is not numerically positive
    /// definite (or not finite).
    fn damped_step(&self, lambda: T, gradient: &SVector<T, N>) -> Option<SVector<T, N>>;
}

impl<T: Real, const M: usize, const N: usize> NormalEquations<T, M, N> for SMatrix<T, M, N> {
    fn gradient(&self, residual: &SVector<T, M>) -> SVector<T, N> {
        self.tr_mul(residual)
    }

    /// One matrix for the damped normal equations, which the Cholesky
    /// factorisation overwrites: each damping trial forms `J^T J` again
    /// (cheap with its sparsity) rather than keeping a copy.
    fn damped_step(&self, lambda: T, gradient: &SVector<T, N>) -> Option<SVector<T, N>> {
        let mut damped = SMatrix::<T, N, N>::zeros();
        normal_matrix(self, &mut damped);
        for i in 0..N {
            if let Some(d) = damped.get_mut((i, i)) {
                *d += lambda * (*d).max(T::of(1e-12));
            }
        }
        solve_spd(&mut damped, *gradient)
    }
}

/// The step of the central differences for `T`: `1e-6` relative in `f64`,
/// `3e-3` in `f32` (near the cube root of the precision, which balances
/// truncation and rounding).
pub fn difference_step<T: Real>() -> T {
    if T::EPSILON > T::of(1e-10) {
        T::of(3e-3)
    } else {
        T::of(1e-6)
    }
}

/// The Jacobian of `f` at `x` by central differences.
pub fn central_differences<T: Real, const M: usize, const N: usize>(
    f: &dyn Fn(&SVector<T, N>) -> SVector<T, M>,
    x: &SVector<T, N>,
) -> SMatrix<T, M, N> {
    let relative_step = difference_step::<T>();
    let mut jacobian = SMatrix::<T, M, N>::zeros();
    for (k, mut column) in jacobian.column_iter_mut().enumerate() {
        let xk = x.get(k).copied().unwrap_or_else(T::zero);
        let h = relative_step * xk.abs().max(T::one());
        let (mut plus, mut minus) = (*x, *x);
        if let (Some(p), Some(m)) = (plus.get_mut(k), minus.get_mut(k)) {
            *p += h;
            *m -= h;
        }
        column.copy_from(&((f(&plus) - f(&minus)) / (h + h)));
    }
    jacobian
}

/// Minimises `|f(x)|` from `x0`, the Jacobian by central differences.
pub fn solve<T: Real, const M: usize, const N: usize>(
    f: &dyn Fn(&SVector<T, N>) -> SVector<T, M>,
    x0: SVector<T, N>,
    options: &LmOptions,
) -> Result<(SVector<T, N>, LmReport), SolveError> {
    solve_with_jacobian(f, &|x| central_differences(f, x), x0, options)
}

/// Minimises `|f(x)|` from `x0` with the caller's Jacobian (e.g. one that
/// knows which residuals depend on which unknowns).
pub fn solve_with_jacobian<T: Real, J: NormalEquations<T, M, N>, const M: usize, const N: usize>(
    f: &dyn Fn(&SVector<T, N>) -> SVector<T, M>,
    jacobian_of: &dyn Fn(&SVector<T, N>) -> J,
    x0: SVector<T, N>,
    options: &LmOptions,
) -> Result<(SVector<T, N>, LmReport), SolveError> {
    let mut solve = LmSolve::start(f, x0, options)?;
    loop {
        if let Some(done) = solve.iterate(f, jacobian_of, options) {
            return done;
        }
    }
}

/// A solve one iteration at a time ([`solve_with_jacobian`] is
/// [`LmSolve::start`] and [`LmSolve::iterate`] until it answers): a
/// controller spreads a solve over its samples with it, each call bounded
/// by one Jacobian and `max_trials` damped steps. The same `f`, Jacobian
/// and options must be passed to every call.
#[derive(Clone, Copy, Debug)]
pub struct LmSolve<T: Real, const M: usize, const N: usize> {
    x: SVector<T, N>,
    r: SVector<T, M>,
    cost: T,
    lambda: T,
    iteration: u32,
    /// Damping trials of the current iteration refused so far (by earlier
    /// calls of [`LmSolve::iterate_bounded`]).
    refused: u32,
}

impl<T: Real, const M: usize, const N: usize> LmSolve<T, M, N> {
    /// The residual at `x0`; [`SolveError::NotFinite`] when it is not
    /// finite.
    pub fn start(
        f: &dyn Fn(&SVector<T, N>) -> SVector<T, M>,
        x0: SVector<T, N>,
        options: &LmOptions,
    ) -> Result<Self, SolveError> {
        let r = f(&x0);
        let cost = norm(&r);
        if !cost.is_finite() {
            return Err(SolveError::NotFinite);
        }
        Ok(LmSolve {
            x: x0,
            r,
            cost,
            lambda: T::of(options.initial_lambda),
            iteration: 0,
            refused: 0,
        })
    }

    /// Iterations done.
    pub fn iterations(&self) -> u32 {
        self.iteration
    }

    /// The residual norm at the current point.
    pub fn residual(&self) -> f64 {
        self.cost.to_f64()
    }

    /// The current point: the best so far.
    pub fn point(&self) -> &SVector<T, N> {
        &self.x
    }

    fn report(&self, iterations: u32) -> LmReport {
        LmReport {
            iterations,
            residual: self.cost.to_f64(),
        }
    }

    /// `Ok` with the point when `|r|` is within `limit`, else
    /// [`SolveError::NonConvergence`].
    fn finish(&self, iterations: u32, limit: T) -> Result<(SVector<T, N>, LmReport), SolveError> {
        if self.cost <= limit {
            Ok((self.x, self.report(iterations)))
        } else {
            Err(SolveError::NonConvergence {
                iterations,
                residual: self.cost.to_f64(),
            })
        }
    }

    /// One iteration; `Some` with the answer when the solve has ended
    /// (converged, stalled, or out of iterations), `None` to go on.
    pub fn iterate<J: NormalEquations<T, M, N>>(
        &mut self,
        f: &dyn Fn(&SVector<T, N>) -> SVector<T, M>,
        jacobian_of: &dyn Fn(&SVector<T, N>) -> J,
        options: &LmOptions,
    ) -> Option<Result<(SVector<T, N>, LmReport), SolveError>> {
        self.iterate_with::<J, J>(f, |x| jacobian_of(x), options, u32::MAX)
    }

    /// [`LmSolve::iterate`] with at most `trials` damping trials in this
    /// call. An iteration all of whose trials so far were refused, fewer
    /// than `max_trials`, is not a stall yet: the next call goes on with it
    /// (the same point, its Jacobian computed again, the damping as raised),
    /// so the solve visits the points [`LmSolve::iterate`] visits, in more
    /// calls. A controller that spreads a solve over its samples bounds each
    /// sample's cost by it, at one Jacobian and `trials` trials
    /// (`trials` 0 counts as 1).
    pub fn iterate_bounded<J: NormalEquations<T, M, N>>(
        &mut self,
        f: &dyn Fn(&SVector<T, N>) -> SVector<T, M>,
        jacobian_of: &dyn Fn(&SVector<T, N>) -> J,
        options: &LmOptions,
        trials: u32,
    ) -> Option<Result<(SVector<T, N>, LmReport), SolveError>> {
        self.iterate_with::<J, J>(f, |x| jacobian_of(x), options, trials.max(1))
    }

    /// [`LmSolve::iterate`] with the Jacobian written by `jacobian_into`
    /// into the caller's `jacobian`, in place: for a large structured one
    /// ([`super::arrow::ArrowJacobian::refill`]), whose return by value
    /// would be a copy of it every iteration.
    pub fn iterate_in<J: NormalEquations<T, M, N>>(
        &mut self,
        f: &dyn Fn(&SVector<T, N>) -> SVector<T, M>,
        jacobian_into: &dyn Fn(&SVector<T, N>, &mut J),
        jacobian: &mut J,
        options: &LmOptions,
    ) -> Option<Result<(SVector<T, N>, LmReport), SolveError>> {
        self.iterate_with::<J, &J>(
            f,
            move |x| {
                jacobian_into(x, jacobian);
                &*jacobian
            },
            options,
            u32::MAX,
        )
    }

    /// One iteration, or `trials_per_call` more of its damping trials.
    fn iterate_with<J: NormalEquations<T, M, N>, B: core::borrow::Borrow<J>>(
        &mut self,
        f: &dyn Fn(&SVector<T, N>) -> SVector<T, M>,
        jacobian_of: impl FnOnce(&SVector<T, N>) -> B,
        options: &LmOptions,
        trials_per_call: u32,
    ) -> Option<Result<(SVector<T, N>, LmReport), SolveError>> {
        let tolerance = T::of(options.residual_tolerance);
        let acceptable = T::of(options.acceptable_residual);
        let iteration = self.iteration;
        if iteration >= options.max_iterations {
            return Some(self.finish(iteration, tolerance.max(acceptable)));
        }
        if self.cost <= tolerance {
            return Some(Ok((self.x, self.report(iteration))));
        }
        let jacobian = jacobian_of(&self.x);
        let jacobian: &J = jacobian.borrow();
        let gradient = jacobian.gradient(&self.r);
        if gradient.norm_squared().square_root()
            <= T::of(options.gradient_tolerance) * (T::one() + self.cost)
        {
            return Some(self.finish(iteration, acceptable));
        }
        let mut accepted = false;
        let trials = options
            .max_trials
            .saturating_sub(self.refused)
            .min(trials_per_call);
        for _ in 0..trials {
            let Some(step) = jacobian.damped_step(self.lambda, &gradient) else {
                self.lambda *= T::of(4.0);
                self.refused += 1;
                continue;
            };
            let candidate = self.x - step;
            let r_new = f(&candidate);
            let cost_new = norm(&r_new);
            if cost_new.is_finite() && cost_new < self.cost {
                let small = step.norm_squared().square_root()
                    <= T::of(options.step_tolerance)
                        * (T::one() + self.x.norm_squared().square_root())
                    || self.cost - cost_new <= T::of(options.cost_tolerance) * self.cost;
                self.x = candidate;
                self.r = r_new;
                self.cost = cost_new;
                self.lambda = (self.lambda / T::of(3.0)).max(T::of(1e-12));
                self.refused = 0;
                accepted = true;
                if small {
                    // Stalled on a tiny step: done, converged or not.
                    return Some(self.finish(iteration + 1, acceptable.max(tolerance)));
                }
                break;
            }
            self.lambda *= T::of(4.0);
            self.refused += 1;
        }
        if !accepted {
            if self.refused < options.max_trials {
                // This call's trials are spent, not the iteration's.
                return None;
            }
            // Stalled: no damped step lowers the residual.
            self.refused = 0;
            return Some(self.finish(iteration + 1, acceptable.max(tolerance)));
        }
        self.iteration = iteration + 1;
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn rosenbrock_as_residuals_converges() {
        let f = |x: &Vector2<f64>| Vector2::new(10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]);
        let (x, report) = solve(&f, Vector2::new(-1.2, 1.0), &LmOptions::default()).unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-8 && (x[1] - 1.0).abs() < 1e-8,
            "{x} {report:?}"
        );
    }

    /// Rosenbrock from far, with almost no damping at first: many of its
    /// first steps overshoot and are refused.
    fn overshooting() -> (impl Fn(&Vector2<f64>) -> Vector2<f64>, LmOptions) {
        let f = |x: &Vector2<f64>| Vector2::new(10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]);
        let options = LmOptions {
            initial_lambda: 1e-12,
            ..LmOptions::default()
        };
        (f, options)
    }

    #[test]
    fn a_bounded_call_makes_at_most_its_trials_and_the_solve_reaches_the_same_point() {
        let (f, options) = overshooting();
        let calls = core::cell::Cell::new(0u32);
        let counted = |x: &Vector2<f64>| {
            calls.set(calls.get() + 1);
            f(x)
        };
        let jacobian = |x: &Vector2<f64>| central_differences(&f, x);
        let x0 = Vector2::new(-1.2, 1.0);
        let mut whole = LmSolve::start(&f, x0, &options).unwrap();
        let unbounded = loop {
            if let Some(done) = whole.iterate(&f, &jacobian, &options) {
                break done;
            }
        };
        for trials in [1, 2, 3] {
            let mut solve = LmSolve::start(&f, x0, &options).unwrap();
            let (mut most, mut spread_over) = (0, 0);
            let bounded = loop {
                calls.set(0);
                let done = solve.iterate_bounded(&counted, &jacobian, &options, trials);
                most = most.max(calls.get());
                spread_over += 1;
                if let Some(done) = done {
                    break done;
                }
            };
            assert!(
                most <= trials,
                "{most} evaluations in a call of {trials} trials"
            );
            assert_eq!(bounded, unbounded, "{trials} trials a call");
            // Some iteration needed more trials than a call makes: the
            // solve took more calls than iterations (and its last).
            if trials == 1 {
                assert!(spread_over > whole.iterations() + 1, "{spread_over} calls");
            }
        }
    }

    #[test]
    fn a_bounded_stall_still_ends_after_max_trials() {
        // A Jacobian of the wrong sign: every step goes uphill and is
        // refused, and the iteration stalls after its 16 trials.
        let f = |x: &nalgebra::Vector1<f64>| nalgebra::Vector1::new(x[0] - 1.0);
        let uphill = |_: &nalgebra::Vector1<f64>| nalgebra::Matrix1::new(-1.0);
        let options = LmOptions::default();
        let x0 = nalgebra::Vector1::new(3.0);
        let mut whole = LmSolve::start(&f, x0, &options).unwrap();
        let unbounded = whole.iterate(&f, &uphill, &options);
        assert!(
            matches!(
                unbounded,
                Some(Err(SolveError::NonConvergence { iterations: 1, .. }))
            ),
            "{unbounded:?}"
        );
        let mut solve = LmSolve::start(&f, x0, &options).unwrap();
        let mut calls = 0;
        let done = loop {
            calls += 1;
            if let Some(done) = solve.iterate_bounded(&f, &uphill, &options, 3) {
                break Some(done);
            }
        };
        assert_eq!(done, unbounded);
        // 16 trials, three a call.
        assert_eq!(calls, 6);
    }

    #[test]
    fn an_inconsistent_system_reports_non_convergence() {
        // x = 1 and x = 2 at once.
        let f = |x: &nalgebra::Vector1<f64>| Vector3::new(x[0] - 1.0, x[0] - 2.0, 0.0);
        let result = solve(&f, nalgebra::Vector1::new(0.0), &LmOptions::default());
        assert!(
            matches!(result, Err(SolveError::NonConvergence { residual, .. }) if residual > 0.5)
        );
        let nan = |_: &nalgebra::Vector1<f64>| Vector3::new(f64::NAN, 0.0, 0.0);
        assert_eq!(
            solve(&nan, nalgebra::Vector1::new(0.0), &LmOptions::default()),
            Err(SolveError::NotFinite)
        );
    }
}
