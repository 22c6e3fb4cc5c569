//! Progress reports of a solve.

/// Progress reports (the solver prints nothing).
#[derive(Clone, Debug)]
pub enum Progress {
    /// Pattern union and symbolic analysis done.
    Analysed {
        dofs: usize,
        factor_nnz: usize,
        seconds: f64,
    },
    /// A numeric factorisation of `K − σM` done.
    Factorised {
        shift: f64,
        ldlt: bool,
        seconds: f64,
    },
    /// One Lanczos cycle: `converged` of `wanted` pass the residual estimate
    /// `‖T x − θ x‖_M / |θ|` ≤ tolerance.
    Iteration {
        cycle: usize,
        basis: usize,
        wanted: usize,
        converged: usize,
        worst_estimate: f64,
    },
    /// True residuals computed: `accepted` of `wanted` pass.
    Verified {
        cycle: usize,
        accepted: usize,
        wanted: usize,
        worst_residual: f64,
    },
    /// A Sturm count: `negatives` eigenvalues below `shift`.
    SturmCount { shift: f64, negatives: usize },
}
