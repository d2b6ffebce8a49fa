//! One-dimensional searches: a bracketed root (Illinois) and a minimum on
//! an interval (Brent).
//!
//! Both take the function by reference, keep their state on the stack and
//! stop after a fixed number of steps at the latest, so their cost is
//! bounded by the caller's choice of `max_steps`.

use crate::real::Real;

/// The root of `g` between `a` (where `g >= 0`) and `b` (where `g < 0`),
/// by the Illinois variant of regula falsi: returns the feasible end
/// (`g >= 0`) of the final bracket, once it is at most `tolerance` wide,
/// `|g|` there is at most `g_tolerance`, or after `max_steps` steps. Superlinear on smooth `g` (about six
/// steps from a bracket of 0.1 to 1e-7), never worse than bisection by
/// more than a factor of two.
pub fn illinois_root<T: Real>(
    g: &dyn Fn(T) -> T,
    a: (T, T),
    b: (T, T),
    tolerance: T,
    g_tolerance: T,
    max_steps: u32,
) -> T {
    let ((mut xa, mut ga), (mut xb, mut gb)) = (a, b);
    let mut last_side = 0i8;
    let half = T::of(0.5);
    for _ in 0..max_steps {
        if (xb - xa).abs() <= tolerance || ga <= g_tolerance {
            break;
        }
        let denominator = ga - gb;
        let mut x = if denominator > T::zero() {
            xa + (xb - xa) * ga / denominator
        } else {
            (xa + xb) * half
        };
        // Keep strictly inside the bracket.
        let (lo, hi) = if xa < xb { (xa, xb) } else { (xb, xa) };
        if !(x > lo && x < hi) {
            x = (xa + xb) * half;
        }
        let gx = g(x);
        if !gx.is_finite() {
            break;
        }
        if gx >= T::zero() {
            xa = x;
            ga = gx;
            if last_side == 1 {
                gb *= half;
            }
            last_side = 1;
        } else {
            xb = x;
            gb = gx;
            if last_side == -1 {
                ga *= half;
            }
            last_side = -1;
        }
    }
    xa
}

/// The root of an increasing `f` between `lo` (`f < 0`) and `hi`
/// (`f > 0`) by Newton's method kept inside the bracket (a step that
/// leaves it, or does not shrink it, bisects instead): `fdf(x)` returns
/// `(f(x), f'(x))`. Stops when a step is below `tolerance` or after
/// `max_steps`; quadratic on smooth `f` (three or four steps from a secant
/// start).
pub fn newton_bracketed<T: Real>(
    fdf: &dyn Fn(T) -> (T, T),
    lo: (T, T),
    hi: (T, T),
    tolerance: T,
    max_steps: u32,
) -> T {
    let ((mut a, fa), (mut b, fb)) = (lo, hi);
    let half = T::of(0.5);
    let denominator = fb - fa;
    let mut x = if denominator > T::zero() {
        a - fa * (b - a) / denominator
    } else {
        (a + b) * half
    };
    if !(x > a && x < b) {
        x = (a + b) * half;
    }
    for _ in 0..max_steps {
        let (f, df) = fdf(x);
        if f == T::zero() || !f.is_finite() {
            break;
        }
        if f < T::zero() {
            a = x;
        } else {
            b = x;
        }
        let newton = if df > T::zero() { x - f / df } else { x };
        let next = if newton > a && newton < b {
            newton
        } else {
            (a + b) * half
        };
        let step = (next - x).abs();
        x = next;
        if step <= tolerance || (b - a) <= tolerance {
            break;
        }
    }
    x
}

/// The minimum of `f` on `[a, b]` by Brent's method (golden section with
/// parabolic steps, as netlib's `fmin`), to `tolerance` in `x` or after
/// `max_steps` evaluations: `(x, f(x))`. The best point evaluated is
/// returned, so the result is never worse than any point it saw.
pub fn brent_minimum<T: Real>(
    f: &dyn Fn(T) -> T,
    a: T,
    b: T,
    tolerance: T,
    max_steps: u32,
) -> (T, T) {
    let golden = T::of(0.381_966_011_250_105_2);
    let half = T::of(0.5);
    let (mut lo, mut hi) = if a < b { (a, b) } else { (b, a) };
    let mut x = lo + golden * (hi - lo);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (T::zero(), T::zero());
    for _ in 1..max_steps {
        let middle = (lo + hi) * half;
        let tol1 = tolerance;
        let tol2 = tol1 + tol1;
        if (x - middle).abs() <= tol2 - (hi - lo) * half {
            break;
        }
        let mut golden_step = true;
        if e.abs() > tol1 {
            // A parabola through x, w, v.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = (q - r) * T::of(2.0);
            if q > T::zero() {
                p = -p;
            } else {
                q = -q;
            }
            let e_old = e;
            if p.abs() < (half * q * e_old).abs() && p > q * (lo - x) && p < q * (hi - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - lo < tol2 || hi - u < tol2 {
                    d = if x < middle { tol1 } else { -tol1 };
                }
                golden_step = false;
            }
        }
        if golden_step {
            e = if x < middle { hi - x } else { lo - x };
            d = golden * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else if d > T::zero() {
            x + tol1
        } else {
            x - tol1
        };
        let fu = f(u);
        if fu <= fx {
            if u < x {
                hi = x;
            } else {
                lo = x;
            }
            (v, fv, w, fw, x, fx) = (w, fw, x, fx, u, fu);
        } else {
            if u < x {
                lo = u;
            } else {
                hi = u;
            }
            if fu <= fw || w == x {
                (v, fv, w, fw) = (w, fw, u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, fx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::cell::Cell;

    #[test]
    fn illinois_finds_the_boundary_in_few_steps() {
        let calls = Cell::new(0);
        let g = |x: f64| {
            calls.set(calls.get() + 1);
            0.3 - x * x * x - 0.1 * x
        };
        let root = illinois_root(&g, (0.0, g(0.0)), (1.0, g(1.0)), 1e-12, 0.0, 60);
        assert!(g(root) >= 0.0);
        assert!((root - 0.619_738_168_292).abs() < 1e-9, "{root}");
        assert!(calls.get() < 20, "{}", calls.get());
    }

    #[test]
    fn newton_converges_inside_its_bracket() {
        let calls = Cell::new(0);
        let fdf = |x: f64| {
            calls.set(calls.get() + 1);
            (x * x * x + x - 1.0, 3.0 * x * x + 1.0)
        };
        let root = newton_bracketed(&fdf, (0.0, -1.0), (1.0, 1.0), 1e-14, 50);
        assert!((root - 0.682_327_803_828_019_3).abs() < 1e-12, "{root}");
        assert!(calls.get() <= 8, "{}", calls.get());
    }

    #[test]
    fn brent_finds_interior_and_boundary_minima() {
        let calls = Cell::new(0);
        let f = |x: f64| {
            calls.set(calls.get() + 1);
            (x - 0.7).powi(2) + 0.1 * (3.0 * x).sin()
        };
        let (x, fx) = brent_minimum(&f, 0.0, 2.0, 1e-8, 100);
        let h = 1e-5;
        assert!(f(x - h) >= fx && f(x + h) >= fx, "{x}");
        assert!(calls.get() < 30, "{}", calls.get());
        // Decreasing all the way: the result ends at the upper end.
        let (x, _) = brent_minimum(&|x: f64| -x, 0.0, 1.0, 1e-9, 100);
        assert!((1.0 - x).abs() < 1e-8, "{x}");
    }
}
