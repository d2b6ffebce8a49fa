//! Frame dispatch: every received frame decoded once and handed to the
//! part of the controller it is for; protocol errors counted and reported.

use super::Controller;
use super::outbox::Outbox;
use crate::CanFrame;
use crate::cost::Stage;
use crate::e2e::CheckStatus;
use crate::time::Instant;
use crate::wire::{Error, FaultCode, Message, MessageKind, NodeId};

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

impl Controller {
    pub(super) fn handle<const N: usize>(
        &mut self,
        now: Instant,
        frame: &CanFrame,
        outbox: &mut Outbox<N>,
    ) {
        self.statistics.frames_received = self.statistics.frames_received.wrapping_add(1);
        let decode = self.meter.start();
        let decoded = self.decoder.decode(frame);
        self.meter.stop(Stage::Decode, decode);
        match decoded {
            Ok(decoded) => match decoded.message {
                Message::PotSamples(samples) => {
                    if self.supervise(now, CheckStatus::Ok, frame, outbox) {
                        self.accept_pot_frame(now, decoded.counter, &samples, outbox)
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
                if let Some(status) = pot_check(&error, self.config.node) {
                    self.supervise(now, status, frame, outbox);
                }
                self.reject(&error, outbox);
            }
        }
    }

    /// Counts a frame that failed to decode and reports the first of its
    /// fault code between two heartbeats; foreign traffic is only counted.
    fn reject<const N: usize>(&mut self, error: &Error, outbox: &mut Outbox<N>) {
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
        self.statistics.frames_rejected = self.statistics.frames_rejected.wrapping_add(1);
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
