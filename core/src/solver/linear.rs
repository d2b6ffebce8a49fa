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
    let dot = |x: &[T], y: &[T]| x.iter().zip(y).fold(T::zero(), |s, (p, q)| s + *p * *q);
    let u = a.as_mut_slice();
    for j in 0..N {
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
    // U^T y = b, then U x = y, column by column.
    let mut y = b;
    let y = y.as_mut_slice();
    for j in 0..N {
        let column_j = u.get(j * N..j * N + N)?;
        let (done, rest) = y.split_at_mut(j);
        let entry = rest.first_mut()?;
        *entry = (*entry - dot(column_j.get(..j)?, done)) / *column_j.get(j)?;
    }
    for j in (0..N).rev() {
        let column_j = u.get(j * N..j * N + N)?;
        let (above, rest) = y.split_at_mut(j);
        let entry = rest.first_mut()?;
        *entry /= *column_j.get(j)?;
        let xj = *entry;
        for (target, coefficient) in above.iter_mut().zip(column_j) {
            *target -= *coefficient * xj;
        }
    }
    Some(SVector::<T, N>::from_column_slice(y))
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
        let mut nan = a;
        nan[(2, 2)] = f64::NAN;
        assert_eq!(solve_spd(&mut nan, b), None);
    }
}
