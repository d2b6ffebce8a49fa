//! SLCAN, the Lawicel ASCII protocol for CAN over a serial line: the codec
//! and both ends of the link, without allocation.
//!
//! A line is ASCII terminated by `\r`. The commands handled are `O` (open),
//! `L` (open listen-only), `C` (close), `S0`..`S8` (bit rate), `t`/`T`
//! (standard/extended data frame), `r`/`R` (remote frames), `V` (version),
//! `N` (serial number) and `F` (status flags). A device answers `\r` for OK,
//! `\x07` (BEL) for an error, and `z\r` / `Z\r` after a transmitted frame.
//! Frames the device receives from the bus are sent up as `t...\r` lines.
//!
//! * [`LineBuffer`] splits a byte stream into lines with a fixed capacity.
//! * [`Command::parse`] decodes one line; [`encode_frame`] writes one frame.
//! * [`Device`] is the adapter side (the firmware and `handctl serve`):
//!   it tracks open/closed and the bit rate and says what to answer.
//! * [`DeviceLink`] joins the two for a byte stream.
//! * [`DeviceLine::parse`] is the host side: frames, acknowledgements, errors.
//! * [`virtual_time`]: the hardware-in-the-loop extension (`@` steps of
//!   virtual time, `!` bus events), through which a simulator owns an
//!   emulated controller's clock.

pub mod virtual_time;

pub use virtual_time::{BusEvent, StepLine};

use crate::{CanFrame, Instant};
use embedded_can::{ExtendedId, Id, StandardId};

/// The longest line this module writes or accepts, terminator included:
/// `T` + 8 id digits + 1 DLC digit + 16 data digits + `\r`.
pub const MAX_LINE: usize = 27;

/// Why a line was not understood.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlcanError {
    /// The first character is not a known command.
    UnknownCommand {
        /// The first byte.
        byte: u8,
    },
    /// A character that should be a hex digit is not one.
    BadHex {
        /// Its position in the line.
        position: u8,
    },
    /// The line is shorter or longer than its command requires.
    BadLength {
        /// The line's length.
        length: u8,
    },
    /// An identifier above 0x7FF (`t`) or 0x1FFFFFFF (`T`).
    IdOutOfRange,
    /// A DLC digit above 8.
    DlcOutOfRange {
        /// The digit's value.
        dlc: u8,
    },
    /// A bit-rate command other than `S0`..`S8`.
    UnknownBitrate {
        /// The byte after `S`.
        byte: u8,
    },
}

impl core::fmt::Display for SlcanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SlcanError::UnknownCommand { byte } => {
                write!(f, "unknown SLCAN command {:?}", char::from(*byte))
            }
            SlcanError::BadHex { position } => write!(f, "not a hex digit at position {position}"),
            SlcanError::BadLength { length } => write!(f, "wrong line length {length}"),
            SlcanError::IdOutOfRange => write!(f, "identifier out of range"),
            SlcanError::DlcOutOfRange { dlc } => write!(f, "DLC {dlc} is above 8"),
            SlcanError::UnknownBitrate { byte } => {
                write!(f, "unknown bit rate S{}", char::from(*byte))
            }
        }
    }
}

impl core::error::Error for SlcanError {}

/// The standard bit rates `S0`..`S8`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bitrate {
    /// `S0`, 10 kbit/s.
    K10,
    /// `S1`, 20 kbit/s.
    K20,
    /// `S2`, 50 kbit/s.
    K50,
    /// `S3`, 100 kbit/s.
    K100,
    /// `S4`, 125 kbit/s.
    K125,
    /// `S5`, 250 kbit/s.
    K250,
    /// `S6`, 500 kbit/s.
    K500,
    /// `S7`, 800 kbit/s.
    K800,
    /// `S8`, 1 Mbit/s.
    M1,
}

impl Bitrate {
    const ALL: [Bitrate; 9] = [
        Bitrate::K10,
        Bitrate::K20,
        Bitrate::K50,
        Bitrate::K100,
        Bitrate::K125,
        Bitrate::K250,
        Bitrate::K500,
        Bitrate::K800,
        Bitrate::M1,
    ];

    /// Bits per second.
    pub const fn bits_per_second(self) -> u32 {
        match self {
            Bitrate::K10 => 10_000,
            Bitrate::K20 => 20_000,
            Bitrate::K50 => 50_000,
            Bitrate::K100 => 100_000,
            Bitrate::K125 => 125_000,
            Bitrate::K250 => 250_000,
            Bitrate::K500 => 500_000,
            Bitrate::K800 => 800_000,
            Bitrate::M1 => 1_000_000,
        }
    }

    /// The digit after `S`.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The bit rate of `S<digit>`.
    pub fn from_digit(byte: u8) -> Option<Self> {
        Self::ALL.get(usize::from(byte.checked_sub(b'0')?)).copied()
    }
}

/// One command line, as a device receives it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// An empty line (some hosts send one as a no-op).
    Empty,
    /// `O`: open the channel.
    Open,
    /// `L`: open listen-only.
    OpenListenOnly,
    /// `C`: close the channel.
    Close,
    /// `Sn`: set the bit rate (only while closed).
    SetBitrate(Bitrate),
    /// `t`, `T`, `r`, `R`: send a frame on the bus.
    Transmit(CanFrame),
    /// `V`: hardware and software version.
    Version,
    /// `N`: serial number.
    SerialNumber,
    /// `F`: status flags.
    ReadStatus,
    /// `@...` or `!.`: a line of the [`virtual_time`] extension.
    Step(StepLine),
}

fn hex_value(byte: u8) -> Option<u8> {
    match byte {
        b'0'..=b'9' => Some(byte - b'0'),
        b'a'..=b'f' => Some(byte - b'a' + 10),
        b'A'..=b'F' => Some(byte - b'A' + 10),
        _ => None,
    }
}

pub(crate) fn parse_hex(line: &[u8], start: usize, digits: usize) -> Result<u32, SlcanError> {
    let field = line
        .get(start..start + digits)
        .ok_or(SlcanError::BadLength {
            length: line.len() as u8,
        })?;
    field.iter().enumerate().try_fold(0u32, |acc, (i, &b)| {
        let v = hex_value(b).ok_or(SlcanError::BadHex {
            position: (start + i) as u8,
        })?;
        Ok((acc << 4) | u32::from(v))
    })
}

fn parse_frame(line: &[u8]) -> Result<CanFrame, SlcanError> {
    let length = line.len() as u8;
    let (extended, remote) = match line.first() {
        Some(b't') => (false, false),
        Some(b'T') => (true, false),
        Some(b'r') => (false, true),
        Some(b'R') => (true, true),
        Some(&byte) => return Err(SlcanError::UnknownCommand { byte }),
        None => return Err(SlcanError::BadLength { length }),
    };
    let id_digits = if extended { 8 } else { 3 };
    let raw_id = parse_hex(line, 1, id_digits)?;
    let id = if extended {
        ExtendedId::new(raw_id).map(Id::Extended)
    } else {
        u16::try_from(raw_id)
            .ok()
            .and_then(StandardId::new)
            .map(Id::Standard)
    }
    .ok_or(SlcanError::IdOutOfRange)?;
    let dlc_position = 1 + id_digits;
    let dlc = parse_hex(line, dlc_position, 1)? as u8;
    if dlc > 8 {
        return Err(SlcanError::DlcOutOfRange { dlc });
    }
    let data_digits = if remote { 0 } else { 2 * usize::from(dlc) };
    if line.len() != dlc_position + 1 + data_digits {
        return Err(SlcanError::BadLength { length });
    }
    if remote {
        return CanFrame::remote(id, dlc).ok_or(SlcanError::DlcOutOfRange { dlc });
    }
    let mut data = [0u8; 8];
    for (i, byte) in data.iter_mut().take(usize::from(dlc)).enumerate() {
        *byte = parse_hex(line, dlc_position + 1 + 2 * i, 2)? as u8;
    }
    let data = data.get(..usize::from(dlc)).unwrap_or(&[]);
    match id {
        Id::Standard(id) => CanFrame::standard(id.as_raw(), data),
        Id::Extended(id) => CanFrame::extended(id.as_raw(), data),
    }
    .ok_or(SlcanError::IdOutOfRange)
}

impl Command {
    /// Parses one line without its terminator.
    pub fn parse(line: &[u8]) -> Result<Command, SlcanError> {
        let length = line.len() as u8;
        let single = |command| {
            if line.len() == 1 {
                Ok(command)
            } else {
                Err(SlcanError::BadLength { length })
            }
        };
        match line.first() {
            None => Ok(Command::Empty),
            Some(b'O') => single(Command::Open),
            Some(b'L') => single(Command::OpenListenOnly),
            Some(b'C') => single(Command::Close),
            Some(b'V') => single(Command::Version),
            Some(b'N') => single(Command::SerialNumber),
            Some(b'F') => single(Command::ReadStatus),
            Some(b'S') => match line {
                [_, digit] => Bitrate::from_digit(*digit)
                    .map(Command::SetBitrate)
                    .ok_or(SlcanError::UnknownBitrate { byte: *digit }),
                _ => Err(SlcanError::BadLength { length }),
            },
            Some(b't' | b'T' | b'r' | b'R') => parse_frame(line).map(Command::Transmit),
            Some(b'@' | b'!') => virtual_time::parse(line).map(Command::Step),
            Some(&byte) => Err(SlcanError::UnknownCommand { byte }),
        }
    }
}

pub(crate) const HEX_DIGITS: &[u8; 16] = b"0123456789ABCDEF";

/// Writes `frame` as an SLCAN line with its `\r` into `out`; returns the
/// number of bytes written (at most [`MAX_LINE`]).
pub fn encode_frame(frame: &CanFrame, out: &mut [u8; MAX_LINE]) -> usize {
    let mut len = 0;
    let mut put = |byte: u8| {
        if let Some(slot) = out.get_mut(len) {
            *slot = byte;
            len += 1;
        }
    };
    let hex = |nibble: u32| {
        HEX_DIGITS
            .get((nibble & 0xF) as usize)
            .copied()
            .unwrap_or(b'0')
    };
    let (command, digits) = match (frame.is_extended(), frame.is_remote()) {
        (false, false) => (b't', 3),
        (true, false) => (b'T', 8),
        (false, true) => (b'r', 3),
        (true, true) => (b'R', 8),
    };
    put(command);
    let raw_id = frame.raw_id();
    for shift in (0..digits).rev() {
        put(hex(raw_id >> (4 * shift)));
    }
    put(hex(u32::from(frame.dlc())));
    for &byte in frame.data() {
        put(hex(u32::from(byte >> 4)));
        put(hex(u32::from(byte)));
    }
    put(b'\r');
    len
}

/// What [`LineBuffer::push`] found at a terminator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineEvent<'a> {
    /// A complete line, without its `\r`.
    Line(&'a [u8]),
    /// A BEL (`\x07`): the error reply of a device.
    Bell,
    /// A line exceeded the buffer and was discarded.
    Overflow,
}

/// Splits a byte stream into lines, `N` bytes at most (without terminator).
/// `\n` is ignored, so `\r\n` line ends work too.
#[derive(Clone, Debug)]
pub struct LineBuffer<const N: usize> {
    buffer: [u8; N],
    len: usize,
    overflowed: bool,
}

impl<const N: usize> Default for LineBuffer<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> LineBuffer<N> {
    /// An empty buffer.
    pub const fn new() -> Self {
        LineBuffer {
            buffer: [0; N],
            len: 0,
            overflowed: false,
        }
    }

    /// Feeds one byte; at a terminator, says what ended.
    pub fn push(&mut self, byte: u8) -> Option<LineEvent<'_>> {
        match byte {
            b'\r' => {
                let len = core::mem::take(&mut self.len);
                if core::mem::take(&mut self.overflowed) {
                    Some(LineEvent::Overflow)
                } else {
                    self.buffer.get(..len).map(LineEvent::Line)
                }
            }
            0x07 => {
                self.len = 0;
                self.overflowed = false;
                Some(LineEvent::Bell)
            }
            b'\n' => None,
            _ => {
                match self.buffer.get_mut(self.len) {
                    Some(slot) => {
                        *slot = byte;
                        self.len += 1;
                    }
                    None => self.overflowed = true,
                }
                None
            }
        }
    }
}

/// What a device answers to one line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reply {
    /// `\r`.
    Ok,
    /// `\x07`.
    Error,
    /// `z\r` after a standard frame, `Z\r` after an extended one.
    Transmitted {
        /// The frame had a 29-bit identifier.
        extended: bool,
    },
    /// `V` answer.
    Version,
    /// `N` answer.
    SerialNumber,
    /// `F` answer: no error flags.
    Status,
    /// Nothing (the [`virtual_time`] lines; a step's answer comes when it
    /// is done, from the board).
    Silent,
}

impl Reply {
    /// The bytes to send.
    pub const fn bytes(self) -> &'static [u8] {
        match self {
            Reply::Ok => b"\r",
            Reply::Error => b"\x07",
            Reply::Transmitted { extended: false } => b"z\r",
            Reply::Transmitted { extended: true } => b"Z\r",
            Reply::Version => b"V1010\r",
            Reply::SerialNumber => b"NHC01\r",
            Reply::Status => b"F00\r",
            Reply::Silent => b"",
        }
    }
}

/// The adapter side of SLCAN: open/closed state and what to answer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Device {
    open: bool,
    listen_only: bool,
    bitrate: Option<Bitrate>,
    /// The host's clock: the instant of the last step begun.
    step: Option<Instant>,
}

/// The outcome of one line at the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceAction {
    /// What to send back.
    pub reply: Reply,
    /// A frame the host asked to put on the bus.
    pub frame: Option<CanFrame>,
    /// A [`virtual_time`] line, for the board to act on.
    pub step: Option<StepLine>,
}

impl Device {
    /// A closed device with no bit rate set.
    pub const fn new() -> Self {
        Device {
            open: false,
            listen_only: false,
            bitrate: None,
            step: None,
        }
    }

    /// The instant of the last step the host began, once it drives the
    /// clock ([`virtual_time`]).
    pub const fn virtual_now(&self) -> Option<Instant> {
        self.step
    }

    /// True while the channel is open: only then do frames pass.
    pub const fn is_open(&self) -> bool {
        self.open
    }

    /// The bit rate last set.
    pub const fn bitrate(&self) -> Option<Bitrate> {
        self.bitrate
    }

    /// Handles one line (without terminator). `O` and `C` are idempotent;
    /// `S` is refused while open and a frame is refused while closed or
    /// listen-only, as on a Lawicel adapter.
    pub fn handle(&mut self, line: &[u8]) -> DeviceAction {
        let reply = |reply| DeviceAction {
            reply,
            frame: None,
            step: None,
        };
        match Command::parse(line) {
            Err(_) => reply(Reply::Error),
            Ok(Command::Empty) => reply(Reply::Ok),
            Ok(Command::Open | Command::OpenListenOnly) => {
                self.open = true;
                self.listen_only = matches!(Command::parse(line), Ok(Command::OpenListenOnly));
                reply(Reply::Ok)
            }
            Ok(Command::Close) => {
                self.open = false;
                reply(Reply::Ok)
            }
            Ok(Command::SetBitrate(bitrate)) if !self.open => {
                self.bitrate = Some(bitrate);
                reply(Reply::Ok)
            }
            Ok(Command::SetBitrate(_)) => reply(Reply::Error),
            Ok(Command::Transmit(frame)) if self.open && !self.listen_only => DeviceAction {
                reply: Reply::Transmitted {
                    extended: frame.is_extended(),
                },
                frame: Some(frame),
                step: None,
            },
            Ok(Command::Transmit(_)) => reply(Reply::Error),
            Ok(Command::Step(line)) => self.step(line),
            Ok(Command::Version) => reply(Reply::Version),
            Ok(Command::SerialNumber) => reply(Reply::SerialNumber),
            Ok(Command::ReadStatus) => reply(Reply::Status),
        }
    }

    /// A [`virtual_time`] line: the clock never goes back, and an end needs
    /// the host's clock.
    fn step(&mut self, line: StepLine) -> DeviceAction {
        let accepted = match (line, self.step) {
            (StepLine::Begin(at), Some(last)) if at < last => false,
            (StepLine::Begin(at), _) => {
                self.step = Some(at);
                true
            }
            (StepLine::End, last) => last.is_some(),
            (StepLine::Bus(_), _) => true,
        };
        DeviceAction {
            reply: if accepted {
                Reply::Silent
            } else {
                Reply::Error
            },
            frame: None,
            step: accepted.then_some(line),
        }
    }
}

/// The adapter side of a serial link: a [`LineBuffer`] feeding a [`Device`].
/// The firmware and `handctl serve` both run one; `N` is the line capacity.
#[derive(Clone, Debug, Default)]
pub struct DeviceLink<const N: usize = MAX_LINE> {
    device: Device,
    lines: LineBuffer<N>,
}

impl<const N: usize> DeviceLink<N> {
    /// A closed link with an empty buffer.
    pub const fn new() -> Self {
        DeviceLink {
            device: Device::new(),
            lines: LineBuffer::new(),
        }
    }

    /// True while the channel is open: only then are frames sent up.
    pub const fn is_open(&self) -> bool {
        self.device.is_open()
    }

    /// The host's clock, once it drives it ([`Device::virtual_now`]).
    pub const fn virtual_now(&self) -> Option<Instant> {
        self.device.virtual_now()
    }

    /// Feeds one byte from the host. At the end of a line, returns the reply
    /// to send and the frame to deliver, if any. An overlong line is
    /// answered with [`Reply::Error`]; a stray BEL is ignored.
    pub fn feed(&mut self, byte: u8) -> Option<DeviceAction> {
        match self.lines.push(byte)? {
            LineEvent::Line(line) => Some(self.device.handle(line)),
            LineEvent::Overflow => Some(DeviceAction {
                reply: Reply::Error,
                frame: None,
                step: None,
            }),
            LineEvent::Bell => None,
        }
    }
}

/// One line from a device, as the host sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceLine {
    /// A frame received from the bus.
    Frame(CanFrame),
    /// `\r` alone: a command succeeded.
    Ok,
    /// `z` or `Z`: a frame was transmitted.
    Transmitted,
    /// Another answer (`V...`, `N...`, `F..`).
    Info,
    /// `@` and an instant: the step of that instant is done
    /// ([`virtual_time`]).
    StepDone(Instant),
}

impl DeviceLine {
    /// Parses one line (without terminator) that a device sent.
    pub fn parse(line: &[u8]) -> Result<DeviceLine, SlcanError> {
        match line.first() {
            None => Ok(DeviceLine::Ok),
            Some(b'z' | b'Z') if line.len() == 1 => Ok(DeviceLine::Transmitted),
            Some(b't' | b'T' | b'r' | b'R') => parse_frame(line).map(DeviceLine::Frame),
            Some(b'V' | b'N' | b'F') => Ok(DeviceLine::Info),
            Some(b'@') => virtual_time::parse_instant(line).map(DeviceLine::StepDone),
            Some(&byte) => Err(SlcanError::UnknownCommand { byte }),
        }
    }
}

#[cfg(test)]
mod tests;
