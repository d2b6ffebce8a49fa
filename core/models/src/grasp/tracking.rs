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
//! The Jacobian is exact: the pose's columns from the rotation's right
//! Jacobian ([`rotation_right_jacobian`]), the contact's from the fingertip
//! sphere and [`Surface::derivatives`], a joint's from its axis and pivot
//! ([`crate::kinematics::Chain`]). It is a block arrow (the pose shared by
//! the three fingers, each finger's contact and joints its own), and its
//! normal equations are solved by their Schur complement
//! ([`crate::solver::arrow`]): about 50 000 instructions a step on the
//! target with [`TRACKING_OPTIONS_F32`] (docs/performance.md).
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

use crate::kinematics::{Chain, FingerGeometry};
use crate::real::Real;
use crate::solver::arrow::ArrowJacobian;
use crate::solver::{LmOptions, LmReport, SolveError, solve, solve_with_jacobian};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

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

    /// The derivatives of the point and of the two [`Surface::tangents`]
    /// by `eta` and by `zeta`, frame `B`: what the tracker's Jacobian needs
    /// of the surface, exact.
    pub fn derivatives(&self, eta: T, zeta: T) -> SurfaceDerivatives<T> {
        let zero = Vector3::zeros();
        match *self {
            Surface::Cylinder { radius } => {
                let (s, c) = eta.sine_cosine();
                SurfaceDerivatives {
                    point: [Vector3::new(-s, c, T::zero()) * radius, Vector3::z()],
                    first: [Vector3::new(-c, -s, T::zero()), zero],
                    second: [zero, zero],
                }
            }
            Surface::Sphere { radius } => {
                let (se, ce) = eta.sine_cosine();
                let (sz, cz) = zeta.sine_cosine();
                let u = Vector3::new(-se, ce, T::zero());
                let v = Vector3::new(-sz * ce, -sz * se, cz);
                let n = Vector3::new(cz * ce, cz * se, sz);
                SurfaceDerivatives {
                    point: [u * (radius * cz), v * radius],
                    first: [Vector3::new(-ce, -se, T::zero()), zero],
                    second: [-(u * sz), -n],
                }
            }
            Surface::BoxFace { .. } => SurfaceDerivatives {
                point: [Vector3::x(), Vector3::z()],
                first: [zero, zero],
                second: [zero, zero],
            },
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

/// [`Surface::derivatives`]: each pair is `(d/d eta, d/d zeta)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceDerivatives<T: Real> {
    /// Of the point.
    pub point: [Vector3<T>; 2],
    /// Of the first tangent.
    pub first: [Vector3<T>; 2],
    /// Of the second tangent.
    pub second: [Vector3<T>; 2],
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

/// A finger's own unknowns at most: its contact `(alpha, beta, eta,
/// zeta)` and up to four re-solved joints.
const OWN_COLUMNS: usize = 6;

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
    max_trials: 16,
};

/// The same in `f32`, for the controller: one iteration per sample (a
/// real-time iteration: the warm start, the previous step's motion, is
/// within the Newton step's quadratic reach, and the next sample continues
/// from where this one ended) with one damping trial, so that every step
/// costs the same: one Jacobian, one damped solve and two residuals. A
/// refused trial ends the step by the solver's stall rule (the start is
/// kept if its residual is acceptable, else the step is not converged and
/// the pose is held). Against solving each sample to convergence (3.2
/// iterations on average at one LSB of noise) the tracking errors of
/// docs/validation.md move in their third decimal. A residual of 1e-4 mm is
/// as small as `f32` resolves at 100 mm from the palm.
pub const TRACKING_OPTIONS_F32: LmOptions = LmOptions {
    max_iterations: 1,
    residual_tolerance: 1e-4,
    step_tolerance: 1e-6,
    initial_lambda: 1e-3,
    acceptable_residual: 2.0,
    gradient_tolerance: 1e-6,
    cost_tolerance: 1e-4,
    max_trials: 1,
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
        self.residuals_turned(
            position,
            delta_theta,
            &self.orientation_of(delta_theta),
            contact,
            q,
        )
    }

    /// [`FingerStep::residuals`] with the object's orientation `a_b`
    /// ([`FingerStep::orientation_of`] `delta_theta`) given: the fingers of
    /// one step share it.
    fn residuals_turned(
        &self,
        position: Vector3<T>,
        delta_theta: Vector3<T>,
        a_b: &Matrix3<T>,
        contact: Contact<T>,
        q: [T; 4],
    ) -> [T; 7] {
        let frame = self.finger.fingertip_frame(q);
        let finger = self.finger_side(&frame, q, contact.alpha, contact.beta);
        let surface = self.surface_side(contact.eta, contact.zeta);
        let object = self.object_side(position, delta_theta, a_b, &surface);
        combine(&finger, &object)
    }

    /// The derivatives of [`FingerStep::residuals`] by the object's
    /// displacement (3), its rotation `delta theta` (3; `turn` is
    /// [`rotation_right_jacobian`] there) and the contact `(alpha, beta,
    /// eta, zeta)` (4), at a point whose halves are `finger` and `object`:
    /// exact, from the residuals' form (the joints' columns are the
    /// caller's, by differences through the forward kinematics).
    #[allow(clippy::too_many_arguments)]
    fn analytic_columns(
        &self,
        frame: &(Vector3<T>, Matrix3<T>),
        contact: &Contact<T>,
        surface: &(Vector3<T>, Vector3<T>, Vector3<T>),
        object: &ObjectSide<T>,
        finger: &FingerSide<T>,
        a_b: &Matrix3<T>,
        turn: &Matrix3<T>,
    ) -> [[T; 7]; 10] {
        let (c_b, u, v) = surface;
        let normal = finger.normal;
        let roll = finger.roll - object.roll;
        let rows = |d_point: Vector3<T>, d_t1: Vector3<T>, d_t2: Vector3<T>, d_roll: Vector3<T>| {
            [
                -d_point.x,
                -d_point.y,
                -d_point.z,
                normal.dot(&d_t1),
                normal.dot(&d_t2),
                roll.dot(&d_t1) - d_roll.dot(&object.t1),
                roll.dot(&d_t2) - d_roll.dot(&object.t2),
            ]
        };
        let zero = Vector3::zeros();
        let mut out = [[T::zero(); 7]; 10];
        for (k, slot) in out.iter_mut().enumerate().take(3) {
            let mut e = Vector3::zeros();
            if let Some(entry) = e.get_mut(k) {
                *entry = T::one();
            }
            *slot = rows(e, zero, zero, e);
        }
        for (slot, (g, axis)) in out.iter_mut().skip(3).zip(
            turn.column_iter()
                .zip(self.previous_orientation.column_iter()),
        ) {
            let (g, axis): (Vector3<T>, Vector3<T>) = (g.into_owned(), axis.into_owned());
            *slot = rows(
                a_b * g.cross(c_b),
                a_b * g.cross(u),
                a_b * g.cross(v),
                axis.cross(&self.lever_b),
            );
        }
        let (sa, ca) = contact.alpha.sine_cosine();
        let (sb, cb) = contact.beta.sine_cosine();
        let radius = self.finger.fingertip_radius;
        for (slot, d_normal_t) in out.iter_mut().skip(6).zip([
            Vector3::new(-sa * cb, -sa * sb, ca),
            Vector3::new(-ca * sb, ca * cb, T::zero()),
        ]) {
            let d_normal = frame.1 * d_normal_t;
            let d = d_normal * radius;
            *slot = [
                d.x,
                d.y,
                d.z,
                d_normal.dot(&object.t1),
                d_normal.dot(&object.t2),
                T::zero(),
                T::zero(),
            ];
        }
        let derivatives = self.surface.derivatives(contact.eta, contact.zeta);
        for (j, slot) in out.iter_mut().skip(8).enumerate() {
            let pick = |pair: &[Vector3<T>; 2]| pair.get(j).copied().unwrap_or(zero);
            *slot = rows(
                a_b * pick(&derivatives.point),
                a_b * pick(&derivatives.first),
                a_b * pick(&derivatives.second),
                zero,
            );
        }
        out
    }

    /// The derivative of [`FingerStep::residuals`] by joint `joint` of
    /// the finger, from its axis and pivot in `chain` (the chain at the
    /// point whose halves are `finger` and `object`): the contact point
    /// and normal turn about the axis, and so does the fingertip's origin
    /// in the rolling constraint, whose finger half also has the joint's
    /// share of `J_w dq`. Zeros for a joint that is not 0 to 3.
    fn joint_column(
        &self,
        chain: &Chain<T>,
        joint: usize,
        finger: &FingerSide<T>,
        object: &ObjectSide<T>,
    ) -> [T; 7] {
        let (Some(axis), Some(pivot)) = (chain.axes.get(joint), chain.pivots.get(joint)) else {
            return [T::zero(); 7];
        };
        let previous_axis = Vector3::from_fn(|row, _| {
            self.jacobian
                .get((row, joint))
                .copied()
                .unwrap_or_else(T::zero)
        });
        let d_point = axis.cross(&(finger.on_finger - pivot));
        let d_normal = axis.cross(&finger.normal);
        let d_roll = axis.cross(&(chain.origin - pivot)) + previous_axis.cross(&self.lever_t);
        [
            d_point.x,
            d_point.y,
            d_point.z,
            d_normal.dot(&object.t1),
            d_normal.dot(&object.t2),
            d_roll.dot(&object.t1),
            d_roll.dot(&object.t2),
        ]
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
        let (position, delta_theta, contacts, q) = decode(x);
        // Every finger's step has the same previous orientation.
        let a_b = previous.orientation * rotation(delta_theta);
        for (i, ((step, contact), qi)) in steps.iter().zip(&contacts).zip(&q).enumerate() {
            let Some(step) = step else { continue };
            let rows = step.residuals_turned(position, delta_theta, &a_b, *contact, *qi);
            for (k, v) in rows.into_iter().enumerate() {
                if let Some(slot) = r.get_mut(7 * i + k) {
                    *slot = v;
                }
            }
        }
        r
    };
    // The Jacobian is an arrow: a finger's 7 rows depend on the pose
    // (columns 0-5, shared), its own contact (4 columns) and its own
    // re-solved joints; the pull rows are a weighted diagonal. The pose and
    // contact columns are exact; the joints' by differences of the finger
    // half alone (forward kinematics), the object half kept.
    // Which of a finger's own columns (its contact, then its re-solved
    // joints) is which unknown; the pull rows are the weighted diagonal.
    let own_index: [[Option<usize>; OWN_COLUMNS]; 3] = core::array::from_fn(|i| {
        let mut index = [None; OWN_COLUMNS];
        let joints = unknown
            .iter()
            .enumerate()
            .filter(|(_, (f, _))| *f == i)
            .map(|(k, _)| 18 + k);
        for (slot, k) in index.iter_mut().zip((6 + 4 * i..10 + 4 * i).chain(joints)) {
            *slot = Some(k);
        }
        index
    });
    let diagonal: [(usize, usize, T); 6] = core::array::from_fn(|k| (21 + k, 18 + k, pull));
    let jacobian = |x: &SVector<T, 24>| {
        let (position, delta_theta, contacts, q) = decode(x);
        let turn = rotation_right_jacobian(delta_theta);
        let a_b = previous.orientation * rotation(delta_theta);
        ArrowJacobian::from_blocks(
            own_index,
            diagonal,
            |i, shared: &mut SMatrix<T, 7, 6>, own: &mut SMatrix<T, 7, OWN_COLUMNS>| {
                let (Some(Some(step)), Some(contact), Some(&qi)) =
                    (steps.get(i), contacts.get(i), q.get(i))
                else {
                    return;
                };
                let chain = step.finger.chain(qi);
                let frame = (chain.origin, chain.orientation);
                let finger = step.finger_side(&frame, qi, contact.alpha, contact.beta);
                let surface = step.surface_side(contact.eta, contact.zeta);
                let object = step.object_side(position, delta_theta, &a_b, &surface);
                // Every column exact: the pose, the contact and the surface.
                let exact =
                    step.analytic_columns(&frame, contact, &surface, &object, &finger, &a_b, &turn);
                // Columns as slices (column-major storage): no view that
                // could be out of range.
                let columns = (shared.as_mut_slice().chunks_exact_mut(7))
                    .chain(own.as_mut_slice().chunks_exact_mut(7).take(4));
                for (column, derivative) in columns.zip(exact) {
                    for (slot, v) in column.iter_mut().zip(derivative) {
                        *slot = v;
                    }
                }
                // Its re-solved joints: turning about their axes.
                let joints = unknown.iter().filter(|(f, _)| *f == i);
                let columns = own.as_mut_slice().chunks_exact_mut(7).skip(4);
                for (&(_, j), column) in joints.zip(columns) {
                    let derivative = step.joint_column(&chain, j, &finger, &object);
                    for (slot, v) in column.iter_mut().zip(derivative) {
                        *slot = v;
                    }
                }
            },
        )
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
        for (i, (finger, surface)) in fingers.iter().zip(&surfaces).enumerate() {
            let step = FingerStep::new(finger, surface, &previous, i).unwrap();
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
                        "surface {i}, column {column}, row {row}: {difference} against {}",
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
                        "surface {i}, joint {joint}, row {row}: {difference} against {}",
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
}
