//! The `handctl` command line: run the hand controller against a virtual
//! exoskeleton, expose it as an SLCAN device, replay a candump log, compute
//! the seeds' models.
//!
//! One module per subcommand, each with its own `clap::Args` and `run`;
//! the groups several share (the target and the firmware, the output) and
//! the set-up they share are in `args`. A subcommand is a module here and
//! a line in [`Command`]. It is in the library, not the binary, so that the
//! argument handling can be fuzzed and property-tested as the binary sees
//! it ([`Cli::try_parse_from`], then [`run`]); `src/bin/handctl.rs` is
//! [`main`].

mod args;
mod bench;
mod calibrate;
mod circles;
mod config;
mod dbc;
mod monitor;
mod plan;
mod posture;
mod profile;
mod recognize;
mod recording;
mod replay;
mod serve;
mod sim;
mod validation;
pub mod vocabulary;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// The command line: one subcommand.
#[derive(Parser)]
#[command(
    name = "handctl",
    version,
    about = "Hand controller simulator: virtual exoskeleton, CAN transports, firmware in QEMU"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Run a scenario (default: the built-in open-close) and check every joint command.
    Sim(sim::SimArgs),
    /// Expose the controller as an SLCAN device on a TCP address, or as a
    /// node on a SocketCAN interface.
    Serve(serve::ServeArgs),
    /// Joint angles and positions of one finger of a wrap-model hand at radius R.
    Posture(posture::PostureArgs),
    /// Every root R of eq. 3, 4 and 5 for a circle configuration file.
    Circles(circles::CirclesArgs),
    /// Send radius profiles in profile mode and check every joint command against the wrap model.
    Profile(profile::ProfileArgs),
    /// Plan a power grasp (seed 001): the posture by Nelder-Mead, certified closings, the seed's spirals.
    Plan(plan::PlanArgs),
    /// Recognise a grasp from its contact web (seed 004): virtual fingers, C_eff, class.
    Recognize(recognize::RecognizeArgs),
    /// Print docs/validation.md: the seeds' tables and scenarios recomputed beside the paper's values.
    Validation(validation::ValidationArgs),
    /// Measure the release firmware in QEMU: instructions per stage and per 50 Hz step of
    /// every scenario, the probes, the flash, static RAM and stack, checked against the budgets.
    Bench(bench::BenchArgs),
    /// Feed a candump log to an in-process controller.
    Replay(replay::ReplayArgs),
    /// Calibrate a controller on a bus: prompts for the zero and jig poses, prints the
    /// sixteen channels, saves them with --save (docs/acquisition.md, docs/board.md).
    Calibrate(calibrate::CalibrateArgs),
    /// Write the DBC file of a node (can/handctl.dbc is node 1's).
    Dbc(dbc::DbcArgs),
    /// Read, write and save a controller's settings over the bus (node ID,
    /// bit rate, timeouts, limits, the tracking hand).
    Config(config::ConfigArgs),
    /// Watch a bus (SLCAN, SocketCAN) or a candump log in the Rerun viewer:
    /// every frame decoded into the entities a simulated run logs (docs/view.md).
    Monitor(monitor::MonitorArgs),
}

/// Parses a command line (its first word is the program's name) as the
/// binary does, without exiting: clap's error for one it refuses.
pub fn parse<I, T>(line: I) -> Result<Cli, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    Cli::try_parse_from(line)
}

/// Runs one parsed command line: the exit status, or an error to print.
pub fn run(command: Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Sim(args) => sim::run(args),
        Command::Monitor(args) => monitor::run(args),
        Command::Serve(args) => serve::run(args),
        Command::Posture(args) => posture::run(args),
        Command::Circles(args) => circles::run(args),
        Command::Profile(args) => profile::run(args),
        Command::Plan(args) => plan::run(args),
        Command::Recognize(args) => recognize::run(args),
        Command::Validation(args) => validation::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Dbc(args) => dbc::run(args),
        Command::Config(args) => config::run(args),
    }
}

/// The binary: parses the process's arguments (clap prints its usage
/// errors, exit status 2), runs them, prints an error (exit status 2).
pub fn main() -> ExitCode {
    match run(Cli::parse().command) {
        Ok(code) => code,
        Err(error) => {
            if let Some(usage) = error.downcast_ref::<clap::Error>() {
                usage.exit()
            }
            eprintln!("handctl: {error:#}");
            ExitCode::from(2)
        }
    }
}
