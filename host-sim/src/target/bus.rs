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
//! frame for frame the in-process one on a quiet host or a loaded one. A
//! start or a step unanswered after [`RETRY_INTERVAL`] is sent again (a
//! socket on a busy host can drop a clock frame; the controller takes the
//! repeat as such, [`crate::transport::bus_clock`]), so a lost clock frame
//! costs a retry, not the run; only a controller silent for
//! [`STEP_TIMEOUT`] fails it.

use super::Target;
use crate::transport::bus_clock::{self, ClockFrame, RunToken, Step};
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

/// How long a start or a step of virtual time may go unanswered, sent
/// again and again, before the controller counts as gone (only a bound on
/// a hung or absent peer: a slow step changes nothing).
pub const STEP_TIMEOUT: Duration = Duration::from_secs(30);

/// How long a start or a step waits for its answer before it is sent
/// again. A repeat is harmless (the controller answers it without running
/// anything again), so this only sets how soon a lost clock frame is made
/// good.
pub const RETRY_INTERVAL: Duration = Duration::from_millis(250);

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
    /// Virtual time: the run's start, until the controller answers it.
    unstarted: Option<RunToken>,
    step_timeout: Duration,
    retry_interval: Duration,
    /// Virtual time: starts and steps sent again.
    retries: u64,
    /// Virtual time: the next step's number.
    next_step: u8,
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
            unstarted: None,
            step_timeout: STEP_TIMEOUT,
            retry_interval: RETRY_INTERVAL,
            retries: 0,
            next_step: 0,
        }
    }

    /// How long a start or a step may go unanswered ([`STEP_TIMEOUT`]
    /// unless set).
    #[must_use]
    pub fn with_step_timeout(mut self, timeout: Duration) -> Self {
        self.step_timeout = timeout;
        self
    }

    /// How long a start or a step waits before it is sent again
    /// ([`RETRY_INTERVAL`] unless set).
    #[must_use]
    pub fn with_retry_interval(mut self, interval: Duration) -> Self {
        self.retry_interval = interval;
        self
    }

    /// Virtual time: how many starts and steps went out again, unanswered
    /// in time.
    pub fn retries(&self) -> u64 {
        self.retries
    }

    /// The port back, for another run.
    pub fn into_port(self) -> C {
        self.port
    }

    /// The controller across `port` on the simulator's clock. The run's
    /// start (a fresh [`RunToken`]) goes out with the first step and takes
    /// the clock: the controller starts afresh.
    pub fn virtual_time(port: C, name: &'static str) -> Result<Self, TransportError> {
        Ok(Bus {
            clock: BusClock::Virtual,
            unstarted: Some(RunToken::fresh()),
            ..Bus::new(port, name)
        })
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

    /// The run's start, sent until the controller answers it.
    fn start(&mut self, token: RunToken) -> Result<(), TransportError> {
        let deadline = Instant::now() + self.step_timeout;
        loop {
            self.put(&ClockFrame::Start(token).emit())?;
            match self.await_answer(ClockFrame::Started(token), deadline)? {
                Answer::Came => return Ok(()),
                Answer::Retry => self.retries += 1,
                Answer::TimedOut => {
                    return Err(TransportError::StartUnanswered {
                        waited: self.step_timeout,
                    });
                }
            }
        }
    }

    /// One step at `at`: its begin, its frames and its end, sent until the
    /// controller answers, and every frame until its answer.
    fn step(&mut self, at: Duration) -> Result<(), TransportError> {
        if let Some(token) = self.unstarted {
            self.start(token)?;
            self.unstarted = None;
        }
        let instant =
            handctl_core::Instant::from_micros(u64::try_from(at.as_micros()).unwrap_or(u64::MAX));
        if instant.total_micros() > bus_clock::MAX_MICROS {
            return Err(TransportError::PastBusClock {
                at_micros: instant.total_micros(),
            });
        }
        let mut step = Step {
            number: self.next_step,
            sending: 0,
            at: instant,
        };
        self.next_step = self.next_step.wrapping_add(1);
        let frames = std::mem::take(&mut self.pending);
        let deadline = Instant::now() + self.step_timeout;
        loop {
            self.put(&ClockFrame::Begin(step).emit())?;
            for frame in &frames {
                self.put(frame)?;
            }
            self.put(&ClockFrame::End(step).emit())?;
            match self.await_answer(ClockFrame::Done(step), deadline)? {
                Answer::Came => return Ok(()),
                Answer::Retry => {
                    self.retries += 1;
                    step.sending = step.sending.wrapping_add(1);
                }
                Answer::TimedOut => {
                    return Err(TransportError::StepUnanswered {
                        at_micros: instant.total_micros(),
                        waited: self.step_timeout,
                    });
                }
            }
        }
    }

    /// Every frame until `answer`, for one retry interval at most (and not
    /// past `deadline`); the controller's frames are kept for
    /// [`Target::receive`], clock frames other than `answer` (repeats'
    /// answers) dropped.
    fn await_answer(
        &mut self,
        answer: ClockFrame,
        deadline: Instant,
    ) -> Result<Answer, TransportError> {
        let retry_at = (Instant::now() + self.retry_interval).min(deadline);
        loop {
            let left = retry_at.saturating_duration_since(Instant::now());
            let Some(frame) = receive_timeout(&mut self.port, left)? else {
                return Ok(if Instant::now() >= deadline {
                    Answer::TimedOut
                } else {
                    Answer::Retry
                });
            };
            let answered = match (ClockFrame::parse(&frame), answer) {
                // A step's answer to any of its sendings.
                (Some(ClockFrame::Done(done)), ClockFrame::Done(step)) => done.same_step(&step),
                (Some(clock), _) => clock == answer,
                (None, _) => {
                    self.received.push_back(frame);
                    false
                }
            };
            if answered {
                return Ok(Answer::Came);
            }
        }
    }
}

/// What came of waiting for a clock frame's answer.
enum Answer {
    Came,
    Retry,
    TimedOut,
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
