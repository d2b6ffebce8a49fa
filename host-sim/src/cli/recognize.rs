//! `handctl recognize FILE`: a grasp recognised from its contact web
//! (seed 004).

use super::args::{self, OutputArgs};
use crate::runs::recognize;
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Recognise a grasp from its contact web (seed 004): virtual fingers,
/// C_eff, class.
#[derive(Args, Debug)]
pub struct RecognizeArgs {
    /// Contacts file (e.g. examples/grasps/example-1.toml).
    file: PathBuf,
    #[command(flatten)]
    output: OutputArgs,
    /// Draw the contact web and the virtual fingers into this SVG.
    #[arg(long)]
    plot: Option<PathBuf>,
}

pub fn run(args: RecognizeArgs) -> Result<ExitCode> {
    let report = recognize::recognize(&args.file)?;
    if let Some(path) = &args.plot {
        std::fs::write(path, recognize::svg(&args.file)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    args::finish(&report, args.output)
}
