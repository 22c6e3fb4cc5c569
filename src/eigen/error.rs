//! Errors of the eigen solver.

/// Errors of the eigen solver. None of them panics.
#[derive(Debug, thiserror::Error)]
pub enum EigenError {
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    #[error("{count} modes requested but the problem has only {n} degrees of freedom")]
    CountTooLarge { count: usize, n: usize },
    #[error("invalid option: {0}")]
    InvalidOption(String),
    #[error("{matrix} contains a non-finite value (column {column})")]
    NonFinite { matrix: &'static str, column: usize },
    #[error("M is not positive definite: diagonal entry {dof} is {value:e}")]
    MassNotPositive { dof: usize, value: f64 },
    #[error("K − σM is not positive definite at σ = {shift:e}; K must be positive semi-definite (check materials and element orientation) or give an explicit shift below the lowest eigenvalue")]
    NotPositiveDefinite { shift: f64 },
    #[error("factorisation of K − σM failed at σ = {shift:e}: {message}")]
    Factorisation { shift: f64, message: String },
    #[error("no convergence after {cycles} Lanczos cycles: {converged} of {wanted} modes converged, worst true residual {worst_residual:e}; increase max_iterations or the block size")]
    NoConvergence {
        cycles: usize,
        converged: usize,
        wanted: usize,
        worst_residual: f64,
    },
    #[error("Lanczos breakdown: {0}")]
    Breakdown(String),
    #[error(
        "too many modes for the problem size: the Krylov basis does not fit in n (use fewer modes)"
    )]
    Capacity,
    /// The direct solver failed where the eigen solver has nothing to add
    /// (the analysis of the pattern, an input it refuses).
    #[error(transparent)]
    Sparse(#[from] crate::sparse::SparseError),
}
