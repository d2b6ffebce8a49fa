//! `PotSamples`: four 12-bit potentiometer counts, `0x110 + group`.

use super::{
    CHANNELS_PER_POT_FRAME, E2ePayload, Error, MessageKind, POT_FRAMES, pack_12bit, unpack_12bit,
};

/// Largest 12-bit ADC count.
pub const COUNTS_MAX: u16 = 4095;

/// Counts of channels `4 * group .. 4 * group + 4`, one sample.
///
/// Layout: byte 1 high nibble reserved (zero); bytes 2..8 hold the four
/// 12-bit counts packed little-endian, channel `4g` in bits 0-11.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PotSamples {
    group: u8,
    counts: [u16; CHANNELS_PER_POT_FRAME],
}

impl PotSamples {
    /// `None` when `group >= 4` or a count exceeds [`COUNTS_MAX`].
    pub fn new(group: u8, counts: [u16; CHANNELS_PER_POT_FRAME]) -> Option<Self> {
        (usize::from(group) < POT_FRAMES && counts.iter().all(|&c| c <= COUNTS_MAX))
            .then_some(PotSamples { group, counts })
    }

    /// Infallible: the group is taken modulo 4 and counts above
    /// [`COUNTS_MAX`] are clamped to it.
    pub fn saturating(group: u8, counts: [u16; CHANNELS_PER_POT_FRAME]) -> Self {
        PotSamples {
            group: group % POT_FRAMES as u8,
            counts: counts.map(|c| c.min(COUNTS_MAX)),
        }
    }

    /// Which four channels: 0 to 3.
    pub const fn group(&self) -> u8 {
        self.group
    }

    /// The four counts, each 0 to 4095.
    pub const fn counts(&self) -> [u16; CHANNELS_PER_POT_FRAME] {
        self.counts
    }

    /// The message kind.
    pub const fn kind(&self) -> MessageKind {
        MessageKind::PotSamples(self.group)
    }

    pub(super) fn parse(payload: &E2ePayload, group: u8) -> Result<Self, Error> {
        payload.check_flags(0)?;
        Ok(PotSamples {
            group,
            counts: unpack_12bit(payload.signals()),
        })
    }

    pub(super) fn emit(&self) -> E2ePayload {
        E2ePayload::with_signals(0, pack_12bit(self.counts))
    }
}
