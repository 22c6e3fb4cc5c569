//! True residuals of candidate modes, and their rounding floors.
//!
//! For an approximate eigenpair `(λ, x)` (λ the Rayleigh quotient):
//!
//! ```text
//! ρ = ‖Kx − λMx‖₂ / max(‖Kx‖₂, λ_e ‖Mx‖₂),
//! ρ_floor = ε ‖ |K||x| + |λ| |M||x| ‖₂ / max(‖Kx‖₂, λ_e ‖Mx‖₂).
//! ```
//!
//! `λ_e` is the first elastic eigenvalue among the candidates, so rigid modes
//! (`Kx ≈ 0`) are measured against the scale of the elastic spectrum.
//! `ρ_floor` bounds the rounding error of computing `Kx − λMx` itself
//! (`|K||x|` is accumulated in the same pass as `Kx`): for the lowest modes of
//! a fine mesh of a slender part it is `≈ ε λ_d / λ ~ 1e-8`, and no vector
//! can have a smaller computed residual. A pair is accepted when
//! `ρ ≤ max(tol, 10 ρ_floor)`.

use super::classify_rigid;
use super::lanczos::{Config, Counters};
use super::ops::{col_norms, sym_spmm_abs};
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatRef};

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
    /// Whether mode `i` is accepted: `ρ ≤ max(tol, 10 · floor)`.
    pub(crate) fn accepted(&self, i: usize, tol: f64) -> bool {
        self.residuals[i] <= tol.max(10.0 * self.floors[i])
    }
}

/// Rayleigh quotients, true relative residuals and their rounding floors.
pub(crate) fn true_residuals(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    cfg: &Config,
    c: &mut Counters,
) -> Residuals {
    let n = x.nrows();
    let cols = x.ncols();
    let mut kx = Mat::zeros(n, cols);
    let mut mx = Mat::zeros(n, cols);
    let mut kx_abs = Mat::zeros(n, cols);
    let mut mx_abs = Mat::zeros(n, cols);
    sym_spmm_abs(k, x, kx.as_mut(), kx_abs.as_mut());
    sym_spmm_abs(m, x, mx.as_mut(), mx_abs.as_mut());
    c.spmm_columns += 2 * cols;
    let xkx = diag_dots(x, kx.as_ref());
    let xmx = diag_dots(x, mx.as_ref());
    let lambda: Vec<f64> = (0..cols).map(|j| xkx[j] / xmx[j]).collect();
    let (_, lambda_e) = classify_rigid(&lambda, cfg.lambda_diag, cfg.rigid_tolerance);
    let lambda_e = lambda_e.unwrap_or(super::AUTO_SHIFT_FRACTION * cfg.lambda_diag);
    let kn = col_norms(kx.as_ref());
    let mn = col_norms(mx.as_ref());
    for (j, &l) in lambda.iter().enumerate() {
        let mut col = kx.as_mut().col_mut(j);
        let mut abs = kx_abs.as_mut().col_mut(j);
        let (mc, ma) = (mx.col(j), mx_abs.col(j));
        for i in 0..n {
            col[i] -= l * mc[i];
            abs[i] += l.abs() * ma[i];
        }
    }
    let rn = col_norms(kx.as_ref());
    let an = col_norms(kx_abs.as_ref());
    let denom: Vec<f64> = (0..cols)
        .map(|j| kn[j].max(lambda_e * mn[j]).max(f64::MIN_POSITIVE))
        .collect();
    Residuals {
        lambda,
        residuals: (0..cols).map(|j| rn[j] / denom[j]).collect(),
        floors: (0..cols).map(|j| f64::EPSILON * an[j] / denom[j]).collect(),
    }
}

/// `xⱼᵀ yⱼ` for every column.
pub(crate) fn diag_dots(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Vec<f64> {
    (0..x.ncols())
        .map(|j| {
            let (a, b) = (x.col(j), y.col(j));
            let mut s = 0.0;
            for i in 0..x.nrows() {
                s += a[i] * b[i];
            }
            s
        })
        .collect()
}
