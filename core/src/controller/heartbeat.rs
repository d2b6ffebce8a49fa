//! The timers: the profile tick, the closing of a sample that lost a
//! frame, the input timeout and hold, and the heartbeat; and [`Controller::poll_at`], the next instant any of them is
//! due.

use super::Controller;
use super::outbox::Outbox;
use crate::time::Instant;
use crate::wire::{FaultFlags, Status};

impl Controller {
    /// Runs every timer due at `now`, in a fixed order: the profile tick,
    /// the sample in progress's closing, the input timeout and hold, the
    /// heartbeat.
    pub(super) fn timers<const N: usize>(&mut self, now: Instant, outbox: &mut Outbox<N>) {
        self.profile_timers(now, outbox);
        self.close_sample(now, outbox);
        self.exoskeleton_timers(now, outbox);
        self.heartbeat(now, outbox);
    }

    /// The next instant at which [`Controller::poll`] has something to do,
    /// if no frame arrives before it: the heartbeat, the profile tick in
    /// profile mode, the closing of a sample whose frames have not all come
    /// ([`SampleAssembler::closes_at`](super::SampleAssembler::closes_at)),
    /// the input timeout or the next hold in exoskeleton mode. An instant at or before `now` means "poll now". A loop that
    /// polls at this instant (and on every frame) sends the frames a loop
    /// polling every millisecond sends, in the same order, with each timer
    /// on its instant instead of up to a millisecond late (a property test
    /// checks it with frames on a 10 ms grid).
    pub fn poll_at(&self, now: Instant) -> Instant {
        let heartbeat = self.next_heartbeat_at.unwrap_or(now);
        [
            self.profile_deadline(),
            self.assembler.closes_at(self.config.sample_period),
            self.exoskeleton_deadline(),
        ]
        .into_iter()
        .flatten()
        .fold(heartbeat, Instant::min)
    }

    /// A `Status` frame every heartbeat period, starting at the first poll;
    /// a new fault condition brings it forward to the same step.
    fn heartbeat<const N: usize>(&mut self, now: Instant, outbox: &mut Outbox<N>) {
        let due = *self.next_heartbeat_at.get_or_insert(now);
        if now >= due {
            let status = Status {
                mode: self.mode(),
                faults: self.faults(),
                samples_accepted: self.statistics.samples_accepted as u16,
                frames_rejected: self.statistics.frames_rejected as u16,
            };
            if self.send(&status.into(), outbox) {
                self.reported = FaultFlags::NONE;
                self.reported_codes = 0;
                self.watchdog_heartbeats = self.watchdog_heartbeats.saturating_sub(1);
            }
            let next = due + self.config.heartbeat_period;
            self.next_heartbeat_at = Some(if next > now {
                next
            } else {
                now + self.config.heartbeat_period
            });
        }
    }
}
