//! A controller on a real CAN bus: a board (the NUCLEO-F446RE, docs/board.md)
//! reached through a SocketCAN interface (a USB-CAN adapter, `can0`) or an
//! SLCAN device on a TCP address (an adapter behind `socat`, or `handctl
//! serve`).
//!
//! On [`BusClock::Wall`] the board runs on its own clock, so the run is
//! paced on the host's wall clock, as the emulated board's real-time link
//! is: frames go out at their scenario's instants, answers are awaited up
//! to [`RESPONSE_TIMEOUT`], and the checks judge what came back. The frames
//! of such a run are not compared with the in-process run's instant for
//! instant (a real bus has its own timing); the checks are the same.
//!
//! On [`BusClock::Virtual`] the controller takes its clock from the bus
//! ([`crate::transport::bus_clock`]: `handctl serve --socketcan IFACE
//! --clock virtual` does): each [`Target::advance`] is one step, its frames
//! received at its instant and answered before the next, so the run is
//! frame for frame the in-process one on a quiet host or a loaded one.

use super::Target;
use crate::transport::bus_clock::ClockFrame;
use crate::transport::{TransportError, receive_timeout};
use handctl_core::CanFrame;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// How long an answer may take on a real bus: a joint command follows its
/// sample within a step (20 ms at 50 Hz); a tenth of a second leaves room
/// for a loaded host and a USB adapter's latency.
pub const RESPONSE_TIMEOUT: Duration = Duration::from_millis(100);

/// How long a frame may wait for the interface to take it.
const SEND_TIMEOUT: Duration = Duration::from_millis(100);

/// How long a step of virtual time may take before the controller counts
/// as gone (only a bound on a hung peer: a slow step changes nothing).
pub const STEP_TIMEOUT: Duration = Duration::from_secs(10);

/// Whose clock the controller across the bus runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BusClock {
    /// Its own; the run is paced on the wall clock.
    Wall,
    /// The simulator's, step by step in clock frames on the bus.
    Virtual,
}

/// A controller across `port`.
pub struct Bus<C> {
    port: C,
    name: &'static str,
    started: Instant,
    clock: BusClock,
    /// Virtual time: the frames of the next step.
    pending: Vec<CanFrame>,
    /// Virtual time: the frames the last step produced, not yet taken.
    received: VecDeque<CanFrame>,
    step_timeout: Duration,
}

impl<C> Bus<C>
where
    C: embedded_can::nb::Can<Frame = CanFrame, Error = TransportError>,
{
    /// The controller across `port` on its own clock; `name` says which
    /// kind (`socketcan`, `slcan`). The scenario's clock starts now.
    pub fn new(port: C, name: &'static str) -> Self {
        Bus {
            port,
            name,
            started: Instant::now(),
            clock: BusClock::Wall,
            pending: Vec::new(),
            received: VecDeque::new(),
            step_timeout: STEP_TIMEOUT,
        }
    }

    /// How long a step may wait for its answer ([`STEP_TIMEOUT`] unless
    /// set).
    #[must_use]
    pub fn with_step_timeout(mut self, timeout: Duration) -> Self {
        self.step_timeout = timeout;
        self
    }

    /// The port back, for another run.
    pub fn into_port(self) -> C {
        self.port
    }

    /// The controller across `port` on the simulator's clock: the start
    /// frame takes the clock and starts the controller afresh.
    pub fn virtual_time(port: C, name: &'static str) -> Result<Self, TransportError> {
        let mut bus = Bus {
            clock: BusClock::Virtual,
            ..Bus::new(port, name)
        };
        bus.put(&ClockFrame::Start(handctl_core::Instant::from_micros(0)).emit())?;
        Ok(bus)
    }

    /// On the bus now, waiting up to 100 ms for the interface to take it.
    fn put(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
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

    /// One step at `at`: its frames, the end, and every frame until the
    /// controller's answer.
    fn step(&mut self, at: Duration) -> Result<(), TransportError> {
        let instant =
            handctl_core::Instant::from_micros(u64::try_from(at.as_micros()).unwrap_or(u64::MAX));
        self.put(&ClockFrame::Begin(instant).emit())?;
        for frame in std::mem::take(&mut self.pending) {
            self.put(&frame)?;
        }
        self.put(&ClockFrame::End(instant).emit())?;
        let deadline = Instant::now() + self.step_timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let Some(frame) = receive_timeout(&mut self.port, left)? else {
                return Err(TransportError::StepUnanswered {
                    at_micros: instant.total_micros(),
                    waited: self.step_timeout,
                });
            };
            match ClockFrame::parse(&frame) {
                Some(ClockFrame::Done(done)) if done == instant => return Ok(()),
                Some(_) => {}
                None => self.received.push_back(frame),
            }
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

    /// Wall clock: on the bus now, waiting up to 100 ms for the interface
    /// to take it. Virtual time: with the next step.
    fn send(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        match self.clock {
            BusClock::Wall => self.put(frame),
            BusClock::Virtual => {
                self.pending.push(*frame);
                Ok(())
            }
        }
    }

    /// Wall clock: waits for the wall clock to reach `at` after the start.
    /// Virtual time: the step at `at`, answered.
    fn advance(&mut self, at: Duration) -> Result<(), TransportError> {
        match self.clock {
            BusClock::Wall => {
                let target = self.started + at;
                let now = Instant::now();
                if target > now {
                    std::thread::sleep(target - now);
                }
                Ok(())
            }
            BusClock::Virtual => self.step(at),
        }
    }

    fn receive(&mut self, wait: Duration) -> Result<Option<CanFrame>, TransportError> {
        match self.clock {
            BusClock::Wall => loop {
                // A clock frame of another host's run is not the controller's.
                match receive_timeout(&mut self.port, wait)? {
                    Some(frame) if ClockFrame::parse(&frame).is_some() => {}
                    other => return Ok(other),
                }
            },
            // Every answer of a step is here when the step returns.
            BusClock::Virtual => Ok(self.received.pop_front()),
        }
    }

    fn response_timeout(&self) -> Duration {
        match self.clock {
            BusClock::Wall => RESPONSE_TIMEOUT,
            BusClock::Virtual => Duration::ZERO,
        }
    }
}
