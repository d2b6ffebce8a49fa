use super::*;
use crate::grasp::pitch_yaw_roll;

#[test]
fn angles_round_trip_and_gimbal_lock_is_handled() {
    let phi = [0.3f64, -0.4, 1.2];
    let back = pitch_yaw_roll_of(&pitch_yaw_roll(phi));
    assert!(
        back.iter().zip(phi).all(|(a, b)| (a - b).abs() < 1e-12),
        "{back:?}"
    );
    // phi2 = 90 degrees: only phi1 + phi3 is defined; roll is set to 0.
    let locked = pitch_yaw_roll([0.2f64, core::f64::consts::FRAC_PI_2, 0.5]);
    let angles = pitch_yaw_roll_of(&locked);
    assert_eq!(angles[2], 0.0);
    assert!((pitch_yaw_roll(angles) - locked).abs().max() < 1e-9);
}

/// The exact columns of [`FingerStep::analytic_columns`] against
/// central differences of the residuals (f64, step 1e-6: truncation
/// and rounding below 1e-7), for each kind of surface, away from the
/// previous state so that no term vanishes by symmetry.
#[test]
fn the_exact_jacobian_columns_are_the_residuals_derivatives() {
    let fingers = crate::kinematics::LmsHand::<f64>::average_adult().tracking_fingers();
    let surfaces = [
        Surface::Cylinder { radius: 30.0 },
        Surface::Sphere { radius: 35.0 },
        Surface::BoxFace {
            side: -1.0,
            half_width: 22.0,
        },
    ];
    let previous = TrackState {
        position: Vector3::new(40.0, -10.0, 60.0),
        orientation: pitch_yaw_roll([0.2, -0.3, 0.4]),
        contacts: [Contact {
            alpha: 0.3,
            beta: -0.5,
            eta: 0.7,
            zeta: 0.2,
        }; 3],
        q: [
            [0.2, 0.3, 0.4, 0.5],
            [0.1, 0.2, 0.6, 0.4],
            [-0.1, 0.1, 0.5, 0.3],
        ],
    };
    let position = Vector3::new(40.3, -9.8, 60.4);
    let delta_theta = Vector3::new(0.02, -0.15, 0.08);
    let contact = Contact {
        alpha: 0.35,
        beta: -0.45,
        eta: 0.74,
        zeta: 0.23,
    };
    let q = [0.15, 0.35, 0.45, 0.55];
    let turn = rotation_right_jacobian(delta_theta);
    let levers = [RollingLever::Previous, RollingLever::Mean];
    for (lever, (i, (finger, surface))) in levers.into_iter().flat_map(|lever| {
        (fingers.iter().zip(&surfaces).enumerate()).map(move |finger| (lever, finger))
    }) {
        let step = FingerStep::new(finger, surface, &previous, i)
            .unwrap()
            .with_lever(lever);
        let frame = finger.fingertip_frame(q);
        let finger_half = step.finger_side(&frame, q, contact.alpha, contact.beta);
        let surface_half = step.surface_side(contact.eta, contact.zeta);
        let a_b = step.orientation_of(delta_theta);
        let object = step.object_side(position, delta_theta, &a_b, &surface_half);
        let exact = step.analytic_columns(
            &frame,
            &contact,
            &surface_half,
            &object,
            &finger_half,
            &a_b,
            &turn,
        );
        let h = 1e-6;
        for (column, exact) in exact.iter().enumerate() {
            let at = |d: f64| {
                let mut x = [0.0; 10];
                x[column] = d;
                let moved = Contact {
                    alpha: contact.alpha + x[6],
                    beta: contact.beta + x[7],
                    eta: contact.eta + x[8],
                    zeta: contact.zeta + x[9],
                };
                step.residuals(
                    position + Vector3::new(x[0], x[1], x[2]),
                    delta_theta + Vector3::new(x[3], x[4], x[5]),
                    moved,
                    q,
                )
            };
            let (up, down) = (at(h), at(-h));
            for row in 0..7 {
                let difference = (up[row] - down[row]) / (2.0 * h);
                assert!(
                    (difference - exact[row]).abs() <= 1e-6 * (1.0 + difference.abs()),
                    "{lever:?}, surface {i}, column {column}, row {row}: {difference} against {}",
                    exact[row]
                );
            }
        }
        let chain = finger.chain(q);
        for joint in 0..4 {
            let exact = step.joint_column(&chain, joint, &finger_half, &object);
            let at = |d: f64| {
                let mut moved = q;
                moved[joint] += d;
                step.residuals(position, delta_theta, contact, moved)
            };
            let (up, down) = (at(h), at(-h));
            for row in 0..7 {
                let difference = (up[row] - down[row]) / (2.0 * h);
                assert!(
                    (difference - exact[row]).abs() <= 1e-6 * (1.0 + difference.abs()),
                    "{lever:?}, surface {i}, joint {joint}, row {row}: {difference} against {}",
                    exact[row]
                );
            }
        }
    }
}

/// The right Jacobian against differences of the rotation itself, on
/// both sides of the series' switch.
#[test]
fn the_rotation_right_jacobian_is_the_rotation_derivative() {
    let w = Vector3::new(0.3, -1.2, 0.7);
    for d in [
        Vector3::new(0.01, -0.02, 0.03),
        Vector3::new(0.05, 0.06, -0.04),
        Vector3::new(0.4, -0.9, 0.2),
    ] {
        let turn = rotation_right_jacobian(d);
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = 1e-6;
            let difference = (rotation(d + e) * w - rotation(d - e) * w) / 2e-6;
            let exact = rotation(d) * turn.column(k).into_owned().cross(&w);
            assert!(
                (difference - exact).amax() < 1e-8,
                "{d} {k}: {difference} {exact}"
            );
        }
    }
}

#[test]
fn small_rotations_are_re_orthonormalised() {
    let a = orthonormalise(&small_rotation(Vector3::new(0.01f64, -0.02, 0.03)));
    assert!((a * a.transpose() - Matrix3::identity()).abs().max() < 1e-12);
    assert!((a.determinant() - 1.0).abs() < 1e-12);
}
