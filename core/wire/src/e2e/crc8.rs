//! CRC-8H2F (AUTOSAR): polynomial 0x2F, initial value 0xFF, final XOR 0xFF,
//! no reflection. Check value over `b"123456789"`: 0xDF.
//!
//! Chosen for an 8-byte CAN payload because it detects every 1-, 2- and 3-bit
//! error in it (Hamming distance 4 at this length), where SAE J1850 (0x1D)
//! misses some 3-bit patterns. Like every CRC it is linear: a difference
//! confined to one byte, at any position, always changes the result, because
//! the degree-8 generator cannot divide a nonzero polynomial of degree below 8
//! multiplied by a power of x.
//!
//! Cost: one 256-byte table in flash, one lookup and one XOR per byte. The
//! table and the loop are the `crc` crate's (`CRC_8_AUTOSAR`); this module
//! checks them against the bitwise definition and AUTOSAR's examples.

/// The generator polynomial without its x^8 term.
pub const POLYNOMIAL: u8 = 0x2F;
#[cfg(test)]
const INITIAL: u8 = 0xFF;
#[cfg(test)]
const FINAL_XOR: u8 = 0xFF;

/// The algorithm, with its table built at compile time.
const CRC_8H2F: crc::Crc<u8> = crc::Crc::<u8>::new(&crc::CRC_8_AUTOSAR);

/// A running CRC-8H2F computation.
#[derive(Clone)]
pub struct Crc8H2f {
    digest: crc::Digest<'static, u8>,
}

impl core::fmt::Debug for Crc8H2f {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Crc8H2f").finish_non_exhaustive()
    }
}

impl Default for Crc8H2f {
    fn default() -> Self {
        Self::new()
    }
}

impl Crc8H2f {
    /// A computation over no bytes yet.
    pub const fn new() -> Self {
        Crc8H2f {
            digest: CRC_8H2F.digest(),
        }
    }

    /// Feeds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        self.digest.update(bytes);
    }

    /// The CRC of everything fed so far.
    pub fn finish(self) -> u8 {
        self.digest.finalize()
    }

    /// The CRC of `bytes` in one call.
    pub fn checksum(bytes: &[u8]) -> u8 {
        CRC_8H2F.checksum(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bitwise(bytes: &[u8]) -> u8 {
        let mut crc = INITIAL;
        for &byte in bytes {
            crc ^= byte;
            for _ in 0..8 {
                crc = if crc & 0x80 != 0 {
                    (crc << 1) ^ POLYNOMIAL
                } else {
                    crc << 1
                };
            }
        }
        crc ^ FINAL_XOR
    }

    #[test]
    fn check_value_matches_the_autosar_specification() {
        assert_eq!(Crc8H2f::checksum(b"123456789"), 0xDF);
        // AUTOSAR SWS CRC library, CRC8H2F examples.
        assert_eq!(Crc8H2f::checksum(&[0x00, 0x00, 0x00, 0x00]), 0x12);
        assert_eq!(Crc8H2f::checksum(&[0xF2, 0x01, 0x83]), 0xC2);
        assert_eq!(Crc8H2f::checksum(&[0x0F, 0xAA, 0x00, 0x55]), 0xC6);
        assert_eq!(Crc8H2f::checksum(&[0x00, 0xFF, 0x55, 0x11]), 0x77);
        assert_eq!(
            Crc8H2f::checksum(&[0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF]),
            0x11
        );
        assert_eq!(Crc8H2f::checksum(&[0x92, 0x6B, 0x55]), 0x33);
        assert_eq!(Crc8H2f::checksum(&[0xFF, 0xFF, 0xFF, 0xFF]), 0x6C);
    }

    proptest::proptest! {
        #[test]
        fn table_agrees_with_the_bitwise_definition(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..32)) {
            proptest::prop_assert_eq!(Crc8H2f::checksum(&bytes), bitwise(&bytes));
            // Fed in two parts, the same.
            let mut crc = Crc8H2f::new();
            let (a, b) = bytes.split_at(bytes.len() / 2);
            crc.update(a);
            crc.update(b);
            proptest::prop_assert_eq!(crc.finish(), bitwise(&bytes));
        }
    }
}
