//! The E2E state machine: whether a message stream is trusted, decided
//! over a window of recent check results, as AUTOSAR's E2E state machine
//! (`E2E_SMCheck`) decides it.
//!
//! Each received frame of the stream (and each period in which none came)
//! gives one [`CheckStatus`]: the CRC and the alive counter's verdict. The
//! last `W` of them are kept; the counts of `Ok` and of `Error` results in
//! that window move the state:
//!
//! ```text
//!            first result other than Error or NoNewData
//!   NoData ----------------------------------------------> Init
//!   Init    -- ok >= min_ok_init    and errors <= max_error_init    --> Valid
//!   Init    -- errors > max_error_init                              --> Invalid
//!   Valid   -- ok <  min_ok_valid   or  errors >  max_error_valid   --> Invalid
//!   Invalid -- ok >= min_ok_invalid and errors <= max_error_invalid --> Valid
//! ```
//!
//! A consumer uses a stream's data only while the state is
//! [`SupervisionState::Valid`]. `Repeated` and `WrongSequence` count as
//! neither ok nor error (the data are dropped, but they are not evidence of
//! corruption); `NoNewData` fills the window with non-ok results, so a
//! silent stream leaves `Valid` once its oks drop below `min_ok_valid`.
//!
//! Cost: one window slot per check and two counts over `W` entries; `W`
//! bytes of state.

use super::CounterStatus;

/// One check of one frame (or of one period without a frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CheckStatus {
    /// CRC good and counter one more than the previous (or two to the
    /// allowed jump: frames lost in between, the data fresh).
    Ok,
    /// CRC good, the same counter again: a duplicate.
    Repeated,
    /// CRC good, the counter jumped further than allowed.
    WrongSequence,
    /// The frame is corrupted: CRC, length, reserved bits or a range.
    Error,
    /// No frame in the period.
    #[default]
    NoNewData,
}

impl CheckStatus {
    /// The check of a frame whose CRC and fields were good, from its
    /// counter's verdict.
    pub const fn of_counter(status: CounterStatus) -> Self {
        match status {
            CounterStatus::Initial | CounterStatus::Ok | CounterStatus::OkSomeLost { .. } => {
                CheckStatus::Ok
            }
            CounterStatus::Repeated => CheckStatus::Repeated,
            CounterStatus::WrongSequence { .. } => CheckStatus::WrongSequence,
        }
    }
}

/// Whether the stream is trusted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SupervisionState {
    /// Nothing received since start or reset.
    NoData,
    /// Receiving, not yet enough good results.
    Init,
    /// Trusted: its data may be used.
    Valid,
    /// Not trusted: too many errors or too few good results in the window.
    Invalid,
}

/// The thresholds of [`Supervision`] (AUTOSAR's `E2E_SMConfigType`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SupervisionConfig {
    /// Oks in the window needed to leave `Init` for `Valid`.
    pub min_ok_init: u8,
    /// Errors in the window beyond which `Init` becomes `Invalid`.
    pub max_error_init: u8,
    /// Oks in the window needed to stay `Valid`.
    pub min_ok_valid: u8,
    /// Errors in the window beyond which `Valid` becomes `Invalid`.
    pub max_error_valid: u8,
    /// Oks in the window needed to return from `Invalid` to `Valid`.
    pub min_ok_invalid: u8,
    /// Errors in the window allowed for the return to `Valid`.
    pub max_error_invalid: u8,
}

impl SupervisionConfig {
    /// The controller's potentiometer stream, four frames a 20 ms sample
    /// over a window of 16 frames (four samples): trusted from its first
    /// good frame; invalid after more than 2 corrupted frames in the window
    /// (or none good in it: `min_ok_valid` is 1, which a stream one frame
    /// old meets, silence being the controller's input timeout's to
    /// detect, three periods); trusted again once the window holds no error
    /// and 12 good frames: four clean samples after the last corrupted
    /// frame.
    pub const POT_STREAM: SupervisionConfig = SupervisionConfig {
        min_ok_init: 1,
        max_error_init: 2,
        min_ok_valid: 1,
        max_error_valid: 2,
        min_ok_invalid: 12,
        max_error_invalid: 0,
    };
}

/// The state machine of one stream over a window of `W` results.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Supervision<const W: usize> {
    config: SupervisionConfig,
    window: [CheckStatus; W],
    next: usize,
    filled: usize,
    state: SupervisionState,
}

impl<const W: usize> Supervision<W> {
    /// In [`SupervisionState::NoData`], the window empty.
    pub const fn new(config: SupervisionConfig) -> Self {
        Supervision {
            config,
            window: [CheckStatus::NoNewData; W],
            next: 0,
            filled: 0,
            state: SupervisionState::NoData,
        }
    }

    /// The state.
    pub const fn state(&self) -> SupervisionState {
        self.state
    }

    /// True in [`SupervisionState::Valid`].
    pub const fn is_valid(&self) -> bool {
        matches!(self.state, SupervisionState::Valid)
    }

    /// Oks and errors in the window.
    pub fn counts(&self) -> (u8, u8) {
        let recent = self.window.get(..self.filled).unwrap_or(&[]);
        let count = |wanted: CheckStatus| {
            let n = recent.iter().filter(|&&s| s == wanted).count();
            u8::try_from(n).unwrap_or(u8::MAX)
        };
        (count(CheckStatus::Ok), count(CheckStatus::Error))
    }

    /// Records one result and moves the state; returns the new state.
    pub fn check(&mut self, status: CheckStatus) -> SupervisionState {
        if self.state == SupervisionState::NoData {
            if matches!(status, CheckStatus::Error | CheckStatus::NoNewData) {
                return self.state;
            }
            self.state = SupervisionState::Init;
        }
        if let Some(slot) = self.window.get_mut(self.next) {
            *slot = status;
        }
        self.next = if self.next + 1 >= W { 0 } else { self.next + 1 };
        self.filled = (self.filled + 1).min(W);
        let (ok, errors) = self.counts();
        let c = self.config;
        self.state = match self.state {
            SupervisionState::NoData | SupervisionState::Init => {
                if errors <= c.max_error_init && ok >= c.min_ok_init {
                    SupervisionState::Valid
                } else if errors > c.max_error_init {
                    SupervisionState::Invalid
                } else {
                    SupervisionState::Init
                }
            }
            SupervisionState::Valid => {
                if errors <= c.max_error_valid && ok >= c.min_ok_valid {
                    SupervisionState::Valid
                } else {
                    SupervisionState::Invalid
                }
            }
            SupervisionState::Invalid => {
                if errors <= c.max_error_invalid && ok >= c.min_ok_invalid {
                    SupervisionState::Valid
                } else {
                    SupervisionState::Invalid
                }
            }
        };
        self.state
    }

    /// Back to [`SupervisionState::NoData`], the window empty.
    pub fn reset(&mut self) {
        *self = Supervision::new(self.config);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 16;

    fn fed(statuses: &[CheckStatus]) -> Supervision<W> {
        let mut s = Supervision::<W>::new(SupervisionConfig::POT_STREAM);
        for &status in statuses {
            s.check(status);
        }
        s
    }

    #[test]
    fn the_first_good_frame_makes_the_stream_valid() {
        let mut s = Supervision::<W>::new(SupervisionConfig::POT_STREAM);
        assert_eq!(s.check(CheckStatus::NoNewData), SupervisionState::NoData);
        assert_eq!(s.check(CheckStatus::Error), SupervisionState::NoData);
        assert_eq!(s.check(CheckStatus::Ok), SupervisionState::Valid);
    }

    #[test]
    fn the_first_frames_count_for_init_until_enough_are_good() {
        // A repetition first: Init, not yet an ok.
        let mut s = Supervision::<W>::new(SupervisionConfig::POT_STREAM);
        assert_eq!(s.check(CheckStatus::Repeated), SupervisionState::Init);
        assert_eq!(s.check(CheckStatus::Error), SupervisionState::Init);
        assert_eq!(s.check(CheckStatus::Error), SupervisionState::Init);
        assert_eq!(s.check(CheckStatus::Error), SupervisionState::Invalid);
    }

    #[test]
    fn three_errors_in_the_window_make_it_invalid_and_twelve_clean_oks_valid() {
        let mut s = fed(&[CheckStatus::Ok; 8]);
        assert!(s.is_valid());
        s.check(CheckStatus::Error);
        s.check(CheckStatus::Error);
        assert!(s.is_valid(), "two errors are tolerated");
        assert_eq!(s.check(CheckStatus::Error), SupervisionState::Invalid);
        // The errors must leave the window (16 results) and 12 oks come.
        let mut oks = 0;
        while !s.is_valid() {
            s.check(CheckStatus::Ok);
            oks += 1;
            assert!(oks <= W, "never valid again");
        }
        // The last error leaves the 16-result window after 16 more results.
        assert_eq!(oks, 16);
        assert_eq!(s.counts(), (16, 0));
    }

    #[test]
    fn a_silent_stream_leaves_valid() {
        let mut s = fed(&[CheckStatus::Ok; 16]);
        let mut silent = 0;
        while s.is_valid() {
            s.check(CheckStatus::NoNewData);
            silent += 1;
        }
        // 16 oks, each silent period pushes one out: none left after 16.
        assert_eq!(silent, 16);
    }

    #[test]
    fn duplicates_and_jumps_are_neither_ok_nor_error() {
        let s = fed(&[
            CheckStatus::Ok,
            CheckStatus::Repeated,
            CheckStatus::WrongSequence,
            CheckStatus::Ok,
        ]);
        assert_eq!(s.counts(), (2, 0));
        assert_eq!(s.state(), SupervisionState::Valid);
        let mut s = s;
        s.reset();
        assert_eq!(s.state(), SupervisionState::NoData);
        assert_eq!(s.counts(), (0, 0));
    }

    /// Exhaustive over every sequence of 10 results (5^10, about ten
    /// million) would be slow; over every sequence of 7 (78 125), the state
    /// after each check equals a reference written from the table of the
    /// module documentation over the explicit window.
    #[test]
    fn every_sequence_of_seven_results_follows_the_table() {
        const ALL: [CheckStatus; 5] = [
            CheckStatus::Ok,
            CheckStatus::Repeated,
            CheckStatus::WrongSequence,
            CheckStatus::Error,
            CheckStatus::NoNewData,
        ];
        let config = SupervisionConfig {
            min_ok_init: 2,
            max_error_init: 1,
            min_ok_valid: 2,
            max_error_valid: 1,
            min_ok_invalid: 3,
            max_error_invalid: 0,
        };
        const SMALL: usize = 4;
        for code in 0..5usize.pow(7) {
            let mut s = Supervision::<SMALL>::new(config);
            let mut history: [CheckStatus; 7] = [CheckStatus::NoNewData; 7];
            let mut len = 0;
            let mut state = SupervisionState::NoData;
            let mut c = code;
            for _ in 0..7 {
                let status = ALL[c % 5];
                c /= 5;
                if state == SupervisionState::NoData
                    && matches!(status, CheckStatus::Error | CheckStatus::NoNewData)
                {
                    assert_eq!(s.check(status), state);
                    continue;
                }
                history[len] = status;
                len += 1;
                let window = &history[len.saturating_sub(SMALL)..len];
                let ok = window.iter().filter(|&&x| x == CheckStatus::Ok).count() as u8;
                let err = window.iter().filter(|&&x| x == CheckStatus::Error).count() as u8;
                state = match state {
                    SupervisionState::NoData | SupervisionState::Init => {
                        if err <= config.max_error_init && ok >= config.min_ok_init {
                            SupervisionState::Valid
                        } else if err > config.max_error_init {
                            SupervisionState::Invalid
                        } else {
                            SupervisionState::Init
                        }
                    }
                    SupervisionState::Valid => {
                        if err <= config.max_error_valid && ok >= config.min_ok_valid {
                            SupervisionState::Valid
                        } else {
                            SupervisionState::Invalid
                        }
                    }
                    SupervisionState::Invalid => {
                        if err <= config.max_error_invalid && ok >= config.min_ok_invalid {
                            SupervisionState::Valid
                        } else {
                            SupervisionState::Invalid
                        }
                    }
                };
                assert_eq!(s.check(status), state, "sequence {code}");
            }
        }
    }
}
