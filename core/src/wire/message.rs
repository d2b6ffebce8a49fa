//! Any handctl message: stateless `parse` and `emit`.

use super::{
    CalibrationCommand, CalibrationResult, E2ePayload, Error, Fault, JointCommand, MessageKind,
    ModeCommand, PotSamples, ProfileCommand, Status,
};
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
