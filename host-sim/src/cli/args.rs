//! The argument groups that several subcommands share, and the set-up they
//! share: the target, the firmware, the output, the log.

use crate::files::candump::FrameLog;
use crate::files::hand::Hand;
use crate::report::RunReport;
use crate::target::Target;
use crate::target::bus::Bus;
use crate::target::inproc::InProcess;
use crate::target::qemu::{self, Qemu, QemuClock, QemuOptions};
use crate::transport::slcan_tcp::SlcanClient;
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use handctl_core::calibration::Calibration;
use handctl_core::controller::ControllerConfig;
use handctl_core::slcan::Bitrate;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Where the controller runs (`--target`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TargetKind {
    /// `inproc`: the core's controller in this process, on simulated time.
    Inproc,
    /// `qemu`: the release firmware ELF in QEMU mps2-an386, over SLCAN on its UART.
    Qemu,
    /// `socketcan:IFACE`: a controller on a real bus behind a SocketCAN
    /// interface (a board and a USB-CAN adapter), on the wall clock.
    SocketCan(String),
    /// `slcan:HOST:PORT`: a controller behind an SLCAN device on a TCP
    /// address (an adapter behind `socat`, `handctl serve`), on the wall
    /// clock.
    Slcan(String),
}

/// What `--target` takes, in words (the value parser's error).
const TARGETS: &str = "inproc, qemu, socketcan:IFACE (e.g. socketcan:can0) or slcan:HOST:PORT";

/// Parses `--target`.
pub fn target_kind(text: &str) -> Result<TargetKind, String> {
    match text.split_once(':') {
        None if text == "inproc" => Ok(TargetKind::Inproc),
        None if text == "qemu" => Ok(TargetKind::Qemu),
        Some(("socketcan", iface)) if !iface.is_empty() && !iface.contains(['/', ' ']) => {
            Ok(TargetKind::SocketCan(iface.to_string()))
        }
        Some(("slcan", address)) if address.contains(':') => {
            Ok(TargetKind::Slcan(address.to_string()))
        }
        _ => Err(format!("{text:?}: one of {TARGETS}")),
    }
}

/// Parses `--node`: a node ID, 1 to 7.
pub fn node_id(text: &str) -> Result<handctl_core::wire::NodeId, String> {
    text.parse::<u8>()
        .ok()
        .and_then(handctl_core::wire::NodeId::new)
        .ok_or_else(|| format!("{text:?}: a node ID from 1 to 7"))
}

/// The firmware and the emulator that runs it.
#[derive(Args, Clone, Debug)]
pub struct FirmwareArgs {
    /// Firmware ELF (default: build firmware/ in release and use it).
    #[arg(long)]
    pub elf: Option<PathBuf>,
    /// The QEMU binary.
    #[arg(long, default_value = "qemu-system-arm")]
    pub qemu: String,
    /// Whose clock the controller runs on: the simulator's virtual time,
    /// step by step (deterministic), or its own on the wall clock (for
    /// latency; its frames are not compared). Default: virtual for qemu,
    /// realtime for socketcan and slcan (a board keeps its own clock;
    /// `socketcan:IFACE --clock virtual` drives `handctl serve --socketcan
    /// IFACE --clock virtual` step by step, docs/architecture.md).
    #[arg(long, value_enum)]
    pub clock: Option<Clock>,
}

/// A controller to run against.
#[derive(Args, Clone, Debug)]
pub struct TargetArgs {
    /// Where the controller runs: inproc (this process, simulated time), qemu
    /// (the release firmware in QEMU), socketcan:IFACE or slcan:HOST:PORT (a
    /// board on a real bus, on the wall clock: docs/board.md).
    #[arg(long, value_parser = target_kind, default_value = "inproc")]
    pub target: TargetKind,
    /// The controller's node ID on the bus, 1 to 7: the identifiers the
    /// host sends to and expects from (docs/protocol.md). In process, the
    /// controller's own; the firmware's is its stored setting, or its
    /// build's (`HANDCTL_NODE_ID`, 1 by default).
    #[arg(long, value_parser = node_id, default_value = "1")]
    pub node: handctl_core::wire::NodeId,
    #[command(flatten)]
    pub firmware: FirmwareArgs,
}

/// Where a Rerun recording of the run goes (docs/view.md; the `rerun`
/// build).
#[derive(Args, Clone, Debug, Default)]
pub struct ViewArgs {
    /// Write a Rerun recording of the run to this .rrd file.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["rerun_spawn", "rerun_connect"])]
    pub rerun: Option<PathBuf>,
    /// Stream the run to a Rerun viewer started for it (`rerun` on the PATH).
    #[arg(long, conflicts_with = "rerun_connect")]
    pub rerun_spawn: bool,
    /// Stream the run to a running Rerun viewer, e.g.
    /// rerun+http://127.0.0.1:9876/proxy.
    #[arg(long, value_name = "URL")]
    pub rerun_connect: Option<String>,
}

impl ViewArgs {
    /// True when a recording was asked for.
    pub fn given(&self) -> bool {
        self.rerun.is_some() || self.rerun_spawn || self.rerun_connect.is_some()
    }

    /// The recording asked for, or `None`.
    #[cfg(feature = "rerun")]
    pub fn open(
        &self,
        application: &'static str,
        node: handctl_core::wire::NodeId,
    ) -> Result<Option<crate::view::View>> {
        use crate::view::{Sink, View};
        let sink = match (&self.rerun, self.rerun_spawn, &self.rerun_connect) {
            (Some(path), _, _) => Sink::File(path.clone()),
            (None, true, _) => Sink::Spawn,
            (None, false, Some(url)) => Sink::Connect(url.clone()),
            (None, false, None) => return Ok(None),
        };
        View::open(&sink, application, node).map(Some)
    }

    /// Without the `rerun` feature: an error when a recording was asked for.
    #[cfg(not(feature = "rerun"))]
    pub fn refuse(&self) -> Result<()> {
        if self.given() {
            anyhow::bail!(
                "--rerun, --rerun-spawn and --rerun-connect need the rerun build \
                 (cargo build --release -p handctl-host-sim --features rerun)"
            );
        }
        Ok(())
    }
}

/// How the report is printed.
#[derive(Args, Clone, Copy, Debug)]
pub struct OutputArgs {
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Whose clock the controller runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Clock {
    /// The simulator's virtual time, step by step over the link: every run
    /// the same (in QEMU, one instruction per nanosecond for the cost
    /// table).
    Virtual,
    /// The controller's own (the firmware's SysTick, a board's, the
    /// server's wall clock), the run paced on the host's wall clock.
    #[value(name = "realtime")]
    RealTime,
}

impl Default for FirmwareArgs {
    /// The release build of `firmware/`, `qemu-system-arm`, virtual time:
    /// the flags' defaults.
    fn default() -> Self {
        FirmwareArgs {
            elf: None,
            qemu: "qemu-system-arm".into(),
            clock: None,
        }
    }
}

impl FirmwareArgs {
    /// The ELF to run: the given one, or the release build of `firmware/`.
    pub fn elf(&self, quiet: bool) -> Result<PathBuf> {
        Ok(match &self.elf {
            Some(elf) => elf.clone(),
            None => {
                if !quiet {
                    eprintln!("handctl: building the firmware (release)...");
                }
                qemu::build_firmware()?
            }
        })
    }
}

impl TargetArgs {
    /// The controller under test: in process with `calibration`, or the
    /// firmware in QEMU (built unless `--elf` is given) on `--clock`.
    pub fn open(&self, quiet: bool, calibration: Calibration) -> Result<Box<dyn Target>> {
        open_target(&self.target, &self.firmware, quiet, calibration, self.node)
    }
}

/// The controller under test of kind `kind`.
pub fn open_target(
    kind: &TargetKind,
    firmware: &FirmwareArgs,
    quiet: bool,
    calibration: Calibration,
    node: handctl_core::wire::NodeId,
) -> Result<Box<dyn Target>> {
    if *kind == TargetKind::Inproc && firmware.clock == Some(Clock::RealTime) {
        return Err(usage_error(
            "--clock realtime applies to --target qemu (in process, time is simulated)",
        ));
    }
    if matches!(kind, TargetKind::Slcan(_)) && firmware.clock == Some(Clock::Virtual) {
        return Err(usage_error(
            "--clock virtual over slcan:HOST:PORT needs a device that speaks SLCAN's virtual-time \
             extension: --target qemu, or socketcan:IFACE against `handctl serve --socketcan IFACE --clock virtual`",
        ));
    }
    Ok(match kind {
        TargetKind::Inproc => Box::new(InProcess::new(ControllerConfig {
            node,
            calibration,
            ..ControllerConfig::default()
        })),
        TargetKind::Qemu => {
            let elf = firmware.elf(quiet)?;
            let options = QemuOptions {
                program: firmware.qemu.clone(),
                clock: match firmware.clock.unwrap_or(Clock::Virtual) {
                    Clock::Virtual => QemuClock::Virtual,
                    Clock::RealTime => QemuClock::RealTime,
                },
                ..QemuOptions::default()
            };
            Box::new(
                Qemu::launch(&elf, &options)
                    .with_context(|| format!("starting {}", elf.display()))?,
            )
        }
        TargetKind::Slcan(address) => {
            let mut client = SlcanClient::connect(address.as_str())
                .with_context(|| format!("connecting to the SLCAN device at {address}"))?;
            client
                .open(Bitrate::K500, Duration::from_secs(2))
                .with_context(|| format!("opening the channel of {address} at 500 kbit/s"))?;
            Box::new(Bus::new(client, "slcan"))
        }
        TargetKind::SocketCan(interface) => {
            open_socketcan(interface, firmware.clock.unwrap_or(Clock::RealTime))?
        }
    })
}

#[cfg(feature = "socketcan")]
fn open_socketcan(interface: &str, clock: Clock) -> Result<Box<dyn Target>> {
    let port = crate::transport::socketcan::SocketCan::open(interface)?;
    Ok(match clock {
        Clock::RealTime => Box::new(Bus::new(port, "socketcan")),
        Clock::Virtual => Box::new(
            Bus::virtual_time(port, "socketcan")
                .with_context(|| format!("taking the clock of the controller on {interface}"))?,
        ),
    })
}

/// Without the `socketcan` feature: the error that says how to get it.
#[cfg(not(feature = "socketcan"))]
pub fn without_socketcan(interface: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "socketcan:{interface}: this handctl was built without SocketCAN \
         (cargo build --release --features socketcan -p handctl-host-sim)"
    )
}

#[cfg(not(feature = "socketcan"))]
fn open_socketcan(interface: &str, _clock: Clock) -> Result<Box<dyn Target>> {
    Err(without_socketcan(interface))
}

/// The candump log at `path`, if one was asked for.
pub fn open_log(path: Option<&PathBuf>) -> Result<Option<FrameLog>> {
    path.map(|p| FrameLog::create(p, "can0").with_context(|| format!("creating {}", p.display())))
        .transpose()
}

/// Closes the log of `path`, if one was opened: a write that failed (a
/// full disk) is an error naming the file.
pub fn close_log(log: Option<FrameLog>, path: Option<&PathBuf>) -> Result<()> {
    if let (Some(log), Some(path)) = (log, path) {
        log.finish()
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// Refuses a log that would write over one of the run's inputs.
pub fn refuse_overwrite(log: Option<&PathBuf>, inputs: &[&std::path::Path]) -> Result<()> {
    let Some(log) = log else { return Ok(()) };
    let Ok(log) = log.canonicalize() else {
        return Ok(());
    };
    for input in inputs {
        if input.canonicalize().is_ok_and(|input| input == log) {
            anyhow::bail!("--log {}: that is an input of this run", log.display());
        }
    }
    Ok(())
}

/// The calibration of a hand file's sensors, or the nominal one.
pub fn calibration_of(hand: Option<&PathBuf>) -> Result<Calibration> {
    Ok(match hand {
        Some(path) => Hand::load(path)?.calibration(),
        None => Calibration::NOMINAL,
    })
}

/// A flag set by Ctrl-C, SIGTERM or SIGHUP (whatever ends the program
/// politely: the run stops and its log is finished).
pub fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("installing the Ctrl-C handler")?;
    Ok(stop)
}

/// Prints a run's report (JSON or summary); the exit status says whether
/// every check held.
pub fn finish(report: &impl RunReport, output: OutputArgs) -> Result<ExitCode> {
    if output.json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        print!("{}", report.summary());
    }
    Ok(if report.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// A command line whose flags do not go together, found after a file
/// showed what the run is: clap's usage error, which [`super::main`]
/// prints as clap prints its own (exit status 2).
pub fn usage_error(message: impl std::fmt::Display) -> anyhow::Error {
    clap::Error::raw(
        clap::error::ErrorKind::ArgumentConflict,
        format!("{message}\n"),
    )
    .into()
}

/// A probability, 0 to 1 (clap's value parser): anything else, NaN
/// included, is refused naming the value.
pub fn probability(text: &str) -> Result<f64, String> {
    let p: f64 = text.parse().map_err(|e| format!("{e}"))?;
    if (0.0..=1.0).contains(&p) {
        Ok(p)
    } else {
        Err(format!("{p} is not a probability (0 to 1)"))
    }
}

/// A mean burst length of lost frames (clap's value parser): a finite
/// number of at least one frame.
pub fn burst_length(text: &str) -> Result<f64, String> {
    let l: f64 = text.trim().parse().map_err(|e| format!("{e}"))?;
    if l.is_finite() && l >= 1.0 {
        Ok(l)
    } else {
        Err(format!(
            "{l} is not a mean burst length (a finite number of frames, at least 1)"
        ))
    }
}

/// A number that must be finite (clap's value parser): NaN and the
/// infinities are refused naming the value.
pub fn finite(text: &str) -> Result<f64, String> {
    let x: f64 = text
        .trim()
        .parse()
        .map_err(|e| format!("{text:?} is not a number ({e})"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("{x} is not a finite number"))
    }
}

/// A finite number that is not negative.
pub fn non_negative(text: &str) -> Result<f64, String> {
    let x = finite(text)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(format!("{x} is negative"))
    }
}
