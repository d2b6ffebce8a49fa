//! Nonlinear solvers on fixed-size nalgebra matrices (no heap).
//!
//! * [`levenberg_marquardt`]: damped Gauss-Newton for `M` residuals in `N`
//!   unknowns (`M >= N`), with a finite-difference Jacobian.
//! * [`nelder_mead`]: derivative-free simplex minimisation (`fminsearch`).

pub mod arrow;
pub mod eigen3;
pub mod levenberg_marquardt;
pub mod linear;
pub mod nelder_mead;
pub mod scalar;

pub use eigen3::symmetric_eigen3;
pub use levenberg_marquardt::{
    LmOptions, LmReport, LmSolve, NormalEquations, SolveError, central_differences,
    difference_step, solve, solve_with_jacobian,
};
pub use linear::{cholesky_factor, cholesky_solve, solve_linear, solve_spd};
pub use nelder_mead::{
    NelderMead, NelderMeadError, NelderMeadOptions, NelderMeadReport, StopReason, minimise_1,
    minimise_2, minimise_3,
};
