//! Grasp tracking in the simulator (seed 003, section 4): the ground truth
//! of a prescribed object motion, and the run that feeds its potentiometer
//! counts to a controller and compares the pose it reports with the truth.
//! The scenario files are [`crate::files::grasp`]; the plots and the
//! validation section are in [`crate::report`].
//!
//! * [`truth`]: the fingers put on the object; [`rolling`]: their rolling
//!   along the motion in continuous time (the truth the runs measure
//!   against), and the Kerr-Roth step as its cross-check.
//! * [`run`]: the lockstep run; [`report`]: its report; [`loss`]: which
//!   frames a lossy stream loses, alone or in bursts.
//! * [`floor`]: the offline floor, a batch estimate of the whole run from
//!   the same readings, beside the online tracker.

pub mod floor;
pub mod loss;
pub mod report;
pub mod rolling;
pub mod run;
pub mod truth;
