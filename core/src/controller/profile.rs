//! [`Mode::Profile`]: on every profile tick, one joint command per finger
//! from its radius profile (seed 000), or from the streamed grasp plan;
//! a plan being computed gets its period's share of background work.

use super::Controller;
use super::mode::ModeState;
use super::outbox::Outbox;
#[cfg(feature = "profile")]
use crate::time::Duration;
use crate::time::Instant;
#[cfg(feature = "profile")]
use crate::wire::{JointCommand, PROFILE_DURATION_UNIT_MS};
use crate::wire::{MessageKind, Mode, ProfileCommand};

#[cfg(feature = "profile")]
use crate::joint_model::RProfile;

/// A profile running on one finger.
#[cfg(feature = "profile")]
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct ActiveProfile {
    profile: RProfile<f32>,
    started: Instant,
}

impl Controller {
    /// The profile tick, when it is due: a new period's share for the plan
    /// being computed ([`Controller::work`]), then the joint commands.
    pub(super) fn profile_timers<const N: usize>(&mut self, now: Instant, outbox: &mut Outbox<N>) {
        let period = self.config.profile_period;
        let ModeState::Profile(profile) = &mut self.mode else {
            return;
        };
        if now < profile.next_tick_at {
            return;
        }
        profile.next_tick_at = profile.next_tick_at + period;
        if profile.next_tick_at <= now {
            profile.next_tick_at = now + period;
        }
        self.period_ends = Some(Mode::Profile);
        self.plan_period();
        self.command_profiles(now, outbox);
    }

    /// The next profile tick, in [`Mode::Profile`].
    pub(super) fn profile_deadline(&self) -> Option<Instant> {
        match &self.mode {
            ModeState::Profile(profile) => Some(profile.next_tick_at),
            _ => None,
        }
    }

    /// Checks a profile against the hand and starts it at `now`. A finger's
    /// profile is kept whatever the mode; profile mode plays it.
    pub(super) fn start_profile<const N: usize>(
        &mut self,
        now: Instant,
        command: &ProfileCommand,
        outbox: &mut Outbox<N>,
    ) {
        #[cfg(feature = "profile")]
        {
            let finger = usize::from(command.finger);
            let r_start = f32::from(command.r_start_decimm) / 10.0;
            let r_end = f32::from(command.r_end_decimm) / 10.0;
            let valid = self
                .config
                .hand
                .as_ref()
                .and_then(|hand| hand.fingers.get(finger))
                .is_some_and(|model| {
                    let interval = model.interval();
                    interval.contains(r_start)
                        && interval.contains(r_end)
                        && r_start > interval.min
                        && r_end > interval.min
                });
            if valid && let Some(slot) = self.profiles.get_mut(finger) {
                *slot = Some(ActiveProfile {
                    profile: RProfile::Shaped {
                        shape: command.shape,
                        r_start,
                        r_end,
                        duration: Duration::from_millis(
                            u64::from(command.duration_20ms) * PROFILE_DURATION_UNIT_MS,
                        ),
                    },
                    started: now,
                });
                // Profiles take over from a streamed plan.
                self.stop_plan();
                return;
            }
        }
        #[cfg(not(feature = "profile"))]
        let _ = now;
        self.reject_command_from(MessageKind::ProfileCommand, command.finger, outbox);
    }

    /// One joint command per finger from its profile (or the rest radius),
    /// or from the streamed grasp plan.
    fn command_profiles<const N: usize>(&mut self, now: Instant, outbox: &mut Outbox<N>) {
        if self.command_plan(outbox) {
            return;
        }
        #[cfg(feature = "profile")]
        {
            let Some(hand) = self.config.hand else {
                return;
            };
            for (finger, active) in (0u8..).zip(self.profiles) {
                let radii = match active {
                    Some(active) => hand.radii_at(&active.profile, now - active.started),
                    None => [hand.r_rest; 3],
                };
                let command = hand
                    .wire_angles(usize::from(finger), radii)
                    .ok()
                    .and_then(|angles| JointCommand::from_angles(finger, false, angles));
                match command {
                    Some(command) => {
                        self.send(&command.into(), outbox);
                    }
                    None => self.reject_command_from(MessageKind::ProfileCommand, finger, outbox),
                }
            }
        }
        #[cfg(not(feature = "profile"))]
        let _ = (now, outbox);
    }
}
