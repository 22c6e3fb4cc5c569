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

mod block;
mod constraints;
mod deflate;
mod dense;
mod driver;
pub(crate) mod lanczos;
mod ops;
mod residual;
mod ritz;
pub mod sturm;

pub use crate::sparse::FillOrdering;
pub use constraints::{expand, restrict, ConstraintError};
pub use deflate::rigid_body_modes;
pub use sturm::{sturm_check, SturmCheck};

pub(crate) use driver::{diag, validate};
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatMut};

/// Default block size (see the module documentation).
pub const DEFAULT_BLOCK_SIZE: usize = 8;
/// `ε` of the automatic shift `σ = −ε λ_d`.
pub const AUTO_SHIFT_FRACTION: f64 = 1e-9;
/// `τ_abs`: `|λ| ≤ τ_abs λ_d` is zero at double precision for any FE mesh.
pub const RIGID_ABSOLUTE: f64 = 1e-12;
/// Largest block size chosen automatically to hold the rigid modes.
pub const MAX_RIGID_BLOCK: usize = 24;
/// Problems with at most this many DOFs fall back to a dense solve when the
/// Krylov basis would not fit (`nev` close to `n`).
pub const DENSE_LIMIT: usize = 3000;

/// What to compute and how.
#[derive(Clone, Debug)]
pub struct EigenOptions {
    /// Number of modes wanted (elastic modes only if `exclude_rigid`).
    /// `0` with `max_eigenvalue` set means "all modes below the cutoff".
    /// With both set, `count` is an upper bound.
    pub count: usize,
    /// Cutoff `λ_max = (2π f_max)²`: only modes with `λ ≤ λ_max`.
    pub max_eigenvalue: Option<f64>,
    /// Fixed shift σ. `None`: automatic, below the spectrum. An interior
    /// shift (`K − σM` indefinite) uses `LDLᵀ` and returns the modes nearest σ.
    pub shift: Option<f64>,
    /// `count` counts elastic modes only; rigid modes are still returned, in
    /// front, flagged in [`EigenSolution::rigid`].
    pub exclude_rigid: bool,
    /// Acceptance threshold on the true relative residual (default 1e-8).
    pub tolerance: f64,
    /// Block size `b` (default [`DEFAULT_BLOCK_SIZE`]).
    pub block_size: usize,
    /// Maximum number of Lanczos cycles (thick restarts + 1).
    pub max_iterations: usize,
    /// Columns of the Lanczos basis before a thick restart. `None`:
    /// automatic, `≈ 5 ×` the wanted pairs (see `lanczos::preferred_basis`);
    /// never below `max(2 nev, nev + 3 b)`.
    pub max_basis: Option<usize>,
    /// Run the Sturm check (on by default).
    pub sturm_check: bool,
    /// `τ_rel`: rigid if `|λ| ≤ τ_rel λ_e` (default 1e-6).
    pub rigid_tolerance: f64,
    /// Seed of the random start block.
    pub seed: u64,
    /// Fill-reducing ordering of the sparse factorisations (default
    /// [`FillOrdering::Auto`]; the Sturm check always uses `Auto`).
    pub ordering: FillOrdering,
    /// Known modes of eigenvalue 0 (n × q, q ≤ n/2), e.g. the rigid-body
    /// modes of a free part ([`rigid_body_modes`]): M-orthonormalised,
    /// locked in the Lanczos basis from the start and returned flagged
    /// rigid, so that the iteration spends no work on them (`deflate.rs`).
    /// They must lie in the null space of `K` (Rayleigh quotients
    /// `≤ RIGID_ABSOLUTE · λ_d`), else [`EigenError::InvalidOption`].
    pub rigid_modes: Option<Mat<f64>>,
}

impl Default for EigenOptions {
    fn default() -> Self {
        Self {
            count: 10,
            max_eigenvalue: None,
            shift: None,
            exclude_rigid: false,
            tolerance: 1e-8,
            block_size: DEFAULT_BLOCK_SIZE,
            max_iterations: 100,
            max_basis: None,
            sturm_check: true,
            rigid_tolerance: 1e-6,
            seed: 0x5EED_F00D,
            ordering: FillOrdering::Auto,
            rigid_modes: None,
        }
    }
}

/// Counters and timings of one solve.
#[derive(Clone, Debug, Default)]
pub struct EigenStats {
    /// Shift σ of the Lanczos factorisation.
    pub shift: f64,
    /// `λ_d = median K_ii / M_ii`.
    pub lambda_diag: f64,
    pub block_size: usize,
    /// Stored entries of the factor `L`.
    pub factor_nnz: usize,
    /// Numeric factorisations (Lanczos, reshifts, Sturm counts).
    pub factorisations: usize,
    pub block_solves: usize,
    pub rhs_solved: usize,
    /// Columns multiplied by `K` or `M`.
    pub spmm_columns: usize,
    /// Rayleigh–Ritz cycles (restarts + 1).
    pub cycles: usize,
    /// Expansion steps that needed a second Gram–Schmidt pass.
    pub second_passes: usize,
    /// Blocks completed with random directions (invariant subspace reached).
    pub deflations: usize,
    /// Restarts that locked the rigid modes and discarded the rest (see
    /// the `lanczos` module).
    pub purifications: usize,
    /// Residual corrections of locked modes (see `residual::refine`).
    pub refinements: usize,
    pub symbolic_seconds: f64,
    /// Numeric factorisations for the Lanczos shift(s).
    pub factor_seconds: f64,
    /// Triangular solves.
    pub solve_seconds: f64,
    /// Orthogonalisation and M-products.
    pub ortho_seconds: f64,
    /// Of which: products with `M`, Gram–Schmidt passes, restarts.
    pub spmm_seconds: f64,
    pub gs_seconds: f64,
    pub restart_seconds: f64,
    /// Rayleigh–Ritz and true residuals.
    pub ritz_seconds: f64,
    /// Time the solve spent on the Sturm check outside the iteration: the
    /// cutoff count, the wait for a count running beside the iteration, and
    /// any count made after it.
    pub sturm_seconds: f64,
    /// Wall time of the Sturm counts themselves (`LDLᵀ` without a stored
    /// factor), wherever they ran: beside the iteration it shares the cores
    /// with it and is mostly not in [`EigenStats::sturm_seconds`].
    pub sturm_count_seconds: f64,
    pub total_seconds: f64,
    /// Solved with the dense fallback (tiny problems only).
    pub dense: bool,
    /// Fill-reducing ordering used by the factorisations (never `Auto`
    /// after a sparse solve).
    pub ordering: FillOrdering,
    /// Things the caller should know (e.g. the Sturm check could not be
    /// made); the solution is still valid.
    pub warnings: Vec<String>,
}

/// The modes found, sorted by eigenvalue.
#[derive(Clone, Debug)]
pub struct EigenSolution {
    /// `λ_i` (rad²/s²), ascending (Rayleigh quotients `φᵀKφ / φᵀMφ`).
    pub eigenvalues: Vec<f64>,
    /// `Φ` (n × m), `ΦᵀMΦ = I`; each column's largest entry is positive.
    pub modes: Mat<f64>,
    /// `‖Kφ − λMφ‖₂ / max(‖Kφ‖₂, λ_e‖Mφ‖₂)` per mode (compensated
    /// evaluation where `floor > 1e-2 · tolerance`); `≤ tolerance` unless
    /// [`EigenStats::warnings`] says otherwise.
    pub residuals: Vec<f64>,
    /// Rounding level of a plain double-precision evaluation of each
    /// residual, `ε ‖|K||φ| + |λ||M||φ|‖₂ / (same denominator)`, `≈ ε λ_d / λ`:
    /// it exceeds 1e-8 for the lowest modes of fine meshes of slender parts,
    /// where the residual is therefore evaluated with compensated
    /// arithmetic. A mode left above the tolerance but below its floor (the
    /// residual of rounding φ to double precision) is accepted with a
    /// warning.
    pub residual_floors: Vec<f64>,
    /// Rigid-body flags (`|λ| ≤ max(τ_abs λ_d, τ_rel λ_e)`).
    pub rigid: Vec<bool>,
    pub sturm: Option<SturmCheck>,
    pub stats: EigenStats,
}

impl EigenSolution {
    /// Number of rigid modes found.
    pub fn rigid_count(&self) -> usize {
        self.rigid.iter().filter(|&&r| r).count()
    }
    /// Frequencies `√max(λ,0) / 2π` in Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues.iter().map(|&l| frequency_hz(l)).collect()
    }
}

/// Progress reports (the solver prints nothing).
#[derive(Clone, Debug)]
pub enum Progress {
    /// Pattern union and symbolic analysis done.
    Analysed {
        dofs: usize,
        factor_nnz: usize,
        seconds: f64,
    },
    /// A numeric factorisation of `K − σM` done.
    Factorised {
        shift: f64,
        ldlt: bool,
        seconds: f64,
    },
    /// One Lanczos cycle: `converged` of `wanted` pass the residual estimate
    /// `‖T x − θ x‖_M / |θ|` ≤ tolerance.
    Iteration {
        cycle: usize,
        basis: usize,
        wanted: usize,
        converged: usize,
        worst_estimate: f64,
    },
    /// True residuals computed: `accepted` of `wanted` pass.
    Verified {
        cycle: usize,
        accepted: usize,
        wanted: usize,
        worst_residual: f64,
    },
    /// A Sturm count: `negatives` eigenvalues below `shift`.
    SturmCount { shift: f64, negatives: usize },
}

/// Errors of the eigen solver. None of them panics.
#[derive(Debug, thiserror::Error)]
pub enum EigenError {
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    #[error("{count} modes requested but the problem has only {n} degrees of freedom")]
    CountTooLarge { count: usize, n: usize },
    #[error("invalid option: {0}")]
    InvalidOption(String),
    #[error("{matrix} contains a non-finite value (column {column})")]
    NonFinite { matrix: &'static str, column: usize },
    #[error("M is not positive definite: diagonal entry {dof} is {value:e}")]
    MassNotPositive { dof: usize, value: f64 },
    #[error("K − σM is not positive definite at σ = {shift:e}; K must be positive semi-definite (check materials and element orientation) or give an explicit shift below the lowest eigenvalue")]
    NotPositiveDefinite { shift: f64 },
    #[error("factorisation of K − σM failed at σ = {shift:e}: {message}")]
    Factorisation { shift: f64, message: String },
    #[error("no convergence after {cycles} Lanczos cycles: {converged} of {wanted} modes converged, worst true residual {worst_residual:e}; increase max_iterations or the block size")]
    NoConvergence {
        cycles: usize,
        converged: usize,
        wanted: usize,
        worst_residual: f64,
    },
    #[error("Lanczos breakdown: {0}")]
    Breakdown(String),
    #[error(
        "too many modes for the problem size: the Krylov basis does not fit in n (use fewer modes)"
    )]
    Capacity,
    /// The direct solver failed where the eigen solver has nothing to add
    /// (the analysis of the pattern, an input it refuses).
    #[error(transparent)]
    Sparse(#[from] crate::sparse::SparseError),
}

/// `f = √max(λ, 0) / 2π` (Hz) for `λ = ω²`.
pub fn frequency_hz(lambda: f64) -> f64 {
    lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// `λ = (2π f)²` for a frequency in Hz.
pub fn eigenvalue_of_hz(f: f64) -> f64 {
    (2.0 * std::f64::consts::PI * f).powi(2)
}

/// Rigid-mode flags and the first elastic eigenvalue `λ_e`.
///
/// `λ_e = min { λ_i : λ_i > τ_abs λ_d }`; mode i is rigid iff
/// `|λ_i| ≤ max(τ_abs λ_d, τ_rel λ_e)`. A computed rigid eigenvalue is at
/// rounding level (`~ε_mach λ_d`) or, from a residual ρ, `~ρ² λ_e`; elastic
/// eigenvalues are `≥ τ_abs λ_d` for any mesh short of `L/h ~ 10⁶`.
pub fn classify_rigid(
    lambda: &[f64],
    lambda_diag: f64,
    rigid_tolerance: f64,
) -> (Vec<bool>, Option<f64>) {
    let floor = RIGID_ABSOLUTE * lambda_diag;
    let lambda_e = lambda
        .iter()
        .cloned()
        .filter(|&l| l > floor)
        .reduce(f64::min);
    let threshold = floor.max(lambda_e.map_or(0.0, |e| rigid_tolerance * e));
    (
        lambda.iter().map(|&l| l.abs() <= threshold).collect(),
        lambda_e,
    )
}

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
