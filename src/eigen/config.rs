//! What the iteration is told (which pairs, how accurate, which block and
//! basis) and what it counts.

use super::deflate::Known;
use super::solution::EigenStats;
use faer::Par;

/// Which Ritz values are wanted first.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Order {
    /// Largest θ first (σ below the spectrum: lowest λ first).
    Largest,
    /// Largest |θ| first (interior shift: λ nearest σ first).
    Magnitude,
}

/// How many pairs are wanted, possibly depending on the rigid modes found.
#[derive(Copy, Clone, Debug)]
pub(crate) struct Target {
    /// Wanted modes, not counting rigid ones if `exclude_rigid`.
    pub count: usize,
    pub exclude_rigid: bool,
    /// Upper bound on the total (e.g. the Sturm count below λ_max).
    pub cap: usize,
}

impl Target {
    /// Pairs wanted in a problem of `n` DOFs when `rigid` of them are rigid:
    /// `count` (plus `rigid` if those are excluded), at most `cap` and `n`.
    pub fn wanted(&self, rigid: usize, n: usize) -> usize {
        let want = if self.exclude_rigid {
            self.count.saturating_add(rigid)
        } else {
            self.count
        };
        want.min(self.cap).min(n)
    }
}

/// Memory for the basis `V` and `M V` (bytes) above which the preferred
/// basis is shortened (see [`preferred_basis`]).
const BASIS_BYTES: usize = 4 << 30;

/// Basis size for `nev` wanted pairs with block `b`: `≈ 2 nev`, at least
/// `nev + 3b`, a multiple of `b`.
pub(crate) fn basis_size(nev: usize, b: usize) -> usize {
    (2 * nev).max(nev + 3 * b).div_ceil(b) * b
}

/// Columns of the basis before a thick restart, for `n` rows: `≈ 5 nev`,
/// at least `nev + 10 b`, so that a few tens of wanted pairs usually converge
/// without any restart (20 modes to 1e-8 at b = 8 took 96 columns on the
/// 122k-DOF beam; a restart discards Krylov information, costs two n × p × k
/// products, and was paid four times with a `2 nev` basis). Bounded by
/// [`BASIS_BYTES`] for `V` and `M V` together, and by `n − b`; never below
/// [`basis_size`]. `cap` (the option `max_basis`) replaces `5 nev`.
pub(crate) fn preferred_basis(nev: usize, b: usize, n: usize, cap: Option<usize>) -> usize {
    let want = cap.unwrap_or((5 * nev).max(nev + 10 * b)).div_ceil(b) * b;
    let memory = (BASIS_BYTES / (16 * n.max(1))).saturating_sub(b) / b * b;
    let fit = n.saturating_sub(b) / b * b;
    want.min(memory).min(fit).max(basis_size(nev, b))
}

/// How the iteration runs: block size, accuracy, cycles and basis, which
/// Ritz values first, the spectrum scale and the known rigid modes.
pub(crate) struct Config {
    pub block: usize,
    pub tolerance: f64,
    pub max_cycles: usize,
    /// See [`super::EigenOptions::max_basis`].
    pub max_basis: Option<usize>,
    pub seed: u64,
    pub order: Order,
    pub par: Par,
    /// Median of `K_ii / M_ii` (spectrum scale for rigid classification).
    pub lambda_diag: f64,
    pub rigid_tolerance: f64,
    /// Known rigid modes, locked from the start (`deflate.rs`).
    pub known: Option<Known>,
}

/// Counters and timings.
#[derive(Clone, Debug, Default)]
pub(crate) struct Counters {
    pub block_solves: usize,
    pub rhs_solved: usize,
    pub spmm_columns: usize,
    pub cycles: usize,
    pub second_passes: usize,
    pub deflations: usize,
    pub purifications: usize,
    pub refinements: usize,
    pub solve_seconds: f64,
    pub ortho_seconds: f64,
    pub spmm_seconds: f64,
    pub gs_seconds: f64,
    pub restart_seconds: f64,
    pub ritz_seconds: f64,
}

impl Counters {
    /// Adds the counters and timings to the solve's statistics.
    pub fn add_to(&self, stats: &mut EigenStats) {
        stats.block_solves += self.block_solves;
        stats.rhs_solved += self.rhs_solved;
        stats.spmm_columns += self.spmm_columns;
        stats.cycles += self.cycles;
        stats.second_passes += self.second_passes;
        stats.deflations += self.deflations;
        stats.purifications += self.purifications;
        stats.refinements += self.refinements;
        stats.solve_seconds += self.solve_seconds;
        stats.ortho_seconds += self.ortho_seconds;
        stats.spmm_seconds += self.spmm_seconds;
        stats.gs_seconds += self.gs_seconds;
        stats.restart_seconds += self.restart_seconds;
        stats.ritz_seconds += self.ritz_seconds;
    }
}
