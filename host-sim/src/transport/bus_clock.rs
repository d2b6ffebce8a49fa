//! Virtual time on a CAN bus: the SLCAN virtual-time extension's steps
//! ([`handctl_core::slcan::virtual_time`]) carried in CAN frames, for a
//! controller that the simulator reaches through a CAN interface rather
//! than an SLCAN link (`handctl serve --socketcan IFACE --clock virtual`,
//! driven by `handctl sim --target socketcan:IFACE --clock virtual`).
//!
//! A run starts with `1FFFFF03#C10C000000000000`: the host takes the
//! clock, and the controller starts afresh at 0 us, as the firmware's
//! application does when the host takes its clock over SLCAN. A step is
//! then three frames on the bus, in order from the one sender:
//!
//! ```text
//! 1FFFFF00#C10C<instant>   begin a step at <instant>
//! ...                      the frames the controller receives at that instant
//! 1FFFFF01#C10C<instant>   end it: run the timers at that instant
//! ```
//!
//! and the controller answers, once every frame of the step has been
//! handled, its timers have run and every frame they produced is on the
//! bus, `1FFFFF02#C10C<instant>`. `<instant>` is the step's time in
//! microseconds, 48 bits little-endian (nine years). CAN keeps the order of
//! one sender's frames to every receiver, so the controller sees exactly
//! what the in-process controller sees at each instant, and the run is a
//! function of the input alone, as the emulated firmware's is over SLCAN.
//!
//! The identifiers are the four highest extended identifiers but 252, and
//! each frame starts with the two bytes `C1 0C`: a random frame (`cangen`)
//! is taken for a clock frame with odds of about 1 in 10^13. No handctl
//! message is extended, so a controller on the wall clock ignores them as
//! foreign traffic. These frames belong to the lab, not to a vehicle bus:
//! docs/architecture.md ("The CAN lab").

use handctl_core::{CanFrame, Instant};

/// Begins a step.
pub const BEGIN_ID: u32 = 0x1FFF_FF00;
/// Ends a step.
pub const END_ID: u32 = 0x1FFF_FF01;
/// The controller's answer: the step is done.
pub const DONE_ID: u32 = 0x1FFF_FF02;
/// The host takes the clock: start afresh.
pub const START_ID: u32 = 0x1FFF_FF03;

const MAGIC: [u8; 2] = [0xC1, 0x0C];

/// The largest instant a clock frame carries: 2^48 - 1 microseconds.
pub const MAX_MICROS: u64 = (1 << 48) - 1;

/// One clock frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClockFrame {
    /// The frames that follow are received at this instant.
    Begin(Instant),
    /// Run the timers at this instant.
    End(Instant),
    /// The controller finished the step at this instant.
    Done(Instant),
    /// The host takes the clock (the instant is 0): start afresh.
    Start(Instant),
}

impl ClockFrame {
    /// The frame on the bus; an instant past [`MAX_MICROS`] is clamped to it.
    pub fn emit(&self) -> CanFrame {
        let (id, at) = match *self {
            ClockFrame::Begin(at) => (BEGIN_ID, at),
            ClockFrame::End(at) => (END_ID, at),
            ClockFrame::Done(at) => (DONE_ID, at),
            ClockFrame::Start(at) => (START_ID, at),
        };
        let micros = at.total_micros().min(MAX_MICROS).to_le_bytes();
        let mut data = [0u8; 8];
        let (magic, instant) = data.split_at_mut(2);
        magic.copy_from_slice(&MAGIC);
        instant.copy_from_slice(micros.get(..6).unwrap_or(&[0; 6]));
        // An extended identifier below 2^29 and 8 bytes always make a frame.
        CanFrame::extended(id, &data).unwrap_or(CanFrame::EMPTY)
    }

    /// The clock frame `frame` is, or `None` for any other frame.
    pub fn parse(frame: &CanFrame) -> Option<Self> {
        if !frame.is_extended() || frame.is_remote() {
            return None;
        }
        let data = frame.data();
        let (magic, instant) = data.split_at_checked(2)?;
        if magic != MAGIC || instant.len() != 6 {
            return None;
        }
        let mut micros = [0u8; 8];
        micros.get_mut(..6)?.copy_from_slice(instant);
        let at = Instant::from_micros(u64::from_le_bytes(micros));
        match frame.raw_id() {
            BEGIN_ID => Some(ClockFrame::Begin(at)),
            END_ID => Some(ClockFrame::End(at)),
            DONE_ID => Some(ClockFrame::Done(at)),
            START_ID => Some(ClockFrame::Start(at)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_frames_round_trip_and_other_frames_are_not_clock_frames() {
        for frame in [
            ClockFrame::Begin(Instant::from_micros(0)),
            ClockFrame::End(Instant::from_micros(20_000)),
            ClockFrame::Done(Instant::from_micros(MAX_MICROS)),
            ClockFrame::Start(Instant::from_micros(0)),
        ] {
            let can = frame.emit();
            assert!(can.is_extended());
            assert_eq!(ClockFrame::parse(&can), Some(frame));
        }
        let begin = ClockFrame::Begin(Instant::from_micros(5)).emit();
        let mut wrong_magic = begin.data().to_vec();
        wrong_magic[1] ^= 1;
        assert_eq!(
            ClockFrame::parse(&CanFrame::extended(BEGIN_ID, &wrong_magic).unwrap()),
            None
        );
        assert_eq!(
            ClockFrame::parse(&CanFrame::extended(BEGIN_ID, &begin.data()[..7]).unwrap()),
            None
        );
        assert_eq!(
            ClockFrame::parse(&CanFrame::standard(0x101, begin.data()).unwrap()),
            None
        );
        assert_eq!(
            ClockFrame::parse(&CanFrame::extended(0x1FFF_FF04, begin.data()).unwrap()),
            None
        );
    }
}
