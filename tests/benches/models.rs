//! Host benchmarks of the seed-000 models: `cargo bench -p handctl-tests`.
//! Target instruction counts are measured separately, under QEMU.

use criterion::{Criterion, criterion_group, criterion_main};
use handctl_core::circles::RootOptions;
use handctl_core::joint_model::{Bend, Phalanges, TipSurrogate, WrapFinger};
use handctl_host_sim::files::circles::CircleProblem;
use std::hint::black_box;

fn case_index<T: handctl_core::real::Real>() -> WrapFinger<T> {
    let p = Phalanges {
        thickness: [15.1, 13.1, 9.4, 4.9].map(T::of),
        length: [45.4, 22.9, 17.6].map(T::of),
    };
    WrapFinger::new(p, Bend::Flexion).expect("the case-study finger is valid")
}

fn models(c: &mut Criterion) {
    let f64_finger = case_index::<f64>();
    let f32_finger = case_index::<f32>();
    c.bench_function("wrap model: angles + joints + tip, f64", |b| {
        b.iter(|| f64_finger.posture(black_box(31.0)))
    });
    c.bench_function("wrap model: angles + joints + tip, f32", |b| {
        b.iter(|| f32_finger.posture(black_box(31.0f32)))
    });
    let surrogate = TipSurrogate::fit(&f64_finger, 25.0, 240.0, 216, 5, 3).expect("fit");
    c.bench_function("surrogate: tip x (degree 5) + y (degree 3), f64", |b| {
        b.iter(|| {
            let r = black_box(31.0);
            (surrogate.x.eval(r), surrogate.y.eval(r))
        })
    });
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let trio = CircleProblem::load(&root.join("examples/circles/trio.toml")).expect("example");
    let mut group = c.benchmark_group("circles");
    group.sample_size(10);
    group.bench_function("TRIO: every root of eq. 3-5 in [1, 240] mm", |b| {
        b.iter(|| trio.solve(black_box(&RootOptions::default())))
    });
    group.finish();

    // One tracking step of a cylinder held by three fingertips (24 unknowns).
    use handctl_core::grasp::tracking::{CASE_1, TRACKING_OPTIONS, follow, track};
    let (start, surfaces) = handctl_tests::grasp::planted_cylinder().tracking_start();
    let f = handctl_tests::grasp::fingers();
    let delta = nalgebra::Vector3::new(0.0, 0.0, 0.5f64.to_radians());
    let mut readings = start.q;
    for (i, reading) in readings.iter_mut().enumerate() {
        *reading = follow(
            &f[i],
            &surfaces[i],
            &start,
            i,
            start.position,
            delta,
            &TRACKING_OPTIONS,
        )
        .expect("the ground truth step converges")
        .0;
    }
    let mut group = c_group(c);
    group.bench_function("tracking: one 0.5 degree step, 24 unknowns, f64", |b| {
        b.iter(|| {
            track(
                &f,
                &surfaces,
                black_box(&start),
                readings,
                &CASE_1,
                (nalgebra::Vector3::zeros(), nalgebra::Vector3::zeros()),
                &TRACKING_OPTIONS,
            )
        })
    });
    // The controller's tracker: f32, one step of the cylinder scenario in
    // the middle of its motion (readings exact).
    let scenario = handctl_host_sim::files::grasp::GraspScenario::load(
        &handctl_tests::repository_root().join("scenarios/grasp/cylinder-rotation.toml"),
    )
    .expect("the scenario loads");
    let truth = handctl_host_sim::runs::grasp::truth::ground_truth(&scenario).expect("truth");
    let mut tracker = truth.tracker_f32(CASE_1).expect("a tracker");
    let middle = truth.steps.len() / 2;
    for step in &truth.steps[1..middle] {
        tracker.step(step.state.q.map(|f| f.map(|x| x as f32)));
    }
    let readings = truth.steps[middle].state.q.map(|f| f.map(|x| x as f32));
    group.bench_function(
        "tracking: one 50 Hz step of the cylinder scenario, f32",
        |b| {
            b.iter(|| {
                let mut t = tracker;
                t.step(black_box(readings))
            })
        },
    );
    group.finish();
}

fn c_group(c: &mut Criterion) -> criterion::BenchmarkGroup<'_, criterion::measurement::WallTime> {
    let mut group = c.benchmark_group("tracking");
    group.sample_size(20);
    group
}

/// The power-grasp planner: Nelder-Mead over (x, alpha) from the plan
/// files' start, f64 as `handctl plan` runs it and f32 as the controller.
fn planner(c: &mut Criterion) {
    use handctl_core::planner::{Cylinder, GraspPlan, PlannerHand};
    use handctl_core::solver::NelderMeadOptions;
    let mut group = c.benchmark_group("planner");
    group.sample_size(10);
    group.bench_function("plan: inclined cylinder, f64, start [0, 5]", |b| {
        let hand = PlannerHand::<f64>::table_i();
        let object = Cylinder::seed(20f64.to_radians());
        b.iter(|| {
            GraspPlan::new(
                &hand,
                black_box(&object),
                [0.0, 5.0],
                &NelderMeadOptions::fminsearch(2),
                1.0,
            )
        })
    });
    group.bench_function(
        "plan: inclined cylinder, f32, as the controller plans it",
        |b| {
            let config = handctl_core::controller::PlannerConfig::table_i();
            let object = Cylinder::seed(20f32.to_radians());
            let start = [95.0 - config.hand.palm / 20f32.to_radians().cos(), 20.0];
            b.iter(|| GraspPlan::new(&config.hand, black_box(&object), start, &config.search, 1.0))
        },
    );
    group.bench_function("one finger's share of eq. (1), f32", |b| {
        let hand = PlannerHand::<f32>::table_i();
        let object = Cylinder::seed(20f32.to_radians());
        let alpha = 20f32.to_radians();
        let map = handctl_core::planner::SectionMap::new(&object, alpha).expect("a map");
        b.iter(|| {
            handctl_core::planner::finger_posture(&hand, black_box(&object), &map, 15.19, alpha, 1)
        })
    });
    group.bench_function(
        "one sample of a streamed plan (three fingers' IK), f32",
        |b| {
            let config = handctl_core::controller::PlannerConfig::table_i();
            let object = Cylinder::seed(20f32.to_radians());
            let plan = GraspPlan::new(&config.hand, &object, [15.19, 20.0], &config.search, 1.0)
                .expect("a plan");
            b.iter(|| plan.angles_at(black_box(0.5f32)))
        },
    );
    group.bench_function("objective: one evaluation of eq. (1), f64", |b| {
        let hand = PlannerHand::<f64>::table_i();
        let object = Cylinder::seed(20f64.to_radians());
        b.iter(|| handctl_core::planner::objective(&hand, black_box(&object), 15.0, 0.35))
    });
    group.finish();
}

/// The per-frame and per-finger stages the firmware's probes measure, and
/// whole controller steps, on the host.
fn stages(c: &mut Criterion) {
    use handctl_core::Instant;
    use handctl_core::controller::{Controller, ControllerConfig, Outbox, RECOMMENDED_OUTBOX};
    use handctl_core::wire::{Decoder, Encoder, JointCommand, Message, PotSamples};
    let mut group = c.benchmark_group("stages");
    let mut encoder = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let frame = encoder.encode(&PotSamples::saturating(0, [1000, 2000, 3000, 4000]).into());
    group.bench_function("decode: one frame (CRC, counter, fields)", |b| {
        b.iter(|| {
            let mut decoder = Decoder::new(handctl_core::wire::NodeId::DEFAULT, 3);
            decoder.decode(black_box(&frame))
        })
    });
    let command: Message =
        JointCommand::from_angles(1, false, [handctl_core::posture::JointAngle::ZERO; 4])
            .expect("a command")
            .into();
    group.bench_function("encode: one frame", |b| {
        b.iter(|| encoder.encode(black_box(&command)))
    });
    let config = ControllerConfig::default();
    let counts: [u16; 16] = core::array::from_fn(|c| 1500 + 37 * c as u16);
    group.bench_function("calibration: one sample of 16 channels", |b| {
        b.iter(|| config.calibration.posture(black_box(&counts)).channels())
    });
    let lms = handctl_core::kinematics::LmsHand::<f32>::average_adult();
    let [_, index, _] = lms.tracking_fingers();
    group.bench_function("kinematics: one LMS finger's fingertip frame, f32", |b| {
        b.iter(|| index.fingertip_frame(black_box([0.1, 0.5, 0.6, 0.4])))
    });
    let finger = case_index::<f32>();
    let lo = finger.interval().min + 10.0;
    let surrogate =
        handctl_core::joint_model::FingerSurrogate::fit(&finger, lo, 240.0).expect("a fit");
    group.bench_function("surrogate: joints and tip of one finger, f32", |b| {
        b.iter(|| surrogate.eval(black_box(31.0f32)))
    });
    // Whole controller steps: one complete sample in exoskeleton mode (four
    // frames, the commands, a heartbeat at times).
    let mut controller = Controller::new(ControllerConfig::default());
    let mut host = Encoder::new(handctl_core::wire::NodeId::DEFAULT);
    let mut t = 0u64;
    group.bench_function("step: one exoskeleton sample, no grasp", |b| {
        b.iter(|| {
            t += 20;
            let frames: Vec<_> = (0..4u8)
                .map(|g| host.encode(&PotSamples::saturating(g, [2048; 4]).into()))
                .collect();
            let mut outbox = Outbox::<RECOMMENDED_OUTBOX>::new();
            controller.step(Instant::from_millis(t), &frames, &mut outbox);
            outbox.len()
        })
    });
    group.finish();
}

criterion_group!(benches, models, planner, stages);
criterion_main!(benches);
