//! handctl firmware: the core's controller on a Cortex-M4F.
//!
//! The main loop is the whole program: read the clock, hand every received
//! CAN frame to the controller, run its timers, send what it produced. No
//! heap, no interrupts, no global state but what `main` owns: the
//! controller, its outbox and the board are `cortex_m::singleton!`s (static
//! memory, handed to `main` once), so the stack keeps its budget for the
//! solvers.
//!
//! The loop sees the board only through its capabilities ([`board`]: a
//! monotonic clock, a sleep, a CAN port, a calibration store, a cycle
//! counter); `board::mps2_an386` carries CAN frames as SLCAN over the UART
//! that QEMU wires to a TCP socket.
#![no_std]
#![no_main]

mod board;
mod panic;
mod stack;

use board::{BusEvents, CycleCount, Monotonic, Sleep};
use embedded_can::nb::Can;
use handctl_core::CanFrame;
use handctl_core::acquisition::{CalibrationRecord, CalibrationStore, RECORD_LEN};
use handctl_core::calibration::Calibration;
use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
use handctl_core::wire::Footprint;

#[cortex_m_rt::entry]
fn main() -> ! {
    stack::paint();
    let Some((board, controller, outbox)) = start() else {
        halt()
    };
    let Mps2 {
        clock,
        sleep,
        can,
        store,
    } = board;
    run(clock, sleep, can, store, controller, outbox)
}

type Mps2 = board::mps2_an386::Mps2An386;

/// The board, the controller with the stored calibration and the outbox, in
/// their singletons. Not inlined: its temporaries (a `ControllerConfig`
/// and more, about 2 KiB) leave the stack before the loop starts.
#[inline(never)]
fn start() -> Option<(
    &'static mut Mps2,
    &'static mut Controller,
    &'static mut Outbox<RECOMMENDED_OUTBOX>,
)> {
    // `take` succeeds on the first call, which this is.
    let peripherals = cortex_m::Peripherals::take()?;
    // Made before it moves into its singleton: `new` leaves PRIMASK set,
    // which the singleton's critical section then restores, not clears.
    let board = Mps2::new(peripherals.SYST, peripherals.NVIC);
    let board = cortex_m::singleton!(: Mps2 = board)?;
    let counter = board.clock.cycle_counter();
    let controller =
        cortex_m::singleton!(: Controller = fresh_controller(&mut board.store, counter))?;
    let outbox = cortex_m::singleton!(: Outbox<RECOMMENDED_OUTBOX> = Outbox::new())?;
    Some((board, controller, outbox))
}

/// The control loop, for any board's parts.
fn run<C, W, P, S, const N: usize>(
    clock: &mut C,
    sleep: &mut W,
    can: &mut P,
    store: &mut S,
    controller: &mut Controller,
    outbox: &mut Outbox<N>,
) -> !
where
    C: Monotonic + CycleCount,
    W: Sleep,
    P: Can<Frame = CanFrame> + BusEvents,
    S: CalibrationStore,
{
    loop {
        let mut busy = false;
        // Each frame at the instant it is taken: the port may move the clock
        // (the emulated board's virtual time moves at a step's first line).
        while let Ok(frame) = can.receive() {
            transport_events(clock, can, store, controller, outbox);
            let now = now(clock, store, controller);
            controller.receive(now, &frame, outbox);
            flush(can, outbox);
            busy = true;
        }
        transport_events(clock, can, store, controller, outbox);
        let now = now(clock, store, controller);
        controller.poll(now, outbox);
        flush(can, outbox);
        if let Some(record) = controller.take_pending_save() {
            // A failed write leaves the old record; the next save retries.
            let _ = store.save(&record.emit());
        }
        if controller.take_footprint_request() {
            let footprint = Footprint {
                stack_peak: saturate(stack::high_water()),
                stack_size: saturate(stack::size()),
                static_ram: saturate(stack::static_ram()),
            };
            controller.report_footprint(footprint, outbox);
            flush(can, outbox);
        }
        if !busy {
            // Asleep until the controller's next deadline or a frame.
            let now = clock.now();
            sleep.sleep_until(now, controller.poll_at(now));
        }
    }
}

/// Hands the port's bus events to the controller, in order.
fn transport_events<C, P, S, const N: usize>(
    clock: &mut C,
    can: &mut P,
    store: &mut S,
    controller: &mut Controller,
    outbox: &mut Outbox<N>,
) where
    C: Monotonic + CycleCount,
    P: Can<Frame = CanFrame> + BusEvents,
    S: CalibrationStore,
{
    while let Some(event) = can.transport_event() {
        let now = now(clock, store, controller);
        controller.transport(now, event, outbox);
        flush(can, outbox);
    }
}

/// The clock's reading. When the board has replaced its clock, the
/// controller starts afresh on the new one first.
fn now<C, S>(clock: &mut C, store: &mut S, controller: &mut Controller) -> handctl_core::Instant
where
    C: Monotonic + CycleCount,
    S: CalibrationStore,
{
    if clock.replaced() {
        restart(controller, store, clock.cycle_counter());
    }
    clock.now()
}

/// A fresh controller with the stored calibration, in place. Not inlined,
/// as [`start`], so that its temporaries leave the stack at once.
#[inline(never)]
fn restart<S: CalibrationStore>(
    controller: &mut Controller,
    store: &mut S,
    counter: handctl_core::cost::CycleCounter,
) {
    *controller = fresh_controller(store, counter);
}

/// The controller with the stored calibration, metered by `counter`: the
/// one construction of the start and of a restart.
#[inline(never)]
fn fresh_controller<S: CalibrationStore>(
    store: &mut S,
    counter: handctl_core::cost::CycleCounter,
) -> Controller {
    let mut controller = Controller::new(ControllerConfig {
        calibration: stored_calibration(store),
        ..ControllerConfig::default()
    });
    controller.set_cycle_counter(counter);
    controller
}

/// The calibration kept in the store, or the nominal one when the store is
/// empty or its record is corrupt.
fn stored_calibration<S: CalibrationStore>(store: &mut S) -> Calibration {
    let mut bytes = [0u8; RECORD_LEN];
    match store.load(&mut bytes) {
        Ok(true) => {
            CalibrationRecord::parse(&bytes).map_or(Calibration::NOMINAL, |r| r.calibration)
        }
        _ => Calibration::NOMINAL,
    }
}

fn flush<P: Can<Frame = CanFrame>, const N: usize>(can: &mut P, outbox: &mut Outbox<N>) {
    for frame in outbox.as_slice() {
        // A port whose transmit fails has lost its bus; the controller's
        // next heartbeat will report what it can. Nothing to retry here.
        let _ = nb::block!(can.transmit(frame));
    }
    outbox.clear();
}

fn saturate(bytes: usize) -> u16 {
    u16::try_from(bytes).unwrap_or(u16::MAX)
}

fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
