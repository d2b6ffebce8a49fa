//! The settings of a controller over the bus: one `SettingRequest`, one
//! `SettingResponse`, on any target; and the settings as a TOML file, read
//! and written by name (`handctl config`).
//!
//! A file names each setting as [`settings::describe`] does; the settings
//! with an index (a channel's joint limits, a finger's geometry) are
//! arrays, in index order:
//!
//! ```toml
//! node-id = 1
//! input-timeout = 60
//! joint-min = [-135000, -45000, ...]   # sixteen channels, mdeg
//! ```

use crate::target::Target;
use crate::transport::TransportError;
use handctl_core::settings::{self, TABLE};
use handctl_core::wire::{
    Encoder, Message, NodeId, SettingOp, SettingRequest, SettingResponse, SettingStatus,
};
use std::collections::BTreeMap;
use std::time::Duration;

/// How long a controller may take to answer, on a target with a clock of
/// its own (a board on a bus); in virtual time it answers in the step.
const ANSWER_WAIT: Duration = Duration::from_millis(500);
/// Virtual time between two requests (one control period).
const STEP: Duration = Duration::from_millis(20);
/// Times a request is sent before the controller counts as silent.
const ATTEMPTS: usize = 3;

/// A host asking one controller for its settings.
pub struct SettingsClient<'a> {
    target: &'a mut dyn Target,
    node: NodeId,
    encoder: Encoder,
    at: Duration,
}

/// Why a request got no answer.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The bus failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The controller did not answer.
    #[error("node {node} did not answer {op:?} of key {key:#04x}")]
    NoAnswer {
        /// The node asked.
        node: NodeId,
        /// The operation.
        op: SettingOp,
        /// The key.
        key: u8,
    },
    /// A name or value of a settings file that is no setting.
    #[error("{0}")]
    File(String),
}

impl<'a> SettingsClient<'a> {
    /// A client of the controller at `node` on `target`, from `at` (the
    /// target's time so far; zero for a fresh one).
    pub fn new(target: &'a mut dyn Target, node: NodeId, at: Duration) -> Self {
        SettingsClient {
            target,
            node,
            encoder: Encoder::new(node),
            at,
        }
    }

    /// The target's time after the requests so far.
    pub fn at(&self) -> Duration {
        self.at
    }

    /// One request and its answer. A request not answered is sent again,
    /// with the stream's next alive counter, up to three times: the
    /// controller drops a frame whose counter repeats the last it took (a
    /// second run of a tool starts its counters at zero again) or jumps too
    /// far, and a bus may lose a frame. Every operation is idempotent, so
    /// a repeat does no harm.
    pub fn request(
        &mut self,
        op: SettingOp,
        key: u8,
        value: i32,
    ) -> Result<SettingResponse, ConfigError> {
        for _ in 0..ATTEMPTS {
            let frame = self
                .encoder
                .encode(&SettingRequest { op, key, value }.into());
            self.at += STEP;
            self.target.advance(self.at)?;
            self.target.send(&frame)?;
            if let Some(answer) = self.answer(op)? {
                return Ok(answer);
            }
        }
        Err(ConfigError::NoAnswer {
            node: self.node,
            op,
            key,
        })
    }

    /// The answer to `op`, if it comes: in virtual time with the next step
    /// or two (a save waits for the store), on a wall clock within
    /// half a second.
    fn answer(&mut self, op: SettingOp) -> Result<Option<SettingResponse>, ConfigError> {
        let wait = if self.target.response_timeout().is_zero() {
            Duration::ZERO
        } else {
            ANSWER_WAIT
        };
        for _ in 0..2 {
            self.at += STEP;
            self.target.advance(self.at)?;
            let deadline = std::time::Instant::now() + wait;
            loop {
                let left = deadline.saturating_duration_since(std::time::Instant::now());
                let Some(frame) = self.target.receive(left)? else {
                    break;
                };
                if let Ok((Message::SettingResponse(answer), _)) = Message::parse(&frame, self.node)
                    && answer.op == op
                {
                    return Ok(Some(answer));
                }
            }
        }
        Ok(None)
    }

    /// Every setting the controller lists, by key, in key order.
    pub fn read_all(&mut self) -> Result<Vec<SettingResponse>, ConfigError> {
        let mut all = Vec::new();
        let mut key = 0;
        loop {
            let answer = self.request(SettingOp::Next, key, 0)?;
            if answer.status != SettingStatus::Ok || answer.key <= key && key != 0 {
                return Ok(all);
            }
            key = answer.key;
            all.push(answer);
        }
    }
}

/// A setting's name as a file writes it: `node-id`, or `joint-min[3]`.
pub fn display_name(key: u8) -> String {
    match settings::describe(key) {
        Some((name, None, _)) => name.to_string(),
        Some((name, Some(index), _)) => format!("{name}[{index}]"),
        None => format!("{key:#04x}"),
    }
}

/// The key of a name as [`display_name`] writes it, or of a key written
/// as a number (`0x10`).
pub fn parse_name(text: &str) -> Option<u8> {
    if let Some(hex) = text.strip_prefix("0x") {
        return u8::from_str_radix(hex, 16).ok();
    }
    match text.split_once('[') {
        Some((name, rest)) => {
            let index = rest.strip_suffix(']')?.parse().ok()?;
            settings::key_of(name, Some(index))
        }
        None => settings::key_of(text, None),
    }
}

/// The settings `values` (key to value) as a TOML file.
pub fn to_toml(values: &BTreeMap<u8, i32>, node: NodeId) -> String {
    let mut text =
        format!("# handctl settings of node {node} (docs/protocol.md: keys, units, ranges)\n");
    let mut arrays: BTreeMap<&'static str, Vec<(u8, i32)>> = BTreeMap::new();
    for info in TABLE {
        let Some(&value) = values.get(&info.key) else {
            continue;
        };
        match settings::describe(info.key) {
            Some((name, None, unit)) => {
                let unit = if unit.is_empty() {
                    String::new()
                } else {
                    format!("  # {unit}")
                };
                text.push_str(&format!("{name} = {value}{unit}\n"));
            }
            Some((name, Some(index), _)) => arrays.entry(name).or_default().push((index, value)),
            None => {}
        }
    }
    for (name, mut entries) in arrays {
        entries.sort_unstable();
        let list: Vec<String> = entries.iter().map(|(_, v)| v.to_string()).collect();
        let unit = settings::key_of(name, Some(0))
            .and_then(settings::describe)
            .map_or("", |(_, _, unit)| unit);
        text.push_str(&format!("{name} = [{}]  # {unit}\n", list.join(", ")));
    }
    text
}

/// The settings of a TOML file, by key, in the file's order of names.
pub fn from_toml(text: &str) -> Result<Vec<(u8, i32)>, ConfigError> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ConfigError::File(e.message().to_string()))?;
    let value_of = |name: &str, value: &toml::Value| -> Result<i32, ConfigError> {
        value
            .as_integer()
            .and_then(|v| i32::try_from(v).ok())
            .ok_or_else(|| ConfigError::File(format!("{name}: a whole number (i32)")))
    };
    let mut out = Vec::new();
    for (name, value) in &table {
        if let Some(items) = value.as_array() {
            for (index, item) in items.iter().enumerate() {
                let label = format!("{name}[{index}]");
                let key = u8::try_from(index)
                    .ok()
                    .and_then(|i| settings::key_of(name, Some(i)))
                    .ok_or_else(|| ConfigError::File(format!("{label}: no such setting")))?;
                out.push((key, value_of(&label, item)?));
            }
        } else {
            let key = settings::key_of(name, None)
                .ok_or_else(|| ConfigError::File(format!("{name}: no such setting")))?;
            out.push((key, value_of(name, value)?));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use handctl_core::settings::Settings;

    #[test]
    fn a_file_of_every_setting_reads_back() {
        let defaults = Settings::defaults();
        let values: BTreeMap<u8, i32> = TABLE
            .iter()
            .map(|info| (info.key, defaults.get(info.key).unwrap()))
            .collect();
        let text = to_toml(&values, NodeId::DEFAULT);
        let back: BTreeMap<u8, i32> = from_toml(&text).unwrap().into_iter().collect();
        assert_eq!(back, values);
        for info in TABLE {
            assert_eq!(parse_name(&display_name(info.key)), Some(info.key));
        }
        assert!(from_toml("no-such = 1\n").is_err());
        assert!(from_toml("joint-min = [1, 2.5]\n").is_err());
        assert!(from_toml("node-id = 10000000000\n").is_err());
    }
}
