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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint_model::{Bend, Phalanges};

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
        let finger = WrapFinger::new(
            Phalanges {
                thickness: [15.1, 13.1, 9.4, 4.9],
                length: [45.4, 22.9, 17.6],
            },
            Bend::Flexion,
        )
        .unwrap();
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
}
