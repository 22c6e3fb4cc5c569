//! The inertia of `A = K − σM` without keeping its factor: a multifrontal
//! `LDLᵀ` that only counts the negative pivots (the inertia count of
//! [`crate::sparse::Pencil::negative_pivots`], e.g. a Sturm check).
//!
//! Supernode `s` (columns `J_s`, rows `J_s ∪ P_s`) assembles its front from
//! the entries of `A` and the update matrices `U_c` of its children
//! (extend-add through the relative rows `rel` of [`Tree::new`]), factors
//! the diagonal block, and passes on the Schur complement of its rows `P_s`:
//!
//! ```text
//! F = [F₁₁ ·; F₂₁ F₂₂] = A[J_s ∪ P_s, J_s ∪ P_s] (only the J_s columns of A)
//!                        + Σ_c extend(U_c),
//! F₁₁ = L₁₁ D₁ L₁₁ᵀ,  W = F₂₁ L₁₁⁻ᵀ,  U_s = F₂₂ − W D₁⁻¹ Wᵀ.
//! ```
//!
//! `F₂₂` is the sum of the children's rows in `P_s` alone (`A` enters
//! through the `J_s` columns), so `U_s = −W D₁⁻¹ Wᵀ` is computed first,
//! straight into its storage, and the children are added to it after. Only
//! its lower triangle is kept, in panels of [`PANEL`] columns ([`Panels`]:
//! `≈ p²/2` entries instead of `p²`, so half the memory to allocate, zero
//! and write).
//!
//! These are the pivots of the left-looking factorisation (`numeric.rs`) in
//! exact arithmetic, so by Sylvester's law `#{D_ii < 0}` is the number of
//! eigenvalues below σ. The columns of `L` are dropped as soon as they are
//! made: the memory is that of the fronts in progress and the update
//! matrices not yet added (on the 122k-DOF benchmark beam a peak of 84 MB
//! on two threads, against 550 MB for the factor; on the 829k-DOF beam
//! 1.30 GB against 8.7 GB; with square update matrices it was 117 MB and
//! 1.5 GB), which lets the count run beside a computation that holds a
//! first factor (the eigen solver's iteration). It is also no slower than
//! the left-looking `LDLᵀ` (1.6–1.7 s against 1.7–1.8 s on the benchmark
//! beam, two threads). Subtrees run in parallel ([`Tree::visit`]); as in
//! `numeric.rs`, the children of a supernode are added in ascending order
//! and only the largest supernodes use threaded dense kernels, so the
//! arithmetic of a supernode does not depend on the schedule.

use super::numeric::factor_diagonal_block;
use super::{work_matrix, FactorFailure, FactorKind, Tree, PAR_FLOPS, TASK_FLOPS};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, MatMut, MatRef, Par};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

#[derive(Default)]
struct Scratch {
    front: Vec<f64>,
    scaled: Vec<f64>,
}

impl Tree {
    /// Number of negative pivots of the `LDLᵀ` factorisation of `A = K −
    /// σM` (`k`, `m` in tree order as for [`Tree::factor`]), computed
    /// multifrontally without storing the factor. Fails on an exactly zero
    /// pivot.
    pub(crate) fn negatives(
        &self,
        k: &[f64],
        m: &[f64],
        sigma: f64,
        par: Par,
    ) -> Result<usize, FactorFailure> {
        self.negatives_in_tasks(k, m, sigma, par, TASK_FLOPS)
            .map(|(count, _)| count)
    }

    /// [`Tree::negatives`] with subtrees below `task_flops` as one task, and
    /// the peak of the memory it held (bytes: fronts, their scratch, update
    /// matrices).
    pub(crate) fn negatives_in_tasks(
        &self,
        k: &[f64],
        m: &[f64],
        sigma: f64,
        par: Par,
        task_flops: f64,
    ) -> Result<(usize, usize), FactorFailure> {
        let job = Job {
            tree: self,
            k,
            m,
            sigma,
            par,
            updates: (0..self.n_supernodes())
                .map(|_| Mutex::new(Vec::new()))
                .collect(),
            negatives: AtomicUsize::new(0),
            live: AtomicUsize::new(0),
            peak: AtomicUsize::new(0),
        };
        self.factor_visit(task_flops, par, &|s, scratch: &mut Scratch| {
            job.supernode(s, scratch)
        })?;
        Ok((job.negatives.into_inner(), job.peak.into_inner()))
    }

    /// The memory (bytes) that [`Tree::negatives`] holds at once, estimated
    /// for `threads` threads. A supernode in progress holds its front (with
    /// its scratch) and `U_s`; a finished one holds `U_s` until its parent
    /// has added it. On one thread (postorder) these form a stack, and its
    /// peak is exact; on `t` threads the estimate is `t` times that peak
    /// (each thread works on one path of the tree; the peak is usually
    /// the front of a top separator).
    pub(crate) fn negatives_memory(&self, threads: usize) -> f64 {
        let update = |s: usize| Panels::new(self.pattern(s).len()).len() as f64;
        let (mut live, mut peak) = (0.0f64, 0.0f64);
        // The sequential visit: index order (children before parents).
        for s in 0..self.n_supernodes() {
            let ncols = (self.begin[s + 1] - self.begin[s]) as f64;
            let p = self.pattern(s).len() as f64;
            peak = peak.max(live + (ncols + 2.0 * p) * ncols + update(s));
            live += update(s) - self.children(s).iter().map(|&c| update(c)).sum::<f64>();
        }
        8.0 * peak * threads.max(1) as f64
    }
}

struct Job<'a> {
    tree: &'a Tree,
    k: &'a [f64],
    m: &'a [f64],
    sigma: f64,
    par: Par,
    /// `U_s` (the lower triangle of `|P_s| × |P_s|`, [`Panels`]), from the
    /// end of `s` until its parent has added it.
    updates: Vec<Mutex<Vec<f64>>>,
    negatives: AtomicUsize,
    /// Bytes held (fronts in progress with their scratch, update matrices
    /// not yet added), and their peak.
    live: AtomicUsize,
    peak: AtomicUsize,
}

impl Job<'_> {
    fn supernode(&self, s: usize, scratch: &mut Scratch) -> Result<(), FactorFailure> {
        let t = self.tree;
        let ncols = t.begin[s + 1] - t.begin[s];
        let p = t.pattern(s).len();
        let nrows = ncols + p;
        let par = if t.own_flops[s] > PAR_FLOPS {
            self.par
        } else {
            Par::Seq
        };
        // The J_s columns of the front (the factor's block layout), and U_s.
        if scratch.front.len() < nrows * ncols {
            scratch.front.resize(nrows * ncols, 0.0);
        }
        let f = &mut scratch.front[..nrows * ncols];
        f.fill(0.0);
        let working = 8 * (nrows * ncols + p * ncols);
        let panels = Panels::new(p);
        self.hold(working + 8 * panels.len());
        t.add_entries(s, self.k, self.m, self.sigma, f);
        // The children's update matrices: their columns in J_s (a prefix,
        // `rel` is ascending) now, the rest once U_s has been computed.
        let children: Vec<Vec<f64>> = t
            .children(s)
            .iter()
            .map(|&c| std::mem::take(&mut *lock(&self.updates[c])))
            .collect();
        let rel_of = |c: usize| &t.rel[t.row_ptr[c]..t.row_ptr[c + 1]];
        let inside = |rel: &[u32]| rel.partition_point(|&r| (r as usize) < ncols);
        for (&c, child) in t.children(s).iter().zip(&children) {
            let rel = rel_of(c);
            let of_child = Panels::new(rel.len());
            for (jj, &cj) in rel[..inside(rel)].iter().enumerate() {
                let dst = &mut f[cj as usize * nrows..(cj as usize + 1) * nrows];
                for (&ci, &v) in rel[jj..].iter().zip(of_child.column(child, jj)) {
                    dst[ci as usize] += v;
                }
            }
        }
        let front = MatMut::from_column_major_slice_mut(f, nrows, ncols);
        let (top, mut bot) = front.split_at_row_mut(ncols);
        // L₁₁ D₁ L₁₁ᵀ and W = F₂₁ L₁₁⁻ᵀ in place, then U_s = −(W D⁻¹) Wᵀ
        // (lower triangle) plus the children's rows in P_s.
        let top = factor_diagonal_block(top, bot.as_mut(), FactorKind::Ldlt, par)?;
        let negatives = (0..ncols).filter(|&j| top[(j, j)] < 0.0).count();
        self.negatives.fetch_add(negatives, Ordering::Relaxed);
        let mut update = Vec::new();
        if p > 0 {
            let mut scaled = work_matrix(&mut scratch.scaled, p, ncols);
            for j in 0..ncols {
                let inv = top[(j, j)].recip();
                for i in 0..p {
                    scaled[(i, j)] = bot[(i, j)] * inv;
                }
            }
            update = panels.lower_product(scaled.as_ref(), bot.as_ref(), par);
            for (&c, child) in t.children(s).iter().zip(&children) {
                let rel = rel_of(c);
                let of_child = Panels::new(rel.len());
                for (jj, &cj) in rel.iter().enumerate().skip(inside(rel)) {
                    let dst = panels.column_mut(&mut update, cj as usize - ncols);
                    for (&ci, &v) in rel[jj..].iter().zip(of_child.column(child, jj)) {
                        dst[(ci - cj) as usize] += v;
                    }
                }
            }
        }
        drop(children);
        for &c in t.children(s) {
            self.release(8 * Panels::new(rel_of(c).len()).len());
        }
        *lock(&self.updates[s]) = update;
        self.release(working);
        Ok(())
    }

    fn hold(&self, bytes: usize) {
        let now = self.live.fetch_add(bytes, Ordering::Relaxed) + bytes;
        self.peak.fetch_max(now, Ordering::Relaxed);
    }

    fn release(&self, bytes: usize) {
        self.live.fetch_sub(bytes, Ordering::Relaxed);
    }
}

/// The lock of an update slot (a panic elsewhere cannot leave one of them
/// half-written: each is replaced whole).
fn lock<T>(slot: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    slot.lock().unwrap_or_else(|e| e.into_inner())
}

/// Columns per panel of an update matrix.
const PANEL: usize = 64;

/// The lower triangle of a `p × p` update matrix, stored as panels of
/// [`PANEL`] columns: panel `b` holds rows `bP..p` of its columns,
/// column-major: about `p²/2 + 32p` entries instead of `p²`. Only the upper
/// triangles of the panels' diagonal blocks are not part of the triangle
/// (they stay zero).
#[derive(Copy, Clone)]
struct Panels {
    p: usize,
}

impl Panels {
    fn new(p: usize) -> Self {
        Self { p }
    }

    /// Offset of panel `b` (all panels before it are full).
    fn start(&self, b: usize) -> usize {
        PANEL * (b * self.p - PANEL * b * b.saturating_sub(1) / 2)
    }

    /// Stored entries.
    fn len(&self) -> usize {
        let b = self.p.div_ceil(PANEL);
        if b == 0 {
            0
        } else {
            let last = self.p - (b - 1) * PANEL;
            self.start(b - 1) + last * last
        }
    }

    /// Offset of entry `(j, j)`; entries `(i ≥ j, j)` follow it.
    fn diagonal(&self, j: usize) -> usize {
        let (b, r) = (j / PANEL, j % PANEL);
        self.start(b) + r * (self.p - b * PANEL) + r
    }

    /// Column `j` from its diagonal entry down.
    fn column<'a>(&self, u: &'a [f64], j: usize) -> &'a [f64] {
        let at = self.diagonal(j);
        &u[at..at + self.p - j]
    }

    fn column_mut<'a>(&self, u: &'a mut [f64], j: usize) -> &'a mut [f64] {
        let at = self.diagonal(j);
        &mut u[at..at + self.p - j]
    }

    /// `−A Bᵀ` (lower triangle) for `A`, `B` of `p` rows, panel by panel.
    fn lower_product(&self, a: MatRef<'_, f64>, b: MatRef<'_, f64>, par: Par) -> Vec<f64> {
        let p = self.p;
        let mut u = Vec::with_capacity(self.len());
        for c0 in (0..p).step_by(PANEL) {
            let w = PANEL.min(p - c0);
            let rows = p - c0;
            // Zeroed (its diagonal block's upper triangle stays so), then
            // replaced by the product.
            let at = u.len();
            u.resize(at + rows * w, 0.0);
            let panel = MatMut::from_column_major_slice_mut(&mut u[at..], rows, w);
            let (diag, below) = panel.split_at_row_mut(w);
            triangular::matmul(
                diag,
                BlockStructure::TriangularLower,
                Accum::Replace,
                a.subrows(c0, w),
                BlockStructure::Rectangular,
                b.subrows(c0, w).transpose(),
                BlockStructure::Rectangular,
                -1.0,
                par,
            );
            matmul(
                below,
                Accum::Replace,
                a.subrows(c0 + w, rows - w),
                b.subrows(c0, w).transpose(),
                -1.0,
                par,
            );
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// The panels tile the lower triangle (every entry `(i ≥ j, j)` has one
    /// place, no two share one, all lie inside `len`), and the panel product
    /// equals `−A Bᵀ` there.
    #[test]
    fn panels_hold_the_lower_triangle_of_the_product() {
        for p in [0, 1, 5, PANEL - 1, PANEL, PANEL + 1, 2 * PANEL + 7, 200] {
            let panels = Panels::new(p);
            let mut owner = vec![None; panels.len()];
            for j in 0..p {
                let at = panels.diagonal(j);
                for i in j..p {
                    assert!(at + i - j < panels.len(), "p {p}: ({i}, {j})");
                    assert_eq!(owner[at + i - j], None, "p {p}: ({i}, {j})");
                    owner[at + i - j] = Some((i, j));
                }
            }
            // Only the upper triangles of the panels' diagonal blocks are
            // left over.
            let spare = owner.iter().filter(|o| o.is_none()).count();
            let blocks: usize = (0..p)
                .step_by(PANEL)
                .map(|c| PANEL.min(p - c))
                .map(|w| w * (w - 1) / 2)
                .sum();
            assert_eq!(spare, blocks, "p {p}");

            let k = 7;
            let a = Mat::from_fn(p, k, |i, j| ((3 * i + 5 * j) % 11) as f64 - 5.0);
            let b = Mat::from_fn(p, k, |i, j| ((7 * i + 2 * j) % 13) as f64 * 0.25);
            for par in [Par::Seq, Par::rayon(2)] {
                let u = panels.lower_product(a.as_ref(), b.as_ref(), par);
                assert_eq!(u.len(), panels.len());
                for j in 0..p {
                    let col = panels.column(&u, j);
                    for i in j..p {
                        let want: f64 = -(0..k).map(|l| a[(i, l)] * b[(j, l)]).sum::<f64>();
                        assert_eq!(col[i - j], want, "p {p}: ({i}, {j})");
                    }
                }
            }
        }
    }
}
