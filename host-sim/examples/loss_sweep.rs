//! Grasp tracking under uniform frame loss over a range of noise seeds: the
//! three grasp scenarios at 10, 30 and 50 % loss, each run the controller in
//! process exactly as `handctl sim FILE --seed S --loss P` runs it. Prints,
//! per scenario and loss, the worst orientation and position over the fresh
//! (not held) steps of the seeds, then every run that misses the loss
//! targets (orientation within 1 / 2 / 5 degrees, position within 0.5 / 1 /
//! 2 mm over the fresh steps, at most two held steps, no untracked sample
//! that had three of its four frames: `tracking_errors_under_random_frame_loss`'s
//! test) and the runs with a held step. 270 runs for 30 seeds, about 10 s
//! (release) on two cores.
//!
//! ```sh
//! cargo run --release -p handctl-host-sim --example loss_sweep -- 1 30
//! cargo run --release -p handctl-host-sim --example loss_sweep -- 1 30 8   # in bursts of 8 frames
//! ```

use handctl_core::controller::ControllerConfig;
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::runs::grasp::run::{GraspReport, run_scenario};
use handctl_host_sim::target::inproc::InProcess;
use std::sync::Mutex;

const SCENARIOS: [&str; 3] = [
    "scenarios/grasp/cylinder-rotation.toml",
    "scenarios/grasp/free-cylinder.toml",
    "scenarios/grasp/box-translation.toml",
];

/// Loss, and the orientation (degrees) and position (mm) targets there.
const LOSSES: [(f64, f64, f64); 3] = [(0.1, 1.0, 0.5), (0.3, 2.0, 1.0), (0.5, 5.0, 2.0)];

/// One run's figures over its fresh steps.
#[derive(Clone, Copy, Debug)]
struct Run {
    scenario: usize,
    loss: usize,
    seed: u64,
    orientation_deg: f64,
    position_mm: f64,
    held: usize,
    held_orientation_deg: f64,
    untracked_fillable: usize,
    rms_orientation_deg: f64,
}

fn run(scenario: usize, loss: usize, seed: u64, burst: Option<f64>) -> Result<Run, String> {
    let file = SCENARIOS[scenario];
    let mut grasp =
        GraspScenario::load(std::path::Path::new(file)).map_err(|e| format!("{file}: {e}"))?;
    grasp.seed = seed;
    grasp.frame_loss = LOSSES[loss].0;
    grasp.frame_loss_burst = burst;
    let mut target = InProcess::new(ControllerConfig::default());
    let report: GraspReport =
        run_scenario(&grasp, &mut target, None).map_err(|e| format!("{file} {seed}: {e}"))?;
    let worst = |held: bool, f: fn(&handctl_host_sim::runs::grasp::run::StepError) -> f64| {
        (report.per_step.iter())
            .filter(|e| e.held == held)
            .map(f)
            .fold(0.0, f64::max)
    };
    Ok(Run {
        scenario,
        loss,
        seed,
        orientation_deg: worst(false, |e| e.orientation_deg),
        position_mm: worst(false, |e| e.position_mm),
        held: report.held_steps,
        held_orientation_deg: worst(true, |e| e.orientation_deg),
        untracked_fillable: report.untracked_fillable,
        rms_orientation_deg: report.rms_orientation_deg,
    })
}

/// `FILE seed S at P %`.
fn label(r: &Run) -> String {
    format!(
        "{} seed {} at {:.0} %",
        SCENARIOS[r.scenario],
        r.seed,
        LOSSES[r.loss].0 * 100.0
    )
}

fn missed(r: &Run) -> bool {
    let (_, orientation, position) = LOSSES[r.loss];
    r.orientation_deg > orientation
        || r.position_mm > position
        || r.held > 2
        || r.untracked_fillable > 0
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize, default: u64| -> u64 {
        args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default)
    };
    let (from, to) = (number(0, 1), number(1, 10));
    let burst: Option<f64> = args.get(2).and_then(|s| s.parse().ok());
    let jobs: Vec<(usize, usize, u64)> = (0..SCENARIOS.len())
        .flat_map(|s| {
            (0..LOSSES.len()).flat_map(move |l| (from..=to).map(move |seed| (s, l, seed)))
        })
        .collect();
    let queue = Mutex::new(jobs.into_iter());
    let results = Mutex::new(Vec::new());
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let next = queue.lock().map(|mut q| q.next()).ok().flatten();
                    let Some((s, l, seed)) = next else { break };
                    let outcome = run(s, l, seed, burst);
                    if let Ok(mut r) = results.lock() {
                        r.push(outcome);
                    }
                }
            });
        }
    });
    let mut runs: Vec<Run> = Vec::new();
    for outcome in results.into_inner().unwrap_or_default() {
        match outcome {
            Ok(r) => runs.push(r),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        }
    }
    runs.sort_by_key(|r| (r.scenario, r.loss, r.seed));
    println!(
        "| scenario, seeds {from}-{to} | loss | orientation worst (deg) | orientation rms, mean (deg) | position worst (mm) | runs missing |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    for (s, file) in SCENARIOS.iter().enumerate() {
        for (l, (loss, _, _)) in LOSSES.iter().enumerate() {
            let these: Vec<&Run> = runs
                .iter()
                .filter(|r| r.scenario == s && r.loss == l)
                .collect();
            let worst = |f: fn(&Run) -> f64| these.iter().map(|r| f(r)).fold(0.0, f64::max);
            println!(
                "| {file} | {:.0} % | {:.3} | {:.3} | {:.3} | {} |",
                loss * 100.0,
                worst(|r| r.orientation_deg),
                these.iter().map(|r| r.rms_orientation_deg).sum::<f64>()
                    / these.len().max(1) as f64,
                worst(|r| r.position_mm),
                these.iter().filter(|r| missed(r)).count()
            );
        }
    }
    let misses: Vec<&Run> = runs.iter().filter(|r| missed(r)).collect();
    println!(
        "\nruns missing the loss targets: {} of {}",
        misses.len(),
        runs.len()
    );
    for r in &misses {
        println!(
            "  {}: orientation {:.3} deg, position {:.3} mm, {} held, {} untracked with three frames",
            label(r),
            r.orientation_deg,
            r.position_mm,
            r.held,
            r.untracked_fillable
        );
    }
    let held: Vec<&Run> = runs.iter().filter(|r| r.held > 0).collect();
    println!("runs with a held step: {}", held.len());
    for r in &held {
        println!(
            "  {}: {} held, the held poses' worst {:.3} deg",
            label(r),
            r.held,
            r.held_orientation_deg
        );
    }
}
