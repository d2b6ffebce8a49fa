//! Acceptance filters that pass exactly the identifiers a controller
//! accepts.
//!
//! A mask filter passes an identifier when it equals the filter's in every
//! bit the mask has set. The identifiers are covered by aligned blocks (the
//! largest power-of-two block that starts at the lowest uncovered one and
//! lies wholly inside the set, as routes aggregate into prefixes), so that
//! the filters pass every identifier of the set and nothing else, with the
//! fewest such blocks. For the catalogue's
//! [`MessageKind::TO_CONTROLLER`](handctl_wire::MessageKind::TO_CONTROLLER)
//! that is two filters: `0x0A0` mask `0x7F8` (the eight commands) and
//! `0x110` mask `0x7FC` (the four potentiometer groups).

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

/// The filters of the controller's own identifiers (every message kind
/// sent to it, `MessageKind::TO_CONTROLLER`), into `out`; how many.
pub fn controller_filters(out: &mut [MaskFilter]) -> Result<usize, FilterError> {
    exact_filters(
        &handctl_wire::MessageKind::TO_CONTROLLER.map(|kind| kind.can_id()),
        out,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use handctl_wire::MessageKind;

    #[test]
    fn the_controller_filters_are_the_catalogue_s() {
        let mut out = [MaskFilter { id: 0, mask: 0 }; 4];
        let mut expected = [MaskFilter { id: 0, mask: 0 }; 4];
        assert_eq!(controller_filters(&mut out), Ok(2));
        assert_eq!(exact_filters(&accepted(), &mut expected), Ok(2));
        assert_eq!(out, expected);
    }

    fn accepted() -> [u16; MessageKind::TO_CONTROLLER.len()] {
        MessageKind::TO_CONTROLLER.map(|k| k.can_id())
    }

    #[test]
    fn the_catalogue_needs_two_filters_that_pass_exactly_its_identifiers() {
        let mut out = [MaskFilter { id: 0, mask: 0 }; 28];
        let n = exact_filters(&accepted(), &mut out).unwrap();
        assert_eq!(
            &out[..n],
            &[
                MaskFilter {
                    id: 0x0A0,
                    mask: 0x7F8
                },
                MaskFilter {
                    id: 0x110,
                    mask: 0x7FC
                }
            ]
        );
        for id in 0..=0x7FFu16 {
            let passes = out[..n].iter().any(|f| f.passes(id));
            assert_eq!(passes, accepted().contains(&id), "{id:#05x}");
        }
    }

    #[test]
    fn too_few_filters_and_long_identifiers_are_errors() {
        let mut one = [MaskFilter { id: 0, mask: 0 }; 1];
        assert_eq!(
            exact_filters(&accepted(), &mut one),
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
