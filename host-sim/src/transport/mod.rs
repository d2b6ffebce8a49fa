//! The host shim: every way the simulator reaches a controller, each one an
//! [`embedded_can::nb::Can`] (and [`embedded_can::blocking::Can`]) over
//! [`CanFrame`], the ecosystem's standard interface.
//!
//! * [`virtual_bus`]: an in-process bus, the embedded default.
//! * [`slcan_tcp`]: SLCAN (Lawicel ASCII) over TCP on 127.0.0.1, the
//!   client of a device ([`slcan_tcp::SlcanClient`]: the firmware in QEMU,
//!   `handctl serve`).
//! * [`slcan_server`]: the device for other tools, a controller for any
//!   number of SLCAN clients at once ([`slcan_server::serve_controller`]).
//! * `socketcan` (cargo feature `socketcan`): Linux SocketCAN.
//! * [`can_device`]: the device on a CAN interface, a controller as a node
//!   on the bus ([`can_device::serve_port`]), on the wall clock or on the
//!   bus's clock frames ([`bus_clock`]).

pub mod bus_clock;
pub mod can_device;
pub mod slcan_server;
pub mod slcan_tcp;
#[cfg(feature = "socketcan")]
pub mod socketcan;
pub mod virtual_bus;

use handctl_core::CanFrame;
use std::time::{Duration, Instant};

/// Why a transport failed.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The operating system refused an I/O operation.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The peer closed the connection.
    #[error("the peer closed the connection")]
    Closed,
    /// The device answered a command with an error (BEL).
    #[error("the device refused `{command}`")]
    Refused {
        /// The command line.
        command: String,
    },
    /// The run was interrupted (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
    /// No answer in time.
    #[error("no answer within {0:?}")]
    Timeout(Duration),
    /// A controller on the bus clock did not finish a step.
    #[error(
        "the controller did not finish the step at {at_micros} us within {waited:?}: does it take its clock from the bus (`handctl serve --socketcan IFACE --clock virtual`)?"
    )]
    StepUnanswered {
        /// The step's instant.
        at_micros: u64,
        /// How long this side waited.
        waited: Duration,
    },
    /// A step's instant is past what the bus's clock frames carry.
    #[error(
        "the step at {at_micros} us is past the bus clock's range (2^40 us, 12.7 days of virtual time)"
    )]
    PastBusClock {
        /// The step's instant.
        at_micros: u64,
    },
    /// A controller on the bus clock did not answer the run's start.
    #[error(
        "the controller did not answer the start of the run within {waited:?}: does it take its clock from the bus (`handctl serve --socketcan IFACE --clock virtual`)?"
    )]
    StartUnanswered {
        /// How long this side waited, sending it again.
        waited: Duration,
    },
}

impl embedded_can::Error for TransportError {
    fn kind(&self) -> embedded_can::ErrorKind {
        embedded_can::ErrorKind::Other
    }
}

/// Receives with a deadline on any non-blocking CAN interface: polls every
/// 200 microseconds until a frame arrives or `timeout` passes.
pub fn receive_timeout<C>(can: &mut C, timeout: Duration) -> Result<Option<CanFrame>, C::Error>
where
    C: embedded_can::nb::Can<Frame = CanFrame>,
{
    let deadline = Instant::now() + timeout;
    loop {
        match can.receive() {
            Ok(frame) => return Ok(Some(frame)),
            Err(nb::Error::Other(error)) => return Err(error),
            Err(nb::Error::WouldBlock) if Instant::now() >= deadline => return Ok(None),
            Err(nb::Error::WouldBlock) => std::thread::sleep(Duration::from_micros(200)),
        }
    }
}
