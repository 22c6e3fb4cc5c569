//! Reduction: reference conditions (TR05 §3.3, eq. 27's `B_r`), RBE2/RBE3
//! interfaces, and modal / Craig–Bampton / Guyan bases (TR05 §3.5).
//!
//! ```text
//! Mesh + Assembly + ReductionConfig
//!   └─ model::ConstrainedModel   interfaces (RBE2/RBE3) and the reference
//!      │                         condition by elimination, y = T z;
//!      │                         K_z = TᵀKT, M_z = TᵀMT; the body frame
//!      ├─ modal                  lowest elastic modes of (K_z, M_z)
//!      └─ craig_bampton          [Ψ Φ_n] (+ reduced eigenproblem)
//!   └─ finish                    Φ = T Φ_z in body axes, K_ff, M_ff,
//!                                interface shapes → ReducedBasis
//!   └─ stiffening                static unit load cases on the full model,
//!                                K̄_G^j = Φᵀ K_G(σ_j) Φ (if enabled)
//! ```
//!
//! Entry points: [`reduce`] (the basis) and [`run`] (the basis and a
//! [`ReductionReport`]). [`ConstrainedModel`] is public so that the full
//! model with the same boundary conditions can be solved for validation.

mod basis;
mod craig_bampton;
mod dense;
mod error;
pub mod facets;
mod finish;
pub mod frame;
pub mod interface;
mod load_case;
mod modal;
pub mod model;
mod report;
mod sparse;
mod spec;
pub mod stiffening;

pub use basis::{BodyFrame, Coupling, Interface, ModeInfo, ModeKind, ReducedBasis};
pub use error::ReduceError;
pub use finish::mean_axis_check;
pub use load_case::{LoadCase, Stiffening, StiffeningCase};
pub use model::{ConstrainedModel, DofKind};
pub use report::{
    EigenSummary, InterfaceReport, MeanAxisCheck, ReduceProgress, ReductionReport,
    StiffeningSummary,
};
pub use spec::{InterfaceSpec, Method, ReductionConfig, Reference, DEFAULT_MODES};

use crate::fem::Assembly;
use crate::mesh::Mesh;
use std::time::Instant;

/// A basis with its report.
#[derive(Clone, Debug)]
pub struct Reduction {
    /// The reduced basis.
    pub basis: ReducedBasis,
    /// Diagnostics.
    pub report: ReductionReport,
}

/// Reduces the assembled part: the basis only (see [`run`]).
pub fn reduce(
    mesh: &Mesh,
    assembly: &Assembly,
    config: &ReductionConfig,
    progress: &mut dyn FnMut(ReduceProgress),
) -> Result<ReducedBasis, ReduceError> {
    run(mesh, assembly, config, progress).map(|r| r.basis)
}

/// Checks the parts of the configuration that need no mesh.
pub fn validate(config: &ReductionConfig) -> Result<(), ReduceError> {
    if let Some(f) = config.fmax {
        if !(f.is_finite() && f > 0.0) {
            return Err(ReduceError::Invalid(format!(
                "fmax must be a positive frequency in Hz, got {f}"
            )));
        }
    }
    match config.method {
        Method::Guyan if config.modes.is_some_and(|n| n > 0) || config.fmax.is_some() => {
            return Err(ReduceError::Invalid("guyan has no normal modes: remove `modes`/`fmax`, or use craig-bampton".into()))
        }
        Method::Modal if config.modes == Some(0) => {
            return Err(ReduceError::Invalid("a modal basis needs at least one mode (modes = 0)".into()))
        }
        Method::CraigBampton | Method::Guyan if config.interfaces.is_empty() => {
            return Err(ReduceError::Invalid(format!("{} needs at least one interface", config.method.name())))
        }
        Method::CraigBampton | Method::Guyan if config.reference == Reference::Free && !config.orthonormalize => {
            return Err(ReduceError::Invalid(format!(
                "reference 'free' with {} requires orthonormalize = true: the rigid-body content of the constraint \
                 modes is removed through the reduced eigenproblem",
                config.method.name()
            )))
        }
        _ => {}
    }
    Ok(())
}

/// Reduces the assembled part and reports how (see the module
/// documentation). `assembly` must be of `mesh` (same nodes).
pub fn run(
    mesh: &Mesh,
    assembly: &Assembly,
    config: &ReductionConfig,
    progress: &mut dyn FnMut(ReduceProgress),
) -> Result<Reduction, ReduceError> {
    validate(config)?;
    let mut report = ReductionReport {
        full_dofs: 3 * mesh.nodes.len(),
        ..Default::default()
    };
    progress(ReduceProgress::Stage {
        stage: "constraints",
    });
    let t = Instant::now();
    let model = ConstrainedModel::build(mesh, assembly, config)?;
    report.timing("constraints", t.elapsed().as_secs_f64());
    report.constrained_dofs = model.dof_count();
    report.interfaces = model
        .interfaces
        .iter()
        .map(|g| InterfaceReport {
            name: g.name.clone(),
            coupling: g.coupling,
            nodes: g.nodes.len(),
            weights: match g.weight_kind {
                facets::WeightKind::Area => "area",
                facets::WeightKind::Length => "length",
                facets::WeightKind::Equal => "equal",
            },
            measure: g.weights.iter().sum(),
            master_mesh: g.master,
            master_body: model.frame.to_body(g.master),
        })
        .collect();
    let t = Instant::now();
    // Craig–Bampton solves the stiffening loads with its factor of K_ii.
    let condensed = matches!(config.method, Method::CraigBampton | Method::Guyan);
    let loads = if config.stiffening && condensed {
        let cases = stiffening::cases(config);
        Some(stiffening::loads(
            mesh,
            assembly,
            &model,
            &config.reference,
            &cases,
        )?)
    } else {
        None
    };
    let t_loads = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (basis, statics) = match config.method {
        Method::Modal => {
            progress(ReduceProgress::Stage { stage: "modal" });
            let b = modal::basis(mesh, &model, config, &mut report, progress)?;
            report.timing("modal", t.elapsed().as_secs_f64());
            (b, None)
        }
        Method::CraigBampton | Method::Guyan => {
            craig_bampton::basis(mesh, &model, config, loads, &mut report, progress)?
        }
    };
    progress(ReduceProgress::Stage { stage: "output" });
    let t = Instant::now();
    let (mut basis, check) = finish::finish(mesh, assembly.scalar_mass.as_ref(), &model, basis);
    report.mean_axis = check;
    report.timing("output", t.elapsed().as_secs_f64());
    if config.stiffening {
        progress(ReduceProgress::Stage {
            stage: "stiffening",
        });
        let t = Instant::now();
        let s = stiffening::stage(
            mesh,
            assembly,
            &model,
            config,
            statics,
            basis.modes.as_ref(),
            &mut report,
        )?;
        basis.stiffening = Some(s);
        report.timing("stiffening", t_loads + t.elapsed().as_secs_f64());
    }
    Ok(Reduction { basis, report })
}
