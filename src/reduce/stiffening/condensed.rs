//! The static solutions from the factor of a Craig–Bampton reduction's
//! interior `K_ii`, so that a Craig–Bampton body with stiffening factorises
//! once.
//!
//! With the boundary `b` (interface master DOFs) and the interior `i` of
//! `z`, the constraint modes `Ψ_i = −K_ii⁻¹ K_ib`, the Schur complement
//! `S = K_bb + K_bi Ψ_i` and `W = K_ii⁻¹ f_i` (solved beside `Ψ_i`):
//!
//! ```text
//! S u_b = g,   g = f_b − K_bi W,       u_i = W + Ψ_i u_b.
//! ```
//!
//! Restrained references: `S` is positive definite. Free: `S` is singular
//! with the null space `R_b` (the boundary rows of the rigid modes, since
//! `r_i = Ψ_i r_b`), and `R_bᵀ g = Rᵀ f̃ = 0` for the relieved load; the
//! system `(S + s R_b R_bᵀ) u_b = g` (`s = tr S / tr R_b R_bᵀ`) is positive
//! definite and its solution satisfies `S u_b = g`. The mean-axis
//! conditions then make `u` unique ([`super::statics::finish`]).

use super::super::error::ReduceError;
use super::super::model::ConstrainedModel;
use crate::mesh::Mesh;
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::SparseColMatRef;
use faer::{Accum, Mat, MatRef, Par, Side};

/// The interior solves of a Craig–Bampton reduction.
pub(crate) struct Condensation<'a> {
    /// Boundary coordinates, ascending.
    pub boundary: &'a [usize],
    /// Interior coordinates, ascending.
    pub interior: &'a [usize],
    /// `K_ib`.
    pub k_ib: SparseColMatRef<'a, usize, f64>,
    /// `Ψ_i` (`ni × nb`).
    pub psi: MatRef<'a, f64>,
    /// `S = K_bb + K_bi Ψ_i` (`nb × nb`).
    pub schur: &'a Mat<f64>,
}

/// `u_z` of `K_z u = f` from `W = K_ii⁻¹ f_i` (module documentation).
pub(crate) fn displacements(
    mesh: &Mesh,
    model: &ConstrainedModel,
    free: bool,
    c: &Condensation<'_>,
    w: MatRef<'_, f64>,
    f: MatRef<'_, f64>,
) -> Result<Mat<f64>, ReduceError> {
    let (nb, nc) = (c.boundary.len(), f.ncols());
    let mut g = Mat::from_fn(nb, nc, |r, j| f[(c.boundary[r], j)]);
    sparse_dense_matmul(
        g.as_mut(),
        Accum::Add,
        c.k_ib.transpose(),
        w,
        -1.0,
        Par::Seq,
    );
    let mut s = c.schur.clone();
    if free {
        let r = model.rigid_modes(mesh);
        let rb = Mat::from_fn(nb, 6, |k, q| r[(c.boundary[k], q)]);
        let rr = &rb * rb.transpose();
        let trace = |a: &Mat<f64>| (0..nb).map(|k| a[(k, k)]).sum::<f64>();
        let scale = trace(&s) / trace(&rr);
        s += scale * &rr;
    }
    let llt = s.llt(Side::Lower).map_err(|_| {
        ReduceError::Numerical(
            "stiffening statics: the condensed boundary stiffness is not positive definite".into(),
        )
    })?;
    let ub = faer::linalg::solvers::Solve::solve(&llt, &g);
    let mut ui = w.to_owned();
    faer::linalg::matmul::matmul(
        ui.as_mut(),
        Accum::Add,
        c.psi,
        ub.as_ref(),
        1.0,
        Par::rayon(0),
    );
    let mut u = Mat::<f64>::zeros(model.dof_count(), nc);
    for (k, &z) in c.interior.iter().enumerate() {
        for j in 0..nc {
            u[(z, j)] = ui[(k, j)];
        }
    }
    for (k, &z) in c.boundary.iter().enumerate() {
        for j in 0..nc {
            u[(z, j)] = ub[(k, j)];
        }
    }
    Ok(u)
}
