//! The DBC file and the message catalogue say the same thing.

use handctl_core::wire::MessageKind;
use handctl_tests::repository_root;

#[test]
fn dbc_matches_the_catalogue() {
    let dbc = std::fs::read_to_string(repository_root().join("can/handctl.dbc")).unwrap();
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
            messages.contains(&(kind.can_id(), kind.dlc())),
            "{kind:?} missing from the DBC"
        );
        assert!(
            data_ids.contains(&(kind.can_id(), kind.data_id())),
            "{kind:?} data ID differs"
        );
    }
}
