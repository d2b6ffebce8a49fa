//! SLCAN over TCP on the loopback interface.
//!
//! [`SlcanClient`] is the host end of a link to an SLCAN device: the firmware
//! in QEMU (whose UART QEMU wires to a TCP socket) or `handctl serve`. It is
//! what python-can's `slcan` interface does with
//! `channel="socket://127.0.0.1:PORT"`. The device end, a controller for
//! any number of such clients, is [`super::slcan_server`].

use super::TransportError;
use handctl_core::slcan::{self, Bitrate, DeviceLine, LineBuffer, LineEvent};
use handctl_core::{CanFrame, Instant as CoreInstant};
use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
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
