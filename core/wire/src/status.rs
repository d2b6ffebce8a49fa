//! `Status`: the controller's heartbeat, `0x300`.

use super::{E2ePayload, Error, FaultFlags, Field, Mode};

/// Mode, fault flags and counters, sent at a fixed rate.
///
/// Layout: byte 1 high nibble = mode code; bytes 2-3 fault flags (u16 LE);
/// bytes 4-5 complete samples accepted (u16 LE, wrapping); bytes 6-7 frames
/// rejected (u16 LE, wrapping).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Status {
    /// The current mode.
    pub mode: Mode,
    /// Faults active now or seen since the previous heartbeat.
    pub faults: FaultFlags,
    /// Complete potentiometer samples accepted, modulo 2^16.
    pub samples_accepted: u16,
    /// Frames rejected by the decoder, modulo 2^16.
    pub frames_rejected: u16,
}

impl Status {
    pub(super) fn parse(payload: &E2ePayload) -> Result<Self, Error> {
        let mode = Mode::from_code(payload.flags()).ok_or(Error::OutOfRange {
            id: payload.id(),
            field: Field::Mode,
            raw: i32::from(payload.flags()),
        })?;
        let [f0, f1, a0, a1, r0, r1] = payload.signals();
        let faults =
            FaultFlags::from_bits(u16::from_le_bytes([f0, f1])).ok_or(Error::ReservedBits {
                id: payload.id(),
                byte: 2,
            })?;
        Ok(Status {
            mode,
            faults,
            samples_accepted: u16::from_le_bytes([a0, a1]),
            frames_rejected: u16::from_le_bytes([r0, r1]),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        let [f0, f1] = self.faults.bits().to_le_bytes();
        let [a0, a1] = self.samples_accepted.to_le_bytes();
        let [r0, r1] = self.frames_rejected.to_le_bytes();
        E2ePayload::with_signals(self.mode.code(), [f0, f1, a0, a1, r0, r1])
    }
}
