//! Which numeric factorisation is computed, and how one fails inside the
//! supernodal kernels (a leaf: the pencil and the supernodal tree both use
//! these, neither through the other).

/// Which numeric factorisation of `A(σ) = K − σM` to compute.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum FactorKind {
    /// `P A Pᵀ = L Lᵀ` (Cholesky): fails unless `A` is numerically
    /// positive definite.
    Llt,
    /// `P A Pᵀ = L D Lᵀ` with unit `L` and diagonal `D`, no pivoting: works
    /// for an indefinite `A` whose leading minors in the chosen order are
    /// nonzero, and gives its inertia (the signs of `D`).
    Ldlt,
}

/// Why a supernode could not be factored (the kernels' error; the public
/// one, with the shift, is [`super::SparseError`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum FactorFailure {
    /// `LLᵀ` met a non-positive pivot: `A(σ)` is not positive definite.
    NotPositiveDefinite,
    /// `LDLᵀ` met an exactly zero pivot (σ is an eigenvalue of the pencil,
    /// or an unlucky leading minor).
    ZeroPivot,
}
