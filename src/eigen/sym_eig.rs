//! The dense symmetric eigensolver of the projected matrices (Lanczos `H`,
//! Gram matrices, the dense fallback).

use super::error::EigenError;
use faer::{Mat, Par};

/// Symmetric eigen-decomposition (ascending), symmetrising the input:
/// Householder tridiagonalisation and the implicit QR algorithm.
///
/// faer switches to divide and conquer from n = 128 on; on strongly graded
/// matrices (like the projected `H` of shift-invert, or `L⁻¹KL⁻ᵀ`) its
/// eigenvectors were observed to lose backward stability (residuals
/// `~1e-9 ‖A‖` at n = 400), so the QR algorithm is used at every size (O(n³),
/// negligible for the ≤ a few hundred columns of a Krylov basis).
pub(crate) fn sym_eig(a: Mat<f64>) -> Result<(Mat<f64>, Vec<f64>), EigenError> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors, SelfAdjointEvdParams};
    let n = a.nrows();
    let s = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let mut params: faer::Spec<SelfAdjointEvdParams, f64> = Default::default();
    params.recursion_threshold = usize::MAX;
    let mut u = Mat::zeros(n, n);
    let mut d = faer::diag::Diag::<f64>::zeros(n);
    let mut mem = MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(
        n,
        ComputeEigenvectors::Yes,
        Par::Seq,
        params,
    ));
    evd::self_adjoint_evd(
        s.as_ref(),
        d.as_mut(),
        Some(u.as_mut()),
        Par::Seq,
        MemStack::new(&mut mem),
        params,
    )
    .map_err(|e| EigenError::Breakdown(format!("dense symmetric eigensolver failed: {e:?}")))?;
    let vals = (0..n).map(|i| d[i]).collect();
    Ok((u, vals))
}
