//! Decoding errors: one variant per way a frame can be wrong.

use core::fmt;

/// Which signal of a message was out of range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// Joint angle `joint` (0..4) of a joint command.
    JointAngle {
        /// Joint index within the finger.
        joint: u8,
    },
    /// Controller mode.
    Mode,
    /// Fault code.
    FaultCode,
    /// Finger index of a profile command.
    Finger,
    /// Profile shape code.
    ProfileShape,
    /// A radius of a profile command (0.1 mm).
    Radius,
    /// The action of a calibration command.
    CalibrationAction,
    /// A sample count of zero.
    Samples,
    /// A channel number above 15.
    Channel,
    /// A length that must be positive (0.01 mm).
    Length,
    /// The action of a grasp command, or the outcome of its result.
    GraspAction,
    /// The shape of a grasp command.
    Shape,
    /// The unknown-joint set of a grasp command.
    UnknownJoints,
    /// A duration of zero.
    Duration,
    /// An inclination beyond 80 degrees.
    Inclination,
    /// A stage code without a stage.
    Stage,
    /// The action of a cost request.
    CostAction,
    /// The operation of a setting request or response.
    SettingOp,
    /// The status of a setting response.
    SettingStatus,
    /// The effect of a setting response.
    SettingEffect,
}

/// Why a frame was not accepted. Every variant names the identifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// A 29-bit identifier: the protocol uses 11-bit identifiers only.
    ExtendedId {
        /// The identifier.
        raw: u32,
    },
    /// A remote (RTR) frame: the protocol uses data frames only.
    RemoteFrame {
        /// The identifier.
        id: u16,
    },
    /// An identifier that is not in the catalogue.
    UnknownId {
        /// The identifier.
        id: u16,
    },
    /// A handctl identifier of another node: not addressed to this one.
    OtherNode {
        /// The identifier.
        id: u16,
        /// The node it is from or for.
        node: u8,
    },
    /// A data length other than the message's.
    WrongLength {
        /// The identifier.
        id: u16,
        /// Bytes the message has.
        expected: u8,
        /// Bytes the frame had.
        found: u8,
    },
    /// The E2E CRC does not match the payload and the message's data ID.
    BadCrc {
        /// The identifier.
        id: u16,
        /// CRC computed by the receiver.
        expected: u8,
        /// CRC carried by the frame.
        found: u8,
    },
    /// Bits the protocol reserves (must be zero) were set.
    ReservedBits {
        /// The identifier.
        id: u16,
        /// Index of the first byte with a reserved bit set.
        byte: u8,
    },
    /// A signal outside its valid range.
    OutOfRange {
        /// The identifier.
        id: u16,
        /// The signal.
        field: Field,
        /// Its raw value.
        raw: i32,
    },
    /// The alive counter did not advance: a duplicate frame.
    CounterRepeated {
        /// The identifier.
        id: u16,
        /// The repeated counter.
        counter: u8,
    },
    /// The alive counter advanced by more than the stream tolerates.
    CounterJump {
        /// The identifier.
        id: u16,
        /// Counter steps from the previous accepted frame.
        delta: u8,
    },
}

/// The broad class of an [`Error`], as embedded-hal's `ErrorKind` does for
/// drivers: what a supervisor needs to count and report.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// Extended ID, remote frame, unknown ID, another node's: not a frame
    /// for this node.
    NotOurs,
    /// Wrong length, reserved bits, out-of-range value.
    Format,
    /// CRC mismatch.
    Crc,
    /// Counter repeated or jumped.
    Sequence,
}

impl Error {
    /// The class of this error.
    pub const fn kind(&self) -> ErrorKind {
        match self {
            Error::ExtendedId { .. }
            | Error::RemoteFrame { .. }
            | Error::UnknownId { .. }
            | Error::OtherNode { .. } => ErrorKind::NotOurs,
            Error::WrongLength { .. } | Error::ReservedBits { .. } | Error::OutOfRange { .. } => {
                ErrorKind::Format
            }
            Error::BadCrc { .. } => ErrorKind::Crc,
            Error::CounterRepeated { .. } | Error::CounterJump { .. } => ErrorKind::Sequence,
        }
    }

    /// The identifier of the offending frame (extended IDs truncated to 16 bits).
    pub const fn id(&self) -> u16 {
        match *self {
            Error::ExtendedId { raw } => raw as u16,
            Error::RemoteFrame { id }
            | Error::UnknownId { id }
            | Error::OtherNode { id, .. }
            | Error::WrongLength { id, .. }
            | Error::BadCrc { id, .. }
            | Error::ReservedBits { id, .. }
            | Error::OutOfRange { id, .. }
            | Error::CounterRepeated { id, .. }
            | Error::CounterJump { id, .. } => id,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::ExtendedId { raw } => write!(f, "extended identifier {raw:#010x} is not used"),
            Error::RemoteFrame { id } => write!(f, "remote frame on {id:#05x}"),
            Error::UnknownId { id } => write!(f, "unknown identifier {id:#05x}"),
            Error::OtherNode { id, node } => write!(f, "{id:#05x} is node {node}'s"),
            Error::WrongLength {
                id,
                expected,
                found,
            } => {
                write!(f, "{id:#05x}: {found} data bytes, expected {expected}")
            }
            Error::BadCrc {
                id,
                expected,
                found,
            } => {
                write!(f, "{id:#05x}: CRC {found:#04x}, expected {expected:#04x}")
            }
            Error::ReservedBits { id, byte } => {
                write!(f, "{id:#05x}: reserved bits set in byte {byte}")
            }
            Error::OutOfRange { id, field, raw } => {
                write!(f, "{id:#05x}: {field:?} = {raw} is out of range")
            }
            Error::CounterRepeated { id, counter } => {
                write!(f, "{id:#05x}: alive counter {counter} repeated")
            }
            Error::CounterJump { id, delta } => {
                write!(f, "{id:#05x}: alive counter jumped by {delta}")
            }
        }
    }
}

impl core::error::Error for Error {}
