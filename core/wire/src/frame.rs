//! A classic CAN 2.0 frame (at most 8 data bytes) that implements
//! [`embedded_can::Frame`], so every transport of the ecosystem can carry it.

use embedded_can::{ExtendedId, Id, StandardId};

/// A CAN 2.0 data or remote frame with up to 8 bytes, stored inline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct CanFrame {
    id: Id,
    remote: bool,
    dlc: u8,
    data: [u8; 8],
}

impl CanFrame {
    /// An empty data frame on identifier 0, to fill fixed arrays.
    pub const EMPTY: CanFrame = CanFrame {
        id: Id::Standard(StandardId::ZERO),
        remote: false,
        dlc: 0,
        data: [0; 8],
    };

    /// A data frame with an 11-bit identifier. `None` when `raw_id` does not
    /// fit in 11 bits or `data` is longer than 8 bytes.
    pub fn standard(raw_id: u16, data: &[u8]) -> Option<Self> {
        let id = StandardId::new(raw_id)?;
        Self::data_frame(Id::Standard(id), data)
    }

    /// An 8-byte data frame with an 11-bit identifier; cannot fail.
    pub const fn standard_8(id: StandardId, data: [u8; 8]) -> Self {
        CanFrame {
            id: Id::Standard(id),
            remote: false,
            dlc: 8,
            data,
        }
    }

    /// A data frame with a 29-bit identifier. `None` when `raw_id` does not
    /// fit in 29 bits or `data` is longer than 8 bytes.
    pub fn extended(raw_id: u32, data: &[u8]) -> Option<Self> {
        let id = ExtendedId::new(raw_id)?;
        Self::data_frame(Id::Extended(id), data)
    }

    fn data_frame(id: Id, data: &[u8]) -> Option<Self> {
        let mut bytes = [0u8; 8];
        bytes.get_mut(..data.len())?.copy_from_slice(data);
        Some(CanFrame {
            id,
            remote: false,
            dlc: data.len() as u8,
            data: bytes,
        })
    }

    /// A remote frame requesting `dlc` bytes. `None` when `dlc > 8`.
    pub fn remote(id: Id, dlc: u8) -> Option<Self> {
        (dlc <= 8).then_some(CanFrame {
            id,
            remote: true,
            dlc,
            data: [0; 8],
        })
    }

    /// The identifier.
    pub fn id(&self) -> Id {
        self.id
    }

    /// The identifier as a number (11 or 29 bits).
    pub fn raw_id(&self) -> u32 {
        match self.id {
            Id::Standard(id) => u32::from(id.as_raw()),
            Id::Extended(id) => id.as_raw(),
        }
    }

    /// The 11-bit identifier, or `None` for an extended frame.
    pub fn standard_id(&self) -> Option<u16> {
        match self.id {
            Id::Standard(id) => Some(id.as_raw()),
            Id::Extended(_) => None,
        }
    }

    /// True for a 29-bit identifier.
    pub fn is_extended(&self) -> bool {
        matches!(self.id, Id::Extended(_))
    }

    /// True for a remote (RTR) frame.
    pub fn is_remote(&self) -> bool {
        self.remote
    }

    /// The data length code, 0 to 8.
    pub fn dlc(&self) -> u8 {
        self.dlc
    }

    /// The data bytes (empty for a remote frame).
    pub fn data(&self) -> &[u8] {
        if self.remote {
            &[]
        } else {
            self.data.get(..usize::from(self.dlc)).unwrap_or(&[])
        }
    }
}

impl embedded_can::Frame for CanFrame {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        Self::data_frame(id.into(), data)
    }

    fn new_remote(id: impl Into<Id>, dlc: usize) -> Option<Self> {
        Self::remote(id.into(), u8::try_from(dlc).ok()?)
    }

    fn is_extended(&self) -> bool {
        CanFrame::is_extended(self)
    }

    fn is_remote_frame(&self) -> bool {
        self.remote
    }

    fn id(&self) -> Id {
        self.id
    }

    fn dlc(&self) -> usize {
        usize::from(self.dlc)
    }

    fn data(&self) -> &[u8] {
        CanFrame::data(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructors_reject_what_does_not_fit() {
        assert!(CanFrame::standard(0x800, &[]).is_none());
        assert!(CanFrame::standard(0x7FF, &[0; 9]).is_none());
        assert!(CanFrame::extended(0x2000_0000, &[]).is_none());
        let frame = CanFrame::standard(0x110, &[1, 2, 3]).unwrap();
        assert_eq!(frame.data(), &[1, 2, 3]);
        assert_eq!(frame.raw_id(), 0x110);
        assert!(CanFrame::remote(frame.id(), 9).is_none());
        assert_eq!(
            CanFrame::remote(frame.id(), 4).unwrap().data(),
            &[] as &[u8]
        );
    }
}
