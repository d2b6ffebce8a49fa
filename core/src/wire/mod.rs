//! The handctl CAN protocol: message catalogue, checked byte views and
//! `parse`/`emit` representations, in the style of smoltcp's `wire` module.
//!
//! Every message is a classic CAN data frame with an 11-bit identifier and
//! exactly 8 data bytes, E2E-protected as [`crate::e2e`] describes. The
//! normative description, with bit layouts, is `docs/protocol.md`; the
//! machine-readable one is `can/handctl.dbc`.
//!
//! Decoding goes in two layers:
//!
//! * [`Message::parse`] is stateless: identifier, length, CRC, reserved bits
//!   and value ranges. It never panics, whatever the frame.
//! * [`Decoder::decode`] adds the alive-counter supervision of each stream
//!   (repetitions and jumps), which needs memory of the previous frame.
//!
//! [`Encoder`] is the sending side: it keeps one alive counter per message.

mod calibration;
mod catalog;
mod cost;
mod decoder;
mod error;
mod fault;
mod grasp;
mod joint;
mod message;
mod mode;
mod payload;
mod plan;
mod pot;
mod profile;
mod status;

pub use calibration::{CalibrationAction, CalibrationCommand, CalibrationResult};
pub use catalog::{DATA_ID_HIGH_BYTE, Direction, MessageKind};
pub use cost::{CostAction, CostRequest, Footprint, StageCostReport, StageTotalReport};
pub use decoder::{Decoded, Decoder, Encoder};
pub use error::{Error, ErrorKind, Field};
pub use fault::{Fault, FaultCode, FaultFlags};
pub(crate) use grasp::to_i16_units;
pub use grasp::{
    GraspAction, GraspBox, GraspClassReport, GraspCommand, GraspHeights, GraspOutcome, GraspResult,
    GraspShape, ObjectOrientation, ObjectPosition, POSE_HELD, SolvedJoints, UnknownSet,
};
pub use joint::{JOINT_ANGLE_LIMIT_DECIDEGREES, JointCommand};
pub use message::Message;
pub use mode::{Mode, ModeCommand};
pub use payload::E2ePayload;
pub use plan::{PLAN_INCLINATION_LIMIT, PlanOutcome, PlanRequest, PlanResult};
pub use pot::{COUNTS_MAX, PotSamples};
pub use profile::{PROFILE_DURATION_UNIT_MS, ProfileCommand};
pub use status::Status;

/// Number of potentiometer channels of the exoskeleton.
pub const CHANNELS: usize = 16;
/// Number of fingers (a thumb and three fingers).
pub const FINGERS: usize = 4;
/// Joints per finger.
pub const JOINTS_PER_FINGER: usize = 4;
/// Potentiometer channels carried by one [`PotSamples`] frame.
pub const CHANNELS_PER_POT_FRAME: usize = 4;
/// Number of [`PotSamples`] frames that make one complete sample.
pub const POT_FRAMES: usize = CHANNELS / CHANNELS_PER_POT_FRAME;

/// Packs four 12-bit values little-endian into 6 bytes (value 0 in bits
/// 0-11). Bits above 12 are dropped.
pub(crate) fn pack_12bit(values: [u16; 4]) -> [u8; 6] {
    let word = values.iter().enumerate().fold(0u64, |acc, (i, &v)| {
        acc | (u64::from(v & 0x0FFF) << (12 * i))
    });
    let bytes = word.to_le_bytes();
    [bytes[0], bytes[1], bytes[2], bytes[3], bytes[4], bytes[5]]
}

/// Inverse of [`pack_12bit`].
pub(crate) fn unpack_12bit(bytes: [u8; 6]) -> [u16; 4] {
    let [b0, b1, b2, b3, b4, b5] = bytes;
    let word = u64::from_le_bytes([b0, b1, b2, b3, b4, b5, 0, 0]);
    core::array::from_fn(|i| ((word >> (12 * i)) & 0x0FFF) as u16)
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #[test]
        fn twelve_bit_packing_round_trips(values in proptest::array::uniform4(0u16..4096)) {
            proptest::prop_assert_eq!(unpack_12bit(pack_12bit(values)), values);
        }
    }
}
