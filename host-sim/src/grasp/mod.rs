//! Grasp tracking in the simulator (seed 003, section 4): scenario files,
//! the ground truth of a prescribed object motion, and the run that feeds
//! its potentiometer counts to a controller and compares the pose it
//! reports with the truth.
//!
//! * [`scenario`]: the TOML files of `scenarios/grasp/`.
//! * [`truth`]: the fingers put on the object, then the Kerr-Roth step
//!   along the motion.

pub mod plots;
pub mod run;
pub mod scenario;
pub mod truth;
pub mod validation;
