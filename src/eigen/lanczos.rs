//! Shift-invert block Lanczos with full reorthogonalisation, thick restart
//! and locking.
//!
//! # Operator and inner product
//!
//! With `A = K − σM` factored, the operator `T = A⁻¹M` is self-adjoint in the
//! M-inner product `⟨x, y⟩ = xᵀMy`, and `K φ = λ M φ ⇔ T φ = θ φ` with
//! `θ = 1 / (λ − σ)`. The eigenvalues nearest σ are the θ of largest
//! magnitude and are found first.
//!
//! # Block Krylov relation (thick-restart / Krylov–Schur form)
//!
//! The basis `V = [V₀ … V_j]` (n × p) is M-orthonormal and satisfies
//!
//! ```text
//! T V = V H + V_next B Eᵀ,     VᵀMV = I,  VᵀM V_next = 0,
//! ```
//!
//! with `H = VᵀMTV` symmetric (block tridiagonal after a start, "arrowhead +
//! block tridiagonal" after a thick restart) and `B` the b × p coupling of the
//! next block. `M V` is stored beside `V` and updated by the same linear
//! combinations. Each expansion step solves `b` right-hand sides at once,
//! `W = A⁻¹(M V_j)`, and orthogonalises `W` against the whole basis by
//! block classical Gram–Schmidt in the M-inner product, done twice ("twice
//! is enough", Giraud–Langou–Rozložník): `C_k = (MV)ᵀW`, `W ← W − V C_k`,
//! BLAS-3 products with the stored `M V`, so the passes need no sparse
//! product; `H` receives `C₁ + C₂`. The block is then normalised by two
//! symmetric (Löwdin) steps: Euclidean (`WᵀW`), then in the M-inner product
//! with the one fresh sparse product `M U` of the step, which is stored as
//! the next right-hand side (`block.rs`). Rank deficiency (an invariant
//! subspace was reached) is repaired by seeded random directions.
//!
//! # Rayleigh–Ritz, residuals, locking
//!
//! Once the basis holds `nev + b` columns, `H = Y Θ Yᵀ` (dense
//! self-adjoint QR) is solved after every expansion. The Ritz vector
//! `x = V y` satisfies `T x − θ x = V_next B y`, so `‖B y‖₂ / |θ|` is its
//! relative residual in `T` (M-norm), the *estimate*. Candidates are the
//! purified Ritz vectors `x̂ = T x / θ = x + V_next B y / θ`, free from the
//! stored basis ([`purified_ritz`]); their pencil residual carries `M`
//! instead of `K − σM` and is close to the estimate. Pairs are accepted only
//! on the *true* residual of the pencil, from explicit sparse products:
//!
//! ```text
//! λ = xᵀKx / xᵀMx,    ρ = ‖Kx − λMx‖₂ / max(‖Kx‖₂, λ_e ‖Mx‖₂) ≤ tol,
//! ```
//!
//! where `λ_e` is the first elastic eigenvalue (rigid modes, `Kx ≈ 0`, are
//! measured on the scale of the elastic spectrum). Where the rounding of a
//! plain evaluation, `ρ_floor = ε ‖|K||x| + |λ||M||x|‖ / (same denominator)`,
//! is not small against `tol`, `λ` and `ρ` are evaluated with compensated
//! arithmetic (`residual.rs`). True residuals are computed when the
//! estimates predict success (the ratio true / estimate, ≈ 1 for purified
//! vectors, is learnt at each failed check). Failing pairs that are
//! converged in the Krylov space (estimate at rounding level,
//! [`LOCK_TOLERANCE`], or below [`NOISE_RATIO`] times the true residual) can
//! no longer be improved by the iteration: what limits them is the rounding
//! of the solves and of the basis (for the lowest modes of a fine mesh,
//! `≈ ε λ_max / λ`). They get one residual correction
//! `x ← x − A⁻¹(Kx − λMx)` with the compensated residual; a pair still above
//! `tol` after it but below `ρ_floor` (the residual of rounding `x` to double
//! precision) is accepted with a warning.
//! Pairs whose estimate reaches [`LOCK_TOLERANCE`] are locked at a restart:
//! they stay in the basis (everything is orthogonalised against them) but
//! leave `H`, which keeps their θ — huge for rigid modes — out of the dense
//! eigensolver.
//!
//! # Thick restart
//!
//! The basis holds up to `p_max ≈ 5 nev` columns ([`preferred_basis`]),
//! enough for a few tens of modes to converge without a restart. When it is
//! full, the `k` most wanted Ritz pairs are kept
//! (`k ≈ nev + (p_max − nev)/2`): `V ← V Y_k`, `H ← diag(θ_k)`, the coupling
//! becomes `B Y_k`, and the expansion continues from `V_next` (Wu & Simon's
//! thick-restart Lanczos, the symmetric Krylov–Schur method).

use super::block::State;
use super::ops::mul;
use super::residual::{refine, true_residuals, Residuals};
use super::ritz::{purified_ritz, reorder, sym_eig};
use super::{classify_rigid, EigenError, Progress};
use crate::rng::SplitMix64;
use crate::sparse::Factor;
use faer::sparse::SparseColMatRef;
use faer::{Mat, Par};
use std::time::Instant;

/// Prior for the ratio true residual / estimate before the first check. With
/// the purified Ritz vectors ([`purified_ritz`]) the residual of a pair that
/// is still converging equals its estimate to a few per cent (0.97–1.0
/// observed on the benchmark beam; 30–500 for plain Ritz vectors).
const PRIOR_RATIO: f64 = 1.5;
/// A failing pair whose estimate is below this fraction of its true residual
/// is converged in the Krylov space: what is left is rounding, which the
/// residual correction ([`refine`]) removes and further expansion does not.
const NOISE_RATIO: f64 = 1e-2;
/// The Sturm shift is predicted when all wanted estimates are below this.
const PREDICT_ESTIMATE: f64 = 1e-2;
/// Rigid purification is done when `|σ| < PURIFY_RATIO · λ_e`.
pub(super) const PURIFY_RATIO: f64 = 1e-2;
/// Ritz pairs whose estimated relative residual in `T` is below this are
/// locked at the next restart.
const LOCK_TOLERANCE: f64 = 1e-14;
/// Memory for the basis `V` and `M V` (bytes) above which the preferred
/// basis is shortened (see [`preferred_basis`]).
const BASIS_BYTES: usize = 4 << 30;
/// Rayleigh–Ritz steps between true-residual checks at most, once checks
/// have started.
const CHECK_EVERY: usize = 3;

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
    pub known: Option<super::deflate::Known>,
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

/// Converged wanted pairs, in preference order.
pub(crate) struct Output {
    pub res: Residuals,
    pub vectors: Mat<f64>,
    /// Ritz value following the wanted ones (in preference order) and its
    /// estimated residual in T, when available.
    pub next: Option<(f64, f64)>,
    /// Set when pairs were accepted at the rounding level above the
    /// tolerance.
    pub warning: Option<String>,
}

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

/// Runs the iteration until the wanted pairs have true residuals ≤ tolerance.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    factor: &Factor<'_>,
    cfg: &Config,
    target: Target,
    initial_rigid: usize,
    counters: &mut Counters,
    progress: &mut dyn FnMut(Progress),
    predict: &mut dyn FnMut(f64),
) -> Result<Output, EigenError> {
    let n = k.nrows();
    let b = cfg.block;
    let sigma = factor.shift();
    let nev_of = |rigid: usize| {
        let want = if target.exclude_rigid {
            target.count + rigid
        } else {
            target.count
        };
        want.min(target.cap).min(n)
    };
    let mut nev = nev_of(initial_rigid);
    let mut p_max = preferred_basis(nev, b, n, cfg.max_basis);
    if p_max + b > n {
        return Err(EigenError::Capacity);
    }
    // The two largest arrays of the iteration, zeroed (their fresh pages
    // faulted in) on two threads.
    let (v, mv) = rayon::join(|| Mat::zeros(n, p_max + b), || Mat::zeros(n, p_max + b));
    let mut st = State {
        m,
        factor,
        cfg,
        n,
        b,
        v,
        mv,
        h: Mat::zeros(p_max + b, p_max + b),
        locked: 0,
        rng: SplitMix64::new(cfg.seed),
        c: std::mem::take(counters),
    };
    // Known rigid modes: locked in front, H = diag(θ_r) there.
    let mut p = 0usize;
    if let Some(known) = &cfg.known {
        let r = known.vectors.ncols();
        st.v.as_mut().subcols_mut(0, r).copy_from(&known.vectors);
        st.mv.as_mut().subcols_mut(0, r).copy_from(&known.m_vectors);
        for (i, &l) in known.lambda.iter().enumerate() {
            st.h[(i, i)] = 1.0 / (l - sigma);
        }
        st.locked = r;
        p = r;
    }
    // Start block: T X₀ for a seeded random X₀ (damps the high modes),
    // M-orthogonal to the locked modes.
    let mut x0 = Mat::zeros(n, b);
    st.rng.fill(x0.as_mut());
    let mut w = st.spmm_m(x0.as_ref());
    st.solve(w.as_mut());
    let raw = super::block::max_norm(w.as_ref());
    let mut coef = st.orthogonalise(&mut w, p);
    let (v0, mv0, _) = st.normalise(&mut w, &mut coef, p, raw)?;
    st.v.as_mut().subcols_mut(p, b).copy_from(&v0);
    st.mv.as_mut().subcols_mut(p, b).copy_from(&mv0);

    let mut ratio: Option<f64> = None;
    let mut last_check = 0usize;
    // Rigid purification is for rigid modes found by the iteration.
    let mut probed = cfg.known.is_some();
    let mut predicted = false;
    let mut rr = 0usize;
    // (accepted, worst true residual) of the last check.
    let mut last_true: Option<(usize, f64)> = None;
    st.c.cycles += 1;
    'cycles: loop {
        // Expand until the basis can hold the wanted pairs plus one block
        // (then Rayleigh–Ritz after every block) or is full.
        loop {
            st.expand(p)?;
            p += b;
            if !probed && p >= (2 * b).min(p_max) {
                probed = true;
                if let Some(r) = st.purify_rigid(p)? {
                    p = r;
                    continue 'cycles;
                }
            }
            if p + b > p_max || p >= nev + b {
                break;
            }
        }
        rr += 1;
        let t = Instant::now();
        // Rayleigh–Ritz.
        // Locked pairs are exact eigenpairs of H (decoupled): only the
        // active block is decomposed, which keeps the large θ of converged
        // (e.g. rigid) modes out of the dense eigensolver.
        let lk = st.locked;
        let (ya, theta_a) = sym_eig(st.h.as_ref().submatrix(lk, lk, p - lk, p - lk).to_owned())?;
        let mut y = Mat::zeros(p, p);
        let mut theta = vec![0.0; p];
        for i in 0..lk {
            y[(i, i)] = 1.0;
            theta[i] = st.h[(i, i)];
        }
        y.as_mut()
            .submatrix_mut(lk, lk, p - lk, p - lk)
            .copy_from(&ya);
        theta[lk..].copy_from_slice(&theta_a);
        let mut order: Vec<usize> = (0..p).collect();
        match cfg.order {
            Order::Largest => order.sort_by(|&a, &c| theta[c].total_cmp(&theta[a])),
            Order::Magnitude => order.sort_by(|&a, &c| theta[c].abs().total_cmp(&theta[a].abs())),
        }
        let coupling = st.h.as_ref().submatrix(p, 0, b, p).to_owned();
        let by = mul(coupling.as_ref(), y.as_ref(), Par::Seq);
        let est: Vec<f64> = order
            .iter()
            .map(|&i| by.col(i).norm_l2() / theta[i].abs().max(f64::MIN_POSITIVE))
            .collect();
        let lam: Vec<f64> = order.iter().map(|&i| sigma + 1.0 / theta[i]).collect();
        let (rigid, _) = classify_rigid(&lam, cfg.lambda_diag, cfg.rigid_tolerance);
        let n_rigid = rigid.iter().filter(|&&r| r).count();
        nev = nev_of(n_rigid).max(nev);
        let new_p_max = preferred_basis(nev, b, n, cfg.max_basis);
        st.c.ritz_seconds += t.elapsed().as_secs_f64();
        let estimated = est[..nev].iter().filter(|&&e| e <= cfg.tolerance).count();
        let worst = est[..nev].iter().cloned().fold(0.0, f64::max);
        progress(Progress::Iteration {
            cycle: rr,
            basis: p,
            wanted: nev,
            converged: estimated,
            worst_estimate: worst,
        });
        // Once the wanted Ritz values are accurate enough (estimates ≤
        // PREDICT_ESTIMATE: Ritz values converge like the square of the
        // vectors, λ to ≲ 1e-4 ≪ STURM_GAP), the Sturm shift σ' above the
        // last one is known and its factorisation can start.
        if !predicted && cfg.order == Order::Largest && worst <= PREDICT_ESTIMATE {
            predicted = true;
            let last = lam[..nev].iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let next = (nev < p).then(|| lam[nev]);
            predict(super::sturm::above(last, next, 1e-10 * cfg.lambda_diag));
        }

        // True residuals are computed when the estimates predict success:
        // when the worst estimate times the ratio true / estimate (the
        // prior, then the one seen at the last failed check) is below the
        // tolerance, and at least every CHECK_EVERY cycles after a check.
        let due = match ratio {
            None => worst * PRIOR_RATIO <= cfg.tolerance,
            Some(r) => worst * r <= cfg.tolerance || rr >= last_check + CHECK_EVERY,
        };
        if due {
            // Verify on the true residuals of the pencil.
            let t = Instant::now();
            let x = purified_ritz(&st, p, &y, &by, &theta, &order[..nev]);
            let res = true_residuals(k, m, x.as_ref(), cfg, &mut st.c);
            st.c.ritz_seconds += t.elapsed().as_secs_f64();
            // Krylov-converged pairs: the estimate is at rounding level or
            // far below the true residual, which is then the rounding of
            // the basis and of the solves, not a missing Krylov direction.
            let stalled_est =
                |i: usize| est[i] <= LOCK_TOLERANCE || est[i] <= NOISE_RATIO * res.residuals[i];
            let tol = cfg.tolerance;
            let accepted = (0..nev).filter(|&i| res.accepted(i, tol)).count();
            let worst_true = res.residuals.iter().cloned().fold(0.0, f64::max);
            last_true = Some((accepted, worst_true));
            progress(Progress::Verified {
                cycle: rr,
                accepted,
                wanted: nev,
                worst_residual: worst_true,
            });
            let next = (nev < p).then(|| (lam[nev], est[nev]));
            if accepted == nev {
                *counters = st.c;
                return Ok(Output {
                    res,
                    vectors: x,
                    next,
                    warning: None,
                });
            }
            // Failing pairs that the iteration can no longer improve
            // (estimate at rounding level): residual correction.
            let failing: Vec<usize> = (0..nev).filter(|&i| !res.accepted(i, tol)).collect();
            if failing.iter().all(|&i| stalled_est(i)) {
                st.c.refinements += 1;
                let (x, res) = refine(k, m, factor, &x, &res, &failing, cfg, &mut st.c)?;
                let accepted = (0..nev).filter(|&i| res.accepted(i, tol)).count();
                let worst_true = res.residuals.iter().cloned().fold(0.0, f64::max);
                last_true = Some((accepted, worst_true));
                progress(Progress::Verified {
                    cycle: rr,
                    accepted,
                    wanted: nev,
                    worst_residual: worst_true,
                });
                // A pair still above the tolerance after the correction whose
                // (compensated) residual is below ρ_floor, the residual of the
                // rounding of x to double precision, cannot be improved in
                // double precision: accepted, with a warning.
                let limited: Vec<usize> = (0..nev)
                    .filter(|&i| !res.accepted(i, tol) && res.residuals[i] <= res.floors[i])
                    .collect();
                if accepted + limited.len() == nev {
                    let (res, x) = reorder(res, x, cfg.order, sigma);
                    let warning = (!limited.is_empty()).then(|| {
                        format!(
                            "{} mode(s) have a residual above the tolerance {tol:e} (worst \
                             {worst_true:.2e}) but below the double-precision rounding level \
                             of their vectors",
                            limited.len()
                        )
                    });
                    *counters = st.c;
                    return Ok(Output {
                        res,
                        vectors: x,
                        next,
                        warning,
                    });
                }
            }
            let failing = failing
                .iter()
                .map(|&i| res.residuals[i])
                .fold(0.0, f64::max);
            let observed = (failing / worst.max(1e-300)).clamp(1.0, 1e8);
            last_check = rr;
            ratio = Some(observed);
        }
        if new_p_max > p_max {
            if new_p_max + b > n {
                *counters = st.c;
                return Err(EigenError::Capacity);
            }
            p_max = new_p_max;
            st.grow(p_max + b);
        }
        if p + b <= p_max {
            // Room left: expand further, no restart.
            continue 'cycles;
        }
        if st.c.cycles >= cfg.max_cycles {
            // Report the true residuals of the current Ritz vectors (the
            // estimates can be orders of magnitude off, see PRIOR_RATIO).
            let (converged, worst_residual) = match last_true.filter(|_| last_check == rr) {
                Some(v) => v,
                None => {
                    let x = purified_ritz(&st, p, &y, &by, &theta, &order[..nev]);
                    let res = true_residuals(k, m, x.as_ref(), cfg, &mut st.c);
                    let ok = (0..nev).filter(|&i| res.accepted(i, cfg.tolerance)).count();
                    (ok, res.residuals.iter().cloned().fold(0.0, f64::max))
                }
            };
            *counters = st.c;
            return Err(EigenError::NoConvergence {
                cycles: cfg.max_cycles,
                converged,
                wanted: nev,
                worst_residual,
            });
        }
        // Thick restart.
        st.c.cycles += 1;
        let t = Instant::now();
        let keep = restart_size(nev, p_max, b);
        // Kept pairs in preference order (all locked ones included), the
        // converged ones (estimate ≤ LOCK_TOLERANCE) moved to the front and
        // locked.
        let mut kept: Vec<usize> = order[..keep].to_vec();
        kept.extend(order[keep..].iter().cloned().filter(|&i| i < lk));
        let lockable = |i: usize| i < lk || by.col(i).norm_l2() <= LOCK_TOLERANCE * theta[i].abs();
        let mut sel: Vec<usize> = kept.iter().cloned().filter(|&i| lockable(i)).collect();
        let new_locked = sel.len();
        sel.extend(kept.iter().cloned().filter(|&i| !lockable(i)));
        let keep = sel.len();
        let mut yk = Mat::zeros(p, keep);
        for (c, &i) in sel.iter().enumerate() {
            yk.col_mut(c).copy_from(y.col(i));
        }
        for mat in [&mut st.v, &mut st.mv] {
            let vk = mul(mat.as_ref().subcols(0, p), yk.as_ref(), cfg.par);
            let next = mat.as_ref().subcols(p, b).to_owned();
            mat.as_mut().subcols_mut(0, keep).copy_from(&vk);
            mat.as_mut().subcols_mut(keep, b).copy_from(&next);
        }
        let byk = mul(coupling.as_ref(), yk.as_ref(), Par::Seq);
        st.h.fill(0.0);
        for (c, &i) in sel.iter().enumerate() {
            st.h[(c, c)] = theta[i];
        }
        for j in new_locked..keep {
            for i in 0..b {
                st.h[(keep + i, j)] = byk[(i, j)];
                st.h[(j, keep + i)] = byk[(i, j)];
            }
        }
        st.locked = new_locked;
        p = keep;
        st.c.ortho_seconds += t.elapsed().as_secs_f64();
        st.c.restart_seconds += t.elapsed().as_secs_f64();
    }
}

/// Ritz pairs kept at a restart: about half way between `nev` and `p_max`,
/// leaving a whole number of blocks to expand.
fn restart_size(nev: usize, p_max: usize, b: usize) -> usize {
    let k = nev + (p_max - nev) / 2;
    let free = (p_max - k).div_ceil(b).max(1) * b;
    p_max.saturating_sub(free).max(nev.min(p_max - b))
}
