//! The virtual operator and the exoskeleton's potentiometers: true joint
//! angles over time, and the 12-bit counts they read as, with noise.

use crate::files::hand::Hand;
use crate::files::scenario::{Motion, Scenario};
use handctl_core::wire::{CHANNELS, COUNTS_MAX, JOINTS_PER_FINGER};

/// SplitMix64: a small, fast generator whose sequence is fixed by its seed
/// on every platform, so a scenario's noise is reproducible.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    pub fn next_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// Standard normal, by the Box-Muller transform.
    pub fn next_gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.next_unit(), self.next_unit());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// True joint angles, in degrees, channel order.
pub fn true_angles(scenario: &Scenario, t_s: f64) -> [f64; CHANNELS] {
    core::array::from_fn(|channel| {
        let Some(joint) = scenario.hand.joint(channel) else {
            return 0.0;
        };
        let progress = match scenario.motion {
            Motion::Hold => 0.0,
            Motion::OpenClose {
                period_s,
                finger_lag_s,
                joint_lag_s,
            } => {
                let finger = (channel / JOINTS_PER_FINGER) as f64;
                let index = (channel % JOINTS_PER_FINGER) as f64;
                let local = t_s - finger * finger_lag_s - index * joint_lag_s;
                if local <= 0.0 {
                    0.0
                } else {
                    (1.0 - (std::f64::consts::TAU * local / period_s).cos()) / 2.0
                }
            }
        };
        joint.open_deg + (joint.closed_deg - joint.open_deg) * progress
    })
}

/// What the potentiometers read for `angles`: the sensor model plus
/// Gaussian noise of `noise_rms` counts, rounded and clamped to 12 bits.
pub fn read_counts(
    hand: &Hand,
    angles: &[f64; CHANNELS],
    noise_rms: f64,
    rng: &mut SplitMix64,
) -> [u16; CHANNELS] {
    core::array::from_fn(|channel| {
        let Some(sensor) = hand.sensor(channel) else {
            return 0;
        };
        let ideal = sensor.counts_for(angles.get(channel).copied().unwrap_or(0.0));
        let noisy = ideal + noise_rms * rng.next_gaussian();
        noisy.round().clamp(0.0, f64::from(COUNTS_MAX)) as u16
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_noise_and_unit_variance() {
        let mut a = SplitMix64::new(9);
        let mut b = SplitMix64::new(9);
        let xs: Vec<f64> = (0..20_000).map(|_| a.next_gaussian()).collect();
        assert!(xs.iter().all(|&x| x == b.next_gaussian()));
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }

    #[test]
    fn motion_starts_open_and_is_closed_at_half_period() {
        let scenario = Scenario::builtin().unwrap();
        let open = true_angles(&scenario, 0.0);
        assert!(
            open.iter()
                .zip(0..)
                .all(|(a, c)| *a == scenario.hand.joint(c).unwrap().open_deg)
        );
        // The ring's last joint lags 3 * 0.08 + 3 * 0.04 s: at 1.36 s it is closed.
        let closed = true_angles(&scenario, 1.0 + 0.36);
        assert!((closed[15] - scenario.hand.joint(15).unwrap().closed_deg).abs() < 1e-9);
    }
}
