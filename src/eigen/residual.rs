//! True residuals of candidate modes, and their rounding floors.
//!
//! For an approximate eigenpair `(λ, x)` (λ the Rayleigh quotient):
//!
//! ```text
//! ρ = ‖Kx − λMx‖₂ / max(‖Kx‖₂, λ_e ‖Mx‖₂),
//! ρ_floor = ε ‖ |K||x| + |λ| |M||x| ‖₂ / max(‖Kx‖₂, λ_e ‖Mx‖₂).
//! ```
//!
//! `λ_e` is the first elastic eigenvalue among the candidates, so rigid modes
//! (`Kx ≈ 0`) are measured against the scale of the elastic spectrum.
//! `ρ_floor` is the rounding level of evaluating `Kx − λMx` in plain double
//! precision (`|K||x|` is accumulated in the same pass as `Kx`): for the
//! lowest modes of a fine mesh of a slender part it is `≈ ε λ_d / λ`, up to
//! `3e-8` for the first mode of the 122k-DOF beam, so a plain evaluation
//! cannot show `ρ ≤ 1e-8` there whatever the vector. For every pair whose
//! floor exceeds [`ACCURATE_FLOOR`]` · tol` the residual and the Rayleigh
//! quotient are therefore evaluated again with compensated arithmetic
//! (error-free products and sums, Ogita–Rump–Oishi "Dot2": as accurate as a
//! double-double evaluation, then rounded), `λ = λ₀ + xᵀr₀ / xᵀMx`,
//! `r = r₀ − (λ − λ₀) Mx` with `r₀ = Kx − λ₀Mx`. A pair is accepted when
//! this `ρ ≤ tol`.

use super::config::{Config, Counters};
use super::error::EigenError;
use super::ops::{col_norms, gram, mul};
use super::options::AUTO_SHIFT_FRACTION;
use super::pairs::Residuals;
use super::rigid::classify_rigid;
use super::sym_eig::sym_eig;
use crate::sparse::Factor;
use crate::sparse::{sym_spmm, sym_spmm_abs};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::sparse::SparseColMatRef;
use faer::{Mat, MatRef, Par, Side};
use rayon::prelude::*;

/// Pairs with `ρ_floor > ACCURATE_FLOOR · tol` get the compensated
/// evaluation (elsewhere the plain one is accurate to 1 % of `tol`).
const ACCURATE_FLOOR: f64 = 1e-2;
/// Rows per task of the compensated residual.
const ROWS: usize = 4096;
/// Columns per pass of the compensated residual (one AVX2 register).
const GROUP: usize = 4;

/// Rayleigh quotients, true relative residuals and their rounding floors,
/// with `λ_e` the first elastic Rayleigh quotient among the columns of `x`.
pub(crate) fn true_residuals(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    cfg: &Config,
    c: &mut Counters,
) -> Residuals {
    residuals_on_scale(k, m, x, None, cfg, c)
}

/// The first elastic eigenvalue of a candidate set (the residuals' scale
/// `λ_e`), or the fallback `AUTO_SHIFT_FRACTION · λ_d` when all are rigid.
fn elastic_scale(lambda: &[f64], cfg: &Config) -> f64 {
    let (_, lambda_e) = classify_rigid(lambda, cfg.lambda_diag, cfg.rigid_tolerance);
    lambda_e.unwrap_or(AUTO_SHIFT_FRACTION * cfg.lambda_diag)
}

/// [`true_residuals`] with the scale `λ_e` given (`None`: from `x`), so that
/// a subset of a candidate set is measured as in the whole set.
fn residuals_on_scale(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    scale: Option<f64>,
    cfg: &Config,
    c: &mut Counters,
) -> Residuals {
    let n = x.nrows();
    let cols = x.ncols();
    let mut kx = Mat::zeros(n, cols);
    let mut mx = Mat::zeros(n, cols);
    let mut kx_abs = Mat::zeros(n, cols);
    let mut mx_abs = Mat::zeros(n, cols);
    sym_spmm_abs(k, x, kx.as_mut(), kx_abs.as_mut());
    sym_spmm_abs(m, x, mx.as_mut(), mx_abs.as_mut());
    c.spmm_columns += 2 * cols;
    let xkx = diag_dots(x, kx.as_ref());
    let xmx = diag_dots(x, mx.as_ref());
    let lambda: Vec<f64> = (0..cols).map(|j| xkx[j] / xmx[j]).collect();
    let lambda_e = scale.unwrap_or_else(|| elastic_scale(&lambda, cfg));
    let kn = col_norms(kx.as_ref());
    let mn = col_norms(mx.as_ref());
    for (j, &l) in lambda.iter().enumerate() {
        let mut col = kx.as_mut().col_mut(j);
        let mut abs = kx_abs.as_mut().col_mut(j);
        let (mc, ma) = (mx.col(j), mx_abs.col(j));
        for i in 0..n {
            col[i] -= l * mc[i];
            abs[i] += l.abs() * ma[i];
        }
    }
    let rn = col_norms(kx.as_ref());
    let an = col_norms(kx_abs.as_ref());
    let denom: Vec<f64> = (0..cols)
        .map(|j| kn[j].max(lambda_e * mn[j]).max(f64::MIN_POSITIVE))
        .collect();
    let mut res = Residuals {
        lambda,
        residuals: (0..cols).map(|j| rn[j] / denom[j]).collect(),
        floors: (0..cols).map(|j| f64::EPSILON * an[j] / denom[j]).collect(),
    };
    let rough: Vec<usize> = (0..cols)
        .filter(|&j| res.floors[j] > ACCURATE_FLOOR * cfg.tolerance)
        .collect();
    if !rough.is_empty() {
        let pick = |a: MatRef<'_, f64>| Mat::from_fn(n, rough.len(), |i, c| a[(i, rough[c])]);
        let lam0: Vec<f64> = rough.iter().map(|&j| res.lambda[j]).collect();
        let xmx_r: Vec<f64> = rough.iter().map(|&j| xmx[j]).collect();
        let (l, r) = accurate_residuals(
            k,
            m,
            pick(x).as_ref(),
            &lam0,
            pick(mx.as_ref()).as_ref(),
            &xmx_r,
        );
        for (c, &j) in rough.iter().enumerate() {
            res.lambda[j] = l[c];
            res.residuals[j] = r.col(c).norm_l2() / denom[j];
        }
        c.spmm_columns += 2 * rough.len();
    }
    res
}

/// `(λ, r = Kx − λMx)` for each column of `x` with compensated arithmetic,
/// from `λ₀` and `Mx` (see the module documentation). [`GROUP`] columns
/// share one pass over `K` and `M`; each column's arithmetic is the same as
/// alone.
fn accurate_residuals(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    lambda0: &[f64],
    mx: MatRef<'_, f64>,
    xmx: &[f64],
) -> (Vec<f64>, Mat<f64>) {
    let (n, q) = (x.nrows(), x.ncols());
    let mut lambda = lambda0.to_vec();
    let mut r = Mat::zeros(n, q);
    let mut xt = vec![0.0f64; n * GROUP];
    let mut rt = vec![0.0f64; n * GROUP];
    for c0 in (0..q).step_by(GROUP) {
        let w = GROUP.min(q - c0);
        let mut lam = [0.0f64; GROUP];
        lam[..w].copy_from_slice(&lambda0[c0..c0 + w]);
        xt.par_chunks_mut(ROWS * GROUP)
            .enumerate()
            .for_each(|(t, chunk)| {
                for (off, row) in chunk.chunks_mut(GROUP).enumerate() {
                    for (c, v) in row.iter_mut().enumerate() {
                        *v = if c < w {
                            x[(t * ROWS + off, c0 + c)]
                        } else {
                            0.0
                        };
                    }
                }
            });
        let xt_ref = &xt;
        rt.par_chunks_mut(ROWS * GROUP)
            .enumerate()
            .for_each(|(t, out)| compensated_rows(k, m, xt_ref, &lam, t * ROWS, out));
        for c in 0..w {
            let xr: f64 = (0..n).map(|i| xt[i * GROUP + c] * rt[i * GROUP + c]).sum();
            let d = xr / xmx[c0 + c];
            lambda[c0 + c] = lambda0[c0 + c] + d;
            let mut col = r.as_mut().col_mut(c0 + c);
            for i in 0..n {
                col[i] = rt[i * GROUP + c] - d * mx[(i, c0 + c)];
            }
        }
    }
    (lambda, r)
}

/// Rows `r0..` of `Kx − λMx` for [`GROUP`] columns at once: `x` and `out`
/// are row-major (`GROUP` entries per row), `out[(j − r0)·GROUP + c]` is one
/// compensated dot product per row and column (symmetric storage: row j =
/// column j).
fn compensated_rows(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    x: &[f64],
    lambda: &[f64; GROUP],
    r0: usize,
    out: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2")
        {
            // SAFETY: the CPU supports FMA and AVX2 (checked above).
            unsafe { compensated_rows_fma(k, m, x, lambda, r0, out) };
            return;
        }
    }
    compensated_rows_impl(k, m, x, lambda, r0, out);
}

/// [`compensated_rows_impl`] with the [`GROUP`] = 4 columns in one AVX2
/// register: the same operations per column, so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma,avx2")]
unsafe fn compensated_rows_fma(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    x: &[f64],
    lambda: &[f64; GROUP],
    r0: usize,
    out: &mut [f64],
) {
    use std::arch::x86_64::*;
    const _: () = assert!(GROUP == 4);
    let neg_l: [f64; GROUP] = std::array::from_fn(|c| -lambda[c]);
    // SAFETY (whole body): AVX2 and FMA are enabled for this function; every
    // load and store is of a bounds-checked slice of 4 entries.
    let neg = _mm256_loadu_pd(neg_l.as_ptr());
    let two_sum = |s: &mut __m256d, e: &mut __m256d, p: __m256d, pe: __m256d| {
        let s2 = _mm256_add_pd(*s, p);
        let bb = _mm256_sub_pd(s2, *s);
        let delta = _mm256_add_pd(
            _mm256_sub_pd(*s, _mm256_sub_pd(s2, bb)),
            _mm256_sub_pd(p, bb),
        );
        *s = s2;
        *e = _mm256_add_pd(*e, _mm256_add_pd(delta, pe));
    };
    for (off, o) in out.chunks_exact_mut(GROUP).enumerate() {
        let j = r0 + off;
        let (mut s, mut e) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        for (&i, &v) in k.row_idx_of_col_raw(j).iter().zip(k.val_of_col(j)) {
            let xi = _mm256_loadu_pd(x[i * GROUP..i * GROUP + GROUP].as_ptr());
            let vv = _mm256_set1_pd(v);
            let p = _mm256_mul_pd(vv, xi);
            two_sum(&mut s, &mut e, p, _mm256_fmsub_pd(vv, xi, p));
        }
        for (&i, &v) in m.row_idx_of_col_raw(j).iter().zip(m.val_of_col(j)) {
            let xi = _mm256_loadu_pd(x[i * GROUP..i * GROUP + GROUP].as_ptr());
            let vv = _mm256_set1_pd(v);
            let lv = _mm256_mul_pd(neg, vv);
            let lve = _mm256_fmsub_pd(neg, vv, lv);
            let p = _mm256_mul_pd(lv, xi);
            let pe = _mm256_add_pd(_mm256_fmsub_pd(lv, xi, p), _mm256_mul_pd(lve, xi));
            two_sum(&mut s, &mut e, p, pe);
        }
        _mm256_storeu_pd(o.as_mut_ptr(), _mm256_add_pd(s, e));
    }
}

/// `s + e ← s + e + p + pe`: the sum `s + p` by TwoSum (Knuth; `s' + δ =
/// s + p` exactly), its rounding `δ` and the product's rounding `pe` into `e`.
#[inline(always)]
fn accumulate(s: &mut f64, e: &mut f64, p: f64, pe: f64) {
    let s2 = *s + p;
    let bb = s2 - *s;
    let delta = (*s - (s2 - bb)) + (p - bb);
    *s = s2;
    *e += delta + pe;
}

#[inline(always)]
fn compensated_rows_impl(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    x: &[f64],
    lambda: &[f64; GROUP],
    r0: usize,
    out: &mut [f64],
) {
    const G: usize = GROUP;
    // −λ v and its rounding, per column.
    let neg: [f64; G] = std::array::from_fn(|c| -lambda[c]);
    for (off, o) in out.chunks_mut(G).enumerate() {
        let j = r0 + off;
        let (mut s, mut e) = ([0.0f64; G], [0.0f64; G]);
        for (&i, &v) in k.row_idx_of_col_raw(j).iter().zip(k.val_of_col(j)) {
            let xi = &x[i * G..i * G + G];
            for c in 0..G {
                let p = v * xi[c];
                accumulate(&mut s[c], &mut e[c], p, v.mul_add(xi[c], -p));
            }
        }
        for (&i, &v) in m.row_idx_of_col_raw(j).iter().zip(m.val_of_col(j)) {
            let xi = &x[i * G..i * G + G];
            for c in 0..G {
                // (−λ v) x_i with the rounding of −λ v carried along.
                let lv = neg[c] * v;
                let lve = neg[c].mul_add(v, -lv);
                let p = lv * xi[c];
                accumulate(&mut s[c], &mut e[c], p, lv.mul_add(xi[c], -p) + lve * xi[c]);
            }
        }
        for c in 0..G {
            o[c] = s[c] + e[c];
        }
    }
}

/// `xⱼᵀ yⱼ` for every column.
pub(crate) fn diag_dots(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Vec<f64> {
    (0..x.ncols())
        .map(|j| {
            let (a, b) = (x.col(j), y.col(j));
            let mut s = 0.0;
            for i in 0..x.nrows() {
                s += a[i] * b[i];
            }
            s
        })
        .collect()
}

/// Residual correction of the columns `which` of `x`, then Rayleigh–Ritz of
/// the pencil on their span; returns all vectors (the others unchanged) and
/// their residuals.
///
/// What limits the true residual of a Krylov-converged pair (estimate far
/// below its residual) is the rounding of the solves and of the basis, which
/// lies mostly in high modes (`|δA W|` is rough). One correction
/// `x ← x − A⁻¹(Kx − λMx)` multiplies the error component along mode k by
/// `(λ − σ)/(λ_k − σ)`: it removes the high-mode part and leaves the
/// near-by modes (which the Krylov space resolved) as they are. The
/// corrected columns `X_c` are projected M-orthogonally against the others
/// `X_o` (`X_c ← X_c − X_o X_oᵀ M X_c`, which keeps the set M-orthonormal)
/// and the Rayleigh–Ritz step `X_cᵀKX_c y = λ X_cᵀMX_c y` on them restores
/// their M-orthonormality; only they get new residuals, so the cost scales
/// with the number of corrected pairs.
#[allow(clippy::too_many_arguments)]
pub(crate) fn refine(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    factor: &Factor<'_>,
    x: &Mat<f64>,
    res: &Residuals,
    which: &[usize],
    cfg: &Config,
    c: &mut Counters,
) -> Result<(Mat<f64>, Residuals), EigenError> {
    let n = x.nrows();
    let q = which.len();
    let mut xs = Mat::zeros(n, q);
    for (col, &i) in which.iter().enumerate() {
        xs.col_mut(col).copy_from(x.col(i));
    }
    // r = Kx − λMx, compensated (a plain evaluation would put its own
    // rounding, ~ρ_floor, into the correction).
    let mut r = Mat::zeros(n, q);
    let mut mx = Mat::zeros(n, q);
    sym_spmm(m, xs.as_ref(), mx.as_mut());
    c.spmm_columns += 3 * q;
    let xmx = diag_dots(xs.as_ref(), mx.as_ref());
    let lam0: Vec<f64> = which.iter().map(|&i| res.lambda[i]).collect();
    let (_, rc) = accurate_residuals(k, m, xs.as_ref(), &lam0, mx.as_ref(), &xmx);
    r.copy_from(&rc);
    factor.solve_in_place(r.as_mut(), cfg.par);
    c.block_solves += 1;
    c.rhs_solved += q;
    xs -= &r;
    // M-orthogonal projection against the columns that are kept.
    let others: Vec<usize> = (0..x.ncols()).filter(|i| !which.contains(i)).collect();
    sym_spmm(m, xs.as_ref(), mx.as_mut());
    c.spmm_columns += q;
    if !others.is_empty() {
        let xo = Mat::from_fn(n, others.len(), |row, col| x[(row, others[col])]);
        let coef = gram(xo.as_ref(), mx.as_ref());
        xs -= mul(xo.as_ref(), coef.as_ref(), cfg.par);
        sym_spmm(m, xs.as_ref(), mx.as_mut());
        c.spmm_columns += q;
    }
    // Rayleigh–Ritz on span(X_c).
    let mut kx = Mat::zeros(n, q);
    sym_spmm(k, xs.as_ref(), kx.as_mut());
    c.spmm_columns += q;
    let gk = gram(xs.as_ref(), kx.as_ref());
    let gm = gram(xs.as_ref(), mx.as_ref());
    let gm = Mat::from_fn(q, q, |i, j| 0.5 * (gm[(i, j)] + gm[(j, i)]));
    let llt = gm
        .llt(Side::Lower)
        .map_err(|_| EigenError::Breakdown("refined vectors are linearly dependent".into()))?;
    let l = llt.L();
    let mut cm = Mat::from_fn(q, q, |i, j| 0.5 * (gk[(i, j)] + gk[(j, i)]));
    solve_lower_triangular_in_place(l, cm.as_mut(), Par::Seq);
    let mut ct = cm.transpose().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), Par::Seq);
    let (mut y, _) = sym_eig(ct)?;
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    let xs = mul(xs.as_ref(), y.as_ref(), cfg.par);
    // Measured on the scale λ_e of the whole set (a subset of rigid modes
    // alone has no elastic eigenvalue to measure them against).
    let scale = elastic_scale(&res.lambda, cfg);
    let fresh = residuals_on_scale(k, m, xs.as_ref(), Some(scale), cfg, c);
    // Back into the corrected columns' slots, in ascending λ.
    let mut slots = which.to_vec();
    slots.sort_unstable();
    let mut x = x.clone();
    let mut out = Residuals {
        lambda: res.lambda.clone(),
        residuals: res.residuals.clone(),
        floors: res.floors.clone(),
    };
    for (col, &i) in slots.iter().enumerate() {
        x.col_mut(i).copy_from(xs.col(col));
        out.lambda[i] = fresh.lambda[col];
        out.residuals[i] = fresh.residuals[col];
        out.floors[i] = fresh.floors[col];
    }
    Ok((x, out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// The compensated `Kx − λMx` against exact integer arithmetic: integer
    /// `K`, `M`, `x = X·2⁻⁵²`, `λ = 3·2⁻⁴`, so `2⁵⁶ r = 16 K X − 3 M X` in i128.
    #[test]
    fn compensated_residual_is_exact_to_rounding() {
        let n = 3000;
        let (mut tk, mut tm) = (Vec::new(), Vec::new());
        for i in 0..n {
            tk.push(Triplet::new(i, i, 2.0 * 1048576.0));
            tm.push(Triplet::new(i, i, 4.0));
            if i + 1 < n {
                for (a, b) in [(i, i + 1), (i + 1, i)] {
                    tk.push(Triplet::new(a, b, -1048576.0));
                    tm.push(Triplet::new(a, b, 1.0));
                }
            }
        }
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &tk).unwrap();
        let m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &tm).unwrap();
        let xi: Vec<i128> = (0..n)
            .map(|j| {
                let s = (std::f64::consts::PI * (j as f64 + 0.5) / n as f64).sin();
                (s * (1u64 << 52) as f64).round() as i128
            })
            .collect();
        // Column c holds x, λ_c = (3 + c)·2⁻⁴.
        let mut x = vec![0.0f64; n * GROUP];
        for (j, &v) in xi.iter().enumerate() {
            for c in 0..GROUP {
                x[j * GROUP + c] = v as f64 / (1u64 << 52) as f64;
            }
        }
        let lambda: [f64; GROUP] = std::array::from_fn(|c| (3 + c) as f64 / 16.0);
        let mut r = vec![0.0; n * GROUP];
        compensated_rows(k.as_ref(), m.as_ref(), &x, &lambda, 0, &mut r);
        // The vectorised kernel (when the CPU has one) is the portable one,
        // bit for bit.
        let mut portable = vec![0.0; n * GROUP];
        compensated_rows_impl(k.as_ref(), m.as_ref(), &x, &lambda, 0, &mut portable);
        assert!(r
            .iter()
            .zip(&portable)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        let mut worst = 0.0f64;
        for c in 0..GROUP {
            for j in 0..n {
                let mut acc: i128 = 0;
                for (&i, &v) in k.row_idx_of_col_raw(j).iter().zip(k.val_of_col(j)) {
                    acc += 16 * (v as i128) * xi[i];
                }
                for (&i, &v) in m.row_idx_of_col_raw(j).iter().zip(m.val_of_col(j)) {
                    acc -= (3 + c as i128) * (v as i128) * xi[i];
                }
                let exact = acc as f64 / 2f64.powi(56);
                let got = r[j * GROUP + c];
                let err = (got - exact).abs();
                assert!(
                    err <= 2.0 * f64::EPSILON * exact.abs() + 1e-300,
                    "row {j}, column {c}: {got} vs exact {exact}"
                );
                worst = worst.max(err / exact.abs().max(1e-300));
            }
        }
        assert!(worst <= 2.0 * f64::EPSILON, "{worst:e}");
    }
}
