//! Finds nominal joint angles for a grasp scenario's placement: a grid
//! search over the thumb's four joints and the fingers' flexions for
//! fingertip centres on a circle of the wanted radius (`R + r` for a
//! cylinder), the thumb opposite index and middle; with `--box`, the thumb
//! at the wanted distance across from the two fingers (`l + 2 r`).
//!
//! ```sh
//! cargo run --release -p handctl-host-sim --example grasp_search -- scenarios/grasp/cylinder-rotation.toml 34.6
//! cargo run --release -p handctl-host-sim --example grasp_search -- scenarios/grasp/box-translation.toml 62.8 --box
//! ```
//!
//! Prints the angles (degrees) to put in the scenario's `nominal_q_deg`.
//! The cost prefers joints near the middle of their range.

use nalgebra::Vector3;

/// Centre and radius of the circle through three points (infinite when
/// they are collinear).
fn circumcircle(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> (Vector3<f64>, f64) {
    match handctl_core::grasp::circumcentre([a, b, c]) {
        Some((centre, _)) => (centre, (a - centre).norm()),
        None => (a, f64::INFINITY),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(file), Some(target)) = (args.get(1), args.get(2).and_then(|t| t.parse::<f64>().ok()))
    else {
        eprintln!("usage: grasp_search SCENARIO.toml TARGET_MM [--box]");
        std::process::exit(2);
    };
    let pinch = args.iter().any(|a| a == "--box");
    let scenario = handctl_host_sim::files::grasp::GraspScenario::load(std::path::Path::new(file))
        .unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        });
    let f = scenario.hand.hand.fingers;
    let d = |x: f64| x.to_radians();
    // (cost, thumb, finger q0, finger q2, reached)
    let mut best = (f64::INFINITY, [0.0; 4], 0.0, 0.0, 0.0);
    for fa in (20..=90).step_by(10).map(f64::from) {
        for fb in (10..=90).step_by(10).map(f64::from) {
            let finger = |abduction: f64| [d(fa), d(abduction), d(fb), d(0.7 * fb)];
            let t1 = f[1].fingertip_origin(finger(3.0));
            let t2 = f[2].fingertip_origin(finger(-3.0));
            let mid = (t1 + t2) / 2.0;
            for a in (-90..=30).step_by(5).map(f64::from) {
                for b in (0..=90).step_by(5).map(f64::from) {
                    for c in (0..=90).step_by(10).map(f64::from) {
                        for e in (0..=90).step_by(10).map(f64::from) {
                            let t0 = f[0].fingertip_origin([d(a), d(b), d(c), d(e)]);
                            let (reached, opposite) = if pinch {
                                let g = t0 - mid;
                                let across = (t1 - t2).normalize();
                                (
                                    (g - across * g.dot(&across)).norm(),
                                    g.normalize().dot(&across).abs() < 0.2,
                                )
                            } else {
                                let (centre, r) = circumcircle(t0, t1, t2);
                                let opposite = (centre - mid).dot(&(t0 - mid)) > 0.0
                                    && (t0 - centre).dot(&(mid - centre)) < 0.0;
                                (r, opposite)
                            };
                            if !opposite || (reached - target).abs() > 0.7 {
                                continue;
                            }
                            let spread: f64 = [
                                a / 90.0,
                                b / 90.0 - 0.5,
                                c / 90.0 - 0.5,
                                e / 90.0 - 0.5,
                                fa / 90.0 - 0.5,
                                fb / 90.0 - 0.5,
                            ]
                            .iter()
                            .map(|x| x * x)
                            .sum();
                            if spread < best.0 {
                                best = (spread, [a, b, c, e], fa, fb, reached);
                            }
                        }
                    }
                }
            }
        }
    }
    if best.0.is_infinite() {
        println!("no grasp within 0.7 mm of {target} mm");
        std::process::exit(1);
    }
    let (_, thumb, fa, fb, reached) = best;
    println!(
        "nominal_q_deg = [{thumb:?}, [{fa:.1}, 3.0, {fb:.1}, {:.1}], [{fa:.1}, -3.0, {fb:.1}, {:.1}]]  # reaches {reached:.2} mm",
        0.7 * fb,
        0.7 * fb
    );
}
