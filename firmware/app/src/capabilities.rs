//! What the control loop needs from a board, one capability per trait in
//! the embedded-hal manner.
//!
//! * [`Monotonic`]: time since boot.
//! * The CAN port: `embedded_can::nb::Can` with the core's `CanFrame`, and
//!   [`BusEvents`]: the bus-off and recovery its controller reports.
//! * The calibration store: the core's `CalibrationStore`.
//! * [`CycleCount`]: a free-running cycle counter, for the cost table.
//! * [`Sleep`]: waiting for the controller's next deadline or a frame.
//! * [`Watchdog`]: fed after every completed pass of the loop.
//!
//! A board is a struct of parts, each implementing what it is, and its own
//! rules stay in its crate (when a byte already waits, the emulated board
//! does not sleep). Its `main` takes the parts apart and hands each to the
//! loop by its capability ([`crate::Parts`]). A board with a real CAN
//! peripheral has the HAL's CAN driver as its port, a timer for its clock
//! and sleep, and flash sectors for its store (`firmware/nucleo-f446re`,
//! docs/board.md); the controller and the loop do not change.

use handctl_core::Instant;
use handctl_core::controller::TransportEvent;
use handctl_core::cost::CycleCounter;

/// A clock that never goes back: time since boot.
pub trait Monotonic {
    /// Time since boot. Must be called at least every 0.6 s (the loop does:
    /// [`Sleep::sleep_until`] returns within 0.5 s).
    fn now(&mut self) -> Instant;

    /// True, once, when the clock has been replaced since the last call
    /// (the emulated board's host taking it over, `firmware/mps2-an386`):
    /// timers set on the old clock mean nothing on the new one, so the loop
    /// starts the controller afresh. A board's own clock never is.
    fn replaced(&mut self) -> bool {
        false
    }
}

/// A free-running up-counter of the processor clock.
pub trait CycleCount {
    /// The counter, as the controller's cost meter reads it.
    fn cycle_counter(&self) -> CycleCounter;
}

/// Waiting for something to do.
pub trait Sleep {
    /// Waits until `until` (the controller's `poll_at`) or until a frame may
    /// have arrived, whichever is first, and at most about half a second;
    /// `now` is the clock's last reading. A board without a low-power wait
    /// may simply return.
    fn sleep_until(&mut self, now: Instant, until: Instant);
}

/// What the CAN port's controller reports about the bus (bxCAN's bus-off
/// flag, an emulated bus's fault injection).
pub trait BusEvents {
    /// The oldest event not yet taken, if any.
    fn transport_event(&mut self) -> Option<TransportEvent>;

    /// True when a received frame waits to be taken: the loop stops its
    /// background work for it. A port whose frames come only at a step's
    /// start (virtual time) answers false.
    fn frame_waiting(&mut self) -> bool;
}

/// A watchdog that resets the processor unless fed in time.
pub trait Watchdog {
    /// Restarts its countdown. The loop calls it once per completed pass:
    /// a solver that never returns, or a loop that stops, is reset.
    fn feed(&mut self);
}

/// No watchdog (the emulated board: its host ends a stuck run).
pub struct NoWatchdog;

impl Watchdog for NoWatchdog {
    fn feed(&mut self) {}
}

/// The error of a CAN port that cannot fail (a UART that only drops, a
/// peripheral wrapped with its own queue): no value exists.
#[derive(Debug)]
pub enum Never {}

impl embedded_can::Error for Never {
    fn kind(&self) -> embedded_can::ErrorKind {
        match *self {}
    }
}
