//! The normal equations of a block-arrow Jacobian, solved by their Schur
//! complement.
//!
//! `B` blocks of `R` residuals each depend on `S` shared unknowns and on
//! their own unknowns only (at most `Q` each); `D` further residuals are
//! each a weight times one unknown (a measurement pulling it). The
//! tracker's Jacobian is such (the object's pose is shared by the three
//! fingers; each finger has its contact and its re-solved joints): its
//! `J^T J` is an arrow, a shared `S x S` block bordered by `B` blocks
//! coupling it to diagonal `Q x Q` blocks. Eliminating the own unknowns
//! block by block (`S - E_b C_b^-1 E_b^T`, then back) solves it in
//! `B (Q^3 / 6 + S Q^2 + S^2 Q) + S^3 / 6` multiply-adds, against
//! `(S + B Q)^3 / 6` dense, and forms it over the blocks' entries, not the
//! zeros between them.
//!
//! The damped step is the dense one's ([`super::NormalEquations`] for a
//! matrix) to rounding: a test compares them.

use super::levenberg_marquardt::NormalEquations;
use super::linear::{
    back_substitute_leading, cholesky_factor, cholesky_factor_leading, cholesky_solve, dot,
    forward_substitute_leading,
};
use crate::real::Real;
use nalgebra::{SMatrix, SVector};

/// A Jacobian of block-arrow form and its undamped normal equations.
#[derive(Clone, Copy, Debug)]
pub struct ArrowJacobian<
    T: Real,
    const B: usize,
    const R: usize,
    const S: usize,
    const Q: usize,
    const D: usize,
> {
    shared: [SMatrix<T, R, S>; B],
    own: [SMatrix<T, R, Q>; B],
    own_index: [[Option<usize>; Q]; B],
    diagonal: [(usize, usize, T); D],
    /// `sum_b shared_b^T shared_b`.
    shared_normal: SMatrix<T, S, S>,
    /// `own_b^T own_b` plus the squared weights of the block's diagonal
    /// residuals.
    own_normal: [SMatrix<T, Q, Q>; B],
    /// Own columns in use: the leading ones.
    own_used: [usize; B],
    /// `shared_b^T own_b`.
    coupling: [SMatrix<T, S, Q>; B],
    /// Whether the blocks have been filled (and must be zeroed before the
    /// next fill).
    formed: bool,
}

impl<T: Real, const B: usize, const R: usize, const S: usize, const Q: usize, const D: usize>
    ArrowJacobian<T, B, R, S, Q, D>
{
    /// Block `b` is residual rows `R b .. R b + R`: `shared[b]` their
    /// derivatives by the unknowns `0 .. S`, `own[b]` by its own unknowns,
    /// own column `c` being the unknown `own_index[b][c]` (`None`: the
    /// column is unused and must be zero; the used ones come first).
    /// `diagonal` lists the weighted
    /// residuals `(row, unknown, weight)`: row `row` is `weight` times the
    /// unknown plus a constant; an unknown that is no block's own is
    /// ignored there.
    pub fn new(
        shared: [SMatrix<T, R, S>; B],
        own: [SMatrix<T, R, Q>; B],
        own_index: [[Option<usize>; Q]; B],
        diagonal: [(usize, usize, T); D],
    ) -> Self {
        Self::from_blocks(own_index, diagonal, |b, s, o| {
            if let (Some(shared), Some(own)) = (shared.get(b), own.get(b)) {
                *s = *shared;
                *o = *own;
            }
        })
    }

    /// [`ArrowJacobian::new`] with the blocks written in place by `fill(b,
    /// shared_b, own_b)` (both zero on entry): no copy of them.
    pub fn from_blocks(
        own_index: [[Option<usize>; Q]; B],
        diagonal: [(usize, usize, T); D],
        fill: impl FnMut(usize, &mut SMatrix<T, R, S>, &mut SMatrix<T, R, Q>),
    ) -> Self {
        let mut jacobian = Self::zeroed(own_index, diagonal);
        jacobian.refill(fill);
        jacobian
    }

    /// A Jacobian of this structure with every block zero, for
    /// [`ArrowJacobian::refill`] to fill in place (an iterative solve
    /// keeps one: [`super::LmSolve::iterate_in`]).
    pub fn zeroed(own_index: [[Option<usize>; Q]; B], diagonal: [(usize, usize, T); D]) -> Self {
        ArrowJacobian {
            shared: [SMatrix::zeros(); B],
            own: [SMatrix::zeros(); B],
            own_index,
            diagonal,
            shared_normal: SMatrix::zeros(),
            own_normal: [SMatrix::zeros(); B],
            own_used: own_index.map(|index| index.iter().take_while(|k| k.is_some()).count()),
            coupling: [SMatrix::zeros(); B],
            formed: false,
        }
    }

    /// The blocks written again by `fill(b, shared_b, own_b)` (both zero
    /// on entry) and the normal equations formed from them, in place: the
    /// Jacobian of [`ArrowJacobian::from_blocks`] without its copy (about
    /// 2 KiB for the tracker's, 1 900 instructions on the M4F).
    pub fn refill(
        &mut self,
        mut fill: impl FnMut(usize, &mut SMatrix<T, R, S>, &mut SMatrix<T, R, Q>),
    ) {
        if self.formed {
            self.shared = [SMatrix::zeros(); B];
            self.own = [SMatrix::zeros(); B];
            self.shared_normal = SMatrix::zeros();
            self.own_normal = [SMatrix::zeros(); B];
            self.coupling = [SMatrix::zeros(); B];
        }
        self.formed = true;
        for (b, (shared, own)) in self.shared.iter_mut().zip(self.own.iter_mut()).enumerate() {
            fill(b, shared, own);
        }
        let normals = self.own_normal.iter_mut().zip(self.coupling.iter_mut());
        for ((shared, own), (own_normal, coupling)) in
            self.shared.iter().zip(&self.own).zip(normals)
        {
            add_upper_gram(shared, &mut self.shared_normal, T::one());
            add_upper_gram(own, own_normal, T::one());
            add_product(shared, own, coupling);
        }
        for &(_, unknown, weight) in &self.diagonal {
            if let Some((b, c)) = locate(&self.own_index, unknown)
                && let Some(entry) = self.own_normal.get_mut(b).and_then(|n| n.get_mut((c, c)))
            {
                *entry += weight * weight;
            }
        }
    }
}

/// `out += sign a^T a`, its upper triangle only (all that the Cholesky
/// factorisation reads): column dot products, `K (K + 1) / 2` of them.
fn add_upper_gram<T: Real, const R: usize, const K: usize>(
    a: &SMatrix<T, R, K>,
    out: &mut SMatrix<T, K, K>,
    sign: T,
) {
    let columns = a.as_slice();
    let out = out.as_mut_slice();
    for j in 0..K {
        let column_j = columns.get(j * R..j * R + R).unwrap_or(&[]);
        for i in 0..=j {
            let column_i = columns.get(i * R..i * R + R).unwrap_or(&[]);
            if let Some(slot) = out.get_mut(j * K + i) {
                *slot += sign * dot(column_i, column_j);
            }
        }
    }
}

/// `out = a^T b` by column dot products.
fn add_product<T: Real, const R: usize, const X: usize, const Y: usize>(
    a: &SMatrix<T, R, X>,
    b: &SMatrix<T, R, Y>,
    out: &mut SMatrix<T, X, Y>,
) {
    let (a, b) = (a.as_slice(), b.as_slice());
    let out = out.as_mut_slice();
    for j in 0..Y {
        let column_j = b.get(j * R..j * R + R).unwrap_or(&[]);
        for i in 0..X {
            let column_i = a.get(i * R..i * R + R).unwrap_or(&[]);
            if let Some(slot) = out.get_mut(j * X + i) {
                *slot += dot(column_i, column_j);
            }
        }
    }
}

/// The block and own column of unknown `unknown`.
fn locate<const B: usize, const Q: usize>(
    own_index: &[[Option<usize>; Q]; B],
    unknown: usize,
) -> Option<(usize, usize)> {
    own_index.iter().enumerate().find_map(|(b, index)| {
        index
            .iter()
            .position(|&k| k == Some(unknown))
            .map(|c| (b, c))
    })
}

/// `d + lambda max(d, 1e-12)` on the diagonal, as the dense step damps.
fn damp<T: Real, const K: usize>(m: &mut SMatrix<T, K, K>, lambda: T) {
    for i in 0..K {
        if let Some(d) = m.get_mut((i, i)) {
            *d += lambda * (*d).max(T::of(1e-12));
        }
    }
}

impl<
    T: Real,
    const B: usize,
    const R: usize,
    const S: usize,
    const Q: usize,
    const D: usize,
    const M: usize,
    const N: usize,
> NormalEquations<T, M, N> for ArrowJacobian<T, B, R, S, Q, D>
{
    fn gradient(&self, residual: &SVector<T, M>) -> SVector<T, N> {
        let mut g = SVector::<T, N>::zeros();
        let rows = residual.as_slice();
        for (b, (shared, own)) in self.shared.iter().zip(&self.own).enumerate() {
            let block = SVector::<T, R>::from_fn(|k, _| {
                rows.get(R * b + k).copied().unwrap_or_else(T::zero)
            });
            let to_shared = shared.tr_mul(&block);
            for (slot, v) in g.iter_mut().zip(to_shared.iter()) {
                *slot += *v;
            }
            let to_own = own.tr_mul(&block);
            let index = self.own_index.get(b).copied().unwrap_or([None; Q]);
            for (k, v) in index.into_iter().zip(to_own.iter()) {
                if let Some(slot) = k.and_then(|k| g.get_mut(k)) {
                    *slot += *v;
                }
            }
        }
        for &(row, unknown, weight) in &self.diagonal {
            if let (Some(slot), Some(r)) = (g.get_mut(unknown), rows.get(row)) {
                *slot += weight * *r;
            }
        }
        g
    }

    fn damped_step(&self, lambda: T, gradient: &SVector<T, N>) -> Option<SVector<T, N>> {
        let mut schur = self.shared_normal;
        damp(&mut schur, lambda);
        let mut rhs =
            SVector::<T, S>::from_fn(|k, _| gradient.get(k).copied().unwrap_or_else(T::zero));
        // Per block, with C_b = U^T U: V = U^-T E_b^T and y = U^-T g_b,
        // so that E_b C_b^-1 E_b^T = V^T V and E_b C_b^-1 g_b = V^T y.
        let mut factors = [SMatrix::<T, Q, Q>::zeros(); B];
        let mut reduced = [SMatrix::<T, Q, S>::zeros(); B];
        let mut own_rhs = [SVector::<T, Q>::zeros(); B];
        for b in 0..B {
            let (factor, v, y) = (
                factors.get_mut(b)?,
                reduced.get_mut(b)?,
                own_rhs.get_mut(b)?,
            );
            let (index, coupling, &used) = (
                self.own_index.get(b)?,
                self.coupling.get(b)?,
                self.own_used.get(b)?,
            );
            *factor = *self.own_normal.get(b)?;
            for c in 0..used {
                if let Some(d) = factor.get_mut((c, c)) {
                    *d += lambda * (*d).max(T::of(1e-12));
                }
            }
            cholesky_factor_leading(factor, used)?;
            let own_gradient = SVector::<T, Q>::from_fn(|c, _| {
                index
                    .get(c)
                    .copied()
                    .flatten()
                    .and_then(|k| gradient.get(k).copied())
                    .unwrap_or_else(T::zero)
            });
            *y = forward_substitute_leading(factor, own_gradient, used)?;
            for (mut column, row) in v.column_iter_mut().zip(coupling.row_iter()) {
                column.copy_from(&forward_substitute_leading(factor, row.transpose(), used)?);
            }
            add_upper_gram(v, &mut schur, -T::one());
            for (slot, column) in rhs.iter_mut().zip(v.as_slice().chunks_exact(Q)) {
                *slot -= dot(column, y.as_slice());
            }
        }
        cholesky_factor(&mut schur)?;
        let shared_step = cholesky_solve(&schur, rhs)?;
        let mut step = SVector::<T, N>::zeros();
        for (slot, v) in step.iter_mut().zip(shared_step.iter()) {
            *slot = *v;
        }
        for (((index, factor), v), (y, &used)) in self
            .own_index
            .iter()
            .zip(&factors)
            .zip(&reduced)
            .zip(own_rhs.iter().zip(&self.own_used))
        {
            let own = back_substitute_leading(factor, y - v * shared_step, used)?;
            for (k, v) in index.iter().zip(own.iter()) {
                if let Some(slot) = k.and_then(|k| step.get_mut(k)) {
                    *slot = *v;
                }
            }
        }
        Some(step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pseudo-random arrow Jacobian (two blocks of 4 rows, 3 shared
    /// unknowns, 3 own columns of which block 1 uses 2, two weighted rows)
    /// and the same Jacobian dense.
    #[allow(clippy::type_complexity)]
    fn example() -> (ArrowJacobian<f64, 2, 4, 3, 3, 2>, SMatrix<f64, 10, 8>) {
        let value = |seed: usize| ((seed * 7919 % 101) as f64) / 50.0 - 1.0;
        let shared = [
            SMatrix::<f64, 4, 3>::from_fn(|r, c| value(r * 3 + c + 1)),
            SMatrix::<f64, 4, 3>::from_fn(|r, c| value(r * 5 + c + 40)),
        ];
        let mut own = [
            SMatrix::<f64, 4, 3>::from_fn(|r, c| value(r * 11 + c + 70)),
            SMatrix::<f64, 4, 3>::from_fn(|r, c| value(r * 13 + c + 90)),
        ];
        own[1].column_mut(2).fill(0.0);
        let own_index = [[Some(3), Some(4), Some(7)], [Some(5), Some(6), None]];
        let diagonal = [(8, 7, 2.0), (9, 6, 0.5)];
        let mut dense = SMatrix::<f64, 10, 8>::zeros();
        for b in 0..2 {
            for r in 0..4 {
                for c in 0..3 {
                    dense[(4 * b + r, c)] = shared[b][(r, c)];
                    if let Some(k) = own_index[b][c] {
                        dense[(4 * b + r, k)] = own[b][(r, c)];
                    }
                }
            }
        }
        for &(row, unknown, weight) in &diagonal {
            dense[(row, unknown)] = weight;
        }
        (ArrowJacobian::new(shared, own, own_index, diagonal), dense)
    }

    #[test]
    fn the_arrow_step_is_the_dense_step() {
        let (arrow, dense) = example();
        let residual = SVector::<f64, 10>::from_fn(|r, _| (r as f64 * 0.7).sin());
        let g_dense: SVector<f64, 8> = NormalEquations::<f64, 10, 8>::gradient(&dense, &residual);
        let g_arrow: SVector<f64, 8> = arrow.gradient(&residual);
        assert!((g_dense - g_arrow).amax() < 1e-12, "{g_dense} {g_arrow}");
        for lambda in [0.0, 1e-3, 10.0] {
            let a: SVector<f64, 8> =
                NormalEquations::<f64, 10, 8>::damped_step(&dense, lambda, &g_dense).unwrap();
            let b: SVector<f64, 8> =
                NormalEquations::<f64, 10, 8>::damped_step(&arrow, lambda, &g_dense).unwrap();
            assert!(
                (a - b).amax() < 1e-9 * (1.0 + a.amax()),
                "{lambda}: {a} {b}"
            );
        }
    }

    #[test]
    fn a_jacobian_refilled_in_place_is_the_one_built_anew() {
        // Filled once with other blocks (every entry 3), then refilled
        // with the example's: the same normal equations as the example.
        let (arrow, _) = example();
        let mut reused: ArrowJacobian<f64, 2, 4, 3, 3, 2> =
            ArrowJacobian::zeroed(arrow.own_index, arrow.diagonal);
        reused.refill(|_, shared, own| {
            shared.fill(3.0);
            own.fill(3.0);
        });
        reused.refill(|b, shared, own| {
            *shared = arrow.shared[b];
            *own = arrow.own[b];
        });
        assert_eq!(reused.shared_normal, arrow.shared_normal);
        assert_eq!(reused.own_normal, arrow.own_normal);
        assert_eq!(reused.coupling, arrow.coupling);
        let g = SVector::<f64, 8>::from_fn(|r, _| (r as f64 * 0.3).cos());
        assert_eq!(
            NormalEquations::<f64, 10, 8>::damped_step(&reused, 1e-3, &g),
            NormalEquations::<f64, 10, 8>::damped_step(&arrow, 1e-3, &g)
        );
    }

    #[test]
    fn a_non_finite_jacobian_has_no_step() {
        let (mut arrow, _) = example();
        arrow.own_normal[0][(1, 1)] = f64::NAN;
        let g = SVector::<f64, 8>::repeat(1.0);
        assert_eq!(
            NormalEquations::<f64, 10, 8>::damped_step(&arrow, 1e-3, &g),
            None
        );
    }
}
