//! Nonlinear solvers on fixed-size nalgebra matrices (no heap).
//!
//! * [`levenberg_marquardt`]: damped Gauss-Newton for `M` residuals in `N`
//!   unknowns (`M >= N`), with a finite-difference Jacobian.

pub mod levenberg_marquardt;
pub mod linear;

pub use levenberg_marquardt::{
    LmOptions, LmReport, SolveError, central_differences, difference_step, solve,
    solve_with_jacobian,
};
pub use linear::solve_linear;
