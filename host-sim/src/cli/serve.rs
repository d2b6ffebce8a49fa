//! `handctl serve --slcan ADDRESS`: the controller as an SLCAN device.

use super::args;
use crate::transport::slcan_server::{ServeOptions, serve_controller};
use anyhow::{Context, Result, bail};
use clap::Args;
use handctl_core::controller::ControllerConfig;
use std::net::TcpListener;
use std::path::PathBuf;
use std::process::ExitCode;

/// Expose the controller as an SLCAN device on a TCP address.
#[derive(Args, Debug)]
pub struct ServeArgs {
    /// Address to listen on, e.g. 127.0.0.1:20100 (port 0 picks a free one).
    #[arg(long)]
    slcan: String,
    /// Hand file whose sensors set the calibration (default: nominal).
    #[arg(long)]
    hand: Option<PathBuf>,
    /// Exit when the first client disconnects (clients may connect at
    /// once; each sees the bus).
    #[arg(long)]
    once: bool,
    /// Write every frame, both directions, to this candump log.
    #[arg(long)]
    log: Option<PathBuf>,
}

pub fn run(args: ServeArgs) -> Result<ExitCode> {
    let calibration = args::calibration_of(args.hand.as_ref())?;
    let listener =
        TcpListener::bind(&args.slcan).with_context(|| format!("listening on {}", args.slcan))?;
    let address = listener.local_addr()?;
    if !address.ip().is_loopback() {
        bail!("{address} is not a loopback address: handctl serves on 127.0.0.0/8 or [::1] only");
    }
    println!("handctl: SLCAN device on {address}");
    let stop = args::interrupt_flag()?;
    let mut log = args::open_log(args.log.as_ref())?;
    let options = ServeOptions {
        once: args.once,
        ..ServeOptions::new(ControllerConfig {
            calibration,
            ..ControllerConfig::default()
        })
    };
    let counters = serve_controller(&listener, &options, &stop, log.as_mut())?;
    args::close_log(log, args.log.as_ref())?;
    eprintln!(
        "handctl: served {} client(s) ({} dropped for not reading), {} frames in, {} frames out",
        counters.sessions, counters.clients_dropped, counters.frames_in, counters.frames_out
    );
    Ok(ExitCode::SUCCESS)
}
