//! A circle and its Pedoe vector.

use crate::real::{Point, Real};
use nalgebra::{Matrix4, Vector4};

/// `g` of eq. 2: `(1/2) [[0,1,0,0],[1,0,0,0],[0,0,-2,0],[0,0,0,-2]]`, as a
/// function so it can be built for any float type.
#[allow(non_snake_case)]
pub fn MINKOWSKI_METRIC<T: Real>() -> Matrix4<T> {
    let (z, h, m) = (T::zero(), T::of(0.5), -T::one());
    Matrix4::new(z, h, z, z, h, z, z, z, z, z, m, z, z, z, z, m)
}

/// `G = g^-1 = [[0,2,0,0],[2,0,0,0],[0,0,-1,0],[0,0,0,-1]]`.
#[allow(non_snake_case)]
pub fn G_INVERSE<T: Real>() -> Matrix4<T> {
    let (z, two, m) = (T::zero(), T::of(2.0), -T::one());
    Matrix4::new(z, two, z, z, two, z, z, z, z, z, m, z, z, z, z, m)
}

/// A circle in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle<T> {
    /// Centre.
    pub centre: Point<T>,
    /// Radius, positive.
    pub radius: T,
}

impl<T: Real> Circle<T> {
    /// The circle of radius `radius` about `(x, y)`.
    pub fn new(x: T, y: T, radius: T) -> Self {
        Circle {
            centre: Point::new(x, y),
            radius,
        }
    }

    /// `(b, b_bar, x_dot, y_dot) = (1/r, (x^2 + y^2 - r^2)/r, x/r, y/r)`.
    pub fn pedoe_vector(&self) -> Vector4<T> {
        let Point { x, y } = self.centre;
        let r = self.radius;
        Vector4::new(T::one() / r, (x * x + y * y - r * r) / r, x / r, y / r)
    }

    /// The Darboux product (power of the pair): `d^2 - r1^2 - r2^2`.
    pub fn darboux(&self, other: &Circle<T>) -> T {
        let dx = self.centre.x - other.centre.x;
        let dy = self.centre.y - other.centre.y;
        dx * dx + dy * dy - self.radius * self.radius - other.radius * other.radius
    }

    /// The Pedoe inner product, eq. 1: `darboux / (2 r1 r2)`. It is -1 for a
    /// circle with itself, 1 for external and -1 for internal tangency, and
    /// `cos(phi)` for circles crossing at angle `phi`.
    pub fn pedoe_product(&self, other: &Circle<T>) -> T {
        self.darboux(other) / (T::of(2.0) * self.radius * other.radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pedoe_product_agrees_with_the_minkowski_metric() {
        let a = Circle::new(1.0, 2.0, 3.0);
        let b = Circle::new(-4.0, 0.5, 1.5);
        let metric = MINKOWSKI_METRIC::<f64>();
        let via_vectors = (a.pedoe_vector().transpose() * metric * b.pedoe_vector())[(0, 0)];
        assert!((via_vectors - a.pedoe_product(&b)).abs() < 1e-12);
        assert!((a.pedoe_product(&a) + 1.0).abs() < 1e-12);
        let g_inverse = metric.try_inverse().unwrap();
        assert!((g_inverse - G_INVERSE::<f64>()).abs().max() < 1e-12);
    }
}
