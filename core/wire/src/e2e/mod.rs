//! End-to-end (E2E) protection of every handctl message, in the manner of
//! AUTOSAR E2E profile 1 for an 8-byte CAN payload:
//!
//! | byte | content |
//! |------|---------|
//! | 0    | CRC-8H2F over the 16-bit data ID (low byte, then high byte) and bytes 1..8 |
//! | 1    | bits 0-3: alive counter (0..=15, +1 per transmission); bits 4-7: message-specific |
//! | 2..8 | signals |
//!
//! The data ID is not transmitted: sender and receiver know it from the
//! message catalogue ([`crate::MessageKind::data_id`]). A frame that
//! arrives on the wrong identifier, or a payload of one message replayed as
//! another, fails the CRC. All data IDs share their high byte, so two of them
//! differ in one byte only, and a one-byte difference always changes a CRC
//! (see [`crc8`]): a wrong data ID is detected with certainty, not with
//! probability 255/256.

pub mod counter;
pub mod crc8;
pub mod supervision;

pub use counter::{AliveCounter, CounterMonitor, CounterStatus};
pub use crc8::Crc8H2f;
pub use supervision::{CheckStatus, Supervision, SupervisionConfig, SupervisionState};

/// Length of every E2E-protected payload.
pub const PAYLOAD_LEN: usize = 8;

/// The CRC of an 8-byte payload under `data_id`: CRC-8H2F over
/// `[data_id as u8, (data_id >> 8) as u8, payload[1], .., payload[7]]`.
/// Byte 0 of `payload` (the CRC field itself) is not read.
pub fn payload_crc(data_id: u16, payload: &[u8; PAYLOAD_LEN]) -> u8 {
    let [id_low, id_high] = data_id.to_le_bytes();
    let mut crc = Crc8H2f::new();
    crc.update(&[id_low, id_high]);
    crc.update(payload.get(1..).unwrap_or(&[]));
    crc.finish()
}

/// Writes the counter into the low nibble of byte 1 (keeping its high nibble)
/// and the CRC into byte 0.
pub fn protect(data_id: u16, counter: AliveCounter, payload: &mut [u8; PAYLOAD_LEN]) {
    payload[1] = (payload[1] & 0xF0) | counter.value();
    payload[0] = payload_crc(data_id, payload);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protect_writes_a_crc_that_payload_crc_confirms() {
        let mut payload = [0, 0x50, 1, 2, 3, 4, 5, 6];
        protect(0xD710, AliveCounter::new(7).unwrap(), &mut payload);
        assert_eq!(payload[1], 0x57);
        assert_eq!(payload[0], payload_crc(0xD710, &payload));
        assert_ne!(payload[0], payload_crc(0xD711, &payload));
    }

    /// Exhaustive: for every payload pattern tried, no two data IDs that differ
    /// only in the low byte give the same CRC.
    #[test]
    fn data_ids_with_one_shared_byte_never_collide() {
        let payloads = [[0u8; 8], [0, 0x3C, 0xFF, 0, 0x12, 0x34, 0x56, 0x78]];
        for payload in payloads {
            let mut seen = [false; 256];
            for low in 0..=255u16 {
                let crc = payload_crc(0xD700 | low, &payload);
                assert!(!seen[usize::from(crc)], "collision at {low:#x}");
                seen[usize::from(crc)] = true;
            }
        }
    }
}
