//! LMS-hand kinematics: orientations are rotations, the rotational Jacobian
//! is the derivative of the orientation, and the printed J_w is not.

use handctl_core::kinematics::{FingerGeometry, FingerKind};
use handctl_host_sim::files::lms_hand::LmsHandFile;
use handctl_tests::repository_root;
use nalgebra::{Matrix3, Matrix3x4, Vector3};
use proptest::prelude::*;

fn geometry(kind: FingerKind, gamma: f64) -> FingerGeometry<f64> {
    FingerGeometry {
        kind,
        base: Vector3::new(80.0, 10.0, -5.0),
        gamma,
        lengths: [45.0, 25.0, 20.0],
        fingertip_radius: 9.0,
    }
}

/// The axis `w` of a skew-symmetric `S = [w]x`.
fn vee(s: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        s[(2, 1)] - s[(1, 2)],
        s[(0, 2)] - s[(2, 0)],
        s[(1, 0)] - s[(0, 1)],
    ) / 2.0
}

fn finite_difference_jacobian(f: &FingerGeometry<f64>, q: [f64; 4]) -> Matrix3x4<f64> {
    let h = 1e-6;
    let a = f.orientation(q);
    let columns: Vec<Vector3<f64>> = (0..4)
        .map(|k| {
            let (mut plus, mut minus) = (q, q);
            plus[k] += h;
            minus[k] -= h;
            let derivative = (f.orientation(plus) - f.orientation(minus)) / (2.0 * h);
            vee(&(derivative * a.transpose()))
        })
        .collect();
    Matrix3x4::from_columns(&columns)
}

/// The appendix's J_w as printed (before A_gamma).
fn printed_jacobian(kind: FingerKind, q: [f64; 4]) -> Matrix3x4<f64> {
    let (s0, c0) = q[0].sin_cos();
    let (s1, c1) = q[1].sin_cos();
    match kind {
        FingerKind::Finger => Matrix3x4::new(
            0.0,
            -s0,
            c0 * s1,
            c0 * s1,
            0.0,
            c0,
            s0 * s1,
            s0 * s1,
            1.0,
            0.0,
            c1,
            c1,
        ),
        FingerKind::Thumb => {
            Matrix3x4::new(0.0, s0, s0, s0, 0.0, -c0, -c0, -c0, 1.0, 0.0, 0.0, 0.0)
        }
    }
}

fn any_kind() -> impl Strategy<Value = FingerKind> {
    prop_oneof![Just(FingerKind::Finger), Just(FingerKind::Thumb)]
}

proptest! {
    #[test]
    fn orientations_are_rotations(kind in any_kind(), gamma in -1.0f64..1.0, q in proptest::array::uniform4(-1.6f64..1.6)) {
        let a = geometry(kind, gamma).orientation(q);
        prop_assert!((a * a.transpose() - Matrix3::identity()).abs().max() < 1e-12);
        prop_assert!((a.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_rotational_jacobian_is_the_derivative_of_the_orientation(
        kind in any_kind(), gamma in -1.0f64..1.0, q in proptest::array::uniform4(-1.6f64..1.6)
    ) {
        let f = geometry(kind, gamma);
        let numeric = finite_difference_jacobian(&f, q);
        prop_assert!((f.rotational_jacobian(q) - numeric).abs().max() < 1e-6, "{} vs {}", f.rotational_jacobian(q), numeric);
    }

    #[test]
    fn contact_points_lie_on_the_fingertip_sphere(q in proptest::array::uniform4(-1.6f64..1.6), alpha in -1.5f64..1.5, beta in -3.1f64..3.1) {
        let f = geometry(FingerKind::Finger, 0.2);
        let (point, normal) = f.contact(q, alpha, beta);
        prop_assert!(((point - f.fingertip_origin(q)).norm() - 9.0).abs() < 1e-9);
        prop_assert!((normal.norm() - 1.0).abs() < 1e-12);
    }
}

/// What notes.md says, checked: the printed J_w has the right axes with
/// permuted components, so it is not the derivative of the printed A_T.
#[test]
fn the_printed_jacobian_does_not_match_the_printed_orientation() {
    let q = [0.4, 0.3, 0.5, 0.2];
    for kind in [FingerKind::Finger, FingerKind::Thumb] {
        let f = geometry(kind, 0.0);
        let numeric = finite_difference_jacobian(&f, q);
        let printed = printed_jacobian(kind, q);
        assert!((printed - numeric).abs().max() > 0.3, "{kind:?}");
        // Same axis directions up to a permutation of components: equal norms
        // column by column.
        for k in 0..4 {
            assert!((printed.column(k).norm() - numeric.column(k).norm()).abs() < 1e-9);
        }
    }
}

#[test]
fn the_shipped_hand_loads() {
    let hand = LmsHandFile::load(&repository_root().join("hands/lms/average-adult.toml")).unwrap();
    assert_eq!(hand.hand.fingers[0].kind, FingerKind::Thumb);
    assert!(
        hand.hand.fingers[1..]
            .iter()
            .all(|f| f.kind == FingerKind::Finger)
    );
}
