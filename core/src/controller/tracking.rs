//! The grasp commands and the tracked pose, between the frames and the
//! [`GraspSession`](super::GraspSession) of [`Mode::Exoskeleton`].
//!
//! Without the `tracking` feature every grasp command is refused and the
//! contact heights and box dimensions are ignored.

use super::Controller;
use super::outbox::Outbox;
use crate::posture::Posture;
#[cfg(feature = "tracking")]
use crate::wire::{FaultCode, GraspOutcome, JOINTS_PER_FINGER};
use crate::wire::{GraspBox, GraspCommand, GraspHeights, MessageKind, Mode};

#[cfg(feature = "tracking")]
use super::grasp::{self, GraspEvent, PoseFrames};

impl Controller {
    /// The contact heights of the next initial grasp.
    pub(super) fn grasp_heights(&mut self, heights: &GraspHeights) {
        #[cfg(feature = "tracking")]
        if let Some(grasp) = self.grasp.as_mut() {
            grasp.set_heights(heights);
        }
        #[cfg(not(feature = "tracking"))]
        let _ = heights;
    }

    /// The known box dimensions of the next initial grasp.
    pub(super) fn grasp_box(&mut self, dims: &GraspBox) {
        #[cfg(feature = "tracking")]
        if let Some(grasp) = self.grasp.as_mut() {
            grasp.set_box(dims);
        }
        #[cfg(not(feature = "tracking"))]
        let _ = dims;
    }

    /// Starts or stops tracking; refused outside [`Mode::Exoskeleton`].
    pub(super) fn grasp_command<const N: usize>(
        &mut self,
        command: &GraspCommand,
        outbox: &mut Outbox<N>,
    ) {
        // The host moved on: a calibration left between its poses ends
        // (its range test back on).
        if command.action == crate::wire::GraspAction::Grasp {
            self.calibrator.cancel();
        }
        #[cfg(feature = "tracking")]
        {
            let exoskeleton = self.mode() == Mode::Exoskeleton;
            let answer = match self.grasp.as_mut() {
                Some(grasp) if exoskeleton => grasp.command(command),
                _ => Some(grasp::refused()),
            };
            if let Some(result) = answer {
                if result.outcome == GraspOutcome::Refused {
                    self.reject_command_from(MessageKind::GraspCommand, 0, outbox);
                }
                self.send(&result.into(), outbox);
            }
        }
        #[cfg(not(feature = "tracking"))]
        {
            let _ = (command, Mode::Exoskeleton);
            self.reject_command_from(MessageKind::GraspCommand, 0, outbox);
            self.send(&crate::wire::GraspResult::REFUSED.into(), outbox);
        }
    }

    /// One sample of the tracked grasp; `usable` is false when a channel of
    /// thumb, index or middle is faulty (the pose is then held); `ages` the
    /// age of the reading that stood in for each tracked finger whose frame
    /// was lost (0: it came), the oldest reported with the pose; `partial`
    /// when the sample lost two or three frames (the reading window takes
    /// it, and only its window answers); `periods` the sample periods since
    /// the last sample (1 unless samples were lost).
    pub(super) fn grasp_sample<const N: usize>(
        &mut self,
        posture: &Posture,
        usable: bool,
        ages: [u8; 3],
        partial: bool,
        periods: u8,
        outbox: &mut Outbox<N>,
    ) {
        let filled_age = ages.iter().copied().max().unwrap_or(0);
        #[cfg(feature = "tracking")]
        {
            let Some(grasp) = self.grasp.as_mut() else {
                return;
            };
            let angles: [f32; 12] = core::array::from_fn(|c| {
                let finger = posture.angles.get(c / JOINTS_PER_FINGER);
                let millideg = finger
                    .and_then(|f| f.get(c % JOINTS_PER_FINGER))
                    .map_or(0, |a| a.millidegrees());
                // Exact in f32 below 2^24 millidegrees.
                (millideg as f32) * (core::f32::consts::PI / 180_000.0)
            });
            match grasp.sample(angles, usable, ages, partial, periods, &mut self.meter) {
                GraspEvent::None => {}
                GraspEvent::Result(result) => {
                    if result.outcome == GraspOutcome::Refused {
                        self.reject_command_from(MessageKind::GraspCommand, 1, outbox);
                    }
                    self.send(&result.into(), outbox);
                }
                GraspEvent::Pose(mut frames) => {
                    frames.position.filled_age = filled_age;
                    self.send_pose(&frames, outbox);
                }
            }
        }
        #[cfg(not(feature = "tracking"))]
        let _ = (posture, usable, ages, partial, filled_age, periods, outbox);
    }

    /// The pose frames of one tracked sample; the first held pose of a run
    /// reports a `tracking-held` fault.
    #[cfg(feature = "tracking")]
    fn send_pose<const N: usize>(&mut self, frames: &PoseFrames, outbox: &mut Outbox<N>) {
        let held = frames.position.held;
        if held && !self.tracking_failures_reported {
            self.tracking_failures_reported = true;
            self.send_fault(
                FaultCode::TrackingHeld,
                0,
                MessageKind::ObjectPosition.can_id(self.config.node),
                outbox,
            );
        } else if !held && self.tracking_failures_reported {
            self.tracking_failures_reported = false;
        }
        self.send(&frames.position.into(), outbox);
        self.send(&frames.orientation.into(), outbox);
        for joints in frames.joints {
            self.send(&joints.into(), outbox);
        }
        if let Some(class) = frames.class {
            self.send(&class.into(), outbox);
        }
    }
}
