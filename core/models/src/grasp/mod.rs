//! The grasped object of the exoskeleton reader (seed 003, section 3).
//!
//! * [`initial`]: the initial grasp, the static equations (1') and (2')
//!   with partial knowledge of the contact points, for a parallelepiped, a
//!   cylinder and a sphere.
//! * [`tracking`]: each step's pose through the rolling contacts, and the
//!   ground truth of a prescribed motion.

pub mod initial;
pub mod tracking;

pub use initial::{
    GuessError, InitialGrasp, InitialGraspSolve, ObjectShape, circumcentre, guess_initial_grasp,
    pitch_yaw_roll, solve_initial_grasp,
};
