//! The initial grasp (seed 003, section 3.2) recovers a planted object: the
//! fingers are first placed on a known object by inverse kinematics (the
//! ground truth), then the solver gets only their joint angles and the
//! partial contact knowledge, and must find the pose and the unknown
//! dimension.

use handctl_core::grasp::{
    InitialGrasp, ObjectShape, guess_initial_grasp, pitch_yaw_roll, solve_initial_grasp,
};
use handctl_core::solver::{LmOptions, LmReport, SolveError};
use handctl_tests::grasp::{NOMINAL, fingers, place_all};
use nalgebra::{Matrix3, Vector3};

fn truth(
    position: Vector3<f64>,
    angles: [f64; 3],
    contacts: [(f64, f64); 3],
    shape_unknowns: [f64; 3],
) -> InitialGrasp<f64> {
    InitialGrasp {
        position,
        angles,
        fingertip_contacts: contacts,
        shape_unknowns,
        report: LmReport {
            iterations: 0,
            residual: 0.0,
        },
    }
}

fn angles_of(a: &Matrix3<f64>) -> [f64; 3] {
    // The paper's identification (section 3.1), away from gimbal lock.
    let p2 = a[(0, 2)].asin();
    [
        (-a[(1, 2)]).atan2(a[(2, 2)]),
        p2,
        (-a[(0, 1)]).atan2(a[(0, 0)]),
    ]
}

struct Planted {
    shape: ObjectShape<f64>,
    truth: InitialGrasp<f64>,
    q: [[f64; 4]; 3],
}

fn check(planted: &Planted, tolerance_mm: f64) -> InitialGrasp<f64> {
    let fingers = fingers();
    let t = &planted.truth;
    let mut guess = *t;
    guess.position += Vector3::new(3.0, -2.0, 2.0);
    guess.angles = t.angles.map(|a| a + 0.05);
    guess.fingertip_contacts = t.fingertip_contacts.map(|(a, b)| (a + 0.1, b - 0.1));
    guess.shape_unknowns = [
        t.shape_unknowns[0] * 1.1,
        t.shape_unknowns[1] + 0.05 * t.shape_unknowns[1].abs().max(1.0),
        t.shape_unknowns[2] - 0.05 * t.shape_unknowns[2].abs().max(1.0),
    ];
    let solved = solve_initial_grasp(
        &fingers,
        &planted.q,
        &planted.shape,
        &guess,
        &LmOptions::default(),
    )
    .unwrap();
    assert!(
        (solved.shape_unknowns[0] - t.shape_unknowns[0]).abs() < tolerance_mm,
        "{solved:?} vs {t:?}"
    );
    assert!(
        (solved.position - t.position).norm() < tolerance_mm,
        "{solved:?} vs {t:?}"
    );
    assert!(solved.report.residual < 1e-8);
    // The controller's path: a guess from the fingertips alone and a
    // nominal dimension 10 % off.
    let from_fingertips = guess_initial_grasp(
        &fingers,
        &planted.q,
        &planted.shape,
        t.shape_unknowns[0] * 1.1,
    )
    .unwrap();
    let again = solve_initial_grasp(
        &fingers,
        &planted.q,
        &planted.shape,
        &from_fingertips,
        &LmOptions::default(),
    )
    .unwrap_or_else(|e| panic!("from {from_fingertips:?}: {e:?}"));
    assert!(
        (again.shape_unknowns[0] - t.shape_unknowns[0]).abs() < tolerance_mm,
        "{again:?} vs {t:?}"
    );
    assert!((again.position - t.position).norm() < tolerance_mm);
    solved
}

fn fingertips() -> [Vector3<f64>; 3] {
    let f = fingers();
    core::array::from_fn(|i| f[i].fingertip_origin(NOMINAL[i]))
}

#[test]
fn a_sphere_is_recovered() {
    let f = fingers();
    let r_tip = f[0].fingertip_radius;
    let p = fingertips();
    let centre = (p[0] + p[1] + p[2]) / 3.0;
    let u = p.map(|pi| (pi - centre).normalize());
    // Smaller than the nominal fingertips' reach, so every finger closes on it.
    let radius = p
        .iter()
        .map(|pi| (pi - centre).norm())
        .fold(f64::INFINITY, f64::min)
        - r_tip
        - 3.0;
    // B: roll chosen so that contact 1 lies in B's xz plane (psi1 = 0).
    let (phi1, phi2) = (0.2, -0.15);
    let v = pitch_yaw_roll([phi1, phi2, 0.0]).transpose() * u[0];
    let phi = [phi1, phi2, v.y.atan2(v.x)];
    let a_b = pitch_yaw_roll(phi);
    let c_b = u.map(|ui| a_b.transpose() * (ui * radius));
    let shape = ObjectShape::Sphere {
        a: c_b[0].z,
        b: c_b[1].z,
        c: c_b[2].z,
    };
    let psi = [0.0, c_b[1].y.atan2(c_b[1].x), c_b[2].y.atan2(c_b[2].x)];
    assert!(c_b[0].y.abs() < 1e-9);
    let (q, contacts) = place_all(u.map(|ui| centre + ui * radius), u);
    let truth = truth(centre, phi, contacts, [radius, psi[1], psi[2]]);
    check(&Planted { shape, truth, q }, 1e-6);
}

#[test]
fn a_cylinder_is_recovered() {
    let c = handctl_tests::grasp::planted_cylinder();
    let phi = angles_of(&c.orientation);
    assert!((pitch_yaw_roll(phi) - c.orientation).abs().max() < 1e-9);
    let shape = ObjectShape::Cylinder {
        a: c.heights[0],
        b: c.heights[1],
        c: c.heights[2],
    };
    let psi = c.normals.map(|ui| {
        let local = c.orientation.transpose() * ui;
        local.y.atan2(local.x)
    });
    let truth = truth(c.centre, phi, c.fingertip, [c.radius, psi[1], psi[2]]);
    check(
        &Planted {
            shape,
            truth,
            q: c.q,
        },
        1e-6,
    );
}

#[test]
fn a_parallelepiped_is_recovered() {
    let f = fingers();
    let r_tip = f[0].fingertip_radius;
    let p = fingertips();
    let y = (p[0] - (p[1] + p[2]) / 2.0).normalize();
    let across = p[1] - p[2];
    let x = (across - y * across.dot(&y)).normalize();
    let z = x.cross(&y);
    let a_b = Matrix3::from_columns(&[x, y, z]);
    let phi = angles_of(&a_b);
    // The thumb's face through its contact; the other face through the mean
    // of the index and middle contacts.
    let thumb_contact = p[0] - y * r_tip;
    let other_face = ((p[1] + p[2]) / 2.0 + y * r_tip).dot(&y);
    let width = thumb_contact.dot(&y) - other_face;
    let (length, height, e) = (80.0, 50.0, 25.0);
    let mid_y = (thumb_contact.dot(&y) + other_face) / 2.0;
    let centre_x = thumb_contact.dot(&x) - (length / 2.0 - e);
    let centre_z = (thumb_contact.dot(&z) + p[1].dot(&z) + p[2].dot(&z)) / 3.0;
    let origin = x * centre_x + y * mid_y + z * centre_z;
    let contact_points = [
        thumb_contact,
        p[1] + y * r_tip - y * ((p[1] + y * r_tip).dot(&y) - other_face),
        p[2] + y * r_tip - y * ((p[2] + y * r_tip).dot(&y) - other_face),
    ];
    let local = contact_points.map(|c| a_b.transpose() * (c - origin));
    let shape = ObjectShape::Parallelepiped {
        length,
        height,
        e,
        a: local[0].z + height / 2.0,
        b: local[1].z + height / 2.0,
        c: local[2].z + height / 2.0,
    };
    let (q, contacts) = place_all(contact_points, [y, -y, -y]);
    let truth = truth(origin, phi, contacts, [width, local[1].x, local[2].x]);
    check(&Planted { shape, truth, q }, 1e-6);
}

#[test]
fn an_impossible_grasp_is_a_typed_error() {
    // Joint angles that cannot touch a sphere of any radius with these
    // contact heights: the solver reports non-convergence, not a NaN.
    let shape = ObjectShape::Sphere {
        a: 500.0,
        b: -500.0,
        c: 0.0,
    };
    let guess = InitialGrasp {
        position: Vector3::new(120.0, 0.0, 0.0),
        angles: [0.0; 3],
        fingertip_contacts: [(0.0, 0.0); 3],
        shape_unknowns: [30.0, 1.0, 2.0],
        report: LmReport {
            iterations: 0,
            residual: 0.0,
        },
    };
    let options = LmOptions {
        max_iterations: 30,
        ..LmOptions::default()
    };
    let result = solve_initial_grasp(&fingers(), &NOMINAL, &shape, &guess, &options);
    assert!(
        matches!(result, Err(SolveError::NonConvergence { iterations, residual }) if iterations > 0 && residual > 1.0),
        "{result:?}"
    );
}
