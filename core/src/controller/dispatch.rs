//! Frame dispatch: every received frame decoded once and handed to the
//! part of the controller it is for; protocol errors counted and reported.

use super::Controller;
use super::assembler::{clock_agrees, periods_between};
use super::outbox::Outbox;
use crate::CanFrame;
use crate::cost::Stage;
use crate::e2e::{AliveCounter, CheckStatus};
use crate::time::Instant;
use crate::wire::{Error, FaultCode, Message, MessageKind, NodeId, PotSamples};

/// The supervision check of a potentiometer frame that failed to decode;
/// `None` for any other stream's frame.
fn pot_check(error: &Error, node: NodeId) -> Option<CheckStatus> {
    let pot = (0..4u8).any(|g| MessageKind::PotSamples(g).can_id(node) == error.id());
    if !pot {
        return None;
    }
    Some(match error {
        Error::CounterRepeated { .. } => CheckStatus::Repeated,
        Error::CounterJump { .. } => CheckStatus::WrongSequence,
        Error::WrongLength { .. }
        | Error::BadCrc { .. }
        | Error::ReservedBits { .. }
        | Error::OutOfRange { .. } => CheckStatus::Error,
        Error::ExtendedId { .. }
        | Error::RemoteFrame { .. }
        | Error::UnknownId { .. }
        | Error::OtherNode { .. } => {
            return None;
        }
    })
}

/// The largest counter jump of a potentiometer frame whose data are used
/// (while its stream's supervision is valid) on the counter alone: half
/// the 4-bit counter's range, so a jump ahead after lost frames. A larger
/// one may be an old frame arriving late: it is used when the clock agrees
/// that as many periods passed since the group's last frame
/// ([`clock_agrees`]).
pub const MAX_USED_JUMP: u8 = 7;

impl Controller {
    /// One received frame, decoded and dispatched; a potentiometer frame
    /// whose data are to be used is handed back, for the caller to give to
    /// the sample assembler once this frame (every other message's
    /// handling) is off the stack: the sample's handling, and the tracking
    /// step under it, then sit on the caller's frame alone.
    #[inline(never)]
    pub(super) fn handle<const N: usize>(
        &mut self,
        now: Instant,
        frame: &CanFrame,
        outbox: &mut Outbox<N>,
    ) -> Option<(PotSamples, AliveCounter)> {
        self.statistics.frames_received = self.statistics.frames_received.wrapping_add(1);
        let decode = self.meter.start();
        let decoded = self.decoder.decode(frame);
        self.meter.stop(Stage::Decode, decode);
        // The potentiometer frame to use, if any.
        let mut pot_frame = None;
        match decoded {
            Ok(decoded) => match decoded.message {
                Message::PotSamples(samples) => {
                    if self.supervise(now, CheckStatus::Ok, frame, outbox) {
                        pot_frame = Some((samples, decoded.counter));
                    }
                }
                Message::ModeCommand(command) => self.select_mode(now, command.mode, outbox),
                Message::ProfileCommand(command) => self.start_profile(now, &command, outbox),
                Message::CalibrationCommand(command) => self.calibration_step(&command, outbox),
                Message::GraspHeights(heights) => self.grasp_heights(&heights),
                Message::GraspBox(dims) => self.grasp_box(&dims),
                Message::GraspCommand(command) => self.grasp_command(&command, outbox),
                Message::PlanRequest(request) => self.plan_grasp(&request, outbox),
                Message::CostRequest(request) => self.cost_request(&request, outbox),
                Message::SettingRequest(request) => self.setting_request(&request, outbox),
                // Another node's output: not addressed to this controller.
                Message::JointCommand(_)
                | Message::Status(_)
                | Message::Fault(_)
                | Message::CalibrationResult(_)
                | Message::GraspResult(_)
                | Message::ObjectPosition(_)
                | Message::ObjectOrientation(_)
                | Message::SolvedJoints(_)
                | Message::PlanResult(_)
                | Message::GraspClass(_)
                | Message::StageCostReport(_)
                | Message::StageTotalReport(_)
                | Message::Footprint(_)
                | Message::SettingResponse(_) => {
                    self.statistics.frames_ignored = self.statistics.frames_ignored.wrapping_add(1);
                }
            },
            Err(error) => {
                let trusted = pot_check(&error, self.config.node)
                    .is_some_and(|status| self.supervise(now, status, frame, outbox));
                // A counter that jumped ahead after lost frames is the
                // supervision's business: while the stream stays valid the
                // frame's data are fresh, and used (the jump still reported).
                // So is a repeated counter 16 periods (or a multiple) after
                // its group's last frame, by the clock: the four bits came
                // round over the lost frames.
                let jump = match error {
                    Error::CounterJump { delta, .. } => Some(delta),
                    Error::CounterRepeated { .. } => Some(0),
                    _ => None,
                };
                pot_frame = match jump
                    .filter(|_| trusted)
                    .and_then(|_| Message::parse(frame, self.config.node).ok())
                {
                    Some((Message::PotSamples(samples), counter))
                        if jump.is_some_and(|delta| {
                            self.jumped_ahead(now, delta, &samples, counter)
                        }) =>
                    {
                        Some((samples, counter))
                    }
                    _ => None,
                };
                self.reject(&error, pot_frame.is_none(), outbox);
            }
        }
        pot_frame
    }

    /// Whether a potentiometer frame whose counter jumped `delta` ahead
    /// (0: repeated) carries fresh data: a jump of 1 to [`MAX_USED_JUMP`],
    /// or one the clock confirms, counted from the last frame of its group
    /// that the assembler took; a repeated counter only when the clock
    /// says 16 periods or a multiple (a duplicate arrives within a period
    /// of the frame it repeats, and is dropped).
    fn jumped_ahead(
        &self,
        now: Instant,
        delta: u8,
        samples: &PotSamples,
        counter: AliveCounter,
    ) -> bool {
        (1..=MAX_USED_JUMP).contains(&delta)
            || self
                .assembler
                .last_frame(samples.group())
                .is_some_and(|(last, at)| {
                    let steps = counter.delta_from(last);
                    let period = self.config.sample_period;
                    periods_between(steps, now - at, period) > 0
                        && clock_agrees(steps, now - at, period)
                })
    }

    /// Counts a frame that failed to decode (`dropped`: its data are not
    /// used) and reports the first of its fault code between two
    /// heartbeats; foreign traffic is only counted.
    fn reject<const N: usize>(&mut self, error: &Error, dropped: bool, outbox: &mut Outbox<N>) {
        let code = match error {
            Error::ExtendedId { .. }
            | Error::RemoteFrame { .. }
            | Error::UnknownId { .. }
            | Error::OtherNode { .. } => {
                self.statistics.frames_ignored = self.statistics.frames_ignored.wrapping_add(1);
                return;
            }
            Error::WrongLength { .. } => FaultCode::LengthError,
            Error::BadCrc { .. } => FaultCode::CrcError,
            Error::ReservedBits { .. } => FaultCode::ReservedBits,
            Error::OutOfRange { .. } => FaultCode::ValueOutOfRange,
            Error::CounterRepeated { .. } | Error::CounterJump { .. } => FaultCode::SequenceError,
        };
        self.statistics.frames_rejected = self
            .statistics
            .frames_rejected
            .wrapping_add(u32::from(dropped));
        self.reported = self.reported.union(code.flag());
        let code_bit = 1u16 << code.index();
        if self.reported_codes & code_bit == 0 {
            self.reported_codes |= code_bit;
            let detail = match *error {
                Error::CounterJump { delta, .. } => delta,
                Error::WrongLength { found, .. } => found,
                _ => 0,
            };
            self.send_fault(code, detail, error.id(), outbox);
        }
    }
}
