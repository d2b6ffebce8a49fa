//! Virtual time on a CAN bus: the SLCAN virtual-time extension's steps
//! ([`handctl_core::slcan::virtual_time`]) carried in CAN frames, for a
//! controller that the simulator reaches through a CAN interface rather
//! than an SLCAN link (`handctl serve --socketcan IFACE --clock virtual`,
//! driven by `handctl sim --target socketcan:IFACE --clock virtual`).
//!
//! A run starts with a start frame carrying the run's token (48 random
//! bits), answered by a started frame with the same token: the host takes
//! the clock, and the controller starts afresh at 0 us, as the firmware's
//! application does when the host takes its clock over SLCAN. A step is
//! then three frames on the bus, in order from the one sender:
//!
//! ```text
//! 1FFFFF00#C1<n><s><instant>   begin step <n> (sending <s>) at <instant>
//! ...                          the frames the controller receives at that instant
//! 1FFFFF01#C1<n><s><instant>   end it: run the timers at that instant
//! ```
//!
//! and the controller answers, once every frame of the step has been
//! handled, its timers have run and every frame they produced is on the
//! bus, `1FFFFF02#C1<n><s><instant>`. `<instant>` is the step's time in
//! microseconds, 40 bits little-endian (12.7 days); `<n>` is the step's
//! number in the run, one byte counting up and wrapping, which tells a
//! step sent again from the next step at the same instant (the simulator
//! steps twice at a sample's instant: before its frames and after); `<s>`
//! counts the sendings of that step, so that the frames of one sending
//! whose end was lost and of the next whose begin was lost are never taken
//! for one step. A start is `1FFFFF03#C10000<token>`, its answer
//! `1FFFFF04#C10000<token>`, the token 40 bits. CAN keeps the order of
//! one sender's frames to every receiver, so the controller sees exactly
//! what the in-process controller sees at each instant, and the run is a
//! function of the input alone, as the emulated firmware's is over SLCAN.
//!
//! **Lost clock frames.** CAN acknowledges every frame on the wire, but a
//! socket's receive queue can overflow on a busy host, and a lost begin,
//! end or answer would stall the run. So the host sends a start, and a step,
//! again until it is answered ([`crate::target::bus`]), and both are
//! idempotent at the controller ([`super::can_device`]): a start whose
//! token it has seen resets nothing, a step's frames are held until its end
//! and handled once, and a step it has finished is answered again without
//! being run again. A lost *data* frame is not recovered: the run then
//! differs from the in-process one, and the simulator's digests say so.
//!
//! The identifiers are the block `1FFFFF00`..`1FFFFF07` (five used), the
//! highest extended identifiers but 248, and each frame has 8 bytes, the
//! first `C1`: a random frame (`cangen`) is taken for a clock frame with
//! odds of about 1 in 10^11. No handctl message is extended, so a
//! controller on the wall clock ignores them as foreign traffic. These
//! frames belong to the lab, not to a vehicle bus: docs/architecture.md
//! ("The CAN lab").

use handctl_core::{CanFrame, Instant};

/// Begins a step.
pub const BEGIN_ID: u32 = 0x1FFF_FF00;
/// Ends a step.
pub const END_ID: u32 = 0x1FFF_FF01;
/// The controller's answer: the step is done.
pub const DONE_ID: u32 = 0x1FFF_FF02;
/// The host takes the clock: start afresh.
pub const START_ID: u32 = 0x1FFF_FF03;
/// The controller's answer to a start.
pub const STARTED_ID: u32 = 0x1FFF_FF04;

/// The block of identifiers reserved for clock frames, as an acceptance
/// filter: an extended identifier `id` is a clock frame's candidate when
/// `id & CLOCK_ID_MASK == BEGIN_ID`.
pub const CLOCK_ID_MASK: u32 = 0x1FFF_FFF8;

const MAGIC: u8 = 0xC1;

/// The largest instant (or token) a clock frame carries: 2^40 - 1
/// (microseconds: 12.7 days).
pub const MAX_MICROS: u64 = (1 << 40) - 1;

/// Which run a start begins: 40 bits, chosen afresh by each run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RunToken(u64);

impl RunToken {
    /// The token `bits` (the low 40 bits are kept).
    pub const fn new(bits: u64) -> Self {
        RunToken(bits & MAX_MICROS)
    }

    /// A token unlikely to repeat: from the wall clock's nanoseconds, the
    /// process and a count of the tokens it made, mixed: two runs share a
    /// token with odds of 2^-40.
    pub fn fresh() -> Self {
        static MADE: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let made = MADE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        let mut x = nanos
            ^ (u64::from(std::process::id()) << 32)
            ^ made.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        // splitmix64's finaliser.
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        RunToken::new(x ^ (x >> 31))
    }

    /// The token's 40 bits.
    pub const fn bits(self) -> u64 {
        self.0
    }
}

/// Which step of a run, in which sending: its number (wrapping at 256),
/// the sending's and its instant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Step {
    /// The step's place in its run, modulo 256.
    pub number: u8,
    /// Which sending of the step this is, modulo 256 (0 the first).
    pub sending: u8,
    /// The step's time.
    pub at: Instant,
}

impl Step {
    /// True when `other` is this step, in whichever sending.
    pub fn same_step(&self, other: &Step) -> bool {
        self.number == other.number && self.at == other.at
    }
}

/// One clock frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClockFrame {
    /// The frames that follow are received at the step's instant.
    Begin(Step),
    /// Run the timers at the step's instant.
    End(Step),
    /// The controller finished the step.
    Done(Step),
    /// The host takes the clock for the run with this token: start afresh
    /// (once per token).
    Start(RunToken),
    /// The controller's answer to the start with this token.
    Started(RunToken),
}

impl ClockFrame {
    /// The frame on the bus; an instant past [`MAX_MICROS`] is clamped to it.
    pub fn emit(&self) -> CanFrame {
        let (id, number, sending, value) = match *self {
            ClockFrame::Begin(step) => {
                (BEGIN_ID, step.number, step.sending, step.at.total_micros())
            }
            ClockFrame::End(step) => (END_ID, step.number, step.sending, step.at.total_micros()),
            ClockFrame::Done(step) => (DONE_ID, step.number, step.sending, step.at.total_micros()),
            ClockFrame::Start(token) => (START_ID, 0, 0, token.bits()),
            ClockFrame::Started(token) => (STARTED_ID, 0, 0, token.bits()),
        };
        let value = value.min(MAX_MICROS).to_le_bytes();
        let mut data = [0u8; 8];
        let (head, payload) = data.split_at_mut(3);
        head.copy_from_slice(&[MAGIC, number, sending]);
        payload.copy_from_slice(value.get(..5).unwrap_or(&[0; 5]));
        // An extended identifier below 2^29 and 8 bytes always make a frame.
        CanFrame::extended(id, &data).unwrap_or(CanFrame::EMPTY)
    }

    /// The clock frame `frame` is, or `None` for any other frame.
    pub fn parse(frame: &CanFrame) -> Option<Self> {
        if !frame.is_extended() || frame.is_remote() {
            return None;
        }
        let data = frame.data();
        let (&[magic, number, sending], payload) = data.split_first_chunk::<3>()?;
        if magic != MAGIC || payload.len() != 5 {
            return None;
        }
        let mut bytes = [0u8; 8];
        bytes.get_mut(..5)?.copy_from_slice(payload);
        let value = u64::from_le_bytes(bytes);
        let step = Step {
            number,
            sending,
            at: Instant::from_micros(value),
        };
        match (frame.raw_id(), number, sending) {
            (BEGIN_ID, _, _) => Some(ClockFrame::Begin(step)),
            (END_ID, _, _) => Some(ClockFrame::End(step)),
            (DONE_ID, _, _) => Some(ClockFrame::Done(step)),
            (START_ID, 0, 0) => Some(ClockFrame::Start(RunToken::new(value))),
            (STARTED_ID, 0, 0) => Some(ClockFrame::Started(RunToken::new(value))),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(number: u8, micros: u64) -> Step {
        Step {
            number,
            sending: number / 2,
            at: Instant::from_micros(micros),
        }
    }

    #[test]
    fn clock_frames_round_trip_and_other_frames_are_not_clock_frames() {
        for frame in [
            ClockFrame::Begin(step(0, 0)),
            ClockFrame::End(step(255, 20_000)),
            ClockFrame::Done(step(7, MAX_MICROS)),
            ClockFrame::Start(RunToken::new(0xABCD_EF01_2345)),
            ClockFrame::Started(RunToken::new(MAX_MICROS)),
        ] {
            let can = frame.emit();
            assert!(can.is_extended());
            assert_eq!(ClockFrame::parse(&can), Some(frame));
        }
        let begin = ClockFrame::Begin(step(3, 5)).emit();
        assert_eq!(begin.data(), [0xC1, 3, 1, 5, 0, 0, 0, 0]);
        let mut wrong_magic = begin.data().to_vec();
        wrong_magic[0] ^= 1;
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
            ClockFrame::parse(&CanFrame::extended(0x1FFF_FF05, begin.data()).unwrap()),
            None
        );
        // A start has no step number.
        assert_eq!(
            ClockFrame::parse(&CanFrame::extended(START_ID, begin.data()).unwrap()),
            None
        );
        for id in [BEGIN_ID, END_ID, DONE_ID, START_ID, STARTED_ID] {
            assert_eq!(id & CLOCK_ID_MASK, BEGIN_ID);
        }
        assert_ne!(RunToken::fresh(), RunToken::fresh());
    }
}
