//! Lowest modes of the generalised symmetric problem `K φ = λ M φ`.
//!
//! Our own shift-invert **block Lanczos** on the sparse factorisations of
//! [`crate::sparse`] — no ARPACK, no dense solver for large problems (see
//! `DESIGN.md`, "Eigen solver (arpack-free)").
//!
//! # Method
//!
//! 1. **Pencil.** `A(σ) = K − σM` on the union of the two patterns, lower
//!    triangle; one symbolic analysis (nested dissection or AMD on the
//!    compressed node graph; faer's supernodal structure) reused for every
//!    shift ([`crate::sparse::Pencil`]). The numeric `LLᵀ` / `LDLᵀ` and the
//!    triangular solves run the subtrees of the elimination tree in parallel,
//!    with results that do not depend on the thread count.
//! 2. **Shift.** Unless given, `σ = −ε λ_d` with `λ_d = median_i K_ii/M_ii`
//!    and `ε =` [`AUTO_SHIFT_FRACTION`]. `λ_d` is of the order of the top of
//!    the spectrum (`c²/h²` for an FE mesh of size `h`); the first elastic
//!    eigenvalue of a part is `λ_e ≈ (h/L)²(t/L)² λ_d` up to constants, from
//!    `~1e-2 λ_d` (coarse, compact) down to `~1e-9 λ_d` (fine, slender). A
//!    small `ε` keeps `|σ| ≪ λ_e` — the low modes stay well separated after
//!    the transformation `θ = 1/(λ − σ)` — and σ < 0 makes
//!    `A(σ) = K + |σ|M` SPD even when `K` is singular (free-free: 6 rigid
//!    modes per connected part), so the supernodal `LLᵀ` is used. No second
//!    factorisation is needed when `|σ|` turns out tiny compared with `λ_e`:
//!    the one accuracy hazard of that case, rounding of the θ_r-amplified
//!    rigid components polluting the elastic directions, is removed by locking
//!    the rigid modes after two expansions and restarting the elastic search
//!    from a block orthogonal to them ("purification", `lanczos.rs`).
//! 3. **Lanczos.** `T = A⁻¹M`, block size `b` (default
//!    [`DEFAULT_BLOCK_SIZE`], enlarged to `6 ×` the number of connected parts
//!    up to [`MAX_RIGID_BLOCK`]), M-inner product, full reorthogonalisation
//!    (block classical Gram–Schmidt twice against the stored `M V`, one
//!    sparse product with `M` per block), a basis of up to `≈ 5 nev` columns
//!    with Rayleigh–Ritz after every block once it holds `nev + b`, thick
//!    restart and locking when it is full, dense self-adjoint QR for the
//!    projected matrix (`lanczos.rs`, `block.rs`). Known rigid-body modes
//!    ([`EigenOptions::rigid_modes`], [`rigid_body_modes`]) are locked in
//!    the basis before the first block (`deflate.rs`): on the free 122k-DOF
//!    beam 12 block solves instead of 14 and no residual correction.
//! 4. **Acceptance** on the true residual of each pair,
//!    `ρ = ‖Kφ − λMφ‖₂ / max(‖Kφ‖₂, λ_e‖Mφ‖₂) ≤ tol` of the purified Ritz
//!    vector `x + V_next B y / θ` (free from the basis; its residual is
//!    close to the Lanczos estimate), evaluated with
//!    compensated arithmetic where the plain evaluation's rounding level
//!    `ρ_floor` (reported in [`EigenSolution::residual_floors`]) is not small
//!    against `tol`; pairs the iteration no longer improves get one residual
//!    correction `φ ← φ − A⁻¹(Kφ − λMφ)` (`residual.rs`). A pair left above
//!    `tol` but below `ρ_floor` (the residual of rounding φ to double
//!    precision) is accepted with a warning in [`EigenStats::warnings`].
//!    Eigenvalues are the Rayleigh quotients `φᵀKφ / φᵀMφ`.
//! 5. **Rigid modes** are those with `|λ| ≤ max(τ_abs λ_d, τ_rel λ_e)`
//!    ([`classify_rigid`]).
//! 6. **Sturm check** ([`sturm`]): `LDLᵀ` of `K − σ'M` with σ' just above the
//!    last returned eigenvalue; the number of negative pivots is the number
//!    of eigenvalues below σ' and must equal the number returned below σ'.
//!    As soon as the wanted Ritz values are accurate (estimates ≤ 1e-2, λ to
//!    ≲ 1e-4) σ' is predicted and the `LDLᵀ` runs in a thread pool of its
//!    own during the last Lanczos cycles, which share the cores with it (when
//!    it fits: it keeps no factor, only the update matrices of a
//!    multifrontal sweep); it is redone at the final σ' only if the
//!    prediction does not prove the result. With a cutoff
//!    `λ_max` the count at `λ_max` is made first, fixes the number of wanted
//!    modes and is reused as the check.
//!
//! # Why a block method, and why `b = 8`
//!
//! The cost is dominated by the triangular solves with the factor `L`. One
//! right-hand side is memory-bound (`L`, tens of millions of entries, is
//! streamed from memory for each solve); a block of `b` columns streams `L`
//! once and runs the supernodal kernels as BLAS-3. On the 122k-DOF tet10
//! beam (nnz(L) = 8·10⁷, one core) a solve costs 0.13 s for b = 1, 0.19 s for
//! b = 4, 0.26 s for b = 8 and ≈ 0.3 s for b = 16: 4× less per column at
//! b = 8 than at b = 1. Larger blocks need more columns for the same modes
//! (20 modes to 1e-8: 108 columns at b = 4, 120 at b = 8, 168 at b = 12, 192
//! at b = 16) and more Gram–Schmidt work per column; the whole eigen phase
//! took 9.4, 9.05, 10.0 and 10.3 s. Eight columns also fill one cache line
//! of `f64` per row in the sparse products and hold the 6-fold rigid-body
//! eigenvalue of a free part and the 2–3-fold multiplicities of symmetric
//! parts in one block (a block Krylov space holds at most `b` copies of an
//! eigenvalue).
//! These figures are from an earlier solver (faer's sequential solve). With
//! the tree-parallel solves of [`crate::sparse`] the eigen phase took 6.0, 6.4
//! and 6.9 s at b = 8, 12 and 16 (89, 121 and 145 columns); with the
//! multifrontal forward pass (0.095 s per 8-column solve instead of 0.135 s)
//! the whole `eigen_bench` run took 5.7–6.0, 6.6–6.9 and 7.3–8.0 s, so
//! `b = 8` stays.
//!
//! The results are deterministic for a given input and thread count: seeded
//! start blocks, fixed-order reductions, the deterministic factorisations of
//! [`crate::sparse`].
//!
//! # Files
//!
//! Each file uses only files further down this list: `driver.rs` (the steps
//! of a solve), `shift.rs` (shift, factorisation, Lanczos or the dense
//! solve), `verdict.rs` (Sturm verdict), `plan.rs` (block size and
//! configuration), `lanczos.rs` (the iteration), `ritz.rs` (Rayleigh–Ritz,
//! purified Ritz vectors), `block.rs` (the basis and its block operations),
//! `dense.rs`, `residual.rs` (true residuals, residual correction),
//! `config.rs` (what the iteration is told and counts), `solution.rs`,
//! `sturm.rs`, `input.rs` (checks, `λ_d`), `deflate.rs` (known rigid modes),
//! `options.rs`, `ops.rs` (dense block products), then the leaves `pairs.rs`,
//! `progress.rs`, `rigid.rs`, `sym_eig.rs`, `error.rs`; below them all, the
//! direct solver [`crate::sparse`], reached only through its public API.
//! `constraints.rs` stands alone.

mod block;
mod config;
mod constraints;
mod deflate;
mod dense;
mod driver;
mod error;
mod input;
pub(crate) mod lanczos;
mod ops;
mod options;
mod pairs;
mod plan;
mod progress;
mod residual;
mod rigid;
mod ritz;
mod shift;
mod solution;
pub mod sturm;
mod sym_eig;
mod verdict;

pub use crate::sparse::FillOrdering;
pub use constraints::{expand, restrict, ConstraintError};
pub use deflate::rigid_body_modes;
pub use error::EigenError;
pub use options::{
    EigenOptions, AUTO_SHIFT_FRACTION, DEFAULT_BLOCK_SIZE, DENSE_LIMIT, MAX_RIGID_BLOCK,
};
pub use progress::Progress;
pub use rigid::{classify_rigid, RIGID_ABSOLUTE};
pub use solution::{eigenvalue_of_hz, frequency_hz, EigenSolution, EigenStats};
pub use sturm::{sturm_check, SturmCheck};

use faer::sparse::SparseColMatRef;
use faer::MatMut;

/// Computes the lowest modes of `K φ = λ M φ`.
///
/// `K` and `M` are symmetric with **both triangles stored** (the factorisation
/// reads the lower triangles of `K − σM`, the products use the full storage);
/// `M` must be positive definite and `K` positive semi-definite.
///
/// Returns the modes sorted by eigenvalue, M-orthonormal, with their true
/// residuals, rigid flags, the Sturm verdict and statistics. Progress is
/// reported through `progress`; nothing is printed.
pub fn solve(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    options: &EigenOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<EigenSolution, EigenError> {
    driver::solve(k, m, options, None, progress)
}

/// [`solve`], and with the same factorisation also `K⁻¹ B` for a block of
/// right-hand sides `B` (overwritten in place), so that a caller that needs
/// both the modes and static solutions of `K` (Craig–Bampton's constraint
/// modes `Ψ = −K_ii⁻¹ K_ib` beside the fixed-interface modes of `K_ii`)
/// factorises once.
///
/// The shift must be given as `Some(0.0)` (σ = 0, so that `K − σM = K`), and
/// `K` must be positive definite. Returns `true` in the flag when `rhs` was
/// solved; `false` (rhs untouched) when no sparse factorisation of `K` was
/// made: the dense solver path of small problems, or an `LDLᵀ` because `K`
/// is not positive definite. The caller then solves by other means (e.g.
/// [`crate::sparse::solve_spd`]).
pub fn solve_with_rhs(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    options: &EigenOptions,
    rhs: MatMut<'_, f64>,
    progress: &mut dyn FnMut(Progress),
) -> Result<(EigenSolution, bool), EigenError> {
    if options.shift != Some(0.0) {
        return Err(EigenError::InvalidOption(
            "solve_with_rhs needs the shift σ = 0 (options.shift = Some(0.0))".into(),
        ));
    }
    if rhs.nrows() != k.nrows() {
        return Err(EigenError::InvalidOption(format!(
            "solve_with_rhs: the right-hand sides have {} rows, K has {}",
            rhs.nrows(),
            k.nrows()
        )));
    }
    let mut solved = false;
    let sol = driver::solve(k, m, options, Some((rhs, &mut solved)), progress)?;
    Ok((sol, solved))
}
