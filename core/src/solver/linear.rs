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
}
