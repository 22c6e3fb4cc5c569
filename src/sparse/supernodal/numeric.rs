//! The numeric factorisation: supernodes computed left-looking, subtrees in
//! parallel (see the module documentation of `supernodal`).

use super::{
    work_matrix, FactorFailure, FactorKind, Tree, PAR_FLOPS, PAR_UPDATE_FLOPS, TASK_FLOPS,
};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::{ldlt, llt};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
};
use faer::reborrow::IntoConst;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

impl Tree {
    /// The factor of `A = K − σM`, whose lower-pattern values in tree order
    /// ([`super::Entries::gather`]) are `k` and `m`, in faer's supernodal layout
    /// (`LDLᵀ`: `D` on the diagonal, unit `L` below).
    pub(crate) fn factor(
        &self,
        k: &[f64],
        m: &[f64],
        sigma: f64,
        kind: FactorKind,
        par: Par,
    ) -> Result<Vec<f64>, FactorFailure> {
        self.factor_in_tasks(k, m, sigma, kind, par, TASK_FLOPS)
    }

    /// [`Tree::factor`] with subtrees below `task_flops` as one task.
    pub(crate) fn factor_in_tasks(
        &self,
        k: &[f64],
        m: &[f64],
        sigma: f64,
        kind: FactorKind,
        par: Par,
        task_flops: f64,
    ) -> Result<Vec<f64>, FactorFailure> {
        let mut values = if par.degree() > 1 {
            // Zeroed (and the fresh pages touched) in parallel, apart from
            // the factorisation: page faults taken inside the supernode
            // tasks cost more than twice as much (benchmark beam: 0.2 s
            // here, ≈ 0.55 s in the tasks). Written straight into the new
            // allocation: `vec![0.0; n]` would clear reused memory once
            // more on one thread.
            let mut v = Vec::with_capacity(self.len_val);
            v.par_extend(rayon::iter::repeat_n(0.0f64, self.len_val));
            v
        } else {
            vec![0.0f64; self.len_val]
        };
        let shared = Shared(values.as_mut_ptr());
        let job = Job {
            tree: self,
            values: &shared,
            k,
            m,
            sigma,
            kind,
            par,
        };
        self.factor_visit(task_flops, par, &|s, scratch: &mut Scratch| {
            job.supernode(s, scratch)
        })?;
        Ok(values)
    }
}

/// The factor's storage, written by disjoint supernodes from several threads.
struct Shared(*mut f64);
// SAFETY: every supernode writes only its own value range and reads only the
// ranges of its descendants, which are finished before it starts (an upward
// `Tree::visit`).
unsafe impl Sync for Shared {}

#[derive(Default)]
struct Scratch {
    product: Vec<f64>,
    scaled: Vec<f64>,
    local: Vec<usize>,
    /// `(first index into local, length)` of runs of consecutive rows.
    runs: Vec<(usize, usize)>,
}

struct Job<'a> {
    tree: &'a Tree,
    /// `A = K − σM` in tree order.
    k: &'a [f64],
    m: &'a [f64],
    sigma: f64,
    values: &'a Shared,
    kind: FactorKind,
    par: Par,
}

impl Job<'_> {
    /// Computes supernode `s` from its finished descendants.
    fn supernode(&self, s: usize, scratch: &mut Scratch) -> Result<(), FactorFailure> {
        let t = self.tree;
        let (s_begin, s_end) = (t.begin[s], t.begin[s + 1]);
        let ncols = s_end - s_begin;
        let s_pattern = t.pattern(s);
        let nrows = ncols + s_pattern.len();
        let big = t.own_flops[s] > PAR_FLOPS;
        let par = if big { self.par } else { Par::Seq };
        // SAFETY: see `Shared`; this range belongs to `s` alone.
        let own = unsafe {
            std::slice::from_raw_parts_mut(
                self.values.0.add(t.val_ptr[s]),
                t.val_ptr[s + 1] - t.val_ptr[s],
            )
        };
        t.add_entries(s, self.k, self.m, self.sigma, own);
        let mut ls = MatMut::from_column_major_slice_mut(own, nrows, ncols);
        for &d in &t.updates[t.upd_ptr[s]..t.upd_ptr[s + 1]] {
            let d_cols = t.begin[d + 1] - t.begin[d];
            let d_pattern = t.pattern(d);
            // SAFETY: `d` is a finished descendant of `s`.
            let ld = unsafe {
                let range = t.val_ptr[d]..t.val_ptr[d + 1];
                std::slice::from_raw_parts(self.values.0.add(range.start), range.len())
            };
            let ld = MatRef::from_column_major_slice(ld, d_cols + d_pattern.len(), d_cols);
            let start = d_pattern.partition_point(|&r| r < s_begin);
            let mid = d_pattern[start..].partition_point(|&r| r < s_end);
            let q = d_pattern.len() - start;
            let below = ld.subrows(d_cols + start, q);
            let across = below.subrows(0, mid);
            // Local rows in `s` of d's rows from `start` on (a merge walk:
            // d's rows below J_s are a subset of P_s).
            scratch.local.clear();
            let mut k = 0;
            for &r in &d_pattern[start..] {
                if r < s_end {
                    scratch.local.push(r - s_begin);
                } else {
                    while s_pattern[k] < r {
                        k += 1;
                    }
                    scratch.local.push(ncols + k);
                }
            }
            let flops = 2.0 * (q * mid * d_cols) as f64;
            // Into the largest supernodes (no tree parallelism left near the
            // root) every update but the smallest uses the pool.
            let upd_par = if flops > PAR_FLOPS || (big && flops > PAR_UPDATE_FLOPS) {
                self.par
            } else {
                Par::Seq
            };
            // Runs of consecutive target rows (d's rows are often a
            // contiguous stretch of s's): each column subtracts run by run.
            scratch.runs.clear();
            for (i, &r) in scratch.local.iter().enumerate() {
                match scratch.runs.last_mut() {
                    Some((start, len)) if scratch.local[*start] + *len == r => *len += 1,
                    _ => scratch.runs.push((i, 1)),
                }
            }
            let across = match self.kind {
                FactorKind::Llt => across,
                FactorKind::Ldlt => {
                    let mut scaled = work_matrix(&mut scratch.scaled, mid, d_cols);
                    for j in 0..d_cols {
                        let dj = ld[(j, j)];
                        for i in 0..mid {
                            scaled[(i, j)] = across[(i, j)] * dj;
                        }
                    }
                    scaled.into_const()
                }
            };
            if let [(_, len)] = scratch.runs[..] {
                // One run: d's rows are the contiguous rows `r0..r0 + q` of
                // s, its first `mid` of them the columns `r0..r0 + mid`, so
                // the product is subtracted in place, without the scratch
                // product and the scatter. On the benchmark beam 40 % of the
                // update flops go this way, and the factorisation took 2–3 %
                // less time (48 alternating rounds in one process, two
                // threads: median 2.05 against 2.12 s on a busy host).
                debug_assert_eq!(len, q);
                let r0 = scratch.local[0];
                let dst = ls.as_mut().submatrix_mut(r0, r0, q, mid);
                lower_product(dst, below, across, Accum::Add, -1.0, upd_par);
                continue;
            }
            let mut product = work_matrix(&mut scratch.product, q, mid);
            lower_product(
                product.as_mut(),
                below,
                across,
                Accum::Replace,
                1.0,
                upd_par,
            );
            for j in 0..mid {
                let col = scratch.local[j];
                let dst = ls.as_mut().col_mut(col).try_as_col_major_mut().unwrap();
                let dst = dst.as_slice_mut();
                let src = product.as_ref().col(j).try_as_col_major().unwrap();
                let src = src.as_slice();
                for &(start, len) in &scratch.runs {
                    let (from, to) = (start.max(j), start + len);
                    if from >= to {
                        continue;
                    }
                    let at = scratch.local[from];
                    for (x, &y) in dst[at..at + (to - from)].iter_mut().zip(&src[from..to]) {
                        *x -= y;
                    }
                }
            }
        }
        let (top, mut bot) = ls.split_at_row_mut(ncols);
        let top = factor_diagonal_block(top, bot.as_mut(), self.kind, par)?;
        if self.kind == FactorKind::Ldlt {
            for j in 0..ncols {
                let inv = top[(j, j)].recip();
                for i in 0..bot.nrows() {
                    bot[(i, j)] *= inv;
                }
            }
        }
        Ok(())
    }
}

/// Factors the dense diagonal block `top` of a supernode in place (`L Lᵀ`,
/// or `L D Lᵀ` with `D` on the diagonal and `L` unit lower), zeroes its
/// upper triangle, and replaces the rows below by `bot L⁻ᵀ` (for `LDLᵀ`
/// still to be scaled by `D⁻¹`). Returns the factored block.
pub(super) fn factor_diagonal_block<'a>(
    mut top: MatMut<'a, f64>,
    bot: MatMut<'_, f64>,
    kind: FactorKind,
    par: Par,
) -> Result<MatMut<'a, f64>, FactorFailure> {
    let n = top.nrows();
    let mut mem = MemBuffer::new(match kind {
        FactorKind::Llt => {
            llt::factor::cholesky_in_place_scratch::<f64>(n, par, Default::default())
        }
        FactorKind::Ldlt => {
            ldlt::factor::cholesky_in_place_scratch::<f64>(n, par, Default::default())
        }
    });
    let stack = MemStack::new(&mut mem);
    match kind {
        FactorKind::Llt => llt::factor::cholesky_in_place(
            top.as_mut(),
            Default::default(),
            par,
            stack,
            Default::default(),
        )
        .map(drop)
        .map_err(|_| FactorFailure::NotPositiveDefinite)?,
        FactorKind::Ldlt => ldlt::factor::cholesky_in_place(
            top.as_mut(),
            Default::default(),
            par,
            stack,
            Default::default(),
        )
        .map(drop)
        .map_err(|_| FactorFailure::ZeroPivot)?,
    }
    zero_upper(top.as_mut());
    match kind {
        FactorKind::Llt => solve_lower_triangular_in_place(top.as_ref(), bot.transpose_mut(), par),
        FactorKind::Ldlt => {
            solve_unit_lower_triangular_in_place(top.as_ref(), bot.transpose_mut(), par)
        }
    }
    Ok(top)
}

/// `P = α A Bᵀ` (`Accum::Replace`) or `P ← P + α A Bᵀ` (`Accum::Add`) for
/// `A` (q × k) whose first `m` rows are the rows of `B`'s pattern (m × k):
/// only the lower triangle of the leading m × m block is computed (the rest
/// of that block lies above the diagonal of the target).
fn lower_product(
    mut p: MatMut<'_, f64>,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    accum: Accum,
    alpha: f64,
    par: Par,
) {
    let m = b.nrows();
    let (top, bottom) = p.as_mut().split_at_row_mut(m);
    triangular::matmul(
        top,
        BlockStructure::TriangularLower,
        accum,
        a.subrows(0, m),
        BlockStructure::Rectangular,
        b.transpose(),
        BlockStructure::Rectangular,
        alpha,
        par,
    );
    matmul(
        bottom,
        accum,
        a.subrows(m, a.nrows() - m),
        b.transpose(),
        alpha,
        par,
    );
}

fn zero_upper(mut a: MatMut<'_, f64>) {
    for j in 1..a.ncols() {
        for i in 0..j {
            a[(i, j)] = 0.0;
        }
    }
}
