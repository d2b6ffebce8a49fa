//! SLCAN over TCP on the loopback interface.
//!
//! [`SlcanClient`] is the host end of a link to an SLCAN device: the firmware
//! in QEMU (whose UART QEMU wires to a TCP socket) or `handctl serve`. It is
//! what python-can's `slcan` interface does with
//! `channel="socket://127.0.0.1:PORT"`.
//!
//! [`serve_controller`] is the device end: it exposes a [`Controller`] as an
//! SLCAN adapter, so python-can, cantools or any SLCAN tool can drive it.

use super::TransportError;
use crate::files::candump::FrameLog;
use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
use handctl_core::slcan::{self, Bitrate, DeviceLine, DeviceLink, LineBuffer, LineEvent};
use handctl_core::{CanFrame, Instant as CoreInstant};
use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream, ToSocketAddrs};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

fn io(context: &str) -> impl FnOnce(std::io::Error) -> TransportError + '_ {
    move |source| TransportError::Io {
        context: context.to_string(),
        source,
    }
}

/// What the client has seen of the device's replies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ClientCounters {
    /// `z`/`Z` acknowledgements of transmitted frames.
    pub transmit_acks: u64,
    /// BEL replies.
    pub errors: u64,
    /// Lines that could not be parsed.
    pub bad_lines: u64,
}

enum Reply {
    Ok,
    Error,
}

/// The host end of an SLCAN link over TCP.
pub struct SlcanClient {
    stream: TcpStream,
    lines: LineBuffer<64>,
    frames: VecDeque<CanFrame>,
    replies: VecDeque<Reply>,
    steps_done: VecDeque<CoreInstant>,
    counters: ClientCounters,
}

impl SlcanClient {
    /// Connects to a device listening at `address`.
    pub fn connect(address: impl ToSocketAddrs) -> Result<Self, TransportError> {
        let stream = TcpStream::connect(address).map_err(io("connect"))?;
        Self::from_stream(stream)
    }

    /// Wraps an established connection.
    pub fn from_stream(stream: TcpStream) -> Result<Self, TransportError> {
        stream.set_nodelay(true).map_err(io("set TCP_NODELAY"))?;
        stream
            .set_nonblocking(true)
            .map_err(io("set non-blocking"))?;
        Ok(SlcanClient {
            stream,
            lines: LineBuffer::new(),
            frames: VecDeque::new(),
            replies: VecDeque::new(),
            steps_done: VecDeque::new(),
            counters: ClientCounters::default(),
        })
    }

    /// Closes the channel, sets the bit rate and opens it again (`C`, `Sn`,
    /// `O`), waiting up to `timeout` for each answer.
    pub fn open(&mut self, bitrate: Bitrate, timeout: Duration) -> Result<(), TransportError> {
        self.command("C", timeout)?;
        self.command(&format!("S{}", bitrate.code()), timeout)?;
        self.command("O", timeout)
    }

    /// Sends `C` and waits for the answer.
    pub fn close(&mut self, timeout: Duration) -> Result<(), TransportError> {
        self.command("C", timeout)
    }

    /// Reply counters so far.
    pub fn counters(&self) -> ClientCounters {
        self.counters
    }

    /// Sends one command line and waits for `\r` (Ok) or BEL (refused).
    pub fn command(&mut self, line: &str, timeout: Duration) -> Result<(), TransportError> {
        self.replies.clear();
        self.write(format!("{line}\r").as_bytes())?;
        let deadline = Instant::now() + timeout;
        loop {
            self.pump()?;
            match self.replies.pop_front() {
                Some(Reply::Ok) => return Ok(()),
                Some(Reply::Error) => {
                    return Err(TransportError::Refused {
                        command: line.to_string(),
                    });
                }
                None if Instant::now() >= deadline => return Err(TransportError::Timeout(timeout)),
                None => std::thread::sleep(Duration::from_micros(200)),
            }
        }
    }

    /// One step of virtual time
    /// ([`handctl_core::slcan::virtual_time`]): sets the device's clock to
    /// `at`, writes `body` (frame lines), ends the step and waits for the
    /// device's answer. Every frame the device sent in the
    /// step is then in the receive queue. `timeout` only bounds a dead
    /// device: the answer's lateness changes nothing the device sees.
    pub fn step(
        &mut self,
        at: CoreInstant,
        body: &[u8],
        timeout: Duration,
    ) -> Result<(), TransportError> {
        let mut bytes = Vec::with_capacity(body.len() + 2 * slcan::MAX_LINE);
        bytes.extend_from_slice(&Self::begin_line(at));
        bytes.extend_from_slice(body);
        bytes.extend_from_slice(slcan::virtual_time::STEP_END);
        self.replies.clear();
        self.write(&bytes)?;
        let deadline = Instant::now() + timeout;
        loop {
            self.pump()?;
            if let Some(done) = self.steps_done.pop_front() {
                if done == at {
                    return Ok(());
                }
                return Err(TransportError::Refused {
                    command: format!(
                        "the step at {} us (the device answered {} us)",
                        at.total_micros(),
                        done.total_micros()
                    ),
                });
            }
            if let Some(Reply::Error) = self.replies.front() {
                return Err(TransportError::Refused {
                    command: format!("the step at {} us", at.total_micros()),
                });
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(TransportError::Timeout(timeout));
            }
            self.wait_readable(deadline - now)?;
        }
    }

    /// Blocks until a byte can be read or `wait` has passed (no busy
    /// polling while the device computes a step).
    fn wait_readable(&mut self, wait: Duration) -> Result<(), TransportError> {
        self.stream
            .set_nonblocking(false)
            .map_err(io("set blocking"))?;
        self.stream
            .set_read_timeout(Some(wait.max(Duration::from_micros(1))))
            .map_err(io("set read timeout"))?;
        let mut byte = [0u8; 1];
        let peeked = self.stream.peek(&mut byte);
        self.stream
            .set_nonblocking(true)
            .map_err(io("set non-blocking"))?;
        match peeked {
            Ok(0) => Err(TransportError::Closed),
            Ok(_) => Ok(()),
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) =>
            {
                Ok(())
            }
            Err(e) => Err(io("read")(e)),
        }
    }

    /// The line that begins a step at `at`.
    pub fn begin_line(at: CoreInstant) -> Vec<u8> {
        let mut line = [0u8; slcan::MAX_LINE];
        let len = slcan::virtual_time::encode_instant(at, &mut line);
        line.get(..len).unwrap_or_default().to_vec()
    }

    /// Writes raw bytes to the device (lines of the virtual-time
    /// extension, between the steps' own lines).
    pub fn write_bytes(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.write(bytes)
    }

    /// Drops the frames received and not yet taken (a bus-off loses what
    /// the controller had queued).
    pub fn discard_received(&mut self) -> Result<(), TransportError> {
        self.pump()?;
        self.frames.clear();
        Ok(())
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let mut rest = bytes;
        while !rest.is_empty() {
            match self.stream.write(rest) {
                Ok(0) => return Err(TransportError::Closed),
                Ok(n) => rest = rest.get(n..).unwrap_or_default(),
                Err(e) if e.kind() == ErrorKind::WouldBlock => {
                    std::thread::sleep(Duration::from_micros(100))
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => return Err(io("write")(e)),
            }
        }
        Ok(())
    }

    /// Reads what has arrived and sorts it into frames and replies.
    fn pump(&mut self) -> Result<(), TransportError> {
        let mut buffer = [0u8; 1024];
        loop {
            let n = match self.stream.read(&mut buffer) {
                Ok(0) => return Err(TransportError::Closed),
                Ok(n) => n,
                Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(()),
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) => return Err(io("read")(e)),
            };
            for &byte in buffer.get(..n).unwrap_or_default() {
                match self.lines.push(byte) {
                    None => {}
                    Some(LineEvent::Bell) => {
                        self.counters.errors += 1;
                        self.replies.push_back(Reply::Error);
                    }
                    Some(LineEvent::Overflow) => self.counters.bad_lines += 1,
                    Some(LineEvent::Line(line)) => match DeviceLine::parse(line) {
                        Ok(DeviceLine::Frame(frame)) => self.frames.push_back(frame),
                        Ok(DeviceLine::Ok) => self.replies.push_back(Reply::Ok),
                        Ok(DeviceLine::Transmitted) => self.counters.transmit_acks += 1,
                        Ok(DeviceLine::Info) => {}
                        Ok(DeviceLine::StepDone(at)) => self.steps_done.push_back(at),
                        Err(_) => self.counters.bad_lines += 1,
                    },
                }
            }
        }
    }
}

impl embedded_can::nb::Can for SlcanClient {
    type Frame = CanFrame;
    type Error = TransportError;

    fn transmit(&mut self, frame: &CanFrame) -> nb::Result<Option<CanFrame>, TransportError> {
        let mut line = [0u8; slcan::MAX_LINE];
        let len = slcan::encode_frame(frame, &mut line);
        self.write(line.get(..len).unwrap_or_default())?;
        Ok(None)
    }

    fn receive(&mut self) -> nb::Result<CanFrame, TransportError> {
        if self.frames.is_empty() {
            self.pump()?;
        }
        self.frames.pop_front().ok_or(nb::Error::WouldBlock)
    }
}

impl embedded_can::blocking::Can for SlcanClient {
    type Frame = CanFrame;
    type Error = TransportError;

    fn transmit(&mut self, frame: &CanFrame) -> Result<(), TransportError> {
        embedded_can::nb::Can::transmit(self, frame).map_err(nb_error)?;
        Ok(())
    }

    fn receive(&mut self) -> Result<CanFrame, TransportError> {
        loop {
            if let Some(frame) = super::receive_timeout(self, Duration::from_secs(1))? {
                return Ok(frame);
            }
        }
    }
}

fn nb_error(error: nb::Error<TransportError>) -> TransportError {
    match error {
        nb::Error::Other(error) => error,
        nb::Error::WouldBlock => TransportError::Timeout(Duration::ZERO),
    }
}

/// How [`serve_controller`] behaves.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The controller's configuration.
    pub config: ControllerConfig,
    /// Return after the first client disconnects.
    pub once: bool,
}

/// Counters of one [`serve_controller`] run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ServeCounters {
    /// Clients served.
    pub sessions: u64,
    /// Frames from clients.
    pub frames_in: u64,
    /// Frames to clients.
    pub frames_out: u64,
}

/// Exposes a controller as an SLCAN device on `listener` until `stop` is
/// set (or, with `once`, until the first client leaves). The controller
/// keeps its state across clients, as a device does across reconnections.
/// Time is the wall clock since the call. Every frame in either direction is
/// written to `log` when one is given.
pub fn serve_controller(
    listener: &TcpListener,
    options: &ServeOptions,
    stop: &Arc<AtomicBool>,
    mut log: Option<&mut FrameLog>,
) -> Result<ServeCounters, TransportError> {
    listener
        .set_nonblocking(true)
        .map_err(io("set non-blocking"))?;
    let started = Instant::now();
    let mut controller = Controller::new(options.config);
    let mut counters = ServeCounters::default();
    while !stop.load(Ordering::Relaxed) {
        let stream = match listener.accept() {
            Ok((stream, _)) => stream,
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
            Err(e) => return Err(io("accept")(e)),
        };
        counters.sessions += 1;
        serve_session(
            stream,
            &mut controller,
            started,
            stop,
            &mut counters,
            log.as_deref_mut(),
        )?;
        if options.once {
            break;
        }
    }
    Ok(counters)
}

fn serve_session(
    mut stream: TcpStream,
    controller: &mut Controller,
    started: Instant,
    stop: &Arc<AtomicBool>,
    counters: &mut ServeCounters,
    mut log: Option<&mut FrameLog>,
) -> Result<(), TransportError> {
    stream.set_nonblocking(false).map_err(io("set blocking"))?;
    stream.set_nodelay(true).map_err(io("set TCP_NODELAY"))?;
    stream
        .set_read_timeout(Some(Duration::from_millis(1)))
        .map_err(io("set read timeout"))?;
    let mut link: DeviceLink = DeviceLink::new();
    let mut outbox: Outbox<RECOMMENDED_OUTBOX> = Outbox::new();
    let mut buffer = [0u8; 1024];
    let mut reply = Vec::with_capacity(1024);
    let mut flushed = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        // The log on disk at least once a second, whatever ends the server.
        if flushed.elapsed() >= Duration::from_secs(1) {
            if let Some(log) = log.as_deref_mut() {
                let _ = log.flush();
            }
            flushed = Instant::now();
        }
        let now = CoreInstant::from_micros(started.elapsed().as_micros() as u64);
        let n = match stream.read(&mut buffer) {
            Ok(0) => return Ok(()),
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                ) =>
            {
                0
            }
            Err(_) => return Ok(()),
        };
        reply.clear();
        for &byte in buffer.get(..n).unwrap_or_default() {
            if let Some(action) = link.feed(byte) {
                reply.extend_from_slice(action.reply.bytes());
                if action.step.is_some() {
                    // `serve` is the real-time device: its clock is the
                    // host's wall clock, not the client's.
                    reply.extend_from_slice(slcan::Reply::Error.bytes());
                }
                if let Some(frame) = action.frame {
                    counters.frames_in += 1;
                    if let Some(log) = log.as_deref_mut() {
                        log.record(&frame);
                    }
                    controller.receive(now, &frame, &mut outbox);
                    // Each frame's answers out before the next frame, as
                    // the firmware's loop does: a burst of samples in one
                    // write does not overflow the outbox.
                    flush_outbox(&link, &mut outbox, &mut reply, counters, log.as_deref_mut());
                }
            }
        }
        controller.poll(now, &mut outbox);
        flush_outbox(&link, &mut outbox, &mut reply, counters, log.as_deref_mut());
        if !reply.is_empty() && stream.write_all(&reply).is_err() {
            return Ok(());
        }
    }
    Ok(())
}

/// The controller's frames onto the client's reply (while the channel is
/// open; an adapter that is not open passes nothing), and into the log.
fn flush_outbox(
    link: &DeviceLink,
    outbox: &mut Outbox<RECOMMENDED_OUTBOX>,
    reply: &mut Vec<u8>,
    counters: &mut ServeCounters,
    mut log: Option<&mut FrameLog>,
) {
    if link.is_open() {
        for frame in outbox.as_slice() {
            let mut line = [0u8; slcan::MAX_LINE];
            let len = slcan::encode_frame(frame, &mut line);
            reply.extend_from_slice(line.get(..len).unwrap_or_default());
            counters.frames_out += 1;
            if let Some(log) = log.as_deref_mut() {
                log.record(frame);
            }
        }
    }
    outbox.clear();
}
