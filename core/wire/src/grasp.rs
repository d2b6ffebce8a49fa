//! The grasp-tracking messages (seed 003): the initial grasp's partial
//! knowledge and command (`0x0A3`-`0x0A5`), its result (`0x320`) and the
//! tracked object's pose and re-solved joints every step (`0x330`-`0x332`).
//!
//! Lengths are in 0.01 mm and angles in 0.01 degree, signed 16-bit little
//! endian (+-327.67 mm, +-327.67 degrees); values beyond are saturated when
//! sent.

use super::{E2ePayload, Error, Field, MessageKind};

/// Saturating conversion of `value / unit` to the nearest `i16`.
pub fn to_i16_units(value: f32, unit: f32) -> i16 {
    let scaled = value / unit;
    if scaled.is_nan() {
        0
    } else {
        // `as` saturates; rounding half away from zero.
        let rounded = if scaled < 0.0 {
            scaled - 0.5
        } else {
            scaled + 0.5
        };
        rounded as i16
    }
}

fn triple(bytes: [u8; 6]) -> [i16; 3] {
    let [a0, a1, b0, b1, c0, c1] = bytes;
    [
        i16::from_le_bytes([a0, a1]),
        i16::from_le_bytes([b0, b1]),
        i16::from_le_bytes([c0, c1]),
    ]
}

fn untriple(values: [i16; 3]) -> [u8; 6] {
    let [a, b, c] = values.map(i16::to_le_bytes);
    [a[0], a[1], b[0], b[1], c[0], c[1]]
}

/// The contact heights `a`, `b`, `c` of the initial grasp (section 3.2):
/// along the object's axis (cylinder, sphere) or from the bottom face
/// (parallelepiped), for thumb, index and middle.
///
/// Layout: bytes 2-7 `a`, `b`, `c`, i16 LE in 0.01 mm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GraspHeights {
    /// 0.01 mm each.
    pub heights_centimm: [i16; 3],
}

impl GraspHeights {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        payload.check_flags(0)?;
        Ok(GraspHeights {
            heights_centimm: triple(payload.signals()),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        E2ePayload::with_signals(0, untriple(self.heights_centimm))
    }
}

/// The known dimensions of a parallelepiped: length `L` (x), height `H`
/// (z) and the thumb contact's distance `e` from the `+x` end.
///
/// Layout: bytes 2-7 `L`, `H`, `e`, i16 LE in 0.01 mm; `L` and `H` positive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GraspBox {
    /// `L`, 0.01 mm.
    pub length_centimm: i16,
    /// `H`, 0.01 mm.
    pub height_centimm: i16,
    /// `e`, 0.01 mm.
    pub thumb_offset_centimm: i16,
}

impl GraspBox {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = payload.id();
        payload.check_flags(0)?;
        let [length, height, e] = triple(payload.signals());
        for v in [length, height] {
            if v <= 0 {
                return Err(Error::OutOfRange {
                    id,
                    field: Field::Length,
                    raw: i32::from(v),
                });
            }
        }
        Ok(GraspBox {
            length_centimm: length,
            height_centimm: height,
            thumb_offset_centimm: e,
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        E2ePayload::with_signals(
            0,
            untriple([
                self.length_centimm,
                self.height_centimm,
                self.thumb_offset_centimm,
            ]),
        )
    }
}

/// The object's shape class on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GraspShape {
    /// Unknown radius `R`.
    Cylinder = 0,
    /// Unknown radius `R`.
    Sphere = 1,
    /// Unknown width `l`.
    Parallelepiped = 2,
}

impl GraspShape {
    /// The shape with wire code `code`.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(GraspShape::Cylinder),
            1 => Some(GraspShape::Sphere),
            2 => Some(GraspShape::Parallelepiped),
            _ => None,
        }
    }
}

/// Which six joints the tracker re-solves (seed 003, section 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnknownSet {
    /// `q0`, `q1` of each finger (the paper's case 1).
    Case1 = 0,
    /// `q2`, `q3` of each finger (case 2).
    Case2 = 1,
}

/// What a grasp command asks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GraspAction {
    /// Stop tracking.
    Release = 0,
    /// Average the next `samples` samples, solve the initial grasp with the
    /// last [`GraspHeights`] (and [`GraspBox`]), then track every sample.
    Grasp = 1,
}

/// Starts (or stops) tracking a grasped object.
///
/// Layout: byte 1 high nibble = action (0 release, 1 grasp); byte 2 shape
/// (0 cylinder, 1 sphere, 2 parallelepiped); byte 3 unknown joints (0 case
/// 1, 1 case 2); bytes 4-5 nominal value of the unknown dimension (`R` or
/// `l`, the solver's starting point), u16 LE in 0.01 mm, positive; byte 6
/// samples to average (1 to 255); byte 7 reserved (zero). A release
/// carries zeros but for the action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GraspCommand {
    /// The action.
    pub action: GraspAction,
    /// The shape.
    pub shape: GraspShape,
    /// The unknown joints.
    pub unknown: UnknownSet,
    /// Nominal dimension, 0.01 mm.
    pub nominal_centimm: u16,
    /// Samples to average.
    pub samples: u8,
}

impl GraspCommand {
    /// The release command.
    pub const RELEASE: GraspCommand = GraspCommand {
        action: GraspAction::Release,
        shape: GraspShape::Cylinder,
        unknown: UnknownSet::Case1,
        nominal_centimm: 0,
        samples: 0,
    };

    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = payload.id();
        let [shape, unknown, n0, n1, samples, reserved] = payload.signals();
        let out_of_range = |field, raw: u8| Error::OutOfRange {
            id,
            field,
            raw: i32::from(raw),
        };
        if reserved != 0 {
            return Err(Error::ReservedBits { id, byte: 7 });
        }
        let action = match payload.flags() {
            0 => GraspAction::Release,
            1 => GraspAction::Grasp,
            other => return Err(out_of_range(Field::GraspAction, other)),
        };
        if action == GraspAction::Release {
            return if payload.signals() == [0; 6] {
                Ok(Self::RELEASE)
            } else {
                Err(Error::ReservedBits { id, byte: 2 })
            };
        }
        let shape = GraspShape::from_code(shape).ok_or(out_of_range(Field::Shape, shape))?;
        let unknown = match unknown {
            0 => UnknownSet::Case1,
            1 => UnknownSet::Case2,
            other => return Err(out_of_range(Field::UnknownJoints, other)),
        };
        let nominal_centimm = u16::from_le_bytes([n0, n1]);
        if nominal_centimm == 0 {
            return Err(Error::OutOfRange {
                id,
                field: Field::Length,
                raw: 0,
            });
        }
        if samples == 0 {
            return Err(out_of_range(Field::Samples, 0));
        }
        Ok(GraspCommand {
            action,
            shape,
            unknown,
            nominal_centimm,
            samples,
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        if self.action == GraspAction::Release {
            return E2ePayload::with_signals(0, [0; 6]);
        }
        let [n0, n1] = self.nominal_centimm.to_le_bytes();
        E2ePayload::with_signals(
            self.action as u8,
            [
                self.shape as u8,
                self.unknown as u8,
                n0,
                n1,
                self.samples,
                0,
            ],
        )
    }
}

/// How a grasp command ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GraspOutcome {
    /// The initial grasp converged; tracking runs.
    Grasped = 0,
    /// The initial grasp did not converge (iterations and residual given).
    NotConverged = 1,
    /// Refused: no exoskeleton mode, no heights or box dimensions yet, a
    /// faulty channel of the three fingers, or no hand configured.
    Refused = 2,
    /// Tracking stopped on a release command.
    Released = 3,
    /// The initial grasp is being solved, one iteration per sample: sent
    /// with each sample until the outcome (iterations so far and residual
    /// given).
    Solving = 4,
}

/// The answer to a [`GraspCommand`].
///
/// Layout: byte 1 high nibble = outcome (0 grasped, 1 not converged, 2
/// refused, 3 released, 4 solving); byte 2 solver iterations (saturated at 255); bytes
/// 3-4 the estimated dimension (`R` or `l`), u16 LE in 0.01 mm; bytes 5-6
/// the residual, u16 LE in 0.001 mm (saturated); byte 7 reserved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GraspResult {
    /// The outcome.
    pub outcome: GraspOutcome,
    /// Iterations used.
    pub iterations: u8,
    /// Estimated dimension, 0.01 mm.
    pub dimension_centimm: u16,
    /// Residual norm, 0.001 mm.
    pub residual_um: u16,
}

impl GraspResult {
    /// The answer to a command the controller cannot carry out.
    pub const REFUSED: GraspResult = GraspResult {
        outcome: GraspOutcome::Refused,
        iterations: 0,
        dimension_centimm: 0,
        residual_um: 0,
    };

    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = payload.id();
        let outcome = match payload.flags() {
            0 => GraspOutcome::Grasped,
            1 => GraspOutcome::NotConverged,
            2 => GraspOutcome::Refused,
            3 => GraspOutcome::Released,
            4 => GraspOutcome::Solving,
            other => {
                return Err(Error::OutOfRange {
                    id,
                    field: Field::GraspAction,
                    raw: i32::from(other),
                });
            }
        };
        let [iterations, d0, d1, r0, r1, reserved] = payload.signals();
        if reserved != 0 {
            return Err(Error::ReservedBits { id, byte: 7 });
        }
        Ok(GraspResult {
            outcome,
            iterations,
            dimension_centimm: u16::from_le_bytes([d0, d1]),
            residual_um: u16::from_le_bytes([r0, r1]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [d0, d1] = self.dimension_centimm.to_le_bytes();
        let [r0, r1] = self.residual_um.to_le_bytes();
        E2ePayload::with_signals(self.outcome as u8, [self.iterations, d0, d1, r0, r1, 0])
    }
}

/// Flag bit of the pose frames: this step did not converge and the last
/// good value is repeated.
pub const POSE_HELD: u8 = 1;

/// Largest [`ObjectPosition::filled_age`]: three bits.
pub const FILLED_AGE_MAX: u8 = 7;

/// The tracked object's position `^P O_B` each step.
///
/// Layout: byte 1 bit 4 held, bits 5-7 filled age; bytes 2-7 x, y, z, i16
/// LE in 0.01 mm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObjectPosition {
    /// The step did not converge.
    pub held: bool,
    /// 0: every joint of thumb, index and middle was read in this sample;
    /// `n`: one finger's frame was lost and its reading from `n` samples
    /// before stood in (the finger's `JointCommand` is flagged held), at
    /// most [`FILLED_AGE_MAX`].
    pub filled_age: u8,
    /// 0.01 mm.
    pub position_centimm: [i16; 3],
}

impl ObjectPosition {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let flags = payload.flags();
        Ok(ObjectPosition {
            held: flags & POSE_HELD != 0,
            filled_age: flags >> 1,
            position_centimm: triple(payload.signals()),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let flags = u8::from(self.held) | self.filled_age.min(FILLED_AGE_MAX) << 1;
        E2ePayload::with_signals(flags, untriple(self.position_centimm))
    }
}

/// Largest [`ObjectOrientation::lag`]: three bits.
pub const POSE_LAG_MAX: u8 = 7;

/// The tracked object's pitch, yaw and roll (section 3.1) each step.
///
/// Layout: byte 1 bit 4 held, bits 5-7 lag; bytes 2-7 pitch, yaw, roll,
/// i16 LE in 0.01 degree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObjectOrientation {
    /// The step did not converge.
    pub held: bool,
    /// The pose frames of a step (this one, [`ObjectPosition`] and the two
    /// [`SolvedJoints`]) describe the sample `lag` sample periods before
    /// the one they answer: the tracker's readings are smoothed over a
    /// window around that sample (docs/kinematics.md), at most
    /// [`POSE_LAG_MAX`].
    pub lag: u8,
    /// 0.01 degree.
    pub angles_centideg: [i16; 3],
}

impl ObjectOrientation {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let flags = payload.flags();
        Ok(ObjectOrientation {
            held: flags & POSE_HELD != 0,
            lag: flags >> 1,
            angles_centideg: triple(payload.signals()),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let flags = u8::from(self.held) | self.lag.min(POSE_LAG_MAX) << 1;
        E2ePayload::with_signals(flags, untriple(self.angles_centideg))
    }
}

/// The six re-solved joint parameters each step, in the order of the
/// unknown set (case 1: thumb q0, q1, index q0, q1, middle q0, q1), in two
/// frames: `0x332` the first three, `0x333` the last three.
///
/// Layout: byte 1 bit 4 held, bit 5 case 2; bytes 2-7 three angles, i16 LE
/// in 0.01 degree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SolvedJoints {
    /// The step did not converge.
    pub held: bool,
    /// Which set.
    pub unknown: UnknownSet,
    /// 0: the first three values; 1: the last three.
    pub half: u8,
    /// 0.01 degree.
    pub angles_centideg: [i16; 3],
}

impl SolvedJoints {
    pub(super) fn parse(payload: &E2ePayload, half: u8) -> Result<Self, Error> {
        payload.check_flags(POSE_HELD | 2)?;
        let flags = payload.flags();
        Ok(SolvedJoints {
            held: flags & POSE_HELD != 0,
            unknown: if flags & 2 != 0 {
                UnknownSet::Case2
            } else {
                UnknownSet::Case1
            },
            half: half % 2,
            angles_centideg: triple(payload.signals()),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let flags = u8::from(self.held) | (self.unknown as u8) << 1;
        E2ePayload::with_signals(flags, untriple(self.angles_centideg))
    }

    /// The kind of this half.
    pub const fn kind(&self) -> MessageKind {
        MessageKind::SolvedJoints(self.half % 2)
    }
}

/// The recognised grasp (seed 004) while the tracker runs, after each
/// step's pose frames.
///
/// Layout: byte 1 bits 4-7 class (0 none, 1 cylindrical power, 2 type-1
/// coal hammer, 3 type-2 coal hammer, 4 spherical power, 5 fingertip
/// circular, 6 fingertip prismatic, 7 lateral pinch, 8 pinch); bytes 2-3
/// `C_eff`, u16 LE in 1e-4; bytes 4-5 the virtual finger of each real
/// finger, 2 bits each from bit 0 (palm, thumb, index, middle, ring,
/// little; 3 = not in contact), u16 LE, bits 12-15 zero; byte 6 bit 0
/// planar web, bit 1 volar; byte 7 reserved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GraspClassReport {
    /// The class code.
    pub class: u8,
    /// `C_eff`, 1e-4.
    pub c_eff_e4: u16,
    /// Virtual finger per real finger, 2 bits each.
    pub virtual_fingers: u16,
    /// The web is planar.
    pub planar: bool,
    /// The palm touches.
    pub volar: bool,
}

impl GraspClassReport {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = payload.id();
        let class = payload.flags();
        if class > 8 {
            return Err(Error::OutOfRange {
                id,
                field: Field::Shape,
                raw: i32::from(class),
            });
        }
        let [c0, c1, v0, v1, flags, reserved] = payload.signals();
        let virtual_fingers = u16::from_le_bytes([v0, v1]);
        if virtual_fingers & 0xF000 != 0 {
            return Err(Error::ReservedBits { id, byte: 5 });
        }
        if flags & !0b11 != 0 {
            return Err(Error::ReservedBits { id, byte: 6 });
        }
        if reserved != 0 {
            return Err(Error::ReservedBits { id, byte: 7 });
        }
        Ok(GraspClassReport {
            class,
            c_eff_e4: u16::from_le_bytes([c0, c1]),
            virtual_fingers,
            planar: flags & 1 != 0,
            volar: flags & 2 != 0,
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [c0, c1] = self.c_eff_e4.to_le_bytes();
        let [v0, v1] = (self.virtual_fingers & 0x0FFF).to_le_bytes();
        E2ePayload::with_signals(
            self.class.min(8),
            [
                c0,
                c1,
                v0,
                v1,
                u8::from(self.planar) | u8::from(self.volar) << 1,
                0,
            ],
        )
    }
}
