//! Acceptance filters that pass exactly the identifiers a controller
//! accepts.
//!
//! A mask filter passes an identifier when it equals the filter's in every
//! bit the mask has set. The identifiers are covered by aligned blocks (the
//! largest power-of-two block that starts at the lowest uncovered one and
//! lies wholly inside the set, as routes aggregate into prefixes), so that
//! the filters pass every identifier of the set and nothing else, with the
//! fewest such blocks. A controller's own identifiers are spaced eight
//! apart (the node is in the low three bits, `handctl_wire::node`), so its
//! filters are the same blocks taken over the kinds' codes, the node's bits
//! kept in every mask: for the catalogue's
//! [`MessageKind::TO_CONTROLLER`](handctl_wire::MessageKind::TO_CONTROLLER)
//! at node 1 that is five filters: `0x011` mask `0x7F7` (mode and grasp
//! commands), `0x021` mask `0x7E7` (the four potentiometer groups), `0x101`
//! mask `0x7E7` (four commands), `0x121` mask `0x7F7` (plan and cost
//! requests) and `0x131` mask `0x7FF` (setting requests).

use handctl_wire::{MessageKind, NodeId};

/// An 11-bit mask filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MaskFilter {
    /// The identifier to match.
    pub id: u16,
    /// The bits that must match.
    pub mask: u16,
}

impl MaskFilter {
    /// True when the filter passes standard identifier `id`.
    pub const fn passes(&self, id: u16) -> bool {
        (id & self.mask) == (self.id & self.mask)
    }
}

/// Why the filters do not fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterError {
    /// More filters are needed than the `capacity` the peripheral has.
    Full {
        /// Filters available.
        capacity: usize,
    },
    /// An identifier beyond 11 bits.
    NotStandard(u16),
}

impl core::fmt::Display for FilterError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            FilterError::Full { capacity } => {
                write!(f, "the identifiers need more than {capacity} mask filters")
            }
            FilterError::NotStandard(id) => write!(f, "{id:#x} is not an 11-bit identifier"),
        }
    }
}

impl core::error::Error for FilterError {}

/// The fewest aligned mask filters passing exactly `ids` (any order,
/// repeats allowed), into `out`; how many were written.
pub fn exact_filters(ids: &[u16], out: &mut [MaskFilter]) -> Result<usize, FilterError> {
    if let Some(&id) = ids.iter().find(|&&id| id > 0x7FF) {
        return Err(FilterError::NotStandard(id));
    }
    let wanted = |id: u32| ids.iter().any(|&x| u32::from(x) == id);
    let mut used = 0;
    let mut id = 0u32;
    while id <= 0x7FF {
        if !wanted(id) {
            id += 1;
            continue;
        }
        // The largest aligned block from `id` inside the set.
        let mut size = 1u32;
        while id.is_multiple_of(2 * size)
            && id + 2 * size - 1 <= 0x7FF
            && (id..id + 2 * size).all(wanted)
        {
            size *= 2;
        }
        let slot = out
            .get_mut(used)
            .ok_or(FilterError::Full { capacity: used })?;
        *slot = MaskFilter {
            id: id as u16,
            mask: (0x7FF & !(size - 1)) as u16,
        };
        used += 1;
        id += size;
    }
    Ok(used)
}

/// The filters of a controller's own identifiers at `node` (every message
/// kind sent to it, `MessageKind::TO_CONTROLLER`), into `out`; how many.
/// Each passes an aligned block of kind codes at that node and nothing
/// else.
pub fn controller_filters(node: NodeId, out: &mut [MaskFilter]) -> Result<usize, FilterError> {
    let wanted = |code: u8| {
        MessageKind::TO_CONTROLLER
            .iter()
            .any(|kind| kind.code() == code)
    };
    let mut used = 0;
    let mut code = 0u8;
    while code < 32 {
        if !wanted(code) {
            code += 1;
            continue;
        }
        // The largest aligned block of codes from `code` inside the set,
        // within one pool (16 codes).
        let mut size = 1u8;
        while size < 16 && code.is_multiple_of(2 * size) && (code..code + 2 * size).all(wanted) {
            size *= 2;
        }
        let Some(kind) = MessageKind::from_code(code) else {
            code += 1;
            continue;
        };
        let slot = out
            .get_mut(used)
            .ok_or(FilterError::Full { capacity: used })?;
        *slot = MaskFilter {
            id: kind.can_id(node),
            mask: 0x7FF & !(u16::from(size - 1) << 3),
        };
        used += 1;
        code += size;
    }
    Ok(used)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn accepted(node: NodeId) -> [u16; MessageKind::TO_CONTROLLER.len()] {
        MessageKind::TO_CONTROLLER.map(|k| k.can_id(node))
    }

    #[test]
    fn each_node_s_filters_pass_exactly_its_identifiers() {
        for node in NodeId::ALL {
            let mut out = [MaskFilter { id: 0, mask: 0 }; 14];
            let n = controller_filters(node, &mut out).unwrap();
            assert_eq!(n, 5, "node {node}");
            for id in 0..=0x7FFu16 {
                let passes = out[..n].iter().any(|f| f.passes(id));
                assert_eq!(
                    passes,
                    accepted(node).contains(&id),
                    "node {node}, {id:#05x}"
                );
            }
        }
    }

    #[test]
    fn node_1_needs_five_filters() {
        let mut out = [MaskFilter { id: 0, mask: 0 }; 5];
        let n = controller_filters(NodeId::DEFAULT, &mut out).unwrap();
        let expected = [
            (0x011, 0x7F7),
            (0x021, 0x7E7),
            (0x101, 0x7E7),
            (0x121, 0x7F7),
            (0x131, 0x7FF),
        ];
        assert_eq!(n, expected.len());
        for (filter, (id, mask)) in out.iter().zip(expected) {
            assert_eq!((filter.id, filter.mask), (id, mask));
        }
        let mut four = [MaskFilter { id: 0, mask: 0 }; 4];
        assert_eq!(
            controller_filters(NodeId::DEFAULT, &mut four),
            Err(FilterError::Full { capacity: 4 })
        );
    }

    #[test]
    fn too_few_filters_and_long_identifiers_are_errors() {
        let mut one = [MaskFilter { id: 0, mask: 0 }; 1];
        assert_eq!(
            exact_filters(&accepted(NodeId::DEFAULT), &mut one),
            Err(FilterError::Full { capacity: 1 })
        );
        assert_eq!(
            exact_filters(&[0x800], &mut one),
            Err(FilterError::NotStandard(0x800))
        );
        assert_eq!(exact_filters(&[], &mut one), Ok(0));
    }

    proptest::proptest! {
        /// Any set of identifiers: its filters pass it and nothing else.
        #[test]
        fn any_set_is_passed_exactly(ids in proptest::collection::vec(0u16..0x800, 0..40)) {
            let mut out = [MaskFilter { id: 0, mask: 0 }; 64];
            let n = exact_filters(&ids, &mut out).unwrap();
            for id in 0..=0x7FFu16 {
                let passes = out[..n].iter().any(|f| f.passes(id));
                proptest::prop_assert_eq!(passes, ids.contains(&id), "{:#05x}", id);
            }
        }
    }
}
