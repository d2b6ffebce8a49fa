//! The object's surfaces under the fingertips: their points, normals and
//! derivatives in the surface coordinates `(eta, zeta)`.

use crate::real::Real;
use nalgebra::Vector3;

/// The object's surface under one fingertip, parametrised by `(eta, zeta)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface<T> {
    /// Cylinder about `z`: `(R C eta, R S eta, zeta)`.
    Cylinder {
        /// Radius.
        radius: T,
    },
    /// Sphere: `R (C zeta C eta, C zeta S eta, S zeta)`.
    Sphere {
        /// Radius.
        radius: T,
    },
    /// A box face `y = side * half_width`: `(eta, side * half_width, zeta)`.
    BoxFace {
        /// +1 or -1.
        side: T,
        /// Half the box's width.
        half_width: T,
    },
}

impl<T: Real> Surface<T> {
    /// The surface's two tangent directions at `(eta, zeta)`, frame `B`
    /// (the parametrisation's derivatives, so they vary smoothly).
    pub fn tangents(&self, eta: T, zeta: T) -> (Vector3<T>, Vector3<T>) {
        match *self {
            Surface::Cylinder { .. } => {
                let (s, c) = eta.sine_cosine();
                (Vector3::new(-s, c, T::zero()), Vector3::z())
            }
            Surface::Sphere { .. } => {
                let (se, ce) = eta.sine_cosine();
                let (sz, cz) = zeta.sine_cosine();
                (
                    Vector3::new(-se, ce, T::zero()),
                    Vector3::new(-sz * ce, -sz * se, cz),
                )
            }
            Surface::BoxFace { .. } => (Vector3::x(), Vector3::z()),
        }
    }

    /// The derivatives of the point and of the two [`Surface::tangents`]
    /// by `eta` and by `zeta`, frame `B`: what the tracker's Jacobian needs
    /// of the surface, exact.
    pub fn derivatives(&self, eta: T, zeta: T) -> SurfaceDerivatives<T> {
        let zero = Vector3::zeros();
        match *self {
            Surface::Cylinder { radius } => {
                let (s, c) = eta.sine_cosine();
                SurfaceDerivatives {
                    point: [Vector3::new(-s, c, T::zero()) * radius, Vector3::z()],
                    first: [Vector3::new(-c, -s, T::zero()), zero],
                    second: [zero, zero],
                }
            }
            Surface::Sphere { radius } => {
                let (se, ce) = eta.sine_cosine();
                let (sz, cz) = zeta.sine_cosine();
                let u = Vector3::new(-se, ce, T::zero());
                let v = Vector3::new(-sz * ce, -sz * se, cz);
                let n = Vector3::new(cz * ce, cz * se, sz);
                SurfaceDerivatives {
                    point: [u * (radius * cz), v * radius],
                    first: [Vector3::new(-ce, -se, T::zero()), zero],
                    second: [-(u * sz), -n],
                }
            }
            Surface::BoxFace { .. } => SurfaceDerivatives {
                point: [Vector3::x(), Vector3::z()],
                first: [zero, zero],
                second: [zero, zero],
            },
        }
    }

    /// Point and outward normal at `(eta, zeta)`, frame `B`.
    pub fn at(&self, eta: T, zeta: T) -> (Vector3<T>, Vector3<T>) {
        match *self {
            Surface::Cylinder { radius } => {
                let (s, c) = eta.sine_cosine();
                (
                    Vector3::new(radius * c, radius * s, zeta),
                    Vector3::new(c, s, T::zero()),
                )
            }
            Surface::Sphere { radius } => {
                let (se, ce) = eta.sine_cosine();
                let (sz, cz) = zeta.sine_cosine();
                let n = Vector3::new(cz * ce, cz * se, sz);
                (n * radius, n)
            }
            Surface::BoxFace { side, half_width } => (
                Vector3::new(eta, side * half_width, zeta),
                Vector3::new(T::zero(), side, T::zero()),
            ),
        }
    }
}

/// [`Surface::derivatives`]: each pair is `(d/d eta, d/d zeta)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceDerivatives<T: Real> {
    /// Of the point.
    pub point: [Vector3<T>; 2],
    /// Of the first tangent.
    pub first: [Vector3<T>; 2],
    /// Of the second tangent.
    pub second: [Vector3<T>; 2],
}
