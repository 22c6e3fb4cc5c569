//! Candidate eigenpairs: their Rayleigh quotients, true residuals and
//! rounding floors, and the converged pairs an iteration hands back.

use faer::Mat;

/// True residuals of candidate modes.
pub(crate) struct Residuals {
    /// Rayleigh quotients `xᵀKx / xᵀMx`.
    pub lambda: Vec<f64>,
    /// `‖Kx − λMx‖ / max(‖Kx‖, λ_e‖Mx‖)`.
    pub residuals: Vec<f64>,
    /// Rounding level of the same quantity,
    /// `ε ‖|K||x| + |λ||M||x|‖ / max(‖Kx‖, λ_e‖Mx‖)`: no vector can do better
    /// in double precision (≈ ε λ_d / λ for the lowest modes of fine meshes).
    pub floors: Vec<f64>,
}

impl Residuals {
    /// Whether mode `i` is accepted: `ρ ≤ tol`.
    pub(crate) fn accepted(&self, i: usize, tol: f64) -> bool {
        self.residuals[i] <= tol
    }

    /// How many of the first `wanted` modes are accepted at `tol`, and the
    /// worst residual of all.
    pub(crate) fn summary(&self, wanted: usize, tol: f64) -> (usize, f64) {
        let accepted = (0..wanted).filter(|&i| self.accepted(i, tol)).count();
        let worst = self.residuals.iter().cloned().fold(0.0, f64::max);
        (accepted, worst)
    }
}

/// Converged wanted pairs, in preference order.
pub(crate) struct Output {
    pub res: Residuals,
    pub vectors: Mat<f64>,
    /// Ritz value following the wanted ones (in preference order) and its
    /// estimated residual in T, when available.
    pub next: Option<(f64, f64)>,
    /// Set when pairs were accepted at the rounding level above the
    /// tolerance.
    pub warning: Option<String>,
}
