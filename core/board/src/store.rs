//! The calibration record in flash, wear-levelled and safe against a power
//! cut, behind the core's [`CalibrationStore`].
//!
//! The record lives in a map of [`sequential-storage`](sequential_storage)
//! on a dedicated range of flash pages (at least two): every save appends
//! the record as a new item and the newest is the one read, pages are
//! erased only when full, in turn (wear levelling), and an interrupted write
//! or erase leaves either the old record or the new one, never a mixture
//! (the crate's item headers carry a CRC, and the record its own magic and
//! CRC, which [`CalibrationRecord::parse`] checks). A store whose flash is
//! beyond repair answers [`StoreError::Corrupted`]: the firmware then boots
//! on the nominal calibration, as it does with an empty store.
//!
//! The crate is asynchronous; a board's flash driver completes each
//! operation before it returns, so each call is driven to completion with
//! `embassy_futures::block_on`, and [`Blocking`] lends a HAL's blocking
//! driver (`embedded_storage::nor_flash::NorFlash`, as stm32f4xx-hal's)
//! the asynchronous traits.
//!
//! [`CalibrationRecord::parse`]: handctl_core::acquisition::CalibrationRecord::parse

use core::ops::Range;
use embedded_storage_async::nor_flash::NorFlash;
use handctl_core::acquisition::{CalibrationStore, RECORD_LEN};
use sequential_storage::cache::NoCache;
use sequential_storage::map::{fetch_item, store_item};

/// A blocking flash driver as an asynchronous one: each operation completes
/// before its future is first polled to the end.
pub struct Blocking<F>(pub F);

impl<F: embedded_storage::nor_flash::ErrorType> embedded_storage_async::nor_flash::ErrorType
    for Blocking<F>
{
    type Error = F::Error;
}

impl<F: embedded_storage::nor_flash::ReadNorFlash> embedded_storage_async::nor_flash::ReadNorFlash
    for Blocking<F>
{
    const READ_SIZE: usize = F::READ_SIZE;

    async fn read(&mut self, offset: u32, bytes: &mut [u8]) -> Result<(), Self::Error> {
        self.0.read(offset, bytes)
    }

    fn capacity(&self) -> usize {
        self.0.capacity()
    }
}

impl<F: embedded_storage::nor_flash::NorFlash> NorFlash for Blocking<F> {
    const WRITE_SIZE: usize = F::WRITE_SIZE;
    const ERASE_SIZE: usize = F::ERASE_SIZE;

    async fn erase(&mut self, from: u32, to: u32) -> Result<(), Self::Error> {
        self.0.erase(from, to)
    }

    async fn write(&mut self, offset: u32, bytes: &[u8]) -> Result<(), Self::Error> {
        self.0.write(offset, bytes)
    }
}

/// The map key of the calibration record.
const CALIBRATION_KEY: u8 = 1;

/// Room for one item: the record, its key and the crate's alignment.
const BUFFER_LEN: usize = RECORD_LEN + 32;

/// Why the store failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StoreError<E> {
    /// The flash driver's error.
    Flash(E),
    /// The pages hold something the map cannot read back.
    Corrupted,
    /// The range is too small for a record (or not two pages).
    Full,
}

impl<E> StoreError<E> {
    fn of(error: sequential_storage::Error<E>) -> Self {
        match error {
            sequential_storage::Error::Storage { value, .. } => StoreError::Flash(value),
            sequential_storage::Error::Corrupted { .. } => StoreError::Corrupted,
            _ => StoreError::Full,
        }
    }
}

/// The calibration record in `range` of `flash`.
pub struct FlashStore<F: NorFlash> {
    flash: F,
    range: Range<u32>,
    buffer: [u8; BUFFER_LEN],
}

impl<F: NorFlash> FlashStore<F> {
    /// A store on `range` (page-aligned, two pages or more) of `flash`.
    pub const fn new(flash: F, range: Range<u32>) -> Self {
        FlashStore {
            flash,
            range,
            buffer: [0; BUFFER_LEN],
        }
    }

    /// The flash back, for a test or a board that shares it.
    pub fn release(self) -> F {
        self.flash
    }
}

impl<F: NorFlash> CalibrationStore for FlashStore<F>
where
    F::Error: core::fmt::Debug,
{
    type Error = StoreError<F::Error>;

    /// Reads the newest item whatever its length: a shorter one (a version
    /// 1 record, 122 bytes, written by firmware before the settings) fills
    /// the front of `out`, the rest erased (`0xFF`), and the record's own
    /// version says how to read it.
    fn load(&mut self, out: &mut [u8; RECORD_LEN]) -> Result<bool, Self::Error> {
        let found = embassy_futures::block_on(fetch_item::<u8, &[u8], _>(
            &mut self.flash,
            self.range.clone(),
            &mut NoCache::new(),
            &mut self.buffer,
            &CALIBRATION_KEY,
        ))
        .map_err(StoreError::of)?;
        match found {
            Some(item) => {
                out.fill(0xFF);
                let len = item.len().min(RECORD_LEN);
                if let (Some(to), Some(from)) = (out.get_mut(..len), item.get(..len)) {
                    to.copy_from_slice(from);
                }
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// Flash: the record outlives a power cycle.
    fn survives_power_off(&self) -> bool {
        true
    }

    fn save(&mut self, record: &[u8; RECORD_LEN]) -> Result<(), Self::Error> {
        embassy_futures::block_on(store_item::<u8, [u8; RECORD_LEN], _>(
            &mut self.flash,
            self.range.clone(),
            &mut NoCache::new(),
            &mut self.buffer,
            &CALIBRATION_KEY,
            record,
        ))
        .map_err(StoreError::of)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handctl_core::acquisition::CalibrationRecord;
    use handctl_core::calibration::{Calibration, ChannelCalibration};
    use sequential_storage::mock_flash::{MockFlashBase, WriteCountCheck};

    /// Four pages of 256 words of 4 bytes (the F446's sectors are larger;
    /// the map's logic is the same at any page size).
    type Flash = MockFlashBase<4, 4, 256>;

    /// A blocking flash in RAM with the F446's write granularity (one
    /// byte) and erase value (0xFF), for [`Blocking`].
    struct RamFlash([u8; 4 * 1024]);

    impl embedded_storage::nor_flash::ErrorType for RamFlash {
        type Error = embedded_storage::nor_flash::NorFlashErrorKind;
    }

    impl embedded_storage::nor_flash::ReadNorFlash for RamFlash {
        const READ_SIZE: usize = 1;
        fn read(&mut self, offset: u32, bytes: &mut [u8]) -> Result<(), Self::Error> {
            let start = offset as usize;
            bytes.copy_from_slice(&self.0[start..start + bytes.len()]);
            Ok(())
        }
        fn capacity(&self) -> usize {
            self.0.len()
        }
    }

    impl embedded_storage::nor_flash::NorFlash for RamFlash {
        const WRITE_SIZE: usize = 1;
        const ERASE_SIZE: usize = 1024;
        fn erase(&mut self, from: u32, to: u32) -> Result<(), Self::Error> {
            self.0[from as usize..to as usize].fill(0xFF);
            Ok(())
        }
        fn write(&mut self, offset: u32, bytes: &[u8]) -> Result<(), Self::Error> {
            // NOR flash clears bits; it never sets them.
            for (cell, byte) in self.0[offset as usize..].iter_mut().zip(bytes) {
                *cell &= byte;
            }
            Ok(())
        }
    }

    #[test]
    fn a_blocking_driver_keeps_the_records_through_the_adapter() {
        let mut s = FlashStore::new(Blocking(RamFlash([0xFF; 4 * 1024])), 0..4 * 1024);
        let mut out = [0; RECORD_LEN];
        assert_eq!(s.load(&mut out), Ok(false));
        for k in 0..40 {
            s.save(&record(k)).unwrap();
            assert_eq!(s.load(&mut out), Ok(true));
            assert_eq!(out, record(k));
        }
        // A fresh store on the same flash (a reboot) reads the last one.
        let mut rebooted = FlashStore::new(s.release(), 0..4 * 1024);
        assert_eq!(rebooted.load(&mut out), Ok(true));
        assert_eq!(out, record(39));
    }

    fn record(k: u8) -> [u8; RECORD_LEN] {
        let mut calibration = Calibration::NOMINAL;
        calibration.channels[0] =
            ChannelCalibration::new(2000 + u16::from(k), 4_800_000, false).unwrap();
        CalibrationRecord::calibration_only(calibration).emit()
    }

    fn store(flash: Flash) -> FlashStore<Flash> {
        FlashStore::new(flash, Flash::FULL_FLASH_RANGE)
    }

    #[test]
    fn an_empty_store_has_no_record_and_a_saved_one_reads_back() {
        let mut s = store(Flash::new(WriteCountCheck::Twice, None, true));
        let mut out = [0; RECORD_LEN];
        assert_eq!(s.load(&mut out), Ok(false));
        for k in 0..200 {
            s.save(&record(k)).unwrap();
            assert_eq!(s.load(&mut out), Ok(true));
            assert_eq!(out, record(k), "save {k}");
        }
    }

    /// A power cut after every possible number of bytes of a save (the
    /// hundredth, so pages have filled and are being erased and moved):
    /// after the restart the store holds the old record or the new one,
    /// each whole (its CRC checks), and the next save works.
    #[test]
    fn a_power_cut_at_any_byte_leaves_the_old_record_or_the_new() {
        // Eight saves in a row, each cut at every byte: one of them fills a
        // page and moves the record to an erased one.
        for saved in 100..108u8 {
            power_cuts_during_save(saved);
        }
    }

    fn power_cuts_during_save(saved: u8) {
        let mut prepared = store(Flash::new(WriteCountCheck::Twice, None, true));
        for k in 0..saved {
            prepared.save(&record(k)).unwrap();
        }
        let before = prepared.release();
        let (old, new) = (record(saved - 1), record(saved));
        let mut cut_at = 0u32;
        loop {
            let mut flash = Flash::new(WriteCountCheck::Twice, Some(cut_at), true);
            flash.as_bytes_mut().copy_from_slice(before.as_bytes());
            let start = flash.stats_snapshot();
            let mut s = store(flash);
            let finished = s.save(&new).is_ok();
            let mut flash = s.release();
            if finished && start.compare_to(flash.stats_snapshot()).erases > 0 {
                ERASED.store(true, core::sync::atomic::Ordering::Relaxed);
            }
            flash.bytes_until_shutoff = None;
            let mut s = store(flash);
            let mut out = [0; RECORD_LEN];
            match s.load(&mut out) {
                Ok(true) => {
                    assert!(out == old || out == new, "save {saved}, cut at {cut_at}");
                    assert!(CalibrationRecord::parse(&out).is_ok());
                    if finished {
                        assert_eq!(out, new);
                    }
                }
                other => panic!("cut at {cut_at}: {other:?}"),
            }
            let next = record(saved.wrapping_add(50));
            s.save(&next).unwrap();
            s.load(&mut out).unwrap();
            assert_eq!(out, next);
            if finished {
                break;
            }
            cut_at += 1;
        }
        assert!(cut_at > 100, "the save wrote {cut_at} bytes");
    }

    /// Set when one of the saves above erased a page.
    static ERASED: core::sync::atomic::AtomicBool = core::sync::atomic::AtomicBool::new(false);

    #[test]
    fn the_power_cuts_include_a_page_erase() {
        a_power_cut_at_any_byte_leaves_the_old_record_or_the_new();
        assert!(ERASED.load(core::sync::atomic::Ordering::Relaxed));
    }

    /// A version 1 record, as firmware before the settings stored it (an
    /// item of 122 bytes), reads back as its calibration with the default
    /// settings; the next save writes version 3 over it.
    #[test]
    fn a_version_1_item_is_migrated() {
        let mut flash = Flash::new(WriteCountCheck::Twice, None, true);
        let mut calibration = Calibration::NOMINAL;
        calibration.channels[2] = ChannelCalibration::new(2100, 4_700_000, true).unwrap();
        let mut v1 = [0u8; 122];
        v1[..6].copy_from_slice(b"HCAL\x01\x00");
        for (chunk, channel) in v1[6..118].chunks_exact_mut(7).zip(&calibration.channels) {
            chunk[..2].copy_from_slice(&channel.offset_counts().to_le_bytes());
            chunk[2..6].copy_from_slice(&channel.gain_q16().to_le_bytes());
            chunk[6] = u8::from(channel.inverted());
        }
        let crc = handctl_core::acquisition::crc32(&v1[..118]);
        v1[118..].copy_from_slice(&crc.to_le_bytes());
        let mut buffer = [0u8; 256];
        embassy_futures::block_on(store_item::<u8, [u8; 122], _>(
            &mut flash,
            Flash::FULL_FLASH_RANGE,
            &mut NoCache::new(),
            &mut buffer,
            &CALIBRATION_KEY,
            &v1,
        ))
        .unwrap();
        let mut s = store(flash);
        let mut out = [0; RECORD_LEN];
        assert_eq!(s.load(&mut out), Ok(true));
        assert_eq!(
            CalibrationRecord::parse(&out),
            Ok(CalibrationRecord::calibration_only(calibration))
        );
        s.save(&record(1)).unwrap();
        assert_eq!(s.load(&mut out), Ok(true));
        assert_eq!(out, record(1));
    }

    /// Pages overwritten with noise: an error or nothing, never a record
    /// that is not one (the controller then starts uncalibrated).
    #[test]
    fn a_corrupted_store_never_gives_garbage() {
        let mut s = store(Flash::new(WriteCountCheck::Twice, None, true));
        s.save(&record(7)).unwrap();
        let mut flash = s.release();
        for (i, byte) in flash.as_bytes_mut().iter_mut().enumerate() {
            *byte = (i as u32).wrapping_mul(2_654_435_761).to_le_bytes()[1];
        }
        let mut s = store(flash);
        let mut out = [0; RECORD_LEN];
        // What the firmware would boot with: the saved record or nothing
        // (an error, an empty store, or bytes whose magic and CRC fail, on
        // which it takes the nominal calibration); never another record.
        if let Ok(true) = s.load(&mut out) {
            assert!(out == record(7) || CalibrationRecord::parse(&out).is_err());
        }
    }
}
