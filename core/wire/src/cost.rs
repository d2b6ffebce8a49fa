//! The cost report: `CostRequest` (`0x0A7`), `StageCostReport` (`0x360`),
//! `StageTotalReport` (`0x361`) and `Footprint` (`0x362`).

use super::{E2ePayload, Error, Field};
use crate::Stage;

/// What a [`CostRequest`] asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CostAction {
    /// Send a [`StageCostReport`] and a [`StageTotalReport`] for every
    /// stage that ran, then (from the firmware) a [`Footprint`].
    Report,
    /// Forget every recorded call (the stack's high-water mark stays).
    Reset,
    /// Run `stage` `repetitions` times on fixed representative input and
    /// record it (decode, encode, calibration, kinematics, joint model,
    /// surrogate).
    Probe {
        /// The stage.
        stage: Stage,
        /// How many times, at least 1.
        repetitions: u16,
    },
}

/// Asks the controller for its cost table.
///
/// Layout: byte 1 bits 4-7 action (0 report, 1 reset, 2 probe); byte 2 the
/// probed stage's code; bytes 3-4 repetitions (u16 LE, at least 1); bytes
/// 5-7 reserved (zero). Report and reset have bytes 2-7 zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CostRequest {
    /// The action.
    pub action: CostAction,
}

impl CostRequest {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let id = payload.id();
        let [stage, r0, r1, rest @ ..] = payload.signals();
        let reserved = |from: u8, bytes: &[u8]| match bytes.iter().position(|&b| b != 0) {
            Some(offset) => Err(Error::ReservedBits {
                id,
                byte: from + offset as u8,
            }),
            None => Ok(()),
        };
        reserved(5, &rest)?;
        let action = match payload.flags() {
            0 | 1 => {
                reserved(2, &[stage, r0, r1])?;
                if payload.flags() == 0 {
                    CostAction::Report
                } else {
                    CostAction::Reset
                }
            }
            2 => {
                let stage = Stage::from_code(stage).ok_or(Error::OutOfRange {
                    id,
                    field: Field::Stage,
                    raw: i32::from(stage),
                })?;
                let repetitions = u16::from_le_bytes([r0, r1]);
                if repetitions == 0 {
                    return Err(Error::OutOfRange {
                        id,
                        field: Field::Samples,
                        raw: 0,
                    });
                }
                CostAction::Probe { stage, repetitions }
            }
            other => {
                return Err(Error::OutOfRange {
                    id,
                    field: Field::CostAction,
                    raw: i32::from(other),
                });
            }
        };
        Ok(CostRequest { action })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        match self.action {
            CostAction::Report => E2ePayload::with_signals(0, [0; 6]),
            CostAction::Reset => E2ePayload::with_signals(1, [0; 6]),
            CostAction::Probe { stage, repetitions } => {
                let [r0, r1] = repetitions.to_le_bytes();
                E2ePayload::with_signals(2, [stage.code(), r0, r1, 0, 0, 0])
            }
        }
    }
}

fn stage_of(payload: &E2ePayload) -> Result<Stage, Error> {
    payload.check_flags(0)?;
    let [code, ..] = payload.signals();
    Stage::from_code(code).ok_or(Error::OutOfRange {
        id: payload.id(),
        field: Field::Stage,
        raw: i32::from(code),
    })
}

/// One stage's calls and worst case, in ticks of the controller's cycle
/// counter.
///
/// Layout: byte 1 bits 4-7 reserved; byte 2 the stage's code; bytes 3-4
/// calls (u16 LE, saturating); bytes 5-7 the longest call (u24 LE ticks,
/// saturating).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StageCostReport {
    /// The stage.
    pub stage: Stage,
    /// Calls, saturating at 65 535.
    pub calls: u16,
    /// The longest call, ticks, saturating at 2^24 - 1.
    pub max_ticks: u32,
}

impl StageCostReport {
    /// Largest `max_ticks` on the wire.
    pub const MAX_TICKS: u32 = 0x00FF_FFFF;

    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let stage = stage_of(payload)?;
        let [_, c0, c1, m0, m1, m2] = payload.signals();
        Ok(StageCostReport {
            stage,
            calls: u16::from_le_bytes([c0, c1]),
            max_ticks: u32::from_le_bytes([m0, m1, m2, 0]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [c0, c1] = self.calls.to_le_bytes();
        let [m0, m1, m2, _] = self.max_ticks.min(Self::MAX_TICKS).to_le_bytes();
        E2ePayload::with_signals(0, [self.stage.code(), c0, c1, m0, m1, m2])
    }
}

/// One stage's ticks over all its calls.
///
/// Layout: byte 1 bits 4-7 reserved; byte 2 the stage's code; bytes 3-7 the
/// total (u40 LE ticks, saturating).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StageTotalReport {
    /// The stage.
    pub stage: Stage,
    /// Ticks, saturating at 2^40 - 1.
    pub total_ticks: u64,
}

impl StageTotalReport {
    /// Largest `total_ticks` on the wire.
    pub const MAX_TICKS: u64 = (1 << 40) - 1;

    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let stage = stage_of(payload)?;
        let [_, t0, t1, t2, t3, t4] = payload.signals();
        Ok(StageTotalReport {
            stage,
            total_ticks: u64::from_le_bytes([t0, t1, t2, t3, t4, 0, 0, 0]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [t0, t1, t2, t3, t4, ..] = self.total_ticks.min(Self::MAX_TICKS).to_le_bytes();
        E2ePayload::with_signals(0, [self.stage.code(), t0, t1, t2, t3, t4])
    }
}

/// The firmware's memory: the stack's high-water mark (found by painting
/// the stack at reset and looking for the deepest overwritten word), the
/// stack's size, and the statically allocated RAM.
///
/// Layout: byte 1 bits 4-7 reserved; bytes 2-3 stack used (u16 LE bytes);
/// bytes 4-5 stack size (u16 LE bytes); bytes 6-7 static RAM (u16 LE
/// bytes). All saturate at 65 535.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Footprint {
    /// Deepest stack use since reset, bytes.
    pub stack_peak: u16,
    /// The stack's size, bytes.
    pub stack_size: u16,
    /// `.data`, `.bss` and `.uninit`, bytes.
    pub static_ram: u16,
}

impl Footprint {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        payload.check_flags(0)?;
        let [a0, a1, b0, b1, c0, c1] = payload.signals();
        Ok(Footprint {
            stack_peak: u16::from_le_bytes([a0, a1]),
            stack_size: u16::from_le_bytes([b0, b1]),
            static_ram: u16::from_le_bytes([c0, c1]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [a0, a1] = self.stack_peak.to_le_bytes();
        let [b0, b1] = self.stack_size.to_le_bytes();
        let [c0, c1] = self.static_ram.to_le_bytes();
        E2ePayload::with_signals(0, [a0, a1, b0, b1, c0, c1])
    }
}
