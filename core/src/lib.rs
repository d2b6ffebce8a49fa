//! # handctl-core
//!
//! The hand controller: the state machine shared by the firmware and the
//! simulator, over the protocol of `handctl-wire` and the models of
//! `handctl-models`. Everything that must behave the same on a Cortex-M4F
//! hand controller and on a PC running the hardware-in-the-loop simulator.
//!
//! ## Layers
//!
//! ```text
//! handctl-wire    frame, time, E2E, the message catalogue, SLCAN   (no nalgebra)
//! handctl-models  real, math, solvers, joint model, circles, kinematics,
//!                 grasp, planner, recognition                       (nalgebra)
//! handctl-core    acquisition, calibration, controller, cost        (this crate)
//! ```
//!
//! This crate re-exports both layers under their old paths
//! (`handctl_core::wire`, `handctl_core::e2e`, `handctl_core::planner`...), so
//! a board or a tool depends on one crate; one that only speaks the
//! protocol depends on `handctl-wire` alone.
//!
//! ## Promises
//!
//! * `#![no_std]`, no `alloc`, no heap. Every buffer is a fixed-size array
//!   owned by the caller or by a struct the caller owns; capacities are const
//!   generics. There is no global state: two controllers in one process do
//!   not interfere.
//! * No `unsafe` (`forbid(unsafe_code)`), and no panics on any input: every
//!   fallible operation returns a small typed error. The crate is linted with
//!   clippy's `unwrap_used`, `expect_used`, `panic` and `indexing_slicing`.
//! * Time is passed in as an [`Instant`]; the core never reads a clock (nor
//!   a cycle counter: the firmware hands one in, [`cost::CycleCounter`]).
//! * The acquisition path (12-bit ADC counts to calibrated joint angles) is
//!   integer fixed point, so the host and the target compute the same bits.
//!
//! ## Why no heap
//!
//! A hand controller runs for hours in a loop whose memory use must be known
//! before it is flashed. Fixed arrays make the worst case visible in the
//! types (`Outbox<40>` holds forty frames, not "some"), remove allocation
//! failure as a run-time fault, and keep the cost of each call proportional
//! to its inputs. When a fixed buffer is full, the operation hands the value
//! back ([`controller::CapacityError`]) so the caller decides what to drop.
//!
//! ## Map
//!
//! * [`acquisition`], [`calibration`]: fixed-point potentiometer
//!   calibration, the two-pose calibrator, plausibility and the record a
//!   board stores.
//! * [`controller`]: the state machine: `step(now, incoming, outbox)`,
//!   `poll_at(now)`, the next instant it needs to run, and `work(outbox)`,
//!   a slice of the background work due (`has_work()`).
//! * [`settings`]: the settings a user changes over the bus, with their
//!   keys, ranges and units, stored with the calibration.
//! * [`cost`]: the stage meter the firmware drives with its cycle counter,
//!   reported on the bus (`docs/performance.md`).
//! * From `handctl-wire`: [`frame`], [`time`], [`e2e`], [`wire`], [`slcan`],
//!   [`posture`].
//! * From `handctl-models`: [`joint_model`], [`circles`], [`kinematics`],
//!   [`grasp`], [`planner`], [`recognition`], [`solver`], [`math`], [`real`].
//!
//! ## Costs
//!
//! A controller step is linear in the number of incoming frames; its memory
//! is `size_of::<Controller>()` plus the caller's outbox. The per-stage
//! instruction counts on the target are in `docs/performance.md`.
#![no_std]
#![forbid(unsafe_code)]

pub mod acquisition;
pub mod calibration;
pub mod controller;
pub mod cost;
pub mod settings;

#[cfg(feature = "models")]
pub use handctl_models::{
    circles, grasp, joint_model, kinematics, math, planner, real, recognition, solver,
};
pub use handctl_wire::{self as wire, e2e, frame, posture, slcan, time};

pub use handctl_wire::{CanFrame, Duration, Instant};
