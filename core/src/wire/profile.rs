//! `ProfileCommand`: a radius profile for one finger, `0x0A1`.

use super::{E2ePayload, Error, FINGERS, Field, MessageKind};
use crate::joint_model::ProfileShape;

/// Units of the duration field.
pub const PROFILE_DURATION_UNIT_MS: u64 = 20;

/// Starts a radius profile `R(t)` on one finger (seed 000, Fig. 8).
///
/// Layout: byte 1 high nibble = finger (0 thumb .. 3 ring); byte 2 shape
/// (0 linear, 1 minimum jerk, 2 hyperbolic); bytes 3-4 start radius and
/// bytes 5-6 end radius, u16 LE in 0.1 mm (1..=65535); byte 7 duration in
/// units of 20 ms (0 = a step).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProfileCommand {
    /// The finger.
    pub finger: u8,
    /// The shape.
    pub shape: ProfileShape,
    /// Start radius, 0.1 mm.
    pub r_start_decimm: u16,
    /// End radius, 0.1 mm.
    pub r_end_decimm: u16,
    /// Duration, units of 20 ms.
    pub duration_20ms: u8,
}

impl ProfileCommand {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = MessageKind::ProfileCommand.can_id();
        let finger = payload.flags();
        if usize::from(finger) >= FINGERS {
            return Err(Error::OutOfRange {
                id,
                field: Field::Finger,
                raw: i32::from(finger),
            });
        }
        let [shape, s0, s1, e0, e1, duration_20ms] = payload.signals();
        let shape = ProfileShape::from_code(shape).ok_or(Error::OutOfRange {
            id,
            field: Field::ProfileShape,
            raw: i32::from(shape),
        })?;
        let radius = |lo, hi| {
            let raw = u16::from_le_bytes([lo, hi]);
            if raw == 0 {
                Err(Error::OutOfRange {
                    id,
                    field: Field::Radius,
                    raw: 0,
                })
            } else {
                Ok(raw)
            }
        };
        Ok(ProfileCommand {
            finger,
            shape,
            r_start_decimm: radius(s0, s1)?,
            r_end_decimm: radius(e0, e1)?,
            duration_20ms,
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [s0, s1] = self.r_start_decimm.to_le_bytes();
        let [e0, e1] = self.r_end_decimm.to_le_bytes();
        E2ePayload::with_signals(
            self.finger & 0x0F,
            [self.shape.code(), s0, s1, e0, e1, self.duration_20ms],
        )
    }
}
