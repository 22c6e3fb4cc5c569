//! Dense LU with partial pivoting (faer, sequential) for the Newton matrix,
//! keeping the factorisation so that it can be reused over several
//! iterations and steps (modified Newton).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::{Mat, MatMut, Par};

/// A factored square matrix.
pub struct DenseLu {
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    buf: MemBuffer,
    n: usize,
    /// Smallest relative pivot of the last factorisation: `|U_ii|` over the
    /// largest magnitude in the pivot's original row and column of `A`
    /// (see [`DenseLu::factor`]).
    pub pivot_ratio: f64,
}

impl DenseLu {
    /// Workspace for `n × n` matrices.
    pub fn new(n: usize) -> Self {
        let req = factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default())
            .or(solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq));
        DenseLu {
            lu: Mat::zeros(n, n),
            perm: vec![0; n],
            perm_inv: vec![0; n],
            buf: MemBuffer::new(req),
            n,
            pivot_ratio: 0.0,
        }
    }

    /// Matrix to fill before [`DenseLu::factor`].
    pub fn matrix_mut(&mut self) -> MatMut<'_, f64> {
        self.lu.as_mut()
    }

    /// Factors the matrix filled through [`DenseLu::matrix_mut`] in place.
    /// Returns `false` if it is singular to working precision or not finite:
    /// some pivot `|U_ii|` is below 1e-13 times the largest magnitude in its
    /// original row or column (elimination cancelled that row or column
    /// down to round-off, i.e. it depends on the others). Unlike a ratio of
    /// pivots, this does not flag saddle-point matrices whose constraint
    /// pivots are legitimately small, `−C A⁻¹ Cᵀ ~ 1/|A|`, when stiff modes
    /// make `|A|` large (steps far above the shortest modal period).
    pub fn factor(&mut self) -> bool {
        let n = self.n;
        let finite = (0..n).all(|j| (0..n).all(|i| self.lu[(i, j)].is_finite()));
        if !finite {
            self.pivot_ratio = 0.0;
            return false;
        }
        let mut row_max = vec![0.0f64; n];
        let mut col_max = vec![0.0f64; n];
        for j in 0..n {
            for i in 0..n {
                let a = self.lu[(i, j)].abs();
                row_max[i] = row_max[i].max(a);
                col_max[j] = col_max[j].max(a);
            }
        }
        let stack = MemStack::new(&mut self.buf);
        factor::lu_in_place(
            self.lu.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            stack,
            Default::default(),
        );
        // Row i of P A is row perm[i] of A.
        let mut ratio = f64::INFINITY;
        for i in 0..n {
            let scale = row_max[self.perm[i]].max(col_max[i]);
            let d = self.lu[(i, i)].abs();
            ratio = ratio.min(if scale > 0.0 { d / scale } else { 0.0 });
        }
        self.pivot_ratio = if n == 0 { 1.0 } else { ratio };
        self.pivot_ratio > 1e-13
    }

    /// Solves `A x = b` in place (`b` has length n).
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        let n = self.n;
        let stack = MemStack::new(&mut self.buf);
        let perm = faer::perm::PermRef::new_checked(&self.perm, &self.perm_inv, n);
        let rhs = faer::MatMut::from_column_major_slice_mut(b, n, 1);
        solve::solve_in_place(
            self.lu.as_ref(),
            self.lu.as_ref(),
            perm,
            rhs,
            Par::Seq,
            stack,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves() {
        let n = 7;
        let mut lu = DenseLu::new(n);
        let a = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                0.1
            } else {
                ((i * 3 + j * 5) % 7) as f64 - 3.0
            }
        });
        lu.matrix_mut().copy_from(&a);
        assert!(lu.factor());
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
        let mut b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| a[(i, j)] * x[j]).sum())
            .collect();
        lu.solve_in_place(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "{b:?}");
        }
    }

    /// A saddle-point matrix with a stiff block (entries 1e12) is regular;
    /// the same with a repeated constraint row is singular.
    #[test]
    fn singularity_is_relative_to_rows_and_columns() {
        let build = |stiff: f64, repeat: bool| {
            // [diag(stiff, stiff, 1) Cᵀ; C 0], C = [[1, 0, 1], [0, 1, 0]] or
            // with its second row equal to the first.
            let c = if repeat {
                [[1.0, 0.0, 1.0], [1.0, 0.0, 1.0]]
            } else {
                [[1.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
            };
            let mut lu = DenseLu::new(5);
            let mut m = lu.matrix_mut();
            m[(0, 0)] = stiff;
            m[(1, 1)] = stiff;
            m[(2, 2)] = 1.0;
            for i in 0..2 {
                for j in 0..3 {
                    m[(3 + i, j)] = c[i][j];
                    m[(j, 3 + i)] = c[i][j];
                }
            }
            let ok = lu.factor();
            (ok, lu.pivot_ratio)
        };
        for stiff in [1.0, 1e6, 1e12] {
            let (ok, r) = build(stiff, false);
            assert!(ok, "stiffness {stiff}: relative pivot {r:.2e}");
            let (ok, r) = build(stiff, true);
            assert!(
                !ok,
                "repeated constraint, stiffness {stiff}: relative pivot {r:.2e}"
            );
        }
    }
}
