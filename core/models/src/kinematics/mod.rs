//! Kinematics of the LMS hand and its isomorphic exoskeleton (seed 003,
//! section 2, Fig. 3 and appendix): three fingers and a thumb, 4 DOF each.
//!
//! * [`lms`]: fingertip orientation `^P A_T` (the appendix's matrices, with
//!   the printed typo corrected), fingertip position, the rotational
//!   Jacobian consistent with `^P A_T`, and the contact point on the
//!   hemispherical fingertip.
//!
//! The derivation and what was found about the printed `J_w` are in
//! `docs/kinematics.md`.

pub mod lms;

pub use lms::{Chain, FingerGeometry, FingerKind, LmsHand};
