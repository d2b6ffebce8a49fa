//! The seed 003 part of `docs/validation.md`: the three section-4
//! scenarios with case 1 and case 2, the accuracy against the noise level,
//! and the error budget (what the tracker reaches from exact joint angles,
//! from quantised ones, and with noise).

use crate::files::grasp::{GraspScenario, LOSS_TARGETS};
use crate::report::svg::{Series, line_chart};
use crate::runs::grasp::floor::compare;
use crate::runs::grasp::run::{GraspReport, rotation_error_deg, run_scenario};
use crate::runs::grasp::truth::ground_truth;
use crate::target::inproc::InProcess;
use handctl_core::controller::{ControllerConfig, GraspConfig};
use std::fmt::Write as _;
use std::path::Path;

/// The scenarios, in the paper's order.
pub const SCENARIOS: [&str; 3] = [
    "scenarios/grasp/cylinder-rotation.toml",
    "scenarios/grasp/free-cylinder.toml",
    "scenarios/grasp/box-translation.toml",
];

/// Noise levels of the sweep, counts rms.
pub const NOISE_LEVELS: [f64; 6] = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0];

/// The run of the per-seed table with the worst orientation.
struct WorstRun {
    worst_deg: f64,
    name: String,
    seed: u64,
    /// `(t s, orientation error deg)` per step.
    curve: Vec<(f64, f64)>,
}

/// The noise seeds of the per-seed table: the shipped scenarios' own (3, 4
/// and 5) among ten.
pub const NOISE_SEEDS: std::ops::RangeInclusive<u64> = 1..=10;

/// Below this noise (counts rms) the validation's runs turn the
/// plausibility check's stuck test off: a still joint's quantised reading
/// then keeps one code for a second or more (at 0.25 count, in one run of
/// ten on a channel whose angle sits mid-code; at 0.5, in one of about
/// 10^8), which the check rightly reports as a dead channel.
pub const STUCK_TEST_NOISE: f64 = 0.5;

/// Runs `scenario` in process; the plausibility check's stuck test is off
/// below [`STUCK_TEST_NOISE`].
pub fn run_inproc(scenario: &GraspScenario) -> Result<GraspReport, String> {
    let mut config = ControllerConfig::default();
    if scenario.noise_counts_rms < STUCK_TEST_NOISE {
        config.limits.stuck_samples = u16::MAX;
    }
    let mut target = InProcess::new(config);
    run_scenario(scenario, &mut target, None).map_err(|e| e.to_string())
}

/// The worst orientation error of the core's `f32` tracker fed the exact
/// joint angles (no sensor, no smoothing): the floor of the method in
/// `f32`. Degrees.
pub fn exact_readings_floor(scenario: &GraspScenario) -> Result<f64, String> {
    let truth = ground_truth(scenario).map_err(|e| e.to_string())?;
    let mut tracker = truth.tracker_f32(scenario.unknown).ok_or("no steps")?;
    let mut worst = 0.0f64;
    for step in truth.steps.iter().skip(1) {
        let outcome = tracker.step(step.state.q.map(|f| f.map(|x| x as f32)));
        if outcome.held {
            return Err(format!("held at t = {:.2} s", step.t_s));
        }
        worst = worst.max(rotation_error_deg(
            &outcome.orientation.map(f64::from),
            &step.state.orientation,
        ));
    }
    Ok(worst)
}

fn row(out: &mut String, label: &str, result: &Result<GraspReport, String>) -> std::fmt::Result {
    match result {
        Ok(r) => writeln!(
            out,
            "| {label} | {:.3} | {:.3} | {:.3} ({:.3}) | {:.3} | {} | {} |",
            r.dimension_error_mm,
            r.worst_position_mm,
            r.worst_orientation_deg,
            r.rms_orientation_deg,
            r.worst_joints_deg,
            r.held_steps,
            if r.passed { "yes" } else { "no" }
        ),
        Err(e) => writeln!(out, "| {label} | failed: {e} | | | | | no |"),
    }
}

/// The section, and the SVG of the noise sweep (written to `figure`).
pub fn markdown(root: &Path, figure: Option<&Path>) -> anyhow::Result<String> {
    let mut out = String::new();
    writeln!(out, "\n# Validation against seed 003: grasp tracking\n")?;
    writeln!(
        out,
        "Each scenario (`scenarios/grasp/*.toml`) runs through the controller in process exactly as\n\
         `handctl sim SCENARIO --json` does: the ground truth of the prescribed motion (the\n\
         fingers rolled in continuous time, docs/kinematics.md), the exoskeleton's own\n\
         potentiometers (offsets within 150 counts of\n\
         nominal, gains within 4 %, three channels wired inverted) read with 12-bit quantisation\n\
         and Gaussian noise, the two-pose calibration over {calibration} samples per pose, the\n\
         initial grasp averaged over 40 samples while the hand holds still, then one tracking step\n\
         per 50 Hz sample. Errors are the estimate's against the truth: dimension (R or l),\n\
         position, the angle of the rotation between estimated and true orientation, the six\n\
         re-solved joints. Targets: 0.1 mm, 0.3 mm, 0.5 degree, 0.3 degree.\n",
        calibration = crate::runs::grasp::run::CALIBRATION_SAMPLES,
    )?;
    writeln!(
        out,
        "## The three scenarios at 1 LSB of noise, case 1 and case 2\n"
    )?;
    writeln!(
        out,
        "| scenario, unknowns | dimension (mm) | position (mm) | orientation, worst (rms) (deg) | re-solved joints (deg) | steps held | targets met |\n|---|---|---|---|---|---|---|"
    )?;
    for file in SCENARIOS {
        let mut scenario = GraspScenario::load(&root.join(file))?;
        for case in ["case-1", "case-2"] {
            scenario.set_unknown(case).map_err(anyhow::Error::msg)?;
            let result = run_inproc(&scenario);
            row(&mut out, &format!("{}, {case}", scenario.name), &result)?;
        }
    }
    writeln!(
        out,
        "\nThe paper's figures, for comparison: diameter 51.6 against 51.2 mm (R off by 0.2 mm),\n\
         width 45.1 against 44.8 mm, re-solved joints within about 1.2 degrees, case 2 worse.\n"
    )?;

    let path = root.join(SCENARIOS[0]);
    let mut scenario = GraspScenario::load(&path)?;
    writeln!(
        out,
        "## Accuracy against the noise level ({})\n",
        scenario.name
    )?;
    writeln!(
        out,
        "Below half a count of noise (0 and 0.25 counts) the plausibility check's stuck\n\
         test is off: a still joint's quantised reading keeps one code for a second or\n\
         more, which the test rightly reports as a dead channel (a real potentiometer\n\
         shows at least a count of noise, docs/acquisition.md); everything else is as\n\
         above. The plot is `docs/figures/tracking-noise.svg`.\n"
    )?;
    writeln!(
        out,
        "| noise (counts rms) | unknowns | dimension (mm) | position (mm) | orientation, worst (rms) (deg) | re-solved joints (deg) | steps held | targets met |\n|---|---|---|---|---|---|---|---|"
    )?;
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for case in ["case-1", "case-2"] {
        scenario.set_unknown(case).map_err(anyhow::Error::msg)?;
        let (mut orientation, mut position, mut joints) = (Vec::new(), Vec::new(), Vec::new());
        for noise in NOISE_LEVELS {
            scenario.noise_counts_rms = noise;
            let result = run_inproc(&scenario);
            let mut line = String::new();
            row(&mut line, &format!("{noise} | {case}"), &result)?;
            out.push_str(&line);
            if let Ok(r) = &result {
                orientation.push((noise, r.worst_orientation_deg));
                position.push((noise, r.worst_position_mm));
                joints.push((noise, r.worst_joints_deg));
            }
        }
        curves.push((format!("{case} orientation (deg)"), orientation));
        curves.push((format!("{case} position (mm)"), position));
        curves.push((format!("{case} re-solved (deg)"), joints));
    }
    if let Some(figure) = figure {
        let series: Vec<Series<'_>> = curves
            .iter()
            .enumerate()
            .map(|(i, (name, points))| Series {
                name,
                points: points.clone(),
                dashed: i >= 3,
                colour: i % 3,
            })
            .collect();
        let named = |e: std::io::Error| {
            std::io::Error::new(e.kind(), format!("writing {}: {e}", figure.display()))
        };
        if let Some(dir) = figure.parent() {
            std::fs::create_dir_all(dir).map_err(named)?;
        }
        std::fs::write(
            figure,
            line_chart(
                "Worst errors against the reading noise (cylinder, 63 degrees)",
                "noise (counts rms)",
                "mm or degrees",
                &series,
            ),
        )
        .map_err(named)?;
    }

    writeln!(out, "\n## Ten noise seeds at 1 LSB, case 1\n")?;
    writeln!(
        out,
        "Each scenario as shipped with its noise seed replaced (`seed`, 1-10; the shipped ones are 3,\n\
         4 and 5): the reading noise and the hardware's offsets and gains drawn anew. Targets of\n\
         the tracking issue: position 0.3 mm, orientation 0.5 degree, re-solved joints 0.3 degree,\n\
         dimension 0.1 mm, worst case over the motion.\n"
    )?;
    writeln!(
        out,
        "| scenario, noise seed | dimension (mm) | position, worst (rms) (mm) | orientation, worst (rms) (deg) | re-solved joints (deg) | steps held |\n|---|---|---|---|---|---|"
    )?;
    // The worst run of the table: its orientation error against time.
    let mut worst_run: Option<WorstRun> = None;
    for file in SCENARIOS {
        let mut scenario = GraspScenario::load(&root.join(file))?;
        scenario.set_unknown("case-1").map_err(anyhow::Error::msg)?;
        scenario.noise_counts_rms = 1.0;
        let mut worst = [0.0f64; 4];
        for seed in NOISE_SEEDS {
            scenario.seed = seed;
            match run_inproc(&scenario) {
                Ok(r) => {
                    if worst_run
                        .as_ref()
                        .is_none_or(|w| r.worst_orientation_deg > w.worst_deg)
                    {
                        let curve = r
                            .per_step
                            .iter()
                            .map(|step| (step.t_s, step.orientation_deg))
                            .collect();
                        worst_run = Some(WorstRun {
                            worst_deg: r.worst_orientation_deg,
                            name: scenario.name.clone(),
                            seed,
                            curve,
                        });
                    }
                    writeln!(
                        out,
                        "| {}, seed {seed} | {:.3} | {:.3} ({:.3}) | {:.3} ({:.3}) | {:.3} | {} |",
                        scenario.name,
                        r.dimension_error_mm,
                        r.worst_position_mm,
                        r.rms_position_mm,
                        r.worst_orientation_deg,
                        r.rms_orientation_deg,
                        r.worst_joints_deg,
                        r.held_steps
                    )?;
                    for (w, v) in worst.iter_mut().zip([
                        r.dimension_error_mm.abs(),
                        r.worst_position_mm,
                        r.worst_orientation_deg,
                        r.worst_joints_deg,
                    ]) {
                        *w = w.max(v);
                    }
                }
                Err(e) => writeln!(
                    out,
                    "| {}, seed {seed} | failed: {e} | | | | |",
                    scenario.name
                )?,
            }
        }
        writeln!(
            out,
            "| **{}, worst of ten** | {:.3} | {:.3} | {:.3} | {:.3} | |",
            scenario.name, worst[0], worst[1], worst[2], worst[3]
        )?;
    }
    if let Some(WorstRun {
        worst_deg: worst,
        name,
        seed,
        curve,
    }) = worst_run
    {
        writeln!(
            out,
            "\nThe worst run, {name} with seed {seed} ({worst:.3} degrees), its orientation error at\n\
             every step: `docs/figures/tracking-worst-seed.svg`.\n\n\
             ![orientation error against time](figures/tracking-worst-seed.svg)"
        )?;
        if let Some(dir) = figure.and_then(Path::parent) {
            let path = dir.join("tracking-worst-seed.svg");
            let span = [
                curve.first().map_or(0.0, |p| p.0),
                curve.last().map_or(0.0, |p| p.0),
            ];
            let chart = line_chart(
                &format!("Orientation error, {name}, seed {seed}, 1 LSB, case 1"),
                "time (s)",
                "degrees",
                &[
                    Series {
                        name: "orientation error (deg)",
                        points: curve,
                        dashed: false,
                        colour: 0,
                    },
                    Series {
                        name: "target (0.5 deg)",
                        points: span.iter().map(|&t| (t, 0.5)).collect(),
                        dashed: true,
                        colour: 1,
                    },
                ],
            );
            std::fs::write(&path, chart)
                .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
        }
    }

    floor_section(&mut out, root)?;
    loss_section(&mut out, root)?;

    writeln!(out, "\n## Error budget of the orientation\n")?;
    writeln!(
        out,
        "| scenario | exact joint angles, f32 tracker (deg) | quantised, no noise (deg) | 1 LSB of noise (deg) | exact joint angles through the controller (deg) |\n|---|---|---|---|---|"
    )?;
    for file in SCENARIOS {
        let mut scenario = GraspScenario::load(&root.join(file))?;
        let floor = exact_readings_floor(&scenario)
            .map_or_else(|e| format!("failed: {e}"), |v| format!("{v:.3}"));
        scenario.noise_counts_rms = 0.0;
        let quantised = run_inproc(&scenario).map_or_else(
            |e| format!("failed: {e}"),
            |r| format!("{:.3}", r.worst_orientation_deg),
        );
        scenario.noise_counts_rms = 1.0;
        let noisy = run_inproc(&scenario).map_or_else(
            |e| format!("failed: {e}"),
            |r| format!("{:.3}", r.worst_orientation_deg),
        );
        let filtered = compare(&scenario, true, false).map_or_else(
            |e| format!("failed: {e}"),
            |c| format!("{:.3}", c.online.worst_orientation_deg),
        );
        writeln!(
            out,
            "| {} | {floor} | {quantised} | {noisy} | {filtered} |",
            scenario.name
        )?;
    }
    writeln!(
        out,
        "\nThe last column is the controller's grasp session fed the exact joint angles: its\n\
         initial grasp from the hold's average, then its tracker behind the reading window (the\n\
         quadratic over 31 samples read 7 periods back): what the window's fit and the initial\n\
         grasp cost without any sensor.\n"
    )?;
    Ok(out)
}

/// The tracking issue's orientation target against the offline floor: the
/// online worst within 0.5 degree, or, where 0.5 degree is below the
/// floor's worst, within 10 % of it.
pub fn floor_target_met(online_deg: f64, floor_deg: f64) -> bool {
    crate::runs::grasp::run::within_target_or_floor(online_deg, floor_deg, 0.5)
}

/// Tracking under uniform frame loss over the ten noise seeds.
fn loss_section(out: &mut String, root: &Path) -> anyhow::Result<()> {
    writeln!(out, "\n## Tracking under frame loss, ten noise seeds\n")?;
    writeln!(
        out,
        "Each scenario as shipped with its noise seed replaced (1-10), each potentiometer frame lost\n\
         with the given probability once tracking runs (`handctl sim FILE --loss P`; the loss draws\n\
         follow the seed). A sample that lost one finger's frame is tracked from the other\n\
         fingers' readings, that finger's joints fitted from its readings around the sample\n\
         described, or carried on by its own quadratic when its frames have been lost since;\n\
         a sample that lost two or three frames gives the fingers that came to the reading\n\
         window, and is answered where the window supports the sample described\n\
         (docs/reliability.md). Worst over the ten runs, over every pose frame and over\n\
         the fresh ones (not held: a step that did not converge, or one whose lost finger's\n\
         reading was too old to stand in, repeats the last good pose, flagged, while the\n\
         object moves on); the last column counts the samples without a\n\
         step that had three or four of their frames delivered, over the ten runs. The rows\n\
         without loss are the ten-seed table's worst, with the tracking targets.\n"
    )?;
    writeln!(
        out,
        "| scenario, frame loss | orientation worst (deg) | target | fresh steps' worst (deg) | position worst (mm) | target | tracked steps (of them with a frame lost, held) | untracked with three or four frames |\n|---|---|---|---|---|---|---|---|"
    )?;
    for file in SCENARIOS {
        let mut scenario = GraspScenario::load(&root.join(file))?;
        scenario.set_unknown("case-1").map_err(anyhow::Error::msg)?;
        scenario.noise_counts_rms = 1.0;
        for (loss, orientation_target, position_target) in LOSS_TARGETS {
            scenario.frame_loss = loss;
            let (mut orientation, mut fresh, mut position) = (0.0f64, 0.0f64, 0.0f64);
            let (mut steps, mut filled, mut held, mut untracked) = (0, 0, 0, 0);
            let mut failures = Vec::new();
            for seed in NOISE_SEEDS {
                scenario.seed = seed;
                match run_inproc(&scenario) {
                    Ok(r) => {
                        orientation = orientation.max(r.worst_orientation_deg);
                        fresh = (r.per_step.iter())
                            .filter(|e| !e.held)
                            .fold(fresh, |worst, e| worst.max(e.orientation_deg));
                        position = position.max(r.worst_position_mm);
                        steps += r.steps;
                        filled += r.filled_samples;
                        held += r.held_steps;
                        untracked += r.untracked_fillable;
                    }
                    Err(e) => failures.push(format!("seed {seed}: {e}")),
                }
            }
            let mark = |value: f64, target: f64| if value <= target { "met" } else { "missed" };
            writeln!(
                out,
                "| {}, {:.0} % loss | {orientation:.3} | {orientation_target} ({}) | {fresh:.3} | {position:.3} | {position_target} ({}) | {steps} ({filled}, {held}) | {untracked}{} |",
                scenario.name,
                loss * 100.0,
                mark(orientation, orientation_target),
                mark(position, position_target),
                if failures.is_empty() {
                    String::new()
                } else {
                    format!("; failed: {}", failures.join(", "))
                }
            )?;
        }
    }
    Ok(())
}

/// The offline floor beside the online tracker, per scenario and noise
/// seed ([`crate::runs::grasp::floor`]).
fn floor_section(out: &mut String, root: &Path) -> anyhow::Result<()> {
    writeln!(out, "\n## The offline floor: the best the readings allow\n")?;
    writeln!(
        out,
        "The same readings as above (the same potentiometers, noise draws and two-pose\n\
         calibration, by the core's own calibrator), given to two estimators: the controller's\n\
         own grasp session (`f32`: the initial grasp from the hold's average, then one tracking\n\
         step per sample behind the reading window, `host-sim/src/runs/grasp/floor.rs`\n\
         `online_run`) and the offline floor, a batch least squares over the whole run at once in\n\
         `f64` from the session's start (the initial grasp's pose, contacts and object; its\n\
         error is the same for both): every later sample's pose, contacts and all twelve joints\n\
         as unknowns, the tracker's own constraints (1'), (2'), (3') within 1 um, each reading\n\
         weighted by its noise, and a motion prior on the second differences of pose and joints\n\
         scaled to the largest the motion has (knowledge of the motion's scale that no online\n\
         estimator has; docs/kinematics.md has the formulation). Both are measured over the\n\
         samples the session described. The floor minimises the squared errors of the whole\n\
         run, so it bounds the rms from below rather than each run's worst: on a seed the\n\
         online worst can fall below it. The issue's test is the last but one column: the\n\
         online worst within 0.5 degree, or, where the floor is above 0.5 degree, within 10 % of\n\
         the floor's. The last column is the\n\
         batch without the prior (the maximum-likelihood estimate of each sample from the\n\
         readings and the constraints), for each scenario's shipped seed. Regenerated with this\n\
         document; one row for one run: `handctl sim FILE --seed S --floor` (the run's own\n\
         figures beside its floor, judged by the same rule).\n"
    )?;
    writeln!(
        out,
        "| scenario, noise seed | online tracker, worst (rms) (deg) | floor, worst (rms) (deg) | online / floor, worst | 0.5 degree, or 10 % of a floor above it | without the prior, worst (deg) |\n|---|---|---|---|---|---|"
    )?;
    let (mut below, mut total, mut met) = (0, 0, 0);
    let mut ratios: Vec<f64> = Vec::new();
    for file in SCENARIOS {
        let mut scenario = GraspScenario::load(&root.join(file))?;
        scenario.set_unknown("case-1").map_err(anyhow::Error::msg)?;
        scenario.noise_counts_rms = 1.0;
        let shipped = scenario.seed;
        let mut worst = [0.0f64; 2];
        for seed in NOISE_SEEDS {
            scenario.seed = seed;
            match compare(&scenario, false, seed == shipped) {
                Ok(c) => {
                    let ratio = c.online.worst_orientation_deg / c.floor.worst_orientation_deg;
                    ratios.push(ratio);
                    total += 1;
                    below += usize::from(c.floor.worst_orientation_deg <= 0.5);
                    let target = floor_target_met(
                        c.online.worst_orientation_deg,
                        c.floor.worst_orientation_deg,
                    );
                    met += usize::from(target);
                    worst[0] = worst[0].max(c.online.worst_orientation_deg);
                    worst[1] = worst[1].max(c.floor.worst_orientation_deg);
                    let ml = c
                        .maximum_likelihood
                        .map_or(String::new(), |e| format!("{:.3}", e.worst_orientation_deg));
                    writeln!(
                        out,
                        "| {}, seed {seed} | {:.3} ({:.3}) | {:.3} ({:.3}) | {ratio:.2} | {} | {ml} |",
                        scenario.name,
                        c.online.worst_orientation_deg,
                        c.online.rms_orientation_deg,
                        c.floor.worst_orientation_deg,
                        c.floor.rms_orientation_deg,
                        if target { "met" } else { "missed" },
                    )?;
                }
                Err(e) => writeln!(
                    out,
                    "| {}, seed {seed} | failed: {e} | | | | |",
                    scenario.name
                )?,
            }
        }
        writeln!(
            out,
            "| **{}, worst of ten** | {:.3} | {:.3} | | | |",
            scenario.name, worst[0], worst[1]
        )?;
    }
    let (low, high) = ratios
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
    let lag = GraspConfig::average_adult().lag;
    let reach = if below == total {
        "so with the whole run at once the readings allow 0.5 degree\non every run".to_string()
    } else {
        format!(
            "so on the other {} 0.5 degree is below what the readings allow",
            total - below
        )
    };
    writeln!(
        out,
        "\nThe floor is within 0.5 degree on {below} of the {total} runs,\n\
         {reach}; the online tracker's worst orientation is {low:.2}-{high:.2} times the\n\
         floor's, and meets the issue's test on {met} of the {total}. The floor\n\
         sees every later sample, the tracker the {lag} its frames' lag allows: the same batch\n\
         solved at every sample over the samples up to {lag} after it (the fixed-lag floor,\n\
         docs/kinematics.md, its table over seeds 1-30) is the figure for an answer that lags as\n\
         little."
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::floor_target_met;

    #[test]
    fn the_floor_loosens_the_target_only_where_it_is_above_half_a_degree() {
        assert!(floor_target_met(0.5, 0.2));
        // Below the floor's 0.48 by 10 %, but the floor allows 0.5.
        assert!(!floor_target_met(0.52, 0.48));
        assert!(floor_target_met(0.65, 0.6));
        assert!(!floor_target_met(0.67, 0.6));
        assert!(!floor_target_met(f64::NAN, 0.6));
    }
}
