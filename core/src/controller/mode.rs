//! The mode states: one `enum`, so that what a mode keeps cannot outlive it.
//!
//! Switching modes replaces the whole state ([`Controller::select_mode`]):
//! the old mode's exit action runs (a stale input is reset, tracking
//! stops), and the new mode starts from its own constructor. Nothing is
//! cleared by hand.

use super::Controller;
use super::outbox::Outbox;
use super::recovery::PostureReturn;
use crate::posture::Posture;
use crate::time::Instant;
use crate::wire::{FaultCode, Mode};

#[cfg(feature = "planner")]
use super::planning::PlanState;

/// What the current mode keeps.
#[allow(
    clippy::large_enum_variant,
    reason = "no heap to box into: the controller lives in static memory, sized for its largest state"
)]
#[derive(Clone, Debug)]
pub(super) enum ModeState {
    /// Nothing is commanded.
    Idle,
    /// The measured posture is commanded, held when the input goes stale.
    Exoskeleton(Exoskeleton),
    /// Profiles (and plans) are streamed on the profile tick.
    Profile(Profile),
}

/// [`Mode::Exoskeleton`]'s input supervision and the way back from a hold.
#[derive(Clone, Debug)]
pub(super) struct Exoskeleton {
    /// When the last complete sample was accepted in this mode.
    pub(super) last_sample_at: Option<Instant>,
    /// No complete sample within the input timeout: the posture is held.
    pub(super) stale: bool,
    /// The next re-sending of the held posture.
    pub(super) next_hold_at: Instant,
    /// The limited way back from a hold to the measured posture: `None`
    /// until the mode's first hold ends (the mode's state is built on every
    /// change, and this part of it is two kilobytes), then begun in place
    /// at each.
    pub(super) returning: Option<PostureReturn>,
    /// The last commanded posture while it is not the measured one (on the
    /// way back from a hold): what a new hold repeats.
    pub(super) last_commanded: Option<Posture>,
}

/// [`Mode::Profile`]'s tick and the plan it streams.
#[derive(Clone, Debug)]
pub(super) struct Profile {
    /// The next profile tick.
    pub(super) next_tick_at: Instant,
    /// A plan being computed or streamed.
    #[cfg(feature = "planner")]
    pub(super) plan: PlanState,
}

impl ModeState {
    /// True while a plan is computed, or streamed and not yet closed (its
    /// hold of the final posture after `duration` is no longer a plan in
    /// progress); `period` is the profile tick.
    pub(super) fn planning(&self, period: crate::time::Duration) -> bool {
        match self {
            #[cfg(feature = "planner")]
            ModeState::Profile(profile) => match &profile.plan {
                PlanState::None => false,
                PlanState::Planning { .. } => true,
                PlanState::Streaming(stream) => stream.moving(period.total_micros() as f32 * 1e-6),
            },
            _ => {
                let _ = period;
                false
            }
        }
    }

    /// The state `mode` starts in at `now`.
    pub(super) const fn start(mode: Mode, now: Instant) -> Self {
        match mode {
            Mode::Idle => ModeState::Idle,
            Mode::Exoskeleton => ModeState::Exoskeleton(Exoskeleton {
                last_sample_at: None,
                stale: false,
                next_hold_at: Instant::ZERO,
                returning: None,
                last_commanded: None,
            }),
            Mode::Profile => ModeState::Profile(Profile {
                next_tick_at: now,
                #[cfg(feature = "planner")]
                plan: PlanState::None,
            }),
        }
    }

    /// The mode on the wire.
    pub(super) const fn mode(&self) -> Mode {
        match self {
            ModeState::Idle => Mode::Idle,
            ModeState::Exoskeleton(_) => Mode::Exoskeleton,
            ModeState::Profile(_) => Mode::Profile,
        }
    }

    /// The exoskeleton's state, in that mode.
    pub(super) fn exoskeleton(&mut self) -> Option<&mut Exoskeleton> {
        match self {
            ModeState::Exoskeleton(state) => Some(state),
            _ => None,
        }
    }

    /// True while the exoskeleton's input is stale.
    pub(super) const fn stale(&self) -> bool {
        matches!(
            self,
            ModeState::Exoskeleton(Exoskeleton { stale: true, .. })
        )
    }
}

impl Controller {
    /// Leaves the current mode for `mode` at `now`. Out of line: the mode
    /// states are kilobytes, and their temporaries must not sit in a
    /// caller's frame.
    #[inline(never)]
    pub(super) fn select_mode<const N: usize>(
        &mut self,
        now: Instant,
        mode: Mode,
        outbox: &mut Outbox<N>,
    ) {
        if mode == self.mode() {
            return;
        }
        // A calibration in progress, between its poses or capturing, ends
        // with the mode it was made in.
        self.calibrator.cancel();
        let left = core::mem::replace(&mut self.mode, ModeState::start(mode, now));

        if let ModeState::Exoskeleton(exoskeleton) = left {
            #[cfg(feature = "tracking")]
            if let Some(grasp) = self.grasp.as_mut() {
                grasp.stop();
            }
            if exoskeleton.stale {
                self.send_fault(FaultCode::ErrorReset, 0, 0, outbox);
            }
        }
    }
}
