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
//! classical Gram–Schmidt in the M-inner product, BLAS-3 `C = VᵀMW`,
//! `W ← W − V C`, done twice ("twice is enough", Giraud–Langou–Rozložník):
//! on `W` with a fresh `M W`, and on the normalised block `U` with the fresh
//! `M U` (needed anyway as the next right-hand side). The block is
//! M-orthonormalised through the eigen-decomposition of its Gram matrix;
//! rank deficiency (an invariant subspace was reached) is repaired by seeded
//! random directions.
//!
//! # Rayleigh–Ritz, residuals, locking
//!
//! `H = Y Θ Yᵀ` (faer dense self-adjoint eigensolver). The Ritz vector
//! `x = V y` satisfies `T x − θ x = V_next B y`, so `‖B y‖₂ / |θ|` is its
//! relative residual in `T` (M-norm), the *estimate*. Pairs are accepted only
//! on the *true* residual of the pencil, from explicit sparse products:
//!
//! ```text
//! λ = xᵀKx / xᵀMx,    ρ = ‖Kx − λMx‖₂ / max(‖Kx‖₂, λ_e ‖Mx‖₂),
//! ```
//!
//! where `λ_e` is the first elastic eigenvalue (rigid modes, `Kx ≈ 0`, are
//! measured on the scale of the elastic spectrum); the pair passes when
//! `ρ ≤ max(tol, 10 ρ_floor)` with `ρ_floor = ε ‖|K||x| + |λ||M||x|‖ / (same
//! denominator)`, the rounding level of ρ itself. True residuals are
//! computed when the estimates predict success (the ratio true / estimate is
//! learnt at each failed check). Pairs whose estimate reaches
//! [`LOCK_TOLERANCE`] are locked at the next restart: they stay in the basis
//! (everything is orthogonalised against them) but leave `H`, which keeps
//! their θ — huge for rigid modes — out of the dense eigensolver.
//!
//! # Thick restart
//!
//! When the basis reaches `p_max ≈ 2 nev` columns, the `k` most wanted Ritz
//! pairs are kept (`k ≈ nev + (p_max − nev)/2`): `V ← V Y_k`, `H ← diag(θ_k)`,
//! the coupling becomes `B Y_k`, and the expansion continues from `V_next`
//! (Wu & Simon's thick-restart Lanczos, the symmetric Krylov–Schur method).

use super::factor::Factor;
use super::ops::{gram, mul, sub_mul, sym_spmm, SplitMix64};
use super::residual::{diag_dots, refine, true_residuals, Residuals};
use super::{classify_rigid, EigenError, Progress};
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatMut, MatRef, Par};
use std::time::Instant;

/// The true residuals are computed once every wanted Ritz pair has an
/// estimated relative residual in `T` below this value.
const CHECK_ESTIMATE: f64 = 1e-6;
/// Rigid purification is done when `|σ| < PURIFY_RATIO · λ_e`.
const PURIFY_RATIO: f64 = 1e-2;
/// Ritz pairs whose estimated relative residual in `T` is below this are
/// locked at the next restart.
const LOCK_TOLERANCE: f64 = 1e-14;
/// Cycles between true-residual checks at most, once checks have started.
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
    pub seed: u64,
    pub order: Order,
    pub par: Par,
    /// Median of `K_ii / M_ii` (spectrum scale for rigid classification).
    pub lambda_diag: f64,
    pub rigid_tolerance: f64,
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
    pub ritz_seconds: f64,
}

/// Converged wanted pairs, in preference order.
pub(crate) struct Output {
    pub res: Residuals,
    pub vectors: Mat<f64>,
    /// Ritz value following the wanted ones (in preference order) and its
    /// estimated residual in T, when available.
    pub next: Option<(f64, f64)>,
}

/// `(V_new, M V_new, B = V_newᵀ M W)` from [`State::normalise`].
type NewBlock = (Mat<f64>, Mat<f64>, Mat<f64>);

struct State<'a> {
    m: SparseColMatRef<'a, usize, f64>,
    factor: &'a Factor<'a>,
    cfg: &'a Config,
    n: usize,
    b: usize,
    /// Basis `V` (n × cap) and `M V`, kept up to date by the same linear
    /// combinations, so that the Gram–Schmidt passes need no sparse product.
    v: Mat<f64>,
    mv: Mat<f64>,
    h: Mat<f64>,
    /// Leading columns of `V` that are locked (converged, deflated).
    locked: usize,
    rng: SplitMix64,
    c: Counters,
}

/// Classical Gram–Schmidt is done twice for every block ("twice is
/// enough"): once on the raw block `W = T V_j` with a fresh `M W`, and once on
/// the normalised block `U` with the fresh `M U` that is needed anyway for the
/// next right-hand side. A third pass (before normalising, on a fresh `M W`)
/// is added when the first cancelled so much (`‖W_after‖ < REORTH_RATIO
/// ‖W_raw‖`) that its own rounding, `≈ ε ‖W_raw‖`, is no longer small
/// relative to what is left.
const REORTH_RATIO: f64 = 1e-6;

impl State<'_> {
    fn spmm_m(&mut self, x: MatRef<'_, f64>) -> Mat<f64> {
        let t = Instant::now();
        let mut y = Mat::zeros(self.n, x.ncols());
        sym_spmm(self.m, x, y.as_mut());
        self.c.spmm_columns += x.ncols();
        self.c.ortho_seconds += t.elapsed().as_secs_f64();
        y
    }

    /// `W = A⁻¹ R` in place.
    fn solve(&mut self, w: MatMut<'_, f64>) {
        let t = Instant::now();
        self.c.rhs_solved += w.ncols();
        self.c.block_solves += 1;
        self.factor.solve_in_place(w, self.cfg.par);
        self.c.solve_seconds += t.elapsed().as_secs_f64();
    }

    /// One classical Gram–Schmidt pass of `(w, z = M w)` against
    /// `V[:, 0..q]` in the M-inner product: `C = Vᵀz`, `w −= V C`,
    /// `z −= (MV) C`. `z` must be accurate (a fresh product) on entry for `C`
    /// to be; on exit it carries rounding of order `ε ‖z_entry‖`.
    fn cgs_pass(&mut self, w: &mut Mat<f64>, z: &mut Mat<f64>, q: usize) -> Mat<f64> {
        let t = Instant::now();
        let vq = self.v.as_ref().subcols(0, q);
        let c = gram(vq, z.as_ref());
        sub_mul(w.as_mut(), vq, c.as_ref(), self.cfg.par);
        sub_mul(
            z.as_mut(),
            self.mv.as_ref().subcols(0, q),
            c.as_ref(),
            self.cfg.par,
        );
        self.c.ortho_seconds += t.elapsed().as_secs_f64();
        c
    }

    /// First Gram–Schmidt pass of `w` against `V[:, 0..q]` (plus an extra
    /// one on a fresh `M w` after a catastrophic cancellation). Returns the
    /// coefficients, `z ≈ M w` after the passes and the largest M-norm of
    /// the columns before them.
    fn orthogonalise(&mut self, w: &mut Mat<f64>, q: usize) -> (Mat<f64>, Mat<f64>, f64) {
        let mut z = self.spmm_m(w.as_ref());
        let before = m_norms(w.as_ref(), z.as_ref());
        let raw = before.iter().cloned().fold(0.0, f64::max);
        if q == 0 {
            return (Mat::zeros(0, w.ncols()), z, raw);
        }
        let mut coef = self.cgs_pass(w, &mut z, q);
        let after = m_norms(w.as_ref(), z.as_ref());
        if after
            .iter()
            .zip(&before)
            .any(|(&a, &b)| a < REORTH_RATIO * b)
        {
            self.c.second_passes += 1;
            z = self.spmm_m(w.as_ref());
            coef += self.cgs_pass(w, &mut z, q);
        }
        (coef, z, raw)
    }

    /// M-orthonormalises the block `w` (orthogonalised once against
    /// `V[:, 0..q]`), with `z ≈ M w`. Returns `(V_new, M V_new, B = V_newᵀ M w)`.
    ///
    /// `U = w Q Λ^{-1/2}` from the eigen-decomposition `wᵀMw = Q Λ Qᵀ`;
    /// directions with `Λ_i ≤ (1e-10 ‖w_raw‖)²` (an invariant subspace was
    /// reached) are replaced by random vectors. Then `M U` is computed, the
    /// second Gram–Schmidt pass is made on `(U, M U)`, and the Gram matrix of
    /// `U` is used once more to make the block orthonormal to rounding in the
    /// true M-inner product.
    fn normalise(
        &mut self,
        w: &Mat<f64>,
        z: &Mat<f64>,
        q: usize,
        raw: f64,
    ) -> Result<NewBlock, EigenError> {
        let b = w.ncols();
        let t = Instant::now();
        let (evec, eval) = sym_eig(gram(w.as_ref(), z.as_ref()))?;
        let scale = raw.max(f64::MIN_POSITIVE);
        let good: Vec<usize> = (0..b)
            .filter(|&i| eval[i] > (1e-10 * scale).powi(2))
            .collect();
        let mut tmat = Mat::zeros(b, good.len());
        for (c, &i) in good.iter().enumerate() {
            let s = eval[i].sqrt().recip();
            for r in 0..b {
                tmat[(r, c)] = evec[(r, i)] * s;
            }
        }
        let mut u = Mat::zeros(self.n, b);
        u.as_mut().subcols_mut(0, good.len()).copy_from(mul(
            w.as_ref(),
            tmat.as_ref(),
            self.cfg.par,
        ));
        self.c.ortho_seconds += t.elapsed().as_secs_f64();
        let deflated = good.len() < b;
        if deflated {
            // Invariant subspace reached: continue with random directions.
            self.c.deflations += 1;
            let d = b - good.len();
            let mut r = Mat::zeros(self.n, d);
            self.rng.fill(r.as_mut());
            u.as_mut().subcols_mut(good.len(), d).copy_from(&r);
        }
        let mut mu = self.spmm_m(u.as_ref());
        if q > 0 {
            self.cgs_pass(&mut u, &mut mu, q);
            if deflated {
                mu = self.spmm_m(u.as_ref());
                self.cgs_pass(&mut u, &mut mu, q);
            }
        }
        let t = Instant::now();
        let (evec, eval) = sym_eig(gram(u.as_ref(), mu.as_ref()))?;
        if eval[0] <= 1e-14 * eval[b - 1].max(f64::MIN_POSITIVE) {
            return Err(EigenError::Breakdown(
                "the Lanczos block lost rank twice".into(),
            ));
        }
        let mut tm = evec;
        for c in 0..b {
            let s = eval[c].sqrt().recip();
            for r in 0..b {
                tm[(r, c)] *= s;
            }
        }
        let u = mul(u.as_ref(), tm.as_ref(), self.cfg.par);
        let mu = mul(mu.as_ref(), tm.as_ref(), self.cfg.par);
        let bmat = gram(u.as_ref(), z.as_ref());
        self.c.ortho_seconds += t.elapsed().as_secs_f64();
        Ok((u, mu, bmat))
    }

    /// One expansion step from the last block `V[:, p..p+b]`.
    fn expand(&mut self, p: usize) -> Result<(), EigenError> {
        let b = self.b;
        let mut w = self.mv.as_ref().subcols(p, b).to_owned();
        self.solve(w.as_mut());
        let q = p + b;
        let (coef, z, raw) = self.orthogonalise(&mut w, q);
        // Locked vectors are eigenvectors: their coefficients are zero in
        // exact arithmetic (deflation); what was computed is removed from W
        // but not entered in H.
        for j in 0..b {
            for i in 0..q {
                let c = if i < self.locked { 0.0 } else { coef[(i, j)] };
                self.h[(i, p + j)] = c;
                self.h[(p + j, i)] = c;
            }
        }
        for j in 0..b {
            for i in 0..j {
                let s = 0.5 * (coef[(p + i, j)] + coef[(p + j, i)]);
                self.h[(p + i, p + j)] = s;
                self.h[(p + j, p + i)] = s;
            }
        }
        let (vn, mvn, bmat) = self.normalise(&w, &z, q, raw)?;
        self.v.as_mut().subcols_mut(q, b).copy_from(&vn);
        self.mv.as_mut().subcols_mut(q, b).copy_from(&mvn);
        for j in 0..b {
            for i in 0..b {
                self.h[(q + i, p + j)] = bmat[(i, j)];
                self.h[(p + j, q + i)] = bmat[(i, j)];
            }
        }
        Ok(())
    }

    /// Rigid-mode purification, once, early in the first cycle.
    ///
    /// With σ tiny compared with the first elastic eigenvalue `λ_e`, the
    /// rigid components of a block are amplified by `θ_r / θ_e = (λ_e − σ) /
    /// |σ|` in `T`, and the solve's rounding (relative to the whole block)
    /// lands in the elastic directions at a level `ε θ_r / θ_e`, which no
    /// later step removes. So as soon as the rigid Ritz pairs are known
    /// (after two expansions: the rigid Ritz vectors are then accurate to
    /// `(θ_e/θ_r)²`), they are locked and the rest of the
    /// basis is replaced by a fresh block `T X` with `X ⊥_M` the rigid modes.
    /// Returns the new basis size, or `None` when there is nothing to do.
    fn purify_rigid(&mut self, p: usize) -> Result<Option<usize>, EigenError> {
        let b = self.b;
        let sigma = self.factor.sigma;
        let (y, theta) = sym_eig(self.h.as_ref().submatrix(0, 0, p, p).to_owned())?;
        let coupling = self.h.as_ref().submatrix(p, 0, b, p).to_owned();
        let by = mul(coupling.as_ref(), y.as_ref(), Par::Seq);
        let lam: Vec<f64> = theta.iter().map(|&t| sigma + 1.0 / t).collect();
        let (rigid, lambda_e) =
            classify_rigid(&lam, self.cfg.lambda_diag, self.cfg.rigid_tolerance);
        let chosen: Vec<usize> = (0..p)
            .filter(|&i| rigid[i] && by.col(i).norm_l2() <= 1e-10 * theta[i].abs())
            .collect();
        let far = lambda_e.is_none_or(|e| sigma.abs() < PURIFY_RATIO * e);
        if chosen.is_empty() || !far {
            return Ok(None);
        }
        self.c.purifications += 1;
        let r = chosen.len();
        let mut yr = Mat::zeros(p, r);
        for (c, &i) in chosen.iter().enumerate() {
            yr.col_mut(c).copy_from(y.col(i));
        }
        for mat in [&mut self.v, &mut self.mv] {
            let vr = mul(mat.as_ref().subcols(0, p), yr.as_ref(), self.cfg.par);
            mat.as_mut().subcols_mut(0, r).copy_from(&vr);
        }
        self.h.fill(0.0);
        for (c, &i) in chosen.iter().enumerate() {
            self.h[(c, c)] = theta[i];
        }
        self.locked = r;
        // Fresh start block T X, X ⊥_M rigid, orthogonalised again after T.
        let mut x = Mat::zeros(self.n, b);
        self.rng.fill(x.as_mut());
        let (_, z, raw) = self.orthogonalise(&mut x, r);
        let (x, mx, _) = self.normalise(&x, &z, r, raw)?;
        let mut w = mx;
        self.solve(w.as_mut());
        let _ = x;
        let (_, z, raw) = self.orthogonalise(&mut w, r);
        let (vn, mvn, _) = self.normalise(&w, &z, r, raw)?;
        self.v.as_mut().subcols_mut(r, b).copy_from(&vn);
        self.mv.as_mut().subcols_mut(r, b).copy_from(&mvn);
        Ok(Some(r))
    }

    fn grow(&mut self, cap: usize) {
        if cap <= self.v.ncols() {
            return;
        }
        for mat in [&mut self.v, &mut self.mv] {
            let mut v = Mat::zeros(self.n, cap);
            v.as_mut().subcols_mut(0, mat.ncols()).copy_from(&*mat);
            *mat = v;
        }
        let mut h = Mat::zeros(cap, cap);
        h.as_mut()
            .submatrix_mut(0, 0, self.h.nrows(), self.h.ncols())
            .copy_from(&self.h);
        self.h = h;
    }
}

/// M-norms of the columns of `w` given `z = M w`.
fn m_norms(w: MatRef<'_, f64>, z: MatRef<'_, f64>) -> Vec<f64> {
    diag_dots(w, z)
        .into_iter()
        .map(|d| d.max(0.0).sqrt())
        .collect()
}

/// Symmetric eigen-decomposition (ascending), symmetrising the input:
/// Householder tridiagonalisation and the implicit QR algorithm.
///
/// faer switches to divide and conquer from n = 128 on; on strongly graded
/// matrices (like the projected `H` of shift-invert, or `L⁻¹KL⁻ᵀ`) its
/// eigenvectors were observed to lose backward stability (residuals
/// `~1e-9 ‖A‖` at n = 400), so the QR algorithm is used at every size (O(n³),
/// negligible for the ≤ a few hundred columns of a Krylov basis).
pub(crate) fn sym_eig(a: Mat<f64>) -> Result<(Mat<f64>, Vec<f64>), EigenError> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors, SelfAdjointEvdParams};
    let n = a.nrows();
    let s = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let mut params: faer::Spec<SelfAdjointEvdParams, f64> = Default::default();
    params.recursion_threshold = usize::MAX;
    let mut u = Mat::zeros(n, n);
    let mut d = faer::diag::Diag::<f64>::zeros(n);
    let mut mem = MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, Par::Seq, params));
    evd::self_adjoint_evd(s.as_ref(), d.as_mut(), Some(u.as_mut()), Par::Seq, MemStack::new(&mut mem), params)
        .map_err(|e| EigenError::Breakdown(format!("dense symmetric eigensolver failed: {e:?}")))?;
    let vals = (0..n).map(|i| d[i]).collect();
    Ok((u, vals))
}

/// Basis size for `nev` wanted pairs with block `b`: `≈ 2 nev`, at least
/// `nev + 3b`, a multiple of `b`.
pub(crate) fn basis_size(nev: usize, b: usize) -> usize {
    (2 * nev).max(nev + 3 * b).div_ceil(b) * b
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
) -> Result<Output, EigenError> {
    let n = k.nrows();
    let b = cfg.block;
    let sigma = factor.sigma;
    let nev_of = |rigid: usize| {
        let want = if target.exclude_rigid {
            target.count + rigid
        } else {
            target.count
        };
        want.min(target.cap).min(n)
    };
    let mut nev = nev_of(initial_rigid);
    let mut p_max = basis_size(nev, b);
    if p_max + b > n {
        return Err(EigenError::Capacity);
    }
    let mut st = State {
        m,
        factor,
        cfg,
        n,
        b,
        v: Mat::zeros(n, p_max + b),
        mv: Mat::zeros(n, p_max + b),
        h: Mat::zeros(p_max + b, p_max + b),
        locked: 0,
        rng: SplitMix64::new(cfg.seed),
        c: std::mem::take(counters),
    };
    // Start block: T X₀ for a seeded random X₀ (damps the high modes).
    let mut x0 = Mat::zeros(n, b);
    st.rng.fill(x0.as_mut());
    let mut w = st.spmm_m(x0.as_ref());
    st.solve(w.as_mut());
    let (_, z, raw) = st.orthogonalise(&mut w, 0);
    let (v0, mv0, _) = st.normalise(&w, &z, 0, raw)?;
    st.v.as_mut().subcols_mut(0, b).copy_from(&v0);
    st.mv.as_mut().subcols_mut(0, b).copy_from(&mv0);

    let mut p = 0usize;
    let mut ratio: Option<f64> = None;
    let mut last_check = 0usize;
    let mut probed = false;
    'cycles: loop {
        while p + b <= p_max {
            st.expand(p)?;
            p += b;
            if !probed && p >= (2 * b).min(p_max) {
                probed = true;
                if let Some(r) = st.purify_rigid(p)? {
                    p = r;
                    continue 'cycles;
                }
            }
        }
        st.c.cycles += 1;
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
        let new_p_max = basis_size(nev, b);
        st.c.ritz_seconds += t.elapsed().as_secs_f64();
        let estimated = est[..nev].iter().filter(|&&e| e <= cfg.tolerance).count();
        let worst = est[..nev].iter().cloned().fold(0.0, f64::max);
        progress(Progress::Iteration {
            cycle: st.c.cycles,
            basis: p,
            wanted: nev,
            converged: estimated,
            worst_estimate: worst,
        });

        // True residuals are computed when the estimates predict success:
        // first when all are below CHECK_ESTIMATE, then when the worst
        // estimate times the ratio (worst failing true residual / worst
        // estimate) seen at the last failed check is below the tolerance, and
        // at least every CHECK_EVERY cycles.
        let due = match ratio {
            None => worst <= CHECK_ESTIMATE,
            Some(r) => worst * r <= cfg.tolerance || st.c.cycles >= last_check + CHECK_EVERY,
        };
        if due {
            // Verify on the true residuals of the pencil.
            let t = Instant::now();
            let mut yw = Mat::zeros(p, nev);
            for (c, &i) in order[..nev].iter().enumerate() {
                yw.col_mut(c).copy_from(y.col(i));
            }
            let x = mul(st.v.as_ref().subcols(0, p), yw.as_ref(), cfg.par);
            let res = true_residuals(k, m, x.as_ref(), cfg, &mut st.c);
            st.c.ritz_seconds += t.elapsed().as_secs_f64();
            let accepted = (0..nev).filter(|&i| res.accepted(i, cfg.tolerance)).count();
            let worst_true = res.residuals.iter().cloned().fold(0.0, f64::max);
            if std::env::var("EIGEN_DEBUG").is_ok() {
                eprintln!("cycle {} locked {}\nlambda {:?}\nres {:?}\nfloor {:?}\nest {:?}", st.c.cycles, st.locked, res.lambda, res.residuals, res.floors, &est[..nev]);
            }
            progress(Progress::Verified {
                cycle: st.c.cycles,
                accepted,
                wanted: nev,
                worst_residual: worst_true,
            });
            let next = (nev < p).then(|| (lam[nev], est[nev]));
            if accepted == nev {
                *counters = st.c;
                return Ok(Output { res, vectors: x, next });
            }
            // Failing pairs that the iteration can no longer improve
            // (locked, or estimate at its floor): residual correction.
            let stalled: Vec<usize> = (0..nev).filter(|&i| !res.accepted(i, cfg.tolerance)).collect();
            if stalled.iter().all(|&i| est[i] <= LOCK_TOLERANCE) {
                st.c.refinements += 1;
                let (x, res) = refine(k, m, factor, &x, &res, &stalled, cfg, &mut st.c)?;
                let accepted = (0..nev).filter(|&i| res.accepted(i, cfg.tolerance)).count();
                progress(Progress::Verified {
                    cycle: st.c.cycles,
                    accepted,
                    wanted: nev,
                    worst_residual: res.residuals.iter().cloned().fold(0.0, f64::max),
                });
                if accepted == nev {
                    let (res, x) = reorder(res, x, cfg.order, sigma);
                    *counters = st.c;
                    return Ok(Output { res, vectors: x, next });
                }
            }
            let failing = (0..nev)
                .filter(|&i| !res.accepted(i, cfg.tolerance))
                .map(|i| res.residuals[i])
                .fold(0.0, f64::max);
            let observed = (failing / worst.max(1e-300)).clamp(1.0, 1e8);
            last_check = st.c.cycles;
            ratio = Some(observed);
        }
        if st.c.cycles >= cfg.max_cycles {
            let converged = est[..nev].iter().filter(|&&e| e <= cfg.tolerance).count();
            *counters = st.c;
            return Err(EigenError::NoConvergence {
                cycles: cfg.max_cycles,
                converged,
                wanted: nev,
                worst_residual: worst,
            });
        }
        // Thick restart.
        if new_p_max > p_max {
            if new_p_max + b > n {
                *counters = st.c;
                return Err(EigenError::Capacity);
            }
            p_max = new_p_max;
            st.grow(p_max + b);
        }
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
    }
}

/// Ritz pairs kept at a restart: about half way between `nev` and `p_max`,
/// leaving a whole number of blocks to expand.
fn restart_size(nev: usize, p_max: usize, b: usize) -> usize {
    let k = nev + (p_max - nev) / 2;
    let free = (p_max - k).div_ceil(b).max(1) * b;
    p_max.saturating_sub(free).max(nev.min(p_max - b))
}

/// Puts refined pairs (ascending λ) back in preference order.
fn reorder(res: Residuals, x: Mat<f64>, order: Order, sigma: f64) -> (Residuals, Mat<f64>) {
    let mut idx: Vec<usize> = (0..res.lambda.len()).collect();
    if order == Order::Magnitude {
        idx.sort_by(|&a, &b| (res.lambda[a] - sigma).abs().total_cmp(&(res.lambda[b] - sigma).abs()));
    }
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let res2 = Residuals { lambda: pick(&res.lambda), residuals: pick(&res.residuals), floors: pick(&res.floors) };
    let x2 = Mat::from_fn(x.nrows(), idx.len(), |r, c| x[(r, idx[c])]);
    (res2, x2)
}
