//! `A x = b` for a fixed-size square `A` by Gaussian elimination with
//! partial pivoting (nalgebra's decompositions need type-level dimension
//! bounds that const generics cannot state).

use crate::real::Real;
use nalgebra::{SMatrix, SVector};

/// The solution, or `None` when a pivot is zero (singular `A`) or not finite.
pub fn solve_linear<T: Real, const N: usize>(
    mut a: SMatrix<T, N, N>,
    mut b: SVector<T, N>,
) -> Option<SVector<T, N>> {
    for column in 0..N {
        let mut pivot = column;
        let mut best = T::zero();
        for row in column..N {
            let v = a.get((row, column))?.abs();
            if v > best {
                best = v;
                pivot = row;
            }
        }
        if !(best.is_finite() && best > T::zero()) {
            return None;
        }
        a.swap_rows(column, pivot);
        b.swap_rows(column, pivot);
        let diagonal = *a.get((column, column))?;
        for row in column + 1..N {
            let factor = *a.get((row, column))? / diagonal;
            for k in column..N {
                let upper = *a.get((column, k))?;
                *a.get_mut((row, k))? -= factor * upper;
            }
            let upper_b = *b.get(column)?;
            *b.get_mut(row)? -= factor * upper_b;
        }
    }
    let mut x = SVector::<T, N>::zeros();
    for row in (0..N).rev() {
        let mut sum = *b.get(row)?;
        for k in row + 1..N {
            sum -= *a.get((row, k))? * *x.get(k)?;
        }
        *x.get_mut(row)? = sum / *a.get((row, row))?;
    }
    Some(x)
}

/// `A x = b` for a symmetric positive definite `A` (only its upper
/// triangle is read) by Cholesky, `A = U^T U`: `N^3 / 6` multiply-adds,
/// half of [`solve_linear`]'s, over contiguous columns. `None` when a pivot
/// is not positive (`A` not positive definite) or not finite.
///
/// `a` is factored in place (its upper triangle becomes `U`): no copy of a
/// matrix that is 2.3 KiB at the tracker's 24 unknowns in `f32`.
pub fn solve_spd<T: Real, const N: usize>(
    a: &mut SMatrix<T, N, N>,
    b: SVector<T, N>,
) -> Option<SVector<T, N>> {
    cholesky_factor(a)?;
    cholesky_solve(a, b)
}

/// `x . y` over the shorter of the two.
pub(super) fn dot<T: Real>(x: &[T], y: &[T]) -> T {
    x.iter().zip(y).fold(T::zero(), |s, (p, q)| s + *p * *q)
}

/// Factors `a` (symmetric positive definite; only its upper triangle is
/// read) in place: its upper triangle becomes `U`, `A = U^T U`. `None` when
/// a pivot is not positive or not finite (`a` is then partly overwritten).
pub fn cholesky_factor<T: Real, const N: usize>(a: &mut SMatrix<T, N, N>) -> Option<()> {
    cholesky_factor_leading(a, N)
}

/// [`cholesky_factor`] of the leading `used x used` block of `a` (the rest
/// is neither read nor written): a matrix sized for the most unknowns
/// costs only the ones in use.
pub fn cholesky_factor_leading<T: Real, const N: usize>(
    a: &mut SMatrix<T, N, N>,
    used: usize,
) -> Option<()> {
    let u = a.as_mut_slice();
    for j in 0..used.min(N) {
        let (left, right) = u.split_at_mut(j * N);
        let column_j = right.get_mut(..N)?;
        for k in 0..j {
            let column_k = left.get(k * N..k * N + N)?;
            let (done, rest) = column_j.split_at_mut(k);
            let entry = rest.first_mut()?;
            *entry = (*entry - dot(column_k.get(..k)?, done)) / *column_k.get(k)?;
        }
        let (done, rest) = column_j.split_at_mut(j);
        let diagonal = rest.first_mut()?;
        let d = *diagonal - dot(done, done);
        if !(d.is_finite() && d > T::zero()) {
            return None;
        }
        *diagonal = d.square_root();
    }
    Some(())
}

/// `x` with `U^T U x = b`, `U` the upper triangle [`cholesky_factor`] left
/// in `u`: `N^2` multiply-adds.
pub fn cholesky_solve<T: Real, const N: usize>(
    u: &SMatrix<T, N, N>,
    b: SVector<T, N>,
) -> Option<SVector<T, N>> {
    cholesky_solve_leading(u, b, N)
}

/// [`cholesky_solve`] with the factor of [`cholesky_factor_leading`]: the
/// entries of `b` past `used` are returned as they are.
pub fn cholesky_solve_leading<T: Real, const N: usize>(
    u: &SMatrix<T, N, N>,
    b: SVector<T, N>,
    used: usize,
) -> Option<SVector<T, N>> {
    back_substitute_leading(u, forward_substitute_leading(u, b, used)?, used)
}

/// `y` with `U^T y = b` over the leading `used` entries (the others are
/// returned as they are), `U` from [`cholesky_factor_leading`]: half of a
/// [`cholesky_solve_leading`], `used^2 / 2` multiply-adds.
pub fn forward_substitute_leading<T: Real, const N: usize>(
    u: &SMatrix<T, N, N>,
    b: SVector<T, N>,
    used: usize,
) -> Option<SVector<T, N>> {
    let u = u.as_slice();
    let mut y = b;
    let slots = y.as_mut_slice();
    for j in 0..used.min(N) {
        let column_j = u.get(j * N..j * N + N)?;
        let (done, rest) = slots.split_at_mut(j);
        let entry = rest.first_mut()?;
        *entry = (*entry - dot(column_j.get(..j)?, done)) / *column_j.get(j)?;
    }
    Some(y)
}

/// `x` with `U x = y` over the leading `used` entries (the others are
/// returned as they are): the other half.
pub fn back_substitute_leading<T: Real, const N: usize>(
    u: &SMatrix<T, N, N>,
    y: SVector<T, N>,
    used: usize,
) -> Option<SVector<T, N>> {
    let u = u.as_slice();
    let mut x = y;
    let slots = x.as_mut_slice();
    for j in (0..used.min(N)).rev() {
        let column_j = u.get(j * N..j * N + N)?;
        let (above, rest) = slots.split_at_mut(j);
        let entry = rest.first_mut()?;
        *entry /= *column_j.get(j)?;
        let xj = *entry;
        for (target, coefficient) in above.iter_mut().zip(column_j) {
            *target -= *coefficient * xj;
        }
    }
    Some(x)
}

#[cfg(test)]
// The tests compare against nalgebra's own f64 functions.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn solves_and_detects_singularity() {
        let a = Matrix3::new(0.0, 2.0, 1.0, 1.0, 1.0, 1.0, 2.0, 1.0, 3.0);
        let x = Vector3::new(1.0, -2.0, 0.5);
        let solved = solve_linear(a, a * x).unwrap();
        assert!((solved - x).norm() < 1e-12);
        let singular = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        assert!(solve_linear(singular, Vector3::new(1.0, 1.0, 1.0)).is_none());
    }

    #[test]
    fn cholesky_solves_what_elimination_solves() {
        let m = SMatrix::<f64, 5, 5>::from_fn(|r, c| ((r * 7 + c * 3) % 11) as f64 - 5.0);
        let a = m.transpose() * m + SMatrix::<f64, 5, 5>::identity() * 0.1;
        let x = SVector::<f64, 5>::from_fn(|r, _| r as f64 - 1.5);
        let b = a * x;
        let solved = solve_spd(&mut a.clone(), b).unwrap();
        assert!((solved - x).norm_squared().sqrt() < 1e-9);
        assert_eq!(solve_spd(&mut -a, b), None);
        // The leading 3 x 3 alone, the rest left as it is.
        let mut leading = a;
        leading[(4, 4)] = f64::NAN;
        cholesky_factor_leading(&mut leading, 3).unwrap();
        let small = a.fixed_view::<3, 3>(0, 0).into_owned();
        let x3 = solve_spd(&mut small.clone(), b.fixed_rows::<3>(0).into_owned()).unwrap();
        let solved = cholesky_solve_leading(&leading, b, 3).unwrap();
        assert!((solved.fixed_rows::<3>(0) - x3).amax() < 1e-12);
        assert_eq!(solved.fixed_rows::<2>(3), b.fixed_rows::<2>(3));
        let mut nan = a;
        nan[(2, 2)] = f64::NAN;
        assert_eq!(solve_spd(&mut nan, b), None);
    }
}
