//! The virtual exoskeleton: joint ranges and the potentiometer of every joint,
//! from a TOML hand file (`hands/nominal.toml` is the example).
//!
//! Units are in the field names: `_deg` degrees, `_counts` 12-bit ADC counts,
//! `millidegrees_per_count` the slope of a potentiometer.

use crate::files::{self, ConfigError};
use handctl_core::calibration::{Calibration, ChannelCalibration};
use handctl_core::wire::{COUNTS_MAX, FINGERS, JOINTS_PER_FINGER};
use serde::Deserialize;
use std::path::Path;

/// The potentiometer of one joint.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// The count read at zero degrees.
    pub offset_counts: u16,
    /// Millidegrees per count (300 degrees over 4096 counts: 73.2421875).
    pub millidegrees_per_count: f64,
    /// True when the count decreases as the joint flexes.
    #[serde(default)]
    pub inverted: bool,
}

impl SensorSpec {
    /// The count that `angle_deg` reads, before noise and rounding.
    pub fn counts_for(&self, angle_deg: f64) -> f64 {
        let sign = if self.inverted { -1.0 } else { 1.0 };
        f64::from(self.offset_counts) + sign * angle_deg * 1000.0 / self.millidegrees_per_count
    }

    /// The fixed-point calibration that inverts this sensor.
    pub fn calibration(&self) -> Option<ChannelCalibration> {
        let gain = (self.millidegrees_per_count * 65536.0).round();
        if !(1.0..=f64::from(i32::MAX)).contains(&gain) {
            return None;
        }
        ChannelCalibration::new(self.offset_counts, gain as i32, self.inverted).ok()
    }
}

/// One joint as the file describes it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// A name for reports.
    pub name: String,
    /// Angle of the open hand.
    pub open_deg: f64,
    /// Angle of the closed hand.
    pub closed_deg: f64,
    /// This joint's potentiometer, when it differs from `[sensor]`.
    pub sensor: Option<SensorSpec>,
}

/// One finger.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerSpec {
    /// A name for reports.
    pub name: String,
    /// Exactly four joints, from the palm outwards.
    pub joints: Vec<JointSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandFile {
    name: String,
    sensor: SensorSpec,
    fingers: Vec<FingerSpec>,
}

/// A validated hand: four fingers of four joints, each with its sensor.
#[derive(Clone, Debug)]
pub struct Hand {
    /// A name for reports.
    pub name: String,
    /// Thumb, index, middle, ring.
    pub fingers: Vec<FingerSpec>,
    sensors: [SensorSpec; FINGERS * JOINTS_PER_FINGER],
}

/// The example hand shipped in `hands/nominal.toml`, built in.
pub const NOMINAL_HAND_TOML: &str = include_str!("../../../hands/nominal.toml");

impl Hand {
    /// Loads and validates a hand file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::from_file(path, files::load_toml(path)?)
    }

    /// Parses `text` as if read from `path`.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ConfigError> {
        Self::from_file(path, files::parse_toml(path, text)?)
    }

    /// The built-in nominal hand.
    pub fn nominal() -> Result<Self, ConfigError> {
        Self::parse(
            Path::new("<built-in hands/nominal.toml>"),
            NOMINAL_HAND_TOML,
        )
    }

    fn from_file(path: &Path, file: HandFile) -> Result<Self, ConfigError> {
        if file.fingers.len() != FINGERS {
            return Err(ConfigError::invalid(
                path,
                "fingers",
                format!(
                    "{} fingers given, the exoskeleton has {FINGERS}",
                    file.fingers.len()
                ),
            ));
        }
        let mut sensors = [file.sensor; FINGERS * JOINTS_PER_FINGER];
        check_sensor(path, "sensor", &file.sensor)?;
        for (f, finger) in file.fingers.iter().enumerate() {
            if finger.joints.len() != JOINTS_PER_FINGER {
                return Err(ConfigError::invalid(
                    path,
                    format!("fingers[{f}].joints"),
                    format!(
                        "{} joints given, each finger has {JOINTS_PER_FINGER}",
                        finger.joints.len()
                    ),
                ));
            }
            for (j, joint) in finger.joints.iter().enumerate() {
                let field = |name: &str| format!("fingers[{f}].joints[{j}].{name}");
                let sensor = joint.sensor.unwrap_or(file.sensor);
                check_sensor(path, &field("sensor"), &sensor)?;
                for (name, angle) in [
                    ("open_deg", joint.open_deg),
                    ("closed_deg", joint.closed_deg),
                ] {
                    files::check_range(path, &field(name), angle, -180.0, 180.0, "degrees")?;
                    let counts = sensor.counts_for(angle);
                    if !(0.0..=f64::from(COUNTS_MAX)).contains(&counts) {
                        return Err(ConfigError::invalid(
                            path,
                            field(name),
                            format!(
                                "{angle} degrees reads as count {counts:.0}, outside the 12-bit range 0..=4095"
                            ),
                        ));
                    }
                }
                if let Some(slot) = sensors.get_mut(f * JOINTS_PER_FINGER + j) {
                    *slot = sensor;
                }
            }
        }
        Ok(Hand {
            name: file.name,
            fingers: file.fingers,
            sensors,
        })
    }

    /// The sensor of channel `channel` (finger `channel / 4`, joint `channel % 4`).
    pub fn sensor(&self, channel: usize) -> Option<&SensorSpec> {
        self.sensors.get(channel)
    }

    /// The joint of channel `channel`.
    pub fn joint(&self, channel: usize) -> Option<&JointSpec> {
        self.fingers
            .get(channel / JOINTS_PER_FINGER)?
            .joints
            .get(channel % JOINTS_PER_FINGER)
    }

    /// The controller calibration that matches these sensors.
    pub fn calibration(&self) -> Calibration {
        let mut calibration = Calibration::NOMINAL;
        for (slot, sensor) in calibration.channels.iter_mut().zip(&self.sensors) {
            // Validated in `from_file`: every sensor has a calibration.
            if let Some(channel) = sensor.calibration() {
                *slot = channel;
            }
        }
        calibration
    }
}

fn check_sensor(path: &Path, field: &str, sensor: &SensorSpec) -> Result<(), ConfigError> {
    if sensor.offset_counts > COUNTS_MAX {
        return Err(ConfigError::invalid(
            path,
            format!("{field}.offset_counts"),
            format!("{} is not a 12-bit count (0..=4095)", sensor.offset_counts),
        ));
    }
    files::check_range(
        path,
        &format!("{field}.millidegrees_per_count"),
        sensor.millidegrees_per_count,
        1.0 / 65536.0,
        32767.0,
        "millidegrees per count",
    )?;
    if sensor.calibration().is_none() {
        return Err(ConfigError::invalid(
            path,
            field,
            "no fixed-point calibration represents this sensor",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_hand_matches_the_firmware_calibration() {
        let hand = Hand::nominal().unwrap();
        assert_eq!(hand.calibration(), Calibration::NOMINAL);
        assert_eq!(hand.fingers[0].name, "thumb");
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let text = NOMINAL_HAND_TOML.replacen("closed_deg = 45.0", "closed_deg = 170.0", 1);
        let error = Hand::parse(Path::new("x.toml"), &text)
            .unwrap_err()
            .to_string();
        assert!(
            error.starts_with("x.toml: fingers[0].joints[0].closed_deg: 170"),
            "{error}"
        );
        let text = NOMINAL_HAND_TOML.replacen("offset_counts = 2048", "offset_counts = 5000", 1);
        let error = Hand::parse(Path::new("x.toml"), &text)
            .unwrap_err()
            .to_string();
        assert!(error.contains("sensor.offset_counts: 5000"), "{error}");
        let text = format!("{NOMINAL_HAND_TOML}\nsurprise = 1\n");
        let error = Hand::parse(Path::new("x.toml"), &text)
            .unwrap_err()
            .to_string();
        assert!(error.contains("unknown field"), "{error}");
        let text = NOMINAL_HAND_TOML.replacen(
            "millidegrees_per_count = 73.2421875",
            "millidegrees_per_count = nan",
            1,
        );
        let error = Hand::parse(Path::new("x.toml"), &text)
            .unwrap_err()
            .to_string();
        assert!(error.contains("millidegrees_per_count: NaN"), "{error}");
    }
}
