//! Any handctl message: stateless `parse` and `emit`.

use super::{
    CalibrationCommand, CalibrationResult, E2ePayload, Error, Fault, GraspBox, GraspClassReport,
    GraspCommand, GraspHeights, GraspResult, JointCommand, MessageKind, ModeCommand,
    ObjectOrientation, ObjectPosition, PlanRequest, PlanResult, PotSamples, ProfileCommand,
    SolvedJoints, Status,
};
use super::{CostRequest, Footprint, StageCostReport, StageTotalReport};
use crate::CanFrame;
use crate::e2e::AliveCounter;

/// One decoded message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Message {
    /// See [`Fault`].
    Fault(Fault),
    /// See [`ModeCommand`].
    ModeCommand(ModeCommand),
    /// See [`ProfileCommand`].
    ProfileCommand(ProfileCommand),
    /// See [`CalibrationCommand`].
    CalibrationCommand(CalibrationCommand),
    /// See [`CalibrationResult`].
    CalibrationResult(CalibrationResult),
    /// See [`PotSamples`].
    PotSamples(PotSamples),
    /// See [`JointCommand`].
    JointCommand(JointCommand),
    /// See [`Status`].
    Status(Status),
    /// See [`GraspHeights`].
    GraspHeights(GraspHeights),
    /// See [`GraspBox`].
    GraspBox(GraspBox),
    /// See [`GraspCommand`].
    GraspCommand(GraspCommand),
    /// See [`GraspResult`].
    GraspResult(GraspResult),
    /// See [`ObjectPosition`].
    ObjectPosition(ObjectPosition),
    /// See [`ObjectOrientation`].
    ObjectOrientation(ObjectOrientation),
    /// See [`SolvedJoints`].
    SolvedJoints(SolvedJoints),
    /// See [`PlanRequest`].
    PlanRequest(PlanRequest),
    /// See [`PlanResult`].
    PlanResult(PlanResult),
    /// See [`GraspClassReport`].
    GraspClass(GraspClassReport),
    /// See [`CostRequest`].
    CostRequest(CostRequest),
    /// See [`StageCostReport`].
    StageCostReport(StageCostReport),
    /// See [`StageTotalReport`].
    StageTotalReport(StageTotalReport),
    /// See [`Footprint`].
    Footprint(Footprint),
}

impl Message {
    /// The kind of this message.
    pub const fn kind(&self) -> MessageKind {
        match self {
            Message::Fault(_) => MessageKind::Fault,
            Message::ModeCommand(_) => MessageKind::ModeCommand,
            Message::ProfileCommand(_) => MessageKind::ProfileCommand,
            Message::CalibrationCommand(_) => MessageKind::CalibrationCommand,
            Message::CalibrationResult(_) => MessageKind::CalibrationResult,
            Message::PotSamples(m) => m.kind(),
            Message::JointCommand(m) => m.kind(),
            Message::Status(_) => MessageKind::Status,
            Message::GraspHeights(_) => MessageKind::GraspHeights,
            Message::GraspBox(_) => MessageKind::GraspBox,
            Message::GraspCommand(_) => MessageKind::GraspCommand,
            Message::GraspResult(_) => MessageKind::GraspResult,
            Message::ObjectPosition(_) => MessageKind::ObjectPosition,
            Message::ObjectOrientation(_) => MessageKind::ObjectOrientation,
            Message::SolvedJoints(m) => m.kind(),
            Message::PlanRequest(_) => MessageKind::PlanRequest,
            Message::PlanResult(_) => MessageKind::PlanResult,
            Message::GraspClass(_) => MessageKind::GraspClass,
            Message::CostRequest(_) => MessageKind::CostRequest,
            Message::StageCostReport(_) => MessageKind::StageCostReport,
            Message::StageTotalReport(_) => MessageKind::StageTotalReport,
            Message::Footprint(_) => MessageKind::Footprint,
        }
    }

    /// Decodes `frame` without counter supervision: checks the identifier,
    /// the length, the CRC, reserved bits and every value's range, in that
    /// order, and returns the message with its alive counter.
    pub fn parse(frame: &CanFrame) -> Result<(Message, AliveCounter), Error> {
        let id = frame.standard_id().ok_or(Error::ExtendedId {
            raw: frame.raw_id(),
        })?;
        if frame.is_remote() {
            return Err(Error::RemoteFrame { id });
        }
        let kind = MessageKind::from_id(id).ok_or(Error::UnknownId { id })?;
        let payload = E2ePayload::new_checked(frame, kind)?;
        payload.verify(kind)?;
        let message = match kind {
            MessageKind::Fault => Message::Fault(Fault::parse(&payload)?),
            MessageKind::ModeCommand => Message::ModeCommand(ModeCommand::parse(&payload)?),
            MessageKind::ProfileCommand => {
                Message::ProfileCommand(ProfileCommand::parse(&payload)?)
            }
            MessageKind::CalibrationCommand => {
                Message::CalibrationCommand(CalibrationCommand::parse(&payload)?)
            }
            MessageKind::CalibrationResult => {
                Message::CalibrationResult(CalibrationResult::parse(&payload)?)
            }
            MessageKind::PotSamples(group) => {
                Message::PotSamples(PotSamples::parse(&payload, group)?)
            }
            MessageKind::JointCommand(finger) => {
                Message::JointCommand(JointCommand::parse(&payload, finger)?)
            }
            MessageKind::Status => Message::Status(Status::parse(&payload)?),
            MessageKind::GraspHeights => Message::GraspHeights(GraspHeights::parse(&payload)?),
            MessageKind::GraspBox => Message::GraspBox(GraspBox::parse(&payload)?),
            MessageKind::GraspCommand => Message::GraspCommand(GraspCommand::parse(&payload)?),
            MessageKind::GraspResult => Message::GraspResult(GraspResult::parse(&payload)?),
            MessageKind::ObjectPosition => {
                Message::ObjectPosition(ObjectPosition::parse(&payload)?)
            }
            MessageKind::ObjectOrientation => {
                Message::ObjectOrientation(ObjectOrientation::parse(&payload)?)
            }
            MessageKind::SolvedJoints(half) => {
                Message::SolvedJoints(SolvedJoints::parse(&payload, half)?)
            }
            MessageKind::PlanRequest => Message::PlanRequest(PlanRequest::parse(&payload)?),
            MessageKind::PlanResult => Message::PlanResult(PlanResult::parse(&payload)?),
            MessageKind::GraspClass => Message::GraspClass(GraspClassReport::parse(&payload)?),
            MessageKind::CostRequest => Message::CostRequest(CostRequest::parse(&payload)?),
            MessageKind::StageCostReport => {
                Message::StageCostReport(StageCostReport::parse(&payload)?)
            }
            MessageKind::StageTotalReport => {
                Message::StageTotalReport(StageTotalReport::parse(&payload)?)
            }
            MessageKind::Footprint => Message::Footprint(Footprint::parse(&payload)?),
        };
        Ok((message, payload.counter()))
    }

    /// Encodes the message with `counter` into a protected frame.
    pub fn emit(&self, counter: AliveCounter) -> CanFrame {
        let payload = match self {
            Message::Fault(m) => m.emit(),
            Message::ModeCommand(m) => m.emit(),
            Message::ProfileCommand(m) => m.emit(),
            Message::CalibrationCommand(m) => m.emit(),
            Message::CalibrationResult(m) => m.emit(),
            Message::PotSamples(m) => m.emit(),
            Message::JointCommand(m) => m.emit(),
            Message::Status(m) => m.emit(),
            Message::GraspHeights(m) => m.emit(),
            Message::GraspBox(m) => m.emit(),
            Message::GraspCommand(m) => m.emit(),
            Message::GraspResult(m) => m.emit(),
            Message::ObjectPosition(m) => m.emit(),
            Message::ObjectOrientation(m) => m.emit(),
            Message::SolvedJoints(m) => m.emit(),
            Message::PlanRequest(m) => m.emit(),
            Message::PlanResult(m) => m.emit(),
            Message::GraspClass(m) => m.emit(),
            Message::CostRequest(m) => m.emit(),
            Message::StageCostReport(m) => m.emit(),
            Message::StageTotalReport(m) => m.emit(),
            Message::Footprint(m) => m.emit(),
        };
        payload.seal(self.kind(), counter)
    }
}

impl From<Fault> for Message {
    fn from(m: Fault) -> Self {
        Message::Fault(m)
    }
}
impl From<ModeCommand> for Message {
    fn from(m: ModeCommand) -> Self {
        Message::ModeCommand(m)
    }
}
impl From<ProfileCommand> for Message {
    fn from(m: ProfileCommand) -> Self {
        Message::ProfileCommand(m)
    }
}
impl From<CalibrationCommand> for Message {
    fn from(m: CalibrationCommand) -> Self {
        Message::CalibrationCommand(m)
    }
}
impl From<CalibrationResult> for Message {
    fn from(m: CalibrationResult) -> Self {
        Message::CalibrationResult(m)
    }
}
impl From<PotSamples> for Message {
    fn from(m: PotSamples) -> Self {
        Message::PotSamples(m)
    }
}
impl From<JointCommand> for Message {
    fn from(m: JointCommand) -> Self {
        Message::JointCommand(m)
    }
}
impl From<Status> for Message {
    fn from(m: Status) -> Self {
        Message::Status(m)
    }
}
impl From<GraspHeights> for Message {
    fn from(m: GraspHeights) -> Self {
        Message::GraspHeights(m)
    }
}
impl From<GraspBox> for Message {
    fn from(m: GraspBox) -> Self {
        Message::GraspBox(m)
    }
}
impl From<GraspCommand> for Message {
    fn from(m: GraspCommand) -> Self {
        Message::GraspCommand(m)
    }
}
impl From<GraspResult> for Message {
    fn from(m: GraspResult) -> Self {
        Message::GraspResult(m)
    }
}
impl From<ObjectPosition> for Message {
    fn from(m: ObjectPosition) -> Self {
        Message::ObjectPosition(m)
    }
}
impl From<ObjectOrientation> for Message {
    fn from(m: ObjectOrientation) -> Self {
        Message::ObjectOrientation(m)
    }
}
impl From<SolvedJoints> for Message {
    fn from(m: SolvedJoints) -> Self {
        Message::SolvedJoints(m)
    }
}
impl From<PlanRequest> for Message {
    fn from(m: PlanRequest) -> Self {
        Message::PlanRequest(m)
    }
}
impl From<PlanResult> for Message {
    fn from(m: PlanResult) -> Self {
        Message::PlanResult(m)
    }
}
impl From<GraspClassReport> for Message {
    fn from(m: GraspClassReport) -> Self {
        Message::GraspClass(m)
    }
}

impl From<CostRequest> for Message {
    fn from(m: CostRequest) -> Self {
        Message::CostRequest(m)
    }
}

impl From<StageCostReport> for Message {
    fn from(m: StageCostReport) -> Self {
        Message::StageCostReport(m)
    }
}

impl From<StageTotalReport> for Message {
    fn from(m: StageTotalReport) -> Self {
        Message::StageTotalReport(m)
    }
}

impl From<Footprint> for Message {
    fn from(m: Footprint) -> Self {
        Message::Footprint(m)
    }
}
