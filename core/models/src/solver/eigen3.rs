//! Eigenvalues and eigenvectors of a symmetric 3 x 3 matrix by cyclic
//! Jacobi rotations, without a reachable panic (nalgebra's general
//! `SymmetricEigen` indexes with checks the optimiser cannot remove).
//!
//! Error: the off-diagonal norm falls below `1e-12` (f64) / `1e-6` (f32)
//! of the matrix's norm, or 32 sweeps; each sweep at most squares the
//! residual, so 6-8 sweeps suffice in practice.

use crate::real::Real;
use nalgebra::{Matrix3, Vector3};

/// Eigenvalues ascending, and the matching unit eigenvectors as columns.
pub fn symmetric_eigen3<T: Real>(m: &Matrix3<T>) -> (Vector3<T>, Matrix3<T>) {
    let mut a = *m;
    let mut v = Matrix3::<T>::identity();
    let norm = m.norm_squared().square_root();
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
    for _ in 0..32 {
        let off = (at(&a, 0, 1) * at(&a, 0, 1)
            + at(&a, 0, 2) * at(&a, 0, 2)
            + at(&a, 1, 2) * at(&a, 1, 2))
        .square_root();
        if off <= tolerance {
            break;
        }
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
    (values, vectors)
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
}
