//! Hands for the wrap model (seed 000): per finger the semi-thicknesses
//! `t0..t3` and phalanx lengths `L1..L3`, the bending direction, and where
//! the finger's base sits in the hand frame. `hands/wrap/*.toml` are the
//! examples.

use crate::files::{self, ConfigError};
use handctl_core::joint_model::{
    Bend, EllipseError, EllipticFinger, FingerPosture, ModelError, Phalanges, WrapFinger,
};
use handctl_core::real::Point;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Where a finger's first joint sits in the hand frame.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Base {
    /// Position of the first joint.
    #[serde(default)]
    pub x_mm: f64,
    /// Position of the first joint.
    #[serde(default)]
    pub y_mm: f64,
    /// Rotation of the finger frame.
    #[serde(default)]
    pub rotation_deg: f64,
}

impl Base {
    /// Maps a point of the finger frame into the hand frame.
    pub fn apply(&self, p: Point<f64>) -> Point<f64> {
        let (sin, cos) = self.rotation_deg.to_radians().sin_cos();
        Point::new(
            self.x_mm + cos * p.x - sin * p.y,
            self.y_mm + sin * p.x + cos * p.y,
        )
    }
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum BendSpec {
    Flexion,
    Mirrored,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FingerSpec {
    name: String,
    bend: BendSpec,
    #[serde(deserialize_with = "crate::files::exact")]
    thickness_mm: [f64; 4],
    #[serde(deserialize_with = "crate::files::exact")]
    length_mm: [f64; 3],
    #[serde(default)]
    base: Base,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WrapHandFile {
    name: String,
    fingers: Vec<FingerSpec>,
}

/// One finger of a wrap hand.
#[derive(Clone, Debug)]
pub struct WrapHandFinger {
    /// Its name (`index`, `thumb`, ...).
    pub name: String,
    /// The model.
    pub model: WrapFinger<f64>,
    /// Its base in the hand frame.
    pub base: Base,
}

/// A posture in the hand frame, in degrees and millimetres.
#[derive(Clone, Debug, Serialize)]
pub struct PostureReport {
    /// The hand.
    pub hand: String,
    /// The finger.
    pub finger: String,
    /// The radius.
    pub r_mm: f64,
    /// The valid interval of R.
    pub valid_r_mm: [f64; 2],
    /// Joint angles (MCP, PIP, DIP; for the thumb eq. 9's three), degrees.
    pub angles_deg: [f64; 3],
    /// MCP, PIP, DIP and fingertip centre, hand frame.
    pub joints_mm: [[f64; 2]; 4],
    /// Fingertip centre, hand frame (eq. 10).
    pub tip_mm: [f64; 2],
    /// Centre of the virtual circle, hand frame.
    pub centre_mm: [f64; 2],
}

/// A validated wrap hand.
#[derive(Clone, Debug)]
pub struct WrapHand {
    /// A name for reports.
    pub name: String,
    /// The fingers.
    pub fingers: Vec<WrapHandFinger>,
}

impl WrapHand {
    /// Loads and validates a hand file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: WrapHandFile = files::load_toml(path)?;
        if file.fingers.is_empty() {
            return Err(ConfigError::invalid(
                path,
                "fingers",
                "a hand needs at least one finger",
            ));
        }
        let mut fingers = Vec::new();
        for (i, spec) in file.fingers.into_iter().enumerate() {
            for (j, t) in spec.thickness_mm.iter().enumerate() {
                files::check_range(
                    path,
                    &format!("fingers[{i}].thickness_mm[{j}]"),
                    *t,
                    0.0,
                    1000.0,
                    "mm",
                )?;
            }
            for (j, l) in spec.length_mm.iter().enumerate() {
                files::check_range(
                    path,
                    &format!("fingers[{i}].length_mm[{j}]"),
                    *l,
                    1e-6,
                    1000.0,
                    "mm",
                )?;
            }
            let base = spec.base;
            for (name, v) in [
                ("x_mm", base.x_mm),
                ("y_mm", base.y_mm),
                ("rotation_deg", base.rotation_deg),
            ] {
                files::check_range(path, &format!("fingers[{i}].base.{name}"), v, -1e4, 1e4, "")?;
            }
            let bend = match spec.bend {
                BendSpec::Flexion => Bend::Flexion,
                BendSpec::Mirrored => Bend::Mirrored,
            };
            let model = WrapFinger::new(
                Phalanges {
                    thickness: spec.thickness_mm,
                    length: spec.length_mm,
                },
                bend,
            )
            .map_err(|e| ConfigError::invalid(path, format!("fingers[{i}]"), e.to_string()))?;
            fingers.push(WrapHandFinger {
                name: spec.name,
                model,
                base,
            });
        }
        Ok(WrapHand {
            name: file.name,
            fingers,
        })
    }

    /// The finger called `name`.
    pub fn finger(&self, name: &str) -> Option<&WrapHandFinger> {
        self.fingers.iter().find(|f| f.name == name)
    }

    /// The names of the fingers, for error messages.
    pub fn finger_names(&self) -> Vec<&str> {
        self.fingers.iter().map(|f| f.name.as_str()).collect()
    }
}

impl WrapHandFinger {
    /// The posture at `r_mm` in the hand frame.
    pub fn posture(&self, r_mm: f64) -> Result<FingerPosture<f64>, ModelError> {
        let mut posture = self.model.posture(r_mm)?;
        posture.points = posture.points.map(|p| self.base.apply(p));
        posture.centre = self.base.apply(posture.centre);
        Ok(posture)
    }

    /// The fingertip centre at `r_mm` in the hand frame.
    pub fn tip(&self, r_mm: f64) -> Result<Point<f64>, ModelError> {
        let [.., tip] = self.posture(r_mm)?.points;
        Ok(tip)
    }

    /// The report of `handctl posture --eccentricity`: the finger on an
    /// ellipse with semi-axis `a_mm` along the palm and eccentricity `e`
    /// (section 2.2). `valid_r_mm` is the wrap model's.
    pub fn report_elliptic(
        &self,
        hand: &str,
        a_mm: f64,
        eccentricity: f64,
    ) -> Result<PostureReport, EllipseError> {
        let posture =
            EllipticFinger::new(*self.model.phalanges())?.posture_eccentric(a_mm, eccentricity)?;
        let interval = self.model.interval();
        let xy = |p: Point<f64>| {
            let q = self.base.apply(p);
            [q.x, q.y]
        };
        let [.., tip] = posture.points;
        let mirror = if self.model.bend() == Bend::Mirrored {
            -1.0
        } else {
            1.0
        };
        Ok(PostureReport {
            hand: hand.to_string(),
            finger: self.name.clone(),
            r_mm: a_mm,
            valid_r_mm: [interval.min, interval.max.unwrap_or(f64::INFINITY)],
            angles_deg: posture.angles.map(|a| mirror * a.to_degrees()),
            joints_mm: posture.points.map(|p| xy(Point::new(p.x, mirror * p.y))),
            tip_mm: xy(Point::new(tip.x, mirror * tip.y)),
            centre_mm: xy(Point::new(posture.centre.x, mirror * posture.centre.y)),
        })
    }

    /// The report of `handctl posture`.
    pub fn report(&self, hand: &str, r_mm: f64) -> Result<PostureReport, ModelError> {
        let posture = self.posture(r_mm)?;
        let interval = self.model.interval();
        let xy = |p: Point<f64>| [p.x, p.y];
        let [.., tip] = posture.points;
        Ok(PostureReport {
            hand: hand.to_string(),
            finger: self.name.clone(),
            r_mm,
            valid_r_mm: [interval.min, interval.max.unwrap_or(f64::INFINITY)],
            angles_deg: posture.angles.map(f64::to_degrees),
            joints_mm: posture.points.map(xy),
            tip_mm: xy(tip),
            centre_mm: xy(posture.centre),
        })
    }
}
