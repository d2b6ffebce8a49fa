//! A fixed-lag smoother of the joint readings: per finger, the
//! least-squares quadratic through its readings of the last `W` samples,
//! evaluated some sample periods before the newest.
//!
//! A causal filter trades lag against noise: [`super::AlphaBeta::TRACKING`]
//! keeps 0.41 of the noise's standard deviation and lags a constant
//! acceleration `a` (per period squared) by `21 a`. A quadratic has no lag
//! for any motion up to constant acceleration, and evaluated inside its
//! window rather than at its end it keeps less of the noise: the variance
//! of the fit's value is `v = phi(t)^T M^-1 phi(t)` times the readings'
//! (`phi(t) = (1, t, t^2)`, `M` the normal matrix of the window), 0.21 at
//! the middle of 11 samples, 0.11 of 21; for 31 samples and a lag of 7, the
//! grasp tracker's ([`crate::controller::grasp::TRACKING_WINDOW`]), it is
//! 0.060, a standard deviation 0.24 times the readings' (at the window's
//! end, lag 0, it would be 0.26). The price is the lag: what comes out
//! describes the sample `lag` periods before the newest.
//!
//! Samples are placed by their age in sample periods, and each finger's
//! readings are there or not: a lost sample is a gap in every finger's fit,
//! a finger whose frame was lost a gap in its own, never a stale value
//! standing in. A fit is only given where it is supported
//! ([`WindowFit::fit_at`]): at least [`SUPPORT`] readings of every finger
//! at or before the instant and as many at or after it, and a noise gain
//! `v` of at most 1; for a finger with no reading at or after the instant
//! (its frames lost since), its own quadratic carried past its newest
//! reading, when at least [`SUPPORT`] of its readings are within
//! [`MAX_BRACKET`] periods before the instant and the noise gain is at most
//! [`MAX_EXTRAPOLATION_GAIN`] (a quadratic over 31 samples carried 4
//! periods has a gain of 0.68, over the 10 of a finger that lost every
//! other frame about 3); short of that, the line between the nearest
//! readings on either side when they are at most [`MAX_BRACKET`] periods
//! apart.
//! Across a longer gap each joint's interpolation would be on its own, and
//! the twelve need not be a posture that holds the object: there is no
//! fit, and the caller estimates the newest sample instead (the grasp
//! tracker, [`crate::controller::GraspSession`], with an alpha-beta filter).
//!
//!
//! **Fast motion.** A quadratic over the whole window lags a motion whose
//! jerk it cannot follow over its length: for the grasp scenarios' turns
//! of 3-4 s the bias is 0.017 degree of joint at most, for a turn of half a
//! radian in under a second it is tens of times more (the error grows with
//! `1 / T^3`). [`WindowFit::fit_tested`] fits the newest
//! [`BiasTest::samples`] readings too (15 put the lag of 7 at their middle,
//! where a quadratic's bias is of the fourth derivative) and moves the
//! whole posture from the window's fit towards theirs by the positive part
//! of a James-Stein shrinkage, `max(0, 1 - L / |d|^2)` of the difference
//! `d` over every group's joints, with `L` the squared difference the
//! readings' noise alone gives (`sigmas^2` times the noise variance times
//! the two sets of weights' squared difference, summed over the joints):
//! nothing while the difference is within what the noise explains, so a
//! slow motion's fit is the window's bit for bit, then continuously (no
//! jump where the test starts to take), all of it in the limit. One
//! posture rather than each joint on its own: a finger's joints taken from
//! different fits would not hold the object together. Under frame loss
//! each group's weights are its own, and so are its short fit's. The noise
//! gain of a group's difference needs no pass over the slots: both fits
//! are least squares at the same instant over nested slots, so `sum (s -
//! w)^2 = sum s^2 - sum w^2`, the difference of the inverse normal
//! matrices' first elements; what the test adds is the short fit's
//! weights and one more multiply-add a reading.
//!
//! Storage: `W x G x C` values, `W` ages and `W x G` flags, held in the
//! value (no heap); a fit costs about `W (G C + 12 G)` multiply-adds (1 500
//! for the tracker's 31 x 3 x 4), the test about half as much again.

/// Readings of a finger a supported fit needs on each side of its instant
/// (the instant's own counting on both).
pub const SUPPORT: usize = 3;

/// The longest gap (periods) a reading is interpolated across where the
/// quadratic is not supported. A line across `g` periods misses a joint
/// accelerating at `a` per period squared by `a g^2 / 8` at most; 12 keeps
/// the grasp scenarios' joints within about 0.1 degree (at 50 % frame loss
/// 6 gives up more samples to the causal estimate than it saves, 20 lets
/// through gaps that cost several degrees: docs/kinematics.md).
pub const MAX_BRACKET: u8 = 12;

/// The largest noise gain (variance of the fit's value over a reading's)
/// a fit is taken with.
const MAX_NOISE_GAIN: f32 = 1.0;

/// The largest noise gain a quadratic carried past a group's newest reading
/// is taken with: a standard deviation 3.2 times a reading's (0.23 degree
/// at one LSB). A lost finger's alternative is its stand-in at the newest
/// sample, as old as the finger's frames have been lost; below 10 some
/// steps after 9-13 lost frames of one finger fall back to it
/// (docs/reliability.md), above 10 nothing changes in the grasp scenarios:
/// the [`SUPPORT`] readings within [`MAX_BRACKET`] periods bound the
/// carry.
pub const MAX_EXTRAPOLATION_GAIN: f32 = 10.0;

/// A stored reading's unit: 1e-4 rad (0.0057 degree, an error of 0.0017
/// degree rms beside the 0.073 degree of a 12-bit count), so that a
/// reading is an `i16` (within +-3.27 rad; beyond, it is taken as absent).
pub const UNIT_RAD: f32 = 1e-4;

/// The test of [`WindowFit::fit_tested`]: whether the whole window's
/// quadratic is biased by a motion it cannot follow over its length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasTest {
    /// The short window: the newest `samples` readings (15 centre the
    /// grasp tracker's lag of 7 in it).
    pub samples: u8,
    /// The variance of a reading's noise, rad^2.
    pub noise_variance: f32,
    /// How many standard deviations of the two fits' difference, from the
    /// readings' noise alone, make a bias.
    pub sigmas: f32,
}

/// A group's weights over the window's slots, written in place (a fit
/// keeps one and copies none).
#[derive(Clone, Copy, Debug)]
struct Weights<const W: usize> {
    /// The whole window's.
    full: [f32; W],
    /// Where the short fit of a [`BiasTest`] is supported, its weights
    /// (zero outside its slots); else unused.
    short: [f32; W],
    /// The noise gain of the two fits' difference, where the short fit is
    /// supported.
    short_gain: Option<f32>,
}

/// An age no sample has: an empty slot.
const EMPTY: u8 = u8::MAX;

/// Per group of `C` channels (a finger's joints, at most 8 groups), a
/// quadratic fit over the last `W` samples.
#[derive(Clone, Copy, Debug)]
pub struct WindowFit<const G: usize, const C: usize, const W: usize> {
    /// Readings in [`UNIT_RAD`].
    values: [[[i16; C]; G]; W],
    /// Periods before the newest sample, per slot (saturating at 254);
    /// [`EMPTY`] is empty.
    ages: [u8; W],
    /// Which groups each slot holds, a bit per group.
    present: [u8; W],
    next: usize,
}

impl<const G: usize, const C: usize, const W: usize> Default for WindowFit<G, C, W> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const G: usize, const C: usize, const W: usize> WindowFit<G, C, W> {
    /// An empty window.
    pub const fn new() -> Self {
        WindowFit {
            values: [[[0; C]; G]; W],
            ages: [EMPTY; W],
            present: [0; W],
            next: 0,
        }
    }

    /// Forgets every sample.
    pub fn reset(&mut self) {
        self.ages = [EMPTY; W];
        self.present = [0; W];
        self.next = 0;
    }

    /// Fills the window with `value` at every age: a hand that held still
    /// for the window's length (the initial grasp's mean).
    pub fn hold(&mut self, value: [[f32; C]; G]) {
        let (stored, present) = Self::stored(&value, [true; G]);
        for (k, ((slot, age), there)) in (self.values.iter_mut())
            .zip(&mut self.ages)
            .zip(&mut self.present)
            .enumerate()
        {
            *slot = stored;
            *age = u8::try_from(W - 1 - k).unwrap_or(EMPTY - 1).min(EMPTY - 1);
            *there = present;
        }
        self.next = 0;
    }

    /// A sample `periods` periods after the last one that is not taken (a
    /// faulty channel): the window ages by the gap, the next sample's
    /// periods count from this one.
    pub fn skip(&mut self, periods: u8) {
        let p = periods.max(1);
        for age in self.ages.iter_mut().filter(|a| **a != EMPTY) {
            *age = age.saturating_add(p).min(EMPTY - 1);
        }
    }

    /// Takes a sample `periods` periods after the last one (`0` is taken as
    /// 1), each group's readings (radians) where `present` says so; a
    /// group with a reading that is not finite or beyond +-3.27 rad is
    /// taken as absent.
    pub fn push(&mut self, reading: [[f32; C]; G], present: [bool; G], periods: u8) {
        self.skip(periods);
        let slot = self.next % W.max(1);
        let (stored, there) = Self::stored(&reading, present);
        if let (Some(values), Some(age), Some(flags)) = (
            self.values.get_mut(slot),
            self.ages.get_mut(slot),
            self.present.get_mut(slot),
        ) {
            *values = stored;
            *age = 0;
            *flags = there;
        }
        self.next = (slot + 1) % W.max(1);
    }

    /// `reading` in [`UNIT_RAD`], and the bits of the groups present in it.
    fn stored(reading: &[[f32; C]; G], present: [bool; G]) -> ([[i16; C]; G], u8) {
        let mut bits = 0u8;
        let mut stored = [[0i16; C]; G];
        for (g, ((group, out), there)) in reading.iter().zip(&mut stored).zip(present).enumerate() {
            let limit = f32::from(i16::MAX);
            let fits = group.iter().all(|v| (v / UNIT_RAD).abs() <= limit);
            if !(there && fits) || g >= 8 {
                continue;
            }
            for (o, v) in out.iter_mut().zip(group) {
                // Within i16 (checked above); `as` rounds towards zero, so
                // half a unit is added with the value's sign.
                *o = (v / UNIT_RAD + 0.5f32.copysign(*v)) as i16;
            }
            bits |= 1 << g;
        }
        (stored, bits)
    }

    /// The fit `lag` periods before the newest sample (radians), when every
    /// group's is supported (module documentation).
    pub fn fit_at(&self, lag: u8) -> Option<[[f32; C]; G]> {
        self.fit_with(lag, None)
    }

    /// [`WindowFit::fit_at`], with each group's value taken from the
    /// quadratic through its newest [`BiasTest::samples`] readings instead
    /// where the whole window's misses it by more than the readings' noise
    /// explains (module documentation, "Fast motion"). The group keeps the
    /// whole window's fit where the short one is not supported.
    pub fn fit_tested(&self, lag: u8, test: &BiasTest) -> Option<[[f32; C]; G]> {
        self.fit_with(lag, Some(test))
    }

    fn fit_with(&self, lag: u8, test: Option<&BiasTest>) -> Option<[[f32; C]; G]> {
        let mut out = [[0.0f32; C]; G];
        // Per group, the short fit's difference from the whole window's
        // (in UNIT_RAD), where it is supported.
        let mut differences: [Option<[f32; C]>; G] = [None; G];
        let (mut squares, mut limit) = (0.0f32, 0.0f32);
        let test = test.filter(|t| t.samples > 0);
        let short = test.map_or(0, |t| t.samples);
        // Groups read in the same samples share their weights (every group,
        // unless a finger's frame was lost in the window).
        let mut shared: Option<usize> = None;
        let every = u8::try_from((1u16 << G.min(8)) - 1).unwrap_or(u8::MAX);
        let uniform = self.present.iter().all(|p| *p == 0 || *p == every);
        let mut current = Weights {
            full: [0.0; W],
            short: [0.0; W],
            short_gain: None,
        };
        for ((g, group), difference) in out.iter_mut().enumerate().zip(&mut differences) {
            let same =
                |h: usize| (self.present.iter()).all(|p| Self::holds(*p, g) == Self::holds(*p, h));
            let reused = shared.is_some() && (uniform || shared.is_some_and(same));
            if !reused {
                self.weights(g, lag, short, &mut current)?;
                shared = Some(g);
            }
            let (Some(test), Some(gain)) = (test, current.short_gain) else {
                *group = self.apply(&current.full, g);
                continue;
            };
            let (value, short_value) = self.apply_both(&current.full, &current.short, g);
            *group = value;
            let delta: [f32; C] = core::array::from_fn(|c| {
                short_value.get(c).copied().unwrap_or(0.0) - value.get(c).copied().unwrap_or(0.0)
            });
            squares += delta.iter().map(|d| d * d).sum::<f32>();
            // What the readings' noise alone gives the difference, squared,
            // summed over the group's channels, times the test's sigmas
            // squared.
            let unit_variance = test.noise_variance / (UNIT_RAD * UNIT_RAD);
            limit += test.sigmas * test.sigmas * unit_variance * gain * C as f32;
            *difference = Some(delta);
        }
        // The whole posture moves towards the short fit by the positive
        // part of a James-Stein shrinkage: not at all while the difference
        // is within what the noise explains, then continuously, all of it
        // in the limit.
        if squares > limit {
            let lambda = 1.0 - limit / squares;
            for (group, difference) in out.iter_mut().zip(&differences) {
                if let Some(delta) = difference {
                    for (o, d) in group.iter_mut().zip(delta) {
                        *o += lambda * d;
                    }
                }
            }
        }
        for o in out.iter_mut().flatten() {
            *o *= UNIT_RAD;
        }
        Some(out)
    }

    /// Group `g`'s readings weighted by `weights`, in [`UNIT_RAD`].
    fn apply(&self, weights: &[f32; W], g: usize) -> [f32; C] {
        let mut value = [0.0f32; C];
        for ((w, v), present) in weights.iter().zip(&self.values).zip(&self.present) {
            if let (Some(readings), true) = (v.get(g), Self::holds(*present, g)) {
                for (o, x) in value.iter_mut().zip(readings) {
                    *o += *w * f32::from(*x);
                }
            }
        }
        value
    }

    /// [`WindowFit::apply`] with `weights`, and with `short`, in one pass
    /// (the first bit for bit [`WindowFit::apply`]'s).
    fn apply_both(&self, weights: &[f32; W], short: &[f32; W], g: usize) -> ([f32; C], [f32; C]) {
        let mut value = [0.0f32; C];
        let mut short_value = [0.0f32; C];
        for (((w, s), v), present) in (weights.iter().zip(short))
            .zip(&self.values)
            .zip(&self.present)
        {
            if let (Some(readings), true) = (v.get(g), Self::holds(*present, g)) {
                for ((o, d), x) in value.iter_mut().zip(&mut short_value).zip(readings) {
                    let x = f32::from(*x);
                    *o += *w * x;
                    *d += *s * x;
                }
            }
        }
        (value, short_value)
    }

    fn holds(present: u8, g: usize) -> bool {
        g < 8 && present & (1 << g) != 0
    }

    /// Each slot's weight in group `g`'s value `lag` periods before the
    /// newest sample, into `out.full`: `c0 + c1 t + c2 t^2` with `t` the
    /// slot's time from there (in units of 8 periods, for a well-scaled
    /// system) and `c` the first column of the inverse normal matrix; else
    /// the line of [`WindowFit::bracket`]; `None` when neither is supported
    /// there. With `short` above 0, also the weights of the quadratic
    /// through the readings younger than `short` periods and the noise gain
    /// of the two fits' difference, where that quadratic is supported (else
    /// `out.short_gain` is `None`): the same pass's sums over fewer slots.
    fn weights(&self, g: usize, lag: u8, short: u8, out: &mut Weights<W>) -> Option<()> {
        // One pass: each present slot's time, the counts on either side and
        // near the instant, and the sums of t^0..t^4, over the window and
        // over its newest `short` slots.
        let mut times: [Option<f32>; W] = [None; W];
        let (mut before, mut after, mut recent) = (0usize, 0usize, 0usize);
        let (mut s0, mut s1, mut s2, mut s3, mut s4) = (0.0f32, 0.0f32, 0.0f32, 0.0f32, 0.0f32);
        let mut short_sums = [0.0f32; 5];
        let (mut short_before, mut short_after) = (0usize, 0usize);
        let nearest = -f32::from(MAX_BRACKET) * 0.125;
        // A slot is among the newest `short` when its time is after this.
        let oldest_short = (i32::from(lag) - i32::from(short)) as f32 * 0.125;
        for ((slot, age), present) in times.iter_mut().zip(&self.ages).zip(&self.present) {
            if *age == EMPTY || !Self::holds(*present, g) {
                continue;
            }
            let t = (i32::from(lag) - i32::from(*age)) as f32 * 0.125;
            *slot = Some(t);
            before += usize::from(t <= 0.0);
            after += usize::from(t >= 0.0);
            recent += usize::from(t >= nearest);
            let t2 = t * t;
            let t3 = t2 * t;
            let t4 = t3 * t;
            s0 += 1.0;
            s1 += t;
            s2 += t2;
            s3 += t3;
            s4 += t4;
            if short > 0 && t > oldest_short {
                short_before += usize::from(t <= 0.0);
                short_after += usize::from(t >= 0.0);
                for (sum, power) in short_sums.iter_mut().zip([1.0, t, t2, t3, t4]) {
                    *sum += power;
                }
            }
        }
        let full_gain = Self::quadratic(
            &times,
            [s0, s1, s2, s3, s4],
            (before, after, recent),
            &mut out.full,
        )?;
        out.short_gain = None;
        // Both fits are least squares at `t = 0` over nested slots, so the
        // noise gain of their difference is the difference of their gains:
        // `sum (s - w)^2 = sum s^2 - 2 sum s w + sum w^2 = c0_short - c0`
        // (`sum s w` over the short slots is `c_short^T M_short c = c0`),
        // without a pass over the slots. Not where the window's value is
        // the line of a bracket.
        let supported = short > 0 && short_before >= SUPPORT && short_after >= SUPPORT;
        if let (true, Some(full_gain), Some([c0, c1, c2])) =
            (supported, full_gain, Self::first_column(short_sums))
        {
            let gain = c0 - full_gain;
            if gain.is_finite() && gain > 0.0 {
                for (w, t) in out.short.iter_mut().zip(&times) {
                    *w = match *t {
                        Some(t) if t > oldest_short => c0 + c1 * t + c2 * t * t,
                        _ => 0.0,
                    };
                }
                out.short_gain = Some(gain);
            }
        }
        Some(())
    }

    /// The first column of the inverse of `[[s0 s1 s2] [s1 s2 s3] [s2 s3
    /// s4]]` by cofactors, when it is positive definite.
    fn first_column([s0, s1, s2, s3, s4]: [f32; 5]) -> Option<[f32; 3]> {
        let cofactors = [s2 * s4 - s3 * s3, s2 * s3 - s1 * s4, s1 * s3 - s2 * s2];
        let det3 = s0 * cofactors[0] + s1 * cofactors[1] + s2 * cofactors[2];
        if det3.is_nan() || det3 <= 0.0 {
            return None;
        }
        Some(cofactors.map(|x| x / det3))
    }

    /// The window's weights from the pass of [`WindowFit::weights`] into
    /// `weights`, with their noise gain where they are the quadratic's (its
    /// inverse normal matrix's first element), none where they are a
    /// bracket's line; `None` when neither is supported.
    fn quadratic(
        times: &[Option<f32>; W],
        sums: [f32; 5],
        (before, after, recent): (usize, usize, usize),
        weights: &mut [f32; W],
    ) -> Option<Option<f32>> {
        // A group whose newest reading is before the instant (its frames
        // lost since) is carried on by its own quadratic, when its recent
        // readings are dense enough to hold its motion.
        let extrapolated = after == 0 && recent >= SUPPORT;
        if !extrapolated && (before < SUPPORT || after < SUPPORT) {
            return Self::bracket(times, weights).map(|()| None);
        }
        let Some([c0, c1, c2]) = Self::first_column(sums) else {
            return Self::bracket(times, weights).map(|()| None);
        };
        let mut gain = 0.0f32;
        for (w, t) in weights.iter_mut().zip(times) {
            *w = match t {
                Some(t) => c0 + c1 * t + c2 * t * t,
                None => 0.0,
            };
            gain += *w * *w;
        }
        let limit = if extrapolated {
            MAX_EXTRAPOLATION_GAIN
        } else {
            MAX_NOISE_GAIN
        };
        if gain.is_finite() && gain <= limit {
            Some(Some(c0))
        } else {
            Self::bracket(times, weights).map(|()| None)
        }
    }

    /// The line between the nearest readings at or before the instant and
    /// at or after it, when they are at most [`MAX_BRACKET`] periods apart,
    /// into `weights`.
    fn bracket(times: &[Option<f32>; W], weights: &mut [f32; W]) -> Option<()> {
        let mut before: Option<(usize, f32)> = None;
        let mut after: Option<(usize, f32)> = None;
        for (k, t) in times.iter().enumerate() {
            let Some(t) = *t else { continue };
            if t <= 0.0 && before.is_none_or(|(_, b)| t > b) {
                before = Some((k, t));
            }
            if t >= 0.0 && after.is_none_or(|(_, a)| t < a) {
                after = Some((k, t));
            }
        }
        let ((b, tb), (a, ta)) = (before?, after?);
        let span = ta - tb;
        if span > f32::from(MAX_BRACKET) * 0.125 {
            return None;
        }
        *weights = [0.0f32; W];
        if span > 0.0 {
            *weights.get_mut(b)? = ta / span;
            *weights.get_mut(a)? = -tb / span;
        } else {
            *weights.get_mut(b)? = 1.0;
        }
        Some(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Half a stored unit, and the `f32` rounding of a fit over 31 samples.
    const TOLERANCE: f32 = 1e-4;

    fn quadratic(k: f32) -> [[f32; 2]; 1] {
        [[0.3 + 0.02 * k - 0.0004 * k * k, -1.0 + 0.05 * k]]
    }

    #[test]
    fn a_quadratic_comes_out_at_the_lag() {
        let mut fit = WindowFit::<1, 2, 11>::new();
        for k in 0..40 {
            fit.push(quadratic(k as f32), [true], 1);
        }
        let out = fit.fit_at(5).expect("a full window supports its middle");
        for (o, w) in out[0].iter().zip(quadratic(34.0)[0]) {
            assert!((o - w).abs() < TOLERANCE, "{o} {w}");
        }
    }

    #[test]
    fn gaps_and_absent_groups_are_left_out_of_the_fit() {
        let mut fit = WindowFit::<2, 2, 11>::new();
        let mut k = 0;
        let mut n = 0;
        while k < 40 {
            let p = if n % 4 == 3 { 2 } else { 1 };
            k += p;
            n += 1;
            let v = quadratic(k as f32)[0];
            // The second group is lost every third sample: a wrong value
            // comes with it, and must not count.
            let there = n % 3 != 0;
            let second = if there { v } else { [2.0, 2.0] };
            fit.push([v, second], [true, there], p as u8);
        }
        let out = fit.fit_at(5).expect("supported");
        let want = quadratic((k - 5) as f32)[0];
        for group in out {
            for (o, w) in group.iter().zip(want) {
                assert!((o - w).abs() < TOLERANCE, "{o} {w}");
            }
        }
    }

    #[test]
    fn a_finger_lost_for_a_few_samples_is_carried_on_by_its_quadratic() {
        let mut fit = WindowFit::<2, 2, 31>::new();
        for k in 0..40 {
            // The second group's frames are lost for the last 5 samples.
            let there = k < 35;
            let v = quadratic(k as f32)[0];
            fit.push([v, if there { v } else { [2.0, 2.0] }], [true, there], 1);
        }
        let out = fit.fit_at(3).expect("carried 3 periods past its reading");
        let want = quadratic(36.0)[0];
        for group in out {
            for (o, w) in group.iter().zip(want) {
                assert!((o - w).abs() < TOLERANCE, "{o} {w}");
            }
        }
    }

    #[test]
    fn a_finger_without_recent_readings_is_not_carried_on() {
        let mut fit = WindowFit::<2, 1, 31>::new();
        for k in 0..40 {
            // The second group came every sample up to 25, then once at 37.
            let there = k < 26 || k == 37;
            fit.push([[0.1], [0.1]], [true, there], 1);
        }
        // At 38 (lag 1) its only reading within 12 periods is the one at 37.
        assert!(fit.fit_at(1).is_none());
    }

    #[test]
    fn the_noise_gain_is_the_documented_one() {
        let gain = |lag: u8| {
            let mut fit = WindowFit::<1, 1, 31>::new();
            fit.hold([[0.0]]);
            let mut weights = Weights {
                full: [0.0; 31],
                short: [0.0; 31],
                short_gain: None,
            };
            fit.weights(0, lag, 0, &mut weights).expect("supported");
            weights.full.iter().map(|w| w * w).sum::<f32>()
        };
        assert!((gain(7) - 0.0597).abs() < 1e-3, "{}", gain(7));
        // At the end the quadratic has one reading after it, so it is not
        // supported: the fit there is that reading alone.
        assert!((gain(0) - 1.0).abs() < 1e-6, "{}", gain(0));
    }

    #[test]
    fn a_short_gap_is_bridged_by_a_line_and_a_long_one_not_at_all() {
        let mut fit = WindowFit::<1, 1, 31>::new();
        for _ in 0..31 {
            fit.push([[0.0]], [true], 1);
        }
        fit.push([[1.0]], [true], 10);
        // 7 periods before the newest: 3 after the last reading before.
        let bridged = fit.fit_at(7).expect("a 10-period gap is bridged");
        assert!((bridged[0][0] - 0.3).abs() < TOLERANCE, "{bridged:?}");
        fit.push([[2.0]], [true], 25);
        assert!(fit.fit_at(7).is_none());
    }

    #[test]
    fn a_held_window_is_its_value_and_an_empty_one_has_no_fit() {
        let mut fit = WindowFit::<2, 1, 11>::new();
        assert!(fit.fit_at(5).is_none());
        fit.hold([[3.0], [-1.5]]);
        let held = fit.fit_at(5).expect("supported");
        assert!((held[0][0] - 3.0).abs() < TOLERANCE && (held[1][0] + 1.5).abs() < TOLERANCE);
        // A reading that is not finite, or beyond what a slot holds, is
        // absent: the fit is the held value still.
        fit.push([[3.0], [f32::NAN]], [true, true], 1);
        fit.push([[3.0], [4.0]], [true, true], 1);
        let fit = fit.fit_at(5).expect("supported");
        assert!((fit[1][0] + 1.5).abs() < TOLERANCE, "{fit:?}");
    }

    /// A minimum-jerk turn of half a radian in `samples` periods, at
    /// sample `k` (the grasp scenarios' time law).
    fn minimum_jerk(k: f32, samples: f32) -> f32 {
        let s = (k / samples).clamp(0.0, 1.0);
        0.5 * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
    }

    const TEST: BiasTest = BiasTest {
        samples: 15,
        noise_variance: 1.3e-3 * 1.3e-3,
        sigmas: 3.0,
    };

    #[test]
    fn the_bias_test_leaves_a_slow_motion_to_the_whole_window() {
        // The grasp scenarios' pace: half a radian in 150 samples. The
        // whole window's quadratic misses it by far less than the noise,
        // so the test takes nothing from the short fit: bit for bit.
        let mut fit = WindowFit::<3, 4, 31>::new();
        for k in 0..120 {
            let q = minimum_jerk(k as f32, 150.0);
            fit.push([[q; 4]; 3], [true; 3], 1);
            let (Some(whole), Some(tested)) = (fit.fit_at(7), fit.fit_tested(7, &TEST)) else {
                continue;
            };
            assert_eq!(whole, tested, "sample {k}");
        }
    }

    #[test]
    fn the_bias_test_follows_a_fast_motion_with_the_newest_samples() {
        // Half a radian in 45 samples (0.9 s at 50 Hz): the whole window's
        // quadratic lags the turn's jerk by several milliradians, the
        // short one's by less, and the test takes it.
        let mut fit = WindowFit::<3, 4, 31>::new();
        let (mut worst_whole, mut worst_tested) = (0.0f32, 0.0f32);
        for k in 0..80 {
            let q = minimum_jerk(k as f32, 45.0);
            fit.push([[q; 4]; 3], [true; 3], 1);
            let (Some(whole), Some(tested)) = (fit.fit_at(7), fit.fit_tested(7, &TEST)) else {
                continue;
            };
            let truth = minimum_jerk((k - 7) as f32, 45.0);
            worst_whole = worst_whole.max((whole[1][2] - truth).abs());
            worst_tested = worst_tested.max((tested[1][2] - truth).abs());
        }
        assert!(worst_whole > 3e-3, "{worst_whole}");
        assert!(
            worst_tested < 0.5 * worst_whole,
            "{worst_tested} {worst_whole}"
        );
    }

    #[test]
    fn the_bias_test_follows_a_fast_motion_when_the_fingers_were_read_apart() {
        // The fast turn of the test above with frames lost: the index's
        // every fourth, the middle's every fifth, each finger's weights its
        // own. The test is made on each and still takes the short fits.
        let mut fit = WindowFit::<3, 4, 31>::new();
        let (mut worst_whole, mut worst_tested) = (0.0f32, 0.0f32);
        for k in 0..80 {
            let q = minimum_jerk(k as f32, 45.0);
            fit.push([[q; 4]; 3], [true, k % 4 != 1, k % 5 != 2], 1);
            let (Some(whole), Some(tested)) = (fit.fit_at(7), fit.fit_tested(7, &TEST)) else {
                continue;
            };
            let truth = minimum_jerk((k - 7) as f32, 45.0);
            for (w, t) in whole.iter().zip(&tested) {
                worst_whole = worst_whole.max((w[2] - truth).abs());
                worst_tested = worst_tested.max((t[2] - truth).abs());
            }
        }
        assert!(worst_whole > 3e-3, "{worst_whole}");
        assert!(
            worst_tested < 0.5 * worst_whole,
            "{worst_tested} {worst_whole}"
        );
    }

    #[test]
    fn the_difference_gain_is_the_difference_of_the_fits_gains() {
        // `sum (s - w)^2 = c0_short - c0` (WindowFit::weights) over windows
        // with lost samples and lost frames, against the sum itself.
        let mut fit = WindowFit::<2, 1, 31>::new();
        let mut state = 0x2545_f491_u32;
        let mut draw = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        let mut checked = 0;
        for _ in 0..400 {
            let there = [draw() % 10 < 8, draw() % 10 < 6];
            let periods = if draw() % 6 == 0 { 2 } else { 1 };
            fit.push([[0.0], [0.0]], there, periods);
            for (g, lag) in [(0, 7), (1, 7), (0, 5), (1, 4)] {
                let mut weights = Weights {
                    full: [0.0; 31],
                    short: [0.0; 31],
                    short_gain: None,
                };
                let (Some(()), Some(gain)) =
                    (fit.weights(g, lag, 15, &mut weights), weights.short_gain)
                else {
                    continue;
                };
                let sum: f32 = (weights.full.iter().zip(&weights.short))
                    .map(|(w, s)| (s - w) * (s - w))
                    .sum();
                assert!(gain > 0.0, "{gain}");
                assert!((gain - sum).abs() <= 1e-4 * sum.abs(), "{gain} {sum}");
                checked += 1;
            }
        }
        assert!(checked > 500, "{checked}");
    }

    #[test]
    fn the_bias_test_survives_hostile_settings() {
        let mut fit = WindowFit::<3, 4, 31>::new();
        for k in 0..40 {
            fit.push([[minimum_jerk(k as f32, 45.0); 4]; 3], [true; 3], 1);
        }
        for test in [
            BiasTest {
                noise_variance: f32::NAN,
                ..TEST
            },
            BiasTest {
                noise_variance: f32::INFINITY,
                ..TEST
            },
            BiasTest {
                noise_variance: 0.0,
                ..TEST
            },
            BiasTest { samples: 0, ..TEST },
            BiasTest { samples: 2, ..TEST },
            BiasTest {
                samples: 255,
                ..TEST
            },
            BiasTest {
                sigmas: -1.0,
                ..TEST
            },
        ] {
            let out = fit.fit_tested(7, &test).expect("supported");
            assert!(
                out.iter().flatten().all(|v| v.is_finite()),
                "{test:?}: {out:?}"
            );
        }
    }
}
