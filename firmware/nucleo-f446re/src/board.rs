//! The NUCLEO-F446RE's parts, on stm32f4xx-hal: each is one capability of
//! `handctl_app::capabilities`.
//!
//! * [`Tim2Clock`]: TIM2, a 32-bit timer at 1 MHz, extended to 64 bits, as
//!   the monotonic clock; the DWT cycle counter for the cost meter.
//! * [`WfeSleep`]: TIM5 as a one-shot at the controller's next deadline,
//!   and `wfe` with SEVONPEND, so that TIM5's update and CAN1's receive
//!   FIFO wake the core without an interrupt handler (neither is enabled in
//!   the NVIC; their pending bits are only wake-up events).
//! * [`BxCanPort`]: bxCAN1 on PB8 (RX) and PB9 (TX) through bxcan, with
//!   the bit timing and acceptance filters of `handctl_board`, automatic
//!   bus-off recovery, transmit priority by identifier, a software queue
//!   for frames the three mailboxes cannot take yet, and the error state
//!   read from `CAN_ESR` as bus events.
//! * [`Store`]: the calibration record in flash sectors 6 and 7 through
//!   sequential-storage (`handctl_board::store`).
//! * [`Iwdg`]: the independent watchdog, fed by the loop after every pass.
//!
//! The register accesses that are not the HAL's: `CAN_MCR.ABOM` (bxcan has
//! no setter for automatic bus-off management) and `CAN_ESR` (nor a reader
//! of the error counters), both through the PAC.

use handctl_app::capabilities::{BusEvents, CycleCount, Monotonic, Never, Sleep, Watchdog};
use handctl_board::bus_state::{BusChange, BusMonitor, ErrorState};
use handctl_board::filters::{MaskFilter, controller_filters};
use handctl_board::store::{Blocking, FlashStore};
use handctl_core::controller::TransportEvent;
use handctl_core::cost::CycleCounter;
use handctl_core::{CanFrame, Instant};
use stm32f4xx_hal::flash::{FlashExt, LockedFlash};
use stm32f4xx_hal::pac;
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::timer::{CounterUs, Event, Flag};
use stm32f4xx_hal::watchdog::IndependentWatchdog;

/// The calibration store's flash range, as offsets from the start of flash:
/// sectors 6 and 7 (0x0804_0000 to 0x0808_0000), outside the program
/// (`memory.x`).
pub const STORE_RANGE: core::ops::Range<u32> = 0x4_0000..0x8_0000;

/// The watchdog's period: ten of the controller's 20 ms steps. The longest
/// step measured on the M4F (docs/performance.md) is a few milliseconds at
/// 180 MHz, and the longest pass of the loop (a step and a period's share
/// of planning in the idle time, 2.0 M instructions) about 12 ms.
pub const WATCHDOG_MS: u32 = 200;

/// TIM2 at 1 MHz, free-running over its whole 32-bit range, extended to 64
/// bits by accumulating the distance between reads (the loop reads it at
/// least every half second; it wraps after 71 minutes).
pub struct Tim2Clock {
    timer: CounterUs<pac::TIM2>,
    last: u32,
    micros: u64,
}

impl Tim2Clock {
    /// Starts TIM2.
    pub fn new(mut timer: CounterUs<pac::TIM2>) -> Self {
        // The longest period the counter allows: it counts to u32::MAX - 1
        // and wraps to 0 (`start` loads the auto-reload with ticks - 1).
        let _ = timer.start(u32::MAX.micros());
        let last = timer.now().ticks();
        Tim2Clock {
            timer,
            last,
            micros: 0,
        }
    }
}

/// TIM2's period in ticks: `start(u32::MAX)` reloads at `u32::MAX - 1`.
const TIM2_PERIOD: u64 = u32::MAX as u64;

impl Monotonic for Tim2Clock {
    fn now(&mut self) -> Instant {
        let current = self.timer.now().ticks();
        let elapsed = (u64::from(current) + TIM2_PERIOD - u64::from(self.last)) % TIM2_PERIOD;
        self.last = current;
        self.micros += elapsed;
        Instant::from_micros(self.micros)
    }
}

impl CycleCount for Tim2Clock {
    /// The DWT cycle counter at the core clock (180 MHz), 32 bits.
    fn cycle_counter(&self) -> CycleCounter {
        CycleCounter {
            read: cortex_m::peripheral::DWT::cycle_count,
            mask: u32::MAX,
        }
    }
}

/// TIM5 as the wake-up at the controller's next deadline, CAN1's receive
/// FIFO as the wake-up on a frame.
pub struct WfeSleep {
    timer: CounterUs<pac::TIM5>,
}

impl WfeSleep {
    /// Sets SEVONPEND (a pending interrupt, enabled or not, is a wake-up
    /// event) and arms TIM5's update flag as one.
    pub fn new(mut timer: CounterUs<pac::TIM5>, scb: &mut cortex_m::peripheral::SCB) -> Self {
        scb.set_sevonpend();
        timer.listen(Event::Update);
        WfeSleep { timer }
    }
}

/// The longest sleep: the clock must be read at least this often.
const LONGEST_SLEEP_US: u64 = 500_000;

impl Sleep for WfeSleep {
    fn sleep_until(&mut self, now: Instant, until: Instant) {
        let wait = until
            .saturating_duration_since(now)
            .total_micros()
            .min(LONGEST_SLEEP_US);
        if wait == 0 {
            return;
        }
        let Ok(wait) = u32::try_from(wait) else {
            return;
        };
        if self.timer.start(wait.micros()).is_err() {
            return;
        }
        self.timer.clear_flags(Flag::Update);
        // Old wake-ups out of the way. The receive FIFO's line is a level:
        // a frame that came since the loop last looked pends it again at
        // once, and wakes the `wfe`.
        cortex_m::peripheral::NVIC::unpend(pac::Interrupt::TIM5);
        cortex_m::peripheral::NVIC::unpend(pac::Interrupt::CAN1_RX0);
        cortex_m::asm::wfe();
        let _ = self.timer.cancel();
    }
}

/// How many frames wait in software when all three mailboxes are full.
const TX_QUEUE: usize = 16;

/// bxCAN1 as the controller's CAN port.
pub struct BxCanPort {
    can: bxcan::Can<stm32f4xx_hal::can::Can<pac::CAN1>>,
    enabled: bool,
    monitor: BusMonitor,
    queue: [Option<bxcan::Frame>; TX_QUEUE],
    /// Frames dropped because the queue was full too (reported by defmt).
    pub dropped: u32,
}

/// Why the CAN port could not be brought up.
#[derive(Clone, Copy, Debug, defmt::Format)]
pub enum CanSetupError {
    /// The clock does not divide into the bit rate's quanta.
    BitTiming,
    /// The acceptance filters need more banks than bxCAN1 has.
    Filters,
}

impl BxCanPort {
    /// Configures bxCAN1 for `bitrate` from APB1's `pclk1_hz`: bit timing
    /// (`handctl_board::bit_timing`), automatic bus-off recovery, the
    /// acceptance filters of the controller at `node` into FIFO 0, the receive interrupt
    /// as a wake-up; then joins the bus (or keeps trying, from the loop,
    /// until 11 recessive bits are seen).
    pub fn new(
        can: stm32f4xx_hal::can::Can<pac::CAN1>,
        pclk1_hz: u32,
        bitrate: u32,
        node: handctl_core::wire::NodeId,
    ) -> Result<Self, CanSetupError> {
        let timing = handctl_board::bit_timing::BitTiming::for_bitrate(pclk1_hz, bitrate)
            .map_err(|_| CanSetupError::BitTiming)?;
        let builder = bxcan::Can::builder(can).set_bit_timing(timing.bxcan_btr());
        // SAFETY: the builder holds CAN1 in initialisation mode, where
        // MCR's configuration bits are writable; nothing else owns it.
        // ABOM: leave bus-off after 128 x 11 recessive bits, as ISO
        // 11898-1 allows, without software. TXFP stays 0: the mailboxes
        // send by identifier priority.
        unsafe { (*pac::CAN1::ptr()).mcr().modify(|_, w| w.abom().set_bit()) };
        let mut can = builder.leave_disabled();
        let mut filters = [MaskFilter { id: 0, mask: 0 }; 14];
        let count = controller_filters(node, &mut filters).map_err(|_| CanSetupError::Filters)?;
        {
            let mut banks = can.modify_filters();
            banks.clear();
            for (bank, filter) in filters.iter().take(count).enumerate() {
                let (Some(id), Some(mask)) = (
                    bxcan::StandardId::new(filter.id),
                    bxcan::StandardId::new(filter.mask),
                ) else {
                    return Err(CanSetupError::Filters);
                };
                banks.enable_bank(
                    bank as u8,
                    bxcan::Fifo::Fifo0,
                    bxcan::filter::Mask32::frames_with_std_id(id, mask),
                );
            }
        }
        can.enable_interrupt(bxcan::Interrupt::Fifo0MessagePending);
        let enabled = can.enable_non_blocking().is_ok();
        Ok(BxCanPort {
            can,
            enabled,
            monitor: BusMonitor::new(),
            queue: [const { None }; TX_QUEUE],
            dropped: 0,
        })
    }

    /// Joins the bus if not yet joined; moves queued frames to free
    /// mailboxes, lowest identifier first.
    fn pump(&mut self) {
        if !self.enabled {
            self.enabled = self.can.enable_non_blocking().is_ok();
            if !self.enabled {
                return;
            }
        }
        while let Some(slot) = self.most_urgent() {
            let Some(frame) = self.queue.get_mut(slot).and_then(Option::take) else {
                return;
            };
            match self.can.transmit(&frame) {
                Ok(status) => {
                    if let Some(replaced) = status.dequeued_frame() {
                        self.enqueue(replaced.clone());
                    }
                }
                Err(_) => {
                    // No mailbox free: back in its slot until one is.
                    if let Some(cell) = self.queue.get_mut(slot) {
                        *cell = Some(frame);
                    }
                    return;
                }
            }
        }
    }

    /// The queued frame of the lowest identifier (the bus's priority).
    fn most_urgent(&self) -> Option<usize> {
        self.queue
            .iter()
            .enumerate()
            .filter_map(|(slot, frame)| frame.as_ref().map(|f| (slot, f.priority())))
            .min_by_key(|(_, priority)| *priority)
            .map(|(slot, _)| slot)
    }

    fn enqueue(&mut self, frame: bxcan::Frame) {
        match self.queue.iter_mut().find(|slot| slot.is_none()) {
            Some(slot) => *slot = Some(frame),
            None => self.dropped = self.dropped.saturating_add(1),
        }
    }

    /// The error state now, from `CAN_ESR`.
    fn error_state() -> ErrorState {
        // SAFETY: a read of a status register; bxcan does not read ESR.
        let esr = unsafe { (*pac::CAN1::ptr()).esr().read().bits() };
        ErrorState::of_bxcan_esr(esr)
    }
}

impl BusEvents for BxCanPort {
    /// A frame in receive FIFO 0 (`CAN_RF0R.FMP0`), where the acceptance
    /// filters put the controller's frames.
    fn frame_waiting(&mut self) -> bool {
        // SAFETY: a read of a status register.
        unsafe { (*pac::CAN1::ptr()).rf0r().read().fmp().bits() != 0 }
    }

    fn transport_event(&mut self) -> Option<TransportEvent> {
        self.pump();
        match self.monitor.update(Self::error_state())? {
            BusChange::BusOff => {
                // What waited is stale by the time the bus is back.
                self.queue = [const { None }; TX_QUEUE];
                Some(TransportEvent::BusOff)
            }
            BusChange::Recovered => Some(TransportEvent::Recovered),
        }
    }
}

/// The port cannot fail ([`Never`]): a frame no mailbox or queue slot
/// takes is counted in [`BxCanPort::dropped`], and a receive overrun loses
/// frames the E2E counters then report.
impl embedded_can::nb::Can for BxCanPort {
    type Frame = CanFrame;
    type Error = Never;

    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, Never> {
        if let Some(frame) = <bxcan::Frame as embedded_can::Frame>::new(frame.id(), frame.data()) {
            self.enqueue(frame);
        }
        self.pump();
        Ok(None)
    }

    fn receive(&mut self) -> nb::Result<CanFrame, Never> {
        self.pump();
        loop {
            match self.can.receive() {
                Ok(frame) => {
                    let data = frame.data().map_or(&[][..], |d| &d[..]);
                    let id = embedded_can::Frame::id(&frame);
                    if let Some(frame) = <CanFrame as embedded_can::Frame>::new(id, data) {
                        return Ok(frame);
                    }
                    // A remote frame: not the controller's; the next one.
                }
                // An overrun lost frames; the FIFO holds the newer ones.
                Err(nb::Error::Other(_)) => continue,
                Err(nb::Error::WouldBlock) => return Err(nb::Error::WouldBlock),
            }
        }
    }
}

/// The F446's flash as a blocking `NorFlash`: unlocked for each write or
/// erase, locked again after (stm32f4xx-hal's `UnlockedFlash`, whose erase
/// unit is the 128 KiB sector).
pub struct F446Flash(pub LockedFlash);

impl embedded_storage::nor_flash::ErrorType for F446Flash {
    type Error = stm32f4xx_hal::flash::Error;
}

impl embedded_storage::nor_flash::ReadNorFlash for F446Flash {
    const READ_SIZE: usize = 1;

    fn read(&mut self, offset: u32, bytes: &mut [u8]) -> Result<(), Self::Error> {
        embedded_storage::nor_flash::ReadNorFlash::read(&mut self.0, offset, bytes)
    }

    fn capacity(&self) -> usize {
        self.0.len()
    }
}

impl embedded_storage::nor_flash::NorFlash for F446Flash {
    const WRITE_SIZE: usize = 1;
    const ERASE_SIZE: usize = 128 * 1024;

    fn erase(&mut self, from: u32, to: u32) -> Result<(), Self::Error> {
        embedded_storage::nor_flash::NorFlash::erase(&mut self.0.unlocked(), from, to)
    }

    fn write(&mut self, offset: u32, bytes: &[u8]) -> Result<(), Self::Error> {
        embedded_storage::nor_flash::NorFlash::write(&mut self.0.unlocked(), offset, bytes)
    }
}

/// The calibration store: sequential-storage's map on [`STORE_RANGE`].
pub type Store = FlashStore<Blocking<F446Flash>>;

/// The store on `flash`.
pub fn store(flash: pac::FLASH) -> Store {
    FlashStore::new(Blocking(F446Flash(LockedFlash::new(flash))), STORE_RANGE)
}

/// The independent watchdog (its own 32 kHz oscillator: it runs whatever
/// the clocks do).
pub struct Iwdg(pub IndependentWatchdog);

impl Watchdog for Iwdg {
    fn feed(&mut self) {
        self.0.feed();
    }
}
