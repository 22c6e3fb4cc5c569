//! The sparse direct solver: fill-reducing ordering, symbolic analysis,
//! numeric `LLᵀ` / `LDLᵀ` of the shifted pencil `K − σM`, solves with many
//! right-hand sides, and its inertia.
//!
//! Analyse a pattern once, factor it at any number of shifts, solve, count
//! (CHOLMOD's analyse / factorize / solve):
//!
//! ```
//! use faer::sparse::{SparseColMat, Triplet};
//! use faer::{Mat, Par};
//! use ffr_reduce::sparse::{FactorKind, FillOrdering, Pencil};
//!
//! // K = tridiag(−1, 2, −1) (eigenvalues 2 − 2 cos(kπ/(n+1))), M = I.
//! let n = 50;
//! let mut k = Vec::new();
//! for i in 0..n {
//!     k.push(Triplet::new(i, i, 2.0));
//!     if i + 1 < n {
//!         k.push(Triplet::new(i, i + 1, -1.0));
//!         k.push(Triplet::new(i + 1, i, -1.0));
//!     }
//! }
//! let k = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &k).unwrap();
//! let m = SparseColMat::<usize, f64>::try_new_from_triplets(
//!     n,
//!     n,
//!     &(0..n).map(|i| Triplet::new(i, i, 1.0)).collect::<Vec<_>>(),
//! )
//! .unwrap();
//!
//! let pencil = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto)?;
//! // K − σM at σ = 0 is K: solve K X = B for three right-hand sides.
//! let factor = pencil.factor(0.0, FactorKind::Llt, Par::Seq)?;
//! let b = Mat::from_fn(n, 3, |i, j| (i + j) as f64);
//! let mut x = b.clone();
//! factor.try_solve_in_place(x.as_mut(), Par::Seq)?;
//! assert!((&k * &x - &b).norm_max() < 1e-10 * b.norm_max());
//! // Eigenvalues below σ = 0.5: cos(kπ/51) > 0.75, k ≤ 11.
//! assert_eq!(pencil.negative_pivots(0.5, Par::Seq)?, 11);
//! # Ok::<(), ffr_reduce::sparse::SparseError>(())
//! ```
//!
//! # What is factored
//!
//! `K` and `M` are symmetric `n × n`; only their **lower triangles**
//! (`i ≥ j`) are read (storing both triangles, as assembled, or the lower one
//! alone is the same; duplicate entries are summed). The pattern of
//! `A(σ) = K − σM` is the union of the two patterns, so one analysis
//! ([`Pencil::try_new`]) serves every shift; its values are formed on the fly
//! from those of `K` and `M`. With the fill-reducing permutation `P`,
//!
//! ```text
//! P (K − σM) Pᵀ = L Lᵀ        (FactorKind::Llt: A(σ) positive definite)
//! P (K − σM) Pᵀ = L D Lᵀ      (FactorKind::Ldlt: L unit lower, D diagonal,
//!                               no pivoting: any A(σ) with nonzero leading
//!                               minors in the order P)
//! ```
//!
//! and [`Factor::solve_in_place`] computes `X ← A(σ)⁻¹ X = Pᵀ L⁻ᵀ D⁻¹ L⁻¹ P X`
//! for a block of right-hand sides, reading `L` once per pass of up to 32
//! columns.
//!
//! # Ordering
//!
//! Columns with identical patterns (the three DOFs of a node) are merged
//! into supervariables; the quotient graph is ordered by approximate minimum
//! degree or by nested dissection with multilevel vertex separators, and
//! [`FillOrdering::Auto`] keeps the order with fewer factorisation flops
//! `Σ_j c_j²` (AMD alone below 5000 supervariables). The symbolic structure
//! (elimination tree, relaxed supernodes) is faer's analysis of the quotient
//! graph, expanded to the columns.
//!
//! # Numeric factorisation and solves
//!
//! Supernodal, left-looking, with faer's dense kernels; disjoint subtrees of
//! the elimination tree are factored in parallel on the threads of the
//! given [`faer::Par`]. The solves are multifrontal up the tree and back
//! down, subtrees in parallel too.
//!
//! # Inertia
//!
//! `LDLᵀ` without pivoting is a congruence, so by Sylvester's law of inertia
//!
//! ```text
//! ν(σ) = #{ i : D_ii < 0 } = #{ negative eigenvalues of K − σM },
//! ```
//!
//! which for `M` positive definite is the number of eigenvalues `λ < σ` of
//! `K x = λ M x`. [`Pencil::negative_pivots`] counts it with a multifrontal
//! `LDLᵀ` that keeps no factor (the update matrices of the tree only: on
//! the 122k-DOF benchmark beam 84 MB against 550 MB for the factor);
//! [`Factor::negative_pivots`] reads it off a stored `LDLᵀ`.
//!
//! # Determinism
//!
//! The same input and thread count give the same bits. The arithmetic of
//! each supernode is fixed (its descendants and children in ascending
//! order, its dense kernels on one thread), so the factor and the count do
//! not depend on the schedule or on the number of threads, except in the
//! few largest supernodes near the root (the top separators of a nested
//! dissection: dense operations over `2·10⁸` flops), where no tree
//! parallelism is left and faer's threaded dense kernels run on the
//! threads of `par`. The tests check bit-identical factors on 1–3 threads;
//! on the 122k-DOF benchmark beam, whose top supernodes use the threaded
//! kernels, the factor is bit-identical on one and two threads. The solves
//! run every dense kernel on one thread: the same bits on any number of
//! threads for a given factor.

mod error;
mod factor;
mod kernels;
mod kind;
mod ordering;
mod product;
mod supernodal;
mod union;

pub use error::SparseError;
pub use factor::{Factor, Pencil};
pub use kind::FactorKind;
pub use ordering::FillOrdering;

pub(crate) use kernels::mul_add_nn;
pub(crate) use product::{sym_spmm, sym_spmm_abs};

use faer::sparse::SparseColMatRef;
use faer::{MatMut, Par};

/// `X = K⁻¹ B` in place (`B` overwritten) for a symmetric positive definite
/// `K` (lower triangle read): the analysis with the automatic ordering, one
/// `LLᵀ` and the solve, for a caller that factors `K` only once. Fails with
/// [`SparseError::NotPositiveDefinite`] (σ = 0) unless `K` is positive
/// definite, and with [`SparseError::Dimension`] unless `K` is square with
/// as many rows as `B`.
pub fn solve_spd(
    k: SparseColMatRef<'_, usize, f64>,
    rhs: MatMut<'_, f64>,
    par: Par,
) -> Result<(), SparseError> {
    if rhs.nrows() != k.nrows() || k.nrows() != k.ncols() {
        return Err(SparseError::Dimension(format!(
            "K is {} × {}, the right-hand sides have {} rows",
            k.nrows(),
            k.ncols(),
            rhs.nrows()
        )));
    }
    // The pencil K − σK at σ = 0 is K itself (the second matrix only adds
    // its pattern, which is K's).
    let pencil = Pencil::try_new(k, k, FillOrdering::Auto)?;
    pencil
        .factor(0.0, FactorKind::Llt, par)?
        .try_solve_in_place(rhs, par)
}

/// `ν(σ)`: the number of negative eigenvalues of `K − σM` (for `M` positive
/// definite, of eigenvalues `λ < σ` of `K x = λ M x`), by the analysis with
/// the automatic ordering and the multifrontal count of
/// [`Pencil::negative_pivots`]. Fails with [`SparseError::ZeroPivot`] when
/// σ is (numerically) an eigenvalue.
pub fn negative_pivots(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    shift: f64,
    par: Par,
) -> Result<usize, SparseError> {
    Pencil::try_new(k, m, FillOrdering::Auto)?.negative_pivots(shift, par)
}
