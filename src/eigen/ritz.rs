//! Ritz pairs of the Lanczos basis: Rayleigh–Ritz of the projected matrix,
//! the purified Ritz vectors tested for acceptance, and their order of
//! preference.

use super::block::State;
use super::config::Order;
use super::error::EigenError;
use super::ops::mul;
use super::pairs::Residuals;
use super::sym_eig::sym_eig;
use faer::{Mat, Par};

/// Rayleigh–Ritz of a Lanczos basis of `p` columns: `H = Y Θ Yᵀ` and what
/// the iteration reads from it.
///
/// Locked pairs are exact eigenpairs of `H` (decoupled): only the active
/// block `H[lk.., lk..]` is decomposed, which keeps the large θ of converged
/// (e.g. rigid) modes out of the dense eigensolver; the locked ones keep
/// `y = e_i`, `θ = H_ii`.
pub(super) struct Ritz {
    /// Columns of the basis.
    pub p: usize,
    /// Locked columns at the time of the step.
    pub locked: usize,
    /// Eigenvectors `Y` of `H` (p × p).
    pub y: Mat<f64>,
    /// Ritz values `θ` (eigenvalues of `H`), in the order of `y`.
    pub theta: Vec<f64>,
    /// Indices into `θ` in preference order ([`Order`]).
    pub order: Vec<usize>,
    /// Coupling `B` of the next block (b × p).
    pub coupling: Mat<f64>,
    /// `B Y`: column i is `T x_i − θ_i x_i` in the coordinates of `V_next`.
    pub by: Mat<f64>,
    /// Estimated relative residuals `‖B y‖₂ / |θ|`, in preference order.
    pub est: Vec<f64>,
    /// `λ = σ + 1/θ`, in preference order.
    pub lam: Vec<f64>,
}

impl Ritz {
    /// Rayleigh–Ritz of the first `p` columns of the basis of `st`.
    pub(super) fn of(st: &State<'_>, p: usize) -> Result<Self, EigenError> {
        let (lk, b, sigma) = (st.locked, st.b, st.factor.shift());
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
        match st.cfg.order {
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
        Ok(Self {
            p,
            locked: lk,
            y,
            theta,
            order,
            coupling,
            by,
            est,
            lam,
        })
    }

    /// The largest estimate among the first `nev` pairs.
    pub(super) fn worst_estimate(&self, nev: usize) -> f64 {
        self.est[..nev].iter().cloned().fold(0.0, f64::max)
    }

    /// The purified Ritz vectors ([`purified_ritz`]) of the first `nev`
    /// pairs in preference order.
    pub(super) fn purified(&self, st: &State<'_>, nev: usize) -> Mat<f64> {
        purified_ritz(
            st,
            self.p,
            &self.y,
            &self.by,
            &self.theta,
            &self.order[..nev],
        )
    }
}

/// Purified Ritz vectors `x̂ = T x / θ = V y + V_next B y / θ`, M-normalised.
///
/// From `T V = V H + V_next B Eᵀ`, one application of `T` to the Ritz vector
/// `x = V y` costs nothing: `T x = θ x + V_next B y` (Ericsson & Ruhe 1980;
/// Nour-Omid, Parlett, Ericsson & Jensen 1987). With `A x̂ = M x / θ` the
/// pencil residual becomes
///
/// ```text
/// K x̂ − λ M x̂ = −M V_next B y / θ²,
/// ```
///
/// carrying `M` instead of `A = K − σM`: the high-frequency content of
/// `V_next` is no longer amplified by up to `λ_max / λ`, and the true
/// relative residual is of the order of the estimate `‖B y‖ / |θ|` (for the
/// plain `x`, 30–500 times it on the benchmark beam). `‖x̂‖²_M = 1 + ‖B y‖² /
/// θ²` since `V_nextᵀ M V = 0`; the columns are scaled to unit M-norm. Their
/// mutual M-products are `(B yᵢ)·(B yⱼ) / (θᵢ θⱼ)`, the product of two
/// estimates (≲ 1e-16 at acceptance).
pub(super) fn purified_ritz(
    st: &State<'_>,
    p: usize,
    y: &Mat<f64>,
    by: &Mat<f64>,
    theta: &[f64],
    chosen: &[usize],
) -> Mat<f64> {
    let b = st.b;
    let mut yw = Mat::zeros(p + b, chosen.len());
    for (c, &i) in chosen.iter().enumerate() {
        let t = theta[i];
        let scale = 1.0 / (1.0 + (by.col(i).norm_l2() / t).powi(2)).sqrt();
        for r in 0..p {
            yw[(r, c)] = scale * y[(r, i)];
        }
        for r in 0..b {
            yw[(p + r, c)] = scale * by[(r, i)] / t;
        }
    }
    mul(st.v.as_ref().subcols(0, p + b), yw.as_ref(), st.cfg.par)
}

/// Puts refined pairs (ascending λ) back in preference order.
pub(super) fn reorder(
    res: Residuals,
    x: Mat<f64>,
    order: Order,
    sigma: f64,
) -> (Residuals, Mat<f64>) {
    let mut idx: Vec<usize> = (0..res.lambda.len()).collect();
    if order == Order::Magnitude {
        idx.sort_by(|&a, &b| {
            (res.lambda[a] - sigma)
                .abs()
                .total_cmp(&(res.lambda[b] - sigma).abs())
        });
    }
    let pick = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let res2 = Residuals {
        lambda: pick(&res.lambda),
        residuals: pick(&res.residuals),
        floors: pick(&res.floors),
    };
    let x2 = Mat::from_fn(x.nrows(), idx.len(), |r, c| x[(r, idx[c])]);
    (res2, x2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eigen::config::{Config, Counters};
    use crate::sparse::{sym_spmm, FactorKind, FillOrdering, Pencil};
    use faer::sparse::{SparseColMat, Triplet};

    /// 5-point Laplacian on a g × g grid (spectrum ≈ (0, 8)) and a graded
    /// diagonal mass, so that `λ_max / λ_1` is in the thousands.
    fn pencil(g: usize) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        let n = g * g;
        let (mut tk, mut tm) = (Vec::new(), Vec::new());
        for r in 0..g {
            for c in 0..g {
                let i = r * g + c;
                tk.push(Triplet::new(i, i, 4.0));
                for (dr, dc) in [(0usize, 1usize), (1, 0)] {
                    if r + dr < g && c + dc < g {
                        let j = (r + dr) * g + c + dc;
                        tk.push(Triplet::new(i, j, -1.0));
                        tk.push(Triplet::new(j, i, -1.0));
                    }
                }
                tm.push(Triplet::new(i, i, 1.0 + (i % 7) as f64 / 7.0));
            }
        }
        (
            SparseColMat::try_new_from_triplets(n, n, &tk).unwrap(),
            SparseColMat::try_new_from_triplets(n, n, &tm).unwrap(),
        )
    }

    fn residual(
        k: &SparseColMat<usize, f64>,
        m: &SparseColMat<usize, f64>,
        x: faer::ColRef<'_, f64>,
    ) -> f64 {
        let n = x.nrows();
        let xm = x.as_mat().to_owned();
        let (mut kx, mut mx) = (Mat::zeros(n, 1), Mat::zeros(n, 1));
        sym_spmm(k.as_ref(), xm.as_ref(), kx.as_mut());
        sym_spmm(m.as_ref(), xm.as_ref(), mx.as_mut());
        let lam = (xm.transpose() * &kx)[(0, 0)] / (xm.transpose() * &mx)[(0, 0)];
        let r = &kx - &mx * faer::Scale(lam);
        r.norm_l2() / kx.norm_l2()
    }

    /// The purified Ritz vectors of a partly converged block Krylov basis
    /// have true residuals of the order of their estimates `‖B y‖/|θ|`,
    /// while the plain Ritz vectors `V y` are far above them (the factor
    /// `A = K − σM` amplifies the high-mode content of `V_next`); both are
    /// unit vectors in the M-norm.
    #[test]
    fn purified_ritz_residuals_match_the_estimates() {
        let (k, m) = pencil(40);
        let n = k.nrows();
        let pencil = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
        let factor = pencil.factor(-1e-3, FactorKind::Llt, Par::Seq).unwrap();
        let cfg = Config {
            block: 4,
            tolerance: 1e-8,
            max_cycles: 1,
            max_basis: None,
            seed: 7,
            order: Order::Largest,
            par: Par::Seq,
            lambda_diag: 4.0,
            rigid_tolerance: 1e-6,
            known: None,
        };
        let (b, p) = (4usize, 32usize);
        let mut st = State::new(m.as_ref(), &factor, &cfg, p + b, Counters::default());
        st.start_block(0).unwrap();
        for q in (0..p).step_by(b) {
            st.expand(q).unwrap();
        }
        let (y, theta) = sym_eig(st.h.as_ref().submatrix(0, 0, p, p).to_owned()).unwrap();
        let coupling = st.h.as_ref().submatrix(p, 0, b, p).to_owned();
        let by = mul(coupling.as_ref(), y.as_ref(), Par::Seq);
        // Wanted pairs whose estimate is well above rounding: still converging.
        let chosen: Vec<usize> = (0..p)
            .rev()
            .filter(|&i| {
                let est = by.col(i).norm_l2() / theta[i].abs();
                (1e-9..1e-3).contains(&est)
            })
            .take(6)
            .collect();
        assert!(
            chosen.len() >= 3,
            "too few converging pairs: {}",
            chosen.len()
        );
        let xp = purified_ritz(&st, p, &y, &by, &theta, &chosen);
        let mut gain = Vec::new();
        for (c, &i) in chosen.iter().enumerate() {
            let est = by.col(i).norm_l2() / theta[i].abs();
            let plain = mul(
                st.v.as_ref().subcols(0, p),
                y.as_ref().subcols(i, 1),
                Par::Seq,
            );
            let r_plain = residual(&k, &m, plain.col(0));
            let r_pure = residual(&k, &m, xp.col(c));
            let mut mx = Mat::zeros(n, 1);
            sym_spmm(m.as_ref(), xp.as_ref().subcols(c, 1), mx.as_mut());
            let norm_m = (xp.col(c).transpose() * mx.col(0)).sqrt();
            assert!((norm_m - 1.0).abs() < 1e-12, "M-norm {norm_m}");
            assert!(
                r_pure <= 3.0 * est,
                "pair {i}: purified {r_pure:e} vs estimate {est:e}"
            );
            gain.push(r_plain / r_pure);
        }
        let best = gain.iter().cloned().fold(0.0, f64::max);
        assert!(best > 10.0, "purification gained only {gain:?}");
    }
}
