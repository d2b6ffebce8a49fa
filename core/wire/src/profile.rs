//! `ProfileCommand`: a radius profile for one finger, `0x0A1`.

use super::{E2ePayload, Error, FINGERS, Field};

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
        let id = payload.id();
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

/// How `R` goes from its start to its end value; `tau = t / duration` in
/// `[0, 1]` and `s(tau)` (`handctl_models::joint_model::ShapeProgress`) the fraction of the way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileShape {
    /// `s = tau`.
    Linear,
    /// `s = 10 tau^3 - 15 tau^4 + 6 tau^5`: zero velocity and acceleration
    /// at both ends (Flash and Hogan).
    MinimumJerk,
    /// `s = (1 + k) tau / (1 + k tau)` with `k = 4`: a hyperbola, fast first
    /// and slowing down as the fingers close, the shape of Fig. 8(a).
    Hyperbolic,
}

impl ProfileShape {
    /// Wire code.
    pub const fn code(self) -> u8 {
        match self {
            ProfileShape::Linear => 0,
            ProfileShape::MinimumJerk => 1,
            ProfileShape::Hyperbolic => 2,
        }
    }

    /// The shape with wire code `code`.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(ProfileShape::Linear),
            1 => Some(ProfileShape::MinimumJerk),
            2 => Some(ProfileShape::Hyperbolic),
            _ => None,
        }
    }

    /// Steepness `k` of [`ProfileShape::Hyperbolic`].
    pub const HYPERBOLA_K: f64 = 4.0;
}
