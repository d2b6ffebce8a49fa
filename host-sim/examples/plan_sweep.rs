//! Random grasp plans beyond the shipped scenarios' pace: each plan is one
//! of the three shipped grasp scenarios with its motion drawn anew (a
//! rotation of 15-70 degrees about an axis tilted from the object's `z` by
//! a Gaussian of 0.15 on each of `x` and `y`, a translation within 8 mm
//! across the palm and 2 mm out of it, over 0.8-2.5 s unless `--duration
//! A B` says otherwise) and a noise seed drawn too, run by the controller
//! in process as `handctl sim` runs it, twice: as shipped, and with the
//! reading window's bias test off (`GraspConfig::short_window` 0, the
//! whole window's quadratic alone). Prints each plan's worst orientation
//! both ways and, over the plans, the worst, the mean and how many meet
//! their targets (`handctl sim`'s verdict; under `--loss P` the loss
//! targets). A plan the hand cannot follow is refused by the truth and
//! counted apart. `--short L` and `--sigmas S` set the bias test's short
//! window and threshold (`GraspConfig::short_window`, `bias_sigmas`).
//!
//! ```sh
//! cargo run --release -p handctl-host-sim --example plan_sweep -- 7 40
//! cargo run --release -p handctl-host-sim --example plan_sweep -- 8 40 --loss 0.3
//! cargo run --release -p handctl-host-sim --example plan_sweep -- 9 40 --duration 2.5 5
//! ```

use handctl_core::controller::ControllerConfig;
use handctl_core::controller::grasp::{BIAS_SIGMAS, SHORT_WINDOW};
use handctl_host_sim::exoskeleton::operator::SplitMix64;
use handctl_host_sim::files::grasp::GraspScenario;
use handctl_host_sim::runs::grasp::run::{GraspReport, run_scenario};
use handctl_host_sim::target::inproc::InProcess;
use std::path::Path;

const SCENARIOS: [&str; 3] = [
    "scenarios/grasp/cylinder-rotation.toml",
    "scenarios/grasp/free-cylinder.toml",
    "scenarios/grasp/box-translation.toml",
];

/// The bias test's settings: `(short_window, bias_sigmas)`, `None` for
/// the shipped ones.
type Test = Option<(u8, f32)>;

/// `scenario` run in process with the bias test `test` (or as shipped), or
/// off.
fn run(scenario: &GraspScenario, tested: bool, test: Test) -> Result<GraspReport, String> {
    let mut config = ControllerConfig::default();
    if let Some(grasp) = config.grasp.as_mut() {
        if let Some((short, sigmas)) = test {
            grasp.short_window = short;
            grasp.bias_sigmas = sigmas;
        }
        if !tested {
            grasp.short_window = 0;
        }
    }
    let mut target = InProcess::new(config);
    run_scenario(scenario, &mut target, None).map_err(|e| e.to_string())
}

/// A uniform draw in `[lo, hi)`.
fn between(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.next_unit()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize, default: u64| -> u64 {
        args.get(i).and_then(|s| s.parse().ok()).unwrap_or(default)
    };
    let (seed, count) = (number(0, 7), number(1, 40));
    let flag = |name: &str, k: usize| -> Option<f64> {
        let at = args.iter().position(|a| a == name)?;
        args.get(at + k).and_then(|s| s.parse().ok())
    };
    let loss = flag("--loss", 1).unwrap_or(0.0);
    let (shortest, longest) = (
        flag("--duration", 1).unwrap_or(0.8),
        flag("--duration", 2).unwrap_or(2.5),
    );
    let test = match (flag("--short", 1), flag("--sigmas", 1)) {
        (None, None) => None,
        (short, sigmas) => Some((
            short.map_or(SHORT_WINDOW, |s| s as u8),
            sigmas.map_or(BIAS_SIGMAS, |s| s as f32),
        )),
    };
    let mut rng = SplitMix64::new(seed);
    let mut summary = [(0.0f64, 0.0f64, 0usize); 2];
    let (mut runs, mut refused) = (0usize, 0usize);
    for plan in 0..count {
        let file = SCENARIOS[(between(&mut rng, 0.0, 3.0) as usize).min(2)];
        let mut scenario = GraspScenario::load(Path::new(file)).unwrap_or_else(|e| {
            eprintln!("{file}: {e}");
            std::process::exit(1)
        });
        let rotation = between(&mut rng, 15.0, 70.0);
        let duration = between(&mut rng, shortest, longest);
        let axis = [0.15 * rng.next_gaussian(), 0.15 * rng.next_gaussian(), 1.0];
        let norm = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
        let translation = [
            between(&mut rng, -8.0, 8.0),
            between(&mut rng, -8.0, 8.0),
            between(&mut rng, -2.0, 2.0),
        ];
        scenario.seed = between(&mut rng, 1.0, 10_000.0) as u64;
        scenario.motion.axis = axis.map(|a| a / norm);
        scenario.motion.angle = rotation.to_radians();
        scenario.motion.translation = translation;
        scenario.motion.duration_s = duration;
        scenario.frame_loss = loss;
        let name = file.trim_start_matches("scenarios/grasp/");
        let (tested, whole) = match (run(&scenario, true, test), run(&scenario, false, test)) {
            (Ok(tested), Ok(whole)) => (tested, whole),
            (Err(e), _) | (_, Err(e)) => {
                refused += 1;
                println!("plan {plan:>2} {name}: refused: {e}");
                continue;
            }
        };
        runs += 1;
        for (sum, report) in summary.iter_mut().zip([&tested, &whole]) {
            sum.0 = sum.0.max(report.worst_orientation_deg);
            sum.1 += report.worst_orientation_deg;
            sum.2 += usize::from(report.passed);
        }
        let missed = if tested.passed {
            String::new()
        } else {
            format!(": {}", tested.misses.join("; "))
        };
        println!(
            "plan {plan:>2} {name}: {rotation:.0} deg in {duration:.2} s, seed {}: orientation worst {:.3} deg (bias test off {:.3}), targets {} ({}){missed}",
            scenario.seed,
            tested.worst_orientation_deg,
            whole.worst_orientation_deg,
            if tested.passed { "met" } else { "missed" },
            if whole.passed { "met" } else { "missed" },
        );
    }
    let n = runs.max(1) as f64;
    for (label, (worst, sum, met)) in ["as shipped", "bias test off"].iter().zip(summary) {
        println!(
            "{label}: worst {worst:.3} deg, mean {:.3} deg, targets met on {met} of {runs} plans",
            sum / n
        );
    }
    println!("plans refused (beyond the hand's reach): {refused}");
}
