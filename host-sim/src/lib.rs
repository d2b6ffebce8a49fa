//! # handctl-host-sim
//!
//! The host side of handctl: a virtual exoskeleton that streams
//! potentiometer frames over CAN to a controller and checks every frame it
//! answers, with the controller either in this process or as the real
//! firmware ELF in QEMU. By role:
//!
//! * [`files`]: every file kind it reads (scenarios, hands, plans, fault
//!   plans, circle configurations, candump logs) and their one error type.
//! * [`exoskeleton`]: the virtual operator, the potentiometer counts and
//!   the frames they travel in.
//! * [`target`]: where the controller runs (in process, QEMU), and
//!   [`transport`]: the CAN transports of the host shim (in-process bus,
//!   SLCAN over TCP, SocketCAN).
//! * [`check`]: the judges of the joint commands, shared by the runs.
//! * [`runs`]: the runs, each an input against a target with its checks.
//! * [`report`]: drawings, the validation document, and the [`report::RunReport`]
//!   trait of every run's report.
//! * `view` (cargo feature `rerun`): recordings for the Rerun viewer.
//!
//! * [`cli`]: the `handctl` command line (the binary is its `main`).

pub mod check;
pub mod cli;
pub mod exoskeleton;
pub mod files;
pub mod report;
pub mod runs;
pub mod target;
pub mod transport;
#[cfg(feature = "rerun")]
pub mod view;
