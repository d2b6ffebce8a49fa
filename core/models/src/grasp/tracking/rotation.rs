//! Rotations of the tracked object: the small and exact rotations of
//! `delta theta`, the exact one's right Jacobian, re-orthonormalisation, and
//! pitch, yaw and roll (section 3.1).

use crate::real::Real;
use nalgebra::{Matrix3, Vector3};

/// The small-rotation matrix of `delta theta` (section 3.1), first order.
pub fn small_rotation<T: Real>(d: Vector3<T>) -> Matrix3<T> {
    let o = T::one();
    Matrix3::new(o, -d.z, d.y, d.z, o, -d.x, -d.y, d.x, o)
}

/// The exact rotation by `delta theta` (Rodrigues). The tracker uses it in
/// place of [`small_rotation`]: the first-order matrix is not orthonormal
/// (its columns are longer by `|delta theta|^2 / 2`), so contacts computed
/// with it and a re-orthonormalised orientation disagree by that much times
/// the object's size, about a micrometre per 0.5 degree step of a 50 mm
/// object, which accumulates.
pub fn rotation<T: Real>(d: Vector3<T>) -> Matrix3<T> {
    let angle = d.norm_squared().square_root();
    if angle <= T::EPSILON {
        return small_rotation(d);
    }
    let k = d / angle;
    let (s, c) = angle.sine_cosine();
    let cross = Matrix3::new(
        T::zero(),
        -k.z,
        k.y,
        k.z,
        T::zero(),
        -k.x,
        -k.y,
        k.x,
        T::zero(),
    );
    Matrix3::identity() + cross * s + cross * cross * (T::one() - c)
}

/// The right Jacobian of [`rotation`]: `rotation(d + e) = rotation(d)
/// rotation(J e)` to first order in `e`, so the derivative of
/// `rotation(d) w` by `d_k` is `rotation(d) (J e_k x w)`.
/// `J = I - (1 - C t) / t^2 [d]x + (t - S t) / t^3 [d]x^2`, `t = |d|`; below
/// `t = 0.1` the two coefficients are their series to `t^2` (the next terms
/// are below `t^4 / 720 = 1.4e-7`).
pub fn rotation_right_jacobian<T: Real>(d: Vector3<T>) -> Matrix3<T> {
    let t2 = d.norm_squared();
    let (first, second) = if t2 < T::of(0.01) {
        (
            T::of(0.5) - t2 / T::of(24.0),
            T::of(1.0 / 6.0) - t2 / T::of(120.0),
        )
    } else {
        let t = t2.square_root();
        let (s, c) = t.sine_cosine();
        ((T::one() - c) / t2, (t - s) / (t2 * t))
    };
    let cross = d.cross_matrix();
    Matrix3::identity() - cross * first + cross * cross * second
}

/// The nearest rotation by Gram-Schmidt on the columns.
pub fn orthonormalise<T: Real>(m: &Matrix3<T>) -> Matrix3<T> {
    let x = m.column(0) / m.column(0).norm_squared().square_root();
    let y = m.column(1) - x * x.dot(&m.column(1));
    let y = y / y.norm_squared().square_root();
    let z = x.cross(&y);
    Matrix3::from_columns(&[x, y, z])
}

/// Pitch, yaw, roll of a rotation (section 3.1); at gimbal lock roll is 0.
pub fn pitch_yaw_roll_of<T: Real>(a: &Matrix3<T>) -> [T; 3] {
    let at = |r: usize, c: usize| a.get((r, c)).copied().unwrap_or_else(T::zero);
    let phi2 = at(0, 2).clamp(-T::one(), T::one()).arc_sine();
    if phi2.cosine().abs() < T::of(1e-9) {
        [at(2, 1).arc_tangent2(at(1, 1)), phi2, T::zero()]
    } else {
        [
            (-at(1, 2)).arc_tangent2(at(2, 2)),
            phi2,
            (-at(0, 1)).arc_tangent2(at(0, 0)),
        ]
    }
}
