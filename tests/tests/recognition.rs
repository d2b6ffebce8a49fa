//! Grasp recognition (seed 004): the worked examples of section 2.5 and
//! the image-sequence results of section 3.3 to 3 decimals, the membership
//! index's properties, the search against a brute-force oracle, and the
//! mixing rules.

use handctl_core::recognition::{
    Configuration, MAX_FINGERS, PowerGrasp, RealFinger, best_configurations, classify_power,
    finger_membership, grasp_cohesive_index, membership,
};
use nalgebra::Vector3;
use proptest::prelude::*;

fn unit(angle_deg: f64) -> Vector3<f64> {
    // Angle from the vertical (+y), in the xy plane.
    let a = angle_deg.to_radians();
    Vector3::new(a.sin(), a.cos(), 0.0)
}

/// Thumb (1) pushing down the vertical, fingers 2 and 3 at +-theta from
/// the upward vertical (Fig. 8, 9): unit forces.
fn three_fingers(theta_deg: f64) -> [RealFinger<f64>; 3] {
    [
        RealFinger::single(1, -unit(0.0)),
        RealFinger::single(2, unit(theta_deg)),
        RealFinger::single(3, unit(-theta_deg)),
    ]
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

#[test]
fn example_1_prismatic_object() {
    let (best, second) = best_configurations(&three_fingers(0.0)).unwrap();
    assert_eq!(best.configuration.to_string(), "{(1)(23)}");
    assert_eq!(round3(best.c_eff), 0.707);
    let second = second.unwrap();
    assert_eq!(second.configuration.to_string(), "{(1)(2)(3)}");
    assert_eq!(round3(second.c_eff), 0.550);
}

#[test]
fn example_2_elliptic_object() {
    let fingers = three_fingers(30.0);
    assert_eq!(round3(finger_membership(&fingers[0], &fingers[1])), 0.067);
    assert_eq!(round3(finger_membership(&fingers[1], &fingers[2])), 0.750);
    let (best, _) = best_configurations(&fingers).unwrap();
    assert_eq!(best.configuration.to_string(), "{(1)(23)}");
    assert_eq!(round3(best.c_eff), 0.612);
    let fingers = three_fingers(50.0);
    assert_eq!(round3(finger_membership(&fingers[1], &fingers[2])), 0.413);
    let (best, _) = best_configurations(&fingers).unwrap();
    assert_eq!(best.configuration.to_string(), "{(1)(2)(3)}");
    assert_eq!(round3(best.c_eff), 0.550);
}

#[test]
fn the_mixing_rule_example() {
    // Fig. 10: the index touches with two phalanges, each at theta = 30
    // degrees to the thumb's opposition: m = 1/2 (0.07^2 + 0.07) = 0.0375
    // with the text's rounded 0.07; 0.0357 with the exact 0.067.
    let thumb = RealFinger::single(1, -unit(0.0));
    let index = RealFinger {
        id: 2,
        forces: [unit(30.0), unit(-30.0), unit(0.0)],
        count: 2,
    };
    let m = finger_membership(&thumb, &index);
    let m1 = membership(&thumb.forces[0], &index.forces[0]);
    let m2 = membership(&thumb.forces[0], &index.forces[1]);
    // Each contact alone: the seed's 0.067 (which its text rounds to 0.07).
    assert_eq!(round3(m1), 0.067);
    assert_eq!(round3(m2), 0.067);
    // The rule of section 2.5.2 for two contacts of equal membership, and
    // the figure it gives: 0.0357, the text's 0.0375 with 0.07 for 0.067.
    assert!((m - 0.5 * (m1 * m1 + m1)).abs() < 1e-12);
    assert_eq!(round3(m), 0.036);
    assert!((m - 0.0375).abs() < 0.002, "{m}");
}

#[test]
fn the_image_sequence_results_are_classified_as_the_seed_says() {
    assert_eq!(classify_power(0.356, 0.0).0, PowerGrasp::Spherical);
    assert_eq!(classify_power(0.508, 23.0).0, PowerGrasp::Cylindrical);
    assert_eq!(classify_power(0.527, 77.0).0, PowerGrasp::CoalHammerType2);
    assert_eq!(classify_power(0.666, 0.0).0, PowerGrasp::CoalHammerType1);
}

/// Every partition into 1-3 blocks, by recursion on a vector (the oracle).
fn all_partitions(n: usize) -> Vec<Vec<u8>> {
    fn go(k: usize, n: usize, current: &mut Vec<u8>, out: &mut Vec<Vec<u8>>) {
        if k == n {
            out.push(current.clone());
            return;
        }
        let used = current.iter().copied().max().map_or(0, |m| m + 1);
        for b in 0..=used.min(2) {
            current.push(b);
            go(k + 1, n, current, out);
            current.pop();
        }
    }
    let mut out = Vec::new();
    go(0, n, &mut Vec::new(), &mut out);
    out
}

fn any_finger(id: u8) -> impl Strategy<Value = RealFinger<f64>> {
    (
        proptest::array::uniform3(proptest::array::uniform3(-1.0f64..1.0)),
        1u8..=3,
    )
        .prop_map(move |(f, count)| RealFinger {
            id,
            forces: f.map(|v| Vector3::new(v[0], v[1], v[2] + 1e-3)),
            count,
        })
}

fn any_hand() -> impl Strategy<Value = Vec<RealFinger<f64>>> {
    (1usize..=MAX_FINGERS).prop_flat_map(|n| (0..n as u8).map(any_finger).collect::<Vec<_>>())
}

proptest! {
    #[test]
    fn membership_is_a_symmetric_index_in_0_1(a in any_finger(1), b in any_finger(2)) {
        let (ab, ba) = (finger_membership(&a, &b), finger_membership(&b, &a));
        prop_assert!((0.0..=1.0).contains(&ab));
        prop_assert!((ab - ba).abs() < 1e-12);
        prop_assert!((membership(&a.forces[0], &a.forces[0]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_general_mixing_rule_is_section_2_5_2_for_a_single_contact(a in any_finger(1), b in any_finger(2)) {
        let single = RealFinger { count: 1, ..a };
        let contacts = &b.forces[..usize::from(b.count)];
        let m: Vec<f64> = contacts.iter().map(|f| membership(&single.forces[0], f)).collect();
        let rule = 0.5 * (m.iter().product::<f64>() + m.iter().copied().fold(0.0, f64::max));
        prop_assert!((finger_membership(&single, &b) - rule).abs() < 1e-12);
    }

    #[test]
    fn the_search_equals_a_brute_force_oracle(hand in any_hand()) {
        let n = hand.len();
        let (best, _) = best_configurations(&hand).unwrap();
        let mut m = [[0.0; MAX_FINGERS]; MAX_FINGERS];
        for i in 0..n {
            for j in 0..n {
                m[i][j] = finger_membership(&hand[i], &hand[j]);
            }
        }
        let oracle = all_partitions(n)
            .into_iter()
            .map(|p| {
                let mut block = [0u8; MAX_FINGERS];
                block[..n].copy_from_slice(&p);
                let configuration = Configuration { block, fingers: n as u8, ids: [0, 1, 2, 3, 4, 5] };
                grasp_cohesive_index(&m, &configuration)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        prop_assert!((best.c_eff - oracle).abs() < 1e-12, "{} vs {oracle}", best.c_eff);
    }

    #[test]
    fn c_eff_does_not_depend_on_the_fingers_order(hand in any_hand(), seed in any::<u64>()) {
        let mut shuffled = hand.clone();
        let mut s = seed;
        for i in (1..shuffled.len()).rev() {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            shuffled.swap(i, (s >> 33) as usize % (i + 1));
        }
        let (a, _) = best_configurations(&hand).unwrap();
        let (b, _) = best_configurations(&shuffled).unwrap();
        prop_assert!((a.c_eff - b.c_eff).abs() < 1e-12);
    }
}

#[test]
fn the_shipped_example_files_give_the_seeds_figures() {
    use handctl_host_sim::runs::recognize::recognize;
    let root = handctl_tests::repository_root().join("examples/grasps");
    for (file, config, c_eff, runner_up) in [
        ("example-1.toml", "{(1)(23)}", 0.707, Some(0.550)),
        ("example-2a.toml", "{(1)(23)}", 0.612, None),
        ("example-2b.toml", "{(1)(2)(3)}", 0.550, None),
    ] {
        let r = recognize(&root.join(file)).unwrap();
        assert_eq!(r.best.config, config, "{file}");
        assert_eq!(round3(r.best.c_eff), c_eff, "{file}");
        if let Some(v) = runner_up {
            assert_eq!(round3(r.runner_up.unwrap().c_eff), v);
        }
        assert!(!r.volar);
        assert!(
            r.oppositions.iter().all(|o| o.starts_with("pad: ")),
            "{:?}",
            r.oppositions
        );
        assert!(r.oppositions[0].starts_with("pad: (1) vs"));
        // Fingertips against parallel faces (example 1) or nearly so.
        assert!(r.class.starts_with("fingertip"), "{file}: {}", r.class);
    }
}

/// A contact on a cylinder of radius 20 mm about z, at `angle_deg` and
/// height `z`, the object's normal radial.
fn radial(
    finger: u8,
    segment: u8,
    angle_deg: f64,
    z: f64,
) -> handctl_core::recognition::Contact<f64> {
    let (s, c) = angle_deg.to_radians().sin_cos();
    let n = Vector3::new(c, s, 0.0);
    handctl_core::recognition::Contact {
        finger,
        point: n * 20.0 + Vector3::z() * z,
        normal: n,
        force: None,
        segment,
    }
}

#[test]
fn the_taxonomy_tells_the_branches_apart() {
    use handctl_core::recognition::{Contact, ContactWeb, GraspClass, PowerGrasp, classify};
    let contact = |finger: u8, segment: u8, angle_deg: f64| radial(finger, segment, angle_deg, 0.0);
    let class_of = |contacts: &[Contact<f64>], thumb: f64| {
        let web = ContactWeb::new(contacts).unwrap();
        let (best, _) = best_configurations(web.fingers()).unwrap();
        classify(&web, best.c_eff, thumb).class
    };
    // Fingertips around a disc: their normals meet at its centre.
    let disc = [
        contact(1, 0, 90.0),
        contact(2, 0, 210.0),
        contact(3, 0, 330.0),
    ];
    assert_eq!(class_of(&disc, 0.0), GraspClass::FingertipCircular);
    // Fingertips on two parallel faces of a prism.
    let face = |finger: u8, x: f64, side: f64| Contact {
        finger,
        point: Vector3::new(x, 20.0 * side, 0.0),
        normal: Vector3::new(0.0, side, 0.0),
        force: None,
        segment: 0,
    };
    let prism = [face(1, 0.0, 1.0), face(2, -15.0, -1.0), face(3, 15.0, -1.0)];
    assert_eq!(class_of(&prism, 0.0), GraspClass::FingertipPrismatic);
    // The thumb against the side of the index: a lateral pinch.
    let key = [contact(1, 0, 90.0), contact(2, 3, 270.0)];
    assert_eq!(class_of(&key, 0.0), GraspClass::LateralPinch);
    let pinch = [
        contact(1, 0, 90.0),
        contact(2, 1, 270.0),
        contact(3, 0, 250.0),
    ];
    assert_eq!(class_of(&pinch, 0.0), GraspClass::Pinch);
    // With the palm: a power grasp, the thumb's abduction deciding between
    // cylindrical and type-2 coal hammer when C_eff is cylindrical.
    let palm = [
        contact(0, 0, 180.0),
        contact(1, 0, 60.0),
        contact(2, 0, -30.0),
    ];
    assert!(matches!(class_of(&palm, 0.0), GraspClass::Power(_)));
    assert_eq!(
        handctl_core::recognition::classify_power(0.528, 60.0).0,
        PowerGrasp::CoalHammerType2
    );
}

#[test]
fn without_measured_forces_each_finger_pushes_along_the_inward_normal() {
    use handctl_core::recognition::{ContactWeb, WebError};
    // A cylinder about z held by the palm, the thumb and two fingers: each
    // finger's total force 1, split over its contacts, along -normal.
    let at = |finger: u8, angle_deg: f64, z: f64| radial(finger, 0, angle_deg, z);
    let contacts = [
        at(0, 180.0, 0.0),
        at(1, 60.0, 5.0),
        at(2, -20.0, 10.0),
        at(2, 0.0, 10.0),
        at(3, -40.0, -10.0),
    ];
    let web = ContactWeb::new(&contacts).unwrap();
    assert!(web.volar());
    let index = web.fingers().iter().find(|f| f.id == 2).unwrap();
    assert_eq!(index.count, 2);
    let total: f64 = index.forces[..2].iter().map(|f| f.norm()).sum();
    assert!(total <= 1.0 + 1e-12, "split over the contacts: {total}");
    // Bad input is a typed error, never a panic.
    let mut bad = contacts;
    bad[1].normal = Vector3::zeros();
    assert_eq!(ContactWeb::new(&bad), Err(WebError::NotFinite(1)));
    bad[1] = at(9, 0.0, 0.0);
    assert_eq!(ContactWeb::new(&bad), Err(WebError::UnknownFinger(9)));
    let four = [at(2, 0.0, 0.0); 4];
    assert_eq!(ContactWeb::new(&four), Err(WebError::TooManyOnFinger(2)));
}

/// The target on the synthetic grasps: at least 95 % right for
/// every power-grasp class (docs/validation.md has the whole matrices).
#[test]
fn synthetic_power_grasps_are_recognised() {
    use handctl_host_sim::files::wrap_hand::WrapHand;
    use handctl_host_sim::report::recognition_synth::confusion;
    let hand = WrapHand::load(&handctl_tests::repository_root().join("hands/wrap/case-study.toml"))
        .unwrap();
    let m = confusion(&hand, 100, 7, 1.0, 5.0);
    for (k, row) in m.iter().enumerate().take(4) {
        let total: usize = row.iter().sum();
        assert!(row[k] * 100 >= 95 * total, "class {k}: {row:?}");
    }
}

/// Contacts with measured forces, one to three per finger of up to five.
fn any_contacts() -> impl Strategy<Value = Vec<handctl_core::recognition::Contact<f64>>> {
    let contact = (
        1u8..=5,
        proptest::array::uniform3(-50.0f64..50.0),
        proptest::array::uniform3(-1.0f64..1.0),
        proptest::array::uniform3(-1.0f64..1.0),
    );
    proptest::collection::vec(contact, 2..=8).prop_map(|raw| {
        let mut per_finger = [0u8; 6];
        raw.into_iter()
            .filter(|(finger, ..)| {
                per_finger[usize::from(*finger)] += 1;
                per_finger[usize::from(*finger)] <= 3
            })
            .map(|(finger, p, n, f)| handctl_core::recognition::Contact {
                finger,
                point: Vector3::from(p),
                normal: Vector3::new(n[0], n[1], n[2] + 1.5),
                force: Some(Vector3::new(f[0], f[1], f[2] + 1e-3)),
                segment: 0,
            })
            .collect()
    })
}

fn recognised(contacts: &[handctl_core::recognition::Contact<f64>], scale: f64) -> (String, f64) {
    let scaled: Vec<_> = contacts
        .iter()
        .map(|c| handctl_core::recognition::Contact {
            force: c.force.map(|f| f * scale),
            ..*c
        })
        .collect();
    let web = handctl_core::recognition::ContactWeb::new(&scaled).unwrap();
    let (best, _) = best_configurations(web.fingers()).unwrap();
    (format!("{:?}", best.configuration), best.c_eff)
}

proptest! {
    /// The model is scale-invariant, and so are the results: forces of
    /// 1e200 or 1e-200 newtons give the partition of the same forces near
    /// unity (by a power of two: exactly the same figures; by a power of
    /// ten, whose products round, the same partition).
    #[test]
    fn huge_and_tiny_forces_give_the_partition_of_unit_ones(
        contacts in any_contacts(),
        power in 70i32..1000,
    ) {
        let unit = recognised(&contacts, 1.0);
        prop_assert_eq!(&recognised(&contacts, 2f64.powi(power)), &unit);
        prop_assert_eq!(&recognised(&contacts, 2f64.powi(-power)), &unit);
        for scale in [1e200, 1e-200] {
            let (partition, c_eff) = recognised(&contacts, scale);
            prop_assert_eq!(&partition, &unit.0);
            prop_assert!((c_eff - unit.1).abs() < 1e-9, "{c_eff} against {}", unit.1);
        }
    }
}
