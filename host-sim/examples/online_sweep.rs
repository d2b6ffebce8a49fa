//! The controller's grasp session (`f32`, in process: the initial grasp
//! from the hold's average, then one tracking step per sample behind the
//! reading window) over a range of noise seeds of the three grasp
//! scenarios at one LSB: the worst orientation error of each run, the worst
//! and mean over the seeds, and how many runs are above the 0.5-degree
//! target. The same session and readings as docs/validation.md's floor
//! table (`online_run`), without the floor, so that a change to the
//! estimator is measured on many seeds in seconds (90 runs in about 12 s,
//! release).
//!
//! `--average H` scores the mean of the `2 H + 1` consecutive estimates
//! around each described sample instead of its own: a post-smoother of
//! the pose that needs `H` more samples of look-ahead than the frames'
//! lag, a probe of what more lag would buy (docs/kinematics.md).
//!
//! `--jig-deg A` calibrates on a jig with every channel at `A` degrees in
//! its second pose instead of the controller's default grasping pose
//! (docs/acquisition.md: 30 was the default before).
//!
//! ```sh
//! cargo run --release -p handctl-host-sim --example online_sweep -- 1 30
//! cargo run --release -p handctl-host-sim --example online_sweep -- 1 30 --average 3
//! cargo run --release -p handctl-host-sim --example online_sweep -- 1 30 --jig-deg 30
//! ```

use handctl_core::acquisition::{Jig, RECOMMENDED_SAMPLES};
use handctl_core::grasp::tracking::{TrackState, orthonormalise};
use handctl_core::posture::JointAngle;
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::runs::grasp::floor::{calibrated_readings_on, online_run};
use handctl_host_sim::runs::grasp::run::rotation_error_deg;
use handctl_host_sim::runs::grasp::truth::{Truth, ground_truth};
use nalgebra::Matrix3;

const SCENARIOS: [&str; 3] = [
    "scenarios/grasp/cylinder-rotation.toml",
    "scenarios/grasp/free-cylinder.toml",
    "scenarios/grasp/box-translation.toml",
];

/// The worst orientation error over `estimates` (`(sample, state)`, in
/// the order described), each averaged with its `half` neighbours on each
/// side where they describe consecutive samples.
fn worst_orientation(truth: &Truth, estimates: &[(usize, TrackState<f64>)], half: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for (i, (at, _)) in estimates.iter().enumerate() {
        let Some(around) = i
            .checked_sub(half)
            .and_then(|from| estimates.get(from..=i + half))
        else {
            continue;
        };
        let consecutive = around
            .iter()
            .zip(around.iter().skip(1))
            .all(|((a, _), (b, _))| *b == a + 1);
        let Some(step) = truth.steps.get(*at) else {
            continue;
        };
        if !consecutive {
            continue;
        }
        let sum: Matrix3<f64> = around.iter().map(|(_, s)| s.orientation).sum();
        let mean = orthonormalise(&(sum / around.len() as f64));
        worst = worst.max(rotation_error_deg(&mean, &step.state.orientation));
    }
    worst
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize, default: u64| -> u64 {
        args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default)
    };
    let (from, to) = (number(0, 1), number(1, 10));
    let half = args
        .iter()
        .position(|a| a == "--average")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(0);
    let jig = args
        .iter()
        .position(|a| a == "--jig-deg")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse::<f64>().ok())
        .map_or(Jig::DEFAULT, |deg| {
            Jig::uniform(JointAngle::from_millidegrees((deg * 1000.0).round() as i32))
        });
    let mut total_over = 0;
    for file in SCENARIOS {
        let mut scenario = GraspScenario::load(std::path::Path::new(file)).unwrap_or_else(|e| {
            eprintln!("{file}: {e}");
            std::process::exit(1)
        });
        scenario.noise_counts_rms = 1.0;
        let (mut worst, mut sum, mut runs, mut over) = (0.0f64, 0.0, 0u32, 0);
        let mut line = String::new();
        for seed in from..=to {
            scenario.seed = seed;
            let Ok(truth) = ground_truth(&scenario) else {
                eprintln!("{file} seed {seed}: no ground truth");
                continue;
            };
            let readings = calibrated_readings_on(&scenario, &truth, RECOMMENDED_SAMPLES, &jig);
            let Ok(online) = online_run(&scenario, &truth, &readings) else {
                eprintln!("{file} seed {seed}: the initial grasp did not end");
                continue;
            };
            let run = worst_orientation(&truth, &online.estimates, half);
            worst = worst.max(run);
            sum += run;
            runs += 1;
            over += usize::from(run > 0.5);
            line.push_str(&format!(" {run:.3}"));
        }
        total_over += over;
        println!(
            "{file}: worst {worst:.3} mean {:.3} above 0.5: {over} |{line}",
            sum / f64::from(runs.max(1))
        );
    }
    println!("runs above 0.5 degree: {total_over}");
}
