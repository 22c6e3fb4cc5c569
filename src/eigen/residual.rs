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
//! `ρ ≤ max(tol, 10 ρ_floor)` (100 ρ_floor once the iteration no longer
//! improves the pair).

use super::classify_rigid;
use super::factor::Factor;
use super::lanczos::{sym_eig, Config, Counters};
use super::ops::{col_norms, gram, mul, sym_spmm, sym_spmm_abs};
use super::EigenError;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatRef, Par, Side};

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
    /// Whether mode `i` is accepted: `ρ ≤ max(tol, 10 ρ_floor)`, or
    /// `ρ ≤ 100 ρ_floor` for a pair that the iteration no longer improves
    /// (`stalled`: its estimate is at rounding level). The vector itself
    /// carries the rounding of the solves that made it, a small multiple of
    /// `ρ_floor` (the backward error of the sparse Cholesky solve grows with
    /// the column counts of `L`).
    pub(crate) fn accepted(&self, i: usize, tol: f64, stalled: bool) -> bool {
        let factor = if stalled { 100.0 } else { 10.0 };
        self.residuals[i] <= tol.max(factor * self.floors[i])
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

/// Residual correction of the columns `which` of `x`, then Rayleigh–Ritz of
/// the pencil on `span(x)`; returns the new vectors (ascending λ) and their
/// residuals.
///
/// Locked vectors no longer improve in the Lanczos iteration. What limits
/// their true residual is the rounding of the early solves that produced
/// them, which lies mostly in high modes (`|δA W|` is rough). One correction
/// `x ← x − A⁻¹(Kx − λMx)` multiplies the error component along mode k by
/// `(λ − σ)/(λ_k − σ)`: it removes the high-mode part and leaves the
/// near-by modes (which the Krylov space resolved) as they are. The
/// Rayleigh–Ritz step `XᵀKX y = λ XᵀMX y` restores M-orthonormality.
#[allow(clippy::too_many_arguments)]
pub(crate) fn refine(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    factor: &Factor<'_>,
    x: &Mat<f64>,
    res: &Residuals,
    which: &[usize],
    cfg: &Config,
    c: &mut Counters,
) -> Result<(Mat<f64>, Residuals), EigenError> {
    let n = x.nrows();
    let q = which.len();
    let mut xs = Mat::zeros(n, q);
    for (col, &i) in which.iter().enumerate() {
        xs.col_mut(col).copy_from(x.col(i));
    }
    let mut r = Mat::zeros(n, q);
    let mut mx = Mat::zeros(n, q);
    sym_spmm(k, xs.as_ref(), r.as_mut());
    sym_spmm(m, xs.as_ref(), mx.as_mut());
    c.spmm_columns += 2 * q;
    for (col, &i) in which.iter().enumerate() {
        let l = res.lambda[i];
        let mut rc = r.as_mut().col_mut(col);
        let mc = mx.col(col);
        for row in 0..n {
            rc[row] -= l * mc[row];
        }
    }
    factor.solve_in_place(r.as_mut(), cfg.par);
    c.block_solves += 1;
    c.rhs_solved += q;
    let mut x = x.clone();
    for (col, &i) in which.iter().enumerate() {
        let mut xc = x.as_mut().col_mut(i);
        let rc = r.col(col);
        for row in 0..n {
            xc[row] -= rc[row];
        }
    }
    // Rayleigh–Ritz on span(x).
    let cols = x.ncols();
    let mut kx = Mat::zeros(n, cols);
    let mut mxa = Mat::zeros(n, cols);
    sym_spmm(k, x.as_ref(), kx.as_mut());
    sym_spmm(m, x.as_ref(), mxa.as_mut());
    c.spmm_columns += 2 * cols;
    let gk = gram(x.as_ref(), kx.as_ref());
    let gm = gram(x.as_ref(), mxa.as_ref());
    let gm = Mat::from_fn(cols, cols, |i, j| 0.5 * (gm[(i, j)] + gm[(j, i)]));
    let llt = gm
        .llt(Side::Lower)
        .map_err(|_| EigenError::Breakdown("refined vectors are linearly dependent".into()))?;
    let l = llt.L();
    let mut cm = Mat::from_fn(cols, cols, |i, j| 0.5 * (gk[(i, j)] + gk[(j, i)]));
    solve_lower_triangular_in_place(l, cm.as_mut(), Par::Seq);
    let mut ct = cm.transpose().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), Par::Seq);
    let (mut y, _) = sym_eig(ct)?;
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    let x = mul(x.as_ref(), y.as_ref(), cfg.par);
    let res = true_residuals(k, m, x.as_ref(), cfg, c);
    Ok((x, res))
}
