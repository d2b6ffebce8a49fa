//! Any handctl message: stateless `parse` and `emit` (the enum and its
//! dispatch are generated from the catalogue).

use super::{E2ePayload, Error, Message, MessageKind, NodeId};
use crate::CanFrame;
use crate::e2e::AliveCounter;

impl Message {
    /// Decodes `frame`, a frame of `node`'s, without counter supervision:
    /// checks the identifier (a frame of another node is
    /// [`Error::OtherNode`], before any other check), the length, the CRC,
    /// reserved bits and every value's range, in that order, and returns
    /// the message with its alive counter.
    pub fn parse(frame: &CanFrame, node: NodeId) -> Result<(Message, AliveCounter), Error> {
        let (kind, addressed) = Self::address(frame)?;
        if addressed != node {
            return Err(Error::OtherNode {
                id: kind.can_id(addressed),
                node: addressed.get(),
            });
        }
        Self::parse_kind(frame, kind, node)
    }

    /// Decodes a frame of any node, as a bus monitor does: the node it is
    /// from or for, the message and its alive counter.
    pub fn parse_any(frame: &CanFrame) -> Result<(NodeId, Message, AliveCounter), Error> {
        let (kind, node) = Self::address(frame)?;
        let (message, counter) = Self::parse_kind(frame, kind, node)?;
        Ok((node, message, counter))
    }

    /// The kind and node of a frame's identifier.
    fn address(frame: &CanFrame) -> Result<(MessageKind, NodeId), Error> {
        let id = frame.standard_id().ok_or(Error::ExtendedId {
            raw: frame.raw_id(),
        })?;
        if frame.is_remote() {
            return Err(Error::RemoteFrame { id });
        }
        MessageKind::from_id(id).ok_or(Error::UnknownId { id })
    }

    fn parse_kind(
        frame: &CanFrame,
        kind: MessageKind,
        node: NodeId,
    ) -> Result<(Message, AliveCounter), Error> {
        let payload = E2ePayload::new_checked(frame, kind)?;
        payload.verify(kind, node)?;
        let message = Message::parse_payload(kind, &payload)?;
        Ok((message, payload.counter()))
    }

    /// Encodes the message of `node` with `counter` into a protected frame.
    pub fn emit(&self, node: NodeId, counter: AliveCounter) -> CanFrame {
        let payload = self.payload();
        payload.seal(self.kind(), node, counter)
    }
}
