fn main() {
    let path = std::env::args().nth(1).unwrap();
    let mut s = handctl_host_sim::grasp::scenario::GraspScenario::load(std::path::Path::new(&path))
        .unwrap();
    if let Some(n) = std::env::args().nth(2) {
        s.noise_counts_rms = n.parse().unwrap();
    }
    let mut config = handctl_core::controller::ControllerConfig::default();
    if std::env::var("NOSTUCK").is_ok() {
        config.limits.stuck_samples = u16::MAX;
    }
    if let (Some(a), Some(b)) = (std::env::args().nth(3), std::env::args().nth(4)) {
        config.grasp.as_mut().unwrap().smoothing = handctl_core::acquisition::AlphaBeta {
            alpha: a.parse().unwrap(),
            beta: b.parse().unwrap(),
        };
    }
    if let Some(c) = std::env::args().nth(5) {
        s.unknown_name = c.clone();
        s.unknown = if c == "case-2" {
            handctl_core::grasp::tracking::CASE_2
        } else {
            handctl_core::grasp::tracking::CASE_1
        };
    }
    let mut target = handctl_host_sim::target::inproc::InProcess::new(config);
    let r = handctl_host_sim::grasp::run::run_scenario(&s, &mut target, None).unwrap();
    let mut r2 = r.clone();
    r2.per_step.clear();
    println!(
        "dim {:.3} pos {:.3} ori {:.3} (rms {:.3}) joints {:.3} held {} misses {:?}",
        r.dimension_error_mm,
        r.worst_position_mm,
        r.worst_orientation_deg,
        r.rms_orientation_deg,
        r.worst_joints_deg,
        r.held_steps,
        r.misses
    );
    if std::env::var("SERIES").is_ok() {
        for e in r.per_step.iter().step_by(8) {
            println!(
                "{:.2} pos {:.3} ori {:.3} joints {:.3} {}",
                e.t_s, e.position_mm, e.orientation_deg, e.joints_deg, e.held
            );
        }
    }
}
