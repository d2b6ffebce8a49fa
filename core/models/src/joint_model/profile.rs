//! Inter-finger coordination (seed 000, section 3, Fig. 7-8): a radius
//! profile `R(t)` per finger, and onset delays that start the MCP, PIP and
//! DIP joints one after the other.
//!
//! Joint `j` of a finger follows `R(t - d_j)`: with `d = (0, 40, 80) ms`
//! the MCP leads and the DIP follows, the order of a natural flexion.
//! Several fingers run at once, each with its own profile and radius, to
//! form shapes such as Fig. 7.

use super::wrap::{Bend, ModelError, Phalanges, WrapFinger};
use crate::posture::JointAngle;
use crate::real::Real;
use crate::time::Duration;
pub use crate::wire::ProfileShape;
use crate::wire::{FINGERS, JOINTS_PER_FINGER};

/// The shapes' fraction of the way, in the models' float types.
pub trait ShapeProgress {
    /// `s(tau)`, `tau` clamped to `[0, 1]`.
    fn progress<T: Real>(self, tau: T) -> T;
}

impl ShapeProgress for ProfileShape {
    fn progress<T: Real>(self, tau: T) -> T {
        let tau = tau.clamp(T::zero(), T::one());
        match self {
            ProfileShape::Linear => tau,
            ProfileShape::MinimumJerk => {
                let t3 = tau * tau * tau;
                t3 * (T::of(10.0) + tau * (T::of(-15.0) + tau * T::of(6.0)))
            }
            ProfileShape::Hyperbolic => {
                let k = T::of(Self::HYPERBOLA_K);
                (T::one() + k) * tau / (T::one() + k * tau)
            }
        }
    }
}

/// Up to 16 `(time, R)` breakpoints, linear in between, for profiles that
/// no formula describes (e.g. recorded or planned).
pub const TABLE_CAPACITY: usize = 16;

/// A radius profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RProfile<T> {
    /// From `r_start` to `r_end` over `duration` with a [`ProfileShape`].
    Shaped {
        /// The shape.
        shape: ProfileShape,
        /// R at t = 0.
        r_start: T,
        /// R from `duration` on.
        r_end: T,
        /// Length of the motion.
        duration: Duration,
    },
    /// Piecewise linear through breakpoints (times ascending).
    Table {
        /// `(t, R)` pairs; only the first `len` are used.
        points: [(Duration, T); TABLE_CAPACITY],
        /// Breakpoints in use (at least 1).
        len: usize,
    },
}

impl<T: Real> RProfile<T> {
    /// A piecewise-linear profile; `None` when empty, longer than 16 or not
    /// ascending in time.
    pub fn table(breakpoints: &[(Duration, T)]) -> Option<Self> {
        if breakpoints.is_empty()
            || breakpoints
                .windows(2)
                .any(|w| matches!(w, [a, b] if a.0 > b.0))
        {
            return None;
        }
        let mut points = [(Duration::ZERO, T::zero()); TABLE_CAPACITY];
        points
            .get_mut(..breakpoints.len())?
            .copy_from_slice(breakpoints);
        Some(RProfile::Table {
            points,
            len: breakpoints.len(),
        })
    }

    /// Every radius the profile passes through lies in `[lo, hi]`.
    pub fn bounds(&self) -> (T, T) {
        match self {
            RProfile::Shaped { r_start, r_end, .. } => (r_start.min(*r_end), r_start.max(*r_end)),
            RProfile::Table { points, len } => points.iter().take(*len).fold(
                (T::max_value().unwrap_or_else(T::one), T::zero()),
                |(lo, hi), p| (lo.min(p.1), hi.max(p.1)),
            ),
        }
    }

    /// Total length of the motion.
    pub fn duration(&self) -> Duration {
        match self {
            RProfile::Shaped { duration, .. } => *duration,
            RProfile::Table { points, len } => points
                .get(len.saturating_sub(1))
                .map_or(Duration::ZERO, |p| p.0),
        }
    }

    /// `R` at `elapsed` after the start (constant outside the motion).
    pub fn radius_at(&self, elapsed: Duration) -> T {
        match *self {
            RProfile::Shaped {
                shape,
                r_start,
                r_end,
                duration,
            } => {
                let tau = if duration.total_micros() == 0 {
                    T::one()
                } else {
                    T::ratio(elapsed.total_micros(), duration.total_micros())
                };
                r_start + (r_end - r_start) * shape.progress(tau)
            }
            RProfile::Table { points, len } => {
                let used = points.get(..len).unwrap_or(&[]);
                let mut previous = match used.first() {
                    Some(first) if elapsed > first.0 => *first,
                    Some(first) => return first.1,
                    None => return T::zero(),
                };
                for &point in used.iter().skip(1) {
                    if elapsed <= point.0 {
                        let span = point.0.total_micros() - previous.0.total_micros();
                        let into = elapsed.total_micros() - previous.0.total_micros();
                        let w = if span > 0 {
                            T::ratio(into, span)
                        } else {
                            T::one()
                        };
                        return previous.1 + (point.1 - previous.1) * w;
                    }
                    previous = point;
                }
                previous.1
            }
        }
    }
}

/// The controller's hand for the wrap model: four fingers (thumb first),
/// each with its onset delays and the radius it rests at without a profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrapHandModel<T> {
    /// Thumb, index, middle, ring.
    pub fingers: [WrapFinger<T>; FINGERS],
    /// Onset delay of each joint (MCP, PIP, DIP) after the profile starts.
    pub delays: [Duration; 3],
    /// Radius commanded before any profile (a nearly open hand).
    pub r_rest: T,
}

impl<T: Real> WrapHandModel<T> {
    /// The case-study hand of seed 000, section 4: its thumb, and its index
    /// finger for index, middle and ring (the text gives no other finger of
    /// that hand). Delays 0, 40, 80 ms; rest radius 200 mm.
    pub fn case_study() -> Result<Self, ModelError> {
        let p = |t: [f64; 4], l: [f64; 3]| Phalanges {
            thickness: t.map(T::of),
            length: l.map(T::of),
        };
        let index = WrapFinger::new(p([15.1, 13.1, 9.4, 4.9], [45.4, 22.9, 17.6]), Bend::Flexion)?;
        let thumb = WrapFinger::new(
            p([17.4, 10.2, 2.9, 2.9], [62.9, 36.5, 14.9]),
            Bend::Mirrored,
        )?;
        Ok(WrapHandModel {
            fingers: [thumb, index, index, index],
            delays: [
                Duration::ZERO,
                Duration::from_millis(40),
                Duration::from_millis(80),
            ],
            r_rest: T::of(200.0),
        })
    }

    /// The four wire joints of finger `finger` when joint `j` sees radius
    /// `radii[j]`. Long fingers: (MCP, abduction = 0, PIP, DIP); the thumb
    /// (abduction first on the LMS hand): (abduction = 0, eq. 9's three).
    pub fn wire_angles(
        &self,
        finger: usize,
        radii: [T; 3],
    ) -> Result<[JointAngle; JOINTS_PER_FINGER], ModelError> {
        let model = self
            .fingers
            .get(finger)
            .ok_or(ModelError::InvalidGeometry {
                what: "finger index",
            })?;
        let mut theta = [T::zero(); 3];
        for (j, (out, r)) in theta.iter_mut().zip(radii).enumerate() {
            let angles = model.angles(r)?;
            *out = angles.get(j).copied().unwrap_or_else(T::zero);
        }
        let mdeg = |rad: T| {
            JointAngle::from_millidegrees(
                (rad * T::of(180_000.0) / T::pi())
                    .round()
                    .to_i32_saturating(),
            )
        };
        let [a, b, c] = theta.map(mdeg);
        Ok(if finger == 0 {
            [JointAngle::ZERO, a, b, c]
        } else {
            [a, JointAngle::ZERO, b, c]
        })
    }

    /// The radii joint by joint at `elapsed` after `profile` started.
    pub fn radii_at(&self, profile: &RProfile<T>, elapsed: Duration) -> [T; 3] {
        self.delays.map(|d| {
            let local =
                Duration::from_micros(elapsed.total_micros().saturating_sub(d.total_micros()));
            profile.radius_at(local)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_start_at_zero_and_end_at_one() {
        for shape in [
            ProfileShape::Linear,
            ProfileShape::MinimumJerk,
            ProfileShape::Hyperbolic,
        ] {
            assert!(shape.progress(0.0f64).abs() < 1e-15);
            assert!((shape.progress(1.0f64) - 1.0).abs() < 1e-15);
            assert!((shape.progress(2.0f64) - 1.0).abs() < 1e-15, "clamped");
            assert_eq!(ProfileShape::from_code(shape.code()), Some(shape));
        }
        // Minimum jerk is symmetric about the midpoint.
        assert!((ProfileShape::MinimumJerk.progress(0.5f64) - 0.5).abs() < 1e-15);
        assert!(ProfileShape::Hyperbolic.progress(0.5f64) > 0.75);
    }

    #[test]
    fn table_profiles_interpolate_and_hold() {
        let ms = Duration::from_millis;
        let p = RProfile::table(&[(ms(0), 200.0f64), (ms(100), 100.0), (ms(300), 40.0)]).unwrap();
        assert_eq!(p.radius_at(ms(0)), 200.0);
        assert!((p.radius_at(ms(50)) - 150.0).abs() < 1e-12);
        assert!((p.radius_at(ms(200)) - 70.0).abs() < 1e-12);
        assert_eq!(p.radius_at(ms(900)), 40.0);
        assert_eq!(p.bounds(), (40.0, 200.0));
        assert!(RProfile::<f64>::table(&[(ms(5), 1.0), (ms(1), 2.0)]).is_none());
    }

    #[test]
    fn joints_start_in_sequence() {
        let hand = WrapHandModel::<f64>::case_study().unwrap();
        let profile = RProfile::Shaped {
            shape: ProfileShape::Linear,
            r_start: 200.0,
            r_end: 30.0,
            duration: Duration::from_millis(1000),
        };
        let radii = hand.radii_at(&profile, Duration::from_millis(60));
        assert!(radii[0] < radii[1] && radii[1] == 200.0 - 170.0 * 0.02 && radii[2] == 200.0);
    }
}
