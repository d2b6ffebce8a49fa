//! Polynomial surrogates of the fingertip, as eq. 11 of seed 000 fits them.
//!
//! [`Polynomial::fit`] is a least-squares fit of `samples` equally spaced
//! points over `[lo, hi]`. It solves the normal equations in the scaled
//! variable `u = (R - m) / h` (`m`, `h` the interval's midpoint and
//! half-width), which keeps them well conditioned up to degree 9, then
//! expands the result into powers of `R`, the form eq. 11 prints. The
//! default sampling used to reproduce eq. 11 is one point per millimetre
//! (216 points over [25, 240] mm).
//!
//! Evaluating a surrogate is Horner's rule: `degree` multiply-adds, no
//! transcendental function, against five arccos and three sin/cos pairs for
//! the exact model.

use super::wrap::{ModelError, WrapFinger};
use crate::real::Point;
use crate::real::Real;

/// Largest supported degree plus one.
pub const MAX_COEFFICIENTS: usize = 10;

/// Why a fit failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FitError {
    /// Degree above 9, fewer samples than coefficients, or a bad interval.
    BadRequest,
    /// The normal equations are singular (e.g. all samples equal in `R`).
    Singular,
    /// The function could not be evaluated at a sample.
    Model(ModelError),
}

/// `c0 + c1 R + ... + cd R^d`, at most degree 9, stored inline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polynomial<T> {
    coefficients: [T; MAX_COEFFICIENTS],
    len: usize,
}

impl<T: Real> Polynomial<T> {
    /// A polynomial from ascending coefficients; `None` beyond degree 9.
    pub fn new(ascending: &[T]) -> Option<Self> {
        let mut coefficients = [T::zero(); MAX_COEFFICIENTS];
        coefficients
            .get_mut(..ascending.len())?
            .copy_from_slice(ascending);
        Some(Polynomial {
            coefficients,
            len: ascending.len(),
        })
    }

    /// Ascending coefficients.
    pub fn coefficients(&self) -> &[T] {
        self.coefficients.get(..self.len).unwrap_or(&[])
    }

    /// The degree (0 for a constant or empty polynomial).
    pub fn degree(&self) -> usize {
        self.len.saturating_sub(1)
    }

    /// The value at `x` (Horner's rule).
    pub fn eval(&self, x: T) -> T {
        self.coefficients()
            .iter()
            .rev()
            .fold(T::zero(), |acc, &c| acc * x + c)
    }

    /// The same polynomial in another float type.
    pub fn cast<U: Real>(&self) -> Polynomial<U> {
        let mut coefficients = [U::zero(); MAX_COEFFICIENTS];
        for (out, c) in coefficients.iter_mut().zip(self.coefficients()) {
            *out = U::of(c.to_f64());
        }
        Polynomial {
            coefficients,
            len: self.len,
        }
    }
}

impl Polynomial<f64> {
    /// Least-squares fit of `function` sampled at `samples` equally spaced
    /// points of `[lo, hi]` (both ends included), degree `degree`.
    pub fn fit(
        function: impl Fn(f64) -> Result<f64, ModelError>,
        lo: f64,
        hi: f64,
        samples: usize,
        degree: usize,
    ) -> Result<Self, FitError> {
        let n = degree + 1;
        if n > MAX_COEFFICIENTS
            || samples < n
            || samples < 2
            || lo >= hi
            || !lo.is_finite()
            || !hi.is_finite()
        {
            return Err(FitError::BadRequest);
        }
        let mid = (lo + hi) / 2.0;
        let half = (hi - lo) / 2.0;
        // Normal equations (V^T V) c = V^T y in u = (R - mid) / half.
        let mut normal = [[0.0f64; MAX_COEFFICIENTS]; MAX_COEFFICIENTS];
        let mut rhs = [0.0f64; MAX_COEFFICIENTS];
        for i in 0..samples {
            let r = lo + (hi - lo) * i as f64 / (samples - 1) as f64;
            let y = function(r).map_err(FitError::Model)?;
            let u = (r - mid) / half;
            let mut powers = [0.0f64; MAX_COEFFICIENTS];
            let mut p = 1.0;
            for slot in powers.iter_mut().take(n) {
                *slot = p;
                p *= u;
            }
            for (row, &pi) in normal.iter_mut().zip(&powers).take(n) {
                for (cell, &pj) in row.iter_mut().zip(&powers).take(n) {
                    *cell += pi * pj;
                }
            }
            for (b, &pi) in rhs.iter_mut().zip(&powers).take(n) {
                *b += pi * y;
            }
        }
        let scaled = solve(normal, rhs, n).ok_or(FitError::Singular)?;
        // Expand sum c_k u^k with u = alpha R + beta into powers of R.
        let alpha = 1.0 / half;
        let beta = -mid / half;
        let mut raw = [0.0f64; MAX_COEFFICIENTS];
        for (k, &ck) in scaled.iter().enumerate().take(n) {
            let mut binomial = 1.0;
            for (j, slot) in raw.iter_mut().enumerate().take(k + 1) {
                // C(k, j) alpha^j beta^(k - j)
                *slot += ck * binomial * power(alpha, j) * power(beta, k - j);
                binomial = binomial * (k - j) as f64 / (j + 1) as f64;
            }
        }
        Polynomial::new(raw.get(..n).unwrap_or(&[])).ok_or(FitError::BadRequest)
    }
}

/// `x^n` by repeated multiplication (`powi` needs `std`).
fn power(x: f64, n: usize) -> f64 {
    (0..n).fold(1.0, |acc, _| acc * x)
}

/// Gaussian elimination with partial pivoting on the leading `n x n` block.
fn solve(
    mut a: [[f64; MAX_COEFFICIENTS]; MAX_COEFFICIENTS],
    mut b: [f64; MAX_COEFFICIENTS],
    n: usize,
) -> Option<[f64; MAX_COEFFICIENTS]> {
    for column in 0..n {
        let pivot = (column..n).max_by(|&i, &j| {
            let ai = a
                .get(i)
                .and_then(|r| r.get(column))
                .map_or(0.0, |v| v.abs());
            let aj = a
                .get(j)
                .and_then(|r| r.get(column))
                .map_or(0.0, |v| v.abs());
            ai.total_cmp(&aj)
        })?;
        a.swap(column, pivot);
        b.swap(column, pivot);
        let head = *a.get(column)?;
        let diagonal = *head.get(column)?;
        if diagonal.abs() < 1e-300 {
            return None;
        }
        let head_b = *b.get(column)?;
        for row in column + 1..n {
            let line = a.get_mut(row)?;
            let factor = *line.get(column)? / diagonal;
            for (cell, &h) in line.iter_mut().zip(&head).take(n).skip(column) {
                *cell -= factor * h;
            }
            *b.get_mut(row)? -= factor * head_b;
        }
    }
    let mut x = [0.0f64; MAX_COEFFICIENTS];
    for row in (0..n).rev() {
        let line = a.get(row)?;
        let tail: f64 = line
            .iter()
            .zip(&x)
            .take(n)
            .skip(row + 1)
            .map(|(a, x)| a * x)
            .sum();
        *x.get_mut(row)? = (*b.get(row)? - tail) / *line.get(row)?;
    }
    Some(x)
}

/// Fitted polynomials of the fingertip coordinates and their accuracy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipSurrogate {
    /// Fingertip x(R).
    pub x: Polynomial<f64>,
    /// Fingertip y(R).
    pub y: Polynomial<f64>,
    /// Fitted interval.
    pub lo: f64,
    /// Fitted interval.
    pub hi: f64,
    /// Largest |x_fit - x_exact| over the interval (checked on a grid ten
    /// times finer than the samples).
    pub max_error_x: f64,
    /// Largest |y_fit - y_exact| over the interval.
    pub max_error_y: f64,
}

impl TipSurrogate {
    /// Fits the fingertip of `finger` over `[lo, hi]`, x with degree
    /// `degree_x` and y with `degree_y`, from `samples` points.
    pub fn fit(
        finger: &WrapFinger<f64>,
        lo: f64,
        hi: f64,
        samples: usize,
        degree_x: usize,
        degree_y: usize,
    ) -> Result<Self, FitError> {
        let x = Polynomial::fit(|r| finger.tip(r).map(|p| p.x), lo, hi, samples, degree_x)?;
        let y = Polynomial::fit(|r| finger.tip(r).map(|p| p.y), lo, hi, samples, degree_y)?;
        let check = samples * 10;
        let (mut max_error_x, mut max_error_y) = (0.0f64, 0.0f64);
        for i in 0..=check {
            let r = lo + (hi - lo) * i as f64 / check as f64;
            let tip = finger.tip(r).map_err(FitError::Model)?;
            max_error_x = max_error_x.max((x.eval(r) - tip.x).abs());
            max_error_y = max_error_y.max((y.eval(r) - tip.y).abs());
        }
        Ok(TipSurrogate {
            x,
            y,
            lo,
            hi,
            max_error_x,
            max_error_y,
        })
    }
}

/// Terms of each Chebyshev series of a [`FingerSurrogate`].
pub const FINGER_SURROGATE_TERMS: usize = 6;

/// The joint angles and the fingertip of one finger over `[lo, hi]` as
/// Chebyshev series in the curvature `1/R`: what a controller evaluates in
/// place of eq. 8-10 (five arccos and three sin/cos) when a 1 kHz loop
/// needs the joints of every finger.
///
/// In `1/R` the model is far smoother than in `R` (eq. 8's arguments are
/// linear-fractional in `R`): for the case-study index finger over
/// `[R_min + 10, 240]` mm, six terms are within 0.002 degrees and 0.014 mm,
/// where six terms in `R` are off by a degree (and sixteen by 0.006).
///
/// [`FingerSurrogate::fit`] interpolates the exact model at the
/// [`FINGER_SURROGATE_TERMS`] Chebyshev nodes of the interval (no linear
/// system: the coefficients are discrete cosine sums, as well conditioned in
/// `f32` as in `f64`) and measures its own error against the exact model on
/// a grid twenty times finer; [`FingerSurrogate::max_error`] states it.
/// [`FingerSurrogate::eval`] is one shared Clenshaw recurrence over the five
/// series: about `5 x 4 x` [`FINGER_SURROGATE_TERMS`] multiply-adds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerSurrogate<T> {
    lo: T,
    hi: T,
    /// Term `k` of the five series (MCP, PIP, DIP angle in rad, tip x, tip
    /// y in mm) in the variable `u` in `[-1, 1]` that maps `1/hi .. 1/lo`;
    /// `c_0` already halved. Term-major, so that the recurrence runs over
    /// contiguous memory.
    series: [[T; 5]; FINGER_SURROGATE_TERMS],
    max_error: [T; 5],
}

impl<T: Real> FingerSurrogate<T> {
    /// Interpolates `finger` over `[lo, hi]`, which must lie inside its
    /// valid interval.
    pub fn fit(finger: &WrapFinger<T>, lo: T, hi: T) -> Result<Self, FitError> {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(FitError::BadRequest);
        }
        let n = FINGER_SURROGATE_TERMS;
        let nf = T::of(n as f64);
        let (vlo, vhi) = (T::one() / hi, T::one() / lo);
        let (mid, half) = ((vlo + vhi) * T::of(0.5), (vhi - vlo) * T::of(0.5));
        let values = |r: T| -> Result<[T; 5], FitError> {
            let posture = finger.posture(r).map_err(FitError::Model)?;
            let [a, b, c] = posture.angles;
            let [.., tip] = posture.points;
            Ok([a, b, c, tip.x, tip.y])
        };
        let mut series = [[T::zero(); 5]; FINGER_SURROGATE_TERMS];
        for j in 0..n {
            let phase = T::pi() * (T::of(j as f64) + T::of(0.5)) / nf;
            let at = values(T::one() / (mid + half * phase.cosine()))?;
            for (k, term) in series.iter_mut().enumerate() {
                let weight = T::of(2.0) / nf * (T::of(k as f64) * phase).cosine();
                for (c, value) in term.iter_mut().zip(at) {
                    *c += weight * value;
                }
            }
        }
        if let Some(c0) = series.first_mut() {
            for c in c0 {
                *c *= T::of(0.5);
            }
        }
        let mut surrogate = FingerSurrogate {
            lo,
            hi,
            series,
            max_error: [T::zero(); 5],
        };
        let check = 20 * n;
        let mut max_error = [T::zero(); 5];
        for i in 0..=check {
            let r = lo + (hi - lo) * T::of(i as f64) / T::of(check as f64);
            let exact = values(r)?;
            let (angles, tip) = surrogate.eval(r).map_err(FitError::Model)?;
            let [a, b, c] = angles;
            for ((e, x), y) in max_error.iter_mut().zip(exact).zip([a, b, c, tip.x, tip.y]) {
                *e = e.max((x - y).abs());
            }
        }
        surrogate.max_error = max_error;
        Ok(surrogate)
    }

    /// The fitted interval.
    pub fn interval(&self) -> (T, T) {
        (self.lo, self.hi)
    }

    /// Largest error found by the fit: MCP, PIP, DIP angles (rad), tip x
    /// and y (mm).
    pub fn max_error(&self) -> [T; 5] {
        self.max_error
    }

    /// Joint angles (rad) and fingertip at `radius`; outside the fitted
    /// interval (or NaN), [`ModelError::ROutOfRange`].
    pub fn eval(&self, radius: T) -> Result<([T; 3], Point<T>), ModelError> {
        if !(radius >= self.lo && radius <= self.hi) {
            return Err(ModelError::ROutOfRange {
                r: radius.to_f64(),
                min: self.lo.to_f64(),
                max: self.hi.to_f64(),
            });
        }
        let (vlo, vhi) = (T::one() / self.hi, T::one() / self.lo);
        let v = T::one() / radius;
        let u = (v + v - vlo - vhi) / (vhi - vlo);
        let two_u = u + u;
        let mut b1 = [T::zero(); 5];
        let mut b2 = [T::zero(); 5];
        for term in self.series.iter().skip(1).rev() {
            for ((c, x1), x2) in term.iter().zip(&mut b1).zip(&mut b2) {
                let next = *c + two_u * *x1 - *x2;
                *x2 = *x1;
                *x1 = next;
            }
        }
        let c0 = self.series.first().copied().unwrap_or([T::zero(); 5]);
        let [a, b, c, x, y]: [T; 5] = core::array::from_fn(|i| {
            let at = |v: &[T; 5]| v.get(i).copied().unwrap_or_else(T::zero);
            at(&c0) + u * at(&b1) - at(&b2)
        });
        Ok(([a, b, c], Point::new(x, y)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint_model::{Bend, Phalanges};

    /// The case-study index finger of seed 000, section 4 (mm).
    fn case_study_index<T: Real>() -> WrapFinger<T> {
        let p = Phalanges {
            thickness: [15.1, 13.1, 9.4, 4.9].map(T::of),
            length: [45.4, 22.9, 17.6].map(T::of),
        };
        WrapFinger::new(p, Bend::Flexion).unwrap()
    }

    #[test]
    fn a_polynomial_is_recovered_exactly() {
        let truth = Polynomial::new(&[3.0, -2.0, 0.5, 1e-3]).unwrap();
        let fitted = Polynomial::fit(|r| Ok(truth.eval(r)), 25.0, 240.0, 50, 3).unwrap();
        for (a, b) in fitted.coefficients().iter().zip(truth.coefficients()) {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} vs {b}");
        }
        assert_eq!(
            Polynomial::fit(Ok, 1.0, 1.0, 10, 2),
            Err(FitError::BadRequest)
        );
        assert_eq!(
            Polynomial::fit(Ok, 0.0, 1.0, 2, 3),
            Err(FitError::BadRequest)
        );
    }

    /// Eq. 11c (corrected sign) and 11d: each coefficient within one unit of
    /// its last printed digit.
    #[test]
    fn case_study_index_reproduces_eq_11c_and_11d() {
        let finger = case_study_index::<f64>();
        let fit = TipSurrogate::fit(&finger, 25.0, 240.0, 216, 5, 3).unwrap();
        // (printed value, unit of its last digit), ascending powers.
        let x = [
            (-46.0, 1.0),
            (3.8, 0.1),
            (-0.049, 0.001),
            (0.00032, 0.00001),
            (-1.1e-6, 0.1e-6),
            (1.4e-9, 0.1e-9),
        ];
        let y = [
            (79.0, 1.0),
            (-0.6, 0.1),
            (0.0024, 0.0001),
            (-3.5e-6, 0.1e-6),
        ];
        for (fitted, (printed, unit)) in fit
            .x
            .coefficients()
            .iter()
            .zip(x)
            .chain(fit.y.coefficients().iter().zip(y))
        {
            assert!(
                (fitted - printed).abs() <= unit,
                "{fitted:e} vs printed {printed:e}"
            );
        }
        // A degree-3 y over a 10:1 interval is what eq. 11d accepts: 3.3 mm.
        assert!(fit.max_error_x < 2.0 && fit.max_error_y < 3.5, "{fit:?}");
    }

    #[test]
    fn the_finger_surrogate_states_and_keeps_its_error() {
        let index = case_study_index::<f64>();
        let min = index.interval().min;
        let (lo, hi) = (min + 10.0, 240.0);
        let s = FingerSurrogate::fit(&index, lo, hi).unwrap();
        let bound = s.max_error();
        // On points the fit never checked: within the stated bound (plus
        // the f64 rounding of the recurrence).
        for i in 0..=997 {
            let r = lo + (hi - lo) * f64::from(i) / 997.0;
            let (angles, tip) = s.eval(r).unwrap();
            let exact = index.posture(r).unwrap();
            let [.., exact_tip] = exact.points;
            for k in 0..3 {
                assert!((angles[k] - exact.angles[k]).abs() <= bound[k] * 1.05 + 1e-12);
            }
            assert!((tip.x - exact_tip.x).abs() <= bound[3] * 1.05 + 1e-12);
            assert!((tip.y - exact_tip.y).abs() <= bound[4] * 1.05 + 1e-12);
        }
        assert!(
            bound[..3].iter().all(|e| *e < 0.01f64.to_radians()),
            "{bound:?}"
        );
        assert!(bound[3..].iter().all(|e| *e < 0.05), "{bound:?}");
        assert!(s.eval(lo - 1.0).is_err() && s.eval(f64::NAN).is_err());
        // The f32 fit, as the controller makes it, keeps its bound as well.
        let index32 = case_study_index::<f32>();
        let s32 = FingerSurrogate::fit(&index32, lo as f32, hi as f32).unwrap();
        for (e32, e64) in s32.max_error().iter().zip(bound) {
            assert!(f64::from(*e32) <= e64 * 1.5 + 1e-4, "{e32} vs {e64}");
        }
    }
}
