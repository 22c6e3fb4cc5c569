//! The Lanczos basis and its block operations: solve, Gram–Schmidt in the
//! M-inner product, block normalisation, expansion, rigid purification.
//! See the `lanczos` module for the method.

use super::config::{Config, Counters};
use super::error::EigenError;
use super::ops::{col_norms, copy, gram, mul, sub_mul};
use super::rigid::classify_rigid;
use super::sym_eig::sym_eig;
use crate::rng::SplitMix64;
use crate::sparse::sym_spmm;
use crate::sparse::Factor;
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatMut, MatRef, Par};
use std::time::Instant;

/// `(V_new, M V_new, B = V_newᵀ M W)` from [`State::normalise`].
type NewBlock = (Mat<f64>, Mat<f64>, Mat<f64>);

pub(super) struct State<'a> {
    pub(super) m: SparseColMatRef<'a, usize, f64>,
    pub(super) factor: &'a Factor<'a>,
    pub(super) cfg: &'a Config,
    pub(super) n: usize,
    pub(super) b: usize,
    /// Basis `V` (n × cap) and `M V`, kept up to date by the same linear
    /// combinations, so that the Gram–Schmidt passes need no sparse product.
    pub(super) v: Mat<f64>,
    pub(super) mv: Mat<f64>,
    pub(super) h: Mat<f64>,
    /// Leading columns of `V` that are locked (converged, deflated).
    pub(super) locked: usize,
    pub(super) rng: SplitMix64,
    pub(super) c: Counters,
}

/// A third Gram–Schmidt pass is made when the two passes cancelled so much
/// (`‖W_after‖ < REORTH_RATIO ‖W_raw‖`) that their own rounding,
/// `≈ ε ‖W_raw‖`, is no longer small relative to what is left.
const REORTH_RATIO: f64 = 1e-6;
/// Rigid purification is done when `|σ| < PURIFY_RATIO · λ_e`.
const PURIFY_RATIO: f64 = 1e-2;

impl<'a> State<'a> {
    /// An empty basis with room for `cap` columns: `V` and `M V` (zeroed on
    /// two threads, which faults their fresh pages in) and `H`.
    pub(super) fn new(
        m: SparseColMatRef<'a, usize, f64>,
        factor: &'a Factor<'a>,
        cfg: &'a Config,
        cap: usize,
        c: Counters,
    ) -> Self {
        let n = m.nrows();
        let (v, mv) = rayon::join(|| Mat::zeros(n, cap), || Mat::zeros(n, cap));
        State {
            m,
            factor,
            cfg,
            n,
            b: cfg.block,
            v,
            mv,
            h: Mat::zeros(cap, cap),
            locked: 0,
            rng: SplitMix64::new(cfg.seed),
            c,
        }
    }

    /// Locks the known rigid modes ([`Config::known`]) in front, with
    /// `H = diag(θ_r)` there; returns their number.
    pub(super) fn lock_known(&mut self) -> usize {
        let Some(known) = &self.cfg.known else {
            return 0;
        };
        let r = known.vectors.ncols();
        self.v.as_mut().subcols_mut(0, r).copy_from(&known.vectors);
        self.mv
            .as_mut()
            .subcols_mut(0, r)
            .copy_from(&known.m_vectors);
        for (i, &l) in known.lambda.iter().enumerate() {
            self.h[(i, i)] = 1.0 / (l - self.factor.shift());
        }
        self.locked = r;
        r
    }

    /// Start block `T X₀` for a seeded random `X₀` (damps the high modes),
    /// M-orthogonal to `V[:, 0..p]`, stored at `V[:, p..p+b]`.
    pub(super) fn start_block(&mut self, p: usize) -> Result<(), EigenError> {
        let mut x0 = Mat::zeros(self.n, self.b);
        self.rng.fill(x0.as_mut());
        let mut w = self.spmm_m(x0.as_ref());
        self.solve(w.as_mut());
        let raw = max_norm(w.as_ref());
        let mut coef = self.orthogonalise(&mut w, p);
        let (v0, mv0, _) = self.normalise(&mut w, &mut coef, p, raw)?;
        self.store(p, &v0, &mv0);
        Ok(())
    }

    /// `V[:, q..q+b] = vn`, `M V[:, q..q+b] = mvn`.
    fn store(&mut self, q: usize, vn: &Mat<f64>, mvn: &Mat<f64>) {
        self.v.as_mut().subcols_mut(q, self.b).copy_from(vn);
        self.mv.as_mut().subcols_mut(q, self.b).copy_from(mvn);
    }

    pub(super) fn spmm_m(&mut self, x: MatRef<'_, f64>) -> Mat<f64> {
        let t = Instant::now();
        let mut y = Mat::zeros(self.n, x.ncols());
        sym_spmm(self.m, x, y.as_mut());
        self.c.spmm_columns += x.ncols();
        self.c.ortho_seconds += t.elapsed().as_secs_f64();
        self.c.spmm_seconds += t.elapsed().as_secs_f64();
        y
    }

    /// `W = A⁻¹ R` in place.
    pub(super) fn solve(&mut self, w: MatMut<'_, f64>) {
        let t = Instant::now();
        self.c.rhs_solved += w.ncols();
        self.c.block_solves += 1;
        self.factor.solve_in_place(w, self.cfg.par);
        self.c.solve_seconds += t.elapsed().as_secs_f64();
    }

    /// One classical Gram–Schmidt pass of `w` against `V[:, 0..q]` in the
    /// M-inner product, with the stored `M V` (no sparse product):
    /// `C = (MV)ᵀ w = Vᵀ M w`, `w ← w − V C`.
    fn cgs_pass(&mut self, w: &mut Mat<f64>, q: usize) -> Mat<f64> {
        let t = Instant::now();
        let c = gram(self.mv.as_ref().subcols(0, q), w.as_ref());
        sub_mul(
            w.as_mut(),
            self.v.as_ref().subcols(0, q),
            c.as_ref(),
            self.cfg.par,
        );
        self.c.ortho_seconds += t.elapsed().as_secs_f64();
        self.c.gs_seconds += t.elapsed().as_secs_f64();
        c
    }

    /// Block classical Gram–Schmidt of `w` against `V[:, 0..q]`, done twice
    /// ("twice is enough", Giraud–Langou–Rozložník): `C = C₁ + C₂` with
    /// `C_k = Vᵀ M w` before pass k. Returns `C` (q × b, zero rows for q = 0).
    pub(super) fn orthogonalise(&mut self, w: &mut Mat<f64>, q: usize) -> Mat<f64> {
        if q == 0 {
            return Mat::zeros(0, w.ncols());
        }
        let mut coef = self.cgs_pass(w, q);
        coef += self.cgs_pass(w, q);
        coef
    }

    /// M-orthonormalises the block `w` (orthogonalised against `V[:, 0..q]`
    /// with coefficients `coef`, updated if a third pass is made; `raw` is
    /// the largest Euclidean column norm before orthogonalisation). Returns
    /// `(V_new, M V_new, B = V_newᵀ M w)`.
    ///
    /// Two symmetric (Löwdin) normalisations, one sparse product:
    /// `wᵀw = Q₁Λ₁Q₁ᵀ`, `U₁ = w Q₁Λ₁^{-1/2}` (Euclidean-orthonormal, so its
    /// M-Gram matrix has the condition of `M` on the block at most), then the
    /// fresh `M U₁`, `U₁ᵀMU₁ = Q₂Λ₂Q₂ᵀ`, `U = U₁Q₂Λ₂^{-1/2}` and
    /// `M U = (M U₁) Q₂Λ₂^{-1/2}`: `M U` is a fresh product up to a
    /// well-conditioned combination, so the stored `M V` stays accurate.
    /// Directions with `Λ₁ ≤ (1e-10 raw)²` (an invariant subspace was
    /// reached) are replaced by seeded random vectors, orthogonalised twice.
    pub(super) fn normalise(
        &mut self,
        w: &mut Mat<f64>,
        coef: &mut Mat<f64>,
        q: usize,
        raw: f64,
    ) -> Result<NewBlock, EigenError> {
        let b = w.ncols();
        let par = self.cfg.par;
        let t = Instant::now();
        let mut e = gram(w.as_ref(), w.as_ref());
        if q > 0 && (0..b).any(|j| e[(j, j)].sqrt() < REORTH_RATIO * raw) {
            self.c.second_passes += 1;
            *coef += self.cgs_pass(w, q);
            e = gram(w.as_ref(), w.as_ref());
        }
        let (evec, eval) = sym_eig(e)?;
        let scale = raw.max(f64::MIN_POSITIVE);
        let good: Vec<usize> = (0..b)
            .filter(|&i| eval[i] > (1e-10 * scale).powi(2))
            .collect();
        let product = mul(w.as_ref(), lowdin(&evec, &eval, &good).as_ref(), par);
        let mut u = if good.len() == b {
            product
        } else {
            let mut u = Mat::zeros(self.n, b);
            u.as_mut().subcols_mut(0, good.len()).copy_from(product);
            u
        };
        self.c.ortho_seconds += t.elapsed().as_secs_f64();
        if good.len() < b {
            // Invariant subspace reached: continue with random directions.
            self.c.deflations += 1;
            let d = b - good.len();
            let mut r = Mat::zeros(self.n, d);
            self.rng.fill(r.as_mut());
            u.as_mut().subcols_mut(good.len(), d).copy_from(&r);
            if q > 0 {
                self.orthogonalise(&mut u, q);
            }
            let t = Instant::now();
            let (evec, eval) = sym_eig(gram(u.as_ref(), u.as_ref()))?;
            if eval[0] <= 1e-14 * eval[b - 1].max(f64::MIN_POSITIVE) {
                return Err(EigenError::Breakdown(
                    "the Lanczos block lost rank twice".into(),
                ));
            }
            let all: Vec<usize> = (0..b).collect();
            u = mul(u.as_ref(), lowdin(&evec, &eval, &all).as_ref(), par);
            self.c.ortho_seconds += t.elapsed().as_secs_f64();
        }
        let mu = self.spmm_m(u.as_ref());
        let t = Instant::now();
        let (evec, eval) = sym_eig(gram(u.as_ref(), mu.as_ref()))?;
        if eval[0] <= 1e-14 * eval[b - 1].max(f64::MIN_POSITIVE) {
            return Err(EigenError::Breakdown(
                "the Lanczos block is not M-independent".into(),
            ));
        }
        let all: Vec<usize> = (0..b).collect();
        let tm = lowdin(&evec, &eval, &all);
        let u = mul(u.as_ref(), tm.as_ref(), par);
        let mu = mul(mu.as_ref(), tm.as_ref(), par);
        let bmat = gram(mu.as_ref(), w.as_ref());
        self.c.ortho_seconds += t.elapsed().as_secs_f64();
        Ok((u, mu, bmat))
    }

    /// One expansion step from the last block `V[:, p..p+b]`.
    pub(super) fn expand(&mut self, p: usize) -> Result<(), EigenError> {
        let b = self.b;
        let mut w = self.mv.as_ref().subcols(p, b).to_owned();
        self.solve(w.as_mut());
        let q = p + b;
        let raw = max_norm(w.as_ref());
        let mut coef = self.orthogonalise(&mut w, q);
        let (vn, mvn, bmat) = self.normalise(&mut w, &mut coef, q, raw)?;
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
        copy(self.v.as_mut().subcols_mut(q, b), vn.as_ref(), self.cfg.par);
        copy(
            self.mv.as_mut().subcols_mut(q, b),
            mvn.as_ref(),
            self.cfg.par,
        );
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
    pub(super) fn purify_rigid(&mut self, p: usize) -> Result<Option<usize>, EigenError> {
        let b = self.b;
        let sigma = self.factor.shift();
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
        self.rotate(p, &y, &theta, &chosen);
        self.locked = r;
        // Fresh start block T X, X ⊥_M rigid, orthogonalised again after T.
        let mut x = Mat::zeros(self.n, b);
        self.rng.fill(x.as_mut());
        let raw = max_norm(x.as_ref());
        let mut coef = self.orthogonalise(&mut x, r);
        let (_, mut w, _) = self.normalise(&mut x, &mut coef, r, raw)?;
        self.solve(w.as_mut());
        let raw = max_norm(w.as_ref());
        let mut coef = self.orthogonalise(&mut w, r);
        let (vn, mvn, _) = self.normalise(&mut w, &mut coef, r, raw)?;
        self.store(r, &vn, &mvn);
        Ok(Some(r))
    }

    /// Thick restart onto the Ritz vectors `V Y[:, sel]`, the first `locked`
    /// of them locked: `V ← V Y_k` and `M V ← M V Y_k` with the next block
    /// moved behind them, `H ← diag(θ_k)` bordered by the coupling `B Y_k`
    /// of the unlocked ones (`coupling` is `B`, b × p). Returns the new
    /// basis size `|sel|`.
    pub(super) fn restart(
        &mut self,
        p: usize,
        y: &Mat<f64>,
        theta: &[f64],
        coupling: &Mat<f64>,
        sel: &[usize],
        locked: usize,
    ) -> usize {
        let b = self.b;
        let keep = sel.len();
        let yk = self.rotate(p, y, theta, sel);
        for mat in [&mut self.v, &mut self.mv] {
            let next = mat.as_ref().subcols(p, b).to_owned();
            mat.as_mut().subcols_mut(keep, b).copy_from(&next);
        }
        let byk = mul(coupling.as_ref(), yk.as_ref(), Par::Seq);
        for j in locked..keep {
            for i in 0..b {
                self.h[(keep + i, j)] = byk[(i, j)];
                self.h[(j, keep + i)] = byk[(i, j)];
            }
        }
        self.locked = locked;
        keep
    }

    /// The basis rotated onto the Ritz vectors `V Y[:, sel]` (`sel` ⊂
    /// `0..p`): `V ← V Y_k` and `M V ← M V Y_k` in the first `k = |sel|`
    /// columns, `H ← diag(θ_sel)`. Returns `Y_k = Y[:, sel]`.
    fn rotate(&mut self, p: usize, y: &Mat<f64>, theta: &[f64], sel: &[usize]) -> Mat<f64> {
        let k = sel.len();
        let mut yk = Mat::zeros(p, k);
        for (c, &i) in sel.iter().enumerate() {
            yk.col_mut(c).copy_from(y.col(i));
        }
        for mat in [&mut self.v, &mut self.mv] {
            let vk = mul(mat.as_ref().subcols(0, p), yk.as_ref(), self.cfg.par);
            mat.as_mut().subcols_mut(0, k).copy_from(&vk);
        }
        self.h.fill(0.0);
        for (c, &i) in sel.iter().enumerate() {
            self.h[(c, c)] = theta[i];
        }
        yk
    }

    pub(super) fn grow(&mut self, cap: usize) {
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

/// Largest Euclidean column norm.
pub(super) fn max_norm(w: MatRef<'_, f64>) -> f64 {
    col_norms(w).into_iter().fold(0.0, f64::max)
}

/// `Q Λ^{-1/2}` restricted to the columns `which` of the eigen-decomposition
/// `(Q, Λ)` of a Gram matrix.
fn lowdin(evec: &Mat<f64>, eval: &[f64], which: &[usize]) -> Mat<f64> {
    let b = evec.nrows();
    let mut t = Mat::zeros(b, which.len());
    for (c, &i) in which.iter().enumerate() {
        let s = eval[i].sqrt().recip();
        for r in 0..b {
            t[(r, c)] = evec[(r, i)] * s;
        }
    }
    t
}
