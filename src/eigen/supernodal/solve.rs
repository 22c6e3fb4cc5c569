//! Supernodal triangular solves with the factor, subtrees in parallel.
//!
//! With `P A Pᵀ = L D Lᵀ` (`D = I` for `LLᵀ`) and `Y = P B`:
//!
//! * forward, `L Z = Y`, children before parents, each supernode gathering
//!   the contributions of its updating descendants (left-looking, like the
//!   factorisation):
//!
//!   ```text
//!   Z[J_s] = L_ss⁻¹ (Y[J_s] − Σ_d L[J_s, J_d] Z[J_d]);
//!   ```
//!
//! * backward, `Lᵀ X = D⁻¹ Z`, parents before children:
//!
//!   ```text
//!   X[J_s] = L_ssᵀ⁻¹ (D_s⁻¹ Z[J_s] − L[P_s, J_s]ᵀ X[P_s]);
//!   ```
//!
//! * `B ← Pᵀ X`.
//!
//! A supernode writes only its own rows `J_s` of the work block and reads
//! rows of finished supernodes, so disjoint subtrees are solved in parallel
//! ([`Tree::visit`]). The arithmetic of each supernode is fixed (descendants
//! in ascending order, one thread per dense kernel): the result does not
//! depend on the number of threads. One pass streams `L` twice, shared by all
//! columns of the block; for a few columns it is bound by memory bandwidth,
//! which two cores share better than one.

use super::{work_matrix, FactorKind, Tree, SOLVE_GRAIN};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
    solve_unit_upper_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Accum, Mat, MatMut, MatRef, Par};
use std::convert::Infallible;

/// The work block `W` (k columns, column stride `ld`), written by disjoint
/// supernodes.
struct Block {
    ptr: *mut f64,
    ld: usize,
    k: usize,
}
// SAFETY: supernode `s` writes only rows `J_s` and reads rows of supernodes
// finished before it (descendants in the forward pass, ancestors in the
// backward pass, ordered by `Tree::visit`).
unsafe impl Sync for Block {}

impl Block {
    /// Rows `rows` of `W`.
    ///
    /// # Safety
    /// No other live view may write these rows.
    #[allow(clippy::mut_from_ref)]
    unsafe fn rows_mut(&self, rows: std::ops::Range<usize>) -> MatMut<'_, f64> {
        MatMut::from_raw_parts_mut(
            self.ptr.add(rows.start),
            rows.len(),
            self.k,
            1,
            self.ld as isize,
        )
    }

    /// Rows `rows` of `W`, read only.
    ///
    /// # Safety
    /// No live view may write these rows.
    unsafe fn rows(&self, rows: std::ops::Range<usize>) -> MatRef<'_, f64> {
        MatRef::from_raw_parts(
            self.ptr.add(rows.start),
            rows.len(),
            self.k,
            1,
            self.ld as isize,
        )
    }

    /// Entry `(i, j)` of `W`.
    ///
    /// # Safety
    /// Row `i` must not be written concurrently.
    unsafe fn get(&self, i: usize, j: usize) -> f64 {
        *self.ptr.add(i + j * self.ld)
    }
}

#[derive(Default)]
struct Scratch {
    tmp: Vec<f64>,
}

impl Tree {
    /// `X ← A⁻¹ X` with the factor `values` of kind `kind` (see
    /// [`Tree::factor`]); subtrees in parallel when `par` has more than one
    /// thread.
    pub(crate) fn solve_in_place(
        &self,
        values: &[f64],
        kind: FactorKind,
        x: MatMut<'_, f64>,
        par: Par,
    ) {
        self.solve_in_tasks(values, kind, x, par, SOLVE_GRAIN);
    }

    /// [`Tree::solve_in_place`] with subtrees of fewer than `grain` stored
    /// entries as one task.
    pub(crate) fn solve_in_tasks(
        &self,
        values: &[f64],
        kind: FactorKind,
        mut x: MatMut<'_, f64>,
        par: Par,
        grain: f64,
    ) {
        let (n, k) = (x.nrows(), x.ncols());
        if k == 0 || n == 0 {
            return;
        }
        let mut w = Mat::from_fn(n, k, |i, j| x[(self.perm[i], j)]);
        let block = Block {
            ptr: w.as_ptr_mut(),
            ld: w.col_stride().unsigned_abs(),
            k,
        };
        let parallel = par.degree() > 1;
        let up = |s: usize, scratch: &mut Scratch| -> Result<(), Infallible> {
            self.forward(s, values, kind, &block, scratch);
            Ok(())
        };
        let Ok(()) = self.visit(&self.subtree_nnz, grain, true, parallel, &up);
        let down = |s: usize, scratch: &mut Scratch| -> Result<(), Infallible> {
            self.backward(s, values, kind, &block, scratch);
            Ok(())
        };
        let Ok(()) = self.visit(&self.subtree_nnz, grain, false, parallel, &down);
        for j in 0..k {
            for i in 0..n {
                x[(self.perm[i], j)] = w[(i, j)];
            }
        }
    }

    /// The value block of supernode `s` (`(ncols + |P_s|) × ncols`).
    fn block<'v>(&self, values: &'v [f64], s: usize) -> MatRef<'v, f64> {
        let c = self.begin[s + 1] - self.begin[s];
        MatRef::from_column_major_slice(
            &values[self.val_ptr[s]..self.val_ptr[s + 1]],
            c + self.pattern(s).len(),
            c,
        )
    }

    fn forward(
        &self,
        s: usize,
        values: &[f64],
        kind: FactorKind,
        w: &Block,
        scratch: &mut Scratch,
    ) {
        let (b, e) = (self.begin[s], self.begin[s + 1]);
        // SAFETY: rows J_s belong to s.
        let mut ws = unsafe { w.rows_mut(b..e) };
        for &d in &self.updates[self.upd_ptr[s]..self.upd_ptr[s + 1]] {
            let (db, de) = (self.begin[d], self.begin[d + 1]);
            let d_pattern = self.pattern(d);
            let start = d_pattern.partition_point(|&r| r < b);
            let mid = d_pattern[start..].partition_point(|&r| r < e);
            let across = self.block(values, d).subrows(de - db + start, mid);
            // SAFETY: d is a finished descendant of s.
            let wd = unsafe { w.rows(db..de) };
            let mut tmp = work_matrix(&mut scratch.tmp, mid, w.k);
            matmul(tmp.as_mut(), Accum::Replace, across, wd, 1.0, Par::Seq);
            let rows = &d_pattern[start..start + mid];
            for j in 0..w.k {
                for (i, &r) in rows.iter().enumerate() {
                    ws[(r - b, j)] -= tmp[(i, j)];
                }
            }
        }
        let top = self.block(values, s).subrows(0, e - b);
        match kind {
            FactorKind::Llt => solve_lower_triangular_in_place(top, ws, Par::Seq),
            FactorKind::Ldlt => solve_unit_lower_triangular_in_place(top, ws, Par::Seq),
        }
    }

    fn backward(
        &self,
        s: usize,
        values: &[f64],
        kind: FactorKind,
        w: &Block,
        scratch: &mut Scratch,
    ) {
        let (b, e) = (self.begin[s], self.begin[s + 1]);
        let c = e - b;
        let pattern = self.pattern(s);
        let ls = self.block(values, s);
        // SAFETY: rows J_s belong to s.
        let mut xs = unsafe { w.rows_mut(b..e) };
        if kind == FactorKind::Ldlt {
            for i in 0..c {
                let inv = ls[(i, i)].recip();
                for j in 0..w.k {
                    xs[(i, j)] *= inv;
                }
            }
        }
        if !pattern.is_empty() {
            let np = pattern.len();
            let mut tmp = work_matrix(&mut scratch.tmp, np, w.k);
            for j in 0..w.k {
                for (i, &r) in pattern.iter().enumerate() {
                    // SAFETY: the rows P_s belong to ancestors of s, finished.
                    tmp[(i, j)] = unsafe { w.get(r, j) };
                }
            }
            matmul(
                xs.as_mut(),
                Accum::Add,
                ls.subrows(c, np).transpose(),
                tmp.as_ref(),
                -1.0,
                Par::Seq,
            );
        }
        let top = ls.subrows(0, c);
        match kind {
            FactorKind::Llt => solve_upper_triangular_in_place(top.transpose(), xs, Par::Seq),
            FactorKind::Ldlt => solve_unit_upper_triangular_in_place(top.transpose(), xs, Par::Seq),
        }
    }
}
