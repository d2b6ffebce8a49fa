//! The way back from the safe state: after a hold, the commanded posture
//! returns to the measured one with bounded velocity, acceleration and
//! jerk, instead of jumping to wherever the operator's hand has gone
//! ([`PostureReturn`]: the difference closes through the stages below).
//!
//! Each joint goes through three stages on the sample grid (integer
//! millidegrees, so the host and the target compute the same bits): a rate
//! limiter moves a reference towards the measured angle by at most `v` a
//! sample, then two moving averages of `n` and `m` samples smooth it. The
//! averages are what bound the derivatives: the output's velocity is an
//! average of the reference's (at most `v`), its acceleration a difference
//! of two such over `n` samples (at most `2 v / n`), its jerk a difference
//! of two of those over `m` (at most `4 v / (n m)`). `n` and `m` are chosen
//! from the limits (at most [`MAX_AVERAGE`] each). Everything starts at the
//! held angle, at rest; a step in the target is followed without overshoot
//! (the stages are monotone) and reached `n + m - 2` samples after the
//! reference reaches it; a moving target is followed with that lag.
//!
//! Promises (tested over random starts and targets, each bound to one
//! millidegree of rounding): `|velocity| <= v_max`, `|acceleration| <=
//! a_max`, `|jerk| <= j_max` per sample; no overshoot of a fixed target;
//! arrival in `|distance| / v_max + n + m` samples.

use crate::posture::JointAngle;
use crate::time::Duration;
use crate::wire::CHANNELS;

/// The limits of the return, per joint, in degrees and seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReturnLimits {
    /// Largest speed, degrees per second.
    pub max_velocity: f32,
    /// Largest acceleration, degrees per second squared.
    pub max_acceleration: f32,
    /// Largest jerk, degrees per second cubed.
    pub max_jerk: f32,
}

impl ReturnLimits {
    /// 360 degrees per second (a brisk finger motion: the return can keep
    /// up with an operator's hand), 3 600 per second squared, 72 000 per
    /// second cubed: from rest, the speed builds up over ten samples at
    /// 50 Hz, the acceleration over five.
    pub const DEFAULT: ReturnLimits = ReturnLimits {
        max_velocity: 360.0,
        max_acceleration: 3600.0,
        max_jerk: 72_000.0,
    };

    /// The limits in millidegrees per sample (per sample squared, cubed)
    /// for a sample period `period`; each at least 1.
    pub fn per_sample(&self, period: Duration) -> (i32, i32, i32) {
        let dt = period.total_micros() as f32 * 1e-6;
        let milli = |v: f32| {
            let scaled = v * 1000.0 + 0.5;
            if scaled.is_finite() && scaled >= 1.0 {
                scaled.min(1.0e9) as i32
            } else {
                1
            }
        };
        (
            milli(self.max_velocity * dt),
            milli(self.max_acceleration * dt * dt),
            milli(self.max_jerk * dt * dt * dt),
        )
    }
}

/// Samples of the longest moving average.
pub const MAX_AVERAGE: usize = 12;

/// The three stages' settings, per sample: the rate limit and the two
/// averages' lengths.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Smoothing {
    rate: i32,
    first: usize,
    second: usize,
}

impl Smoothing {
    /// The stages that keep `(v_max, a_max, j_max)` per sample (from
    /// [`ReturnLimits::per_sample`]): rate `v_max`, the averages' lengths
    /// `n >= 2 v / a_max` and `m >= 4 v / (n j_max)`, each at most
    /// [`MAX_AVERAGE`] (a limit that would need more is not met, and
    /// [`Smoothing::bounds`] says what is).
    pub fn for_limits(limits: (i32, i32, i32)) -> Self {
        let (v, a, j) = (limits.0.max(1), limits.1.max(1), limits.2.max(1));
        let ceil = |num: i64, den: i64| ((num + den - 1) / den).max(1);
        let first = ceil(2 * i64::from(v), i64::from(a)).min(MAX_AVERAGE as i64) as usize;
        let second =
            ceil(4 * i64::from(v), first as i64 * i64::from(j)).min(MAX_AVERAGE as i64) as usize;
        Smoothing {
            rate: v,
            first,
            second,
        }
    }

    /// The bounds these stages guarantee: velocity, acceleration and jerk
    /// per sample.
    pub fn bounds(&self) -> (i32, i32, i32) {
        let (v, n, m) = (self.rate, self.first as i32, self.second as i32);
        (v, 2 * v / n, 4 * v / (n * m))
    }
}

/// A moving average of the last `len` values (at most [`MAX_AVERAGE`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Average {
    values: [i32; MAX_AVERAGE],
    next: usize,
    sum: i64,
}

impl Average {
    const fn filled(value: i32, len: usize) -> Self {
        Average {
            values: [value; MAX_AVERAGE],
            next: 0,
            sum: value as i64 * len as i64,
        }
    }

    /// [`Average::filled`] in place.
    fn refill(&mut self, value: i32, len: usize) {
        self.values = [value; MAX_AVERAGE];
        self.next = 0;
        self.sum = i64::from(value) * len as i64;
    }

    /// Adds `value`, drops the oldest of `len`; the mean, rounded.
    fn push(&mut self, value: i32, len: usize) -> i32 {
        let len = len.clamp(1, MAX_AVERAGE);
        if let Some(slot) = self.values.get_mut(self.next) {
            self.sum += i64::from(value) - i64::from(*slot);
            *slot = value;
        }
        self.next = if self.next + 1 >= len {
            0
        } else {
            self.next + 1
        };
        let n = len as i64;
        let half = n / 2;
        let rounded = if self.sum >= 0 {
            self.sum + half
        } else {
            self.sum - half
        };
        // The M4F divides 32 bits in one instruction and 64 in a library
        // call: a hand's angles (millidegrees, 12 of them) always fit.
        let mean = match (i32::try_from(rounded), i32::try_from(n)) {
            (Ok(r), Ok(d)) => i64::from(r / d),
            _ => rounded / n,
        };
        mean.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32
    }
}

/// One joint on its way back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointReturn {
    reference: i32,
    first: Average,
    second: Average,
    output: i32,
}

impl JointReturn {
    /// At rest at `from`, for `smoothing`'s averages.
    pub fn at(from: JointAngle, smoothing: &Smoothing) -> Self {
        let value = from.millidegrees();
        JointReturn {
            reference: value,
            first: Average::filled(value, smoothing.first),
            second: Average::filled(value, smoothing.second),
            output: value,
        }
    }

    /// [`JointReturn::at`] in place.
    fn restart(&mut self, from: i32, smoothing: &Smoothing) {
        self.reference = from;
        self.first.refill(from, smoothing.first);
        self.second.refill(from, smoothing.second);
        self.output = from;
    }

    /// The commanded angle.
    pub const fn angle(&self) -> JointAngle {
        JointAngle::from_millidegrees(self.output)
    }

    /// One sample towards `target`; true when it has arrived (every stage
    /// on the target).
    pub fn step(&mut self, target: JointAngle, smoothing: &Smoothing) -> bool {
        let goal = target.millidegrees();
        let error = i64::from(goal) - i64::from(self.reference);
        let rate = i64::from(smoothing.rate.max(1));
        let moved = error.max(-rate).min(rate);
        self.reference = (i64::from(self.reference) + moved) as i32;
        let smoothed = self.first.push(self.reference, smoothing.first);
        self.output = self.second.push(smoothed, smoothing.second);
        self.output == goal && self.reference == goal && smoothed == goal
    }
}

/// Every joint of the hand on its way back: the difference between the
/// held posture and the measured one, taken at the first sample after the
/// hold, closes to zero through the three stages, and the command is the
/// measured posture plus what is left of it. The operator's own motion
/// passes unchanged; what the controller adds on the way back is bounded in
/// velocity, acceleration and jerk, and it ends, exactly, when the
/// difference has closed (at most `|difference| / v_max + n + m` samples).
///
/// Its state is over two kilobytes (two averages of [`MAX_AVERAGE`] per
/// joint), so a return begins in place ([`PostureReturn::begin`]) over the
/// one before rather than being built and moved there: the first sample
/// after a hold also carries a tracking step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PostureReturn {
    smoothing: Smoothing,
    offsets: [JointReturn; CHANNELS],
    underway: bool,
}

impl PostureReturn {
    /// No return under way: [`PostureReturn::step`] passes the measured
    /// posture.
    /// Every byte zero, so that starting a mode clears it rather than
    /// copying two kilobytes of flash; its smoothing is unused until
    /// [`PostureReturn::begin`] sets it.
    pub const AT_REST: PostureReturn = {
        let smoothing = Smoothing {
            rate: 0,
            first: 0,
            second: 0,
        };
        let joint = JointReturn {
            reference: 0,
            first: Average::filled(0, 0),
            second: Average::filled(0, 0),
            output: 0,
        };
        PostureReturn {
            smoothing,
            offsets: [joint; CHANNELS],
            underway: false,
        }
    };

    /// From the held posture `from` to the measured `to` (the first sample
    /// after the hold), within `limits` per sample.
    pub fn between(
        from: [JointAngle; CHANNELS],
        to: [JointAngle; CHANNELS],
        limits: (i32, i32, i32),
    ) -> Self {
        let mut way = PostureReturn::AT_REST;
        way.begin(&from, &to, limits);
        way
    }

    /// [`PostureReturn::between`] in place, whatever this return was doing.
    pub fn begin(
        &mut self,
        from: &[JointAngle; CHANNELS],
        to: &[JointAngle; CHANNELS],
        limits: (i32, i32, i32),
    ) {
        self.smoothing = Smoothing::for_limits(limits);
        for ((offset, held), measured) in self.offsets.iter_mut().zip(from).zip(to) {
            let difference = held.millidegrees().saturating_sub(measured.millidegrees());
            offset.restart(difference, &self.smoothing);
        }
        self.underway = true;
    }

    /// True from [`PostureReturn::begin`] until [`PostureReturn::step`]
    /// arrives.
    pub const fn underway(&self) -> bool {
        self.underway
    }

    /// One sample with the measured posture `measured`: the commanded
    /// angles, and true when the difference has closed (the command is
    /// then `measured`, as it is at once when no return is under way).
    pub fn step(&mut self, measured: &[JointAngle; CHANNELS]) -> ([JointAngle; CHANNELS], bool) {
        if !self.underway {
            return (*measured, true);
        }
        let mut arrived = true;
        let mut commanded = *measured;
        for ((offset, angle), out) in self.offsets.iter_mut().zip(measured).zip(&mut commanded) {
            arrived &= offset.step(JointAngle::ZERO, &self.smoothing);
            *out = JointAngle::from_millidegrees(
                angle
                    .millidegrees()
                    .saturating_add(offset.angle().millidegrees()),
            );
        }
        self.underway = !arrived;
        (commanded, arrived)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec::Vec;

    const LIMITS: (i32, i32, i32) = (1800, 360, 144);

    fn run(from: i32, to: i32, smoothing: &Smoothing) -> (usize, Vec<i32>) {
        let mut joint = JointReturn::at(JointAngle::from_millidegrees(from), smoothing);
        let mut trace = std::vec![from];
        for k in 0..10_000 {
            let arrived = joint.step(JointAngle::from_millidegrees(to), smoothing);
            trace.push(joint.output);
            if arrived {
                return (k + 1, trace);
            }
        }
        panic!("{from} -> {to}: never arrived");
    }

    #[test]
    fn the_limits_hold_and_the_joint_arrives() {
        let smoothing = Smoothing::for_limits(LIMITS);
        let (v_max, a_max, j_max) = LIMITS;
        assert!(smoothing.bounds().1 <= a_max && smoothing.bounds().2 <= j_max);
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % 360_000) as i32 - 180_000
        };
        for _ in 0..2_000 {
            let (from, to) = (next(), next());
            let (samples, trace) = run(from, to, &smoothing);
            // Rest before the start: velocity and acceleration zero.
            let padded: Vec<i32> = [from, from, from].into_iter().chain(trace).collect();
            for w in padded.windows(4) {
                let v = w[3] - w[2];
                let a = w[3] - 2 * w[2] + w[1];
                let j = w[3] - 3 * w[2] + 3 * w[1] - w[0];
                assert!(v.abs() <= v_max + 1, "{from}->{to}: v {v}");
                assert!(a.abs() <= a_max + 2, "{from}->{to}: a {a}");
                assert!(j.abs() <= j_max + 4, "{from}->{to}: j {j}");
                let past = (w[3] - to) * (to - from).signum();
                assert!(past <= 1, "{from}->{to}: {past} past the target");
            }
            let bound = (to - from).abs() / v_max + (smoothing.first + smoothing.second) as i32 + 1;
            assert!(samples as i32 <= bound, "{from}->{to}: {samples} > {bound}");
        }
    }

    #[test]
    fn a_moving_target_is_followed_and_reached() {
        let smoothing = Smoothing::for_limits(LIMITS);
        let mut joint = JointReturn::at(JointAngle::from_millidegrees(0), &smoothing);
        let mut arrived = false;
        for k in 0..500 {
            // 10 degrees a second, then still.
            let target = JointAngle::from_millidegrees(30_000 + 200 * k.min(200));
            arrived = joint.step(target, &smoothing);
        }
        assert!(
            arrived,
            "a target moving at 10 deg/s, then still, is reached"
        );
    }

    #[test]
    fn the_difference_closes_and_the_measured_motion_passes() {
        let limits = ReturnLimits::DEFAULT.per_sample(Duration::from_millis(20));
        let from = [JointAngle::from_millidegrees(20_000); CHANNELS];
        let measured = |k: i32| [JointAngle::from_millidegrees(30_000 + 500 * k); CHANNELS];
        let mut way = PostureReturn::between(from, measured(0), limits);
        let mut previous_offset = -10_000;
        for k in 1..100 {
            let (commanded, arrived) = way.step(&measured(k));
            let offset = commanded[0].millidegrees() - measured(k)[0].millidegrees();
            assert!(offset >= previous_offset && offset <= 0, "{k}: {offset}");
            assert!(offset - previous_offset <= limits.0);
            previous_offset = offset;
            if arrived {
                assert_eq!(commanded, measured(k));
                assert!(k <= 10_000 / limits.0 + 16, "{k} samples");
                return;
            }
        }
        panic!("never closed");
    }

    #[test]
    fn a_return_begun_in_place_is_the_one_built_and_ends_at_rest() {
        let limits = ReturnLimits::DEFAULT.per_sample(Duration::from_millis(20));
        let held = [JointAngle::from_millidegrees(-40_000); CHANNELS];
        let measured = [JointAngle::from_millidegrees(25_000); CHANNELS];
        let mut rest = PostureReturn::AT_REST;
        assert!(!rest.underway());
        assert_eq!(rest.step(&measured), (measured, true));
        // Begun over a return half way there, as a second hold does.
        let mut way = PostureReturn::between(measured, held, limits);
        for _ in 0..3 {
            way.step(&held);
        }
        way.begin(&held, &measured, limits);
        assert_eq!(way, PostureReturn::between(held, measured, limits));
        let mut samples = 0;
        while way.underway() {
            let (commanded, arrived) = way.step(&measured);
            samples += 1;
            assert_eq!(arrived, commanded == measured && !way.underway());
            assert!(samples < 100, "never arrived");
        }
        assert_eq!(way.step(&measured), (measured, true));
    }

    #[test]
    fn the_mean_rounds_half_away_from_zero_in_32_bits_and_beyond() {
        let mut small = Average::filled(0, 4);
        for v in [1, 2, 2, 0] {
            small.push(v, 4);
        }
        assert_eq!(small.push(1, 4), 1, "(2 + 2 + 0 + 1) / 4 = 1.25");
        let mut negative = Average::filled(-3, 2);
        assert_eq!(negative.push(-4, 2), -4, "-3.5 rounds to -4");
        // Sums beyond 32 bits take the 64-bit division, with the same result.
        let mut large = Average::filled(i32::MAX, MAX_AVERAGE);
        assert_eq!(large.push(i32::MAX, MAX_AVERAGE), i32::MAX);
        let mut low = Average::filled(i32::MIN, MAX_AVERAGE);
        assert_eq!(low.push(i32::MIN + 1, MAX_AVERAGE), i32::MIN);
    }

    #[test]
    fn per_sample_limits_at_50_hz() {
        assert_eq!(
            ReturnLimits::DEFAULT.per_sample(Duration::from_millis(20)),
            (7200, 1440, 576)
        );
        let smoothing = Smoothing::for_limits((1800, 360, 144));
        assert_eq!((smoothing.first, smoothing.second), (10, 5));
        let nan = ReturnLimits {
            max_velocity: f32::NAN,
            ..ReturnLimits::DEFAULT
        };
        assert_eq!(nan.per_sample(Duration::from_millis(20)).0, 1);
    }
}
