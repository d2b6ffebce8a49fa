//! The potentiometer input: E2E supervision of the stream, samples joined
//! from their four frames, calibrated, checked channel by channel, and
//! handed to the exoskeleton mode.

use super::assembler::periods_between;
use super::mode::ModeState;
use super::outbox::Outbox;
use super::{Assembled, Controller, PartialSample};
use crate::CanFrame;
use crate::acquisition::ChannelFault;
use crate::cost::Stage;
use crate::e2e::{AliveCounter, CheckStatus, SupervisionState};
use crate::posture::Posture;
use crate::time::Instant;
use crate::wire::{
    CHANNELS, CHANNELS_PER_POT_FRAME, FINGERS, FaultCode, JOINTS_PER_FINGER, JointCommand,
    MessageKind, Mode, PotSamples,
};

impl Controller {
    /// Sample periods from the last accepted sample to the one of
    /// `counter`, received at `now`: the alive counter's steps (1 unless
    /// samples were lost), plus the counter's 16 as often as the time
    /// since the last sample says it wrapped (a gap of 16 periods or more,
    /// the input stale). A sample completed late, by the next one's first
    /// frame or its closing, is counted by its counter. At least 1, at most
    /// 255.
    fn periods_since_last_sample(&mut self, now: Instant, counter: AliveCounter) -> u8 {
        let Some((last, at)) = self.last_sample_counter.replace((counter, now)) else {
            return 1;
        };
        let periods = periods_between(
            counter.delta_from(last),
            now - at,
            self.config.sample_period,
        );
        u8::try_from(periods.clamp(1, 255)).unwrap_or(u8::MAX)
    }

    /// Feeds one check of the potentiometer stream to its E2E state
    /// machine; true when the stream is valid (its frame may be used). On
    /// leaving `Valid` an `input-invalid` fault names the frame that tipped
    /// it; while invalid, samples are dropped, so the input goes stale
    /// (three periods) and the last measured posture is held.
    pub(super) fn supervise<const N: usize>(
        &mut self,
        now: Instant,
        status: CheckStatus,
        frame: &CanFrame,
        outbox: &mut Outbox<N>,
    ) -> bool {
        let valid = self.pot_supervision.check(status) == SupervisionState::Valid;
        if !valid
            && !self.input_invalid
            && self.pot_supervision.state() == SupervisionState::Invalid
        {
            self.input_invalid = true;
            // The heartbeat carries the new condition in this same step.
            self.next_heartbeat_at = Some(now);
            let id = embedded_can::Frame::id(frame);
            let raw = match id {
                embedded_can::Id::Standard(s) => s.as_raw(),
                embedded_can::Id::Extended(_) => 0,
            };
            self.send_fault(FaultCode::InputInvalid, 0, raw, outbox);
        }
        if valid {
            self.input_invalid = false;
        }
        self.statistics.frames_untrusted = self
            .statistics
            .frames_untrusted
            .wrapping_add(u32::from(!valid));
        valid
    }

    /// One potentiometer frame; on the last of a sample, the sample; on
    /// the first of a sample after one that lost a single frame, that
    /// sample, its lost group filled from its last reading
    /// ([`SampleAssembler`](super::SampleAssembler)): the group's finger is
    /// commanded flagged held, its channels are not counted towards the
    /// stuck test, and the pose frames carry the reading's age.
    pub(super) fn accept_pot_frame<const N: usize>(
        &mut self,
        now: Instant,
        counter: AliveCounter,
        samples: &PotSamples,
        outbox: &mut Outbox<N>,
    ) {
        if let Some(assembled) =
            self.assembler
                .insert(now, self.config.sample_period, counter, samples)
        {
            self.accept_assembled(now, &assembled, outbox);
        }
    }

    /// The sample in progress, closed at `now` if its deadline has passed
    /// ([`SampleAssembler::close`](super::SampleAssembler::close)): a
    /// sample that lost a frame is answered half a period after its first
    /// frame at the latest, not when the next sample's first frame comes
    /// (after a burst of losses, many periods later, or never).
    pub(super) fn close_sample<const N: usize>(&mut self, now: Instant, outbox: &mut Outbox<N>) {
        if let Some(closed) = self.assembler.close(now, self.config.sample_period) {
            self.accept_assembled(now, &closed, outbox);
        }
    }

    /// What the assembler handed out at `now`: a sample (whole or filled)
    /// or a partial one. Out of line: its two callers, a frame and a
    /// closing deadline, share one copy (inlined in both it would cost
    /// 3.7 KB of flash).
    #[inline(never)]
    fn accept_assembled<const N: usize>(
        &mut self,
        now: Instant,
        assembled: &Assembled,
        outbox: &mut Outbox<N>,
    ) {
        let sample = match assembled {
            Assembled::Sample(sample) => sample,
            Assembled::Partial(partial) => {
                self.accept_partial_sample(now, partial, outbox);
                return;
            }
        };
        let counts = &sample.counts;
        let filled = sample.filled;
        let periods = self.periods_since_last_sample(now, sample.counter);
        if filled.is_some() {
            self.statistics.samples_filled = self.statistics.samples_filled.wrapping_add(1);
        }
        let fresh: [bool; CHANNELS] = core::array::from_fn(|channel| {
            filled.is_none_or(|f| usize::from(f.group) != channel / CHANNELS_PER_POT_FRAME)
        });
        self.period_ends = Some(self.mode()).filter(|&m| m != Mode::Profile);
        if let Some(done) = self.calibrator.feed(counts, &self.config.jig) {
            self.finish_capture(done, outbox);
        }
        let calibration = self.meter.start();
        self.plausibility
            .set_range_test(!self.calibrator.in_progress());
        let angles = self.config.calibration.posture(counts).channels();
        let faults = self
            .plausibility
            .check_fresh(counts, &angles, &self.config.limits, &fresh);
        self.meter.stop(Stage::Calibration, calibration);
        let mut used = angles;
        // A filled group is its finger's last reading: held, as a faulty
        // channel's last good angle is.
        let mut held: [bool; FINGERS] =
            core::array::from_fn(|finger| filled.is_some_and(|f| usize::from(f.group) == finger));
        let mut usable = [true; FINGERS];
        let mut onsets = [None; CHANNELS];
        let mut previous_faults = self.channel_faults;
        let mut last_good = self.last_good;
        for (channel, ((angle, fault), ((previous, good), onset))) in (0u8..).zip(
            used.iter_mut().zip(faults).zip(
                previous_faults
                    .iter_mut()
                    .zip(last_good.iter_mut())
                    .zip(onsets.iter_mut()),
            ),
        ) {
            let finger = usize::from(channel) / JOINTS_PER_FINGER;
            match fault {
                None => *good = Some(*angle),
                Some(kind) => {
                    // Never used as if it were good: the last good angle, or
                    // no command for the finger until there is one.
                    match *good {
                        Some(last) => *angle = last,
                        None => {
                            if let Some(u) = usable.get_mut(finger) {
                                *u = false;
                            }
                        }
                    }
                    if let Some(h) = held.get_mut(finger) {
                        *h = true;
                    }
                    if *previous != Some(kind) {
                        *onset = Some(kind);
                    }
                }
            }
            *previous = fault;
        }
        self.channel_faults = previous_faults;
        self.last_good = last_good;
        for (channel, onset) in (0u8..).zip(onsets) {
            let Some(kind) = onset else { continue };
            let code = match kind {
                ChannelFault::WiperOpenOrShorted => FaultCode::SensorOpenOrShorted,
                ChannelFault::OutOfRange => FaultCode::SensorOutOfRange,
                ChannelFault::Stuck => FaultCode::SensorStuck,
            };
            // The heartbeat carries the new condition in this same step.
            self.next_heartbeat_at = Some(now);
            self.send_fault(
                code,
                channel,
                MessageKind::PotSamples(channel / 4).can_id(self.config.node),
                outbox,
            );
        }
        let posture = Posture::from_channels(used);
        // The posture the hold repeated, for the way back from it.
        let held_posture = self.commanded_posture();
        self.measured = Some(posture);
        self.statistics.samples_accepted = self.statistics.samples_accepted.wrapping_add(1);
        let ModeState::Exoskeleton(exoskeleton) = &mut self.mode else {
            return;
        };
        exoskeleton.last_sample_at = Some(now);
        if core::mem::take(&mut exoskeleton.stale) {
            self.send_fault(FaultCode::ErrorReset, 0, 0, outbox);
            if let Some(from) = held_posture {
                self.start_return(&from, &posture);
            }
        }
        // On the way back from a hold, the limited posture; the measured
        // one once they meet.
        let (commanded, limited) = self.on_the_way_back(&posture);
        for (finger, angles) in (0u8..).zip(commanded.angles.iter()).take(FINGERS) {
            let index = usize::from(finger);
            if !usable.get(index).copied().unwrap_or(false) {
                continue;
            }
            let held = held.get(index).copied().unwrap_or(true);
            if let Some(command) = JointCommand::from_angles(finger, held, *angles) {
                self.send(&command.with_limited(limited).into(), outbox);
            }
        }
        // Thumb, index and middle: tracked only when none of their twelve
        // channels is faulty.
        let tracking_usable = faults.iter().take(12).all(Option::is_none);
        let ages = core::array::from_fn(|finger| {
            filled
                .filter(|f| usize::from(f.group) == finger)
                .map_or(0, |f| f.age)
        });
        self.grasp_sample(&posture, tracking_usable, ages, false, periods, outbox);
    }

    /// A sample that lost two or three frames: nothing is commanded and no
    /// channel state moves (the stuck test, the faults, the exoskeleton's
    /// timeout are the whole samples'), but the grasp tracker takes the
    /// fingers that came into its reading window, and answers when the
    /// window supports the sample it describes. The channels that came are
    /// checked as a whole sample's are (on a copy of the monitor), and a
    /// fault among the tracked ones, theirs now or any standing, leaves the
    /// sample out.
    fn accept_partial_sample<const N: usize>(
        &mut self,
        now: Instant,
        partial: &PartialSample,
        outbox: &mut Outbox<N>,
    ) {
        let periods = self.periods_since_last_sample(now, partial.counter);
        self.statistics.samples_partial = self.statistics.samples_partial.wrapping_add(1);
        // A sample's handling, metered as a step of its own as a whole
        // sample's is.
        self.period_ends = Some(self.mode()).filter(|&m| m != Mode::Profile);
        let calibration = self.meter.start();
        let angles = self.config.calibration.posture(&partial.counts).channels();
        let fresh: [bool; CHANNELS] = core::array::from_fn(|channel| {
            partial
                .ages
                .get(channel / CHANNELS_PER_POT_FRAME)
                .is_some_and(|age| *age == 0)
        });
        let mut probe = self.plausibility;
        let faults = probe.check_fresh(&partial.counts, &angles, &self.config.limits, &fresh);
        self.meter.stop(Stage::Calibration, calibration);
        let usable = (faults.iter().zip(&fresh).zip(&self.channel_faults))
            .take(12)
            .all(|((now, fresh), standing)| (!fresh || now.is_none()) && standing.is_none());
        let posture = Posture::from_channels(angles);
        let ages = core::array::from_fn(|finger| partial.ages.get(finger).copied().unwrap_or(0));
        self.grasp_sample(&posture, usable, ages, true, periods, outbox);
    }
}
