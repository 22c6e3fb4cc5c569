//! What a solve computes and how: the options and the solver's constants.

use crate::sparse::FillOrdering;
use faer::Mat;

/// Default block size (see the `eigen` module documentation, "Why a block
/// method").
pub const DEFAULT_BLOCK_SIZE: usize = 8;
/// `ε` of the automatic shift `σ = −ε λ_d`.
pub const AUTO_SHIFT_FRACTION: f64 = 1e-9;
/// Largest block size chosen automatically to hold the rigid modes.
pub const MAX_RIGID_BLOCK: usize = 24;
/// Problems with at most this many DOFs fall back to a dense solve when the
/// Krylov basis would not fit (`nev` close to `n`).
pub const DENSE_LIMIT: usize = 3000;

/// What to compute and how.
#[derive(Clone, Debug)]
pub struct EigenOptions {
    /// Number of modes wanted (elastic modes only if `exclude_rigid`).
    /// `0` with `max_eigenvalue` set means "all modes below the cutoff".
    /// With both set, `count` is an upper bound.
    pub count: usize,
    /// Cutoff `λ_max = (2π f_max)²`: only modes with `λ ≤ λ_max`.
    pub max_eigenvalue: Option<f64>,
    /// Fixed shift σ. `None`: automatic, below the spectrum. An interior
    /// shift (`K − σM` indefinite) uses `LDLᵀ` and returns the modes nearest σ.
    pub shift: Option<f64>,
    /// `count` counts elastic modes only; rigid modes are still returned, in
    /// front, flagged in [`EigenSolution::rigid`](super::EigenSolution::rigid).
    pub exclude_rigid: bool,
    /// Acceptance threshold on the true relative residual (default 1e-8).
    pub tolerance: f64,
    /// Block size `b` (default [`DEFAULT_BLOCK_SIZE`]).
    pub block_size: usize,
    /// Maximum number of Lanczos cycles (thick restarts + 1).
    pub max_iterations: usize,
    /// Columns of the Lanczos basis before a thick restart. `None`:
    /// automatic, `≈ 5 ×` the wanted pairs (see `config::preferred_basis`);
    /// never below `max(2 nev, nev + 3 b)`.
    pub max_basis: Option<usize>,
    /// Run the Sturm check (on by default).
    pub sturm_check: bool,
    /// `τ_rel`: rigid if `|λ| ≤ τ_rel λ_e` (default 1e-6).
    pub rigid_tolerance: f64,
    /// Seed of the random start block.
    pub seed: u64,
    /// Fill-reducing ordering of the sparse factorisations (default
    /// [`FillOrdering::Auto`]; the Sturm check always uses `Auto`).
    pub ordering: FillOrdering,
    /// Known modes of eigenvalue 0 (n × q, q ≤ n/2), e.g. the rigid-body
    /// modes of a free part ([`rigid_body_modes`](super::rigid_body_modes)):
    /// M-orthonormalised, locked in the Lanczos basis from the start and
    /// returned flagged rigid, so that the iteration spends no work on them
    /// (`deflate.rs`). They must lie in the null space of `K` (Rayleigh
    /// quotients `≤ RIGID_ABSOLUTE · λ_d`), else
    /// [`EigenError::InvalidOption`](super::EigenError::InvalidOption).
    pub rigid_modes: Option<Mat<f64>>,
}

impl Default for EigenOptions {
    fn default() -> Self {
        Self {
            count: 10,
            max_eigenvalue: None,
            shift: None,
            exclude_rigid: false,
            tolerance: 1e-8,
            block_size: DEFAULT_BLOCK_SIZE,
            max_iterations: 100,
            max_basis: None,
            sturm_check: true,
            rigid_tolerance: 1e-6,
            seed: 0x5EED_F00D,
            ordering: FillOrdering::Auto,
            rigid_modes: None,
        }
    }
}
