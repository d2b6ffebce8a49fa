//! Nelder-Mead simplex minimisation, the method of MATLAB's `fminsearch`
//! (Lagarias et al. 1998): reflection 1, expansion 2, contraction 1/2,
//! shrink 1/2; the initial simplex steps each coordinate by 5 % of its
//! value (0.00025 when it is zero).
//!
//! Stops, as `fminsearch` does, when the simplex is smaller than
//! `x_tolerance` (the largest coordinate distance of a vertex from the
//! best, in each coordinate's unit) **and** its function values spread by
//! less than `f_tolerance`; or when `max_evaluations` or `max_iterations`
//! is reached, which is reported, not hidden. `N + 1` vertices of `N`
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

/// Minimises `f` from `x0` with a simplex of `M = N + 1` vertices (the
/// public functions fix `M`; stable Rust cannot write `N + 1` in a type).
fn search<T: Real, const N: usize, const M: usize>(
    f: &mut dyn FnMut(&[T; N]) -> T,
    x0: [T; N],
    options: &NelderMeadOptions,
) -> Result<NelderMeadReport<T, N>, NelderMeadError> {
    let infinite = T::one() / T::zero();
    let mut evaluations = 0u32;
    let mut eval = |x: &[T; N], evaluations: &mut u32| -> T {
        *evaluations = evaluations.saturating_add(1);
        let v = f(x);
        if v.is_finite() { v } else { infinite }
    };
    let f0 = eval(&x0, &mut evaluations);
    if !f0.is_finite() {
        return Err(NelderMeadError::NotFiniteAtStart);
    }
    let mut points = [x0; M];
    let mut values = [f0; M];
    for (k, (point, value)) in points.iter_mut().zip(values.iter_mut()).enumerate().skip(1) {
        if let Some(c) = point.get_mut(k - 1) {
            *c = if *c != T::zero() {
                *c * T::of(1.05)
            } else {
                T::of(0.00025)
            };
        }
        *value = eval(point, &mut evaluations);
    }
    let (half, two) = (T::of(0.5), T::of(2.0));
    let mut iterations = 0u32;
    let order = |points: &mut [[T; N]; M], values: &mut [T; M]| {
        // Insertion sort by value: M is small.
        for i in 1..M {
            let mut j = i;
            while j > 0 {
                let (Some(&a), Some(&b)) = (values.get(j - 1), values.get(j)) else {
                    break;
                };
                if b < a {
                    values.swap(j - 1, j);
                    points.swap(j - 1, j);
                    j -= 1;
                } else {
                    break;
                }
            }
        }
    };
    order(&mut points, &mut values);
    let stop = loop {
        let (Some(best), Some(&f_best), Some(&f_worst)) =
            (points.first().copied(), values.first(), values.last())
        else {
            break StopReason::Converged;
        };
        let size = points
            .iter()
            .flat_map(|p| p.iter().zip(best.iter()).map(|(a, b)| (*a - *b).abs()))
            .fold(T::zero(), |m, d| if d > m { d } else { m });
        if size <= T::of(options.x_tolerance)
            && (f_worst - f_best).abs() <= T::of(options.f_tolerance)
        {
            break StopReason::Converged;
        }
        if evaluations >= options.max_evaluations {
            break StopReason::MaxEvaluations;
        }
        if iterations >= options.max_iterations {
            break StopReason::MaxIterations;
        }
        iterations += 1;
        // Centroid of all but the worst.
        let n = T::of(N as f64);
        let mut centroid = [T::zero(); N];
        for p in points.iter().take(N) {
            for (c, v) in centroid.iter_mut().zip(p) {
                *c += *v / n;
            }
        }
        let worst = points.last().copied().unwrap_or(best);
        let along = |t: T| -> [T; N] {
            core::array::from_fn(|k| {
                let c = centroid.get(k).copied().unwrap_or_else(T::zero);
                let w = worst.get(k).copied().unwrap_or_else(T::zero);
                c + t * (c - w)
            })
        };
        let second_worst = values.get(N.saturating_sub(1)).copied().unwrap_or(f_worst);
        let reflected = along(T::one());
        let f_r = eval(&reflected, &mut evaluations);
        let mut replacement = None;
        if f_r < f_best {
            let expanded = along(two);
            let f_e = eval(&expanded, &mut evaluations);
            replacement = Some(if f_e < f_r {
                (expanded, f_e)
            } else {
                (reflected, f_r)
            });
        } else if f_r < second_worst {
            replacement = Some((reflected, f_r));
        } else if f_r < f_worst {
            let outside = along(half);
            let f_c = eval(&outside, &mut evaluations);
            if f_c <= f_r {
                replacement = Some((outside, f_c));
            }
        } else {
            let inside = along(-half);
            let f_c = eval(&inside, &mut evaluations);
            if f_c < f_worst {
                replacement = Some((inside, f_c));
            }
        }
        match replacement {
            Some((point, value)) => {
                if let (Some(p), Some(v)) = (points.last_mut(), values.last_mut()) {
                    *p = point;
                    *v = value;
                }
            }
            None => {
                // Shrink towards the best vertex.
                for (p, v) in points.iter_mut().zip(values.iter_mut()).skip(1) {
                    for (c, b) in p.iter_mut().zip(best.iter()) {
                        *c = *b + half * (*c - *b);
                    }
                    *v = eval(p, &mut evaluations);
                }
            }
        }
        order(&mut points, &mut values);
    };
    let (x, f) = match (points.first(), values.first()) {
        (Some(x), Some(f)) => (*x, *f),
        _ => (x0, f0),
    };
    Ok(NelderMeadReport {
        x,
        f,
        evaluations,
        iterations,
        stop,
    })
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
