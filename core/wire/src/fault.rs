//! Fault flags, fault codes and the EMCY-like `Fault` message, `0x081`.

use super::{E2ePayload, Error, Field};

/// A set of fault conditions, as carried by [`super::Status`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FaultFlags(u16);

impl FaultFlags {
    /// No fault.
    pub const NONE: FaultFlags = FaultFlags(0);
    /// Potentiometer frames stopped: the controller holds the last measured
    /// posture. A condition: set while it lasts.
    pub const INPUT_STALE: FaultFlags = FaultFlags(1 << 0);
    /// A frame failed its CRC since the previous heartbeat.
    pub const CRC: FaultFlags = FaultFlags(1 << 1);
    /// An alive counter repeated or jumped since the previous heartbeat.
    pub const SEQUENCE: FaultFlags = FaultFlags(1 << 2);
    /// A frame had a wrong length, reserved bits or an out-of-range value.
    pub const FORMAT: FaultFlags = FaultFlags(1 << 3);
    /// The outbox was full and frames were dropped.
    pub const TX_OVERFLOW: FaultFlags = FaultFlags(1 << 4);
    /// A command was refused (e.g. a profile outside the valid R interval).
    pub const COMMAND_REJECTED: FaultFlags = FaultFlags(1 << 5);
    /// A potentiometer channel is implausible (condition: set while it
    /// lasts); its joint is held at its last good angle.
    pub const CHANNEL: FaultFlags = FaultFlags(1 << 6);
    /// A calibration step failed since the previous heartbeat.
    pub const CALIBRATION: FaultFlags = FaultFlags(1 << 7);
    /// The grasp tracker holds its last good pose (condition: set while it
    /// lasts).
    pub const TRACKING_HELD: FaultFlags = FaultFlags(1 << 8);
    /// The potentiometer stream's E2E supervision is not valid (too many
    /// corrupted frames in its window): its samples are not used
    /// (condition: set while it lasts).
    pub const INPUT_INVALID: FaultFlags = FaultFlags(1 << 9);
    /// The transport went bus-off since the previous heartbeat (and has
    /// recovered, or this would not be sent).
    pub const BUS_OFF: FaultFlags = FaultFlags(1 << 10);
    /// The controller started without a valid calibration record in its
    /// store and runs on the nominal calibration (condition: set from boot
    /// until a calibration is applied).
    pub const UNCALIBRATED: FaultFlags = FaultFlags(1 << 11);
    /// The controller started after a reset by its watchdog (set in the
    /// heartbeats of its first second).
    pub const WATCHDOG_RESET: FaultFlags = FaultFlags(1 << 12);
    /// Every defined flag.
    pub const ALL: FaultFlags = FaultFlags(0x1FFF);

    /// `None` when an undefined bit is set.
    pub const fn from_bits(bits: u16) -> Option<Self> {
        if bits & !Self::ALL.0 == 0 {
            Some(FaultFlags(bits))
        } else {
            None
        }
    }

    /// The bits.
    pub const fn bits(self) -> u16 {
        self.0
    }

    /// True when no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// True when every flag of `other` is set.
    pub const fn contains(self, other: FaultFlags) -> bool {
        self.0 & other.0 == other.0
    }

    /// Both sets.
    #[must_use]
    pub const fn union(self, other: FaultFlags) -> FaultFlags {
        FaultFlags(self.0 | other.0)
    }

    /// `self` without `other`.
    #[must_use]
    pub const fn difference(self, other: FaultFlags) -> FaultFlags {
        FaultFlags(self.0 & !other.0)
    }
}

/// What a [`Fault`] frame reports, with codes in the manner of CANopen EMCY.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u16)]
pub enum FaultCode {
    /// Every condition fault has cleared.
    ErrorReset = 0x0000,
    /// Frames were dropped because the outbox was full (CAN overrun).
    TxOverflow = 0x8110,
    /// Potentiometer input timed out (life-guard error).
    InputTimeout = 0x8130,
    /// A frame of the wrong length.
    LengthError = 0x8210,
    /// A frame failed its E2E CRC.
    CrcError = 0x8241,
    /// An alive counter repeated or jumped.
    SequenceError = 0x8242,
    /// A signal out of range.
    ValueOutOfRange = 0x8243,
    /// Reserved bits set.
    ReservedBits = 0x8244,
    /// A valid frame asked for something the controller cannot do.
    CommandRejected = 0x8250,
    /// A potentiometer wiper reads at a rail: open or shorted (detail: channel).
    SensorOpenOrShorted = 0x5010,
    /// A calibrated angle outside its joint's range (detail: channel).
    SensorOutOfRange = 0x5020,
    /// A channel stuck on one code (detail: channel).
    SensorStuck = 0x5030,
    /// A two-pose calibration failed (detail: channel, 0xFF: no zero pose).
    CalibrationFailed = 0x6300,
    /// A grasp-tracking step did not converge (or its input was faulty):
    /// the last good pose is repeated, flagged held, until a step succeeds.
    TrackingHeld = 0x6310,
    /// The potentiometer stream's E2E supervision left `Valid`: its samples
    /// are dropped until it is valid again (once per episode).
    InputInvalid = 0x8240,
    /// The transport recovered from bus-off (CANopen's 0x8140): what was
    /// queued before it was dropped, stale (once per episode).
    BusOff = 0x8140,
}

impl FaultCode {
    /// Every code.
    pub const ALL: [FaultCode; 16] = [
        FaultCode::ErrorReset,
        FaultCode::TxOverflow,
        FaultCode::InputTimeout,
        FaultCode::LengthError,
        FaultCode::CrcError,
        FaultCode::SequenceError,
        FaultCode::ValueOutOfRange,
        FaultCode::ReservedBits,
        FaultCode::CommandRejected,
        FaultCode::SensorOpenOrShorted,
        FaultCode::SensorOutOfRange,
        FaultCode::SensorStuck,
        FaultCode::CalibrationFailed,
        FaultCode::TrackingHeld,
        FaultCode::InputInvalid,
        FaultCode::BusOff,
    ];

    /// Position in [`FaultCode::ALL`].
    pub const fn index(self) -> usize {
        match self {
            FaultCode::ErrorReset => 0,
            FaultCode::TxOverflow => 1,
            FaultCode::InputTimeout => 2,
            FaultCode::LengthError => 3,
            FaultCode::CrcError => 4,
            FaultCode::SequenceError => 5,
            FaultCode::ValueOutOfRange => 6,
            FaultCode::ReservedBits => 7,
            FaultCode::CommandRejected => 8,
            FaultCode::SensorOpenOrShorted => 9,
            FaultCode::SensorOutOfRange => 10,
            FaultCode::SensorStuck => 11,
            FaultCode::CalibrationFailed => 12,
            FaultCode::TrackingHeld => 13,
            FaultCode::InputInvalid => 14,
            FaultCode::BusOff => 15,
        }
    }

    /// The code with value `code`, if defined.
    pub fn from_code(code: u16) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.code() == code)
    }

    /// The 16-bit code.
    pub const fn code(self) -> u16 {
        self as u16
    }

    /// A lower-case name for logs and files.
    pub const fn name(self) -> &'static str {
        match self {
            FaultCode::ErrorReset => "error-reset",
            FaultCode::TxOverflow => "tx-overflow",
            FaultCode::InputTimeout => "input-timeout",
            FaultCode::LengthError => "length-error",
            FaultCode::CrcError => "crc-error",
            FaultCode::SequenceError => "sequence-error",
            FaultCode::ValueOutOfRange => "value-out-of-range",
            FaultCode::ReservedBits => "reserved-bits",
            FaultCode::CommandRejected => "command-rejected",
            FaultCode::SensorOpenOrShorted => "sensor-open-or-shorted",
            FaultCode::SensorOutOfRange => "sensor-out-of-range",
            FaultCode::SensorStuck => "sensor-stuck",
            FaultCode::CalibrationFailed => "calibration-failed",
            FaultCode::TrackingHeld => "tracking-held",
            FaultCode::InputInvalid => "input-invalid",
            FaultCode::BusOff => "bus-off",
        }
    }

    /// The status flag this fault raises.
    pub const fn flag(self) -> FaultFlags {
        match self {
            FaultCode::ErrorReset => FaultFlags::NONE,
            FaultCode::TxOverflow => FaultFlags::TX_OVERFLOW,
            FaultCode::CommandRejected => FaultFlags::COMMAND_REJECTED,
            FaultCode::SensorOpenOrShorted
            | FaultCode::SensorOutOfRange
            | FaultCode::SensorStuck => FaultFlags::CHANNEL,
            FaultCode::CalibrationFailed => FaultFlags::CALIBRATION,
            FaultCode::TrackingHeld => FaultFlags::TRACKING_HELD,
            FaultCode::InputInvalid => FaultFlags::INPUT_INVALID,
            FaultCode::BusOff => FaultFlags::BUS_OFF,
            FaultCode::InputTimeout => FaultFlags::INPUT_STALE,
            FaultCode::CrcError => FaultFlags::CRC,
            FaultCode::SequenceError => FaultFlags::SEQUENCE,
            FaultCode::LengthError | FaultCode::ValueOutOfRange | FaultCode::ReservedBits => {
                FaultFlags::FORMAT
            }
        }
    }
}

/// An EMCY-like fault report.
///
/// Layout: bytes 2-3 fault code (u16 LE); byte 4 the low byte of the fault
/// flags after this fault (the "error register"); byte 5 a detail byte
/// (e.g. the potentiometer group); bytes 6-7 the identifier of the frame
/// that caused it (u16 LE, 0 when none).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fault {
    /// What happened.
    pub code: FaultCode,
    /// Low byte of the fault flags after this fault.
    pub register: u8,
    /// Code-specific detail.
    pub detail: u8,
    /// Identifier of the offending frame, 0 when none.
    pub source_id: u16,
}

impl Fault {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        payload.check_flags(0)?;
        let [c0, c1, register, detail, s0, s1] = payload.signals();
        let raw = u16::from_le_bytes([c0, c1]);
        let code = FaultCode::from_code(raw).ok_or(Error::OutOfRange {
            id: payload.id(),
            field: Field::FaultCode,
            raw: i32::from(raw),
        })?;
        Ok(Fault {
            code,
            register,
            detail,
            source_id: u16::from_le_bytes([s0, s1]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [c0, c1] = self.code.code().to_le_bytes();
        let [s0, s1] = self.source_id.to_le_bytes();
        E2ePayload::with_signals(0, [c0, c1, self.register, self.detail, s0, s1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_indexed_and_named_consistently() {
        for (i, code) in FaultCode::ALL.iter().enumerate() {
            assert_eq!(code.index(), i);
            assert_eq!(FaultCode::from_code(code.code()), Some(*code));
        }
        assert_eq!(FaultCode::from_code(0x1234), None);
        assert_eq!(FaultFlags::from_bits(0x2000), None);
        assert_eq!(FaultFlags::from_bits(0x800), Some(FaultFlags::UNCALIBRATED));
        assert_eq!(
            FaultFlags::from_bits(0x1000),
            Some(FaultFlags::WATCHDOG_RESET)
        );
        assert_eq!(
            FaultFlags::from_bits(0x200),
            Some(FaultFlags::INPUT_INVALID)
        );
    }
}
