//! The power-grasp posture (seed 001, section II.A, III): the hand's CMC
//! x-coordinate and inclination `alpha` that minimise the sum of the
//! distances of the fingers' MCP, PIP and DIP joints from the object's
//! axis, the fingers wrapping the object without penetrating it.
//!
//! **Frame** (the CMC frame of Fig. 2): `x` along the open fingers, `y`
//! across the palm, `z` the palm normal, towards the object. The cylinder's
//! axis passes through `(x_o, 0, z_o)` with direction
//! `d = (-sin beta, cos beta, 0)` (`beta = 0`: along `y`, the parallel
//! case). The hand is the CMC at `(x, 0, 0)` turned by `alpha` about `z`:
//! finger `i`'s MCP is at `(x, 0, 0) + R_z(alpha) (a0 + dx_i, y_i, 0)` and
//! it flexes in the plane spanned by `u = R_z(alpha) x` and `z`.
//!
//! **Projection (eq. 6 and 7).** With `n_p = d` the normal of the plane
//! perpendicular to the axis and `n_o = R_z(alpha) y` the normal of the
//! fingers' plane, `c = n_p . n_o = cos(alpha - beta)` and
//! `|n_p x n_o| = |sin(alpha - beta)|`. A point `MCP + s u + h z` of a
//! finger's plane is, in the perpendicular plane, at
//! `(X0 + c s, Z0 + h)`: the along-finger component shrinks by `c`. So a
//! link of length `a` at flexion `phi_o` in the fingers' plane projects to
//! length `l = a sqrt(c^2 cos^2 phi_o + sin^2 phi_o)` at
//! `tan phi = tan phi_o / c` (eq. 6), and back, `tan phi_o = c tan phi`
//! (eq. 7). The distance of a joint from the axis is its distance from the
//! section's centre in that plane, exactly. The joints are solved in the
//! fingers' own angles `phi_o` through this map.
//!
//! **Wrap.** Each finger takes the flexions that minimise its own share of
//! eq. (1), the PIP's and the DIP's distances, with every joint `j` (and the
//! fingertip) at least `r_obj + t_j` from the axis and `theta3 = 2/3 theta2`
//! (eq. 10), inside the joint limits: for each MCP flexion `theta1` the PIP
//! flexion `theta2` that brings the DIP nearest, then the `theta1` whose
//! PIP and DIP are nearest together (see the private `wrap`'s documentation for the
//! searches: the first contact by a scan and regula falsi, the DIP's
//! nearest heading as the root of a trigonometric polynomial, Brent's method
//! where the MCP stops before its contact); the finger ends wrapped with its
//! joints on their clearance circles where the object is in the way.
//!
//! **Objective (eq. 1).** `sum_i sum_j dist_ij(x, alpha)` over the four
//! fingers and their MCP, PIP, DIP joints; not finite (rejected by the
//! search) where a joint would have to start inside the object.

use crate::real::Real;
use crate::solver::scalar::{brent_minimum, illinois_root, newton_bracketed};
use crate::solver::{NelderMeadOptions, NelderMeadReport, minimise_2};

/// The hand of Table I and where its fingers sit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerHand<T> {
    /// `a0`: CMC to MCP.
    pub palm: T,
    /// `a1`, `a2`, `a3`: proximal, medial, distal links.
    pub links: [T; 3],
    /// `t0` (palm) and `t1`, `t2`, `t3`: how far each joint must stay
    /// outside the object's surface.
    pub thickness: [T; 4],
    /// Per finger (index to little): MCP offset along the palm from `a0`,
    /// and across it (`y`).
    pub mcp_offsets: [[T; 2]; 4],
    /// MCP flexion limit, radians (from 0).
    pub mcp_limit: T,
    /// How far the MCP may extend beyond the open hand along a path,
    /// radians (a human MCP hyperextends by 20-30 degrees); the posture
    /// search itself stays within `[0, mcp_limit]`.
    pub mcp_extension: T,
    /// PIP flexion limit, radians (from 0); the DIP is 2/3 of it.
    pub pip_limit: T,
}

impl<T: Real> PlannerHand<T> {
    /// Table I: `a0..a3` = 75, 45, 25, 23 mm; `t0..t2` = 25, 10, 7.5 mm and
    /// `t3` = 5 mm, where the table prints 25 mm (a distal phalanx thicker
    /// than the palm, and than the proximal one, is a typo: the thicknesses
    /// fall by 2.5 mm a link). Fingers 20 mm apart across the palm
    /// (`y` = 30, 10, -10, -30 mm; the text gives none), MCP 90 degrees
    /// (20 of extension along a path), PIP 100 degrees.
    pub fn table_i() -> Self {
        PlannerHand {
            palm: T::of(75.0),
            links: [T::of(45.0), T::of(25.0), T::of(23.0)],
            thickness: [T::of(25.0), T::of(10.0), T::of(7.5), T::of(5.0)],
            mcp_offsets: [
                [T::zero(), T::of(30.0)],
                [T::zero(), T::of(10.0)],
                [T::zero(), T::of(-10.0)],
                [T::zero(), T::of(-30.0)],
            ],
            mcp_limit: T::of(90f64.to_radians()),
            mcp_extension: T::of(20f64.to_radians()),
            pip_limit: T::of(100f64.to_radians()),
        }
    }
}

/// The grasped cylinder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder<T> {
    /// `r_obj`.
    pub radius: T,
    /// `x_o`: where the axis crosses the `xz` plane.
    pub x: T,
    /// `z_o`.
    pub z: T,
    /// `beta`: the axis's inclination from `y` about `z`, radians.
    pub inclination: T,
}

impl<T: Real> Cylinder<T> {
    /// The seed's object: radius 25.5 mm at x = 95 mm, z = 100 mm.
    pub fn seed(inclination: T) -> Self {
        Cylinder {
            radius: T::of(25.5),
            x: T::of(95.0),
            z: T::of(100.0),
            inclination,
        }
    }
}

/// One finger's posture.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FingerPosture<T> {
    /// MCP, PIP, DIP flexion in the finger's plane, radians (DIP = 2/3 PIP).
    pub angles: [T; 3],
    /// Distances of MCP, PIP, DIP and fingertip from the axis.
    pub distances: [T; 4],
    /// The MCP in the CMC frame.
    pub mcp: [T; 3],
}

/// The whole hand at `(x, alpha)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HandPosture<T> {
    /// CMC x-coordinate.
    pub x: T,
    /// Hand inclination about `z`, radians.
    pub alpha: T,
    /// Index, middle, ring, little.
    pub fingers: [FingerPosture<T>; 4],
    /// Eq. (1): the sum of the MCP, PIP, DIP distances.
    pub objective: T,
}

/// Why a posture does not exist.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PostureError {
    /// A joint starts inside the object (the hand is placed through it).
    Penetrates {
        /// Index 0 .. little 3.
        finger: u8,
        /// 0 MCP, 1 PIP, 2 DIP, 3 fingertip.
        joint: u8,
    },
    /// A value is not finite.
    NotFinite,
}

const FINGER_NAMES: [&str; 4] = ["index", "middle", "ring", "little"];
const JOINT_NAMES: [&str; 4] = ["MCP", "PIP", "DIP", "fingertip"];

impl core::fmt::Display for PostureError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            PostureError::Penetrates { finger, joint } => write!(
                f,
                "the {} finger's {} would start inside the object (the hand placed through it)",
                FINGER_NAMES.get(usize::from(finger)).unwrap_or(&"?"),
                JOINT_NAMES.get(usize::from(joint)).unwrap_or(&"?")
            ),
            PostureError::NotFinite => write!(
                f,
                "no finite posture there (the object, the hand or the start is out of reach)"
            ),
        }
    }
}

impl core::error::Error for PostureError {}

/// How the fingers' planes of a hand turned by `alpha` map onto the plane
/// perpendicular to the object's axis (eq. 6, 7): `e1`, the unit projection
/// of the along-finger direction `u` there, and `c = |n_p . n_o|`, how much
/// the along-finger components shrink.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionMap<T> {
    e1: [T; 2],
    shrink: T,
}

impl<T: Real> SectionMap<T> {
    /// The map for `object` and hand inclination `alpha`; `None` when the
    /// fingers run along the axis (nothing of them shows in the section).
    pub fn new(object: &Cylinder<T>, alpha: T) -> Option<Self> {
        let (sa, ca) = alpha.sine_cosine();
        let (sb, cb) = object.inclination.sine_cosine();
        // u = R_z(alpha) x, n_o = R_z(alpha) y, d = (-sin beta, cos beta, 0).
        let u = [ca, sa];
        let n_o = [-sa, ca];
        let d = [-sb, cb];
        let shrink = n_o[0] * d[0] + n_o[1] * d[1];
        let u_d = u[0] * d[0] + u[1] * d[1];
        let e1 = [u[0] - d[0] * u_d, u[1] - d[1] * u_d];
        let e1_norm = (e1[0] * e1[0] + e1[1] * e1[1]).square_root();
        if e1_norm <= T::of(1e-6) {
            return None;
        }
        Some(SectionMap {
            e1: [e1[0] / e1_norm, e1[1] / e1_norm],
            shrink: if shrink < T::zero() { -shrink } else { shrink },
        })
    }

    /// The section of the finger whose MCP is at `mcp` (CMC frame).
    pub fn finger(&self, object: &Cylinder<T>, mcp: [T; 3]) -> Section<T> {
        let [x, y, _] = mcp;
        let rel = [x - object.x, y];
        Section {
            origin: [rel[0] * self.e1[0] + rel[1] * self.e1[1], -object.z],
            shrink: self.shrink,
        }
    }
}

/// One finger's plane seen in the section: points `(s, h)` of the finger's
/// plane (MCP at the origin) relative to the object's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section<T> {
    /// The MCP relative to the section's centre, in the perpendicular plane.
    origin: [T; 2],
    /// `c = cos(alpha - beta)`: how much the along-finger direction shrinks.
    shrink: T,
}

impl<T: Real> Section<T> {
    /// Where `(s, h)` lands, relative to the section's centre.
    pub fn point(&self, s: T, h: T) -> [T; 2] {
        let [x0, z0] = self.origin;
        [x0 + self.shrink * s, z0 + h]
    }

    /// Its distance from the axis.
    pub fn distance(&self, s: T, h: T) -> T {
        let [x, z] = self.point(s, h);
        (x * x + z * z).square_root()
    }
}

/// Chain positions `(s, h)` in the finger's plane for angles `theta1`,
/// `theta2` (DIP = 2/3 PIP): MCP, PIP, DIP, tip.
pub fn chain<T: Real>(links: [T; 3], theta1: T, theta2: T) -> [[T; 2]; 4] {
    let [a1, a2, a3] = links;
    let phi1 = theta1;
    let phi2 = theta1 + theta2;
    let phi3 = phi2 + theta2 * T::of(2.0 / 3.0);
    let (s1, c1) = phi1.sine_cosine();
    let (s2, c2) = phi2.sine_cosine();
    let (s3, c3) = phi3.sine_cosine();
    let pip = [a1 * c1, a1 * s1];
    let dip = [pip[0] + a2 * c2, pip[1] + a2 * s2];
    let tip = [dip[0] + a3 * c3, dip[1] + a3 * s3];
    [[T::zero(), T::zero()], pip, dip, tip]
}

/// Samples of the scans that look for the first contact.
const SCAN: usize = 8;

/// One finger wrapped around its section: `(theta1, theta2)`, or the joint
/// (1 PIP, 2 DIP) that cannot stay outside the object.
///
/// The finger closes from open: the MCP flexion `theta1` may grow until the
/// PIP (or, with the distal links open, the DIP or the fingertip) touches
/// its clearance circle, the first root of the clearance found by a scan
/// of [`SCAN`] steps and [`illinois_root`]. For each `theta1`, the PIP
/// flexion that brings the DIP nearest is the root of the derivative of its
/// squared distance, a trigonometric polynomial of degree two in the DIP's
/// heading `phi = theta1 + theta2`:
/// `F(phi) = -c P_x sin(phi) + P_z cos(phi) + a2 (1 - c^2) sin(phi) cos(phi)`
/// with `P` the PIP in the section (section II.A's map, `c` the shrink);
/// the DIP stops earlier where it or the fingertip touches. The PIP's and
/// the DIP's distances together fall as the finger closes, so the MCP stops
/// at its contact unless their sum rises before it, in which case Brent's
/// method finds the interior minimum.
fn wrap<T: Real>(section: &Section<T>, hand: &PlannerHand<T>, r: T) -> Result<(T, T), u8> {
    let [a1, a2, a3] = hand.links;
    let [_, t1, t2, t3] = hand.thickness;
    let clear = |t: T| (r + t) * (r + t);
    let (pip_clear, dip_clear, tip_clear) = (clear(t1), clear(t2), clear(t3));
    let c = section.shrink;
    let [x0, z0] = section.origin;
    let third = T::of(1.0 / 3.0);
    let tolerance = T::of(1e-6).max(T::EPSILON * T::of(16.0));
    // Clearances are differences of squared distances (mm^2):
    // a few ulps of their size is as close to zero as they get.
    let g_tolerance = T::EPSILON * T::of(8.0) * tip_clear;
    // The DIP's nearest heading enters the objective to second order only.
    let nearest_tolerance = T::of(1e-6).max(T::EPSILON.square_root());
    // The PIP in the section for e1 = (sin, cos) of theta1.
    let pip_of = |e1: (T, T)| (x0 + c * a1 * e1.1, z0 + a1 * e1.0);
    // Squared distances of the DIP and the fingertip: one sine and cosine,
    // e^(i theta2 / 3) and its powers (the PIP turns by 3 thirds, the DIP
    // by 2 more).
    let distal = |e1: (T, T), pip: (T, T), theta2: T| {
        let e = (theta2 * third).sine_cosine();
        let times = |a: (T, T), b: (T, T)| (a.0 * b.1 + a.1 * b.0, a.1 * b.1 - a.0 * b.0);
        let e2 = times(e, e);
        let u2 = times(e1, times(e2, e));
        let u3 = times(u2, e2);
        let (dx, dz) = (pip.0 + c * a2 * u2.1, pip.1 + a2 * u2.0);
        let (tx, tz) = (dx + c * a3 * u3.1, dz + a3 * u3.0);
        (dx * dx + dz * dz, tx * tx + tz * tz)
    };
    let clearance = |e1: (T, T), pip: (T, T), theta2: T| {
        let (dip, tip) = distal(e1, pip, theta2);
        (dip - dip_clear).min(tip - tip_clear)
    };
    // The first contact of a clearance `g` (non-negative at `lo`) on
    // `[lo, hi]`: the last feasible point. `curvature` bounds `|g''|`: a
    // sample that is a local minimum of the scan and lower than the
    // curvature allows between samples may hide a graze, a dip below zero
    // between two positive samples; Brent's minimum over its two intervals
    // then decides, and a negative minimum is the contact's bracket.
    // Brent's minimum of `g` on `[from.0, to]`; below zero, the contact
    // between `from` (clear) and it.
    let graze = |g: &dyn Fn(T) -> T, from: (T, T), to: T| {
        let (x_min, g_min) = brent_minimum(g, from.0, to, tolerance, 40);
        (g_min < T::zero())
            .then(|| illinois_root(g, from, (x_min, g_min), tolerance, g_tolerance, 40))
    };
    let first_contact = |g: &dyn Fn(T) -> T, lo: T, g_lo: T, hi: T, curvature: T| {
        let step = (hi - lo) / T::of(SCAN as f64);
        let hidden = curvature * step * step * T::of(0.5);
        let mut before = None;
        let mut previous = (lo, g_lo);
        for k in 1..=SCAN {
            let at = if k == SCAN {
                hi
            } else {
                lo + step * T::of(k as f64)
            };
            let value = g(at);
            if value < T::zero() || !value.is_finite() {
                return illinois_root(
                    g,
                    previous,
                    (at, value.min(T::zero())),
                    tolerance,
                    g_tolerance,
                    40,
                );
            }
            // A local minimum of the samples (the first one counts when
            // the scan rises from it): the true one is within a step.
            let (x_before, g_before) = before.unwrap_or(previous);
            if previous.1 <= g_before
                && previous.1 <= value
                && previous.1 < hidden
                && let Some(contact) = graze(g, (x_before, g_before), at)
            {
                return contact;
            }
            before = Some(previous);
            previous = (at, value);
        }
        // Still falling at the end: the minimum may lie in the last step.
        match before {
            Some(last_but_one) if previous.1 <= last_but_one.1 && previous.1 < hidden => {
                graze(g, last_but_one, hi).unwrap_or(hi)
            }
            _ => hi,
        }
    };
    // For the MCP flexion theta1: the PIP flexion whose DIP is nearest with
    // the DIP and the fingertip clear, and the DIP's squared distance;
    // `None` when no PIP flexion clears them.
    let distal_wrap = |theta1: T| -> Option<(T, T)> {
        let e1 = theta1.sine_cosine();
        let pip = pip_of(e1);
        let g = |theta2: T| clearance(e1, pip, theta2);
        // F rises through zero at the DIP's nearest heading.
        let k = a2 * (T::one() - c * c);
        let f_and_slope = |theta2: T| {
            let (s, co) = (theta1 + theta2).sine_cosine();
            (
                -c * pip.0 * s + pip.1 * co + k * s * co,
                -c * pip.0 * co - pip.1 * s + k * (co * co - s * s),
            )
        };
        let limit = hand.pip_limit;
        let (f0, _) = f_and_slope(T::zero());
        let (f1, _) = f_and_slope(limit);
        let nearest = if f0 >= T::zero() {
            T::zero()
        } else if f1 < T::zero() {
            limit
        } else {
            newton_bracketed(
                &f_and_slope,
                (T::zero(), f0),
                (limit, f1),
                nearest_tolerance,
                12,
            )
        };
        let g_nearest = g(nearest);
        let theta2 = if g_nearest >= T::zero() {
            nearest
        } else {
            // The DIP's distance rises away from `nearest` on both sides:
            // the nearer clear point on either side.
            let side = |end: T| {
                let step = (end - nearest) / T::of(SCAN as f64);
                let mut previous = (nearest, g_nearest);
                for k in 1..=SCAN {
                    let at = if k == SCAN {
                        end
                    } else {
                        nearest + step * T::of(k as f64)
                    };
                    let value = g(at);
                    if value >= T::zero() {
                        return Some(illinois_root(
                            &g,
                            (at, value),
                            previous,
                            tolerance,
                            g_tolerance,
                            40,
                        ));
                    }
                    previous = (at, value);
                }
                None
            };
            // The finger closing meets the near side first; past the
            // object is a posture only when nothing nearer is clear.
            let g0 = g(T::zero());
            if g0 >= T::zero() {
                illinois_root(
                    &g,
                    (T::zero(), g0),
                    (nearest, g_nearest),
                    tolerance,
                    g_tolerance,
                    40,
                )
            } else {
                side(limit)?
            }
        };
        Some((theta2, distal(e1, pip, theta2).0))
    };
    let pip_clearance = |theta1: T| {
        let (x, z) = pip_of(theta1.sine_cosine());
        x * x + z * z - pip_clear
    };
    let g0 = pip_clearance(T::zero());
    if !g0.is_finite() || g0 < T::zero() {
        return Err(1);
    }
    // The MCP closes until the PIP touches. The PIP's squared distance is
    // `|(x0 + c a1 cos, z0 + a1 sin)|^2`: its second derivative is at most
    // `2 a1 (a1 (1 + c^2) + c |x0| + |z0|)`.
    let pip_curvature = T::of(2.0) * a1 * (a1 * (T::one() + c * c) + c * x0.abs() + z0.abs());
    let contact = first_contact(&pip_clearance, T::zero(), g0, hand.mcp_limit, pip_curvature);
    let total = |theta1: T| match distal_wrap(theta1) {
        Some((_, dip)) => (pip_clearance(theta1) + pip_clear).square_root() + dip.square_root(),
        None => T::one() / T::zero(),
    };
    let at_contact = total(contact);
    let brent_tolerance = T::of(1e-5).max(T::EPSILON.square_root() * T::of(4.0));
    let (inside, value) = brent_minimum(&total, T::zero(), contact, brent_tolerance, 40);
    let theta1 = if value < at_contact {
        inside
    } else if at_contact.is_finite() {
        contact
    } else {
        return Err(2);
    };
    let (theta2, _) = distal_wrap(theta1).ok_or(2u8)?;
    Ok((theta1, theta2))
}

/// Finger `index` (0 index .. 3 little) of the hand at `(x, alpha)`, with
/// `map` the section map of `alpha`: its posture and its share of eq. (1),
/// the MCP's, PIP's and DIP's distances. The unit of work of a plan that is
/// spread over control periods ([`crate::planner::PlanJob`]).
pub fn finger_posture<T: Real>(
    hand: &PlannerHand<T>,
    object: &Cylinder<T>,
    map: &SectionMap<T>,
    x: T,
    alpha: T,
    index: usize,
) -> Result<(FingerPosture<T>, T), PostureError> {
    let penetrates = |joint: u8| PostureError::Penetrates {
        finger: index as u8,
        joint,
    };
    let offset = hand.mcp_offsets.get(index).ok_or(PostureError::NotFinite)?;
    let (sa, ca) = alpha.sine_cosine();
    let u = [ca, sa];
    let n_o = [-sa, ca];
    let r = object.radius;
    let [t0, ..] = hand.thickness;
    let along = hand.palm + offset[0];
    let across = offset[1];
    let mcp = [
        x + along * u[0] + across * n_o[0],
        along * u[1] + across * n_o[1],
        T::zero(),
    ];
    let section = map.finger(object, mcp);
    let d_mcp = section.distance(T::zero(), T::zero());
    if !d_mcp.is_finite() || d_mcp < r + t0 {
        return Err(penetrates(0));
    }
    let (theta1, theta2) = wrap(&section, hand, r).map_err(penetrates)?;
    let [_, pip, dip, tip] = chain(hand.links, theta1, theta2);
    let distances = [
        d_mcp,
        section.distance(pip[0], pip[1]),
        section.distance(dip[0], dip[1]),
        section.distance(tip[0], tip[1]),
    ];
    let share = distances[0] + distances[1] + distances[2];
    Ok((
        FingerPosture {
            angles: [theta1, theta2, theta2 * T::of(2.0 / 3.0)],
            distances,
            mcp,
        },
        share,
    ))
}

/// The posture at `(x, alpha)`.
pub fn posture<T: Real>(
    hand: &PlannerHand<T>,
    object: &Cylinder<T>,
    x: T,
    alpha: T,
) -> Result<HandPosture<T>, PostureError> {
    if !(x.is_finite() && alpha.is_finite()) {
        return Err(PostureError::NotFinite);
    }
    let map = SectionMap::new(object, alpha).ok_or(PostureError::NotFinite)?;
    let blank = FingerPosture {
        angles: [T::zero(); 3],
        distances: [T::zero(); 4],
        mcp: [T::zero(); 3],
    };
    let mut out = HandPosture {
        x,
        alpha,
        fingers: [blank; 4],
        objective: T::zero(),
    };
    let mut total = T::zero();
    for (i, finger) in out.fingers.iter_mut().enumerate() {
        let (posture, share) = finger_posture(hand, object, &map, x, alpha, i)?;
        *finger = posture;
        total += share;
    }
    out.objective = total;
    if total.is_finite() {
        Ok(out)
    } else {
        Err(PostureError::NotFinite)
    }
}

/// Eq. (1) at `(x, alpha)`; not finite where no posture exists.
pub fn objective<T: Real>(hand: &PlannerHand<T>, object: &Cylinder<T>, x: T, alpha: T) -> T {
    posture(hand, object, x, alpha).map_or(T::one() / T::zero(), |p| p.objective)
}

/// The optimal posture: Nelder-Mead from `start = [x mm, alpha degrees]`.
/// The search runs in millimetres and degrees, so one tolerance means the
/// same on both coordinates (0.1 mm and 0.1 degree are comparable sizes
/// of a hand's placement); the report's `x` is in those units.
pub fn optimise<T: Real>(
    hand: &PlannerHand<T>,
    object: &Cylinder<T>,
    start: [T; 2],
    options: &NelderMeadOptions,
) -> Result<(HandPosture<T>, NelderMeadReport<T, 2>), PostureError> {
    let radians = T::of(core::f64::consts::PI / 180.0);
    let mut f = |v: &[T; 2]| objective(hand, object, v[0], v[1] * radians);
    let report = minimise_2(&mut f, start, options).map_err(|_| PostureError::NotFinite)?;
    let [x, alpha_deg] = report.x;
    Ok((posture(hand, object, x, alpha_deg * radians)?, report))
}
