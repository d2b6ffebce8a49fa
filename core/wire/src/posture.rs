//! Joint angles in fixed point and the posture of the 4-finger, 4-DOF hand.
//!
//! Channel `c` of the exoskeleton measures joint `c % 4` of finger `c / 4`;
//! finger 0 is the thumb, then index, middle and ring. Joints are numbered
//! from the palm outwards in the kinematic order of the LMS hand (fingers:
//! flexion, abduction, flexion, flexion; thumb: abduction first).

use crate::{CHANNELS, FINGERS, JOINT_ANGLE_LIMIT_DECIDEGREES, JOINTS_PER_FINGER};

/// A joint angle in millidegrees (1/1000 degree), the unit of the
/// acquisition path. Integer, so host and target agree bit for bit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct JointAngle(i32);

impl JointAngle {
    /// Zero degrees.
    pub const ZERO: JointAngle = JointAngle(0);

    /// An angle of `millidegrees` / 1000 degrees.
    pub const fn from_millidegrees(millidegrees: i32) -> Self {
        JointAngle(millidegrees)
    }

    /// An angle of `decidegrees` / 10 degrees.
    pub const fn from_decidegrees(decidegrees: i16) -> Self {
        JointAngle(decidegrees as i32 * 100)
    }

    /// The angle in millidegrees.
    pub const fn millidegrees(self) -> i32 {
        self.0
    }

    /// The angle in 0.1 degree, rounded half away from zero and saturated to
    /// the wire's +-180.0 degrees. Error at most 0.05 degree inside the range.
    pub const fn to_wire_decidegrees(self) -> i16 {
        let limit = JOINT_ANGLE_LIMIT_DECIDEGREES as i32;
        let magnitude = (self.0.unsigned_abs() as i64 + 50) / 100;
        let rounded = if self.0 < 0 { -magnitude } else { magnitude };
        if rounded > limit as i64 {
            limit as i16
        } else if rounded < -(limit as i64) {
            -limit as i16
        } else {
            rounded as i16
        }
    }

    /// The angle in degrees as f64 (exact for every representable value).
    pub fn degrees(self) -> f64 {
        f64::from(self.0) / 1000.0
    }
}

/// The 16 joint angles of the hand, `[finger][joint]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Posture {
    /// Angles by finger, then joint.
    pub angles: [[JointAngle; JOINTS_PER_FINGER]; FINGERS],
}

impl Posture {
    /// Builds a posture from the angles in channel order.
    pub fn from_channels(channels: [JointAngle; CHANNELS]) -> Self {
        let mut angles = [[JointAngle::ZERO; JOINTS_PER_FINGER]; FINGERS];
        for (slot, angle) in angles.iter_mut().flatten().zip(channels) {
            *slot = angle;
        }
        Posture { angles }
    }

    /// The angles in channel order.
    pub fn channels(&self) -> [JointAngle; CHANNELS] {
        let mut out = [JointAngle::ZERO; CHANNELS];
        for (slot, angle) in out.iter_mut().zip(self.angles.iter().flatten()) {
            *slot = *angle;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_rounding_is_half_away_from_zero_and_saturates() {
        let w = |m| JointAngle::from_millidegrees(m).to_wire_decidegrees();
        assert_eq!(w(0), 0);
        assert_eq!(w(49), 0);
        assert_eq!(w(50), 1);
        assert_eq!(w(-50), -1);
        assert_eq!(w(-149), -1);
        assert_eq!(w(179_999), 1800);
        assert_eq!(w(500_000), 1800);
        assert_eq!(w(i32::MIN), -1800);
    }

    proptest::proptest! {
        #[test]
        fn wire_rounding_error_is_at_most_half_a_decidegree(m in -180_000i32..=180_000) {
            let back = JointAngle::from_decidegrees(JointAngle::from_millidegrees(m).to_wire_decidegrees());
            proptest::prop_assert!((back.millidegrees() - m).abs() <= 50);
        }

        #[test]
        fn channel_order_round_trips(values in proptest::array::uniform16(-180_000i32..180_000)) {
            let channels = values.map(JointAngle::from_millidegrees);
            let posture = Posture::from_channels(channels);
            proptest::prop_assert_eq!(posture.channels(), channels);
            proptest::prop_assert_eq!(posture.angles[2][3], channels[11]);
        }
    }
}
