//! What the control loop needs from a board: a clock and a CAN port.
//!
//! A board with a real CAN peripheral (bxCAN on an STM32F4, FDCAN on an
//! STM32G4/H7) is a new module here that implements [`Board`] with the
//! peripheral's `embedded_can::nb::Can` driver (e.g. the `bxcan` or `fdcan`
//! crates) and a timer for [`Board::now`]; `main` picks the module. The
//! controller and the loop do not change.

pub mod mps2_an386;

use handctl_core::acquisition::CalibrationStore;
use handctl_core::cost::CycleCounter;
use handctl_core::{CanFrame, Instant};

/// A hand-controller board.
pub trait Board {
    /// The CAN port.
    type Can: embedded_can::nb::Can<Frame = CanFrame>;

    /// Time since boot. Must be called at least every 0.6 s (the loop does).
    fn now(&mut self) -> Instant;

    /// The CAN port.
    fn can(&mut self) -> &mut Self::Can;

    /// Where the calibration record lives across restarts.
    type Store: CalibrationStore;

    /// The calibration store.
    fn store(&mut self) -> &mut Self::Store;

    /// A free-running counter of the processor clock for the controller's
    /// cost table, if the board has one.
    fn cycle_counter(&self) -> Option<CycleCounter> {
        None
    }

    /// Waits until `until` (the controller's `poll_at`) or until a frame
    /// may have arrived, whichever is first; `now` is the last reading of
    /// [`Board::now`]. A board may simply return.
    fn idle(&mut self, now: Instant, until: Instant) {
        let _ = (now, until);
    }
}
