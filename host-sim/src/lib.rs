//! # handctl-host-sim
//!
//! The host side of handctl: a virtual exoskeleton that streams
//! potentiometer frames over CAN to a controller and checks every frame it
//! answers, with the controller either in this process
//! ([`target::inproc`]) or as the real firmware ELF in QEMU
//! ([`target::qemu`]); the CAN transports of the host shim
//! ([`transport`]); candump logs ([`candump`]) and their replay
//! ([`replay`]). The `handctl` binary is its command line.

pub mod bench;
pub mod candump;
pub mod circles_file;
pub mod config;
pub mod faults;
pub mod grasp;
pub mod hand;
pub mod lms_hand;
pub mod operator;
pub mod plan;
pub mod plan_run;
pub mod plot;
pub mod profile_run;
pub mod recognition_synth;
pub mod recognize;
pub mod replay;
pub mod scenario;
pub mod sim;
pub mod target;
pub mod transport;
pub mod validation;
pub mod wrap_hand;
