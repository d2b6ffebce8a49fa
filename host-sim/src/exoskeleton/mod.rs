//! The virtual exoskeleton: the operator's true joint angles over time,
//! the 12-bit counts its potentiometers read ([`operator`]), and the four
//! `PotSamples` frames a sample travels in ([`Exoskeleton`]).

pub mod operator;

use handctl_core::CanFrame;
use handctl_core::wire::{CHANNELS, CHANNELS_PER_POT_FRAME, Encoder, POT_FRAMES, PotSamples};

pub use operator::{SplitMix64, read_counts, true_angles};

/// The exoskeleton's sending side: one alive counter per potentiometer
/// stream, advanced by every sample it encodes (a sample lost on the way
/// still advances them, as on a bus).
#[derive(Clone, Debug, Default)]
pub struct Exoskeleton {
    encoder: Encoder,
}

impl Exoskeleton {
    /// An exoskeleton whose streams start at counter zero.
    pub fn new() -> Self {
        Exoskeleton {
            encoder: Encoder::new(),
        }
    }

    /// The four `PotSamples` frames of one sample, group 0 first; counts
    /// above 12 bits saturate.
    pub fn frames(&mut self, counts: &[u16; CHANNELS]) -> [CanFrame; POT_FRAMES] {
        core::array::from_fn(|group| {
            let start = group * CHANNELS_PER_POT_FRAME;
            let channels = core::array::from_fn(|i| counts.get(start + i).copied().unwrap_or(0));
            self.encoder
                .encode(&PotSamples::saturating(group as u8, channels).into())
        })
    }
}
