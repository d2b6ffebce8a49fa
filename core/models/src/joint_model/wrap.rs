//! The wrap model: a planar finger whose joints lie at distance `R + t_k`
//! from the centre `C` of a virtual circle of radius `R`.
//!
//! Points `P0` (MCP), `P1` (PIP), `P2` (DIP), `P3` (fingertip centre), with
//! `|P_k - C| = rho_k = R + t_k` and `|P_k - P_(k-1)| = L_k`. `P0` is the
//! origin and `C = (0, R + t0)`: the palm runs along the x axis and `C` lies
//! on its normal through the MCP joint. In triangle `(C, P_a, P_b)` with
//! `|P_a P_b| = L`, the angle at `P_a` has the cosine
//!
//! ```text
//! (rho_a^2 - rho_b^2 + L^2) / (2 L rho_a)
//!   = (2 (t_a - t_b) R + (t_a - t_b)(t_a + t_b) + L^2) / (2 L R + 2 L t_a)
//! ```
//!
//! a linear fractional function of `R`. Joint `k` (1 to 3, at `P_(k-1)`)
//! bends by `pi` minus the two triangle angles that meet there (eq. 8):
//!
//! ```text
//! theta_k = pi - arccos f_k(R) - arccos g_k(R)
//! f_k: a = k-1, b = k,   L = L_k          g_k: a = k-1, b = k-2, L = L_(k-1)
//! g_1 = 0 (C on the palm normal), so theta_1 = pi/2 - arccos f_1
//! ```
//!
//! The thumb (eq. 9) bends the other way: `theta = -pi + arccos f + arccos g`,
//! the mirror image, with the circle centre at `(0, -(R + t0))` in the
//! thumb's own frame. The fingertip is eq. 10:
//! `x = sum L_k cos(theta_1 + .. + theta_k)`, `y = sum L_k sin(..)`.
//!
//! **The flat limit.** As `R` grows the circles of radius `R + t_k` become
//! parallel lines `t_k` above a plane, and every `f_k, g_k` tends to
//! `p / r = (t_a - t_b) / L`: the finger lies on a flat surface with each
//! joint at its own thickness above it, not straight (the case-study index
//! finger keeps 2.52, 6.77 and 5.52 degrees). [`WrapFinger::angles`] reaches it
//! continuously, and from `R = 2^50` to infinity returns it to 1e-13
//! ([`LARGE_RADIUS`]).
//!
//! Cost of one evaluation: 5 arccos (`g_1` is constant), 3 sin/cos pairs,
//! 8 divisions; coefficients are computed once in [`WrapFinger::new`].

use crate::real::{Point, Real};

/// `(p R + q) / (r R + s)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearFractional<T> {
    /// Numerator slope.
    pub p: T,
    /// Numerator offset.
    pub q: T,
    /// Denominator slope.
    pub r: T,
    /// Denominator offset.
    pub s: T,
}

/// [`WrapFinger::angles`] evaluates its functions at `min(R, LARGE_RADIUS)`.
/// Past `2^50` every `f_k, g_k` is within `(|q/p| + |s/r|) / 2^50`, about
/// 1e-13 for a hand in millimetres, of its limit `p / r`, and `pR` can no
/// longer overflow: any `R` up to infinity gives the flat limit (module
/// docs) to that precision, for one comparison.
pub const LARGE_RADIUS: f64 = 1_125_899_906_842_624.0; // 2^50

impl<T: Real> LinearFractional<T> {
    /// The value at `radius`.
    pub fn eval(&self, radius: T) -> T {
        (self.p * radius + self.q) / (self.r * radius + self.s)
    }

    /// The cosine of the angle at `P_a` in triangle `(C, P_a, P_b)`.
    fn triangle_angle(t_a: T, t_b: T, length: T) -> Self {
        let two = T::of(2.0);
        LinearFractional {
            p: two * (t_a - t_b),
            q: (t_a - t_b) * (t_a + t_b) + length * length,
            r: two * length,
            s: two * length * t_a,
        }
    }

    /// Narrows `[lo, hi]` to where `-1 <= value <= 1`, for `R` where the
    /// denominator is positive (`R > -s / r` with `r > 0`).
    fn restrict(&self, interval: &mut RInterval<T>) {
        // -(rR + s) <= pR + q <= rR + s
        //   (p - r) R <= s - q   and   (p + r) R >= -(s + q)
        let one_side = |slope: T, bound: T, interval: &mut RInterval<T>, upper: bool| {
            if slope == T::zero() {
                let holds = if upper {
                    bound >= T::zero()
                } else {
                    bound <= T::zero()
                };
                if !holds {
                    interval.empty = true;
                }
                return;
            }
            let edge = bound / slope;
            let is_upper = (slope > T::zero()) == upper;
            if is_upper {
                interval.max = Some(match interval.max {
                    Some(max) if max < edge => max,
                    _ => edge,
                });
            } else if edge > interval.min {
                interval.min = edge;
            }
        };
        one_side(self.p - self.r, self.s - self.q, interval, true);
        one_side(self.p + self.r, -(self.s + self.q), interval, false);
    }
}

/// Which way a chain bends around its circle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bend {
    /// A long finger, eq. 8: counter-clockwise, circle above the palm.
    Flexion,
    /// The thumb, eq. 9: the mirror image.
    Mirrored,
}

/// Semi-thicknesses and phalanx lengths of one finger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phalanges<T> {
    /// `t0..t3`: skin-to-joint distance at MCP, PIP, DIP, and the fingertip
    /// radius.
    pub thickness: [T; 4],
    /// `L1..L3`: proximal, middle and distal phalanx lengths.
    pub length: [T; 3],
}

/// The radii where every arccos argument lies in `[-1, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RInterval<T> {
    /// Smallest valid radius.
    pub min: T,
    /// Largest valid radius; `None` when unbounded.
    pub max: Option<T>,
    empty: bool,
}

impl<T: Real> RInterval<T> {
    /// True when `radius` lies in the interval.
    pub fn contains(&self, radius: T) -> bool {
        !self.empty && radius >= self.min && self.max.is_none_or(|max| radius <= max)
    }
}

/// Why the model could not be built or evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModelError {
    /// A length or thickness is not finite and positive (thickness may be 0).
    InvalidGeometry {
        /// Which quantity.
        what: &'static str,
    },
    /// No radius satisfies every constraint.
    EmptyInterval,
    /// `R` is outside the valid interval (or not a number).
    ROutOfRange {
        /// The radius asked for.
        r: f64,
        /// The valid minimum.
        min: f64,
        /// The valid maximum (infinite when unbounded).
        max: f64,
    },
}

impl core::fmt::Display for ModelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ModelError::InvalidGeometry { what } => write!(f, "invalid geometry: {what}"),
            ModelError::EmptyInterval => write!(f, "no radius R satisfies the wrap constraints"),
            ModelError::ROutOfRange { r, min, max } => {
                // Radii past a million print in scientific notation.
                let short = |x: f64| x.abs() < 1e6 || !x.is_finite();
                match (short(*r), short(*max)) {
                    (true, true) => {
                        write!(f, "R = {r} is outside the valid interval [{min}, {max}]")
                    }
                    (true, false) => {
                        write!(f, "R = {r} is outside the valid interval [{min}, {max:e}]")
                    }
                    (false, true) => {
                        write!(f, "R = {r:e} is outside the valid interval [{min}, {max}]")
                    }
                    (false, false) => write!(
                        f,
                        "R = {r:e} is outside the valid interval [{min}, {max:e}]"
                    ),
                }
            }
        }
    }
}

impl core::error::Error for ModelError {}

/// Everything the model says about one finger at one radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerPosture<T> {
    /// The radius.
    pub radius: T,
    /// Joint angles (rad): MCP, PIP, DIP (for the thumb, eq. 9's three).
    pub angles: [T; 3],
    /// `P0..P3`: MCP, PIP, DIP and the fingertip centre, in the finger frame.
    pub points: [Point<T>; 4],
    /// Centre of the virtual circle.
    pub centre: Point<T>,
}

/// The wrap model of one finger, coefficients precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrapFinger<T> {
    f: [LinearFractional<T>; 3],
    g: [LinearFractional<T>; 2],
    phalanges: Phalanges<T>,
    bend: Bend,
    interval: RInterval<T>,
}

impl<T: Real> WrapFinger<T> {
    /// Builds the coefficients of eq. 8/9 and the valid interval.
    pub fn new(phalanges: Phalanges<T>, bend: Bend) -> Result<Self, ModelError> {
        let [t0, t1, t2, t3] = phalanges.thickness;
        let [l1, l2, l3] = phalanges.length;
        if !phalanges
            .thickness
            .iter()
            .all(|t| t.is_finite() && *t >= T::zero())
        {
            return Err(ModelError::InvalidGeometry {
                what: "thickness must be finite and not negative",
            });
        }
        if !phalanges
            .length
            .iter()
            .all(|l| l.is_finite() && *l > T::zero())
        {
            return Err(ModelError::InvalidGeometry {
                what: "phalanx lengths must be finite and positive",
            });
        }
        let f = [
            LinearFractional::triangle_angle(t0, t1, l1),
            LinearFractional::triangle_angle(t1, t2, l2),
            LinearFractional::triangle_angle(t2, t3, l3),
        ];
        let g = [
            LinearFractional::triangle_angle(t1, t0, l1),
            LinearFractional::triangle_angle(t2, t1, l2),
        ];
        let mut interval = RInterval {
            // R > 0 keeps every denominator 2L(R + t) positive.
            min: T::zero(),
            max: None,
            empty: false,
        };
        for lf in f.iter().chain(g.iter()) {
            lf.restrict(&mut interval);
        }
        if interval.empty || interval.max.is_some_and(|max| max < interval.min) {
            return Err(ModelError::EmptyInterval);
        }
        Ok(WrapFinger {
            f,
            g,
            phalanges,
            bend,
            interval,
        })
    }

    /// The geometry.
    pub fn phalanges(&self) -> &Phalanges<T> {
        &self.phalanges
    }

    /// The bending direction.
    pub fn bend(&self) -> Bend {
        self.bend
    }

    /// The coefficients of `f_1..f_3` and `g_2, g_3` (`g_1 = 0`).
    pub fn coefficients(&self) -> (&[LinearFractional<T>; 3], &[LinearFractional<T>; 2]) {
        (&self.f, &self.g)
    }

    /// Where the model is defined. At `min` a finger is as flexed as the
    /// wrap allows (or `R` reaches 0); as `R` grows it opens towards the
    /// flat limit (see the module docs), which `R = inf` gives when the
    /// interval is unbounded.
    pub fn interval(&self) -> RInterval<T> {
        self.interval
    }

    fn check(&self, radius: T) -> Result<(), ModelError> {
        if self.interval.contains(radius) && radius > T::zero() {
            Ok(())
        } else {
            Err(ModelError::ROutOfRange {
                r: radius.to_f64(),
                min: self.interval.min.to_f64(),
                max: self.interval.max.map_or(f64::INFINITY, Real::to_f64),
            })
        }
    }

    /// Joint angles (rad) at `radius`, eq. 8 (or eq. 9 for [`Bend::Mirrored`]).
    pub fn angles(&self, radius: T) -> Result<[T; 3], ModelError> {
        self.check(radius)?;
        let large = T::of(LARGE_RADIUS);
        let at = if radius > large { large } else { radius };
        let acos = |lf: &LinearFractional<T>| {
            // Inside the interval |arg| <= 1 up to rounding; clamp that away.
            lf.eval(at).clamp(-T::one(), T::one()).arc_cosine()
        };
        let [f1, f2, f3] = &self.f;
        let [g2, g3] = &self.g;
        let pi = T::pi();
        let flexion = [
            T::frac_pi_2() - acos(f1),
            pi - acos(f2) - acos(g2),
            pi - acos(f3) - acos(g3),
        ];
        Ok(match self.bend {
            Bend::Flexion => flexion,
            Bend::Mirrored => flexion.map(|a| -a),
        })
    }

    /// Angles, joint positions (eq. 10 for the tip) and the circle centre.
    pub fn posture(&self, radius: T) -> Result<FingerPosture<T>, ModelError> {
        let angles = self.angles(radius)?;
        let mut points = [Point::new(T::zero(), T::zero()); 4];
        let mut heading = T::zero();
        let mut at = Point::new(T::zero(), T::zero());
        for ((point, angle), length) in points
            .iter_mut()
            .skip(1)
            .zip(angles)
            .zip(self.phalanges.length)
        {
            heading += angle;
            let (sin, cos) = heading.sine_cosine();
            at = Point::new(at.x + length * cos, at.y + length * sin);
            *point = at;
        }
        let [t0, ..] = self.phalanges.thickness;
        let offset = radius + t0;
        let centre = match self.bend {
            Bend::Flexion => Point::new(T::zero(), offset),
            Bend::Mirrored => Point::new(T::zero(), -offset),
        };
        Ok(FingerPosture {
            radius,
            angles,
            points,
            centre,
        })
    }

    /// The fingertip centre at `radius` (eq. 10).
    pub fn tip(&self, radius: T) -> Result<Point<T>, ModelError> {
        let [.., tip] = self.posture(radius)?.points;
        Ok(tip)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The case-study index finger of seed 000, section 4 (mm).
    fn index() -> WrapFinger<f64> {
        WrapFinger::new(
            Phalanges {
                thickness: [15.1, 13.1, 9.4, 4.9],
                length: [45.4, 22.9, 17.6],
            },
            Bend::Flexion,
        )
        .unwrap()
    }

    #[test]
    fn tip_at_31_mm_matches_eq_11() {
        // Eq. 11c (with the corrected sign of R^3) and 11d at R = 31 mm. The
        // printed two-digit coefficients, multiplied by R^5 ~ 3e7, are worth
        // about 1.4 mm here; the least-squares fit itself is within 2 mm.
        let r: f64 = 31.0;
        let x = 1.4e-9 * r.powi(5) - 1.1e-6 * r.powi(4) + 0.00032 * r.powi(3) - 0.049 * r * r
            + 3.8 * r
            - 46.0;
        let y = -3.5e-6 * r.powi(3) + 0.0024 * r * r - 0.6 * r + 79.0;
        let tip = index().tip(r).unwrap();
        assert!(
            (tip.x - x).abs() < 2.0 && (tip.y - y).abs() < 2.0,
            "{tip:?} vs ({x}, {y})"
        );
    }

    #[test]
    fn out_of_range_and_nan_are_errors() {
        let finger = index();
        assert!(matches!(
            finger.angles(-1.0),
            Err(ModelError::ROutOfRange { .. })
        ));
        assert!(matches!(
            finger.angles(f64::NAN),
            Err(ModelError::ROutOfRange { .. })
        ));
        let min = finger.interval().min;
        assert!(finger.angles(min * 0.5).is_err() || min == 0.0);
        assert!(matches!(
            WrapFinger::new(
                Phalanges {
                    thickness: [1.0; 4],
                    length: [0.0, 1.0, 1.0]
                },
                Bend::Flexion
            ),
            Err(ModelError::InvalidGeometry { .. })
        ));
    }
}
