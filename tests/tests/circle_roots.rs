//! The circle-configuration root finder on configurations with planted
//! roots: single, close pairs down to the stated resolution, and exact
//! double roots, each recovered with the right count and kind whatever the
//! interval searched (docs/circles.md).
//!
//! **The construction.** In TIO1O2 (circles T, I, O1, O2; T-O2 and I-O1
//! declared tangent, every other pair geometric), O1, O2 and I are fixed,
//! I tangent to O1. The thumb tip rides around O2 at a distance
//! `r_T + r_O2 + g(R)` from its centre, at an angle that wanders with `log R`.
//! Where `g(R) = 0` the configuration is genuine, `A F A^T = G` holds, and
//! the residuals of eq. 3-5 vanish; elsewhere the declared tangency is false
//! by `g`. So the roots are the zeros of `g`, which the test plants:
//! `(R - a) / sqrt(w^2 + (R - a)^2)` for a simple zero, its square for a
//! double one, two simple factors `d` apart for a close pair.
//!
//! That the residual vanishes *only* where `g` does is checked for each case
//! by an independent scan of the residual over the displacement and the
//! angle (every sign certain, and that of `g` times a constant); a
//! geometry that fails it is rejected, not tested.

use handctl_core::circles::configuration::bounded_numerators;
use handctl_core::circles::{
    Bounded, BoundedCircle, Configuration, Root, RootKind, RootOptions, Roots,
};
use proptest::prelude::*;

/// A planted zero of `g`.
#[derive(Clone, Copy, Debug)]
enum Planted {
    Simple(f64),
    Double(f64),
    /// Two simple zeros, at `a` and `a + d`.
    Pair(f64, f64),
}

#[derive(Clone, Debug)]
struct Case {
    o1: (f64, f64, f64),
    o2: (f64, f64, f64),
    index_radius: f64,
    index_angle: f64,
    thumb_radius: f64,
    angle: (f64, f64, f64),
    amplitude: f64,
    width: f64,
    planted: Vec<Planted>,
}

const U: f64 = f64::EPSILON;

impl Case {
    fn g(&self, r: f64) -> f64 {
        let w2 = self.width * self.width;
        let simple = |a: f64| (r - a) / (w2 + (r - a) * (r - a)).sqrt();
        self.planted.iter().fold(self.amplitude, |acc, p| {
            acc * match *p {
                Planted::Simple(a) => simple(a),
                Planted::Double(a) => simple(a) * simple(a),
                Planted::Pair(a, d) => simple(a) * simple(a + d),
            }
        })
    }

    fn theta(&self, r: f64) -> f64 {
        let (theta0, theta1, turns_per_decade) = self.angle;
        theta0 + theta1 * (std::f64::consts::TAU * turns_per_decade * r.log10()).sin()
    }

    /// The four circles for a displacement `delta` at angle `theta`.
    fn circles(&self, delta: f64, theta: f64) -> [BoundedCircle; 4] {
        let exact = Bounded::exact;
        let (x1, y1, r1) = self.o1;
        let (x2, y2, r2) = self.o2;
        let rho = self.thumb_radius + r2 + delta;
        // rho and the sine/cosine are each within a few rounding units.
        let error = 8.0 * U * (x2.abs() + y2.abs() + rho) + 64.0 * U * delta.abs();
        let thumb = BoundedCircle {
            x: Bounded::new(x2 + rho * theta.cos(), error),
            y: Bounded::new(y2 + rho * theta.sin(), error),
            radius: exact(self.thumb_radius),
        };
        let reach = r1 + self.index_radius;
        let index = BoundedCircle {
            x: Bounded::new(
                x1 + reach * self.index_angle.cos(),
                8.0 * U * (x1.abs() + reach),
            ),
            y: Bounded::new(
                y1 + reach * self.index_angle.sin(),
                8.0 * U * (y1.abs() + reach),
            ),
            radius: exact(self.index_radius),
        };
        let object = |x: f64, y: f64, r: f64| BoundedCircle {
            x: exact(x),
            y: exact(y),
            radius: exact(r),
        };
        [thumb, index, object(x1, y1, r1), object(x2, y2, r2)]
    }

    fn numerators(&self, delta: f64, theta: f64) -> (Bounded, [Bounded; 3]) {
        let nan = Bounded::exact(f64::NAN);
        match bounded_numerators(
            &self.circles(delta, theta),
            &Configuration::Tio1o2.interactions(),
        ) {
            Ok(n) => (n.determinant, n.n),
            Err(_) => (nan, [nan; 3]),
        }
    }

    fn at(&self, r: f64) -> (Bounded, [Bounded; 3]) {
        self.numerators(self.g(r), self.theta(r))
    }

    /// The independent check: over every displacement `g` can take and every
    /// angle, residual `k` has a certain sign, that of `g` times one constant.
    fn residual_follows_g(&self, k: usize) -> bool {
        let (theta0, theta1, _) = self.angle;
        let mut sign = 0.0;
        for i in 0..=32 {
            let theta = theta0 + theta1 * (f64::from(i) / 16.0 - 1.0);
            for j in 1..=48 {
                let magnitude = self.amplitude * f64::from(j) / 48.0;
                for delta in [magnitude, -magnitude, magnitude * 1e-6, -magnitude * 1e-6] {
                    let (det, n) = self.numerators(delta, theta);
                    let v = n[k];
                    if v.value.abs() <= 100.0 * v.error
                        || det.value.abs() <= 100.0 * det.error
                        || v.value.is_nan()
                        || det.value.is_nan()
                    {
                        return false;
                    }
                    let s = (v.value * delta).signum();
                    if sign == 0.0 {
                        sign = s;
                    } else if s != sign {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// The planted features inside `[lo, hi]`, ascending.
    fn features(&self, lo: f64, hi: f64) -> Vec<Planted> {
        let mut features: Vec<Planted> = self
            .planted
            .iter()
            .copied()
            .filter(|p| {
                let (Planted::Simple(a) | Planted::Double(a) | Planted::Pair(a, _)) = *p;
                a > lo && a < hi
            })
            .collect();
        let start = |p: &Planted| {
            let (Planted::Simple(a) | Planted::Double(a) | Planted::Pair(a, _)) = *p;
            a
        };
        features.sort_by(|x, y| start(x).total_cmp(&start(y)));
        features
    }

    /// Whether the residual between a pair's roots has a certain sign with
    /// margin (`Some(true)`), is lost in its rounding bound (`Some(false)`),
    /// or lies in between (`None`: either answer is right).
    fn pair_is_resolvable(&self, k: usize, a: f64, d: f64) -> Option<bool> {
        let v = self.at(a + 0.5 * d).1[k];
        if v.value.abs() > 4.0 * v.error {
            Some(true)
        } else if v.value.abs() < 0.25 * v.error {
            Some(false)
        } else {
            None
        }
    }
}

/// Checks `roots` against the planted `features`: a simple root for a
/// simple zero, a tangential root for a double zero, and for a pair two
/// simple roots when the residual between them is resolvable, one
/// tangential root covering both when it is not. Each root lies within its
/// error bound of the planted value (plus 1e-9 relative for the inputs' own
/// rounding), and the bounds are tight (at most 1e-5 relative for a simple
/// root, 1e-3 for a tangential one).
fn matches(case: &Case, k: usize, roots: &[Root], features: &[Planted]) -> Result<(), String> {
    let mut rest = roots;
    let close = |root: &Root, r: f64| (root.r - r).abs() <= root.error + 1e-9 * r.abs().max(1.0);
    let take = |rest: &mut &[Root], r: f64, kind: RootKind| -> Result<(), String> {
        let (root, tail) = rest
            .split_first()
            .ok_or(format!("missing {kind:?} root at {r}"))?;
        // A simple root's enclosure is the bisection's; a tangential one's
        // is the stretch where the residual is lost in its rounding, about
        // sqrt(bound / curvature): wider, but still tight.
        let tight = match kind {
            RootKind::Simple => 1e-5,
            RootKind::Tangential => 1e-3,
        };
        if root.kind != kind || !close(root, r) || root.error > tight * r.abs().max(1.0) {
            return Err(format!("{root:?} for a {kind:?} root at {r}"));
        }
        *rest = tail;
        Ok(())
    };
    for feature in features {
        match *feature {
            Planted::Simple(a) => take(&mut rest, a, RootKind::Simple)?,
            Planted::Double(a) => take(&mut rest, a, RootKind::Tangential)?,
            Planted::Pair(a, d) => {
                let two = rest.len() >= 2
                    && rest[0].kind == RootKind::Simple
                    && rest[1].kind == RootKind::Simple
                    && close(&rest[0], a)
                    && close(&rest[1], a + d);
                match (case.pair_is_resolvable(k, a, d), two) {
                    (Some(true), _) | (None, true) => {
                        take(&mut rest, a, RootKind::Simple)?;
                        take(&mut rest, a + d, RootKind::Simple)?;
                    }
                    (Some(false), _) | (None, false) => {
                        let (root, tail) =
                            rest.split_first().ok_or(format!("missing pair at {a}"))?;
                        let covers = root.kind == RootKind::Tangential
                            && root.r - root.error <= a + 1e-9 * a
                            && root.r + root.error >= a + d - 1e-9 * a
                            && root.error <= 2.0 * d + 1e-5 * a;
                        if !covers {
                            return Err(format!(
                                "{root:?} for the unresolvable pair {a}, {}",
                                a + d
                            ));
                        }
                        rest = tail;
                    }
                }
            }
        }
    }
    if rest.is_empty() {
        Ok(())
    } else {
        Err(format!("extra roots {rest:?}"))
    }
}

/// Up to four planted features, at least 6 mm apart, in [3, 230] mm, and
/// with `far` one more in [300, 90 000] mm.
fn any_case() -> impl Strategy<Value = Case> {
    (
        (-60.0f64..60.0, -60.0f64..60.0, 10.0f64..40.0),
        (0.0f64..std::f64::consts::TAU, 35.0f64..90.0, 10.0f64..40.0),
        (4.0f64..12.0, 0.0f64..std::f64::consts::TAU, 4.0f64..12.0),
        (0.0f64..std::f64::consts::TAU, 0.0f64..0.5, 0.2f64..2.0),
        (0.3f64..2.0, 0.3f64..3.0),
        proptest::collection::btree_set(0u32..38, 1..5),
        proptest::collection::vec((0u8..3, -6.5f64..-2.0), 5),
        (any::<bool>(), 300.0f64..90_000.0),
    )
        .prop_map(
            |(o1, (bearing, distance, r2), index, angle, (amplitude, width), slots, kinds, far)| {
                let (x1, y1, _) = o1;
                let o2 = (
                    x1 + distance * bearing.cos(),
                    y1 + distance * bearing.sin(),
                    r2,
                );
                let mut planted: Vec<Planted> = slots
                    .iter()
                    .zip(&kinds)
                    .map(|(slot, &(kind, log_d))| {
                        let a = 3.0 + 6.0 * f64::from(*slot) + 0.37;
                        match kind {
                            0 => Planted::Simple(a),
                            1 => Planted::Double(a),
                            _ => Planted::Pair(a, 10f64.powf(log_d)),
                        }
                    })
                    .collect();
                if far.0 {
                    planted.push(Planted::Simple(far.1));
                }
                Case {
                    o1,
                    o2,
                    index_radius: index.0,
                    index_angle: index.1,
                    thumb_radius: index.2,
                    angle,
                    amplitude,
                    width,
                    planted,
                }
            },
        )
}

const RANGES: [[f64; 2]; 4] = [[1.0, 240.0], [1.0, 24_000.0], [1.0, 1e5], [0.25, 1e5]];

fn search(case: &Case, k: usize, [lo, hi]: [f64; 2]) -> Roots<64> {
    let num = |r: f64| case.at(r).1[k];
    let den = |r: f64| case.at(r).0;
    Roots::<64>::of_ratio(&num, &den, lo, hi, &RootOptions::default()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Every planted root, with its kind, at any of the ranges, and nothing
    /// else; each within its reported error bound (plus the shift the
    /// inputs' own rounding allows).
    #[test]
    fn planted_roots_are_recovered_with_their_kind_at_any_range(
        case in any_case(), k in 0usize..3, range in 0usize..4,
    ) {
        prop_assume!(case.residual_follows_g(k));
        let [lo, hi] = RANGES[range];
        let found = search(&case, k, [lo, hi]);
        let features = case.features(lo, hi);
        // A planted zero of the numerator on a zero of the denominator is
        // no root of the ratio (its limit there is finite): the draw cannot
        // be checked (one came within 1e-8 mm at 159 mm).
        prop_assume!(features.iter().all(|f| {
            let a = match *f {
                Planted::Simple(a) | Planted::Double(a) | Planted::Pair(a, _) => a,
            };
            found.poles().iter().all(|p| (p - a).abs() > 1e-6 * a.max(1.0))
        }));
        if let Err(why) = matches(&case, k, found.roots(), &features) {
            return Err(TestCaseError::fail(format!("{why}\nfound {:?}\nplanted {features:?}\npoles {:?}", found.roots(), found.poles())));
        }
    }

    /// The roots inside [1, 240] are the same bits whether the search covers
    /// [1, 240] or [1, 100 000].
    #[test]
    fn a_wider_range_finds_the_same_roots_inside_the_narrow_one(case in any_case(), k in 0usize..3) {
        prop_assume!(case.residual_follows_g(k));
        let narrow = search(&case, k, [1.0, 240.0]);
        let wide = search(&case, k, [1.0, 1e5]);
        let inside: Vec<_> = wide.roots().iter().filter(|r| r.r < 240.0).copied().collect();
        prop_assert_eq!(narrow.roots(), &inside[..]);
    }
}

/// The smallest pair separation that [`Case::pair_is_resolvable`] calls
/// resolvable (the residual midway at least four times its rounding bound),
/// over 200 deterministic planted configurations, for docs/circles.md:
/// `cargo test -p handctl-tests --test circle_roots resolution -- --ignored --nocapture`.
#[test]
#[ignore = "prints the resolution figures of docs/circles.md"]
fn resolution_of_the_planted_configurations() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut separations = Vec::new();
    for _ in 0..200 {
        let case = any_case().new_tree(&mut runner).unwrap().current();
        if !case.residual_follows_g(0) {
            continue;
        }
        let a = 100.37;
        let (mut lo, mut hi) = (-10.0f64, 0.0f64);
        for _ in 0..40 {
            let m = 0.5 * (lo + hi);
            let d = 10f64.powf(m);
            let mut pair = case.clone();
            pair.planted = vec![Planted::Pair(a, d)];
            if pair.pair_is_resolvable(0, a, d) == Some(true) {
                hi = m;
            } else {
                lo = m;
            }
        }
        separations.push(10f64.powf(hi));
    }
    separations.sort_by(f64::total_cmp);
    let at = |q: f64| separations[((separations.len() - 1) as f64 * q) as usize];
    println!(
        "eq. 3, pair at {} mm, {} configurations: resolvable from {:.1e} (smallest), {:.1e} (median), {:.1e} (90th percentile), {:.1e} mm (largest)",
        100.37,
        separations.len(),
        at(0.0),
        at(0.5),
        at(0.9),
        at(1.0)
    );
}
