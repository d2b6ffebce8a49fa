//! `handctl calibrate`: the two-pose calibration of a controller on a bus
//! (docs/acquisition.md), step by step with the operator.
//!
//! The exoskeleton on the bus streams its samples; this sends the
//! `CalibrationCommand`s (one process, so one alive counter for the
//! stream): the zero pose when the operator says it is held, the jig pose
//! (named from the controller's `jig-angle` settings)
//! likewise, then the sixteen channels the controller computed, and `Save`
//! (flash) when asked. `--nominal` restores the nominal calibration
//! instead. A `calibration-failed` fault ends it naming the channel.

use super::args::{self, FirmwareArgs, TargetKind};
use crate::runs::config::SettingsClient;
use anyhow::{Context, Result, bail};
use clap::Args;
use handctl_core::calibration::Calibration;
use handctl_core::wire::{CHANNELS, NodeId, SettingOp, SettingStatus};
use handctl_core::wire::{
    CalibrationAction, CalibrationCommand, CalibrationResult, Encoder, FaultCode, Message,
};
use serde::Serialize;
use std::io::BufRead;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The two-pose calibration of a controller on a bus (docs/acquisition.md):
/// prompts for the zero and jig poses, prints the sixteen channels, saves
/// them with --save.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// The controller: socketcan:IFACE or slcan:HOST:PORT (an exoskeleton
    /// on the same bus streams the samples).
    #[arg(long, value_parser = args::target_kind)]
    target: TargetKind,
    /// The controller's node ID, 1 to 7.
    #[arg(long, value_parser = args::node_id, default_value = "1")]
    node: NodeId,
    /// Samples to average in each pose (at 50 Hz: 250 is five seconds, the
    /// static error docs/acquisition.md budgets for).
    #[arg(long, default_value_t = handctl_core::acquisition::RECOMMENDED_SAMPLES, value_parser = clap::value_parser!(u8).range(1..))]
    samples: u8,
    /// Write the result to the controller's store (its flash).
    #[arg(long)]
    save: bool,
    /// Restore the nominal calibration instead of capturing (with --save,
    /// store it).
    #[arg(long)]
    nominal: bool,
    /// Print the channels as JSON.
    #[arg(long)]
    json: bool,
}

/// One channel as the controller reported it.
#[derive(Clone, Copy, Debug, Serialize)]
struct Channel {
    channel: u8,
    /// In counts, to a sixteenth.
    offset_counts: f64,
    gain_mdeg_per_count: f64,
    inverted: bool,
    saturated: bool,
}

/// How long the controller may take beyond the capture's samples.
const MARGIN: Duration = Duration::from_secs(2);

pub fn run(args: CalibrateArgs) -> Result<ExitCode> {
    if matches!(args.target, TargetKind::Inproc | TargetKind::Qemu) {
        return Err(args::usage_error(
            "calibrate talks to a controller on a bus with an exoskeleton on it: \
             --target socketcan:IFACE or slcan:HOST:PORT",
        ));
    }
    let mut target = args::open_target(
        &args.target,
        &FirmwareArgs::default(),
        true,
        Calibration::NOMINAL,
        args.node,
    )?;
    let mut encoder = Encoder::new(args.node);
    let mut send = |action, target: &mut dyn crate::target::Target| {
        let command = CalibrationCommand {
            action,
            samples: args.samples,
        };
        target
            .send(&encoder.encode(&command.into()))
            .context("sending a CalibrationCommand")
    };
    let capture = Duration::from_millis(u64::from(args.samples) * 20) + MARGIN;
    let channels = if args.nominal {
        send(CalibrationAction::RestoreNominal, target.as_mut())?;
        collect(target.as_mut(), args.node, MARGIN)?
    } else {
        let jig = jig_pose(target.as_mut(), args.node);
        prompt("Hold the exoskeleton with every joint at zero, then press Enter.")?;
        send(CalibrationAction::CaptureZero, target.as_mut())?;
        // No answer to a zero capture but a failure: wait out its samples.
        if let Some(channels) = watch(target.as_mut(), args.node, capture)? {
            bail!(
                "the controller sent {} results to a zero capture",
                channels.len()
            );
        }
        eprintln!("handctl: zero pose captured ({} samples)", args.samples);
        prompt(&jig)?;
        send(CalibrationAction::CaptureJig, target.as_mut())?;
        collect(target.as_mut(), args.node, capture)?
    };
    if args.save {
        send(CalibrationAction::Save, target.as_mut())?;
        if watch(target.as_mut(), args.node, MARGIN)?.is_some() {
            bail!("the controller answered the save with results");
        }
        eprintln!("handctl: saved to the controller's store");
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&channels)?);
    } else {
        println!("channel     offset  gain (mdeg/count)  inverted");
        for c in &channels {
            println!(
                "{:>7}  {:>9.4}  {:>17.3}  {}{}",
                c.channel,
                c.offset_counts,
                c.gain_mdeg_per_count,
                if c.inverted { "yes" } else { "no" },
                if c.saturated { " (gain saturated)" } else { "" }
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn prompt(text: &str) -> Result<()> {
    eprintln!("handctl: {text}");
    let mut line = String::new();
    let read = std::io::stdin()
        .lock()
        .read_line(&mut line)
        .context("reading the operator's Enter")?;
    if read == 0 {
        bail!("no operator: standard input ended");
    }
    Ok(())
}

/// The jig's second pose as the controller holds it (its `jig-angle`
/// settings, `0x50 + c`), in the words of the operator's prompt; the
/// default jig's words when the controller does not answer them (a
/// firmware before the setting).
fn jig_pose(target: &mut dyn crate::target::Target, node: NodeId) -> String {
    let mut client = SettingsClient::new(target, node, Duration::ZERO);
    let mut degrees = Vec::with_capacity(CHANNELS);
    for channel in 0..CHANNELS as u8 {
        match client.request(SettingOp::Read, 0x50 + channel, 0) {
            Ok(answer) if answer.status == SettingStatus::Ok => {
                degrees.push(f64::from(answer.value) / 1000.0);
            }
            _ => {
                return "Hold the exoskeleton on the jig (every joint at its jig angle: by \
                        default every flexion at 60 degrees, each finger spread by 20, the \
                        thumb's abduction at -60), then press Enter."
                    .to_string();
            }
        }
    }
    let fingers: Vec<String> = ["thumb", "index", "middle", "ring"]
        .iter()
        .zip(degrees.chunks(4))
        .map(|(name, angles)| {
            let angles: Vec<String> = angles.iter().map(|a| format!("{a}")).collect();
            format!("{name} {}", angles.join(" "))
        })
        .collect();
    format!(
        "Hold the exoskeleton on the jig: {} degrees (channels 0-15, the controller's \
         jig-angle settings), then press Enter.",
        fingers.join(", ")
    )
}

/// The sixteen channels, within `wait`.
fn collect(
    target: &mut dyn crate::target::Target,
    node: NodeId,
    wait: Duration,
) -> Result<Vec<Channel>> {
    match watch(target, node, wait)? {
        Some(channels) => Ok(channels),
        None => bail!(
            "no calibration result within {:.1} s: is the exoskeleton streaming its samples?",
            wait.as_secs_f64()
        ),
    }
}

/// The controller's frames for `wait`: the sixteen channels once all are
/// in, an error on a `calibration-failed` fault, `None` when neither came.
fn watch(
    target: &mut dyn crate::target::Target,
    node: NodeId,
    wait: Duration,
) -> Result<Option<Vec<Channel>>> {
    let deadline = Instant::now() + wait;
    let mut channels: Vec<Option<Channel>> = vec![None; handctl_core::wire::CHANNELS];
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        let Some(frame) = target.receive(left.min(Duration::from_millis(50)))? else {
            continue;
        };
        // Every node's frames pass here; only the controller's answers matter.
        let Ok((message, _)) = Message::parse(&frame, node) else {
            continue;
        };
        match message {
            Message::CalibrationResult(result) => {
                if let Some(slot) = channels.get_mut(usize::from(result.channel)) {
                    *slot = Some(channel(&result));
                }
                if channels.iter().all(Option::is_some) {
                    return Ok(Some(channels.into_iter().flatten().collect()));
                }
            }
            Message::Fault(fault) if fault.code == FaultCode::CalibrationFailed => {
                bail!(
                    "calibration failed: {}",
                    match fault.detail {
                        0xFF => "the jig pose came before a zero pose".to_string(),
                        handctl_core::controller::CALIBRATION_ABANDONED => format!(
                            "no jig pose came within {} samples of the zero pose",
                            handctl_core::acquisition::TwoPoseCalibrator::ABANDONED_AFTER
                        ),
                        channel => format!(
                            "channel {channel} travelled fewer than 16 counts between the poses"
                        ),
                    }
                );
            }
            _ => {}
        }
    }
    Ok(None)
}

fn channel(result: &CalibrationResult) -> Channel {
    Channel {
        channel: result.channel,
        offset_counts: f64::from(result.offset_sixteenths) / 16.0,
        gain_mdeg_per_count: f64::from(result.gain_q16) / 65536.0,
        inverted: result.inverted,
        saturated: result.saturated,
    }
}
