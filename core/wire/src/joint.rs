//! `JointCommand`: the four joint angles of one finger, `0x200 + finger`.

use super::{
    E2ePayload, Error, FINGERS, Field, JOINTS_PER_FINGER, MessageKind, pack_12bit, unpack_12bit,
};
use crate::posture::JointAngle;

/// Largest magnitude of a joint angle on the wire: 180.0 degrees.
pub const JOINT_ANGLE_LIMIT_DECIDEGREES: i16 = 1800;

const HELD_FLAG: u8 = 0x1;
const LIMITED_FLAG: u8 = 0x2;

/// Joint angles of one finger in the unit of the wire, 0.1 degree.
///
/// Layout: byte 1 bit 4 = `held` (the controller holds the last measured
/// posture because its input is stale), bit 5 = `limited` (on the way back
/// from a hold: the posture is on its velocity-, acceleration- and
/// jerk-limited way to the measured one), bits 6-7 reserved; bytes 2..8 hold
/// four signed 12-bit angles in 0.1 degree, little-endian, joint 0 (nearest
/// the palm) in bits 0-11. Valid range -180.0 to +180.0 degrees.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointCommand {
    finger: u8,
    held: bool,
    limited: bool,
    decidegrees: [i16; JOINTS_PER_FINGER],
}

impl JointCommand {
    /// `None` when `finger >= 4` or an angle's magnitude exceeds 1800.
    pub fn new(finger: u8, held: bool, decidegrees: [i16; JOINTS_PER_FINGER]) -> Option<Self> {
        (usize::from(finger) < FINGERS
            && decidegrees
                .iter()
                .all(|a| a.unsigned_abs() <= JOINT_ANGLE_LIMIT_DECIDEGREES.unsigned_abs()))
        .then_some(JointCommand {
            finger,
            held,
            limited: false,
            decidegrees,
        })
    }

    /// The same command flagged `limited` (or not).
    #[must_use]
    pub const fn with_limited(self, limited: bool) -> Self {
        JointCommand { limited, ..self }
    }

    /// True on the way back from a hold: the angles are on their limited
    /// way to the measured ones, not yet them.
    pub const fn limited(&self) -> bool {
        self.limited
    }

    /// A command from calibrated angles, rounded to 0.1 degree and saturated
    /// to +-180 degrees. `None` when `finger >= 4`.
    pub fn from_angles(
        finger: u8,
        held: bool,
        angles: [JointAngle; JOINTS_PER_FINGER],
    ) -> Option<Self> {
        Self::new(finger, held, angles.map(JointAngle::to_wire_decidegrees))
    }

    /// The finger: 0 thumb, 1 index, 2 middle, 3 ring.
    pub const fn finger(&self) -> u8 {
        self.finger
    }

    /// True when the controller is holding the last measured posture.
    pub const fn held(&self) -> bool {
        self.held
    }

    /// The four angles in 0.1 degree.
    pub const fn decidegrees(&self) -> [i16; JOINTS_PER_FINGER] {
        self.decidegrees
    }

    /// The message kind.
    pub const fn kind(&self) -> MessageKind {
        MessageKind::JointCommand(self.finger)
    }

    pub(super) fn parse(payload: &E2ePayload, finger: u8) -> Result<Self, Error> {
        payload.check_flags(HELD_FLAG | LIMITED_FLAG)?;
        let raw = unpack_12bit(payload.signals());
        let mut decidegrees = [0i16; JOINTS_PER_FINGER];
        for ((joint, out), value) in (0u8..).zip(decidegrees.iter_mut()).zip(raw) {
            // Sign-extend the 12-bit two's-complement value.
            let angle = ((value << 4) as i16) >> 4;
            if angle.unsigned_abs() > JOINT_ANGLE_LIMIT_DECIDEGREES.unsigned_abs() {
                return Err(Error::OutOfRange {
                    id: payload.id(),
                    field: Field::JointAngle { joint },
                    raw: i32::from(angle),
                });
            }
            *out = angle;
        }
        Ok(JointCommand {
            finger,
            held: payload.flags() & HELD_FLAG != 0,
            limited: payload.flags() & LIMITED_FLAG != 0,
            decidegrees,
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let flags =
            if self.held { HELD_FLAG } else { 0 } | if self.limited { LIMITED_FLAG } else { 0 };
        E2ePayload::with_signals(flags, pack_12bit(self.decidegrees.map(|a| a as u16)))
    }
}
