//! The hardware-in-the-loop extension of SLCAN: virtual time and bus events.
//!
//! A simulator that drives an emulated controller over SLCAN cannot make it
//! see the simulation's timeline if the controller reads its own clock: the
//! emulator's scheduling on a loaded host would then decide which sample
//! arrived before which timeout. With this extension the host owns the
//! clock. It sends a *step*:
//!
//! ```text
//! @00000000000F4240\r      begin a step at 1 000 000 us (16 hex digits)
//! !B\r                     (optional) the bus went bus-off; !R: recovered
//! t1108...\r ...           the frames received at that instant
//! @\r                      end the step: run the timers at that instant
//! ```
//!
//! and the device answers, after every frame of the step has been handled,
//! the timers have run and every frame they produced has been written, with
//! the instant it completed, `@00000000000F4240\r`. So the byte stream
//! alone fixes what the controller sees and when: the run is a function of
//! the firmware and the input, whatever the host's load.
//!
//! The first `@` line hands the clock to the host: a host that wants the
//! whole session on its clock sends one (`@0000000000000000`) before it
//! opens the channel, and the device's application starts afresh on it.
//! A begin line only sets the clock (it may come again before the end);
//! the end line runs the timers. None of these lines is Lawicel's; no
//! SLCAN tool sends them, and a device that has not seen one keeps its own
//! clock. Time never goes back: a step before the last one is refused with
//! BEL, as is an end before any begin.

use crate::Instant;

/// Digits of a step's instant, in microseconds.
pub const INSTANT_DIGITS: usize = 16;

/// The line that ends a step.
pub const STEP_END: &[u8] = b"@\r";

/// What the bus did, as the host's fault injection tells the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BusEvent {
    /// `!B`: the CAN controller left the bus (bus-off).
    BusOff,
    /// `!R`: back on the bus.
    Recovered,
}

impl BusEvent {
    /// The line, with its terminator.
    pub const fn line(self) -> &'static [u8] {
        match self {
            BusEvent::BusOff => b"!B\r",
            BusEvent::Recovered => b"!R\r",
        }
    }
}

/// A line of the extension, as the device reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepLine {
    /// `@` and an instant: a step begins.
    Begin(Instant),
    /// `@` alone: the step ends.
    End,
    /// `!B` or `!R`.
    Bus(BusEvent),
}

/// Writes `@`, the 16 hex digits of `at` in microseconds and `\r` into
/// `out` (the host's begin line and the device's answer alike); returns the
/// bytes written, 18.
pub fn encode_instant(at: Instant, out: &mut [u8; super::MAX_LINE]) -> usize {
    let micros = at.total_micros();
    let mut len = 0;
    let mut put = |byte: u8| {
        if let Some(slot) = out.get_mut(len) {
            *slot = byte;
            len += 1;
        }
    };
    put(b'@');
    for shift in (0..INSTANT_DIGITS).rev() {
        let nibble = ((micros >> (4 * shift)) & 0xF) as usize;
        put(super::HEX_DIGITS.get(nibble).copied().unwrap_or(b'0'));
    }
    put(b'\r');
    len
}

/// Parses `@` and 16 hex digits (without terminator).
pub(super) fn parse_instant(line: &[u8]) -> Result<Instant, super::SlcanError> {
    if line.len() != 1 + INSTANT_DIGITS {
        return Err(super::SlcanError::BadLength {
            length: line.len() as u8,
        });
    }
    let high = super::parse_hex(line, 1, 8)?;
    let low = super::parse_hex(line, 9, 8)?;
    Ok(Instant::from_micros(
        (u64::from(high) << 32) | u64::from(low),
    ))
}

/// Parses a line that starts with `@` or `!`.
pub(super) fn parse(line: &[u8]) -> Result<StepLine, super::SlcanError> {
    match line {
        [b'@'] => Ok(StepLine::End),
        [b'@', ..] => parse_instant(line).map(StepLine::Begin),
        [b'!', b'B'] => Ok(StepLine::Bus(BusEvent::BusOff)),
        [b'!', b'R'] => Ok(StepLine::Bus(BusEvent::Recovered)),
        [b'!', byte] => Err(super::SlcanError::UnknownCommand { byte: *byte }),
        _ => Err(super::SlcanError::BadLength {
            length: line.len() as u8,
        }),
    }
}
