//! Tree-parallel supernodal `LLᵀ` / `LDLᵀ` numeric factorisation on faer's
//! symbolic structure.
//!
//! faer's supernodal factorisation is left-looking and visits the
//! supernodes one after the other; threads only enter its dense kernels,
//! which are small for most supernodes (on the 122k-DOF benchmark beam it
//! took 2.5 s on one thread and 2.6 s on two). This module computes the same
//! factor, in faer's storage layout (so that faer's solves and
//! [`super::factor::Factor::negative_pivots`] read it unchanged), with the
//! parallelism of the elimination tree:
//!
//! * Supernode `s` (columns `J_s`, rows `J_s ∪ P_s`) is computed
//!   left-looking from its descendants `d` whose row pattern meets `J_s`:
//!
//!   ```text
//!   L[J_s ∪ P_s, J_s] = A[J_s ∪ P_s, J_s] − Σ_d L[·, J_d] D_d L[J_s, J_d]ᵀ,
//!   ```
//!
//!   (`D_d = I` for `LLᵀ`), then the dense diagonal block is factored,
//!   `L_ss D_s L_ssᵀ`, and the rows below are `L[P_s, J_s] ← L[P_s, J_s]
//!   L_ss⁻ᵀ D_s⁻¹`.
//! * `s` reads only finished descendants and writes only its own block, so
//!   disjoint subtrees are independent: the children of a supernode are
//!   factored in parallel (`rayon`), each small subtree (below
//!   [`TASK_FLOPS`]) sequentially in postorder.
//! * The arithmetic of a supernode does not depend on the schedule: the
//!   descendants are applied in ascending order, and the dense kernels run on
//!   one thread except for the few largest supernodes near the root (the top
//!   separators of a nested dissection), where no tree parallelism is left.
//!
//! `A(σ) = K − σM` is scattered straight into the factor's storage through a
//! map computed once per pattern ([`Tree::new`]), which also replaces faer's
//! permutation of `A` before every factorisation.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::{ldlt, llt};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Subtrees with fewer (estimated) flops than this are factored by one task.
const TASK_FLOPS: f64 = 2e7;
/// Dense kernels with more flops than this use the thread pool.
const PAR_FLOPS: f64 = 2e8;

/// Which factorisation (see [`super::factor::FactorKind`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Llt,
    Ldlt,
}

/// Why a numeric factorisation failed.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Failure {
    /// A non-positive pivot in `LLᵀ`.
    NotPositive,
    /// An exactly zero pivot in `LDLᵀ`.
    ZeroPivot,
}

/// The entries of the lower pattern of `A` (original order, `row ≥ col`) in
/// *tree order*: bucketed by their column in the permuted lower triangle.
pub(crate) struct Entries {
    /// Entries of permuted column `c`: `bucket[c]..bucket[c + 1]`.
    bucket: Vec<usize>,
    /// Index of each entry in the original pattern, and its permuted row.
    a_src: Vec<usize>,
    a_row: Vec<usize>,
}

impl Entries {
    /// The entries of the lower pattern `(col_ptr, row_idx)` of `A`, permuted
    /// by `perm_inv` (`perm_inv[old] = new`).
    pub(crate) fn new(perm_inv: &[usize], col_ptr: &[usize], row_idx: &[usize]) -> Self {
        let n = perm_inv.len();
        let nnz = row_idx.len();
        let mut bucket = vec![0usize; n + 1];
        for j in 0..col_ptr.len() - 1 {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                bucket[perm_inv[i].min(perm_inv[j]) + 1] += 1;
            }
        }
        for c in 0..n {
            bucket[c + 1] += bucket[c];
        }
        let mut next = bucket.clone();
        let mut a_src = vec![0usize; nnz];
        let mut a_row = vec![0usize; nnz];
        for j in 0..col_ptr.len() - 1 {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let (pi, pj) = (perm_inv[row_idx[p]], perm_inv[j]);
                let c = pi.min(pj);
                a_src[next[c]] = p;
                a_row[next[c]] = pi.max(pj);
                next[c] += 1;
            }
        }
        Self {
            bucket,
            a_src,
            a_row,
        }
    }

    /// `values` (indexed like the original pattern) in tree order, the order
    /// [`Tree::factor`] reads.
    pub(crate) fn gather(&self, values: &[f64]) -> Vec<f64> {
        self.a_src.iter().map(|&p| values[p]).collect()
    }
}

/// The supernodal elimination tree, the update lists and the scatter map of
/// `A` into the factor's storage.
pub(crate) struct Tree {
    /// First column of each supernode (`n_s + 1` entries).
    begin: Vec<usize>,
    /// Row pattern below the diagonal block of supernode `s`:
    /// `rows[row_ptr[s]..row_ptr[s + 1]]`, ascending.
    row_ptr: Vec<usize>,
    rows: Vec<usize>,
    /// Values of supernode `s` (column-major, `(ncols + |P_s|) × ncols`):
    /// `val_ptr[s]..val_ptr[s + 1]`.
    val_ptr: Vec<usize>,
    /// Descendants updating `s`: `updates[upd_ptr[s]..upd_ptr[s + 1]]`,
    /// ascending.
    upd_ptr: Vec<usize>,
    updates: Vec<usize>,
    /// Children of `s` in the supernodal tree.
    kid_ptr: Vec<usize>,
    kids: Vec<usize>,
    roots: Vec<usize>,
    /// Supernodes in postorder; the subtree of `s` is
    /// `post[first[s]..=at_post[s]]`.
    post: Vec<usize>,
    first: Vec<usize>,
    at_post: Vec<usize>,
    /// Estimated flops of the subtree of `s`, and of `s` alone.
    subtree_flops: Vec<f64>,
    own_flops: Vec<f64>,
    /// The entries of `A` in tree order ([`Entries`]): those of supernode `s`
    /// are `a_ptr[s]..a_ptr[s + 1]`, entry `e` goes to offset `a_dst[e]` of
    /// its supernode's value block.
    a_ptr: Vec<usize>,
    a_dst: Vec<u32>,
    len_val: usize,
}

impl Tree {
    /// Builds the tree of `sym` and the map of the `entries` of `A` (whose
    /// permuted columns are those of `sym`) into the factor. Fails if an
    /// entry has no place in the factor (the symbolic structure is not the
    /// one of this pattern).
    pub(crate) fn new(
        sym: &SymbolicSupernodalCholesky<usize>,
        entries: Entries,
    ) -> Result<Self, String> {
        let ns = sym.n_supernodes();
        let n = sym.nrows();
        let mut begin = sym.supernode_begin().to_vec();
        begin.push(n);
        let row_ptr = sym.col_ptr_for_row_idx()[..=ns].to_vec();
        let rows = sym.row_idx()[..row_ptr[ns]].to_vec();
        let val_ptr = sym.col_ptr_for_val()[..=ns].to_vec();
        let mut owner = vec![0usize; n];
        for s in 0..ns {
            owner[begin[s]..begin[s + 1]].fill(s);
        }
        let pattern = |s: usize| &rows[row_ptr[s]..row_ptr[s + 1]];
        // Update lists (d ascending for each s) and the tree.
        let mut count = vec![0usize; ns + 1];
        let mut parent = vec![usize::MAX; ns];
        for (d, up) in parent.iter_mut().enumerate() {
            let mut last = usize::MAX;
            for &r in pattern(d) {
                let s = owner[r];
                if s != last {
                    count[s] += 1;
                    last = s;
                }
            }
            if let Some(&r) = pattern(d).first() {
                *up = owner[r];
            }
        }
        let mut upd_ptr = vec![0usize; ns + 1];
        for s in 0..ns {
            upd_ptr[s + 1] = upd_ptr[s] + count[s];
        }
        let mut fill = upd_ptr.clone();
        let mut updates = vec![0usize; upd_ptr[ns]];
        for d in 0..ns {
            let mut last = usize::MAX;
            for &r in pattern(d) {
                let s = owner[r];
                if s != last {
                    updates[fill[s]] = d;
                    fill[s] += 1;
                    last = s;
                }
            }
        }
        let mut kid_ptr = vec![0usize; ns + 1];
        for &p in &parent {
            if p != usize::MAX {
                kid_ptr[p + 1] += 1;
            }
        }
        for s in 0..ns {
            kid_ptr[s + 1] += kid_ptr[s];
        }
        let mut at = kid_ptr.clone();
        let mut kids = vec![0usize; kid_ptr[ns]];
        let mut roots = Vec::new();
        for (d, &p) in parent.iter().enumerate() {
            if p == usize::MAX {
                roots.push(d);
            } else {
                kids[at[p]] = d;
                at[p] += 1;
            }
        }
        // Work estimates (children have smaller indices than parents).
        let mut own_flops = vec![0.0; ns];
        let mut subtree_flops = vec![0.0; ns];
        for s in 0..ns {
            let c = (begin[s + 1] - begin[s]) as f64;
            let r = c + pattern(s).len() as f64;
            own_flops[s] = c * r * r;
            subtree_flops[s] += own_flops[s];
            if parent[s] != usize::MAX {
                subtree_flops[parent[s]] += subtree_flops[s];
            }
        }
        // Postorder: the subtree of s is post[first[s]..=at[s]].
        let mut post = Vec::with_capacity(ns);
        let mut first = vec![0usize; ns];
        let mut at_post = vec![0usize; ns];
        let mut stack: Vec<(usize, usize)> = Vec::new();
        for &r in &roots {
            stack.push((r, 0));
            first[r] = post.len();
            while let Some(&mut (s, ref mut next)) = stack.last_mut() {
                let ks = &kids[kid_ptr[s]..kid_ptr[s + 1]];
                if *next < ks.len() {
                    let c = ks[*next];
                    *next += 1;
                    first[c] = post.len();
                    stack.push((c, 0));
                } else {
                    at_post[s] = post.len();
                    post.push(s);
                    stack.pop();
                }
            }
        }
        // Offsets of the entries of A in the factor, one supernode per task
        // (a supernode's columns are consecutive, so its entries are too).
        let len_val = val_ptr[ns];
        let Entries {
            bucket,
            a_src,
            a_row,
        } = entries;
        let nnz = a_src.len();
        let a_ptr: Vec<usize> = begin.iter().map(|&c| bucket[c]).collect();
        let mut a_dst = vec![0u32; nnz];
        let mut parts: Vec<(usize, &mut [u32])> = Vec::with_capacity(ns);
        let mut rest = a_dst.as_mut_slice();
        for s in 0..ns {
            let (head, tail) = rest.split_at_mut(a_ptr[s + 1] - a_ptr[s]);
            parts.push((s, head));
            rest = tail;
        }
        parts.into_par_iter().try_for_each_init(
            || vec![u32::MAX; n],
            |local, (s, dst)| -> Result<(), String> {
                let (b, e) = (begin[s], begin[s + 1]);
                let ncols = e - b;
                let nrows = ncols + pattern(s).len();
                for (k, &r) in pattern(s).iter().enumerate() {
                    local[r] = (ncols + k) as u32;
                }
                for c in b..e {
                    for q in bucket[c]..bucket[c + 1] {
                        let r = a_row[q];
                        let row = if r < e {
                            r - b
                        } else if local[r] != u32::MAX {
                            local[r] as usize
                        } else {
                            return Err(format!(
                                "entry {} of the matrix (permuted column {c}) has no place \
                                     in the symbolic factor",
                                a_src[q]
                            ));
                        };
                        dst[q - a_ptr[s]] = u32::try_from((c - b) * nrows + row)
                            .map_err(|_| "a supernode is too large".to_string())?;
                    }
                }
                for &r in pattern(s) {
                    local[r] = u32::MAX;
                }
                Ok(())
            },
        )?;
        Ok(Self {
            begin,
            row_ptr,
            rows,
            val_ptr,
            upd_ptr,
            updates,
            kid_ptr,
            kids,
            roots,
            post,
            first,
            at_post,
            subtree_flops,
            own_flops,
            a_ptr,
            a_dst,
            len_val,
        })
    }

    fn n_supernodes(&self) -> usize {
        self.begin.len() - 1
    }

    fn pattern(&self, s: usize) -> &[usize] {
        &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]]
    }

    fn children(&self, s: usize) -> &[usize] {
        &self.kids[self.kid_ptr[s]..self.kid_ptr[s + 1]]
    }

    /// The factor of `A = K − σM`, whose lower-pattern values in tree order
    /// ([`Tree::gather`]) are `k` and `m`, in faer's supernodal layout
    /// (`LDLᵀ`: `D` on the diagonal, unit `L` below).
    pub(crate) fn factor(
        &self,
        k: &[f64],
        m: &[f64],
        sigma: f64,
        kind: Kind,
        par: Par,
    ) -> Result<Vec<f64>, Failure> {
        self.factor_in_tasks(k, m, sigma, kind, par, TASK_FLOPS)
    }

    /// [`Tree::factor`] with subtrees below `task_flops` as one task.
    pub(crate) fn factor_in_tasks(
        &self,
        k: &[f64],
        m: &[f64],
        sigma: f64,
        kind: Kind,
        par: Par,
        task_flops: f64,
    ) -> Result<Vec<f64>, Failure> {
        let mut values = vec![0.0f64; self.len_val];
        if par.degree() > 1 {
            // Touch the fresh pages in parallel, apart from the
            // factorisation: page faults taken inside the supernode tasks
            // cost more than twice as much (benchmark beam: 0.2 s here,
            // ≈ 0.55 s in the tasks).
            values.par_chunks_mut(1 << 16).for_each(|c| c.fill(0.0));
        }
        let shared = Shared(values.as_mut_ptr());
        let job = Job {
            tree: self,
            values: &shared,
            k,
            m,
            sigma,
            kind,
            par,
            task_flops,
        };
        if par.degree() > 1 {
            self.roots
                .par_iter()
                .try_for_each(|&r| job.subtree(r, &mut Scratch::default()))?;
        } else {
            let mut scratch = Scratch::default();
            for s in 0..self.n_supernodes() {
                job.supernode(s, &mut scratch)?;
            }
        }
        Ok(values)
    }
}

/// The factor's storage, written by disjoint supernodes from several threads.
struct Shared(*mut f64);
// SAFETY: every supernode writes only its own value range and reads only the
// ranges of its descendants, which are finished before it starts (the
// descendants of `s` are in its subtree, completed by `Job::subtree` before
// `s`, or earlier in the sequential order).
unsafe impl Sync for Shared {}

#[derive(Default)]
struct Scratch {
    product: Vec<f64>,
    scaled: Vec<f64>,
    local: Vec<usize>,
}

struct Job<'a> {
    tree: &'a Tree,
    /// `A = K − σM` in tree order.
    k: &'a [f64],
    m: &'a [f64],
    sigma: f64,
    values: &'a Shared,
    kind: Kind,
    par: Par,
    task_flops: f64,
}

impl Job<'_> {
    /// Factors the subtree of `s`: its children's subtrees in parallel, then
    /// `s`; a chain of single children is walked without recursion.
    fn subtree(&self, s: usize, scratch: &mut Scratch) -> Result<(), Failure> {
        let t = self.tree;
        if t.subtree_flops[s] < self.task_flops {
            for &d in &t.post[t.first[s]..=t.at_post[s]] {
                self.supernode(d, scratch)?;
            }
            return Ok(());
        }
        let mut chain = vec![s];
        let mut bottom = s;
        while let [only] = t.children(bottom) {
            if t.subtree_flops[*only] < self.task_flops {
                break;
            }
            bottom = *only;
            chain.push(bottom);
        }
        t.children(bottom)
            .par_iter()
            .try_for_each(|&c| self.subtree(c, &mut Scratch::default()))?;
        for &d in chain.iter().rev() {
            self.supernode(d, scratch)?;
        }
        Ok(())
    }

    /// Computes supernode `s` from its finished descendants.
    fn supernode(&self, s: usize, scratch: &mut Scratch) -> Result<(), Failure> {
        let t = self.tree;
        let (s_begin, s_end) = (t.begin[s], t.begin[s + 1]);
        let ncols = s_end - s_begin;
        let s_pattern = t.pattern(s);
        let nrows = ncols + s_pattern.len();
        let par = if t.own_flops[s] > PAR_FLOPS {
            self.par
        } else {
            Par::Seq
        };
        // SAFETY: see `Shared`; this range belongs to `s` alone.
        let own = unsafe {
            std::slice::from_raw_parts_mut(
                self.values.0.add(t.val_ptr[s]),
                t.val_ptr[s + 1] - t.val_ptr[s],
            )
        };
        let entries = t.a_ptr[s]..t.a_ptr[s + 1];
        for ((&at, &k), &m) in t.a_dst[entries.clone()]
            .iter()
            .zip(&self.k[entries.clone()])
            .zip(&self.m[entries])
        {
            own[at as usize] += k - self.sigma * m;
        }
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
            grow(&mut scratch.product, q * mid);
            let mut product =
                MatMut::from_column_major_slice_mut(&mut scratch.product[..q * mid], q, mid);
            let flops = 2.0 * (q * mid * d_cols) as f64;
            let upd_par = if flops > PAR_FLOPS {
                self.par
            } else {
                Par::Seq
            };
            match self.kind {
                Kind::Llt => lower_product(product.as_mut(), below, across, upd_par),
                Kind::Ldlt => {
                    grow(&mut scratch.scaled, mid * d_cols);
                    let mut scaled = MatMut::from_column_major_slice_mut(
                        &mut scratch.scaled[..mid * d_cols],
                        mid,
                        d_cols,
                    );
                    for j in 0..d_cols {
                        let dj = ld[(j, j)];
                        for i in 0..mid {
                            scaled[(i, j)] = across[(i, j)] * dj;
                        }
                    }
                    lower_product(product.as_mut(), below, scaled.as_ref(), upd_par);
                }
            }
            for j in 0..mid {
                let col = scratch.local[j];
                let dst = ls.as_mut().col_mut(col).try_as_col_major_mut().unwrap();
                let dst = dst.as_slice_mut();
                let src = product.as_ref().col(j).try_as_col_major().unwrap();
                let src = src.as_slice();
                for i in j..q {
                    dst[scratch.local[i]] -= src[i];
                }
            }
        }
        let (mut top, mut bot) = ls.split_at_row_mut(ncols);
        // Dense diagonal block, then the rows below.
        match self.kind {
            Kind::Llt => {
                let req =
                    llt::factor::cholesky_in_place_scratch::<f64>(ncols, par, Default::default());
                let mut mem = MemBuffer::new(req);
                llt::factor::cholesky_in_place(
                    top.as_mut(),
                    Default::default(),
                    par,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .map_err(|_| Failure::NotPositive)?;
                zero_upper(top.as_mut());
                solve_lower_triangular_in_place(top.as_ref(), bot.as_mut().transpose_mut(), par);
            }
            Kind::Ldlt => {
                let req =
                    ldlt::factor::cholesky_in_place_scratch::<f64>(ncols, par, Default::default());
                let mut mem = MemBuffer::new(req);
                ldlt::factor::cholesky_in_place(
                    top.as_mut(),
                    Default::default(),
                    par,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .map_err(|_| Failure::ZeroPivot)?;
                zero_upper(top.as_mut());
                solve_unit_lower_triangular_in_place(
                    top.as_ref(),
                    bot.as_mut().transpose_mut(),
                    par,
                );
                for j in 0..ncols {
                    let inv = top[(j, j)].recip();
                    for i in 0..bot.nrows() {
                        bot[(i, j)] *= inv;
                    }
                }
            }
        }
        Ok(())
    }
}

/// `P = A Bᵀ` for `A` (q × k) whose first `m` rows are the rows of `B`'s
/// pattern (m × k): only the lower triangle of the leading m × m block is
/// computed (the rest of that block lies above the diagonal of the target).
fn lower_product(mut p: MatMut<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>, par: Par) {
    let m = b.nrows();
    let (top, bottom) = p.as_mut().split_at_row_mut(m);
    triangular::matmul(
        top,
        BlockStructure::TriangularLower,
        Accum::Replace,
        a.subrows(0, m),
        BlockStructure::Rectangular,
        b.transpose(),
        BlockStructure::Rectangular,
        1.0,
        par,
    );
    matmul(
        bottom,
        Accum::Replace,
        a.subrows(m, a.nrows() - m),
        b.transpose(),
        1.0,
        par,
    );
}

fn grow(buf: &mut Vec<f64>, len: usize) {
    if buf.len() < len {
        buf.resize(len, 0.0);
    }
}

fn zero_upper(mut a: MatMut<'_, f64>) {
    for j in 1..a.ncols() {
        for i in 0..j {
            a[(i, j)] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    //! The tree-parallel factor against faer's sequential one, its
    //! independence of the schedule, and its failures.

    use super::super::factor::{FactorFailure, FactorKind, Pencil};
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// A 3-D grid of nodes with 3 unknowns each: `K` a block graph Laplacian
    /// (PSD, edge blocks varying from edge to edge), `M` diagonally dominant
    /// with node couplings (SPD). Eigenvalues of the pencil lie in ≈ [0, 10].
    fn grid_pencil(
        nx: usize,
        ny: usize,
        nz: usize,
    ) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        let id = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
        let mut edges = Vec::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if i + 1 < nx {
                        edges.push((id(i, j, k), id(i + 1, j, k)));
                    }
                    if j + 1 < ny {
                        edges.push((id(i, j, k), id(i, j + 1, k)));
                    }
                    if k + 1 < nz {
                        edges.push((id(i, j, k), id(i, j, k + 1)));
                    }
                }
            }
        }
        let (mut kt, mut mt) = (Vec::new(), Vec::new());
        for (e, &(u, v)) in edges.iter().enumerate() {
            let c = 1.0 + 0.5 * ((e * 7919) % 13) as f64 / 13.0;
            // SPD 3×3 coupling block of the edge.
            let b = [
                [2.0 * c, 0.5, 0.0],
                [0.5, 2.0, 0.3 * c],
                [0.0, 0.3 * c, 1.5],
            ];
            for (r, row) in b.iter().enumerate() {
                for (q, &x) in row.iter().enumerate() {
                    let (ur, uq, vr, vq) = (3 * u + r, 3 * u + q, 3 * v + r, 3 * v + q);
                    kt.push(Triplet::new(ur, uq, x));
                    kt.push(Triplet::new(vr, vq, x));
                    kt.push(Triplet::new(ur, vq, -x));
                    kt.push(Triplet::new(vr, uq, -x));
                }
            }
            for r in 0..3 {
                mt.push(Triplet::new(3 * u + r, 3 * v + r, 0.1));
                mt.push(Triplet::new(3 * v + r, 3 * u + r, 0.1));
            }
        }
        let n = 3 * nx * ny * nz;
        for i in 0..n {
            mt.push(Triplet::new(i, i, 1.0 + 0.01 * (i % 7) as f64));
        }
        (
            SparseColMat::try_new_from_triplets(n, n, &kt).unwrap(),
            SparseColMat::try_new_from_triplets(n, n, &mt).unwrap(),
        )
    }

    fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    }

    fn kind_of(kind: FactorKind) -> Kind {
        match kind {
            FactorKind::Llt => Kind::Llt,
            FactorKind::Ldlt => Kind::Ldlt,
        }
    }

    #[test]
    fn tree_has_a_valid_postorder_and_update_lists() {
        let (k, m) = grid_pencil(9, 8, 7);
        let p = Pencil::new(k.as_ref(), m.as_ref()).unwrap();
        let t = p.tree();
        let ns = t.n_supernodes();
        assert!(ns > 20, "{ns} supernodes: the test needs a real tree");
        // Every supernode once in the postorder, after all its descendants.
        let mut seen = vec![false; ns];
        let mut pos = vec![0; ns];
        for (i, &s) in t.post.iter().enumerate() {
            assert!(!seen[s]);
            seen[s] = true;
            pos[s] = i;
        }
        assert!(seen.iter().all(|&x| x));
        for s in 0..ns {
            for &c in t.children(s) {
                assert!(pos[c] < pos[s] && c < s);
                assert!(t.first[s] <= t.first[c] && pos[c] < t.at_post[s] + 1);
            }
            // Each updating descendant has a row in J_s and lies in s's subtree.
            for &d in &t.updates[t.upd_ptr[s]..t.upd_ptr[s + 1]] {
                assert!(d < s);
                assert!(t
                    .pattern(d)
                    .iter()
                    .any(|&r| (t.begin[s]..t.begin[s + 1]).contains(&r)));
                assert!((t.first[s]..=t.at_post[s]).contains(&pos[d]));
            }
        }
    }

    /// Largest difference on the lower trapezoid of each block (faer leaves
    /// work values above the diagonal of its `LLᵀ` blocks; ours are zero),
    /// and the number of negative diagonal entries of `values`.
    fn compare(t: &Tree, ours: &[f64], reference: &[f64]) -> (f64, usize) {
        let mut worst = 0.0f64;
        let mut negatives = 0;
        for s in 0..t.n_supernodes() {
            let c = t.begin[s + 1] - t.begin[s];
            let r = c + t.pattern(s).len();
            for j in 0..c {
                negatives += usize::from(reference[t.val_ptr[s] + j * r + j] < 0.0);
                for i in j..r {
                    let at = t.val_ptr[s] + j * r + i;
                    worst = worst.max((ours[at] - reference[at]).abs());
                }
            }
        }
        (worst, negatives)
    }

    #[test]
    fn equals_faer_factorisation() {
        let (k, m) = grid_pencil(9, 8, 7);
        let p = Pencil::new(k.as_ref(), m.as_ref()).unwrap();
        // σ < 0, A SPD: the same factor to rounding, LLᵀ and LDLᵀ.
        for kind in [FactorKind::Llt, FactorKind::Ldlt] {
            let reference = p.faer_factor(-0.5, kind).unwrap();
            let scale = reference.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for task_flops in [0.0, TASK_FLOPS] {
                let ours = in_pool(2, || {
                    p.tree_factor(-0.5, kind_of(kind), Par::rayon(2), task_flops)
                })
                .unwrap();
                let (worst, _) = compare(p.tree(), &ours, &reference);
                assert!(
                    worst <= 1e-13 * scale,
                    "{kind:?}, tasks {task_flops}: max difference {worst:e} (scale {scale:e})"
                );
            }
        }
        // σ = 1.3, interior: LDLᵀ without pivoting has element growth, so
        // the two summation orders differ by more than ε·|L|; the inertia is
        // faer's, and the factor solves A x = b to rounding.
        let sigma = 1.3;
        let reference = p.faer_factor(sigma, FactorKind::Ldlt).unwrap();
        let f = in_pool(2, || p.factor(sigma, FactorKind::Ldlt, Par::rayon(2))).unwrap();
        let (_, faer_negatives) = compare(p.tree(), &reference, &reference);
        assert!(faer_negatives > 10);
        assert_eq!(f.negative_pivots(), faer_negatives);
        let n = k.nrows();
        let b = faer::Mat::from_fn(n, 2, |i, j| ((i * 37 + j * 11) % 17) as f64 - 8.0);
        let mut x = b.clone();
        f.solve_in_place(x.as_mut(), Par::Seq);
        let r = &k * &x - (&m * &x) * faer::Scale(sigma) - &b;
        assert!(
            r.norm_max() <= 1e-10 * b.norm_max(),
            "residual {:e}",
            r.norm_max()
        );
    }

    #[test]
    fn independent_of_threads_and_tasks() {
        let (k, m) = grid_pencil(10, 9, 8);
        let p = Pencil::new(k.as_ref(), m.as_ref()).unwrap();
        for (sigma, kind) in [(-0.5, Kind::Llt), (1.3, Kind::Ldlt)] {
            let sequential = p.tree_factor(sigma, kind, Par::Seq, TASK_FLOPS).unwrap();
            for threads in [1, 2, 3] {
                for task_flops in [0.0, 1e5, TASK_FLOPS] {
                    let ours = in_pool(threads, || {
                        p.tree_factor(sigma, kind, Par::rayon(threads), task_flops)
                    })
                    .unwrap();
                    assert!(
                        ours.iter()
                            .zip(&sequential)
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "σ {sigma} {kind:?}: {threads} threads, tasks {task_flops} differ"
                    );
                }
            }
        }
    }

    #[test]
    fn failures_are_reported() {
        // Interior shift: LLᵀ fails, on every schedule.
        let (k, m) = grid_pencil(6, 5, 4);
        let p = Pencil::new(k.as_ref(), m.as_ref()).unwrap();
        for par in [Par::Seq, Par::rayon(2)] {
            assert_eq!(
                in_pool(2, || p.tree_factor(1.3, Kind::Llt, par, 0.0)).err(),
                Some(Failure::NotPositive)
            );
        }
        // σ an exact eigenvalue of a diagonal pencil: an exact zero pivot.
        let diag = |v: &[f64]| {
            let t: Vec<_> = v
                .iter()
                .enumerate()
                .map(|(i, &x)| Triplet::new(i, i, x))
                .collect();
            SparseColMat::try_new_from_triplets(v.len(), v.len(), &t).unwrap()
        };
        let (k, m) = (diag(&[1.0, 2.0, 3.0, 4.0]), diag(&[1.0; 4]));
        let p = Pencil::new(k.as_ref(), m.as_ref()).unwrap();
        assert!(matches!(
            p.factor(2.0, FactorKind::Ldlt, Par::Seq),
            Err(FactorFailure::ZeroPivot)
        ));
        assert_eq!(
            p.factor(2.5, FactorKind::Ldlt, Par::Seq)
                .unwrap()
                .negative_pivots(),
            2
        );
    }
}
