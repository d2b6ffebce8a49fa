//! Any handctl message: stateless `parse` and `emit` (the enum and its
//! dispatch are generated from the catalogue).

use super::{E2ePayload, Error, Message, MessageKind};
use crate::CanFrame;
use crate::e2e::AliveCounter;

impl Message {
    /// Decodes `frame` without counter supervision: checks the identifier,
    /// the length, the CRC, reserved bits and every value's range, in that
    /// order, and returns the message with its alive counter.
    pub fn parse(frame: &CanFrame) -> Result<(Message, AliveCounter), Error> {
        let id = frame.standard_id().ok_or(Error::ExtendedId {
            raw: frame.raw_id(),
        })?;
        if frame.is_remote() {
            return Err(Error::RemoteFrame { id });
        }
        let kind = MessageKind::from_id(id).ok_or(Error::UnknownId { id })?;
        let payload = E2ePayload::new_checked(frame, kind)?;
        payload.verify(kind)?;
        let message = Message::parse_payload(kind, &payload)?;
        Ok((message, payload.counter()))
    }

    /// Encodes the message with `counter` into a protected frame.
    pub fn emit(&self, counter: AliveCounter) -> CanFrame {
        let payload = self.payload();
        payload.seal(self.kind(), counter)
    }
}
