//! The float types the models are generic over.
//!
//! The firmware computes in `f32` (the M4F has a single-precision FPU); the
//! host checks against `f64`. Every model is written once over [`Real`],
//! which is nalgebra's `RealField` (backed by `libm` without `std`) plus
//! exact conversions from and to `f64` for constants and reports, plus the
//! elementary functions under names of their own.
//!
//! The models call [`Real::sine_cosine`], [`Real::square_root`] and the
//! rest, never `RealField`'s `sin`, `sqrt`...: for `f32` they are the
//! single-precision kernels of [`crate::math`] (the M4F's FPU, no software
//! `f64`, the same bits on the host and the target whatever `std` a host
//! build links); for `f64` they are the `libm` crate's, in every build. `core/clippy.toml`
//! disallows the `RealField` methods in the core so that no call slips back.

/// `f32` or `f64`.
pub trait Real: nalgebra::RealField + Copy {
    /// The nearest value to `x`.
    fn of(x: f64) -> Self;
    /// The value as `f64` (exact for both types).
    fn to_f64(self) -> f64;
    /// Smallest `e` with `1 + e != 1`.
    const EPSILON: Self;
    /// `(sin self, cos self)`.
    fn sine_cosine(self) -> (Self, Self);
    /// `sin self`.
    fn sine(self) -> Self;
    /// `cos self`.
    fn cosine(self) -> Self;
    /// `asin self` (NaN outside `[-1, 1]`).
    fn arc_sine(self) -> Self;
    /// `acos self` (NaN outside `[-1, 1]`).
    fn arc_cosine(self) -> Self;
    /// The angle of the point `(x, self)`, in `[-pi, pi]`.
    fn arc_tangent2(self, x: Self) -> Self;
    /// The correctly rounded square root.
    fn square_root(self) -> Self;
    /// `e^self`.
    fn exponential(self) -> Self;
    /// The natural logarithm.
    fn logarithm(self) -> Self;
    /// `self^exponent`.
    fn power(self, exponent: Self) -> Self;
    /// `self * self`.
    fn squared(self) -> Self {
        self * self
    }
}

impl Real for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    const EPSILON: f32 = f32::EPSILON;
    fn sine_cosine(self) -> (f32, f32) {
        crate::math::sin_cos(self)
    }
    fn sine(self) -> f32 {
        crate::math::sin(self)
    }
    fn cosine(self) -> f32 {
        crate::math::cos(self)
    }
    fn arc_sine(self) -> f32 {
        crate::math::asin(self)
    }
    fn arc_cosine(self) -> f32 {
        crate::math::acos(self)
    }
    fn arc_tangent2(self, x: f32) -> f32 {
        crate::math::atan2(self, x)
    }
    fn square_root(self) -> f32 {
        crate::math::sqrt(self)
    }
    fn exponential(self) -> f32 {
        crate::math::exp(self)
    }
    fn logarithm(self) -> f32 {
        crate::math::ln(self)
    }
    fn power(self, exponent: f32) -> f32 {
        crate::math::powf(self, exponent)
    }
}

// f64: the `libm` crate's functions, whatever the build. nalgebra's own
// (`ComplexField::sin`...) switch to the C library's through simba and
// num-traits when any crate of a build enables their `std` feature, which
// differ in the last bit: the host's reference figures then depended on
// which packages a build selected (`cargo build -p handctl-host-sim` against
// the whole workspace). The square root is correctly rounded either way.
impl Real for f64 {
    fn of(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
    const EPSILON: f64 = f64::EPSILON;
    fn sine_cosine(self) -> (f64, f64) {
        (libm::sin(self), libm::cos(self))
    }
    fn sine(self) -> f64 {
        libm::sin(self)
    }
    fn cosine(self) -> f64 {
        libm::cos(self)
    }
    fn arc_sine(self) -> f64 {
        libm::asin(self)
    }
    fn arc_cosine(self) -> f64 {
        libm::acos(self)
    }
    fn arc_tangent2(self, x: f64) -> f64 {
        libm::atan2(self, x)
    }
    fn square_root(self) -> f64 {
        libm::sqrt(self)
    }
    fn exponential(self) -> f64 {
        libm::exp(self)
    }
    fn logarithm(self) -> f64 {
        libm::log(self)
    }
    fn power(self, exponent: f64) -> f64 {
        libm::pow(self, exponent)
    }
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
        (dx * dx + dy * dy).square_root()
    }
}

/// `v / |v|`, or `None` when `|v| <= min_norm` (nalgebra's `try_normalize`
/// with [`Real::square_root`]).
pub fn try_unit<T: Real>(v: &nalgebra::Vector3<T>, min_norm: T) -> Option<nalgebra::Vector3<T>> {
    let n = v.norm_squared().square_root();
    if n <= min_norm { None } else { Some(v / n) }
}
