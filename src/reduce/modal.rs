//! The modal basis: the lowest elastic modes of the constrained model.
//!
//! `K_z φ = λ M_z φ` is solved by the shift-invert Lanczos solver
//! ([`crate::eigen::solve`]). Under the **free** reference condition the six
//! rigid-body modes come out first and are dropped; the elastic modes are
//! then projected onto the M-orthogonal complement of the *exact* rigid
//! modes `R` (`Φ ← Φ − R (RᵀMR)⁻¹ RᵀMΦ`) and re-orthonormalised by a
//! Rayleigh–Ritz step on their span. This changes the solver's vectors by
//! the size of their residuals only, and makes the linearised mean-axis
//! conditions `∫ρ u_f dV = 0`, `∫ρ x̄ × u_f dV = 0` hold to rounding
//! (TR05 §3.3; `Rᵀ M φ` is exactly these six integrals).

use super::basis::{Basis, ModeInfo, ModeKind};
use super::dense::{mul, remove_rigid, ritz};
use super::error::ReduceError;
use super::model::ConstrainedModel;
use super::report::{ReduceProgress, ReductionReport};
use super::sparse::project;
use super::spec::{ReductionConfig, Reference};
use crate::eigen::{self, eigenvalue_of_hz, frequency_hz, EigenOptions};
use crate::mesh::Mesh;
use faer::Mat;

/// Solves for the modal basis (columns in retained coordinates).
pub(crate) fn basis(
    mesh: &Mesh,
    model: &ConstrainedModel,
    config: &ReductionConfig,
    report: &mut ReductionReport,
    progress: &mut dyn FnMut(ReduceProgress),
) -> Result<Basis, ReduceError> {
    let free = config.reference == Reference::Free;
    let options = EigenOptions {
        count: config.mode_count(),
        max_eigenvalue: config.fmax.map(eigenvalue_of_hz),
        exclude_rigid: free,
        sturm_check: config.sturm_check(),
        // The exact rigid modes are deflated from the start.
        rigid_modes: free.then(|| model.rigid_modes(mesh)),
        ..Default::default()
    };
    let nz = model.dof_count();
    if options.count + if free { 6 } else { 0 } > nz {
        return Err(ReduceError::Invalid(format!(
            "{} modes requested but the constrained model has {nz} DOFs",
            options.count
        )));
    }
    let stage = "modal";
    let sol = eigen::solve(
        model.stiffness.as_ref(),
        model.mass.as_ref(),
        &options,
        &mut |p| progress(ReduceProgress::Eigen { stage, progress: p }),
    )
    .map_err(|source| ReduceError::Eigen { stage, source })?;
    report.record_eigen(stage, &sol);
    let rigid: Vec<usize> = (0..sol.rigid.len()).filter(|&j| sol.rigid[j]).collect();
    let elastic: Vec<usize> = (0..sol.rigid.len()).filter(|&j| !sol.rigid[j]).collect();
    if free {
        if rigid.len() != 6 {
            return Err(ReduceError::Numerical(format!(
                "the free part has {} rigid-body modes instead of 6 (disconnected pieces, or an unrestrained mechanism?)",
                rigid.len()
            )));
        }
        report.dropped_rigid_hz = rigid
            .iter()
            .map(|&j| frequency_hz(sol.eigenvalues[j].abs()))
            .collect();
    } else if !rigid.is_empty() {
        report.warnings.push(format!(
            "{} near-zero eigenvalue(s) under the {} reference condition: the constrained part is not fully restrained",
            rigid.len(),
            config.reference.name()
        ));
    }
    if elastic.is_empty() {
        return Err(match config.fmax {
            Some(fmax) => ReduceError::BelowCutoff {
                what: "elastic mode",
                fmax,
                lowest_hz: lowest_hz(model.stiffness.as_ref(), model.mass.as_ref(), free),
            },
            None => ReduceError::Numerical("the eigen solver returned no elastic mode".into()),
        });
    }
    let phi = Mat::from_fn(nz, elastic.len(), |i, j| sol.modes[(i, elastic[j])]);
    let k_phi = project(model.stiffness.as_ref(), phi.as_ref());
    let (lambda, vectors, stiffness, mass) = if free {
        // K R = 0: the stiffness of the projected vectors is that of Φ.
        let r = model.rigid_modes(mesh);
        let projected = remove_rigid(model.mass.as_ref(), r.as_ref(), phi.as_ref())?;
        let m_p = project(model.mass.as_ref(), projected.as_ref());
        let (lambda, x, k_ff, m_ff) = ritz(&k_phi, &m_p)?;
        (lambda, mul(projected.as_ref(), x.as_ref()), k_ff, m_ff)
    } else {
        let m_phi = project(model.mass.as_ref(), phi.as_ref());
        (
            elastic.iter().map(|&j| sol.eigenvalues[j]).collect(),
            phi,
            k_phi,
            m_phi,
        )
    };
    let info = lambda
        .iter()
        .map(|&l| ModeInfo {
            frequency_hz: frequency_hz(l),
            kind: ModeKind::Elastic,
        })
        .collect();
    Ok(Basis {
        vectors,
        info,
        stiffness,
        mass,
    })
}

/// The lowest (elastic) frequency of `(K, M)` [Hz], for the message of a
/// cutoff below it; `None` if that solve fails too.
pub(crate) fn lowest_hz(
    k: faer::sparse::SparseColMatRef<'_, usize, f64>,
    m: faer::sparse::SparseColMatRef<'_, usize, f64>,
    exclude_rigid: bool,
) -> Option<f64> {
    let options = EigenOptions {
        count: 1,
        exclude_rigid,
        sturm_check: false,
        ..Default::default()
    };
    let sol = eigen::solve(k, m, &options, &mut |_| {}).ok()?;
    (0..sol.rigid.len())
        .find(|&j| !sol.rigid[j])
        .map(|j| frequency_hz(sol.eigenvalues[j]))
}
