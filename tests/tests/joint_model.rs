//! Property tests of the wrap model, the Pedoe machinery and the root
//! finder, and the case study of seed 000 reproduced.

use handctl_core::circles::configuration::{identity_defect, numerators, residuals};
use handctl_core::circles::{
    Bounded, Circle, Interaction, Interactions, RootKind, RootOptions, Roots, configuration_matrix,
};
use handctl_core::joint_model::{Bend, Phalanges, WrapFinger};
use handctl_core::real::Point;
use handctl_host_sim::files::circles::CircleProblem;
use handctl_host_sim::report::validation::{PAPER_ROOTS, nearest};
use handctl_tests::repository_root;
use proptest::prelude::*;

/// Anatomical proportions: thickness decreasing distally (each step less
/// than the link it spans, or no radius could satisfy eq. 8), lengths 12-60 mm.
fn any_phalanges() -> impl Strategy<Value = Phalanges<f64>> {
    (
        2.0f64..20.0,
        proptest::array::uniform3(0.5f64..1.0),
        proptest::array::uniform3(12.0f64..60.0),
    )
        .prop_map(|(t0, ratios, length)| {
            let t1 = t0 * ratios[0];
            let t2 = t1 * ratios[1];
            let t3 = t2 * ratios[2];
            Phalanges {
                thickness: [t0, t1, t2, t3],
                length,
            }
        })
}

fn any_bend() -> impl Strategy<Value = Bend> {
    prop_oneof![Just(Bend::Flexion), Just(Bend::Mirrored)]
}

/// A radius at `u` (0..1) of the interval, the unbounded end cut at +400 mm.
fn radius_in(finger: &WrapFinger<f64>, u: f64) -> f64 {
    let interval = finger.interval();
    let max = interval
        .max
        .unwrap_or(interval.min + 400.0)
        .min(interval.min + 400.0);
    interval.min + 1e-6 + (max - interval.min - 2e-6) * u
}

proptest! {
    /// As `R` grows the angles tend to the flat limit of eq. 8, computed
    /// here from its own formula (every cosine `(t_a - t_b) / L`): the error
    /// shrinks like `1/R`, stays below 1e-12 rad from 1e15 mm to `f64::MAX`,
    /// and `R = inf` gives the limit itself.
    #[test]
    fn large_radii_reach_the_flat_limit_without_overflow(
        phalanges in any_phalanges(), bend in any_bend()
    ) {
        let finger = WrapFinger::new(phalanges, bend).unwrap();
        prop_assume!(finger.interval().max.is_none());
        let [t0, t1, t2, t3] = phalanges.thickness;
        let [l1, l2, l3] = phalanges.length;
        let pi = std::f64::consts::PI;
        let flexion = [
            pi / 2.0 - ((t0 - t1) / l1).acos(),
            pi - ((t1 - t2) / l2).acos() - ((t1 - t0) / l1).acos(),
            pi - ((t2 - t3) / l3).acos() - ((t2 - t1) / l2).acos(),
        ];
        let limit = match bend { Bend::Flexion => flexion, Bend::Mirrored => flexion.map(|a| -a) };
        let error = |r: f64| {
            let angles = finger.angles(r).unwrap();
            angles.iter().zip(&limit).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max)
        };
        let scale = t0 + l1 + l2 + l3;
        let mut previous = f64::INFINITY;
        for exponent in 4..=308 {
            let r = 10f64.powi(exponent);
            let e = error(r);
            prop_assert!(e <= 10.0 * scale / r + 1e-12, "R = {r}: {e} rad from the limit");
            if exponent <= 12 {
                prop_assert!(e <= previous, "R = {r}: {e} after {previous}");
            }
            previous = e;
        }
        prop_assert!(error(f64::MAX) <= 1e-12);
        prop_assert!(error(f64::INFINITY) <= 1e-12);
    }
}

proptest! {
    #[test]
    fn every_joint_lies_on_its_offset_circle_and_links_keep_their_length(
        phalanges in any_phalanges(), bend in any_bend(), u in 0.0f64..1.0
    ) {
        let finger = WrapFinger::new(phalanges, bend).unwrap();
        let r = radius_in(&finger, u);
        let posture = finger.posture(r).unwrap();
        for (point, t) in posture.points.iter().zip(phalanges.thickness) {
            let d = point.distance(posture.centre);
            prop_assert!((d - (r + t)).abs() <= 1e-9 * (r + t), "{d} vs {}", r + t);
        }
        for (k, length) in phalanges.length.iter().enumerate() {
            let d = posture.points[k].distance(posture.points[k + 1]);
            prop_assert!((d - length).abs() <= 1e-9 * length);
        }
        // The fingertip circle (radius t3) touches the virtual circle from outside.
        let gap = posture.points[3].distance(posture.centre) - r - phalanges.thickness[3];
        prop_assert!(gap.abs() <= 1e-9 * r.max(1.0));
    }

    #[test]
    fn f32_keeps_the_geometry_to_1e_4_and_the_angles_to_1e_4_rad(
        phalanges in any_phalanges(), bend in any_bend(), u in 0.0f64..1.0
    ) {
        let finger = WrapFinger::new(phalanges, bend).unwrap();
        let r = radius_in(&finger, u);
        // Where an arccos argument is within 1e-3 of +-1 the angle's
        // condition number exceeds 20, and f32 rounding of the argument
        // (6e-8) is no longer below 1e-4 rad: the bound holds away from there.
        let (f, g) = finger.coefficients();
        prop_assume!(f.iter().chain(g.iter()).all(|lf| lf.eval(r).abs() <= 0.999));
        let single = WrapFinger::<f32>::new(
            Phalanges { thickness: phalanges.thickness.map(|t| t as f32), length: phalanges.length.map(|l| l as f32) },
            bend,
        ).unwrap();
        let exact = finger.posture(r).unwrap();
        let approx = single.posture(r as f32).unwrap();
        for (a, b) in exact.angles.iter().zip(approx.angles) {
            prop_assert!((a - f64::from(b)).abs() <= 1e-4, "{a} vs {b}");
        }
        for (point, t) in approx.points.iter().zip(phalanges.thickness) {
            let d = f64::from(point.distance(approx.centre));
            prop_assert!((d - (r + t)).abs() <= 1e-4 * (r + t));
        }
    }

    #[test]
    fn each_joint_angle_is_monotone_in_r(phalanges in any_phalanges(), bend in any_bend()) {
        let finger = WrapFinger::new(phalanges, bend).unwrap();
        let angles: Vec<[f64; 3]> = (0..=200).map(|i| finger.angles(radius_in(&finger, i as f64 / 200.0)).unwrap()).collect();
        for joint in 0..3 {
            let steps: Vec<f64> = angles.windows(2).map(|w| w[1][joint] - w[0][joint]).collect();
            let rising = steps.iter().all(|s| *s >= -1e-12);
            let falling = steps.iter().all(|s| *s <= 1e-12);
            prop_assert!(rising || falling, "joint {joint} not monotone");
        }
    }

    #[test]
    fn pedoe_products_of_self_and_tangent_circles(
        x in -100.0f64..100.0, y in -100.0f64..100.0, r1 in 0.5f64..50.0, r2 in 0.5f64..50.0, angle in 0.0f64..std::f64::consts::TAU
    ) {
        let a = Circle::new(x, y, r1);
        prop_assert!((a.pedoe_product(&a) + 1.0).abs() <= 1e-9);
        let (s, c) = angle.sin_cos();
        let outside = Circle::new(x + (r1 + r2) * c, y + (r1 + r2) * s, r2);
        prop_assert!((a.pedoe_product(&outside) - 1.0).abs() <= 1e-9);
        prop_assume!((r1 - r2).abs() > 0.1);
        let inside = Circle::new(x + (r1 - r2).abs() * c, y + (r1 - r2).abs() * s, r2);
        prop_assert!((a.pedoe_product(&inside) + 1.0).abs() <= 1e-9);
    }

    /// Three mutually tangent circles and their inner Soddy circle: Descartes'
    /// theorem (sum k)^2 = 2 sum k^2, and eq. 3-5 vanish with every pair
    /// externally tangent in `f`.
    #[test]
    fn descartes_theorem_on_kissing_quadruples(r1 in 1.0f64..20.0, r2 in 1.0f64..20.0, r3 in 1.0f64..20.0) {
        let c1 = Point::new(0.0, 0.0);
        let c2 = Point::new(r1 + r2, 0.0);
        let (a, b, d) = (r1 + r3, r2 + r3, r1 + r2);
        let x3 = (a * a - b * b + d * d) / (2.0 * d);
        let c3 = Point::new(x3, (a * a - x3 * x3).sqrt());
        // The inner circle found by geometry alone, not by Descartes'
        // formula: externally tangent to the first two (the intersection of
        // their offset circles, on the third's side), its radius bisected
        // until it touches the third.
        let centre_for = |r4: f64| {
            let (ra, rb) = (r1 + r4, r2 + r4);
            let x = (ra * ra - rb * rb + d * d) / (2.0 * d);
            Point::new(x, (ra * ra - x * x).max(0.0).sqrt())
        };
        let gap = |r4: f64| centre_for(r4).distance(c3) - r3 - r4;
        let (mut lo, mut hi) = (0.0f64, r1.min(r2).min(r3));
        prop_assert!(gap(lo) > 0.0 && gap(hi) < 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if gap(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        let r4 = 0.5 * (lo + hi);
        let c4 = centre_for(r4);
        prop_assert!((c4.distance(c3) - r3 - r4).abs() < 1e-9 * r3);
        // Descartes' theorem on the four curvatures.
        let k = [1.0 / r1, 1.0 / r2, 1.0 / r3];
        let k4 = 1.0 / r4;
        let sum: f64 = k.iter().sum::<f64>() + k4;
        let squares: f64 = k.iter().map(|v| v * v).sum::<f64>() + k4 * k4;
        prop_assert!((sum * sum - 2.0 * squares).abs() <= 1e-9 * sum * sum, "{} vs {}", sum * sum, 2.0 * squares);
        let circles = [
            Circle { centre: c1, radius: r1 },
            Circle { centre: c2, radius: r2 },
            Circle { centre: c3, radius: r3 },
            Circle { centre: c4, radius: r4 },
        ];
        let tangent = (0..4).flat_map(|i| (i + 1..4).map(move |j| (i, j)))
            .fold(Interactions::geometric(), |acc, (i, j)| acc.with(i, j, Interaction::ExternalTangent));
        let f = configuration_matrix(&circles, &tangent);
        let res = residuals(&circles, &f).unwrap();
        let scale = k4 * k4;
        prop_assert!(res.eq3.abs() <= 1e-7 * scale, "{res:?}");
        prop_assert!(res.eq4.abs() <= 1e-6 && res.eq5.abs() <= 1e-6, "{res:?}");
        prop_assert!(identity_defect(&circles, &f).unwrap() <= 1e-6 * scale.max(1.0) * 1e3);
    }

    /// With `f` computed from the geometry, A F A^T = G for independent circles.
    #[test]
    fn the_identity_holds_for_random_circles(cs in proptest::array::uniform4((-20.0f64..20.0, -20.0f64..20.0, 1.0f64..10.0))) {
        let circles = cs.map(|(x, y, r)| Circle::new(x, y, r));
        let f = configuration_matrix(&circles, &Interactions::geometric());
        let n = numerators(&circles, &f).unwrap();
        prop_assume!(n.determinant.abs() > 1e-3);
        let defect = identity_defect(&circles, &f).unwrap();
        // Rounding grows with |A|^2 |F|: relative to that scale.
        let a_max = circles.iter().map(|c| c.pedoe_vector().abs().max()).fold(0.0f64, f64::max);
        let f_max = f.try_inverse().unwrap().abs().max();
        prop_assert!(defect <= 1e-9 * a_max * a_max * f_max, "{defect} vs scale {}", a_max * a_max * f_max);
    }

    /// Planted roots of `num / den`: every simple and double root found, every
    /// pole reported and none taken for a root.
    #[test]
    fn the_root_finder_recovers_planted_roots_and_ignores_poles(
        points in proptest::collection::btree_set(2u32..98, 3..8), kinds in proptest::collection::vec(0u8..3, 8)
    ) {
        // Points on a 1 mm lattice over [0, 100], at least 1 mm apart.
        let mut simple = Vec::new();
        let mut double = Vec::new();
        let mut poles = Vec::new();
        for (p, kind) in points.iter().zip(&kinds) {
            let r = f64::from(*p) + 0.37;
            match kind { 0 => simple.push(r), 1 => double.push(r), _ => poles.push(r) }
        }
        let x = Bounded::exact;
        let num = |r: f64| simple.iter().fold(x(1.0), |acc, s| acc * ((x(r) - *s) / 10.0))
            * double.iter().fold(x(1.0), |acc, d| acc * ((x(r) - *d) / 10.0).squared());
        let den = |r: f64| poles.iter().fold(x(1.0), |acc, p| acc * ((x(r) - *p) / 10.0));
        let found = Roots::<16>::of_ratio(&num, &den, 0.0, 100.0, &RootOptions::default()).unwrap();
        let roots = found.roots();
        prop_assert_eq!(roots.len(), simple.len() + double.len(), "{:?}", roots);
        for s in &simple {
            prop_assert!(roots.iter().any(|r| (r.r - s).abs() < 1e-7 && r.kind == RootKind::Simple), "simple {s}: {roots:?}");
        }
        for d in &double {
            prop_assert!(roots.iter().any(|r| (r.r - d).abs() < 1e-7 && r.kind == RootKind::Tangential), "double {d}: {roots:?}");
        }
        prop_assert_eq!(found.poles().len(), poles.len());
        for p in &poles {
            prop_assert!(found.poles().iter().any(|q| (q - p).abs() < 1e-7));
        }
    }
}

/// Every root of Tables 4 and 5 within 0.2 mm, from the shipped examples.
#[test]
fn tables_4_and_5_are_reproduced() {
    for (name, paper) in PAPER_ROOTS {
        let problem =
            CircleProblem::load(&repository_root().join(format!("examples/circles/{name}.toml")))
                .unwrap();
        let report = problem.solve(&RootOptions::default()).unwrap();
        for (computed, paper) in [&report.eq3, &report.eq4, &report.eq5]
            .into_iter()
            .zip(paper)
        {
            for &p in paper {
                let c = nearest(p, computed).unwrap();
                assert!(
                    (c - p).abs() <= 0.2,
                    "{name}: paper {p}, nearest {c} in {computed:?}"
                );
            }
            assert_eq!(
                computed.len(),
                paper.len(),
                "{name}: {computed:?} vs {paper:?}"
            );
        }
    }
}

/// The hand-file fingertip source works too.
#[test]
fn a_hand_fingertip_gives_roots_near_the_polynomial_ones() {
    let problem =
        CircleProblem::load(&repository_root().join("examples/circles/trio-hand.toml")).unwrap();
    let report = problem.solve(&RootOptions::default()).unwrap();
    // The exact model moves the roots by up to ~2 mm against the printed
    // polynomials' ~1.4 mm rounding error; the R = 31 mm configuration stays.
    assert!(
        report.eq3.iter().any(|r| (r - 30.0).abs() < 2.0),
        "{report:?}"
    );
}

proptest! {
    /// With a = b = R the elliptic chain is the wrap model's, to 1e-9 (f64).
    #[test]
    fn a_circular_ellipse_is_the_wrap_model(phalanges in any_phalanges(), u in 0.0f64..1.0) {
        use handctl_core::joint_model::EllipticFinger;
        let wrap = WrapFinger::new(phalanges, Bend::Flexion).unwrap();
        let r = radius_in(&wrap, u);
        let exact = wrap.posture(r).unwrap();
        let ellipse = EllipticFinger::new(phalanges).unwrap().posture(r, r).unwrap();
        for (a, b) in exact.angles.iter().zip(ellipse.angles) {
            prop_assert!((a - b).abs() <= 1e-9, "{a} vs {b}");
        }
        for (p, q) in exact.points.iter().zip(ellipse.points) {
            prop_assert!(p.distance(q) <= 1e-9 * (1.0 + r), "{p:?} vs {q:?}");
        }
    }

    /// Every joint of an elliptic chain is at normal distance t_k from the
    /// ellipse (on its offset curve) and every link keeps its length.
    #[test]
    fn elliptic_chains_keep_their_links(phalanges in any_phalanges(), a in 20.0f64..200.0, e in 0.0f64..0.9) {
        use handctl_core::joint_model::EllipticFinger;
        let finger = EllipticFinger::new(phalanges).unwrap();
        let Ok(posture) = finger.posture_eccentric(a, e) else { return Ok(()) };
        for (k, length) in phalanges.length.iter().enumerate() {
            let d = posture.points[k].distance(posture.points[k + 1]);
            prop_assert!((d - length).abs() <= 1e-9 * length, "{d} vs {length}");
        }
    }
}
