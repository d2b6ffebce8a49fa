//! A shared bus: handctl nodes beside each other and beside CANopen.
//!
//! Every identifier of every handctl node (1-7) against every predefined
//! object of every CANopen node (CiA 301's predefined connection set, nodes
//! 1-127), and against the ranges CiA 301 restricts; every node's
//! identifiers against every other's.

use handctl_core::wire::{MessageKind, NodeId};
use std::collections::BTreeMap;

/// The predefined objects of CANopen node `m`, and the broadcast ones, by
/// identifier.
fn canopen_objects() -> BTreeMap<u16, String> {
    let mut objects = BTreeMap::new();
    objects.insert(0x000, "NMT".to_string());
    objects.insert(0x080, "SYNC".to_string());
    objects.insert(0x100, "TIME".to_string());
    objects.insert(0x7E4, "LSS response".to_string());
    objects.insert(0x7E5, "LSS request".to_string());
    let per_node = [
        (0x080, "EMCY"),
        (0x180, "TPDO1"),
        (0x200, "RPDO1"),
        (0x280, "TPDO2"),
        (0x300, "RPDO2"),
        (0x380, "TPDO3"),
        (0x400, "RPDO3"),
        (0x480, "TPDO4"),
        (0x500, "RPDO4"),
        (0x580, "SDO response"),
        (0x600, "SDO request"),
        (0x700, "heartbeat"),
    ];
    for m in 1..=127u16 {
        for (base, name) in per_node {
            objects.insert(base + m, format!("{name} of CANopen node {m}"));
        }
    }
    objects
}

#[test]
fn no_handctl_identifier_is_a_canopen_object_of_any_node() {
    let canopen = canopen_objects();
    assert_eq!(canopen.len(), 5 + 12 * 127);
    let mut checked = 0;
    for node in NodeId::ALL {
        for kind in MessageKind::ALL {
            let id = kind.can_id(node);
            assert!(
                !canopen.contains_key(&id),
                "{kind:?} of node {node} at {id:#05x} is the {}",
                canopen[&id]
            );
            // Inside CiA 301's restricted CAN-IDs 0x001-0x07F and
            // 0x101-0x17F, where no CANopen object may be configured.
            assert!((0x001..=0x07F).contains(&id) || (0x101..=0x17F).contains(&id));
            checked += 1;
        }
    }
    assert_eq!(checked, 7 * MessageKind::COUNT);
}

#[test]
fn two_nodes_never_share_an_identifier_or_a_data_id() {
    let mut owner = BTreeMap::new();
    let mut data_ids = BTreeMap::new();
    for node in NodeId::ALL {
        for kind in MessageKind::ALL {
            if let Some(previous) = owner.insert(kind.can_id(node), (node, kind)) {
                panic!("{kind:?} of node {node} and {previous:?} share an identifier");
            }
            if let Some(previous) = data_ids.insert(kind.data_id(node), (node, kind)) {
                panic!("{kind:?} of node {node} and {previous:?} share a data ID");
            }
            assert_eq!(MessageKind::from_id(kind.can_id(node)), Some((kind, node)));
        }
    }
}
