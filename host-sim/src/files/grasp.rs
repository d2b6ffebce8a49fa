//! Grasp-tracking scenario files (`scenarios/grasp/*.toml`): the hand, the
//! object, where the fingers first touch it, the prescribed motion, the
//! exoskeleton's potentiometers and their noise, and the accuracy targets.

use crate::files::lms_hand::LmsHandFile;
use crate::files::{self, ConfigError};
use handctl_core::grasp::tracking::{CASE_1, CASE_2, UnknownJoints};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The grasped object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Object {
    /// A cylinder of this radius (mm).
    Cylinder {
        /// Radius.
        radius: f64,
    },
    /// A sphere of this radius (mm).
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A box: `length` along its x, `width` along y (the grasp axis: the
    /// thumb on `+y`, the fingers on `-y`; the dimension the initial grasp
    /// estimates), `height` along z.
    Parallelepiped {
        /// Along x.
        length: f64,
        /// Along y.
        width: f64,
        /// Along z.
        height: f64,
    },
}

impl Object {
    /// The dimension the initial grasp estimates: `R` or `l`.
    pub fn dimension(&self) -> f64 {
        match *self {
            Object::Cylinder { radius } | Object::Sphere { radius } => radius,
            Object::Parallelepiped { width, .. } => width,
        }
    }

    /// Its name in files and on the wire.
    pub fn shape_name(&self) -> &'static str {
        match self {
            Object::Cylinder { .. } => "cylinder",
            Object::Sphere { .. } => "sphere",
            Object::Parallelepiped { .. } => "parallelepiped",
        }
    }
}

/// The prescribed object motion: from the start pose, a rotation about a
/// fixed axis of the object's frame and a translation in the palm frame,
/// both following one minimum-jerk time law (zero velocity and acceleration
/// at both ends).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Unit axis, object frame.
    pub axis: [f64; 3],
    /// Total rotation, radians.
    pub angle: f64,
    /// Total translation, mm, palm frame.
    pub translation: [f64; 3],
    /// Seconds of motion.
    pub duration_s: f64,
}

/// Accuracy targets of a run without frame loss (a file's `[targets]`
/// table, or the tracking issue's: [`Targets::default`]).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Targets {
    /// |estimated - true| dimension, mm.
    pub dimension_mm: f64,
    /// Re-solved joints, degrees.
    pub joints_deg: f64,
    /// Orientation (angle of the error rotation), degrees.
    pub orientation_deg: f64,
    /// Position, mm.
    pub position_mm: f64,
}

impl Default for Targets {
    /// Dimension within 0.1 mm, re-solved joints within 0.3 degree,
    /// orientation within 0.5 degree, position within 0.3 mm, worst case
    /// over the motion.
    fn default() -> Self {
        Targets {
            dimension_mm: 0.1,
            joints_deg: 0.3,
            orientation_deg: 0.5,
            position_mm: 0.3,
        }
    }
}

/// Uniform frame loss and the tracking issue's targets at it: the loss (a
/// probability per frame), orientation (degrees) and position (mm). The
/// first row, without loss, repeats [`Targets::default`].
pub const LOSS_TARGETS: [(f64, f64, f64); 4] = [
    (0.0, 0.5, 0.3),
    (0.1, 1.0, 0.5),
    (0.3, 2.0, 1.0),
    (0.5, 5.0, 2.0),
];

impl Targets {
    /// The targets of a run that loses each frame with probability `loss`:
    /// orientation and position those of the first row of [`LOSS_TARGETS`]
    /// at `loss` or above (the 50 % row beyond it, where the issue states
    /// none), or these if they are looser; dimension and re-solved joints
    /// unchanged (the dimension is estimated before the loss begins, and
    /// the re-solved joints stay within 0.2 degree at 50 % loss,
    /// docs/reliability.md).
    pub fn under_loss(&self, loss: f64) -> Targets {
        if loss.is_nan() || loss <= 0.0 {
            return *self;
        }
        let (_, orientation, position) = LOSS_TARGETS
            .iter()
            .copied()
            .find(|&(level, _, _)| loss <= level)
            .unwrap_or(LOSS_TARGETS[LOSS_TARGETS.len() - 1]);
        Targets {
            orientation_deg: self.orientation_deg.max(orientation),
            position_mm: self.position_mm.max(position),
            ..*self
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    shape: String,
    #[serde(default)]
    diameter_mm: Option<f64>,
    #[serde(default)]
    size_mm: Option<[f64; 3]>,
    nominal_mm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlacementSpec {
    #[serde(deserialize_with = "crate::files::exact_rows")]
    nominal_q_deg: [[f64; 4]; 3],
    #[serde(default)]
    axis: Option<[f64; 3]>,
    #[serde(default)]
    #[serde(deserialize_with = "crate::files::exact")]
    offset_mm: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotionSpec {
    #[serde(deserialize_with = "crate::files::exact")]
    rotation_axis: [f64; 3],
    rotation_deg: f64,
    #[serde(default)]
    #[serde(deserialize_with = "crate::files::exact")]
    translation_mm: [f64; 3],
    duration_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorSpread {
    offset_counts: f64,
    gain_fraction: f64,
    #[serde(default)]
    inverted_channels: Vec<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    hand: String,
    rate_hz: f64,
    hold_s: f64,
    seed: u64,
    noise_counts_rms: f64,
    unknown_joints: String,
    grasp_samples: u8,
    object: ObjectSpec,
    placement: PlacementSpec,
    motion: MotionSpec,
    sensors: SensorSpread,
    #[serde(default)]
    targets: Option<Targets>,
}

/// A validated grasp scenario.
#[derive(Clone, Debug)]
pub struct GraspScenario {
    /// A name for reports.
    pub name: String,
    /// Where it came from.
    pub source: PathBuf,
    /// The LMS-kinematics hand (thumb, index, middle track the object).
    pub hand: LmsHandFile,
    /// Sample rate.
    pub rate_hz: f64,
    /// Seconds the hand holds still on the object before it moves (the
    /// initial grasp averages `grasp_samples` of them).
    pub hold_s: f64,
    /// Noise seed.
    pub seed: u64,
    /// Gaussian noise on every count.
    pub noise_counts_rms: f64,
    /// Which six joints the tracker re-solves.
    pub unknown: UnknownJoints,
    /// `"case-1"` or `"case-2"`.
    pub unknown_name: String,
    /// Samples averaged for the initial grasp.
    pub grasp_samples: u8,
    /// The object.
    pub object: Object,
    /// The initial guess of its dimension sent with the grasp command.
    pub nominal_dimension: f64,
    /// Joint angles (rad) the fingers start near; the placement puts the
    /// fingertips on the object from there.
    pub nominal_q: [[f64; 4]; 3],
    /// The object's axis (cylinder) or its `z` (box), palm frame; `None`:
    /// normal to the nominal fingertips' plane.
    pub axis: Option<[f64; 3]>,
    /// A shift of the object from where the nominal fingertips put it, mm.
    pub offset: [f64; 3],
    /// The motion.
    pub motion: Motion,
    /// Per channel: offset error (counts) and gain factor of the
    /// exoskeleton's potentiometers against the nominal calibration, and
    /// whether it is wired inverted. Drawn from the seed within the file's
    /// spread.
    pub sensor_offset_spread: f64,
    /// See `sensor_offset_spread`.
    pub sensor_gain_spread: f64,
    /// See `sensor_offset_spread`.
    pub inverted_channels: Vec<usize>,
    /// Accuracy targets.
    pub targets: Targets,
    /// Probability that each potentiometer frame is lost once tracking has
    /// begun (0 unless set, e.g. by `handctl sim --loss`; what the
    /// controller does with a lossy stream is in docs/reliability.md).
    pub frame_loss: f64,
    /// The mean length, in frames, of the runs in which frames are lost
    /// (`None`: each frame on its own; `handctl sim --burst`, the model in
    /// [`crate::runs::grasp::loss`]).
    pub frame_loss_burst: Option<f64>,
}

impl GraspScenario {
    /// True when `path` is a grasp scenario (it has an `[object]` table),
    /// not an exoskeleton-motion one.
    pub fn is_grasp_file(path: &Path) -> bool {
        super::read_text(path)
            .ok()
            .and_then(|text| text.parse::<toml::Table>().ok())
            .is_some_and(|table| table.contains_key("object"))
    }

    /// Selects the unknown set by name (`case-1`, `case-2`).
    pub fn set_unknown(&mut self, name: &str) -> Result<(), String> {
        self.unknown = match name {
            "case-1" => CASE_1,
            "case-2" => CASE_2,
            other => return Err(format!("{other:?}: \"case-1\" or \"case-2\"")),
        };
        self.unknown_name = name.to_string();
        Ok(())
    }

    /// Loads a scenario; `hand` is relative to the file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: File = files::load_toml(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let hand = LmsHandFile::load(&dir.join(&file.hand))?;
        files::check_range(path, "rate_hz", file.rate_hz, 1.0, 1000.0, "Hz")?;
        files::check_range(path, "hold_s", file.hold_s, 0.0, 60.0, "s")?;
        files::check_range(
            path,
            "noise_counts_rms",
            file.noise_counts_rms,
            0.0,
            100.0,
            "counts",
        )?;
        files::check_range(
            path,
            "motion.duration_s",
            file.motion.duration_s,
            0.02,
            600.0,
            "s",
        )?;
        files::check_range(
            path,
            "motion.rotation_deg",
            file.motion.rotation_deg,
            -360.0,
            360.0,
            "degrees",
        )?;
        let (unknown, unknown_name) = match file.unknown_joints.as_str() {
            "case-1" => (CASE_1, "case-1"),
            "case-2" => (CASE_2, "case-2"),
            other => {
                return Err(ConfigError::invalid(
                    path,
                    "unknown_joints",
                    format!("{other:?}: \"case-1\" or \"case-2\""),
                ));
            }
        };
        if file.grasp_samples == 0 {
            return Err(ConfigError::invalid(path, "grasp_samples", "at least 1"));
        }
        if f64::from(file.grasp_samples) / file.rate_hz > file.hold_s {
            return Err(ConfigError::invalid(
                path,
                "grasp_samples",
                "more samples than the hold lasts",
            ));
        }
        if let Some(d) = file.object.diameter_mm {
            files::check_range(path, "object.diameter_mm", d, 1.0, 500.0, "mm")?;
        }
        for (i, &x) in file.object.size_mm.iter().flatten().enumerate() {
            files::check_range(path, &format!("object.size_mm[{i}]"), x, 1.0, 500.0, "mm")?;
        }
        for (f, row) in file.placement.nominal_q_deg.iter().enumerate() {
            for (j, &q) in row.iter().enumerate() {
                files::check_range(
                    path,
                    &format!("placement.nominal_q_deg[{f}][{j}]"),
                    q,
                    -180.0,
                    180.0,
                    "degrees",
                )?;
            }
        }
        for (i, &x) in file.placement.offset_mm.iter().enumerate() {
            files::check_range(
                path,
                &format!("placement.offset_mm[{i}]"),
                x,
                -500.0,
                500.0,
                "mm",
            )?;
        }
        for (i, &x) in file.motion.translation_mm.iter().enumerate() {
            files::check_range(
                path,
                &format!("motion.translation_mm[{i}]"),
                x,
                -500.0,
                500.0,
                "mm",
            )?;
        }
        files::check_range(
            path,
            "sensors.offset_counts",
            file.sensors.offset_counts,
            0.0,
            1000.0,
            "counts",
        )?;
        files::check_range(
            path,
            "sensors.gain_fraction",
            file.sensors.gain_fraction,
            0.0,
            0.5,
            "",
        )?;
        let object = match (
            file.object.shape.as_str(),
            file.object.diameter_mm,
            file.object.size_mm,
        ) {
            ("cylinder", Some(d), None) => Object::Cylinder { radius: d / 2.0 },
            ("sphere", Some(d), None) => Object::Sphere { radius: d / 2.0 },
            ("parallelepiped", None, Some([length, width, height])) => Object::Parallelepiped {
                length,
                width,
                height,
            },
            (shape, ..) => {
                return Err(ConfigError::invalid(
                    path,
                    "object",
                    format!(
                        "{shape:?}: a cylinder or sphere with diameter_mm, or a parallelepiped with size_mm"
                    ),
                ));
            }
        };
        files::check_range(
            path,
            "object",
            object.dimension(),
            1.0,
            500.0,
            "mm (dimension)",
        )?;
        files::check_range(
            path,
            "object.nominal_mm",
            file.object.nominal_mm,
            1.0,
            500.0,
            "mm",
        )?;
        let unit = |v: [f64; 3], field: &str| -> Result<[f64; 3], ConfigError> {
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if n.is_finite() && n > 1e-9 {
                Ok(v.map(|x| x / n))
            } else {
                Err(ConfigError::invalid(path, field, "not a direction"))
            }
        };
        let axis = match file.placement.axis {
            Some(a) => Some(unit(a, "placement.axis")?),
            None => None,
        };
        let rotation_axis = unit(file.motion.rotation_axis, "motion.rotation_axis")?;
        if let Some(&c) = file.sensors.inverted_channels.iter().find(|&&c| c >= 16) {
            return Err(ConfigError::invalid(
                path,
                "sensors.inverted_channels",
                format!("channel {c} does not exist"),
            ));
        }
        Ok(GraspScenario {
            name: file.name,
            source: path.to_path_buf(),
            hand,
            rate_hz: file.rate_hz,
            hold_s: file.hold_s,
            seed: file.seed,
            noise_counts_rms: file.noise_counts_rms,
            unknown,
            unknown_name: unknown_name.to_string(),
            grasp_samples: file.grasp_samples,
            object,
            nominal_dimension: file.object.nominal_mm,
            nominal_q: file.placement.nominal_q_deg.map(|f| f.map(f64::to_radians)),
            axis,
            offset: file.placement.offset_mm,
            motion: Motion {
                axis: rotation_axis,
                angle: file.motion.rotation_deg.to_radians(),
                translation: file.motion.translation_mm,
                duration_s: file.motion.duration_s,
            },
            sensor_offset_spread: file.sensors.offset_counts,
            sensor_gain_spread: file.sensors.gain_fraction,
            inverted_channels: file.sensors.inverted_channels,
            targets: file.targets.unwrap_or_default(),
            frame_loss: 0.0,
            frame_loss_burst: None,
        })
    }

    /// Samples of hold plus motion.
    pub fn samples(&self) -> usize {
        ((self.hold_s + self.motion.duration_s) * self.rate_hz).round() as usize + 1
    }
}

#[cfg(test)]
mod tests {
    use super::{LOSS_TARGETS, Targets};

    #[test]
    fn loss_targets_take_the_first_level_at_or_above_the_loss() {
        let t = Targets::default();
        assert_eq!(t.under_loss(0.0), t);
        assert_eq!(t.under_loss(f64::NAN), t);
        for (loss, orientation, position) in [
            (0.01, 1.0, 0.5),
            (0.1, 1.0, 0.5),
            (0.2, 2.0, 1.0),
            (0.3, 2.0, 1.0),
            (0.45, 5.0, 2.0),
            (0.5, 5.0, 2.0),
            (0.9, 5.0, 2.0),
        ] {
            let at = t.under_loss(loss);
            assert_eq!(
                (at.orientation_deg, at.position_mm),
                (orientation, position)
            );
            assert_eq!((at.dimension_mm, at.joints_deg), (0.1, 0.3));
        }
        assert_eq!(LOSS_TARGETS[0].1, t.orientation_deg);
        assert_eq!(LOSS_TARGETS[0].2, t.position_mm);
    }

    #[test]
    fn a_files_looser_targets_stay_under_loss() {
        let loose = Targets {
            orientation_deg: 3.0,
            position_mm: 0.4,
            ..Targets::default()
        };
        let at = loose.under_loss(0.3);
        assert_eq!((at.orientation_deg, at.position_mm), (3.0, 1.0));
    }
}
