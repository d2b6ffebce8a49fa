//! Finger paths (seed 001, section II.B, III): a logarithmic spiral about
//! each finger's MCP (eq. 8, 9) from the open (or pre-shaped) hand to the
//! optimised posture, the joint angles along it by inverse kinematics with
//! DIP = 2/3 PIP (eq. 10), and the certified closings followed where the
//! spiral would strike the object ([`Approach`]).
//!
//! In the finger's plane, with the MCP at the origin, `s` along the open
//! finger and `h` towards the object, the spiral's polar angle `theta` is
//! measured from the `h` axis (the MCP frame's `x` axis of the text), so the
//! open finger is at `theta_start = 90` degrees and `r_start = a1 + a2 + a3`
//! (eq. 11); the end is the optimised fingertip, `r_end = |TIP - MCP|`
//! (eq. 12) at `theta_end`. `r = a e^(b theta)` through both:
//! `b = ln(r_end / r_start) / (theta_end - theta_start)`,
//! `a = r_start e^(-b theta_start)`. The fingertip is at
//! `(s, h) = r (sin theta, cos theta)`; `theta` follows a minimum-jerk law
//! in time (zero velocity and acceleration at both ends), so `r` and `theta`
//! are both monotone.
//!
//! **Inverse kinematics.** With `theta3 = 2/3 theta2` the fingertip's
//! distance from the MCP depends on `theta2` alone,
//! `|a1 + a2 e^(i theta2) + a3 e^(i 5/3 theta2)|`, decreasing on
//! `[0, pip_limit]` for the shipped hands (checked); it is solved by
//! bisection (60 halvings of the PIP's range in `f64`, 30 in `f32`, each
//! the precision's resolution), and `theta1` follows
//! in closed form from the target's direction. A point nearer than the
//! fully flexed finger reaches, farther than the open one, or needing an
//! MCP angle outside its limit is [`IkError`].

use super::posture::Closing;
use crate::joint_model::{ProfileShape, ShapeProgress};
use crate::real::Real;

/// Why a fingertip point has no posture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IkError {
    /// Farther from the MCP than the open finger reaches (`r` given).
    TooFar(f64),
    /// Nearer than the fully flexed finger (`r` given).
    TooNear(f64),
    /// The MCP angle needed (radians) is outside `[0, mcp_limit]`.
    McpLimit(f64),
    /// Not finite.
    NotFinite,
}

impl core::fmt::Display for IkError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            IkError::TooFar(r) => write!(
                f,
                "{r} mm from the MCP, farther than the open finger reaches"
            ),
            IkError::TooNear(r) => write!(
                f,
                "{r} mm from the MCP, nearer than the flexed finger reaches"
            ),
            IkError::McpLimit(angle) => write!(
                f,
                "it needs an MCP angle of {} degrees, outside the joint's range",
                angle.to_degrees()
            ),
            IkError::NotFinite => write!(f, "a value is not finite"),
        }
    }
}

impl core::error::Error for IkError {}

/// `|a1 + a2 e^(i t) + a3 e^(i 5/3 t)|`.
fn reach<T: Real>(links: [T; 3], theta2: T) -> (T, T) {
    let [a1, a2, a3] = links;
    let (s2, c2) = theta2.sine_cosine();
    let (s3, c3) = (theta2 * T::of(5.0 / 3.0)).sine_cosine();
    let x = a1 + a2 * c2 + a3 * c3;
    let y = a2 * s2 + a3 * s3;
    ((x * x + y * y).square_root(), y.arc_tangent2(x))
}

/// Joint angles `[theta1, theta2, theta3]` putting the fingertip at
/// `(s, h)` (finger's plane, MCP at the origin), with the MCP in
/// `[-mcp_extension, mcp_limit]`.
pub fn inverse_kinematics<T: Real>(
    links: [T; 3],
    [mcp_extension, mcp_limit]: [T; 2],
    pip_limit: T,
    s: T,
    h: T,
) -> Result<[T; 3], IkError> {
    if !(s.is_finite() && h.is_finite()) {
        return Err(IkError::NotFinite);
    }
    let r = (s * s + h * h).square_root();
    let (open, _) = reach(links, T::zero());
    let (closed, _) = reach(links, pip_limit);
    let slack = T::EPSILON * T::of(64.0) * open;
    if r > open + slack {
        return Err(IkError::TooFar(r.to_f64()));
    }
    if r < closed - slack {
        return Err(IkError::TooNear(r.to_f64()));
    }
    // reach() decreases with theta2: bisection on [0, pip_limit].
    let (mut lo, mut hi) = (T::zero(), pip_limit);
    // Halving the PIP's range to the precision's resolution: 60 steps in
    // f64, 30 in f32 (2^-30 of 100 degrees is below f32's resolution).
    let steps = if T::EPSILON > T::of(1e-10) { 30 } else { 60 };
    for _ in 0..steps {
        let mid = (lo + hi) * T::of(0.5);
        if reach(links, mid).0 > r {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let theta2 = (lo + hi) * T::of(0.5);
    let (_, offset) = reach(links, theta2);
    // The tip's direction from s (open finger) towards h.
    let theta1 = h.arc_tangent2(s) - offset;
    let tolerance = T::of(1e-4);
    if theta1 < -mcp_extension - tolerance || theta1 > mcp_limit + tolerance {
        return Err(IkError::McpLimit(theta1.to_f64()));
    }
    Ok([theta1, theta2, theta2 * T::of(2.0 / 3.0)])
}

/// The fingertip `(s, h)` of joint angles `[theta1, theta2, _]` (the DIP is
/// taken as 2/3 of the PIP).
pub fn forward_kinematics<T: Real>(links: [T; 3], theta1: T, theta2: T) -> [T; 2] {
    let [.., tip] = super::posture::chain(links, theta1, theta2);
    tip
}

/// A logarithmic spiral through two polar points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spiral<T> {
    /// `a`.
    pub a: T,
    /// `b`.
    pub b: T,
    /// Start angle, radians.
    pub theta_start: T,
    /// End angle, radians.
    pub theta_end: T,
}

impl<T: Real> Spiral<T> {
    /// Through `(r_start, theta_start)` and `(r_end, theta_end)`; `None`
    /// when the angles coincide or a radius is not positive.
    pub fn through(r_start: T, theta_start: T, r_end: T, theta_end: T) -> Option<Self> {
        let span = theta_end - theta_start;
        if !(r_start > T::zero() && r_end > T::zero()) || span.abs() < T::of(1e-9) {
            return None;
        }
        let b = (r_end / r_start).logarithm() / span;
        let a = r_start * (-b * theta_start).exponential();
        Some(Spiral {
            a,
            b,
            theta_start,
            theta_end,
        })
    }

    /// `r(theta)` (eq. 8).
    pub fn radius(&self, theta: T) -> T {
        self.a * (self.b * theta).exponential()
    }

    /// The point at progress `p` in [0, 1] of the angle: `(s, h)` (eq. 9).
    pub fn point(&self, p: T) -> [T; 2] {
        let theta = self.theta_start + (self.theta_end - self.theta_start) * p;
        let r = self.radius(theta);
        let (st, ct) = theta.sine_cosine();
        [r * st, r * ct]
    }
}

/// How a finger's joints move along its path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Approach {
    /// The seed's: the fingertip on its logarithmic spiral (eq. 8, 9), the
    /// joints by inverse kinematics, the spiral's angle on a minimum-jerk
    /// law.
    Spiral,
    /// A [`Closing`] whose sweep the posture search certified clear of the
    /// object: one joint at a time (the DIP with the PIP), each phase on a
    /// minimum-jerk law over a share of the motion in proportion to its
    /// travel, so that every phase peaks at the same joint speed,
    /// `1.875 x` the whole travel over the duration.
    Closing(Closing),
}

impl Approach {
    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Approach::Spiral => "spiral",
            Approach::Closing(closing) => closing.name(),
        }
    }
}

/// A finger's path from the open hand to `end` (joint angles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerPath<T> {
    /// The seed's fingertip spiral to the posture (followed when
    /// `approach` is [`Approach::Spiral`]).
    pub spiral: Spiral<T>,
    /// The hand's links.
    pub links: [T; 3],
    /// MCP extension and flexion limits, PIP limit (radians).
    pub limits: [T; 3],
    /// The posture at the end: MCP, PIP, DIP.
    pub end: [T; 3],
    /// The MCP angle a closing starts from (0 the open hand, below it a
    /// pre-shaped, extended one); the spiral always starts open.
    pub from: T,
    /// How the joints get there.
    pub approach: Approach,
}

impl<T: Real> FingerPath<T> {
    /// The spiral from the open finger to the posture `end`; `limits` are
    /// the MCP's extension and flexion and the PIP's flexion limits.
    pub fn new(links: [T; 3], limits: [T; 3], end: [T; 3]) -> Option<Self> {
        let [a1, a2, a3] = links;
        let [s, h] = forward_kinematics(links, end[0], end[1]);
        let r_end = (s * s + h * h).square_root();
        let theta_end = s.arc_tangent2(h);
        let quarter = T::of(core::f64::consts::FRAC_PI_2);
        Some(FingerPath {
            spiral: Spiral::through(a1 + a2 + a3, quarter, r_end, theta_end)?,
            links,
            limits,
            end,
            from: T::zero(),
            approach: Approach::Spiral,
        })
    }

    /// The same path followed by `approach`.
    pub fn with_approach(self, approach: Approach) -> Self {
        FingerPath { approach, ..self }
    }

    /// The same closing started with the MCP at `from` radians, the other
    /// joints straight: a pre-shape's extension (`-mcp_extension` to 0,
    /// the sweep the posture search certified). [`Closing::ProximalFirst`]
    /// turns the MCP from there; [`Closing::CurlFirst`] first brings it
    /// back to the open hand, in a fourth phase.
    ///
    /// The seed's spiral then starts at the extended fingertip: its start
    /// angle is `90 degrees - from` (`r_start` is still the open finger's
    /// reach), so the path stays continuous.
    pub fn from_mcp(self, from: T) -> Self {
        let spiral = self.spiral;
        let quarter = T::of(core::f64::consts::FRAC_PI_2);
        let spiral = Spiral::through(
            spiral.radius(spiral.theta_start),
            quarter - from,
            spiral.radius(spiral.theta_end),
            spiral.theta_end,
        )
        .unwrap_or(spiral);
        FingerPath {
            from,
            spiral,
            ..self
        }
    }

    /// Joint angles at time `t` of a motion lasting `duration` (same unit).
    pub fn at(&self, t: T, duration: T) -> Result<[T; 3], IkError> {
        let time = if duration > T::zero() {
            t / duration
        } else {
            T::one()
        };
        let [mcp, pip, _] = self.end;
        let [extension, flexion, pip_limit] = self.limits;
        let closing = match self.approach {
            Approach::Spiral => {
                let [s, h] = self.spiral.point(ProfileShape::MinimumJerk.progress(time));
                return inverse_kinematics(self.links, [extension, flexion], pip_limit, s, h);
            }
            Approach::Closing(closing) => closing,
        };
        // The phases: which joint (0 MCP, 1 PIP) moves from where to where,
        // each over a share of the motion in proportion to its travel (so
        // every phase peaks at the same joint speed).
        let zero = T::zero();
        let phases: [(usize, T, T); 4] = match closing {
            Closing::ProximalFirst => [
                (0, self.from, mcp),
                (1, zero, pip),
                (0, mcp, mcp),
                (1, pip, pip),
            ],
            Closing::CurlFirst => [
                (0, self.from, zero),
                (1, zero, pip_limit),
                (0, zero, mcp),
                (1, pip_limit, pip),
            ],
        };
        let travel = phases
            .iter()
            .fold(zero, |sum, (_, a, b)| sum + (*b - *a).abs());
        let mut angles = [self.from, zero];
        let mut start = zero;
        for (joint, a, b) in phases {
            let share = if travel > zero {
                (b - a).abs() / travel
            } else {
                zero
            };
            let progress = if share > zero {
                ProfileShape::MinimumJerk.progress((time - start) / share)
            } else {
                T::one()
            };
            if let Some(angle) = angles.get_mut(joint) {
                *angle += (b - a) * progress;
            }
            start += share;
        }
        let [theta1, theta2] = angles;
        if !(theta1.is_finite() && theta2.is_finite()) {
            return Err(IkError::NotFinite);
        }
        Ok([theta1, theta2, theta2 * T::of(2.0 / 3.0)])
    }
}
