//! Helpers of the eigen solver tests: dense references, independent
//! residuals and M-orthonormality, small assembled problems.
#![allow(dead_code)]

use faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use faer::{Mat, MatRef, Side};
use ffr_reduce::eigen::{self, EigenOptions, EigenSolution};
use ffr_reduce::fem::{self, MaterialAssignment};

/// All eigenvalues of `K φ = λ M φ`, ascending (dense: `M = LLᵀ`,
/// eigenvalues of `L⁻¹KL⁻ᵀ`). They are accurate to `≈ ε λ_max` absolute,
/// see [`reference_tolerance`].
pub fn dense_eigenvalues(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
) -> Vec<f64> {
    use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
    let (kd, md) = (k.to_dense(), m.to_dense());
    let l = md.llt(Side::Lower).expect("M SPD");
    let l = l.L();
    let mut c = kd.clone();
    solve_lower_triangular_in_place(l, c.as_mut(), faer::Par::Seq);
    let mut ct = c.transpose().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), faer::Par::Seq);
    let s = Mat::from_fn(ct.nrows(), ct.ncols(), |i, j| {
        0.5 * (ct[(i, j)] + ct[(j, i)])
    });
    s.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

/// Relative tolerance for comparing with the dense reference: 1e-10, or the
/// reference's own accuracy `100 ε λ_max / λ` when that is larger (the
/// lowest modes of slender parts, `λ_max / λ ~ 1e7`).
pub fn reference_tolerance(exact: &[f64], lambda: f64) -> f64 {
    let lmax = exact.iter().cloned().fold(0.0, f64::max);
    1e-10f64.max(100.0 * f64::EPSILON * lmax / lambda.abs())
}

pub fn spmm(a: SparseColMatRef<'_, usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    let mut y = Mat::zeros(a.nrows(), x.ncols());
    faer::sparse::linalg::matmul::sparse_dense_matmul(
        y.as_mut(),
        faer::Accum::Replace,
        a,
        x,
        1.0,
        faer::Par::Seq,
    );
    y
}

/// `‖ΦᵀMΦ − I‖_max`.
pub fn orthonormality(m: SparseColMatRef<'_, usize, f64>, phi: MatRef<'_, f64>) -> f64 {
    let g = phi.transpose() * spmm(m, phi);
    let mut e: f64 = 0.0;
    for i in 0..g.nrows() {
        for j in 0..g.ncols() {
            e = e.max((g[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs());
        }
    }
    e
}

/// Independent residuals `‖Kφ − λMφ‖ / ‖Kφ‖` (elastic modes).
pub fn residual(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    phi: MatRef<'_, f64>,
    lambda: f64,
) -> f64 {
    let kp = spmm(k, phi);
    let mp = spmm(m, phi);
    (&kp - faer::Scale(lambda) * &mp).norm_l2() / kp.norm_l2()
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

pub fn assemble(
    mesh: &ffr_reduce::mesh::Mesh,
) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let asm = fem::assemble(mesh, &MaterialAssignment::default()).unwrap();
    let m = asm.mass();
    (asm.stiffness, m)
}

/// Keep mask fixing the nodes with `x = x_min` (3 DOFs each).
pub fn clamp_x0(mesh: &ffr_reduce::mesh::Mesh) -> Vec<bool> {
    let xmin = mesh
        .nodes
        .iter()
        .map(|p| p[0])
        .fold(f64::INFINITY, f64::min);
    mesh.nodes
        .iter()
        .flat_map(|p| [(p[0] - xmin).abs() > 1e-12; 3])
        .collect()
}

/// Block-diagonal `diag(A, B)`.
pub fn block_diag(
    a: SparseColMatRef<'_, usize, f64>,
    b: SparseColMatRef<'_, usize, f64>,
) -> SparseColMat<usize, f64> {
    let n = a.nrows();
    let mut t: Vec<Triplet<usize, usize, f64>> = a
        .triplet_iter()
        .map(|e| Triplet::new(e.row, e.col, *e.val))
        .collect();
    t.extend(
        b.triplet_iter()
            .map(|e| Triplet::new(e.row + n, e.col + n, *e.val)),
    );
    SparseColMat::try_new_from_triplets(n + b.nrows(), n + b.ncols(), &t).unwrap()
}

pub fn solve(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    o: &EigenOptions,
) -> EigenSolution {
    eigen::solve(k.as_ref(), m.as_ref(), o, &mut |_| {}).unwrap()
}

/// The checks every solution must pass against the dense reference `exact`
/// (sorted): eigenvalues to 1e-10 relative (rigid ones to 1e-8 of the first
/// elastic one), residuals accepted, M-orthonormal modes.
pub fn check_against(
    sol: &EigenSolution,
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    exact: &[f64],
    offset: usize,
) {
    let lambda_e = exact
        .iter()
        .cloned()
        .find(|&l| l > 1e-6 * exact[exact.len() - 1])
        .unwrap();
    for (i, &l) in sol.eigenvalues.iter().enumerate() {
        let e = exact[offset + i];
        if sol.rigid[i] {
            assert!(l.abs() < 1e-8 * lambda_e, "rigid λ_{i} = {l:e}");
        } else {
            let tol = reference_tolerance(exact, e);
            assert!(
                rel(l, e) < tol,
                "λ_{i} = {l} vs {e} (rel {:e} > {tol:e})",
                rel(l, e)
            );
            let r = residual(k.as_ref(), m.as_ref(), sol.modes.as_ref().subcols(i, 1), l);
            assert!(r <= 1e-8, "residual of mode {i}: {r:e}");
        }
        assert!(
            sol.residuals[i] <= 1e-8_f64.max(10.0 * sol.residual_floors[i]),
            "reported residual {i}: {:e}",
            sol.residuals[i]
        );
    }
    let o = orthonormality(m.as_ref(), sol.modes.as_ref());
    assert!(o <= 1e-10, "‖ΦᵀMΦ − I‖ = {o:e}");
}

/// Two disconnected hex8 boxes (0.8 × 0.2 × 0.1 m and 0.5 × 0.3 × 0.3 m,
/// 2 m apart) as one problem `diag(K_a, K_b)`, `diag(M_a, M_b)`, with the
/// node coordinates in DOF order.
pub fn two_pieces() -> (
    SparseColMat<usize, f64>,
    SparseColMat<usize, f64>,
    Vec<[f64; 3]>,
) {
    let a = super::common::box_hex8([0.8, 0.2, 0.1], [8, 2, 2], [0.0; 3]);
    let b = super::common::box_hex8([0.5, 0.3, 0.3], [5, 3, 3], [2.0, 0.0, 0.0]);
    let (ka, ma) = assemble(&a);
    let (kb, mb) = assemble(&b);
    let nodes = a.nodes.iter().chain(&b.nodes).cloned().collect();
    (
        block_diag(ka.as_ref(), kb.as_ref()),
        block_diag(ma.as_ref(), mb.as_ref()),
        nodes,
    )
}
