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
mod modal;
pub mod model;
mod sparse;
mod spec;

pub use basis::{BodyFrame, Coupling, Interface, ModeInfo, ModeKind, ReducedBasis};
pub use error::ReduceError;
pub use finish::mean_axis_check;
pub use model::{ConstrainedModel, DofKind};
pub use spec::{InterfaceSpec, Method, ReductionConfig, Reference, DEFAULT_MODES};

use crate::eigen::{EigenSolution, EigenStats};
use crate::fem::Assembly;
use crate::mesh::Mesh;
use faer::Mat;
use std::time::Instant;

/// Progress reports (the library prints nothing).
#[derive(Clone, Debug)]
pub enum ReduceProgress {
    /// A stage starts (`constraints`, `modal`, `constraint modes`,
    /// `fixed-interface modes`, `orthonormalize`, `output`).
    Stage { stage: &'static str },
    /// A report of the eigen solver during `stage`.
    Eigen {
        stage: &'static str,
        progress: crate::eigen::Progress,
    },
}

/// Summary of one eigen solve.
#[derive(Clone, Debug)]
pub struct EigenSummary {
    /// Which problem (`modal`, `fixed-interface modes`).
    pub stage: &'static str,
    /// Modes returned (rigid ones included).
    pub modes: usize,
    /// Largest true relative residual.
    pub max_residual: f64,
    /// Sturm check verdict, if run.
    pub sturm_passed: Option<bool>,
    /// Solver statistics.
    pub stats: EigenStats,
}

/// Largest linearised mean-axis residuals of the nodal shapes (see
/// [`mean_axis_check`]); meaningful for the free reference condition.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeanAxisCheck {
    /// `max |∫ρ u dV| / √(m ∫ρ|u|² dV)`.
    pub translation: f64,
    /// `max |∫ρ x̄ × u dV| / √(∫ρ|x̄|² dV ∫ρ|u|² dV)`.
    pub rotation: f64,
}

/// What an interface became.
#[derive(Clone, Debug)]
pub struct InterfaceReport {
    /// Group name.
    pub name: String,
    /// RBE2 or RBE3.
    pub coupling: Coupling,
    /// Nodes of the group.
    pub nodes: usize,
    /// Weights: "area", "length" or "equal".
    pub weights: &'static str,
    /// Sum of the weights (area \[m²\], length \[m\] or node count).
    pub measure: f64,
    /// Master node, mesh frame \[m\].
    pub master_mesh: [f64; 3],
    /// Master node, body frame \[m\].
    pub master_body: [f64; 3],
}

/// Diagnostics of a reduction.
#[derive(Clone, Debug, Default)]
pub struct ReductionReport {
    /// DOFs of the mesh, `3n`.
    pub full_dofs: usize,
    /// Retained coordinates after interfaces and the reference condition.
    pub constrained_dofs: usize,
    /// Craig–Bampton boundary DOFs (master DOFs).
    pub boundary_dofs: usize,
    /// Interfaces.
    pub interfaces: Vec<InterfaceReport>,
    /// Eigen solves.
    pub eigen: Vec<EigenSummary>,
    /// Craig–Bampton fixed-interface normal-mode frequencies \[Hz\].
    pub normal_mode_hz: Vec<f64>,
    /// Free body: the rigid-body frequencies that were dropped \[Hz\] (≈ 0).
    pub dropped_rigid_hz: Vec<f64>,
    /// Mean-axis residuals of the final basis.
    pub mean_axis: MeanAxisCheck,
    /// Wall-clock seconds per stage.
    pub timings: Vec<(&'static str, f64)>,
    /// Non-fatal remarks.
    pub warnings: Vec<String>,
}

impl ReductionReport {
    pub(crate) fn timing(&mut self, stage: &'static str, seconds: f64) {
        self.timings.push((stage, seconds));
    }

    /// Records an eigen solve: its summary, and its warnings (a failed
    /// Sturm check, the solver's own remarks) under the stage's name.
    pub(crate) fn record_eigen(&mut self, stage: &'static str, sol: &EigenSolution) {
        let sturm_passed = sol.sturm.as_ref().map(|s| s.passed);
        if sturm_passed == Some(false) {
            self.warnings.push(format!(
                "{stage}: the Sturm check failed; a mode may have been skipped"
            ));
        }
        self.warnings
            .extend(sol.stats.warnings.iter().map(|w| format!("{stage}: {w}")));
        self.eigen.push(EigenSummary {
            stage,
            modes: sol.eigenvalues.len(),
            max_residual: sol.residuals.iter().cloned().fold(0.0, f64::max),
            sturm_passed,
            stats: sol.stats.clone(),
        });
    }

    /// Total wall-clock seconds of the recorded stages.
    pub fn total_seconds(&self) -> f64 {
        self.timings.iter().map(|t| t.1).sum()
    }
}

/// A basis with its report.
#[derive(Clone, Debug)]
pub struct Reduction {
    /// The reduced basis.
    pub basis: ReducedBasis,
    /// Diagnostics.
    pub report: ReductionReport,
}

/// A basis in retained coordinates, before expansion, with its reduced
/// matrices `K_ff = Φ_zᵀ K_z Φ_z`, `M_ff = Φ_zᵀ M_z Φ_z` (each method forms
/// them in the way that avoids cancellation, see `craig_bampton`).
pub(crate) struct Basis {
    pub vectors: Mat<f64>,
    pub info: Vec<ModeInfo>,
    pub stiffness: Mat<f64>,
    pub mass: Mat<f64>,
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
    let basis = match config.method {
        Method::Modal => {
            progress(ReduceProgress::Stage { stage: "modal" });
            let b = modal::basis(mesh, &model, config, &mut report, progress)?;
            report.timing("modal", t.elapsed().as_secs_f64());
            b
        }
        Method::CraigBampton | Method::Guyan => {
            craig_bampton::basis(mesh, &model, config, &mut report, progress)?
        }
    };
    progress(ReduceProgress::Stage { stage: "output" });
    let t = Instant::now();
    let (basis, check) = finish::finish(mesh, assembly.scalar_mass.as_ref(), &model, basis);
    report.mean_axis = check;
    report.timing("output", t.elapsed().as_secs_f64());
    Ok(Reduction { basis, report })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eigen::SturmCheck;

    #[test]
    fn eigen_warnings_reach_the_report() {
        let solution = |passed: bool, warnings: Vec<String>| EigenSolution {
            eigenvalues: vec![4.0],
            modes: Mat::zeros(3, 1),
            residuals: vec![2e-8],
            residual_floors: vec![3e-8],
            rigid: vec![false],
            sturm: Some(SturmCheck {
                shift: 4.1,
                negatives: usize::from(passed),
                expected: 1,
                passed,
                lower: None,
            }),
            stats: EigenStats {
                warnings,
                ..Default::default()
            },
        };
        let mut report = ReductionReport::default();
        report.record_eigen("modal", &solution(true, vec![]));
        assert!(report.warnings.is_empty());
        report.record_eigen(
            "modal",
            &solution(true, vec!["residual at rounding level".into()]),
        );
        report.record_eigen("fixed-interface modes", &solution(false, vec![]));
        assert_eq!(
            report.warnings,
            [
                "modal: residual at rounding level",
                "fixed-interface modes: the Sturm check failed; a mode may have been skipped"
            ]
        );
        assert_eq!(report.eigen.len(), 3);
        assert_eq!(report.eigen[2].sturm_passed, Some(false));
    }
}
