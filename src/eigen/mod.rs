//! Lowest modes of the generalised symmetric problem `K φ = λ M φ`.
//!
//! Our own shift-invert **block Lanczos** on faer's sparse factorisations —
//! no ARPACK, no dense solver for large problems (see `DESIGN.md`, "Eigen
//! solver (arpack-free)").
//!
//! # Method
//!
//! 1. **Pencil.** `A(σ) = K − σM` on the union of the two patterns, lower
//!    triangle; one symbolic analysis (AMD on the compressed node graph,
//!    supernodal structure) reused for every shift ([`factor`]).
//! 2. **Shift.** Unless given, `σ = −ε λ_d` with `λ_d = median_i K_ii/M_ii`
//!    and `ε =` [`AUTO_SHIFT_FRACTION`]. `λ_d` is of the order of the top of
//!    the spectrum (`c²/h²` for an FE mesh of size `h`), while the first
//!    elastic eigenvalue of a part is `≳ (h/L)²·(t/L)² λ_d`; `ε` is chosen so
//!    that `|σ|` is a small fraction of it for all but extremely slender, very
//!    fine meshes. σ < 0 makes `A(σ) = K + |σ|M` SPD even when `K` is singular
//!    (free-free: 6 rigid modes per connected part), so the supernodal `LLᵀ`
//!    is used. If the first Rayleigh–Ritz step shows `|σ|` to be larger than
//!    [`RESHIFT_RATIO`] × the first elastic eigenvalue (slow convergence), the
//!    pencil is refactored once at `σ = −ε' λ_e` with the estimate `λ_e`.
//! 3. **Lanczos.** `T = A⁻¹M`, block size `b` (default
//!    [`DEFAULT_BLOCK_SIZE`]), M-inner product, full reorthogonalisation
//!    (two passes), thick restart, Rayleigh–Ritz with faer's dense
//!    self-adjoint eigensolver, acceptance on the true residual
//!    `ρ = ‖Kφ − λMφ‖ / max(‖Kφ‖, λ_e‖Mφ‖)` ([`lanczos`]).
//! 4. **Rigid modes** are those with `|λ| ≤ max(τ_abs λ_d, τ_rel λ_e)`
//!    ([`classify_rigid`]).
//! 5. **Sturm check** ([`sturm`]): `LDLᵀ` of `K − σ'M` with σ' just above the
//!    last returned eigenvalue; the number of negative pivots is the number
//!    of eigenvalues below σ' and must equal the number returned below σ'.
//!
//! # Why a block method, and why `b = 8`
//!
//! The cost is dominated by the triangular solves with the factor `L`, which
//! are memory-bound for one right-hand side: `L` is streamed from memory once
//! per solve whatever the number of columns, and the supernodal kernels turn
//! into BLAS-3 for a block. Eight columns fill one cache line of `f64` per
//! row in the sparse `M`-products, cover the 6-fold rigid-body eigenvalue of a
//! free part (and the 2–3-fold symmetric multiplicities of symmetric parts)
//! in a single block, and keep the basis small (`≈ 2·nev` columns).
//!
//! The results are deterministic: seeded start blocks, fixed-order
//! reductions, faer's deterministic factorisations.

mod constraints;
pub(crate) mod factor;
pub(crate) mod lanczos;
mod ops;
pub mod sturm;

pub use constraints::{expand, restrict, ConstraintError};
pub use sturm::{count_below, sturm_check, SturmCheck};

use factor::{FactorFailure, FactorKind, Pencil};
use faer::sparse::SparseColMatRef;
use faer::{Mat, Par};
use lanczos::{Config, Counters, Order, Target};
use std::time::Instant;

/// Default block size (see the module documentation).
pub const DEFAULT_BLOCK_SIZE: usize = 8;
/// `ε` of the automatic shift `σ = −ε λ_d`.
pub const AUTO_SHIFT_FRACTION: f64 = 1e-9;
/// Refactor when `|σ| > RESHIFT_RATIO · λ_e` after the first cycle.
pub const RESHIFT_RATIO: f64 = 0.2;
/// Fraction of `λ_e` used by the refined shift.
pub const RESHIFT_FRACTION: f64 = 0.01;
/// `τ_abs`: `|λ| ≤ τ_abs λ_d` is zero at double precision for any FE mesh.
pub const RIGID_ABSOLUTE: f64 = 1e-12;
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
    /// front, flagged in [`EigenSolution::rigid`].
    pub exclude_rigid: bool,
    /// Acceptance threshold on the true relative residual (default 1e-8).
    pub tolerance: f64,
    /// Block size `b` (default [`DEFAULT_BLOCK_SIZE`]).
    pub block_size: usize,
    /// Maximum number of Lanczos cycles (Rayleigh–Ritz + restart).
    pub max_iterations: usize,
    /// Run the Sturm check (on by default).
    pub sturm_check: bool,
    /// `τ_rel`: rigid if `|λ| ≤ τ_rel λ_e` (default 1e-6).
    pub rigid_tolerance: f64,
    /// Seed of the random start block.
    pub seed: u64,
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
            sturm_check: true,
            rigid_tolerance: 1e-6,
            seed: 0x5EED_F00D,
        }
    }
}

/// Counters and timings of one solve.
#[derive(Clone, Debug, Default)]
pub struct EigenStats {
    /// Shift σ of the Lanczos factorisation.
    pub shift: f64,
    /// `λ_d = median K_ii / M_ii`.
    pub lambda_diag: f64,
    pub block_size: usize,
    /// Stored entries of the factor `L`.
    pub factor_nnz: usize,
    /// Numeric factorisations (Lanczos, reshifts, Sturm counts).
    pub factorisations: usize,
    pub block_solves: usize,
    pub rhs_solved: usize,
    /// Columns multiplied by `K` or `M`.
    pub spmm_columns: usize,
    /// Rayleigh–Ritz cycles (restarts + 1).
    pub cycles: usize,
    /// Expansion steps that needed a second Gram–Schmidt pass.
    pub second_passes: usize,
    /// Blocks completed with random directions (invariant subspace reached).
    pub deflations: usize,
    /// Restarts that locked the rigid modes and discarded the rest (see
    /// the `lanczos` module).
    pub purifications: usize,
    pub symbolic_seconds: f64,
    /// Numeric factorisations for the Lanczos shift(s).
    pub factor_seconds: f64,
    /// Triangular solves.
    pub solve_seconds: f64,
    /// Orthogonalisation and M-products.
    pub ortho_seconds: f64,
    /// Rayleigh–Ritz and true residuals.
    pub ritz_seconds: f64,
    /// Sturm factorisations.
    pub sturm_seconds: f64,
    pub total_seconds: f64,
    /// Solved with the dense fallback (tiny problems only).
    pub dense: bool,
}

/// The modes found, sorted by eigenvalue.
#[derive(Clone, Debug)]
pub struct EigenSolution {
    /// `λ_i` (rad²/s²), ascending (Rayleigh quotients `φᵀKφ / φᵀMφ`).
    pub eigenvalues: Vec<f64>,
    /// `Φ` (n × m), `ΦᵀMΦ = I`; each column's largest entry is positive.
    pub modes: Mat<f64>,
    /// `‖Kφ − λMφ‖₂ / max(‖Kφ‖₂, λ_e‖Mφ‖₂)` per mode.
    pub residuals: Vec<f64>,
    /// Rounding level of each residual, `ε ‖|K||φ| + |λ||M||φ|‖₂ / (same
    /// denominator)`: a mode is accepted when `ρ ≤ max(tolerance, 10·floor)`.
    /// The floor is `≈ ε λ_d / λ` and exceeds 1e-8 for the lowest modes of
    /// fine meshes of slender parts.
    pub residual_floors: Vec<f64>,
    /// Rigid-body flags (`|λ| ≤ max(τ_abs λ_d, τ_rel λ_e)`).
    pub rigid: Vec<bool>,
    pub sturm: Option<SturmCheck>,
    pub stats: EigenStats,
}

impl EigenSolution {
    /// Number of rigid modes found.
    pub fn rigid_count(&self) -> usize {
        self.rigid.iter().filter(|&&r| r).count()
    }
    /// Frequencies `√max(λ,0) / 2π` in Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues.iter().map(|&l| frequency_hz(l)).collect()
    }
}

/// Progress reports (the solver prints nothing).
#[derive(Clone, Debug)]
pub enum Progress {
    /// Pattern union and symbolic analysis done.
    Analysed { dofs: usize, factor_nnz: usize, seconds: f64 },
    /// A numeric factorisation of `K − σM` done.
    Factorised { shift: f64, ldlt: bool, seconds: f64 },
    /// One Lanczos cycle: `converged` of `wanted` pass the residual estimate
    /// `‖T x − θ x‖_M / |θ|` ≤ tolerance.
    Iteration { cycle: usize, basis: usize, wanted: usize, converged: usize, worst_estimate: f64 },
    /// True residuals computed: `accepted` of `wanted` pass.
    Verified { cycle: usize, accepted: usize, wanted: usize, worst_residual: f64 },
    /// A Sturm count: `negatives` eigenvalues below `shift`.
    SturmCount { shift: f64, negatives: usize },
}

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
    #[error("no convergence after {cycles} Lanczos cycles: {converged} of {wanted} modes converged, worst residual estimate {worst_residual:e}; increase max_iterations or the block size")]
    NoConvergence { cycles: usize, converged: usize, wanted: usize, worst_residual: f64 },
    #[error("Lanczos breakdown: {0}")]
    Breakdown(String),
    #[error("too many modes for the problem size: the Krylov basis does not fit in n (use fewer modes)")]
    Capacity,
}

/// `f = √max(λ, 0) / 2π` (Hz) for `λ = ω²`.
pub fn frequency_hz(lambda: f64) -> f64 {
    lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// `λ = (2π f)²` for a frequency in Hz.
pub fn eigenvalue_of_hz(f: f64) -> f64 {
    (2.0 * std::f64::consts::PI * f).powi(2)
}

/// Rigid-mode flags and the first elastic eigenvalue `λ_e`.
///
/// `λ_e = min { λ_i : λ_i > τ_abs λ_d }`; mode i is rigid iff
/// `|λ_i| ≤ max(τ_abs λ_d, τ_rel λ_e)`. A computed rigid eigenvalue is at
/// rounding level (`~ε_mach λ_d`) or, from a residual ρ, `~ρ² λ_e`; elastic
/// eigenvalues are `≥ τ_abs λ_d` for any mesh short of `L/h ~ 10⁶`.
pub fn classify_rigid(lambda: &[f64], lambda_diag: f64, rigid_tolerance: f64) -> (Vec<bool>, Option<f64>) {
    let floor = RIGID_ABSOLUTE * lambda_diag;
    let lambda_e = lambda.iter().cloned().filter(|&l| l > floor).reduce(f64::min);
    let threshold = floor.max(lambda_e.map_or(0.0, |e| rigid_tolerance * e));
    (lambda.iter().map(|&l| l.abs() <= threshold).collect(), lambda_e)
}

fn validate(k: SparseColMatRef<'_, usize, f64>, m: SparseColMatRef<'_, usize, f64>, o: &EigenOptions) -> Result<(), EigenError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != m.ncols() {
        return Err(EigenError::Dimension(format!("K is {}×{}, M is {}×{}: both must be square", k.nrows(), k.ncols(), m.nrows(), m.ncols())));
    }
    if m.nrows() != n {
        return Err(EigenError::Dimension(format!("K is {n}×{n} but M is {0}×{0}", m.nrows())));
    }
    if n == 0 {
        return Err(EigenError::Dimension("the problem has no degrees of freedom".into()));
    }
    if o.count == 0 && o.max_eigenvalue.is_none() {
        return Err(EigenError::InvalidOption("count = 0 and no max_eigenvalue: nothing to compute".into()));
    }
    if o.count > n {
        return Err(EigenError::CountTooLarge { count: o.count, n });
    }
    if !(o.tolerance > 0.0 && o.tolerance < 1.0) {
        return Err(EigenError::InvalidOption(format!("tolerance {} must be in (0, 1)", o.tolerance)));
    }
    if o.block_size == 0 || o.block_size > 64 {
        return Err(EigenError::InvalidOption(format!("block size {} must be in 1..=64", o.block_size)));
    }
    if o.max_iterations == 0 {
        return Err(EigenError::InvalidOption("max_iterations must be positive".into()));
    }
    if let Some(l) = o.max_eigenvalue {
        if !l.is_finite() {
            return Err(EigenError::InvalidOption(format!("max_eigenvalue {l} is not finite")));
        }
    }
    if let Some(s) = o.shift {
        if !s.is_finite() {
            return Err(EigenError::InvalidOption(format!("shift {s} is not finite")));
        }
    }
    for (name, a) in [("K", k), ("M", m)] {
        for j in 0..n {
            if a.val_of_col(j).iter().any(|v| !v.is_finite()) {
                return Err(EigenError::NonFinite { matrix: name, column: j });
            }
            if a.row_idx_of_col_raw(j).iter().any(|&i| i >= n) {
                return Err(EigenError::Dimension(format!("{name} has a row index out of range in column {j}")));
            }
        }
    }
    Ok(())
}

/// Diagonal entry of column `j` (summing duplicates).
fn diag(a: SparseColMatRef<'_, usize, f64>, j: usize) -> f64 {
    a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)).filter(|(&i, _)| i == j).map(|(_, &v)| v).sum()
}

/// Number of connected components of the pattern of `K` (union–find).
fn components(k: SparseColMatRef<'_, usize, f64>) -> usize {
    let n = k.nrows();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for j in 0..n {
        for &i in k.row_idx_of_col_raw(j) {
            let (a, b) = (find(&mut parent, i), find(&mut parent, j));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    (0..n).filter(|&i| find(&mut parent, i) == i).count()
}

/// Computes the lowest modes of `K φ = λ M φ`.
///
/// `K` and `M` are symmetric with **both triangles stored** (the factorisation
/// reads the lower triangles of `K − σM`, the products use the full storage);
/// `M` must be positive definite and `K` positive semi-definite.
///
/// Returns the modes sorted by eigenvalue, M-orthonormal, with their true
/// residuals, rigid flags, the Sturm verdict and statistics.
pub fn solve(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    options: &EigenOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<EigenSolution, EigenError> {
    let start = Instant::now();
    validate(k, m, options)?;
    let n = k.nrows();
    let mut ratios = Vec::with_capacity(n);
    for j in 0..n {
        let mj = diag(m, j);
        if !(mj > 0.0) {
            return Err(EigenError::MassNotPositive { dof: j, value: mj });
        }
        ratios.push(diag(k, j) / mj);
    }
    ratios.sort_by(f64::total_cmp);
    let lambda_diag = ratios[n / 2].abs().max(f64::MIN_POSITIVE);
    let mut stats = EigenStats { lambda_diag, ..Default::default() };
    let par = Par::rayon(0);

    let pencil = Pencil::new(k, m)?;
    stats.symbolic_seconds = pencil.symbolic_seconds;
    stats.factor_nnz = pencil.factor_nnz();
    progress(Progress::Analysed { dofs: n, factor_nnz: stats.factor_nnz, seconds: pencil.symbolic_seconds });

    // Cutoff: the Sturm count below λ_max is the number of wanted modes.
    let mut known_count: Option<(f64, usize)> = None;
    if let Some(lmax) = options.max_eigenvalue {
        let t = Instant::now();
        let (shift, nu) = sturm::negatives_near(&pencil, lmax, par)?;
        stats.factorisations += 1;
        stats.sturm_seconds += t.elapsed().as_secs_f64();
        progress(Progress::SturmCount { shift, negatives: nu });
        known_count = Some((shift, nu));
    }
    let cap = known_count.map_or(n, |(_, nu)| nu);
    let count = if options.count == 0 { n } else { options.count };
    let target = Target { count, exclude_rigid: options.exclude_rigid, cap };
    if cap == 0 {
        stats.total_seconds = start.elapsed().as_secs_f64();
        let sturm = known_count.map(|(shift, nu)| SturmCheck { shift, negatives: nu, expected: 0, passed: nu == 0, lower: None });
        return Ok(EigenSolution { eigenvalues: vec![], modes: Mat::zeros(n, 0), residuals: vec![], residual_floors: vec![], rigid: vec![], sturm, stats });
    }

    // At most 6 rigid modes per connected part; the block holds them all
    // (up to MAX_RIGID_BLOCK) so that the first block captures the whole
    // rigid eigenspace (a block Krylov space holds at most b copies of an
    // eigenvalue).
    let rigid_guess = 6 * components(k);
    let b = options.block_size.max(rigid_guess.min(MAX_RIGID_BLOCK)).min(n);
    stats.block_size = b;
    let mut cfg = Config {
        block: b,
        tolerance: options.tolerance,
        max_cycles: options.max_iterations,
        seed: options.seed,
        order: Order::Largest,
        par,
        lambda_diag,
        rigid_tolerance: options.rigid_tolerance,
    };
    let nev0 = (if options.exclude_rigid { count.saturating_add(rigid_guess) } else { count }).min(cap).min(n);
    let use_dense = lanczos::basis_size(nev0, b) + b > n;

    let output = if use_dense {
        if n > DENSE_LIMIT {
            return Err(EigenError::Capacity);
        }
        stats.dense = true;
        let shift = options.shift.unwrap_or(0.0);
        if options.shift.is_some() {
            cfg.order = Order::Magnitude;
        }
        stats.shift = shift;
        let t = Instant::now();
        let out = dense_solve(k, m, &cfg, shift, target, &mut stats)?;
        stats.ritz_seconds += t.elapsed().as_secs_f64();
        out
    } else {
        lanczos_with_shift(k, m, &pencil, options, &mut cfg, target, rigid_guess, &mut stats, progress)?
    };

    // Sort ascending, classify, select.
    let mut idx: Vec<usize> = (0..output.res.lambda.len()).collect();
    idx.sort_by(|&a, &c| output.res.lambda[a].total_cmp(&output.res.lambda[c]));
    let lam_sorted: Vec<f64> = idx.iter().map(|&i| output.res.lambda[i]).collect();
    let (rigid_all, _) = classify_rigid(&lam_sorted, lambda_diag, options.rigid_tolerance);
    let mut chosen = Vec::new();
    let mut elastic = 0;
    for (pos, &i) in idx.iter().enumerate() {
        if rigid_all[pos] && options.exclude_rigid {
            chosen.push((i, true));
        } else if elastic < count {
            chosen.push((i, rigid_all[pos]));
            elastic += 1;
        }
    }
    let mut modes = Mat::zeros(n, chosen.len());
    let mut eigenvalues = Vec::new();
    let mut residuals = Vec::new();
    let mut floors = Vec::new();
    let mut rigid = Vec::new();
    for (c, &(i, r)) in chosen.iter().enumerate() {
        let col = output.vectors.col(i);
        let (mut big, mut at) = (0.0f64, 0usize);
        for row in 0..n {
            if col[row].abs() > big {
                big = col[row].abs();
                at = row;
            }
        }
        let sign = if col[at] < 0.0 { -1.0 } else { 1.0 };
        for row in 0..n {
            modes[(row, c)] = sign * col[row];
        }
        eigenvalues.push(output.res.lambda[i]);
        residuals.push(output.res.residuals[i]);
        floors.push(output.res.floors[i]);
        rigid.push(r);
    }

    let sturm = if options.sturm_check && !eigenvalues.is_empty() {
        let t = Instant::now();
        let next = if chosen.len() < lam_sorted.len() { Some(lam_sorted[chosen.len()]) } else { output.next.map(|(l, _)| l) };
        let window = cfg.order == Order::Magnitude;
        let reuse = known_count.filter(|_| cap == chosen.len() && !window);
        let floor = 1e-10 * lambda_diag;
        let check = sturm::check_with(&pencil, &eigenvalues, next, window, reuse, floor, par, &mut |p| progress(p))?;
        stats.factorisations += check.factorisations;
        stats.sturm_seconds += t.elapsed().as_secs_f64();
        Some(check.verdict)
    } else {
        known_count.map(|(shift, nu)| {
            let below = eigenvalues.iter().filter(|&&l| l < shift).count();
            SturmCheck { shift, negatives: nu, expected: below, passed: nu == below, lower: None }
        })
    };
    stats.total_seconds = start.elapsed().as_secs_f64();
    Ok(EigenSolution { eigenvalues, modes, residuals, residual_floors: floors, rigid, sturm, stats })
}

/// Factorises at the shift (automatic or given) and runs the Lanczos
/// iteration, refactoring once at a better shift when the automatic one
/// turns out too far below the first elastic eigenvalue.
#[allow(clippy::too_many_arguments)]
fn lanczos_with_shift(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    pencil: &Pencil,
    options: &EigenOptions,
    cfg: &mut Config,
    target: Target,
    rigid_guess: usize,
    stats: &mut EigenStats,
    progress: &mut dyn FnMut(Progress),
) -> Result<lanczos::Output, EigenError> {
    let par = cfg.par;
    let mut auto_attempts = 0;
    let mut sigma = options.shift.unwrap_or(-AUTO_SHIFT_FRACTION * stats.lambda_diag);
    let factor = loop {
        let t = Instant::now();
        match pencil.factor(sigma, FactorKind::Llt, par) {
            Ok(f) => {
                stats.factorisations += 1;
                stats.factor_seconds += t.elapsed().as_secs_f64();
                progress(Progress::Factorised { shift: sigma, ldlt: false, seconds: f.seconds });
                break f;
            }
            Err(_) if options.shift.is_some() => {
                // Interior shift: LDLᵀ, modes nearest σ.
                stats.factorisations += 1;
                let f = pencil.factor(sigma, FactorKind::Ldlt, par).map_err(|e| match e {
                    FactorFailure::ZeroPivot => EigenError::Factorisation {
                        shift: sigma,
                        message: "zero pivot in LDLᵀ: the shift is an eigenvalue; move it slightly".into(),
                    },
                    FactorFailure::NotPositiveDefinite => EigenError::NotPositiveDefinite { shift: sigma },
                })?;
                stats.factor_seconds += t.elapsed().as_secs_f64();
                progress(Progress::Factorised { shift: sigma, ldlt: true, seconds: f.seconds });
                cfg.order = Order::Magnitude;
                break f;
            }
            Err(_) => {
                stats.factorisations += 1;
                auto_attempts += 1;
                if auto_attempts >= 4 {
                    return Err(EigenError::NotPositiveDefinite { shift: sigma });
                }
                sigma *= 100.0;
            }
        }
    };
    stats.shift = sigma;
    let mut counters = Counters::default();
    let result = lanczos::run(k, m, &factor, cfg, target, rigid_guess, &mut counters, progress);
    absorb(stats, &counters);
    let out = match result {
        Err(EigenError::Capacity) if k.nrows() <= DENSE_LIMIT => {
            stats.dense = true;
            dense_solve(k, m, cfg, sigma, target, stats)?
        }
        other => other?,
    };
    let _ = RESHIFT_RATIO;
    let _ = RESHIFT_FRACTION;
    Ok(out)
}

fn absorb(stats: &mut EigenStats, c: &Counters) {
    stats.block_solves += c.block_solves;
    stats.rhs_solved += c.rhs_solved;
    stats.spmm_columns += c.spmm_columns;
    stats.cycles += c.cycles;
    stats.second_passes += c.second_passes;
    stats.deflations += c.deflations;
    stats.purifications += c.purifications;
    stats.solve_seconds += c.solve_seconds;
    stats.ortho_seconds += c.ortho_seconds;
    stats.ritz_seconds += c.ritz_seconds;
}

/// Dense generalised solve for tiny problems: `M = LLᵀ`,
/// `L⁻¹KL⁻ᵀ y = λ y`, `φ = L⁻ᵀ y`.
fn dense_solve(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    cfg: &Config,
    sigma: f64,
    target: Target,
    stats: &mut EigenStats,
) -> Result<lanczos::Output, EigenError> {
    use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
    let n = k.nrows();
    let kd = k.to_dense();
    let md = m.to_dense();
    let ms = Mat::from_fn(n, n, |i, j| 0.5 * (md[(i, j)] + md[(j, i)]));
    let llt = ms.llt(faer::Side::Lower).map_err(|_| EigenError::MassNotPositive { dof: 0, value: f64::NAN })?;
    let l = llt.L();
    let mut c = Mat::from_fn(n, n, |i, j| 0.5 * (kd[(i, j)] + kd[(j, i)]));
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let mut ct = c.transpose().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), Par::Seq);
    let (mut y, lam) = lanczos::sym_eig(ct)?;
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    let mut order: Vec<usize> = (0..n).collect();
    match cfg.order {
        Order::Largest => {}
        Order::Magnitude => order.sort_by(|&a, &b| (lam[a] - sigma).abs().total_cmp(&(lam[b] - sigma).abs())),
    }
    let (rigid, _) = classify_rigid(&lam, cfg.lambda_diag, cfg.rigid_tolerance);
    let r = rigid.iter().filter(|&&x| x).count();
    let nev = (if target.exclude_rigid { target.count + r } else { target.count }).min(target.cap).min(n);
    let mut x = Mat::zeros(n, nev);
    for (c, &i) in order[..nev].iter().enumerate() {
        x.col_mut(c).copy_from(y.col(i));
    }
    let mut counters = Counters::default();
    let res = lanczos::true_residuals(k, m, x.as_ref(), cfg, &mut counters);
    absorb(stats, &counters);
    let next = (nev < n).then(|| (lam[order[nev]], 0.0));
    Ok(lanczos::Output { res, vectors: x, next })
}
