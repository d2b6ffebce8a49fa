//! Stateful decoding (counter supervision) and encoding (counter keeping).

use super::{Error, Message, MessageKind};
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

/// Decodes frames and supervises the alive counter of every stream.
#[derive(Clone, Debug)]
pub struct Decoder {
    monitors: [CounterMonitor; MessageKind::COUNT],
}

impl Decoder {
    /// A decoder that accepts up to `max_counter_delta - 1` lost frames in a
    /// row on each stream; a larger jump is [`Error::CounterJump`].
    pub const fn new(max_counter_delta: u8) -> Self {
        Decoder {
            monitors: [CounterMonitor::new(max_counter_delta); MessageKind::COUNT],
        }
    }

    /// [`Message::parse`], then the counter check of the frame's stream. A
    /// frame that fails parsing leaves the stream's counter untouched; a jump
    /// re-synchronises it, so the next in-sequence frame is accepted.
    pub fn decode(&mut self, frame: &CanFrame) -> Result<Decoded, Error> {
        let (message, counter) = Message::parse(frame)?;
        let kind = message.kind();
        let status = match self.monitors.get_mut(kind.index()) {
            Some(monitor) => monitor.check(counter),
            None => CounterStatus::Initial,
        };
        match status {
            CounterStatus::Repeated => Err(Error::CounterRepeated {
                id: kind.can_id(),
                counter: counter.value(),
            }),
            CounterStatus::WrongSequence { delta } => Err(Error::CounterJump {
                id: kind.can_id(),
                delta,
            }),
            _ => Ok(Decoded {
                message,
                counter,
                status,
            }),
        }
    }

    /// Forgets every stream's counter.
    pub fn reset(&mut self) {
        self.monitors.iter_mut().for_each(CounterMonitor::reset);
    }
}

/// Encodes messages, advancing each stream's alive counter.
#[derive(Clone, Debug, Default)]
pub struct Encoder {
    counters: [AliveCounter; MessageKind::COUNT],
}

impl Encoder {
    /// All counters at zero.
    pub fn new() -> Self {
        Self::new_const()
    }

    /// All counters at zero, in a `const` context.
    pub const fn new_const() -> Self {
        Encoder {
            counters: [AliveCounter::from_low_nibble(0); MessageKind::COUNT],
        }
    }

    /// The protected frame for `message`, with its stream's next counter.
    pub fn encode(&mut self, message: &Message) -> CanFrame {
        let index = message.kind().index();
        let counter = self.counters.get(index).copied().unwrap_or_default();
        if let Some(slot) = self.counters.get_mut(index) {
            *slot = counter.next();
        }
        message.emit(counter)
    }
}
