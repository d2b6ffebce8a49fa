//! Which potentiometer frames a lossy stream loses.
//!
//! A CAN bus loses frames alone (a bit error, an overrun) or in runs (a
//! connector that bounces, a burst of interference, a node's bus-off and
//! its recovery). [`FrameLoss`] is either: each frame lost on its own with
//! the probability `P` (`handctl sim --loss P`), or, given a mean burst
//! length `L` (`--burst L`), the two-state model of Gilbert and Elliott, a
//! frame lost while the stream is in a burst: a burst begins after a
//! delivered frame with probability `a = P / (L (1 - P))` and goes on after
//! a lost one with probability `1 - 1 / L`, so that bursts last `L` frames
//! on average (geometrically distributed) and the fraction lost in the long
//! run is `a / (a + 1 / L) = P`. That needs `a <= 1`, a loss of at most
//! `L / (L + 1)`. Independent losses come in runs of `1 / (1 - P)` frames
//! on average (1.11, 1.43 and 2 at 10, 30 and 50 %), and the model with
//! that `L` is theirs; a shorter `L` spreads the losses more evenly than
//! chance (1: never two in a row), a longer one bunches them.
//!
//! Either draws one number a frame from its own generator, so a run is the
//! same for the same seed, and a stream of independent losses is the one
//! the runs drew before bursts existed.

use crate::exoskeleton::SplitMix64;

/// A lossy stream's draws (module docs).
#[derive(Clone, Debug)]
pub struct FrameLoss {
    probability: f64,
    /// The probability that a burst goes on after a lost frame (the loss's
    /// own for independent losses).
    keep: f64,
    /// The probability that a burst begins after a delivered frame.
    begin: f64,
    in_burst: bool,
    draws: SplitMix64,
}

/// A loss that no stream of frames has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LossError {
    /// The probability is not within 0 to 1.
    Probability(f64),
    /// The mean burst length is not a finite number of at least one frame.
    BurstLength(f64),
    /// Bursts of this mean length cannot lose this much: at most
    /// `L / (L + 1)` of the frames (the third field).
    TooMuchForBursts(f64, f64, f64),
}

impl core::fmt::Display for LossError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            LossError::Probability(p) => {
                write!(f, "a frame loss of {p} is not a probability (0 to 1)")
            }
            LossError::BurstLength(l) => {
                write!(
                    f,
                    "a mean burst length of {l} frames is not a finite number of at least 1"
                )
            }
            LossError::TooMuchForBursts(p, l, most) => write!(
                f,
                "bursts of {l} frames on average lose at most {most:.3} of the frames (L / (L + 1)), not {p}"
            ),
        }
    }
}

impl std::error::Error for LossError {}

impl FrameLoss {
    /// Frames lost with `probability` in the long run, in bursts of
    /// `mean_burst` frames on average (`None`: each frame on its own),
    /// drawn from `seed`.
    pub fn new(probability: f64, mean_burst: Option<f64>, seed: u64) -> Result<Self, LossError> {
        if !(0.0..=1.0).contains(&probability) {
            return Err(LossError::Probability(probability));
        }
        let (keep, begin) = if let Some(mean_burst) = mean_burst {
            if !mean_burst.is_finite() || mean_burst < 1.0 {
                return Err(LossError::BurstLength(mean_burst));
            }
            let most = mean_burst / (mean_burst + 1.0);
            if probability > most {
                return Err(LossError::TooMuchForBursts(probability, mean_burst, most));
            }
            (
                1.0 - 1.0 / mean_burst,
                probability / (mean_burst * (1.0 - probability)),
            )
        } else {
            // Each frame on its own: the same probability after a lost
            // frame as after a delivered one.
            (probability, probability)
        };
        Ok(FrameLoss {
            probability,
            keep,
            begin,
            in_burst: false,
            draws: SplitMix64::new(seed),
        })
    }

    /// The fraction of frames lost in the long run.
    pub fn probability(&self) -> f64 {
        self.probability
    }

    /// Whether the next frame is lost.
    pub fn lose(&mut self) -> bool {
        let draw = self.draws.next_unit();
        self.in_burst = if self.in_burst {
            draw < self.keep
        } else {
            draw < self.begin
        };
        self.in_burst
    }

    /// Loses no frame from now on (the run's last sample).
    pub fn stop(&mut self) {
        self.probability = 0.0;
        self.keep = 0.0;
        self.begin = 0.0;
        self.in_burst = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The losses' fraction, and their runs' count and mean length.
    fn statistics(loss: &mut FrameLoss, frames: usize) -> (f64, usize, f64) {
        let (mut lost, mut runs, mut previous) = (0usize, 0usize, false);
        for _ in 0..frames {
            let now = loss.lose();
            lost += usize::from(now);
            runs += usize::from(now && !previous);
            previous = now;
        }
        (
            lost as f64 / frames as f64,
            runs,
            lost as f64 / runs.max(1) as f64,
        )
    }

    #[test]
    fn independent_losses_are_the_draws_below_the_probability() {
        let mut loss = FrameLoss::new(0.3, None, 7).unwrap();
        let mut draws = SplitMix64::new(7);
        for _ in 0..10_000 {
            assert_eq!(loss.lose(), draws.next_unit() < 0.3);
        }
    }

    #[test]
    fn bursts_lose_the_fraction_in_runs_of_the_mean_length() {
        // 400 000 frames: the fraction's standard error is below 0.004 for
        // bursts of 8 (about 15 000 runs), the mean length's below 0.1.
        for (p, l) in [(0.1, 2.0), (0.3, 8.0), (0.5, 4.0), (0.5, 20.0), (0.3, 1.0)] {
            let mut loss = FrameLoss::new(p, Some(l), 11).unwrap();
            let (fraction, runs, mean) = statistics(&mut loss, 400_000);
            assert!(
                (fraction - p).abs() < 0.02,
                "{p} in bursts of {l}: {fraction}"
            );
            assert!(
                (mean - l).abs() < 0.05 * l,
                "{p} in bursts of {l}: runs of {mean}"
            );
            assert!(runs > 0);
        }
        // Independent losses: runs of 1 / (1 - p).
        for p in [0.1, 0.3, 0.5] {
            let mut loss = FrameLoss::new(p, None, 13).unwrap();
            let (fraction, _, mean) = statistics(&mut loss, 400_000);
            assert!((fraction - p).abs() < 0.01, "{p}: {fraction}");
            let l = 1.0 / (1.0 - p);
            assert!((mean - l).abs() < 0.03 * l, "{p}: runs of {mean}, not {l}");
        }
    }

    #[test]
    fn independent_losses_are_the_bursts_of_their_own_mean_length() {
        for p in [0.1, 0.3, 0.5] {
            let (mut alone, mut bursts) = (
                FrameLoss::new(p, None, 5).unwrap(),
                FrameLoss::new(p, Some(1.0 / (1.0 - p)), 5).unwrap(),
            );
            let same = (0..10_000)
                .filter(|_| alone.lose() == bursts.lose())
                .count();
            // The same draws, the same thresholds up to rounding.
            assert!(same >= 9_990, "{p}: {same}");
        }
    }

    #[test]
    fn a_loss_that_bursts_cannot_have_is_refused() {
        assert_eq!(
            FrameLoss::new(0.7, Some(2.0), 1).unwrap_err(),
            LossError::TooMuchForBursts(0.7, 2.0, 2.0 / 3.0)
        );
        assert!(FrameLoss::new(2.0 / 3.0, Some(2.0), 1).is_ok());
        assert_eq!(
            FrameLoss::new(1.5, None, 1).unwrap_err(),
            LossError::Probability(1.5)
        );
        assert!(matches!(
            FrameLoss::new(f64::NAN, None, 1),
            Err(LossError::Probability(_))
        ));
        assert_eq!(
            FrameLoss::new(0.1, Some(0.5), 1).unwrap_err(),
            LossError::BurstLength(0.5)
        );
        assert!(matches!(
            FrameLoss::new(0.1, Some(f64::INFINITY), 1),
            Err(LossError::BurstLength(_))
        ));
        // Every frame lost: independent losses of 1 are allowed.
        let mut all = FrameLoss::new(1.0, None, 1).unwrap();
        assert!((0..100).all(|_| all.lose()));
        // Bursts of one frame never lose two in a row.
        let mut spread = FrameLoss::new(0.4, Some(1.0), 2).unwrap();
        let mut previous = false;
        for _ in 0..10_000 {
            let now = spread.lose();
            assert!(!(now && previous));
            previous = now;
        }
    }

    #[test]
    fn a_stopped_stream_loses_nothing() {
        let mut loss = FrameLoss::new(0.5, Some(20.0), 3).unwrap();
        while !loss.lose() {}
        loss.stop();
        assert!((0..1000).all(|_| !loss.lose()));
        assert_eq!(loss.probability(), 0.0);
    }
}
