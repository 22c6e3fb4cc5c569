//! The Lanczos basis and its block operations: solve, Gram–Schmidt in the
//! M-inner product, block normalisation, expansion, rigid purification.
//! See the `lanczos` module for the method.

use super::factor::Factor;
use super::lanczos::{sym_eig, Config, Counters, PURIFY_RATIO};
use super::ops::{gram, mul, sub_mul, sym_spmm, SplitMix64};
use super::residual::diag_dots;
use super::{classify_rigid, EigenError};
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

/// Classical Gram–Schmidt is done twice for every block ("twice is
/// enough"): once on the raw block `W = T V_j` with a fresh `M W`, and once on
/// the normalised block `U` with the fresh `M U` that is needed anyway for the
/// next right-hand side. A third pass (before normalising, on a fresh `M W`)
/// is added when the first cancelled so much (`‖W_after‖ < REORTH_RATIO
/// ‖W_raw‖`) that its own rounding, `≈ ε ‖W_raw‖`, is no longer small
/// relative to what is left.
const REORTH_RATIO: f64 = 1e-6;

impl State<'_> {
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
        self.c.gs_seconds += t.elapsed().as_secs_f64();
        c
    }

    /// First Gram–Schmidt pass of `w` against `V[:, 0..q]` (plus an extra
    /// one on a fresh `M w` after a catastrophic cancellation). Returns the
    /// coefficients, `z ≈ M w` after the passes and the largest M-norm of
    /// the columns before them.
    pub(super) fn orthogonalise(
        &mut self,
        w: &mut Mat<f64>,
        q: usize,
    ) -> (Mat<f64>, Mat<f64>, f64) {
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
    pub(super) fn normalise(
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
    pub(super) fn expand(&mut self, p: usize) -> Result<(), EigenError> {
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
    pub(super) fn purify_rigid(&mut self, p: usize) -> Result<Option<usize>, EigenError> {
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

/// M-norms of the columns of `w` given `z = M w`.
fn m_norms(w: MatRef<'_, f64>, z: MatRef<'_, f64>) -> Vec<f64> {
    diag_dots(w, z)
        .into_iter()
        .map(|d| d.max(0.0).sqrt())
        .collect()
}
