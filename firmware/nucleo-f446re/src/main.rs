//! handctl firmware for the NUCLEO-F446RE: the application of
//! `handctl-app` on an STM32F446RE (Cortex-M4F, 180 MHz) with bxCAN1 on
//! PB8 (RX) and PB9 (TX) to a 3.3 V transceiver (docs/board.md).
//!
//! `main` reads why the chip reset, brings the clocks up (the ST-LINK's
//! 8 MHz as HSE, 180 MHz core, APB1 45 MHz for bxCAN), starts the watchdog,
//! the clock, the sleep, the CAN port and the store ([`board`]), puts them,
//! the controller with the stored calibration and the outbox in
//! `cortex_m::singleton!`s, says on the defmt log what it started with,
//! and runs the loop. The CAN bit rate and the node ID are the stored
//! settings', or else the build's:
//! `HANDCTL_CAN_BITRATE=250000 cargo build --release` (125 000, 250 000,
//! 500 000 or 1 000 000; 500 000 unless set), the node ID with
//! `HANDCTL_NODE_ID` (1 to 7; 1 unless set): the defaults of a board whose
//! store holds no settings; the stored ones win (`handctl config`).
#![no_std]
#![no_main]

mod board;

use defmt_rtt as _;
use handctl_app::{halt, run_board, singletons, stack};
use handctl_core::acquisition::{CalibrationRecord, CalibrationStore, RECORD_LEN};
use handctl_core::controller::{Controller, Outbox, RECOMMENDED_OUTBOX};
use stm32f4xx_hal::pac;
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Config;
use stm32f4xx_hal::watchdog::IndependentWatchdog;

/// APB1, bxCAN's clock: 45 MHz, its maximum, which divides into the quanta
/// of every rate above (docs/board.md shows the timings).
const PCLK1_HZ: u32 = 45_000_000;

#[cortex_m_rt::entry]
fn main() -> ! {
    stack::paint();
    let Some((board, controller, outbox)) = start() else {
        halt()
    };
    run_board!(board, controller, outbox)
}

/// The board's parts, one per capability.
struct Nucleo {
    clock: board::Tim2Clock,
    sleep: board::WfeSleep,
    can: board::BxCanPort,
    store: board::Store,
    watchdog: board::Iwdg,
}

/// The board, the controller with the stored calibration and the outbox, in
/// their singletons. Not inlined: its temporaries leave the stack before
/// the loop starts.
#[inline(never)]
fn start() -> Option<(
    &'static mut Nucleo,
    &'static mut Controller,
    &'static mut Outbox<RECOMMENDED_OUTBOX>,
)> {
    let dp = pac::Peripherals::take()?;
    let mut cp = cortex_m::Peripherals::take()?;

    // Why the chip reset, then clear the flags for the next time.
    // (RM0390 6.3.21: bit 29, the independent watchdog's, named WDGRSTF.)
    let by_watchdog = dp.RCC.csr().read().wdgrstf().bit_is_set();
    dp.RCC.csr().modify(|_, w| w.rmvf().set_bit());
    if by_watchdog {
        defmt::warn!("reset by the independent watchdog: the loop stopped");
    }

    let mut watchdog = IndependentWatchdog::new(dp.IWDG);
    watchdog.start(board::WATCHDOG_MS.millis());

    let mut rcc = dp.RCC.freeze(
        Config::hse(8.MHz())
            .bypass_hse_oscillator()
            .sysclk(180.MHz())
            .pclk1(PCLK1_HZ.Hz()),
    );
    if rcc.clocks.pclk1().raw() != PCLK1_HZ {
        defmt::error!("APB1 at {} Hz, not {}", rcc.clocks.pclk1().raw(), PCLK1_HZ);
        return None;
    }
    cp.DCB.enable_trace();
    cp.DWT.enable_cycle_counter();

    let mut store = board::store(dp.FLASH);
    report_calibration(&mut store);
    // The stored settings' node and bit rate, or the build's.
    let mut stored = handctl_core::controller::ControllerConfig {
        node: handctl_app::NODE,
        bitrate_kbit: handctl_app::BITRATE_KBIT,
        ..handctl_core::controller::ControllerConfig::default()
    };
    handctl_app::restore(&mut store, &mut stored);
    let (node, bitrate) = (stored.node, u32::from(stored.bitrate_kbit) * 1000);
    let gpiob = dp.GPIOB.split(&mut rcc);
    let can = dp.CAN1.can((gpiob.pb9, gpiob.pb8), &mut rcc);
    let can = match board::BxCanPort::new(can, PCLK1_HZ, bitrate, node) {
        Ok(can) => can,
        Err(error) => {
            defmt::error!("CAN set-up failed: {}", error);
            return None;
        }
    };

    let board = Nucleo {
        clock: board::Tim2Clock::new(dp.TIM2.counter_us(&mut rcc)),
        sleep: board::WfeSleep::new(dp.TIM5.counter_us(&mut rcc), &mut cp.SCB),
        can,
        store,
        watchdog: board::Iwdg(watchdog),
    };
    let singletons = singletons!(Nucleo = board, by_watchdog);
    defmt::info!(
        "handctl on the NUCLEO-F446RE: node {}, CAN at {} bit/s",
        node.get(),
        bitrate
    );
    Some(singletons)
}

/// Says on the log which calibration the controller starts with: the
/// stored one, or the nominal one because the store is empty or its record
/// is unreadable (the controller never starts on a corrupt record).
fn report_calibration(store: &mut board::Store) {
    let mut bytes = [0u8; RECORD_LEN];
    match store.load(&mut bytes) {
        Ok(true) if CalibrationRecord::parse(&bytes).is_ok() => {
            defmt::info!("calibration: the stored record");
        }
        Ok(true) => defmt::warn!("uncalibrated: the stored record is corrupt; nominal calibration"),
        Ok(false) => defmt::warn!("uncalibrated: no record in flash; nominal calibration"),
        Err(_) => defmt::warn!("uncalibrated: the flash store cannot be read; nominal calibration"),
    }
}

/// A panic resets the chip: the bus then hears nothing from this node
/// until it is back, and every receiver's timeout takes over. The
/// application cannot reach one (the emulated board's link proves it); the
/// sites that remain are asserts inside sequential-storage, the HAL's flash
/// unlock and bxcan's filter banks, which `scripts/reachable-panics.sh
/// nucleo-f446re` lists and CI keeps to those.
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    defmt::error!("panic: resetting");
    cortex_m::peripheral::SCB::sys_reset()
}
