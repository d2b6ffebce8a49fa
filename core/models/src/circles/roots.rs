//! Every root of a residual `num(R) / den(R)` in an interval, each with its
//! kind and an error bound.
//!
//! A residual of eq. 3-5 is a smooth numerator over `det f(R)`; where the
//! configuration matrix is singular it has a pole, and a sign change there
//! is not a root. So the search works on the numerator and the denominator
//! separately ([`Roots::of_ratio`]), and each comes with a bound on its
//! rounding error ([`Bounded`]): the sign of a value is *certain* where
//! `|value| > error`, and the value is *indistinguishable from zero* where
//! `|value| <= error`.
//!
//! 1. **Sampling** on the fixed [`ScanGrid`]: `2^log2_points` points per
//!    binary octave of `R` (default 4096: a step of 1.2e-4 to 2.4e-4 of `R`,
//!    0.004 mm at 30 mm), plus the two ends. The points do not depend on the
//!    interval, so neither do the roots found inside it.
//! 2. **Poles**: sign changes of `den`, refined by bisection.
//! 3. **Simple roots**: between two samples of certain, opposite sign
//!    (whatever lies between them), bisected to `r_tolerance`.
//! 4. **Extrema**: where a run of samples of one certain sign `s` has a
//!    local minimum of `s * num`, or touches zero (samples whose sign is not
//!    certain, flanked by samples of sign `s`), a golden-section search
//!    minimises `s * num` between the flanking samples. If it meets a value
//!    of certain sign `-s`, the extremum holds **two simple roots**, each
//!    bisected. Otherwise, if the smallest value it met is indistinguishable
//!    from zero, the residual **touches zero: a tangential root** there.
//!    Otherwise the extremum is a near miss and no root.
//!
//! The rule for a tangential root is therefore stated in the residual's own
//! rounding error, not in its size nor in the grid: multiplying a residual
//! by any constant, or searching another interval, changes nothing.
//!
//! **Error bounds.** Each root is reported with `error`: the half-width of
//! an interval around it whose ends have certain signs (opposite for a
//! simple root, both that of the neighbours for a tangential one). If the
//! bounds of `num` hold, a simple root's interval contains a root, and a
//! tangential root's interval contains every point near it where the
//! residual could be zero.
//!
//! **Resolution.** Two simple roots `d` apart are told apart when the
//! residual between them is of certain sign, about `|num''| d^2 / 8` above
//! its rounding bound: for the case study's residuals, `d` of about 1e-6 mm
//! (`tests/tests/joint_model.rs` plants pairs down to 2e-6 mm). Closer pairs
//! come back as one tangential root whose `error` covers both. The scan
//! finds every feature that shows on the grid: a sign change, or an
//! extremum of `s * num` among three samples; three roots inside one grid
//! step show as one.
//!
//! Cost: one evaluation of `num` per grid sample (about 32 000 over
//! [1, 240] mm), one of `den` per sample, about 60 more per extremum and 40
//! per root. The output has a fixed capacity `N`; more roots is
//! [`RootError::TooMany`], never a silent truncation.

use super::bounded::Bounded;
use super::grid::ScanGrid;

/// How a root meets zero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootKind {
    /// The residual changes sign.
    Simple,
    /// The residual touches zero, within its rounding error, without
    /// crossing (an even root, or two roots closer than the resolution).
    Tangential,
}

/// One root.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    /// Where.
    pub r: f64,
    /// Crossing or touching.
    pub kind: RootKind,
    /// Half-width of the interval around `r` that encloses the root (see the
    /// module docs).
    pub error: f64,
}

/// Why a search failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RootError {
    /// `lo >= hi`, a non-finite bound, or a grid with fewer than 2 points
    /// per octave.
    BadInterval,
    /// More than the capacity `N` of roots or poles.
    TooMany {
        /// The capacity.
        capacity: usize,
    },
    /// The interval needs more than `options.max_samples` grid samples.
    TooWide {
        /// The limit.
        max_samples: usize,
    },
    /// The numerator cannot be told from zero anywhere in a part of the
    /// interval where it is defined: every `R` there is a root.
    Indeterminate,
}

impl core::fmt::Display for RootError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RootError::BadInterval => write!(f, "the search interval is empty or not finite"),
            RootError::TooMany { capacity } => {
                write!(f, "more than {capacity} roots or poles in the interval")
            }
            RootError::TooWide { max_samples } => write!(
                f,
                "the interval needs more than {max_samples} grid samples; search a narrower one"
            ),
            RootError::Indeterminate => write!(
                f,
                "the residual cannot be told from zero over part of the interval: every R there solves it"
            ),
        }
    }
}

impl core::error::Error for RootError {}

/// Search settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootOptions {
    /// `2^log2_points` grid points per binary octave of `R`.
    pub log2_points: i32,
    /// Below `2^finest_octave` the grid is uniform.
    pub finest_octave: i32,
    /// Bisection stops when the bracket is narrower than this (or than four
    /// rounding units of `R`).
    pub r_tolerance: f64,
    /// Roots this close to a pole are removable singularities.
    pub pole_distance: f64,
    /// The most grid samples one search takes.
    pub max_samples: usize,
}

impl Default for RootOptions {
    fn default() -> Self {
        RootOptions {
            log2_points: 12,
            finest_octave: -10,
            r_tolerance: 1e-9,
            pole_distance: 1e-6,
            max_samples: 1 << 22,
        }
    }
}

impl RootOptions {
    fn grid(&self) -> ScanGrid {
        ScanGrid {
            log2_points: self.log2_points,
            finest: self.finest_octave,
        }
    }
}

/// Up to `N` roots and `N` poles, ascending.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roots<const N: usize> {
    roots: [Root; N],
    len: usize,
    poles: [f64; N],
    poles_len: usize,
}

/// One evaluation of the numerator.
#[derive(Clone, Copy, Debug)]
struct Sample {
    x: f64,
    v: Bounded,
}

impl Sample {
    fn at(f: &dyn Fn(f64) -> Bounded, x: f64) -> Self {
        let v = f(x);
        let error = if v.error.is_nan() {
            f64::INFINITY
        } else {
            v.error
        };
        Sample {
            x,
            v: Bounded::new(v.value, error),
        }
    }

    /// The certain sign (`1` or `-1`), or `0` when it is not certain.
    fn sign(&self) -> i8 {
        if !self.v.sign_is_certain() {
            0
        } else if self.v.value > 0.0 {
            1
        } else {
            -1
        }
    }

    fn defined(&self) -> bool {
        self.v.value.is_finite()
    }

    /// `s * value`.
    fn signed(&self, s: i8) -> f64 {
        f64::from(s) * self.v.value
    }
}

fn tolerance(options: &RootOptions, a: f64, b: f64) -> f64 {
    options
        .r_tolerance
        .max(4.0 * f64::EPSILON * a.abs().max(b.abs()))
}

/// Bisection by computed sign between samples of certain, opposite sign;
/// then the enclosure: from the midpoint, steps doubling outwards until each
/// side has a sample of its end's certain sign.
fn crossing(
    f: &dyn Fn(f64) -> Bounded,
    left: Sample,
    right: Sample,
    options: &RootOptions,
) -> Root {
    let left_negative = left.v.value < 0.0;
    let (mut a, mut b) = (left.x, right.x);
    for _ in 0..200 {
        let tol = tolerance(options, a, b);
        if b - a <= tol {
            break;
        }
        let m = 0.5 * (a + b);
        let value = f(m).value;
        if value == 0.0 {
            a = m;
            b = m;
            break;
        }
        if (value < 0.0) == left_negative {
            a = m;
        } else {
            b = m;
        }
    }
    let r = 0.5 * (a + b);
    let want_left = left.sign();
    let want_right = right.sign();
    let low = enclosure_end(f, r, left.x, want_left, options);
    let high = enclosure_end(f, r, right.x, want_right, options);
    Root {
        r,
        kind: RootKind::Simple,
        error: (r - low).max(high - r),
    }
}

/// From `r` towards `limit` (a sample of certain sign `want`), the nearest
/// point found by doubling steps whose sign is certainly `want`.
fn enclosure_end(
    f: &dyn Fn(f64) -> Bounded,
    r: f64,
    limit: f64,
    want: i8,
    options: &RootOptions,
) -> f64 {
    let direction = if limit < r { -1.0 } else { 1.0 };
    let mut step = tolerance(options, r, limit);
    for _ in 0..80 {
        let p = r + direction * step;
        if (p - limit) * direction >= 0.0 {
            return limit;
        }
        if Sample::at(f, p).sign() == want {
            return p;
        }
        step *= 2.0;
    }
    limit
}

/// What an extremum search found.
enum Extremum {
    /// A point of the opposite certain sign: two simple roots.
    Crossing(Sample),
    /// A point where the residual cannot be told from zero.
    Touch(Sample),
    /// Neither.
    Miss,
}

/// The minimum over `[p0.x, p2.x]` of the parabola through three samples
/// (ascending `x`) of `s * num`, and the parabola's curvature (its second
/// derivative over two, 0 when it is not convex).
fn parabola_minimum(p0: Sample, p1: Sample, p2: Sample, s: i8) -> (f64, f64) {
    let (y0, y1, y2) = (p0.signed(s), p1.signed(s), p2.signed(s));
    let lowest = y0.min(y1).min(y2);
    let d1 = (y1 - y0) / (p1.x - p0.x);
    let d2 = (y2 - y1) / (p2.x - p1.x);
    let curvature = (d2 - d1) / (p2.x - p0.x);
    if curvature.is_nan() || curvature <= 0.0 || curvature.is_infinite() {
        return (lowest, 0.0);
    }
    let vertex = (0.5 * (p0.x + p1.x) - d1 / (2.0 * curvature)).clamp(p0.x, p2.x);
    let value = y0 + d1 * (vertex - p0.x) + curvature * (vertex - p0.x) * (vertex - p1.x);
    let minimum = if value.is_finite() {
        value.min(lowest)
    } else {
        lowest
    };
    (minimum, curvature)
}

/// Golden-section minimisation of `s * num` over `[left.x, right.x]`, both
/// of certain sign `s`, to four rounding units of `R`.
///
/// The search samples points, never the minimum itself: at an exact double
/// root of a residual computed without noise every sample is still positive.
/// So the verdict uses the parabola through the last three points as well:
/// the extremum touches zero when the smallest value met, or that parabola's
/// minimum, lies within twice the largest rounding bound of those points
/// (three-point interpolation at these spacings amplifies their errors by
/// less than two) plus what the parabola rises over `h`, four rounding units
/// of `R`: no search in `f64` places a point closer to the minimum than that.
fn extremum(f: &dyn Fn(f64) -> Bounded, left: Sample, right: Sample, s: i8) -> Extremum {
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let (mut a, mut b) = (left, right);
    let mut c = Sample::at(f, b.x - INV_PHI * (b.x - a.x));
    let mut d = Sample::at(f, a.x + INV_PHI * (b.x - a.x));
    let mut best = if c.signed(s) < d.signed(s) { c } else { d };
    for _ in 0..120 {
        for p in [c, d] {
            if p.sign() == -s {
                return Extremum::Crossing(p);
            }
            if p.signed(s) < best.signed(s) {
                best = p;
            }
        }
        if b.x - a.x <= 4.0 * f64::EPSILON * a.x.abs().max(b.x.abs()) || c.x >= d.x {
            break;
        }
        if c.signed(s) < d.signed(s) {
            b = d;
            d = c;
            c = Sample::at(f, b.x - INV_PHI * (b.x - a.x));
        } else {
            a = c;
            c = d;
            d = Sample::at(f, a.x + INV_PHI * (b.x - a.x));
        }
    }
    let (p0, p1, p2) = if c.signed(s) < d.signed(s) {
        (a, c, d)
    } else {
        (c, d, b)
    };
    let (parabola, curvature) = parabola_minimum(p0, p1, p2, s);
    let lowest = best.signed(s).min(parabola);
    let h = 4.0 * f64::EPSILON * best.x.abs();
    let bound =
        2.0 * best.v.error.max(p0.v.error).max(p1.v.error).max(p2.v.error) + curvature * h * h;
    if lowest <= bound {
        Extremum::Touch(best)
    } else {
        Extremum::Miss
    }
}

impl<const N: usize> Roots<N> {
    const EMPTY: Root = Root {
        r: 0.0,
        kind: RootKind::Simple,
        error: 0.0,
    };

    fn new() -> Self {
        Roots {
            roots: [Self::EMPTY; N],
            len: 0,
            poles: [0.0; N],
            poles_len: 0,
        }
    }

    fn push_root(&mut self, root: Root, options: &RootOptions) -> Result<(), RootError> {
        let removable = self
            .poles()
            .iter()
            .any(|p| (p - root.r).abs() <= options.pole_distance);
        if removable {
            return Ok(());
        }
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
        num: &dyn Fn(f64) -> Bounded,
        den: &dyn Fn(f64) -> Bounded,
        lo: f64,
        hi: f64,
        options: &RootOptions,
    ) -> Result<Self, RootError> {
        if lo >= hi || !lo.is_finite() || !hi.is_finite() || options.log2_points < 1 {
            return Err(RootError::BadInterval);
        }
        let grid = options.grid();
        let mut out = Self::new();
        // Poles first, so that the roots can be checked against them.
        let mut previous = Sample::at(den, lo);
        walk(&grid, lo, hi, options, |x| {
            let d = Sample::at(den, x);
            let changes = (d.v.value < 0.0) != (previous.v.value < 0.0);
            if changes && d.defined() && previous.defined() {
                let pole = crossing(den, previous, d, options).r;
                out.push_pole(pole)?;
            }
            previous = d;
            Ok(())
        })?;
        let mut scan = Scan::default();
        walk(&grid, lo, hi, options, |x| {
            scan.take(Sample::at(num, x), num, options, &mut out)
        })?;
        scan.finish(num, options, &mut out)?;
        let len = out.len;
        if let Some(roots) = out.roots.get_mut(..len) {
            roots.sort_unstable_by(|x, y| x.r.total_cmp(&y.r));
        }
        Ok(out)
    }
}

/// Calls `visit` at `lo`, every grid point inside, and `hi`.
fn walk(
    grid: &ScanGrid,
    lo: f64,
    hi: f64,
    options: &RootOptions,
    mut visit: impl FnMut(f64) -> Result<(), RootError>,
) -> Result<(), RootError> {
    let mut x = lo;
    for _ in 0..options.max_samples {
        visit(x)?;
        if x >= hi {
            return Ok(());
        }
        x = grid.next_after(x).min(hi);
    }
    Err(RootError::TooWide {
        max_samples: options.max_samples,
    })
}

/// The streaming state of the numerator's scan.
#[derive(Default)]
struct Scan {
    /// The last two samples of certain sign, when nothing uncertain came
    /// between them and the newest.
    previous: Option<Sample>,
    before_previous: Option<Sample>,
    /// The last sample of certain sign.
    last_certain: Option<Sample>,
    /// Uncertain samples since `last_certain` (or since the start of a
    /// defined stretch, when there is none yet).
    first_uncertain: Option<Sample>,
    last_uncertain: Option<Sample>,
}

impl Scan {
    fn take<const N: usize>(
        &mut self,
        sample: Sample,
        f: &dyn Fn(f64) -> Bounded,
        options: &RootOptions,
        out: &mut Roots<N>,
    ) -> Result<(), RootError> {
        if !sample.defined() {
            self.finish(f, options, out)?;
            *self = Scan::default();
            return Ok(());
        }
        let s = sample.sign();
        if s == 0 {
            self.first_uncertain.get_or_insert(sample);
            self.last_uncertain = Some(sample);
            self.previous = None;
            self.before_previous = None;
            return Ok(());
        }
        match (self.last_certain, self.first_uncertain) {
            (Some(t), _) if t.sign() != s => {
                out.push_root(crossing(f, t, sample, options), options)?;
            }
            (Some(t), Some(_)) => self.extremum(f, t, sample, s, options, out)?,
            (Some(_), None) => {
                let same_sign = |p: &Sample| p.sign() == s;
                if let (Some(b), Some(a)) = (
                    self.previous.filter(same_sign),
                    self.before_previous.filter(same_sign),
                ) {
                    let (va, vb, vc) = (a.signed(s), b.signed(s), sample.signed(s));
                    if (vb < va && vb <= vc) || (vb <= va && vb < vc) {
                        self.extremum(f, a, sample, s, options, out)?;
                    }
                }
            }
            (None, Some(first)) => {
                // Uncertain from the start of a defined stretch: a root at
                // its end, whose crossing or touching cannot be seen.
                let r = 0.5 * (first.x + self.last_uncertain.map_or(first.x, |l| l.x));
                out.push_root(
                    Root {
                        r,
                        kind: RootKind::Simple,
                        error: (r - first.x).max(sample.x - r),
                    },
                    options,
                )?;
            }
            (None, None) => {}
        }
        self.before_previous = self.previous;
        self.previous = Some(sample);
        self.last_certain = Some(sample);
        self.first_uncertain = None;
        self.last_uncertain = None;
        Ok(())
    }

    fn extremum<const N: usize>(
        &self,
        f: &dyn Fn(f64) -> Bounded,
        left: Sample,
        right: Sample,
        s: i8,
        options: &RootOptions,
        out: &mut Roots<N>,
    ) -> Result<(), RootError> {
        match extremum(f, left, right, s) {
            Extremum::Crossing(p) => {
                out.push_root(crossing(f, left, p, options), options)?;
                out.push_root(crossing(f, p, right, options), options)?;
            }
            Extremum::Touch(m) => {
                let low = enclosure_end(f, m.x, left.x, s, options);
                let high = enclosure_end(f, m.x, right.x, s, options);
                out.push_root(
                    Root {
                        r: m.x,
                        kind: RootKind::Tangential,
                        error: (m.x - low).max(high - m.x),
                    },
                    options,
                )?;
            }
            Extremum::Miss => {}
        }
        Ok(())
    }

    /// The end of a defined stretch: uncertain samples after the last
    /// certain one are a root at the end.
    fn finish<const N: usize>(
        &mut self,
        _f: &dyn Fn(f64) -> Bounded,
        options: &RootOptions,
        out: &mut Roots<N>,
    ) -> Result<(), RootError> {
        match (self.first_uncertain, self.last_uncertain, self.last_certain) {
            (Some(first), Some(last), Some(certain)) => {
                let r = 0.5 * (first.x + last.x);
                out.push_root(
                    Root {
                        r,
                        kind: RootKind::Simple,
                        error: (r - certain.x).max(last.x - r),
                    },
                    options,
                )?;
            }
            (Some(_), Some(_), None) => return Err(RootError::Indeterminate),
            _ => {}
        }
        self.first_uncertain = None;
        self.last_uncertain = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x(r: f64) -> Bounded {
        Bounded::exact(r)
    }

    #[test]
    fn finds_simple_and_double_roots_and_skips_poles() {
        // (R - 2)(R - 5)^2 (R - 7) / ((R - 3)(R - 6))
        let num = |r: f64| (x(r) - 2.0) * (x(r) - 5.0).squared() * (x(r) - 7.0);
        let den = |r: f64| (x(r) - 3.0) * (x(r) - 6.0);
        let roots = Roots::<8>::of_ratio(&num, &den, 0.5, 10.0, &RootOptions::default()).unwrap();
        let found: [(f64, RootKind); 3] =
            core::array::from_fn(|i| (roots.roots()[i].r, roots.roots()[i].kind));
        assert!((found[0].0 - 2.0).abs() < 1e-8 && found[0].1 == RootKind::Simple);
        assert!((found[1].0 - 5.0).abs() < 1e-7 && found[1].1 == RootKind::Tangential);
        assert!((found[2].0 - 7.0).abs() < 1e-8);
        assert_eq!(roots.roots().len(), 3);
        for root in roots.roots() {
            assert!(root.error >= 0.0 && root.error < 1e-6, "{root:?}");
        }
        assert!((roots.poles()[0] - 3.0).abs() < 1e-8 && (roots.poles()[1] - 6.0).abs() < 1e-8);
    }

    #[test]
    fn a_near_miss_is_no_root_and_a_close_pair_is_two() {
        let one = |_: f64| Bounded::exact(1.0);
        // (R - 5)^2 + 1e-14: a minimum far above its rounding error.
        let miss = |r: f64| (x(r) - 5.0).squared() + 1e-14;
        let roots = Roots::<8>::of_ratio(&miss, &one, 1.0, 10.0, &RootOptions::default()).unwrap();
        assert!(roots.roots().is_empty(), "{:?}", roots.roots());
        // (R - 5)^2 - 1e-14: two roots 2e-7 apart.
        let pair = |r: f64| (x(r) - 5.0).squared() - 1e-14;
        let roots = Roots::<8>::of_ratio(&pair, &one, 1.0, 10.0, &RootOptions::default()).unwrap();
        let found = roots.roots();
        assert_eq!(found.len(), 2, "{found:?}");
        assert!(found.iter().all(|r| r.kind == RootKind::Simple));
        assert!(
            (found[0].r - (5.0 - 1e-7)).abs() < 1e-9 && (found[1].r - (5.0 + 1e-7)).abs() < 1e-9
        );
    }

    #[test]
    fn scaling_the_residual_or_widening_the_interval_changes_nothing() {
        let one = |_: f64| Bounded::exact(1.0);
        let base = |r: f64| (x(r) - 3.25).squared() * (x(r) - 7.1) * (x(r) - 7.1000021);
        let scaled = |r: f64| base(r) * 1e-200;
        let options = RootOptions::default();
        let a = Roots::<8>::of_ratio(&base, &one, 1.0, 10.0, &options).unwrap();
        let b = Roots::<8>::of_ratio(&scaled, &one, 1.0, 10.0, &options).unwrap();
        let c = Roots::<8>::of_ratio(&base, &one, 0.5, 1e5, &options).unwrap();
        let kinds = |r: &Roots<8>| -> [Option<RootKind>; 4] {
            core::array::from_fn(|i| r.roots().get(i).map(|root| root.kind))
        };
        assert_eq!(kinds(&a), kinds(&b));
        assert_eq!(kinds(&a), kinds(&c));
        assert_eq!(a.roots().len(), 3);
    }

    #[test]
    fn overflow_and_bad_intervals_are_errors() {
        let num = |r: f64| Bounded::exact(libm::sin(r * 10.0));
        let one = |_: f64| Bounded::exact(1.0);
        assert_eq!(
            Roots::<2>::of_ratio(&num, &one, 0.5, 10.0, &RootOptions::default()),
            Err(RootError::TooMany { capacity: 2 })
        );
        assert_eq!(
            Roots::<2>::of_ratio(&num, &one, 1.0, 1.0, &RootOptions::default()),
            Err(RootError::BadInterval)
        );
        let zero = |_: f64| Bounded::exact(0.0);
        assert_eq!(
            Roots::<2>::of_ratio(&zero, &one, 1.0, 2.0, &RootOptions::default()),
            Err(RootError::Indeterminate)
        );
        let options = RootOptions {
            max_samples: 100,
            ..RootOptions::default()
        };
        assert_eq!(
            Roots::<2>::of_ratio(&one, &one, 1.0, 2.0, &options),
            Err(RootError::TooWide { max_samples: 100 })
        );
    }
}
