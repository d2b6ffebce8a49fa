//! Eigenvalues and eigenvectors of a symmetric 3 x 3 matrix by cyclic
//! Jacobi rotations, without a reachable panic (nalgebra's general
//! `SymmetricEigen` indexes with checks the optimiser cannot remove).
//!
//! Error: the off-diagonal norm falls below `1e-12` (f64) / `1e-6` (f32)
//! of the matrix's norm, or [`MAX_SWEEPS`] sweeps. Cyclic Jacobi converges
//! quadratically; random symmetric matrices of every conditioning (equal,
//! zero and clustered eigenvalues, entries over 30 decades) reach the
//! tolerance in at most 4 sweeps in `f32` and in `f64`
//! (`every_symmetric_matrix_converges_within_four_sweeps`), so the cap
//! bounds the cost of a decomposition at twice what any of them took. A
//! matrix that is not finite, or whose norm overflows, is answered at once
//! with NaN (the tolerance, relative to the norm, would mean nothing).

use crate::real::Real;
use nalgebra::{Matrix3, Vector3};

/// Sweeps at most: twice the most any matrix of the tests needs.
pub const MAX_SWEEPS: usize = 8;

/// Eigenvalues ascending, and the matching unit eigenvectors as columns;
/// all NaN when `m` is not finite or its norm overflows.
pub fn symmetric_eigen3<T: Real>(m: &Matrix3<T>) -> (Vector3<T>, Matrix3<T>) {
    let (values, vectors, _) = eigen3_sweeps(m);
    (values, vectors)
}

/// [`symmetric_eigen3`] and the sweeps it made.
fn eigen3_sweeps<T: Real>(m: &Matrix3<T>) -> (Vector3<T>, Matrix3<T>, usize) {
    let norm = m.norm_squared().square_root();
    if !norm.is_finite() {
        let nan = T::of(f64::NAN);
        return (Vector3::repeat(nan), Matrix3::repeat(nan), 0);
    }
    let mut sweeps = 0;
    let mut a = *m;
    let mut v = Matrix3::<T>::identity();
    let tolerance = if T::EPSILON > T::of(1e-10) {
        T::of(1e-6)
    } else {
        T::of(1e-12)
    } * norm;
    let at = |x: &Matrix3<T>, i: usize, j: usize| x.get((i, j)).copied().unwrap_or_else(T::zero);
    let set = |x: &mut Matrix3<T>, i: usize, j: usize, value: T| {
        if let Some(cell) = x.get_mut((i, j)) {
            *cell = value;
        }
    };
    for _ in 0..MAX_SWEEPS {
        let off = (at(&a, 0, 1) * at(&a, 0, 1)
            + at(&a, 0, 2) * at(&a, 0, 2)
            + at(&a, 1, 2) * at(&a, 1, 2))
        .square_root();
        if off <= tolerance {
            break;
        }
        sweeps += 1;
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            let apq = at(&a, p, q);
            if apq.abs() <= T::EPSILON * norm {
                continue;
            }
            let theta = (at(&a, q, q) - at(&a, p, p)) / (T::of(2.0) * apq);
            let sign = if theta < T::zero() {
                -T::one()
            } else {
                T::one()
            };
            let t = sign / (theta.abs() + (theta * theta + T::one()).square_root());
            let c = T::one() / (t * t + T::one()).square_root();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (at(&a, k, p), at(&a, k, q));
                set(&mut a, k, p, c * akp - s * akq);
                set(&mut a, k, q, s * akp + c * akq);
            }
            for k in 0..3 {
                let (apk, aqk) = (at(&a, p, k), at(&a, q, k));
                set(&mut a, p, k, c * apk - s * aqk);
                set(&mut a, q, k, s * apk + c * aqk);
            }
            for k in 0..3 {
                let (vp, vq) = (at(&v, k, p), at(&v, k, q));
                set(&mut v, k, p, c * vp - s * vq);
                set(&mut v, k, q, s * vp + c * vq);
            }
        }
    }
    let mut order = [0usize, 1, 2];
    let value = |i: usize| at(&a, i, i);
    for (x, y) in [(0usize, 1usize), (1, 2), (0, 1)] {
        let (ox, oy) = (
            order.get(x).copied().unwrap_or(0),
            order.get(y).copied().unwrap_or(0),
        );
        if value(ox) > value(oy) {
            order.swap(x, y);
        }
    }
    let [i, j, k] = order;
    let values = Vector3::new(value(i), value(j), value(k));
    let column = |c: usize| Vector3::new(at(&v, 0, c), at(&v, 1, c), at(&v, 2, c));
    let vectors = Matrix3::from_columns(&[column(i), column(j), column(k)]);
    (values, vectors, sweeps)
}

#[cfg(test)]
// The tests compare against nalgebra's own f64 functions.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    #[test]
    fn a_rotated_diagonal_matrix_gives_its_values_and_axes_back() {
        let r = nalgebra::Rotation3::from_euler_angles(0.3f64, -0.7, 1.1).into_inner();
        let d = Matrix3::from_diagonal(&Vector3::new(5.0, -1.0, 2.0));
        let m = r * d * r.transpose();
        let (values, vectors) = symmetric_eigen3(&m);
        assert!(
            (values - Vector3::new(-1.0, 2.0, 5.0)).abs().max() < 1e-10,
            "{values}"
        );
        for k in 0..3 {
            let v = vectors.column(k);
            assert!((m * v - v * values[k]).norm() < 1e-9);
        }
    }

    /// A symmetric matrix from six entries, each `sign 10^e` or zero.
    fn from_entries(e: [(bool, f64, bool); 6]) -> Matrix3<f64> {
        let [a, b, c, d, f, g] = e.map(|(zero, exponent, negative)| match (zero, negative) {
            (true, _) => 0.0,
            (false, false) => 10f64.powf(exponent),
            (false, true) => -(10f64.powf(exponent)),
        });
        Matrix3::new(a, b, c, b, d, f, c, f, g)
    }

    /// `R diag(d) R^T`: each eigenvalue random, zero or a cluster's (1 and
    /// 1 + 1e-7), the whole scaled by `10^scale`.
    fn rotated(angles: [f64; 3], kinds: [(u8, f64); 3], scale: f64) -> Matrix3<f64> {
        let r = nalgebra::Rotation3::from_euler_angles(angles[0], angles[1], angles[2]);
        let d = kinds.map(|(kind, x)| {
            10f64.powf(scale)
                * match kind % 4 {
                    0 => 0.0,
                    1 => 1.0 + 1e-7 * x,
                    _ => 2.0 * x - 1.0,
                }
        });
        r.matrix() * Matrix3::from_diagonal(&Vector3::from(d)) * r.matrix().transpose()
    }

    /// Eigenpairs within `bound` times the matrix's norm, the vectors
    /// orthonormal within `bound`.
    fn check<T: Real>(
        m: &Matrix3<T>,
        bound: f64,
    ) -> Result<(), proptest::test_runner::TestCaseError> {
        let (values, vectors, sweeps) = eigen3_sweeps(m);
        proptest::prop_assert!(sweeps <= 4, "{sweeps} sweeps for {m}");
        let norm = m.norm().to_f64();
        for k in 0..3 {
            let v = vectors.column(k).into_owned();
            let residual = (m * v - v * values[k]).norm().to_f64();
            proptest::prop_assert!(residual <= bound * norm, "{residual} for {m}");
        }
        proptest::prop_assert!(values[0] <= values[1] && values[1] <= values[2]);
        let gram = vectors.transpose() * vectors - Matrix3::identity();
        proptest::prop_assert!(gram.norm().to_f64() <= bound, "{gram}");
        Ok(())
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]
        #[test]
        fn every_symmetric_matrix_converges_within_four_sweeps(
            entries in proptest::array::uniform6((proptest::bool::weighted(0.2), -15.0..15.0f64, proptest::bool::ANY)),
            angles in proptest::array::uniform3(-3.5..3.5f64),
            kinds in proptest::array::uniform3((0u8..4, 0.0..1.0f64)),
            scale in -6.0..6.0f64,
        ) {
            for m in [from_entries(entries), rotated(angles, kinds, scale)] {
                check(&m, 2e-12)?;
                check(&m.cast::<f32>(), 4e-6)?;
            }
        }
    }

    #[test]
    fn a_matrix_that_is_not_finite_is_answered_with_nan_at_once() {
        for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e200] {
            let mut m = Matrix3::<f64>::identity();
            m[(1, 2)] = bad;
            m[(2, 1)] = bad;
            let (values, vectors, sweeps) = eigen3_sweeps(&m);
            assert_eq!(sweeps, 0);
            assert!(values.iter().chain(vectors.iter()).all(|x| x.is_nan()));
        }
    }
}
