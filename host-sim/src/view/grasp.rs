//! The tracked grasp as the bus shows it: the object's shape from the grasp
//! command, the box dimensions and the initial grasp's estimate, its pose
//! from the pose frames, and the contact points from the fingertips.
//!
//! The controller does not send its contact coordinates; a contact is where
//! the fingertip sphere touches the tracked surface, so it is the point of
//! that surface nearest the fingertip's centre. The centre comes from the
//! hand's forward kinematics at the step's joints: the measured ones of the
//! `JointCommand` frames with the re-solved ones of the `SolvedJoints`
//! frames in their places. For a box, the thumb is on the face `+y` and the
//! fingers on `-y`, the tracker's own convention
//! ([`handctl_core::grasp::tracking::Surface::BoxFace`]).

use super::{View, mat3, point};
use crate::runs::grasp::truth::surfaces_of;
use anyhow::Result;
use handctl_core::grasp::tracking::{CASE_1, CASE_2, Surface, UnknownJoints};
use handctl_core::wire::{
    GraspAction, GraspBox, GraspCommand, GraspOutcome, GraspResult, GraspShape, ObjectOrientation,
    ObjectPosition, SolvedJoints, UnknownSet,
};
use nalgebra::{Matrix3, Vector3};

/// Colour (RGBA) of the tracked object.
const TRACKED: [u8; 4] = [80, 160, 255, 200];
/// Colour of the tracked contact points.
const CONTACT: [u8; 4] = [255, 200, 40, 255];
/// Colour of the true contact points.
const TRUE_CONTACT: [u8; 4] = [255, 255, 255, 160];

/// `rgba` as Rerun takes it.
pub(super) fn colour([r, g, b, a]: [u8; 4]) -> rerun::Color {
    rerun::Color::from_unmultiplied_rgba(r, g, b, a)
}

/// An object's shape as drawn, in its own frame (mm): a cylinder about
/// `z` (drawn four radii long), a sphere, a box of length `x`, width `y`
/// and height `z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drawn {
    /// Cylinder about `z`.
    Cylinder {
        /// Radius.
        radius: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Box.
    Box {
        /// Length, width, height.
        size: [f64; 3],
    },
}

/// Samples of measured joints kept for the poses' lag (at most
/// `POSE_LAG_MAX`, 7).
const HISTORY: usize = 8;

/// What the frames have told of the grasp so far.
#[derive(Clone, Debug)]
pub(super) struct GraspOnBus {
    /// The shape and unknown set of the last grasp command.
    command: Option<(GraspShape, UnknownSet)>,
    /// The box's length and height, mm.
    box_size: Option<(f64, f64)>,
    /// The surface under each fingertip once the initial grasp converged.
    surfaces: Option<[Surface<f64>; 3]>,
    /// The tracked pose's last position (mm): the two halves of the pose
    /// come in separate frames, and the viewer takes a transform whole, so
    /// each is logged with the other's last value.
    position: Vector3<f64>,
    /// The tracked pose's last orientation.
    orientation: Matrix3<f64>,
    /// Each finger's last measured joints (degrees).
    pub(super) measured: [Option<[f64; 4]>; 4],
    /// The measured joints of the last samples, with their sample: a pose
    /// describes the sample its `Lag` before the one it answers.
    pub(super) history: [(i64, [Option<[f64; 4]>; 4]); HISTORY],
    /// The last `ObjectOrientation`'s lag (samples).
    lag: u8,
    /// The first half of this step's re-solved joints (degrees).
    solved_first: Option<[f64; 3]>,
}

impl Default for GraspOnBus {
    fn default() -> Self {
        GraspOnBus {
            command: None,
            box_size: None,
            surfaces: None,
            position: Vector3::zeros(),
            orientation: Matrix3::identity(),
            measured: [None; 4],
            history: [(i64::MIN, [None; 4]); HISTORY],
            lag: 0,
            solved_first: None,
        }
    }
}

impl GraspOnBus {
    /// Keeps the measured joints as those of `sample` (the newest entry
    /// when it is that sample's, else the oldest's place).
    pub(super) fn remember(&mut self, sample: i64) {
        let measured = self.measured;
        match self.history.iter_mut().find(|(s, _)| *s == sample) {
            Some(entry) => entry.1 = measured,
            None => {
                if let Some(oldest) = self.history.iter_mut().min_by_key(|(s, _)| *s) {
                    *oldest = (sample, measured);
                }
            }
        }
    }
}

/// The point of `surface` nearest `centre` (both in the object's frame),
/// `None` where it is not unique (a centre on a cylinder's axis or at a
/// sphere's centre).
pub fn nearest(surface: &Surface<f64>, centre: &Vector3<f64>) -> Option<Vector3<f64>> {
    match *surface {
        Surface::Cylinder { radius } => {
            let radial = Vector3::new(centre.x, centre.y, 0.0).try_normalize(1e-9)?;
            Some(radial * radius + Vector3::z() * centre.z)
        }
        Surface::Sphere { radius } => Some(centre.try_normalize(1e-9)? * radius),
        Surface::BoxFace { side, half_width } => {
            Some(Vector3::new(centre.x, side * half_width, centre.z))
        }
    }
}

impl View {
    /// A grasp command, from the host: the shape the next grasp assumes.
    pub(super) fn grasp_command(&mut self, command: &GraspCommand) {
        match command.action {
            GraspAction::Grasp => self.grasp.command = Some((command.shape, command.unknown)),
            GraspAction::Release => self.grasp.surfaces = None,
        }
    }

    /// The box's known dimensions, from the host.
    pub(super) fn grasp_box(&mut self, size: &GraspBox) {
        self.grasp.box_size = Some((
            f64::from(size.length_centimm) / 100.0,
            f64::from(size.height_centimm) / 100.0,
        ));
    }

    /// The initial grasp's outcome: once it converged, the tracked object's
    /// shape at its estimated dimension, under `hand/object/tracked/shape`.
    pub(super) fn grasp_result(&mut self, result: &GraspResult) -> Result<()> {
        if result.outcome != GraspOutcome::Grasped {
            return Ok(());
        }
        let Some((shape, _)) = self.grasp.command else {
            return Ok(());
        };
        let dimension = f64::from(result.dimension_centimm) / 100.0;
        self.grasp.surfaces = Some(surfaces_of(shape, dimension));
        let drawn = match shape {
            GraspShape::Cylinder => Drawn::Cylinder { radius: dimension },
            GraspShape::Sphere => Drawn::Sphere { radius: dimension },
            GraspShape::Parallelepiped => {
                let (length, height) = self.grasp.box_size.unwrap_or((4.0 * dimension, dimension));
                Drawn::Box {
                    size: [length, dimension, height],
                }
            }
        };
        self.log_shape("hand/object/tracked/shape", drawn, colour(TRACKED), false)
    }

    /// `shape` under `path` in `color`, for the whole recording (`fixed`)
    /// or from now on.
    pub(super) fn log_shape(
        &self,
        path: &str,
        shape: Drawn,
        color: rerun::Color,
        fixed: bool,
    ) -> Result<()> {
        let log = |archetype: &dyn rerun::AsComponents| {
            if fixed {
                self.rec.log_static(path, archetype)
            } else {
                self.rec.log(path, archetype)
            }
        };
        match shape {
            Drawn::Cylinder { radius } => {
                let r = radius as f32;
                log(&rerun::Cylinders3D::from_lengths_and_radii([4.0 * r], [r])
                    .with_colors([color]))?
            }
            Drawn::Sphere { radius } => log(&rerun::Ellipsoids3D::from_centers_and_radii(
                [[0.0; 3]],
                [radius as f32],
            )
            .with_colors([color]))?,
            Drawn::Box { size } => {
                log(
                    &rerun::Boxes3D::from_half_sizes([size.map(|v| v as f32 / 2.0)])
                        .with_colors([color]),
                )?
            }
        }
        Ok(())
    }

    fn log_tracked_pose(&self) -> Result<()> {
        self.rec.log(
            "hand/object/tracked",
            &rerun::Transform3D::from_translation_mat3x3(
                point(&self.grasp.position),
                mat3(&self.grasp.orientation),
            ),
        )?;
        Ok(())
    }

    /// The tracked position.
    pub(super) fn object_position(&mut self, position: &ObjectPosition) -> Result<()> {
        self.grasp.position =
            Vector3::from(position.position_centimm.map(|c| f64::from(c) / 100.0));
        self.log_tracked_pose()?;
        self.rec.log(
            "grasp/held",
            &rerun::Scalars::single(f64::from(u8::from(position.held))),
        )?;
        Ok(())
    }

    /// The tracked orientation.
    pub(super) fn object_orientation(&mut self, orientation: &ObjectOrientation) -> Result<()> {
        let phi = orientation
            .angles_centideg
            .map(|c| (f64::from(c) / 100.0).to_radians());
        self.grasp.orientation = handctl_core::grasp::pitch_yaw_roll(phi);
        self.grasp.lag = orientation.lag;
        self.log_tracked_pose()?;
        for (name, angle) in ["pitch", "yaw", "roll"]
            .iter()
            .zip(orientation.angles_centideg)
        {
            self.rec.log(
                format!("grasp/tracked/{name}"),
                &rerun::Scalars::single(f64::from(angle) / 100.0),
            )?;
        }
        Ok(())
    }

    /// Half of the re-solved joints; after the second, the step's contact
    /// points under `hand/object/tracked/contacts` (object frame, mm).
    pub(super) fn solved_joints(&mut self, joints: &SolvedJoints) -> Result<()> {
        let angles = joints.angles_centideg.map(|c| f64::from(c) / 100.0);
        if joints.half == 0 {
            self.grasp.solved_first = Some(angles);
            return Ok(());
        }
        let (Some(first), Some(surfaces)) = (self.grasp.solved_first.take(), self.grasp.surfaces)
        else {
            return Ok(());
        };
        let unknown: UnknownJoints = match joints.unknown {
            UnknownSet::Case1 => CASE_1,
            UnknownSet::Case2 => CASE_2,
        };
        // The measured joints of the sample the pose describes.
        let described = self.sample - i64::from(self.grasp.lag);
        let measured = (self.grasp.history.iter())
            .find(|(sample, _)| *sample == described)
            .map_or(self.grasp.measured, |(_, measured)| *measured);
        let mut q: [[f64; 4]; 3] =
            core::array::from_fn(|f| measured.get(f).copied().flatten().unwrap_or([0.0; 4]));
        for (&(finger, joint), value) in unknown.iter().zip(first.iter().chain(&angles)) {
            if let Some(slot) = q.get_mut(finger).and_then(|f| f.get_mut(joint)) {
                *slot = *value;
            }
        }
        let inverse = self.grasp.orientation.transpose();
        let mut contacts = Vec::with_capacity(3);
        for (finger, (q, surface)) in q.iter().zip(&surfaces).enumerate() {
            let Some(geometry) = self.hand.fingers.get(finger) else {
                continue;
            };
            let centre = geometry.fingertip_origin(q.map(f64::to_radians));
            let local = inverse * (centre - self.grasp.position);
            if let Some(contact) = nearest(surface, &local) {
                contacts.push(point(&contact));
            }
        }
        self.rec.log(
            "hand/object/tracked/contacts",
            &rerun::Points3D::new(contacts)
                .with_radii([2.0])
                .with_colors([colour(CONTACT)]),
        )?;
        Ok(())
    }

    /// The true contact points (object frame, mm) under
    /// `hand/object/truth/contacts`.
    pub(super) fn truth_contacts(&self, contacts: &[Vector3<f64>]) -> Result<()> {
        self.rec.log(
            "hand/object/truth/contacts",
            &rerun::Points3D::new(contacts.iter().map(point))
                .with_radii([2.0])
                .with_colors([colour(TRUE_CONTACT)]),
        )?;
        Ok(())
    }
}
