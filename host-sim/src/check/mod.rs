//! The judges of what the controller commands, shared by the runs.
//!
//! [`CommandJudge`] holds the rules every joint command is checked by,
//! whatever run sent the samples:
//!
//! * a **fresh** command answers a sample: each angle within the tolerance
//!   of the sample's truth;
//! * a **held** command repeats, joint by joint, the last commanded angle
//!   (or, where the run knows the sample's measured posture, that); a hold
//!   is at rest, so the way back from it starts from zero speed;
//! * a **limited** command (the way back from a hold) closes on the truth:
//!   its difference to it shrinks, by at most the return's velocity a
//!   sample ([`RETURN_STEP_DEG`]), each within twice the tolerance.
//!
//! The runs decide which sample a command answers and report failures in
//! their own terms; the judge keeps the last commanded posture and the way
//! back's offsets.

pub mod digest;

pub use digest::FrameDigest;

use handctl_core::wire::{FINGERS, JOINTS_PER_FINGER};

/// The largest change a sample of a limited command's difference to the
/// measured posture, degrees: the default return's velocity (360 deg/s)
/// over one 50 Hz period.
pub const RETURN_STEP_DEG: f64 = 360.0 * 0.02;

/// A limited angle that did not close on the truth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotClosing {
    /// Its difference to the truth now, degrees.
    pub offset_deg: f64,
    /// The difference one sample before.
    pub before_deg: f64,
}

/// The rules of joint commands, and the state they need.
#[derive(Clone, Debug)]
pub struct CommandJudge {
    tolerance_deg: f64,
    last_commanded: [Option<[i16; JOINTS_PER_FINGER]>; FINGERS],
    /// Per joint, how far the last limited command was from the truth
    /// (`None` after a fresh or held one).
    last_offset: [[Option<f64>; JOINTS_PER_FINGER]; FINGERS],
}

impl CommandJudge {
    /// A judge with the scenario's tolerance, before any command.
    pub fn new(tolerance_deg: f64) -> Self {
        CommandJudge {
            tolerance_deg,
            last_commanded: [None; FINGERS],
            last_offset: [[None; JOINTS_PER_FINGER]; FINGERS],
        }
    }

    /// The last posture commanded to `finger`, decidegrees.
    pub fn last_commanded(&self, finger: usize) -> Option<[i16; JOINTS_PER_FINGER]> {
        self.last_commanded.get(finger).copied().flatten()
    }

    /// Remembers `angles` as the last commanded to `finger`.
    pub fn commanded(&mut self, finger: usize, angles: [i16; JOINTS_PER_FINGER]) {
        if let Some(slot) = self.last_commanded.get_mut(finger) {
            *slot = Some(angles);
        }
    }

    /// A held command of `finger`: the joints that neither repeat the last
    /// commanded angle nor (with `measured`, the sample's truth per
    /// channel) lie within the tolerance of the measured one.
    pub fn held(
        &mut self,
        finger: usize,
        angles: [i16; JOINTS_PER_FINGER],
        measured: Option<&[f64; 16]>,
    ) -> Vec<usize> {
        if let Some(offsets) = self.last_offset.get_mut(finger) {
            *offsets = [None; JOINTS_PER_FINGER];
        }
        let last = self.last_commanded(finger);
        (0..JOINTS_PER_FINGER)
            .filter(|&joint| {
                let repeats = last.is_some_and(|l| l.get(joint) == angles.get(joint));
                let at_measured = measured.is_some_and(|truth| {
                    let expected = truth
                        .get(finger * JOINTS_PER_FINGER + joint)
                        .copied()
                        .unwrap_or(f64::NAN);
                    let commanded = angles.get(joint).map_or(f64::NAN, |&a| f64::from(a) / 10.0);
                    self.within_tolerance((commanded - expected).abs())
                });
                !repeats && !at_measured
            })
            .collect()
    }

    /// A limited angle of `finger`'s `joint`: its difference to the truth
    /// must not grow (to twice the tolerance) nor change by more than
    /// [`RETURN_STEP_DEG`] since the last limited one.
    pub fn limited(
        &mut self,
        finger: usize,
        joint: usize,
        commanded_deg: f64,
        expected_deg: f64,
    ) -> Result<(), NotClosing> {
        let offset = commanded_deg - expected_deg;
        let tolerance = 2.0 * self.tolerance_deg;
        let Some(slot) = self
            .last_offset
            .get_mut(finger)
            .and_then(|offsets| offsets.get_mut(joint))
        else {
            return Ok(());
        };
        let before = slot.replace(offset);
        match before {
            Some(before)
                if offset.abs() > before.abs() + tolerance
                    || (offset - before).abs() > RETURN_STEP_DEG + tolerance =>
            {
                Err(NotClosing {
                    offset_deg: offset,
                    before_deg: before,
                })
            }
            _ => Ok(()),
        }
    }

    /// A fresh angle of `finger`'s `joint`: its error against the truth,
    /// degrees (the way back, if any, is over).
    pub fn fresh(
        &mut self,
        finger: usize,
        joint: usize,
        commanded_deg: f64,
        expected_deg: f64,
    ) -> f64 {
        if let Some(slot) = self
            .last_offset
            .get_mut(finger)
            .and_then(|offsets| offsets.get_mut(joint))
        {
            *slot = None;
        }
        (commanded_deg - expected_deg).abs()
    }

    /// True when `error_deg` is a number within the tolerance.
    pub fn within_tolerance(&self, error_deg: f64) -> bool {
        !error_deg.is_nan() && error_deg <= self.tolerance_deg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hold_repeats_the_last_command_or_the_measured_angle() {
        let mut judge = CommandJudge::new(0.5);
        assert_eq!(judge.held(1, [10, 20, 30, 40], None), vec![0, 1, 2, 3]);
        judge.commanded(1, [10, 20, 30, 40]);
        assert!(judge.held(1, [10, 20, 30, 40], None).is_empty());
        assert_eq!(judge.held(1, [10, 21, 30, 40], None), vec![1]);
        let mut truth = [0.0; 16];
        truth[5] = 2.1;
        assert!(judge.held(1, [10, 21, 30, 40], Some(&truth)).is_empty());
    }

    #[test]
    fn a_limited_angle_must_close_on_the_truth() {
        let mut judge = CommandJudge::new(0.5);
        assert_eq!(judge.limited(0, 0, 30.0, 0.0), Ok(()));
        assert_eq!(judge.limited(0, 0, 25.0, 0.0), Ok(()));
        assert_eq!(
            judge.limited(0, 0, 27.0, 0.0),
            Err(NotClosing {
                offset_deg: 27.0,
                before_deg: 25.0
            })
        );
        assert!(
            judge.limited(0, 0, 10.0, 0.0).is_err(),
            "faster than the return"
        );
        judge.fresh(0, 0, 0.0, 0.0);
        assert_eq!(judge.limited(0, 0, 30.0, 0.0), Ok(()), "a new way back");
    }

    #[test]
    fn a_fresh_angle_is_judged_by_its_error() {
        let mut judge = CommandJudge::new(0.5);
        let error = judge.fresh(2, 3, 10.4, 10.0);
        assert!((error - 0.4).abs() < 1e-12 && judge.within_tolerance(error));
        assert!(!judge.within_tolerance(0.6));
        assert!(!judge.within_tolerance(f64::NAN));
    }
}
