//! Where the calibration record lives: a trait, so that a board keeps it in
//! a flash page, an EEPROM or, in QEMU, RAM that a restart does not clear.

use super::record::RECORD_LEN;

/// Persistent storage for one calibration record.
pub trait CalibrationStore {
    /// The storage's error.
    type Error: core::fmt::Debug;

    /// Reads the stored bytes into `out`; `Ok(false)` when nothing was ever
    /// stored (erased flash).
    fn load(&mut self, out: &mut [u8; RECORD_LEN]) -> Result<bool, Self::Error>;

    /// Replaces the stored bytes (a flash page is erased and written).
    fn save(&mut self, record: &[u8; RECORD_LEN]) -> Result<(), Self::Error>;

    /// True when a record outlives a power cycle (flash). A store that
    /// does not (RAM, the emulated board's retained section) starts empty
    /// by design, so an empty one is no sign of an uncalibrated device.
    fn survives_power_off(&self) -> bool {
        false
    }
}

/// A store in caller-owned RAM: the host simulator's and, placed in a
/// section the start-up code does not clear, QEMU's.
#[derive(Clone, Debug)]
pub struct RamStore {
    bytes: [u8; RECORD_LEN],
    written: bool,
}

impl Default for RamStore {
    fn default() -> Self {
        Self::new()
    }
}

impl RamStore {
    /// An empty (erased) store.
    pub const fn new() -> Self {
        RamStore {
            bytes: [0xFF; RECORD_LEN],
            written: false,
        }
    }

    /// The raw bytes, e.g. to corrupt them in a test.
    pub fn bytes_mut(&mut self) -> &mut [u8; RECORD_LEN] {
        &mut self.bytes
    }
}

/// A RAM store cannot fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Infallible {}

impl CalibrationStore for RamStore {
    type Error = Infallible;

    fn load(&mut self, out: &mut [u8; RECORD_LEN]) -> Result<bool, Infallible> {
        *out = self.bytes;
        Ok(self.written)
    }

    fn save(&mut self, record: &[u8; RECORD_LEN]) -> Result<(), Infallible> {
        self.bytes = *record;
        self.written = true;
        Ok(())
    }
}
