//! The virtual exoskeleton: the operator's true joint angles over time,
//! the 12-bit counts its potentiometers read ([`operator`]), and the four
//! `PotSamples` frames a sample travels in ([`Exoskeleton`]).

pub mod operator;

use handctl_core::CanFrame;
use handctl_core::wire::NodeId;
use handctl_core::wire::{CHANNELS, CHANNELS_PER_POT_FRAME, Encoder, POT_FRAMES, PotSamples};

pub use operator::{SplitMix64, read_counts, true_angles};

use crate::files::scenario::Scenario;
use std::time::Duration;

/// One sample of a scenario's motion as the exoskeleton reads it.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Its index, from 0.
    pub index: usize,
    /// Its instant after the start.
    pub at: Duration,
    /// The same in seconds.
    pub t_s: f64,
    /// The operator's true joint angles, degrees.
    pub truth: [f64; CHANNELS],
    /// What the potentiometers read, with the scenario's noise.
    pub counts: [u16; CHANNELS],
}

/// The samples of `scenario`, one a period, its noise drawn from its seed:
/// the input every joint run streams.
pub fn read_samples(scenario: &Scenario) -> impl Iterator<Item = Sample> + '_ {
    let period = Duration::from_secs_f64(1.0 / scenario.rate_hz);
    let mut noise = SplitMix64::new(scenario.seed);
    (0..scenario.samples()).map(move |index| {
        let at = period * index as u32;
        let t_s = at.as_secs_f64();
        let truth = true_angles(scenario, t_s);
        let counts = read_counts(
            &scenario.hand,
            &truth,
            scenario.noise_counts_rms,
            &mut noise,
        );
        Sample {
            index,
            at,
            t_s,
            truth,
            counts,
        }
    })
}

/// The exoskeleton's sending side: one alive counter per potentiometer
/// stream, advanced by every sample it encodes (a sample lost on the way
/// still advances them, as on a bus).
#[derive(Clone, Debug, Default)]
pub struct Exoskeleton {
    encoder: Encoder,
}

impl Exoskeleton {
    /// An exoskeleton of node 1's controller whose streams start at
    /// counter zero.
    pub fn new() -> Self {
        Self::for_node(NodeId::DEFAULT)
    }

    /// An exoskeleton whose frames go to the controller at `node`.
    pub fn for_node(node: NodeId) -> Self {
        Exoskeleton {
            encoder: Encoder::new(node),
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
