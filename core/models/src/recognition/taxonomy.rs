//! The contact-web taxonomy (seed 004, section 2.3.2, 3.2, Fig. 3, 11,
//! 12): volar grasps are power grasps ([`super::classify`](mod@super::classify)); non-volar
//! grasps are fingertip grasps (only fingertips touch, the web roughly
//! planar), split by the fit of their contact points to a circle (disc or
//! sphere) or to a line (prismatic), or composite non-volar grasps (other
//! segments touch, the web non-planar): the lateral pinch (thumb against
//! the side of the index, a power grasp) or the pinch.
//!
//! Fits (the seed's "closeness of fit to a circle or rectangle", made
//! definite with the contact normals): a disc's or a sphere's normals meet
//! at its centre, a prism's lie along one axis; the smaller relative
//! residual wins. Planarity: the points' out-of-plane spread (smallest
//! covariance eigenvalue over the largest) below [`PLANAR_SPREAD`].

use super::classify::{PowerGrasp, classify_power};
use super::web::ContactWeb;
use crate::real::Real;
use nalgebra::{Matrix3, Vector3};

/// Out-of-plane over largest spread (eigenvalue ratio) below which a web
/// is planar.
pub const PLANAR_SPREAD: f64 = 0.02;

/// A grasp class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GraspClass {
    /// A volar (power) grasp.
    Power(PowerGrasp),
    /// Fingertips on a circle: a disc or sphere precision grasp.
    FingertipCircular,
    /// Fingertips on a line: a prismatic precision grasp.
    FingertipPrismatic,
    /// Thumb against the side of the index: a (non-volar) power grasp.
    LateralPinch,
    /// Other segments than fingertips, no palm: a pinch.
    Pinch,
}

impl GraspClass {
    /// A lower-case name.
    pub const fn name(self) -> &'static str {
        match self {
            GraspClass::Power(p) => p.name(),
            GraspClass::FingertipCircular => "fingertip-circular",
            GraspClass::FingertipPrismatic => "fingertip-prismatic",
            GraspClass::LateralPinch => "lateral-pinch",
            GraspClass::Pinch => "pinch",
        }
    }
}

/// The classification of a web.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Classification<T> {
    /// The class.
    pub class: GraspClass,
    /// The web is (roughly) planar.
    pub planar: bool,
    /// Relative residuals of the circle and line fits (non-volar fingertip
    /// grasps; zero otherwise), see the module documentation.
    pub fit: [T; 2],
    /// `tau` of the cylindrical, type-1 coal-hammer and spherical power
    /// grasps (volar grasps; zero otherwise).
    pub tau: [T; 3],
}

/// Relative residuals of the circle and the line (rectangle) fits of the
/// contacts `(point, outward normal)`: a disc or a sphere has its normals
/// meeting at its centre, a prism its normals along one axis.
///
/// * circle: the least-squares point `c` nearest every normal line; the rms
///   distance of the lines from `c` over the mean distance of the points
///   from `c` (1 when the lines are parallel and `c` is undefined);
/// * line: `1 - lambda_max(sum n n^T) / n`, 0 when every normal is along
///   one axis.
fn fits<T: Real>(contacts: &[(Vector3<T>, Vector3<T>)]) -> [T; 2] {
    let count = T::of(contacts.len() as f64);
    if contacts.is_empty() {
        return [T::one(); 2];
    }
    let mut a = Matrix3::<T>::zeros();
    let mut b = Vector3::<T>::zeros();
    let mut normals = Matrix3::<T>::zeros();
    for (p, n) in contacts {
        let n = crate::real::try_unit(n, T::EPSILON).unwrap_or_else(Vector3::z);
        let projector = Matrix3::identity() - n * n.transpose();
        a += projector;
        b += projector * p;
        normals += n * n.transpose();
    }
    let largest = crate::solver::symmetric_eigen3(&normals).0.z;
    let line = (T::one() - largest / count).max(T::zero());
    // Parallel lines: a singular (or nearly) system. `a` is `count I -
    // normals`, so its smallest eigenvalue is `count - largest` (to the
    // sums' rounding): no second decomposition.
    let lo = count - largest;
    let circle = match crate::solver::solve_linear(a, b) {
        Some(centre) if lo > T::of(1e-3) * count => {
            let mut sum = T::zero();
            let mut reach = T::zero();
            for (p, n) in contacts {
                let n = crate::real::try_unit(n, T::EPSILON).unwrap_or_else(Vector3::z);
                let d = p - centre;
                let off = d - n * d.dot(&n);
                sum += off.norm_squared();
                reach += d.norm_squared().square_root();
            }
            if reach > T::zero() {
                (sum / count).square_root() / (reach / count)
            } else {
                T::one()
            }
        }
        _ => T::one(),
    };
    [circle, line]
}

/// Classifies `web`, the best configuration's `c_eff` and the thumb's
/// abduction from its standard position (degrees).
pub fn classify<T: Real>(
    web: &ContactWeb<T>,
    c_eff: T,
    thumb_abduction_deg: T,
) -> Classification<T> {
    let mut pairs = [(Vector3::zeros(), Vector3::zeros()); super::web::MAX_WEB_CONTACTS];
    let mut n = 0;
    for (pair, c) in pairs.iter_mut().zip(web.contacts()) {
        *pair = (c.point, c.normal);
        n += 1;
    }
    let pairs = pairs.get(..n).unwrap_or(&[]);
    let planar = web
        .spread
        .is_some_and(|[lo, _, hi]| hi <= T::zero() || lo / hi < T::of(PLANAR_SPREAD));
    if web.volar() {
        let (power, tau) = classify_power(c_eff, thumb_abduction_deg);
        return Classification {
            class: GraspClass::Power(power),
            planar,
            fit: [T::zero(); 2],
            tau,
        };
    }
    let fingertips_only = web.contacts().all(|c| c.segment == 0);
    if !fingertips_only {
        let fingers: u32 = (0..6u8)
            .filter(|id| web.contacts().any(|c| c.finger == *id))
            .count() as u32;
        let index_side = web.contacts().any(|c| c.finger == 2 && c.segment != 0);
        let thumb = web.contacts().any(|c| c.finger == 1);
        let class = if fingers == 2 && thumb && index_side {
            GraspClass::LateralPinch
        } else {
            GraspClass::Pinch
        };
        return Classification {
            class,
            planar,
            fit: [T::zero(); 2],
            tau: [T::zero(); 3],
        };
    }
    let fit = fits(pairs);
    let class = if fit[0] < fit[1] {
        GraspClass::FingertipCircular
    } else {
        GraspClass::FingertipPrismatic
    };
    Classification {
        class,
        planar,
        fit,
        tau: [T::zero(); 3],
    }
}

#[cfg(test)]
mod tests {
    use crate::real::Real;
    use nalgebra::{Matrix3, Vector3};

    proptest::proptest! {
        /// The circle fit's singularity test reads the smallest eigenvalue
        /// of `sum (I - n n^T)` as `count - lambda_max(sum n n^T)`.
        #[test]
        fn the_projectors_smallest_eigenvalue_is_the_count_less_the_normals_largest(
            normals in proptest::collection::vec(
                (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
                1..12,
            ),
        ) {
            let units = normals
                .iter()
                .map(|&(x, y, z)| Vector3::new(x, y, z))
                .filter(|n| n.norm_squared() > 1e-6)
                .map(|n| n / n.norm_squared().square_root());
            let mut projectors = Matrix3::zeros();
            let mut outer = Matrix3::zeros();
            let mut count = 0.0;
            for n in units {
                projectors += Matrix3::identity() - n * n.transpose();
                outer += n * n.transpose();
                count += 1.0;
            }
            let lo = crate::solver::symmetric_eigen3(&projectors).0.x;
            let largest = crate::solver::symmetric_eigen3(&outer).0.z;
            proptest::prop_assert!((lo - (count - largest)).abs() <= 1e-9 * count.max(1.0));
        }
    }
}
