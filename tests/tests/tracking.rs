//! Rolling-contact tracking (seed 003, section 3.1): a cylinder held by
//! thumb, index and middle rotates about its axis; the ground truth gives
//! the finger joint motions that keep rolling contact; the tracker, fed only
//! those joint angles, recovers the object's pose step by step.

use handctl_core::grasp::tracking::{
    CASE_1, CASE_2, Surface, TRACKING_OPTIONS, TrackState, UnknownJoints, follow,
    pitch_yaw_roll_of, track,
};
use handctl_tests::grasp::fingers;
use nalgebra::Vector3;

/// The planted cylinder, as a tracking state.
fn planted_cylinder() -> (TrackState<f64>, [Surface<f64>; 3]) {
    handctl_tests::grasp::planted_cylinder().tracking_start()
}

/// The truth one step on: the cylinder turned by `delta` (B's frame), each
/// finger following it by the Kerr-Roth step.
fn rolled(
    truth: &TrackState<f64>,
    surfaces: &[Surface<f64>; 3],
    delta: Vector3<f64>,
) -> TrackState<f64> {
    let f = fingers();
    let mut next = *truth;
    for i in 0..3 {
        let (q, contact, report) = follow(
            &f[i],
            &surfaces[i],
            truth,
            i,
            truth.position,
            delta,
            &TRACKING_OPTIONS,
        )
        .unwrap();
        assert!(report.residual < 1e-2, "{report:?}");
        next.q[i] = q;
        next.contacts[i] = contact;
    }
    next.orientation = handctl_core::grasp::tracking::orthonormalise(
        &(truth.orientation * handctl_core::grasp::tracking::rotation(delta)),
    );
    next
}

/// Ground truth of `steps` steps rotating the cylinder by `step_rad` about
/// its axis (B's z), then the tracker over the same joint readings.
fn rotate_and_track(steps: usize, step_rad: f64, unknown: &UnknownJoints) -> (f64, f64, f64) {
    let (position, angle, joint, _) = rotate_and_track_noisy(steps, step_rad, unknown, 0.0);
    (position, angle, joint)
}

/// As [`rotate_and_track`], the joint readings with Gaussian noise of
/// `noise_rad` (one 12-bit LSB of the nominal calibration is 0.0732 degree).
fn rotate_and_track_noisy(
    steps: usize,
    step_rad: f64,
    unknown: &UnknownJoints,
    noise_rad: f64,
) -> (f64, f64, f64, Vec<u32>) {
    let mut iterations = Vec::new();
    let mut rng = handctl_host_sim::exoskeleton::operator::SplitMix64::new(7);
    let f = fingers();
    let (start, surfaces) = planted_cylinder();
    let options = TRACKING_OPTIONS;
    let delta = Vector3::new(0.0, 0.0, step_rad);
    let mut truth = start;
    let mut tracked = start;
    let mut predicted = (Vector3::zeros(), Vector3::zeros());
    let (mut worst_position, mut worst_angle, mut worst_joint) = (0.0f64, 0.0f64, 0.0f64);
    for step in 0..steps {
        truth = rolled(&truth, &surfaces, delta);
        let readings = truth
            .q
            .map(|q| q.map(|v| v + noise_rad * rng.next_gaussian()));
        let (state, moved) = track(
            &f, &surfaces, &tracked, readings, unknown, predicted, &options,
        )
        .unwrap_or_else(|e| panic!("step {step}: {e:?}"));
        if noise_rad == 0.0 {
            assert!(moved.report.residual < 1e-6, "{moved:?}");
        }
        predicted = (moved.delta_position, moved.delta_theta);
        iterations.push(moved.report.iterations);
        tracked = state;
        worst_position = worst_position.max((tracked.position - truth.position).norm());
        if std::env::var("TRACK_DEBUG").is_ok() {
            eprintln!(
                "step {step}: position error {:.2e} mm, iterations {}, residual {:.1e}, thumb q {:?} truth {:?}",
                (tracked.position - truth.position).norm(),
                moved.report.iterations,
                moved.report.residual,
                tracked.q[0],
                truth.q[0]
            );
        }
        let (a, b) = (
            pitch_yaw_roll_of(&tracked.orientation),
            pitch_yaw_roll_of(&truth.orientation),
        );
        if std::env::var("ROT_DEBUG").is_ok() {
            let e = nalgebra::Rotation3::from_matrix_unchecked(
                truth.orientation.transpose() * tracked.orientation,
            );
            let v = e.scaled_axis();
            eprintln!(
                "step {step}: rot err {:.3} deg axis(B) {:.3} {:.3} {:.3}; pyr err {:?}",
                v.norm().to_degrees(),
                v.x.to_degrees(),
                v.y.to_degrees(),
                v.z.to_degrees(),
                a.iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).to_degrees())
                    .collect::<Vec<_>>()
            );
        }
        worst_angle = worst_angle.max(
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max),
        );
        for &(fi, j) in unknown {
            worst_joint = worst_joint.max((tracked.q[fi][j] - truth.q[fi][j]).abs());
        }
    }
    let total = pitch_yaw_roll_of(&truth.orientation);
    let begin = pitch_yaw_roll_of(&start.orientation);
    let turned = total
        .iter()
        .zip(begin)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(turned > 0.5 * step_rad * steps as f64, "the object turned");
    (
        worst_position,
        worst_angle.to_degrees(),
        worst_joint.to_degrees(),
        iterations,
    )
}

#[test]
fn case_1_tracks_a_rotating_cylinder_from_exact_readings() {
    // 50 degrees in 0.5 degree steps; beyond about 52 degrees this hand's
    // fingers cannot follow the cylinder (the ground truth stops converging).
    let (position, angle, joint) = rotate_and_track(100, 0.5f64.to_radians(), &CASE_1);
    assert!(position < 1e-5, "position {position} mm");
    assert!(angle < 1e-5, "orientation {angle} deg");
    assert!(joint < 1e-5, "re-solved joints {joint} deg");
}

#[test]
fn case_2_tracks_too_on_exact_readings() {
    let (position, angle, _) = rotate_and_track(40, 0.5f64.to_radians(), &CASE_2);
    assert!(position < 1e-5 && angle < 1e-5, "{position} {angle}");
}

/// One LSB of noise on every reading: the errors over 20 degrees of
/// rotation, printed, and held to the seeded run's figures with a fifth of
/// headroom (case 1: 0.121 mm, 1.799 degrees, 0.168 degree; case 2: 0.114
/// mm, 1.736 degrees, 0.222 degree), so that a tracker that gets worse
/// fails here.
#[test]
fn one_lsb_of_noise_on_the_readings() {
    let lsb = (300.0f64 / 4096.0).to_radians();
    for (name, unknown) in [("case 1", &CASE_1), ("case 2", &CASE_2)] {
        let (position, angle, joint, mut iterations) =
            rotate_and_track_noisy(40, 0.5f64.to_radians(), unknown, lsb);
        iterations.sort_unstable();
        println!(
            "{name}: worst position {position:.3} mm, orientation {angle:.3} deg, re-solved joints {joint:.3} deg; \
             iterations per step: median {}, worst {}",
            iterations[iterations.len() / 2],
            iterations[iterations.len() - 1]
        );
        assert!(position <= 0.15, "{name}: position {position} mm");
        assert!(angle <= 2.2, "{name}: orientation {angle} deg");
        assert!(joint <= 0.27, "{name}: re-solved joints {joint} deg");
    }
}

/// A step that cannot converge (a reading lost, here a NaN; then readings
/// that contradict the contacts) holds the last pose and says so; the next
/// good readings recover.
#[test]
fn a_failed_step_holds_the_pose_and_the_next_good_one_recovers() {
    use handctl_core::grasp::tracking::Tracker;
    let f = fingers();
    let (start, surfaces) = planted_cylinder();
    let delta = Vector3::new(0.0, 0.0, 0.5f64.to_radians());
    let mut tracker = Tracker::new(f, surfaces, CASE_1, start);
    let mut truth = start;
    for step in 0..6 {
        let next = rolled(&truth, &surfaces, delta);
        let before = *tracker.state();
        let outcome = match step {
            2 => {
                let mut lost = next.q;
                lost[1][2] = f64::NAN;
                tracker.step(lost)
            }
            3 => {
                // The index's distal joints 30 degrees off: no pose fits.
                let mut wrong = next.q;
                wrong[1][2] += 0.5;
                wrong[1][3] -= 0.5;
                tracker.step(wrong)
            }
            _ => tracker.step(next.q),
        };
        match step {
            2 | 3 => {
                assert!(outcome.held, "step {step}: {outcome:?}");
                assert_eq!(outcome.position, before.position);
                assert_eq!(outcome.failures_in_a_row, step as u32 - 1);
                // The held state is the last good one; the truth moves on.
                truth = next;
                continue;
            }
            _ => assert!(!outcome.held, "step {step}: {outcome:?}"),
        }
        truth = next;
        if step == 4 {
            // Two steps were skipped: this one spans three, from the held pose.
            assert_eq!(outcome.failures_in_a_row, 0);
        }
        // The recovery step spans the skipped motion too (1.5 degrees): the
        // linearised rolling's second-order error, about a micrometre here,
        // stays in the pose afterwards.
        let error = (outcome.position - truth.position).norm();
        assert!(error < 1e-2, "step {step}: {error} mm");
    }
}

/// The controller's tracker (`f32`, one iteration a step) over a cylinder
/// turning 0.25 degree a sample, fed exact readings with three of every
/// four samples lost after the first eight: one step across each gap
/// (`step_after` with the gap, its warm start the motion times the gap)
/// stays within twice the error of tracking every sample; with one period
/// `step_after` is `step` bit for bit. (With exact readings the warm start
/// matters little: under noise it is the reading filter's handling of the
/// gap that does, `Smoother::update_after`, docs/reliability.md.)
/// The shipped hand and the planted cylinder in `f32`, as the controller
/// tracks.
fn f32_parts() -> (
    [handctl_core::kinematics::FingerGeometry<f32>; 3],
    [Surface<f32>; 3],
) {
    let f = fingers().map(|g| handctl_core::kinematics::FingerGeometry::<f32> {
        kind: g.kind,
        base: g.base.map(|x| x as f32),
        gamma: g.gamma as f32,
        lengths: g.lengths.map(|x| x as f32),
        fingertip_radius: g.fingertip_radius as f32,
    });
    let (_, surfaces64) = planted_cylinder();
    let surfaces = surfaces64.map(|s| match s {
        Surface::Cylinder { radius } => Surface::Cylinder {
            radius: radius as f32,
        },
        other => panic!("{other:?}"),
    });
    (f, surfaces)
}

fn to_f32(s: &TrackState<f64>) -> TrackState<f32> {
    TrackState::<f32> {
        position: s.position.map(|x| x as f32),
        orientation: s.orientation.map(|x| x as f32),
        contacts: s.contacts.map(|c| handctl_core::grasp::tracking::Contact {
            alpha: c.alpha as f32,
            beta: c.beta as f32,
            eta: c.eta as f32,
            zeta: c.zeta as f32,
        }),
        q: s.q.map(|q| q.map(|x| x as f32)),
    }
}

/// The rotation angle between the tracker's orientation and `truth`'s,
/// degrees.
fn orientation_error(
    tracker: &handctl_core::grasp::tracking::Tracker<f32>,
    truth: &TrackState<f64>,
) -> f64 {
    let r = tracker.state().orientation.map(f64::from).transpose() * truth.orientation;
    ((r.trace() - 1.0) / 2.0)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

#[test]
fn a_gap_longer_than_one_iteration_reaches_is_crossed_over_the_next_samples() {
    use handctl_core::grasp::tracking::Tracker;
    let (f, surfaces) = f32_parts();
    let (start, surfaces64) = planted_cylinder();
    // 0.25 degree a sample, and 15 samples lost after the tenth while the
    // object turns six times as fast: 22.5 degrees in the gap where the
    // last motion says 3.75, further than one Newton iteration reaches.
    let delta = Vector3::new(0.0, 0.0, 0.25f64.to_radians());
    let mut truth = start;
    let mut tracker = Tracker::new(f, surfaces, CASE_1, to_f32(&start));
    let (mut held, mut recovered_at, mut last) = (0, None, 0usize);
    for k in 0..50usize {
        let gap = (10..25).contains(&k);
        for _ in 0..if gap { 6 } else { 1 } {
            truth = rolled(&truth, &surfaces64, delta);
        }
        if gap {
            continue;
        }
        let periods = u8::try_from(k + 1 - last).unwrap_or(u8::MAX);
        let outcome = tracker.step_after(truth.q.map(|q| q.map(|x| x as f32)), periods);
        if outcome.held {
            held += 1;
            continue;
        }
        last = k + 1;
        if k >= 25 && recovered_at.is_none() {
            recovered_at = Some(k);
        }
    }
    let recovered_at = recovered_at.expect("the track is found again");
    println!("held {held}, recovered at sample {recovered_at}");
    assert!(
        held >= 1,
        "the gap was bridged at once: the test needs a longer one"
    );
    assert!(recovered_at <= 30, "recovered at {recovered_at}");
    // The recovery step spans the whole gap, 22.5 degrees: the linearised
    // rolling (A3)'s error over it stays in the rotation about the axis
    // (2.7 degrees here), which only the rolling observes.
    let error = orientation_error(&tracker, &truth);
    assert!(error.abs() < 4.0, "{error} degrees after the recovery");
}

#[test]
fn a_gap_is_bridged_from_the_last_motion_times_the_gap() {
    use handctl_core::grasp::tracking::Tracker;
    let (f, surfaces) = f32_parts();
    let (start, _) = planted_cylinder();
    let surfaces64 = planted_cylinder().1;
    let delta = Vector3::new(0.0, 0.0, 0.25f64.to_radians());
    let mut truth = start;
    let mut truths = Vec::new();
    for _ in 0..40 {
        truth = rolled(&truth, &surfaces64, delta);
        truths.push(truth);
    }
    let reading = |s: &TrackState<f64>| s.q.map(|q| q.map(|x| x as f32));
    let mut every = Tracker::new(f, surfaces, CASE_1, to_f32(&start));
    let mut same = Tracker::new(f, surfaces, CASE_1, to_f32(&start));
    let mut gapped = Tracker::new(f, surfaces, CASE_1, to_f32(&start));
    let mut last = 0usize;
    let error = orientation_error;
    let (mut worst_every, mut worst_gapped) = (0.0f64, 0.0f64);
    for (k, s) in truths.iter().enumerate() {
        let a = every.step(reading(s));
        let b = same.step_after(reading(s), 1);
        assert_eq!(a, b, "sample {k}");
        worst_every = worst_every.max(error(&every, s));
        // Samples 4k+1 .. 4k+3 lost after the first eight.
        let lost = k >= 8 && k % 4 != 0;
        if !lost {
            let periods = u8::try_from(k + 1 - last).unwrap();
            let outcome = gapped.step_after(reading(s), periods);
            assert!(!outcome.held, "sample {k}");
            last = k + 1;
            worst_gapped = worst_gapped.max(error(&gapped, s));
        }
    }
    println!(
        "worst orientation error: every sample {worst_every:.4} deg, every fourth {worst_gapped:.4} deg"
    );
    assert!(
        worst_gapped.abs() <= (2.0 * worst_every).max(0.05),
        "{worst_gapped} vs {worst_every}"
    );
}

/// `Tracker::refine_pulled`: the last step solved again from the state
/// before it, with the same readings, goes on converging where the step's
/// one iteration stopped (a gap of 12 periods while the object turns six
/// times as fast as before it: 1.05 degrees off after one iteration, 0.38
/// after two, 0.35 from the third on, what the linearised rolling across 18
/// degrees leaves); a solve that fails keeps the state and the motion.
#[test]
fn a_step_solved_again_goes_on_converging_from_where_it_stopped() {
    use handctl_core::grasp::tracking::{MEASUREMENT_PULL, Tracker};
    use handctl_core::solver::SolveError;
    let (f, surfaces) = f32_parts();
    let (start, surfaces64) = planted_cylinder();
    let slow = Vector3::new(0.0, 0.0, 0.25f64.to_radians());
    let mut truth = start;
    let mut tracker = Tracker::new(f, surfaces, CASE_1, to_f32(&start));
    let reading = |s: &TrackState<f64>| s.q.map(|q| q.map(|x| x as f32));
    for _ in 0..10 {
        truth = rolled(&truth, &surfaces64, slow);
        assert!(!tracker.step(reading(&truth)).held);
    }
    for _ in 0..12 {
        truth = rolled(&truth, &surfaces64, slow * 6.0);
    }
    let pull = MEASUREMENT_PULL as f32;
    let before = *tracker.state();
    let after_one = tracker.step_pulled(reading(&truth), 12, pull);
    assert!(!after_one.held);
    let mut errors = vec![orientation_error(&tracker, &truth)];
    for _ in 0..6 {
        let again = tracker.refine_pulled(&before, 12, reading(&truth), pull);
        assert!(!again.held, "{again:?}");
        assert_eq!(again.iterations, 1);
        errors.push(orientation_error(&tracker, &truth));
    }
    println!("orientation error after 1..7 iterations: {errors:?}");
    assert!(errors[1] < errors[0], "{errors:?}");
    let last = errors[errors.len() - 1];
    assert!(last <= errors[0], "{errors:?}");
    // Solved again, the step stays where the solve converged: the last two
    // agree within f32's reach of the solution.
    let settled = (errors[errors.len() - 2] - last).abs();
    assert!(settled < 0.01, "{errors:?}");
    // Readings that are not finite: held, the state and the motion kept,
    // so the next step goes on as it would have.
    let (kept, mut twin) = (*tracker.state(), tracker);
    let mut nan = reading(&truth);
    nan[1][2] = f32::NAN;
    let failed = tracker.refine_pulled(&before, 12, nan, pull);
    assert!(failed.held);
    assert_eq!(failed.error, Some(SolveError::NotFinite));
    assert_eq!(failed.failures_in_a_row, 0);
    assert_eq!(tracker.state(), &kept);
    truth = rolled(&truth, &surfaces64, slow * 6.0);
    assert_eq!(
        tracker.step(reading(&truth)),
        twin.step(reading(&truth)),
        "a failed solve again leaves nothing behind"
    );
}
