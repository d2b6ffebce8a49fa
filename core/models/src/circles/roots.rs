//! Every root of a residual `num(R) / den(R)` in an interval.
//!
//! A residual of eq. 3-5 is a smooth numerator over `det f(R)`; where the
//! configuration matrix is singular it has a pole, and a sign change there
//! is not a root. So the search works on the numerator and the denominator
//! separately ([`Roots::of_ratio`]):
//!
//! 1. Sample both on a uniform grid of `options.grid` intervals.
//! 2. **Poles**: sign changes of `den`, refined by bisection.
//! 3. **Simple roots**: sign changes of `num`, refined by bisection to
//!    `options.r_tolerance`; a root closer than `options.pole_distance` to a
//!    pole is a removable singularity of the ratio and is dropped.
//! 4. **Tangential (double) roots**: interior local minima of `|num|` with
//!    no sign change around them, refined by golden-section search; kept when
//!    `|num|` there is at most `options.tangency` times its value at the
//!    neighbouring grid points (a scale-free test: a double root drops by
//!    many orders of magnitude within one step, a mere dip does not). If the refined
//!    minimum changes sign, it was two close simple roots, and both are
//!    bisected.
//!
//! Tolerances: simple roots to `r_tolerance` in `R` (default 1e-9); a
//! tangential root is located to about `sqrt(r_tolerance)` relative, the
//! precision a flat minimum allows. Two roots closer than one grid step
//! without a sign change between them are found only as a tangential pair;
//! the default grid of 20 000 steps over [1, 240] mm is 0.012 mm.
//!
//! The output has a fixed capacity `N`; more roots is
//! [`RootError::TooMany`], never a silent truncation.

/// How a root meets zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootKind {
    /// The residual changes sign.
    Simple,
    /// The residual touches zero without crossing (even multiplicity).
    Tangential,
}

/// One root.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    /// Where.
    pub r: f64,
    /// Crossing or touching.
    pub kind: RootKind,
}

/// Why a search failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RootError {
    /// `lo >= hi`, a non-finite bound, or fewer than 2 grid intervals.
    BadInterval,
    /// More than the capacity `N` of roots or poles.
    TooMany {
        /// The capacity.
        capacity: usize,
    },
}

/// Search settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootOptions {
    /// Grid intervals over `[lo, hi]`.
    pub grid: usize,
    /// Bisection stops when the bracket is narrower than this.
    pub r_tolerance: f64,
    /// Roots this close to a pole are removable singularities.
    pub pole_distance: f64,
    /// `|num|` at a local minimum, relative to its neighbours on the grid,
    /// below which the minimum counts as touching zero.
    pub tangency: f64,
}

impl Default for RootOptions {
    fn default() -> Self {
        RootOptions {
            grid: 20_000,
            r_tolerance: 1e-9,
            pole_distance: 1e-6,
            tangency: 1e-6,
        }
    }
}

/// Up to `N` values, ascending.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roots<const N: usize> {
    roots: [Root; N],
    len: usize,
    poles: [f64; N],
    poles_len: usize,
}

fn bisect(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, tolerance: f64) -> f64 {
    let mut fa = f(a);
    for _ in 0..200 {
        if (b - a).abs() <= tolerance {
            break;
        }
        let m = 0.5 * (a + b);
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if (fm < 0.0) == (fa < 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

fn golden_minimum(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, tolerance: f64) -> f64 {
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let mut c = b - INV_PHI * (b - a);
    let mut d = a + INV_PHI * (b - a);
    let (mut fc, mut fd) = (f(c).abs(), f(d).abs());
    for _ in 0..200 {
        if (b - a).abs() <= tolerance {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - INV_PHI * (b - a);
            fc = f(c).abs();
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + INV_PHI * (b - a);
            fd = f(d).abs();
        }
    }
    0.5 * (a + b)
}

impl<const N: usize> Roots<N> {
    const EMPTY: Root = Root {
        r: 0.0,
        kind: RootKind::Simple,
    };

    fn new() -> Self {
        Roots {
            roots: [Self::EMPTY; N],
            len: 0,
            poles: [0.0; N],
            poles_len: 0,
        }
    }

    fn push_root(&mut self, root: Root) -> Result<(), RootError> {
        let slot = self
            .roots
            .get_mut(self.len)
            .ok_or(RootError::TooMany { capacity: N })?;
        *slot = root;
        self.len += 1;
        Ok(())
    }

    fn push_pole(&mut self, pole: f64) -> Result<(), RootError> {
        let slot = self
            .poles
            .get_mut(self.poles_len)
            .ok_or(RootError::TooMany { capacity: N })?;
        *slot = pole;
        self.poles_len += 1;
        Ok(())
    }

    /// The roots, ascending.
    pub fn roots(&self) -> &[Root] {
        self.roots.get(..self.len).unwrap_or(&[])
    }

    /// The poles (sign changes of the denominator), ascending.
    pub fn poles(&self) -> &[f64] {
        self.poles.get(..self.poles_len).unwrap_or(&[])
    }

    /// Every root of `num / den` in `[lo, hi]`; see the module docs.
    pub fn of_ratio(
        num: &dyn Fn(f64) -> f64,
        den: &dyn Fn(f64) -> f64,
        lo: f64,
        hi: f64,
        options: &RootOptions,
    ) -> Result<Self, RootError> {
        if lo >= hi || !lo.is_finite() || !hi.is_finite() || options.grid < 2 {
            return Err(RootError::BadInterval);
        }
        let n = options.grid;
        let at = |i: usize| lo + (hi - lo) * (i as f64) / (n as f64);
        let mut out = Self::new();
        let mut previous_den = den(lo);
        for i in 1..=n {
            let d = den(at(i));
            if (d < 0.0) != (previous_den < 0.0) && d.is_finite() && previous_den.is_finite() {
                out.push_pole(bisect(den, at(i - 1), at(i), options.r_tolerance))?;
            }
            previous_den = d;
        }
        let near_pole = |r: f64, out: &Self| {
            out.poles()
                .iter()
                .any(|p| (p - r).abs() <= options.pole_distance)
        };
        let (mut a, mut b) = (num(at(0)), num(at(1)));
        if a == 0.0 && !near_pole(at(0), &out) {
            out.push_root(Root {
                r: at(0),
                kind: RootKind::Simple,
            })?;
        }
        for i in 1..=n {
            let (left, right) = (at(i - 1), at(i));
            if b == 0.0 {
                // Exactly on the grid: crossing or touching, by the neighbours.
                let c = if i < n { num(at(i + 1)) } else { -a };
                let kind = if (a < 0.0) == (c < 0.0) && a != 0.0 && c != 0.0 {
                    RootKind::Tangential
                } else {
                    RootKind::Simple
                };
                if !near_pole(right, &out) {
                    out.push_root(Root { r: right, kind })?;
                }
            } else if a != 0.0 && (a < 0.0) != (b < 0.0) {
                let r = bisect(num, left, right, options.r_tolerance);
                if !near_pole(r, &out) {
                    out.push_root(Root {
                        r,
                        kind: RootKind::Simple,
                    })?;
                }
            } else if i < n {
                let c = num(at(i + 1));
                let flat = b.abs() < a.abs()
                    && b.abs() <= c.abs()
                    && (a < 0.0) == (b < 0.0)
                    && (b < 0.0) == (c < 0.0);
                if flat {
                    let m = golden_minimum(num, left, at(i + 1), options.r_tolerance);
                    let value = num(m);
                    if (value < 0.0) != (b < 0.0) && value != 0.0 {
                        // Two simple roots inside one grid step.
                        for (x, y) in [(left, m), (m, at(i + 1))] {
                            let r = bisect(num, x, y, options.r_tolerance);
                            if !near_pole(r, &out) {
                                out.push_root(Root {
                                    r,
                                    kind: RootKind::Simple,
                                })?;
                            }
                        }
                    } else if value.abs() <= options.tangency * a.abs().max(c.abs())
                        && !near_pole(m, &out)
                    {
                        out.push_root(Root {
                            r: m,
                            kind: RootKind::Tangential,
                        })?;
                    }
                }
            }
            a = b;
            if i < n {
                b = num(at(i + 1));
            }
        }
        let len = out.len;
        if let Some(roots) = out.roots.get_mut(..len) {
            roots.sort_unstable_by(|x, y| x.r.total_cmp(&y.r));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_simple_and_double_roots_and_skips_poles() {
        // (R - 2)(R - 5)^2 (R - 7) / ((R - 3)(R - 6))
        let num = |r: f64| (r - 2.0) * (r - 5.0).powi(2) * (r - 7.0);
        let den = |r: f64| (r - 3.0) * (r - 6.0);
        let roots = Roots::<8>::of_ratio(&num, &den, 0.0, 10.0, &RootOptions::default()).unwrap();
        let found: [(f64, RootKind); 3] =
            core::array::from_fn(|i| (roots.roots()[i].r, roots.roots()[i].kind));
        assert!((found[0].0 - 2.0).abs() < 1e-8 && found[0].1 == RootKind::Simple);
        assert!((found[1].0 - 5.0).abs() < 1e-5 && found[1].1 == RootKind::Tangential);
        assert!((found[2].0 - 7.0).abs() < 1e-8);
        assert_eq!(roots.roots().len(), 3);
        assert!((roots.poles()[0] - 3.0).abs() < 1e-8 && (roots.poles()[1] - 6.0).abs() < 1e-8);
    }

    #[test]
    fn overflow_and_bad_intervals_are_errors() {
        let num = |r: f64| (r * 10.0).sin();
        let one = |_: f64| 1.0;
        assert_eq!(
            Roots::<2>::of_ratio(&num, &one, 0.5, 10.0, &RootOptions::default()),
            Err(RootError::TooMany { capacity: 2 })
        );
        assert_eq!(
            Roots::<2>::of_ratio(&num, &one, 1.0, 1.0, &RootOptions::default()),
            Err(RootError::BadInterval)
        );
    }
}
