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
//! stored basis ([`purified_ritz`](super::ritz::purified_ritz)); their pencil
//! residual carries `M` instead of `K − σM` and is close to the estimate.
//! Pairs are accepted only on the *true* residual of the pencil, from
//! explicit sparse products:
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
use super::config::{preferred_basis, Config, Counters, Order, Target};
use super::error::EigenError;
use super::pairs::{Output, Residuals};
use super::progress::Progress;
use super::residual::{refine, true_residuals};
use super::rigid::classify_rigid;
use super::ritz::{reorder, Ritz};
use super::sturm;
use crate::sparse::Factor;
use faer::sparse::SparseColMatRef;
use faer::Mat;
use std::time::Instant;

/// Prior for the ratio true residual / estimate before the first check. With
/// the purified Ritz vectors ([`Ritz::purified`]) the residual of a pair that
/// is still converging equals its estimate to a few per cent (0.97–1.0
/// observed on the benchmark beam; 30–500 for plain Ritz vectors).
const PRIOR_RATIO: f64 = 1.5;
/// A failing pair whose estimate is below this fraction of its true residual
/// is converged in the Krylov space: what is left is rounding, which the
/// residual correction ([`refine`]) removes and further expansion does not.
const NOISE_RATIO: f64 = 1e-2;
/// The Sturm shift is predicted when all wanted estimates are below this.
const PREDICT_ESTIMATE: f64 = 1e-2;
/// Ritz pairs whose estimated relative residual in `T` is below this are
/// locked at the next restart.
const LOCK_TOLERANCE: f64 = 1e-14;
/// Rayleigh–Ritz steps between true-residual checks at most, once checks
/// have started.
const CHECK_EVERY: usize = 3;

/// Runs the iteration until the wanted pairs have true residuals ≤ tolerance.
///
/// The steps ([`Iteration`]): start (known rigid modes locked, start block),
/// then cycles of expansion (with one rigid purification early on),
/// Rayleigh–Ritz, verification on the true residuals when the estimates
/// predict success (with a residual correction of the pairs the iteration
/// can no longer improve), growth of the basis when more pairs are wanted,
/// and a thick restart when it is full.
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
    let mut it = Iteration::start(k, m, factor, cfg, target, initial_rigid, counters)?;
    let result = it.iterate(progress, predict);
    *counters = it.st.c;
    result
}

/// The iteration between its steps.
struct Iteration<'a> {
    /// Stiffness of the pencil (true residuals); `M`, the factor and the
    /// configuration are in `st`.
    k: SparseColMatRef<'a, usize, f64>,
    /// Basis `V` and `M V`, projected matrix `H`, locked columns, counters.
    st: State<'a>,
    target: Target,
    /// Pairs wanted; grows when rigid modes are found and not counted.
    nev: usize,
    /// Columns of the basis before a thick restart.
    p_max: usize,
    /// Columns of the basis now.
    p: usize,
    /// Rayleigh–Ritz steps so far.
    rr: usize,
    /// Ratio true residual / estimate seen at the last failed check (`None`
    /// before the first one: [`PRIOR_RATIO`]).
    ratio: Option<f64>,
    /// Rayleigh–Ritz step of the last failed check.
    last_check: usize,
    /// `(accepted, worst true residual)` of the last check.
    last_true: Option<(usize, f64)>,
    /// Rigid purification was considered (or is not needed: the known rigid
    /// modes are locked from the start).
    probed: bool,
    /// The Sturm shift was predicted.
    predicted: bool,
}

impl<'a> Iteration<'a> {
    /// Allocates the basis for the pairs wanted with `initial_rigid` rigid
    /// modes, locks the known rigid modes and builds the start block.
    fn start(
        k: SparseColMatRef<'a, usize, f64>,
        m: SparseColMatRef<'a, usize, f64>,
        factor: &'a Factor<'a>,
        cfg: &'a Config,
        target: Target,
        initial_rigid: usize,
        counters: &mut Counters,
    ) -> Result<Self, EigenError> {
        let (n, b) = (k.nrows(), cfg.block);
        let nev = target.wanted(initial_rigid, n);
        let p_max = preferred_basis(nev, b, n, cfg.max_basis);
        if p_max + b > n {
            return Err(EigenError::Capacity);
        }
        let mut st = State::new(m, factor, cfg, p_max + b, std::mem::take(counters));
        let p = st.lock_known();
        st.start_block(p)?;
        Ok(Self {
            k,
            st,
            target,
            nev,
            p_max,
            p,
            rr: 0,
            ratio: None,
            last_check: 0,
            last_true: None,
            probed: cfg.known.is_some(),
            predicted: false,
        })
    }

    /// Cycles until the wanted pairs are accepted, the iteration breaks down
    /// or `max_cycles` is reached.
    fn iterate(
        &mut self,
        progress: &mut dyn FnMut(Progress),
        predict: &mut dyn FnMut(f64),
    ) -> Result<Output, EigenError> {
        self.st.c.cycles += 1;
        loop {
            if self.expand()? {
                // Rigid modes purified: the cycle starts again.
                continue;
            }
            let ritz = self.rayleigh_ritz(progress, predict)?;
            if self.check_due(&ritz) {
                if let Some(out) = self.verify(&ritz, progress)? {
                    return Ok(out);
                }
            }
            self.grow()?;
            if self.p + self.st.b <= self.p_max {
                // Room left: expand further, no restart.
                continue;
            }
            if self.st.c.cycles >= self.st.cfg.max_cycles {
                return Err(self.no_convergence(&ritz));
            }
            self.restart(&ritz);
        }
    }

    /// Expands block by block until the basis can hold the wanted pairs plus
    /// one block (from then on Rayleigh–Ritz follows every block) or is full.
    /// Once it holds two blocks the rigid modes are purified, once
    /// ([`State::purify_rigid`]); returns whether they were (the basis then
    /// starts again from a fresh block).
    fn expand(&mut self) -> Result<bool, EigenError> {
        let b = self.st.b;
        loop {
            self.st.expand(self.p)?;
            self.p += b;
            if !self.probed && self.p >= (2 * b).min(self.p_max) {
                self.probed = true;
                if let Some(r) = self.st.purify_rigid(self.p)? {
                    self.p = r;
                    return Ok(true);
                }
            }
            if self.p + b > self.p_max || self.p >= self.nev + b {
                return Ok(false);
            }
        }
    }

    /// Rayleigh–Ritz ([`Ritz::of`]); the wanted count grows with the rigid
    /// modes found when they are not counted. Reports the estimates and,
    /// once the wanted Ritz values are accurate, predicts the Sturm shift.
    fn rayleigh_ritz(
        &mut self,
        progress: &mut dyn FnMut(Progress),
        predict: &mut dyn FnMut(f64),
    ) -> Result<Ritz, EigenError> {
        let cfg = self.st.cfg;
        self.rr += 1;
        let t = Instant::now();
        let ritz = Ritz::of(&self.st, self.p)?;
        let (rigid, _) = classify_rigid(&ritz.lam, cfg.lambda_diag, cfg.rigid_tolerance);
        let n_rigid = rigid.iter().filter(|&&r| r).count();
        let nev = self.target.wanted(n_rigid, self.st.n).max(self.nev);
        self.nev = nev;
        self.st.c.ritz_seconds += t.elapsed().as_secs_f64();
        let estimated = ritz.est[..nev]
            .iter()
            .filter(|&&e| e <= cfg.tolerance)
            .count();
        let worst = ritz.worst_estimate(nev);
        progress(Progress::Iteration {
            cycle: self.rr,
            basis: self.p,
            wanted: nev,
            converged: estimated,
            worst_estimate: worst,
        });
        // Once the wanted Ritz values are accurate enough (estimates ≤
        // PREDICT_ESTIMATE: Ritz values converge like the square of the
        // vectors, λ to ≲ 1e-4 ≪ STURM_GAP), the Sturm shift σ' above the
        // last one is known and its factorisation can start.
        if !self.predicted && cfg.order == Order::Largest && worst <= PREDICT_ESTIMATE {
            self.predicted = true;
            let last = ritz.lam[..nev]
                .iter()
                .cloned()
                .fold(f64::NEG_INFINITY, f64::max);
            let next = (nev < self.p).then(|| ritz.lam[nev]);
            predict(sturm::above(last, next, 1e-10 * cfg.lambda_diag));
        }
        Ok(ritz)
    }

    /// Whether the true residuals are due: when the worst estimate times the
    /// ratio true / estimate (the prior, then the one seen at the last failed
    /// check) is below the tolerance, and at least every [`CHECK_EVERY`]
    /// cycles after a check.
    fn check_due(&self, ritz: &Ritz) -> bool {
        let worst = ritz.worst_estimate(self.nev);
        let tol = self.st.cfg.tolerance;
        match self.ratio {
            None => worst * PRIOR_RATIO <= tol,
            Some(r) => worst * r <= tol || self.rr >= self.last_check + CHECK_EVERY,
        }
    }

    /// Verifies the wanted pairs on the true residuals of the pencil at their
    /// purified Ritz vectors. Returns them when all are accepted, possibly
    /// after a residual correction ([`Iteration::correct`]) of pairs the
    /// iteration can no longer improve; else learns the ratio true /
    /// estimate for the next check.
    fn verify(
        &mut self,
        ritz: &Ritz,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Option<Output>, EigenError> {
        let (cfg, nev) = (self.st.cfg, self.nev);
        let tol = cfg.tolerance;
        let t = Instant::now();
        let x = ritz.purified(&self.st, nev);
        let res = true_residuals(self.k, self.st.m, x.as_ref(), cfg, &mut self.st.c);
        self.st.c.ritz_seconds += t.elapsed().as_secs_f64();
        let (accepted, _) = self.report(&res, progress);
        let next = (nev < self.p).then(|| (ritz.lam[nev], ritz.est[nev]));
        if accepted == nev {
            return Ok(Some(Output {
                res,
                vectors: x,
                next,
                warning: None,
            }));
        }
        // Krylov-converged pairs: the estimate is at rounding level or far
        // below the true residual, which is then the rounding of the basis
        // and of the solves, not a missing Krylov direction.
        let stalled = |i: usize| {
            ritz.est[i] <= LOCK_TOLERANCE || ritz.est[i] <= NOISE_RATIO * res.residuals[i]
        };
        let failing: Vec<usize> = (0..nev).filter(|&i| !res.accepted(i, tol)).collect();
        if failing.iter().all(|&i| stalled(i)) {
            if let Some(out) = self.correct(&x, &res, &failing, next, progress)? {
                return Ok(Some(out));
            }
        }
        let failing = failing
            .iter()
            .map(|&i| res.residuals[i])
            .fold(0.0, f64::max);
        let worst = ritz.worst_estimate(nev);
        self.last_check = self.rr;
        self.ratio = Some((failing / worst.max(1e-300)).clamp(1.0, 1e8));
        Ok(None)
    }

    /// Residual correction ([`refine`]) of the `failing` pairs of `(x, res)`,
    /// which the iteration can no longer improve. Returns all wanted pairs
    /// when each is then accepted, or is still above the tolerance but with
    /// a (compensated) residual below ρ_floor, the residual of the rounding
    /// of x to double precision: that cannot be improved in double
    /// precision, and is accepted with a warning.
    fn correct(
        &mut self,
        x: &Mat<f64>,
        res: &Residuals,
        failing: &[usize],
        next: Option<(f64, f64)>,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Option<Output>, EigenError> {
        let (cfg, nev) = (self.st.cfg, self.nev);
        let tol = cfg.tolerance;
        self.st.c.refinements += 1;
        let (x, res) = refine(
            self.k,
            self.st.m,
            self.st.factor,
            x,
            res,
            failing,
            cfg,
            &mut self.st.c,
        )?;
        let (accepted, worst_true) = self.report(&res, progress);
        let limited = (0..nev)
            .filter(|&i| !res.accepted(i, tol) && res.residuals[i] <= res.floors[i])
            .count();
        if accepted + limited < nev {
            return Ok(None);
        }
        let (res, x) = reorder(res, x, cfg.order, self.st.factor.shift());
        let warning = (limited > 0).then(|| {
            format!(
                "{limited} mode(s) have a residual above the tolerance {tol:e} (worst \
                 {worst_true:.2e}) but below the double-precision rounding level of their \
                 vectors"
            )
        });
        Ok(Some(Output {
            res,
            vectors: x,
            next,
            warning,
        }))
    }

    /// Counts the accepted wanted pairs of a check and reports them; returns
    /// `(accepted, worst true residual)`, also kept for a failure report.
    fn report(&mut self, res: &Residuals, progress: &mut dyn FnMut(Progress)) -> (usize, f64) {
        let (accepted, worst_true) = res.summary(self.nev, self.st.cfg.tolerance);
        self.last_true = Some((accepted, worst_true));
        progress(Progress::Verified {
            cycle: self.rr,
            accepted,
            wanted: self.nev,
            worst_residual: worst_true,
        });
        (accepted, worst_true)
    }

    /// Enlarges the basis when more pairs are wanted than it was made for
    /// ([`preferred_basis`]); [`EigenError::Capacity`] when it no longer fits.
    fn grow(&mut self) -> Result<(), EigenError> {
        let (b, n) = (self.st.b, self.st.n);
        let p_max = preferred_basis(self.nev, b, n, self.st.cfg.max_basis);
        if p_max > self.p_max {
            if p_max + b > n {
                return Err(EigenError::Capacity);
            }
            self.p_max = p_max;
            self.st.grow(p_max + b);
        }
        Ok(())
    }

    /// [`EigenError::NoConvergence`] with the true residuals of the current
    /// Ritz vectors (the estimates can be orders of magnitude off, see
    /// [`PRIOR_RATIO`]).
    fn no_convergence(&mut self, ritz: &Ritz) -> EigenError {
        let cfg = self.st.cfg;
        let last = self.last_true.filter(|_| self.last_check == self.rr);
        let (converged, worst_residual) = match last {
            Some(v) => v,
            None => {
                let x = ritz.purified(&self.st, self.nev);
                let res = true_residuals(self.k, self.st.m, x.as_ref(), cfg, &mut self.st.c);
                res.summary(self.nev, cfg.tolerance)
            }
        };
        EigenError::NoConvergence {
            cycles: cfg.max_cycles,
            converged,
            wanted: self.nev,
            worst_residual,
        }
    }

    /// Thick restart ([`State::restart`]): keeps the [`restart_size`] most
    /// wanted Ritz pairs and all locked ones in preference order, the
    /// converged ones (estimate ≤ [`LOCK_TOLERANCE`]) moved to the front and
    /// locked.
    fn restart(&mut self, ritz: &Ritz) {
        self.st.c.cycles += 1;
        let t = Instant::now();
        let lk = ritz.locked;
        let keep = restart_size(self.nev, self.p_max, self.st.b);
        let mut kept: Vec<usize> = ritz.order[..keep].to_vec();
        kept.extend(ritz.order[keep..].iter().cloned().filter(|&i| i < lk));
        let lockable =
            |i: usize| i < lk || ritz.by.col(i).norm_l2() <= LOCK_TOLERANCE * ritz.theta[i].abs();
        let mut sel: Vec<usize> = kept.iter().cloned().filter(|&i| lockable(i)).collect();
        let locked = sel.len();
        sel.extend(kept.iter().cloned().filter(|&i| !lockable(i)));
        self.p = self
            .st
            .restart(self.p, &ritz.y, &ritz.theta, &ritz.coupling, &sel, locked);
        self.st.c.ortho_seconds += t.elapsed().as_secs_f64();
        self.st.c.restart_seconds += t.elapsed().as_secs_f64();
    }
}

/// Ritz pairs kept at a restart: about half way between `nev` and `p_max`,
/// leaving a whole number of blocks to expand.
fn restart_size(nev: usize, p_max: usize, b: usize) -> usize {
    let k = nev + (p_max - nev) / 2;
    let free = (p_max - k).div_ceil(b).max(1) * b;
    p_max.saturating_sub(free).max(nev.min(p_max - b))
}
