//! Profile scenarios (`profiles/*.toml`): a radius profile per finger, for
//! [`crate::runs::profile`].

use crate::files::{self, ConfigError};
use handctl_core::Duration as CoreDuration;
use handctl_core::joint_model::{ProfileShape, RProfile, WrapHandModel};
use handctl_core::wire::{FINGERS, PROFILE_DURATION_UNIT_MS, ProfileCommand};
use serde::Deserialize;
use std::path::Path;

pub(crate) const FINGER_NAMES: [&str; FINGERS] = ["thumb", "index", "middle", "ring"];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FingerProfileFile {
    finger: String,
    shape: String,
    r_start_mm: f64,
    r_end_mm: f64,
    duration_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFile {
    name: String,
    duration_s: f64,
    tolerance_deg: f64,
    fingers: Vec<FingerProfileFile>,
}

/// One finger's profile as it goes on the wire.
#[derive(Clone, Copy, Debug)]
pub struct FingerProfile {
    /// The command.
    pub command: ProfileCommand,
}

impl FingerProfile {
    /// The profile the controller will run, in f64.
    pub fn profile(&self) -> RProfile<f64> {
        RProfile::Shaped {
            shape: self.command.shape,
            r_start: f64::from(self.command.r_start_decimm) / 10.0,
            r_end: f64::from(self.command.r_end_decimm) / 10.0,
            duration: CoreDuration::from_millis(
                u64::from(self.command.duration_20ms) * PROFILE_DURATION_UNIT_MS,
            ),
        }
    }
}

/// A validated profile scenario.
#[derive(Clone, Debug)]
pub struct ProfileScenario {
    /// A name for reports.
    pub name: String,
    /// Length of the run.
    pub duration_s: f64,
    /// Largest accepted angle error.
    pub tolerance_deg: f64,
    /// Profiles by finger.
    pub fingers: Vec<FingerProfile>,
}

/// The default profile scenario, built in.
pub const DEFAULT_PROFILE_TOML: &str = include_str!("../../../profiles/grasp.toml");

impl ProfileScenario {
    /// Loads a profile scenario.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::from_file(path, files::load_toml(path)?)
    }

    /// The built-in `profiles/grasp.toml`.
    pub fn builtin() -> Result<Self, ConfigError> {
        let path = Path::new("<built-in profiles/grasp.toml>");
        Self::from_file(path, files::parse_toml(path, DEFAULT_PROFILE_TOML)?)
    }

    fn from_file(path: &Path, file: ProfileFile) -> Result<Self, ConfigError> {
        files::check_range(path, "duration_s", file.duration_s, 0.02, 600.0, "seconds")?;
        files::check_range(
            path,
            "tolerance_deg",
            file.tolerance_deg,
            0.0,
            180.0,
            "degrees",
        )?;
        let hand = WrapHandModel::<f64>::case_study()
            .map_err(|e| ConfigError::invalid(path, "hand", e.to_string()))?;
        let mut fingers = Vec::new();
        for (i, f) in file.fingers.iter().enumerate() {
            let field = |name: &str| format!("fingers[{i}].{name}");
            let finger = FINGER_NAMES
                .iter()
                .position(|n| *n == f.finger)
                .ok_or_else(|| {
                    ConfigError::invalid(
                        path,
                        field("finger"),
                        format!(
                            "unknown finger {:?}; known: {}",
                            f.finger,
                            FINGER_NAMES.join(", ")
                        ),
                    )
                })?;
            let shape = match f.shape.as_str() {
                "linear" => ProfileShape::Linear,
                "minimum-jerk" => ProfileShape::MinimumJerk,
                "hyperbolic" => ProfileShape::Hyperbolic,
                other => {
                    return Err(ConfigError::invalid(
                        path,
                        field("shape"),
                        format!("unknown shape {other:?}; known: linear, minimum-jerk, hyperbolic"),
                    ));
                }
            };
            let interval = hand.fingers[finger].interval();
            let max = interval.max.unwrap_or(6553.5).min(6553.5);
            for (name, r) in [("r_start_mm", f.r_start_mm), ("r_end_mm", f.r_end_mm)] {
                files::check_range(
                    path,
                    &field(name),
                    r,
                    interval.min + 0.1,
                    max,
                    "mm (the finger's valid interval, 0.1 mm steps)",
                )?;
            }
            files::check_range(
                path,
                &field("duration_s"),
                f.duration_s,
                0.0,
                5.1,
                "seconds (20 ms steps)",
            )?;
            fingers.push(FingerProfile {
                command: ProfileCommand {
                    finger: finger as u8,
                    shape,
                    r_start_decimm: (f.r_start_mm * 10.0).round() as u16,
                    r_end_decimm: (f.r_end_mm * 10.0).round() as u16,
                    duration_20ms: (f.duration_s * 1000.0 / PROFILE_DURATION_UNIT_MS as f64).round()
                        as u8,
                },
            });
        }
        Ok(ProfileScenario {
            name: file.name,
            duration_s: file.duration_s,
            tolerance_deg: file.tolerance_deg,
            fingers,
        })
    }
}
