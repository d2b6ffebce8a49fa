//! Fault plans (`faults/*.toml`): what each fault does and when, for
//! [`crate::runs::faults`].

use crate::files::fields::{Fields, unknown_kind};
use crate::files::{self, ConfigError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The most faults a plan may have.
pub const MAX_FAULTS: usize = 100;

/// The most babble a fault may ask for: frames a period times the window's
/// seconds (1 000 a period for 20 s; a million frames at 50 Hz).
pub const MAX_BABBLE_LOAD: f64 = 20_000.0;

/// What a fault does. (Read by [`Fault`]'s field-by-field reader, so that
/// a wrong value names its field; written tagged, `kind = "loss"`.)
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum FaultKind {
    /// Each potentiometer frame lost with `probability`.
    Loss {
        /// 0 to 1.
        probability: f64,
    },
    /// Every potentiometer frame lost. (Braces, not a unit variant: so
    /// that an unknown field beside it is refused too.)
    BurstLoss {},
    /// Each frame sent twice with `probability`.
    Duplicate {
        /// 0 to 1.
        probability: f64,
    },
    /// Each frame overtaken by the next frame of its stream with
    /// `probability` (it arrives one sample late, after it).
    Reorder {
        /// 0 to 1.
        probability: f64,
    },
    /// Each sample's frames arrive `periods` sample periods late, in order.
    Delay {
        /// 1 or 2.
        periods: u8,
    },
    /// Each frame's payload with `bits` bits flipped, with `probability`.
    Corrupt {
        /// 0 to 1.
        probability: f64,
        /// 1 to 8 distinct bits.
        bits: u8,
    },
    /// The channel's count frozen at its value when the fault starts.
    Stuck {
        /// 0 to 15.
        channel: u8,
    },
    /// The channel's wiper open: its count at 0.
    Open {
        /// 0 to 15.
        channel: u8,
    },
    /// The channel's wiper shorted to the supply: its count at 4095.
    Short {
        /// 0 to 15.
        channel: u8,
    },
    /// The controller's transport bus-off for the window: it receives
    /// nothing, what it had queued is lost, and it is told when it is back.
    BusOff {},
    /// Another node flooding the bus: `per_period` frames every sample
    /// period on identifier `id` with random payloads.
    Babble {
        /// 11-bit identifier.
        id: u16,
        /// Frames per sample period, 1 to 1000.
        per_period: u32,
    },
}

/// One fault and when it acts: `from_s`, `to_s`, `kind` and the kind's
/// fields in one table; any other field is refused.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Fault {
    /// Start, seconds after the scenario's start.
    pub from_s: f64,
    /// End (exclusive).
    pub to_s: f64,
    /// What it does.
    #[serde(flatten)]
    pub kind: FaultKind,
}

/// The `kind`s of a fault, as written in a file.
const FAULT_KINDS: [&str; 11] = [
    "loss",
    "burst-loss",
    "duplicate",
    "reorder",
    "delay",
    "corrupt",
    "stuck",
    "open",
    "short",
    "bus-off",
    "babble",
];

impl<'de> Deserialize<'de> for Fault {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Fields::read(deserializer, Fault::from_fields)
    }
}

impl Fault {
    fn from_fields(fields: &mut Fields) -> Result<Self, String> {
        let from_s = fields.take("from_s")?;
        let to_s = fields.take("to_s")?;
        let kind: String = fields.take("kind")?;
        let kind = match kind.as_str() {
            "loss" => FaultKind::Loss {
                probability: fields.take("probability")?,
            },
            "burst-loss" => FaultKind::BurstLoss {},
            "duplicate" => FaultKind::Duplicate {
                probability: fields.take("probability")?,
            },
            "reorder" => FaultKind::Reorder {
                probability: fields.take("probability")?,
            },
            "delay" => FaultKind::Delay {
                periods: fields.take("periods")?,
            },
            "corrupt" => FaultKind::Corrupt {
                probability: fields.take("probability")?,
                bits: fields.take("bits")?,
            },
            "stuck" => FaultKind::Stuck {
                channel: fields.take("channel")?,
            },
            "open" => FaultKind::Open {
                channel: fields.take("channel")?,
            },
            "short" => FaultKind::Short {
                channel: fields.take("channel")?,
            },
            "bus-off" => FaultKind::BusOff {},
            "babble" => FaultKind::Babble {
                id: fields.take("id")?,
                per_period: fields.take("per_period")?,
            },
            other => return Err(unknown_kind(other, &FAULT_KINDS)),
        };
        Ok(Fault { from_s, to_s, kind })
    }

    /// True while the fault acts, at `t_s` seconds after the start.
    pub fn active(&self, t_s: f64) -> bool {
        t_s >= self.from_s && t_s < self.to_s
    }

    /// A short name for reports.
    pub fn name(&self) -> String {
        let what = match self.kind {
            FaultKind::Loss { probability } => format!("loss {:.0} %", probability * 100.0),
            FaultKind::BurstLoss {} => "burst loss".into(),
            FaultKind::BusOff {} => "bus-off of the controller's transport".into(),
            FaultKind::Duplicate { probability } => {
                format!("duplication {:.0} %", probability * 100.0)
            }
            FaultKind::Reorder { probability } => {
                format!("reordering {:.0} %", probability * 100.0)
            }
            FaultKind::Delay { periods } => format!("delay {periods} periods"),
            FaultKind::Corrupt { probability, bits } => {
                format!("{bits}-bit corruption {:.0} %", probability * 100.0)
            }
            FaultKind::Stuck { channel } => format!("channel {channel} stuck"),
            FaultKind::Open { channel } => format!("channel {channel} open"),
            FaultKind::Short { channel } => format!("channel {channel} shorted"),
            FaultKind::Babble { id, per_period } => {
                format!("babbling sender on {id:#05x}, {per_period} frames a period")
            }
        };
        format!("{what}, {:.2}-{:.2} s", self.from_s, self.to_s)
    }
}

/// A faults file.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct FaultsFile {
    /// The random draws' seed.
    #[serde(default)]
    seed: u64,
    /// The faults.
    #[serde(rename = "fault")]
    faults: Vec<Fault>,
}

/// The faults of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultPlan {
    /// Where it came from.
    pub source: PathBuf,
    /// The seed of the random draws (loss, duplication, corruption, ...).
    pub seed: u64,
    /// The faults.
    pub faults: Vec<Fault>,
}

impl FaultPlan {
    /// Loads and checks a faults file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: FaultsFile = files::load_toml(path)?;
        Self::from_file(path, file)
    }

    /// Parses and checks `text`, the contents of `path`.
    pub fn parse(path: &Path, text: &str) -> Result<Self, ConfigError> {
        Self::from_file(path, files::parse_toml(path, text)?)
    }

    fn from_file(path: &Path, file: FaultsFile) -> Result<Self, ConfigError> {
        if file.faults.is_empty() {
            return Err(ConfigError::invalid(path, "fault", "no [[fault]] given"));
        }
        if file.faults.len() > MAX_FAULTS {
            return Err(ConfigError::invalid(
                path,
                "fault",
                format!(
                    "{} faults, more than the {MAX_FAULTS} a plan may have",
                    file.faults.len()
                ),
            ));
        }
        for (i, fault) in file.faults.iter().enumerate() {
            let field = |name: &str| format!("fault[{i}].{name}");
            files::check_range(path, &field("from_s"), fault.from_s, 0.0, 3600.0, "s")?;
            files::check_range(path, &field("to_s"), fault.to_s, 0.0, 3600.0, "s")?;
            if fault.to_s <= fault.from_s {
                return Err(ConfigError::invalid(
                    path,
                    field("to_s"),
                    format!("must be after from_s ({})", fault.from_s),
                ));
            }
            match fault.kind {
                FaultKind::Loss { probability }
                | FaultKind::Duplicate { probability }
                | FaultKind::Reorder { probability } => {
                    files::check_range(path, &field("probability"), probability, 0.0, 1.0, "")?;
                }
                FaultKind::Corrupt { probability, bits } => {
                    files::check_range(path, &field("probability"), probability, 0.0, 1.0, "")?;
                    files::check_range(path, &field("bits"), f64::from(bits), 1.0, 8.0, "bits")?;
                }
                FaultKind::Delay { periods } => {
                    files::check_range(
                        path,
                        &field("periods"),
                        f64::from(periods),
                        1.0,
                        2.0,
                        "periods",
                    )?;
                }
                FaultKind::Stuck { channel }
                | FaultKind::Open { channel }
                | FaultKind::Short { channel } => {
                    files::check_range(path, &field("channel"), f64::from(channel), 0.0, 15.0, "")?;
                }
                FaultKind::Babble { id, per_period } => {
                    files::check_range(path, &field("id"), f64::from(id), 0.0, 2047.0, "")?;
                    files::check_range(
                        path,
                        &field("per_period"),
                        f64::from(per_period),
                        1.0,
                        1000.0,
                        "frames",
                    )?;
                    let load = f64::from(per_period) * (fault.to_s - fault.from_s);
                    if load > MAX_BABBLE_LOAD {
                        return Err(ConfigError::invalid(
                            path,
                            field("per_period"),
                            format!(
                                "{per_period} frames a period for {} s is more babble than a plan may ask for ({MAX_BABBLE_LOAD} frames a period times seconds, a million frames at 50 Hz)",
                                fault.to_s - fault.from_s
                            ),
                        ));
                    }
                }
                FaultKind::BurstLoss {} | FaultKind::BusOff {} => {}
            }
        }
        Ok(FaultPlan {
            source: path.to_path_buf(),
            seed: file.seed,
            faults: file.faults,
        })
    }
}
