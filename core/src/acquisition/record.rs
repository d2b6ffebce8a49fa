//! The calibration record: what survives a restart.
//!
//! Layout (little-endian), [`RECORD_LEN`] = 122 bytes:
//!
//! | offset | bytes | content |
//! |---|---|---|
//! | 0 | 4 | magic `HCAL` |
//! | 4 | 2 | format version, 1 |
//! | 6 | 16 x 7 | per channel: offset (u16), gain Q16.16 (i32), flags (u8: bit 0 inverted) |
//! | 118 | 4 | CRC-32 (IEEE 802.3, reflected, init and xorout 0xFFFFFFFF) of bytes 0..118 |
//!
//! A flash page or an EEPROM holds it as is; [`CalibrationRecord::parse`]
//! refuses a record with another magic, an unknown version, a bad CRC or a
//! channel that [`ChannelCalibration::new`] refuses.

use crate::calibration::{Calibration, ChannelCalibration};
use crate::wire::CHANNELS;

/// Length of the byte image.
pub const RECORD_LEN: usize = 4 + 2 + CHANNELS * 7 + 4;
/// The format version written.
pub const RECORD_VERSION: u16 = 1;
const MAGIC: [u8; 4] = *b"HCAL";
const CRC_AT: usize = RECORD_LEN - 4;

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

/// A calibration with its version, ready to store.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CalibrationRecord {
    /// The calibration.
    pub calibration: Calibration,
}

impl CalibrationRecord {
    /// The byte image.
    pub fn emit(&self) -> [u8; RECORD_LEN] {
        let mut out = [0u8; RECORD_LEN];
        let (head, rest) = out.split_at_mut(6);
        head.copy_from_slice(&[
            MAGIC[0],
            MAGIC[1],
            MAGIC[2],
            MAGIC[3],
            RECORD_VERSION.to_le_bytes()[0],
            RECORD_VERSION.to_le_bytes()[1],
        ]);
        for (chunk, channel) in rest.chunks_exact_mut(7).zip(&self.calibration.channels) {
            let [o0, o1] = channel.offset_counts().to_le_bytes();
            let [g0, g1, g2, g3] = channel.gain_q16().to_le_bytes();
            chunk.copy_from_slice(&[o0, o1, g0, g1, g2, g3, u8::from(channel.inverted())]);
        }
        let crc = crc32(out.get(..CRC_AT).unwrap_or(&[]));
        if let Some(tail) = out.get_mut(CRC_AT..) {
            tail.copy_from_slice(&crc.to_le_bytes());
        }
        out
    }

    /// Checks and decodes a byte image.
    pub fn parse(bytes: &[u8; RECORD_LEN]) -> Result<Self, RecordError> {
        let [m0, m1, m2, m3, v0, v1, ..] = *bytes;
        if [m0, m1, m2, m3] != MAGIC {
            return Err(RecordError::BadMagic);
        }
        let version = u16::from_le_bytes([v0, v1]);
        if version != RECORD_VERSION {
            return Err(RecordError::UnsupportedVersion { version });
        }
        let computed = crc32(bytes.get(..CRC_AT).unwrap_or(&[]));
        let stored = bytes
            .get(CRC_AT..)
            .and_then(|t| <[u8; 4]>::try_from(t).ok())
            .map_or(0, u32::from_le_bytes);
        if computed != stored {
            return Err(RecordError::BadCrc { computed, stored });
        }
        let mut calibration = Calibration::NOMINAL;
        let body = bytes.get(6..CRC_AT).unwrap_or(&[]);
        for ((channel, slot), chunk) in (0u8..)
            .zip(calibration.channels.iter_mut())
            .zip(body.chunks_exact(7))
        {
            let [o0, o1, g0, g1, g2, g3, flags] =
                <[u8; 7]>::try_from(chunk).map_err(|_| RecordError::InvalidChannel { channel })?;
            if flags & !1 != 0 {
                return Err(RecordError::InvalidChannel { channel });
            }
            *slot = ChannelCalibration::new(
                u16::from_le_bytes([o0, o1]),
                i32::from_le_bytes([g0, g1, g2, g3]),
                flags & 1 != 0,
            )
            .map_err(|_| RecordError::InvalidChannel { channel })?;
        }
        Ok(CalibrationRecord { calibration })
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
        let record = CalibrationRecord { calibration };
        let bytes = record.emit();
        assert_eq!(CalibrationRecord::parse(&bytes), Ok(record));
        for i in 0..RECORD_LEN {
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
}
