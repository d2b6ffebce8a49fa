//! `handctl bench target`: the release firmware measured in QEMU.

use super::args::{self, FirmwareArgs, OutputArgs};
use crate::runs::bench;
use crate::runs::grasp::loss::FrameLoss;
use crate::target::qemu;
use anyhow::Result;
use clap::{Args, ValueEnum};
use std::process::ExitCode;

/// What `handctl bench` measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BenchWhat {
    /// The firmware ELF in QEMU mps2-an386 with -icount shift=0.
    Target,
}

/// Measure the release firmware in QEMU: instructions per stage and per
/// 50 Hz step of every scenario, the probes, the flash, static RAM and
/// stack, checked against the budgets.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// What to measure (the firmware on the target).
    #[arg(value_enum)]
    what: BenchWhat,
    #[command(flatten)]
    firmware: FirmwareArgs,
    #[command(flatten)]
    output: OutputArgs,
    /// Print the report as the Markdown of docs/performance.md.
    #[arg(long, conflicts_with = "json")]
    markdown: bool,
    /// Only the scenarios whose name contains this (e.g. `plans`), and the probes.
    #[arg(long)]
    only: Option<String>,
    /// Lose each potentiometer frame of the grasp scenarios with this
    /// probability (0 to 1) once tracking runs, as `handctl sim --loss`
    /// does: the steps of a lossy stream, checked against the same budgets.
    #[arg(long, value_parser = args::probability, allow_hyphen_values = true)]
    loss: Option<f64>,
    /// With `--loss`: the frames lost in bursts of this many frames on
    /// average, as `handctl sim --burst` loses them (each on its own
    /// without it).
    #[arg(long, requires = "loss", value_parser = args::burst_length)]
    burst: Option<f64>,
    /// The grasp scenarios' noise (and loss) seed instead of their own.
    #[arg(long)]
    seed: Option<u64>,
    /// A real board's release ELF (e.g. firmware/target/thumbv7em-none-eabihf/release/handctl-nucleo-f446re),
    /// sized beside the emulated board's against its budgets; repeatable.
    #[arg(long = "board-elf")]
    board_elves: Vec<std::path::PathBuf>,
}

pub fn run(args: BenchArgs) -> Result<ExitCode> {
    let BenchWhat::Target = args.what;
    if let (Some(loss), Some(burst)) = (args.loss, args.burst) {
        FrameLoss::new(loss, Some(burst), 0).map_err(args::usage_error)?;
    }
    let elf = args.firmware.elf(false)?;
    let root = qemu::repository_root();
    let report = bench::run(
        &root,
        &elf,
        &args.board_elves,
        &args.firmware.qemu,
        args.only.as_deref(),
        bench::GraspOverrides {
            frame_loss: args.loss.unwrap_or(0.0),
            frame_loss_burst: args.burst,
            seed: args.seed,
        },
        &mut |what| eprintln!("handctl: bench: {what}"),
    )?;
    if args.markdown {
        print!("{}", report.markdown());
        return Ok(if report.passed {
            ExitCode::SUCCESS
        } else {
            ExitCode::FAILURE
        });
    }
    args::finish(&report, args.output)
}
