//! Nelder-Mead simplex minimisation, the method of MATLAB's `fminsearch`
//! (Lagarias et al. 1998): reflection 1, expansion 2, contraction 1/2,
//! shrink 1/2; the initial simplex steps each coordinate by 5 % of its
//! value (0.00025 when it is zero).
//!
//! Stops, as `fminsearch` does, when the simplex is smaller than
//! `x_tolerance` (the largest coordinate distance of a vertex from the
//! best, in each coordinate's unit) **and** its function values spread by
//! less than `f_tolerance`; or when `max_iterations` is reached; or when
//! `max_evaluations` is, which is reported, not hidden. The evaluation
//! budget is exact: the search stops at the evaluation that spends it, in
//! the initial simplex or in the middle of an iteration, with the best
//! point evaluated (`fminsearch` and scipy's `fmin` check it only between
//! iterations, and so spend up to `N + 1` more; their paths are the same
//! until the budget runs out). `N + 1` vertices of `N`
//! coordinates live in fixed arrays: no heap.
//!
//! A non-finite function value counts as `+infinity` (the point is
//! rejected), so an objective may return `NaN` outside its domain.

use crate::real::Real;

/// Settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NelderMeadOptions {
    /// Simplex size at which to stop (with `f_tolerance`).
    pub x_tolerance: f64,
    /// Spread of the vertices' values at which to stop (with `x_tolerance`).
    pub f_tolerance: f64,
    /// Evaluations at most.
    pub max_evaluations: u32,
    /// Iterations at most.
    pub max_iterations: u32,
}

impl NelderMeadOptions {
    /// `fminsearch`'s defaults for `N` coordinates: tolerances 1e-4, at most
    /// `200 N` evaluations and iterations.
    pub const fn fminsearch(n: u32) -> Self {
        NelderMeadOptions {
            x_tolerance: 1e-4,
            f_tolerance: 1e-4,
            max_evaluations: 200 * n,
            max_iterations: 200 * n,
        }
    }
}

/// Why the search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// Both tolerances met.
    Converged,
    /// The evaluation budget ran out first.
    MaxEvaluations,
    /// The iteration budget ran out first.
    MaxIterations,
}

/// The result of a search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NelderMeadReport<T, const N: usize> {
    /// The best vertex.
    pub x: [T; N],
    /// Its value.
    pub f: T,
    /// Objective evaluations used.
    pub evaluations: u32,
    /// Iterations used.
    pub iterations: u32,
    /// Why it stopped.
    pub stop: StopReason,
}

/// Why no search was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NelderMeadError {
    /// The objective is not finite at the start.
    NotFiniteAtStart,
}

/// Where a [`NelderMead`] search stands: which point it waits for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase<T, const N: usize> {
    /// The start point.
    Start,
    /// Vertex `k` of the initial simplex.
    Vertex(usize),
    /// The reflection of the worst vertex.
    Reflect,
    /// The expansion, after a reflection better than the best.
    Expand { reflected: [T; N], f_r: T },
    /// The contraction outside, after a reflection between the second
    /// worst and the worst.
    Outside { f_r: T },
    /// The contraction inside, after a reflection worse than the worst.
    Inside,
    /// Vertex `k` shrunk towards the best.
    Shrink(usize),
    /// Finished.
    Done(Result<StopReason, NelderMeadError>),
}

/// A Nelder-Mead search that asks for one point at a time: the caller
/// evaluates [`NelderMead::point`] however and whenever it likes (a control
/// loop, one finger per period) and hands the value to
/// [`NelderMead::tell`]. The evaluations and the path are those of
/// [`minimise_2`] and its siblings, which drive this state machine in a
/// loop. `M = N + 1` vertices (stable Rust cannot write `N + 1` in a type);
/// the whole state is a few fixed arrays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NelderMead<T, const N: usize, const M: usize> {
    options: NelderMeadOptions,
    start: [T; N],
    /// The initial simplex's steps, one per coordinate; `None` for
    /// `fminsearch`'s 5 % rule.
    steps: Option<[T; N]>,
    points: [[T; N]; M],
    values: [T; M],
    evaluations: u32,
    iterations: u32,
    pending: [T; N],
    centroid: [T; N],
    worst: [T; N],
    phase: Phase<T, N>,
    /// The best point evaluated and its value: the simplex's best at the
    /// end of every iteration, and the result when the budget stops the
    /// search inside one.
    best_seen: Option<([T; N], T)>,
}

impl<T: Real, const N: usize, const M: usize> NelderMead<T, N, M> {
    /// A search from `x0`; its first point is `x0`.
    pub fn new(x0: [T; N], options: &NelderMeadOptions) -> Self {
        NelderMead {
            options: *options,
            start: x0,
            steps: None,
            points: [x0; M],
            values: [T::zero(); M],
            evaluations: 0,
            iterations: 0,
            pending: x0,
            centroid: x0,
            worst: x0,
            phase: Phase::Start,
            best_seen: None,
        }
    }

    /// A search from `x0` whose initial simplex steps coordinate `k` by
    /// `steps[k]` (instead of `fminsearch`'s 5 % of it, which is 0.00025
    /// for a coordinate at zero, whatever its scale).
    pub fn with_steps(x0: [T; N], steps: [T; N], options: &NelderMeadOptions) -> Self {
        NelderMead {
            steps: Some(steps),
            ..Self::new(x0, options)
        }
    }

    /// The point whose value the search needs next; `None` once finished.
    pub fn point(&self) -> Option<[T; N]> {
        match self.phase {
            Phase::Done(_) => None,
            _ => Some(self.pending),
        }
    }

    /// Evaluations so far.
    pub fn evaluations(&self) -> u32 {
        self.evaluations
    }

    /// The outcome, once finished.
    pub fn report(&self) -> Option<Result<NelderMeadReport<T, N>, NelderMeadError>> {
        let Phase::Done(result) = self.phase else {
            return None;
        };
        Some(result.map(|stop| {
            let (x, f) = match (
                stop,
                self.best_seen,
                self.points.first(),
                self.values.first(),
            ) {
                (StopReason::MaxEvaluations, Some((x, f)), _, _) => (x, f),
                (_, _, Some(x), Some(f)) => (*x, *f),
                _ => (self.start, T::zero()),
            };
            NelderMeadReport {
                x,
                f,
                evaluations: self.evaluations,
                iterations: self.iterations,
                stop,
            }
        }))
    }

    /// The initial simplex's vertex `k` (1..M): `x0` with coordinate `k - 1`
    /// stepped by its step, or by 5 % (0.00025 when it is zero).
    fn vertex(&self, k: usize) -> [T; N] {
        let mut point = self.start;
        let step = self.steps.and_then(|s| s.get(k - 1).copied());
        if let Some(c) = point.get_mut(k - 1) {
            *c = if let Some(step) = step {
                *c + step
            } else if *c != T::zero() {
                *c * T::of(1.05)
            } else {
                T::of(0.00025)
            };
        }
        point
    }

    fn along(&self, t: T) -> [T; N] {
        core::array::from_fn(|k| {
            let c = self.centroid.get(k).copied().unwrap_or_else(T::zero);
            let w = self.worst.get(k).copied().unwrap_or_else(T::zero);
            c + t * (c - w)
        })
    }

    fn order(&mut self) {
        // Insertion sort by value: M is small.
        for i in 1..M {
            let mut j = i;
            while j > 0 {
                let (Some(&a), Some(&b)) = (self.values.get(j - 1), self.values.get(j)) else {
                    break;
                };
                if b < a {
                    self.values.swap(j - 1, j);
                    self.points.swap(j - 1, j);
                    j -= 1;
                } else {
                    break;
                }
            }
        }
    }

    /// Checks the stopping rules, then starts an iteration: the reflection.
    fn begin_iteration(&mut self) {
        let (Some(best), Some(&f_best), Some(&f_worst)) = (
            self.points.first().copied(),
            self.values.first(),
            self.values.last(),
        ) else {
            self.phase = Phase::Done(Ok(StopReason::Converged));
            return;
        };
        let size = self
            .points
            .iter()
            .flat_map(|p| p.iter().zip(best.iter()).map(|(a, b)| (*a - *b).abs()))
            .fold(T::zero(), |m, d| if d > m { d } else { m });
        let options = &self.options;
        self.phase = if size <= T::of(options.x_tolerance)
            && (f_worst - f_best).abs() <= T::of(options.f_tolerance)
        {
            Phase::Done(Ok(StopReason::Converged))
        } else if self.evaluations >= options.max_evaluations {
            Phase::Done(Ok(StopReason::MaxEvaluations))
        } else if self.iterations >= options.max_iterations {
            Phase::Done(Ok(StopReason::MaxIterations))
        } else {
            self.iterations += 1;
            // Centroid of all but the worst.
            let n = T::of(N as f64);
            let mut centroid = [T::zero(); N];
            for p in self.points.iter().take(N) {
                for (c, v) in centroid.iter_mut().zip(p) {
                    *c += *v / n;
                }
            }
            self.centroid = centroid;
            self.worst = self.points.last().copied().unwrap_or(best);
            self.pending = self.along(T::one());
            Phase::Reflect
        };
    }

    fn replace_worst(&mut self, point: [T; N], value: T) {
        if let (Some(p), Some(v)) = (self.points.last_mut(), self.values.last_mut()) {
            *p = point;
            *v = value;
        }
        self.order();
        self.begin_iteration();
    }

    /// Shrinks vertex `k` towards the best and asks for its value.
    fn shrink(&mut self, k: usize) {
        let best = self.points.first().copied().unwrap_or(self.start);
        let half = T::of(0.5);
        if let Some(p) = self.points.get_mut(k) {
            for (c, b) in p.iter_mut().zip(best.iter()) {
                *c = *b + half * (*c - *b);
            }
            self.pending = *p;
        }
        self.phase = Phase::Shrink(k);
    }

    /// The value at [`NelderMead::point`]; a non-finite value counts as
    /// `+infinity`. Ignored once finished.
    pub fn tell(&mut self, value: T) {
        if let Phase::Done(_) = self.phase {
            return;
        }
        self.evaluations = self.evaluations.saturating_add(1);
        let v = if value.is_finite() {
            value
        } else {
            T::one() / T::zero()
        };
        if v.is_finite() && self.best_seen.is_none_or(|(_, best)| v < best) {
            self.best_seen = Some((self.pending, v));
        }
        let f_worst = self.values.last().copied().unwrap_or(v);
        let half = T::of(0.5);
        match self.phase {
            Phase::Start => {
                if !v.is_finite() {
                    self.phase = Phase::Done(Err(NelderMeadError::NotFiniteAtStart));
                    return;
                }
                self.values = [v; M];
                if M > 1 {
                    self.pending = self.vertex(1);
                    self.phase = Phase::Vertex(1);
                } else {
                    self.begin_iteration();
                }
            }
            Phase::Vertex(k) => {
                if let (Some(p), Some(slot)) = (self.points.get_mut(k), self.values.get_mut(k)) {
                    *p = self.pending;
                    *slot = v;
                }
                if k + 1 < M {
                    self.pending = self.vertex(k + 1);
                    self.phase = Phase::Vertex(k + 1);
                } else {
                    self.order();
                    self.begin_iteration();
                }
            }
            Phase::Reflect => {
                let f_best = self.values.first().copied().unwrap_or(v);
                let second_worst = self
                    .values
                    .get(N.saturating_sub(1))
                    .copied()
                    .unwrap_or(f_worst);
                let f_r = v;
                if f_r < f_best {
                    self.phase = Phase::Expand {
                        reflected: self.pending,
                        f_r,
                    };
                    self.pending = self.along(T::of(2.0));
                } else if f_r < second_worst {
                    self.replace_worst(self.pending, f_r);
                } else if f_r < f_worst {
                    self.phase = Phase::Outside { f_r };
                    self.pending = self.along(half);
                } else {
                    self.phase = Phase::Inside;
                    self.pending = self.along(-half);
                }
            }
            Phase::Expand { reflected, f_r } => {
                if v < f_r {
                    self.replace_worst(self.pending, v);
                } else {
                    self.replace_worst(reflected, f_r);
                }
            }
            Phase::Outside { f_r } => {
                if v <= f_r {
                    self.replace_worst(self.pending, v);
                } else {
                    self.shrink(1);
                }
            }
            Phase::Inside => {
                if v < f_worst {
                    self.replace_worst(self.pending, v);
                } else {
                    self.shrink(1);
                }
            }
            Phase::Shrink(k) => {
                if let Some(slot) = self.values.get_mut(k) {
                    *slot = v;
                }
                if k + 1 < M {
                    self.shrink(k + 1);
                } else {
                    self.order();
                    self.begin_iteration();
                }
            }
            Phase::Done(_) => {}
        }
        // The budget is spent: no further point is asked for.
        if !matches!(self.phase, Phase::Done(_)) && self.evaluations >= self.options.max_evaluations
        {
            self.phase = Phase::Done(Ok(StopReason::MaxEvaluations));
        }
    }
}

/// Minimises `f` from `x0`: [`NelderMead`] driven to the end.
fn search<T: Real, const N: usize, const M: usize>(
    f: &mut dyn FnMut(&[T; N]) -> T,
    x0: [T; N],
    options: &NelderMeadOptions,
) -> Result<NelderMeadReport<T, N>, NelderMeadError> {
    let mut search = NelderMead::<T, N, M>::new(x0, options);
    while let Some(point) = search.point() {
        search.tell(f(&point));
    }
    search
        .report()
        .unwrap_or(Err(NelderMeadError::NotFiniteAtStart))
}

/// Minimises `f` over one coordinate.
pub fn minimise_1<T: Real>(
    f: &mut dyn FnMut(&[T; 1]) -> T,
    x0: [T; 1],
    options: &NelderMeadOptions,
) -> Result<NelderMeadReport<T, 1>, NelderMeadError> {
    search::<T, 1, 2>(f, x0, options)
}

/// Minimises `f` over two coordinates (the planner's `x` and `alpha`).
pub fn minimise_2<T: Real>(
    f: &mut dyn FnMut(&[T; 2]) -> T,
    x0: [T; 2],
    options: &NelderMeadOptions,
) -> Result<NelderMeadReport<T, 2>, NelderMeadError> {
    search::<T, 2, 3>(f, x0, options)
}

/// Minimises `f` over three coordinates.
pub fn minimise_3<T: Real>(
    f: &mut dyn FnMut(&[T; 3]) -> T,
    x0: [T; 3],
    options: &NelderMeadOptions,
) -> Result<NelderMeadReport<T, 3>, NelderMeadError> {
    search::<T, 3, 4>(f, x0, options)
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec::Vec;

    fn rosenbrock(x: &[f64; 2]) -> f64 {
        100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2)
    }

    proptest::proptest! {
        /// Any evaluation budget is spent exactly, never exceeded: the
        /// search asks for the unlimited search's points, in its order,
        /// until the budget runs out, and reports the best it evaluated.
        #[test]
        fn the_evaluation_budget_is_exact(budget in 1u32..200, x0 in -2.0f64..2.0, y0 in -2.0f64..2.0) {
            let unlimited = NelderMeadOptions { max_evaluations: 10_000, max_iterations: 10_000,
                ..NelderMeadOptions::fminsearch(2) };
            let mut all = Vec::new();
            let mut search = NelderMead::<f64, 2, 3>::new([x0, y0], &unlimited);
            while let Some(p) = search.point() {
                all.push(p);
                search.tell(rosenbrock(&p));
            }
            let limited = NelderMeadOptions { max_evaluations: budget, ..unlimited };
            let mut asked = Vec::new();
            let mut search = NelderMead::<f64, 2, 3>::new([x0, y0], &limited);
            while let Some(p) = search.point() {
                asked.push(p);
                search.tell(rosenbrock(&p));
            }
            let report = search.report().unwrap().unwrap();
            proptest::prop_assert_eq!(asked.len(), (budget as usize).min(all.len()));
            proptest::prop_assert_eq!(&asked[..], &all[..asked.len()]);
            proptest::prop_assert_eq!(report.evaluations as usize, asked.len());
            let best = asked.iter().map(rosenbrock).fold(f64::INFINITY, f64::min);
            proptest::prop_assert_eq!(report.f, best);
            proptest::prop_assert_eq!(rosenbrock(&report.x), best);
            if asked.len() == budget as usize && budget as usize != all.len() {
                proptest::prop_assert_eq!(report.stop, StopReason::MaxEvaluations);
            }
        }
    }

    #[test]
    fn rosenbrock_is_minimised_as_fminsearch_does() {
        let mut f = |x: &[f64; 2]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
        let r = minimise_2(&mut f, [-1.2, 1.0], &NelderMeadOptions::fminsearch(2)).unwrap();
        assert_eq!(r.stop, StopReason::Converged);
        assert!(
            (r.x[0] - 1.0).abs() < 1e-3 && (r.x[1] - 1.0).abs() < 1e-3,
            "{r:?}"
        );
        // fminsearch needs 159 evaluations here (MATLAB's documentation
        // example); the same method needs the same order.
        assert!(r.evaluations < 250, "{r:?}");
    }

    #[test]
    fn budgets_and_bad_starts_are_reported() {
        let mut f = |x: &[f64; 3]| x.iter().map(|v| v * v).sum::<f64>();
        let options = NelderMeadOptions {
            max_evaluations: 10,
            ..NelderMeadOptions::fminsearch(3)
        };
        let r = minimise_3(&mut f, [1.0, 2.0, 3.0], &options).unwrap();
        assert_eq!(r.stop, StopReason::MaxEvaluations);
        let mut nan = |_: &[f64; 1]| f64::NAN;
        assert_eq!(
            minimise_1(&mut nan, [0.0], &NelderMeadOptions::fminsearch(1)),
            Err(NelderMeadError::NotFiniteAtStart)
        );
        // NaN away from the start is a rejected point, not a failure.
        let mut domain = |x: &[f64; 1]| {
            if x[0] < 0.5 {
                f64::NAN
            } else {
                (x[0] - 2.0).powi(2)
            }
        };
        let r = minimise_1(&mut domain, [1.0], &NelderMeadOptions::fminsearch(1)).unwrap();
        assert!((r.x[0] - 2.0).abs() < 1e-3, "{r:?}");
    }
}
