//! The plan of a solve once the pencil is analysed: the wanted pairs, the
//! block size and configuration of the iteration, dense or sparse, and
//! whether the Sturm count may run beside the iteration.

use super::config::{basis_size, preferred_basis, Config, Order, Target};
use super::deflate;
use super::error::EigenError;
use super::input::Problem;
use super::options::MAX_RIGID_BLOCK;
use crate::sparse::Pencil;

/// How a solve proceeds after the analysis.
pub(crate) struct Plan {
    /// Wanted modes and their cap (the cutoff count).
    pub target: Target,
    /// Configuration of the iteration (also read by the dense solve).
    pub cfg: Config,
    /// Rigid modes expected: at most 6 per connected part of the pattern of
    /// `K`.
    pub rigid_guess: usize,
    /// Sturm count `(σ', ν(σ'))` at the cutoff `λ_max`, when one is given.
    pub cutoff: Option<(f64, usize)>,
    /// The Krylov basis would not fit in `n`: dense solve.
    pub dense: bool,
    /// The Sturm count may run beside the iteration, at a predicted shift
    /// (automatic shift, no cutoff count, and memory for it).
    pub concurrent: bool,
}

impl Plan {
    /// The plan for `target` on a pattern of `parts` connected parts. The
    /// block holds the expected rigid modes (up to [`MAX_RIGID_BLOCK`]) so
    /// that the first block captures the whole rigid eigenspace (a block
    /// Krylov space holds at most `b` copies of an eigenvalue); the known
    /// rigid modes are checked and prepared ([`deflate::prepare`]).
    pub fn new(
        pb: &Problem<'_>,
        pencil: &Pencil,
        target: Target,
        cutoff: Option<(f64, usize)>,
        parts: usize,
    ) -> Result<Self, EigenError> {
        let (options, n) = (pb.options, pb.n());
        let rigid_guess = 6 * parts;
        let b = options
            .block_size
            .max(rigid_guess.min(MAX_RIGID_BLOCK))
            .min(n);
        let cfg = Config {
            block: b,
            tolerance: options.tolerance,
            max_cycles: options.max_iterations,
            max_basis: options.max_basis,
            seed: options.seed,
            order: Order::Largest,
            par: pb.par,
            lambda_diag: pb.lambda_diag,
            rigid_tolerance: options.rigid_tolerance,
            known: options
                .rigid_modes
                .as_ref()
                .map(|r| deflate::prepare(pb.k, pb.m, r.as_ref(), pb.lambda_diag))
                .transpose()?,
        };
        let nev0 = target.wanted(rigid_guess, n);
        let dense = basis_size(nev0, b) + b > n;
        let concurrent = options.sturm_check
            && options.shift.is_none()
            && cutoff.is_none()
            && room_for_sturm_count(pencil, n * (preferred_basis(nev0, b, n, cfg.max_basis) + b));
        Ok(Self {
            target,
            cfg,
            rigid_guess,
            cutoff,
            dense,
            concurrent,
        })
    }
}

/// Whether the Sturm count fits comfortably in memory beside the iteration:
/// the iteration's factor, its basis `V` and `M V` (`basis` entries each),
/// and the count's estimate ([`Pencil::negative_pivots_memory`]) below 80 % of
/// `MemAvailable` (read before the iteration allocates).
fn room_for_sturm_count(pencil: &Pencil, basis: usize) -> bool {
    let need = 8.0 * (pencil.factor_nnz() + 2 * basis) as f64
        + pencil.negative_pivots_memory(rayon::current_num_threads());
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("MemAvailable:"))
            .and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            })
    });
    available.is_some_and(|kb| need < 0.8 * kb * 1024.0)
}
