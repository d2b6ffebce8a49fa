//! Tracking the grasped object through rolling contacts (seed 003, section
//! 3.1 and appendix): each step solves (1'), (2') and (3') for the object's
//! displacement `delta O_B` and rotation `delta theta`, the contact
//! coordinates `(alpha, beta)` on each fingertip and `(eta, zeta)` on the
//! object, and six joint parameters taken as unknowns (the paper's case 1,
//! the abduction-adduction joints `q0, q1` of each finger; case 2 `q2, q3`;
//! any six configurable).
//!
//! Per finger, 7 equations: (1') position (3); (2') the fingertip normal
//! orthogonal to the object surface's two tangents at the contact (the 2
//! independent components of the normals' equality, smooth in `(eta,
//! zeta)`); (3') rolling without slipping, linearised about the previous
//! step as the appendix writes it (A3), its 2 tangential components (the
//! normal one restates to first order that contact is kept, which (1')
//! says exactly; kept, it makes the step inconsistent at second order and
//! nearly singular). With one weak equation per re-solved joint pulling it
//! towards its reading ([`MEASUREMENT_PULL`]; the joints are measured, and
//! without the pull the grasp can slide along the object while they
//! follow), 27 residuals in 24 unknowns, solved by Levenberg-Marquardt
//! (Newton-Raphson with damping). Exact readings give an exact solution.
//!
//! The orientation is updated with the exact rotation of `delta theta`
//! ([`rotation`]; the paper's small-rotation matrix `A_theta`,
//! [`small_rotation`], is its first-order form and not orthonormal), kept
//! orthonormal by Gram-Schmidt against rounding, and pitch, yaw and roll are
//! extracted as section 3.1 does, with the gimbal-lock case (`|cos phi2| <
//! 1e-9`) handled by setting roll to zero.
//!
//! The same residuals, with other unknowns, give the ground truth of a
//! prescribed object motion (the Kerr-Roth inverse step, [`follow`]).

use crate::kinematics::FingerGeometry;
use crate::real::Real;
use crate::solver::{LmOptions, LmReport, SolveError, solve, solve_with_jacobian};
use nalgebra::{Matrix3, SVector, Vector3};

/// The object's surface under one fingertip, parametrised by `(eta, zeta)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface<T> {
    /// Cylinder about `z`: `(R C eta, R S eta, zeta)`.
    Cylinder {
        /// Radius.
        radius: T,
    },
    /// Sphere: `R (C zeta C eta, C zeta S eta, S zeta)`.
    Sphere {
        /// Radius.
        radius: T,
    },
    /// A box face `y = side * half_width`: `(eta, side * half_width, zeta)`.
    BoxFace {
        /// +1 or -1.
        side: T,
        /// Half the box's width.
        half_width: T,
    },
}

impl<T: Real> Surface<T> {
    /// The surface's two tangent directions at `(eta, zeta)`, frame `B`
    /// (the parametrisation's derivatives, so they vary smoothly).
    pub fn tangents(&self, eta: T, zeta: T) -> (Vector3<T>, Vector3<T>) {
        match *self {
            Surface::Cylinder { .. } => {
                let (s, c) = eta.sine_cosine();
                (Vector3::new(-s, c, T::zero()), Vector3::z())
            }
            Surface::Sphere { .. } => {
                let (se, ce) = eta.sine_cosine();
                let (sz, cz) = zeta.sine_cosine();
                (
                    Vector3::new(-se, ce, T::zero()),
                    Vector3::new(-sz * ce, -sz * se, cz),
                )
            }
            Surface::BoxFace { .. } => (Vector3::x(), Vector3::z()),
        }
    }

    /// Point and outward normal at `(eta, zeta)`, frame `B`.
    pub fn at(&self, eta: T, zeta: T) -> (Vector3<T>, Vector3<T>) {
        match *self {
            Surface::Cylinder { radius } => {
                let (s, c) = eta.sine_cosine();
                (
                    Vector3::new(radius * c, radius * s, zeta),
                    Vector3::new(c, s, T::zero()),
                )
            }
            Surface::Sphere { radius } => {
                let (se, ce) = eta.sine_cosine();
                let (sz, cz) = zeta.sine_cosine();
                let n = Vector3::new(cz * ce, cz * se, sz);
                (n * radius, n)
            }
            Surface::BoxFace { side, half_width } => (
                Vector3::new(eta, side * half_width, zeta),
                Vector3::new(T::zero(), side, T::zero()),
            ),
        }
    }
}

/// Contact coordinates of one finger.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Contact<T> {
    /// Latitude on the fingertip.
    pub alpha: T,
    /// Longitude on the fingertip.
    pub beta: T,
    /// First surface coordinate on the object.
    pub eta: T,
    /// Second surface coordinate on the object.
    pub zeta: T,
}

/// Everything a step starts from and produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackState<T: Real> {
    /// `^P O_B`.
    pub position: Vector3<T>,
    /// `^P A_B`, orthonormal.
    pub orientation: Matrix3<T>,
    /// Per finger.
    pub contacts: [Contact<T>; 3],
    /// Joint angles of the three fingers (measured, or re-solved where
    /// unknown).
    pub q: [[T; 4]; 3],
}

/// Which six joints are unknowns: `(finger, joint)` pairs.
pub type UnknownJoints = [(usize, usize); 6];

/// The paper's case 1: `q0` and `q1` of every finger (the thumb's
/// abduction and first flexion; the fingers' first flexion and abduction).
pub const CASE_1: UnknownJoints = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1)];
/// The paper's case 2: `q2` and `q3` of every finger.
pub const CASE_2: UnknownJoints = [(0, 2), (0, 3), (1, 2), (1, 3), (2, 2), (2, 3)];

/// Solver settings for [`track`] and [`follow`] in `f64`. The rolling
/// constraint (3') is the appendix's first-order form while (1') is exact,
/// and the readings are noisy, so the system has no exact solution: its
/// least-squares minimum is accepted when its residual is at most 2 (in
/// millimetres, or [`MEASUREMENT_PULL`] mm per radian of a re-solved joint
/// away from its reading: 2 is 3.8 degrees); beyond, the step is
/// `NonConvergence`.
pub const TRACKING_OPTIONS: LmOptions = LmOptions {
    max_iterations: 200,
    residual_tolerance: 1e-9,
    step_tolerance: 1e-14,
    initial_lambda: 1e-3,
    acceptable_residual: 2.0,
    gradient_tolerance: 1e-10,
    cost_tolerance: 1e-12,
};

/// The same in `f32`: a residual of 1e-4 mm is as small as `f32` resolves
/// at 100 mm from the palm; a step that lowers the residual by less than
/// 1e-4 of itself ends the solve; at most 40 iterations.
pub const TRACKING_OPTIONS_F32: LmOptions = LmOptions {
    max_iterations: 40,
    residual_tolerance: 1e-4,
    step_tolerance: 1e-6,
    initial_lambda: 1e-3,
    acceptable_residual: 2.0,
    gradient_tolerance: 1e-6,
    cost_tolerance: 1e-4,
};

/// [`TRACKING_OPTIONS`] or [`TRACKING_OPTIONS_F32`], by the precision of `T`.
pub fn tracking_options<T: Real>() -> LmOptions {
    if T::EPSILON > T::of(1e-10) {
        TRACKING_OPTIONS_F32
    } else {
        TRACKING_OPTIONS
    }
}

/// Weight (mm per rad) of the joint motion in [`follow`]: it picks, in the
/// finger's one-parameter family of rolling motions, the one that moves the
/// joints least, and costs the exact equations about `weight^2` of their
/// size.
pub const FOLLOW_REGULARISATION: f64 = 1e-3;

/// Weight (mm per rad) of the readings of the six re-solved joints in the
/// tracker's least squares. Weighting each equation by the inverse of its
/// noise makes the step a maximum-likelihood estimate: a reading's noise
/// of one LSB (1.3e-3 rad) moves a fingertip by about 0.1 mm, so a radian
/// of joint is worth about 80 mm of contact equation. 30 mm per radian
/// (docs/kinematics.md has the sweep) removes the near-null sliding mode
/// of the bare system and halves the pose noise of the weak pull the first
/// version used (0.1).
pub const MEASUREMENT_PULL: f64 = 30.0;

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

/// What the residuals of one finger need from the previous step, computed
/// once per step rather than once per evaluation (the previous contact
/// point, the fingertip's origin and rotational Jacobian there).
#[derive(Clone, Copy, Debug)]
pub struct FingerStep<T: Real> {
    finger: FingerGeometry<T>,
    surface: Surface<T>,
    previous_orientation: Matrix3<T>,
    previous_position: Vector3<T>,
    previous_q: [T; 4],
    previous_origin: Vector3<T>,
    jacobian: nalgebra::Matrix3x4<T>,
    lever_t: Vector3<T>,
    lever_b: Vector3<T>,
}

impl<T: Real> FingerStep<T> {
    /// Finger `index` of `previous`; `None` when `index` is not 0, 1 or 2.
    pub fn new(
        finger: &FingerGeometry<T>,
        surface: &Surface<T>,
        previous: &TrackState<T>,
        index: usize,
    ) -> Option<Self> {
        let prev_contact = previous.contacts.get(index)?;
        let prev_q = *previous.q.get(index)?;
        let previous_origin = finger.fingertip_origin(prev_q);
        let (prev_on_finger, _) = finger.contact(prev_q, prev_contact.alpha, prev_contact.beta);
        let (prev_c_b, _) = surface.at(prev_contact.eta, prev_contact.zeta);
        Some(FingerStep {
            finger: *finger,
            surface: *surface,
            previous_orientation: previous.orientation,
            previous_position: previous.position,
            previous_q: prev_q,
            previous_origin,
            jacobian: finger.rotational_jacobian(prev_q),
            lever_t: prev_on_finger - previous_origin,
            lever_b: previous.orientation * prev_c_b,
        })
    }

    /// The 7 residuals: (1') position (3); (2') the fingertip normal
    /// orthogonal to the object's two tangents at the contact (2: the
    /// normals are then opposite, the side fixed by continuity); (3')
    /// rolling, its two tangential components (2).
    pub fn residuals(
        &self,
        position: Vector3<T>,
        delta_theta: Vector3<T>,
        contact: Contact<T>,
        q: [T; 4],
    ) -> [T; 7] {
        let frame = self.finger.fingertip_frame(q);
        let finger = self.finger_side(&frame, q, contact.alpha, contact.beta);
        let surface = self.surface_side(contact.eta, contact.zeta);
        let object = self.object_side(
            position,
            delta_theta,
            &self.orientation_of(delta_theta),
            &surface,
        );
        combine(&finger, &object)
    }

    /// `A_B = A_B,prev R(delta theta)`.
    fn orientation_of(&self, delta_theta: Vector3<T>) -> Matrix3<T> {
        self.previous_orientation * rotation(delta_theta)
    }

    /// What the residuals need from the finger: the contact point and
    /// normal, and the finger's half of the rolling constraint (3').
    fn finger_side(
        &self,
        frame: &(Vector3<T>, Matrix3<T>),
        q: [T; 4],
        alpha: T,
        beta: T,
    ) -> FingerSide<T> {
        let finger = &self.finger;
        let (on_finger, normal) = finger.contact_in(frame, alpha, beta);
        let origin = on_finger - normal * finger.fingertip_radius;
        let dq = SVector::<T, 4>::from_fn(|k, _| {
            q.get(k).copied().unwrap_or_else(T::zero)
                - self.previous_q.get(k).copied().unwrap_or_else(T::zero)
        });
        let omega_t = self.jacobian * dq;
        FingerSide {
            on_finger,
            normal,
            roll: (origin - self.previous_origin) + omega_t.cross(&self.lever_t),
        }
    }

    /// The object's surface at `(eta, zeta)`: point and tangents, frame B.
    fn surface_side(&self, eta: T, zeta: T) -> (Vector3<T>, Vector3<T>, Vector3<T>) {
        let (c_b, _) = self.surface.at(eta, zeta);
        let (u, v) = self.surface.tangents(eta, zeta);
        (c_b, u, v)
    }

    /// What the residuals need from the object at `position` turned by
    /// `delta_theta` (`a_b` its orientation).
    fn object_side(
        &self,
        position: Vector3<T>,
        delta_theta: Vector3<T>,
        a_b: &Matrix3<T>,
        surface: &(Vector3<T>, Vector3<T>, Vector3<T>),
    ) -> ObjectSide<T> {
        let (c_b, u, v) = surface;
        let omega_b = self.previous_orientation * delta_theta;
        ObjectSide {
            point: position + a_b * c_b,
            t1: a_b * u,
            t2: a_b * v,
            roll: (position - self.previous_position) + omega_b.cross(&self.lever_b),
        }
    }
}

/// The finger's half of a finger's residuals.
#[derive(Clone, Copy, Debug)]
struct FingerSide<T: Real> {
    on_finger: Vector3<T>,
    normal: Vector3<T>,
    roll: Vector3<T>,
}

/// The object's half of a finger's residuals.
#[derive(Clone, Copy, Debug)]
struct ObjectSide<T: Real> {
    point: Vector3<T>,
    t1: Vector3<T>,
    t2: Vector3<T>,
    roll: Vector3<T>,
}

/// The 7 residuals from their two halves.
fn combine<T: Real>(finger: &FingerSide<T>, object: &ObjectSide<T>) -> [T; 7] {
    let d = finger.on_finger - object.point;
    // (3'): the material points at the previous contact move alike.
    let roll = finger.roll - object.roll;
    [
        d.x,
        d.y,
        d.z,
        finger.normal.dot(&object.t1),
        finger.normal.dot(&object.t2),
        roll.dot(&object.t1),
        roll.dot(&object.t2),
    ]
}

/// The 7 residuals of one finger ([`FingerStep::residuals`]); zeros when
/// `index` is not 0, 1 or 2.
#[allow(clippy::too_many_arguments)]
pub fn finger_residuals<T: Real>(
    finger: &FingerGeometry<T>,
    surface: &Surface<T>,
    previous: &TrackState<T>,
    index: usize,
    position: Vector3<T>,
    delta_theta: Vector3<T>,
    contact: Contact<T>,
    q: [T; 4],
) -> [T; 7] {
    FingerStep::new(finger, surface, previous, index).map_or([T::zero(); 7], |step| {
        step.residuals(position, delta_theta, contact, q)
    })
}

/// What one tracking step moved, and how the solve went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step<T: Real> {
    /// `delta O_B`.
    pub delta_position: Vector3<T>,
    /// `delta theta` (object frame).
    pub delta_theta: Vector3<T>,
    /// Iterations and residual.
    pub report: LmReport,
}

/// One tracking step: the object's new pose from the new joint readings.
/// `predicted` is the expected `(delta O_B, delta theta)` to start from (the
/// previous step's, for a smooth motion; zero when unknown).
#[allow(clippy::too_many_arguments)]
pub fn track<T: Real>(
    fingers: &[FingerGeometry<T>; 3],
    surfaces: &[Surface<T>; 3],
    previous: &TrackState<T>,
    measured_q: [[T; 4]; 3],
    unknown: &UnknownJoints,
    predicted: (Vector3<T>, Vector3<T>),
    options: &LmOptions,
) -> Result<(TrackState<T>, Step<T>), SolveError> {
    // x: delta O_B (3), delta theta (3), 3 x (alpha, beta, eta, zeta), 6 joints.
    let mut x0 = SVector::<T, 24>::zeros();
    let (dp, dt) = predicted;
    for (k, v) in [dp.x, dp.y, dp.z, dt.x, dt.y, dt.z].into_iter().enumerate() {
        if let Some(slot) = x0.get_mut(k) {
            *slot = v;
        }
    }
    for (i, c) in previous.contacts.iter().enumerate() {
        for (k, v) in [c.alpha, c.beta, c.eta, c.zeta].into_iter().enumerate() {
            if let Some(slot) = x0.get_mut(6 + 4 * i + k) {
                *slot = v;
            }
        }
    }
    for (k, &(f, j)) in unknown.iter().enumerate() {
        if let (Some(slot), Some(v)) =
            (x0.get_mut(18 + k), measured_q.get(f).and_then(|q| q.get(j)))
        {
            *slot = *v;
        }
    }
    let decode = |x: &SVector<T, 24>| {
        let v = |i: usize| x.get(i).copied().unwrap_or_else(T::zero);
        let mut q = measured_q;
        for (k, &(f, j)) in unknown.iter().enumerate() {
            if let Some(slot) = q.get_mut(f).and_then(|q| q.get_mut(j)) {
                *slot = v(18 + k);
            }
        }
        let contacts: [Contact<T>; 3] = core::array::from_fn(|i| Contact {
            alpha: v(6 + 4 * i),
            beta: v(7 + 4 * i),
            eta: v(8 + 4 * i),
            zeta: v(9 + 4 * i),
        });
        (
            previous.position + Vector3::new(v(0), v(1), v(2)),
            Vector3::new(v(3), v(4), v(5)),
            contacts,
            q,
        )
    };
    let steps: [Option<FingerStep<T>>; 3] = core::array::from_fn(|i| {
        let (finger, surface) = (fingers.get(i)?, surfaces.get(i)?);
        FingerStep::new(finger, surface, previous, i)
    });
    let finger_rows = |i: usize, x: &SVector<T, 24>| -> [T; 7] {
        let (position, delta_theta, contacts, q) = decode(x);
        match (steps.get(i).copied().flatten(), contacts.get(i), q.get(i)) {
            (Some(step), Some(contact), Some(qi)) => {
                step.residuals(position, delta_theta, *contact, *qi)
            }
            _ => [T::zero(); 7],
        }
    };
    let pull = T::of(MEASUREMENT_PULL);
    let f = |x: &SVector<T, 24>| {
        let mut r = SVector::<T, 27>::zeros();
        // The six joints solved for are measured too: a pull towards their
        // readings removes the near-null mode of the bare 24 x 24 system (a
        // grasp sliding along the object with those joints), while leaving
        // the exact solution of exact readings unchanged.
        for (k, &(fi, j)) in unknown.iter().enumerate() {
            let solved = x.get(18 + k).copied().unwrap_or_else(T::zero);
            let read = measured_q
                .get(fi)
                .and_then(|q| q.get(j))
                .copied()
                .unwrap_or(solved);
            if let Some(slot) = r.get_mut(21 + k) {
                *slot = pull * (solved - read);
            }
        }
        for i in 0..3 {
            for (k, v) in finger_rows(i, x).into_iter().enumerate() {
                if let Some(slot) = r.get_mut(7 * i + k) {
                    *slot = v;
                }
            }
        }
        r
    };
    // Central differences that know the structure: a finger's 7 rows
    // depend on the pose (columns 0-5), its own contact (4 columns) and its
    // own re-solved joints; the pull rows are linear. Each residual is a
    // finger half (forward kinematics) and an object half (the pose, the
    // surface): a column recomputes only the half it moves, and the
    // fingertip frame is computed once per joint setting.
    let jacobian = |x: &SVector<T, 24>| {
        let mut jac = nalgebra::SMatrix::<T, 27, 24>::zeros();
        let relative = crate::solver::difference_step::<T>();
        let (position, delta_theta, contacts, q) = decode(x);
        let v = |i: usize| x.get(i).copied().unwrap_or_else(T::zero);
        let step_of = |value: T| relative * value.abs().max(T::one());
        let axis = |k: usize, h: T| {
            let mut e = Vector3::zeros();
            if let Some(slot) = e.get_mut(k) {
                *slot = h;
            }
            e
        };
        for (i, step) in steps.iter().enumerate() {
            let (Some(step), Some(contact), Some(&qi)) = (step, contacts.get(i), q.get(i)) else {
                continue;
            };
            let frame = step.finger.fingertip_frame(qi);
            let finger = step.finger_side(&frame, qi, contact.alpha, contact.beta);
            let surface = step.surface_side(contact.eta, contact.zeta);
            let a_b = step.orientation_of(delta_theta);
            let object = step.object_side(position, delta_theta, &a_b, &surface);
            let mut column = |c: usize, h: T, up: [T; 7], down: [T; 7]| {
                for (k, (a, b)) in up.into_iter().zip(down).enumerate() {
                    if let Some(slot) = jac.get_mut((7 * i + k, c)) {
                        *slot = (a - b) / (h + h);
                    }
                }
            };
            // The pose: the object half only.
            for k in 0..3 {
                let h = step_of(v(k));
                let moved = |d: T| {
                    let p = position + axis(k, d);
                    combine(&finger, &step.object_side(p, delta_theta, &a_b, &surface))
                };
                column(k, h, moved(h), moved(-h));
            }
            for k in 0..3 {
                let h = step_of(v(3 + k));
                let moved = |d: T| {
                    let turned = delta_theta + axis(k, d);
                    let a = step.orientation_of(turned);
                    combine(&finger, &step.object_side(position, turned, &a, &surface))
                };
                column(3 + k, h, moved(h), moved(-h));
            }
            // The contact: latitude and longitude move the finger half
            // (in the same fingertip frame), eta and zeta the object half.
            let base = 6 + 4 * i;
            let h = step_of(contact.alpha);
            let moved = |d: T| {
                combine(
                    &step.finger_side(&frame, qi, contact.alpha + d, contact.beta),
                    &object,
                )
            };
            column(base, h, moved(h), moved(-h));
            let h = step_of(contact.beta);
            let moved = |d: T| {
                combine(
                    &step.finger_side(&frame, qi, contact.alpha, contact.beta + d),
                    &object,
                )
            };
            column(base + 1, h, moved(h), moved(-h));
            let h = step_of(contact.eta);
            let moved = |d: T| {
                let s = step.surface_side(contact.eta + d, contact.zeta);
                combine(&finger, &step.object_side(position, delta_theta, &a_b, &s))
            };
            column(base + 2, h, moved(h), moved(-h));
            let h = step_of(contact.zeta);
            let moved = |d: T| {
                let s = step.surface_side(contact.eta, contact.zeta + d);
                combine(&finger, &step.object_side(position, delta_theta, &a_b, &s))
            };
            column(base + 3, h, moved(h), moved(-h));
            // Its re-solved joints: the finger half, a new frame each.
            for (k, &(f, j)) in unknown.iter().enumerate() {
                if f != i {
                    continue;
                }
                let h = step_of(v(18 + k));
                let moved = |d: T| {
                    let mut qq = qi;
                    if let Some(slot) = qq.get_mut(j) {
                        *slot += d;
                    }
                    let frame = step.finger.fingertip_frame(qq);
                    combine(
                        &step.finger_side(&frame, qq, contact.alpha, contact.beta),
                        &object,
                    )
                };
                column(18 + k, h, moved(h), moved(-h));
            }
        }
        for k in 0..6 {
            if let Some(slot) = jac.get_mut((21 + k, 18 + k)) {
                *slot = pull;
            }
        }
        jac
    };
    let (x, report) = solve_with_jacobian(&f, &jacobian, x0, options)?;
    let (position, delta_theta, contacts, q) = decode(&x);
    // Exact rotations keep it orthonormal; Gram-Schmidt removes rounding.
    let orientation = orthonormalise(&(previous.orientation * rotation(delta_theta)));
    Ok((
        TrackState {
            position,
            orientation,
            contacts,
            q,
        },
        Step {
            delta_position: position - previous.position,
            delta_theta,
            report,
        },
    ))
}

/// The ground truth of one step of a prescribed object motion: given the
/// object's new position and `delta theta`, the joint angles and contacts
/// of one finger that keep rolling contact (7 equations in 8 unknowns, the
/// redundancy resolved by the least joint motion).
pub fn follow<T: Real>(
    finger: &FingerGeometry<T>,
    surface: &Surface<T>,
    previous: &TrackState<T>,
    index: usize,
    position: Vector3<T>,
    delta_theta: Vector3<T>,
    options: &LmOptions,
) -> Result<([T; 4], Contact<T>, LmReport), SolveError> {
    let (Some(prev_q), Some(prev_c)) = (previous.q.get(index), previous.contacts.get(index)) else {
        return Err(SolveError::NotFinite);
    };
    let [q0, q1, q2, q3] = *prev_q;
    let x0 = SVector::<T, 8>::from_column_slice(&[
        q0,
        q1,
        q2,
        q3,
        prev_c.alpha,
        prev_c.beta,
        prev_c.eta,
        prev_c.zeta,
    ]);
    let unpack = |x: &SVector<T, 8>| {
        let v = |i: usize| x.get(i).copied().unwrap_or_else(T::zero);
        (
            [v(0), v(1), v(2), v(3)],
            Contact {
                alpha: v(4),
                beta: v(5),
                eta: v(6),
                zeta: v(7),
            },
        )
    };
    let f = |x: &SVector<T, 8>| {
        let (q, contact) = unpack(x);
        let exact = finger_residuals(
            finger,
            surface,
            previous,
            index,
            position,
            delta_theta,
            contact,
            q,
        );
        let mut r = SVector::<T, 11>::zeros();
        for (slot, v) in r.iter_mut().zip(exact) {
            *slot = v;
        }
        // The finger's redundant degree of freedom: the least joint motion.
        for (k, (now, before)) in q.iter().zip(prev_q).enumerate() {
            if let Some(slot) = r.get_mut(7 + k) {
                *slot = T::of(FOLLOW_REGULARISATION) * (*now - *before);
            }
        }
        r
    };
    let (x, report) = solve(&f, x0, options)?;
    let (q, contact) = unpack(&x);
    Ok((q, contact, report))
}

/// The tracker over a motion: the state, and what happens when a step does
/// not converge.
///
/// A step that fails (no convergence within [`TRACKING_OPTIONS`], or a
/// reading that is not finite) leaves the state as it was: the last pose is
/// held and [`TrackOutcome::held`] says so; the next step starts again from
/// that last good state with its new readings, so the tracker recovers as
/// soon as a step converges. Consecutive failures are counted.
#[derive(Clone, Copy, Debug)]
pub struct Tracker<T: Real> {
    fingers: [FingerGeometry<T>; 3],
    surfaces: [Surface<T>; 3],
    unknown: UnknownJoints,
    state: TrackState<T>,
    predicted: (Vector3<T>, Vector3<T>),
    failures_in_a_row: u32,
}

/// The result of [`Tracker::step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackOutcome<T: Real> {
    /// The pose after the step (the last good one when `held`).
    pub position: Vector3<T>,
    /// See `position`.
    pub orientation: Matrix3<T>,
    /// The step did not converge: the pose is held.
    pub held: bool,
    /// Why, when held.
    pub error: Option<SolveError>,
    /// Failed steps in a row (0 after a good one).
    pub failures_in_a_row: u32,
    /// Levenberg-Marquardt iterations of the step (0 when it failed).
    pub iterations: u32,
}

impl<T: Real> Tracker<T> {
    /// A tracker starting from `initial` (e.g. an initial grasp).
    pub fn new(
        fingers: [FingerGeometry<T>; 3],
        surfaces: [Surface<T>; 3],
        unknown: UnknownJoints,
        initial: TrackState<T>,
    ) -> Self {
        Tracker {
            fingers,
            surfaces,
            unknown,
            state: initial,
            predicted: (Vector3::zeros(), Vector3::zeros()),
            failures_in_a_row: 0,
        }
    }

    /// The current (last good) state.
    pub fn state(&self) -> &TrackState<T> {
        &self.state
    }

    /// The fingers and the surfaces under them.
    pub fn geometry(&self) -> (&[FingerGeometry<T>; 3], &[Surface<T>; 3]) {
        (&self.fingers, &self.surfaces)
    }

    /// One step with new joint readings.
    // Not inlined: its solver's frame stays out of its callers'.
    #[inline(never)]
    pub fn step(&mut self, readings: [[T; 4]; 3]) -> TrackOutcome<T> {
        let finite = readings.iter().flatten().all(|v| v.is_finite());
        let result = if finite {
            track(
                &self.fingers,
                &self.surfaces,
                &self.state,
                readings,
                &self.unknown,
                self.predicted,
                &tracking_options::<T>(),
            )
        } else {
            Err(SolveError::NotFinite)
        };
        let mut iterations = 0;
        let error = match result {
            Ok((state, moved)) => {
                iterations = moved.report.iterations;
                self.state = state;
                self.predicted = (moved.delta_position, moved.delta_theta);
                self.failures_in_a_row = 0;
                None
            }
            Err(error) => {
                self.predicted = (Vector3::zeros(), Vector3::zeros());
                self.failures_in_a_row = self.failures_in_a_row.saturating_add(1);
                Some(error)
            }
        };
        TrackOutcome {
            position: self.state.position,
            orientation: self.state.orientation,
            held: error.is_some(),
            error,
            failures_in_a_row: self.failures_in_a_row,
            iterations,
        }
    }
}

#[cfg(test)]
mod tests {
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

    #[test]
    fn small_rotations_are_re_orthonormalised() {
        let a = orthonormalise(&small_rotation(Vector3::new(0.01f64, -0.02, 0.03)));
        assert!((a * a.transpose() - Matrix3::identity()).abs().max() < 1e-12);
        assert!((a.determinant() - 1.0).abs() < 1e-12);
    }
}
