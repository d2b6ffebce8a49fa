//! One finger's seven residuals (1'), (2'), (3') of a step and their exact
//! Jacobian, from what the previous step left ([`FingerStep`]).

use super::{Contact, RollingLever, Surface, TrackState, rotation};
use crate::kinematics::{Chain, FingerGeometry};
use crate::real::Real;
use nalgebra::{Matrix3, SVector, Vector3};

/// What the residuals of one finger need from the previous step, computed
/// once per step rather than once per evaluation (the previous contact
/// point, the fingertip's origin and rotational Jacobian there).
#[derive(Clone, Copy, Debug)]
pub struct FingerStep<T: Real> {
    pub(super) finger: FingerGeometry<T>,
    surface: Surface<T>,
    previous_orientation: Matrix3<T>,
    previous_position: Vector3<T>,
    previous_q: [T; 4],
    previous_origin: Vector3<T>,
    jacobian: nalgebra::Matrix3x4<T>,
    lever_t: Vector3<T>,
    lever_b: Vector3<T>,
    /// The new contact's share of (3')'s levers: 0 or 1/2
    /// ([`RollingLever`]).
    new_share: T,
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
        // One forward kinematics for the origin, the contact and `J_w`:
        // the chain's frame and axes are the bits of `fingertip_frame` and
        // `rotational_jacobian`.
        let chain = finger.chain(prev_q);
        let previous_origin = chain.origin;
        let (prev_on_finger, _) = finger.contact_in(
            &(chain.origin, chain.orientation),
            prev_contact.alpha,
            prev_contact.beta,
        );
        let (prev_c_b, _) = surface.at(prev_contact.eta, prev_contact.zeta);
        let [a0, a1, a2, a3] = chain.axes;
        Some(FingerStep {
            finger: *finger,
            surface: *surface,
            previous_orientation: previous.orientation,
            previous_position: previous.position,
            previous_q: prev_q,
            previous_origin,
            jacobian: nalgebra::Matrix3x4::from_columns(&[a0, a1, a2, a3]),
            lever_t: prev_on_finger - previous_origin,
            lever_b: previous.orientation * prev_c_b,
            new_share: T::zero(),
        })
    }

    /// The same step with (3')'s levers taken by `lever` ([`FingerStep::new`]
    /// takes [`RollingLever::Previous`]).
    pub fn with_lever(self, lever: RollingLever) -> Self {
        let new_share = match lever {
            RollingLever::Previous => T::zero(),
            RollingLever::Mean => T::of(0.5),
        };
        FingerStep { new_share, ..self }
    }

    /// A lever of (3'): the previous contact's moved towards the new one's
    /// by the new one's share.
    fn lever(&self, previous: Vector3<T>, new: Vector3<T>) -> Vector3<T> {
        previous + (new - previous) * self.new_share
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
    pub(super) fn residuals_turned(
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
    pub(super) fn analytic_columns(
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
        let share = self.new_share;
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
            let d_point = a_b * g.cross(c_b);
            *slot = rows(
                d_point,
                a_b * g.cross(u),
                a_b * g.cross(v),
                axis.cross(&self.lever(self.lever_b, object.lever))
                    + object.omega.cross(&d_point) * share,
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
            let d_roll = finger.omega.cross(&d) * share;
            *slot = [
                d.x,
                d.y,
                d.z,
                d_normal.dot(&object.t1),
                d_normal.dot(&object.t2),
                d_roll.dot(&object.t1),
                d_roll.dot(&object.t2),
            ];
        }
        let derivatives = self.surface.derivatives(contact.eta, contact.zeta);
        for (j, slot) in out.iter_mut().skip(8).enumerate() {
            let pick = |pair: &[Vector3<T>; 2]| pair.get(j).copied().unwrap_or(zero);
            let d_point = a_b * pick(&derivatives.point);
            *slot = rows(
                d_point,
                a_b * pick(&derivatives.first),
                a_b * pick(&derivatives.second),
                object.omega.cross(&d_point) * share,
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
    pub(super) fn joint_column(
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
        let d_roll = axis.cross(&(chain.origin - pivot))
            + previous_axis.cross(&self.lever(self.lever_t, finger.lever))
            + finger.omega.cross(&axis.cross(&finger.lever)) * self.new_share;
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
    pub(super) fn orientation_of(&self, delta_theta: Vector3<T>) -> Matrix3<T> {
        self.previous_orientation * rotation(delta_theta)
    }

    /// What the residuals need from the finger: the contact point and
    /// normal, and the finger's half of the rolling constraint (3').
    pub(super) fn finger_side(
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
        let lever = on_finger - origin;
        FingerSide {
            on_finger,
            normal,
            roll: (origin - self.previous_origin) + omega_t.cross(&self.lever(self.lever_t, lever)),
            omega: omega_t,
            lever,
        }
    }

    /// The object's surface at `(eta, zeta)`: point and tangents, frame B.
    pub(super) fn surface_side(&self, eta: T, zeta: T) -> (Vector3<T>, Vector3<T>, Vector3<T>) {
        let (c_b, _) = self.surface.at(eta, zeta);
        let (u, v) = self.surface.tangents(eta, zeta);
        (c_b, u, v)
    }

    /// What the residuals need from the object at `position` turned by
    /// `delta_theta` (`a_b` its orientation).
    pub(super) fn object_side(
        &self,
        position: Vector3<T>,
        delta_theta: Vector3<T>,
        a_b: &Matrix3<T>,
        surface: &(Vector3<T>, Vector3<T>, Vector3<T>),
    ) -> ObjectSide<T> {
        let (c_b, u, v) = surface;
        let omega_b = self.previous_orientation * delta_theta;
        let lever = a_b * c_b;
        ObjectSide {
            point: position + lever,
            t1: a_b * u,
            t2: a_b * v,
            roll: (position - self.previous_position)
                + omega_b.cross(&self.lever(self.lever_b, lever)),
            omega: omega_b,
            lever,
        }
    }
}

/// The finger's half of a finger's residuals.
#[derive(Clone, Copy, Debug)]
pub(super) struct FingerSide<T: Real> {
    on_finger: Vector3<T>,
    normal: Vector3<T>,
    roll: Vector3<T>,
    /// The fingertip's rotation over the step, `J_w dq`.
    omega: Vector3<T>,
    /// From the fingertip's centre to the contact.
    lever: Vector3<T>,
}

/// The object's half of a finger's residuals.
#[derive(Clone, Copy, Debug)]
pub(super) struct ObjectSide<T: Real> {
    point: Vector3<T>,
    t1: Vector3<T>,
    t2: Vector3<T>,
    roll: Vector3<T>,
    /// The object's rotation over the step, palm frame.
    omega: Vector3<T>,
    /// From the object's origin to the contact.
    lever: Vector3<T>,
}

/// The 7 residuals from their two halves.
pub(super) fn combine<T: Real>(finger: &FingerSide<T>, object: &ObjectSide<T>) -> [T; 7] {
    let d = finger.on_finger - object.point;
    // (3'): the material points at the contact move alike over the step.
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
