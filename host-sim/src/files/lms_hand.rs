//! Hand files for the LMS-hand kinematics (`hands/lms/*.toml`): each
//! finger's chain, base position, base rotation `gamma` and phalanx
//! lengths, and the fingertip radius.

use crate::files::{self, ConfigError};
use handctl_core::kinematics::{FingerGeometry, FingerKind, LmsHand};
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FingerSpec {
    name: String,
    kind: String,
    #[serde(deserialize_with = "crate::files::exact")]
    base_mm: [f64; 3],
    gamma_deg: f64,
    #[serde(deserialize_with = "crate::files::exact")]
    length_mm: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    fingertip_radius_mm: f64,
    fingers: Vec<FingerSpec>,
}

/// A validated LMS hand with its finger names.
#[derive(Clone, Debug)]
pub struct LmsHandFile {
    /// A name for reports.
    pub name: String,
    /// Finger names, thumb first.
    pub finger_names: [String; 4],
    /// The kinematics.
    pub hand: LmsHand<f64>,
}

impl LmsHandFile {
    /// Loads and validates a hand file: a thumb, then three fingers.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: File = files::load_toml(path)?;
        files::check_range(
            path,
            "fingertip_radius_mm",
            file.fingertip_radius_mm,
            0.1,
            100.0,
            "mm",
        )?;
        if file.fingers.len() != 4 {
            return Err(ConfigError::invalid(
                path,
                "fingers",
                format!(
                    "{} fingers given; a thumb and three fingers expected",
                    file.fingers.len()
                ),
            ));
        }
        let mut fingers = Vec::new();
        let mut names = Vec::new();
        for (i, spec) in file.fingers.into_iter().enumerate() {
            let kind = match (i, spec.kind.as_str()) {
                (0, "thumb") => FingerKind::Thumb,
                (1..=3, "finger") => FingerKind::Finger,
                (_, other) => {
                    let want = if i == 0 { "thumb" } else { "finger" };
                    return Err(ConfigError::invalid(
                        path,
                        format!("fingers[{i}].kind"),
                        format!("{other:?}: entry {i} must be a {want}"),
                    ));
                }
            };
            for (j, v) in spec.base_mm.iter().enumerate() {
                files::check_range(
                    path,
                    &format!("fingers[{i}].base_mm[{j}]"),
                    *v,
                    -1000.0,
                    1000.0,
                    "mm",
                )?;
            }
            files::check_range(
                path,
                &format!("fingers[{i}].gamma_deg"),
                spec.gamma_deg,
                -180.0,
                180.0,
                "degrees",
            )?;
            for (j, v) in spec.length_mm.iter().enumerate() {
                files::check_range(
                    path,
                    &format!("fingers[{i}].length_mm[{j}]"),
                    *v,
                    0.1,
                    500.0,
                    "mm",
                )?;
            }
            names.push(spec.name);
            fingers.push(FingerGeometry {
                kind,
                base: Vector3::new(spec.base_mm[0], spec.base_mm[1], spec.base_mm[2]),
                gamma: spec.gamma_deg.to_radians(),
                lengths: spec.length_mm,
                fingertip_radius: file.fingertip_radius_mm,
            });
        }
        let fingers: [FingerGeometry<f64>; 4] = fingers
            .try_into()
            .map_err(|_| ConfigError::invalid(path, "fingers", "four fingers expected"))?;
        let finger_names: [String; 4] = names
            .try_into()
            .map_err(|_| ConfigError::invalid(path, "fingers", "four fingers expected"))?;
        Ok(LmsHandFile {
            name: file.name,
            finger_names,
            hand: LmsHand { fingers },
        })
    }
}
