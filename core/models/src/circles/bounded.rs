//! A computed `f64` with a bound on its rounding error, carried alongside it.
//!
//! Running error analysis (Higham, *Accuracy and Stability of Numerical
//! Algorithms*, section 3.3): each operation's result carries
//! `|computed - exact| <= error`, where "exact" is the same expression
//! evaluated without rounding on the same inputs. An input may start with an
//! error of its own (a fingertip polynomial's Horner error, a model's
//! estimate). The rules, with `u = f64::EPSILON` (twice the unit roundoff,
//! so every rule holds with margin):
//!
//! ```text
//! a ± b : |a ± b| u + e_a + e_b
//! a * b : |a b| u + |a| e_b + |b| e_a + e_a e_b
//! a / b : |a / b| u + (e_a + |a / b| e_b) / (|b| - e_b)     (infinite if |b| <= e_b)
//! ```
//!
//! The root finder ([`super::roots`]) trusts the sign of a value only where
//! `|value| > error`, and calls a residual zero where `|value| <= error`:
//! that is what makes its rule for a tangential root independent of the
//! residual's scale and of the interval searched.
//!
//! Cost: about three times the plain arithmetic, all in `f64`.

use core::ops::{Add, Div, Mul, Neg, Sub};

const U: f64 = f64::EPSILON;

/// A value and a bound on its error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounded {
    /// The computed value.
    pub value: f64,
    /// `|value - exact| <= error`.
    pub error: f64,
}

impl Bounded {
    /// An exactly known value (an input, a representable constant).
    pub const fn exact(value: f64) -> Self {
        Bounded { value, error: 0.0 }
    }

    /// A value known to within `error`.
    pub const fn new(value: f64, error: f64) -> Self {
        Bounded { value, error }
    }

    /// The value rounded once (a constant computed by a correctly rounded
    /// function such as `cos` of an exact angle, to within one `u`).
    pub fn rounded(value: f64) -> Self {
        Bounded {
            value,
            error: U * value.abs(),
        }
    }

    /// True when the sign of the value is certain: `|value| > error`.
    pub fn sign_is_certain(&self) -> bool {
        self.value.abs() > self.error
    }

    /// True when the value cannot be told from zero: `|value| <= error`.
    pub fn is_indistinguishable_from_zero(&self) -> bool {
        self.value.abs() <= self.error
    }

    /// `self * self`.
    pub fn squared(self) -> Self {
        self * self
    }

    /// The absolute value (exact).
    pub fn abs(self) -> Self {
        Bounded {
            value: self.value.abs(),
            error: self.error,
        }
    }
}

impl From<f64> for Bounded {
    fn from(value: f64) -> Self {
        Bounded::exact(value)
    }
}

impl Add for Bounded {
    type Output = Bounded;
    fn add(self, other: Bounded) -> Bounded {
        let value = self.value + other.value;
        Bounded {
            value,
            error: U * value.abs() + self.error + other.error,
        }
    }
}

impl Sub for Bounded {
    type Output = Bounded;
    fn sub(self, other: Bounded) -> Bounded {
        self + (-other)
    }
}

impl Neg for Bounded {
    type Output = Bounded;
    fn neg(self) -> Bounded {
        Bounded {
            value: -self.value,
            error: self.error,
        }
    }
}

impl Mul for Bounded {
    type Output = Bounded;
    fn mul(self, other: Bounded) -> Bounded {
        let value = self.value * other.value;
        Bounded {
            value,
            error: U * value.abs()
                + self.value.abs() * other.error
                + other.value.abs() * self.error
                + self.error * other.error,
        }
    }
}

impl Div for Bounded {
    type Output = Bounded;
    fn div(self, other: Bounded) -> Bounded {
        let value = self.value / other.value;
        let margin = other.value.abs() - other.error;
        let error = if margin > 0.0 {
            U * value.abs() + (self.error + value.abs() * other.error) / margin
        } else {
            f64::INFINITY
        };
        Bounded { value, error }
    }
}

macro_rules! with_f64 {
    ($($trait:ident $method:ident),*) => {$(
        impl $trait<f64> for Bounded {
            type Output = Bounded;
            fn $method(self, other: f64) -> Bounded {
                self.$method(Bounded::exact(other))
            }
        }
        impl $trait<Bounded> for f64 {
            type Output = Bounded;
            fn $method(self, other: Bounded) -> Bounded {
                Bounded::exact(self).$method(other)
            }
        }
    )*};
}

with_f64!(Add add, Sub sub, Mul mul, Div div);

#[cfg(test)]
mod tests {
    use super::*;

    /// The same expression in `i128` fixed point is exact: the bound must
    /// hold against it.
    #[test]
    fn the_bound_holds_against_exact_integer_arithmetic() {
        // Values k / 2^20 with |k| < 2^20: products of three stay exact in
        // i128 at scale 2^60.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % (1 << 21)) as i64 - (1 << 20)
        };
        for _ in 0..10_000 {
            let [a, b, c, d] = [next(), next(), next(), next()];
            let scale = (1u64 << 20) as f64;
            let f = |k: i64| Bounded::exact(k as f64 / scale);
            let computed = f(a) * f(b) * f(c) - f(d) * f(d) * f(d) + f(a) * f(c) * f(b);
            let exact = (2 * i128::from(a) * i128::from(b) * i128::from(c) - i128::from(d).pow(3))
                as f64
                / scale.powi(3);
            assert!(
                (computed.value - exact).abs() <= computed.error,
                "{computed:?} vs {exact}"
            );
        }
    }

    #[test]
    fn division_by_an_uncertain_zero_is_unbounded() {
        let tiny = Bounded::new(1e-20, 1e-19);
        assert_eq!((Bounded::exact(1.0) / tiny).error, f64::INFINITY);
        let x = Bounded::exact(1.0) / Bounded::exact(3.0);
        assert!((x.value - 1.0 / 3.0).abs() <= x.error && x.error < 1e-15);
    }
}
