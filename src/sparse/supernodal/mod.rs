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

mod build;
mod inertia;
mod numeric;
mod solve;
mod structure;

pub(crate) use build::Entries;
use build::{Children, Postorder, Shape, Work};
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
        let shape = Shape {
            begin: &begin,
            row_ptr: &row_ptr,
            rows: &rows,
        };
        let owner = shape.owners();
        let parent = shape.parents(&owner);
        let (upd_ptr, updates) = shape.update_lists(&owner);
        let rel = shape.extend_add_positions(&parent)?;
        let Children {
            kid_ptr,
            kids,
            roots,
        } = Children::of(&parent);
        let Work {
            own_flops,
            subtree_flops,
            subtree_nnz,
        } = shape.work(&parent);
        let Postorder {
            post,
            first,
            at_post,
        } = Postorder::of(&kid_ptr, &kids, &roots);
        let (a_ptr, a_dst) = shape.scatter_map(&entries)?;
        Ok(Self {
            len_val: val_ptr[begin.len() - 1],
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
            perm: entries.perm,
            a_ptr,
            a_dst,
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
