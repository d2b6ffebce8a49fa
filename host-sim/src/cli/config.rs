//! `handctl config get|set|save|defaults|load`: a controller's settings
//! over the bus (docs/protocol.md lists them with their keys, units and
//! ranges).

use super::args::{self, TargetArgs};
use crate::runs::config::{self as settings_io, SettingsClient};
use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use handctl_core::calibration::Calibration;
use handctl_core::wire::{SettingEffect, SettingOp, SettingResponse, SettingStatus};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Read and write a controller's settings over the bus.
#[derive(Args, Debug)]
pub struct ConfigArgs {
    /// What to do.
    #[command(subcommand)]
    action: Action,
    #[command(flatten)]
    target: TargetArgs,
}

#[derive(Subcommand, Debug)]
enum Action {
    /// Print settings (every one without names) as `name = value`, a TOML
    /// file that `load` reads back.
    Get {
        /// Settings by name (`input-timeout`, `joint-min[3]`) or key (`0x10`).
        names: Vec<String>,
    },
    /// Write settings, each checked by the controller against its range.
    Set {
        /// `name=value` pairs.
        #[arg(required = true)]
        assignments: Vec<String>,
    },
    /// Store every setting with the calibration (they survive a reset).
    Save,
    /// Every setting back to its default (stored only by a save).
    Defaults,
    /// Write every setting of a TOML file (as `get` prints), then save with --save.
    Load {
        /// The file.
        file: PathBuf,
        /// Store them afterwards.
        #[arg(long)]
        save: bool,
    },
}

/// One answer in words; an error when it refused.
fn outcome(answer: &SettingResponse) -> Result<String> {
    let name = settings_io::display_name(answer.key);
    let effect = match answer.effect {
        SettingEffect::Now => "",
        SettingEffect::AfterGrasp => "  (after the grasp or plan in progress)",
        SettingEffect::NextBoot => "  (at the next boot: save it)",
    };
    match answer.status {
        SettingStatus::Ok => Ok(format!("{name} = {}{effect}", answer.value)),
        status => bail!(
            "{name}: refused, {} (still {})",
            status.name(),
            answer.value
        ),
    }
}

fn key_of(name: &str) -> Result<u8> {
    settings_io::parse_name(name).ok_or_else(|| {
        anyhow::anyhow!("{name:?}: no such setting (`handctl config get` lists them)")
    })
}

pub fn run(args: ConfigArgs) -> Result<ExitCode> {
    let node = args.target.node;
    let mut target = args.target.open(true, Calibration::NOMINAL)?;
    let mut client = SettingsClient::new(target.as_mut(), node, Duration::ZERO);
    let mut failed = false;
    let mut report = |result: Result<String>| match result {
        Ok(line) => println!("{line}"),
        Err(error) => {
            eprintln!("handctl: {error:#}");
            failed = true;
        }
    };
    match &args.action {
        Action::Get { names } if names.is_empty() => {
            let all = client.read_all()?;
            let values: BTreeMap<u8, i32> = all.iter().map(|a| (a.key, a.value)).collect();
            print!("{}", settings_io::to_toml(&values, node));
        }
        Action::Get { names } => {
            for name in names {
                let key = key_of(name)?;
                let answer = client.request(SettingOp::Read, key, 0)?;
                report(outcome(&answer));
            }
        }
        Action::Set { assignments } => {
            for assignment in assignments {
                let (name, value) = assignment
                    .split_once('=')
                    .ok_or_else(|| args::usage_error("set takes name=value"))?;
                let key = key_of(name.trim())?;
                let value: i32 = value
                    .trim()
                    .parse()
                    .with_context(|| format!("{name}: {value:?} is not a whole number"))?;
                let answer = client.request(SettingOp::Write, key, value)?;
                report(outcome(&answer));
            }
        }
        Action::Save => save(&mut client, &mut report)?,
        Action::Defaults => {
            let answer = client.request(SettingOp::Defaults, 0, 0)?;
            report(outcome(&answer).map(|_| "every setting at its default".to_string()));
        }
        Action::Load {
            file,
            save: then_save,
        } => {
            let text = crate::files::read_text(file)?;
            let entries = settings_io::from_toml(&text)
                .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
            for (key, value) in entries {
                let answer = client.request(SettingOp::Write, key, value)?;
                report(outcome(&answer));
            }
            if *then_save {
                save(&mut client, &mut report)?;
            }
        }
    }
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn save(client: &mut SettingsClient<'_>, report: &mut impl FnMut(Result<String>)) -> Result<()> {
    let answer = client.request(SettingOp::Save, 0, 0)?;
    report(match answer.status {
        SettingStatus::Ok => Ok("saved".to_string()),
        status => Err(anyhow::anyhow!("save refused: {}", status.name())),
    });
    Ok(())
}
