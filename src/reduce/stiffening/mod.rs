//! The stiffening stage: static solutions of the unit load cases on the
//! full model and their projected geometric stiffness (DESIGN.md "Geometric
//! stiffening and stresses"; the cases and their body forces are those of
//! [`LoadCase`]).
//!
//! ```text
//! loads     f_z = Tᵀ f_y of every case in LoadCase::all order
//!           (free: relieved by the rigid-body inertia)
//! statics   K_z U = F with one factorisation: Craig–Bampton's factor of
//!           K_ii (condensed), else K_z's own (free: with a temporary
//!           3-2-1 support); free: the mean-axis conditions
//! expand    u_y = T u_z (nodal part, mesh axes)
//! project   K̄_G^j = Φᵀ (G(σ_j) ⊗ I₃) Φ,  G(σ)_ab = ∫ ∇N_aᵀ σ ∇N_b dV
//! ```
//!
//! `Φ` are the basis vectors in body axes; `G(σ) ⊗ I₃` is invariant under a
//! rotation of the components, so the nodal displacements in mesh axes and
//! the modes in body axes give the same matrices. [`static_solution`] is
//! public so that the statics can be checked against the full model.

mod condensed;
mod loads;
mod statics;
mod support;

pub(crate) use condensed::Condensation;
pub use loads::{acceleration, retained_loads};
pub use statics::{Loads, StaticSolution, BALANCED};

use super::error::ReduceError;
use super::load_case::{LoadCase, Stiffening, StiffeningCase};
use super::model::ConstrainedModel;
use super::report::{ReductionReport, StiffeningSummary};
use super::spec::{ReductionConfig, Reference};
use crate::fem::Assembly;
use crate::mesh::Mesh;
use faer::{Mat, MatRef};

/// Relative static residual above which the stage warns.
const RESIDUAL_WARNING: f64 = 1e-8;

/// The loads of `cases` on the constrained model under `reference` (the
/// one the model was built with): applied, and relieved for a free body.
pub fn loads(
    mesh: &Mesh,
    assembly: &Assembly,
    model: &ConstrainedModel,
    reference: &Reference,
    cases: &[LoadCase],
) -> Result<Loads, ReduceError> {
    let f = retained_loads(mesh, assembly.scalar_mass.as_ref(), model, cases)?;
    statics::relieve(mesh, model, *reference == Reference::Free, f)
}

/// The static solutions of `cases` on the constrained model under
/// `reference`, by a factorisation of `K_z` (free: without a temporary
/// 3-2-1 support).
pub fn static_solution(
    mesh: &Mesh,
    assembly: &Assembly,
    model: &ConstrainedModel,
    reference: &Reference,
    cases: &[LoadCase],
) -> Result<StaticSolution, ReduceError> {
    let l = loads(mesh, assembly, model, reference, cases)?;
    statics::direct(mesh, model, *reference == Reference::Free, l)
}

/// The static solutions from a Craig–Bampton reduction's interior solves
/// `W = K_ii⁻¹ f_i` ([`condensed`]).
pub(crate) fn condensed_solution(
    mesh: &Mesh,
    model: &ConstrainedModel,
    free: bool,
    c: &Condensation<'_>,
    w: MatRef<'_, f64>,
    loads: Loads,
) -> Result<StaticSolution, ReduceError> {
    let u = condensed::displacements(mesh, model, free, c, w, loads.loads.as_ref())?;
    statics::finish(mesh, model, free, u, loads.loads, &[])
}

/// The cases of a reduction: [`LoadCase::all`] of its interfaces.
pub(crate) fn cases(config: &ReductionConfig) -> Vec<LoadCase> {
    LoadCase::all(config.interfaces.iter().map(|i| i.name.as_str()))
}

/// The nodal displacements `T u_z` of a static solution (`3n × c`, mesh
/// axes).
pub fn nodal_displacements(model: &ConstrainedModel, solution: &StaticSolution) -> Mat<f64> {
    model.t_nodal.apply(solution.displacements.as_ref())
}

/// The stage: every case of [`cases`], solved (unless `solved` already)
/// and projected on `modes` (`3n × m`, body axes).
pub(crate) fn stage(
    mesh: &Mesh,
    assembly: &Assembly,
    model: &ConstrainedModel,
    config: &ReductionConfig,
    solved: Option<StaticSolution>,
    modes: MatRef<'_, f64>,
    report: &mut ReductionReport,
) -> Result<Stiffening, ReduceError> {
    let cases = cases(config);
    let solution = match solved {
        Some(s) => s,
        None => static_solution(mesh, assembly, model, &config.reference, &cases)?,
    };
    if solution.residual > RESIDUAL_WARNING {
        report.warnings.push(format!(
            "stiffening: the static solutions have a relative residual of {:.1e}",
            solution.residual
        ));
    }
    report.stiffening = Some(StiffeningSummary {
        cases: cases.len(),
        residual: solution.residual,
        reaction: solution.reaction,
    });
    let nodal = nodal_displacements(model, &solution);
    drop(solution);
    let matrices = geometric(mesh, assembly, nodal.as_ref(), modes)?;
    if matrices.len() != cases.len() {
        return Err(ReduceError::Numerical(format!(
            "geometric stiffness: {} matrices for {} load cases",
            matrices.len(),
            cases.len()
        )));
    }
    Ok(Stiffening {
        cases: cases
            .into_iter()
            .zip(matrices)
            .map(|(load, matrix)| StiffeningCase { load, matrix })
            .collect(),
    })
}

/// `Φᵀ (G(σ_j) ⊗ I₃) Φ` of each column `j` of `displacements`
/// ([`crate::fem::geometric::projected_geometric_stiffness`]); a zero
/// column (a load balanced by the inertia, or carried by the clamp) gives
/// the zero matrix without being integrated.
fn geometric(
    mesh: &Mesh,
    assembly: &Assembly,
    displacements: MatRef<'_, f64>,
    modes: MatRef<'_, f64>,
) -> Result<Vec<Mat<f64>>, ReduceError> {
    let (c, m) = (displacements.ncols(), modes.ncols());
    let live: Vec<usize> = (0..c)
        .filter(|&j| displacements.col(j).iter().any(|&v| v != 0.0))
        .collect();
    let u = Mat::from_fn(displacements.nrows(), live.len(), |i, k| {
        displacements[(i, live[k])]
    });
    let projected =
        crate::fem::geometric::projected_geometric_stiffness(mesh, assembly, u.as_ref(), modes)
            .map_err(|e| ReduceError::Numerical(format!("geometric stiffness: {e}")))?;
    let mut out = vec![Mat::zeros(m, m); c];
    for (k, g) in live.into_iter().zip(projected) {
        out[k] = g;
    }
    Ok(out)
}
