//! Tree-parallel supernodal `LLᵀ` / `LDLᵀ` factorisation and triangular
//! solves on faer's symbolic structure.
//!
//! faer's numeric supernodal factorisation is left-looking and visits the
//! supernodes one after the other; threads only enter its dense kernels,
//! which are small for most supernodes (on the 122k-DOF benchmark beam it
//! took 2.5 s on one thread and 2.6 s on two); its solve is sequential too.
//! This module computes the same factor, in faer's storage layout (so that
//! faer's solve, the reference of the tests, and
//! [`super::Factor::negative_pivots`] read it unchanged), with the
//! parallelism of the elimination tree (1.3–1.5 s on two threads there):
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
//!   L_ss⁻ᵀ D_s⁻¹` (`numeric.rs`).
//! * `s` reads only finished descendants and writes only its own block, so
//!   disjoint subtrees are independent: the children of a supernode are
//!   factored in parallel (`rayon`), each small subtree (below
//!   [`TASK_FLOPS`]) sequentially in postorder ([`Tree::visit`]). The
//!   solves (`solve.rs`) go up the tree (multifrontal: each supernode
//!   passes a contribution block to its parent) and down again the same
//!   way, reading every entry of `L` once per pass. The inertia count
//!   (`inertia.rs`) is a multifrontal `LDLᵀ` on the same tree that keeps
//!   no factor.
//! * The arithmetic of a supernode does not depend on the schedule: the
//!   descendants are applied in ascending order, and the dense kernels run on
//!   one thread except for the few largest supernodes near the root (the top
//!   separators of a nested dissection), where no tree parallelism is left.
//!   The tests check bit-identical factors and solutions for 1–3 threads and
//!   any task size; on the benchmark beam, whose top supernodes use the
//!   threaded kernels, the factor is bit-identical on one and two threads.
//!
//! `A(σ) = K − σM` is scattered straight into the factor's storage, each
//! supernode its own entries ([`Entries`], [`Tree::new`]), which also
//! replaces faer's permutation of `A` before every factorisation.

use super::kind::{FactorFailure, FactorKind};
use rayon::prelude::*;

mod inertia;
mod numeric;
mod solve;
mod structure;

#[cfg(test)]
pub(crate) use structure::analyse;
pub(crate) use structure::{Structure, RELAX};
#[cfg(test)]
mod tests;

/// Subtrees with fewer (estimated) flops than this are factored by one task.
const TASK_FLOPS: f64 = 2e7;
/// Subtrees with fewer stored entries than this are solved by one task.
const SOLVE_GRAIN: f64 = 2e5;
/// Dense kernels with more flops than this use the thread pool.
const PAR_FLOPS: f64 = 2e8;
/// Updates into a supernode above [`PAR_FLOPS`] with more flops than this
/// use the thread pool.
const PAR_UPDATE_FLOPS: f64 = 4e6;

/// The entries of the lower pattern of `A` (original order, `row ≥ col`) in
/// *tree order*: bucketed by their column in the permuted lower triangle.
pub(crate) struct Entries {
    /// Entries of permuted column `c`: `bucket[c]..bucket[c + 1]`.
    bucket: Vec<usize>,
    /// Index of each entry in the original pattern, and its permuted row.
    a_src: Vec<usize>,
    a_row: Vec<usize>,
    /// `perm[new] = old`.
    perm: Vec<usize>,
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
        let mut perm = vec![0usize; n];
        for (old, &new) in perm_inv.iter().enumerate() {
            perm[new] = old;
        }
        Self {
            bucket,
            a_src,
            a_row,
            perm,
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
    /// Position of each row of `P_c` in the rows `J_s ∪ P_s` of the parent
    /// `s` of `c` (below `|J_s|`: row of `J_s`; else `|J_s|` + index in
    /// `P_s`), laid out like `rows`: the extend-add of the forward solve.
    rel: Vec<u32>,
    /// Contribution blocks of the forward solve, kept between solves
    /// (`solve.rs`).
    contributions: std::sync::Mutex<Vec<f64>>,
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
    /// Stored entries of the subtree of `s` (the work of a solve).
    subtree_nnz: Vec<f64>,
    /// `perm[new] = old`: row `new` of the factor is row `old` of `A`.
    perm: Vec<usize>,
    /// The entries of `A` in tree order ([`Entries`]): those of supernode `s`
    /// are `a_ptr[s]..a_ptr[s + 1]`, entry `e` goes to offset `a_dst[e]` of
    /// its supernode's value block.
    a_ptr: Vec<usize>,
    a_dst: Vec<u32>,
    len_val: usize,
}

impl Tree {
    /// Builds the tree of the supernodal `structure` and the map of the
    /// `entries` of `A` (whose permuted columns are those of `structure`)
    /// into the factor. Fails if an entry has no place in the factor (the
    /// structure is not one of this pattern).
    pub(crate) fn new(structure: Structure, entries: Entries) -> Result<Self, String> {
        let Structure {
            begin,
            row_ptr,
            rows,
            val_ptr,
        } = structure;
        let ns = begin.len() - 1;
        let n = begin[ns];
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
        // P_c ⊆ J_s ∪ P_s for the parent s (elimination-tree property,
        // kept by the amalgamation of supernodes): the positions by merging
        // the two sorted patterns.
        let mut rel = vec![0u32; rows.len()];
        for c in 0..ns {
            let s = parent[c];
            if s == usize::MAX {
                continue;
            }
            let (b, e) = (begin[s], begin[s + 1]);
            let ps = pattern(s);
            let mut at = 0usize;
            for (q, &r) in pattern(c).iter().enumerate() {
                let pos = if (b..e).contains(&r) {
                    r - b
                } else {
                    while at < ps.len() && ps[at] < r {
                        at += 1;
                    }
                    if at == ps.len() || ps[at] != r {
                        return Err(format!(
                            "row {r} of supernode {c} is not in its parent {s}: the \
                             symbolic structure is not an elimination tree"
                        ));
                    }
                    (e - b) + at
                };
                rel[row_ptr[c] + q] =
                    u32::try_from(pos).map_err(|_| "a supernode is too large".to_string())?;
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
        let mut subtree_nnz = vec![0.0; ns];
        for s in 0..ns {
            let c = (begin[s + 1] - begin[s]) as f64;
            let r = c + pattern(s).len() as f64;
            own_flops[s] = c * r * r;
            subtree_flops[s] += own_flops[s];
            subtree_nnz[s] += c * r;
            if parent[s] != usize::MAX {
                subtree_flops[parent[s]] += subtree_flops[s];
                subtree_nnz[parent[s]] += subtree_nnz[s];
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
            perm,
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
            rel,
            contributions: std::sync::Mutex::new(Vec::new()),
            kid_ptr,
            kids,
            roots,
            post,
            first,
            at_post,
            subtree_flops,
            own_flops,
            subtree_nnz,
            perm,
            a_ptr,
            a_dst,
            len_val,
        })
    }

    /// Stored entries of the factor.
    pub(crate) fn len_val(&self) -> usize {
        self.len_val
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

    /// Negative entries of `D` in an `LDLᵀ` factor `values` (the diagonal of
    /// each supernode's diagonal block); the tests' reference of the
    /// multifrontal count (`inertia.rs`).
    pub(crate) fn negative_pivots(&self, values: &[f64]) -> usize {
        (0..self.n_supernodes())
            .map(|s| {
                let c = self.begin[s + 1] - self.begin[s];
                let rows = c + self.pattern(s).len();
                (0..c)
                    .filter(|&j| values[self.val_ptr[s] + j * rows + j] < 0.0)
                    .count()
            })
            .sum()
    }

    /// Adds the entries of `A = K − σM` of supernode `s` (`k`, `m` in tree
    /// order) to its value block `dst` (the factor's layout).
    pub(super) fn add_entries(&self, s: usize, k: &[f64], m: &[f64], sigma: f64, dst: &mut [f64]) {
        let entries = self.a_ptr[s]..self.a_ptr[s + 1];
        for ((&at, &k), &m) in self.a_dst[entries.clone()]
            .iter()
            .zip(&k[entries.clone()])
            .zip(&m[entries])
        {
            dst[at as usize] += k - sigma * m;
        }
    }

    /// The upward [`Tree::visit`] of a factorisation: subtrees with fewer
    /// estimated flops than `task_flops` are one task; parallel when `par`
    /// has more than one thread.
    pub(super) fn factor_visit<S: Default, E: Send>(
        &self,
        task_flops: f64,
        par: faer::Par,
        f: &(dyn Fn(usize, &mut S) -> Result<(), E> + Sync),
    ) -> Result<(), E> {
        self.visit(&self.subtree_flops, task_flops, true, par.degree() > 1, f)
    }

    /// Calls `f(s, scratch)` once for every supernode: children before
    /// parents (`upward`) or parents before children. Disjoint subtrees run
    /// in parallel when `parallel`; a subtree whose `work` (per supernode,
    /// summed over the subtree) is below `grain` is one task, visited in
    /// (reverse) postorder with one scratch. The first error stops the visit.
    pub(super) fn visit<S: Default, E: Send>(
        &self,
        work: &[f64],
        grain: f64,
        upward: bool,
        parallel: bool,
        f: &(dyn Fn(usize, &mut S) -> Result<(), E> + Sync),
    ) -> Result<(), E> {
        if !parallel {
            let mut scratch = S::default();
            let order: Box<dyn Iterator<Item = usize>> = if upward {
                Box::new(0..self.n_supernodes())
            } else {
                Box::new((0..self.n_supernodes()).rev())
            };
            for s in order {
                f(s, &mut scratch)?;
            }
            return Ok(());
        }
        let visit = Visit {
            tree: self,
            work,
            grain,
            upward,
            f,
        };
        self.roots
            .par_iter()
            .try_for_each(|&r| visit.subtree(r, &mut S::default()))
    }
}

/// A parallel visit of the tree (see [`Tree::visit`]).
struct Visit<'a, S, E> {
    tree: &'a Tree,
    work: &'a [f64],
    grain: f64,
    upward: bool,
    f: &'a (dyn Fn(usize, &mut S) -> Result<(), E> + Sync),
}

impl<S: Default, E: Send> Visit<'_, S, E> {
    /// The subtree of `s`; a chain of single children is walked without
    /// recursion.
    fn subtree(&self, s: usize, scratch: &mut S) -> Result<(), E> {
        let t = self.tree;
        if self.work[s] < self.grain {
            let range = &t.post[t.first[s]..=t.at_post[s]];
            if self.upward {
                range.iter().try_for_each(|&d| (self.f)(d, scratch))?;
            } else {
                range.iter().rev().try_for_each(|&d| (self.f)(d, scratch))?;
            }
            return Ok(());
        }
        let mut chain = vec![s];
        let mut bottom = s;
        while let [only] = t.children(bottom) {
            if self.work[*only] < self.grain {
                break;
            }
            bottom = *only;
            chain.push(bottom);
        }
        if !self.upward {
            chain.iter().try_for_each(|&d| (self.f)(d, scratch))?;
        }
        t.children(bottom)
            .par_iter()
            .try_for_each(|&c| self.subtree(c, &mut S::default()))?;
        if self.upward {
            chain.iter().rev().try_for_each(|&d| (self.f)(d, scratch))?;
        }
        Ok(())
    }
}

/// A `rows × cols` column-major work matrix on the front of `buf` (grown as
/// needed; the contents are whatever the last use left).
fn work_matrix(buf: &mut Vec<f64>, rows: usize, cols: usize) -> faer::MatMut<'_, f64> {
    if buf.len() < rows * cols {
        buf.resize(rows * cols, 0.0);
    }
    faer::MatMut::from_column_major_slice_mut(&mut buf[..rows * cols], rows, cols)
}
