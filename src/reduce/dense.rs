//! Small dense problems: the reduced (Rayleigh–Ritz) eigenproblem and the
//! projection onto the M-orthogonal complement of the rigid-body modes.

use super::error::ReduceError;
use super::sparse::{gram, spmm, symmetrize};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatRef, Par, Side};

/// `K x = λ M x` for small dense symmetric `K`, `M` (`M` positive definite).
///
/// Symmetric diagonal scaling `D = diag(M)^{-1/2}` (the basis columns mix
/// translations, rotations and M-normalised modes), `D M D = L Lᵀ`,
/// `C = L⁻¹ D K D L⁻ᵀ = Y Λ Yᵀ`, `X = D L⁻ᵀ Y`. Returns `λ` ascending and `X`
/// with `Xᵀ M X = I`, `Xᵀ K X = Λ`.
pub(crate) fn generalized_eigen(
    k: &Mat<f64>,
    m: &Mat<f64>,
) -> Result<(Vec<f64>, Mat<f64>), ReduceError> {
    let n = k.nrows();
    if n == 0 {
        return Ok((Vec::new(), Mat::zeros(0, 0)));
    }
    let mut d = vec![0.0; n];
    for i in 0..n {
        if !(m[(i, i)] > 0.0) {
            return Err(ReduceError::Numerical(format!(
                "reduced mass matrix has a non-positive diagonal entry {} at {i}",
                m[(i, i)]
            )));
        }
        d[i] = 1.0 / m[(i, i)].sqrt();
    }
    let ms = Mat::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]) * d[i] * d[j]);
    let llt = ms.llt(Side::Lower).map_err(|_| {
        ReduceError::Numerical("the reduced mass matrix is not positive definite: the basis vectors are linearly dependent".into())
    })?;
    let l = llt.L();
    let mut c = Mat::from_fn(n, n, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]) * d[i] * d[j]);
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let mut ct = c.transpose().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), Par::Seq);
    let sym = Mat::from_fn(n, n, |i, j| 0.5 * (ct[(i, j)] + ct[(j, i)]));
    let eig = sym.self_adjoint_eigen(Side::Lower).map_err(|e| {
        ReduceError::Numerical(format!("dense symmetric eigensolver failed: {e:?}"))
    })?;
    let lambda: Vec<f64> = (0..n).map(|i| eig.S()[i]).collect();
    let mut x = eig.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), x.as_mut(), Par::Seq);
    for i in 0..n {
        for j in 0..n {
            x[(i, j)] *= d[i];
        }
    }
    Ok((lambda, x))
}

/// Rayleigh–Ritz in given reduced matrices: `(λ, X, Xᵀ K X, Xᵀ M X)` with
/// the columns of `X` M-orthonormal and K-diagonal, `λ` ascending.
pub(crate) fn ritz(
    k: &Mat<f64>,
    m: &Mat<f64>,
) -> Result<(Vec<f64>, Mat<f64>, Mat<f64>, Mat<f64>), ReduceError> {
    let (lambda, x) = generalized_eigen(k, m)?;
    let kx = triple(x.as_ref(), k);
    let mx = triple(x.as_ref(), m);
    Ok((lambda, x, kx, mx))
}

/// `Xᵀ A X` (dense, symmetrised).
pub(crate) fn triple(x: MatRef<'_, f64>, a: &Mat<f64>) -> Mat<f64> {
    let ax = mul(a.as_ref(), x);
    symmetrize(&mul(x.transpose(), ax.as_ref()))
}

/// `A B` (dense), parallel.
pub(crate) fn mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut out = Mat::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(out.as_mut(), faer::Accum::Replace, a, b, 1.0, Par::rayon(0));
    out
}

/// `Φ ← Φ − R (Rᵀ M R)⁻¹ Rᵀ M Φ`: removes the rigid-body content, so that
/// `Rᵀ M Φ = 0` (the linearised mean-axis conditions, TR05 §3.3).
pub(crate) fn remove_rigid(
    m: SparseColMatRef<'_, usize, f64>,
    r: MatRef<'_, f64>,
    phi: MatRef<'_, f64>,
) -> Result<Mat<f64>, ReduceError> {
    let mr = spmm(m, r);
    let rmr = gram(r, mr.as_ref());
    let rmp = gram(mr.as_ref(), phi);
    let llt = rmr
        .llt(Side::Lower)
        .map_err(|_| ReduceError::Numerical("the rigid-body mass matrix is singular".into()))?;
    let coef = faer::linalg::solvers::Solve::solve(&llt, &rmp);
    let mut out = phi.to_owned();
    faer::linalg::matmul::matmul(
        out.as_mut(),
        faer::Accum::Add,
        r,
        coef.as_ref(),
        -1.0,
        Par::rayon(0),
    );
    Ok(out)
}

/// The M-orthogonal complement of the rigid modes `R` within `span(V A)`,
/// in coordinates: `P = V A − R C` with `C = (RᵀMR)⁻¹ RᵀM V A`. Returns `C`
/// and `PᵀMP = AᵀM_rA − (GA)ᵀC` (`M_r = VᵀMV`, `G = RᵀMV`; the other terms
/// cancel since `RᵀMR C = GA`), without forming `P`.
pub(crate) fn rigid_complement(
    m: SparseColMatRef<'_, usize, f64>,
    r: MatRef<'_, f64>,
    v: MatRef<'_, f64>,
    m_r: &Mat<f64>,
    a: MatRef<'_, f64>,
) -> Result<(Mat<f64>, Mat<f64>), ReduceError> {
    let mr = spmm(m, r);
    let rmr = gram(r, mr.as_ref());
    let ga = mul(gram(mr.as_ref(), v).as_ref(), a);
    let llt = rmr
        .llt(Side::Lower)
        .map_err(|_| ReduceError::Numerical("the rigid-body mass matrix is singular".into()))?;
    let c = faer::linalg::solvers::Solve::solve(&llt, &ga);
    let mut mp = triple(a, m_r);
    mp -= symmetrize(&mul(ga.transpose(), c.as_ref()));
    Ok((c, mp))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generalized() {
        let k = Mat::from_fn(3, 3, |i, j| {
            if i == j {
                2.0
            } else if i.abs_diff(j) == 1 {
                -1.0
            } else {
                0.0
            }
        });
        let m = Mat::from_fn(
            3,
            3,
            |i, j| if i == j { 1e6 * (i as f64 + 1.0) } else { 0.0 },
        );
        let (l, x) = generalized_eigen(&k, &m).unwrap();
        let xm = x.transpose() * &m * &x;
        let xk = x.transpose() * &k * &x;
        for i in 0..3 {
            for j in 0..3 {
                let id = if i == j { 1.0 } else { 0.0 };
                assert!((xm[(i, j)] - id).abs() < 1e-12);
                assert!((xk[(i, j)] - id * l[i]).abs() < 1e-12 * l[2]);
            }
        }
        assert!(l[0] < l[1] && l[1] < l[2]);
    }
}
