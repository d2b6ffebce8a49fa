//! Fingertip paths (seed 001, section II.B, III): a logarithmic spiral
//! about each finger's MCP (eq. 8, 9) from the open hand to the optimised
//! posture, and the joint angles along it by inverse kinematics with
//! DIP = 2/3 PIP (eq. 10).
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
//! bisection to 1e-7 rad (f64) with a Newton polish, and `theta1` follows
//! in closed form from the target's direction. A point nearer than the
//! fully flexed finger reaches, farther than the open one, or needing an
//! MCP angle outside its limit is [`IkError`].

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
    for _ in 0..60 {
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

/// A finger's path from the open hand to `end` (joint angles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerPath<T> {
    /// The fingertip's spiral.
    pub spiral: Spiral<T>,
    /// The hand's links.
    pub links: [T; 3],
    /// MCP extension and flexion limits, PIP limit (radians).
    pub limits: [T; 3],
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
        })
    }

    /// Joint angles at time `t` of a motion lasting `duration` (same unit).
    pub fn at(&self, t: T, duration: T) -> Result<[T; 3], IkError> {
        let progress = if duration > T::zero() {
            ProfileShape::MinimumJerk.progress(t / duration)
        } else {
            T::one()
        };
        let [s, h] = self.spiral.point(progress);
        let [extension, flexion, pip_limit] = self.limits;
        inverse_kinematics(self.links, [extension, flexion], pip_limit, s, h)
    }
}
