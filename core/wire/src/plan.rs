//! The grasp planner's messages (seed 001): `PlanRequest` (`0x0A6`) and
//! `PlanResult` (`0x340`).

use super::{E2ePayload, Error, Field, pack_12bit, unpack_12bit};

/// Plans a power grasp of a cylinder and streams it (profile mode).
///
/// Layout: byte 1 bits 4-7 closing duration in 0.25 s (1-15); bytes 2-7 four
/// 12-bit fields, little endian, field 0 in bits 0-11: the object's radius
/// (unsigned, 0.1 mm, 1-4095), its axis's `x` and `z` in the CMC frame
/// (signed, 0.1 mm) and its inclination from `y` about the palm normal
/// (signed, 0.05 degree, within +-80 degrees).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanRequest {
    /// Closing duration, 0.25 s.
    pub duration_quarter_s: u8,
    /// Radius, 0.1 mm.
    pub radius_decimm: u16,
    /// `x_o`, 0.1 mm.
    pub x_decimm: i16,
    /// `z_o`, 0.1 mm.
    pub z_decimm: i16,
    /// `beta`, 0.05 degree.
    pub inclination_twentieth_deg: i16,
}

/// Largest inclination on the wire, 0.05 degree (80 degrees).
pub const PLAN_INCLINATION_LIMIT: i16 = 1600;

fn signed_12(v: u16) -> i16 {
    let v = v & 0x0FFF;
    if v & 0x0800 != 0 {
        (v as i16) - 0x1000
    } else {
        v as i16
    }
}

impl PlanRequest {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = payload.id();
        let duration_quarter_s = payload.flags();
        if duration_quarter_s == 0 {
            return Err(Error::OutOfRange {
                id,
                field: Field::Duration,
                raw: 0,
            });
        }
        let [radius, x, z, inclination] = unpack_12bit(payload.signals());
        if radius == 0 {
            return Err(Error::OutOfRange {
                id,
                field: Field::Length,
                raw: 0,
            });
        }
        let inclination = signed_12(inclination);
        if inclination.abs() > PLAN_INCLINATION_LIMIT {
            return Err(Error::OutOfRange {
                id,
                field: Field::Inclination,
                raw: i32::from(inclination),
            });
        }
        Ok(PlanRequest {
            duration_quarter_s,
            radius_decimm: radius,
            x_decimm: signed_12(x),
            z_decimm: signed_12(z),
            inclination_twentieth_deg: inclination,
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let bits = |v: i16| (v as u16) & 0x0FFF;
        E2ePayload::with_signals(
            self.duration_quarter_s & 0x0F,
            pack_12bit([
                self.radius_decimm,
                bits(self.x_decimm),
                bits(self.z_decimm),
                bits(self.inclination_twentieth_deg),
            ]),
        )
    }
}

/// How a plan request ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanOutcome {
    /// Planned; the trajectory is streamed.
    Planned = 0,
    /// No posture (the object is out of the hand's reach or in its way).
    NoPosture = 1,
    /// Refused: not in profile mode, or no planner configured.
    Refused = 2,
    /// A fingertip path left the reachable set.
    Unreachable = 3,
}

/// The answer to a [`PlanRequest`].
///
/// Layout: byte 1 bits 4-7 outcome (0 planned, 1 no posture, 2 refused, 3
/// unreachable); bytes 2-3 the CMC `x` (i16 LE, 0.01 mm); bytes 4-5 `alpha`
/// (i16 LE, 0.01 degree); bytes 6-7 objective evaluations (u16 LE).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanResult {
    /// The outcome.
    pub outcome: PlanOutcome,
    /// CMC x, 0.01 mm.
    pub x_centimm: i16,
    /// Inclination, 0.01 degree.
    pub alpha_centideg: i16,
    /// Evaluations of eq. (1).
    pub evaluations: u16,
}

impl PlanResult {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = payload.id();
        let outcome = match payload.flags() {
            0 => PlanOutcome::Planned,
            1 => PlanOutcome::NoPosture,
            2 => PlanOutcome::Refused,
            3 => PlanOutcome::Unreachable,
            other => {
                return Err(Error::OutOfRange {
                    id,
                    field: Field::GraspAction,
                    raw: i32::from(other),
                });
            }
        };
        let [x0, x1, a0, a1, e0, e1] = payload.signals();
        Ok(PlanResult {
            outcome,
            x_centimm: i16::from_le_bytes([x0, x1]),
            alpha_centideg: i16::from_le_bytes([a0, a1]),
            evaluations: u16::from_le_bytes([e0, e1]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [x0, x1] = self.x_centimm.to_le_bytes();
        let [a0, a1] = self.alpha_centideg.to_le_bytes();
        let [e0, e1] = self.evaluations.to_le_bytes();
        E2ePayload::with_signals(self.outcome as u8, [x0, x1, a0, a1, e0, e1])
    }
}
