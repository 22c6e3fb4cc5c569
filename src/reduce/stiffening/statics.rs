//! Static solutions of the unit load cases on the constrained full model,
//! one factorisation for all cases.
//!
//! * **clamped, three-point**: `K_z` is positive definite;
//!   `K_z U = F` by one `LLᵀ` and a block solve.
//! * **free** (inertia relief): with the rigid modes `R` (in `z`) and
//!   `M_R = Rᵀ M_z R`, the load is balanced by the rigid-body inertia forces,
//!
//!   ```text
//!   f̃ = f − M_z R M_R⁻¹ Rᵀ f              (Rᵀ f̃ = 0: self-balanced),
//!   ```
//!
//!   solved with a temporary statically determinate 3-2-1 support
//!   ([`super::support`]) — its reactions vanish for a self-balanced load —
//!   and made unique by the mean-axis conditions `Rᵀ M_z u = 0`,
//!
//!   ```text
//!   u ← u − R M_R⁻¹ Rᵀ M_z u.
//!   ```
//!
//!   A load that the rigid-body inertia balances entirely
//!   (`‖f̃‖ ≤ 10⁻¹² ‖f‖`: a uniform acceleration, an angular acceleration
//!   about the centre of mass) is taken as exactly zero, with `u = 0`.

use super::super::dense::remove_rigid;
use super::super::error::ReduceError;
use super::super::model::ConstrainedModel;
use super::super::sparse::{gram, spmm, submatrix};
use super::support::three_two_one;
use crate::mesh::Mesh;
use crate::sparse::{solve_spd, sym_spmm_abs, SparseError};
use faer::sparse::SparseColMatRef;
use faer::{Accum, Mat, Par, Side};

/// Relative size below which a relieved load is rigid-body inertia only.
pub const BALANCED: f64 = 1e-12;

/// The loads of a set of cases, before the solve.
#[derive(Clone, Debug)]
pub struct Loads {
    /// The applied loads `f_z`, `nz × c`.
    pub applied: Mat<f64>,
    /// The loads to solve for: free, relieved (`f̃`); else `f_z`.
    pub loads: Mat<f64>,
}

/// The static solution of a set of loads.
#[derive(Clone, Debug)]
pub struct StaticSolution {
    /// The loads that were solved for, `nz × c` (free: relieved, `f̃`).
    pub loads: Mat<f64>,
    /// The displacements `u_z`, `nz × c`.
    pub displacements: Mat<f64>,
    /// Largest normwise backward error `‖K_z u − f‖ / ‖ |K_z| |u| + |f| ‖`
    /// over the cases (free: `f = f̃`; 0 for a zero load).
    pub residual: f64,
    /// Free, solved with the temporary 3-2-1 support: its largest reaction,
    /// the support rows of `K_z u − f̃` in the same measure; 0 otherwise.
    pub reaction: f64,
}

/// The free body's loads relieved by the rigid-body inertia (module
/// documentation); the others as applied.
pub(crate) fn relieve(
    mesh: &Mesh,
    model: &ConstrainedModel,
    free: bool,
    applied: Mat<f64>,
) -> Result<Loads, ReduceError> {
    if !free {
        return Ok(Loads {
            loads: applied.clone(),
            applied,
        });
    }
    let r = model.rigid_modes(mesh);
    let mr = spmm(model.mass.as_ref(), r.as_ref());
    let rmr = gram(r.as_ref(), mr.as_ref());
    let llt = rmr
        .llt(Side::Lower)
        .map_err(|_| ReduceError::Numerical("the rigid-body mass matrix is singular".into()))?;
    let coef = faer::linalg::solvers::Solve::solve(&llt, &gram(r.as_ref(), applied.as_ref()));
    let mut loads = applied.clone();
    faer::linalg::matmul::matmul(
        loads.as_mut(),
        Accum::Add,
        mr.as_ref(),
        coef.as_ref(),
        -1.0,
        Par::rayon(0),
    );
    for j in 0..loads.ncols() {
        if loads.col(j).norm_l2() <= BALANCED * applied.col(j).norm_l2() {
            loads.col_mut(j).fill(0.0);
        }
    }
    Ok(Loads { applied, loads })
}

/// `K_z U = F` by its own factorisation: of `K_z` (restrained), or of `K_z`
/// without the temporary 3-2-1 support (free).
pub(crate) fn direct(
    mesh: &Mesh,
    model: &ConstrainedModel,
    free: bool,
    loads: Loads,
) -> Result<StaticSolution, ReduceError> {
    let f = loads.loads;
    if !free {
        let mut u = f.clone();
        factor_solve(model.stiffness.as_ref(), &mut u)?;
        return finish(mesh, model, false, u, f, &[]);
    }
    let nz = model.dof_count();
    let r = model.rigid_modes(mesh);
    let support = three_two_one(mesh, model, r.as_ref())?;
    drop(r);
    let mut new_row: Vec<usize> = (0..nz).collect();
    let mut kept = Vec::with_capacity(nz - 6);
    for (z, slot) in new_row.iter_mut().enumerate() {
        if support.contains(&z) {
            *slot = usize::MAX;
        } else {
            *slot = kept.len();
            kept.push(z);
        }
    }
    let k = submatrix(model.stiffness.as_ref(), &new_row, kept.len(), &kept);
    let mut u_kept = Mat::from_fn(kept.len(), f.ncols(), |i, j| f[(kept[i], j)]);
    factor_solve(k.as_ref(), &mut u_kept)?;
    drop(k);
    let mut u = Mat::<f64>::zeros(nz, f.ncols());
    for (i, &z) in kept.iter().enumerate() {
        for j in 0..f.ncols() {
            u[(z, j)] = u_kept[(i, j)];
        }
    }
    drop(u_kept);
    finish(mesh, model, true, u, f, &support)
}

/// A solution `u` of `K_z u = f` made unique (free: `u ← u − R M_R⁻¹ Rᵀ M_z u`)
/// with its residuals; `support`: rows whose residual is a reaction.
pub(crate) fn finish(
    mesh: &Mesh,
    model: &ConstrainedModel,
    free: bool,
    u: Mat<f64>,
    f: Mat<f64>,
    support: &[usize],
) -> Result<StaticSolution, ReduceError> {
    let u = if free {
        let r = model.rigid_modes(mesh);
        remove_rigid(model.mass.as_ref(), r.as_ref(), u.as_ref())?
    } else {
        u
    };
    let (residual, reaction) = residual(model.stiffness.as_ref(), &u, &f, support);
    Ok(StaticSolution {
        loads: f,
        displacements: u,
        residual,
        reaction,
    })
}

/// `X ← K⁻¹ X` by one `LLᵀ`.
fn factor_solve(k: SparseColMatRef<'_, usize, f64>, x: &mut Mat<f64>) -> Result<(), ReduceError> {
    solve_spd(k, x.as_mut(), Par::rayon(0)).map_err(|source| match source {
        SparseError::NotPositiveDefinite { .. } => ReduceError::Numerical(
            "stiffening statics: the constrained stiffness is not positive definite (the part is not fully restrained)"
                .into(),
        ),
        source => ReduceError::Factorisation(format!("stiffening statics: {source}")),
    })
}

/// The normwise backward errors of `K U = F`: `max_j ‖K u_j − f_j‖ /
/// ‖ |K| |u_j| + |f_j| ‖` over all rows, and over the rows `support` alone
/// (zero columns skipped). The denominator is the scale of the rounding
/// errors of `K u` itself: a residual relative to `‖f‖` alone is bounded
/// below by `ε ‖ |K| |u| ‖ / ‖f‖`, which for bending loads on a slender part
/// is `10⁻⁹` and more however accurate `u` is.
fn residual(
    k: SparseColMatRef<'_, usize, f64>,
    u: &Mat<f64>,
    f: &Mat<f64>,
    support: &[usize],
) -> (f64, f64) {
    let (n, c) = (u.nrows(), u.ncols());
    let mut ku = Mat::<f64>::zeros(n, c);
    let mut scale = Mat::<f64>::zeros(n, c);
    sym_spmm_abs(k, u.as_ref(), ku.as_mut(), scale.as_mut());
    let mut worst = (0.0f64, 0.0f64);
    for j in 0..c {
        let norm = |rows: &mut dyn Iterator<Item = usize>| -> (f64, f64) {
            rows.fold((0.0, 0.0), |(r, s), i| {
                let d = ku[(i, j)] - f[(i, j)];
                let w = scale[(i, j)] + f[(i, j)].abs();
                (r + d * d, s + w * w)
            })
        };
        let (r, s) = norm(&mut (0..n));
        if s == 0.0 {
            continue;
        }
        let (rs, _) = norm(&mut support.iter().copied());
        worst.0 = worst.0.max((r / s).sqrt());
        worst.1 = worst.1.max((rs / s).sqrt());
    }
    worst
}
