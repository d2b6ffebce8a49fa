//! Single-precision elementary functions for the Cortex-M4F.
//!
//! The `libm` crate's `sinf`, `cosf` and `sincosf` reduce and evaluate in
//! `f64`, which the M4F computes in software (about 1 000 instructions for
//! one sine and cosine); its `sqrtf` is a software routine too. These
//! kernels compute in `f32` only: a Cody-Waite range reduction and short
//! minimax polynomials (the coefficients of Cephes' `sinf`, `cosf`,
//! `atanf` and `asinf`), and the FPU's `vsqrt.f32` ([`handctl_fpu::sqrt`]).
//! They run the same code, hence give the same bits, on the host and on the
//! target, whatever `std` a host build links.
//!
//! ## Error bounds
//!
//! Each function states its largest absolute error against the exact value
//! over its domain; `math::tests` checks every bound against `f64` on a
//! dense sweep of the whole domain (`cargo test -p handctl-core math`), and
//! docs/performance.md lists the measured maxima. Outside a domain a
//! function returns NaN, never a panic. [`exp`], [`ln`] and [`powf`] are
//! `libm`'s single-precision routines (below one ulp), used off the hot
//! paths.

/// Largest |x| for which [`sin_cos`], [`sin`] and [`cos`] keep their bound;
/// beyond it they return NaN.
pub const TRIG_DOMAIN: f32 = 8192.0;

/// Largest absolute error of [`sin_cos`], [`sin`] and [`cos`] for
/// `|x| <= TRIG_DOMAIN`.
pub const SIN_COS_MAX_ERROR: f32 = 1.2e-7;

/// Largest absolute error of [`atan2`] (radians), any finite arguments.
pub const ATAN2_MAX_ERROR: f32 = 3e-7;

/// Largest absolute error of [`asin`] and [`acos`] (radians) on `[-1, 1]`.
pub const ASIN_ACOS_MAX_ERROR: f32 = 3e-7;

const FRAC_2_PI: f32 = core::f32::consts::FRAC_2_PI;
const FRAC_PI_2: f32 = core::f32::consts::FRAC_PI_2;
const FRAC_PI_4: f32 = core::f32::consts::FRAC_PI_4;
const PI: f32 = core::f32::consts::PI;
/// `pi - PI` and `pi/2 - FRAC_PI_2`: added last, they make the results near
/// pi and pi/2 as accurate as their final rounding.
const PI_LO: f32 = -8.742_278e-8;
const FRAC_PI_2_LO: f32 = -4.371_139e-8;

/// pi/2 in three parts: the first two have 8 and 11 significant bits, so
/// `k * PIO2_1` and `k * PIO2_2` are exact for `|k| < 2^13`.
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;

/// `sin(r)` for `|r| <= pi/4` (Cephes `sinf`).
#[inline]
fn sin_kernel(r: f32) -> f32 {
    let z = r * r;
    r + r * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4))
}

/// `cos(r)` for `|r| <= pi/4` (Cephes `cosf`).
#[inline]
fn cos_kernel(r: f32) -> f32 {
    let z = r * r;
    1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5))
}

/// `(x - k pi/2, k mod 4)` with `k` the nearest integer to `x / (pi/2)`, or
/// `None` outside [`TRIG_DOMAIN`] (and for NaN).
#[inline]
fn reduce(x: f32) -> Option<(f32, u32)> {
    if x.is_nan() || x.abs() > TRIG_DOMAIN {
        return None;
    }
    let q = x * FRAC_2_PI;
    // |q| < 5216: the conversion is exact and cannot saturate.
    let k = (q + if q < 0.0 { -0.5 } else { 0.5 }) as i32;
    let kf = k as f32;
    let r = ((x - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3;
    Some((r, k.rem_euclid(4).unsigned_abs()))
}

/// `(sin x, cos x)`, each within [`SIN_COS_MAX_ERROR`] for
/// `|x| <= TRIG_DOMAIN`, NaN beyond. About 40 instructions on the M4F.
// Out of line: the models call it in some sixty places, and inlined it
// costs about 250 bytes of flash at each (a call costs a few instructions).
#[inline(never)]
#[must_use]
pub fn sin_cos(x: f32) -> (f32, f32) {
    let Some((r, quadrant)) = reduce(x) else {
        return (f32::NAN, f32::NAN);
    };
    let (s, c) = (sin_kernel(r), cos_kernel(r));
    match quadrant {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `sin x` within [`SIN_COS_MAX_ERROR`] for `|x| <= TRIG_DOMAIN`.
#[inline]
#[must_use]
pub fn sin(x: f32) -> f32 {
    let Some((r, quadrant)) = reduce(x) else {
        return f32::NAN;
    };
    match quadrant {
        0 => sin_kernel(r),
        1 => cos_kernel(r),
        2 => -sin_kernel(r),
        _ => -cos_kernel(r),
    }
}

/// `cos x` within [`SIN_COS_MAX_ERROR`] for `|x| <= TRIG_DOMAIN`.
#[inline]
#[must_use]
pub fn cos(x: f32) -> f32 {
    let Some((r, quadrant)) = reduce(x) else {
        return f32::NAN;
    };
    match quadrant {
        0 => cos_kernel(r),
        1 => -sin_kernel(r),
        2 => -cos_kernel(r),
        _ => sin_kernel(r),
    }
}

/// `atan t` for `t >= 0` (Cephes `atanf`: two reductions, degree 9).
#[inline]
fn atan_positive(t: f32) -> f32 {
    let (base, u) = if t > 2.414_213_6 {
        (FRAC_PI_2, -1.0 / t)
    } else if t > 0.414_213_57 {
        (FRAC_PI_4, (t - 1.0) / (t + 1.0))
    } else {
        (0.0, t)
    };
    let z = u * u;
    let p = (((8.053_744_5e-2 * z - 1.387_768_5e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1) * z;
    base + (u + u * p)
}

/// `atan(y / x)` in the quadrant of `(x, y)`, in `[-pi, pi]`, within
/// [`ATAN2_MAX_ERROR`] for finite arguments; `atan2(±0, ±0)` is 0 or ±pi
/// as IEEE 754 says, and a NaN argument gives NaN. About 50 instructions.
#[inline]
#[must_use]
pub fn atan2(y: f32, x: f32) -> f32 {
    if x.is_nan() || y.is_nan() {
        return f32::NAN;
    }
    let (ay, ax) = (y.abs(), x.abs());
    // The angle of (|x|, |y|) in [0, pi/2].
    let first = if ay <= ax {
        if ax == 0.0 {
            0.0
        } else {
            atan_positive(ay / ax)
        }
    } else {
        FRAC_PI_2 + (FRAC_PI_2_LO - atan_positive(ax / ay))
    };
    let half = if x.is_sign_negative() {
        PI + (PI_LO - first)
    } else {
        first
    };
    if y.is_sign_negative() { -half } else { half }
}

/// `asin a` for `0 <= a <= 1` (Cephes `asinf`).
#[inline]
fn asin_positive(a: f32) -> f32 {
    let (z, s, reflected) = if a > 0.5 {
        let z = 0.5 * (1.0 - a);
        (z, handctl_fpu::sqrt(z), true)
    } else {
        (a * a, a, false)
    };
    let p = ((((4.216_32e-2 * z + 2.418_131e-2) * z + 4.547_002_6e-2) * z + 7.495_300_3e-2) * z
        + 1.666_675_2e-1)
        * z
        * s
        + s;
    if reflected {
        FRAC_PI_2 + (FRAC_PI_2_LO - 2.0 * p)
    } else {
        p
    }
}

/// `asin x` within [`ASIN_ACOS_MAX_ERROR`] on `[-1, 1]`, NaN outside.
#[inline]
#[must_use]
pub fn asin(x: f32) -> f32 {
    let a = x.abs();
    if a.is_nan() || a > 1.0 {
        return f32::NAN;
    }
    let p = asin_positive(a);
    if x < 0.0 { -p } else { p }
}

/// `acos x` within [`ASIN_ACOS_MAX_ERROR`] on `[-1, 1]`, NaN outside.
#[inline]
#[must_use]
pub fn acos(x: f32) -> f32 {
    if x.is_nan() || x.abs() > 1.0 {
        return f32::NAN;
    }
    if x > 0.5 {
        2.0 * asin_positive(handctl_fpu::sqrt(0.5 * (1.0 - x)))
    } else if x < -0.5 {
        PI + (PI_LO - 2.0 * asin_positive(handctl_fpu::sqrt(0.5 * (1.0 + x))))
    } else {
        FRAC_PI_2 + (FRAC_PI_2_LO - asin(x))
    }
}

/// The correctly rounded square root (the FPU's instruction on the target).
#[inline]
#[must_use]
pub fn sqrt(x: f32) -> f32 {
    handctl_fpu::sqrt(x)
}

/// `e^x`, `libm`'s `expf` (below one ulp).
#[inline]
#[must_use]
pub fn exp(x: f32) -> f32 {
    libm::expf(x)
}

/// The natural logarithm, `libm`'s `logf` (below one ulp).
#[inline]
#[must_use]
pub fn ln(x: f32) -> f32 {
    libm::logf(x)
}

/// `x^y`, `libm`'s `powf` (below one ulp).
#[inline]
#[must_use]
pub fn powf(x: f32, y: f32) -> f32 {
    libm::powf(x, y)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::println;

    /// `n + 1` points evenly over `[a, b]`, then every f32 near 0 and the
    /// end points' neighbours.
    fn sweep(a: f32, b: f32, n: u32) -> impl Iterator<Item = f32> {
        let (a64, b64) = (f64::from(a), f64::from(b));
        (0..=n)
            .map(move |i| (a64 + (b64 - a64) * f64::from(i) / f64::from(n)) as f32)
            .chain((0..20_000u32).map(f32::from_bits))
            .chain((0..20_000u32).map(|b| -f32::from_bits(b)))
            .filter(move |x| (a..=b).contains(x))
    }

    fn worst(points: impl Iterator<Item = f32>, f: impl Fn(f32) -> (f32, f64)) -> (f64, f32) {
        points.fold((0.0, 0.0), |(e, at), x| {
            let (got, exact) = f(x);
            let error = (f64::from(got) - exact).abs();
            if error > e { (error, x) } else { (e, at) }
        })
    }

    const SWEEP: u32 = 2_000_000;

    #[test]
    fn sin_cos_within_bound_over_the_domain() {
        let points = || sweep(-TRIG_DOMAIN, TRIG_DOMAIN, SWEEP);
        let (s, at_s) = worst(points(), |x| (sin_cos(x).0, f64::from(x).sin()));
        let (c, at_c) = worst(points(), |x| (sin_cos(x).1, f64::from(x).cos()));
        println!("sin_cos: sin {s:e} at {at_s}, cos {c:e} at {at_c}");
        assert!(s <= f64::from(SIN_COS_MAX_ERROR), "sin {s:e} at {at_s}");
        assert!(c <= f64::from(SIN_COS_MAX_ERROR), "cos {c:e} at {at_c}");
        // The angles the models use, densely.
        let near = || sweep(-8.0, 8.0, SWEEP);
        let (s, at_s) = worst(near(), |x| (sin(x), f64::from(x).sin()));
        let (c, at_c) = worst(near(), |x| (cos(x), f64::from(x).cos()));
        println!("|x| <= 8: sin {s:e} at {at_s}, cos {c:e} at {at_c}");
        assert!(s <= f64::from(SIN_COS_MAX_ERROR) && c <= f64::from(SIN_COS_MAX_ERROR));
        for x in near().step_by(97) {
            assert_eq!(sin_cos(x), (sin(x), cos(x)));
        }
    }

    #[test]
    fn trig_outside_the_domain_is_nan() {
        for x in [
            TRIG_DOMAIN * 1.01,
            -1e30,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan() && sin(x).is_nan() && cos(x).is_nan());
        }
    }

    #[test]
    fn atan2_within_bound_in_every_quadrant() {
        let mut e_max = 0.0f64;
        for i in 0..=SWEEP {
            // Angles around the circle at radii from 1e-3 to 1e3.
            let t = -3.2 + 6.4 * f64::from(i) / f64::from(SWEEP);
            let r = 10f64.powf(-3.0 + 6.0 * f64::from(i % 1000) / 1000.0);
            let (y, x) = ((r * t.sin()) as f32, (r * t.cos()) as f32);
            let exact = f64::from(y).atan2(f64::from(x));
            let e = (f64::from(atan2(y, x)) - exact).abs();
            assert!(e <= f64::from(ATAN2_MAX_ERROR), "atan2({y}, {x}): {e:e}");
            e_max = e_max.max(e);
        }
        println!("atan2: {e_max:e}");
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert_eq!(atan2(0.0, -0.0), PI);
        assert_eq!(atan2(-0.0, -1.0), -PI);
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2(f32::INFINITY, 1.0), FRAC_PI_2);
        assert!(atan2(f32::NAN, 1.0).is_nan() && atan2(1.0, f32::NAN).is_nan());
    }

    #[test]
    fn asin_acos_within_bound_on_the_whole_interval() {
        let points = || sweep(-1.0, 1.0, SWEEP);
        let (s, at_s) = worst(points(), |x| (asin(x), f64::from(x).asin()));
        let (c, at_c) = worst(points(), |x| (acos(x), f64::from(x).acos()));
        println!("asin {s:e} at {at_s}, acos {c:e} at {at_c}");
        assert!(s <= f64::from(ASIN_ACOS_MAX_ERROR), "asin {s:e} at {at_s}");
        assert!(c <= f64::from(ASIN_ACOS_MAX_ERROR), "acos {c:e} at {at_c}");
        for x in [1.000_001f32, -1.5, f32::NAN, f32::INFINITY] {
            assert!(asin(x).is_nan() && acos(x).is_nan());
        }
        assert_eq!((asin(1.0), acos(1.0), acos(-1.0)), (FRAC_PI_2, 0.0, PI));
    }
}
