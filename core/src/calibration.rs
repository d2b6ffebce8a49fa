//! Potentiometer calibration in integer fixed point.
//!
//! A channel maps a 12-bit count `n` to a joint angle in millidegrees:
//!
//! ```text
//! angle = s * round((16 n - offset16) * gain / 2^20)      s = -1 if inverted else +1
//! ```
//!
//! where `offset16` is the count that reads zero in sixteenths of a count
//! (the two-pose calibration's mean, which averaging knows better than to a
//! whole count), `gain` the slope in millidegrees per count in Q16.16, and
//! the rounding half up (add 2^19, shift right arithmetically). The product
//! is formed in `i64`, so no count and no `i32` gain can overflow, and the
//! result is the same on every machine. Quantisation error: at most 0.5
//! millidegree on top of the one-count resolution of the ADC; the offset's
//! sixteenth of a count is at most 1/32 count (2.3 millidegrees at the
//! nominal gain) from the calibrator's mean.

use crate::posture::{JointAngle, Posture};
use crate::wire::{CHANNELS, COUNTS_MAX};

/// Why a calibration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationError {
    /// The offset is not a 12-bit count.
    OffsetOutOfRange {
        /// The offending offset.
        offset: u16,
    },
    /// The gain is zero or negative (use `inverted` for the direction).
    GainNotPositive {
        /// The offending gain, Q16.16 millidegrees per count.
        gain_q16: i32,
    },
}

impl core::fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CalibrationError::OffsetOutOfRange { offset } => {
                write!(f, "offset {offset} is not a 12-bit count (0..=4095)")
            }
            CalibrationError::GainNotPositive { gain_q16 } => {
                write!(
                    f,
                    "gain {gain_q16} (Q16.16 millidegrees per count) must be positive"
                )
            }
        }
    }
}

impl core::error::Error for CalibrationError {}

/// Gain, offset and sign of one potentiometer channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChannelCalibration {
    offset_sixteenths: u16,
    gain_q16: i32,
    inverted: bool,
}

impl ChannelCalibration {
    /// 300 degrees of electrical travel over 4096 counts, centred at 2048:
    /// 73.2421875 millidegrees per count, exactly 4 800 000 in Q16.16.
    pub const NOMINAL: ChannelCalibration = ChannelCalibration {
        offset_sixteenths: 2048 * 16,
        gain_q16: 4_800_000,
        inverted: false,
    };

    /// A checked calibration whose offset is a whole count.
    pub const fn new(
        offset_counts: u16,
        gain_q16: i32,
        inverted: bool,
    ) -> Result<Self, CalibrationError> {
        if offset_counts > COUNTS_MAX {
            return Err(CalibrationError::OffsetOutOfRange {
                offset: offset_counts,
            });
        }
        if gain_q16 <= 0 {
            return Err(CalibrationError::GainNotPositive { gain_q16 });
        }
        Ok(ChannelCalibration {
            offset_sixteenths: offset_counts * 16,
            gain_q16,
            inverted,
        })
    }

    /// A checked calibration whose offset is in sixteenths of a count
    /// (every `u16` is one: 0 to 4095 15/16 counts).
    pub const fn with_fine_offset(
        offset_sixteenths: u16,
        gain_q16: i32,
        inverted: bool,
    ) -> Result<Self, CalibrationError> {
        if gain_q16 <= 0 {
            return Err(CalibrationError::GainNotPositive { gain_q16 });
        }
        Ok(ChannelCalibration {
            offset_sixteenths,
            gain_q16,
            inverted,
        })
    }

    /// The count that reads as zero degrees, in sixteenths of a count.
    pub const fn offset_sixteenths(&self) -> u16 {
        self.offset_sixteenths
    }

    /// The whole count nearest to the one that reads as zero degrees
    /// (at most 4095).
    pub const fn offset_counts(&self) -> u16 {
        let rounded = (self.offset_sixteenths as u32 + 8) / 16;
        if rounded > COUNTS_MAX as u32 {
            COUNTS_MAX
        } else {
            rounded as u16
        }
    }

    /// Millidegrees per count, Q16.16.
    pub const fn gain_q16(&self) -> i32 {
        self.gain_q16
    }

    /// True when the angle decreases as the count increases.
    pub const fn inverted(&self) -> bool {
        self.inverted
    }

    /// The calibrated angle of `counts` (any `u16`; 12-bit counts expected).
    pub const fn angle(&self, counts: u16) -> JointAngle {
        let delta = counts as i64 * 16 - self.offset_sixteenths as i64;
        let scaled = (delta * self.gain_q16 as i64 + (1 << 19)) >> 20;
        let signed = if self.inverted { -scaled } else { scaled };
        // |delta| < 2^20 and gain < 2^31, so |scaled| < 2^31: the cast is exact.
        JointAngle::from_millidegrees(signed as i32)
    }
}

/// The calibration of all 16 channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Calibration {
    /// Per channel, in channel order.
    pub channels: [ChannelCalibration; CHANNELS],
}

impl Default for Calibration {
    fn default() -> Self {
        Self::NOMINAL
    }
}

impl Calibration {
    /// Every channel [`ChannelCalibration::NOMINAL`].
    pub const NOMINAL: Calibration = Calibration {
        channels: [ChannelCalibration::NOMINAL; CHANNELS],
    };

    /// The posture that `counts` (channel order) measure.
    pub fn posture(&self, counts: &[u16; CHANNELS]) -> Posture {
        let mut angles = [JointAngle::ZERO; CHANNELS];
        for ((angle, calibration), &n) in angles.iter_mut().zip(&self.channels).zip(counts) {
            *angle = calibration.angle(n);
        }
        Posture::from_channels(angles)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nominal_calibration_spans_plus_minus_150_degrees() {
        let c = ChannelCalibration::NOMINAL;
        assert_eq!(c.angle(2048), JointAngle::ZERO);
        assert_eq!(c.angle(0).millidegrees(), -150_000);
        assert_eq!(c.angle(4096).millidegrees(), 150_000);
        assert_eq!(c.angle(2049).millidegrees(), 73); // 73.24 rounds down
    }

    #[test]
    fn bad_calibrations_are_refused() {
        assert_eq!(
            ChannelCalibration::new(4096, 1, false),
            Err(CalibrationError::OffsetOutOfRange { offset: 4096 })
        );
        assert_eq!(
            ChannelCalibration::new(0, 0, false),
            Err(CalibrationError::GainNotPositive { gain_q16: 0 })
        );
    }

    proptest::proptest! {
        /// Against an f64 reference: within 0.5 millidegree, for any input.
        #[test]
        fn fixed_point_matches_real_arithmetic(offset in 0u16..=4095, gain in 1i32..=i32::MAX, inverted: bool, n: u16) {
            let c = ChannelCalibration::new(offset, gain, inverted).unwrap();
            let exact = (f64::from(n) - f64::from(offset)) * f64::from(gain) / 65536.0;
            let exact = if inverted { -exact } else { exact };
            let got = f64::from(c.angle(n).millidegrees());
            proptest::prop_assert!((got - exact).abs() <= 0.5 + 1e-9, "{got} vs {exact}");
        }

        /// A fine offset against an f64 reference: within 0.5 millidegree,
        /// for any input; a whole one is the same calibration as `new`'s.
        #[test]
        fn a_fine_offset_matches_real_arithmetic(offset16: u16, gain in 1i32..=i32::MAX, inverted: bool, n: u16) {
            let c = ChannelCalibration::with_fine_offset(offset16, gain, inverted).unwrap();
            let exact = (f64::from(n) - f64::from(offset16) / 16.0) * f64::from(gain) / 65536.0;
            let exact = if inverted { -exact } else { exact };
            let got = f64::from(c.angle(n).millidegrees());
            proptest::prop_assert!((got - exact).abs() <= 0.5 + 1e-9, "{got} vs {exact}");
            let whole = offset16 / 16;
            proptest::prop_assert_eq!(
                ChannelCalibration::with_fine_offset(whole * 16, gain, inverted),
                ChannelCalibration::new(whole, gain, inverted)
            );
            proptest::prop_assert!(c.offset_counts() <= COUNTS_MAX);
            proptest::prop_assert!((f64::from(c.offset_counts()) - f64::from(offset16) / 16.0).abs() <= 0.5 || c.offset_counts() == COUNTS_MAX);
        }

        #[test]
        fn inversion_mirrors_the_angle(offset in 0u16..=4095, gain in 1i32..=10_000_000, n in 0u16..=4095) {
            let up = ChannelCalibration::new(offset, gain, false).unwrap().angle(n).millidegrees();
            let down = ChannelCalibration::new(offset, gain, true).unwrap().angle(n).millidegrees();
            // Round-half-up is not symmetric: the two differ by at most one unit.
            proptest::prop_assert!((up + down).abs() <= 1);
        }
    }
}
