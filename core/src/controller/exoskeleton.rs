//! [`Mode::Exoskeleton`]: the measured posture commanded every sample, the
//! hold when the input goes stale, and the limited way back from it.

use super::Controller;
use super::mode::ModeState;
use super::outbox::Outbox;
use super::recovery::PostureReturn;
use crate::posture::Posture;
use crate::time::Instant;
use crate::wire::{FINGERS, FaultCode, JointCommand, MessageKind, Mode};

impl Controller {
    /// Starts the way back from the held posture `from` to the measured
    /// `to`. Out of line, as [`Controller::on_the_way_back`]: the return's
    /// state is over a kilobyte, and inlined its temporaries would sit in
    /// the sample's frame under the tracker's.
    #[inline(never)]
    pub(super) fn start_return(&mut self, from: &Posture, to: &Posture) {
        let limits = self
            .config
            .return_limits
            .per_sample(self.config.sample_period);
        if let Some(exoskeleton) = self.mode.exoskeleton() {
            exoskeleton
                .returning
                .get_or_insert(PostureReturn::AT_REST)
                .begin(&from.channels(), &to.channels(), limits);
        }
    }

    /// The posture to command for the measured `posture`, and whether it is
    /// on the limited way back; a limited posture is remembered as the last
    /// commanded one (what a new hold repeats).
    #[inline(never)]
    pub(super) fn on_the_way_back(&mut self, posture: &Posture) -> (Posture, bool) {
        let Some(exoskeleton) = self.mode.exoskeleton() else {
            return (*posture, false);
        };
        let (commanded, limited) = match exoskeleton.returning.as_mut() {
            Some(way) if way.underway() => {
                let (angles, arrived) = way.step(&posture.channels());
                (Posture::from_channels(angles), !arrived)
            }
            _ => (*posture, false),
        };
        exoskeleton.last_commanded = limited.then_some(commanded);
        (commanded, limited)
    }

    /// What the controller last commanded: the measured posture, or on the
    /// way back from a hold the limited one.
    pub(super) fn commanded_posture(&self) -> Option<Posture> {
        match &self.mode {
            ModeState::Exoskeleton(exoskeleton) => exoskeleton.last_commanded.or(self.measured),
            _ => self.measured,
        }
    }

    /// The input timeout and the held posture: once a sample has been
    /// accepted, no complete sample within the timeout makes the input
    /// stale (one `input-timeout` fault), and the last commanded posture is
    /// re-sent, flagged held, every hold period until a sample arrives.
    pub(super) fn exoskeleton_timers<const N: usize>(
        &mut self,
        now: Instant,
        outbox: &mut Outbox<N>,
    ) {
        let (timeout, hold_period) = (self.config.input_timeout, self.config.hold_period);
        let Some(exoskeleton) = self.mode.exoskeleton() else {
            return;
        };
        let timed_out = !exoskeleton.stale
            && exoskeleton
                .last_sample_at
                .is_some_and(|last| now - last > timeout);
        if timed_out {
            exoskeleton.stale = true;
            exoskeleton.next_hold_at = now;
        }
        let hold_due = exoskeleton.stale && now >= exoskeleton.next_hold_at;
        if hold_due {
            exoskeleton.next_hold_at = now + hold_period;
        }
        if timed_out {
            self.send_fault(
                FaultCode::InputTimeout,
                0,
                MessageKind::PotSamples(0).can_id(self.config.node),
                outbox,
            );
        }
        if hold_due {
            // The hold is the work of a period without a sample: metered as
            // its step, not added to the next sample's.
            self.period_ends = Some(Mode::Exoskeleton);
        }
        if hold_due && let Some(posture) = self.commanded_posture() {
            self.command_held(&posture, outbox);
        }
    }

    /// When [`Controller::exoskeleton_timers`] next has something to do:
    /// the timeout of the last sample, or the next hold.
    pub(super) fn exoskeleton_deadline(&self) -> Option<Instant> {
        let ModeState::Exoskeleton(exoskeleton) = &self.mode else {
            return None;
        };
        if exoskeleton.stale {
            return Some(exoskeleton.next_hold_at);
        }
        // The timeout is `now - last > timeout`: the first instant after it.
        let last = exoskeleton.last_sample_at?;
        Some(last + self.config.input_timeout + crate::time::Duration::from_micros(1))
    }

    /// The four joint commands of a held `posture` ([`Mode::Exoskeleton`]).
    fn command_held<const N: usize>(&mut self, posture: &Posture, outbox: &mut Outbox<N>) {
        for (finger, angles) in (0u8..).zip(posture.angles.iter()).take(FINGERS) {
            if let Some(command) = JointCommand::from_angles(finger, true, *angles) {
                self.send(&command.into(), outbox);
            }
        }
    }
}
