//! The shifted pencil `A(σ) = K − σ M` and its sparse factorisations.
//!
//! * The pattern of `A(σ)` is the union of the patterns of `K` and `M`; only
//!   its lower triangle is stored (faer's symbolic analysis reads
//!   `Side::Lower`). The values of `K` and `M` are stored once in the order
//!   in which the factorisation scatters them into its supernodes, so
//!   `A(σ)` for any σ is formed on the fly, `k − σ m`.
//! * The symbolic factorisation (fill-reducing ordering, elimination tree,
//!   supernodes: faer's analysis of the quotient graph of supervariables,
//!   expanded, `supernodal/structure.rs`) is computed once and reused for
//!   every shift, by the Cholesky `LLᵀ` of an SPD shift and by the `LDLᵀ` of
//!   an interior shift or of a Sturm count.
//! * The numeric factorisations and the triangular solves run on that
//!   structure, in faer's storage layout, with the subtrees of the
//!   elimination tree in parallel (`supernodal`): faer's own numeric
//!   factorisation and solve visit the supernodes one after the other.
//! * Ordering: nested dissection or approximate minimum degree on the
//!   compressed node graph, whichever needs fewer flops (`ordering`).
//! * Inertia: `LDLᵀ` without pivoting is a congruence, so by Sylvester's law
//!   the number of negative entries of `D` is the number of negative
//!   eigenvalues of `A(σ)`, i.e. the number of eigenvalues of `K φ = λ M φ`
//!   below σ (M SPD).

use super::ordering::{self, FillOrdering};
use super::supernodal::{Entries, Structure, Tree, RELAX};
use crate::eigen::EigenError;
#[cfg(test)]
use faer::sparse::linalg::cholesky::SymbolicCholesky;
use faer::sparse::SparseColMatRef;
#[cfg(test)]
use faer::sparse::SymbolicSparseColMatRef;
#[cfg(test)]
use faer::Side;
use faer::{MatMut, Par};
use rayon::prelude::*;
use std::time::Instant;

/// Which numeric factorisation of `A(σ)` to compute.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum FactorKind {
    /// `A = L Lᵀ` (fails unless `A` is numerically SPD).
    Llt,
    /// `A = L D Lᵀ`, no pivoting (works for indefinite `A` with nonzero
    /// leading minors in the chosen order).
    Ldlt,
}

/// `K − σM` on the union pattern, with its symbolic factorisation.
pub(crate) struct Pencil {
    /// Lower-triangle values of `K` and `M` in the tree's order
    /// ([`Entries::gather`]).
    k_tree: Vec<f64>,
    m_tree: Vec<f64>,
    /// The union pattern and values in their original order (the reference
    /// factorisation of the tests).
    #[cfg(test)]
    original: (Vec<usize>, Vec<usize>, Vec<f64>, Vec<f64>),
    /// faer's analysis of the whole pattern, when the structure comes from it
    /// (`Pencil::with_faer_analysis`: faer's numeric factorisation and solve
    /// are the references of the tests).
    #[cfg(test)]
    faer: Option<SymbolicCholesky<usize>>,
    /// Elimination tree and scatter map for the tree-parallel numeric
    /// factorisation (`supernodal`).
    tree: Tree,
    /// The fill-reducing ordering used (never `Auto`).
    pub ordering: FillOrdering,
    /// Seconds spent on the pattern union and symbolic analysis.
    pub symbolic_seconds: f64,
}

/// A numeric factorisation of `A(σ)`.
pub(crate) struct Factor<'a> {
    pencil: &'a Pencil,
    values: Vec<f64>,
    pub kind: FactorKind,
    pub sigma: f64,
    /// Seconds spent in the numeric factorisation.
    pub seconds: f64,
}

/// Why a numeric factorisation failed.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum FactorFailure {
    /// LLᵀ met a non-positive pivot: `A(σ)` is not SPD.
    NotPositiveDefinite,
    /// LDLᵀ met an exactly zero pivot (σ is an eigenvalue, or an unlucky
    /// leading minor).
    ZeroPivot,
}

/// Columns per task of [`lower_union`].
const UNION_CHUNK: usize = 2048;

/// The lower triangle of the union pattern of `K` and `M` (structural
/// diagonal always present, rows sorted per column) and the values of `K`
/// and `M` on it (duplicates summed). Columns in parallel, in chunks: a count
/// pass, then each chunk fills its own range.
fn lower_union(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
) -> (Vec<usize>, Vec<usize>, Vec<f64>, Vec<f64>) {
    let n = k.nrows();
    // Sorted distinct rows `i ≥ j` of column `j` into `buf`: a merge when
    // both columns are sorted (as assembled), else a sort.
    let column = |j: usize, buf: &mut Vec<usize>| {
        buf.clear();
        buf.push(j);
        let (kr, mr) = (k.row_idx_of_col_raw(j), m.row_idx_of_col_raw(j));
        if !(kr.is_sorted() && mr.is_sorted()) {
            buf.extend(kr.iter().chain(mr).filter(|&&i| i > j));
            buf.sort_unstable();
            buf.dedup();
            return;
        }
        let (mut a, mut b) = (
            kr.partition_point(|&i| i <= j),
            mr.partition_point(|&i| i <= j),
        );
        loop {
            let i = match (kr.get(a), mr.get(b)) {
                (Some(&x), Some(&y)) => x.min(y),
                (Some(&x), None) => x,
                (None, Some(&y)) => y,
                (None, None) => break,
            };
            while kr.get(a) == Some(&i) {
                a += 1;
            }
            while mr.get(b) == Some(&i) {
                b += 1;
            }
            buf.push(i);
        }
    };
    let mut col_ptr = vec![0usize; n + 1];
    col_ptr[1..]
        .par_chunks_mut(UNION_CHUNK)
        .enumerate()
        .for_each(|(c, counts)| {
            let mut buf = Vec::new();
            for (q, count) in counts.iter_mut().enumerate() {
                column(c * UNION_CHUNK + q, &mut buf);
                *count = buf.len();
            }
        });
    for j in 0..n {
        col_ptr[j + 1] += col_ptr[j];
    }
    let nnz = col_ptr[n];
    let mut row_idx = vec![0usize; nnz];
    let mut k_val = vec![0.0f64; nnz];
    let mut m_val = vec![0.0f64; nnz];
    // Each chunk of columns owns one range of the three arrays.
    let mut parts = Vec::with_capacity(n.div_ceil(UNION_CHUNK));
    let (mut rows, mut kv, mut mv) = (&mut row_idx[..], &mut k_val[..], &mut m_val[..]);
    for first in (0..n).step_by(UNION_CHUNK) {
        let last = (first + UNION_CHUNK).min(n);
        let len = col_ptr[last] - col_ptr[first];
        let (r, rest_r) = std::mem::take(&mut rows).split_at_mut(len);
        let (a, rest_k) = std::mem::take(&mut kv).split_at_mut(len);
        let (b, rest_m) = std::mem::take(&mut mv).split_at_mut(len);
        (rows, kv, mv) = (rest_r, rest_k, rest_m);
        parts.push((first..last, r, a, b));
    }
    parts.into_par_iter().for_each(|(cols, rows, kv, mv)| {
        let base = col_ptr[cols.start];
        let mut buf = Vec::new();
        for j in cols {
            let range = col_ptr[j] - base..col_ptr[j + 1] - base;
            column(j, &mut buf);
            rows[range.clone()].copy_from_slice(&buf);
            let rows = &rows[range.clone()];
            for (dst, a) in [(&mut kv[range.clone()], k), (&mut mv[range], m)] {
                for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                    if i >= j {
                        // `i` is in the column's rows by construction.
                        dst[rows.binary_search(&i).unwrap_or(0)] += v;
                    }
                }
            }
        }
    });
    (col_ptr, row_idx, k_val, m_val)
}

/// What the analysis keeps besides the structure: faer's symbolic
/// factorisation in the tests.
#[cfg(test)]
type Kept = Option<SymbolicCholesky<usize>>;
#[cfg(not(test))]
type Kept = ();

/// How the supernodal structure is computed.
#[derive(Copy, Clone)]
enum Analysis {
    /// On the quotient graph of supervariables, expanded
    /// ([`Structure::of_quotient`]).
    Quotient,
    /// faer's analysis of the whole pattern (the reference of the tests).
    #[cfg(test)]
    Faer,
}

/// The structure of faer's analysis of the whole lower pattern in the order
/// `perm` (with faer's default amalgamation, [`RELAX`]), and that analysis.
#[cfg(test)]
fn faer_analysis(
    col_ptr: &[usize],
    row_idx: &[usize],
    perm: &[usize],
) -> Result<(Structure, Kept), String> {
    let symbolic = super::supernodal::analyse(perm.len(), col_ptr, row_idx, perm, Some(&RELAX))?;
    Ok((Structure::of_symbolic(&symbolic)?, Some(symbolic)))
}

impl Pencil {
    /// Builds the union pattern and the symbolic factorisation with the
    /// automatic ordering.
    pub(crate) fn new(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
    ) -> Result<Self, EigenError> {
        Self::with_ordering(k, m, FillOrdering::Auto)
    }

    /// Builds the union pattern and the symbolic factorisation.
    pub(crate) fn with_ordering(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        choice: FillOrdering,
    ) -> Result<Self, EigenError> {
        Self::build(k, m, choice, Analysis::Quotient)
    }

    /// [`Pencil::with_ordering`] (automatic) with the structure of faer's
    /// analysis of the whole pattern, kept for faer's own factorisation.
    #[cfg(test)]
    pub(crate) fn with_faer_analysis(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
    ) -> Result<Self, EigenError> {
        Self::build(k, m, FillOrdering::Auto, Analysis::Faer)
    }

    fn build(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        choice: FillOrdering,
        analysis: Analysis,
    ) -> Result<Self, EigenError> {
        let start = Instant::now();
        let n = k.nrows();
        let (col_ptr, row_idx, k_val, m_val) = lower_union(k, m);
        let ord = ordering::select(n, &col_ptr, &row_idx, choice)?;
        let mut perm_inv = vec![0usize; n];
        for (new, &old) in ord.perm.iter().enumerate() {
            perm_inv[old] = new;
        }
        // The supernodal structure, and beside it the entries of A bucketed
        // by permuted column with K and M gathered into that order.
        let (analysed, (entries, k_tree, m_tree)) = rayon::join(
            || match analysis {
                Analysis::Quotient => Structure::of_quotient(&ord.quotient, Some(&RELAX))
                    .map(|s| (s, Kept::default())),
                #[cfg(test)]
                Analysis::Faer => faer_analysis(&col_ptr, &row_idx, &ord.perm),
            },
            || {
                let entries = Entries::new(&perm_inv, &col_ptr, &row_idx);
                let k_tree = entries.gather(&k_val);
                let m_tree = entries.gather(&m_val);
                (entries, k_tree, m_tree)
            },
        );
        let failed = |message| EigenError::Factorisation {
            shift: f64::NAN,
            message,
        };
        #[cfg_attr(not(test), allow(clippy::let_unit_value, unused_variables))]
        let (structure, faer) = analysed.map_err(failed)?;
        let tree = Tree::new(structure, entries).map_err(failed)?;
        Ok(Self {
            k_tree,
            m_tree,
            #[cfg(test)]
            original: (col_ptr, row_idx, k_val, m_val),
            #[cfg(test)]
            faer,
            tree,
            ordering: ord.used,
            symbolic_seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// Number of stored entries of the factor `L`.
    pub(crate) fn factor_nnz(&self) -> usize {
        self.tree.len_val()
    }

    /// Numeric factorisation of `K − σM` reusing the symbolic structure
    /// (tree-parallel, `supernodal`; the result does not depend on the
    /// number of threads below the largest supernodes).
    pub(crate) fn factor(
        &self,
        sigma: f64,
        kind: FactorKind,
        par: Par,
    ) -> Result<Factor<'_>, FactorFailure> {
        let start = Instant::now();
        let values = self
            .tree
            .factor(&self.k_tree, &self.m_tree, sigma, kind, par)?;
        Ok(Factor {
            pencil: self,
            values,
            kind,
            sigma,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// The number of negative pivots of the `LDLᵀ` of `K − σM` (the number
    /// of eigenvalues below σ), counted without keeping the factor
    /// (multifrontal, `supernodal/inertia.rs`).
    pub(crate) fn negatives(&self, sigma: f64, par: Par) -> Result<usize, FactorFailure> {
        self.tree.negatives(&self.k_tree, &self.m_tree, sigma, par)
    }

    /// The memory (bytes) of [`Pencil::negatives`] on `threads` threads:
    /// exact on one, an estimate on more ([`Tree::negatives_memory`]).
    pub(crate) fn negatives_memory(&self, threads: usize) -> f64 {
        self.tree.negatives_memory(threads)
    }

    /// [`Pencil::negatives`] with subtrees below `task_flops` as one task,
    /// and the peak of its memory (bytes).
    #[cfg(test)]
    pub(crate) fn tree_negatives(
        &self,
        sigma: f64,
        par: Par,
        task_flops: f64,
    ) -> Result<(usize, usize), FactorFailure> {
        self.tree
            .negatives_in_tasks(&self.k_tree, &self.m_tree, sigma, par, task_flops)
    }

    #[cfg(test)]
    pub(crate) fn tree(&self) -> &Tree {
        &self.tree
    }

    /// The tree-parallel factor with subtrees below `task_flops` as one task
    /// (tests: `task_flops = 0` makes every subtree a task).
    #[cfg(test)]
    pub(crate) fn tree_factor(
        &self,
        sigma: f64,
        kind: FactorKind,
        par: Par,
        task_flops: f64,
    ) -> Result<Vec<f64>, FactorFailure> {
        self.tree
            .factor_in_tasks(&self.k_tree, &self.m_tree, sigma, kind, par, task_flops)
    }

    /// faer's own (sequential over supernodes) numeric factorisation, the
    /// reference of the tests.
    #[cfg(test)]
    pub(crate) fn faer_factor(&self, sigma: f64, kind: FactorKind) -> Option<Vec<f64>> {
        use faer::dyn_stack::{MemBuffer, MemStack};
        let (col_ptr, row_idx, k_val, m_val) = &self.original;
        let n = col_ptr.len() - 1;
        let a_val: Vec<f64> = k_val
            .iter()
            .zip(m_val)
            .map(|(&k, &m)| k - sigma * m)
            .collect();
        let a = SparseColMatRef::new(
            unsafe { SymbolicSparseColMatRef::new_unchecked(n, n, col_ptr, None, row_idx) },
            &a_val,
        );
        let symbolic = self.faer.as_ref().expect("built by with_faer_analysis");
        let mut values = vec![0.0f64; symbolic.len_val()];
        let par = Par::Seq;
        let ok = match kind {
            FactorKind::Llt => {
                let req = symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default());
                let mut mem = MemBuffer::new(req);
                symbolic
                    .factorize_numeric_llt(
                        &mut values,
                        a,
                        Side::Lower,
                        faer::linalg::cholesky::llt::factor::LltRegularization::default(),
                        par,
                        MemStack::new(&mut mem),
                        Default::default(),
                    )
                    .is_ok()
            }
            FactorKind::Ldlt => {
                let req = symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default());
                let mut mem = MemBuffer::new(req);
                symbolic
                    .factorize_numeric_ldlt(
                        &mut values,
                        a,
                        Side::Lower,
                        faer::linalg::cholesky::ldlt::factor::LdltRegularization::default(),
                        par,
                        MemStack::new(&mut mem),
                        Default::default(),
                    )
                    .is_ok()
            }
        };
        ok.then_some(values)
    }
}

impl Factor<'_> {
    /// `X ← (K − σM)⁻¹ X` for a block of right-hand sides: tree-parallel
    /// supernodal solves (`supernodal/solve.rs`), the same result on any
    /// number of threads.
    pub(crate) fn solve_in_place(&self, x: MatMut<'_, f64>, par: Par) {
        self.pencil
            .tree
            .solve_in_place(&self.values, self.kind, x, par);
    }

    #[cfg(test)]
    pub(crate) fn values(&self) -> &[f64] {
        &self.values
    }

    /// faer's solve with this factor (the reference of the tests).
    #[cfg(test)]
    pub(crate) fn faer_solve_in_place(&self, x: MatMut<'_, f64>) {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::sparse::linalg::cholesky::{LdltRef, LltRef};
        use faer::Conj;
        let symbolic = self
            .pencil
            .faer
            .as_ref()
            .expect("built by with_faer_analysis");
        let req = symbolic.solve_in_place_scratch::<f64>(x.ncols(), Par::Seq);
        let mut mem = MemBuffer::new(req);
        let stack = MemStack::new(&mut mem);
        match self.kind {
            FactorKind::Llt => LltRef::new(symbolic, &self.values).solve_in_place_with_conj(
                Conj::No,
                x,
                Par::Seq,
                stack,
            ),
            FactorKind::Ldlt => LdltRef::new(symbolic, &self.values).solve_in_place_with_conj(
                Conj::No,
                x,
                Par::Seq,
                stack,
            ),
        }
    }

    /// Number of negative pivots of an `LDLᵀ` factorisation (0 for `LLᵀ`).
    #[cfg(test)]
    pub(crate) fn negative_pivots(&self) -> usize {
        match self.kind {
            FactorKind::Llt => 0,
            FactorKind::Ldlt => self.pencil.tree.negative_pivots(&self.values),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};
    use faer::Mat;

    fn lap(n: usize, shift: f64) -> SparseColMat<usize, f64> {
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 2.0 + shift));
            if i + 1 < n {
                t.push(Triplet::new(i, i + 1, -1.0));
                t.push(Triplet::new(i + 1, i, -1.0));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    /// The union pattern and its values against dense sums, for sorted and
    /// unsorted columns, duplicate entries and entries of `M` outside `K`'s
    /// pattern (a fixed-seed generator, spread over several chunks).
    #[test]
    fn lower_union_matches_dense_sums() {
        let n = 2 * UNION_CHUNK + 37;
        let mut state = 0x1234_5678_9abc_def0u64;
        let mut next = move |bound: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % bound as u64) as usize
        };
        let (mut tk, mut tm) = (Vec::new(), Vec::new());
        for j in 0..n {
            tk.push(Triplet::new(j, j, 4.0));
            for _ in 0..3 {
                let i = (j + next(9)).min(n - 1);
                let v = 1.0 + next(5) as f64;
                tk.push(Triplet::new(i, j, v));
                tk.push(Triplet::new(j, i, v));
                let i = (j + next(13)).min(n - 1);
                tm.push(Triplet::new(i, j, 0.5));
                tm.push(Triplet::new(j, i, 0.5));
            }
        }
        let sorted_k = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &tk).unwrap();
        let sorted_m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &tm).unwrap();
        // The same matrices with every column reversed and one entry split
        // into two duplicates.
        let unsorted = |a: &SparseColMat<usize, f64>| {
            let (mut col_ptr, mut rows, mut vals) = (vec![0usize], Vec::new(), Vec::new());
            for j in 0..n {
                let (r, v) = (a.row_idx_of_col_raw(j), a.val_of_col(j));
                for q in (0..r.len()).rev() {
                    rows.push(r[q]);
                    vals.push(v[q] / 2.0);
                    rows.push(r[q]);
                    vals.push(v[q] / 2.0);
                }
                col_ptr.push(rows.len());
            }
            let sym =
                faer::sparse::SymbolicSparseColMat::new_unsorted_checked(n, n, col_ptr, None, rows);
            SparseColMat::new(sym, vals)
        };
        let (unsorted_k, unsorted_m) = (unsorted(&sorted_k), unsorted(&sorted_m));
        let dense = |a: &SparseColMat<usize, f64>| {
            let mut d = std::collections::BTreeMap::new();
            for j in 0..n {
                for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                    if i >= j {
                        *d.entry((j, i)).or_insert(0.0) += v;
                    }
                }
            }
            d
        };
        let (dk, dm) = (dense(&sorted_k), dense(&sorted_m));
        for (k, m) in [(&sorted_k, &sorted_m), (&unsorted_k, &unsorted_m)] {
            let (col_ptr, rows, kv, mv) = lower_union(k.as_ref(), m.as_ref());
            let mut seen = 0;
            for j in 0..n {
                let col = &rows[col_ptr[j]..col_ptr[j + 1]];
                assert_eq!(col[0], j, "diagonal first in column {j}");
                assert!(col.windows(2).all(|w| w[0] < w[1]), "column {j} sorted");
                for (q, &i) in col.iter().enumerate() {
                    let p = col_ptr[j] + q;
                    let (ek, em) = (dk.get(&(j, i)), dm.get(&(j, i)));
                    assert!(
                        i == j || ek.is_some() || em.is_some(),
                        "({i}, {j}) in neither"
                    );
                    assert_eq!(kv[p], ek.copied().unwrap_or(0.0), "K({i}, {j})");
                    assert_eq!(mv[p], em.copied().unwrap_or(0.0), "M({i}, {j})");
                    seen += 1;
                }
            }
            let union: std::collections::BTreeSet<_> = dk.keys().chain(dm.keys()).collect();
            let diagonal_only = (0..n).filter(|&j| !union.contains(&(j, j))).count();
            assert_eq!(seen, union.len() + diagonal_only);
        }
    }

    #[test]
    fn inertia_of_shifted_laplacian() {
        // eigenvalues of tridiag(-1, 2, -1): 2 - 2 cos(kπ/(n+1))
        let n = 200;
        let k = lap(n, 0.0);
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 1.0));
        }
        let m = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        let p = Pencil::new(k.as_ref(), m.as_ref()).unwrap();
        for sigma in [0.01, 0.5, 1.01, 2.5, 3.9] {
            let f = p.factor(sigma, FactorKind::Ldlt, Par::Seq).unwrap();
            let exact = (1..=n)
                .filter(|&k| {
                    2.0 - 2.0 * (k as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos() < sigma
                })
                .count();
            assert_eq!(f.negative_pivots(), exact, "sigma {sigma}");
            assert_eq!(
                p.negatives(sigma, Par::Seq).unwrap(),
                exact,
                "sigma {sigma}"
            );
        }
        assert!(p.factor(0.5, FactorKind::Llt, Par::Seq).is_err());
        let f = p.factor(-0.1, FactorKind::Llt, Par::Seq).unwrap();
        let mut x = Mat::from_fn(n, 2, |i, j| (i + j) as f64);
        let b = x.clone();
        f.solve_in_place(x.as_mut(), Par::Seq);
        let r = lap(n, 0.1) * &x - &b;
        assert!(r.norm_max() < 1e-10 * b.norm_max());
    }
}
