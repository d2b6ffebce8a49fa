//! `handctl serve --socketcan IFACE`: a [`Controller`] as a node on a CAN
//! interface, as a board on the bus would be.
//!
//! It works over any [`embedded_can::nb::Can`] port (a SocketCAN socket, or
//! the in-process bus in the tests). Every frame the port delivers goes to
//! the controller and its answers go out before the next frame is taken,
//! as the firmware's loop does; the settings' and the calibration's saves
//! are kept in RAM while it serves.
//!
//! Whose clock it runs on ([`DeviceClock`]):
//!
//! * [`DeviceClock::Wall`]: the wall clock since the start, the timers run
//!   every millisecond: a device for any CAN tool (candump, python-can, a
//!   host on another machine).
//! * [`DeviceClock::Virtual`]: the simulator's, from the bus's clock frames
//!   ([`super::bus_clock`]): the frames between a step's begin and end are
//!   held, then received at its instant, the end runs the timers there,
//!   and the step is answered once its frames are on the bus. A start with
//!   a token not seen before begins a fresh controller at 0 us, as the
//!   firmware's application starts afresh when the host takes its clock:
//!   each run of the simulator is frame for frame the in-process one,
//!   however many runs the server has seen.
//!
//! In virtual time every clock frame may come twice (the host sends again
//! what went unanswered): a start of the current run resets nothing, a
//! step already finished is answered again without being run again, and a
//! step begun again drops the frames of its first, unfinished, begin.
//! Frames outside any step are dropped and counted: with no instant of
//! their own, they would make the run depend on when they came.
//!
//! Clock frames on the wall clock are handled like any other frame: the
//! controller ignores what is not its own.

use super::TransportError;
use super::bus_clock::{ClockFrame, RunToken, Step};
use crate::files::candump::FrameLog;
use handctl_core::acquisition::RamStore;
use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
use handctl_core::{CanFrame, Instant as CoreInstant};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Whose clock a served controller runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceClock {
    /// The wall clock since the server started.
    Wall,
    /// The simulator's, from the clock frames on the bus.
    Virtual,
}

/// How long a frame may wait for the interface to take it before the
/// server gives up: the interface is down or nothing drains the bus.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(1);

/// Counters of one [`serve_port`] run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DeviceCounters {
    /// Frames received, clock frames included.
    pub frames_in: u64,
    /// Frames the controller sent.
    pub frames_out: u64,
    /// Steps of virtual time run and answered.
    pub steps: u64,
    /// Starts and steps that came again (the host sent them again, unanswered)
    /// and were answered without running anything again.
    pub repeated: u64,
    /// Frames in virtual time outside any step, dropped.
    pub outside_steps: u64,
}

/// The most frames one step of virtual time may hold: a step of the
/// simulator's has a few dozen; a bus flooding the controller's own
/// identifiers in a step fails that step (unanswered) rather than growing
/// the server without bound.
pub const MAX_STEP_FRAMES: usize = 4096;

/// The state of virtual time at the controller.
#[derive(Default)]
struct VirtualClock {
    /// The run whose start was last seen.
    run: Option<RunToken>,
    /// The step begun and not yet ended, and its frames.
    open: Option<(Step, Vec<CanFrame>)>,
    /// The open step outgrew [`MAX_STEP_FRAMES`]: it is not answered.
    overfull: bool,
    /// The last step finished in this run.
    finished: Option<Step>,
    /// A finished step begun again: its frames are the host's repeat.
    repeating: bool,
}

/// The controller and where its frames go.
struct Device<'p, C> {
    port: &'p mut C,
    config: ControllerConfig,
    controller: Controller,
    outbox: Outbox<RECOMMENDED_OUTBOX>,
    store: RamStore,
    counters: DeviceCounters,
}

impl<C> Device<'_, C>
where
    C: embedded_can::nb::Can<Frame = CanFrame, Error = TransportError>,
{
    fn transmit(
        &mut self,
        frame: &CanFrame,
        log: Option<&mut FrameLog>,
    ) -> Result<(), TransportError> {
        let deadline = Instant::now() + SEND_TIMEOUT;
        loop {
            match self.port.transmit(frame) {
                Ok(_) => break,
                Err(nb::Error::Other(error)) => return Err(error),
                Err(nb::Error::WouldBlock) if Instant::now() >= deadline => {
                    return Err(TransportError::Timeout(SEND_TIMEOUT));
                }
                Err(nb::Error::WouldBlock) => std::thread::sleep(Duration::from_micros(200)),
            }
        }
        if let Some(log) = log {
            log.record(frame);
        }
        Ok(())
    }

    /// The saves served and the outbox onto the bus.
    fn flush(&mut self, mut log: Option<&mut FrameLog>) -> Result<(), TransportError> {
        crate::target::inproc::serve_save(&mut self.controller, &mut self.store, &mut self.outbox);
        let frames: Vec<CanFrame> = self.outbox.as_slice().to_vec();
        self.outbox.clear();
        for frame in &frames {
            self.counters.frames_out += 1;
            self.transmit(frame, log.as_deref_mut())?;
        }
        Ok(())
    }

    fn receive(
        &mut self,
        now: CoreInstant,
        frame: &CanFrame,
        log: Option<&mut FrameLog>,
    ) -> Result<(), TransportError> {
        self.outbox.clear();
        self.controller.receive(now, frame, &mut self.outbox);
        self.flush(log)
    }

    fn poll(
        &mut self,
        now: CoreInstant,
        mut log: Option<&mut FrameLog>,
    ) -> Result<(), TransportError> {
        self.outbox.clear();
        self.controller.poll(now, &mut self.outbox);
        self.flush(log.as_deref_mut())?;
        // The period's background work, slice by slice, as the firmware's
        // loop does in the idle time.
        while self.controller.has_work() {
            self.outbox.clear();
            self.controller.work(&mut self.outbox);
            self.flush(log.as_deref_mut())?;
        }
        Ok(())
    }
}

impl<C> Device<'_, C>
where
    C: embedded_can::nb::Can<Frame = CanFrame, Error = TransportError>,
{
    /// One frame in virtual time: a clock frame moves `time`, any other
    /// joins the open step.
    fn virtual_frame(
        &mut self,
        time: &mut VirtualClock,
        frame: &CanFrame,
        mut log: Option<&mut FrameLog>,
    ) -> Result<(), TransportError> {
        match ClockFrame::parse(frame) {
            Some(ClockFrame::Start(token)) => {
                if time.run == Some(token) {
                    self.counters.repeated += 1;
                } else {
                    // The host takes the clock: the application starts
                    // afresh on it, as the firmware's does.
                    self.controller = Controller::new(self.config);
                    self.store = RamStore::new();
                    *time = VirtualClock {
                        run: Some(token),
                        ..VirtualClock::default()
                    };
                }
                self.transmit(&ClockFrame::Started(token).emit(), log)?;
            }
            Some(ClockFrame::Begin(step)) => {
                time.open = None;
                time.overfull = false;
                time.repeating = false;
                match time.finished {
                    Some(finished) if finished.same_step(&step) => time.repeating = true,
                    Some(finished) if step.at.total_micros() < finished.at.total_micros() => {
                        eprintln!(
                            "handctl: serve: a step at {} us after {} us: time does not go back; ignored",
                            step.at.total_micros(),
                            finished.at.total_micros()
                        );
                    }
                    _ => time.open = Some((step, Vec::new())),
                }
            }
            Some(ClockFrame::End(step)) => match time.open.take() {
                Some((begun, frames)) if begun == step && !time.overfull => {
                    for held in &frames {
                        self.receive(step.at, held, log.as_deref_mut())?;
                    }
                    self.poll(step.at, log.as_deref_mut())?;
                    self.counters.steps += 1;
                    time.finished = Some(step);
                    self.transmit(&ClockFrame::Done(step).emit(), log)?;
                }
                Some((begun, _)) if begun == step => eprintln!(
                    "handctl: serve: the step at {} us held more than {MAX_STEP_FRAMES} frames; not answered",
                    step.at.total_micros()
                ),
                open => {
                    // An end without its begin (lost) drops what the
                    // open step held: a new sending of the step follows.
                    drop(open);
                    if time
                        .finished
                        .is_some_and(|finished| finished.same_step(&step))
                    {
                        self.counters.repeated += 1;
                        time.repeating = false;
                        self.transmit(&ClockFrame::Done(step).emit(), log)?;
                    }
                }
            },
            Some(ClockFrame::Done(_) | ClockFrame::Started(_)) => {}
            None => match time.open.as_mut() {
                Some((_, frames)) if frames.len() < MAX_STEP_FRAMES => frames.push(*frame),
                Some(_) => time.overfull = true,
                None if time.repeating => {}
                None => self.counters.outside_steps += 1,
            },
        }
        Ok(())
    }
}

/// Serves a controller with `config` on `port` until `stop` is set. Every
/// frame in and out is written to `log` when one is given.
pub fn serve_port<C>(
    port: &mut C,
    config: ControllerConfig,
    clock: DeviceClock,
    stop: &Arc<AtomicBool>,
    mut log: Option<&mut FrameLog>,
) -> Result<DeviceCounters, TransportError>
where
    C: embedded_can::nb::Can<Frame = CanFrame, Error = TransportError>,
{
    let started = Instant::now();
    let wall = || {
        CoreInstant::from_micros(u64::try_from(started.elapsed().as_micros()).unwrap_or(u64::MAX))
    };
    let mut device = Device {
        port,
        config,
        controller: Controller::new(config),
        outbox: Outbox::new(),
        store: RamStore::new(),
        counters: DeviceCounters::default(),
    };
    let mut time = VirtualClock::default();
    let mut flushed = Instant::now();
    let mut polled = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        if flushed.elapsed() >= Duration::from_secs(1) {
            if let Some(log) = log.as_deref_mut() {
                let _ = log.flush();
            }
            flushed = Instant::now();
        }
        let frame = match device.port.receive() {
            Ok(frame) => Some(frame),
            Err(nb::Error::WouldBlock) => None,
            Err(nb::Error::Other(error)) => return Err(error),
        };
        if let Some(frame) = frame {
            device.counters.frames_in += 1;
            if let Some(log) = log.as_deref_mut() {
                log.record(&frame);
            }
            match clock {
                DeviceClock::Virtual => {
                    device.virtual_frame(&mut time, &frame, log.as_deref_mut())?;
                }
                DeviceClock::Wall => device.receive(wall(), &frame, log.as_deref_mut())?,
            }
            continue;
        }
        if clock == DeviceClock::Wall && polled.elapsed() >= Duration::from_millis(1) {
            device.poll(wall(), log.as_deref_mut())?;
            polled = Instant::now();
        }
        std::thread::sleep(Duration::from_micros(100));
    }
    if let Some(log) = log {
        let _ = log.flush();
    }
    Ok(device.counters)
}
