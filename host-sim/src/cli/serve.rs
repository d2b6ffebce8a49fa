//! `handctl serve --slcan ADDRESS` or `--socketcan IFACE`: the controller
//! as an SLCAN device on TCP, or as a node on a CAN interface.

use super::args::{self, Clock};
use crate::transport::slcan_server::{ServeOptions, serve_controller};
use anyhow::{Context, Result, bail};
use clap::Args;
use handctl_core::controller::ControllerConfig;
use std::net::TcpListener;
use std::path::PathBuf;
use std::process::ExitCode;

/// Expose the controller as an SLCAN device on a TCP address, or as a node
/// on a SocketCAN interface.
#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("device").required(true).args(["slcan", "socketcan"])))]
pub struct ServeArgs {
    /// Address to listen on, e.g. 127.0.0.1:20100 (port 0 picks a free one).
    #[arg(long)]
    slcan: Option<String>,
    /// SocketCAN interface to be a node on, e.g. vcan0 (the `socketcan`
    /// build; docs/architecture.md, "The CAN lab").
    #[arg(long)]
    socketcan: Option<String>,
    /// With --socketcan: whose clock the controller runs on, the wall
    /// clock's (default) or the simulator's, from the clock frames of
    /// `handctl sim --target socketcan:IFACE --clock virtual`.
    #[arg(long, value_enum, requires = "socketcan")]
    clock: Option<Clock>,
    /// The controller's node ID, 1 to 7.
    #[arg(long, value_parser = args::node_id, default_value = "1")]
    node: handctl_core::wire::NodeId,
    /// Hand file whose sensors set the calibration (default: nominal).
    #[arg(long)]
    hand: Option<PathBuf>,
    /// With --slcan: exit when the first client disconnects (clients may
    /// connect at once; each sees the bus).
    #[arg(long, requires = "slcan")]
    once: bool,
    /// Write every frame, both directions, to this candump log.
    #[arg(long)]
    log: Option<PathBuf>,
}

pub fn run(args: ServeArgs) -> Result<ExitCode> {
    let calibration = args::calibration_of(args.hand.as_ref())?;
    let config = ControllerConfig {
        calibration,
        node: args.node,
        ..ControllerConfig::default()
    };
    if let Some(interface) = &args.socketcan {
        return serve_socketcan(
            interface,
            config,
            args.clock.unwrap_or(Clock::RealTime),
            args.log.as_ref(),
        );
    }
    let Some(address) = &args.slcan else {
        bail!("give --slcan ADDRESS or --socketcan IFACE");
    };
    let listener = TcpListener::bind(address).with_context(|| format!("listening on {address}"))?;
    let address = listener.local_addr()?;
    if !address.ip().is_loopback() {
        bail!("{address} is not a loopback address: handctl serves on 127.0.0.0/8 or [::1] only");
    }
    println!("handctl: SLCAN device on {address}");
    let stop = args::interrupt_flag()?;
    let mut log = args::open_log(args.log.as_ref())?;
    let options = ServeOptions {
        once: args.once,
        ..ServeOptions::new(config)
    };
    let counters = serve_controller(&listener, &options, &stop, log.as_mut())?;
    args::close_log(log, args.log.as_ref())?;
    eprintln!(
        "handctl: served {} client(s) ({} dropped for not reading), {} frames in, {} frames out",
        counters.sessions, counters.clients_dropped, counters.frames_in, counters.frames_out
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(feature = "socketcan")]
fn serve_socketcan(
    interface: &str,
    config: ControllerConfig,
    clock: Clock,
    log_path: Option<&PathBuf>,
) -> Result<ExitCode> {
    use crate::transport::can_device::{DeviceClock, serve_port};
    let mut port = crate::transport::socketcan::SocketCan::open(interface)?;
    let clock = match clock {
        Clock::Virtual => DeviceClock::Virtual,
        Clock::RealTime => DeviceClock::Wall,
    };
    // As the board's bxCAN does: only the node's own identifiers (and the
    // clock frames in virtual time) reach the controller.
    port.accept_controller(config.node, clock == DeviceClock::Virtual)?;
    println!(
        "handctl: node {} on SocketCAN {interface}, {} clock",
        config.node.get(),
        match clock {
            DeviceClock::Virtual => "the bus's",
            DeviceClock::Wall => "the wall",
        }
    );
    let stop = args::interrupt_flag()?;
    let mut log = args::open_log(log_path)?;
    let counters = serve_port(&mut port, config, clock, &stop, log.as_mut())
        .with_context(|| format!("serving on {interface}"))?;
    args::close_log(log, log_path)?;
    eprintln!(
        "handctl: served on {interface}: {} frames in, {} frames out, {} steps ({} repeated), {} frames outside steps dropped",
        counters.frames_in,
        counters.frames_out,
        counters.steps,
        counters.repeated,
        counters.outside_steps
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "socketcan"))]
fn serve_socketcan(
    interface: &str,
    _config: ControllerConfig,
    _clock: Clock,
    _log_path: Option<&PathBuf>,
) -> Result<ExitCode> {
    Err(args::without_socketcan(interface))
}
