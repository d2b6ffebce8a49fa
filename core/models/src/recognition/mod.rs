//! Grasp recognition from the contact web (seed 004): virtual fingers, the
//! grasp cohesive index, and the power-grasp taxonomy.
//!
//! * [`cohesion`]: force coupling, membership indices (with the mixing
//!   rules of composite fingers), cohesive indices, and the exhaustive
//!   search over real-to-virtual finger mappings.
//! * [`classify`](mod@classify): the discrimination functions of the power grasps and the
//!   thumb-abduction rule.
//! * [`taxonomy`]: volar or not, fingertip or composite, circle or line.
//! * [`web`]: the contact web, the force model and the projection on the
//!   contact polygon's plane.

pub mod classify;
pub mod cohesion;
pub mod taxonomy;
pub mod web;

pub use classify::{COAL_HAMMER_THUMB_DEG, PowerGrasp, classify_power, discrimination};
pub use cohesion::{
    Configuration, MAX_CONTACTS, MAX_FINGERS, MAX_VIRTUAL_FINGERS, RealFinger, Scored,
    best_configurations, finger_membership, force_coupling, grasp_cohesive_index, membership,
};
pub use taxonomy::{Classification, GraspClass, PLANAR_SPREAD, classify};
pub use web::{Contact, ContactWeb, MAX_WEB_CONTACTS, WebError};
