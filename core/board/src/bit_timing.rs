//! CAN bit timing from the peripheral's clock.
//!
//! A bit is `1 + TS1 + TS2` time quanta of `prescaler / clock` each (bxCAN:
//! prescaler 1-1024, TS1 1-16, TS2 1-8; the synchronisation segment is
//! one quantum). The sample point is `(1 + TS1) / (1 + TS1 + TS2)`. CiA 301
//! recommends 87.5 %; [`BitTiming::for_bitrate`] takes, among the exact
//! divisions with 8 to 25 quanta a bit, the sample point closest to it at
//! or after it (the later point tolerates more propagation delay; before it
//! only when nothing at or after it exists), and among equal sample points
//! the most quanta (the finest resynchronisation). The resynchronisation
//! jump width is `min(TS2, 4)`.
//!
//! Worked by hand, 45 MHz (the F446's APB1 at 180 MHz): 500 kbit/s is
//! prescaler 5, 18 quanta, 1 + 15 + 2, sample point 16/18 = 88.9 %.

/// The bit rates a handctl board offers (Lawicel's S4, S5, S6, S8).
pub const BITRATES: [u32; 4] = [125_000, 250_000, 500_000, 1_000_000];

/// CiA 301's recommended sample point, per mille.
pub const TARGET_SAMPLE_POINT_PERMILLE: u32 = 875;

/// The fewest and most time quanta a bit may have.
const QUANTA: core::ops::RangeInclusive<u32> = 8..=25;

/// One bit's timing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BitTiming {
    /// Clock cycles per time quantum, 1 to 1024.
    pub prescaler: u16,
    /// Time segment 1 (propagation and phase 1), 1 to 16 quanta.
    pub segment1: u8,
    /// Time segment 2 (phase 2), 1 to 8 quanta.
    pub segment2: u8,
    /// Resynchronisation jump width, 1 to 4 quanta.
    pub jump_width: u8,
}

/// Why no timing exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingError {
    /// No prescaler divides the clock into 8 to 25 quanta a bit exactly.
    NoExactDivision {
        /// The clock, Hz.
        clock_hz: u32,
        /// The bit rate asked for, bit/s.
        bitrate: u32,
    },
}

impl core::fmt::Display for TimingError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            TimingError::NoExactDivision { clock_hz, bitrate } => write!(
                f,
                "{clock_hz} Hz has no exact division into 8 to 25 time quanta of a {bitrate} bit/s bit"
            ),
        }
    }
}

impl core::error::Error for TimingError {}

impl BitTiming {
    /// The timing of `bitrate` on a peripheral clocked at `clock_hz` (the
    /// rule of the module documentation).
    pub fn for_bitrate(clock_hz: u32, bitrate: u32) -> Result<BitTiming, TimingError> {
        let mut best: Option<(u32, BitTiming)> = None;
        for prescaler in 1..=1024u32 {
            let Some(per_bit) = prescaler.checked_mul(bitrate) else {
                break;
            };
            if per_bit == 0 || !clock_hz.is_multiple_of(per_bit) {
                continue;
            }
            let quanta = clock_hz / per_bit;
            if !QUANTA.contains(&quanta) {
                continue;
            }
            for segment2 in 1..=8u32 {
                let Some(segment1) = quanta.checked_sub(1 + segment2) else {
                    continue;
                };
                if !(1..=16).contains(&segment1) {
                    continue;
                }
                let timing = BitTiming {
                    prescaler: prescaler as u16,
                    segment1: segment1 as u8,
                    segment2: segment2 as u8,
                    jump_width: segment2.min(4) as u8,
                };
                let score = timing.score();
                if best
                    .is_none_or(|(s, b)| score < s || (score == s && timing.quanta() > b.quanta()))
                {
                    best = Some((score, timing));
                }
            }
        }
        best.map(|(_, timing)| timing)
            .ok_or(TimingError::NoExactDivision { clock_hz, bitrate })
    }

    /// Time quanta a bit.
    pub const fn quanta(&self) -> u32 {
        1 + self.segment1 as u32 + self.segment2 as u32
    }

    /// The sample point, per mille of the bit (rounded down).
    pub const fn sample_point_permille(&self) -> u32 {
        1000 * (1 + self.segment1 as u32) / self.quanta()
    }

    /// The bit rate this timing gives at `clock_hz`.
    pub const fn bitrate(&self, clock_hz: u32) -> u32 {
        clock_hz / (self.prescaler as u32 * self.quanta())
    }

    /// How far the sample point is from the target, in units that order a
    /// point at or after 87.5 % before any point before it: the distance
    /// in parts per 100 000 of a bit, plus 10^6 when early.
    fn score(&self) -> u32 {
        let point = 100_000 * (1 + self.segment1 as u32) / self.quanta();
        let target = TARGET_SAMPLE_POINT_PERMILLE * 100;
        if point >= target {
            point - target
        } else {
            1_000_000 + (target - point)
        }
    }

    /// bxCAN's bit timing register (RM0390, 32.9.2 `CAN_BTR`): `BRP` in
    /// bits 0-9, `TS1` in 16-19, `TS2` in 20-22, `SJW` in 24-25, each as its
    /// value minus one; the mode bits (loop-back, silent) clear.
    pub const fn bxcan_btr(&self) -> u32 {
        (self.prescaler as u32 - 1)
            | ((self.segment1 as u32 - 1) << 16)
            | ((self.segment2 as u32 - 1) << 20)
            | ((self.jump_width as u32 - 1) << 24)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The worked example of the module documentation, and the other bit
    /// rates at 45 MHz, each worked by hand the same way.
    #[test]
    fn hand_worked_timings_at_45_mhz() {
        let t = BitTiming::for_bitrate(45_000_000, 500_000).unwrap();
        assert_eq!(
            (t.prescaler, t.segment1, t.segment2, t.jump_width),
            (5, 15, 2, 2)
        );
        assert_eq!(t.sample_point_permille(), 888);
        // 250 k: prescaler 10, 18 quanta, 1 + 15 + 2 (prescaler 9 gives 20
        // quanta, whose best point is 85 %, before the target).
        let t = BitTiming::for_bitrate(45_000_000, 250_000).unwrap();
        assert_eq!((t.prescaler, t.segment1, t.segment2), (10, 15, 2));
        // 125 k: prescaler 45 divides into 8 quanta, and 1 + 6 + 1 samples
        // at 87.5 % exactly (prescaler 20's 18 quanta only reach 88.9 %).
        let t = BitTiming::for_bitrate(45_000_000, 125_000).unwrap();
        assert_eq!((t.prescaler, t.segment1, t.segment2), (45, 6, 1));
        assert_eq!(t.sample_point_permille(), 875);
        // 1 M: 15 quanta (prescaler 3) reach 86.7 % or 93.3 %, 9 quanta
        // (prescaler 5) 88.9 %: prescaler 5, 1 + 7 + 1.
        let t = BitTiming::for_bitrate(45_000_000, 1_000_000).unwrap();
        assert_eq!(
            (t.prescaler, t.segment1, t.segment2, t.jump_width),
            (5, 7, 1, 1)
        );
        assert_eq!(t.sample_point_permille(), 888);
        // The register word of the 500 k timing: BRP 4, TS1 14, TS2 1, SJW 1.
        let t = BitTiming::for_bitrate(45_000_000, 500_000).unwrap();
        assert_eq!(t.bxcan_btr(), 4 | (14 << 16) | (1 << 20) | (1 << 24));
    }

    #[test]
    fn a_clock_without_an_exact_division_is_an_error() {
        assert_eq!(
            BitTiming::for_bitrate(1_000_003, 500_000),
            Err(TimingError::NoExactDivision {
                clock_hz: 1_000_003,
                bitrate: 500_000
            })
        );
        assert!(BitTiming::for_bitrate(45_000_000, 0).is_err());
    }

    proptest::proptest! {
        /// Every timing found is within the peripheral's ranges, gives the
        /// bit rate exactly, and no exact division has a better sample
        /// point (checked against every candidate).
        #[test]
        fn the_timing_is_exact_valid_and_the_best(
            mhz in 8u32..=90,
            index in 0usize..BITRATES.len(),
        ) {
            let clock = mhz * 1_000_000;
            let bitrate = BITRATES[index];
            if let Ok(t) = BitTiming::for_bitrate(clock, bitrate) {
                proptest::prop_assert!((1..=1024).contains(&t.prescaler));
                proptest::prop_assert!((1..=16).contains(&t.segment1));
                proptest::prop_assert!((1..=8).contains(&t.segment2));
                proptest::prop_assert!(QUANTA.contains(&t.quanta()));
                proptest::prop_assert_eq!(u64::from(t.bitrate(clock)) * u64::from(t.prescaler) * u64::from(t.quanta()), u64::from(clock));
                proptest::prop_assert_eq!(t.bitrate(clock), bitrate);
                for prescaler in 1..=1024u32 {
                    let per_bit = prescaler * bitrate;
                    if clock % per_bit != 0 || !QUANTA.contains(&(clock / per_bit)) {
                        continue;
                    }
                    let n = clock / per_bit;
                    for s2 in 1..=8u32 {
                        let Some(s1) = n.checked_sub(1 + s2) else {
                            continue;
                        };
                        if !(1..=16).contains(&s1) {
                            continue;
                        }
                        let other = BitTiming { prescaler: prescaler as u16, segment1: s1 as u8, segment2: s2 as u8, jump_width: s2.min(4) as u8 };
                        proptest::prop_assert!(other.score() >= t.score());
                    }
                }
            }
        }
    }
}
