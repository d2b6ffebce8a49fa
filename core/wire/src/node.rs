//! The node ID: which controller on a shared bus a frame is from or for.
//!
//! Every identifier of the protocol derives from a [`MessageKind`] and a
//! [`NodeId`] by one rule ([`MessageKind::can_id`]): the kind picks one of
//! 32 slots in two pools, the node the low three bits,
//!
//! ```text
//! identifier = pool * 0x100 + slot * 8 + node      pool 0..=1, slot 0..=15, node 1..=7
//! ```
//!
//! so pool 0 lies in `0x001..=0x07F` and pool 1 in `0x101..=0x17F`. Those
//! are two of the ranges CiA 301 lists as restricted CAN-IDs (no CANopen
//! device may configure a communication object on them), and no predefined object
//! of any CANopen node 1-127 lies there either: NMT is `0x000`, SYNC
//! `0x080`, TIME `0x100`, and the emergency, PDO, SDO and heartbeat objects
//! are `0x080 + n` to `0x700 + n` with `n` 1-127. A node ID fits in the
//! three bits those ranges leave below the slot, hence 1 to 7: a bus of two
//! hands, their gloves and spares has room, and a larger rig is a second
//! bus. `docs/protocol.md` has the table and the check over every pair.
//!
//! [`MessageKind`]: crate::MessageKind
//! [`MessageKind::can_id`]: crate::MessageKind::can_id

/// A node ID, 1 to 7 ([`NodeId::MIN`], [`NodeId::MAX`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(u8);

impl NodeId {
    /// The smallest node ID.
    pub const MIN: u8 = 1;
    /// The largest node ID.
    pub const MAX: u8 = 7;
    /// The node ID of a controller that was never configured.
    pub const DEFAULT: NodeId = NodeId(1);
    /// Every node ID, in order.
    pub const ALL: [NodeId; 7] = [
        NodeId(1),
        NodeId(2),
        NodeId(3),
        NodeId(4),
        NodeId(5),
        NodeId(6),
        NodeId(7),
    ];

    /// The node ID `id`; `None` outside 1 to 7.
    pub const fn new(id: u8) -> Option<Self> {
        if id >= Self::MIN && id <= Self::MAX {
            Some(NodeId(id))
        } else {
            None
        }
    }

    /// The number, 1 to 7.
    pub const fn get(self) -> u8 {
        self.0
    }
}

impl Default for NodeId {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl core::fmt::Display for NodeId {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_ids_are_one_to_seven() {
        assert_eq!(NodeId::new(0), None);
        assert_eq!(NodeId::new(8), None);
        for (n, node) in (1u8..).zip(NodeId::ALL) {
            assert_eq!(NodeId::new(n), Some(node));
            assert_eq!(node.get(), n);
        }
    }
}
