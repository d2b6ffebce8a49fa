//! The power-grasp planner (seed 001): the posture's optimum against a
//! dense grid search, the alignment with an inclined object, the posture's
//! and the closings' clearances (every phalanx's capsule) checked in 3D,
//! the spirals' end points and monotony, DIP = 2/3 PIP, and inverse
//! kinematics against forward kinematics.

use handctl_core::planner::{
    Cylinder, FingerPath, GraspPlan, IkError, PlannerHand, forward_kinematics, inverse_kinematics,
    objective, posture,
};
use handctl_core::solver::{NelderMeadOptions, StopReason};
use handctl_host_sim::files::plan::PlanFile;
use handctl_tests::repository_root;
use proptest::prelude::*;

fn plan_file(name: &str) -> PlanFile {
    PlanFile::load(&repository_root().join("plans").join(name)).unwrap()
}

/// A dense grid's best point: 2 mm and 2 degree steps over x in [-20, 60]
/// mm and alpha in [-30, 30] degrees, then 0.05 mm and 0.05 degree steps
/// over +-1 around the coarse grid's best.
fn grid_minimum(file: &PlanFile) -> (f64, f64, f64) {
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for i in 0..=40 {
        for j in 0..=30 {
            let (x, a) = (-20.0 + 2.0 * f64::from(i), -30.0 + 2.0 * f64::from(j));
            let v = file.objective(x, a);
            if v < best.0 {
                best = (v, x, a);
            }
        }
    }
    let (_, cx, ca) = best;
    for i in -20..=20 {
        for j in -20..=20 {
            let (x, a) = (cx + 0.05 * f64::from(i), ca + 0.05 * f64::from(j));
            let v = file.objective(x, a);
            if v < best.0 {
                best = (v, x, a);
            }
        }
    }
    best
}

#[test]
fn the_optimum_agrees_with_a_dense_grid_search() {
    for name in ["parallel.toml", "inclined.toml"] {
        let file = plan_file(name);
        let plan = file.plan().unwrap();
        assert_eq!(plan.search.stop, StopReason::Converged);
        let (value, x, alpha) = grid_minimum(&file);
        let [nx, na] = plan.search.x;
        assert!(
            plan.search.f <= value + 1e-6,
            "{name}: {} vs grid {value}",
            plan.search.f
        );
        assert!((nx - x).abs() <= 0.1, "{name}: x {nx} vs grid {x}");
        assert!(
            (na - alpha).abs() <= 0.1,
            "{name}: alpha {na} vs grid {alpha}"
        );
    }
}

#[test]
fn a_parallel_object_gives_alpha_zero_and_an_inclined_one_aligns_the_hand() {
    let parallel = plan_file("parallel.toml").plan().unwrap();
    assert!(parallel.posture.alpha.to_degrees().abs() < 0.01);
    for inclination in [10.0f64, 20.0, -15.0] {
        let hand = PlannerHand::table_i();
        let object = Cylinder::seed(inclination.to_radians());
        let plan = GraspPlan::new(
            &hand,
            &object,
            [0.0, 5.0],
            &NelderMeadOptions::fminsearch(2),
            1.0,
        )
        .unwrap();
        assert!(
            (plan.posture.alpha.to_degrees() - inclination).abs() < 0.01,
            "{inclination}: {}",
            plan.posture.alpha.to_degrees()
        );
    }
}

/// The posture's joints in the CMC frame by 3D forward kinematics: MCP,
/// then each link along `cos(phi) u + sin(phi) z` of the fingers' plane.
fn joints_3d(
    hand: &PlannerHand<f64>,
    x: f64,
    alpha: f64,
    finger: usize,
    angles: [f64; 3],
) -> [[f64; 3]; 4] {
    let (s, c) = alpha.sin_cos();
    let u = [c, s, 0.0];
    let n = [-s, c, 0.0];
    let [dx, y] = hand.mcp_offsets[finger];
    let along = hand.palm + dx;
    let mut p = [x + along * u[0] + y * n[0], along * u[1] + y * n[1], 0.0];
    let mut out = [p; 4];
    let mut phi = 0.0;
    for (k, (link, theta)) in hand.links.iter().zip(angles).enumerate() {
        phi += theta;
        p = [
            p[0] + link * phi.cos() * u[0],
            p[1] + link * phi.cos() * u[1],
            p[2] + link * phi.sin(),
        ];
        out[k + 1] = p;
    }
    out
}

fn axis_distance(object: &Cylinder<f64>, p: [f64; 3]) -> f64 {
    let (sb, cb) = object.inclination.sin_cos();
    let d = [-sb, cb, 0.0];
    let v = [p[0] - object.x, p[1], p[2] - object.z];
    let along = v[0] * d[0] + v[1] * d[1];
    let w = [v[0] - along * d[0], v[1] - along * d[1], v[2]];
    (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt()
}

/// The component of `p - O` perpendicular to the object's axis.
fn off_axis(object: &Cylinder<f64>, p: [f64; 3]) -> [f64; 3] {
    let (sb, cb) = object.inclination.sin_cos();
    let d = [-sb, cb, 0.0];
    let v = [p[0] - object.x, p[1], p[2] - object.z];
    let along = v[0] * d[0] + v[1] * d[1];
    [v[0] - along * d[0], v[1] - along * d[1], v[2]]
}

/// How deep each capsule of the finger is inside its clearance, in 3D:
/// the palm behind the finger (thickness `t0`, from the CMC's line across
/// the palm to the MCP), the proximal, medial and distal phalanges
/// (`t1..t3`, joint to joint); below zero when clear. The segment's points
/// off the axis are `w_a + s (w_b - w_a)`, `s` in `[0, 1]`: the nearest is
/// the clamped foot of the perpendicular.
fn capsule_depths(
    hand: &PlannerHand<f64>,
    object: &Cylinder<f64>,
    x: f64,
    alpha: f64,
    finger: usize,
    angles: [f64; 3],
) -> [f64; 4] {
    let joints = joints_3d(hand, x, alpha, finger, angles);
    let (s, c) = alpha.sin_cos();
    let along = hand.palm + hand.mcp_offsets[finger][0];
    let palm_end = [joints[0][0] - along * c, joints[0][1] - along * s, 0.0];
    let ends = [
        (palm_end, joints[0]),
        (joints[0], joints[1]),
        (joints[1], joints[2]),
        (joints[2], joints[3]),
    ];
    let mut depths = [0.0; 4];
    for (k, (a, b)) in ends.into_iter().enumerate() {
        let (wa, wb) = (off_axis(object, a), off_axis(object, b));
        let d = [wb[0] - wa[0], wb[1] - wa[1], wb[2] - wa[2]];
        let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let s = if dd > 0.0 {
            (-(wa[0] * d[0] + wa[1] * d[1] + wa[2] * d[2]) / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let w = [wa[0] + s * d[0], wa[1] + s * d[1], wa[2] + s * d[2]];
        let distance = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        depths[k] = object.radius + hand.thickness[k] - distance;
    }
    depths
}

/// The deepest capsule of a posture, and where: `(depth, finger, capsule)`.
fn deepest_capsule(
    hand: &PlannerHand<f64>,
    object: &Cylinder<f64>,
    p: &handctl_core::planner::HandPosture<f64>,
) -> (f64, usize, usize) {
    let mut deepest = (f64::NEG_INFINITY, 0, 0);
    for (i, f) in p.fingers.iter().enumerate() {
        for (k, depth) in capsule_depths(hand, object, p.x, p.alpha, i, f.angles)
            .into_iter()
            .enumerate()
        {
            if depth > deepest.0 {
                deepest = (depth, i, k);
            }
        }
    }
    deepest
}

#[test]
fn no_joint_penetrates_the_object_in_3d() {
    let hand = PlannerHand::<f64>::table_i();
    for (inclination, alpha) in [(0.0f64, 0.0f64), (20.0, 20.0), (20.0, 5.0), (0.0, 12.0)] {
        let object = Cylinder::seed(inclination.to_radians());
        for x in [0.0, 15.0, 20.0, 30.0] {
            let Ok(p) = posture(&hand, &object, x, alpha.to_radians()) else {
                continue;
            };
            for (i, f) in p.fingers.iter().enumerate() {
                let joints = joints_3d(&hand, x, alpha.to_radians(), i, f.angles);
                for (j, point) in joints.iter().enumerate() {
                    let distance = axis_distance(&object, *point);
                    // The projection (eq. 6, 7) is exact: the 3D distance
                    // is the one the planner computed in the section.
                    assert!(
                        (distance - f.distances[j]).abs() < 1e-9,
                        "{distance} {:?}",
                        f.distances
                    );
                    assert!(
                        distance >= object.radius + hand.thickness[j] - 1e-6,
                        "finger {i} joint {j}: {distance} at x {x}, alpha {alpha}"
                    );
                }
                assert!((f.angles[2] - f.angles[1] * 2.0 / 3.0).abs() < 1e-12);
            }
            let (depth, finger, capsule) = deepest_capsule(&hand, &object, &p);
            assert!(
                depth <= 1e-6,
                "finger {finger} capsule {capsule}: {depth} mm inside at x {x}, alpha {alpha}"
            );
        }
    }
}

#[test]
fn the_spirals_join_the_open_hand_to_the_posture_monotonically() {
    for name in ["parallel.toml", "inclined.toml"] {
        let file = plan_file(name);
        let plan = file.plan().unwrap();
        let hand = &file.hand;
        let limits = [hand.mcp_extension, hand.mcp_limit, hand.pip_limit];
        for finger in &plan.posture.fingers {
            let path = &FingerPath::new(hand.links, limits, finger.angles).unwrap();
            let start = path.at(0.0, plan.duration).unwrap();
            assert!(start.iter().all(|a| a.abs() < 1e-6), "{start:?}");
            let end = path.at(plan.duration, plan.duration).unwrap();
            for (a, b) in end.iter().zip(finger.angles) {
                assert!((a - b).abs() < 1e-6, "{end:?} vs {:?}", finger.angles);
            }
            let mut previous: Option<(f64, f64)> = None;
            for k in 0..=file.samples() * 4 {
                let t = plan.duration * k as f64 / (file.samples() * 4) as f64;
                let angles = path.at(t, plan.duration).unwrap();
                assert!((angles[2] - angles[1] * 2.0 / 3.0).abs() < 1e-12);
                let [s, h] = forward_kinematics(path.links, angles[0], angles[1]);
                let (r, theta) = ((s * s + h * h).sqrt(), s.atan2(h));
                // On the spiral.
                assert!(
                    (r - path.spiral.radius(theta)).abs() < 1e-6,
                    "{r} at {theta}"
                );
                if let Some((r0, t0)) = previous {
                    assert!(r <= r0 + 1e-9 && theta <= t0 + 1e-9, "not monotone at {t}");
                }
                previous = Some((r, theta));
            }
        }
    }
}

#[test]
fn points_out_of_reach_are_typed_errors() {
    let hand = PlannerHand::<f64>::table_i();
    let limits = [hand.mcp_extension, hand.mcp_limit];
    assert!(matches!(
        inverse_kinematics(hand.links, limits, hand.pip_limit, 100.0, 0.0),
        Err(IkError::TooFar(_))
    ));
    assert!(matches!(
        inverse_kinematics(hand.links, limits, hand.pip_limit, 5.0, 5.0),
        Err(IkError::TooNear(_))
    ));
    assert!(matches!(
        inverse_kinematics(hand.links, limits, hand.pip_limit, -60.0, -10.0),
        Err(IkError::McpLimit(_))
    ));
    assert_eq!(
        inverse_kinematics(hand.links, limits, hand.pip_limit, f64::NAN, 1.0),
        Err(IkError::NotFinite)
    );
    // No posture through the object: not finite, never a panic.
    assert!(!objective(&hand, &Cylinder::seed(0.0), 20.0, f64::NAN).is_finite());
    let inside = Cylinder {
        z: 10.0,
        ..Cylinder::seed(0.0)
    };
    assert!(!objective(&hand, &inside, 20.0, 0.0).is_finite());
}

proptest! {
    #[test]
    fn inverse_kinematics_inverts_forward_kinematics(
        theta1 in -0.3f64..1.55,
        theta2 in 0.0f64..1.74,
    ) {
        let hand = PlannerHand::<f64>::table_i();
        let [s, h] = forward_kinematics(hand.links, theta1, theta2);
        let angles = inverse_kinematics(
            hand.links,
            [hand.mcp_extension, hand.mcp_limit],
            hand.pip_limit,
            s,
            h,
        )
        .unwrap();
        let [s2, h2] = forward_kinematics(hand.links, angles[0], angles[1]);
        prop_assert!(((s - s2).abs()).max((h - h2).abs()) < 1e-9, "{s} {h} vs {s2} {h2}");
        prop_assert!((angles[1] - theta2).abs() < 1e-6);
    }
}

/// The controller plans on request in profile mode and streams the
/// pre-shape and the closings; anywhere else the request is refused.
#[test]
fn a_plan_request_is_planned_and_streamed_in_profile_mode() {
    use handctl_core::Instant;
    use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
    use handctl_core::wire::{Encoder, FaultCode, Message, Mode, ModeCommand, PlanOutcome};
    use handctl_host_sim::runs::plan as plan_run;

    let file = plan_file("inclined.toml");
    let request = plan_run::request_of(&file).unwrap();
    let mut controller = Controller::new(ControllerConfig::default());
    let mut host = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let mut step = |controller: &mut Controller, ms: u64, messages: &[Message]| {
        let frames: Vec<_> = messages.iter().map(|m| host.encode(m)).collect();
        let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
        controller.step(Instant::from_millis(ms), &frames, &mut outbox);
        outbox
            .as_slice()
            .iter()
            .map(|f| {
                Message::parse(f, handctl_core::wire::NodeId::DEFAULT)
                    .unwrap()
                    .0
            })
            .collect::<Vec<_>>()
    };
    // Exoskeleton mode (the default): refused, with a fault.
    let out = step(&mut controller, 0, &[request.into()]);
    assert!(
        out.iter()
            .any(|m| matches!(m, Message::PlanResult(r) if r.outcome == PlanOutcome::Refused))
    );
    assert!(
        out.iter()
            .any(|m| matches!(m, Message::Fault(f) if f.code == FaultCode::CommandRejected))
    );
    let mode = ModeCommand {
        mode: Mode::Profile,
    };
    // The plan is computed in the idle time of the 20 ms periods, a share
    // of fingers each; meanwhile every tick commands the fingers (the
    // pre-shape: the MCPs extending, the fingers straight), so the loop
    // keeps its rate.
    let mut now = 20;
    let mut out = step(&mut controller, now, &[mode.into(), request.into()]);
    let mut ticks = 0;
    let result = loop {
        if let Some(r) = out.iter().find_map(|m| match m {
            Message::PlanResult(r) => Some(*r),
            _ => None,
        }) {
            break r;
        }
        assert!(
            out.iter().any(|m| matches!(m, Message::JointCommand(_))),
            "no joint commands while planning"
        );
        if ticks >= 1 {
            // From the first tick after the request the stream pre-shapes
            // the hand while the search goes on: the MCPs extend (within
            // the hand's 20 degrees), the other joints straight.
            let joints: Vec<_> = out
                .iter()
                .filter_map(|m| match m {
                    Message::JointCommand(j) => Some(*j),
                    _ => None,
                })
                .collect();
            assert_eq!(
                joints.iter().map(|j| j.finger()).collect::<Vec<_>>(),
                [1, 2, 3]
            );
            assert!(joints.iter().all(|j| {
                let [mcp, abduction, pip, dip] = j.decidegrees();
                (-200..=0).contains(&mcp) && abduction == 0 && pip == 0 && dip == 0
            }));
        }
        ticks += 1;
        assert!(ticks < 1000, "no plan after {ticks} ticks");
        now += 20;
        out = step(&mut controller, now, &[]);
    };
    assert!(
        (2..=7).contains(&ticks),
        "planned {ticks} ticks after the request: not spread over periods, or not within \
         eight (about 360 finger wraps, 56 a period)"
    );
    assert_eq!(result.outcome, PlanOutcome::Planned);
    let host_plan = file.plan().unwrap();
    assert!((f64::from(result.x_centimm) / 100.0 - host_plan.posture.x).abs() < 0.1);
    assert!((f64::from(result.alpha_centideg) / 100.0 - 20.0).abs() < 0.1);
    // The stream goes on: index, middle, ring every 20 ms, the optimised
    // posture after the closing second.
    let mut last = Vec::new();
    for k in 1..=60u64 {
        let out = step(&mut controller, now + 20 * k, &[]);
        let joints: Vec<_> = out
            .iter()
            .filter_map(|m| match m {
                Message::JointCommand(j) => Some(*j),
                _ => None,
            })
            .collect();
        assert_eq!(
            joints.iter().map(|j| j.finger()).collect::<Vec<_>>(),
            [1, 2, 3]
        );
        last = joints;
    }
    let want = host_plan.posture.fingers[0].angles.map(f64::to_degrees);
    for j in last {
        let [mcp, _, pip, dip] = j.decidegrees().map(|v| f64::from(v) / 10.0);
        assert!(
            (mcp - want[0]).abs() < 0.3
                && (pip - want[1]).abs() < 0.3
                && (dip - want[2]).abs() < 0.3
        );
    }
}

/// Spread over calls of any size, the plan is the one computed at once:
/// the same evaluations, the same optimum, bit for bit.
#[test]
fn a_plan_spread_over_slices_is_the_plan_computed_at_once() {
    use handctl_core::planner::{GraspPlan, PlanJob};
    use handctl_core::solver::NelderMeadOptions;
    fn check<T: handctl_core::real::Real>(slice: usize) {
        let hand = PlannerHand::<T>::table_i();
        let object = Cylinder::<T>::seed(T::of(20f64.to_radians()));
        let options = NelderMeadOptions::fminsearch(2);
        let start = [T::of(15.0), T::of(18.0)];
        let at_once = GraspPlan::new(&hand, &object, start, &options, T::of(1.0)).unwrap();
        // The search of `optimise` (Nelder-Mead over eq. (1) at once).
        let (posture, search) =
            handctl_core::planner::optimise(&hand, &object, start, &options).unwrap();
        assert_eq!((at_once.posture, at_once.search), (posture, search));
        let mut job = PlanJob::new(&hand, &object, start, &options, T::of(1.0));
        let mut calls = 0;
        let sliced = loop {
            calls += 1;
            if let Some(plan) = job.advance(slice) {
                break plan.unwrap();
            }
        };
        assert_eq!(sliced, at_once);
        assert_eq!(job.evaluations(), at_once.search.evaluations);
        assert!(calls as u32 >= job.fingers_wrapped() / slice as u32);
    }
    for slice in [1, 2, 3, 4, 7] {
        check::<f64>(slice);
        check::<f32>(slice);
    }
}

/// An object that reaches the palm's plane or lies behind it is refused in
/// words, by the core (any caller, the controller's PlanRequest included)
/// and by the plan file naming the field; one just in front is planned or
/// refused for another reason, never this one.
#[test]
fn an_object_behind_the_palm_is_refused() {
    let hand = PlannerHand::<f64>::table_i();
    let options = NelderMeadOptions::fminsearch(2);
    for z in [-100.0, -25.5, 0.0, 10.0, 25.5, f64::NAN] {
        let object = Cylinder {
            radius: 25.5,
            x: 95.0,
            z,
            inclination: 0.0,
        };
        let error = GraspPlan::new(&hand, &object, [0.0, 5.0], &options, 1.0).unwrap_err();
        assert_eq!(
            error,
            handctl_core::planner::PlanError::ObjectBehindPalm,
            "z {z}"
        );
        assert!(error.to_string().contains("behind the palm"));
    }
    let object = Cylinder {
        radius: 25.5,
        x: 95.0,
        z: 26.0,
        inclination: 0.0,
    };
    assert_ne!(
        GraspPlan::new(&hand, &object, [0.0, 5.0], &options, 1.0).err(),
        Some(handctl_core::planner::PlanError::ObjectBehindPalm)
    );
    let text = std::fs::read_to_string(repository_root().join("plans/parallel.toml")).unwrap();
    let behind = text.replace("z_mm = 100.0", "z_mm = -40.0");
    assert_ne!(behind, text, "plans/parallel.toml names z_mm = 100.0");
    let path = std::env::temp_dir().join(format!("handctl-behind-{}.toml", std::process::id()));
    std::fs::write(&path, behind).unwrap();
    let message = PlanFile::load(&path).unwrap_err().to_string();
    let _ = std::fs::remove_file(&path);
    assert!(
        message.contains("object.z_mm") && message.contains("behind the palm"),
        "{message}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    /// Any object in front of the palm and any hand placement: no joint of
    /// a posture the planner reports lies inside its clearance, checked in
    /// 3D (a shallow graze of the PIP between the first-contact scan's
    /// samples used to pass unseen).
    #[test]
    fn no_reported_posture_has_a_phalanx_inside_its_clearance(
        radius in 15.0f64..50.0,
        gap in 10.0f64..80.0,
        object_x in 60.0f64..140.0,
        inclination in -30.0f64..30.0,
        x in -20.0f64..60.0,
        alpha in -40.0f64..40.0,
    ) {
        let hand = PlannerHand::<f64>::table_i();
        let object = Cylinder {
            radius,
            x: object_x,
            z: radius + gap,
            inclination: inclination.to_radians(),
        };
        if let Ok(p) = posture(&hand, &object, x, alpha.to_radians()) {
            let (depth, finger, capsule) = deepest_capsule(&hand, &object, &p);
            prop_assert!(
                depth <= 1e-6,
                "finger {} capsule {} (0 palm .. 3 distal): {} mm inside",
                finger,
                capsule,
                depth
            );
        }
    }
}

/// The controller's plan is background work: `poll` (the period's step)
/// does none of it; `work` does a slice of at most `fingers_per_step`
/// fingers, and a period's share of `fingers_per_period` fingers, then no
/// more until the next profile tick. The plan is done in as many periods as
/// its fingers need shares (the same search computed at once, in `f32`),
/// and it is the plan computed at once.
#[test]
fn the_controller_plans_in_the_idle_time_a_share_of_fingers_per_period() {
    use handctl_core::Instant;
    use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
    use handctl_core::planner::PlanJob;
    use handctl_core::wire::{Encoder, Message, Mode, ModeCommand};
    use handctl_host_sim::runs::plan as plan_run;

    let config = ControllerConfig::default();
    let planner = config.planner.unwrap();
    let file = plan_file("inclined.toml");
    let request = plan_run::request_of(&file).unwrap();
    let mut controller = Controller::new(config);
    let mut host = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
    let mode = ModeCommand {
        mode: Mode::Profile,
    };
    for message in [Message::from(mode), request.into()] {
        controller.receive(
            Instant::from_millis(20),
            &host.encode(&message),
            &mut outbox,
        );
    }
    controller.poll(Instant::from_millis(20), &mut outbox);
    assert!(controller.has_work(), "the request waits for the idle time");
    // The same search in f32, at once: its fingers.
    let degree = std::f32::consts::PI / 180.0;
    let object = handctl_core::planner::Cylinder {
        radius: f32::from(request.radius_decimm) * 0.1,
        x: f32::from(request.x_decimm) * 0.1,
        z: f32::from(request.z_decimm) * 0.1,
        inclination: f32::from(request.inclination_twentieth_deg) * 0.05 * degree,
    };
    let mut job = PlanJob::with_method(
        &planner.hand,
        &object,
        &planner.method,
        &planner.search,
        1.0,
    );
    let at_once = loop {
        if let Some(plan) = job.advance(usize::MAX) {
            break plan.unwrap();
        }
    };
    // The units of work: its finger wraps, then the spirals' checks.
    let fingers = job.units();
    assert!(fingers > job.fingers_wrapped());
    let share = u32::from(planner.fingers_per_period);
    let slice = u32::from(planner.fingers_per_step);
    let periods = fingers.div_ceil(share);
    let mut result = None;
    let mut slices = 0;
    for period in 1..=periods {
        let mut calls = 0;
        outbox.clear();
        while controller.work(&mut outbox) {
            calls += 1;
        }
        calls += 1;
        slices += calls;
        if let Some(r) = outbox.as_slice().iter().find_map(|f| {
            match Message::parse(f, handctl_core::wire::NodeId::DEFAULT)
                .unwrap()
                .0
            {
                Message::PlanResult(r) => Some(r),
                _ => None,
            }
        }) {
            assert_eq!(period, periods, "done after {period} periods of {periods}");
            result = Some(r);
            break;
        }
        assert_eq!(calls, share / slice, "period {period}: {calls} slices");
        assert!(!controller.has_work(), "the share is spent until the tick");
        controller.poll(
            Instant::from_millis(20 + 20 * u64::from(period)),
            &mut outbox,
        );
        assert!(controller.has_work(), "the tick gives a new share");
    }
    let result = result.expect("no PlanResult");
    assert_eq!(
        i32::from(result.x_centimm),
        (at_once.posture.x * 100.0).round() as i32
    );
    assert_eq!(u32::from(result.evaluations), at_once.search.evaluations);
    assert_eq!(slices, fingers.div_ceil(slice), "slices of the plan");
}

/// The controller in process on the 100 random plans of the test below
/// (the firmware's timeline, bit for bit): every one planned, its first
/// sample streamed within 100 ms (five profile periods) of the request, as
/// `handctl bench target` checks on the firmware for the shipped plans,
/// no streamed sample striking the object (3D), and the stream without a
/// jump where the pre-shape hands over to the optimum's closings.
#[test]
fn the_controllers_time_to_first_sample_on_random_plans() {
    use handctl_core::controller::ControllerConfig;
    use handctl_host_sim::target::inproc::InProcess;
    let mut state = 0x1234_5678_9abc_def1u64;
    let (mut latencies, mut evaluations, mut results) = (Vec::new(), Vec::new(), Vec::new());
    let mut other_postures = 0;
    let (mut largest_step, mut deepest) = (0.0f64, f64::NEG_INFINITY);
    for k in 0..100 {
        let (radius, x, z, inclination) = random_object(k, &mut state);
        let text = format!(
            "name = \"random {k}\"\nrate_hz = 50.0\nduration_s = 1.0\n\n[object]\n\
             radius_mm = {radius}\nx_mm = {x}\nz_mm = {z}\ninclination_deg = {inclination}\n\n\
             [search]\nx_tolerance = 1e-4\nf_tolerance = 1e-4\nmax_evaluations = 400\n"
        );
        let path =
            std::env::temp_dir().join(format!("handctl-random-{}-{k}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let file = PlanFile::load(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        let report = handctl_host_sim::runs::plan::run(
            &file,
            &mut InProcess::new(ControllerConfig::default()),
            None,
        )
        .unwrap();
        assert_eq!(report.outcome, "planned", "plan {k}: {report:?}");
        assert!(
            report.first_sample_s <= 0.1 + 1e-9,
            "plan {k}: first sample {} s after the request",
            report.first_sample_s
        );
        // The pre-shape and its handover to the optimum's closings add no
        // jump: no joint moves more in a tick than twice what the pre-shape
        // and the closings of the host's plan do at their fastest (and the
        // wire's resolution).
        assert!(
            report.largest_step_deg <= 2.0 * report.plan_step_deg + 0.5,
            "plan {k}: a joint moved {} deg in a tick, the plan's paths at most {}",
            report.largest_step_deg,
            report.plan_step_deg
        );
        // No streamed sample strikes the object (3D, at the controller's
        // placement, to the wire's resolution), the early ones and the
        // handover included.
        assert!(
            report.deepest_sample_mm <= handctl_host_sim::runs::plan::SAMPLE_CLEARANCE_MM,
            "plan {k}: streamed sample {:?} {} mm inside",
            report.deepest_sample_at,
            report.deepest_sample_mm
        );
        deepest = deepest.max(report.deepest_sample_mm);
        largest_step = largest_step.max(report.largest_step_deg);
        other_postures += usize::from(!report.passed);
        latencies.push((report.first_sample_s * 1e3).round() as u32);
        evaluations.push(report.evaluations);
        results.push((report.result_s * 1e3).round() as u32);
    }
    latencies.sort_unstable();
    evaluations.sort_unstable();
    results.sort_unstable();
    println!(
        "100 random plans on the controller: evaluations min {} median {} max {}; \
         PlanResult after min {} median {} max {} ms; first sample after min {} median {} \
         max {} ms; at most {largest_step:.2} deg a tick; deepest streamed phalanx {deepest:.3} mm \
         (3D); final posture not the host's (a near tie across a feasibility wall, \
         docs/planner.md) {other_postures}",
        evaluations[0],
        evaluations[50],
        evaluations[99],
        results[0],
        results[50],
        results[99],
        latencies[0],
        latencies[50],
        latencies[99]
    );
}

/// The object of random plan `k` (radius, x, z in mm, inclination in
/// degrees): radius 15-50 mm, 10-80 mm between the object and the palm
/// (10-25 mm for every fourth plan), inclination -30 to 30 degrees.
fn random_object(k: usize, state: &mut u64) -> (f64, f64, f64, f64) {
    let radius = 15.0 + 35.0 * uniform(state);
    let gap = if k.is_multiple_of(4) {
        10.0 + 15.0 * uniform(state)
    } else {
        10.0 + 70.0 * uniform(state)
    };
    let x = 60.0 + 80.0 * uniform(state);
    let inclination = -30.0 + 60.0 * uniform(state);
    (radius, x, radius + gap, inclination)
}

/// A xorshift64 stream in `[0, 1)`: the random plans below are the same on
/// every run.
fn uniform(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// The objective's global minimum by a dense grid: 2 mm and 2 degree steps
/// over x in [-200, 220] mm and alpha in [-60, 60] degrees (every hand
/// placement that can reach an object of these plans), then 0.05 mm and
/// 0.05 degree steps over +-1.5 mm and +-2 degrees around the coarse best.
fn global_grid_minimum(hand: &PlannerHand<f64>, object: &Cylinder<f64>) -> (f64, f64, f64) {
    let f = |x: f64, a: f64| objective(hand, object, x, a.to_radians());
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for i in 0..=210 {
        for j in 0..=60 {
            let (x, a) = (-200.0 + 2.0 * f64::from(i), -60.0 + 2.0 * f64::from(j));
            let v = f(x, a);
            if v < best.0 {
                best = (v, x, a);
            }
        }
    }
    let (_, cx, ca) = best;
    for i in -30..=30 {
        for j in -40..=40 {
            let (x, a) = (cx + 0.05 * f64::from(i), ca + 0.05 * f64::from(j));
            let v = f(x, a);
            if v < best.0 {
                best = (v, x, a);
            }
        }
    }
    best
}

/// 100 random plans (seeded): radius 15-50 mm, inclination -30 to 30
/// degrees, the axis 60-140 mm along the palm and its surface 10-80 mm in
/// front of it, every fourth 10-25 mm (nearer than the palm's thickness,
/// so the hand must shift to clear it). The global search's optimum is
/// within 0.01 mm of the dense grid's minimum (or below it, between the
/// grid's points), no phalanx of its posture lies inside its clearance,
/// and each finger's closing (from the open hand and from the pre-shape)
/// keeps every phalanx clear at 400 instants, checked in 3D. `fminsearch`
/// from the seed's start misses half of them (docs/planner.md).
/// `--nocapture` prints the distribution.
#[test]
fn the_global_search_finds_the_global_minimum_of_random_plans() {
    use handctl_core::planner::SearchMethod;
    let hand = PlannerHand::<f64>::table_i();
    let options = NelderMeadOptions {
        x_tolerance: 1e-4,
        f_tolerance: 1e-4,
        max_evaluations: 400,
        max_iterations: 400,
    };
    let mut state = 0x1234_5678_9abc_def1u64;
    let (mut evaluations, mut gaps, mut seed_misses) = (Vec::new(), Vec::new(), 0);
    let mut closings = std::collections::BTreeMap::new();
    for k in 0..100 {
        let (radius, x, z, inclination) = random_object(k, &mut state);
        let object = Cylinder {
            radius,
            x,
            z,
            inclination: inclination.to_radians(),
        };
        let (grid, ..) = global_grid_minimum(&hand, &object);
        let plan = GraspPlan::searched(&hand, &object, &SearchMethod::global(), &options, 1.0)
            .unwrap_or_else(|e| panic!("plan {k} ({object:?}): {e}"));
        let above = plan.search.f - grid;
        assert!(
            above <= 0.01,
            "plan {k} ({object:?}): {} vs grid {grid}",
            plan.search.f
        );
        let (depth, finger, capsule) = deepest_capsule(&hand, &object, &plan.posture);
        assert!(
            depth <= 1e-6,
            "plan {k}: finger {finger} capsule {capsule} {depth} mm inside"
        );
        // Each finger's closing, from the open hand and from the pre-shape's
        // full extension, clear of the object at 400 instants (3D).
        let p = &plan.posture;
        for (i, path) in plan.paths.iter().enumerate() {
            *closings.entry(path.approach.name()).or_insert(0usize) += 1;
            for start in [0.0, -hand.mcp_extension] {
                let path = path.from_mcp(start);
                for s in 0..=400 {
                    let angles = path.at(f64::from(s) / 400.0, 1.0).unwrap();
                    let depth = capsule_depths(&hand, &object, p.x, p.alpha, i, angles)
                        .into_iter()
                        .skip(1)
                        .fold(f64::NEG_INFINITY, f64::max);
                    assert!(
                        depth <= 1e-6,
                        "plan {k}: finger {i} {} from {start} at {s}/400: {depth} mm inside",
                        path.approach.name()
                    );
                }
            }
        }
        let seed = GraspPlan::new(&hand, &object, [0.0, 5.0], &options, 1.0);
        seed_misses += usize::from(seed.map_or(true, |s| s.search.f > grid + 0.01));
        evaluations.push(plan.search.evaluations);
        gaps.push(above);
    }
    evaluations.sort_unstable();
    gaps.sort_by(f64::total_cmp);
    println!(
        "100 random plans: optimum - grid minimum (mm) min {:.4} median {:.4} max {:.4}; \
         evaluations min {} median {} max {}; fminsearch from [0, 5] misses {seed_misses}; \
         paths followed {closings:?}",
        gaps[0], gaps[50], gaps[99], evaluations[0], evaluations[50], evaluations[99]
    );
    assert!(
        seed_misses > 0,
        "the random plans no longer show what the global stage is for"
    );
}

/// The plan file's `method`: the global search unless it says
/// `fminsearch`, which needs a start; each misuse named.
#[test]
fn a_plan_file_names_its_search_method() {
    let text = std::fs::read_to_string(repository_root().join("plans/parallel.toml")).unwrap();
    assert!(matches!(
        plan_file("parallel.toml").method,
        handctl_core::planner::SearchMethod::Fminsearch { start: [0.0, 5.0] }
    ));
    let load = |edited: String| {
        let path = std::env::temp_dir().join(format!(
            "handctl-method-{}-{:x}.toml",
            std::process::id(),
            edited.len()
        ));
        std::fs::write(&path, edited).unwrap();
        let loaded = PlanFile::load(&path);
        let _ = std::fs::remove_file(&path);
        loaded
    };
    let global = text
        .replace("method = \"fminsearch\"\n", "")
        .replace("start = [0.0, 5.0]\n", "");
    let file = load(global.clone()).unwrap();
    assert_eq!(file.method, handctl_core::planner::SearchMethod::global());
    let plan = file.plan().unwrap();
    assert!(
        (plan.search.f - 756.9616777442).abs() < 1e-6,
        "{}",
        plan.search.f
    );
    for (edited, field, says) in [
        (
            text.replace("method = \"fminsearch\"\n", ""),
            "search.start",
            "takes no start",
        ),
        (
            text.replace("start = [0.0, 5.0]\n", ""),
            "search.start",
            "needs a start",
        ),
        (
            text.replace("\"fminsearch\"", "\"simplex\""),
            "search.method",
            "\"global\" or \"fminsearch\"",
        ),
        (
            global.replace("[search]\n", "[search]\nstarts = 9\n"),
            "search.starts",
            "1 to 4",
        ),
        (
            global.replace("[search]\n", "[search]\nscan_points = 2\n"),
            "search.scan_points",
            "3 to 1000",
        ),
        (
            text.replace("[search]\n", "[search]\nstarts = 2\n"),
            "search.scan_points",
            "belong to method",
        ),
    ] {
        let message = load(edited).unwrap_err().to_string();
        assert!(
            message.contains(field) && message.contains(says),
            "{message}"
        );
    }
}

/// A `PlanRequest` for an object nearer the palm than the palm's
/// thickness: the controller's global search plans it (from the aligned
/// hand over the axis, a joint started inside the object, and there was no
/// plan), and its stream ends in the host's plan or in an equal optimum
/// (here two, the hand shifted either way, within 0.01 mm).
#[test]
fn the_controller_plans_an_object_nearer_the_palm_than_its_thickness() {
    use handctl_core::controller::ControllerConfig;
    use handctl_host_sim::target::inproc::InProcess;
    let text = std::fs::read_to_string(repository_root().join("plans/parallel.toml")).unwrap();
    let near = text
        .replace("method = \"fminsearch\"\n", "")
        .replace("start = [0.0, 5.0]\n", "")
        .replace("z_mm = 100.0", "z_mm = 40.0");
    let path = std::env::temp_dir().join(format!("handctl-near-{}.toml", std::process::id()));
    std::fs::write(&path, near).unwrap();
    let file = PlanFile::load(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let report = handctl_host_sim::runs::plan::run(
        &file,
        &mut InProcess::new(ControllerConfig::default()),
        None,
    )
    .unwrap();
    assert!(report.passed, "{report:?}");
    assert_eq!(report.outcome, "planned");
    let fminsearch = GraspPlan::new(
        &file.hand,
        &file.object,
        [file.object.x - file.hand.palm, 0.0],
        &file.options,
        1.0,
    );
    let start = [file.object.x - file.hand.palm, 0.0];
    assert_eq!(
        fminsearch.err(),
        Some(handctl_core::planner::PlanError::InfeasibleStart(start)),
        "the aligned start is inside the object, and said so"
    );
    let words = handctl_core::planner::PlanError::InfeasibleStart(start).to_string();
    assert!(
        words.contains("start") && words.contains("inside the object"),
        "{words}"
    );
}
