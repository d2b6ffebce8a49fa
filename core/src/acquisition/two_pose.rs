//! Two-pose calibration: the operator puts the exoskeleton on a jig in the
//! zero pose (every joint at 0 degrees), then in a known second pose; the
//! host commands a capture of each. Every channel gets
//!
//! ```text
//! offset = mean counts in the zero pose            (in 1/16 count)
//! gain   = angle_B / (mean_B - mean_A)             (millidegrees per count, Q16.16)
//! sign   = inverted when the counts fall as the joint flexes
//! ```
//!
//! Means are kept in 1/256 count, so averaging N samples really gains the
//! precision the noise allows. A channel whose counts move by fewer than
//! [`MIN_TRAVEL_COUNTS`] between the poses cannot be calibrated: its wiring
//! or its jig position is wrong.

use crate::calibration::{Calibration, ChannelCalibration};
use crate::posture::JointAngle;
use crate::wire::CHANNELS;

/// Fewest counts a channel must travel between the two poses.
pub const MIN_TRAVEL_COUNTS: i64 = 16;

/// Samples to average in each pose: 250, five seconds at 50 Hz (the
/// `CalibrationCommand`'s count is a byte, at most 255).
///
/// **Why so many.** The gain is measured over the jig's angle and used
/// over the joint's whole travel, so each mean's error reaches a joint at
/// `u` times the jig's angle `sqrt((1 - u)^2 + u^2)` times over: with noise
/// `sigma` counts rms and `N` samples a pose that joint is off by about
/// that times `sigma / sqrt(N)` counts for the whole session, a static
/// error no estimator over the readings removes. At one count of noise, a
/// jig at 30 degrees and joints at 90 (`u` = 3, 3.6 times), 50 samples (one
/// second) leave 0.5 count rms, and that, amplified by the grasp tracker's
/// rolling constraints, was most of its orientation error on the worst
/// noise seeds; 250 leave 0.23 count rms, and the [`Jig::GRASP`] pose
/// (`u` 0.7-1.5) 0.05-0.10 (docs/acquisition.md, "How long to hold each
/// pose, and where").
pub const RECOMMENDED_SAMPLES: u8 = 250;

/// The jig: the second pose's angle of every channel (the first is zero).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Jig {
    /// Angle of each channel in the second pose.
    pub pose_b: [JointAngle; CHANNELS],
}

impl Jig {
    /// Every channel at `angle` in the second pose.
    pub const fn uniform(angle: JointAngle) -> Jig {
        Jig {
            pose_b: [angle; CHANNELS],
        }
    }

    /// A grasping pose, the recommended jig: every flexion at 60 degrees,
    /// each finger's abduction (channels 5, 9, 13) at 20, the thumb's
    /// abduction (channel 0) at -60, its opposition. Each joint's second
    /// pose is then inside the angles it takes in a grasp, where the gain
    /// is used: the two poses' errors reach it about once, where a jig at
    /// 30 degrees extrapolates them two to four times over (the index MCP
    /// at 90 degrees, the thumb's abduction at -70).
    pub const GRASP: Jig = {
        const FLEXION: JointAngle = JointAngle::from_millidegrees(60_000);
        const SPREAD: JointAngle = JointAngle::from_millidegrees(20_000);
        let mut pose_b = [FLEXION; CHANNELS];
        pose_b[0] = JointAngle::from_millidegrees(-60_000);
        pose_b[5] = SPREAD;
        pose_b[9] = SPREAD;
        pose_b[13] = SPREAD;
        Jig { pose_b }
    };

    /// The controller's jig until a host sets another (settings `0x50 +
    /// c`): [`Jig::GRASP`].
    pub const DEFAULT: Jig = Jig::GRASP;
}

/// Why a calibration was not computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationFailure {
    /// The second pose was captured before the zero pose.
    NoZeroPose,
    /// A channel barely moved between the poses (or the jig angle is zero).
    NoTravel {
        /// The channel.
        channel: u8,
    },
    /// The computed gain is not representable.
    InvalidGain {
        /// The channel.
        channel: u8,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Idle,
    Zero,
    Jig,
}

/// Accumulates the captures and computes the calibration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TwoPoseCalibrator {
    phase: Phase,
    wanted: u16,
    count: u16,
    sums: [u32; CHANNELS],
    zero: Option<[i64; CHANNELS]>,
    jig_pose: Option<[i64; CHANNELS]>,
    /// A zero pose was captured and the jig's capture after it has not
    /// ended yet: the operator is between the two poses.
    awaiting_jig: bool,
    /// Samples fed between the poses, no capture under way.
    waited: u16,
}

impl Default for TwoPoseCalibrator {
    fn default() -> Self {
        Self::new()
    }
}

/// What a completed capture produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CaptureDone {
    /// The zero pose is captured.
    Zero,
    /// The second pose is captured: here is the result.
    Calibrated(Result<Calibration, CalibrationFailure>),
    /// No jig capture came within [`TwoPoseCalibrator::ABANDONED_AFTER`]
    /// samples of the zero pose: the calibration is no longer in progress
    /// (the range test is back on); the zero pose is kept.
    Abandoned,
}

impl TwoPoseCalibrator {
    /// Samples between the poses, no capture under way, after which a
    /// calibration is abandoned: a minute at 50 Hz. Moving the hand from
    /// its zero pose onto the jig takes seconds; a host that never sends
    /// the jig's capture does not leave the out-of-range test off.
    pub const ABANDONED_AFTER: u16 = 3000;

    /// No capture in progress.
    pub const fn new() -> Self {
        TwoPoseCalibrator {
            phase: Phase::Idle,
            wanted: 0,
            count: 0,
            sums: [0; CHANNELS],
            zero: None,
            jig_pose: None,
            awaiting_jig: false,
            waited: 0,
        }
    }

    /// True while a capture collects samples.
    pub fn capturing(&self) -> bool {
        self.phase != Phase::Idle
    }

    /// True from a zero pose's capture until the jig's capture after it
    /// ends (computed or failed), [`TwoPoseCalibrator::ABANDONED_AFTER`]
    /// samples without one, or [`TwoPoseCalibrator::cancel`] (the
    /// controller cancels on restoring the nominal calibration, a mode
    /// change and a grasp command): the
    /// joints are on their way to, or held in, poses that the calibration
    /// in use does not read (an inverted channel reads its jig angle
    /// negated), so its angles are no test of the sensors.
    pub fn in_progress(&self) -> bool {
        self.capturing() || self.awaiting_jig
    }

    /// Ends a calibration in progress, and a capture under way, without a
    /// result; the zero pose already captured is kept.
    pub fn cancel(&mut self) {
        self.phase = Phase::Idle;
        self.awaiting_jig = false;
    }

    /// Starts averaging `samples` samples (at least 1) of the zero pose.
    pub fn capture_zero(&mut self, samples: u8) {
        self.start(Phase::Zero, samples);
        self.zero = None;
        self.awaiting_jig = true;
        self.waited = 0;
    }

    /// Starts averaging `samples` samples of the jig's second pose.
    pub fn capture_jig(&mut self, samples: u8) {
        self.start(Phase::Jig, samples);
    }

    fn start(&mut self, phase: Phase, samples: u8) {
        self.phase = phase;
        self.wanted = u16::from(samples.max(1));
        self.count = 0;
        self.sums = [0; CHANNELS];
    }

    /// Feeds one sample; says when a capture completes, or when the
    /// calibration is abandoned between its poses.
    pub fn feed(&mut self, counts: &[u16; CHANNELS], jig: &Jig) -> Option<CaptureDone> {
        if self.phase == Phase::Idle {
            if !self.awaiting_jig {
                return None;
            }
            self.waited = self.waited.saturating_add(1);
            if self.waited < Self::ABANDONED_AFTER {
                return None;
            }
            self.awaiting_jig = false;
            return Some(CaptureDone::Abandoned);
        }
        for (sum, &c) in self.sums.iter_mut().zip(counts) {
            *sum += u32::from(c);
        }
        self.count += 1;
        if self.count < self.wanted {
            return None;
        }
        let n = i64::from(self.count);
        // `count >= 1` here; `checked_div` keeps the division panic-free.
        let means = self
            .sums
            .map(|s| (i64::from(s) * 256 + n / 2).checked_div(n).unwrap_or(0));
        let phase = core::mem::replace(&mut self.phase, Phase::Idle);
        match phase {
            Phase::Zero => {
                self.zero = Some(means);
                Some(CaptureDone::Zero)
            }
            Phase::Jig => {
                self.jig_pose = Some(means);
                self.awaiting_jig = false;
                Some(CaptureDone::Calibrated(self.compute(jig)))
            }
            Phase::Idle => None,
        }
    }

    /// The calibration from the two captures.
    pub fn compute(&self, jig: &Jig) -> Result<Calibration, CalibrationFailure> {
        let zero = self.zero.ok_or(CalibrationFailure::NoZeroPose)?;
        let pose = self.jig_pose.ok_or(CalibrationFailure::NoZeroPose)?;
        let mut calibration = Calibration::NOMINAL;
        for (channel, (((slot, a), b), angle)) in (0u8..).zip(
            calibration
                .channels
                .iter_mut()
                .zip(zero)
                .zip(pose)
                .zip(jig.pose_b),
        ) {
            let travel_256 = b - a;
            let angle = i64::from(angle.millidegrees());
            if travel_256.abs() < MIN_TRAVEL_COUNTS * 256 || angle == 0 {
                return Err(CalibrationFailure::NoTravel { channel });
            }
            // gain_q16 = angle / (travel_256 / 256) * 2^16, rounded.
            let numerator = angle * 65_536 * 256;
            let gain = (numerator + travel_256.signum() * travel_256.abs() / 2)
                .checked_div(travel_256)
                .ok_or(CalibrationFailure::InvalidGain { channel })?;
            let inverted = gain < 0;
            let gain = i32::try_from(gain.abs())
                .map_err(|_| CalibrationFailure::InvalidGain { channel })?;
            // The mean is in 1/256 count, the offset in 1/16.
            let offset = u16::try_from((a + 8) / 16)
                .map_err(|_| CalibrationFailure::InvalidGain { channel })?;
            *slot = ChannelCalibration::with_fine_offset(offset, gain, inverted)
                .map_err(|_| CalibrationFailure::InvalidGain { channel })?;
        }
        Ok(calibration)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_exact_poses_recover_the_sensor() {
        // Channel c: offset 1500 + 10 c, 80 mdeg/count, odd channels inverted.
        let truth = |c: usize, angle_mdeg: f64| {
            let sign = if c % 2 == 1 { -1.0 } else { 1.0 };
            (1500.0 + 10.0 * c as f64 + sign * angle_mdeg / 80.0).round() as u16
        };
        // The default jig: the thumb's abduction at a negative angle.
        let jig = Jig::DEFAULT;
        let jig_angle = |c: usize| jig.pose_b[c].millidegrees();
        let mut calibrator = TwoPoseCalibrator::new();
        calibrator.capture_zero(4);
        let zero: [u16; CHANNELS] = core::array::from_fn(|c| truth(c, 0.0));
        let pose: [u16; CHANNELS] = core::array::from_fn(|c| truth(c, f64::from(jig_angle(c))));
        for _ in 0..3 {
            assert_eq!(calibrator.feed(&zero, &jig), None);
        }
        assert_eq!(calibrator.feed(&zero, &jig), Some(CaptureDone::Zero));
        calibrator.capture_jig(1);
        let Some(CaptureDone::Calibrated(Ok(calibration))) = calibrator.feed(&pose, &jig) else {
            panic!("no calibration");
        };
        for c in 0..CHANNELS {
            let channel = calibration.channels[c];
            assert_eq!(channel.inverted(), c % 2 == 1);
            assert_eq!(channel.angle(zero[c]).millidegrees(), 0);
            assert!(
                (channel.angle(pose[c]).millidegrees() - jig_angle(c)).abs() <= 1,
                "{c}"
            );
            // Halfway to the jig reads half its angle, within the count's
            // rounding (80 millidegrees a count).
            let half = truth(c, f64::from(jig_angle(c)) / 2.0);
            assert!(
                (channel.angle(half).millidegrees() - jig_angle(c) / 2).abs() <= 41,
                "{c}"
            );
        }
    }

    #[test]
    fn the_offset_keeps_the_mean_to_a_sixteenth_of_a_count() {
        // Zero pose: counts 1500 and 1501 in turn (and once 1502 in four
        // for channel 1), a mean of 1500.5 (1500.75); the jig pose 400
        // counts on, every channel's jig angle 30 degrees.
        let jig = Jig::uniform(JointAngle::from_millidegrees(30_000));
        let mut calibrator = TwoPoseCalibrator::new();
        calibrator.capture_zero(4);
        for k in 0..4u16 {
            let mut counts = [1500 + k % 2; CHANNELS];
            counts[1] = [1500, 1501, 1500, 1502][usize::from(k)];
            calibrator.feed(&counts, &jig);
        }
        calibrator.capture_jig(1);
        let Some(CaptureDone::Calibrated(Ok(calibration))) =
            calibrator.feed(&[1900; CHANNELS], &jig)
        else {
            panic!("no calibration");
        };
        assert_eq!(calibration.channels[0].offset_sixteenths(), 1500 * 16 + 8);
        assert_eq!(calibration.channels[1].offset_sixteenths(), 1500 * 16 + 12);
        // Half a count below and above the mean read the same angle, of
        // opposite signs.
        let channel = calibration.channels[0];
        let gain = f64::from(channel.gain_q16()) / 65536.0;
        assert!((gain - 30_000.0 / 399.5).abs() < 1e-3, "{gain}");
        assert_eq!(
            channel.angle(1500).millidegrees(),
            -channel.angle(1501).millidegrees()
        );
    }

    #[test]
    fn a_calibration_is_in_progress_from_the_zero_pose_to_the_jigs_result() {
        let jig = Jig::uniform(JointAngle::from_millidegrees(30_000));
        let mut calibrator = TwoPoseCalibrator::new();
        assert!(!calibrator.in_progress());
        calibrator.capture_zero(2);
        assert!(calibrator.in_progress());
        calibrator.feed(&[2000; CHANNELS], &jig);
        assert_eq!(
            calibrator.feed(&[2000; CHANNELS], &jig),
            Some(CaptureDone::Zero)
        );
        // Between the poses: not capturing, still in progress.
        assert!(!calibrator.capturing() && calibrator.in_progress());
        calibrator.capture_jig(1);
        assert!(calibrator.in_progress());
        assert!(matches!(
            calibrator.feed(&[2400; CHANNELS], &jig),
            Some(CaptureDone::Calibrated(Ok(_)))
        ));
        assert!(!calibrator.in_progress());
        // A failed jig capture ends it too, and so does a cancel.
        calibrator.capture_zero(1);
        calibrator.feed(&[2000; CHANNELS], &jig);
        calibrator.capture_jig(1);
        assert!(matches!(
            calibrator.feed(&[2001; CHANNELS], &jig),
            Some(CaptureDone::Calibrated(Err(_)))
        ));
        assert!(!calibrator.in_progress());
        calibrator.capture_zero(1);
        calibrator.cancel();
        assert!(!calibrator.in_progress());
    }

    #[test]
    fn a_calibration_left_between_its_poses_is_abandoned_after_a_minute() {
        let jig = Jig::uniform(JointAngle::from_millidegrees(30_000));
        let mut calibrator = TwoPoseCalibrator::new();
        calibrator.capture_zero(1);
        assert_eq!(
            calibrator.feed(&[2000; CHANNELS], &jig),
            Some(CaptureDone::Zero)
        );
        for _ in 1..TwoPoseCalibrator::ABANDONED_AFTER {
            assert_eq!(calibrator.feed(&[2000; CHANNELS], &jig), None);
            assert!(calibrator.in_progress());
        }
        assert_eq!(
            calibrator.feed(&[2000; CHANNELS], &jig),
            Some(CaptureDone::Abandoned)
        );
        assert!(!calibrator.in_progress());
        assert_eq!(calibrator.feed(&[2000; CHANNELS], &jig), None);
        // The zero pose is kept: a jig capture still computes from it.
        calibrator.capture_jig(1);
        assert!(matches!(
            calibrator.feed(&[2400; CHANNELS], &jig),
            Some(CaptureDone::Calibrated(Ok(_)))
        ));
        // A jig capture under way is not waiting: a long one is not abandoned.
        calibrator.capture_zero(1);
        calibrator.feed(&[2000; CHANNELS], &jig);
        for _ in 1..TwoPoseCalibrator::ABANDONED_AFTER - 1 {
            calibrator.feed(&[2000; CHANNELS], &jig);
        }
        calibrator.capture_jig(255);
        for _ in 0..254 {
            assert_eq!(calibrator.feed(&[2400; CHANNELS], &jig), None);
        }
        assert!(matches!(
            calibrator.feed(&[2400; CHANNELS], &jig),
            Some(CaptureDone::Calibrated(Ok(_)))
        ));
    }

    #[test]
    fn a_channel_that_does_not_move_fails() {
        let jig = Jig::DEFAULT;
        let mut calibrator = TwoPoseCalibrator::new();
        calibrator.capture_jig(1);
        assert_eq!(
            calibrator.feed(&[2000; CHANNELS], &jig),
            Some(CaptureDone::Calibrated(Err(CalibrationFailure::NoZeroPose)))
        );
        calibrator.capture_zero(1);
        calibrator.feed(&[2000; CHANNELS], &jig);
        calibrator.capture_jig(1);
        let mut pose = [2400u16; CHANNELS];
        pose[5] = 2005;
        assert_eq!(
            calibrator.feed(&pose, &jig),
            Some(CaptureDone::Calibrated(Err(CalibrationFailure::NoTravel {
                channel: 5
            })))
        );
    }
}
