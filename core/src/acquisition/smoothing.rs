//! An alpha-beta (constant-velocity) filter over the calibrated joint
//! angles, for the object tracker.
//!
//! Potentiometer noise is white from sample to sample, while a hand moving
//! an object changes its joint angles smoothly at 50 Hz. The tracker turns
//! reading noise into pose noise with a gain of several (the tilt of a
//! cylinder held by three fingertips is fixed only by the rolling
//! constraints, docs/kinematics.md), so the readings are smoothed first.
//!
//! Per channel, with prediction `p = x + v` (per sample):
//!
//! ```text
//! r = z - p;   x <- p + alpha r;   v <- v + beta r
//! ```
//!
//! **Noise**: in steady state the variance of `x` is `VRF` times that of the
//! readings, `VRF = (2 alpha^2 + 2 beta - 3 alpha beta) / (alpha (4 - 2 alpha
//! - beta))`; [`AlphaBeta::TRACKING`] (`alpha = 0.25`, `beta = 0.035`) gives
//! `VRF = 0.17`, a standard deviation 0.41 times the readings'.
//! **Lag**: none for a constant velocity; for a constant acceleration `a`
//! (per sample squared) a steady error `a (1 - alpha) / beta`, 21 `a`.
//! The first reading initialises `x` (and `v = 0`).

use crate::real::Real;

/// Gains of an alpha-beta filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AlphaBeta {
    /// Position gain, in (0, 1].
    pub alpha: f32,
    /// Velocity gain, in [0, 2): `beta = 0` is exponential smoothing.
    pub beta: f32,
}

impl AlphaBeta {
    /// The tracker's gains (see the module documentation).
    pub const TRACKING: AlphaBeta = AlphaBeta {
        alpha: 0.25,
        beta: 0.035,
    };

    /// No smoothing: the output is the reading.
    pub const PASS_THROUGH: AlphaBeta = AlphaBeta {
        alpha: 1.0,
        beta: 0.0,
    };

    /// The steady-state variance reduction factor (module documentation).
    pub fn variance_reduction(self) -> f32 {
        let (a, b) = (self.alpha, self.beta);
        (2.0 * a * a + 2.0 * b - 3.0 * a * b) / (a * (4.0 - 2.0 * a - b))
    }
}

/// `N` channels filtered alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smoother<T: Real, const N: usize> {
    gains: AlphaBeta,
    value: [T; N],
    rate: [T; N],
    primed: bool,
}

impl<T: Real, const N: usize> Smoother<T, N> {
    /// A filter that starts at its first reading.
    pub fn new(gains: AlphaBeta) -> Self {
        Smoother {
            gains,
            value: [T::zero(); N],
            rate: [T::zero(); N],
            primed: false,
        }
    }

    /// Forgets the state: the next reading starts again.
    pub fn reset(&mut self) {
        self.primed = false;
    }

    /// Takes one sample of every channel and returns the estimates.
    /// Non-finite readings leave their channel's estimate unchanged.
    pub fn update(&mut self, reading: [T; N]) -> [T; N] {
        self.update_after(reading, 1)
    }

    /// [`Smoother::update`] with the reading `periods` sample periods after
    /// the last one (samples were lost in between): the prediction runs
    /// over the whole gap, the reading's weight is what `periods` updates
    /// would have given it (`1 - (1 - alpha)^periods`: a long gap trusts
    /// the reading, whose prediction has drifted), and the rate's
    /// correction is per period. `0` is taken as 1; 1 is
    /// [`Smoother::update`] exactly.
    pub fn update_after(&mut self, reading: [T; N], periods: u8) -> [T; N] {
        // Over a gap of p periods the prediction has drifted as if p
        // corrections had been missed: the reading is trusted as p steps
        // of the filter would have trusted it, 1 - (1 - alpha)^p.
        let p = periods.max(1);
        let alpha = T::of(f64::from(self.gains.alpha));
        let alpha = if p == 1 {
            alpha
        } else {
            let mut keep = T::one();
            for _ in 0..p {
                keep *= T::one() - alpha;
            }
            T::one() - keep
        };
        let periods = T::of(f64::from(p));
        let beta = T::of(f64::from(self.gains.beta)) / periods;
        for ((x, v), z) in self.value.iter_mut().zip(&mut self.rate).zip(reading) {
            if !z.is_finite() {
                continue;
            }
            if !self.primed {
                *x = z;
                *v = T::zero();
                continue;
            }
            let predicted = *x + *v * periods;
            let r = z - predicted;
            *x = predicted + alpha * r;
            *v += beta * r;
        }
        self.primed = true;
        self.value
    }

    /// The current estimates.
    pub fn value(&self) -> [T; N] {
        self.value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_is_followed_without_lag_and_noise_is_reduced() {
        let mut ramp = Smoother::<f64, 1>::new(AlphaBeta::TRACKING);
        let mut out = 0.0;
        for k in 0..400 {
            out = ramp.update([0.01 * f64::from(k)])[0];
        }
        assert!((out - 3.99).abs() < 1e-6, "{out}");

        // A deterministic pseudo-noise of unit variance: the output's
        // variance is about VRF.
        let mut still = Smoother::<f64, 1>::new(AlphaBeta::TRACKING);
        let mut state = 12345u64;
        let (mut sum, mut n) = (0.0, 0.0);
        for k in 0..20000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            let z = (u - 0.5) * 12f64.square_root();
            let x = still.update([z])[0];
            if k > 200 {
                sum += x * x;
                n += 1.0;
            }
        }
        let vrf = f64::from(AlphaBeta::TRACKING.variance_reduction());
        assert!((sum / n - vrf).abs() < 0.2 * vrf, "{} vs {vrf}", sum / n);
    }

    #[test]
    fn a_gap_is_predicted_over_and_its_reading_trusted_as_the_missed_updates_would() {
        let gains = AlphaBeta::TRACKING;
        // One period: exactly `update`.
        let (mut a, mut b) = (
            Smoother::<f64, 1>::new(gains),
            Smoother::<f64, 1>::new(gains),
        );
        for k in 0..50 {
            let z = [0.3 * f64::from(k) + f64::from(k % 3)];
            assert_eq!(a.update(z), b.update_after(z, 1));
        }
        // A ramp of 0.5 a period, then three periods lost: the prediction
        // runs over the gap, so a reading on the ramp leaves no error.
        let mut ramp = Smoother::<f64, 1>::new(gains);
        for k in 0..300 {
            ramp.update([0.5 * f64::from(k)]);
        }
        let after = ramp.update_after([0.5 * 302.0], 3)[0];
        assert!((after - 151.0).abs() <= 1e-9, "{after}");
        // A step of 1 after a gap of p periods: the estimate moves by
        // 1 - (1 - alpha)^p of it.
        for p in [1u8, 2, 5, 40] {
            let mut still = Smoother::<f64, 1>::new(gains);
            still.update([0.0]);
            let moved = still.update_after([1.0], p)[0];
            let expected = 1.0 - (1.0 - f64::from(gains.alpha)).powi(i32::from(p));
            assert!(
                (moved - expected).abs() <= 1e-6,
                "p {p}: {moved} vs {expected}"
            );
        }
        // Zero periods is one.
        let (mut a, mut b) = (
            Smoother::<f32, 1>::new(gains),
            Smoother::<f32, 1>::new(gains),
        );
        a.update([0.0]);
        b.update([0.0]);
        assert_eq!(a.update_after([1.0], 0), b.update([1.0]));
    }

    #[test]
    fn non_finite_readings_are_skipped() {
        let mut s = Smoother::<f32, 2>::new(AlphaBeta::PASS_THROUGH);
        s.update([1.0, 2.0]);
        assert_eq!(s.update([f32::NAN, 3.0]), [1.0, 3.0]);
    }
}
