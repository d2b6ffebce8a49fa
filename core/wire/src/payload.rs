//! The checked view over an E2E-protected 8-byte payload.

use super::{Error, MessageKind, NodeId};
use crate::CanFrame;
use crate::e2e::{self, AliveCounter, PAYLOAD_LEN};

/// An 8-byte payload whose length has been checked, with accessors for the
/// E2E header (byte 0: CRC; byte 1: counter and flags).
///
/// The bytes are copied in: a CAN payload is at most 8 bytes, and owning
/// them lets every accessor index a fixed array that cannot be out of bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct E2ePayload {
    bytes: [u8; PAYLOAD_LEN],
    /// The identifier it was read from (0 for one being built), which
    /// every error about it names.
    id: u16,
}

impl E2ePayload {
    /// Wraps bytes of the right length without further checks.
    pub const fn new_unchecked(bytes: [u8; PAYLOAD_LEN]) -> Self {
        E2ePayload { bytes, id: 0 }
    }

    /// Checks that `frame` is an 8-byte standard data frame of `kind`.
    pub fn new_checked(frame: &CanFrame, kind: MessageKind) -> Result<Self, Error> {
        let id = frame.standard_id().ok_or(Error::ExtendedId {
            raw: frame.raw_id(),
        })?;
        if frame.is_remote() {
            return Err(Error::RemoteFrame { id });
        }
        let bytes =
            <[u8; PAYLOAD_LEN]>::try_from(frame.data()).map_err(|_| Error::WrongLength {
                id,
                expected: kind.dlc(),
                found: frame.dlc(),
            })?;
        Ok(E2ePayload { bytes, id })
    }

    /// The identifier the payload was read from.
    pub const fn id(&self) -> u16 {
        self.id
    }

    /// Checks the CRC against the data ID of `kind` at `node`.
    pub fn verify(&self, kind: MessageKind, node: NodeId) -> Result<(), Error> {
        let expected = e2e::payload_crc(kind.data_id(node), &self.bytes);
        if expected == self.crc() {
            Ok(())
        } else {
            Err(Error::BadCrc {
                id: self.id,
                expected,
                found: self.crc(),
            })
        }
    }

    /// Byte 0: the CRC carried by the frame.
    pub const fn crc(&self) -> u8 {
        self.bytes[0]
    }

    /// Low nibble of byte 1.
    pub const fn counter(&self) -> AliveCounter {
        AliveCounter::from_low_nibble(self.bytes[1])
    }

    /// High nibble of byte 1, shifted down.
    pub const fn flags(&self) -> u8 {
        self.bytes[1] >> 4
    }

    /// Bytes 2..8, the signals.
    pub const fn signals(&self) -> [u8; 6] {
        let b = &self.bytes;
        [b[2], b[3], b[4], b[5], b[6], b[7]]
    }

    /// All eight bytes.
    pub const fn bytes(&self) -> &[u8; PAYLOAD_LEN] {
        &self.bytes
    }

    /// A payload with `flags` in the high nibble of byte 1 and `signals` in
    /// bytes 2..8; CRC and counter are zero until [`E2ePayload::seal`].
    pub const fn with_signals(flags: u8, signals: [u8; 6]) -> Self {
        let [s0, s1, s2, s3, s4, s5] = signals;
        E2ePayload {
            bytes: [0, (flags & 0x0F) << 4, s0, s1, s2, s3, s4, s5],
            id: 0,
        }
    }

    /// Writes the counter and the CRC for `kind` at `node` and returns the
    /// frame, on the kind's identifier at that node.
    pub fn seal(mut self, kind: MessageKind, node: NodeId, counter: AliveCounter) -> CanFrame {
        e2e::protect(kind.data_id(node), counter, &mut self.bytes);
        CanFrame::standard_8(kind.standard_id(node), self.bytes)
    }

    /// Fails with [`Error::ReservedBits`] when the high nibble of byte 1 has
    /// bits outside `allowed_flags`.
    pub fn check_flags(&self, allowed_flags: u8) -> Result<(), Error> {
        if self.flags() & !allowed_flags == 0 {
            Ok(())
        } else {
            Err(Error::ReservedBits {
                id: self.id,
                byte: 1,
            })
        }
    }
}
