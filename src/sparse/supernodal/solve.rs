//! Supernodal triangular solves with the factor, subtrees in parallel.
//!
//! With `P A Pᵀ = L D Lᵀ` (`D = I` for `LLᵀ`) and `Y = P B`:
//!
//! * forward, `L Z = Y`, children before parents, multifrontal: supernode
//!   `s` receives the contribution blocks `U_c` (rows `P_c`) of its
//!   children, solves its diagonal block and passes on its own block
//!   (extend-add of the children's rows in `P_s`):
//!
//!   ```text
//!   Z[J_s] = L_ss⁻¹ (Y[J_s] − Σ_c U_c[J_s]),
//!   U_s    = L[P_s, J_s] Z[J_s] + Σ_c U_c[P_s];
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
//! Each pass reads every entry of `L` once, in one dense product per
//! supernode (a left-looking forward pass needs one product per pair of
//! updating descendant and ancestor: twice as slow on the benchmark beam).
//! A supernode writes only its own rows `J_s` of the work block and its own
//! contribution block, and reads rows and blocks of finished supernodes, so
//! disjoint subtrees are solved in parallel ([`Tree::visit`]). The
//! arithmetic of each supernode is fixed (children in ascending order, one
//! thread per dense kernel): the result does not depend on the number of
//! threads. For a few columns a pass is bound by memory bandwidth, which two
//! cores share better than one.

use super::{work_matrix, FactorKind, Tree, SOLVE_GRAIN};
use crate::sparse::kernels::{self, sub_mul_tn, ROW};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
    solve_unit_upper_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef, Par};
use rayon::prelude::*;
use std::convert::Infallible;

/// Columns per pass of a solve. Beyond this the dense products are bound by
/// arithmetic, not by reading `L`, so more passes cost little, while the
/// contribution blocks (`k` times the row pattern of `L`) keep growing.
const SOLVE_COLUMNS: usize = 32;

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

    /// Entry `(i, j)` of `W`.
    ///
    /// # Safety
    /// Row `i` must not be written concurrently.
    unsafe fn get(&self, i: usize, j: usize) -> f64 {
        *self.ptr.add(i + j * self.ld)
    }
}

/// The contribution blocks `U_s` of the forward pass: `|P_s| × k`,
/// column-major, at `k · row_ptr[s]` of one buffer.
struct Contributions {
    ptr: *mut f64,
    k: usize,
}
// SAFETY: supernode `s` writes only its own block and reads the blocks of
// its children, finished before it (`Tree::visit`, upward).
unsafe impl Sync for Contributions {}

impl Contributions {
    /// The block of supernode `s`.
    ///
    /// # Safety
    /// No other live view may write this block.
    #[allow(clippy::mut_from_ref)]
    unsafe fn block_mut(&self, tree: &Tree, s: usize) -> MatMut<'_, f64> {
        let np = tree.row_ptr[s + 1] - tree.row_ptr[s];
        MatMut::from_raw_parts_mut(
            self.ptr.add(self.k * tree.row_ptr[s]),
            np,
            self.k,
            1,
            np as isize,
        )
    }

    /// The block of supernode `s`, read only.
    ///
    /// # Safety
    /// No live view may write this block.
    unsafe fn block(&self, tree: &Tree, s: usize) -> MatRef<'_, f64> {
        // A view over raw pointers (no `&mut` is formed), made read-only.
        faer::reborrow::IntoConst::into_const(self.block_mut(tree, s))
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
    /// entries as one task, at most [`SOLVE_COLUMNS`] columns per pass (the
    /// contribution blocks take `k` times the row pattern).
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
        if k > SOLVE_COLUMNS {
            for c0 in (0..k).step_by(SOLVE_COLUMNS) {
                let w = SOLVE_COLUMNS.min(k - c0);
                self.solve_in_tasks(values, kind, x.as_mut().subcols_mut(c0, w), par, grain);
            }
            return;
        }
        let parallel = par.degree() > 1;
        let mut w = Mat::zeros(n, k);
        permute_columns(w.as_mut(), x.rb(), |i| (self.perm[i], i), parallel);
        let block = Block {
            ptr: w.as_ptr_mut(),
            ld: w.col_stride().unsigned_abs(),
            k,
        };
        // The buffer of the contribution blocks is kept between solves (its
        // pages are faulted in once); every block is written before it is
        // read.
        let mut buffer = std::mem::take(
            &mut *self
                .contributions
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner()),
        );
        buffer.resize(buffer.len().max(k * self.rows.len()), 0.0);
        let contributions = Contributions {
            ptr: buffer.as_mut_ptr(),
            k,
        };
        let up = |s: usize, _: &mut ()| -> Result<(), Infallible> {
            self.forward(s, values, kind, &block, &contributions);
            Ok(())
        };
        let Ok(()) = self.visit(&self.subtree_nnz, grain, true, parallel, &up);
        *self
            .contributions
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner()) = buffer;
        let down = |s: usize, scratch: &mut Scratch| -> Result<(), Infallible> {
            self.backward(s, values, kind, &block, scratch);
            Ok(())
        };
        let Ok(()) = self.visit(&self.subtree_nnz, grain, false, parallel, &down);
        permute_columns(x, w.as_ref(), |i| (i, self.perm[i]), parallel);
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

    fn forward(&self, s: usize, values: &[f64], kind: FactorKind, w: &Block, u: &Contributions) {
        let (b, e) = (self.begin[s], self.begin[s + 1]);
        let c = e - b;
        let k = w.k;
        // SAFETY: rows J_s belong to s.
        let mut ws = unsafe { w.rows_mut(b..e) };
        // A child's block, the positions of its rows in J_s ∪ P_s and how
        // many of them lie in J_s (a prefix: the pattern is ascending).
        let child = |ch: usize| {
            let rel = &self.rel[self.row_ptr[ch]..self.row_ptr[ch + 1]];
            let inside = rel.partition_point(|&r| (r as usize) < c);
            // SAFETY: the child is finished.
            (unsafe { u.block(self, ch) }, rel, inside)
        };
        // The children's rows in J_s.
        for &ch in self.children(s) {
            let (uc, rel, inside) = child(ch);
            for j in 0..k {
                for (i, &r) in rel[..inside].iter().enumerate() {
                    ws[(r as usize, j)] -= uc[(i, j)];
                }
            }
        }
        let ls = self.block(values, s);
        let top = ls.subrows(0, c);
        match kind {
            FactorKind::Llt => solve_lower_triangular_in_place(top, ws.as_mut(), Par::Seq),
            FactorKind::Ldlt => solve_unit_lower_triangular_in_place(top, ws.as_mut(), Par::Seq),
        }
        let np = self.pattern(s).len();
        if np == 0 {
            return;
        }
        // SAFETY: the block of s is written by s only.
        let mut us = unsafe { u.block_mut(self, s) };
        kernels::mul_nn(us.as_mut(), ls.subrows(c, np), ws.as_ref());
        // The children's rows in P_s.
        for &ch in self.children(s) {
            let (uc, rel, inside) = child(ch);
            for j in 0..k {
                for (i, &r) in rel.iter().enumerate().skip(inside) {
                    us[(r as usize - c, j)] += uc[(i, j)];
                }
            }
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
            let lp = ls.subrows(c, np);
            if w.k <= ROW {
                // X[P_s] gathered by rows, one cache line each.
                scratch.tmp.clear();
                scratch.tmp.resize(np * ROW, 0.0);
                for (i, &r) in pattern.iter().enumerate() {
                    for j in 0..w.k {
                        // SAFETY: the rows P_s belong to ancestors of s, finished.
                        scratch.tmp[i * ROW + j] = unsafe { w.get(r, j) };
                    }
                }
                sub_mul_tn(xs.as_mut(), lp, &scratch.tmp);
            } else {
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
                    lp.transpose(),
                    tmp.as_ref(),
                    -1.0,
                    Par::Seq,
                );
            }
        }
        let top = ls.subrows(0, c);
        match kind {
            FactorKind::Llt => solve_upper_triangular_in_place(top.transpose(), xs, Par::Seq),
            FactorKind::Ldlt => solve_unit_upper_triangular_in_place(top.transpose(), xs, Par::Seq),
        }
    }
}

/// `dst[to, j] = src[from, j]` for the pairs `(from, to) = pair(i)`,
/// `i < n` (a permutation of the rows, gathered or scattered), column by
/// column and in parallel over the columns: the random accesses of one
/// column stay within it (the rows of the solves' `P X` and `Pᵀ W`, which
/// took 10 ms a solve on one thread with indexed access on the benchmark
/// beam). Pure copies: the same bits on any number of threads.
fn permute_columns(
    dst: MatMut<'_, f64>,
    src: MatRef<'_, f64>,
    pair: impl Fn(usize) -> (usize, usize) + Sync,
    parallel: bool,
) {
    let n = dst.nrows();
    let column = |j: usize, mut d: faer::ColMut<'_, f64>| {
        let s = src.col(j);
        match (s.try_as_col_major(), d.rb_mut().try_as_col_major_mut()) {
            (Some(s), Some(d)) => {
                let (s, d) = (s.as_slice(), d.as_slice_mut());
                for i in 0..n {
                    let (from, to) = pair(i);
                    d[to] = s[from];
                }
            }
            _ => {
                for i in 0..n {
                    let (from, to) = pair(i);
                    d[to] = s[from];
                }
            }
        }
    };
    if parallel {
        dst.par_col_iter_mut()
            .enumerate()
            .for_each(|(j, d)| column(j, d));
    } else {
        for (j, d) in dst.col_iter_mut().enumerate() {
            column(j, d);
        }
    }
}
