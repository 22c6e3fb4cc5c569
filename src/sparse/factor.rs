//! The pencil `A(σ) = K − σM` with its symbolic analysis ([`Pencil`]), and
//! its numeric factorisations ([`Factor`]).
//!
//! * The pattern of `A(σ)` is the union of the patterns of `K` and `M`; only
//!   its lower triangle is stored (`union.rs`). The values of `K` and `M` are
//!   stored once in the order in which the factorisation scatters them into
//!   its supernodes, so `A(σ)` for any σ is formed on the fly, `k − σ m`.
//! * The symbolic factorisation (fill-reducing ordering, elimination tree,
//!   supernodes: faer's analysis of the quotient graph of supervariables,
//!   expanded, `supernodal/structure.rs`) is computed once and reused for
//!   every shift, by the Cholesky `LLᵀ` of an SPD shift and by the `LDLᵀ` of
//!   an interior shift or of an inertia count.
//! * The numeric factorisations and the triangular solves run on that
//!   structure, in faer's storage layout, with the subtrees of the
//!   elimination tree in parallel (`supernodal`): faer's own numeric
//!   factorisation and solve visit the supernodes one after the other.
//! * Ordering: nested dissection or approximate minimum degree on the
//!   compressed node graph, whichever needs fewer flops (`ordering`).
//! * Inertia: `LDLᵀ` without pivoting is a congruence, so by Sylvester's law
//!   the number of negative entries of `D` is the number of negative
//!   eigenvalues of `A(σ)`.

use super::error::SparseError;
#[cfg(test)]
use super::kind::FactorFailure;
use super::kind::FactorKind;
use super::ordering::{self, FillOrdering};
use super::supernodal::{Entries, Structure, Tree, RELAX};
use super::union::{lower_union, Union};
#[cfg(test)]
use faer::sparse::linalg::cholesky::SymbolicCholesky;
use faer::sparse::SparseColMatRef;
use faer::{MatMut, Par};
use std::time::Instant;

#[cfg(test)]
mod reference;

/// `K − σM` on the union pattern of `K` and `M`, with its symbolic
/// analysis: made once ([`Pencil::try_new`]), factored at any number of
/// shifts ([`Pencil::factor`]) and counted ([`Pencil::negative_pivots`]).
///
/// It holds the lower-triangle values of `K` and `M` (in the factor's
/// order), the elimination tree and the scatter map of the entries into the
/// factor; no factor.
pub struct Pencil {
    /// Lower-triangle values of `K` and `M` in the tree's order
    /// ([`Entries::gather`]).
    k_tree: Vec<f64>,
    m_tree: Vec<f64>,
    /// The union pattern and values in their original order (the reference
    /// factorisation of the tests).
    #[cfg(test)]
    original: Union,
    /// faer's analysis of the whole pattern, when the structure comes from it
    /// (`Pencil::with_faer_analysis`: faer's numeric factorisation and solve
    /// are the references of the tests).
    #[cfg(test)]
    faer: Option<SymbolicCholesky<usize>>,
    /// Elimination tree and scatter map for the tree-parallel numeric
    /// factorisation (`supernodal`).
    tree: Tree,
    n: usize,
    /// The fill-reducing ordering used (never `Auto`).
    ordering: FillOrdering,
    /// Seconds spent on the pattern union and symbolic analysis.
    seconds: f64,
}

/// A numeric factorisation `P (K − σM) Pᵀ = L Lᵀ` or `L D Lᵀ` on the
/// structure of its [`Pencil`], which it borrows: solves with any number of
/// right-hand sides ([`Factor::solve_in_place`]) and its inertia
/// ([`Factor::negative_pivots`]).
pub struct Factor<'a> {
    pencil: &'a Pencil,
    values: Vec<f64>,
    kind: FactorKind,
    shift: f64,
    seconds: f64,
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
    /// The union pattern of `K` and `M` and its symbolic analysis with the
    /// fill-reducing ordering `ordering` (CHOLMOD's `analyze`). Only the
    /// lower triangles (`i ≥ j`) of `K` and `M` are read; duplicate entries
    /// are summed. Fails on matrices that are not square of one size, on
    /// an empty pattern, on a non-finite value in the lower triangles, and
    /// when the ordering cannot be made ([`SparseError::Analysis`]).
    pub fn try_new(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        ordering: FillOrdering,
    ) -> Result<Self, SparseError> {
        Self::build(k, m, ordering, Analysis::Quotient)
    }

    /// [`Pencil::try_new`] (automatic) with the structure of faer's
    /// analysis of the whole pattern, kept for faer's own factorisation.
    #[cfg(test)]
    pub(crate) fn with_faer_analysis(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
    ) -> Result<Self, SparseError> {
        Self::build(k, m, FillOrdering::Auto, Analysis::Faer)
    }

    fn build(
        k: SparseColMatRef<'_, usize, f64>,
        m: SparseColMatRef<'_, usize, f64>,
        choice: FillOrdering,
        analysis: Analysis,
    ) -> Result<Self, SparseError> {
        let start = Instant::now();
        let n = square_pair(k, m)?;
        let union = lower_union(k, m)?;
        let Union {
            col_ptr, row_idx, ..
        } = &union;
        let ord = ordering::select(n, col_ptr, row_idx, choice)?;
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
                Analysis::Faer => faer_analysis(col_ptr, row_idx, &ord.perm),
            },
            || {
                let entries = Entries::new(&perm_inv, col_ptr, row_idx);
                let k_tree = entries.gather(&union.k_val);
                let m_tree = entries.gather(&union.m_val);
                (entries, k_tree, m_tree)
            },
        );
        #[cfg_attr(not(test), allow(clippy::let_unit_value, unused_variables))]
        let (structure, faer) = analysed.map_err(SparseError::Analysis)?;
        let tree = Tree::new(structure, entries).map_err(SparseError::Analysis)?;
        Ok(Self {
            k_tree,
            m_tree,
            #[cfg(test)]
            original: union,
            #[cfg(test)]
            faer,
            tree,
            n,
            ordering: ord.used,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// The order `n` of `K − σM`.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The fill-reducing ordering used (never [`FillOrdering::Auto`]).
    pub fn ordering(&self) -> FillOrdering {
        self.ordering
    }

    /// Stored entries of the factor `L` (dense diagonal blocks of the
    /// supernodes included): `8 ×` that many bytes per factor.
    pub fn factor_nnz(&self) -> usize {
        self.tree.len_val()
    }

    /// Seconds spent on the pattern union and the symbolic analysis.
    pub fn seconds(&self) -> f64 {
        self.seconds
    }

    /// The numeric factorisation of `K − σM` (σ = `shift`) of kind `kind` on
    /// the symbolic structure (CHOLMOD's `factorize`): tree-parallel on the
    /// threads of `par` (see the module documentation of
    /// [`crate::sparse`] for its determinism). Fails on a non-finite
    /// shift, on a non-positive pivot of `LLᵀ`
    /// ([`SparseError::NotPositiveDefinite`]) and on a zero pivot of `LDLᵀ`
    /// ([`SparseError::ZeroPivot`]).
    pub fn factor(
        &self,
        shift: f64,
        kind: FactorKind,
        par: Par,
    ) -> Result<Factor<'_>, SparseError> {
        finite_shift(shift)?;
        let start = Instant::now();
        let values = self
            .tree
            .factor(&self.k_tree, &self.m_tree, shift, kind, par)
            .map_err(|f| f.at(shift))?;
        Ok(Factor {
            pencil: self,
            values,
            kind,
            shift,
            seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// `ν(σ)`: the number of negative pivots of the `LDLᵀ` of `K − σM`, i.e.
    /// its number of negative eigenvalues, counted without keeping the
    /// factor (multifrontal: the memory of the update matrices of the tree,
    /// a fraction of the factor's, see [`Pencil::negative_pivots_memory`]).
    /// Fails on a non-finite shift and on an exactly zero pivot
    /// ([`SparseError::ZeroPivot`]).
    pub fn negative_pivots(&self, shift: f64, par: Par) -> Result<usize, SparseError> {
        finite_shift(shift)?;
        self.tree
            .negatives(&self.k_tree, &self.m_tree, shift, par)
            .map_err(|f| f.at(shift))
    }

    /// The memory (bytes) of [`Pencil::negative_pivots`] on `threads`
    /// threads: exact on one, an estimate on more.
    pub fn negative_pivots_memory(&self, threads: usize) -> f64 {
        self.tree.negatives_memory(threads)
    }

    /// [`Pencil::negative_pivots`] with subtrees below `task_flops` as one
    /// task, and the peak of its memory (bytes).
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
}

impl Factor<'_> {
    /// [`FactorKind::Llt`] or [`FactorKind::Ldlt`].
    pub fn kind(&self) -> FactorKind {
        self.kind
    }

    /// The shift σ of `K − σM`.
    pub fn shift(&self) -> f64 {
        self.shift
    }

    /// Seconds spent in the numeric factorisation.
    pub fn seconds(&self) -> f64 {
        self.seconds
    }

    /// `X ← (K − σM)⁻¹ X` for a block of right-hand sides (CHOLMOD's
    /// `solve`): tree-parallel supernodal solves, at most 32 columns per
    /// pass, the same bits on any number of threads.
    ///
    /// # Panics
    /// If `x` does not have [`Pencil::dim`] rows
    /// ([`Factor::try_solve_in_place`] returns an error instead).
    pub fn solve_in_place(&self, x: MatMut<'_, f64>, par: Par) {
        assert_eq!(
            x.nrows(),
            self.pencil.n,
            "the right-hand sides must have as many rows as K − σM"
        );
        self.pencil
            .tree
            .solve_in_place(&self.values, self.kind, x, par);
    }

    /// [`Factor::solve_in_place`], with [`SparseError::Dimension`] for
    /// right-hand sides of the wrong height.
    pub fn try_solve_in_place(&self, x: MatMut<'_, f64>, par: Par) -> Result<(), SparseError> {
        if x.nrows() != self.pencil.n {
            return Err(SparseError::Dimension(format!(
                "K − σM is {0} × {0}, the right-hand sides have {1} rows",
                self.pencil.n,
                x.nrows()
            )));
        }
        self.solve_in_place(x, par);
        Ok(())
    }

    /// The inertia count of the factor: the number of negative entries of
    /// `D` of an `LDLᵀ` (= negative eigenvalues of `K − σM`, Sylvester), 0
    /// for an `LLᵀ`.
    pub fn negative_pivots(&self) -> usize {
        match self.kind {
            FactorKind::Llt => 0,
            FactorKind::Ldlt => self.pencil.tree.negative_pivots(&self.values),
        }
    }

    #[cfg(test)]
    pub(crate) fn values(&self) -> &[f64] {
        &self.values
    }
}

/// The order of `K` and `M`, square of one size and not empty.
fn square_pair(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
) -> Result<usize, SparseError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != n || m.ncols() != n {
        return Err(SparseError::Dimension(format!(
            "K is {} × {} and M is {} × {}: both must be square of the same size",
            k.nrows(),
            k.ncols(),
            m.nrows(),
            m.ncols()
        )));
    }
    if n == 0 {
        return Err(SparseError::Dimension("K and M have no rows".into()));
    }
    Ok(n)
}

fn finite_shift(shift: f64) -> Result<(), SparseError> {
    if shift.is_finite() {
        Ok(())
    } else {
        Err(SparseError::InvalidShift { shift })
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
        let p = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
        for sigma in [0.01, 0.5, 1.01, 2.5, 3.9] {
            let f = p.factor(sigma, FactorKind::Ldlt, Par::Seq).unwrap();
            let exact = (1..=n)
                .filter(|&k| {
                    2.0 - 2.0 * (k as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos() < sigma
                })
                .count();
            assert_eq!(f.negative_pivots(), exact, "sigma {sigma}");
            assert_eq!(
                p.negative_pivots(sigma, Par::Seq).unwrap(),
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
