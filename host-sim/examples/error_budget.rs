//! The grasp tracker's orientation error taken apart, for one scenario over
//! noise seeds 1-10: the core's `f64` tracker, solved to convergence from
//! the controller's own start (its initial grasp from the hold's readings),
//! fed
//!
//! * the truth's joints: the start's error alone, carried along;
//! * the truth's joints plus the readings' mean error over the run: their
//!   static part, the two-pose calibration's;
//!
//! beside the controller's own worst (`handctl sim SCENARIO --seed S`:
//! the noise's part as well), with the calibration averaging 50 samples a
//! pose and then the recommended 250 (`RECOMMENDED_SAMPLES`). Worst orientation error over the
//! motion, degrees; the static error is the largest channel's mean reading
//! error, in counts.
//!
//! ```sh
//! cargo run --release -p handctl-host-sim --example error_budget -- scenarios/grasp/cylinder-rotation.toml
//! ```

use handctl_core::acquisition::RECOMMENDED_SAMPLES;
use handctl_core::grasp::tracking::{CASE_1, TRACKING_OPTIONS, TrackState, track};
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::runs::grasp::floor::{calibrated_readings_after, online_run};
use handctl_host_sim::runs::grasp::run::rotation_error_deg;
use handctl_host_sim::runs::grasp::truth::{Truth, ground_truth};
use nalgebra::Vector3;

type Joints = [[f64; 4]; 3];

/// One count of the nominal 300 degrees over 4096, in radians.
const COUNT_RAD: f64 = 300.0 / 4096.0 * core::f64::consts::PI / 180.0;

/// The worst orientation error of the tracker fed `joints` from `start`
/// (at sample `first`) over the rest of the run.
fn tracked_worst(
    truth: &Truth,
    start: &TrackState<f64>,
    surfaces: &[handctl_core::grasp::tracking::Surface<f64>; 3],
    first: usize,
    joints: &[Joints],
) -> f64 {
    let mut state = *start;
    let mut motion = (Vector3::zeros(), Vector3::zeros());
    let mut worst: f64 = 0.0;
    for (k, step) in truth.steps.iter().enumerate().skip(first + 1) {
        if let Ok((next, moved)) = track(
            &truth.fingers,
            surfaces,
            &state,
            joints[k],
            &CASE_1,
            motion,
            &TRACKING_OPTIONS,
        ) {
            state = next;
            motion = (moved.delta_position, moved.delta_theta);
        }
        worst = worst.max(rotation_error_deg(
            &state.orientation,
            &step.state.orientation,
        ));
    }
    worst
}

fn main() {
    let Some(file) = std::env::args().nth(1) else {
        eprintln!("usage: error_budget SCENARIO.toml");
        std::process::exit(2);
    };
    let mut scenario = GraspScenario::load(std::path::Path::new(&file)).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    println!(
        "| seed | samples a pose | static error, largest (counts) | controller | truth's joints | truth's + static |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    for seed in 1..=10 {
        scenario.seed = seed;
        let Ok(truth) = ground_truth(&scenario) else {
            eprintln!("seed {seed}: no ground truth");
            continue;
        };
        for samples in [50, RECOMMENDED_SAMPLES] {
            let readings = calibrated_readings_after(&scenario, &truth, samples);
            let Ok(online) = online_run(&scenario, &truth, &readings) else {
                eprintln!("seed {seed}: the initial grasp did not end");
                continue;
            };
            let controller = online
                .estimates
                .iter()
                .map(|(at, s)| {
                    rotation_error_deg(&s.orientation, &truth.steps[*at].state.orientation)
                })
                .fold(0.0, f64::max);
            let exact: Vec<Joints> = truth.steps.iter().map(|s| s.state.q).collect();
            let n = readings.len() as f64;
            let mut mean = [[0.0; 4]; 3];
            for (r, e) in readings.iter().zip(&exact) {
                for f in 0..3 {
                    for j in 0..4 {
                        mean[f][j] += (r[f][j] - e[f][j]) / n;
                    }
                }
            }
            let largest = mean.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())) / COUNT_RAD;
            let biased: Vec<Joints> = exact
                .iter()
                .map(|e| core::array::from_fn(|f| core::array::from_fn(|j| e[f][j] + mean[f][j])))
                .collect();
            let (first, start, surfaces) = (online.started_at, &online.start, &online.surfaces);
            println!(
                "| {seed} | {samples} | {largest:.2} | {controller:.3} | {:.3} | {:.3} |",
                tracked_worst(&truth, start, surfaces, first, &exact),
                tracked_worst(&truth, start, surfaces, first, &biased),
            );
        }
    }
}
