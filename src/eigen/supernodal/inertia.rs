//! The inertia of `A = K − σM` without keeping its factor: a multifrontal
//! `LDLᵀ` that only counts the negative pivots (the Sturm check).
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
//! These are the pivots of the left-looking factorisation (`numeric.rs`) in
//! exact arithmetic, so by Sylvester's law `#{D_ii < 0}` is the number of
//! eigenvalues below σ. The columns of `L` are dropped as soon as they are
//! made: the memory is that of the fronts in progress and the update
//! matrices not yet added (on the 122k-DOF benchmark beam a peak of 117 MB
//! on two threads, against 550 MB for the factor; on the 829k-DOF beam
//! 1.5 GB against 8.7 GB), which lets the count run beside the iteration
//! that holds the first factor. It is also no slower than the left-looking
//! `LDLᵀ` (1.6–1.7 s against 1.7–1.8 s on the benchmark beam, two
//! threads). Subtrees run in parallel ([`Tree::visit`]); as in
//! `numeric.rs`, the children of a supernode are added in ascending order
//! and only the largest supernodes use threaded dense kernels, so the
//! arithmetic of a supernode does not depend on the schedule.

use super::numeric::factor_diagonal_block;
use super::{work_matrix, FactorFailure, FactorKind, Tree, PAR_FLOPS, TASK_FLOPS};
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::{Accum, MatMut, Par};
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
        let square = |s: usize| (self.pattern(s).len() as f64).powi(2);
        let (mut live, mut peak) = (0.0f64, 0.0f64);
        // The sequential visit: index order (children before parents).
        for s in 0..self.n_supernodes() {
            let ncols = (self.begin[s + 1] - self.begin[s]) as f64;
            let p = self.pattern(s).len() as f64;
            peak = peak.max(live + (ncols + 2.0 * p) * ncols + p * p);
            live += square(s) - self.children(s).iter().map(|&c| square(c)).sum::<f64>();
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
    /// `U_s` (`|P_s| × |P_s|`, column-major, lower triangle), from the end
    /// of `s` until its parent has added it.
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
        self.hold(working + 8 * p * p);
        let mut update = vec![0.0f64; p * p];
        t.add_entries(s, self.k, self.m, self.sigma, f);
        for &c in t.children(s) {
            let child = std::mem::take(&mut *lock(&self.updates[c]));
            let rel = &t.rel[t.row_ptr[c]..t.row_ptr[c + 1]];
            let pc = rel.len();
            self.release(8 * pc * pc);
            for (jj, &cj) in rel.iter().enumerate() {
                let src = &child[jj * pc + jj..(jj + 1) * pc];
                let (dst, shift) = match cj as usize {
                    cj if cj < ncols => (&mut f[cj * nrows..(cj + 1) * nrows], 0),
                    cj => (&mut update[(cj - ncols) * p..(cj - ncols + 1) * p], ncols),
                };
                for (&ci, &v) in rel[jj..].iter().zip(src) {
                    dst[ci as usize - shift] += v;
                }
            }
        }
        let front = MatMut::from_column_major_slice_mut(f, nrows, ncols);
        let (top, mut bot) = front.split_at_row_mut(ncols);
        // L₁₁ D₁ L₁₁ᵀ and W = F₂₁ L₁₁⁻ᵀ in place, then U_s −= (W D⁻¹) Wᵀ
        // (lower triangle).
        let top = factor_diagonal_block(top, bot.as_mut(), FactorKind::Ldlt, par)?;
        let negatives = (0..ncols).filter(|&j| top[(j, j)] < 0.0).count();
        self.negatives.fetch_add(negatives, Ordering::Relaxed);
        if p == 0 {
            self.release(working);
            return Ok(());
        }
        let mut scaled = work_matrix(&mut scratch.scaled, p, ncols);
        for j in 0..ncols {
            let inv = top[(j, j)].recip();
            for i in 0..p {
                scaled[(i, j)] = bot[(i, j)] * inv;
            }
        }
        triangular::matmul(
            MatMut::from_column_major_slice_mut(&mut update, p, p),
            BlockStructure::TriangularLower,
            Accum::Add,
            scaled.as_ref(),
            BlockStructure::Rectangular,
            bot.as_ref().transpose(),
            BlockStructure::Rectangular,
            -1.0,
            par,
        );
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
fn lock(slot: &Mutex<Vec<f64>>) -> std::sync::MutexGuard<'_, Vec<f64>> {
    slot.lock().unwrap_or_else(|e| e.into_inner())
}
