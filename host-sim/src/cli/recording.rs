//! The Rerun recording of a run (`--rerun`, `--rerun-spawn`,
//! `--rerun-connect`), for `sim`, `monitor`, `plan` and `circles`: with the `rerun` feature a
//! [`crate::view::View`], without it nothing, and asking for one is an error
//! that says how to build it.

use super::args::ViewArgs;
use crate::target::Target;
use anyhow::Result;
use handctl_core::wire::NodeId;

/// The recording asked for, if any.
#[cfg(feature = "rerun")]
pub struct Recording(pub Option<crate::view::View>);
/// Without the `rerun` feature there is none.
#[cfg(not(feature = "rerun"))]
pub struct Recording;

/// Opens the recording `args` ask for.
pub fn open(args: &ViewArgs, application: &'static str, node: NodeId) -> Result<Recording> {
    #[cfg(feature = "rerun")]
    {
        args.open(application, node).map(Recording)
    }
    #[cfg(not(feature = "rerun"))]
    {
        let _ = (application, node);
        args.refuse().map(|()| Recording)
    }
}

/// Runs `run` on `target`, with every frame that passes logged to the
/// recording when there is one.
pub fn run_viewed<R>(
    recording: &mut Recording,
    target: &mut dyn Target,
    run: impl FnOnce(&mut dyn Target) -> R,
) -> Result<R> {
    #[cfg(feature = "rerun")]
    if let Some(view) = recording.0.as_mut() {
        let mut viewed = crate::target::viewed::Viewed::new(target, view);
        let result = run(&mut viewed);
        if let Some(error) = viewed.error.take() {
            return Err(error.context("writing the Rerun recording"));
        }
        return Ok(result);
    }
    #[cfg(not(feature = "rerun"))]
    let Recording = recording;
    Ok(run(target))
}

/// A planned grasp and its trajectory into the recording, when there is one.
pub fn plan(
    recording: &mut Recording,
    file: &crate::files::plan::PlanFile,
    planned: &handctl_core::planner::GraspPlan<f64>,
    samples: &[crate::report::plan::Sample],
) -> Result<()> {
    #[cfg(feature = "rerun")]
    if let Some(view) = recording.0.as_mut() {
        view.plan(file, planned, samples)?;
        view.flush()?;
    }
    #[cfg(not(feature = "rerun"))]
    let _ = (recording, file, planned, samples);
    Ok(())
}

/// A circle configuration at each of its roots into the recording, when
/// there is one.
pub fn circles(
    recording: &mut Recording,
    problem: &crate::files::circles::CircleProblem,
    report: &crate::files::circles::CircleReport,
) -> Result<()> {
    #[cfg(feature = "rerun")]
    if let Some(view) = recording.0.as_mut() {
        view.circles(problem, report)?;
        view.flush()?;
    }
    #[cfg(not(feature = "rerun"))]
    let _ = (recording, problem, report);
    Ok(())
}
