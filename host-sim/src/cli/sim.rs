//! `handctl sim [SCENARIO]`: a joint scenario (every joint command against
//! the truth), a grasp scenario (the tracked pose against the ground truth),
//! or a joint scenario with a fault plan (every reaction judged).

use super::args::{self, OutputArgs, TargetArgs, TargetKind, ViewArgs};
use super::recording;
use crate::files::faults::FaultPlan;
use crate::files::grasp::GraspScenario;
use crate::files::scenario::Scenario;
use crate::report::grasp_plots;
use crate::runs::grasp::loss::FrameLoss;
use crate::runs::{faults, grasp, sim};
use anyhow::Result;
use clap::Args;
use handctl_core::calibration::Calibration;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::Ordering;

/// Run a scenario (default: the built-in open-close) and check every answer.
#[derive(Args, Debug)]
pub struct SimArgs {
    /// Scenario TOML file; the built-in scenarios/open-close.toml when absent.
    scenario: Option<PathBuf>,
    #[command(flatten)]
    target: TargetArgs,
    #[command(flatten)]
    output: OutputArgs,
    /// Write every frame, both directions, to this candump log.
    #[arg(long)]
    log: Option<PathBuf>,
    /// Override the scenario's noise seed.
    #[arg(long)]
    seed: Option<u64>,
    #[command(flatten)]
    grasp: GraspArgs,
    /// Joint scenarios: inject the faults of this file (e.g. faults/all.toml)
    /// and check every reaction (in process).
    #[arg(long, conflicts_with_all = ["noise", "unknown", "plot", "loss", "burst"])]
    faults: Option<PathBuf>,
    #[command(flatten)]
    view: ViewArgs,
}

/// The flags of grasp scenarios (files with an `[object]` table).
#[derive(Args, Debug)]
struct GraspArgs {
    /// Grasp scenarios: override the noise (counts rms, finite, 0 or more).
    #[arg(long, value_parser = args::non_negative, allow_hyphen_values = true)]
    noise: Option<f64>,
    /// Grasp scenarios: override the re-solved joints (case-1 or case-2).
    #[arg(long)]
    unknown: Option<String>,
    /// Grasp scenarios: write SVG plots (joints, pose against the truth,
    /// contact paths) into this directory.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Grasp scenarios: lose each potentiometer frame with this probability
    /// (0 to 1) once tracking runs.
    #[arg(long, value_parser = args::probability, allow_hyphen_values = true)]
    loss: Option<f64>,
    /// Grasp scenarios, with `--loss`: lose the frames in bursts of this
    /// many frames on average (a two-state Gilbert-Elliott stream of the
    /// same long-run loss, at most `L / (L + 1)`) rather than each on its
    /// own (whose runs are `1 / (1 - P)` frames on average).
    #[arg(long, requires = "loss", value_parser = args::burst_length)]
    burst: Option<f64>,
    /// Grasp scenarios: also compute the offline floor on the same readings
    /// (a batch estimator over the whole run, in f64; seconds to a minute)
    /// and judge the orientation by the tracking targets' rule: within the
    /// target, or within 10 % of the floor where the target is below it
    /// (docs/validation.md). Lossless runs only.
    #[arg(long, conflicts_with = "loss")]
    floor: bool,
}

impl GraspArgs {
    fn given(&self) -> bool {
        self.noise.is_some()
            || self.unknown.is_some()
            || self.plot.is_some()
            || self.loss.is_some()
            || self.burst.is_some()
            || self.floor
    }
}

pub fn run(args: SimArgs) -> Result<ExitCode> {
    if args.target.node != handctl_core::wire::NodeId::DEFAULT
        && (args.faults.is_some()
            || args
                .scenario
                .as_deref()
                .is_some_and(GraspScenario::is_grasp_file))
    {
        return Err(args::usage_error(
            "--node applies to joint scenarios; grasp and fault runs address node 1",
        ));
    }
    let grasp_file = args
        .scenario
        .as_deref()
        .filter(|path| GraspScenario::is_grasp_file(path));
    match (grasp_file, &args.faults) {
        (Some(path), _) => run_grasp(path, &args),
        (None, Some(plan)) => run_faults(plan, &args),
        (None, None) => run_joints(&args),
    }
}

fn run_grasp(path: &Path, args: &SimArgs) -> Result<ExitCode> {
    if args.faults.is_some() {
        return Err(args::usage_error(
            "--faults applies to the joint scenarios, not to grasp scenarios",
        ));
    }
    let mut scenario = GraspScenario::load(path)?;
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    if let Some(noise) = args.grasp.noise {
        scenario.noise_counts_rms = noise;
    }
    if let Some(unknown) = &args.grasp.unknown {
        scenario.set_unknown(unknown).map_err(anyhow::Error::msg)?;
    }
    if let Some(loss) = args.grasp.loss {
        scenario.frame_loss = loss;
    }
    if let Some(burst) = args.grasp.burst {
        scenario.frame_loss_burst = Some(burst);
        FrameLoss::new(scenario.frame_loss, Some(burst), scenario.seed)
            .map_err(args::usage_error)?;
    }
    if args.grasp.floor && scenario.frame_loss > 0.0 {
        return Err(args::usage_error(
            "--floor needs a lossless run: the floor is of every sample's readings (the scenario's frame_loss is not 0)",
        ));
    }
    let mut log = args::open_log(args.log.as_ref())?;
    let mut recording = recording::open(&args.view, "handctl sim", args.target.node)?;
    let mut target = args.target.open(args.output.json, Calibration::NOMINAL)?;
    let report = recording::run_viewed(&mut recording, target.as_mut(), |target| {
        grasp::run::run_scenario(&scenario, target, log.as_mut())
    })?;
    drop(target);
    let mut report = report?;
    args::close_log(log, args.log.as_ref())?;
    if args.grasp.floor {
        let comparison =
            grasp::floor::compare(&scenario, false, false).map_err(anyhow::Error::msg)?;
        let floor = comparison.floor;
        report.floor = Some(grasp::run::FloorFigures {
            worst_orientation_deg: floor.worst_orientation_deg,
            rms_orientation_deg: floor.rms_orientation_deg,
            worst_position_mm: floor.worst_position_mm,
            ratio: report.worst_orientation_deg / floor.worst_orientation_deg,
        });
        grasp::run::judge(&mut report, scenario.noise_counts_rms);
    }
    #[cfg(feature = "rerun")]
    if let Some(view) = recording.0.as_mut() {
        crate::view::truth::grasp(view, &scenario, &report)?;
    }
    if let Some(dir) = &args.grasp.plot {
        for file in grasp_plots::write_all(&report, dir)? {
            eprintln!("handctl: wrote {}", file.display());
        }
    }
    args::finish(&report, args.output)
}

fn joint_scenario(args: &SimArgs) -> Result<Scenario> {
    if args.grasp.given() {
        return Err(args::usage_error(
            "--noise, --unknown, --plot, --loss, --burst and --floor apply to grasp scenarios (files with an [object] table)",
        ));
    }
    let mut scenario = match &args.scenario {
        Some(path) => Scenario::load(path)?,
        None => Scenario::builtin()?,
    };
    if let Some(seed) = args.seed {
        scenario.seed = seed;
    }
    Ok(scenario)
}

fn run_faults(plan: &Path, args: &SimArgs) -> Result<ExitCode> {
    let scenario = joint_scenario(args)?;
    let plan = FaultPlan::load(plan)?;
    let mut log = args::open_log(args.log.as_ref())?;
    let mut recording = recording::open(&args.view, "handctl sim", args.target.node)?;
    let mut target = args
        .target
        .open(args.output.json, scenario.hand.calibration())?;
    let report = recording::run_viewed(&mut recording, target.as_mut(), |target| {
        faults::run(&scenario, &plan, target, log.as_mut())
    })??;
    args::close_log(log, args.log.as_ref())?;
    args::finish(&report, args.output)
}

fn run_joints(args: &SimArgs) -> Result<ExitCode> {
    let scenario = joint_scenario(args)?;
    let stop = args::interrupt_flag()?;
    let mut log = args::open_log(args.log.as_ref())?;
    let calibration = scenario.hand.calibration();
    if args.target.target == TargetKind::Qemu && calibration != Calibration::NOMINAL {
        eprintln!(
            "handctl: warning: the firmware runs the nominal calibration; {}'s sensors differ",
            scenario.hand.name
        );
    }
    let mut recording = recording::open(&args.view, "handctl sim", args.target.node)?;
    let mut target = args.target.open(args.output.json, calibration)?;
    let bar = if args.output.json || target.name() == "inproc" {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(scenario.samples() as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len} samples")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(format!("{} on {}", scenario.name, target.name()));
    let mut progress = |done: usize, _total: usize| {
        bar.set_position(done as u64);
        !stop.load(Ordering::Relaxed)
    };
    let report = recording::run_viewed(&mut recording, target.as_mut(), |target| {
        sim::run_at(
            args.target.node,
            &scenario,
            target,
            log.as_mut(),
            &mut progress,
        )
    })?;
    bar.finish_and_clear();
    drop(target);
    let report = report?;
    args::close_log(log, args.log.as_ref())?;
    #[cfg(feature = "rerun")]
    if let Some(view) = recording.0.as_mut() {
        crate::view::truth::joints(view, &scenario)?;
    }
    args::finish(&report, args.output)
}
