use nalgebra::Vector3;
fn circ(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> (Vector3<f64>, f64) {
    let (u, v) = (b - a, c - a);
    let w = u.cross(&v);
    let cc = a
        + (w.cross(&u) * v.norm_squared() + v.cross(&w) * u.norm_squared())
            / (2.0 * w.norm_squared());
    (cc, (a - cc).norm())
}
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let s = handctl_host_sim::grasp::scenario::GraspScenario::load(std::path::Path::new(&args[1]))
        .unwrap();
    let target: f64 = args[2].parse().unwrap();
    let f = s.hand.hand.fingers;
    let d = |x: f64| x.to_radians();
    let mut overall = (f64::INFINITY, [0.0; 4], 0.0, 0.0, 0.0);
    for fa in (20..=90).step_by(10) {
        for fb in (10..=90).step_by(10) {
            let qf = |abd: f64| [d(fa as f64), d(abd), d(fb as f64), d(0.7 * fb as f64)];
            let t1 = f[1].fingertip_origin(qf(3.0));
            let t2 = f[2].fingertip_origin(qf(-3.0));
            let mut best = (f64::INFINITY, [0.0; 4], 0.0);
            for a in (-90..=30).step_by(5) {
                for b in (0..=90).step_by(5) {
                    for c in (0..=90).step_by(10) {
                        for e in (0..=90).step_by(10) {
                            let q = [d(a as f64), d(b as f64), d(c as f64), d(e as f64)];
                            let t0 = f[0].fingertip_origin(q);
                            let (cc, r) = circ(t0, t1, t2);
                            // centre inside the triangle: barycentric
                            let mid = (t1 + t2) / 2.0;
                            let inside = (cc - mid).dot(&(t0 - mid)) > 0.0
                                && (t0 - cc).dot(&(mid - cc)) < 0.0;
                            let spread = [
                                a as f64 / 90.0,
                                b as f64 / 90.0 - 0.5,
                                c as f64 / 90.0 - 0.5,
                                e as f64 / 90.0 - 0.5,
                                fa as f64 / 90.0 - 0.5,
                                fb as f64 / 90.0 - 0.5,
                            ]
                            .iter()
                            .map(|x| x * x)
                            .sum::<f64>();
                            let cost = if (r - target).abs() < 0.7 && inside {
                                spread
                            } else {
                                100.0 + (r - target).abs()
                            };
                            if cost < best.0 {
                                best = (cost, [a as f64, b as f64, c as f64, e as f64], r);
                            }
                        }
                    }
                }
            }
            if best.0 < overall.0 {
                overall = (best.0, best.1, best.2, fa as f64, fb as f64);
            }
        }
    }
    println!(
        "best: fingers q0 {} q2 {}; thumb {:?} circumradius {:.1} cost {:.2}",
        overall.3, overall.4, overall.1, overall.2, overall.0
    );
}
