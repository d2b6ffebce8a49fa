//! The message catalogue: one table from which the message kinds, their
//! identifiers, data IDs, directions and stream indices, the [`Message`]
//! enum, its stateless parse and emit dispatch, and the controller's
//! acceptance-filter list ([`MessageKind::TO_CONTROLLER`]) all derive.
//! `tests/tests/dbc.rs` checks `can/handctl.dbc` against the same table.
//!
//! A message is one line of the table:
//!
//! ```text
//! /// doc
//! Kind(index in COUNT): Payload = identifier, data-ID low byte, direction;
//! ```
//!
//! `(index in COUNT)` makes a group of `COUNT` consecutive identifiers and
//! data IDs (four potentiometer groups, four fingers); the payload type then
//! parses with the index and knows it (`kind()`). The first line must be a
//! single message (it seeds the generated arrays). Adding a message is a
//! line here, its payload module (`parse`, `emit`), the DBC and
//! `docs/protocol.md`.

use super::{
    CalibrationCommand, CalibrationResult, CostRequest, E2ePayload, Error, FINGERS, Fault,
    Footprint, GraspBox, GraspClassReport, GraspCommand, GraspHeights, GraspResult, JointCommand,
    ModeCommand, ObjectOrientation, ObjectPosition, POT_FRAMES, PlanRequest, PlanResult,
    PotSamples, ProfileCommand, SolvedJoints, StageCostReport, StageTotalReport, Status,
};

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

/// `1` for a single message, the group's size for a group.
macro_rules! group_size {
    () => {
        1
    };
    ($count:expr) => {
        $count
    };
}

/// The kind of a decoded message: its own for a single message, the one
/// its payload knows for a group.
macro_rules! kind_of {
    ($message:ident, $kind:ident) => {{
        let _ = $message;
        MessageKind::$kind
    }};
    ($message:ident, $kind:ident, $index:ident) => {
        $message.kind()
    };
}

/// The first kind of the table, for the generated arrays' initial value.
macro_rules! first_kind {
    ($first:ident $($rest:ident)*) => {
        MessageKind::$first
    };
}

macro_rules! catalogue {
    ($(
        $(#[$doc:meta])*
        $kind:ident $(($index:ident in $count:expr))? : $payload:ident =
            $id:literal, $data:literal, $direction:ident;
    )*) => {
        /// Every message of the protocol.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum MessageKind {
            $( $(#[$doc])* $kind $(( group_index!($index) ))?, )*
        }

        /// One decoded message.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Message {
            $(
                #[doc = concat!("See [`", stringify!($payload), "`].")]
                $kind($payload),
            )*
        }

        $(
            impl From<$payload> for Message {
                fn from(message: $payload) -> Self {
                    Message::$kind(message)
                }
            }
        )*

        /// Each kind's first identifier, last identifier and index, by name.
        #[allow(non_snake_case, reason = "one module per message kind, named as the kind")]
        #[allow(
            clippy::indexing_slicing,
            reason = "constants evaluated at compile time: an index out of range fails the build"
        )]
        mod table {
            #[allow(unused_imports, reason = "the groups' sizes are named in the table")]
            use super::*;

            /// Table positions, in table order.
            #[allow(dead_code, reason = "only their discriminants are read")]
            enum Ordinal { $( $kind, )* }

            const KINDS: usize = [$( Ordinal::$kind, )*].len();

            /// Identifiers (and data IDs, and stream indices) per kind.
            const SIZES: [usize; KINDS] = [$( group_size!($($count)?), )*];

            /// The stream index of each kind's first member.
            const OFFSETS: [usize; KINDS] = {
                let mut offsets = [0; KINDS];
                let mut i = 1;
                while i < KINDS {
                    offsets[i] = offsets[i - 1] + SIZES[i - 1];
                    i += 1;
                }
                offsets
            };

            /// Kinds counting each member of a group.
            pub(super) const COUNT: usize = {
                let mut count = 0;
                let mut i = 0;
                while i < KINDS {
                    count += SIZES[i];
                    i += 1;
                }
                count
            };

            $(
                pub(super) mod $kind {
                    /// The first identifier.
                    pub(in super::super) const FIRST: u16 = $id;
                    /// The last identifier.
                    pub(in super::super) const LAST: u16 =
                        $id + (super::SIZES[super::Ordinal::$kind as usize] as u16) - 1;
                    /// The stream index of the first member.
                    pub(in super::super) const INDEX: usize =
                        super::OFFSETS[super::Ordinal::$kind as usize];
                }
            )*
        }

        impl MessageKind {
            /// Number of message kinds (counting each group and finger).
            pub const COUNT: usize = table::COUNT;

            /// Every kind, in [`MessageKind::index`] order.
            #[allow(
                clippy::indexing_slicing,
                reason = "evaluated at compile time: an index out of range fails the build"
            )]
            pub const ALL: [MessageKind; Self::COUNT] = {
                let mut all = [first_kind!($($kind)*); Self::COUNT];
                let mut next = 0;
                $(
                    let mut member = 0;
                    while member < group_size!($($count)?) {
                        let _ = member;
                        all[next] = MessageKind::$kind $(({
                            let $index = member as u8;
                            $index
                        }))?;
                        next += 1;
                        member += 1;
                    }
                )*
                all
            };

            /// The kind sent on standard identifier `id`, if any.
            pub const fn from_id(id: u16) -> Option<Self> {
                match id {
                    $(
                        table::$kind::FIRST..=table::$kind::LAST => {
                            let _ = id;
                            Some(MessageKind::$kind $(({
                                let $index = (id - table::$kind::FIRST) as u8;
                                $index
                            }))?)
                        }
                    )*
                    _ => None,
                }
            }

            /// The 11-bit identifier. Group indices are taken modulo the
            /// group's size.
            pub const fn can_id(self) -> u16 {
                match self {
                    $(
                        MessageKind::$kind $(($index))? => {
                            $id $(+ ($index as u16 % ($count as u16)))?
                        }
                    )*
                }
            }

            /// The 16-bit data ID that enters the CRC but is never
            /// transmitted.
            pub const fn data_id(self) -> u16 {
                let low: u8 = match self {
                    $(
                        MessageKind::$kind $(($index))? => {
                            $data $(+ ($index % ($count as u8)))?
                        }
                    )*
                };
                u16::from_le_bytes([low, DATA_ID_HIGH_BYTE])
            }

            /// Position in [`MessageKind::ALL`], for per-stream state arrays.
            pub const fn index(self) -> usize {
                match self {
                    $(
                        MessageKind::$kind $(($index))? => {
                            table::$kind::INDEX $(+ ($index as usize % $count))?
                        }
                    )*
                }
            }

            /// Who sends it.
            pub const fn direction(self) -> Direction {
                match self {
                    $( MessageKind::$kind $(($index))? => {
                        $(let _ = $index;)?
                        Direction::$direction
                    } )*
                }
            }
        }

        impl Message {
            /// The kind of this message.
            pub const fn kind(&self) -> MessageKind {
                match self {
                    $( Message::$kind(message) => kind_of!(message, $kind $(, $index)?), )*
                }
            }

            /// The message of `kind` in a verified `payload`: its fields and
            /// their ranges.
            pub(super) fn parse_payload(
                kind: MessageKind,
                payload: &E2ePayload,
            ) -> Result<Message, Error> {
                Ok(match kind {
                    $(
                        MessageKind::$kind $(($index))? => {
                            Message::$kind($payload::parse(payload $(, $index)?)?)
                        }
                    )*
                })
            }

            /// The payload of this message, not yet sealed.
            pub(super) fn payload(&self) -> E2ePayload {
                match self {
                    $( Message::$kind(message) => message.emit(), )*
                }
            }
        }
    };
}

/// A group's index is a `u8`.
macro_rules! group_index {
    ($index:ident) => {
        u8
    };
}

catalogue! {
    /// EMCY-like fault report, `0x081`.
    Fault: Fault = 0x081, 0x01, FromController;
    /// Mode selection, `0x0A0`.
    ModeCommand: ModeCommand = 0x0A0, 0x02, ToController;
    /// Heartbeat with mode, fault flags and counters, `0x300`.
    Status: Status = 0x300, 0x03, FromController;
    /// A radius profile for one finger, `0x0A1`.
    ProfileCommand: ProfileCommand = 0x0A1, 0x04, ToController;
    /// A calibration step, `0x0A2`.
    CalibrationCommand: CalibrationCommand = 0x0A2, 0x05, ToController;
    /// One channel's calibration, `0x310`.
    CalibrationResult: CalibrationResult = 0x310, 0x06, FromController;
    /// Potentiometer counts of channels `4g..4g+4`, `0x110 + g`, g in 0..4.
    PotSamples(group in POT_FRAMES): PotSamples = 0x110, 0x10, ToController;
    /// Joint angles of finger f, `0x200 + f`, f in 0..4 (0 is the thumb).
    JointCommand(finger in FINGERS): JointCommand = 0x200, 0x20, FromController;
    /// Contact heights of the initial grasp, `0x0A3`.
    GraspHeights: GraspHeights = 0x0A3, 0x07, ToController;
    /// Known box dimensions of the initial grasp, `0x0A4`.
    GraspBox: GraspBox = 0x0A4, 0x08, ToController;
    /// Start or stop tracking a grasped object, `0x0A5`.
    GraspCommand: GraspCommand = 0x0A5, 0x09, ToController;
    /// The initial grasp's outcome, `0x320`.
    GraspResult: GraspResult = 0x320, 0x0A, FromController;
    /// The tracked object's position, `0x330`.
    ObjectPosition: ObjectPosition = 0x330, 0x30, FromController;
    /// The tracked object's orientation, `0x331`.
    ObjectOrientation: ObjectOrientation = 0x331, 0x31, FromController;
    /// Half h of the re-solved joints, `0x332 + h`, h in 0..2.
    SolvedJoints(half in 2): SolvedJoints = 0x332, 0x32, FromController;
    /// Plan a power grasp, `0x0A6`.
    PlanRequest: PlanRequest = 0x0A6, 0x0B, ToController;
    /// The plan's outcome, `0x340`.
    PlanResult: PlanResult = 0x340, 0x40, FromController;
    /// The recognised grasp, `0x350`.
    GraspClass: GraspClassReport = 0x350, 0x50, FromController;
    /// Ask for the cost table, reset it or probe a stage, `0x0A7`.
    CostRequest: CostRequest = 0x0A7, 0x0C, ToController;
    /// One stage's calls and worst case, `0x360`.
    StageCostReport: StageCostReport = 0x360, 0x60, FromController;
    /// One stage's total ticks, `0x361`.
    StageTotalReport: StageTotalReport = 0x361, 0x61, FromController;
    /// The firmware's stack and static memory, `0x362`.
    Footprint: Footprint = 0x362, 0x62, FromController;
}

impl MessageKind {
    /// The identifier as an [`embedded_can::StandardId`].
    pub const fn standard_id(self) -> embedded_can::StandardId {
        match embedded_can::StandardId::new(self.can_id()) {
            Some(id) => id,
            // Every catalogue identifier is below 0x800.
            None => embedded_can::StandardId::MAX,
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
