//! What a reduction reports besides its basis: progress, the eigen solves,
//! the interfaces, mean-axis residuals, timings and warnings.

use super::basis::Coupling;
use crate::eigen::{EigenSolution, EigenStats};

/// Progress reports (the library prints nothing).
#[derive(Clone, Debug)]
pub enum ReduceProgress {
    /// A stage starts (`constraints`, `modal`, `constraint modes`,
    /// `fixed-interface modes`, `orthonormalize`, `output`, `stiffening`).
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
/// [`mean_axis_check`](super::mean_axis_check)); meaningful for the free reference condition.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeanAxisCheck {
    /// `max |∫ρ u dV| / √(m ∫ρ|u|² dV)`.
    pub translation: f64,
    /// `max |∫ρ x̄ × u dV| / √(∫ρ|x̄|² dV ∫ρ|u|² dV)`.
    pub rotation: f64,
}

/// The static solutions of the stiffening load cases.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StiffeningSummary {
    /// Number of load cases.
    pub cases: usize,
    /// Largest normwise backward error `‖K_z u − f‖ / ‖ |K_z| |u| + |f| ‖`
    /// (free: `f = f̃`, the relieved load).
    pub residual: f64,
    /// Free: largest reaction of the temporary 3-2-1 support in the same
    /// measure (≈ 0: the relieved loads are self-balanced); 0 otherwise.
    pub reaction: f64,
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
    /// The stiffening statics, when computed.
    pub stiffening: Option<StiffeningSummary>,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eigen::SturmCheck;
    use faer::Mat;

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
