//! Known rigid-body modes, deflated from the start.
//!
//! A free part has the six rigid-body modes `R` (translations, rotations) in
//! the null space of `K`, known exactly from the node coordinates. Found by
//! the iteration, they would take six columns of every Rayleigh–Ritz step,
//! their own residual checks and about two extra block solves on the
//! 122k-DOF beam. Given, they are M-orthonormalised (`R ← R L⁻ᵀ`,
//! `RᵀMR = L Lᵀ`), rotated to the Ritz vectors of `K` on their span and
//! locked in the Lanczos basis before the first block: every block is then
//! M-orthogonal to them, exactly as for pairs locked after convergence, and
//! `T = A⁻¹M` leaves span(R) invariant (`A⁻¹ M r = r / (0 − σ)`), so the
//! Krylov relation holds with `H = diag(θ_r)` on the locked part. They are
//! returned with the other modes, flagged rigid; further near-zero modes (a
//! second disconnected piece) are still found by the iteration.

use super::error::EigenError;
use super::ops::{gram, mul};
use super::rigid::RIGID_ABSOLUTE;
use super::sym_eig::sym_eig;
use crate::sparse::sym_spmm;
use faer::linalg::triangular_solve::solve_upper_triangular_in_place;
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatRef, Par, Side};

/// M-orthonormal known modes with `M R` and their Rayleigh quotients.
pub(crate) struct Known {
    pub vectors: Mat<f64>,
    pub m_vectors: Mat<f64>,
    pub lambda: Vec<f64>,
}

/// Checks and prepares the given modes `r` (n × q): finite, linearly
/// independent in the M-norm, and in the null space of `K` to
/// `|λ| ≤ RIGID_ABSOLUTE · λ_d` (λ the Rayleigh–Ritz values on span(r)).
pub(crate) fn prepare(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    r: MatRef<'_, f64>,
    lambda_diag: f64,
) -> Result<Known, EigenError> {
    let (n, q) = (k.nrows(), r.ncols());
    let invalid = |what: String| EigenError::InvalidOption(format!("rigid_modes: {what}"));
    if r.nrows() != n {
        return Err(invalid(format!(
            "{} rows, the problem has {n} DOFs",
            r.nrows()
        )));
    }
    if q == 0 || 2 * q > n {
        return Err(invalid(format!("{q} columns for {n} DOFs")));
    }
    if (0..q).any(|j| r.col(j).iter().any(|v| !v.is_finite())) {
        return Err(invalid("non-finite entries".into()));
    }
    let mut mr = Mat::zeros(n, q);
    sym_spmm(m, r, mr.as_mut());
    let g = gram(r, mr.as_ref());
    let g = Mat::from_fn(q, q, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]));
    let dependent = || invalid("the columns are linearly dependent in the M-norm".into());
    let llt = g.llt(Side::Lower).map_err(|_| dependent())?;
    // Pivots L_jj² are the M-norms² of each column after removing the
    // previous ones: tiny against the column's own norm means dependence.
    if (0..q).any(|j| llt.L()[(j, j)].powi(2) <= 1e-10 * g[(j, j)]) {
        return Err(dependent());
    }
    // R L⁻ᵀ, then the Ritz vectors of K on the span.
    let mut linv_t = Mat::<f64>::identity(q, q);
    solve_upper_triangular_in_place(llt.L().transpose(), linv_t.as_mut(), Par::Seq);
    let v = mul(r, linv_t.as_ref(), Par::Seq);
    let mut kv = Mat::zeros(n, q);
    sym_spmm(k, v.as_ref(), kv.as_mut());
    let (y, lambda) = sym_eig(gram(v.as_ref(), kv.as_ref()))?;
    let worst = lambda.iter().fold(0.0f64, |a, &l| a.max(l.abs()));
    if worst > RIGID_ABSOLUTE * lambda_diag {
        return Err(invalid(format!(
            "not in the null space of K: Rayleigh quotient {worst:e} > {:e} (= {RIGID_ABSOLUTE:e} × \
             the diagonal scale {lambda_diag:e})",
            RIGID_ABSOLUTE * lambda_diag
        )));
    }
    let vectors = mul(v.as_ref(), y.as_ref(), Par::Seq);
    // M R L⁻ᵀ Y by the same combinations, without a second sparse product.
    let m_vectors = mul(
        mul(mr.as_ref(), linv_t.as_ref(), Par::Seq).as_ref(),
        y.as_ref(),
        Par::Seq,
    );
    Ok(Known {
        vectors,
        m_vectors,
        lambda,
    })
}

/// The six rigid-body modes of nodes at `coords` with three DOFs each
/// (node-major, `3 i + c`): unit translations along x, y, z, then unit
/// rotations about the axes through the centroid (the centroid keeps the
/// columns well conditioned for parts far from the origin).
pub fn rigid_body_modes(coords: &[[f64; 3]]) -> Mat<f64> {
    let n = coords.len();
    let mut c = [0.0f64; 3];
    for x in coords {
        for d in 0..3 {
            c[d] += x[d] / n.max(1) as f64;
        }
    }
    Mat::from_fn(3 * n, 6, |row, col| {
        let (node, comp) = (row / 3, row % 3);
        if col < 3 {
            return if comp == col { 1.0 } else { 0.0 };
        }
        let x = [
            coords[node][0] - c[0],
            coords[node][1] - c[1],
            coords[node][2] - c[2],
        ];
        // (e_a × x)_comp for rotation axis a = col − 3
        let a = col - 3;
        let e = |i: usize| if i == a { 1.0 } else { 0.0 };
        let v = [
            e(1) * x[2] - e(2) * x[1],
            e(2) * x[0] - e(0) * x[2],
            e(0) * x[1] - e(1) * x[0],
        ];
        v[comp]
    })
}
