//! Scenario files: what the virtual operator does and what the simulator
//! accepts. `scenarios/open-close.toml` is the default, built in.

use crate::files::fields::{Fields, unknown_kind};
use crate::files::hand::Hand;
use crate::files::{self, ConfigError};
use handctl_core::wire::FaultCode;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The most samples a scenario may ask for (an hour at 100 Hz): a run's
/// cost follows its samples, so a file cannot ask for hours of work.
pub const MAX_SAMPLES: usize = 360_000;

/// The most pauses a scenario may have (each sample looks at every one).
pub const MAX_PAUSES: usize = 1_000;

/// How the operator moves the exoskeleton: `kind = "open-close"` with its
/// fields, or `kind = "hold"` (read field by field, so that a wrong value
/// names its field).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// Open and close the hand: each joint follows
    /// `open + (closed - open) (1 - cos(2 pi (t - lag) / period_s)) / 2`,
    /// where finger f lags `f * finger_lag_s` and joint j a further
    /// `j * joint_lag_s` (the proximal joints lead, as in a human grasp).
    OpenClose {
        /// One open-close cycle.
        period_s: f64,
        /// Delay between consecutive fingers (0 unless given).
        finger_lag_s: f64,
        /// Delay between consecutive joints of a finger (0 unless given).
        joint_lag_s: f64,
    },
    /// Hold the open posture.
    Hold,
}

impl<'de> Deserialize<'de> for Motion {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Fields::read(deserializer, |fields| {
            match fields.take::<String>("kind")?.as_str() {
                "open-close" => Ok(Motion::OpenClose {
                    period_s: fields.take("period_s")?,
                    finger_lag_s: fields.take_or_default("finger_lag_s")?,
                    joint_lag_s: fields.take_or_default("joint_lag_s")?,
                }),
                "hold" => Ok(Motion::Hold),
                other => Err(unknown_kind(other, &["open-close", "hold"])),
            }
        })
    }
}

/// An interval during which the exoskeleton sends nothing.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Pause {
    /// Start, seconds after the scenario starts.
    pub start_s: f64,
    /// Length in seconds.
    pub duration_s: f64,
}

impl Pause {
    /// True when `t_s` falls in the pause.
    pub fn contains(&self, t_s: f64) -> bool {
        t_s >= self.start_s && t_s < self.start_s + self.duration_s
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    hand: Option<PathBuf>,
    duration_s: f64,
    rate_hz: f64,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    noise_counts_rms: f64,
    tolerance_deg: f64,
    #[serde(default)]
    expect_faults: Vec<String>,
    motion: Motion,
    #[serde(default)]
    pauses: Vec<Pause>,
}

/// A validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// A name for reports.
    pub name: String,
    /// Where it came from.
    pub source: PathBuf,
    /// The exoskeleton.
    pub hand: Hand,
    /// Length of the run.
    pub duration_s: f64,
    /// Sample rate of the exoskeleton.
    pub rate_hz: f64,
    /// Seed of the noise generator: same seed, same frames.
    pub seed: u64,
    /// Standard deviation of the Gaussian noise added to every count.
    pub noise_counts_rms: f64,
    /// Largest accepted |commanded - true| angle.
    pub tolerance_deg: f64,
    /// Fault codes the scenario provokes on purpose.
    pub expect_faults: Vec<FaultCode>,
    /// The operator's motion.
    pub motion: Motion,
    /// Intervals without input.
    pub pauses: Vec<Pause>,
}

/// The default scenario, built in.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../../scenarios/open-close.toml");

impl Scenario {
    /// Loads a scenario; its `hand` path is relative to the scenario file,
    /// and the built-in nominal hand is used when it is absent.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: ScenarioFile = files::load_toml(path)?;
        let hand = match &file.hand {
            Some(hand) if hand.as_os_str().is_empty() => {
                return Err(ConfigError::invalid(
                    path,
                    "hand",
                    "an empty path: name a hand file (relative to this file) or leave `hand` out for the nominal hand",
                ));
            }
            Some(hand) => Hand::load(&path.parent().unwrap_or(Path::new(".")).join(hand))?,
            None => Hand::nominal()?,
        };
        Self::from_file(path, file, hand)
    }

    /// The built-in default scenario with the built-in nominal hand.
    pub fn builtin() -> Result<Self, ConfigError> {
        let path = Path::new("<built-in scenarios/open-close.toml>");
        Self::from_file(
            path,
            files::parse_toml(path, DEFAULT_SCENARIO_TOML)?,
            Hand::nominal()?,
        )
    }

    fn from_file(path: &Path, file: ScenarioFile, hand: Hand) -> Result<Self, ConfigError> {
        let seconds = |field: &str, value: f64, min: f64| {
            files::check_range(path, field, value, min, 3600.0, "seconds")
        };
        seconds("duration_s", file.duration_s, 0.0)?;
        files::check_range(path, "rate_hz", file.rate_hz, 1.0, 1000.0, "Hz")?;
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
            "tolerance_deg",
            file.tolerance_deg,
            0.0,
            360.0,
            "degrees",
        )?;
        if let Motion::OpenClose {
            period_s,
            finger_lag_s,
            joint_lag_s,
        } = file.motion
        {
            seconds("motion.period_s", period_s, 0.01)?;
            seconds("motion.finger_lag_s", finger_lag_s, 0.0)?;
            seconds("motion.joint_lag_s", joint_lag_s, 0.0)?;
        }
        let samples = file.duration_s * file.rate_hz;
        if samples > MAX_SAMPLES as f64 {
            return Err(ConfigError::invalid(
                path,
                "duration_s",
                format!(
                    "{} s at {} Hz is {samples:.0} samples, more than the {MAX_SAMPLES} a scenario may ask for",
                    file.duration_s, file.rate_hz
                ),
            ));
        }
        if file.pauses.len() > MAX_PAUSES {
            return Err(ConfigError::invalid(
                path,
                "pauses",
                format!(
                    "{} pauses, more than the {MAX_PAUSES} a scenario may have",
                    file.pauses.len()
                ),
            ));
        }
        for (i, pause) in file.pauses.iter().enumerate() {
            seconds(&format!("pauses[{i}].start_s"), pause.start_s, 0.0)?;
            seconds(&format!("pauses[{i}].duration_s"), pause.duration_s, 0.0)?;
        }
        let expect_faults = file
            .expect_faults
            .iter()
            .enumerate()
            .map(|(i, name)| {
                FaultCode::ALL
                    .into_iter()
                    .find(|c| c.name() == name)
                    .ok_or_else(|| {
                        let known: Vec<_> = FaultCode::ALL.iter().map(|c| c.name()).collect();
                        ConfigError::invalid(
                            path,
                            format!("expect_faults[{i}]"),
                            format!("unknown fault {name:?}; known: {}", known.join(", ")),
                        )
                    })
            })
            .collect::<Result<_, _>>()?;
        Ok(Scenario {
            name: file.name,
            source: path.to_path_buf(),
            hand,
            duration_s: file.duration_s,
            rate_hz: file.rate_hz,
            seed: file.seed,
            noise_counts_rms: file.noise_counts_rms,
            tolerance_deg: file.tolerance_deg,
            expect_faults,
            motion: file.motion,
            pauses: file.pauses,
        })
    }

    /// Number of sample instants.
    pub fn samples(&self) -> usize {
        (self.duration_s * self.rate_hz).floor() as usize
    }

    /// True when the exoskeleton is silent at `t_s`.
    pub fn paused(&self, t_s: f64) -> bool {
        self.pauses.iter().any(|p| p.contains(t_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_scenario_is_valid() {
        let scenario = Scenario::builtin().unwrap();
        assert_eq!(scenario.samples(), 200);
        assert!(scenario.expect_faults.is_empty());
    }

    #[test]
    fn errors_name_the_field() {
        let path = Path::new("s.toml");
        let bad = DEFAULT_SCENARIO_TOML.replacen("rate_hz = 50.0", "rate_hz = -3.0", 1);
        let file: ScenarioFile = files::parse_toml(path, &bad).unwrap();
        let error = Scenario::from_file(path, file, Hand::nominal().unwrap())
            .unwrap_err()
            .to_string();
        assert_eq!(error, "s.toml: rate_hz: -3 is outside 1..=1000 Hz");
        let bad = DEFAULT_SCENARIO_TOML.replacen(
            "expect_faults = []",
            "expect_faults = [\"gremlins\"]",
            1,
        );
        let file: ScenarioFile = files::parse_toml(path, &bad).unwrap();
        let error = Scenario::from_file(path, file, Hand::nominal().unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            error.starts_with("s.toml: expect_faults[0]: unknown fault \"gremlins\""),
            "{error}"
        );
    }
}
