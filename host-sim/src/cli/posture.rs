//! `handctl posture HAND --finger NAME --r R`: one finger of a wrap-model
//! hand at radius R (seed 000).

use super::args::OutputArgs;
use crate::files::wrap_hand::WrapHand;
use crate::report::svg;
use anyhow::{Context, Result, bail};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// Joint angles and positions of one finger of a wrap-model hand at radius R.
#[derive(Args, Debug)]
pub struct PostureArgs {
    /// Wrap-model hand file (e.g. hands/wrap/case-study.toml).
    hand: PathBuf,
    /// The finger's name in the file.
    #[arg(long)]
    finger: String,
    /// Radius of the virtual circle, mm (with --eccentricity: the ellipse's
    /// semi-axis along the palm).
    #[arg(long = "r", value_parser = super::args::finite, allow_hyphen_values = true)]
    r_mm: f64,
    /// Wrap an ellipse of this eccentricity instead of a circle (section 2.2).
    #[arg(long)]
    eccentricity: Option<f64>,
    #[command(flatten)]
    output: OutputArgs,
    /// Draw every finger of the hand around the virtual circle into this SVG.
    #[arg(long)]
    plot: Option<PathBuf>,
}

pub fn run(args: PostureArgs) -> Result<ExitCode> {
    let wrap = WrapHand::load(&args.hand)?;
    let Some(model) = wrap.finger(&args.finger) else {
        bail!(
            "{}: no finger {:?}; the hand has {:?}",
            args.hand.display(),
            args.finger,
            wrap.finger_names()
        );
    };
    let r_mm = args.r_mm;
    let report = match args.eccentricity {
        None => model.report(&wrap.name, r_mm).map_err(anyhow::Error::from),
        Some(e) => model
            .report_elliptic(&wrap.name, r_mm, e)
            .map_err(anyhow::Error::from),
    }
    .with_context(|| format!("{}: finger {}", args.hand.display(), args.finger))?;
    if let Some(path) = &args.plot {
        std::fs::write(path, svg::posture_svg(&wrap, r_mm))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if args.output.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{} / {} at R = {} mm (valid R: {:.3} .. {:.3} mm)",
            report.hand, report.finger, r_mm, report.valid_r_mm[0], report.valid_r_mm[1]
        );
        let [a, b, c] = report.angles_deg;
        println!("angles (deg)   {a:.3} {b:.3} {c:.3}");
        for (name, p) in ["MCP", "PIP", "DIP", "tip"].iter().zip(report.joints_mm) {
            println!("{name:<4} (mm)     {:9.3} {:9.3}", p[0], p[1]);
        }
        println!(
            "centre (mm)    {:9.3} {:9.3}",
            report.centre_mm[0], report.centre_mm[1]
        );
    }
    Ok(ExitCode::SUCCESS)
}
