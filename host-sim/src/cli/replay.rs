//! `handctl replay LOG`: a candump log fed to an in-process controller.

use super::args::{self, OutputArgs};
use crate::files::candump;
use crate::runs::replay;
use anyhow::Result;
use clap::Args;
use handctl_core::controller::ControllerConfig;
use std::path::PathBuf;
use std::process::ExitCode;

/// Feed a candump log to an in-process controller.
#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// The candump log (`(time) iface ID#DATA` lines).
    file: PathBuf,
    /// Hand file whose sensors set the calibration (default: nominal).
    #[arg(long)]
    hand: Option<PathBuf>,
    /// Write the controller's frames to this candump log.
    #[arg(long)]
    log: Option<PathBuf>,
    #[command(flatten)]
    output: OutputArgs,
}

pub fn run(args: ReplayArgs) -> Result<ExitCode> {
    let calibration = args::calibration_of(args.hand.as_ref())?;
    args::refuse_overwrite(args.log.as_ref(), &[&args.file])?;
    let entries = candump::read_log(&args.file)?;
    let mut log = args::open_log(args.log.as_ref())?;
    let report = replay::replay(
        &entries,
        ControllerConfig {
            calibration,
            ..ControllerConfig::default()
        },
        log.as_mut(),
    );
    args::close_log(log, args.log.as_ref())?;
    args::finish(&report, args.output)
}
