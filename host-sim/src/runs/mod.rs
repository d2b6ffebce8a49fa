//! The runs: each drives a [`crate::target::Target`] with one kind of
//! input and checks what the controller answers.
//!
//! * [`sim`]: a joint scenario, every joint command against the truth;
//!   [`faults`]: the same with a fault plan between the exoskeleton and the
//!   controller, every fault's reaction judged.
//! * [`grasp`]: a grasp scenario, the tracked pose against the ground truth.
//! * [`profile`]: radius profiles in profile mode; [`plan`]: a grasp plan
//!   requested and its stream checked.
//! * [`replay`]: a candump log fed to a controller; [`bench`](mod@bench): every run on
//!   the firmware in QEMU, metered.
//! * [`recognize`]: a contact web recognised (no controller).
//! * [`config`](mod@config): a controller's settings over the bus, and as a
//!   TOML file.

pub mod bench;
pub mod config;
pub mod faults;
pub mod grasp;
pub mod plan;
pub mod profile;
pub mod recognize;
pub mod replay;
pub mod sim;
