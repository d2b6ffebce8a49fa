//! The ground truth of a grasp scenario: the fingers put on the object by
//! inverse kinematics, then, along the prescribed motion, the finger joint
//! motions that keep rolling contact: [`ground_truth`] rolls them in
//! continuous time from the geometry alone ([`super::rolling`]);
//! [`kerr_roth_truth`] steps them by the paper's Kerr-Roth step
//! ([`handctl_core::grasp::tracking::follow`]), the tracker's own
//! equations, and is kept as a cross-check.

use crate::files::grasp::{GraspScenario, Object};
use handctl_core::acquisition::PlausibilityLimits;
use handctl_core::grasp::tracking::{
    Contact, Surface, TRACKING_OPTIONS, TrackState, follow, orthonormalise, rotation,
};
use handctl_core::grasp::{ObjectShape, circumcentre};
use handctl_core::joint_model::{ProfileShape, ShapeProgress};
use handctl_core::kinematics::FingerGeometry;
use handctl_core::solver::{LmOptions, solve};
use handctl_core::wire::GraspShape;
use nalgebra::{Matrix3, SVector, Vector3};

/// One sample of the truth.
#[derive(Clone, Copy, Debug)]
pub struct TruthStep {
    /// Seconds from the start.
    pub t_s: f64,
    /// Object pose, joints and contacts.
    pub state: TrackState<f64>,
}

/// The truth of a whole scenario.
#[derive(Clone, Debug)]
pub struct Truth {
    /// The three tracking fingers (thumb, index, middle).
    pub fingers: [FingerGeometry<f64>; 3],
    /// The surface under each fingertip.
    pub surfaces: [Surface<f64>; 3],
    /// The partial contact knowledge sent with the grasp command.
    pub shape: ObjectShape<f64>,
    /// Every sample, hold then motion.
    pub steps: Vec<TruthStep>,
}

impl Truth {
    /// An `f32` tracker started at the truth's first sample, as the
    /// controller would be after an exact initial grasp.
    pub fn tracker_f32(
        &self,
        unknown: handctl_core::grasp::tracking::UnknownJoints,
    ) -> Option<handctl_core::grasp::tracking::Tracker<f32>> {
        let first = self.steps.first()?.state;
        let v = |v: Vector3<f64>| v.map(|x| x as f32);
        let start = TrackState::<f32> {
            position: v(first.position),
            orientation: first.orientation.map(|x| x as f32),
            contacts: first.contacts.map(|c| Contact {
                alpha: c.alpha as f32,
                beta: c.beta as f32,
                eta: c.eta as f32,
                zeta: c.zeta as f32,
            }),
            q: first.q.map(|f| f.map(|x| x as f32)),
        };
        let fingers = self.fingers.map(|f| FingerGeometry::<f32> {
            kind: f.kind,
            base: v(f.base),
            gamma: f.gamma as f32,
            lengths: f.lengths.map(|x| x as f32),
            fingertip_radius: f.fingertip_radius as f32,
        });
        let surfaces = self.surfaces.map(|s| match s {
            Surface::Cylinder { radius } => Surface::Cylinder {
                radius: radius as f32,
            },
            Surface::Sphere { radius } => Surface::Sphere {
                radius: radius as f32,
            },
            Surface::BoxFace { side, half_width } => Surface::BoxFace {
                side: side as f32,
                half_width: half_width as f32,
            },
        });
        Some(handctl_core::grasp::tracking::Tracker::new(
            fingers, surfaces, unknown, start,
        ))
    }
}

/// Why the truth could not be built.
#[derive(Debug, thiserror::Error)]
pub enum TruthError {
    /// A fingertip cannot reach its contact on the object.
    #[error("finger {finger} cannot reach its contact at the start (residual {residual:.3e})")]
    Unreachable {
        /// Thumb 0, index 1, middle 2.
        finger: usize,
        /// What was left.
        residual: f64,
    },
    /// The fingers cannot follow the object any further.
    #[error("at t = {t_s:.2} s finger {finger} cannot follow the object ({detail})")]
    CannotFollow {
        /// Seconds.
        t_s: f64,
        /// Thumb 0, index 1, middle 2.
        finger: usize,
        /// Solver report.
        detail: String,
    },
    /// The nominal fingertips do not define the object's placement.
    #[error("the nominal fingertips are collinear")]
    Degenerate,
    /// The motion takes a joint outside the range the controller's
    /// plausibility check accepts: its sensor would be reported out of
    /// range, and the run would measure that rather than the tracking.
    #[error(
        "at t = {t_s:.2} s the motion takes the {}'s joint {joint} (channel {}) to {angle_deg:.1} degrees, outside the {lo_deg:.0} to {hi_deg:.0} degrees the controller accepts for it: a smaller rotation or translation, or another placement",
        FINGER_NAMES[*finger],
        4 * finger + joint
    )]
    OutOfRange {
        /// Seconds.
        t_s: f64,
        /// Thumb 0, index 1, middle 2.
        finger: usize,
        /// Its joint, 0-3.
        joint: usize,
        /// Where it goes, degrees.
        angle_deg: f64,
        /// The range, degrees.
        lo_deg: f64,
        /// See `lo_deg`.
        hi_deg: f64,
    },
    /// A box's contact leaves its face: the fingertip would be on an edge,
    /// which the tracker's surfaces do not model.
    #[error(
        "at t = {t_s:.2} s the {}'s contact leaves its face of the parallelepiped ({along} = {at_mm:.1} mm from the face's centre, beyond its {half_mm:.1} mm): a smaller motion, or another placement",
        FINGER_NAMES[*finger]
    )]
    OffTheFace {
        /// Seconds.
        t_s: f64,
        /// Thumb 0, index 1, middle 2.
        finger: usize,
        /// The face's direction the contact left along (`x` or `z`).
        along: char,
        /// Where it is, mm.
        at_mm: f64,
        /// Half the face's size there, mm.
        half_mm: f64,
    },
}

/// Thumb, index and middle, for messages.
const FINGER_NAMES: [&str; 3] = ["thumb", "index", "middle"];

/// Refuses a truth the hand and the controller cannot follow as tracking:
/// a joint outside [`PlausibilityLimits::DEFAULT`]'s range for its channel
/// (the controller's own, in process and in the firmware's defaults), or a
/// box's contact off its face.
pub fn check_feasible(scenario: &GraspScenario, truth: &Truth) -> Result<(), TruthError> {
    let limits = PlausibilityLimits::DEFAULT;
    for step in &truth.steps {
        for (finger, joints) in step.state.q.iter().enumerate() {
            for (joint, &q) in joints.iter().enumerate() {
                let Some(&(lo, hi)) = limits.joint_range.get(4 * finger + joint) else {
                    continue;
                };
                let angle_deg = q.to_degrees();
                if !(lo.degrees()..=hi.degrees()).contains(&angle_deg) {
                    return Err(TruthError::OutOfRange {
                        t_s: step.t_s,
                        finger,
                        joint,
                        angle_deg,
                        lo_deg: lo.degrees(),
                        hi_deg: hi.degrees(),
                    });
                }
            }
        }
        if let Object::Parallelepiped { length, height, .. } = scenario.object {
            for (finger, contact) in step.state.contacts.iter().enumerate() {
                for (along, at_mm, half_mm) in [
                    ('x', contact.eta, length / 2.0),
                    ('z', contact.zeta, height / 2.0),
                ] {
                    if at_mm.abs() > half_mm {
                        return Err(TruthError::OffTheFace {
                            t_s: step.t_s,
                            finger,
                            along,
                            at_mm,
                            half_mm,
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

/// Joint angles and fingertip `(alpha, beta)` that put `finger`'s fingertip
/// on `point` with its normal along `-outward`, starting from `q0`.
pub fn place(
    finger: &FingerGeometry<f64>,
    q0: [f64; 4],
    point: Vector3<f64>,
    outward: Vector3<f64>,
) -> Option<([f64; 4], (f64, f64), f64)> {
    let a = finger.orientation(q0);
    let d = a.transpose() * (point - finger.fingertip_origin(q0)).try_normalize(1e-12)?;
    let guess = SVector::<f64, 6>::from_column_slice(&[
        q0[0],
        q0[1],
        q0[2],
        q0[3],
        d.z.clamp(-1.0, 1.0).asin(),
        d.y.atan2(d.x),
    ]);
    let f = |x: &SVector<f64, 6>| {
        let q = [x[0], x[1], x[2], x[3]];
        let (p, n) = finger.contact(q, x[4], x[5]);
        let (dp, dn) = (p - point, n + outward);
        // The redundant degree of freedom: stay near the nominal posture.
        let mut r = SVector::<f64, 6>::zeros();
        r.fixed_rows_mut::<3>(0).copy_from(&dp);
        r.fixed_rows_mut::<3>(3).copy_from(&(dn * 10.0));
        r
    };
    let (x, report) = solve(&f, guess, &LmOptions::default()).ok()?;
    Some(([x[0], x[1], x[2], x[3]], (x[4], x[5]), report.residual))
}

/// The surface under thumb, index and middle of `object`.
pub fn surfaces(object: &Object) -> [Surface<f64>; 3] {
    match *object {
        Object::Cylinder { radius } => surfaces_of(GraspShape::Cylinder, radius),
        Object::Sphere { radius } => surfaces_of(GraspShape::Sphere, radius),
        Object::Parallelepiped { width, .. } => surfaces_of(GraspShape::Parallelepiped, width),
    }
}

/// The surfaces under thumb, index and middle of a `shape` whose dimension
/// (radius, or a box's width across the grasp) is `dimension`, mm: for a
/// box, the thumb on the face `+y`, index and middle on `-y`.
pub fn surfaces_of(shape: GraspShape, dimension: f64) -> [Surface<f64>; 3] {
    match shape {
        GraspShape::Cylinder => [Surface::Cylinder { radius: dimension }; 3],
        GraspShape::Sphere => [Surface::Sphere { radius: dimension }; 3],
        GraspShape::Parallelepiped => core::array::from_fn(|finger| Surface::BoxFace {
            side: if finger == 0 { 1.0 } else { -1.0 },
            half_width: dimension / 2.0,
        }),
    }
}

/// The object's frame and the contacts at the start.
struct Placement {
    position: Vector3<f64>,
    orientation: Matrix3<f64>,
    /// Per finger: contact point and outward normal, object frame.
    contacts_b: [(Vector3<f64>, Vector3<f64>); 3],
    surfaces: [Surface<f64>; 3],
    shape: ObjectShape<f64>,
}

fn placement(
    scenario: &GraspScenario,
    fingers: &[FingerGeometry<f64>; 3],
) -> Result<Placement, TruthError> {
    let r_tip = fingers[0].fingertip_radius;
    let tips: [Vector3<f64>; 3] =
        core::array::from_fn(|i| fingers[i].fingertip_origin(scenario.nominal_q[i]));
    let plane_normal = (tips[1] - tips[0])
        .cross(&(tips[2] - tips[0]))
        .try_normalize(1e-9)
        .ok_or(TruthError::Degenerate)?;
    let mut z = scenario
        .axis
        .map(|a| Vector3::new(a[0], a[1], a[2]))
        .unwrap_or(plane_normal);
    if z.z < 0.0 {
        z = -z;
    }
    let offset = Vector3::from(scenario.offset);
    let flat = |p: Vector3<f64>| p - z * p.dot(&z);
    match scenario.object {
        Object::Cylinder { radius } | Object::Sphere { radius } => {
            // The circumcentre of the tips seen along the axis.
            let (centre_flat, _) = circumcentre(tips.map(flat)).ok_or(TruthError::Degenerate)?;
            let mean_height = tips.iter().map(|t| t.dot(&z)).sum::<f64>() / 3.0;
            let centre = centre_flat + z * mean_height + offset;
            let x = flat(tips[0] - centre)
                .try_normalize(1e-9)
                .ok_or(TruthError::Degenerate)?;
            let orientation = Matrix3::from_columns(&[x, z.cross(&x), z]);
            let sphere = matches!(scenario.object, Object::Sphere { .. });
            let contacts_b = tips.map(|t| {
                let local = orientation.transpose() * (t - centre);
                let n = if sphere {
                    local.normalize()
                } else {
                    Vector3::new(local.x, local.y, 0.0).normalize()
                };
                let point = if sphere {
                    n * radius
                } else {
                    n * radius + Vector3::z() * local.z
                };
                (point, n)
            });
            let [a, b, c] = contacts_b.map(|(p, _)| p.z);
            let shape = if sphere {
                ObjectShape::Sphere { a, b, c }
            } else {
                ObjectShape::Cylinder { a, b, c }
            };
            Ok(Placement {
                position: centre,
                orientation,
                contacts_b,
                surfaces: surfaces(&scenario.object),
                shape,
            })
        }
        Object::Parallelepiped {
            length,
            width,
            height,
        } => {
            let fingers_mid = (tips[1] + tips[2]) / 2.0;
            let y = flat(tips[0] - fingers_mid)
                .try_normalize(1e-9)
                .ok_or(TruthError::Degenerate)?;
            let x = y.cross(&z);
            let orientation = Matrix3::from_columns(&[x, y, z]);
            let centre = (tips[0] + fingers_mid) / 2.0 + offset;
            let contacts_b: [(Vector3<f64>, Vector3<f64>); 3] = core::array::from_fn(|i| {
                let local = orientation.transpose() * (tips[i] - centre);
                let side = if i == 0 { 1.0 } else { -1.0 };
                (
                    Vector3::new(local.x, side * width / 2.0, local.z),
                    Vector3::new(0.0, side, 0.0),
                )
            });
            let shape = ObjectShape::Parallelepiped {
                length,
                height,
                e: length / 2.0 - contacts_b[0].0.x,
                a: contacts_b[0].0.z + height / 2.0,
                b: contacts_b[1].0.z + height / 2.0,
                c: contacts_b[2].0.z + height / 2.0,
            };
            let _ = r_tip;
            Ok(Placement {
                position: centre,
                orientation,
                contacts_b,
                surfaces: surfaces(&scenario.object),
                shape,
            })
        }
    }
}

/// The truth of `scenario` that the runs measure against: the fingers
/// rolled on the object in continuous time, independently of the
/// tracker's equations ([`super::rolling::rolling_truth`]).
pub fn ground_truth(scenario: &GraspScenario) -> Result<Truth, TruthError> {
    let truth = super::rolling::rolling_truth(scenario)?;
    check_feasible(scenario, &truth)?;
    Ok(truth)
}

/// The fingers, the surfaces under them, the partial knowledge sent with
/// the grasp command, and the state at the start.
pub type InitialGrasp = (
    [FingerGeometry<f64>; 3],
    [Surface<f64>; 3],
    ObjectShape<f64>,
    TrackState<f64>,
);

/// [`InitialGrasp`]: the object placed from the nominal fingertips, each
/// finger put on it by inverse kinematics.
pub fn initial_grasp(scenario: &GraspScenario) -> Result<InitialGrasp, TruthError> {
    let hand = &scenario.hand.hand;
    let fingers = [hand.fingers[0], hand.fingers[1], hand.fingers[2]];
    let p = placement(scenario, &fingers)?;
    let mut q = [[0.0; 4]; 3];
    let mut contacts = [Contact::default(); 3];
    for i in 0..3 {
        let (point_b, normal_b) = p.contacts_b[i];
        let point = p.position + p.orientation * point_b;
        let outward = p.orientation * normal_b;
        let Some((qi, (alpha, beta), residual)) =
            place(&fingers[i], scenario.nominal_q[i], point, outward)
        else {
            return Err(TruthError::Unreachable {
                finger: i,
                residual: f64::NAN,
            });
        };
        if residual > 1e-6 {
            return Err(TruthError::Unreachable {
                finger: i,
                residual,
            });
        }
        q[i] = qi;
        let (eta, zeta) = match p.surfaces[i] {
            Surface::Cylinder { .. } => (point_b.y.atan2(point_b.x), point_b.z),
            Surface::Sphere { .. } => (
                point_b.y.atan2(point_b.x),
                point_b
                    .z
                    .atan2((point_b.x * point_b.x + point_b.y * point_b.y).sqrt()),
            ),
            Surface::BoxFace { .. } => (point_b.x, point_b.z),
        };
        contacts[i] = Contact {
            alpha,
            beta,
            eta,
            zeta,
        };
    }
    let start = TrackState {
        position: p.position,
        orientation: p.orientation,
        contacts,
        q,
    };
    Ok((fingers, p.surfaces, p.shape, start))
}

/// The truth of `scenario` by the paper's Kerr-Roth step
/// ([`handctl_core::grasp::tracking::follow`], the tracker's own
/// linearised rolling (A3)), one step per sample: the generator the runs
/// used first, kept as a cross-check of [`ground_truth`]
/// (`tests/tests/grasp.rs` compares the two).
pub fn kerr_roth_truth(scenario: &GraspScenario) -> Result<Truth, TruthError> {
    let (fingers, surfaces, shape, start) = initial_grasp(scenario)?;
    let mut state = start;
    let period = 1.0 / scenario.rate_hz;
    let motion = &scenario.motion;
    let axis = Vector3::from(motion.axis);
    let translation = Vector3::from(motion.translation);
    let mut steps = Vec::with_capacity(scenario.samples());
    let mut progress = 0.0;
    for k in 0..scenario.samples() {
        let t_s = k as f64 * period;
        let now = ProfileShape::MinimumJerk.progress((t_s - scenario.hold_s) / motion.duration_s);
        if now != progress {
            let delta = axis * (motion.angle * (now - progress));
            let position = start.position + translation * now;
            let mut next = state;
            for (i, (finger, surface)) in fingers.iter().zip(&surfaces).enumerate() {
                let (qi, contact, report) = follow(
                    finger,
                    surface,
                    &state,
                    i,
                    position,
                    delta,
                    &TRACKING_OPTIONS,
                )
                .map_err(|e| TruthError::CannotFollow {
                    t_s,
                    finger: i,
                    detail: e.to_string(),
                })?;
                if report.residual > 1e-3 {
                    return Err(TruthError::CannotFollow {
                        t_s,
                        finger: i,
                        detail: format!("residual {:.2e}", report.residual),
                    });
                }
                next.q[i] = qi;
                next.contacts[i] = contact;
            }
            next.position = position;
            next.orientation = orthonormalise(&(state.orientation * rotation(delta)));
            state = next;
            progress = now;
        }
        steps.push(TruthStep { t_s, state });
    }
    Ok(Truth {
        fingers,
        surfaces,
        shape,
        steps,
    })
}
