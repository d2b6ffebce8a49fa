//! # handctl-wire
//!
//! The handctl CAN protocol, and nothing else: the frame, time, end-to-end
//! protection, the message catalogue as checked byte views, and SLCAN. It is
//! what a host tool, a bootloader or another node needs to speak to a hand
//! controller, without the models (no nalgebra, no floating-point kernels:
//! `cargo tree -p handctl-wire` lists `embedded-can` alone).
//!
//! ## Promises
//!
//! * `#![no_std]`, no `alloc`, no heap, `forbid(unsafe_code)`, and no panic
//!   on any input: decoding returns a typed [`Error`] that names the
//!   identifier and the field.
//! * Time is passed in ([`Instant`]); nothing here reads a clock.
//!
//! ## The protocol
//!
//! Every message is a classic CAN data frame with an 11-bit identifier and
//! exactly 8 data bytes, E2E-protected as [`e2e`] describes. The identifier
//! names the message and the node ([`NodeId`], 1 to 7) it is from or for,
//! by one rule that keeps clear of every CANopen node's objects ([`node`]). The normative
//! description, with bit layouts, is `docs/protocol.md`; the
//! machine-readable one is `can/handctl.dbc`. The catalogue
//! ([`MessageKind`]) is one table from which identifiers, data IDs,
//! directions and the controller's acceptance filters derive.
//!
//! Decoding goes in two layers:
//!
//! * [`Message::parse`] is stateless: identifier, length, CRC, reserved bits
//!   and value ranges. It never panics, whatever the frame.
//! * [`Decoder::decode`] adds the alive-counter supervision of each stream
//!   (repetitions and jumps), which needs memory of the previous frame.
//!
//! [`Encoder`] is the sending side: it keeps one alive counter per message.
//!
//! ## Map
//!
//! * [`frame`]: a classic CAN 2.0 frame implementing [`embedded_can::Frame`].
//! * [`node`]: the node ID and the identifier rule.
//! * [`time`]: [`Instant`] and [`Duration`] in microseconds.
//! * [`e2e`]: CRC-8H2F with a data ID, the 4-bit alive counter and the E2E
//!   state machine over a window of checks.
//! * [`posture`]: the 16 joint angles of the 4-finger, 4-DOF exoskeleton in
//!   fixed point, as the joint commands carry them.
//! * [`slcan`]: the Lawicel ASCII serial-line CAN protocol, both sides.
//! * The messages themselves, at the crate root.
//!
//! ## Costs
//!
//! Decoding a frame is a bounds-checked copy of at most 8 bytes plus a
//! table-driven CRC over 9 bytes; the catalogue's lookups are `match`es.
#![no_std]
#![forbid(unsafe_code)]

pub mod e2e;
pub mod frame;
pub mod node;
pub mod posture;
pub mod slcan;
pub mod time;

pub use frame::CanFrame;
pub use node::NodeId;
pub use time::{Duration, Instant};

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
mod setting;
mod stage;
mod status;

pub use calibration::{CalibrationAction, CalibrationCommand, CalibrationResult};
pub use catalog::{DATA_ID_HIGH_BYTE, Direction, Message, MessageKind};
pub use cost::{CostAction, CostRequest, Footprint, StageCostReport, StageTotalReport};
pub use decoder::{Decoded, Decoder, Encoder};
pub use error::{Error, ErrorKind, Field};
pub use fault::{Fault, FaultCode, FaultFlags};
pub use grasp::{
    FILLED_AGE_MAX, GraspAction, GraspBox, GraspClassReport, GraspCommand, GraspHeights,
    GraspOutcome, GraspResult, GraspShape, ObjectOrientation, ObjectPosition, POSE_HELD,
    POSE_LAG_MAX, SolvedJoints, UnknownSet, to_i16_units,
};
pub use joint::{JOINT_ANGLE_LIMIT_DECIDEGREES, JointCommand};
pub use mode::{Mode, ModeCommand};
pub use payload::E2ePayload;
pub use plan::{PLAN_INCLINATION_LIMIT, PlanOutcome, PlanRequest, PlanResult};
pub use pot::{COUNTS_MAX, PotSamples};
pub use profile::{PROFILE_DURATION_UNIT_MS, ProfileCommand, ProfileShape};
pub use setting::{SettingEffect, SettingOp, SettingRequest, SettingResponse, SettingStatus};
pub use stage::{STAGES, Stage};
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
