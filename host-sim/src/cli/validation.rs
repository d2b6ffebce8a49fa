//! `handctl validation`: docs/validation.md, the seeds' tables and
//! scenarios recomputed beside the papers' values.

use crate::files::wrap_hand::WrapHand;
use crate::report::{grasp_validation, recognition_synth, validation};
use crate::target::qemu;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Print docs/validation.md: the seeds' tables and scenarios recomputed
/// beside the paper's values.
#[derive(Args, Debug)]
pub struct ValidationArgs {
    /// Also write the figures (tracking-noise.svg, tracking-worst-seed.svg)
    /// into this directory.
    #[arg(long)]
    figures: Option<PathBuf>,
}

pub fn run(args: ValidationArgs) -> Result<ExitCode> {
    let root = qemu::repository_root();
    print!("{}", validation::markdown(&root)?);
    let figure = args.figures.map(|dir| dir.join("tracking-noise.svg"));
    print!("{}", grasp_validation::markdown(&root, figure.as_deref())?);
    let hand = WrapHand::load(&root.join("hands/wrap/case-study.toml"))?;
    print!("{}", recognition_synth::markdown(&hand));
    Ok(ExitCode::SUCCESS)
}
