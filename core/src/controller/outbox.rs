//! Caller-owned storage for the frames one controller step sends.

use crate::CanFrame;

/// A value that did not fit, handed back to the caller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CapacityError<T>(pub T);

/// Up to `N` outgoing frames, in the order they were produced.
///
/// A full outbox refuses further frames with [`CapacityError`], which holds
/// the refused frame. The controller counts such drops and reports them with
/// [`crate::wire::FaultFlags::TX_OVERFLOW`].
/// [`crate::controller::RECOMMENDED_OUTBOX`] (40) frames cover a step of
/// the current modes (4 joint commands, a heartbeat, up to 16 channel
/// faults and an error reset, 16 calibration results), but not one that
/// also sends a tracked grasp's five pose frames: that step's overflow is
/// counted and flagged.
#[derive(Clone, Debug)]
pub struct Outbox<const N: usize> {
    frames: [CanFrame; N],
    len: usize,
}

impl<const N: usize> Default for Outbox<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Outbox<N> {
    /// An empty outbox.
    pub const fn new() -> Self {
        Outbox {
            frames: [CanFrame::EMPTY; N],
            len: 0,
        }
    }

    /// Appends `frame`, or hands it back when full.
    pub fn push(&mut self, frame: CanFrame) -> Result<(), CapacityError<CanFrame>> {
        match self.frames.get_mut(self.len) {
            Some(slot) => {
                *slot = frame;
                self.len += 1;
                Ok(())
            }
            None => Err(CapacityError(frame)),
        }
    }

    /// The frames, oldest first.
    pub fn as_slice(&self) -> &[CanFrame] {
        self.frames.get(..self.len).unwrap_or(&[])
    }

    /// Number of frames held.
    pub const fn len(&self) -> usize {
        self.len
    }

    /// True when no frame is held.
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Removes every frame.
    pub fn clear(&mut self) {
        self.len = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_outbox_hands_the_frame_back() {
        let mut outbox = Outbox::<1>::new();
        let a = CanFrame::standard(1, &[1]).unwrap();
        let b = CanFrame::standard(2, &[2]).unwrap();
        assert_eq!(outbox.push(a), Ok(()));
        assert_eq!(outbox.push(b), Err(CapacityError(b)));
        assert_eq!(outbox.as_slice(), &[a]);
        outbox.clear();
        assert!(outbox.is_empty());
    }
}
