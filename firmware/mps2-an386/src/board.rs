//! QEMU's `mps2-an386`: a Cortex-M4F at 25 MHz with CMSDK UARTs.
//!
//! CAN frames travel as SLCAN lines over UART0, which QEMU connects to a TCP
//! socket (`-serial tcp:...`); the SLCAN adapter logic is the core's
//! [`handctl_core::slcan::DeviceLink`]. The clock is SysTick on the core
//! clock, free-running and polled, until the host drives it.
//!
//! **Virtual time.** This board is the hardware-in-the-loop rig, and the
//! simulator owns its clock through SLCAN's virtual-time extension
//! ([`handctl_core::slcan::virtual_time`]): from the first `@` step the
//! port sets [`HOST_CLOCK`] at each step's first line, the clock reads it,
//! the port's `receive` waits for the host's next line instead of returning
//! between steps, it answers each step once the loop has run its timers,
//! and the sleep returns at once (nothing happens between the host's
//! steps). So what the controller sees is fixed by the bytes on the link,
//! whatever the emulator's scheduling on the host; SysTick still counts
//! instructions for the cost table (`-icount shift=0`). A warm restart
//! goes back to SysTick until the next step.

use core::cell::Cell;
use cortex_m::interrupt::Mutex;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{NVIC, SYST};
use handctl_app::capabilities::{BusEvents, CycleCount, Monotonic, Never, NoWatchdog, Sleep};
use handctl_core::acquisition::{CalibrationStore, RECORD_LEN};
use handctl_core::controller::TransportEvent;
use handctl_core::cost::CycleCounter;
use handctl_core::slcan::{self, BusEvent, DeviceLink, StepLine, virtual_time};
use handctl_core::{CanFrame, Instant};

/// The host's clock, once a virtual-time step has set it: written by the
/// port at each step's first line, read by the clock and the sleep. (The
/// one state the parts share; no interrupt handler runs on this board, so
/// the critical section is only a formality.)
static HOST_CLOCK: Mutex<Cell<Option<Instant>>> = Mutex::new(Cell::new(None));

/// Set when the host takes the clock over, taken by [`Monotonic::replaced`].
static CLOCK_REPLACED: Mutex<Cell<bool>> = Mutex::new(Cell::new(false));

fn host_clock() -> Option<Instant> {
    cortex_m::interrupt::free(|cs| HOST_CLOCK.borrow(cs).get())
}

fn set_host_clock(at: Instant) {
    cortex_m::interrupt::free(|cs| HOST_CLOCK.borrow(cs).set(Some(at)));
}

/// Core clock of the board.
const CORE_CLOCK_HZ: u64 = 25_000_000;
const SYSTICK_RELOAD: u32 = 0x00FF_FFFF;
const TICKS_PER_MICROSECOND: u64 = CORE_CLOCK_HZ / 1_000_000;

/// The board's parts: the clock and cycle counter (SysTick), the sleep
/// (TIMER0, woken by UART0 too), the SLCAN-over-UART CAN port and the
/// retained-RAM store.
pub struct Mps2An386 {
    /// SysTick: [`Monotonic`] and [`CycleCount`].
    pub clock: SysTickClock,
    /// TIMER0 and UART0's receive interrupt: [`Sleep`].
    pub sleep: TimerSleep,
    /// UART0 as an SLCAN adapter: `embedded_can::nb::Can`.
    pub can: SlcanUart,
    /// The calibration record across warm restarts.
    pub store: RetainedRam,
    /// None: QEMU's emulation is the rig, and its host ends a stuck run.
    pub watchdog: NoWatchdog,
}

impl Mps2An386 {
    /// Starts SysTick and UART0, and unmasks the interrupts of TIMER0 (the
    /// wake-up at the controller's next deadline) and of UART0's receiver
    /// in the NVIC with PRIMASK set: a pending interrupt wakes `wfi` without
    /// running a handler.
    pub fn new(syst: SYST, nvic: NVIC) -> Self {
        cortex_m::interrupt::disable();
        // SAFETY: with PRIMASK set no handler can run, so unmasking the two
        // lines only lets them wake `wfi`; nothing else touches the NVIC.
        unsafe {
            nvic.iser[0].write((1 << UART0_RX_IRQ) | (1 << TIMER0_IRQ));
        }
        Mps2An386 {
            clock: SysTickClock::new(syst),
            sleep: TimerSleep {
                timer: CmsdkTimer::TIMER0,
                uart: CmsdkUart::UART0,
            },
            can: SlcanUart::new(CmsdkUart::UART0),
            store: RetainedRam,
            watchdog: NoWatchdog,
        }
    }
}

impl Monotonic for SysTickClock {
    /// The host's clock in virtual time, SysTick otherwise.
    fn now(&mut self) -> Instant {
        host_clock().unwrap_or_else(|| SysTickClock::now(self))
    }

    /// At the host's first step: what the controller did on SysTick while
    /// the link was being opened (a heartbeat discarded on the closed
    /// channel, its schedule) must not shape the run on the host's clock.
    fn replaced(&mut self) -> bool {
        cortex_m::interrupt::free(|cs| CLOCK_REPLACED.borrow(cs).replace(false))
    }
}

impl CycleCount for SysTickClock {
    /// SysTick, read as an up-counter of 24 bits at the core clock. (The
    /// DWT cycle counter would be the choice on hardware; QEMU does not
    /// model it.) Under QEMU with `-icount shift=0`, one tick is 40
    /// instructions.
    fn cycle_counter(&self) -> CycleCounter {
        CycleCounter {
            read: || SYSTICK_RELOAD - SYST::get_current(),
            mask: SYSTICK_RELOAD,
        }
    }
}

/// The board's sleep: TIMER0 one-shot for the deadline, and UART0's
/// receive interrupt, either of which wakes `wfi`.
pub struct TimerSleep {
    timer: CmsdkTimer,
    uart: CmsdkUart,
}

impl Sleep for TimerSleep {
    /// Arms TIMER0 for `until` (at most [`LONGEST_SLEEP_US`] away, so that
    /// the clock is read before SysTick wraps), clears the wake-up sources,
    /// then sleeps unless a byte is already waiting or `until` has passed.
    /// Sleeping keeps the emulator's I/O thread unstarved (a busy loop
    /// delays UART bytes by tens of milliseconds under QEMU) and saves power
    /// on hardware.
    fn sleep_until(&mut self, now: Instant, until: Instant) {
        if until <= now || host_clock().is_some() {
            // In virtual time the port waits for the host's next step.
            return;
        }
        let micros = (until - now).total_micros().min(LONGEST_SLEEP_US);
        self.timer.start_one_shot(micros * TICKS_PER_MICROSECOND);
        self.uart.clear_rx_interrupt();
        self.timer.clear_interrupt();
        // SAFETY: write-one-to-clear of the two pending bits this board owns.
        unsafe {
            (*NVIC::PTR).icpr[0].write((1 << UART0_RX_IRQ) | (1 << TIMER0_IRQ));
        }
        if !self.uart.rx_full() {
            cortex_m::asm::wfi();
        }
    }
}

/// The longest sleep: well inside SysTick's wrap of 2^24 ticks (0.67 s).
const LONGEST_SLEEP_US: u64 = 500_000;

/// UART0's receive interrupt line on the MPS2 images.
const UART0_RX_IRQ: u32 = 0;
/// TIMER0's interrupt line.
const TIMER0_IRQ: u32 = 8;

/// An Arm CMSDK APB timer, here only the wake-up from `wfi`.
#[derive(Clone, Copy)]
struct CmsdkTimer {
    base: usize,
}

impl CmsdkTimer {
    const TIMER0: CmsdkTimer = CmsdkTimer { base: 0x4000_0000 };
    const CTRL: usize = 0x00;
    const VALUE: usize = 0x04;
    const RELOAD: usize = 0x08;
    const INTCLEAR: usize = 0x0C;

    fn write(self, offset: usize, value: u32) {
        // SAFETY: a register of the CMSDK timer on this board's memory map,
        // owned by this driver alone.
        unsafe { core::ptr::write_volatile((self.base + offset) as *mut u32, value) }
    }

    /// Interrupts after `ticks` of the core clock (then every `ticks`
    /// again, which the next `idle` re-arms first).
    fn start_one_shot(self, ticks: u64) {
        let ticks = u32::try_from(ticks).unwrap_or(u32::MAX).max(1);
        self.write(Self::CTRL, 0);
        self.write(Self::VALUE, ticks);
        self.write(Self::RELOAD, ticks);
        // Enable, interrupt enable.
        self.write(Self::CTRL, 0b1001);
    }

    fn clear_interrupt(self) {
        self.write(Self::INTCLEAR, 1);
    }

    fn stop(self) {
        self.write(Self::CTRL, 0);
        self.clear_interrupt();
    }
}

/// The calibration record's bytes, in a `.uninit` section that the start-up
/// code neither loads nor zeroes, so a warm restart keeps them (a flash page
/// plays this part on a real board). Cold, they hold garbage, which the
/// record's magic and CRC reject.
#[unsafe(link_section = ".uninit.handctl_calibration")]
static mut RETAINED: core::mem::MaybeUninit<[u8; RECORD_LEN]> = core::mem::MaybeUninit::uninit();

/// The store over [`RETAINED`]; only one exists (the board owns it).
pub struct RetainedRam;

impl CalibrationStore for RetainedRam {
    type Error = core::convert::Infallible;

    fn load(&mut self, out: &mut [u8; RECORD_LEN]) -> Result<bool, Self::Error> {
        // Byte by byte in a loop: one volatile read of the whole array
        // would be unrolled into a load and a store per byte.
        let base = core::ptr::addr_of!(RETAINED).cast::<u8>();
        for (i, byte) in out.iter_mut().enumerate() {
            // SAFETY: the board owns the only `RetainedRam`, so nothing else
            // accesses the static; `i` is below RECORD_LEN, its size; a
            // volatile read of plain bytes, whatever they hold, is what a
            // retained-RAM store is for.
            *byte = unsafe { core::ptr::read_volatile(base.add(i)) };
        }
        Ok(true)
    }

    fn save(&mut self, record: &[u8; RECORD_LEN]) -> Result<(), Self::Error> {
        let base = core::ptr::addr_of_mut!(RETAINED).cast::<u8>();
        for (i, &byte) in record.iter().enumerate() {
            // SAFETY: as in `load`.
            unsafe { core::ptr::write_volatile(base.add(i), byte) };
        }
        Ok(())
    }
}

/// SysTick counting down from 2^24 - 1 at the core clock, extended to 64 bits
/// by accumulating the distance between reads.
pub struct SysTickClock {
    /// Owned so that nothing else reconfigures the timer.
    _syst: SYST,
    last: u32,
    ticks: u64,
}

impl SysTickClock {
    fn new(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(SYSTICK_RELOAD);
        syst.clear_current();
        syst.enable_counter();
        SysTickClock {
            _syst: syst,
            last: SYST::get_current(),
            ticks: 0,
        }
    }

    fn now(&mut self) -> Instant {
        let current = SYST::get_current();
        let elapsed = self.last.wrapping_sub(current) & SYSTICK_RELOAD;
        self.last = current;
        self.ticks += u64::from(elapsed);
        Instant::from_micros(self.ticks / TICKS_PER_MICROSECOND)
    }
}

/// The registers of an Arm CMSDK APB UART.
#[derive(Clone, Copy)]
struct CmsdkUart {
    base: usize,
}

impl CmsdkUart {
    /// UART0 of the MPS2 images.
    const UART0: CmsdkUart = CmsdkUart { base: 0x4000_4000 };
    const DATA: usize = 0x00;
    const STATE: usize = 0x04;
    const CTRL: usize = 0x08;
    const BAUDDIV: usize = 0x10;
    const STATE_TX_FULL: u32 = 1 << 0;
    const STATE_RX_FULL: u32 = 1 << 1;
    const INTCLEAR: usize = 0x0C;
    /// TX enable, RX enable, RX interrupt enable.
    const CTRL_TX_RX_ENABLE: u32 = 0b1011;

    fn read(self, offset: usize) -> u32 {
        // SAFETY: `base + offset` is a register of the CMSDK UART on this
        // board's memory map; reading it has no side effect but popping RX
        // data, which is what the caller asks for.
        unsafe { core::ptr::read_volatile((self.base + offset) as *const u32) }
    }

    fn write(self, offset: usize, value: u32) {
        // SAFETY: as in `read`; the UART is owned by this driver alone.
        unsafe { core::ptr::write_volatile((self.base + offset) as *mut u32, value) }
    }

    fn enable(self) {
        self.write(Self::BAUDDIV, 16);
        self.write(Self::CTRL, Self::CTRL_TX_RX_ENABLE);
    }

    fn rx_full(self) -> bool {
        self.read(Self::STATE) & Self::STATE_RX_FULL != 0
    }

    fn clear_rx_interrupt(self) {
        self.write(Self::INTCLEAR, 1 << 1);
    }

    fn try_read_byte(self) -> Option<u8> {
        (self.read(Self::STATE) & Self::STATE_RX_FULL != 0).then(|| self.read(Self::DATA) as u8)
    }

    fn write_bytes(self, bytes: &[u8]) {
        for &byte in bytes {
            while self.read(Self::STATE) & Self::STATE_TX_FULL != 0 {}
            self.write(Self::DATA, u32::from(byte));
        }
    }
}

/// Virtual time: SysTick stands still while the port waits on or writes to
/// the UART, whose timing is the host's. It then counts only instructions
/// the input decides (the loop and the controller), so the cost table is
/// the same on every run, to the tick. On its own clock the board never
/// stops SysTick: it is the time base then.
struct CyclesPaused(bool);

impl CyclesPaused {
    fn during_io() -> Self {
        let mut paused = CyclesPaused(false);
        paused.engage();
        paused
    }

    /// Pauses SysTick if the host drives the clock and it is not paused yet.
    fn engage(&mut self) {
        if !self.0 && host_clock().is_some() {
            // SAFETY: clears SysTick's ENABLE bit; the counter keeps its
            // value (Armv7-M, B3.3.3) and the clock part, which owns the
            // timer, does not read it in virtual time.
            unsafe { (*SYST::PTR).csr.modify(|csr| csr & !1) }
            self.0 = true;
        }
    }
}

impl Drop for CyclesPaused {
    fn drop(&mut self) {
        if self.0 {
            // SAFETY: sets the ENABLE bit cleared in `during_io`.
            unsafe { (*SYST::PTR).csr.modify(|csr| csr | 1) }
        }
    }
}

/// Bus events a step may carry before its frames are taken.
const BUS_EVENTS: usize = 4;

/// An SLCAN adapter on a UART, as an `embedded_can::nb::Can` port with
/// [`BusEvents`] from the host's fault injection.
pub struct SlcanUart {
    uart: CmsdkUart,
    link: DeviceLink,
    /// The step whose answer is owed: the loop has run its timers by the
    /// time it calls `receive` again.
    answer_owed: Option<Instant>,
    events: [Option<BusEvent>; BUS_EVENTS],
}

impl SlcanUart {
    fn new(uart: CmsdkUart) -> Self {
        uart.enable();
        SlcanUart {
            uart,
            link: DeviceLink::new(),
            answer_owed: None,
            events: [None; BUS_EVENTS],
        }
    }

    /// Acts on a virtual-time line; true at the end of a step.
    fn step(&mut self, line: StepLine) -> bool {
        match line {
            StepLine::Begin(at) => {
                if host_clock().is_none() {
                    // The host's clock replaces SysTick's reading and the
                    // wake-up timer; SysTick counts from its reload again,
                    // so its phase is the same on every run.
                    CmsdkTimer::TIMER0.stop();
                    // SAFETY: stops SysTick and clears its current value
                    // (any write does); `CyclesPaused` starts it again.
                    unsafe {
                        (*SYST::PTR).csr.modify(|csr| csr & !1);
                        (*SYST::PTR).cvr.write(0);
                    }
                    cortex_m::interrupt::free(|cs| CLOCK_REPLACED.borrow(cs).set(true));
                }
                set_host_clock(at);
                false
            }
            StepLine::End => {
                self.answer_owed = self.link.virtual_now();
                true
            }
            StepLine::Bus(event) => {
                match self.events.iter_mut().find(|slot| slot.is_none()) {
                    Some(slot) => *slot = Some(event),
                    None => self.uart.write_bytes(slcan::Reply::Error.bytes()),
                }
                false
            }
        }
    }

    /// Waits for the host's next byte (virtual time: nothing happens
    /// between its lines).
    fn wait_for_byte(&mut self) {
        self.uart.clear_rx_interrupt();
        // SAFETY: write-one-to-clear of the pending bit this board owns.
        unsafe {
            (*NVIC::PTR).icpr[0].write(1 << UART0_RX_IRQ);
        }
        if !self.uart.rx_full() {
            cortex_m::asm::wfi();
        }
    }
}

impl BusEvents for SlcanUart {
    /// A byte from the host on its own clock; never in virtual time, where
    /// a step's frames are all taken before its end and the host sends
    /// the next step only after the answer.
    fn frame_waiting(&mut self) -> bool {
        self.link.virtual_now().is_none() && self.uart.rx_full()
    }

    fn transport_event(&mut self) -> Option<TransportEvent> {
        let event = self.events.first_mut()?.take()?;
        self.events.rotate_left(1);
        Some(match event {
            BusEvent::BusOff => TransportEvent::BusOff,
            BusEvent::Recovered => TransportEvent::Recovered,
        })
    }
}

/// The UART port cannot fail ([`Never`]); frames sent while the SLCAN
/// channel is closed are discarded, as an adapter that is not open passes
/// nothing.
impl embedded_can::nb::Can for SlcanUart {
    type Frame = CanFrame;
    type Error = Never;

    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, Never> {
        let _paused = CyclesPaused::during_io();
        if self.link.is_open() {
            let mut line = [0u8; slcan::MAX_LINE];
            let len = slcan::encode_frame(frame, &mut line);
            self.uart.write_bytes(line.get(..len).unwrap_or(&[]));
        }
        Ok(None)
    }

    /// The next frame from the host. In virtual time it waits for one,
    /// and returns `WouldBlock` only at the end of a step (after answering
    /// the step before, whose timers the loop has run by now).
    fn receive(&mut self) -> nb::Result<CanFrame, Never> {
        let mut paused = CyclesPaused::during_io();
        if let Some(at) = self.answer_owed.take() {
            let mut line = [0u8; slcan::MAX_LINE];
            let len = virtual_time::encode_instant(at, &mut line);
            self.uart.write_bytes(line.get(..len).unwrap_or(&[]));
        }
        loop {
            let Some(byte) = self.uart.try_read_byte() else {
                if self.link.virtual_now().is_none() {
                    return Err(nb::Error::WouldBlock);
                }
                self.wait_for_byte();
                continue;
            };
            let Some(action) = self.link.feed(byte) else {
                continue;
            };
            self.uart.write_bytes(action.reply.bytes());
            if let Some(line) = action.step {
                let ended = self.step(line);
                // The first step hands the clock over: from here on SysTick
                // stands still for the rest of this call too.
                paused.engage();
                if ended {
                    return Err(nb::Error::WouldBlock);
                }
            }
            if let Some(frame) = action.frame {
                return Ok(frame);
            }
        }
    }
}
