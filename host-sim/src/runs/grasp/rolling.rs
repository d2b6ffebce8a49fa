//! The ground truth of a grasp scenario by an independent route: the
//! object's prescribed motion, and each fingertip sphere kept on the object
//! by integrating the finger's joint velocities from the velocities alone,
//! in continuous time, without the tracker's equations.
//!
//! Per finger, at every instant: the fingertip sphere (centre `O_T`,
//! radius `r`) touches the object where the object's outward normal at
//! the foot of `O_T` meets the sphere (`p = O_T - r n`; the foot on a
//! cylinder is radial from the axis, on a sphere radial from the centre, on
//! a box face along the face's normal). Rolling without slipping says the
//! finger's material point at `p` moves as the object's material point at
//! `p` does: `J_p(q) q' = v_B + w_B x (p - O_B)`, three equations (the
//! normal one keeps the contact, the two tangential ones forbid slip) in the
//! four joint rates. `J_p`, the velocity of the point of the fingertip body
//! at `p` per joint rate, comes from the forward kinematics alone (central
//! differences of the fingertip frame); the redundant rate is resolved by
//! the least joint velocity (the pseudo-inverse), and the contact's normal
//! distance is held by a Baumgarte term (its drift over a run is below a
//! micrometre without it). The joints are integrated by fourth-order
//! Runge-Kutta at [`SUBSTEPS`] steps a sample, in `f64`.
//!
//! The contact coordinates a tracker starts from (`alpha, beta` on the
//! fingertip, `eta, zeta` on the object) are read from the geometry at each
//! sample. What it shares with the tracker is the hand's forward kinematics
//! and the surfaces' shapes, not the rolling step (the appendix's (A3)) nor
//! its solver; [`slip`] checks the result from positions at two close
//! instants.

use super::truth::{Truth, TruthError, TruthStep, initial_grasp};
use crate::files::grasp::GraspScenario;
use handctl_core::grasp::tracking::{Contact, Surface, TrackState, orthonormalise, rotation};
use handctl_core::joint_model::{ProfileShape, ShapeProgress};
use handctl_core::kinematics::FingerGeometry;
use nalgebra::{Matrix3, Matrix3x4, Vector3, Vector4};

/// One Runge-Kutta step's end: its time and the three fingers' joints.
type FineStep = (f64, [[f64; 4]; 3]);

/// Runge-Kutta steps a sample period.
pub const SUBSTEPS: usize = 40;

/// Time constant of the contact's normal correction, seconds.
const CONTACT_TIME_CONSTANT_S: f64 = 0.005;

/// The object's prescribed motion: pose and velocity at a time.
#[derive(Clone, Copy, Debug)]
struct Motion {
    start_position: Vector3<f64>,
    start_orientation: Matrix3<f64>,
    axis: Vector3<f64>,
    angle: f64,
    translation: Vector3<f64>,
    hold_s: f64,
    duration_s: f64,
}

/// The object's pose and velocity (palm frame) at an instant.
#[derive(Clone, Copy, Debug)]
struct ObjectState {
    position: Vector3<f64>,
    orientation: Matrix3<f64>,
    velocity: Vector3<f64>,
    angular_velocity: Vector3<f64>,
}

impl Motion {
    fn progress(&self, t_s: f64) -> f64 {
        ProfileShape::MinimumJerk.progress((t_s - self.hold_s) / self.duration_s)
    }

    fn at(&self, t_s: f64) -> ObjectState {
        let s = self.progress(t_s);
        // The progress's rate by central differences of the prescribed law.
        let h = 1e-6;
        let rate = (self.progress(t_s + h) - self.progress(t_s - h)) / (2.0 * h);
        let orientation =
            orthonormalise(&(self.start_orientation * rotation(self.axis * (self.angle * s))));
        ObjectState {
            position: self.start_position + self.translation * s,
            orientation,
            velocity: self.translation * rate,
            // About the object's own axis: in the palm frame, A_B axis.
            angular_velocity: orientation * self.axis * (self.angle * rate),
        }
    }
}

/// Where the fingertip sphere centred at `centre` touches `surface` of the
/// object at `object`: the contact point, the object's outward normal there
/// (palm frame), the point in the object frame, and the gap (distance from
/// the sphere to the surface, mm; zero in contact).
fn contact_geometry(
    surface: &Surface<f64>,
    object: &ObjectState,
    centre: Vector3<f64>,
    tip_radius: f64,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, f64) {
    let local = object.orientation.transpose() * (centre - object.position);
    let (normal_b, surface_b, distance) = match *surface {
        Surface::Cylinder { radius } => {
            let radial = Vector3::new(local.x, local.y, 0.0);
            let n = radial.try_normalize(1e-12).unwrap_or_else(Vector3::x);
            (
                n,
                n * radius + Vector3::z() * local.z,
                radial.norm() - radius,
            )
        }
        Surface::Sphere { radius } => {
            let n = local.try_normalize(1e-12).unwrap_or_else(Vector3::x);
            (n, n * radius, local.norm() - radius)
        }
        Surface::BoxFace { side, half_width } => {
            let n = Vector3::new(0.0, side, 0.0);
            (
                n,
                Vector3::new(local.x, side * half_width, local.z),
                side * local.y - half_width,
            )
        }
    };
    let normal = object.orientation * normal_b;
    let point_b = surface_b;
    let point = object.position + object.orientation * point_b;
    (point, normal, point_b, distance - tip_radius)
}

/// `J_p`: the velocity of the fingertip body's point now at `point` per
/// joint rate, by central differences of the fingertip frame.
fn point_jacobian(
    finger: &FingerGeometry<f64>,
    q: [f64; 4],
    point: Vector3<f64>,
) -> Matrix3x4<f64> {
    let (origin, orientation) = finger.fingertip_frame(q);
    let body = orientation.transpose() * (point - origin);
    let h = 1e-7;
    let mut jacobian = Matrix3x4::zeros();
    for k in 0..4 {
        let moved = |d: f64| {
            let mut qk = q;
            qk[k] += d;
            let (o, a) = finger.fingertip_frame(qk);
            o + a * body
        };
        jacobian.set_column(k, &((moved(h) - moved(-h)) / (2.0 * h)));
    }
    jacobian
}

/// The joint rates of one finger at `q` that roll its fingertip on the
/// object without slipping (least joint velocity), with the contact's
/// normal gap corrected.
fn joint_rates(
    finger: &FingerGeometry<f64>,
    surface: &Surface<f64>,
    object: &ObjectState,
    q: [f64; 4],
) -> Vector4<f64> {
    let (centre, _) = finger.fingertip_frame(q);
    let (point, normal, _, gap) =
        contact_geometry(surface, object, centre, finger.fingertip_radius);
    let object_velocity =
        object.velocity + object.angular_velocity.cross(&(point - object.position));
    let wanted = object_velocity - normal * (gap / CONTACT_TIME_CONSTANT_S);
    let j = point_jacobian(finger, q, point);
    // Least-norm solution of J q' = wanted: J^T (J J^T)^-1 wanted.
    let jjt = j * j.transpose();
    match jjt.try_inverse() {
        Some(inverse) => j.transpose() * (inverse * wanted),
        None => Vector4::zeros(),
    }
}

/// The tracker's state of the three fingers at `q` on the object at
/// `object`: the contacts read from the geometry.
fn state_at(
    fingers: &[FingerGeometry<f64>; 3],
    surfaces: &[Surface<f64>; 3],
    object: &ObjectState,
    q: [[f64; 4]; 3],
) -> TrackState<f64> {
    let contacts = core::array::from_fn(|i| {
        let (origin, orientation) = fingers[i].fingertip_frame(q[i]);
        let (_, normal, point_b, _) =
            contact_geometry(&surfaces[i], object, origin, fingers[i].fingertip_radius);
        // The fingertip's normal at the contact, its frame: -n.
        let n_t = orientation.transpose() * -normal;
        let (alpha, beta) = (n_t.z.clamp(-1.0, 1.0).asin(), n_t.y.atan2(n_t.x));
        let (eta, zeta) = match surfaces[i] {
            Surface::Cylinder { .. } => (point_b.y.atan2(point_b.x), point_b.z),
            Surface::Sphere { .. } => (
                point_b.y.atan2(point_b.x),
                point_b.z.atan2(point_b.xy().norm()),
            ),
            Surface::BoxFace { .. } => (point_b.x, point_b.z),
        };
        Contact {
            alpha,
            beta,
            eta,
            zeta,
        }
    });
    TrackState {
        position: object.position,
        orientation: object.orientation,
        contacts,
        q,
    }
}

/// Integrates the three fingers' joints from `t0` over `dt` (one RK4 step).
fn rk4(
    fingers: &[FingerGeometry<f64>; 3],
    surfaces: &[Surface<f64>; 3],
    motion: &Motion,
    q: [[f64; 4]; 3],
    t0: f64,
    dt: f64,
) -> [[f64; 4]; 3] {
    let rates = |t: f64, q: &[[f64; 4]; 3]| -> [Vector4<f64>; 3] {
        let object = motion.at(t);
        core::array::from_fn(|i| joint_rates(&fingers[i], &surfaces[i], &object, q[i]))
    };
    let add = |q: &[[f64; 4]; 3], k: &[Vector4<f64>; 3], f: f64| -> [[f64; 4]; 3] {
        core::array::from_fn(|i| core::array::from_fn(|j| q[i][j] + k[i][j] * f))
    };
    let k1 = rates(t0, &q);
    let k2 = rates(t0 + dt / 2.0, &add(&q, &k1, dt / 2.0));
    let k3 = rates(t0 + dt / 2.0, &add(&q, &k2, dt / 2.0));
    let k4 = rates(t0 + dt, &add(&q, &k3, dt));
    core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            q[i][j] + dt / 6.0 * (k1[i][j] + 2.0 * k2[i][j] + 2.0 * k3[i][j] + k4[i][j])
        })
    })
}

/// The scenario's truth by rolling in continuous time (module
/// documentation): the same start and motion as
/// [`super::truth::ground_truth`], the fingers integrated.
pub fn rolling_truth(scenario: &GraspScenario) -> Result<Truth, TruthError> {
    integrate(scenario, None)
}

fn motion_of(scenario: &GraspScenario, start: &TrackState<f64>) -> Motion {
    Motion {
        start_position: start.position,
        start_orientation: start.orientation,
        axis: Vector3::from(scenario.motion.axis),
        angle: scenario.motion.angle,
        translation: Vector3::from(scenario.motion.translation),
        hold_s: scenario.hold_s,
        duration_s: scenario.motion.duration_s,
    }
}

/// [`rolling_truth`], and with `fine` every Runge-Kutta step's time and
/// joints.
fn integrate(
    scenario: &GraspScenario,
    mut fine: Option<&mut Vec<FineStep>>,
) -> Result<Truth, TruthError> {
    let (fingers, surfaces, shape, start) = initial_grasp(scenario)?;
    let motion = motion_of(scenario, &start);
    let period = 1.0 / scenario.rate_hz;
    let dt = period / SUBSTEPS as f64;
    let mut q = start.q;
    let mut steps = Vec::with_capacity(scenario.samples());
    for k in 0..scenario.samples() {
        let t_s = k as f64 * period;
        if k > 0 {
            for s in 0..SUBSTEPS {
                let t = (k - 1) as f64 * period + s as f64 * dt;
                q = rk4(&fingers, &surfaces, &motion, q, t, dt);
                if let Some(fine) = fine.as_deref_mut() {
                    fine.push((t + dt, q));
                }
            }
        }
        if q.iter().flatten().any(|v| !v.is_finite()) {
            return Err(TruthError::CannotFollow {
                t_s,
                finger: 0,
                detail: "the joint rates are not finite".to_string(),
            });
        }
        let state = if k == 0 {
            start
        } else {
            state_at(&fingers, &surfaces, &motion.at(t_s), q)
        };
        steps.push(TruthStep { t_s, state });
    }
    Ok(Truth {
        fingers,
        surfaces,
        shape,
        steps,
    })
}

/// How well a truth keeps rolling contact, from positions alone.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlipReport {
    /// The largest distance between a fingertip sphere and the surface, mm.
    pub worst_gap_mm: f64,
    /// The largest slip: the fingertip's material point at the contact
    /// against the object's, mm per second.
    pub worst_slip_mm_s: f64,
    /// The largest speed of the contact's material point on the object,
    /// mm per second (what rolling moves it by).
    pub worst_speed_mm_s: f64,
}

/// Checks the rolling truth of `scenario` from positions alone, at every
/// Runge-Kutta step `t` with its neighbours `t - d` and `t + d`: each
/// fingertip's gap to the surface at `t`, and the slip, the fingertip
/// body's point at the contact at `t` against the object's point there,
/// each carried by its own motion (the finger's joints, the prescribed
/// pose) from `t - d` to `t + d` (a central difference: rolling separates
/// the two points at second order in `d`, which cancels).
pub fn slip(scenario: &GraspScenario) -> Result<SlipReport, TruthError> {
    let mut fine = Vec::new();
    let truth = integrate(scenario, Some(&mut fine))?;
    let motion = motion_of(scenario, &truth.steps[0].state);
    let mut report = SlipReport::default();
    for w in fine.windows(3) {
        let ((t0, q0), (t1, q1), (t2, q2)) = (w[0], w[1], w[2]);
        let object = motion.at(t1);
        let (before, after) = (motion.at(t0), motion.at(t2));
        for i in 0..3 {
            let finger = &truth.fingers[i];
            let (origin, orientation) = finger.fingertip_frame(q1[i]);
            let (point, _, _, gap) =
                contact_geometry(&truth.surfaces[i], &object, origin, finger.fingertip_radius);
            report.worst_gap_mm = report.worst_gap_mm.max(gap.abs());
            let body = orientation.transpose() * (point - origin);
            let on_finger = |q: [f64; 4]| {
                let (o, a) = finger.fingertip_frame(q);
                o + a * body
            };
            let in_object = object.orientation.transpose() * (point - object.position);
            let on_object = |state: &ObjectState| state.position + state.orientation * in_object;
            let finger_moved = on_finger(q2[i]) - on_finger(q0[i]);
            let object_moved = on_object(&after) - on_object(&before);
            let span = t2 - t0;
            report.worst_slip_mm_s = report
                .worst_slip_mm_s
                .max((finger_moved - object_moved).norm() / span);
            report.worst_speed_mm_s = report.worst_speed_mm_s.max(object_moved.norm() / span);
        }
    }
    Ok(report)
}
