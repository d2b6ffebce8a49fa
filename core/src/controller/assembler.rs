//! Collects the four `PotSamples` frames of one sample.

use crate::e2e::AliveCounter;
use crate::wire::{CHANNELS, CHANNELS_PER_POT_FRAME, POT_FRAMES, PotSamples};

/// Joins the four frames of a sample. The sender gives the four frames of one
/// sample the same alive counter; a frame with another counter starts a new
/// sample and discards an incomplete one, so counts of different instants are
/// never mixed.
#[derive(Clone, Copy, Debug, Default)]
pub struct SampleAssembler {
    counter: Option<AliveCounter>,
    counts: [u16; CHANNELS],
    present: [bool; POT_FRAMES],
}

impl SampleAssembler {
    /// An empty assembler.
    pub const fn new() -> Self {
        SampleAssembler {
            counter: None,
            counts: [0; CHANNELS],
            present: [false; POT_FRAMES],
        }
    }

    /// Adds one frame; returns the 16 counts when the sample is complete.
    pub fn insert(&mut self, counter: AliveCounter, frame: &PotSamples) -> Option<[u16; CHANNELS]> {
        if self.counter != Some(counter) {
            self.counter = Some(counter);
            self.present = [false; POT_FRAMES];
        }
        let group = usize::from(frame.group());
        let start = group * CHANNELS_PER_POT_FRAME;
        self.counts
            .get_mut(start..start + CHANNELS_PER_POT_FRAME)?
            .copy_from_slice(&frame.counts());
        *self.present.get_mut(group)? = true;
        if self.present.iter().all(|&p| p) {
            let counts = self.counts;
            *self = SampleAssembler::new();
            return Some(counts);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(group: u8, value: u16) -> PotSamples {
        PotSamples::new(group, [value; 4]).unwrap()
    }

    #[test]
    fn completes_only_with_four_frames_of_one_counter() {
        let c = |v| AliveCounter::new(v).unwrap();
        let mut assembler = SampleAssembler::new();
        assert_eq!(assembler.insert(c(1), &frame(0, 10)), None);
        assert_eq!(assembler.insert(c(1), &frame(1, 11)), None);
        // Group 2 of sample 1 was lost: sample 2 starts over.
        assert_eq!(assembler.insert(c(2), &frame(3, 23)), None);
        assert_eq!(assembler.insert(c(2), &frame(0, 20)), None);
        assert_eq!(assembler.insert(c(2), &frame(1, 21)), None);
        let counts = assembler.insert(c(2), &frame(2, 22)).unwrap();
        assert_eq!(counts[0], 20);
        assert_eq!(counts[15], 23);
        assert_eq!(
            assembler.insert(c(2), &frame(2, 22)),
            None,
            "starts empty again"
        );
    }
}
