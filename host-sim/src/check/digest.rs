//! The digest the runs report of what a controller sent: FNV-1a 64, the
//! same on every machine and build, so two runs' digests are equal exactly
//! when (barring a collision) they saw the same bytes.

use handctl_core::CanFrame;

/// FNV-1a 64 over bytes or frames, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameDigest(u64);

impl Default for FrameDigest {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameDigest {
    /// The empty digest (FNV-1a's offset basis).
    pub const fn new() -> Self {
        FrameDigest(0xcbf2_9ce4_8422_2325)
    }

    /// Adds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3);
        }
    }

    /// Adds a whole frame: its identifier (four bytes, little-endian, bit
    /// 31 set for an extended one), its length and its data.
    pub fn frame(&mut self, frame: &CanFrame) {
        let extended = if frame.is_extended() { 1 << 31 } else { 0 };
        self.update(&(frame.raw_id() | extended).to_le_bytes());
        self.update(&[frame.dlc()]);
        self.update(frame.data());
    }

    /// Sixteen hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_vectors_and_frame_fields() {
        // FNV-1a 64 of "" and "a".
        assert_eq!(FrameDigest::new().hex(), "cbf29ce484222325");
        let mut a = FrameDigest::new();
        a.update(b"a");
        assert_eq!(a.hex(), "af63dc4c8601ec8c");
        // Identifier, kind, length and data each count.
        let frames = [
            CanFrame::standard(0x200, &[1, 2]).unwrap(),
            CanFrame::standard(0x201, &[1, 2]).unwrap(),
            CanFrame::extended(0x200, &[1, 2]).unwrap(),
            CanFrame::standard(0x200, &[1, 2, 0]).unwrap(),
            CanFrame::standard(0x200, &[1, 3]).unwrap(),
        ];
        let digests: Vec<String> = frames
            .iter()
            .map(|f| {
                let mut d = FrameDigest::new();
                d.frame(f);
                d.hex()
            })
            .collect();
        for (i, x) in digests.iter().enumerate() {
            for y in digests.iter().skip(i + 1) {
                assert_ne!(x, y);
            }
        }
    }
}
