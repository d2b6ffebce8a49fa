//! A controller on a real CAN bus: a board (the NUCLEO-F446RE, docs/board.md)
//! reached through a SocketCAN interface (a USB-CAN adapter, `can0`) or an
//! SLCAN device on a TCP address (an adapter behind `socat`, or `handctl
//! serve`). The board runs on its own clock, so the run is paced on the
//! host's wall clock, as the emulated board's real-time link is: frames go
//! out at their scenario's instants, answers are awaited up to
//! [`RESPONSE_TIMEOUT`], and the checks judge what came back. The frames of
//! such a run are not compared with the in-process run's instant for
//! instant (a real bus has its own timing); the checks are the same.

use super::Target;
use crate::transport::{TransportError, receive_timeout};
use handctl_core::CanFrame;
use std::time::{Duration, Instant};

/// How long an answer may take on a real bus: a joint command follows its
/// sample within a step (20 ms at 50 Hz); a tenth of a second leaves room
/// for a loaded host and a USB adapter's latency.
pub const RESPONSE_TIMEOUT: Duration = Duration::from_millis(100);

/// How long a frame may wait for the interface to take it.
const SEND_TIMEOUT: Duration = Duration::from_millis(100);

/// A controller across `port`, on the wall clock.
pub struct Bus<C> {
    port: C,
    name: &'static str,
    started: Instant,
}

impl<C> Bus<C>
where
    C: embedded_can::nb::Can<Frame = CanFrame, Error = TransportError>,
{
    /// The controller across `port`; `name` says which kind (`socketcan`,
    /// `slcan`). The scenario's clock starts now.
    pub fn new(port: C, name: &'static str) -> Self {
        Bus {
            port,
            name,
            started: Instant::now(),
        }
    }
}

impl<C> Target for Bus<C>
where
    C: embedded_can::nb::Can<Frame = CanFrame, Error = TransportError>,
{
    fn name(&self) -> &'static str {
        self.name
    }

    /// On the bus now, waiting up to 100 ms for the interface to take it.
    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        let deadline = Instant::now() + SEND_TIMEOUT;
        loop {
            match self.port.transmit(frame) {
                Ok(_) => return Ok(()),
                Err(nb::Error::Other(error)) => return Err(error),
                Err(nb::Error::WouldBlock) if Instant::now() >= deadline => {
                    return Err(TransportError::Timeout(SEND_TIMEOUT));
                }
                Err(nb::Error::WouldBlock) => std::thread::sleep(Duration::from_micros(200)),
            }
        }
    }

    /// Waits for the wall clock to reach `at` after the start.
    fn advance(&mut self, at: Duration) -> Result<(), TransportError> {
        let target = self.started + at;
        let now = Instant::now();
        if target > now {
            std::thread::sleep(target - now);
        }
        Ok(())
    }

    fn receive(&mut self, wait: Duration) -> Result<Option<CanFrame>, TransportError> {
        receive_timeout(&mut self.port, wait)
    }

    fn response_timeout(&self) -> Duration {
        RESPONSE_TIMEOUT
    }
}
