//! Stateful decoding (counter supervision) and encoding (counter keeping).

use super::{Error, Message, MessageKind, NodeId};
use crate::CanFrame;
use crate::e2e::{AliveCounter, CounterMonitor, CounterStatus};

/// A frame that passed every check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Decoded {
    /// The message.
    pub message: Message,
    /// Its alive counter.
    pub counter: AliveCounter,
    /// How the counter related to the stream's previous one.
    pub status: CounterStatus,
}

/// Decodes the frames of one node and supervises the alive counter of
/// every stream.
#[derive(Clone, Debug)]
pub struct Decoder {
    node: NodeId,
    monitors: [CounterMonitor; MessageKind::COUNT],
}

impl Decoder {
    /// A decoder of `node`'s frames that accepts up to
    /// `max_counter_delta - 1` lost frames in a row on each stream; a
    /// larger jump is [`Error::CounterJump`].
    pub const fn new(node: NodeId, max_counter_delta: u8) -> Self {
        Decoder {
            node,
            monitors: [CounterMonitor::new(max_counter_delta); MessageKind::COUNT],
        }
    }

    /// [`Message::parse`], then the counter check of the frame's stream. A
    /// frame that fails parsing leaves the stream's counter untouched; a jump
    /// re-synchronises it, so the next in-sequence frame is accepted.
    pub fn decode(&mut self, frame: &CanFrame) -> Result<Decoded, Error> {
        let (message, counter) = Message::parse(frame, self.node)?;
        let kind = message.kind();
        let status = match self.monitors.get_mut(kind.index()) {
            Some(monitor) => monitor.check(counter),
            None => CounterStatus::Initial,
        };
        match status {
            CounterStatus::Repeated => Err(Error::CounterRepeated {
                id: kind.can_id(self.node),
                counter: counter.value(),
            }),
            CounterStatus::WrongSequence { delta } => Err(Error::CounterJump {
                id: kind.can_id(self.node),
                delta,
            }),
            _ => Ok(Decoded {
                message,
                counter,
                status,
            }),
        }
    }

    /// The node whose frames it decodes.
    pub const fn node(&self) -> NodeId {
        self.node
    }

    /// Forgets every stream's counter.
    pub fn reset(&mut self) {
        self.monitors.iter_mut().for_each(CounterMonitor::reset);
    }
}

/// Encodes the messages of one node, advancing each stream's alive counter.
#[derive(Clone, Debug, Default)]
pub struct Encoder {
    node: NodeId,
    counters: [AliveCounter; MessageKind::COUNT],
}

impl Encoder {
    /// `node`'s encoder, all counters at zero.
    pub fn new(node: NodeId) -> Self {
        Self::new_const(node)
    }

    /// `node`'s encoder, all counters at zero, in a `const` context.
    pub const fn new_const(node: NodeId) -> Self {
        Encoder {
            node,
            counters: [AliveCounter::from_low_nibble(0); MessageKind::COUNT],
        }
    }

    /// The node whose frames it encodes.
    pub const fn node(&self) -> NodeId {
        self.node
    }

    /// The protected frame for `message`, with its stream's next counter.
    pub fn encode(&mut self, message: &Message) -> CanFrame {
        let index = message.kind().index();
        let counter = self.counters.get(index).copied().unwrap_or_default();
        if let Some(slot) = self.counters.get_mut(index) {
            *slot = counter.next();
        }
        message.emit(self.node, counter)
    }
}
