//! The message catalogue: identifiers, data IDs and directions.

use super::{FINGERS, POT_FRAMES};

/// High byte shared by every data ID. Keeping it common means two data IDs
/// differ in their low byte only, which CRC-8H2F always detects.
pub const DATA_ID_HIGH_BYTE: u8 = 0x48;

/// Who sends a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From the host or the exoskeleton to the controller.
    ToController,
    /// From the controller.
    FromController,
}

/// Every message of the protocol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MessageKind {
    /// EMCY-like fault report, `0x081`.
    Fault,
    /// Mode selection, `0x0A0`.
    ModeCommand,
    /// A radius profile for one finger, `0x0A1`.
    ProfileCommand,
    /// A calibration step, `0x0A2`.
    CalibrationCommand,
    /// One channel's calibration, `0x310`.
    CalibrationResult,
    /// Potentiometer counts of channels `4g..4g+4`, `0x110 + g`, g in 0..4.
    PotSamples(u8),
    /// Joint angles of finger f, `0x200 + f`, f in 0..4 (0 is the thumb).
    JointCommand(u8),
    /// Heartbeat with mode, fault flags and counters, `0x300`.
    Status,
    /// Contact heights of the initial grasp, `0x0A3`.
    GraspHeights,
    /// Known box dimensions of the initial grasp, `0x0A4`.
    GraspBox,
    /// Start or stop tracking a grasped object, `0x0A5`.
    GraspCommand,
    /// The initial grasp's outcome, `0x320`.
    GraspResult,
    /// The tracked object's position, `0x330`.
    ObjectPosition,
    /// The tracked object's orientation, `0x331`.
    ObjectOrientation,
    /// Half h of the re-solved joints, `0x332 + h`, h in 0..2.
    SolvedJoints(u8),
    /// Plan a power grasp, `0x0A6`.
    PlanRequest,
    /// The plan's outcome, `0x340`.
    PlanResult,
    /// The recognised grasp, `0x350`.
    GraspClass,
    /// Ask for the cost table, reset it or probe a stage, `0x0A7`.
    CostRequest,
    /// One stage's calls and worst case, `0x360`.
    StageCostReport,
    /// One stage's total ticks, `0x361`.
    StageTotalReport,
    /// The firmware's stack and static memory, `0x362`.
    Footprint,
}

impl MessageKind {
    /// Number of message kinds (counting each group and finger).
    pub const COUNT: usize = 6 + POT_FRAMES + FINGERS + 15;

    /// Every kind, in [`MessageKind::index`] order.
    pub const ALL: [MessageKind; Self::COUNT] = [
        MessageKind::Fault,
        MessageKind::ModeCommand,
        MessageKind::Status,
        MessageKind::ProfileCommand,
        MessageKind::CalibrationCommand,
        MessageKind::CalibrationResult,
        MessageKind::PotSamples(0),
        MessageKind::PotSamples(1),
        MessageKind::PotSamples(2),
        MessageKind::PotSamples(3),
        MessageKind::JointCommand(0),
        MessageKind::JointCommand(1),
        MessageKind::JointCommand(2),
        MessageKind::JointCommand(3),
        MessageKind::GraspHeights,
        MessageKind::GraspBox,
        MessageKind::GraspCommand,
        MessageKind::GraspResult,
        MessageKind::ObjectPosition,
        MessageKind::ObjectOrientation,
        MessageKind::SolvedJoints(0),
        MessageKind::SolvedJoints(1),
        MessageKind::PlanRequest,
        MessageKind::PlanResult,
        MessageKind::GraspClass,
        MessageKind::CostRequest,
        MessageKind::StageCostReport,
        MessageKind::StageTotalReport,
        MessageKind::Footprint,
    ];

    /// The kind sent on standard identifier `id`, if any.
    pub const fn from_id(id: u16) -> Option<Self> {
        match id {
            0x081 => Some(MessageKind::Fault),
            0x0A0 => Some(MessageKind::ModeCommand),
            0x0A1 => Some(MessageKind::ProfileCommand),
            0x0A2 => Some(MessageKind::CalibrationCommand),
            0x310 => Some(MessageKind::CalibrationResult),
            0x110..=0x113 => Some(MessageKind::PotSamples((id - 0x110) as u8)),
            0x200..=0x203 => Some(MessageKind::JointCommand((id - 0x200) as u8)),
            0x300 => Some(MessageKind::Status),
            0x0A3 => Some(MessageKind::GraspHeights),
            0x0A4 => Some(MessageKind::GraspBox),
            0x0A5 => Some(MessageKind::GraspCommand),
            0x320 => Some(MessageKind::GraspResult),
            0x330 => Some(MessageKind::ObjectPosition),
            0x331 => Some(MessageKind::ObjectOrientation),
            0x332..=0x333 => Some(MessageKind::SolvedJoints((id - 0x332) as u8)),
            0x0A6 => Some(MessageKind::PlanRequest),
            0x340 => Some(MessageKind::PlanResult),
            0x350 => Some(MessageKind::GraspClass),
            0x0A7 => Some(MessageKind::CostRequest),
            0x360 => Some(MessageKind::StageCostReport),
            0x361 => Some(MessageKind::StageTotalReport),
            0x362 => Some(MessageKind::Footprint),
            _ => None,
        }
    }

    /// The 11-bit identifier. Group and finger indices are taken modulo 4.
    pub const fn can_id(self) -> u16 {
        match self {
            MessageKind::Fault => 0x081,
            MessageKind::ModeCommand => 0x0A0,
            MessageKind::ProfileCommand => 0x0A1,
            MessageKind::CalibrationCommand => 0x0A2,
            MessageKind::CalibrationResult => 0x310,
            MessageKind::PotSamples(group) => 0x110 + (group % 4) as u16,
            MessageKind::JointCommand(finger) => 0x200 + (finger % 4) as u16,
            MessageKind::Status => 0x300,
            MessageKind::GraspHeights => 0x0A3,
            MessageKind::GraspBox => 0x0A4,
            MessageKind::GraspCommand => 0x0A5,
            MessageKind::GraspResult => 0x320,
            MessageKind::ObjectPosition => 0x330,
            MessageKind::ObjectOrientation => 0x331,
            MessageKind::SolvedJoints(half) => 0x332 + (half % 2) as u16,
            MessageKind::PlanRequest => 0x0A6,
            MessageKind::PlanResult => 0x340,
            MessageKind::GraspClass => 0x350,
            MessageKind::CostRequest => 0x0A7,
            MessageKind::StageCostReport => 0x360,
            MessageKind::StageTotalReport => 0x361,
            MessageKind::Footprint => 0x362,
        }
    }

    /// The identifier as an [`embedded_can::StandardId`].
    pub const fn standard_id(self) -> embedded_can::StandardId {
        match embedded_can::StandardId::new(self.can_id()) {
            Some(id) => id,
            // Every catalogue identifier is below 0x800.
            None => embedded_can::StandardId::MAX,
        }
    }

    /// The 16-bit data ID that enters the CRC but is never transmitted.
    pub const fn data_id(self) -> u16 {
        let low: u8 = match self {
            MessageKind::Fault => 0x01,
            MessageKind::ModeCommand => 0x02,
            MessageKind::Status => 0x03,
            MessageKind::ProfileCommand => 0x04,
            MessageKind::CalibrationCommand => 0x05,
            MessageKind::CalibrationResult => 0x06,
            MessageKind::PotSamples(group) => 0x10 + group % 4,
            MessageKind::JointCommand(finger) => 0x20 + finger % 4,
            MessageKind::GraspHeights => 0x07,
            MessageKind::GraspBox => 0x08,
            MessageKind::GraspCommand => 0x09,
            MessageKind::GraspResult => 0x0A,
            MessageKind::ObjectPosition => 0x30,
            MessageKind::ObjectOrientation => 0x31,
            MessageKind::SolvedJoints(half) => 0x32 + half % 2,
            MessageKind::PlanRequest => 0x0B,
            MessageKind::PlanResult => 0x40,
            MessageKind::GraspClass => 0x50,
            MessageKind::CostRequest => 0x0C,
            MessageKind::StageCostReport => 0x60,
            MessageKind::StageTotalReport => 0x61,
            MessageKind::Footprint => 0x62,
        };
        u16::from_le_bytes([low, DATA_ID_HIGH_BYTE])
    }

    /// Position in [`MessageKind::ALL`], for per-stream state arrays.
    pub const fn index(self) -> usize {
        match self {
            MessageKind::Fault => 0,
            MessageKind::ModeCommand => 1,
            MessageKind::Status => 2,
            MessageKind::ProfileCommand => 3,
            MessageKind::CalibrationCommand => 4,
            MessageKind::CalibrationResult => 5,
            MessageKind::PotSamples(group) => 6 + (group % 4) as usize,
            MessageKind::JointCommand(finger) => 10 + (finger % 4) as usize,
            MessageKind::GraspHeights => 14,
            MessageKind::GraspBox => 15,
            MessageKind::GraspCommand => 16,
            MessageKind::GraspResult => 17,
            MessageKind::ObjectPosition => 18,
            MessageKind::ObjectOrientation => 19,
            MessageKind::SolvedJoints(half) => 20 + (half % 2) as usize,
            MessageKind::PlanRequest => 22,
            MessageKind::PlanResult => 23,
            MessageKind::GraspClass => 24,
            MessageKind::CostRequest => 25,
            MessageKind::StageCostReport => 26,
            MessageKind::StageTotalReport => 27,
            MessageKind::Footprint => 28,
        }
    }

    /// Who sends it.
    pub const fn direction(self) -> Direction {
        match self {
            MessageKind::ModeCommand
            | MessageKind::ProfileCommand
            | MessageKind::CalibrationCommand
            | MessageKind::PotSamples(_)
            | MessageKind::GraspHeights
            | MessageKind::GraspBox
            | MessageKind::GraspCommand
            | MessageKind::PlanRequest
            | MessageKind::CostRequest => Direction::ToController,
            MessageKind::Fault
            | MessageKind::JointCommand(_)
            | MessageKind::Status
            | MessageKind::CalibrationResult
            | MessageKind::GraspResult
            | MessageKind::ObjectPosition
            | MessageKind::ObjectOrientation
            | MessageKind::SolvedJoints(_)
            | MessageKind::PlanResult
            | MessageKind::GraspClass
            | MessageKind::StageCostReport
            | MessageKind::StageTotalReport
            | MessageKind::Footprint => Direction::FromController,
        }
    }

    /// Number of kinds the controller receives.
    #[allow(
        clippy::indexing_slicing,
        reason = "evaluated at compile time: an index out of range fails the build"
    )]
    pub const TO_CONTROLLER_COUNT: usize = {
        let mut count = 0;
        let mut i = 0;
        while i < Self::COUNT {
            if matches!(Self::ALL[i].direction(), Direction::ToController) {
                count += 1;
            }
            i += 1;
        }
        count
    };

    /// The kinds the controller receives, in [`MessageKind::ALL`] order:
    /// the list a board's CAN acceptance filters must pass (their
    /// identifiers by [`MessageKind::can_id`]); every other identifier is
    /// another node's.
    #[allow(
        clippy::indexing_slicing,
        reason = "evaluated at compile time: an index out of range fails the build"
    )]
    pub const TO_CONTROLLER: [MessageKind; Self::TO_CONTROLLER_COUNT] = {
        let mut kinds = [MessageKind::ModeCommand; Self::TO_CONTROLLER_COUNT];
        let mut next = 0;
        let mut i = 0;
        while i < Self::COUNT {
            if matches!(Self::ALL[i].direction(), Direction::ToController) {
                kinds[next] = Self::ALL[i];
                next += 1;
            }
            i += 1;
        }
        kinds
    };

    /// Data length; every message is 8 bytes.
    pub const fn dlc(self) -> u8 {
        8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catalogue_is_consistent() {
        let mut data_ids = [0u16; MessageKind::COUNT];
        for (i, kind) in MessageKind::ALL.iter().enumerate() {
            assert_eq!(kind.index(), i);
            assert_eq!(MessageKind::from_id(kind.can_id()), Some(*kind));
            assert_eq!(kind.data_id() >> 8, u16::from(DATA_ID_HIGH_BYTE));
            data_ids[i] = kind.data_id();
        }
        data_ids.sort_unstable();
        assert!(data_ids.windows(2).all(|w| w[0] != w[1]), "data IDs unique");
        assert_eq!(MessageKind::from_id(0x114), None);
        let received = MessageKind::ALL
            .iter()
            .filter(|k| k.direction() == Direction::ToController);
        assert!(received.eq(MessageKind::TO_CONTROLLER.iter()));
        assert_eq!(MessageKind::from_id(0x334), None);
    }
}
