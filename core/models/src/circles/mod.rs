//! Circle configurations through Pedoe maps (Kocik; seed 000, section 2.1).
//!
//! A circle of radius `r` centred at `(x, y)` maps to its Pedoe vector
//! `(1/r, (x^2 + y^2 - r^2)/r, x/r, y/r)` in a Minkowski space whose inner
//! product, with the metric `g` of eq. 2, is the Pedoe product
//! `<C1, C2> = (d^2 - r1^2 - r2^2) / (2 r1 r2)` (eq. 1; the numerator is the
//! Darboux product). Four independent circles with data matrix `A` and
//! configuration matrix `f` (`f_ij = <C_i, C_j>`) satisfy `A F A^T = G` with
//! `F = f^-1`, `G = g^-1` (eq. 2), whose diagonal entries are eq. 3-5.
//!
//! * [`circle`]: the circle, its Pedoe vector, Darboux and Pedoe products.
//! * [`configuration`]: configuration matrices from pairwise interactions,
//!   the six named configurations of eq. 7, residuals and the identity.
//! * [`bounded`]: values carried with a bound on their rounding error.
//! * [`grid`]: the fixed scan grid, a constant fraction of `R` per step.
//! * [`roots`]: every root of a residual in an interval, with its kind
//!   (crossing or touching) and an error bound.

pub mod bounded;
pub mod circle;
pub mod configuration;
pub mod grid;
pub mod roots;

pub use bounded::Bounded;
pub use circle::{Circle, G_INVERSE, MINKOWSKI_METRIC};
pub use configuration::{
    BoundedCircle, BoundedNumerators, CircleError, CircleName, Configuration, Interaction,
    Interactions, Numerators, Residuals, configuration_matrix,
};
pub use roots::{Root, RootError, RootKind, RootOptions, Roots};
