//! Every file kind the simulator reads, and their one error type: each
//! error names the file, the field and what is wrong.
//!
//! * [`scenario`]: joint scenarios (`scenarios/*.toml`); [`grasp`]: grasp
//!   scenarios (`scenarios/grasp/`); [`profile`]: profile scenarios
//!   (`profiles/`); [`faults`]: fault plans (`faults/`); [`plan`]: grasp
//!   plans (`plans/`).
//! * [`hand`]: exoskeleton hands (`hands/*.toml`); [`lms_hand`]: LMS
//!   kinematics hands (`hands/lms/`); [`wrap_hand`]: wrap-model hands
//!   (`hands/wrap/`); [`circles`]: circle configurations
//!   (`examples/circles/`).
//! * [`candump`]: candump logs, read and written; [`dbc`]: the DBC of a
//!   node.
//! * [`fields`]: a table read field by field, for the ones whose `kind`
//!   decides their fields.

pub mod candump;
pub mod circles;
pub mod dbc;
pub mod faults;
pub mod fields;
pub mod grasp;
pub mod hand;
pub mod lms_hand;
pub mod plan;
pub mod profile;
pub mod scenario;
pub mod wrap_hand;

use std::path::{Path, PathBuf};

/// A hand or scenario file that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read. (The OS error is its source, printed
    /// once after this: `FILE: cannot read it: Is a directory`.)
    #[error("{path}: cannot read it")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is larger than any input of its kind can be
    /// ([`MAX_TEXT_BYTES`]): `/dev/zero`, a disk image, a log given where
    /// a TOML file was meant. Read no further than that.
    #[error("{path}: larger than {MAX_TEXT_BYTES} bytes: not an input file of handctl")]
    TooLarge {
        /// The file.
        path: PathBuf,
    },
    /// The file is not valid TOML or does not have the expected fields (the
    /// message names the line, the column and the key).
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// What the TOML parser said.
        message: String,
    },
    /// A field has a value that cannot be used.
    #[error("{path}: {field}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field, as a TOML path (`fingers[1].joints[0].closed_deg`).
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

impl ConfigError {
    /// An [`ConfigError::Invalid`] for `field` of `path`.
    pub fn invalid(path: &Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        ConfigError::Invalid {
            path: path.to_path_buf(),
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Parses `text` (the contents of `path`) as `T`, rejecting unknown fields
/// where `T` says so.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    text: &str,
) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::Syntax {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// The largest TOML input read: the largest shipped one is a few
/// kilobytes, a scenario at its limits well under a megabyte.
pub const MAX_TEXT_BYTES: u64 = 4 << 20;

/// The text of `path`, read no further than [`MAX_TEXT_BYTES`] (a file
/// with no end, `/dev/zero`, is refused after that, not read into memory).
pub fn read_text(path: &Path) -> Result<String, ConfigError> {
    use std::io::Read;
    let read_error = |source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read_error)?;
    let mut text = String::new();
    file.take(MAX_TEXT_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(read_error)?;
    if text.len() as u64 > MAX_TEXT_BYTES {
        return Err(ConfigError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    Ok(text)
}

/// Reads and parses `path`.
pub fn load_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let text = read_text(path)?;
    parse_toml(path, &text)
}

/// Fails unless `value` is finite and within `min..=max`.
pub fn check_range(
    path: &Path,
    field: &str,
    value: f64,
    min: f64,
    max: f64,
    unit: &str,
) -> Result<(), ConfigError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            path,
            field,
            format!("{value} is outside {min}..={max} {unit}"),
        ))
    }
}

/// A fixed-size array in a file: exactly `N` elements. (serde's own
/// `[T; N]` stops reading after `N`, so `[1, 240, "x"]` passed as `[1,
/// 240]`.) For `#[serde(deserialize_with = "crate::files::exact")]`.
pub fn exact<'de, D, T, const N: usize>(deserializer: D) -> Result<[T; N], D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::Deserialize<'de>,
{
    let items: Vec<T> = serde::Deserialize::deserialize(deserializer)?;
    let found = items.len();
    items.try_into().map_err(|_| {
        serde::de::Error::invalid_length(found, &format!("an array of {N} elements").as_str())
    })
}

/// An optional fixed-size array in a file ([`exact`] when present). For
/// `#[serde(default, deserialize_with = "crate::files::exact_option")]`.
pub fn exact_option<'de, D, T, const N: usize>(deserializer: D) -> Result<Option<[T; N]>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::Deserialize<'de>,
{
    exact(deserializer).map(Some)
}

/// Rows of a fixed-size table in a file: exactly `R` rows of exactly `C`
/// elements ([`exact`] for each).
pub fn exact_rows<'de, D, const R: usize, const C: usize>(
    deserializer: D,
) -> Result<[[f64; C]; R], D::Error>
where
    D: serde::Deserializer<'de>,
{
    let rows: Vec<Vec<f64>> = serde::Deserialize::deserialize(deserializer)?;
    let found = rows.len();
    let mut table = [[0.0; C]; R];
    if found != R {
        return Err(serde::de::Error::invalid_length(
            found,
            &format!("{R} rows").as_str(),
        ));
    }
    for (slot, row) in table.iter_mut().zip(rows) {
        let length = row.len();
        *slot = row.try_into().map_err(|_| {
            serde::de::Error::invalid_length(length, &format!("a row of {C} elements").as_str())
        })?;
    }
    Ok(table)
}
