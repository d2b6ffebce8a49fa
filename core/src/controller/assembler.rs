//! Collects the four `PotSamples` frames of one sample.

use crate::e2e::AliveCounter;
use crate::wire::{CHANNELS, CHANNELS_PER_POT_FRAME, POT_FRAMES, PotSamples};

/// The oldest reading, in samples, that may stand in for a lost group
/// ([`SampleAssembler::insert`]): three periods, the input timeout's.
pub const MAX_FILL_AGE: u8 = 3;

/// A sample whose four groups are joined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AssembledSample {
    /// The alive counter its frames carried.
    pub counter: AliveCounter,
    /// The sixteen counts.
    pub counts: [u16; CHANNELS],
    /// The group that was lost and filled from its last reading, if any.
    pub filled: Option<FilledGroup>,
}

/// A lost group of a sample, filled from its own last reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FilledGroup {
    /// The group, `0..4` (channels `4 g .. 4 g + 4`, finger `g`).
    pub group: u8,
    /// Samples between the reading used and this sample, `1..=`
    /// [`MAX_FILL_AGE`].
    pub age: u8,
}

/// Joins the four frames of a sample. The sender gives the four frames of one
/// sample the same alive counter; a frame with another counter starts a new
/// sample, so counts of different instants are never mixed within a group.
///
/// A sample that has three of its four groups when the next sample's first
/// frame arrives is completed with the missing group's last reading, if that
/// is at most [`MAX_FILL_AGE`] samples old, and handed out flagged
/// ([`AssembledSample::filled`]); with two or more groups missing it is
/// discarded.
#[derive(Clone, Copy, Debug, Default)]
pub struct SampleAssembler {
    counter: Option<AliveCounter>,
    counts: [u16; CHANNELS],
    present: [bool; POT_FRAMES],
    /// Per group: the counter of the sample its last counts came from.
    last: [Option<AliveCounter>; POT_FRAMES],
    /// Per group: those counts.
    last_counts: [[u16; CHANNELS_PER_POT_FRAME]; POT_FRAMES],
}

impl SampleAssembler {
    /// An empty assembler.
    pub const fn new() -> Self {
        SampleAssembler {
            counter: None,
            counts: [0; CHANNELS],
            present: [false; POT_FRAMES],
            last: [None; POT_FRAMES],
            last_counts: [[0; CHANNELS_PER_POT_FRAME]; POT_FRAMES],
        }
    }

    /// Adds one frame; returns a sample when this frame completes one, or
    /// when it starts the next sample and the one before lacked a single
    /// group that its last reading can fill (then this frame begins the new
    /// sample). At most one sample per frame.
    pub fn insert(&mut self, counter: AliveCounter, frame: &PotSamples) -> Option<AssembledSample> {
        let mut out = None;
        if self.counter != Some(counter) {
            out = self.counter.and_then(|c| self.fill(c));
            self.counter = Some(counter);
            self.present = [false; POT_FRAMES];
        }
        let group = usize::from(frame.group());
        let start = group * CHANNELS_PER_POT_FRAME;
        self.counts
            .get_mut(start..start + CHANNELS_PER_POT_FRAME)?
            .copy_from_slice(&frame.counts());
        *self.present.get_mut(group)? = true;
        *self.last.get_mut(group)? = Some(counter);
        *self.last_counts.get_mut(group)? = frame.counts();
        if self.present.iter().all(|&p| p) {
            self.counter = None;
            self.present = [false; POT_FRAMES];
            // Only the new sample can be complete: the one before, if
            // filled, was handed out as `out` and this frame would have
            // started the new one.
            return Some(AssembledSample {
                counter,
                counts: self.counts,
                filled: None,
            });
        }
        out
    }

    /// The incomplete sample of `counter` completed from the missing
    /// group's last reading, when exactly one group is missing and its
    /// reading is recent enough.
    fn fill(&mut self, counter: AliveCounter) -> Option<AssembledSample> {
        let mut missing = self.present.iter().enumerate().filter(|(_, p)| !**p);
        let (group, _) = missing.next()?;
        if missing.next().is_some() {
            return None;
        }
        let last = (*self.last.get(group)?)?;
        let age = counter.delta_from(last);
        if age == 0 || age > MAX_FILL_AGE {
            return None;
        }
        let start = group * CHANNELS_PER_POT_FRAME;
        self.counts
            .get_mut(start..start + CHANNELS_PER_POT_FRAME)?
            .copy_from_slice(self.last_counts.get(group)?);
        Some(AssembledSample {
            counter,
            counts: self.counts,
            filled: Some(FilledGroup {
                group: u8::try_from(group).ok()?,
                age,
            }),
        })
    }

    /// Forgets the sample in progress and every group's last reading.
    pub fn reset(&mut self) {
        *self = SampleAssembler::new();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(group: u8, value: u16) -> PotSamples {
        PotSamples::new(group, [value; 4]).unwrap()
    }

    fn c(v: u8) -> AliveCounter {
        AliveCounter::new(v).unwrap()
    }

    fn whole(counter: u8, counts: [u16; CHANNELS]) -> Option<AssembledSample> {
        Some(AssembledSample {
            counter: c(counter),
            counts,
            filled: None,
        })
    }

    #[test]
    fn completes_with_four_frames_of_one_counter() {
        let mut assembler = SampleAssembler::new();
        assert_eq!(assembler.insert(c(1), &frame(0, 10)), None);
        assert_eq!(assembler.insert(c(1), &frame(1, 11)), None);
        assert_eq!(assembler.insert(c(1), &frame(3, 13)), None);
        let sample = assembler.insert(c(1), &frame(2, 12)).unwrap();
        assert_eq!(sample.filled, None);
        assert_eq!(sample.counts[0], 10);
        assert_eq!(sample.counts[15], 13);
        assert_eq!(
            assembler.insert(c(1), &frame(2, 12)),
            None,
            "starts empty again"
        );
    }

    #[test]
    fn two_missing_groups_discard_the_sample() {
        let mut assembler = SampleAssembler::new();
        for g in 0..4 {
            assembler.insert(c(1), &frame(g, 10 + u16::from(g)));
        }
        assert_eq!(assembler.insert(c(2), &frame(0, 20)), None);
        assert_eq!(assembler.insert(c(2), &frame(1, 21)), None);
        // Groups 2 and 3 of sample 2 were lost: sample 3 starts over.
        assert_eq!(assembler.insert(c(3), &frame(3, 33)), None);
        assert_eq!(assembler.insert(c(3), &frame(0, 30)), None);
        assert_eq!(assembler.insert(c(3), &frame(1, 31)), None);
        let counts = assembler.insert(c(3), &frame(2, 32)).unwrap().counts;
        assert_eq!(counts[0], 30);
        assert_eq!(counts[15], 33);
    }

    #[test]
    fn one_missing_group_is_filled_from_its_last_reading_when_the_next_sample_starts() {
        let mut assembler = SampleAssembler::new();
        for g in 0..4 {
            assembler.insert(c(1), &frame(g, 10 + u16::from(g)));
        }
        // Sample 2 loses group 2.
        for g in [0, 1, 3] {
            assert_eq!(assembler.insert(c(2), &frame(g, 20 + u16::from(g))), None);
        }
        let filled = assembler.insert(c(3), &frame(0, 30)).unwrap();
        assert_eq!(filled.filled, Some(FilledGroup { group: 2, age: 1 }));
        let expected: [u16; CHANNELS] = core::array::from_fn(|ch| {
            if ch / 4 == 2 {
                12
            } else {
                20 + (ch / 4) as u16
            }
        });
        assert_eq!(filled.counts, expected);
        // Sample 3 goes on from the frame that completed sample 2.
        assert_eq!(assembler.insert(c(3), &frame(1, 31)), None);
        assert_eq!(assembler.insert(c(3), &frame(2, 32)), None);
        let next = assembler.insert(c(3), &frame(3, 33));
        assert_eq!(
            next,
            whole(3, core::array::from_fn(|ch| 30 + (ch / 4) as u16))
        );
    }

    #[test]
    fn a_reading_older_than_the_limit_does_not_fill() {
        let mut assembler = SampleAssembler::new();
        for g in 0..4 {
            assembler.insert(c(1), &frame(g, 10));
        }
        // Group 3 is lost from sample 2 on: sample j is completed (or not)
        // by sample j + 1's first frame, with sample 1's reading, j - 1 old.
        for k in 2u8..=6 {
            let completed = assembler.insert(c(k), &frame(0, 10));
            let j = k - 1;
            if j >= 2 {
                let expected = (j - 1 <= MAX_FILL_AGE).then_some(FilledGroup {
                    group: 3,
                    age: j - 1,
                });
                assert_eq!(completed.and_then(|s| s.filled), expected, "sample {j}");
            }
            for g in 1..3 {
                assert_eq!(assembler.insert(c(k), &frame(g, 10)), None);
            }
        }
    }

    #[test]
    fn a_group_never_seen_cannot_fill() {
        let mut assembler = SampleAssembler::new();
        for g in 0..3 {
            assembler.insert(c(1), &frame(g, 10));
        }
        assert_eq!(assembler.insert(c(2), &frame(0, 20)), None);
    }
}
