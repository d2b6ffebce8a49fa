//! One finger of the LMS hand, in the palm frame `P`.
//!
//! **Fingers** (flexion, abduction, flexion, flexion): the appendix's
//! `^P A_T`, with entry (1,2) corrected to `-C0 S1` (printed `-S0 S1`, which
//! is not a rotation; notes.md), factors as
//! `A_T = R_y(q0) R_z(q1) R_y(q2 + q3)`: the first and the two distal joints
//! flex about `y`, the second abducts about the once-rotated `z`.
//! **Thumb** (abduction first): `A_T = R_x(q0) R_z(q1 + q2 + q3)`.
//! A finger's base is turned by `gamma` about `z` (`A_gamma`), so the
//! orientation in the palm frame is `A_gamma A_T`.
//!
//! The phalanges lie along each frame's `x` axis: the fingertip frame's
//! origin is `O_F + A_gamma R_0 (L1 x + R_2 (L2 x + R_3 L3 x))` with the
//! chain's rotations `R_k` (the abduction sits at the first joint).
//!
//! The rotational Jacobian follows from the same chain: column `k` is joint
//! `k`'s axis in the palm frame (`omega = sum q_k' axis_k`). For a finger
//! `(y, R_y(q0) z, R_y(q0) R_z(q1) y, same)`, i.e.
//!
//! ```text
//! J_w = [ 0   S0  -C0 S1  -C0 S1 ]
//!       [ 1   0    C1      C1    ]
//!       [ 0   C0   S0 S1   S0 S1 ]
//! ```
//!
//! and for the thumb `(x, R_x(q0) z, same, same)`. The printed `J_w` has the
//! same axis directions with their components permuted (it belongs to a
//! chain that flexes about `z`); it does not match the printed `A_T`.

use crate::real::Real;
use nalgebra::{Matrix3, Matrix3x4, Vector3};

/// Which chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FingerKind {
    /// Flexion, abduction, flexion, flexion.
    Finger,
    /// Abduction, then three flexions.
    Thumb,
}

/// Geometry of one finger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerGeometry<T: Real> {
    /// The chain.
    pub kind: FingerKind,
    /// The first joint's position in the palm frame.
    pub base: Vector3<T>,
    /// Rotation of the base about the palm's `z`, radians.
    pub gamma: T,
    /// Phalanx lengths.
    pub lengths: [T; 3],
    /// Radius of the hemispherical fingertip.
    pub fingertip_radius: T,
}

fn rx<T: Real>(a: T) -> Matrix3<T> {
    let (s, c) = a.sine_cosine();
    let (o, z) = (T::one(), T::zero());
    Matrix3::new(o, z, z, z, c, -s, z, s, c)
}

fn ry<T: Real>(a: T) -> Matrix3<T> {
    let (s, c) = a.sine_cosine();
    let (o, z) = (T::one(), T::zero());
    Matrix3::new(c, z, s, z, o, z, -s, z, c)
}

fn rz<T: Real>(a: T) -> Matrix3<T> {
    let (s, c) = a.sine_cosine();
    let (o, z) = (T::one(), T::zero());
    Matrix3::new(c, -s, z, s, c, z, z, z, o)
}

impl<T: Real> FingerGeometry<T> {
    /// `A_gamma`.
    pub fn base_rotation(&self) -> Matrix3<T> {
        rz(self.gamma)
    }

    /// `A_T` in the finger's base frame: the appendix's matrix (corrected).
    pub fn orientation_in_base(&self, q: [T; 4]) -> Matrix3<T> {
        let [q0, q1, q2, q3] = q;
        match self.kind {
            FingerKind::Finger => ry(q0) * rz(q1) * ry(q2 + q3),
            FingerKind::Thumb => rx(q0) * rz(q1 + q2 + q3),
        }
    }

    /// `^P A_T = A_gamma A_T`.
    pub fn orientation(&self, q: [T; 4]) -> Matrix3<T> {
        self.fingertip_frame(q).1
    }

    /// The appendix's finger matrix written out entry by entry (with the
    /// correction), for comparison with [`FingerGeometry::orientation_in_base`].
    pub fn printed_finger_orientation(q: [T; 4]) -> Matrix3<T> {
        let [q0, q1, q2, q3] = q;
        let (s0, c0) = q0.sine_cosine();
        let (s1, c1) = q1.sine_cosine();
        let (s23, c23) = (q2 + q3).sine_cosine();
        Matrix3::new(
            c0 * c1 * c23 - s0 * s23,
            -c0 * s1,
            c0 * c1 * s23 + s0 * c23,
            s1 * c23,
            c1,
            s1 * s23,
            -s0 * c1 * c23 - c0 * s23,
            s0 * s1,
            -s0 * c1 * s23 + c0 * c23,
        )
    }

    /// The fingertip frame's origin `O_T` in the palm frame:
    /// `O_F + A_gamma R_0 R_1 (L1 x + R_2 (L2 x + R_3 L3 x))`.
    pub fn fingertip_origin(&self, q: [T; 4]) -> Vector3<T> {
        self.fingertip_frame(q).0
    }

    /// `^P J_w = A_gamma J_w`: column `k` is joint `k`'s axis.
    pub fn rotational_jacobian(&self, q: [T; 4]) -> Matrix3x4<T> {
        let [q0, q1, ..] = q;
        let (e_x, e_y, e_z) = (Vector3::x(), Vector3::y(), Vector3::z());
        let columns = match self.kind {
            FingerKind::Finger => {
                let abduction = ry(q0) * e_z;
                let flexion = ry(q0) * rz(q1) * e_y;
                [e_y, abduction, flexion, flexion]
            }
            FingerKind::Thumb => {
                let flexion = rx(q0) * e_z;
                [e_x, flexion, flexion, flexion]
            }
        };
        let base = self.base_rotation();
        let [c0, c1, c2, c3] = columns.map(|c| base * c);
        Matrix3x4::from_columns(&[c0, c1, c2, c3])
    }

    /// The contact point and normal on the hemispherical fingertip at
    /// latitude `alpha` and longitude `beta` (appendix, frame T), in the palm
    /// frame: `O_T + A r (Ca Cb, Ca Sb, Sa)` and `A (Ca Cb, Ca Sb, Sa)`.
    pub fn contact(&self, q: [T; 4], alpha: T, beta: T) -> (Vector3<T>, Vector3<T>) {
        self.contact_in(&self.fingertip_frame(q), alpha, beta)
    }

    /// `(O_T, ^P A_T)`: the fingertip frame for `q`, the forward kinematics
    /// [`FingerGeometry::contact`] needs, to reuse for several contacts.
    /// The same bits as [`FingerGeometry::fingertip_origin`] and
    /// [`FingerGeometry::orientation`], each joint's sine and cosine
    /// computed once for both.
    pub fn fingertip_frame(&self, q: [T; 4]) -> (Vector3<T>, Matrix3<T>) {
        let rotations = self.rotations(q);
        (
            self.base + rotations.base * (rotations.first_two * rotations.reach()),
            rotations.base * rotations.in_base,
        )
    }

    /// The fingertip frame at `q` with each joint's axis and a point on
    /// it, in the palm frame: what the derivatives of the frame need
    /// (`d O_T / d q_k = axis_k x (O_T - pivot_k)`, `d A_T / d q_k =
    /// [axis_k]x A_T`). The frame has the bits of
    /// [`FingerGeometry::fingertip_frame`], the axes those of
    /// [`FingerGeometry::rotational_jacobian`].
    pub fn chain(&self, q: [T; 4]) -> Chain<T> {
        let r = self.rotations(q);
        let x = |l: T| Vector3::new(l, T::zero(), T::zero());
        let [l1, l2, _] = self.lengths;
        let (first, later) = match self.kind {
            FingerKind::Finger => (Vector3::y(), r.first_two * Vector3::y()),
            FingerKind::Thumb => (Vector3::x(), r.first * Vector3::z()),
        };
        let second = match self.kind {
            FingerKind::Finger => r.first * Vector3::z(),
            FingerKind::Thumb => later,
        };
        let middle = self.base + r.base * (r.first_two * x(l1));
        let last = self.base + r.base * (r.first_two * (x(l1) + r.second * x(l2)));
        Chain {
            origin: self.base + r.base * (r.first_two * r.reach()),
            orientation: r.base * r.in_base,
            axes: [first, second, later, later].map(|a| r.base * a),
            pivots: [self.base, self.base, middle, last],
        }
    }

    /// Each joint's rotation, their sines and cosines computed once.
    fn rotations(&self, q: [T; 4]) -> Rotations<T> {
        let [q0, q1, q2, q3] = q;
        let (first, turn, second, third, distal) = match self.kind {
            FingerKind::Finger => (ry(q0), rz(q1), ry(q2), ry(q3), ry(q2 + q3)),
            FingerKind::Thumb => (rx(q0), rz(q1), rz(q2), rz(q3), rz(q1 + q2 + q3)),
        };
        let first_two = first * turn;
        Rotations {
            base: self.base_rotation(),
            first,
            first_two,
            second,
            third,
            in_base: match self.kind {
                FingerKind::Finger => first_two * distal,
                FingerKind::Thumb => first * distal,
            },
            lengths: self.lengths,
        }
    }

    /// [`FingerGeometry::contact`] in a frame from
    /// [`FingerGeometry::fingertip_frame`].
    pub fn contact_in(
        &self,
        frame: &(Vector3<T>, Matrix3<T>),
        alpha: T,
        beta: T,
    ) -> (Vector3<T>, Vector3<T>) {
        let (sa, ca) = alpha.sine_cosine();
        let (sb, cb) = beta.sine_cosine();
        let normal_t = Vector3::new(ca * cb, ca * sb, sa);
        let normal = frame.1 * normal_t;
        (frame.0 + normal * self.fingertip_radius, normal)
    }
}

/// [`FingerGeometry::chain`]: the fingertip frame and the joints' axes
/// and pivots, palm frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chain<T: Real> {
    /// `O_T`.
    pub origin: Vector3<T>,
    /// `^P A_T`.
    pub orientation: Matrix3<T>,
    /// Joint `k`'s axis (unit).
    pub axes: [Vector3<T>; 4],
    /// A point on joint `k`'s axis.
    pub pivots: [Vector3<T>; 4],
}

/// The rotations of one joint setting.
struct Rotations<T: Real> {
    base: Matrix3<T>,
    first: Matrix3<T>,
    first_two: Matrix3<T>,
    second: Matrix3<T>,
    third: Matrix3<T>,
    in_base: Matrix3<T>,
    lengths: [T; 3],
}

impl<T: Real> Rotations<T> {
    /// `L1 x + R_2 (L2 x + R_3 L3 x)`.
    fn reach(&self) -> Vector3<T> {
        let x = |l: T| Vector3::new(l, T::zero(), T::zero());
        let [l1, l2, l3] = self.lengths;
        x(l1) + self.second * (x(l2) + self.third * x(l3))
    }
}

/// The hand: thumb, then three fingers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LmsHand<T: Real> {
    /// Thumb first.
    pub fingers: [FingerGeometry<T>; 4],
}

impl<T: Real> LmsHand<T> {
    /// `hands/lms/average-adult.toml` built in, for the firmware (a test
    /// keeps the two equal): representative dimensions of an average adult
    /// hand, not the LMS hand's, which the text does not give.
    pub fn average_adult() -> Self {
        let finger = |kind, base: [f64; 3], gamma_deg: f64, lengths: [f64; 3]| FingerGeometry {
            kind,
            base: Vector3::new(T::of(base[0]), T::of(base[1]), T::of(base[2])),
            gamma: T::of(gamma_deg.to_radians()),
            lengths: lengths.map(T::of),
            fingertip_radius: T::of(9.0),
        };
        LmsHand {
            fingers: [
                finger(
                    FingerKind::Thumb,
                    [25.0, 35.0, -10.0],
                    45.0,
                    [46.0, 32.0, 27.0],
                ),
                finger(
                    FingerKind::Finger,
                    [95.0, 22.0, 0.0],
                    5.0,
                    [45.0, 25.0, 20.0],
                ),
                finger(
                    FingerKind::Finger,
                    [98.0, 0.0, 0.0],
                    0.0,
                    [49.0, 29.0, 21.0],
                ),
                finger(
                    FingerKind::Finger,
                    [92.0, -20.0, 0.0],
                    -5.0,
                    [45.0, 27.0, 20.0],
                ),
            ],
        }
    }

    /// Thumb, index and middle: the fingers of the grasp tracker.
    pub fn tracking_fingers(&self) -> [FingerGeometry<T>; 3] {
        let [thumb, index, middle, _] = self.fingers;
        [thumb, index, middle]
    }
}

#[cfg(test)]
// The tests compare against nalgebra's own f64 functions.
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    /// The fingertip's origin written out as the module documents it.
    fn reference_origin(finger: &FingerGeometry<f64>, q: [f64; 4]) -> Vector3<f64> {
        let [q0, q1, q2, q3] = q;
        let [l1, l2, l3] = finger.lengths;
        let x = |l: f64| Vector3::new(l, 0.0, 0.0);
        let local = match finger.kind {
            FingerKind::Finger => ry(q0) * rz(q1) * (x(l1) + ry(q2) * (x(l2) + ry(q3) * x(l3))),
            FingerKind::Thumb => rx(q0) * rz(q1) * (x(l1) + rz(q2) * (x(l2) + rz(q3) * x(l3))),
        };
        finger.base + finger.base_rotation() * local
    }

    /// The chain's frame is the separate functions' to the bit, its axes
    /// the rotational Jacobian's, and its axes and pivots give the frame's
    /// derivatives (against central differences, f64), for both chains.
    #[test]
    fn the_chain_gives_the_frame_and_its_derivatives() {
        let hand = LmsHand::<f64>::average_adult();
        for finger in [hand.fingers[0], hand.fingers[1]] {
            for q in [[0.2, 0.3, 0.4, 0.5], [-0.3, 0.1, 1.1, 0.7]] {
                let chain = finger.chain(q);
                assert_eq!(chain.origin, reference_origin(&finger, q));
                assert_eq!(
                    chain.orientation,
                    finger.base_rotation() * finger.orientation_in_base(q)
                );
                assert_eq!(finger.fingertip_frame(q), (chain.origin, chain.orientation));
                let jacobian = finger.rotational_jacobian(q);
                for k in 0..4 {
                    assert_eq!(chain.axes[k], jacobian.column(k).into_owned());
                    let h = 1e-6;
                    let (mut up, mut down) = (q, q);
                    up[k] += h;
                    down[k] -= h;
                    let d_origin =
                        (finger.fingertip_origin(up) - finger.fingertip_origin(down)) / (2.0 * h);
                    let d_orientation =
                        (finger.orientation(up) - finger.orientation(down)) / (2.0 * h);
                    let axis = chain.axes[k];
                    let exact_origin = axis.cross(&(chain.origin - chain.pivots[k]));
                    let exact_orientation = axis.cross_matrix() * chain.orientation;
                    assert!(
                        (d_origin - exact_origin).amax() < 1e-7,
                        "{k}: {d_origin} {exact_origin}"
                    );
                    assert!((d_orientation - exact_orientation).amax() < 1e-8, "{k}");
                }
            }
        }
    }

    fn finger() -> FingerGeometry<f64> {
        FingerGeometry {
            kind: FingerKind::Finger,
            base: Vector3::new(90.0, 20.0, 0.0),
            gamma: 0.1,
            lengths: [45.0, 25.0, 20.0],
            fingertip_radius: 9.0,
        }
    }

    #[test]
    fn the_corrected_printed_matrix_is_the_chain() {
        let q = [0.3, -0.2, 0.7, 0.4];
        let printed = FingerGeometry::<f64>::printed_finger_orientation(q);
        assert!((printed - finger().orientation_in_base(q)).abs().max() < 1e-12);
    }

    #[test]
    fn a_straight_finger_points_along_its_base_direction() {
        let f = finger();
        let tip = f.fingertip_origin([0.0; 4]);
        let expected = f.base + f.base_rotation() * Vector3::new(90.0, 0.0, 0.0);
        assert!((tip - expected).norm() < 1e-12);
    }
}
