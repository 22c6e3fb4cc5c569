//! What a solve returns: the modes, their residuals and rigid flags, the
//! Sturm verdict and the solve's counters and timings.

use super::sturm::SturmCheck;
use crate::sparse::FillOrdering;
use faer::Mat;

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

/// `f = √max(λ, 0) / 2π` (Hz) for `λ = ω²`.
pub fn frequency_hz(lambda: f64) -> f64 {
    lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// `λ = (2π f)²` for a frequency in Hz.
pub fn eigenvalue_of_hz(f: f64) -> f64 {
    (2.0 * std::f64::consts::PI * f).powi(2)
}
