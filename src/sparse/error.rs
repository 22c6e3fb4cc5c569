//! Errors of the direct solver. None of them panics.

use super::kind::FactorFailure;

/// Why an analysis, a factorisation, a solve or a count could not be done.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SparseError {
    /// The matrices or the right-hand sides do not fit together.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// A value of the lower triangle of `K` or `M` (the part that is read)
    /// is infinite or NaN.
    #[error("{matrix} has a non-finite value in the lower triangle of column {column}")]
    NonFinite {
        /// `"K"` or `"M"`.
        matrix: &'static str,
        /// The first column (original numbering) holding one.
        column: usize,
    },
    /// The shift σ is infinite or NaN.
    #[error("the shift σ = {shift} is not finite")]
    InvalidShift {
        /// The shift given.
        shift: f64,
    },
    /// The ordering or the symbolic analysis could not be made (e.g. a
    /// pattern beyond the 32-bit graphs of the ordering).
    #[error("symbolic analysis of the pattern of K − σM failed: {0}")]
    Analysis(String),
    /// `LLᵀ` met a non-positive pivot.
    #[error("K − σM is not positive definite at σ = {shift:e} (LLᵀ met a non-positive pivot)")]
    NotPositiveDefinite {
        /// The shift σ of the factorisation.
        shift: f64,
    },
    /// `LDLᵀ` met an exactly zero pivot: σ is (numerically) an eigenvalue
    /// of the pencil, or a leading minor vanishes in the fill-reducing order.
    #[error("LDLᵀ of K − σM met a zero pivot at σ = {shift:e}: σ is (numerically) an eigenvalue; move it slightly")]
    ZeroPivot {
        /// The shift σ of the factorisation.
        shift: f64,
    },
}

impl FactorFailure {
    /// The public error of this failure at the shift σ.
    pub(crate) fn at(self, shift: f64) -> SparseError {
        match self {
            FactorFailure::NotPositiveDefinite => SparseError::NotPositiveDefinite { shift },
            FactorFailure::ZeroPivot => SparseError::ZeroPivot { shift },
        }
    }
}
