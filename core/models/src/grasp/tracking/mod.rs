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
//! step as the appendix writes it (A3) (across a gap, with the rotations'
//! levers the mean of the previous contact's and the new one's,
//! [`RollingLever::Mean`]), its 2 tangential components (the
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

use crate::kinematics::FingerGeometry;
use crate::real::Real;
use crate::solver::arrow::ArrowJacobian;
use crate::solver::{LmOptions, LmReport, LmSolve, SolveError, solve};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

mod residuals;
mod rotation;
mod surface;

pub use residuals::{FingerStep, finger_residuals};
pub use rotation::{
    orthonormalise, pitch_yaw_roll_of, rotation, rotation_right_jacobian, small_rotation,
};
pub use surface::{Surface, SurfaceDerivatives};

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

/// Where the rolling constraint (3') takes the levers of the step's
/// rotations (from the fingertip's centre and the object's origin to the
/// contact).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RollingLever {
    /// At the previous contact, as the appendix's (A3) writes it: exact to
    /// first order in the step, and stiff against readings that no rolling
    /// explains. [`track`]'s, and a step of one sample period's.
    Previous,
    /// The mean of the previous contact's and the new one's: the no-slip
    /// condition integrated over the step by the trapezoidal rule, exact to
    /// second order. The contact moves on both bodies during the step, and
    /// a step across a gap of several periods needs it (docs/kinematics.md:
    /// at 50 % frame loss the free cylinder's worst orientation 5.54
    /// degrees with the previous lever, 4.15 with the mean); in a step of
    /// one period its second-order term (about 1e-3 mm) is below the
    /// readings' noise, and it lets a grossly wrong reading fit (a test's
    /// 30-degree error at a residual of 0.9, held with the previous lever).
    Mean,
}

/// Which six joints are unknowns: `(finger, joint)` pairs.
pub type UnknownJoints = [(usize, usize); 6];

/// A finger's own unknowns at most: its contact `(alpha, beta, eta,
/// zeta)` and up to four re-solved joints.
const OWN_COLUMNS: usize = 6;

/// The step's Jacobian: three fingers of 7 rows, the pose's 6 shared
/// columns, each finger's [`OWN_COLUMNS`], the 6 pull rows.
type StepJacobian<T> = ArrowJacobian<T, 3, 7, 6, OWN_COLUMNS, 6>;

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
/// away from its reading: 2 is 3.8 degrees, 23 with [`WINDOWED_PULL`]);
/// beyond, the step is `NonConvergence`.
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
/// version used (0.1). It is [`track`]'s, for readings as they come, and
/// the controller's across a gap (below).
pub const MEASUREMENT_PULL: f64 = 30.0;

/// The pull (mm per rad) for readings smoothed over a window, as the
/// controller's are (the quadratic over its last 31 samples), in a step one
/// sample period after the last. Their errors are a slow wander rather
/// than a sample's noise, and pulling the joints to them drags the pose
/// along: at one LSB of noise, over the grasp scenarios' noise seeds 1-10,
/// 30 left 7 of 30 runs above 0.5 degree of orientation and 5 left one;
/// over seeds 11-30, 13 of 60 against 4 (docs/kinematics.md has the
/// sweep). Across a gap of several periods the step is larger, and the
/// weak pull lets it slide (10.9 degrees at 50 % frame loss against 5.5):
/// there the controller keeps [`MEASUREMENT_PULL`]
/// ([`Tracker::step_pulled`]).
pub const WINDOWED_PULL: f64 = 5.0;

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
    track_reaching(
        fingers,
        surfaces,
        previous,
        measured_q,
        unknown,
        StepStart::predicted(predicted),
        options,
        T::of(MEASUREMENT_PULL),
        RollingLever::Previous,
    )
    .0
}

/// Where a step's solve starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepStart<T: Real> {
    /// `(delta O_B, delta theta)`.
    pub motion: Motion<T>,
    /// The contacts' coordinates; `None`: the previous state's.
    pub contacts: Option<[Contact<T>; 3]>,
}

impl<T: Real> StepStart<T> {
    /// From the predicted motion and the previous state's contacts.
    pub fn predicted(motion: Motion<T>) -> Self {
        StepStart {
            motion,
            contacts: None,
        }
    }
}

/// A step's state and motion, or why it failed.
pub type StepResult<T> = Result<(TrackState<T>, Step<T>), SolveError>;

/// `(delta O_B, delta theta)`.
pub type Motion<T> = (Vector3<T>, Vector3<T>);

/// [`track`] from `start` (its motion, and the contacts where given), with
/// the readings' pull `pull` (mm per radian, in place of
/// [`MEASUREMENT_PULL`]) and (3')'s levers `lever` (in place of
/// [`RollingLever::Previous`]), and the motion `(delta O_B, delta theta)` its
/// solve reached (the best point, converged or not): where a step that did
/// not converge got to, for the next attempt to start from.
#[allow(clippy::too_many_arguments)]
pub fn track_reaching<T: Real>(
    fingers: &[FingerGeometry<T>; 3],
    surfaces: &[Surface<T>; 3],
    previous: &TrackState<T>,
    measured_q: [[T; 4]; 3],
    unknown: &UnknownJoints,
    start: StepStart<T>,
    options: &LmOptions,
    pull: T,
    lever: RollingLever,
) -> (StepResult<T>, Motion<T>) {
    let predicted = start.motion;
    // x: delta O_B (3), delta theta (3), 3 x (alpha, beta, eta, zeta), 6 joints.
    let mut x0 = SVector::<T, 24>::zeros();
    let (dp, dt) = predicted;
    for (k, v) in [dp.x, dp.y, dp.z, dt.x, dt.y, dt.z].into_iter().enumerate() {
        if let Some(slot) = x0.get_mut(k) {
            *slot = v;
        }
    }
    let contacts = start.contacts.unwrap_or(previous.contacts);
    for (i, c) in contacts.iter().enumerate() {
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
        FingerStep::new(finger, surface, previous, i).map(|step| step.with_lever(lever))
    });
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
    let jacobian_into = |x: &SVector<T, 24>, jacobian: &mut StepJacobian<T>| {
        let (position, delta_theta, contacts, q) = decode(x);
        let turn = rotation_right_jacobian(delta_theta);
        let a_b = previous.orientation * rotation(delta_theta);
        jacobian.refill(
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
    let reached = |x: &SVector<T, 24>| {
        let (position, delta_theta, _, _) = decode(x);
        (position - previous.position, delta_theta)
    };
    let mut solve = match LmSolve::start(&f, x0, options) {
        Ok(solve) => solve,
        Err(error) => return (Err(error), predicted),
    };
    // One Jacobian for every iteration, filled in place.
    let mut jacobian = StepJacobian::zeroed(own_index, diagonal);
    let done = loop {
        if let Some(done) = solve.iterate_in(&f, &jacobian_into, &mut jacobian, options) {
            break done;
        }
    };
    let (x, report) = match done {
        Ok(solved) => solved,
        Err(error) => return (Err(error), reached(solve.point())),
    };
    let (position, delta_theta, contacts, q) = decode(&x);
    // Exact rotations keep it orthonormal; Gram-Schmidt removes rounding.
    let orientation = orthonormalise(&(previous.orientation * rotation(delta_theta)));
    (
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
        )),
        (position - previous.position, delta_theta),
    )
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
    /// Where the last failed step's solve got to, from `state`: the next
    /// attempt's start.
    reached: Option<(Vector3<T>, Vector3<T>)>,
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
            reached: None,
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
    pub fn step(&mut self, readings: [[T; 4]; 3]) -> TrackOutcome<T> {
        self.step_after(readings, 1)
    }

    /// One step with readings `periods` sample periods after the last
    /// step's (samples were lost in between; `0` is taken as 1): the warm
    /// start is the last step's motion times `periods`, and the motion kept
    /// for the next step's start is this step's divided by `periods`. A
    /// step over more than one period takes (3')'s levers at the mean of
    /// the previous and the new contact ([`RollingLever::Mean`]).
    pub fn step_after(&mut self, readings: [[T; 4]; 3], periods: u8) -> TrackOutcome<T> {
        self.step_pulled(readings, periods, T::of(MEASUREMENT_PULL))
    }

    /// [`Tracker::step_after`] with the readings' pull `pull` (mm per
    /// radian; [`MEASUREMENT_PULL`] there, [`WINDOWED_PULL`] for readings
    /// smoothed over a window).
    pub fn step_pulled(&mut self, readings: [[T; 4]; 3], periods: u8, pull: T) -> TrackOutcome<T> {
        let over = T::of(f64::from(periods.max(1)));
        let (dp, dt) = self.predicted;
        let start = StepStart::predicted(self.reached.unwrap_or((dp * over, dt * over)));
        self.solve(None, readings, periods, start, pull)
    }

    /// The last step solved again: it started from `before` (the state
    /// before it, which the caller kept) and spanned `periods`; now with
    /// `readings` of the same sample (better ones: the reading window's
    /// fit once later samples came) and the readings' pull `pull`, its
    /// solve starting where that step ended (its motion, `periods` times
    /// the motion kept for the next step's start, and its contacts):
    /// another iteration of the same step, which a step across a gap, one
    /// iteration a sample, ends short of. The motion kept for the next
    /// step's start is the refined step's per period.
    ///
    /// Call it only after a good step (the motion kept is then that
    /// step's). When the refined solve does not converge the state, the
    /// motion and the count of failures are kept, and the outcome is held
    /// with the error.
    pub fn refine_pulled(
        &mut self,
        before: &TrackState<T>,
        periods: u8,
        readings: [[T; 4]; 3],
        pull: T,
    ) -> TrackOutcome<T> {
        let over = T::of(f64::from(periods.max(1)));
        let (dp, dt) = self.predicted;
        let start = StepStart {
            motion: (dp * over, dt * over),
            contacts: Some(self.state.contacts),
        };
        self.solve(Some(before), readings, periods, start, pull)
    }

    /// A step from `from` (`None`: the current state, a new step; else the
    /// state before the last step, which is solved again) over `periods`.
    // Not inlined: its solver's frame stays out of its callers'.
    #[inline(never)]
    fn solve(
        &mut self,
        from: Option<&TrackState<T>>,
        readings: [[T; 4]; 3],
        periods: u8,
        start: StepStart<T>,
        pull: T,
    ) -> TrackOutcome<T> {
        let new_step = from.is_none();
        let finite = readings.iter().flatten().all(|v| v.is_finite());
        let lever = if periods > 1 {
            RollingLever::Mean
        } else {
            RollingLever::Previous
        };
        let periods = T::of(f64::from(periods.max(1)));
        let options = tracking_options::<T>();
        let result = if finite {
            let previous = from.unwrap_or(&self.state);
            let (result, reached) = track_reaching(
                &self.fingers,
                &self.surfaces,
                previous,
                readings,
                &self.unknown,
                start,
                &options,
                pull,
                lever,
            );
            if new_step {
                let (p, t) = reached;
                let finite = p.iter().chain(t.iter()).all(|v| v.is_finite());
                self.reached = (result.is_err() && finite).then_some(reached);
            }
            result
        } else {
            Err(SolveError::NotFinite)
        };
        let mut iterations = 0;
        let error = match result {
            Ok((state, moved)) => {
                iterations = moved.report.iterations;
                self.state = state;
                self.predicted = (moved.delta_position / periods, moved.delta_theta / periods);
                self.failures_in_a_row = 0;
                None
            }
            Err(error) => {
                if new_step {
                    self.predicted = (Vector3::zeros(), Vector3::zeros());
                    self.failures_in_a_row = self.failures_in_a_row.saturating_add(1);
                }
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
mod tests;
