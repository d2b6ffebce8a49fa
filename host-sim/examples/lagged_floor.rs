//! The fixed-lag floor: docs/validation.md's offline floor
//! (`host-sim/src/runs/grasp/floor.rs`: the same constraints, readings,
//! weights and motion prior, the same start) solved once for every newest
//! sample over all the samples up to it, and each sample's estimate taken
//! `LAG` samples after it came: the best an estimator with the same models
//! gets when it answers `LAG` samples behind, as the controller does (its
//! frames carry a lag of at most 7). The whole-run floor sees every later
//! sample; this one sees `LAG`. Printed beside the controller's own session
//! on the same readings (`online_run`), both over the samples the session
//! described, for noise seeds `FROM..=TO` of the three grasp scenarios at
//! one LSB.
//!
//! Each solve is the batch over every sample from the start (warm started
//! from the previous one), so a run of 200 samples costs 200 batch solves:
//! about 45 s a run (release), the runs spread over the machine's cores.
//!
//! ```sh
//! cargo run --release -p handctl-host-sim --example lagged_floor -- 1 10 7
//! ```

use handctl_core::grasp::tracking::TrackState;
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::runs::grasp::floor::{
    Batch, BatchOptions, MotionPrior, calibrated_readings, online_run,
};
use handctl_host_sim::runs::grasp::run::rotation_error_deg;
use handctl_host_sim::runs::grasp::truth::ground_truth;
use std::collections::BTreeMap;

const SCENARIOS: [&str; 3] = [
    "scenarios/grasp/cylinder-rotation.toml",
    "scenarios/grasp/free-cylinder.toml",
    "scenarios/grasp/box-translation.toml",
];

/// One run's worst orientation errors (degrees): the session's and the
/// fixed-lag floor's, over the samples the session described.
#[derive(Clone, Copy, Debug)]
struct Worst {
    online: f64,
    lagged_floor: f64,
}

/// The fixed-lag floor and the session on `file` at noise seed `seed`.
fn run(file: &str, seed: u64, lag: usize) -> Result<Worst, String> {
    let mut scenario =
        GraspScenario::load(std::path::Path::new(file)).map_err(|e| format!("{file}: {e}"))?;
    scenario.seed = seed;
    scenario.noise_counts_rms = 1.0;
    let truth = ground_truth(&scenario).map_err(|e| format!("no ground truth: {e}"))?;
    let readings = calibrated_readings(&scenario, &truth);
    let online = online_run(&scenario, &truth, &readings)?;
    let first = online.started_at;
    let options = BatchOptions {
        // One LSB of quantisation is 1/sqrt(12) LSB rms beside the noise.
        reading_sigma_rad: BatchOptions::default().reading_sigma_rad
            * (scenario.noise_counts_rms.powi(2) + 1.0 / 12.0).sqrt(),
        ..BatchOptions::default()
    };
    let truths: Vec<TrackState<f64>> = truth.steps.iter().map(|s| s.state).collect();
    let batch = Batch {
        fingers: &truth.fingers,
        surfaces: &online.surfaces,
        options,
        prior: Some(MotionPrior::of_truth(&truths[first..])),
        before_start: Some(online.start),
    };
    let described: BTreeMap<usize, &TrackState<f64>> =
        online.estimates.iter().map(|(at, s)| (*at, s)).collect();
    let mut worst = Worst {
        online: 0.0,
        lagged_floor: 0.0,
    };
    let mut guess: Vec<TrackState<f64>> = Vec::new();
    for newest in first + 1..readings.len() {
        let last = guess.last().copied().unwrap_or(online.start);
        guess.push(last);
        let (estimate, _) = batch.solve(&online.start, &readings[first + 1..=newest], &guess);
        guess = estimate;
        // The sample `lag` behind the newest is answered now, once.
        let Some(at) = newest.checked_sub(lag).filter(|at| *at > first) else {
            continue;
        };
        let (Some(session), Some(floor), Some(truth)) = (
            described.get(&at),
            guess.get(at - first - 1),
            truths.get(at),
        ) else {
            continue;
        };
        worst.online = worst
            .online
            .max(rotation_error_deg(&session.orientation, &truth.orientation));
        worst.lagged_floor = worst
            .lagged_floor
            .max(rotation_error_deg(&floor.orientation, &truth.orientation));
    }
    Ok(worst)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize, default: u64| -> u64 {
        args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default)
    };
    let (from, to) = (number(0, 1), number(1, 10));
    let lag = usize::try_from(number(2, 7)).unwrap_or(7);
    let jobs: Vec<(&str, u64)> = SCENARIOS
        .iter()
        .flat_map(|file| (from..=to).map(move |seed| (*file, seed)))
        .collect();
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(BTreeMap::new());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(file, seed)) = jobs.get(i) else {
                        break;
                    };
                    let worst = run(file, seed, lag);
                    if let Ok(mut results) = results.lock() {
                        results.insert(i, worst);
                    }
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_default();
    println!(
        "| scenario, noise seed | session, worst (deg) | lag-{lag} floor, worst (deg) | session / floor | 0.5 degree or within 10 % of the lag-{lag} floor |"
    );
    println!("|---|---:|---:|---:|---|");
    for (i, (file, seed)) in jobs.iter().enumerate() {
        match results.get(&i) {
            Some(Ok(w)) => {
                let met = w.online <= 0.5 || w.online <= 1.1 * w.lagged_floor;
                println!(
                    "| {file} seed {seed} | {:.3} | {:.3} | {:.2} | {} |",
                    w.online,
                    w.lagged_floor,
                    w.online / w.lagged_floor.max(1e-9),
                    if met { "met" } else { "missed" }
                );
            }
            Some(Err(e)) => println!("| {file} seed {seed} | {e} | | | |"),
            None => println!("| {file} seed {seed} | not run | | | |"),
        }
    }
}
