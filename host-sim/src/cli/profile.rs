//! `handctl profile [FILE]`: radius profiles streamed in profile mode, every
//! joint command checked against the wrap model (seed 000).

use super::args::{self, OutputArgs, TargetArgs};
use crate::files::profile::ProfileScenario;
use crate::runs::profile;
use crate::target::logged::Logged;
use anyhow::Result;
use clap::Args;
use handctl_core::calibration::Calibration;
use std::path::PathBuf;
use std::process::ExitCode;

/// Send radius profiles in profile mode and check every joint command
/// against the wrap model.
#[derive(Args, Debug)]
pub struct ProfileArgs {
    /// Profile scenario file; the built-in profiles/grasp.toml when absent.
    file: Option<PathBuf>,
    #[command(flatten)]
    target: TargetArgs,
    #[command(flatten)]
    output: OutputArgs,
    /// Write every frame, both directions, to this candump log.
    #[arg(long)]
    log: Option<PathBuf>,
}

pub fn run(args: ProfileArgs) -> Result<ExitCode> {
    let scenario = match &args.file {
        Some(path) => ProfileScenario::load(path)?,
        None => ProfileScenario::builtin()?,
    };
    let mut target = args.target.open(args.output.json, Calibration::NOMINAL)?;
    let mut log = args::open_log(args.log.as_ref())?;
    let report = match log.as_mut() {
        Some(log) => profile::run(&scenario, &mut Logged::new(target.as_mut(), log)),
        None => profile::run(&scenario, target.as_mut()),
    };
    drop(target);
    let report = report?;
    args::close_log(log, args.log.as_ref())?;
    args::finish(&report, args.output)
}
