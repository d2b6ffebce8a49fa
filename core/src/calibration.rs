//! Potentiometer calibration in integer fixed point.
//!
//! A channel maps a 12-bit count `n` to a joint angle in millidegrees:
//!
//! ```text
//! angle = s * round((n - offset) * gain / 2^16)      s = -1 if inverted else +1
//! ```
//!
//! where `gain` is the slope in millidegrees per count in Q16.16 and the
//! rounding is half up (add 2^15, shift right arithmetically). The product is
//! formed in `i64`, so no count and no `i32` gain can overflow, and the
//! result is the same on every machine. Quantisation error: at most 0.5
//! millidegree on top of the one-count resolution of the ADC.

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
    offset_counts: u16,
    gain_q16: i32,
    inverted: bool,
}

impl ChannelCalibration {
    /// 300 degrees of electrical travel over 4096 counts, centred at 2048:
    /// 73.2421875 millidegrees per count, exactly 4 800 000 in Q16.16.
    pub const NOMINAL: ChannelCalibration = ChannelCalibration {
        offset_counts: 2048,
        gain_q16: 4_800_000,
        inverted: false,
    };

    /// A checked calibration.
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
            offset_counts,
            gain_q16,
            inverted,
        })
    }

    /// The count that reads as zero degrees.
    pub const fn offset_counts(&self) -> u16 {
        self.offset_counts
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
        let delta = counts as i64 - self.offset_counts as i64;
        let scaled = (delta * self.gain_q16 as i64 + (1 << 15)) >> 16;
        let signed = if self.inverted { -scaled } else { scaled };
        // |delta| < 2^16 and gain < 2^31, so |scaled| < 2^31: the cast is exact.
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

        #[test]
        fn inversion_mirrors_the_angle(offset in 0u16..=4095, gain in 1i32..=10_000_000, n in 0u16..=4095) {
            let up = ChannelCalibration::new(offset, gain, false).unwrap().angle(n).millidegrees();
            let down = ChannelCalibration::new(offset, gain, true).unwrap().angle(n).millidegrees();
            // Round-half-up is not symmetric: the two differ by at most one unit.
            proptest::prop_assert!((up + down).abs() <= 1);
        }
    }
}
