//! Nonlinear solvers on fixed-size nalgebra matrices (no heap).
//!
//! * [`levenberg_marquardt`]: damped Gauss-Newton for `M` residuals in `N`
//!   unknowns (`M >= N`), with a finite-difference Jacobian.

pub mod levenberg_marquardt;
pub mod linear;

pub use levenberg_marquardt::{LmOptions, LmReport, SolveError, solve};
pub use linear::solve_linear;
