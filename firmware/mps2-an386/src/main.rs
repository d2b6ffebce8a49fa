//! handctl firmware for QEMU's `mps2-an386` (a Cortex-M4F): the
//! application of `handctl-app` on the emulated board of [`board`], which
//! carries CAN frames as SLCAN over the UART that QEMU wires to a TCP
//! socket. It is the hardware-in-the-loop rig of the host simulator and the
//! board the instruction counts are measured on.
//!
//! `main` brings the board up, puts it, the controller and the outbox in
//! `cortex_m::singleton!`s (static memory, handed over once) and runs the
//! loop.
#![no_std]
#![no_main]

mod board;
mod panic;

use handctl_app::{halt, run_board, singletons, stack};
use handctl_core::controller::{Controller, Outbox, RECOMMENDED_OUTBOX};

#[cortex_m_rt::entry]
fn main() -> ! {
    stack::paint();
    let Some((board, controller, outbox)) = start() else {
        halt()
    };
    run_board!(board, controller, outbox)
}

type Mps2 = board::Mps2An386;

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
    // No reset is the watchdog's here: the emulated board has none.
    Some(singletons!(Mps2 = board, false))
}
