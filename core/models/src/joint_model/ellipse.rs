//! The elliptic cross-section (seed 000, section 2.2, Fig. 2-4): the finger
//! wraps a virtual cylindroid whose cross-section is an ellipse with semi-axes
//! `a` (along the palm) and `b` (along its normal).
//!
//! Joint `k` lies on the offset curve at normal distance `t_k` outside the
//! ellipse: `Q_t(phi) = C + (a cos phi, b sin phi) + t n(phi)`, with `n` the
//! outward unit normal `(b cos phi, a sin phi) / |(b cos phi, a sin phi)|`.
//! As in the circle model, the MCP joint is the origin and the ellipse centre
//! `C = (0, b + t0)` lies on the palm normal through it, so `P0 = Q_t0(-pi/2)`.
//! Each next joint is the first point of its offset curve, going round the
//! ellipse, at distance `L_k` from the previous one: a scalar equation in
//! `phi` solved by a safeguarded secant (Illinois) iteration inside a sign
//! bracket, to `PHI_TOLERANCE`. With `a = b = R` the offset curves are the
//! circles of radius `R + t_k` and the chain is the wrap model's (property
//! test: 1e-9 in f64).
//!
//! Holding the eccentricity `e = sqrt(1 - b^2 / a^2)` constant, `a` alone
//! drives the posture ([`EllipticFinger::posture_eccentric`]), as the seed
//! does with `e = 0.6` in Fig. 4.

use super::wrap::{ModelError, Phalanges};
use crate::real::{Point, Real};

/// The largest semi-axis, as a multiple of the finger's length `L1 + L2 +
/// L3`. Each joint's ellipse parameter is found to [`PHI_TOLERANCE`], so a
/// joint is placed to about `a * PHI_TOLERANCE`: at this ratio 1e-7 of the
/// finger's length. Beyond it the posture would be rounding; a larger axis
/// is [`ModelError::ROutOfRange`]. (The circular model,
/// [`super::WrapFinger`], has no such limit.)
pub const MAX_AXIS_RATIO: f64 = 1e6;

/// Iterations of the root search per joint, at most.
pub const MAX_ITERATIONS: u32 = 200;

/// Why an elliptic chain could not be solved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EllipseError {
    /// Bad geometry or axes (non-positive, not finite).
    Model(ModelError),
    /// The next joint cannot be placed: no point of its offset curve within
    /// half a turn lies at the link's length (the link is too short for the
    /// thickness step, or the ellipse too small).
    NoSolution {
        /// The joint (1 to 3).
        joint: u8,
    },
    /// The search did not converge.
    NonConvergence {
        /// The joint.
        joint: u8,
        /// Iterations used.
        iterations: u32,
        /// `|distance - L|` at the last iterate.
        residual: f64,
    },
}

impl core::fmt::Display for EllipseError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EllipseError::Model(e) => e.fmt(f),
            EllipseError::NoSolution { joint } => {
                write!(
                    f,
                    "joint {joint}: no point of its offset curve lies at the link's length"
                )
            }
            EllipseError::NonConvergence {
                joint,
                iterations,
                residual,
            } => {
                write!(
                    f,
                    "joint {joint}: no convergence in {iterations} iterations (residual {residual:e})"
                )
            }
        }
    }
}

impl core::error::Error for EllipseError {}

/// A posture on an ellipse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EllipticPosture<T> {
    /// Joint angles (rad), MCP, PIP, DIP.
    pub angles: [T; 3],
    /// MCP, PIP, DIP and fingertip centre.
    pub points: [Point<T>; 4],
    /// Ellipse centre.
    pub centre: Point<T>,
    /// Ellipse parameter of each point.
    pub parameters: [T; 4],
}

/// A finger wrapping an ellipse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EllipticFinger<T> {
    phalanges: Phalanges<T>,
}

fn offset_point<T: Real>(centre: Point<T>, a: T, b: T, t: T, phi: T) -> Point<T> {
    let (sin, cos) = phi.sine_cosine();
    let (nx, ny) = (b * cos, a * sin);
    let norm = (nx * nx + ny * ny).square_root();
    Point::new(
        centre.x + a * cos + t * nx / norm,
        centre.y + b * sin + t * ny / norm,
    )
}

impl<T: Real> EllipticFinger<T> {
    /// A finger with these phalanges.
    pub fn new(phalanges: Phalanges<T>) -> Result<Self, EllipseError> {
        let ok = phalanges
            .thickness
            .iter()
            .all(|t| t.is_finite() && *t >= T::zero())
            && phalanges
                .length
                .iter()
                .all(|l| l.is_finite() && *l > T::zero());
        if ok {
            Ok(EllipticFinger { phalanges })
        } else {
            Err(EllipseError::Model(ModelError::InvalidGeometry {
                what: "lengths must be positive and thicknesses not negative",
            }))
        }
    }

    /// The posture for semi-axes `a` (along the palm) and `b`.
    pub fn posture(&self, a: T, b: T) -> Result<EllipticPosture<T>, EllipseError> {
        let length = self
            .phalanges
            .length
            .iter()
            .fold(T::zero(), |sum, l| sum + *l);
        let largest = T::of(MAX_AXIS_RATIO) * length;
        let valid = |axis: T| axis.is_finite() && axis > T::zero() && axis <= largest;
        if !(valid(a) && valid(b)) {
            return Err(EllipseError::Model(ModelError::ROutOfRange {
                r: if valid(a) { b.to_f64() } else { a.to_f64() },
                min: 0.0,
                max: largest.to_f64(),
            }));
        }
        let [t0, ..] = self.phalanges.thickness;
        let centre = Point::new(T::zero(), b + t0);
        let mut phi = -T::frac_pi_2();
        let mut points = [Point::new(T::zero(), T::zero()); 4];
        let mut parameters = [phi; 4];
        let mut previous = offset_point(centre, a, b, t0, phi);
        points[0] = previous;
        for (joint, ((length, t), (point, parameter))) in (1u8..).zip(
            self.phalanges
                .length
                .iter()
                .zip(self.phalanges.thickness.iter().skip(1))
                .zip(points.iter_mut().skip(1).zip(parameters.iter_mut().skip(1))),
        ) {
            let distance = |p: T| offset_point(centre, a, b, *t, p).distance(previous) - *length;
            phi = solve(&distance, phi, phi + T::pi(), joint)?;
            previous = offset_point(centre, a, b, *t, phi);
            *point = previous;
            *parameter = phi;
        }
        // Each joint angle is the signed turn from the previous link (the
        // palm, along +x, before the first), in (-pi, pi].
        let mut angles = [T::zero(); 3];
        let mut before = Point::new(T::one(), T::zero());
        for (angle, pair) in angles.iter_mut().zip(points.windows(2)) {
            if let [from, to] = pair {
                let link = Point::new(to.x - from.x, to.y - from.y);
                let cross = before.x * link.y - before.y * link.x;
                let dot = before.x * link.x + before.y * link.y;
                *angle = cross.arc_tangent2(dot);
                before = link;
            }
        }
        Ok(EllipticPosture {
            angles,
            points,
            centre,
            parameters,
        })
    }

    /// The posture for semi-major axis `a` at eccentricity `e` (`b = a sqrt(1 - e^2)`).
    pub fn posture_eccentric(
        &self,
        a: T,
        eccentricity: T,
    ) -> Result<EllipticPosture<T>, EllipseError> {
        if !(eccentricity >= T::zero() && eccentricity < T::one()) {
            return Err(EllipseError::Model(ModelError::InvalidGeometry {
                what: "eccentricity must be in [0, 1)",
            }));
        }
        self.posture(
            a,
            a * (T::one() - eccentricity * eccentricity).square_root(),
        )
    }
}

/// Tolerance of the ellipse parameter of every joint, radians.
pub const PHI_TOLERANCE: f64 = 1e-13;

/// The first root of `f` in `(lo, hi]`: `f(lo) < 0` (the thickness step is
/// shorter than the link), and the root is bracketed by stepping up from `lo`
/// in eighths of the interval; then Illinois-safeguarded regula falsi.
fn solve<T: Real>(f: &dyn Fn(T) -> T, lo: T, hi: T, joint: u8) -> Result<T, EllipseError> {
    let mut a = lo;
    let mut fa = f(a);
    if !fa.is_finite() || fa >= T::zero() {
        return Err(EllipseError::NoSolution { joint });
    }
    let steps = 64;
    let mut bracket = None;
    for i in 1..=steps {
        let b = lo + (hi - lo) * T::of(f64::from(i) / f64::from(steps));
        let fb = f(b);
        if fb >= T::zero() {
            bracket = Some((b, fb));
            break;
        }
        a = b;
        fa = fb;
    }
    let (mut b, mut fb) = bracket.ok_or(EllipseError::NoSolution { joint })?;
    let tolerance = T::of(PHI_TOLERANCE).max(T::EPSILON * T::of(8.0));
    let mut side = 0i8;
    for iteration in 0..MAX_ITERATIONS {
        let c = if fb == fa {
            (a + b) / T::of(2.0)
        } else {
            (a * fb - b * fa) / (fb - fa)
        };
        let c = if c > a && c < b {
            c
        } else {
            (a + b) / T::of(2.0)
        };
        let fc = f(c);
        if fc == T::zero() || (b - a).abs() <= tolerance {
            return Ok(c);
        }
        if fc < T::zero() {
            a = c;
            fa = fc;
            if side == -1 {
                fb /= T::of(2.0);
            }
            side = -1;
        } else {
            b = c;
            fb = fc;
            if side == 1 {
                fa /= T::of(2.0);
            }
            side = 1;
        }
        if iteration + 1 == MAX_ITERATIONS {
            return Err(EllipseError::NonConvergence {
                joint,
                iterations: MAX_ITERATIONS,
                residual: fc.abs().to_f64(),
            });
        }
    }
    Err(EllipseError::NonConvergence {
        joint,
        iterations: MAX_ITERATIONS,
        residual: f64::NAN,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fig. 4 of seed 000 (cm): a = 2.5, b = 2 and a = 4, b = 3.2 (e = 0.6).
    #[test]
    fn fig_4_fingers_close_more_on_the_smaller_ellipse() {
        let finger = EllipticFinger::new(Phalanges {
            thickness: [1.5, 1.2609, 0.9321, 0.5532],
            length: [4.0895, 1.9317, 1.8322],
        })
        .unwrap();
        let small = finger.posture(2.5f64, 2.0).unwrap();
        let large = finger.posture_eccentric(4.0f64, 0.6).unwrap();
        for k in 0..3 {
            assert!(small.angles[k] > large.angles[k], "{small:?} {large:?}");
        }
        let [.., tip] = large.points;
        assert!(tip.y > 0.0);
    }

    #[test]
    fn impossible_chains_are_errors_not_nans() {
        // A 1 mm link cannot span a 10 mm drop in thickness.
        let finger = EllipticFinger::new(Phalanges {
            thickness: [15.0, 5.0, 4.0, 3.0],
            length: [1.0, 20.0, 20.0],
        })
        .unwrap();
        assert_eq!(
            finger.posture(30.0f64, 25.0),
            Err(EllipseError::NoSolution { joint: 1 })
        );
        assert!(matches!(
            finger.posture(f64::NAN, 1.0),
            Err(EllipseError::Model(_))
        ));
        assert!(matches!(
            finger.posture_eccentric(30.0f64, 1.0),
            Err(EllipseError::Model(_))
        ));
    }
}
