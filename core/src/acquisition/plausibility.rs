//! Plausibility of every potentiometer channel, each sample:
//!
//! * **open or shorted wiper**: a count within `rail_margin` of 0 or 4095
//!   (a broken wiper floats to a rail; a short pulls it there);
//! * **out of range**: the calibrated angle outside the joint's limits;
//! * **stuck**: the same count for more than `stuck_samples` samples in a
//!   row; with at least one count of noise (a 12-bit converter on a real
//!   potentiometer), an unchanged code for a second means a dead channel.
//!
//! A faulty channel is reported by channel number and is not used: the
//! controller holds that joint's last good angle.

use crate::posture::JointAngle;
use crate::wire::{CHANNELS, COUNTS_MAX};

/// What is wrong with a channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelFault {
    /// Count near a rail.
    WiperOpenOrShorted,
    /// Angle outside the joint's limits.
    OutOfRange,
    /// Count unchanged for too long.
    Stuck,
}

/// Limits of the plausibility checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlausibilityLimits {
    /// Counts from either rail that count as open or shorted.
    pub rail_margin: u16,
    /// Per channel, the joint's range (inclusive).
    pub joint_range: [(JointAngle, JointAngle); CHANNELS],
    /// Samples with one unchanged count before the channel is stuck.
    pub stuck_samples: u16,
}

impl PlausibilityLimits {
    /// 16 counts from the rails; flexions -45 to +135 degrees, the
    /// fingers' abductions (channels 5, 9, 13) -45 to +45, the thumb's
    /// abduction (channel 0, which turns its flexion plane towards the
    /// fingers) -135 to +90; stuck after 50 samples (one second at 50 Hz).
    pub const DEFAULT: PlausibilityLimits = PlausibilityLimits {
        rail_margin: 16,
        joint_range: {
            let flexion = (
                JointAngle::from_millidegrees(-45_000),
                JointAngle::from_millidegrees(135_000),
            );
            let abduction = (
                JointAngle::from_millidegrees(-45_000),
                JointAngle::from_millidegrees(45_000),
            );
            let mut range = [flexion; CHANNELS];
            range[0] = (
                JointAngle::from_millidegrees(-135_000),
                JointAngle::from_millidegrees(90_000),
            );
            range[5] = abduction;
            range[9] = abduction;
            range[13] = abduction;
            range
        },
        stuck_samples: 50,
    };
}

/// Per-channel state of the checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlausibilityMonitor {
    last_counts: [u16; CHANNELS],
    unchanged: [u16; CHANNELS],
    seen: bool,
    range_test: bool,
}

impl Default for PlausibilityMonitor {
    fn default() -> Self {
        Self::new()
    }
}

impl PlausibilityMonitor {
    /// Nothing seen yet.
    pub const fn new() -> Self {
        PlausibilityMonitor {
            last_counts: [0; CHANNELS],
            unchanged: [0; CHANNELS],
            seen: false,
            range_test: true,
        }
    }

    /// Turns the out-of-range test on or off (on from the start): off while
    /// a calibration is in progress, whose poses the calibration in use does
    /// not read. The rails and the stuck test stay on.
    pub fn set_range_test(&mut self, on: bool) {
        self.range_test = on;
    }

    /// Checks one sample: its counts and their calibrated angles. Returns
    /// each channel's fault, if any (the first that applies, in the order
    /// open/shorted, out of range, stuck).
    pub fn check(
        &mut self,
        counts: &[u16; CHANNELS],
        angles: &[JointAngle; CHANNELS],
        limits: &PlausibilityLimits,
    ) -> [Option<ChannelFault>; CHANNELS] {
        self.check_fresh(counts, angles, limits, &[true; CHANNELS])
    }

    /// [`PlausibilityMonitor::check`] of a sample some of whose channels
    /// are not `fresh` (a lost frame's, filled from their last reading):
    /// those are checked against the rails and the range, but their
    /// repeated counts do not count towards the stuck test.
    pub fn check_fresh(
        &mut self,
        counts: &[u16; CHANNELS],
        angles: &[JointAngle; CHANNELS],
        limits: &PlausibilityLimits,
        fresh: &[bool; CHANNELS],
    ) -> [Option<ChannelFault>; CHANNELS] {
        let mut faults = [None; CHANNELS];
        for (i, fault) in faults.iter_mut().enumerate() {
            let (Some(&n), Some(&angle), Some(&(lo, hi)), Some(last), Some(unchanged)) = (
                counts.get(i),
                angles.get(i),
                limits.joint_range.get(i),
                self.last_counts.get_mut(i),
                self.unchanged.get_mut(i),
            ) else {
                continue;
            };
            let fresh = fresh.get(i).copied().unwrap_or(true);
            *unchanged = if !fresh {
                *unchanged
            } else if self.seen && n == *last {
                unchanged.saturating_add(1)
            } else {
                0
            };
            *last = n;
            *fault = if n <= limits.rail_margin || n >= COUNTS_MAX - limits.rail_margin {
                Some(ChannelFault::WiperOpenOrShorted)
            } else if self.range_test && (angle < lo || angle > hi) {
                Some(ChannelFault::OutOfRange)
            } else if *unchanged >= limits.stuck_samples {
                Some(ChannelFault::Stuck)
            } else {
                None
            };
        }
        self.seen = true;
        faults
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_fault_is_detected() {
        let limits = PlausibilityLimits {
            stuck_samples: 3,
            ..PlausibilityLimits::DEFAULT
        };
        let mut monitor = PlausibilityMonitor::new();
        let angles = [JointAngle::ZERO; CHANNELS];
        let mut counts = [2048u16; CHANNELS];
        counts[0] = 3;
        counts[1] = 4090;
        let mut far = angles;
        far[2] = JointAngle::from_millidegrees(140_000);
        let faults = monitor.check(&counts, &far, &limits);
        assert_eq!(faults[0], Some(ChannelFault::WiperOpenOrShorted));
        assert_eq!(faults[1], Some(ChannelFault::WiperOpenOrShorted));
        assert_eq!(faults[2], Some(ChannelFault::OutOfRange));
        assert_eq!(faults[3], None);
        // Channels 4.. keep one count: stuck after 3 more samples.
        for step in 0..3 {
            for (i, c) in counts.iter_mut().enumerate().take(4) {
                *c = 2000 + (step + i) as u16;
            }
            let faults = monitor.check(&counts, &angles, &limits);
            assert_eq!(
                faults[4],
                if step == 2 {
                    Some(ChannelFault::Stuck)
                } else {
                    None
                },
                "step {step}"
            );
            assert_eq!(faults[0], None);
        }
    }

    #[test]
    fn a_filled_channel_does_not_count_towards_the_stuck_test() {
        let limits = PlausibilityLimits {
            stuck_samples: 3,
            ..PlausibilityLimits::DEFAULT
        };
        let angles = [JointAngle::ZERO; CHANNELS];
        let counts = [2048u16; CHANNELS];
        let mut monitor = PlausibilityMonitor::new();
        monitor.check(&counts, &angles, &limits);
        // Channels 0-3 repeated as a lost frame's last reading, five times:
        // not stuck; the fresh ones, as unchanged, are.
        let fresh: [bool; CHANNELS] = core::array::from_fn(|c| c >= 4);
        let mut faults = [None; CHANNELS];
        for _ in 0..5 {
            faults = monitor.check_fresh(&counts, &angles, &limits, &fresh);
        }
        assert_eq!(faults[0], None);
        assert_eq!(faults[4], Some(ChannelFault::Stuck));
        // A filled channel at the rail is still reported.
        let mut railed = counts;
        railed[1] = 2;
        let faults = monitor.check_fresh(&railed, &angles, &limits, &fresh);
        assert_eq!(faults[1], Some(ChannelFault::WiperOpenOrShorted));
    }

    #[test]
    fn the_range_test_off_leaves_the_rails_and_the_stuck_test() {
        let limits = PlausibilityLimits {
            stuck_samples: 2,
            ..PlausibilityLimits::DEFAULT
        };
        let mut far = [JointAngle::from_millidegrees(-60_000); CHANNELS];
        far[3] = JointAngle::from_millidegrees(170_000);
        let mut counts = [2048u16; CHANNELS];
        counts[1] = 4090;
        let mut monitor = PlausibilityMonitor::new();
        monitor.set_range_test(false);
        let faults = monitor.check(&counts, &far, &limits);
        assert_eq!(faults[0], None);
        assert_eq!(faults[3], None);
        assert_eq!(faults[1], Some(ChannelFault::WiperOpenOrShorted));
        monitor.check(&counts, &far, &limits);
        let faults = monitor.check(&counts, &far, &limits);
        assert_eq!(faults[0], Some(ChannelFault::Stuck));
        // On again: a flexion at -60 degrees is out of its range (the
        // thumb's abduction, channel 0, is not).
        monitor.set_range_test(true);
        counts[2] = 2000;
        let faults = monitor.check(&counts, &far, &limits);
        assert_eq!(faults[2], Some(ChannelFault::OutOfRange));
        assert_eq!(faults[0], Some(ChannelFault::Stuck));
    }
}
