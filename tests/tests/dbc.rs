//! The DBC file and the message catalogue say the same thing, at every
//! node: `can/handctl.dbc` is node 1's, `handctl dbc --node N` node N's.

use handctl_core::wire::{MessageKind, NodeId};
use handctl_host_sim::files::dbc;
use handctl_tests::repository_root;

#[test]
fn the_shipped_dbc_is_node_1_s() {
    let shipped = std::fs::read_to_string(repository_root().join("can/handctl.dbc")).unwrap();
    assert_eq!(dbc::for_node(&shipped, NodeId::DEFAULT).unwrap(), shipped);
    assert_eq!(shipped, dbc::NODE_1);
}

#[test]
fn every_node_s_dbc_matches_the_catalogue() {
    for node in NodeId::ALL {
        dbc_matches_the_catalogue(&dbc::for_node(dbc::NODE_1, node).unwrap(), node);
    }
}

fn dbc_matches_the_catalogue(dbc: &str, node: NodeId) {
    let mut messages = Vec::new();
    let mut data_ids = Vec::new();
    for line in dbc.lines() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        match fields.as_slice() {
            ["BO_", id, _name, dlc, _sender] => {
                messages.push((id.parse::<u16>().unwrap(), dlc.parse::<u8>().unwrap()));
            }
            ["BA_", "\"E2EDataId\"", "BO_", id, value] => {
                data_ids.push((
                    id.parse::<u16>().unwrap(),
                    value.trim_end_matches(';').parse::<u16>().unwrap(),
                ));
            }
            _ => {}
        }
    }
    assert_eq!(messages.len(), MessageKind::COUNT);
    assert_eq!(data_ids.len(), MessageKind::COUNT);
    for kind in MessageKind::ALL {
        assert!(
            messages.contains(&(kind.can_id(node), kind.dlc())),
            "{kind:?} missing from the DBC"
        );
        assert!(
            data_ids.contains(&(kind.can_id(node), kind.data_id(node))),
            "{kind:?} data ID differs"
        );
    }
}
