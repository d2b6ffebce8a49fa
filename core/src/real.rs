//! The float types the models are generic over.
//!
//! The firmware computes in `f32` (the M4F has a single-precision FPU); the
//! host checks against `f64`. Every model is written once over [`Real`],
//! which is nalgebra's `RealField` (backed by `libm` without `std`) plus
//! exact conversions from and to `f64` for constants and reports.

/// `f32` or `f64`.
pub trait Real: nalgebra::RealField + Copy {
    /// The nearest value to `x`.
    fn of(x: f64) -> Self;
    /// The value as `f64` (exact for both types).
    fn to_f64(self) -> f64;
    /// Smallest `e` with `1 + e != 1`.
    const EPSILON: Self;
}

impl Real for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    const EPSILON: f32 = f32::EPSILON;
}

impl Real for f64 {
    fn of(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
    const EPSILON: f64 = f64::EPSILON;
}

/// A point in the plane, in the unit of the model (millimetres in the shipped
/// hands).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Point<T> {
    /// Abscissa.
    pub x: T,
    /// Ordinate.
    pub y: T,
}

impl<T: Real> Point<T> {
    /// The point `(x, y)`.
    pub const fn new(x: T, y: T) -> Self {
        Point { x, y }
    }

    /// Euclidean distance to `other`.
    pub fn distance(self, other: Point<T>) -> T {
        let dx = self.x - other.x;
        let dy = self.y - other.y;
        (dx * dx + dy * dy).sqrt()
    }
}
