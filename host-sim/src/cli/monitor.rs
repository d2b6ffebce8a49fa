//! `handctl monitor SOURCE`: every frame of a bus or of a candump log,
//! decoded with the message catalogue, into a Rerun recording: the same
//! entities a simulated run logs from its frames (docs/view.md), so a user
//! watching a board on the bench sees what the simulator shows.

use super::args::{self, ViewArgs};
use super::recording;
use anyhow::Result;
use clap::Args;
use std::process::ExitCode;

/// Watch a bus or a candump log in the Rerun viewer (the `rerun` build).
#[derive(Args, Debug)]
pub struct MonitorArgs {
    /// A candump log (`(time) iface ID#DATA` lines), slcan:HOST:PORT or
    /// socketcan:IFACE.
    source: String,
    /// The controller's node ID, 1 to 7: whose frames are decoded.
    #[arg(long, value_parser = args::node_id, default_value = "1")]
    node: handctl_core::wire::NodeId,
    #[command(flatten)]
    view: ViewArgs,
}

pub fn run(args: MonitorArgs) -> Result<ExitCode> {
    if !args.view.given() {
        return Err(args::usage_error(
            "monitor needs somewhere to put the recording: --rerun FILE, --rerun-spawn or --rerun-connect URL",
        ));
    }
    let recording = recording::open(&args.view, "handctl monitor", args.node)?;
    watch(&args.source, recording)
}

#[cfg(not(feature = "rerun"))]
fn watch(_source: &str, _recording: recording::Recording) -> Result<ExitCode> {
    unreachable!("recording::open refuses without the rerun feature")
}

#[cfg(feature = "rerun")]
fn watch(source: &str, recording: recording::Recording) -> Result<ExitCode> {
    use crate::transport::receive_timeout;
    use anyhow::Context;
    use std::time::Duration;
    let Some(mut view) = recording.0 else {
        return Ok(ExitCode::SUCCESS);
    };
    let mut frames = 0u64;
    match source.split_once(':') {
        Some(("slcan", address)) => {
            let mut client = crate::transport::slcan_tcp::SlcanClient::connect(address)
                .with_context(|| format!("connecting to the SLCAN device at {address}"))?;
            client
                .open(handctl_core::slcan::Bitrate::K500, Duration::from_secs(2))
                .with_context(|| format!("opening the channel of {address} at 500 kbit/s"))?;
            frames = live(
                source,
                &mut |wait| receive_timeout(&mut client, wait),
                &mut view,
            )?;
        }
        Some(("socketcan", interface)) => {
            #[cfg(feature = "socketcan")]
            {
                let mut port = crate::transport::socketcan::SocketCan::open(interface)?;
                frames = live(
                    source,
                    &mut |wait| receive_timeout(&mut port, wait),
                    &mut view,
                )?;
            }
            #[cfg(not(feature = "socketcan"))]
            {
                anyhow::bail!(
                    "socketcan:{interface}: this handctl was built without SocketCAN \
                     (cargo build --release --features socketcan,rerun -p handctl-host-sim)"
                );
            }
        }
        _ => {
            let path = std::path::Path::new(source);
            let entries = crate::files::candump::read_log(path)?;
            let first = entries.first().map_or(0, |e| e.timestamp_micros);
            for entry in &entries {
                let offset = entry.timestamp_micros.saturating_sub(first);
                view.frame(Duration::from_micros(offset), &entry.frame)?;
                frames += 1;
            }
        }
    }
    view.flush()?;
    eprintln!("handctl: monitor: {frames} frames from {source}");
    Ok(ExitCode::SUCCESS)
}

/// Frames from a live port into `view` until Ctrl-C, stamped with the wall
/// clock since the start; how many.
#[cfg(feature = "rerun")]
fn live(
    source: &str,
    port: &mut dyn FnMut(
        std::time::Duration,
    ) -> Result<
        Option<handctl_core::CanFrame>,
        crate::transport::TransportError,
    >,
    view: &mut crate::view::View,
) -> Result<u64> {
    use std::sync::atomic::Ordering;
    use std::time::{Duration, Instant};
    let stop = args::interrupt_flag()?;
    let started = Instant::now();
    let mut frames = 0u64;
    eprintln!("handctl: monitor: watching {source} (Ctrl-C ends)");
    while !stop.load(Ordering::Relaxed) {
        if let Some(frame) = port(Duration::from_millis(100))? {
            view.frame(started.elapsed(), &frame)?;
            frames += 1;
        }
    }
    Ok(frames)
}
