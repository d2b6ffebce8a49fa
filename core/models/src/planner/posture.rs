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
    /// How the finger closes onto the posture from the open hand, clear of
    /// the object all the way.
    pub closing: Closing,
}

/// How a finger closes from the open hand onto its posture: joints moving
/// in phases, each certified clear of the object over its whole sweep
/// (every phalanx's capsule, continuously, not at samples), so a posture
/// the planner reports can be reached without touching the object first.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Closing {
    /// The MCP flexes with the finger straight, then the PIP (and the DIP,
    /// 2/3 of it) flex onto the object.
    #[default]
    ProximalFirst,
    /// The PIP and DIP flex to their limit (a fist), the MCP flexes, then
    /// the PIP and DIP open onto the object: for a finger that reaches past
    /// the object's near side, which a straight finger would strike.
    CurlFirst,
}

impl Closing {
    /// Its name in reports and plan files.
    pub fn name(self) -> &'static str {
        match self {
            Closing::ProximalFirst => "proximal-first",
            Closing::CurlFirst => "curl-first",
        }
    }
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
    /// The posture is clear of the object, but the finger cannot close
    /// onto it from the open hand without striking the object first (by
    /// either [`Closing`]).
    Unreachable {
        /// Index 0 .. little 3.
        finger: u8,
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
            PostureError::Unreachable { finger } => write!(
                f,
                "the {} finger cannot close onto its posture without striking the object first",
                FINGER_NAMES.get(usize::from(finger)).unwrap_or(&"?")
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

/// How many times [`first_contact`] may halve a scan's step.
const MAX_HALVINGS: usize = 24;

/// The squared distance of the segment `[a, b]` from the origin (the
/// section's centre): the capsule test of a phalanx whose joints are at `a`
/// and `b`. Exact: the nearer end, or the foot of the perpendicular when it
/// falls inside (its squared length from the cross product, which does not
/// cancel when the segment passes near the centre).
pub fn segment_distance_squared<T: Real>(a: [T; 2], b: [T; 2]) -> T {
    let d = [b[0] - a[0], b[1] - a[1]];
    let length_squared = d[0] * d[0] + d[1] * d[1];
    let along = -(a[0] * d[0] + a[1] * d[1]);
    if along <= T::zero() || length_squared <= T::zero() {
        a[0] * a[0] + a[1] * a[1]
    } else if along >= length_squared {
        b[0] * b[0] + b[1] * b[1]
    } else {
        let cross = a[0] * d[1] - a[1] * d[0];
        cross * cross / length_squared
    }
}

/// The first contact of a clearance `g` on `[lo.0, hi]`, given
/// `lo.1 = g(lo.0) >= 0` (and `g(hi)` when known): the last clear point
/// before `g` first falls below zero, or `hi` when it never does.
///
/// `curvature` bounds `g''` from above. The clearances here are squared
/// distances of segments from the centre less the squared clearance radius;
/// a minimum over the segment's points of functions with `g'' <= K` keeps
/// that bound (its kinks are peaks, never valleys), so on a step `[a, b]`
/// `g >= min(g(a), g(b)) - K (b - a)^2 / 8`. A step whose bound is at least
/// `-slack` is clear; any other is halved (left half first), at most
/// [`MAX_HALVINGS`] times; a step that ends below zero and whose bound is
/// within `slack` brackets the contact for [`illinois_root`]. So no graze
/// deeper than `slack` (squared units) passes between two clear samples,
/// and the contact returned is the first one to that depth. The steps
/// start from the whole interval and are halved only where the bound
/// needs it: about 10 evaluations for a sweep that ends in contact, 3 for
/// one that stays well clear.
fn first_contact<T: Real>(
    g: &dyn Fn(T) -> T,
    lo: (T, T),
    (hi, g_hi): (T, Option<T>),
    curvature: T,
    slack: T,
    tolerance: T,
    g_tolerance: T,
) -> T {
    let eighth = T::of(0.125);
    let mut clear = lo;
    let mut pending = [(hi, g_hi.unwrap_or_else(|| g(hi))); MAX_HALVINGS + 1];
    let mut count = 1usize;
    while let Some(&(b, gb)) = pending.get(count.wrapping_sub(1)) {
        let h = b - clear.0;
        let bound = curvature * h * h * eighth;
        let finite = gb.is_finite();
        if finite && gb >= T::zero() && clear.1.min(gb) - bound >= -slack {
            clear = (b, gb);
            count -= 1;
            continue;
        }
        let halved_enough = count > MAX_HALVINGS || h <= tolerance;
        if !(finite && gb >= T::zero()) && (bound <= slack || halved_enough) {
            return illinois_root(
                g,
                clear,
                (b, if finite { gb } else { -T::one() }),
                tolerance,
                g_tolerance,
                40,
            );
        }
        if halved_enough {
            // A graze shallower than the step's resolution: clear.
            clear = (b, gb);
            count -= 1;
            continue;
        }
        let middle = (clear.0 + b) * T::of(0.5);
        if let Some(slot) = pending.get_mut(count) {
            *slot = (middle, g(middle));
        }
        count += 1;
    }
    hi
}

/// The clearance of a finger at joint angles `[theta1, theta2, _]` (DIP =
/// 2/3 PIP) in `section`: the least over its proximal, medial and distal
/// capsules of the segment's squared distance from the centre less its
/// clearance radius `r + t_k` squared (below zero: a phalanx inside), with
/// the depth that counts as touching (the search's `slack`, 1e-7 mm in
/// `f64`, 1e-3 mm in `f32`) in the same units. A check at one instant;
/// the closings are certified over their whole sweep instead.
pub fn phalanx_clearance<T: Real>(
    section: &Section<T>,
    hand: &PlannerHand<T>,
    r: T,
    angles: [T; 3],
) -> (T, T) {
    let points = chain(hand.links, angles[0], angles[1]).map(|[s, h]| section.point(s, h));
    let mut least = T::one() / T::zero();
    for (ends, t) in points.windows(2).zip(hand.thickness.iter().skip(1)) {
        if let [a, b] = ends {
            least = least.min(segment_distance_squared(*a, *b) - (r + *t) * (r + *t));
        }
    }
    let [.., t3] = hand.thickness;
    let depth = T::of(1e-7).max(T::EPSILON * T::of(1e4));
    (least, T::of(2.0) * depth * (r + t3))
}

/// One finger wrapped around its section: `(theta1, theta2)`, or the joint
/// (1 PIP, 2 DIP) that cannot stay outside the object.
///
/// **Capsules.** Each phalanx is the capsule of its link's thickness
/// around the segment between its joints: the proximal one (`t1`) from the
/// MCP to the PIP, the medial one (`t2`) to the DIP, the distal one (`t3`)
/// to the fingertip. A capsule is clear of the object when its segment is
/// at least `r_obj + t_k` from the axis, which is its distance from the
/// centre in the section, exactly ([`segment_distance_squared`]); the
/// joints' own clearances (`r_obj + t1` for the PIP and so on) are the
/// segments' ends.
///
/// The finger closes from open: the MCP flexion `theta1` may grow until the
/// proximal phalanx touches, the first contact of its clearance
/// ([`first_contact`]). For each `theta1`, the PIP flexion that brings the
/// DIP nearest is the root of the derivative of its squared distance, a
/// trigonometric polynomial of degree two in the DIP's heading
/// `phi = theta1 + theta2`:
/// `F(phi) = -c P_x sin(phi) + P_z cos(phi) + a2 (1 - c^2) sin(phi) cos(phi)`
/// with `P` the PIP in the section (section II.A's map, `c` the shrink);
/// the PIP stops earlier where the medial or the distal phalanx first
/// touches on the way there. The PIP's and the DIP's distances together
/// fall as the finger closes, so the MCP stops at its contact unless their
/// sum rises before it, in which case Brent's method finds the interior
/// minimum.
fn wrap<T: Real>(section: &Section<T>, hand: &PlannerHand<T>, r: T) -> Result<(T, T, Closing), u8> {
    let [a1, a2, a3] = hand.links;
    let [_, t1, t2, t3] = hand.thickness;
    let clear = |t: T| (r + t) * (r + t);
    let (pip_clear, dip_clear, tip_clear) = (clear(t1), clear(t2), clear(t3));
    let c = section.shrink;
    let [x0, z0] = section.origin;
    let mcp = [x0, z0];
    let third = T::of(1.0 / 3.0);
    let tolerance = T::of(1e-6).max(T::EPSILON * T::of(16.0));
    // Clearances are differences of squared distances (mm^2):
    // a few ulps of their size is as close to zero as they get.
    let g_tolerance = T::EPSILON * T::of(8.0) * tip_clear;
    // A graze 1e-7 mm deep in f64, 1e-3 mm in f32 (a sixteenth of what the
    // PlanResult's 0.01 degree moves a fingertip), or what the precision
    // resolves.
    let depth = T::of(1e-7).max(T::EPSILON * T::of(1e4));
    let slack = g_tolerance.max(T::of(2.0) * depth * (r + t3));
    // The DIP's nearest heading enters the objective to second order only.
    let nearest_tolerance = T::of(1e-6).max(T::EPSILON.square_root());
    // The PIP in the section for e1 = (sin, cos) of theta1.
    let pip_of = |e1: (T, T)| [x0 + c * a1 * e1.1, z0 + a1 * e1.0];
    // The DIP and the fingertip: one sine and cosine, e^(i theta2 / 3) and
    // its powers (the PIP turns by 3 thirds, the DIP by 2 more).
    let distal = |e1: (T, T), pip: [T; 2], theta2: T| {
        let e = (theta2 * third).sine_cosine();
        let times = |a: (T, T), b: (T, T)| (a.0 * b.1 + a.1 * b.0, a.1 * b.1 - a.0 * b.0);
        let e2 = times(e, e);
        let u2 = times(e1, times(e2, e));
        let u3 = times(u2, e2);
        let dip = [pip[0] + c * a2 * u2.1, pip[1] + a2 * u2.0];
        let tip = [dip[0] + c * a3 * u3.1, dip[1] + a3 * u3.0];
        (dip, tip)
    };
    let squared = |p: [T; 2]| p[0] * p[0] + p[1] * p[1];
    // The medial and the distal capsules' clearance.
    let clearance = |e1: (T, T), pip: [T; 2], theta2: T| {
        let (dip, tip) = distal(e1, pip, theta2);
        (segment_distance_squared(pip, dip) - dip_clear)
            .min(segment_distance_squared(dip, tip) - tip_clear)
    };
    let two = T::of(2.0);
    // Bounds on `|P''|` of a squared distance `|P|^2` along a chain:
    // `2 (|P| |P''| + |P'|^2)` with the speeds and accelerations of its
    // points (the section only shrinks them).
    let curvature =
        |reach: T, speed: T, acceleration: T| two * (reach * acceleration + speed * speed);
    let proximal_curvature = curvature(squared(mcp).square_root() + a1, a1, a1);
    let distal_speed = a2 + a3 * T::of(5.0 / 3.0);
    let distal_acceleration = a2 + a3 * T::of(25.0 / 9.0);
    // For the MCP flexion theta1: the PIP flexion whose DIP is nearest with
    // the medial and distal phalanges clear on the way from open, and the
    // DIP's squared distance; `None` when no PIP flexion clears them.
    let distal_wrap = |theta1: T| -> Option<(T, T)> {
        let e1 = theta1.sine_cosine();
        let pip = pip_of(e1);
        let g = |theta2: T| clearance(e1, pip, theta2);
        // F rises through zero at the DIP's nearest heading.
        let k = a2 * (T::one() - c * c);
        let f_and_slope = |theta2: T| {
            let (s, co) = (theta1 + theta2).sine_cosine();
            (
                -c * pip[0] * s + pip[1] * co + k * s * co,
                -c * pip[0] * co - pip[1] * s + k * (co * co - s * s),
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
        let g0 = if g_nearest >= T::zero() {
            T::zero()
        } else {
            g(T::zero())
        };
        let theta2 = if g_nearest >= T::zero() {
            nearest
        } else if g0 >= T::zero() {
            // The finger closing meets the near side first.
            if nearest > T::zero() {
                // The PIP is fixed: its distance bounds the chain's reach.
                let reach = squared(pip).square_root() + a2 + a3;
                first_contact(
                    &g,
                    (T::zero(), g0),
                    (nearest, Some(g_nearest)),
                    curvature(reach, distal_speed, distal_acceleration),
                    slack,
                    tolerance,
                    g_tolerance,
                )
            } else {
                T::zero()
            }
        } else {
            // Open, the distal phalanges are inside: past the object is a
            // posture only when nothing nearer is clear, the first clear
            // flexion beyond the DIP's nearest.
            {
                let step = (limit - nearest) / T::of(SCAN as f64);
                let mut previous = (nearest, g_nearest);
                let mut found = None;
                for k in 1..=SCAN {
                    let at = if k == SCAN {
                        limit
                    } else {
                        nearest + step * T::of(k as f64)
                    };
                    let value = g(at);
                    if value >= T::zero() {
                        found = Some(illinois_root(
                            &g,
                            (at, value),
                            previous,
                            tolerance,
                            g_tolerance,
                            40,
                        ));
                        break;
                    }
                    previous = (at, value);
                }
                found?
            }
        };
        Some((theta2, squared(distal(e1, pip, theta2).0)))
    };
    let proximal_clearance =
        |theta1: T| segment_distance_squared(mcp, pip_of(theta1.sine_cosine())) - pip_clear;
    let g0 = proximal_clearance(T::zero());
    if !g0.is_finite() || g0 < T::zero() {
        return Err(1);
    }
    // The MCP closes until the proximal phalanx touches.
    let contact = first_contact(
        &proximal_clearance,
        (T::zero(), g0),
        (hand.mcp_limit, None),
        proximal_curvature,
        slack,
        tolerance,
        g_tolerance,
    );
    let total = |theta1: T| match distal_wrap(theta1) {
        Some((_, dip)) => squared(pip_of(theta1.sine_cosine())).square_root() + dip.square_root(),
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
    // The closing: each phase's sweep certified by `first_contact` over the
    // whole phase (clear when the search reaches the phase's end). The
    // phase ends at the posture, in contact: a clearance there within
    // `slack` below zero counts as touching.
    let reaches = |g: &dyn Fn(T) -> T, from: T, to: T, curvature: T| {
        let (g_from, g_to) = (g(from), g(to));
        if !(g_from >= T::zero() && g_to >= -slack) {
            return false;
        }
        let end = (to, Some(g_to.max(T::zero())));
        first_contact(
            g,
            (from, g_from),
            end,
            curvature,
            slack,
            tolerance,
            g_tolerance,
        ) >= to
    };
    // The whole finger turning about the MCP: every point within the
    // open finger's reach, at that speed and acceleration a radian.
    let reach = a1 + a2 + a3;
    let turning_curvature = curvature(squared(mcp).square_root() + reach, reach, reach);
    let whole = |theta1: T, theta2: T| {
        let e1 = theta1.sine_cosine();
        proximal_clearance(theta1).min(clearance(e1, pip_of(e1), theta2))
    };
    let e1 = theta1.sine_cosine();
    let pip = pip_of(e1);
    let flexing_curvature = curvature(
        squared(pip).square_root() + a2 + a3,
        distal_speed,
        distal_acceleration,
    );
    let at_posture = |theta2: T| clearance(e1, pip, theta2);
    // Both closings may start from a pre-shape, the straight finger
    // extended by up to `mcp_extension`.
    let extended = -hand.mcp_extension.max(T::zero());
    let straight = |theta1: T| whole(theta1, T::zero());
    let proximal_first = reaches(&straight, extended, theta1, turning_curvature)
        && reaches(&at_posture, T::zero(), theta2, flexing_curvature);
    if proximal_first {
        return Ok((theta1, theta2, Closing::ProximalFirst));
    }
    let limit = hand.pip_limit;
    let e0 = T::zero().sine_cosine();
    let pip0 = pip_of(e0);
    let open_curvature = curvature(
        squared(pip0).square_root() + a2 + a3,
        distal_speed,
        distal_acceleration,
    );
    let curl_first = reaches(&straight, extended, T::zero(), turning_curvature)
        && reaches(
            &|t| clearance(e0, pip0, t),
            T::zero(),
            limit,
            open_curvature,
        )
        && reaches(&|t| whole(t, limit), T::zero(), theta1, turning_curvature)
        && reaches(
            &|u| at_posture(limit - u),
            T::zero(),
            limit - theta2,
            flexing_curvature,
        );
    if curl_first {
        return Ok((theta1, theta2, Closing::CurlFirst));
    }
    Err(3)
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
    // The palm behind the finger, back to the CMC's line across it, is the
    // capsule of the palm's thickness `t0`; the MCP is its end.
    let palm = segment_distance_squared(
        section.point(-along, T::zero()),
        section.point(T::zero(), T::zero()),
    );
    if !(d_mcp.is_finite() && palm.is_finite()) || d_mcp < r + t0 || palm < (r + t0) * (r + t0) {
        return Err(penetrates(0));
    }
    let (theta1, theta2, closing) = wrap(&section, hand, r).map_err(|joint| match joint {
        3 => PostureError::Unreachable {
            finger: index as u8,
        },
        _ => penetrates(joint),
    })?;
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
            closing,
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
        closing: Closing::ProximalFirst,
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
