//! # handctl-models
//!
//! The seed papers' models, made to run on a Cortex-M4F and checked against
//! the papers (`docs/validation.md`): everything of handctl that computes in
//! floating point.
//!
//! ## Promises
//!
//! * `#![no_std]`, no `alloc`, no heap: every matrix is a fixed-size
//!   nalgebra type, every list a const-generic array.
//! * No `unsafe` (`forbid(unsafe_code)`), and no panics on any input: NaN,
//!   an out-of-range radius, a singular matrix and non-convergence are typed
//!   errors. Each numeric function states its error bound.
//! * Every model is written once over [`real::Real`] (`f32` on the target,
//!   `f64` for the host's checks); for `f32` the elementary functions are
//!   the single-precision kernels of [`math`], the same bits on the host and
//!   the target.
//!
//! ## Map
//!
//! * [`joint_model`], [`circles`]: seed 000's one-parameter joint
//!   coordination (the wrap model, its surrogates, R profiles, circle
//!   configurations by Pedoe maps).
//! * [`kinematics`], [`grasp`]: seed 003's LMS-hand kinematics, initial
//!   grasp and rolling-contact tracking.
//! * [`planner`]: seed 001's power-grasp planner (Nelder-Mead posture,
//!   logarithmic spirals, DIP = 2/3 PIP), also as a job done in slices.
//! * [`recognition`]: seed 004's contact web, virtual fingers, grasp
//!   cohesive index and taxonomy.
//! * [`solver`]: Levenberg-Marquardt, Nelder-Mead (also as an ask/tell state
//!   machine), Brent, regula falsi, Cholesky, the block-arrow solve and the
//!   symmetric 3x3 eigen solver on fixed arrays.
//! * [`math`] and [`real`]: the kernels and the float trait over them.
//!
//! The wire types the models produce (joint angles, profile shapes) come
//! from `handctl-wire`; nothing here sends or receives a frame.
#![no_std]
#![forbid(unsafe_code)]

pub mod circles;
pub mod grasp;
pub mod joint_model;
pub mod kinematics;
pub mod math;
pub mod planner;
pub mod real;
pub mod recognition;
pub mod solver;

use handctl_wire as wire;
use handctl_wire::{posture, time};
