//! `handctl plan FILE`: a power grasp planned on the host (seed 001), its
//! objective at one point, or the plan requested from a controller and its
//! stream checked.

use super::args::{self, FirmwareArgs, OutputArgs, TargetKind, ViewArgs};
use super::recording;
use crate::files::plan::PlanFile;
use crate::report::plan;
use crate::runs::plan as plan_run;
use anyhow::{Context, Result};
use clap::Args;
use handctl_core::calibration::Calibration;
use std::path::PathBuf;
use std::process::ExitCode;

/// Plan a power grasp (seed 001): the posture by Nelder-Mead, every phalanx
/// clear of the object, each finger's certified closing, the seed's spirals.
#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Plan file (e.g. plans/parallel.toml).
    file: PathBuf,
    #[command(flatten)]
    output: OutputArgs,
    /// Write the whole trajectory (joint angles per sample) to this CSV file.
    #[arg(long, conflicts_with = "target")]
    csv: Option<PathBuf>,
    /// Print only the objective at X_MM,ALPHA_DEG (JSON), for outside optimisers.
    #[arg(
        long,
        value_name = "X_MM,ALPHA_DEG",
        allow_hyphen_values = true,
        conflicts_with_all = ["target", "csv", "plot", "json"]
    )]
    eval: Option<String>,
    /// Draw the hand, the object, the closings' fingertip paths and the
    /// seed's spirals into this SVG (and the joint angles beside it).
    #[arg(long, conflicts_with = "target")]
    plot: Option<PathBuf>,
    /// Send the plan as a PlanRequest to a controller and check what it
    /// streams: inproc, qemu, socketcan:IFACE or slcan:HOST:PORT.
    #[arg(long, value_parser = args::target_kind)]
    target: Option<TargetKind>,
    #[command(flatten)]
    firmware: FirmwareArgs,
    /// With --target: write every frame, both directions, to this candump log.
    #[arg(long, requires = "target")]
    log: Option<PathBuf>,
    /// The plan in the Rerun viewer (the rerun build; docs/view.md): the
    /// object, the spirals, the fingers closing.
    #[command(flatten)]
    view: ViewArgs,
}

pub fn run(args: PlanArgs) -> Result<ExitCode> {
    let plan_file = PlanFile::load(&args.file)?;
    if args.view.given() && (args.target.is_some() || args.eval.is_some()) {
        return Err(args::usage_error(
            "--rerun, --rerun-spawn and --rerun-connect record the plan made here, not with \
             --target or --eval; for a controller's stream, record the bus (--log, then \
             `handctl monitor LOG --rerun FILE`)",
        ));
    }
    if let Some(kind) = &args.target {
        let mut target = args::open_target(
            kind,
            &args.firmware,
            args.output.json,
            Calibration::NOMINAL,
            handctl_core::wire::NodeId::DEFAULT,
        )?;
        let mut log = args::open_log(args.log.as_ref())?;
        let report = plan_run::run(&plan_file, target.as_mut(), log.as_mut());
        drop(target);
        let report = report?;
        args::close_log(log, args.log.as_ref())?;
        return args::finish(&report, args.output);
    }
    if let Some(point) = &args.eval {
        let (x, alpha) = point
            .split_once(',')
            .and_then(|(x, a)| Some((args::finite(x).ok()?, args::finite(a).ok()?)))
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "--eval wants two finite numbers X_MM,ALPHA_DEG, e.g. 20,0 (not {point:?})"
                )
            })?;
        let value = plan_file.objective(x, alpha);
        println!(
            "{}",
            serde_json::json!({"x_mm": x, "alpha_deg": alpha, "objective_mm": if value.is_finite() { Some(value) } else { None }})
        );
        return Ok(ExitCode::SUCCESS);
    }
    let file = &args.file;
    let planned = plan_file
        .plan()
        .map_err(|e| anyhow::anyhow!("{}: no plan: {e}", file.display()))?;
    let report = plan::report(&plan_file, &planned)
        .map_err(|e| anyhow::anyhow!("{}: trajectory: {e}", file.display()))?;
    let samples = plan::trajectory(&plan_file, &planned)
        .map_err(|e| anyhow::anyhow!("{}: trajectory: {e}", file.display()))?;
    let mut recording = recording::open(
        &args.view,
        "handctl plan",
        handctl_core::wire::NodeId::DEFAULT,
    )?;
    recording::plan(&mut recording, &plan_file, &planned, &samples)?;
    if let Some(path) = &args.csv {
        std::fs::write(path, plan::csv(&samples))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        std::fs::write(path, plan::svg(&plan_file, &planned))
            .with_context(|| format!("writing {}", path.display()))?;
        let angles = path.with_extension("angles.svg");
        std::fs::write(&angles, plan::angles_svg(&samples))
            .with_context(|| format!("writing {}", angles.display()))?;
        eprintln!("handctl: wrote {} and {}", path.display(), angles.display());
    }
    args::finish(&report, args.output)
}
