//! The contact web (seed 004, section 2.3) and the force model of section
//! 3.1: from contacts (point, outward object normal, optional force) to the
//! real fingers' forces projected on the contact polygon's plane.
//!
//! * A contact belongs to a real finger: 0 palm, 1 thumb, 2-5 index to
//!   little; at most [`MAX_CONTACTS`] per finger (phalanges) and one palm
//!   contact, 16 in all.
//! * **Force model** (when forces are not measured): every finger in
//!   contact pushes with the same total force, split equally over its
//!   contacts, each along the object's inward surface normal.
//! * **Projection**: the forces are projected on the contact polygon's
//!   plane (CPP), the least-squares plane of the contact points (its normal
//!   the covariance's smallest eigenvector); with fewer than three contacts,
//!   collinear ones, or a web that is not planar (its out-of-plane spread
//!   above [`super::taxonomy::PLANAR_SPREAD`] of the largest: the volar
//!   webs, which the seed notes are spatially non-planar) the forces are
//!   used as they are.

use super::cohesion::{MAX_CONTACTS, MAX_FINGERS, RealFinger};
use crate::real::Real;
use nalgebra::{Matrix3, Vector3};

/// Contacts at most: three per finger and thumb, one palm.
pub const MAX_WEB_CONTACTS: usize = 16;

/// One contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact<T: Real> {
    /// 0 palm, 1 thumb, 2 index, 3 middle, 4 ring, 5 little.
    pub finger: u8,
    /// Where, object or hand frame (any frame, the same for all).
    pub point: Vector3<T>,
    /// The object's outward surface normal there.
    pub normal: Vector3<T>,
    /// The measured force on the object, when known.
    pub force: Option<Vector3<T>>,
    /// Which segment touches: 0 the fingertip (distal phalanx), 1 the
    /// middle, 2 the proximal phalanx, or the side of a finger (3); 0 for
    /// the palm.
    pub segment: u8,
}

/// Why a web cannot be analysed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WebError {
    /// More contacts than the web holds; the rejected one's index.
    Full(usize),
    /// A finger id above 5.
    UnknownFinger(u8),
    /// More than three contacts on one finger, or two on the palm.
    TooManyOnFinger(u8),
    /// A contact's point, normal or force is not finite, or a normal is zero.
    NotFinite(usize),
}

impl core::fmt::Display for WebError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            WebError::Full(capacity) => {
                write!(
                    f,
                    "more than {capacity} contacts: a web holds at most {capacity}"
                )
            }
            WebError::UnknownFinger(id) => {
                write!(f, "finger {id} is not one of 0 (palm) to 5 (little)")
            }
            WebError::TooManyOnFinger(id) => write!(
                f,
                "finger {id} has too many contacts (three at most, one on the palm)"
            ),
            WebError::NotFinite(k) => write!(
                f,
                "contact {k} (from 0): its point, normal or force is not finite, or its normal is zero"
            ),
        }
    }
}

impl core::error::Error for WebError {}

/// The contact web: every finger's forces, ready for the virtual-finger
/// search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactWeb<T: Real> {
    fingers: [RealFinger<T>; MAX_FINGERS],
    count: usize,
    /// The contact polygon plane's unit normal, when there is a plane.
    pub plane_normal: Option<Vector3<T>>,
    /// The contact points' spread: the eigenvalues, ascending, of the
    /// covariance of their points (`None` without a contact), computed once
    /// for the plane and the taxonomy's planarity.
    pub spread: Option<[T; 3]>,
    /// Every contact, as given.
    contacts: [Option<Contact<T>>; MAX_WEB_CONTACTS],
}

impl<T: Real> ContactWeb<T> {
    /// Builds the web from `contacts` (forces by the force model where
    /// missing), projected on the CPP.
    pub fn new(contacts: &[Contact<T>]) -> Result<Self, WebError> {
        if contacts.len() > MAX_WEB_CONTACTS {
            return Err(WebError::Full(MAX_WEB_CONTACTS));
        }
        let mut per_finger = [0usize; MAX_FINGERS];
        for (k, c) in contacts.iter().enumerate() {
            let slot = per_finger
                .get_mut(usize::from(c.finger))
                .ok_or(WebError::UnknownFinger(c.finger))?;
            *slot += 1;
            let limit = if c.finger == 0 { 1 } else { MAX_CONTACTS };
            if *slot > limit {
                return Err(WebError::TooManyOnFinger(c.finger));
            }
            let finite = |v: &Vector3<T>| v.iter().all(|x| x.is_finite());
            if !finite(&c.point)
                || !finite(&c.normal)
                || c.normal.norm_squared().square_root() <= T::zero()
                || c.force.is_some_and(|f| !finite(&f))
            {
                return Err(WebError::NotFinite(k));
            }
        }
        let (plane_normal, spread) = contact_plane(contacts);
        let zero = RealFinger {
            id: 0,
            forces: [Vector3::zeros(); MAX_CONTACTS],
            count: 0,
        };
        let mut fingers = [zero; MAX_FINGERS];
        let mut count = 0;
        for id in 0..MAX_FINGERS as u8 {
            let n = per_finger.get(usize::from(id)).copied().unwrap_or(0);
            if n == 0 {
                continue;
            }
            let Some(finger) = fingers.get_mut(count) else {
                break;
            };
            finger.id = id;
            let share = T::one() / T::of(n as f64);
            for c in contacts.iter().filter(|c| c.finger == id) {
                let force = c
                    .force
                    .unwrap_or_else(|| -c.normal / c.normal.norm_squared().square_root() * share);
                let projected = match plane_normal {
                    Some(p) => force - p * force.dot(&p),
                    None => force,
                };
                if let Some(slot) = finger.forces.get_mut(usize::from(finger.count)) {
                    *slot = projected;
                    finger.count += 1;
                }
            }
            count += 1;
        }
        rescale(fingers.get_mut(..count).unwrap_or(&mut []));
        let mut kept = [None; MAX_WEB_CONTACTS];
        for (slot, c) in kept.iter_mut().zip(contacts) {
            *slot = Some(*c);
        }
        Ok(ContactWeb {
            fingers,
            count,
            plane_normal,
            spread,
            contacts: kept,
        })
    }

    /// The contacts, as given.
    pub fn contacts(&self) -> impl Iterator<Item = &Contact<T>> {
        self.contacts.iter().flatten()
    }

    /// The real fingers in contact, palm first.
    pub fn fingers(&self) -> &[RealFinger<T>] {
        self.fingers.get(..self.count).unwrap_or(&[])
    }

    /// True when the palm touches the object (a volar grasp).
    pub fn volar(&self) -> bool {
        self.fingers().iter().any(|f| f.id == 0)
    }
}

/// The least-squares plane's unit normal of the contact points, `None`
/// with fewer than three or collinear points; and their spread (the
/// covariance's eigenvalues ascending, `None` without a point).
fn contact_plane<T: Real>(contacts: &[Contact<T>]) -> (Option<Vector3<T>>, Option<[T; 3]>) {
    if contacts.is_empty() {
        return (None, None);
    }
    let n = T::of(contacts.len() as f64);
    let centroid = contacts
        .iter()
        .fold(Vector3::zeros(), |s: Vector3<T>, c| s + c.point)
        / n;
    let mut covariance = Matrix3::zeros();
    for c in contacts {
        let d = c.point - centroid;
        covariance += d * d.transpose();
    }
    let (values, vectors) = crate::solver::symmetric_eigen3(&covariance);
    let spread = Some([values.x, values.y, values.z]);
    // Collinear: two vanishing spreads; not planar: no plane to project on.
    if contacts.len() < 3
        || values.y <= T::EPSILON * T::of(1e3) * values.z.max(T::one())
        || values.x > T::of(super::taxonomy::PLANAR_SPREAD) * values.z
    {
        return (None, spread);
    }
    let normal: Vector3<T> = vectors.column(0).into_owned();
    (crate::real::try_unit(&normal, T::EPSILON), spread)
}

/// The web's forces times a power of two while their largest component is
/// beyond `2^±32`, so that no square over- or underflows (in `f32` either):
/// every ratio, and so every membership and the partition, is that of the
/// forces as given (the model is scale-invariant; a power of two scales
/// exactly). A force of `1e200` or `1e-200` newtons then gets a unit
/// force's partition, not an infinity's or a zero's. Forces within the
/// bounds are untouched.
#[inline(never)]
fn rescale<T: Real>(fingers: &mut [RealFinger<T>]) {
    let largest = |fingers: &[RealFinger<T>]| {
        fingers
            .iter()
            .flat_map(|f| f.forces.iter().take(usize::from(f.count)))
            .flat_map(|v| v.iter())
            .fold(T::zero(), |m, x| m.max(x.abs()))
    };
    let step = T::of(4_294_967_296.0);
    let (high, low) = (step, T::one() / step);
    // Each pass moves the largest by 2^32: at most 32 for any f64.
    for _ in 0..40 {
        let m = largest(fingers);
        let factor = if m > high && m.is_finite() {
            low
        } else if m < low && m > T::zero() {
            high
        } else {
            return;
        };
        for finger in fingers.iter_mut() {
            for force in finger.forces.iter_mut() {
                *force *= factor;
            }
        }
    }
}
