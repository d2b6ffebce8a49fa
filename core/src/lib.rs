//! # handctl-core
//!
//! The control core of a robotic or prosthetic hand: everything that must
//! behave the same on a Cortex-M4F hand controller and on a PC running the
//! hardware-in-the-loop simulator.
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
//! types (`Outbox<32>` holds thirty-two frames, not "some"), remove
//! allocation failure as a run-time fault, and keep the cost of each call
//! proportional to its inputs. When a fixed buffer is full, the operation
//! hands the value back ([`controller::CapacityError`]) so the caller decides
//! what to drop.
//!
//! ## Map
//!
//! * [`frame`]: a classic CAN 2.0 frame implementing [`embedded_can::Frame`].
//! * [`e2e`]: end-to-end protection, CRC-8H2F with a data ID and a 4-bit
//!   alive counter.
//! * [`wire`]: the handctl CAN messages as checked byte views (`new_checked`,
//!   `parse`, `emit`), the message catalogue and a stateful decoder.
//! * [`slcan`]: the Lawicel ASCII serial-line CAN protocol, both sides.
//! * [`calibration`] and [`posture`]: fixed-point potentiometer calibration
//!   and the 16 joint angles of the 4-finger, 4-DOF exoskeleton.
//! * [`controller`]: the state machine shared by the firmware and the
//!   simulator: `step(now, incoming, outbox)`.
//! * [`joint_model`], [`circles`]: seed 000's one-parameter joint
//!   coordination; [`kinematics`], [`grasp`], [`acquisition`]: seed 003's
//!   exoskeleton reader; [`planner`]: seed 001's power-grasp planner;
//!   [`recognition`]: seed 004's virtual fingers and grasp cohesive index;
//!   [`solver`]: Levenberg-Marquardt, Nelder-Mead (also as an ask/tell state
//!   machine), Brent, regula falsi and Cholesky on fixed arrays.
//! * [`math`]: single-precision sine, cosine, arctangent, arcsine and
//!   arccosine with stated error bounds, and the FPU's square root; the
//!   models reach them through [`real::Real`].
//! * [`cost`]: the stage meter the firmware drives with its cycle counter,
//!   reported on the bus (`docs/performance.md`).
//!
//! ## Costs
//!
//! Decoding a frame is a bounds-checked copy of at most 8 bytes plus a
//! table-driven CRC over 9 bytes. A controller step is linear in the number
//! of incoming frames; its memory is `size_of::<Controller>()` (a few hundred
//! bytes) plus the caller's outbox.
#![no_std]
#![forbid(unsafe_code)]

pub mod acquisition;
pub mod calibration;
pub mod circles;
pub mod controller;
pub mod cost;
pub mod e2e;
pub mod frame;
pub mod grasp;
pub mod joint_model;
pub mod kinematics;
pub mod math;
pub mod planner;
pub mod posture;
pub mod real;
pub mod recognition;
pub mod slcan;
pub mod solver;
pub mod time;
pub mod wire;

pub use frame::CanFrame;
pub use time::{Duration, Instant};
