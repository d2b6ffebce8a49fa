//! Grasp tracking through the controller (seed 003, sections 3 and 4): the
//! three section-4 scenarios against their ground truth (the firmware in
//! QEMU against the in-process core is acceptance.rs'), and the grasp
//! command's refusals, a
//! non-converging step's hold and recovery, and faulty channels.
//!
//! The orientation target (0.5 degree at 1 LSB of noise) is missed:
//! docs/validation.md gives the best figures and the error budget (the
//! quantisation alone costs 0.3-0.8 degree). The tests hold the reached
//! figures so that a regression fails.

use handctl_core::controller::ControllerConfig;
use handctl_core::kinematics::LmsHand;
use handctl_core::wire::{
    FaultCode, GraspAction, GraspCommand, GraspHeights, GraspOutcome, GraspShape, Message,
    UnknownSet,
};
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::files::lms_hand::LmsHandFile;
use handctl_host_sim::report::grasp_validation::run_inproc;
use handctl_host_sim::runs::grasp::rolling::slip;
use handctl_host_sim::runs::grasp::run::GraspReport;
use handctl_host_sim::runs::grasp::truth::{ground_truth, kerr_roth_truth};
use handctl_tests::repository_root;

fn scenario(name: &str) -> GraspScenario {
    GraspScenario::load(&repository_root().join("scenarios/grasp").join(name)).unwrap()
}

/// The targets for dimension, position and re-solved joints hold;
/// the orientation stays within what docs/validation.md reports.
fn check(report: &GraspReport, orientation_reached_deg: f64) {
    assert_eq!(report.held_steps, 0, "{}", report.summary());
    assert!(report.faults.is_empty(), "{}", report.summary());
    assert!(report.steps > 100, "{}", report.summary());
    assert!(report.dimension_error_mm <= 0.1, "{}", report.summary());
    assert!(report.worst_position_mm <= 0.3, "{}", report.summary());
    assert!(report.worst_joints_deg <= 0.3, "{}", report.summary());
    assert!(
        report.worst_orientation_deg <= orientation_reached_deg,
        "{}",
        report.summary()
    );
}

#[test]
fn the_cylinder_rotating_about_z_is_tracked_in_both_cases() {
    let mut s = scenario("cylinder-rotation.toml");
    let report = run_inproc(&s).unwrap();
    assert!((report.rotation_deg - 63.0).abs() < 0.1);
    check(&report, 1.3);
    s.set_unknown("case-2").unwrap();
    check(&run_inproc(&s).unwrap(), 1.3);
}

#[test]
fn the_free_cylinder_turns_80_degrees_and_drifts_15_mm() {
    let report = run_inproc(&scenario("free-cylinder.toml")).unwrap();
    assert!((report.rotation_deg - 80.0).abs() < 0.1);
    // Recognised from the three tracked fingertips: their normals meet on
    // the axis (seed 004's circle fit).
    assert_eq!(
        report.recognised.keys().collect::<Vec<_>>(),
        ["fingertip-circular"]
    );
    assert!((report.translation_mm - 15.0).abs() < 0.1);
    check(&report, 1.1);
}

#[test]
fn the_box_translates_20_mm_while_turning_35_degrees() {
    let report = run_inproc(&scenario("box-translation.toml")).unwrap();
    assert!((report.rotation_deg - 35.0).abs() < 0.1);
    assert_eq!(
        report.recognised.keys().collect::<Vec<_>>(),
        ["fingertip-prismatic"]
    );
    assert_eq!(report.recognised.values().sum::<usize>(), report.steps);
    assert!((report.translation_mm - 20.0).abs() < 0.1);
    check(&report, 0.7);
}

#[test]
fn the_rolling_truth_keeps_contact_without_slipping() {
    // From positions alone, at every Runge-Kutta step: the fingertip on the
    // surface, and its material point at the contact moving with the
    // object's.
    for name in [
        "cylinder-rotation.toml",
        "free-cylinder.toml",
        "box-translation.toml",
    ] {
        let report = slip(&scenario(name)).unwrap();
        println!("{name}: {report:?}");
        assert!(report.worst_speed_mm_s > 1.0, "{name}: {report:?}");
        assert!(
            report.worst_gap_mm.abs() <= 1e-4
                && report.worst_slip_mm_s.abs() <= 1e-4 * report.worst_speed_mm_s,
            "{name}: {report:?}"
        );
    }
}

#[test]
fn the_two_truths_agree() {
    // The rolling truth and the Kerr-Roth steps of the tracker's own
    // equations: the same motion, the joints within what the linearised
    // rolling step's second-order error leaves.
    for name in [
        "cylinder-rotation.toml",
        "free-cylinder.toml",
        "box-translation.toml",
    ] {
        let s = scenario(name);
        let (rolling, stepped) = (ground_truth(&s).unwrap(), kerr_roth_truth(&s).unwrap());
        let mut worst = 0.0f64;
        for (a, b) in rolling.steps.iter().zip(&stepped.steps) {
            assert!((a.state.position - b.state.position).norm() <= 1e-9);
            for (qa, qb) in a.state.q.iter().flatten().zip(b.state.q.iter().flatten()) {
                worst = worst.max((qa - qb).abs().to_degrees());
            }
        }
        println!("{name}: joints within {worst:.4} degree");
        assert!(worst <= 0.1, "{name}: {worst} degree");
    }
}

#[test]
fn the_kerr_roth_truth_keeps_the_tracker_s_equations() {
    // The cross-check's own consistency: every step's residuals of (1'),
    // (2') and (3') are second order in the step.
    for name in [
        "cylinder-rotation.toml",
        "free-cylinder.toml",
        "box-translation.toml",
    ] {
        let s = scenario(name);
        let truth = kerr_roth_truth(&s).unwrap();
        for pair in truth.steps.windows(2) {
            let (before, after) = (&pair[0].state, &pair[1].state);
            let delta = nalgebra::Rotation3::from_matrix_unchecked(
                before.orientation.transpose() * after.orientation,
            )
            .scaled_axis();
            for i in 0..3 {
                let r = handctl_core::grasp::tracking::finger_residuals(
                    &truth.fingers[i],
                    &truth.surfaces[i],
                    before,
                    i,
                    after.position,
                    delta,
                    after.contacts[i],
                    after.q[i],
                );
                let norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!(norm < 1e-3, "{name} t = {}: {r:?}", pair[1].t_s);
            }
        }
    }
}

#[test]
fn the_built_in_hand_is_the_shipped_hand_file() {
    let file = LmsHandFile::load(&repository_root().join("hands/lms/average-adult.toml")).unwrap();
    let built_in = LmsHand::<f64>::average_adult();
    for (a, b) in file.hand.fingers.iter().zip(built_in.fingers) {
        assert_eq!(a.kind, b.kind);
        assert!((a.base - b.base).norm() < 1e-12);
        assert!((a.gamma - b.gamma).abs() < 1e-12);
        assert_eq!(a.lengths, b.lengths);
        assert_eq!(a.fingertip_radius, b.fingertip_radius);
    }
}

use handctl_tests::Rig;

/// The cylinder scenario's truth, and a controller that knows its contact
/// heights.
fn cylinder_rig() -> (handctl_host_sim::runs::grasp::truth::Truth, Rig) {
    let truth = ground_truth(&scenario("cylinder-rotation.toml")).unwrap();
    let mut rig = Rig::new(ControllerConfig::default());
    let handctl_core::grasp::ObjectShape::Cylinder { a, b, c } = truth.shape else {
        panic!("the scenario holds a cylinder");
    };
    rig.send(
        GraspHeights {
            heights_centimm: [a, b, c].map(|h| (h * 100.0).round() as i16),
        }
        .into(),
    );
    (truth, rig)
}

fn grasp_command(samples: u8) -> Message {
    GraspCommand {
        action: GraspAction::Grasp,
        shape: GraspShape::Cylinder,
        unknown: UnknownSet::Case1,
        nominal_centimm: 2400,
        samples,
    }
    .into()
}

/// Samples `still` until the initial grasp's outcome: the samples that
/// average, then one `Solving` answer per iteration (at least one: the
/// solve starts in the last averaged sample and iterates in the next ones),
/// then the outcome, which is returned.
fn grasp_while_still(rig: &mut Rig, still: [u16; 16]) -> GraspOutcome {
    let mut solving = 0;
    for _ in 0..80 {
        for outcome in results(&rig.sample(still)) {
            if outcome == GraspOutcome::Solving {
                solving += 1;
            } else {
                assert!(solving >= 2, "{solving} solving answers before {outcome:?}");
                return outcome;
            }
        }
    }
    panic!("no outcome after 80 samples ({solving} solving)");
}

fn results(out: &[Message]) -> Vec<GraspOutcome> {
    out.iter()
        .filter_map(|m| match m {
            Message::GraspResult(r) => Some(r.outcome),
            _ => None,
        })
        .collect()
}

#[test]
fn a_grasp_without_its_partial_knowledge_is_refused() {
    let mut rig = Rig::new(ControllerConfig::default());
    let out = rig.send(grasp_command(4));
    assert_eq!(results(&out), [GraspOutcome::Refused]);
    assert!(
        out.iter()
            .any(|m| matches!(m, Message::Fault(f) if f.code == FaultCode::CommandRejected))
    );
    let out = rig.send(GraspCommand::RELEASE.into());
    assert_eq!(results(&out), [GraspOutcome::Released]);
}

/// The counts that the nominal calibration reads as `q` (radians) for the
/// three fingers, the ring at rest.
fn counts_of(q: &[[f64; 4]; 3]) -> [u16; 16] {
    core::array::from_fn(|c| {
        let angle = if c < 12 {
            q[c / 4][c % 4].to_degrees()
        } else {
            20.0
        };
        (2048.0 + angle / (300.0 / 4096.0)).round() as u16
    })
}

#[test]
fn a_step_that_cannot_converge_is_held_flagged_and_recovers() {
    let (truth, mut rig) = cylinder_rig();
    rig.send(grasp_command(4));
    let still = counts_of(&truth.steps[0].state.q);
    assert_eq!(grasp_while_still(&mut rig, still), GraspOutcome::Grasped);
    let pose = |out: &[Message]| {
        out.iter().find_map(|m| match m {
            Message::ObjectPosition(p) => Some(*p),
            _ => None,
        })
    };
    let good = pose(&rig.sample(still)).expect("a pose every sample");
    assert!(!good.held);
    // The index's distal joints flexed 70 and 45 degrees further: its
    // fingertip would be deep inside the object, no pose fits the contacts.
    let mut wrong = truth.steps[0].state.q;
    wrong[1][2] += 1.2;
    wrong[1][3] += 0.8;
    let mut held = None;
    let mut saw_fault = false;
    for _ in 0..60 {
        let out = rig.sample(counts_of(&wrong));
        saw_fault |= out
            .iter()
            .any(|m| matches!(m, Message::Fault(f) if f.code == FaultCode::TrackingHeld));
        if let Some(p) = pose(&out).filter(|p| p.held) {
            held = Some(p);
            break;
        }
    }
    let held = held.expect("the wrong readings are held");
    assert!(saw_fault, "the hold is reported");
    assert_eq!(held.position_centimm, good.position_centimm);
    // Back to the true readings: the next good step recovers. The smoothed
    // readings take a few samples to return, and the motion along the
    // cylinder's axis, which only the rolling constraints fix, keeps part
    // of the excursion (about 2 mm here): close to the pose, not on it.
    let mut recovered = false;
    for _ in 0..20 {
        let out = rig.sample(still);
        if pose(&out).is_some_and(|p| {
            !p.held
                && p.position_centimm
                    .iter()
                    .zip(good.position_centimm)
                    .all(|(a, b)| (a - b).abs() <= 300)
        }) {
            recovered = true;
            break;
        }
    }
    assert!(recovered);
}

#[test]
fn a_faulty_channel_of_the_three_fingers_holds_the_pose() {
    let (truth, mut rig) = cylinder_rig();
    rig.send(grasp_command(2));
    let still = counts_of(&truth.steps[0].state.q);
    assert_eq!(grasp_while_still(&mut rig, still), GraspOutcome::Grasped);
    rig.sample(still);
    let mut broken = still;
    broken[6] = 4095; // index PIP wiper at the rail
    let out = rig.sample(broken);
    let position = out.iter().find_map(|m| match m {
        Message::ObjectPosition(p) => Some(*p),
        _ => None,
    });
    assert!(position.expect("the pose is repeated").held);
    assert!(out.iter().any(
        |m| matches!(m, Message::Fault(f) if f.code == FaultCode::SensorOpenOrShorted && f.detail == 6)
    ));
}

// The offline floor (host-sim/src/runs/grasp/floor.rs).
use handctl_host_sim::runs::grasp::floor::compare;

#[test]
fn the_offline_floor_recovers_the_truth_from_exact_readings() {
    for name in [
        "cylinder-rotation.toml",
        "free-cylinder.toml",
        "box-translation.toml",
    ] {
        let scenario = scenario(name);
        let c = compare(&scenario, true, true).expect("compared");
        // Without the prior the batch is left with the linearised rolling
        // step's own error against the continuous truth (the f32 tracker's
        // on exact readings is of the same size, docs/validation.md); the
        // prior pulls it a little towards smaller accelerations.
        let ml = c.maximum_likelihood.expect("asked for");
        assert!(
            ml.worst_orientation_deg.abs() <= 0.1 && ml.worst_position_mm.abs() <= 0.02,
            "{name}, maximum likelihood: {ml:?}"
        );
        let floor = c.floor;
        assert!(
            floor.worst_orientation_deg.abs() <= 0.15 && floor.worst_position_mm.abs() <= 0.02,
            "{name}, floor: {floor:?}"
        );
        // The controller's session from its own initial grasp, behind its
        // reading window: the window's quadratic has no lag on the
        // joints' acceleration, so it is within the same 0.15.
        assert!(
            c.online.worst_orientation_deg.abs() <= 0.15,
            "{name}: {:?}",
            c.online
        );
    }
}

#[test]
fn the_offline_floor_is_below_the_online_tracker_on_the_shipped_scenarios() {
    for name in [
        "cylinder-rotation.toml",
        "free-cylinder.toml",
        "box-translation.toml",
    ] {
        let scenario = scenario(name);
        let c = compare(&scenario, false, false).expect("compared");
        println!("{name}: online {:?}, floor {:?}", c.online, c.floor);
        assert!(
            c.report.cost < c.report.initial_cost,
            "{name}: {:?}",
            c.report
        );
        // The floor minimises the squared errors of the whole run: its rms
        // is not above the online tracker's by more than rounding (the
        // session's fixed-lag window comes within 1 % of it on the
        // cylinder), and its worst is not far above.
        assert!(
            c.floor.rms_orientation_deg <= 1.02 * c.online.rms_orientation_deg
                && c.floor.worst_orientation_deg <= 1.2 * c.online.worst_orientation_deg,
            "{name}: online {:?}, floor {:?}",
            c.online,
            c.floor
        );
    }
}

/// A motion the hand cannot follow within the controller's joint ranges, or
/// one that rolls a box's contact off its face, is refused with what and
/// when, rather than run into sensor faults and held steps.
#[test]
fn a_motion_beyond_the_hands_reach_is_refused_naming_the_joint() {
    use handctl_host_sim::runs::grasp::truth::TruthError;
    let mut s = scenario("cylinder-rotation.toml");
    s.motion.angle = 130f64.to_radians();
    match ground_truth(&s) {
        Err(e @ TruthError::OutOfRange { .. }) => {
            let message = e.to_string();
            assert!(
                message.contains("degrees the controller accepts"),
                "{message}"
            );
        }
        other => panic!("{:?}", other.map(|t| t.steps.len())),
    }
    assert!(run_inproc(&s).is_err());
    let mut b = scenario("box-translation.toml");
    if let handctl_host_sim::files::grasp::Object::Parallelepiped { height, .. } = &mut b.object {
        *height = 2.0;
    }
    match ground_truth(&b) {
        Err(e @ TruthError::OffTheFace { .. }) => {
            assert!(e.to_string().contains("leaves its face"), "{e}");
        }
        other => panic!("{:?}", other.map(|t| t.steps.len())),
    }
    // The shipped ones are within reach.
    for name in [
        "cylinder-rotation.toml",
        "free-cylinder.toml",
        "box-translation.toml",
    ] {
        assert!(ground_truth(&scenario(name)).is_ok(), "{name}");
    }
}

/// After a gap the reading window does not bridge, the newest sample is
/// described (`Lag` 0) by a step across the gap, one Newton iteration from
/// far away; the next samples describe that sample again, its step solved
/// again from the state before the gap (`Tracker::refine_pulled`), so the
/// lag comes back one period a sample and the estimate of that sample
/// converges; then the steps go on at the full lag.
#[test]
fn after_a_gap_the_lag_comes_back_one_period_a_sample_as_its_step_converges() {
    use handctl_core::grasp::pitch_yaw_roll;
    use handctl_host_sim::runs::grasp::run::rotation_error_deg;
    let (truth, mut rig) = cylinder_rig();
    rig.send(grasp_command(4));
    // A count of dither, so that no channel reads stuck.
    let dithered = |k: usize, q: &[[f64; 4]; 3]| -> [u16; 16] {
        let mut counts = counts_of(q);
        for (c, v) in counts.iter_mut().enumerate() {
            *v = (*v + ((k * 7 + c * 3) % 3) as u16).saturating_sub(1);
        }
        counts
    };
    let still = counts_of(&truth.steps[0].state.q);
    assert_eq!(grasp_while_still(&mut rig, still), GraspOutcome::Grasped);
    let orientation = |out: &[Message]| {
        out.iter().find_map(|m| match m {
            Message::ObjectOrientation(o) => Some(*o),
            _ => None,
        })
    };
    // Into the motion's fastest part, the middle of the steps.
    let middle = truth.steps.len() / 2;
    for (k, step) in truth.steps.iter().enumerate().take(middle) {
        let o = orientation(&rig.sample(dithered(k, &step.state.q))).expect("a pose a sample");
        assert!(!o.held && o.lag == 7, "sample {k}: {o:?}");
    }
    // 20 samples lost: no frame at all.
    for _ in 0..20 {
        rig.step(&[]);
    }
    // The step across the gap, one Newton iteration from that far, is not
    // answered: its sample is described first by the next one.
    let across = middle + 20;
    let first = rig.sample(dithered(across, &truth.steps[across].state.q));
    assert_eq!(orientation(&first), None, "{first:?}");
    let mut lags = Vec::new();
    let mut errors = Vec::new();
    for (k, step) in truth.steps.iter().enumerate().skip(across + 1).take(11) {
        let o = orientation(&rig.sample(dithered(k, &step.state.q))).expect("a pose a sample");
        assert!(!o.held, "sample {k}");
        let described = &truth.steps[k - usize::from(o.lag)];
        let angles = o
            .angles_centideg
            .map(|v| (f64::from(v) / 100.0).to_radians());
        errors.push(rotation_error_deg(
            &pitch_yaw_roll(angles),
            &described.state.orientation,
        ));
        lags.push(o.lag);
    }
    assert_eq!(lags, [1, 2, 3, 4, 5, 6, 7, 7, 7, 7, 7], "{errors:?}");
    // The gap's sample, described seven times: after its step's second
    // iteration, with the same readings as the first (the first alone was
    // 0.36 degree off here, the second 0.21), then with the window's fit
    // once it supports the sample, which across the hole's edge the fit
    // reads with a bias (0.27 to 0.84 degree over ages 2-7; the steps
    // without the catching up, describing the newest sample from the
    // alpha-beta estimate, went 0.33 to 0.62).
    assert!(errors[0] < 0.3, "{errors:?}");
    assert!(errors.iter().all(|&e| e < 1.0), "{errors:?}");
}
