//! The DBC file of a node: `can/handctl.dbc` is node 1's; every other
//! node's is the same file with each message's identifier and data ID
//! moved by the identifier rule (`handctl_wire::node`).

use handctl_core::wire::{MessageKind, NodeId};

/// `can/handctl.dbc`, node 1's DBC, as shipped.
pub const NODE_1: &str = include_str!("../../../can/handctl.dbc");

/// Line prefixes followed by a message identifier (decimal, as DBC writes
/// it).
const ID_PREFIXES: [&str; 6] = [
    "BO_ ",
    "CM_ BO_ ",
    "CM_ SG_ ",
    "VAL_ ",
    "SG_MUL_VAL_ ",
    "BO_TX_BU_ ",
];

/// Why a DBC could not be moved to another node.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum DbcError {
    /// A message identifier the catalogue does not have at node 1.
    #[error("line {line}: identifier {id} is no handctl message of node 1")]
    UnknownId {
        /// The line, from 1.
        line: usize,
        /// The identifier.
        id: u32,
    },
}

/// The DBC of `node`, from node 1's `template`: every identifier of node 1
/// replaced by the same kind's at `node`, every `E2EDataId` by its data ID
/// at `node`; nothing else changes.
pub fn for_node(template: &str, node: NodeId) -> Result<String, DbcError> {
    let mut out = String::with_capacity(template.len());
    for (number, line) in (1..).zip(template.split_inclusive('\n')) {
        out.push_str(&moved_line(line, number, node)?);
    }
    Ok(out)
}

/// One line of the template at `node`.
fn moved_line(line: &str, number: usize, node: NodeId) -> Result<String, DbcError> {
    let (prefix, rest, data_id) = if let Some(rest) = line.strip_prefix("BA_ \"E2EDataId\" BO_ ") {
        ("BA_ \"E2EDataId\" BO_ ", rest, true)
    } else if let Some(rest) = line
        .strip_prefix("BA_ \"")
        .and_then(|r| r.split_once("\" BO_ "))
        .map(|(_, rest)| rest)
    {
        (&line[..line.len() - rest.len()], rest, false)
    } else if let Some(prefix) = ID_PREFIXES.iter().find(|p| line.starts_with(**p)) {
        (*prefix, &line[prefix.len()..], false)
    } else {
        return Ok(line.to_string());
    };
    let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
    let Ok(id) = rest[..digits].parse::<u32>() else {
        return Ok(line.to_string());
    };
    let kind = u16::try_from(id)
        .ok()
        .and_then(MessageKind::from_id)
        .filter(|&(_, at)| at == NodeId::DEFAULT)
        .map(|(kind, _)| kind)
        .ok_or(DbcError::UnknownId { line: number, id })?;
    let tail = &rest[digits..];
    let tail = if data_id {
        format!(" {};{}", kind.data_id(node), line_end(tail))
    } else {
        tail.to_string()
    };
    Ok(format!("{prefix}{}{tail}", kind.can_id(node)))
}

/// The line ending of `text` (the template's own, or none at the end).
fn line_end(text: &str) -> &str {
    let trimmed = text.trim_end_matches(['\r', '\n']);
    &text[trimmed.len()..]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_1_s_dbc_is_the_template() {
        assert_eq!(for_node(NODE_1, NodeId::DEFAULT).unwrap(), NODE_1);
    }

    #[test]
    fn another_node_s_dbc_moves_identifiers_and_data_ids_only() {
        let node = NodeId::new(5).unwrap();
        let moved = for_node(NODE_1, node).unwrap();
        assert_eq!(moved.lines().count(), NODE_1.lines().count());
        let pot = MessageKind::PotSamples(2);
        assert!(moved.contains(&format!(
            "BO_ {} PotSamples2: 8 EXOSKELETON",
            pot.can_id(node)
        )));
        assert!(moved.contains(&format!(
            "BA_ \"E2EDataId\" BO_ {} {};",
            pot.can_id(node),
            pot.data_id(node)
        )));
        assert_eq!(
            for_node("BO_ 2047 Other: 8 HOST\n", node),
            Err(DbcError::UnknownId { line: 1, id: 2047 })
        );
    }
}
