//! The record a board keeps: the calibration and the settings, what
//! survives a restart.
//!
//! Layout of version 3 (little-endian), [`RECORD_LEN`] bytes:
//!
//! | offset | bytes | content |
//! |---|---|---|
//! | 0 | 4 | magic `HCAL` |
//! | 4 | 2 | format version, 3 |
//! | 6 | 16 x 7 | per channel: offset (u16, sixteenths of a count), gain Q16.16 (i32), flags (u8: bit 0 inverted) |
//! | 118 | 1 | `n`, the settings that follow (at most [`settings::COUNT`]) |
//! | 119 | 5 `n` | per setting: its key (u8) and value (i32) |
//! | 119 + 5 `n` | 4 | CRC-32 (IEEE 802.3, reflected, init and xorout 0xFFFFFFFF) of every byte before it |
//!
//! the rest up to [`RECORD_LEN`] unused (`0xFF`). Every setting is written,
//! each by its key, so a record carries its own meaning: a firmware that
//! reads a key it does not know (a newer firmware's) skips it, one that
//! misses a key it knows (an older firmware's record) uses its default.
//! Version 2 is the same layout with each offset in whole counts, as
//! firmware before the sub-count offset wrote it; a version 1 record (the
//! calibration alone, offsets in whole counts, its CRC at 118, as firmware
//! before the settings wrote it) reads as that calibration with the default
//! settings. The next save of either writes version 3.
//!
//! A flash page or an EEPROM holds it as is; [`CalibrationRecord::parse`]
//! refuses a record with another magic, an unknown version, a bad CRC, a
//! channel that [`ChannelCalibration::new`] refuses or a setting outside
//! its range.

use crate::calibration::{Calibration, ChannelCalibration};
use crate::settings::{self, Settings};
use crate::wire::CHANNELS;

/// Bytes of the calibration, after the magic and the version.
const CALIBRATION_END: usize = 6 + CHANNELS * 7;
/// Length of the byte image: room for every setting.
pub const RECORD_LEN: usize = CALIBRATION_END + 1 + 5 * settings::COUNT + 4;
/// The format version written.
pub const RECORD_VERSION: u16 = 3;
const MAGIC: [u8; 4] = *b"HCAL";
/// Where version 1 kept its CRC.
const V1_CRC_AT: usize = CALIBRATION_END;

/// Why a record was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordError {
    /// Not a calibration record (erased flash reads `FF FF FF FF`).
    BadMagic,
    /// A version this firmware does not read.
    UnsupportedVersion {
        /// The version found.
        version: u16,
    },
    /// The CRC does not match: the record is corrupt.
    BadCrc {
        /// CRC computed over the record.
        computed: u32,
        /// CRC stored in it.
        stored: u32,
    },
    /// A channel's values are not a valid calibration.
    InvalidChannel {
        /// The channel.
        channel: u8,
    },
    /// A setting's value is outside its range, or more settings than a
    /// record holds.
    InvalidSetting {
        /// The setting's key.
        key: u8,
    },
}

impl core::fmt::Display for RecordError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RecordError::BadMagic => write!(f, "not a calibration record (bad magic)"),
            RecordError::UnsupportedVersion { version } => {
                write!(f, "calibration record version {version} is not supported")
            }
            RecordError::BadCrc { computed, stored } => {
                write!(
                    f,
                    "calibration record CRC {stored:#010x} does not match {computed:#010x}"
                )
            }
            RecordError::InvalidChannel { channel } => {
                write!(f, "calibration record channel {channel} is invalid")
            }
            RecordError::InvalidSetting { key } => {
                write!(f, "calibration record setting {key:#04x} is invalid")
            }
        }
    }
}

impl core::error::Error for RecordError {}

/// CRC-32 (IEEE), bitwise: 8 shifts per byte, no table (the record is
/// written rarely; 118 bytes cost about 1 000 instructions).
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &byte in bytes {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A calibration and the settings, ready to store.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CalibrationRecord {
    /// The calibration.
    pub calibration: Calibration,
    /// The settings.
    pub settings: Settings,
}

/// The CRC stored at `at` in `bytes` (zero when out of bounds).
fn stored_crc(bytes: &[u8], at: usize) -> u32 {
    bytes
        .get(at..at + 4)
        .and_then(|t| <[u8; 4]>::try_from(t).ok())
        .map_or(0, u32::from_le_bytes)
}

impl CalibrationRecord {
    /// The calibration with the default settings.
    pub fn calibration_only(calibration: Calibration) -> Self {
        CalibrationRecord {
            calibration,
            settings: Settings::defaults(),
        }
    }

    /// The byte image (version 3).
    #[inline(never)]
    pub fn emit(&self) -> [u8; RECORD_LEN] {
        let mut out = [0xFFu8; RECORD_LEN];
        let [v0, v1] = RECORD_VERSION.to_le_bytes();
        let [m0, m1, m2, m3] = MAGIC;
        let mut at = 0;
        let put = |out: &mut [u8; RECORD_LEN], at: &mut usize, bytes: &[u8]| {
            if let Some(slot) = out.get_mut(*at..*at + bytes.len()) {
                slot.copy_from_slice(bytes);
            }
            *at += bytes.len();
        };
        put(&mut out, &mut at, &[m0, m1, m2, m3, v0, v1]);
        for channel in &self.calibration.channels {
            let [o0, o1] = channel.offset_sixteenths().to_le_bytes();
            let [g0, g1, g2, g3] = channel.gain_q16().to_le_bytes();
            put(
                &mut out,
                &mut at,
                &[o0, o1, g0, g1, g2, g3, u8::from(channel.inverted())],
            );
        }
        put(&mut out, &mut at, &[settings::COUNT as u8]);
        for info in &settings::TABLE {
            let [b0, b1, b2, b3] = self.settings.get(info.key).unwrap_or(0).to_le_bytes();
            put(&mut out, &mut at, &[info.key, b0, b1, b2, b3]);
        }
        let crc = crc32(out.get(..at).unwrap_or(&[]));
        put(&mut out, &mut at, &crc.to_le_bytes());
        out
    }

    /// Checks and decodes a byte image (version 3; version 2, its offsets
    /// in whole counts; or version 1 with the default settings).
    pub fn parse(bytes: &[u8; RECORD_LEN]) -> Result<Self, RecordError> {
        let mut record = Self::calibration_only(Calibration::NOMINAL);
        record.parse_into(bytes)?;
        Ok(record)
    }

    /// [`CalibrationRecord::parse`] in place: `self`'s settings are the
    /// base for those the record does not hold (all of them in version 1),
    /// so a board passes the settings of the configuration it starts from;
    /// on an error `self` may be changed in part.
    #[inline(never)]
    pub fn parse_into(&mut self, bytes: &[u8; RECORD_LEN]) -> Result<(), RecordError> {
        let [m0, m1, m2, m3, v0, v1, ..] = *bytes;
        if [m0, m1, m2, m3] != MAGIC {
            return Err(RecordError::BadMagic);
        }
        let version = u16::from_le_bytes([v0, v1]);
        let crc_at = match version {
            1 => V1_CRC_AT,
            2 | 3 => {
                let n = usize::from(bytes.get(CALIBRATION_END).copied().unwrap_or(0));
                if n > settings::COUNT {
                    return Err(RecordError::InvalidSetting { key: 0xFF });
                }
                CALIBRATION_END + 1 + 5 * n
            }
            _ => return Err(RecordError::UnsupportedVersion { version }),
        };
        let computed = crc32(bytes.get(..crc_at).unwrap_or(&[]));
        let stored = stored_crc(bytes, crc_at);
        if computed != stored {
            return Err(RecordError::BadCrc { computed, stored });
        }
        let body = bytes.get(6..CALIBRATION_END).unwrap_or(&[]);
        for ((channel, slot), chunk) in (0u8..)
            .zip(self.calibration.channels.iter_mut())
            .zip(body.chunks_exact(7))
        {
            let [o0, o1, g0, g1, g2, g3, flags] =
                <[u8; 7]>::try_from(chunk).map_err(|_| RecordError::InvalidChannel { channel })?;
            if flags & !1 != 0 {
                return Err(RecordError::InvalidChannel { channel });
            }
            let (offset, gain, inverted) = (
                u16::from_le_bytes([o0, o1]),
                i32::from_le_bytes([g0, g1, g2, g3]),
                flags & 1 != 0,
            );
            *slot = if version >= 3 {
                ChannelCalibration::with_fine_offset(offset, gain, inverted)
            } else {
                ChannelCalibration::new(offset, gain, inverted)
            }
            .map_err(|_| RecordError::InvalidChannel { channel })?;
        }
        let settings = &mut self.settings;
        let entries = bytes.get(CALIBRATION_END + 1..crc_at).unwrap_or(&[]);
        if version >= 2 {
            for entry in entries.chunks_exact(5) {
                let [key, b0, b1, b2, b3] = <[u8; 5]>::try_from(entry)
                    .map_err(|_| RecordError::InvalidSetting { key: 0xFF })?;
                match settings.set_in_range(key, i32::from_le_bytes([b0, b1, b2, b3])) {
                    // A newer firmware's setting: not this one's business.
                    Ok(()) | Err(crate::wire::SettingStatus::UnknownKey) => {}
                    Err(_) => return Err(RecordError::InvalidSetting { key }),
                }
            }
            // Checked as a whole: read one by one, a joint's new range or a
            // finger's new geometry may pass through a combination that is
            // not one.
            if !settings.consistent() {
                return Err(RecordError::InvalidSetting { key: 0xFF });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn a_record_round_trips_and_corruption_is_caught() {
        let mut calibration = Calibration::NOMINAL;
        calibration.channels[3] = ChannelCalibration::new(1000, 5_000_000, true).unwrap();
        calibration.channels[9] =
            ChannelCalibration::with_fine_offset(1234 * 16 + 11, 4_000_000, false).unwrap();
        let mut settings = Settings::defaults();
        settings.set(0x01, 3).unwrap();
        settings.set(0x11, 40).unwrap();
        let record = CalibrationRecord {
            calibration,
            settings,
        };
        let bytes = record.emit();
        assert_eq!(CalibrationRecord::parse(&bytes), Ok(record));
        let used = CALIBRATION_END + 1 + settings::COUNT * 5 + 4;
        for i in 0..used {
            let mut corrupted = bytes;
            corrupted[i] ^= 0x04;
            assert!(
                CalibrationRecord::parse(&corrupted).is_err(),
                "flip in byte {i} not caught"
            );
        }
        assert_eq!(
            CalibrationRecord::parse(&[0xFF; RECORD_LEN]),
            Err(RecordError::BadMagic)
        );
    }

    /// Version 1, as the firmware before the settings wrote it: the
    /// calibration, its CRC at 118, erased flash after.
    fn version_1(calibration: &Calibration) -> [u8; RECORD_LEN] {
        let mut bytes = [0xFF; RECORD_LEN];
        bytes[..6].copy_from_slice(b"HCAL\x01\x00");
        for (chunk, channel) in bytes[6..118].chunks_exact_mut(7).zip(&calibration.channels) {
            chunk[..2].copy_from_slice(&channel.offset_counts().to_le_bytes());
            chunk[2..6].copy_from_slice(&channel.gain_q16().to_le_bytes());
            chunk[6] = u8::from(channel.inverted());
        }
        let crc = crc32(&bytes[..118]);
        bytes[118..122].copy_from_slice(&crc.to_le_bytes());
        bytes
    }

    #[test]
    fn a_version_1_record_is_its_calibration_with_the_default_settings() {
        let mut calibration = Calibration::NOMINAL;
        calibration.channels[7] = ChannelCalibration::new(1234, 4_000_000, false).unwrap();
        let old = version_1(&calibration);
        assert_eq!(
            CalibrationRecord::parse(&old),
            Ok(CalibrationRecord::calibration_only(calibration))
        );
        let mut corrupted = old;
        corrupted[50] ^= 1;
        assert!(CalibrationRecord::parse(&corrupted).is_err());
    }

    /// Version 2, as the firmware before the sub-count offset wrote it:
    /// version 3's layout, each offset in whole counts.
    #[test]
    fn a_version_2_record_reads_its_offsets_in_whole_counts() {
        let mut calibration = Calibration::NOMINAL;
        calibration.channels[7] = ChannelCalibration::new(1234, 4_000_000, false).unwrap();
        let mut settings = Settings::defaults();
        settings.set(0x11, 40).unwrap();
        let record = CalibrationRecord {
            calibration,
            settings,
        };
        let mut old = record.emit();
        old[4..6].copy_from_slice(&2u16.to_le_bytes());
        for (chunk, channel) in old[6..CALIBRATION_END]
            .chunks_exact_mut(7)
            .zip(&calibration.channels)
        {
            chunk[..2].copy_from_slice(&channel.offset_counts().to_le_bytes());
        }
        let crc_at = CALIBRATION_END + 1 + 5 * settings::COUNT;
        let crc = crc32(&old[..crc_at]);
        old[crc_at..crc_at + 4].copy_from_slice(&crc.to_le_bytes());
        assert_eq!(CalibrationRecord::parse(&old), Ok(record));
        assert_eq!(record.emit()[4..6], 3u16.to_le_bytes());
    }

    /// A joint's range moved wholly above its old one: the lowest angle
    /// (written first) is above the old highest until the highest is read.
    #[test]
    fn a_record_is_checked_as_a_whole_not_entry_by_entry() {
        let mut settings = Settings::defaults();
        settings.set(0x41, 170_000).unwrap();
        settings.set(0x31, 140_000).unwrap();
        let record = CalibrationRecord {
            calibration: Calibration::NOMINAL,
            settings,
        };
        assert_eq!(CalibrationRecord::parse(&record.emit()), Ok(record));
    }

    #[test]
    fn a_newer_firmware_s_setting_is_skipped_and_a_bad_value_refused() {
        let record = CalibrationRecord::calibration_only(Calibration::NOMINAL);
        let reseal = |entries: &[[u8; 5]]| {
            let mut bytes = record.emit();
            bytes[CALIBRATION_END] = entries.len() as u8;
            let mut at = CALIBRATION_END + 1;
            for entry in entries {
                bytes[at..at + 5].copy_from_slice(entry);
                at += 5;
            }
            let crc = crc32(&bytes[..at]);
            bytes[at..at + 4].copy_from_slice(&crc.to_le_bytes());
            bytes
        };
        let unknown = reseal(&[[0x7E, 1, 0, 0, 0], [0x11, 50, 0, 0, 0]]);
        let parsed = CalibrationRecord::parse(&unknown).unwrap();
        assert_eq!(parsed.settings.get(0x11), Some(50));
        let bad = reseal(&[[0x11, 0, 0, 0, 0]]);
        assert_eq!(
            CalibrationRecord::parse(&bad),
            Err(RecordError::InvalidSetting { key: 0x11 })
        );
        // Channel 1's floor at 140 degrees, above its default ceiling of 135.
        let [a, b, c, d] = 140_000i32.to_le_bytes();
        let crossed = reseal(&[[0x31, a, b, c, d]]);
        assert_eq!(
            CalibrationRecord::parse(&crossed),
            Err(RecordError::InvalidSetting { key: 0xFF })
        );
    }
}
