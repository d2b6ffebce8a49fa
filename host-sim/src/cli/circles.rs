//! `handctl circles FILE`: every root R of eq. 3-5 for a circle
//! configuration (seed 000).

use super::args::{OutputArgs, ViewArgs};
use super::recording;
use crate::files::circles::CircleProblem;
use crate::report::svg;
use anyhow::{Context, Result};
use clap::Args;
use handctl_core::circles::RootOptions;
use std::path::PathBuf;
use std::process::ExitCode;

/// Every root R of eq. 3, 4 and 5 for a circle configuration file.
#[derive(Args, Debug)]
pub struct CirclesArgs {
    /// Circle configuration file (e.g. examples/circles/trio.toml).
    file: PathBuf,
    #[command(flatten)]
    output: OutputArgs,
    /// Draw the configuration and each residual over R into this SVG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// The configuration at each root, and the residuals, in the Rerun
    /// viewer (the rerun build; docs/view.md).
    #[command(flatten)]
    view: ViewArgs,
}

pub fn run(args: CirclesArgs) -> Result<ExitCode> {
    let problem = CircleProblem::load(&args.file)?;
    let report = problem
        .solve(&RootOptions::default())
        .map_err(|e| anyhow::anyhow!("{}: root search failed: {e}", args.file.display()))?;
    let mut recording = recording::open(
        &args.view,
        "handctl circles",
        handctl_core::wire::NodeId::DEFAULT,
    )?;
    recording::circles(&mut recording, &problem, &report)?;
    if let Some(path) = &args.plot {
        std::fs::write(path, svg::circles_svg(&problem, &report))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let show = |v: &[f64]| {
            v.iter()
                .map(|r| format!("{r:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "{} over R in [{}, {}] mm",
            report.configuration, report.r_range_mm[0], report.r_range_mm[1]
        );
        println!("eq. 3  {}", show(&report.eq3));
        println!("eq. 4  {}", show(&report.eq4));
        println!("eq. 5  {}", show(&report.eq5));
        println!(
            "poles  {} (configuration matrix singular)",
            show(&report.poles)
        );
    }
    Ok(ExitCode::SUCCESS)
}
