//! Where the controller under test runs.
//!
//! * [`inproc::InProcess`]: the core's [`handctl_core::controller::Controller`]
//!   in this process, behind the in-process bus, on simulated time.
//! * [`qemu::Qemu`]: the firmware ELF in an emulated Cortex-M4F (QEMU
//!   `mps2-an386`), reached over SLCAN on its UART, on the wall clock.
//! * [`logged::Logged`]: any target, with every frame it passes written to
//!   a candump log; [`faulty::Faulty`]: any target behind the frame faults
//!   of a fault plan.
//! * [`shared::SharedBus`]: several nodes on one bus, each hearing the
//!   others; [`canopen::CanOpenNode`]: a CANopen node to put beside them.

pub mod bus;
pub mod canopen;
pub mod faulty;
pub mod inproc;
pub mod logged;
pub mod qemu;
pub mod shared;
#[cfg(feature = "rerun")]
pub mod viewed;

use crate::transport::TransportError;
use handctl_core::CanFrame;
use std::time::Duration;

/// A controller the simulator can talk to.
pub trait Target {
    /// `"inproc"` or `"qemu"`.
    fn name(&self) -> &'static str;

    /// Puts `frame` on the bus towards the controller.
    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError>;

    /// Lets the controller run up to `at` after the start of the scenario:
    /// an in-process controller steps at that simulated instant; an emulated
    /// one runs on its own clock while this waits for the wall clock to get
    /// there.
    fn advance(&mut self, at: Duration) -> Result<(), TransportError>;

    /// Says that the frames sent next belong to the instant `at`, before
    /// the run advances the target to it (a run that sends a sample and
    /// then advances). It runs nothing; a wrapper that stamps frames (a
    /// recording with the `rerun` feature) stamps them with it.
    fn sending_at(&mut self, at: Duration) {
        let _ = at;
    }

    /// The next frame from the controller, waiting at most `wait`.
    fn receive(&mut self, wait: Duration) -> Result<Option<CanFrame>, TransportError>;

    /// How long an answer may take to arrive (zero when answers are
    /// synchronous).
    fn response_timeout(&self) -> Duration;

    /// Tells the controller its transport went bus-off or recovered, at
    /// `at` (fault injection); a target that cannot refuses.
    fn transport(
        &mut self,
        at: Duration,
        event: handctl_core::controller::TransportEvent,
    ) -> Result<(), TransportError> {
        let _ = (at, event);
        Err(TransportError::Refused {
            command: "a transport event (only the in-process target models bus-off)".into(),
        })
    }
}
