//! Joint coordination driven by one parameter: the radius `R` of a virtual
//! cylinder that the fingers wrap around (Won and Robson; seed 000, section
//! 2.2, eq. 8-10).
//!
//! * [`wrap`]: the closed-form chain model, eq. 8 (long fingers) and eq. 9
//!   (thumb), its fingertip (eq. 10) and its valid `R` interval.
//! * [`surrogate`]: least-squares polynomial fits of the fingertip over an
//!   `R` interval, as eq. 11 does, with their maximum error.
//! * [`ellipse`]: the elliptic cross-section of section 2.2, solved
//!   numerically joint by joint.
//! * [`profile`]: radius profiles over time, joint onset delays, and the
//!   controller's four-finger hand.
//!
//! The derivation is written out in `docs/joint-model.md`.

pub mod ellipse;
pub mod profile;
pub mod surrogate;
pub mod wrap;

pub use ellipse::{EllipseError, EllipticFinger, EllipticPosture};
pub use profile::{ProfileShape, RProfile, ShapeProgress, WrapHandModel};
pub use surrogate::{FINGER_SURROGATE_TERMS, FingerSurrogate, FitError, Polynomial, TipSurrogate};
pub use wrap::{
    Bend, FingerPosture, LinearFractional, ModelError, Phalanges, RInterval, WrapFinger,
};
