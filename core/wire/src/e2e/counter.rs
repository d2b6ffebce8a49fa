//! The 4-bit alive counter and its supervision on the receiving side.

/// A value of the 4-bit alive counter, 0 to 15. The sender adds one per
/// transmission of a message, wrapping from 15 to 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct AliveCounter(u8);

impl AliveCounter {
    /// Number of distinct counter values.
    pub const MODULUS: u8 = 16;

    /// `None` when `value > 15`.
    pub const fn new(value: u8) -> Option<Self> {
        if value < Self::MODULUS {
            Some(AliveCounter(value))
        } else {
            None
        }
    }

    /// The low nibble of `byte`.
    pub const fn from_low_nibble(byte: u8) -> Self {
        AliveCounter(byte & 0x0F)
    }

    /// The counter value.
    pub const fn value(self) -> u8 {
        self.0
    }

    /// The next value, wrapping 15 to 0.
    #[must_use]
    pub const fn next(self) -> Self {
        AliveCounter((self.0 + 1) % Self::MODULUS)
    }

    /// Steps from `previous` to `self`, modulo 16 (0 to 15).
    pub const fn delta_from(self, previous: AliveCounter) -> u8 {
        (self.0 + Self::MODULUS - previous.0) % Self::MODULUS
    }
}

/// How a received counter relates to the previous accepted one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CounterStatus {
    /// First frame of the stream since start or reset: nothing to compare.
    Initial,
    /// Exactly one more than the previous counter.
    Ok,
    /// Two to `max_delta` more: `lost` frames in between were lost; the data
    /// are still fresh and used.
    OkSomeLost {
        /// Frames missing between the two.
        lost: u8,
    },
    /// The same counter again: a duplicate; its data are not used.
    Repeated,
    /// More than `max_delta` ahead (or behind): the data are not used and the
    /// monitor re-synchronises on this counter.
    WrongSequence {
        /// Counter steps from the previous accepted frame.
        delta: u8,
    },
}

impl CounterStatus {
    /// True when the frame's data may be used.
    pub const fn is_usable(self) -> bool {
        matches!(
            self,
            CounterStatus::Initial | CounterStatus::Ok | CounterStatus::OkSomeLost { .. }
        )
    }
}

/// Classifies `received` against `previous` for a stream that tolerates
/// `max_delta - 1` lost frames in a row (`max_delta` at least 1; 0 acts as 1).
pub const fn classify(
    previous: AliveCounter,
    received: AliveCounter,
    max_delta: u8,
) -> CounterStatus {
    let max_delta = if max_delta == 0 { 1 } else { max_delta };
    match received.delta_from(previous) {
        0 => CounterStatus::Repeated,
        1 => CounterStatus::Ok,
        delta if delta <= max_delta => CounterStatus::OkSomeLost { lost: delta - 1 },
        delta => CounterStatus::WrongSequence { delta },
    }
}

/// Supervises the counter of one message stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CounterMonitor {
    last: Option<AliveCounter>,
    max_delta: u8,
}

impl CounterMonitor {
    /// A monitor that accepts up to `max_delta - 1` lost frames in a row.
    pub const fn new(max_delta: u8) -> Self {
        CounterMonitor {
            last: None,
            max_delta,
        }
    }

    /// Classifies `received` and records it, except a repetition (so that a
    /// duplicate does not advance the stream).
    pub fn check(&mut self, received: AliveCounter) -> CounterStatus {
        let status = match self.last {
            None => CounterStatus::Initial,
            Some(previous) => classify(previous, received, self.max_delta),
        };
        if status != CounterStatus::Repeated {
            self.last = Some(received);
        }
        status
    }

    /// Forgets the stream: the next frame is [`CounterStatus::Initial`].
    pub fn reset(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exhaustive over all 256 (previous, received) pairs.
    #[test]
    fn every_counter_pair_is_classified() {
        for previous in 0..16u8 {
            for received in 0..16u8 {
                let p = AliveCounter::new(previous).unwrap();
                let r = AliveCounter::new(received).unwrap();
                let delta = (received + 16 - previous) % 16;
                let expected = match delta {
                    0 => CounterStatus::Repeated,
                    1 => CounterStatus::Ok,
                    2 | 3 => CounterStatus::OkSomeLost { lost: delta - 1 },
                    _ => CounterStatus::WrongSequence { delta },
                };
                assert_eq!(classify(p, r, 3), expected, "{previous} -> {received}");
            }
        }
    }

    #[test]
    fn monitor_ignores_duplicates_and_resynchronises_after_a_jump() {
        let c = |v| AliveCounter::new(v).unwrap();
        let mut monitor = CounterMonitor::new(3);
        assert_eq!(monitor.check(c(14)), CounterStatus::Initial);
        assert_eq!(monitor.check(c(15)), CounterStatus::Ok);
        assert_eq!(monitor.check(c(15)), CounterStatus::Repeated);
        assert_eq!(monitor.check(c(0)), CounterStatus::Ok);
        assert_eq!(monitor.check(c(3)), CounterStatus::OkSomeLost { lost: 2 });
        assert_eq!(
            monitor.check(c(9)),
            CounterStatus::WrongSequence { delta: 6 }
        );
        assert_eq!(monitor.check(c(10)), CounterStatus::Ok);
        monitor.reset();
        assert_eq!(monitor.check(c(2)), CounterStatus::Initial);
    }

    #[test]
    fn counter_wraps() {
        assert_eq!(AliveCounter::new(15).unwrap().next().value(), 0);
        assert!(AliveCounter::new(16).is_none());
    }
}
