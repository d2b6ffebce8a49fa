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
//! Kind(index in COUNT): Payload = pool, slot, direction;
//! ```
//!
//! The pool (0 or 1) and the slot (0 to 15) are the kind's place in the
//! identifier rule of [`crate::node`]: its identifier for node `n` is
//! `pool * 0x100 + slot * 8 + n`, so a lower slot wins arbitration, and
//! the kind's code `pool * 16 + slot` is the low byte of its data ID
//! (with the node in the top three bits). `(index in COUNT)` makes a group
//! of `COUNT` consecutive slots (four potentiometer groups, four fingers);
//! the payload type then parses with the index and knows it (`kind()`).
//! The first line must be a single message (it seeds the generated
//! arrays). Adding a message is a line here, its payload module (`parse`,
//! `emit`), the DBC and `docs/protocol.md`.

use super::{
    CalibrationCommand, CalibrationResult, CostRequest, E2ePayload, Error, FINGERS, Fault,
    Footprint, GraspBox, GraspClassReport, GraspCommand, GraspHeights, GraspResult, JointCommand,
    ModeCommand, NodeId, ObjectOrientation, ObjectPosition, POT_FRAMES, PlanRequest, PlanResult,
    PotSamples, ProfileCommand, SettingRequest, SettingResponse, SolvedJoints, StageCostReport,
    StageTotalReport, Status,
};

/// High byte shared by every data ID. Keeping it common means two data IDs
/// (of any two kinds, of any two nodes) differ in their low byte only,
/// which CRC-8H2F always detects: a frame that reaches the wrong node or
/// the wrong kind by a corrupted identifier fails its CRC.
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
            $pool:literal, $slot:literal, $direction:ident;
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
                    /// The first member's code, `pool * 16 + slot`.
                    pub(in super::super) const FIRST: u8 = $pool * 16 + $slot;
                    /// The last member's code.
                    pub(in super::super) const LAST: u8 =
                        FIRST + (super::SIZES[super::Ordinal::$kind as usize] as u8) - 1;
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

            /// The kind with code `code` (`pool * 16 + slot`), if any.
            pub const fn from_code(code: u8) -> Option<Self> {
                match code {
                    $(
                        table::$kind::FIRST..=table::$kind::LAST => {
                            let _ = code;
                            Some(MessageKind::$kind $(({
                                let $index = code - table::$kind::FIRST;
                                $index
                            }))?)
                        }
                    )*
                    _ => None,
                }
            }

            /// The kind's code, `pool * 16 + slot` (0 to 31): its place in
            /// the identifier rule. Group indices are taken modulo the
            /// group's size.
            pub const fn code(self) -> u8 {
                match self {
                    $(
                        MessageKind::$kind $(($index))? => {
                            table::$kind::FIRST $(+ ($index % ($count as u8)))?
                        }
                    )*
                }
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
    /// EMCY-like fault report, pool 0 slot 0 (`0x001` at node 1).
    Fault: Fault = 0, 0, FromController;
    /// Heartbeat with mode, fault flags and counters, pool 0 slot 1 (`0x009`).
    Status: Status = 0, 1, FromController;
    /// Mode selection, pool 0 slot 2 (`0x011`).
    ModeCommand: ModeCommand = 0, 2, ToController;
    /// Start or stop tracking a grasped object, pool 0 slot 3 (`0x019`).
    GraspCommand: GraspCommand = 0, 3, ToController;
    /// Potentiometer counts of channels `4g..4g+4`, pool 0 slot `4 + g`
    /// (`0x021 + 8g`), g in 0..4.
    PotSamples(group in POT_FRAMES): PotSamples = 0, 4, ToController;
    /// Joint angles of finger f, pool 0 slot `8 + f` (`0x041 + 8f`), f in
    /// 0..4 (0 is the thumb).
    JointCommand(finger in FINGERS): JointCommand = 0, 8, FromController;
    /// The tracked object's position, pool 0 slot 12 (`0x061`).
    ObjectPosition: ObjectPosition = 0, 12, FromController;
    /// The tracked object's orientation, pool 0 slot 13 (`0x069`).
    ObjectOrientation: ObjectOrientation = 0, 13, FromController;
    /// Half h of the re-solved joints, pool 0 slot `14 + h` (`0x071 + 8h`),
    /// h in 0..2.
    SolvedJoints(half in 2): SolvedJoints = 0, 14, FromController;
    /// A radius profile for one finger, pool 1 slot 0 (`0x101`).
    ProfileCommand: ProfileCommand = 1, 0, ToController;
    /// A calibration step, pool 1 slot 1 (`0x109`).
    CalibrationCommand: CalibrationCommand = 1, 1, ToController;
    /// Contact heights of the initial grasp, pool 1 slot 2 (`0x111`).
    GraspHeights: GraspHeights = 1, 2, ToController;
    /// Known box dimensions of the initial grasp, pool 1 slot 3 (`0x119`).
    GraspBox: GraspBox = 1, 3, ToController;
    /// Plan a power grasp, pool 1 slot 4 (`0x121`).
    PlanRequest: PlanRequest = 1, 4, ToController;
    /// Ask for the cost table, reset it or probe a stage, pool 1 slot 5 (`0x129`).
    CostRequest: CostRequest = 1, 5, ToController;
    /// Read, write, list, save or reset a setting, pool 1 slot 6 (`0x131`).
    SettingRequest: SettingRequest = 1, 6, ToController;
    /// One channel's calibration, pool 1 slot 8 (`0x141`).
    CalibrationResult: CalibrationResult = 1, 8, FromController;
    /// The initial grasp's outcome, pool 1 slot 9 (`0x149`).
    GraspResult: GraspResult = 1, 9, FromController;
    /// The plan's outcome, pool 1 slot 10 (`0x151`).
    PlanResult: PlanResult = 1, 10, FromController;
    /// The recognised grasp, pool 1 slot 11 (`0x159`).
    GraspClass: GraspClassReport = 1, 11, FromController;
    /// The answer to a setting request, pool 1 slot 12 (`0x161`).
    SettingResponse: SettingResponse = 1, 12, FromController;
    /// One stage's calls and worst case, pool 1 slot 13 (`0x169`).
    StageCostReport: StageCostReport = 1, 13, FromController;
    /// One stage's total ticks, pool 1 slot 14 (`0x171`).
    StageTotalReport: StageTotalReport = 1, 14, FromController;
    /// The firmware's stack and static memory, pool 1 slot 15 (`0x179`).
    Footprint: Footprint = 1, 15, FromController;
}

impl MessageKind {
    /// The 11-bit identifier of this kind at `node`:
    /// `pool * 0x100 + slot * 8 + node` ([`crate::node`]).
    pub const fn can_id(self, node: NodeId) -> u16 {
        let code = self.code() as u16;
        ((code >> 4) << 8) | ((code & 0x0F) << 3) | node.get() as u16
    }

    /// The kind and node of standard identifier `id`; `None` for an
    /// identifier outside the rule (another protocol's).
    pub const fn from_id(id: u16) -> Option<(Self, NodeId)> {
        let pool = id >> 8;
        if pool > 1 || id & 0x80 != 0 {
            return None;
        }
        let Some(node) = NodeId::new((id & 0x07) as u8) else {
            return None;
        };
        let code = (pool << 4) as u8 | ((id >> 3) & 0x0F) as u8;
        match Self::from_code(code) {
            Some(kind) => Some((kind, node)),
            None => None,
        }
    }

    /// The 16-bit data ID that enters the CRC but is never transmitted:
    /// [`DATA_ID_HIGH_BYTE`], and the node (top three bits) with the code
    /// (low five) in the low byte, unique per kind and node.
    pub const fn data_id(self, node: NodeId) -> u16 {
        let low = ((node.get() - 1) << 5) | self.code();
        u16::from_le_bytes([low, DATA_ID_HIGH_BYTE])
    }

    /// The identifier at `node` as an [`embedded_can::StandardId`].
    pub const fn standard_id(self, node: NodeId) -> embedded_can::StandardId {
        match embedded_can::StandardId::new(self.can_id(node)) {
            Some(id) => id,
            // Every identifier of the rule is below 0x180.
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
    /// identifiers at the controller's node by [`MessageKind::can_id`]);
    /// every other identifier is another node's or another protocol's.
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
        let mut data_ids = [0u16; MessageKind::COUNT * NodeId::ALL.len()];
        let mut next = 0;
        for (i, kind) in MessageKind::ALL.iter().enumerate() {
            assert_eq!(kind.index(), i);
            assert_eq!(MessageKind::from_code(kind.code()), Some(*kind));
            for node in NodeId::ALL {
                assert_eq!(MessageKind::from_id(kind.can_id(node)), Some((*kind, node)));
                assert_eq!(kind.data_id(node) >> 8, u16::from(DATA_ID_HIGH_BYTE));
                data_ids[next] = kind.data_id(node);
                next += 1;
            }
        }
        data_ids.sort_unstable();
        assert!(data_ids.windows(2).all(|w| w[0] != w[1]), "data IDs unique");
        let received = MessageKind::ALL
            .iter()
            .filter(|k| k.direction() == Direction::ToController);
        assert!(received.eq(MessageKind::TO_CONTROLLER.iter()));
    }

    #[test]
    fn identifiers_outside_the_rule_are_no_kind() {
        let ours = |id: u16| MessageKind::from_id(id).is_some();
        // Node 0, bit 7, pools above 1, an unused slot.
        assert!(!ours(0x000) && !ours(0x008) && !ours(0x100));
        assert!(!ours(0x081) && !ours(0x181) && !ours(0x201));
        assert!(!ours(0x139));
        assert_eq!(
            (0..0x800u16).filter(|&id| ours(id)).count(),
            MessageKind::COUNT * NodeId::ALL.len()
        );
    }
}
