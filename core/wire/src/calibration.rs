//! `CalibrationCommand` (`0x0A2`) and `CalibrationResult` (`0x310`).

use super::{CHANNELS, E2ePayload, Error, Field};

/// What a calibration command asks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationAction {
    /// Average the next samples as the zero pose.
    CaptureZero = 0,
    /// Average the next samples as the jig's second pose, then compute and
    /// apply the calibration and report it.
    CaptureJig = 1,
    /// Write the calibration in use to the store.
    Save = 2,
    /// Go back to the nominal calibration (and report it).
    RestoreNominal = 3,
}

impl CalibrationAction {
    /// The action with wire code `code`.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(CalibrationAction::CaptureZero),
            1 => Some(CalibrationAction::CaptureJig),
            2 => Some(CalibrationAction::Save),
            3 => Some(CalibrationAction::RestoreNominal),
            _ => None,
        }
    }
}

/// A calibration step.
///
/// Layout: byte 1 high nibble = action (0 capture zero pose, 1 capture jig
/// pose and apply, 2 save, 3 restore nominal); byte 2 = samples to average
/// (1 to 255); bytes 3..8 reserved (zero).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CalibrationCommand {
    /// The action.
    pub action: CalibrationAction,
    /// Samples to average for a capture.
    pub samples: u8,
}

impl CalibrationCommand {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = payload.id();
        let action = CalibrationAction::from_code(payload.flags()).ok_or(Error::OutOfRange {
            id,
            field: Field::CalibrationAction,
            raw: i32::from(payload.flags()),
        })?;
        let [samples, rest @ ..] = payload.signals();
        if let Some(offset) = rest.iter().position(|&b| b != 0) {
            return Err(Error::ReservedBits {
                id,
                byte: 3 + offset as u8,
            });
        }
        if samples == 0 {
            return Err(Error::OutOfRange {
                id,
                field: Field::Samples,
                raw: 0,
            });
        }
        Ok(CalibrationCommand { action, samples })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        E2ePayload::with_signals(self.action as u8, [self.samples, 0, 0, 0, 0, 0])
    }
}

/// One channel of the calibration in use, reported after a calibration step.
///
/// Layout: byte 1 high nibble flags (bit 4 applied, bit 5 inverted, bit 6
/// gain above the 24-bit field, reported saturated); byte 2 channel (0-15);
/// bytes 3-4 offset (sixteenths of a count, u16 LE); bytes 5-7 gain (Q16.16
/// millidegrees per count, u24 LE).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CalibrationResult {
    /// The channel.
    pub channel: u8,
    /// The calibration took effect.
    pub applied: bool,
    /// The channel reads inverted.
    pub inverted: bool,
    /// The gain did not fit in 24 bits.
    pub saturated: bool,
    /// Offset, sixteenths of a count (0 to 4095 15/16 counts).
    pub offset_sixteenths: u16,
    /// Gain, Q16.16 millidegrees per count (at most 2^24 - 1).
    pub gain_q16: u32,
}

impl CalibrationResult {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = payload.id();
        payload.check_flags(0b0111)?;
        let [channel, o0, o1, g0, g1, g2] = payload.signals();
        if usize::from(channel) >= CHANNELS {
            return Err(Error::OutOfRange {
                id,
                field: Field::Channel,
                raw: i32::from(channel),
            });
        }
        let flags = payload.flags();
        Ok(CalibrationResult {
            channel,
            applied: flags & 1 != 0,
            inverted: flags & 2 != 0,
            saturated: flags & 4 != 0,
            offset_sixteenths: u16::from_le_bytes([o0, o1]),
            gain_q16: u32::from_le_bytes([g0, g1, g2, 0]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let flags =
            u8::from(self.applied) | u8::from(self.inverted) << 1 | u8::from(self.saturated) << 2;
        let [o0, o1] = self.offset_sixteenths.to_le_bytes();
        let [g0, g1, g2, _] = self.gain_q16.min(0x00FF_FFFF).to_le_bytes();
        E2ePayload::with_signals(flags, [self.channel, o0, o1, g0, g1, g2])
    }
}
