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
    /// `numerator / denominator` (a time into a duration, in microseconds),
    /// computed in `Self`: no software `f64` on the M4F. Relative error at
    /// most `3 EPSILON / 2` (each operand rounded, then the quotient; half of
    /// that where both are below `2^24` for `f32`, `2^53` for `f64`).
    fn ratio(numerator: u64, denominator: u64) -> Self;
    /// `self` rounded toward zero into an `i32`, saturating at its bounds,
    /// NaN to 0 (Rust's `as`, without a round trip through `f64`).
    fn to_i32_saturating(self) -> i32;
    /// The same into a `u32` (negative values to 0).
    fn to_u32_saturating(self) -> u32;
}

/// [`Real::ratio`], [`Real::to_i32_saturating`] and
/// [`Real::to_u32_saturating`]: Rust's `as`, in the type itself.
macro_rules! integer_conversions {
    ($float:ty) => {
        fn ratio(numerator: u64, denominator: u64) -> $float {
            numerator as $float / denominator as $float
        }
        fn to_i32_saturating(self) -> i32 {
            self as i32
        }
        fn to_u32_saturating(self) -> u32 {
            self as u32
        }
    };
}

impl Real for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    integer_conversions!(f32);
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
    integer_conversions!(f64);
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

#[cfg(test)]
mod tests {
    use super::Real;

    /// The conversions that replaced a round trip through `f64` (the old
    /// expressions are the references).
    fn old_saturating_i32(x: f32) -> i32 {
        f64::from(x).clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    }

    #[test]
    fn the_saturating_conversions_keep_the_bounds_and_nan() {
        for x in [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            3e9,
            -3e9,
            -0.7,
            0.7,
            -1.5,
            2.5e9,
        ] {
            assert_eq!(x.to_i32_saturating(), old_saturating_i32(x), "{x}");
            assert_eq!(
                f64::from(x).to_i32_saturating(),
                old_saturating_i32(x),
                "{x}"
            );
        }
        assert_eq!((-2.0f32).to_u32_saturating(), 0);
        assert_eq!(f32::NAN.to_u32_saturating(), 0);
        assert_eq!(5e9f32.to_u32_saturating(), u32::MAX);
        assert_eq!(7.9f32.to_u32_saturating(), 7);
    }

    proptest::proptest! {
        #[test]
        fn a_saturating_conversion_is_the_clamped_one(x in proptest::num::f32::ANY) {
            proptest::prop_assert_eq!(x.to_i32_saturating(), old_saturating_i32(x));
        }

        #[test]
        fn a_ratio_is_within_its_stated_error(
            numerator in 0u64..=u64::MAX / 2,
            denominator in 1u64..=u64::MAX / 2,
            small in proptest::bool::ANY,
        ) {
            let (n, d) = if small { (numerator >> 40, (denominator >> 40).max(1)) } else { (numerator, denominator) };
            let exact = n as f64 / d as f64;
            let bound = if small { 0.5 } else { 1.5 } * f64::from(f32::EPSILON);
            let got = f64::from(f32::ratio(n, d));
            proptest::prop_assert!((got - exact).abs() <= bound * exact.abs(), "{n} / {d}: {got} against {exact}");
            proptest::prop_assert_eq!(f64::ratio(n, d), exact);
        }
    }
}
