//! Collects the four `PotSamples` frames of one sample.

use crate::e2e::AliveCounter;
use crate::time::{Duration, Instant};
use crate::wire::{CHANNELS, CHANNELS_PER_POT_FRAME, POT_FRAMES, PotSamples};

/// The oldest reading, in sample periods, that may stand in for a lost
/// group ([`SampleAssembler::insert`]): 16 periods, 320 ms at 50 Hz. A
/// group lost for longer is taken for a stream that is gone: its samples
/// are discarded and the input goes stale (`input-timeout`, the hold).
pub const MAX_FILL_AGE: u8 = 16;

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

/// A sample that lost two or three of its groups: too little to command
/// the hand from, but the groups that came are verified readings of their
/// instant, which the grasp tracker's reading window takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PartialSample {
    /// The alive counter its frames carried.
    pub counter: AliveCounter,
    /// The sixteen counts: the groups that came, and the lost groups' last
    /// readings (zero for a group never seen).
    pub counts: [u16; CHANNELS],
    /// Per group: 0 when its frame came, else the sample periods since its
    /// last reading (at least 1, saturating; [`u8::MAX`] when none came).
    pub ages: [u8; POT_FRAMES],
}

/// What a frame completes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Assembled {
    /// Every group came, or all but one, filled from its last reading.
    Sample(AssembledSample),
    /// Two or three groups were lost.
    Partial(PartialSample),
}

/// A lost group of a sample, filled from its own last reading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FilledGroup {
    /// The group, `0..4` (channels `4 g .. 4 g + 4`, finger `g`).
    pub group: u8,
    /// Sample periods between the reading used and this sample, `1..=`
    /// [`MAX_FILL_AGE`].
    pub age: u8,
}

/// The sample periods between two frames of one sender whose alive
/// counters are `steps` apart (modulo 16) and which arrived `elapsed`
/// apart: the counter's steps, plus its 16 as often as the clock says it
/// wrapped. Exact while the arrival times are within 8 periods of the
/// sender's schedule; saturates at `u32::MAX`.
pub fn periods_between(steps: u8, elapsed: Duration, period: Duration) -> u32 {
    let period = period.total_micros().max(1);
    let by_clock = elapsed.total_micros().saturating_add(period / 2) / period;
    let steps = u64::from(steps);
    let wraps = by_clock.saturating_add(8).saturating_sub(steps) / 16;
    u32::try_from(steps.saturating_add(wraps.saturating_mul(16))).unwrap_or(u32::MAX)
}

/// True when the clock agrees with the counter: `elapsed`, rounded to
/// periods, is within one period of [`periods_between`]. A frame whose
/// counter jumped ahead by `steps` after lost frames passes; an old frame
/// arriving late (its counter behind, which modulo 16 looks like a jump
/// ahead) does not.
pub fn clock_agrees(steps: u8, elapsed: Duration, period: Duration) -> bool {
    let periods = u64::from(periods_between(steps, elapsed, period));
    let step = period.total_micros().max(1);
    let by_clock = elapsed.total_micros().saturating_add(step / 2) / step;
    by_clock.abs_diff(periods) <= 1
}

/// Half of `period`, rounded up, at least a microsecond: a sample's frames
/// come together, so a frame this late after the sample's first is of
/// another sample.
fn half_period(period: Duration) -> Duration {
    Duration::from_micros(period.total_micros().div_ceil(2).max(1))
}

/// Joins the four frames of a sample. The sender gives the four frames of one
/// sample the same alive counter; a frame with another counter starts a new
/// sample, and so does a frame of the same counter that arrives half a
/// period or more after the sample's first frame: the counter has four bits,
/// so after 16 (or 32, ...) lost periods a sample's counter is that of the
/// one in progress, and its frames would otherwise complete a sample of
/// another instant. Counts of different instants are never mixed.
///
/// A sample that has three of its four groups when the next sample's first
/// frame arrives, or half a period after its own first frame
/// ([`SampleAssembler::close`], the caller's deadline
/// [`SampleAssembler::closes_at`]), whichever comes first,
/// is completed with the missing group's last reading, if that
/// is at most [`MAX_FILL_AGE`] sample periods old (counted by the alive
/// counter and, for its wraps, the arrival times), and handed out flagged
/// ([`AssembledSample::filled`]), otherwise discarded; with two or three
/// groups missing it is handed out as a [`PartialSample`].
#[derive(Clone, Copy, Debug, Default)]
pub struct SampleAssembler {
    counter: Option<AliveCounter>,
    /// When the sample in progress's first frame arrived.
    started_at: Instant,
    counts: [u16; CHANNELS],
    present: [bool; POT_FRAMES],
    /// Per group: the counter of the sample its last counts came from, and
    /// when that frame arrived.
    last: [Option<(AliveCounter, Instant)>; POT_FRAMES],
    /// Per group: those counts.
    last_counts: [[u16; CHANNELS_PER_POT_FRAME]; POT_FRAMES],
}

impl SampleAssembler {
    /// An empty assembler.
    pub const fn new() -> Self {
        SampleAssembler {
            counter: None,
            started_at: Instant::ZERO,
            counts: [0; CHANNELS],
            present: [false; POT_FRAMES],
            last: [None; POT_FRAMES],
            last_counts: [[0; CHANNELS_PER_POT_FRAME]; POT_FRAMES],
        }
    }

    /// The counter and arrival time of `group`'s last frame, if one came
    /// since the last [`reset`](Self::reset).
    pub fn last_frame(&self, group: u8) -> Option<(AliveCounter, Instant)> {
        self.last.get(usize::from(group)).copied().flatten()
    }

    /// Adds one frame, received at `now` from a sender sampling every
    /// `period`; returns a sample when this frame completes one, or when it
    /// starts the next sample and the one before lacked groups that their
    /// last readings can fill (then this frame begins the new sample). At
    /// most one sample per frame.
    pub fn insert(
        &mut self,
        now: Instant,
        period: Duration,
        counter: AliveCounter,
        frame: &PotSamples,
    ) -> Option<Assembled> {
        let mut out = None;
        let new_sample = match self.counter {
            // A frame of the same counter half a period or more after the
            // sample's first is of a sample 16 periods (or a multiple)
            // later.
            Some(current) if current == counter => {
                now.saturating_duration_since(self.started_at) >= half_period(period)
            }
            _ => true,
        };
        if new_sample {
            out = self.counter.and_then(|c| self.fill(c, period));
            self.counter = Some(counter);
            self.started_at = now;
            self.present = [false; POT_FRAMES];
        }
        let group = usize::from(frame.group());
        let start = group * CHANNELS_PER_POT_FRAME;
        self.counts
            .get_mut(start..start + CHANNELS_PER_POT_FRAME)?
            .copy_from_slice(&frame.counts());
        *self.present.get_mut(group)? = true;
        *self.last.get_mut(group)? = Some((counter, now));
        *self.last_counts.get_mut(group)? = frame.counts();
        if self.present.iter().all(|&p| p) {
            self.counter = None;
            self.present = [false; POT_FRAMES];
            // Only the new sample can be complete: the one before, if
            // filled, was handed out as `out` and this frame would have
            // started the new one.
            return Some(Assembled::Sample(AssembledSample {
                counter,
                counts: self.counts,
                filled: None,
            }));
        }
        out
    }

    /// When the sample in progress is closed if its last frames have not
    /// come ([`SampleAssembler::close`]): half a period after its first
    /// frame, when a frame of its counter would begin another sample.
    /// `None` while no sample is in progress.
    pub fn closes_at(&self, period: Duration) -> Option<Instant> {
        self.counter?;
        Some(self.started_at + half_period(period))
    }

    /// Closes the sample in progress when `now` is at or past
    /// [`SampleAssembler::closes_at`]: what the next sample's first frame
    /// would hand out (the sample filled from the missing group's last
    /// reading, or the partial sample), without waiting for that frame,
    /// which after lost samples may come many periods later. A frame of
    /// its counter arriving after it begins another sample, as it would
    /// half a period after the first frame anyway.
    pub fn close(&mut self, now: Instant, period: Duration) -> Option<Assembled> {
        if self.closes_at(period).is_none_or(|at| now < at) {
            return None;
        }
        let counter = self.counter.take()?;
        let out = self.fill(counter, period);
        self.present = [false; POT_FRAMES];
        out
    }

    /// The incomplete sample of `counter`: completed from the missing
    /// group's last reading when one group is missing and its reading is
    /// recent enough, a partial sample when two or three are missing.
    fn fill(&mut self, counter: AliveCounter, period: Duration) -> Option<Assembled> {
        let mut ages = [0u8; POT_FRAMES];
        for (group, age) in ages.iter_mut().enumerate() {
            if *self.present.get(group)? {
                continue;
            }
            let start = group * CHANNELS_PER_POT_FRAME;
            let counts = self.counts.get_mut(start..start + CHANNELS_PER_POT_FRAME)?;
            *age = match *self.last.get(group)? {
                Some((last, at)) => {
                    counts.copy_from_slice(self.last_counts.get(group)?);
                    let periods =
                        periods_between(counter.delta_from(last), self.started_at - at, period);
                    u8::try_from(periods.max(1)).unwrap_or(u8::MAX)
                }
                None => {
                    counts.fill(0);
                    u8::MAX
                }
            };
        }
        let mut lost = (0u8..).zip(ages).filter(|(_, age)| *age > 0);
        let (group, age) = lost.next()?;
        if lost.next().is_some() {
            return Some(Assembled::Partial(PartialSample {
                counter,
                counts: self.counts,
                ages,
            }));
        }
        // A reading of this sample's counter or older than the limit does
        // not stand in.
        let (last, at) = (*self.last.get(usize::from(group))?)?;
        let periods = periods_between(counter.delta_from(last), self.started_at - at, period);
        if periods == 0 || periods > u32::from(MAX_FILL_AGE) {
            return None;
        }
        Some(Assembled::Sample(AssembledSample {
            counter,
            counts: self.counts,
            filled: Some(FilledGroup { group, age }),
        }))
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

    const PERIOD: Duration = Duration::from_millis(20);

    /// The frame of `group` of sample `k` (counter `k` modulo 16, sent at
    /// `20 k` ms).
    fn put(
        assembler: &mut SampleAssembler,
        k: u32,
        group: u8,
        value: u16,
    ) -> Option<AssembledSample> {
        match put_any(assembler, k, group, value)? {
            Assembled::Sample(sample) => Some(sample),
            Assembled::Partial(partial) => panic!("sample {k}: partial {partial:?}"),
        }
    }

    fn put_any(
        assembler: &mut SampleAssembler,
        k: u32,
        group: u8,
        value: u16,
    ) -> Option<Assembled> {
        let counter = c(u8::try_from(k % 16).unwrap());
        let now = Instant::from_millis(20 * u64::from(k));
        assembler.insert(now, PERIOD, counter, &frame(group, value))
    }

    fn whole(counter: u8, counts: [u16; CHANNELS]) -> Option<AssembledSample> {
        Some(AssembledSample {
            counter: c(counter),
            counts,
            filled: None,
        })
    }

    #[test]
    fn a_sample_that_lost_a_frame_is_closed_half_a_period_after_its_first() {
        let mut assembler = SampleAssembler::new();
        assert_eq!(assembler.closes_at(PERIOD), None, "nothing in progress");
        for g in 0..4 {
            put(&mut assembler, 0, g, 100 + u16::from(g));
        }
        assert_eq!(assembler.closes_at(PERIOD), None, "a whole sample is out");
        // Sample 1 loses group 2; nothing follows it.
        for g in [0, 1, 3] {
            assert_eq!(put(&mut assembler, 1, g, 200), None);
        }
        let due = Instant::from_millis(30);
        assert_eq!(assembler.closes_at(PERIOD), Some(due));
        let early = Instant::from_micros(29_999);
        assert_eq!(assembler.close(early, PERIOD), None, "not yet");
        let Some(Assembled::Sample(sample)) = assembler.close(due, PERIOD) else {
            panic!("closed at its deadline, filled");
        };
        assert_eq!(sample.counter, c(1));
        assert_eq!(sample.filled, Some(FilledGroup { group: 2, age: 1 }));
        assert_eq!(sample.counts[8..12], [102; 4], "group 2's last reading");
        assert_eq!(sample.counts[0..4], [200; 4]);
        assert_eq!(assembler.closes_at(PERIOD), None);
        assert_eq!(
            assembler.close(Instant::from_millis(50), PERIOD),
            None,
            "once"
        );
        // Sample 2 with two groups: closed as a partial sample.
        put_any(&mut assembler, 2, 0, 300);
        put_any(&mut assembler, 2, 1, 300);
        let Some(Assembled::Partial(partial)) = assembler.close(Instant::from_millis(60), PERIOD)
        else {
            panic!("two groups lost: partial");
        };
        assert_eq!(partial.ages, [0, 0, 2, 1]);
        assert_eq!(assembler.closes_at(PERIOD), None);
    }

    #[test]
    fn completes_with_four_frames_of_one_counter() {
        let mut assembler = SampleAssembler::new();
        assert_eq!(put(&mut assembler, 1, 0, 10), None);
        assert_eq!(put(&mut assembler, 1, 1, 11), None);
        assert_eq!(put(&mut assembler, 1, 3, 13), None);
        let sample = put(&mut assembler, 1, 2, 12).unwrap();
        assert_eq!(sample.filled, None);
        assert_eq!(sample.counts[0], 10);
        assert_eq!(sample.counts[15], 13);
        assert_eq!(put(&mut assembler, 1, 2, 12), None, "starts empty again");
    }

    #[test]
    fn two_missing_groups_make_a_partial_sample() {
        let mut assembler = SampleAssembler::new();
        for g in 0..4 {
            put(&mut assembler, 1, g, 10 + u16::from(g));
        }
        assert_eq!(put(&mut assembler, 2, 0, 20), None);
        assert_eq!(put(&mut assembler, 2, 1, 21), None);
        // Groups 2 and 3 of sample 2 were lost: sample 3's first frame
        // hands it out partial, filled from sample 1.
        let Some(Assembled::Partial(partial)) = put_any(&mut assembler, 3, 3, 33) else {
            panic!("a partial sample");
        };
        assert_eq!(partial.counter, c(2));
        assert_eq!(partial.ages, [0, 0, 1, 1]);
        let expected: [u16; CHANNELS] = core::array::from_fn(|ch| {
            let g = (ch / 4) as u16;
            if g < 2 { 20 + g } else { 10 + g }
        });
        assert_eq!(partial.counts, expected);
        assert_eq!(put(&mut assembler, 3, 0, 30), None);
        assert_eq!(put(&mut assembler, 3, 1, 31), None);
        let counts = put(&mut assembler, 3, 2, 32).unwrap().counts;
        assert_eq!(counts[0], 30);
        assert_eq!(counts[15], 33);
    }

    #[test]
    fn a_sample_sixteen_periods_later_is_not_mixed_with_the_one_in_progress() {
        let mut assembler = SampleAssembler::new();
        for g in 0..4 {
            put(&mut assembler, 1, g, 10 + u16::from(g));
        }
        // Sample 2 keeps only group 0; samples 3-17 are lost; sample 18 has
        // sample 2's counter and keeps groups 1-3.
        assert_eq!(put(&mut assembler, 2, 0, 20), None);
        let Some(Assembled::Partial(two)) = put_any(&mut assembler, 18, 1, 181) else {
            panic!("sample 2 handed out partial when sample 18 begins");
        };
        assert_eq!(two.counter, c(2));
        assert_eq!(two.ages, [0, 1, 1, 1]);
        assert_eq!(two.counts[0], 20);
        assert_eq!(two.counts[4], 11, "group 1 from sample 1, not 18");
        assert_eq!(put(&mut assembler, 18, 2, 182), None);
        assert_eq!(put(&mut assembler, 18, 3, 183), None);
        // Sample 19's first frame completes 18 with group 0 of sample 2,
        // 16 periods old: within the fill's limit, and said so.
        let eighteen = put(&mut assembler, 19, 0, 190).unwrap();
        assert_eq!(eighteen.filled, Some(FilledGroup { group: 0, age: 16 }));
        assert_eq!(eighteen.counts[0], 20);
        assert_eq!(
            &eighteen.counts[4..],
            &[181, 181, 181, 181, 182, 182, 182, 182, 183, 183, 183, 183]
        );
        // Within a sample, frames a few milliseconds apart are one sample.
        let mut assembler = SampleAssembler::new();
        let at = |ms| Instant::from_millis(ms);
        for (g, ms) in [(0, 40), (1, 41), (2, 45), (3, 49)] {
            let out = assembler.insert(at(ms), PERIOD, c(2), &frame(g, 5));
            assert_eq!(out.is_some(), g == 3);
        }
    }

    #[test]
    fn a_partial_sample_counts_its_lost_groups_ages() {
        let mut assembler = SampleAssembler::new();
        for g in 0..3 {
            put(&mut assembler, 1, g, 10);
        }
        // Group 3 never came, group 2 is lost from sample 2 on: sample 20
        // lacks both (group 2 last read 19 periods before, past the fill's
        // limit, which a partial sample does not need).
        for k in 2u32..=19 {
            for g in 0..2 {
                put_any(&mut assembler, k, g, 10);
            }
        }
        put_any(&mut assembler, 20, 0, 20);
        put_any(&mut assembler, 20, 1, 21);
        let Some(Assembled::Partial(partial)) = put_any(&mut assembler, 21, 0, 10) else {
            panic!("a partial sample");
        };
        assert_eq!(partial.ages, [0, 0, 19, u8::MAX]);
        assert_eq!(
            &partial.counts[..12],
            &[20, 20, 20, 20, 21, 21, 21, 21, 10, 10, 10, 10]
        );
        assert_eq!(&partial.counts[12..], &[0; 4]);
    }

    #[test]
    fn one_missing_group_is_filled_from_its_last_reading_when_the_next_sample_starts() {
        let mut assembler = SampleAssembler::new();
        for g in 0..4 {
            put(&mut assembler, 1, g, 10 + u16::from(g));
        }
        // Sample 2 loses group 2.
        for g in [0, 1, 3] {
            assert_eq!(put(&mut assembler, 2, g, 20 + u16::from(g)), None);
        }
        let filled = put(&mut assembler, 3, 0, 30).unwrap();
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
        assert_eq!(put(&mut assembler, 3, 1, 31), None);
        assert_eq!(put(&mut assembler, 3, 2, 32), None);
        let next = put(&mut assembler, 3, 3, 33);
        assert_eq!(
            next,
            whole(3, core::array::from_fn(|ch| 30 + (ch / 4) as u16))
        );
    }

    #[test]
    fn a_reading_older_than_the_limit_does_not_fill_though_the_counter_wrapped() {
        let mut assembler = SampleAssembler::new();
        for g in 0..4 {
            put(&mut assembler, 1, g, 10);
        }
        // Group 3 is lost from sample 2 on: sample j is completed (or not)
        // by sample j + 1's first frame, with sample 1's reading, j - 1
        // periods old. From sample 17 on the counter has wrapped: its
        // difference alone would make the reading look 0, 1, ... old.
        let mut filled = 0;
        for k in 2u32..=24 {
            let completed = put(&mut assembler, k, 0, 10);
            let j = k - 1;
            if j >= 2 {
                let age = u8::try_from(j - 1).unwrap();
                let expected = (age <= MAX_FILL_AGE).then_some(FilledGroup { group: 3, age });
                assert_eq!(completed.and_then(|s| s.filled), expected, "sample {j}");
                filled += usize::from(expected.is_some());
            }
            for g in 1..3 {
                assert_eq!(put(&mut assembler, k, g, 10), None);
            }
        }
        assert_eq!(filled, usize::from(MAX_FILL_AGE));
    }

    #[test]
    fn periods_come_from_the_counter_and_its_wraps_from_the_clock() {
        let period = PERIOD;
        let ms = Duration::from_millis;
        assert_eq!(periods_between(1, ms(20), period), 1);
        // Arrival jitter of up to 8 periods does not move the count.
        assert_eq!(periods_between(3, ms(0), period), 3);
        assert_eq!(periods_between(3, ms(200), period), 3);
        assert_eq!(periods_between(3, ms(240), period), 19);
        assert_eq!(periods_between(0, ms(320), period), 16);
        assert_eq!(periods_between(1, ms(340), period), 17);
        assert_eq!(periods_between(15, ms(20 * 47), period), 47);
        assert_eq!(
            periods_between(15, Duration::from_micros(u64::MAX), period),
            u32::MAX
        );
        // A zero period is taken for one microsecond, never a division by
        // zero.
        assert_eq!(periods_between(2, ms(1), Duration::ZERO), 994);
    }

    #[test]
    fn the_clock_tells_a_jump_ahead_from_a_late_frame() {
        let ms = Duration::from_millis;
        // Nine periods since the stream's last frame, counter nine ahead:
        // eight frames were lost.
        assert!(clock_agrees(9, ms(180), PERIOD));
        assert!(clock_agrees(9, ms(195), PERIOD));
        assert!(clock_agrees(9, ms(165), PERIOD));
        // Twenty-five periods: the counter wrapped once.
        assert!(clock_agrees(9, ms(500), PERIOD));
        // Nine ahead modulo 16 but one period later: a frame seven samples
        // old, arriving late.
        assert!(!clock_agrees(9, ms(20), PERIOD));
        assert!(!clock_agrees(9, ms(0), PERIOD));
        assert!(!clock_agrees(12, ms(180), PERIOD));
    }

    #[test]
    fn a_group_never_seen_cannot_fill() {
        let mut assembler = SampleAssembler::new();
        for g in 0..3 {
            put(&mut assembler, 1, g, 10);
        }
        assert_eq!(put(&mut assembler, 2, 0, 20), None);
    }
}
