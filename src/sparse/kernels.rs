//! Products of a tall matrix `A` (`m × c`, contiguous columns) with a few
//! columns, bound by the memory traffic of `A`:
//!
//! * `Y = A B` and `Y ← Y + A B`, `B` small ([`mul_nn`], [`mul_add_nn`]):
//!   the solves' contribution blocks `L[P_s, J_s] Z[J_s]`
//!   (`supernodal/solve.rs`), and, re-exported by the module, the tall
//!   products of the eigen solver (its Lanczos basis times a coefficient
//!   block, `V C`);
//! * `Y ← Y − Aᵀ X`, `X` gathered by rows (at most [`ROW`] columns): the
//!   backward solve ([`sub_mul_tn`]).
//!
//! With so few columns each entry of `A` takes part in only `k` products,
//! and a pass over `A` is bound by memory traffic. A general matrix
//! product packs `A` into a buffer first (one more write and read of every
//! entry): with it the forward pass took 0.070 s on the benchmark beam
//! (8 columns, two threads) against 0.040 s for the backward one, whose
//! transposed product packs the small operand. [`mul_nn`] reads `A` once,
//! two columns at a time down panels of rows (streams the hardware
//! prefetchers follow), with the panel of `Y` in the first-level cache:
//! 0.051 s. For eight right-hand sides (the Lanczos block) it reads four
//! columns at a time in a single pass with all eight in flight: two passes of
//! four right-hand sides read `A` twice, the second time from the cache,
//! while the memory stands idle. On solve-shaped blocks (24–192 columns,
//! 150–1500 rows, 600 MB, one thread) that took the product from 4.2–6.9 to
//! 8.6–9.9 GB/s (the backward kernel: 8–12 GB/s), and the forward pass of
//! the benchmark beam from 0.061–0.068 to 0.056–0.058 s (two threads; it
//! also holds the extend-add and the diagonal solves). For `W ← W − V C`
//! with the 122 760 × 96 basis and 8 columns it
//! ran at 12 GB/s on two threads against 4.8 GB/s for faer's product.
//! [`sub_mul_tn`] reads four columns of `A` at a time against rows
//! of `X` that are one cache line each, eight independent chains of fused
//! multiply–adds: its products took 0.052 core-seconds per solve against
//! 0.065 for faer's.
//!
//! Every output entry is one chain of fused multiply–adds in a fixed order
//! (down the columns of `A`, or down its rows), so the vectorised and the
//! portable versions give the same bits, and a product split by rows gives
//! the same bits as the whole.

use faer::{MatMut, MatRef};

/// `Y = A B` (`Y` overwritten).
pub(super) fn mul_nn(mut y: MatMut<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>) {
    y.fill(0.0);
    mul_add_nn(y, a, b);
}

/// `Y ← Y + A B`: each entry `Y[i, t] + Σ_j A[i, j] B[j, t]` is one chain of
/// fused multiply–adds in ascending `j`. `A` and `Y` need contiguous
/// columns (row stride 1).
pub(crate) fn mul_add_nn(mut y: MatMut<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>) {
    let (m, c, k) = (a.nrows(), a.ncols(), b.ncols());
    assert!(b.nrows() == c && y.nrows() == m && y.ncols() == k);
    assert!(a.row_stride() == 1 && y.row_stride() == 1);
    if m == 0 {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    let simd =
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
    // Panels of rows whose slice of `Y` stays in the first-level cache while
    // all columns of `A` go by.
    for r0 in (0..m).step_by(PANEL) {
        let rows = PANEL.min(m - r0);
        let (yp, ap) = (y.as_mut().subrows_mut(r0, rows), a.subrows(r0, rows));
        #[cfg(target_arch = "x86_64")]
        if simd {
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            unsafe { avx2::mul_add_nn(yp, ap, b) };
            continue;
        }
        portable_mul_add_nn(yp, ap, b);
    }
}

/// Rows per panel of [`mul_add_nn`] (a multiple of 4: `256 × 8` entries of `Y`
/// are 16 KiB).
const PANEL: usize = 256;

/// Width of the rows of the gathered operand of [`sub_mul_tn`]: two AVX2
/// registers.
pub(super) const ROW: usize = 8;

/// `Y ← Y − Aᵀ X` for `A` (`m × c`, contiguous columns) and `X` given by
/// rows: row `i` is `x[i·ROW..i·ROW + k]` (`k ≤ ROW`, the rest of the row
/// zero), so that one row of `X` is one cache line. Every `Y[j, t]` is
/// reduced by one chain of fused multiply–adds `Σ_i A[i, j] X[i, t]` in
/// row order.
pub(super) fn sub_mul_tn(mut y: MatMut<'_, f64>, a: MatRef<'_, f64>, x: &[f64]) {
    let (m, c, k) = (a.nrows(), a.ncols(), y.ncols());
    assert!(y.nrows() == c && k <= ROW && x.len() >= m * ROW && a.row_stride() == 1);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has AVX2 and FMA (checked above).
        unsafe { avx2::sub_mul_tn(y, a, x) };
        return;
    }
    portable_sub_mul_tn(y.as_mut(), a, x);
}

/// [`sub_mul_tn`] in plain arithmetic.
fn portable_sub_mul_tn(mut y: MatMut<'_, f64>, a: MatRef<'_, f64>, x: &[f64]) {
    let k = y.ncols();
    for j in 0..a.ncols() {
        let aj = a.col(j).try_as_col_major().unwrap().as_slice();
        let mut acc = [0.0f64; ROW];
        for (i, &v) in aj.iter().enumerate() {
            for (t, s) in acc.iter_mut().enumerate() {
                *s = v.mul_add(x[i * ROW + t], *s);
            }
        }
        for (t, &s) in acc.iter().enumerate().take(k) {
            y[(j, t)] -= s;
        }
    }
}

/// [`mul_add_nn`] in plain arithmetic.
fn portable_mul_add_nn(mut y: MatMut<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>) {
    let (c, k) = (a.ncols(), b.ncols());
    for j in 0..c {
        let aj = a.col(j).try_as_col_major().unwrap().as_slice();
        for t in 0..k {
            let bjt = b[(j, t)];
            let yt = y
                .as_mut()
                .col_mut(t)
                .try_as_col_major_mut()
                .unwrap()
                .as_slice_mut();
            for (yi, &ai) in yt.iter_mut().zip(aj) {
                *yi = ai.mul_add(bjt, *yi);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use faer::{MatMut, MatRef};
    use std::arch::x86_64::*;

    /// See [`super::mul_add_nn`]. Columns of `A` two at a
    /// time, right-hand sides four at a time, rows four at a time (the last
    /// `m mod 4` rows by scalar fused multiply–adds, the same chain).
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn mul_add_nn(
        mut y: MatMut<'_, f64>,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
    ) {
        let (m, c, k) = (a.nrows(), a.ncols(), b.ncols());
        let m4 = m / 4 * 4;
        // Eight right-hand sides (the Lanczos block): four columns of `A`
        // at a time in one pass, then the rest below.
        let mut j = 0;
        if k == WIDE {
            j = c / 4 * 4;
            wide(y.as_mut(), a.subcols(0, j), b.subrows(0, j));
        }
        while j < c {
            let jw = (c - j).min(2);
            let a0 = a.col(j).try_as_col_major().unwrap().as_slice();
            let a1 = a.col(j + jw - 1).try_as_col_major().unwrap().as_slice();
            let mut t0 = 0;
            while t0 < k {
                let tw = (k - t0).min(4);
                // Broadcast coefficients (zero for missing columns).
                let mut bv = [[0.0f64; 4]; 2];
                for (jj, row) in bv.iter_mut().enumerate().take(jw) {
                    for (tt, v) in row.iter_mut().enumerate().take(tw) {
                        *v = b[(j + jj, t0 + tt)];
                    }
                }
                let mut ys: [*mut f64; 4] = [std::ptr::null_mut(); 4];
                for (tt, p) in ys.iter_mut().enumerate().take(tw) {
                    *p = y.as_mut().col_mut(t0 + tt).as_ptr_mut();
                }
                let b0: [__m256d; 4] = std::array::from_fn(|tt| _mm256_set1_pd(bv[0][tt]));
                let b1: [__m256d; 4] = std::array::from_fn(|tt| _mm256_set1_pd(bv[1][tt]));
                let mut i = 0;
                while i < m4 {
                    // SAFETY: i + 4 ≤ m rows of contiguous columns.
                    let x0 = _mm256_loadu_pd(a0.as_ptr().add(i));
                    let x1 = _mm256_loadu_pd(a1.as_ptr().add(i));
                    for tt in 0..tw {
                        let p = ys[tt].add(i);
                        let mut acc = _mm256_loadu_pd(p);
                        acc = _mm256_fmadd_pd(x0, b0[tt], acc);
                        if jw == 2 {
                            acc = _mm256_fmadd_pd(x1, b1[tt], acc);
                        }
                        _mm256_storeu_pd(p, acc);
                    }
                    i += 4;
                }
                for i in m4..m {
                    for tt in 0..tw {
                        let p = ys[tt].add(i);
                        let mut acc = a0[i].mul_add(bv[0][tt], *p);
                        if jw == 2 {
                            acc = a1[i].mul_add(bv[1][tt], acc);
                        }
                        *p = acc;
                    }
                }
                t0 += tw;
            }
            j += jw;
        }
    }

    /// Right-hand sides of the one-pass kernel [`wide`].
    const WIDE: usize = 8;

    /// `Y ← Y + A B` for [`WIDE`] right-hand sides and `c` a multiple of 4:
    /// four columns of `A` at a time, all right-hand sides in one pass down
    /// the rows, so that `A` is read once, as four streams (two passes of
    /// four right-hand sides each read it twice, the second time from the
    /// cache, and leave the memory idle meanwhile: 1.4× slower on solve-sized
    /// blocks). Each entry's chain of fused multiply–adds is in ascending
    /// column order, as in the rest of [`mul_add_nn`].
    #[target_feature(enable = "avx2,fma")]
    unsafe fn wide(mut y: MatMut<'_, f64>, a: MatRef<'_, f64>, b: MatRef<'_, f64>) {
        let (m, c) = (a.nrows(), a.ncols());
        debug_assert!(c % 4 == 0 && b.ncols() == WIDE);
        let m4 = m / 4 * 4;
        let p: [*mut f64; WIDE] = std::array::from_fn(|t| y.as_mut().col_mut(t).as_ptr_mut());
        for j in (0..c).step_by(4) {
            let pa: [*const f64; 4] = std::array::from_fn(|q| a.col(j + q).as_ptr());
            let bs: [[f64; WIDE]; 4] =
                std::array::from_fn(|q| std::array::from_fn(|t| b[(j + q, t)]));
            let bv: [[__m256d; WIDE]; 4] =
                std::array::from_fn(|q| std::array::from_fn(|t| _mm256_set1_pd(bs[q][t])));
            let mut i = 0;
            while i < m4 {
                // SAFETY: i + 4 ≤ m rows of contiguous columns of A and Y.
                let x: [__m256d; 4] = std::array::from_fn(|q| _mm256_loadu_pd(pa[q].add(i)));
                for t in 0..WIDE {
                    let mut acc = _mm256_loadu_pd(p[t].add(i));
                    for q in 0..4 {
                        acc = _mm256_fmadd_pd(x[q], bv[q][t], acc);
                    }
                    _mm256_storeu_pd(p[t].add(i), acc);
                }
                i += 4;
            }
            for i in m4..m {
                for t in 0..WIDE {
                    let mut acc = *p[t].add(i);
                    for q in 0..4 {
                        acc = (*pa[q].add(i)).mul_add(bs[q][t], acc);
                    }
                    *p[t].add(i) = acc;
                }
            }
        }
    }

    /// See [`super::sub_mul_tn`]. Four columns of `A` at a time, each with
    /// the two registers of a row of `X`: eight independent chains.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn sub_mul_tn(mut y: MatMut<'_, f64>, a: MatRef<'_, f64>, x: &[f64]) {
        use super::ROW;
        let (m, c, k) = (a.nrows(), a.ncols(), y.ncols());
        let mut j = 0;
        while j < c {
            let jw = (c - j).min(4);
            let cols: [&[f64]; 4] = std::array::from_fn(|q| {
                a.col(j + q.min(jw - 1))
                    .try_as_col_major()
                    .unwrap()
                    .as_slice()
            });
            let mut lo = [_mm256_setzero_pd(); 4];
            let mut hi = [_mm256_setzero_pd(); 4];
            for i in 0..m {
                // SAFETY: row i of X is x[i·ROW..i·ROW + 8] (asserted length).
                let xr = x[i * ROW..i * ROW + ROW].as_ptr();
                let (x0, x1) = (_mm256_loadu_pd(xr), _mm256_loadu_pd(xr.add(4)));
                for q in 0..4 {
                    let v = _mm256_set1_pd(cols[q][i]);
                    lo[q] = _mm256_fmadd_pd(v, x0, lo[q]);
                    hi[q] = _mm256_fmadd_pd(v, x1, hi[q]);
                }
            }
            for q in 0..jw {
                let mut acc = [0.0f64; ROW];
                _mm256_storeu_pd(acc.as_mut_ptr(), lo[q]);
                _mm256_storeu_pd(acc.as_mut_ptr().add(4), hi[q]);
                for (t, &v) in acc.iter().enumerate().take(k) {
                    y[(j + q, t)] -= v;
                }
            }
            j += jw;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use faer::{Accum, Mat, Par};

    fn random(rng: &mut SplitMix64, r: usize, c: usize) -> Mat<f64> {
        let mut x = Mat::zeros(r, c);
        rng.fill(x.as_mut());
        x
    }

    fn same_bits(a: &Mat<f64>, b: &Mat<f64>) -> bool {
        (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)].to_bits() == b[(i, j)].to_bits()))
    }

    /// Both kernels against faer's products, and the vectorised ones (where
    /// the CPU has them) against the portable ones bit for bit, for shapes
    /// that leave every remainder (rows mod 4 and mod the panel, columns of
    /// `A` mod 2 and mod 4, right-hand sides mod 4), on sub-views with padded
    /// strides.
    #[test]
    fn kernels_equal_the_general_products() {
        let mut rng = SplitMix64::new(7);
        for &(m, c, k) in &[
            (1, 1, 1),
            (3, 1, 2),
            (9, 5, 3),
            (16, 4, 4),
            (37, 11, 8),
            (130, 17, 13),
            (517, 9, 8),
            (5, 4, 8),
            (263, 12, 8),
            (301, 6, 8),
        ] {
            let big = random(&mut rng, m + 3, c + 1);
            let a = big.as_ref().submatrix(2, 1, m, c);
            let b = random(&mut rng, c, k);
            let mut y = Mat::zeros(m, k);
            mul_nn(y.as_mut(), a, b.as_ref());
            let mut r = Mat::zeros(m, k);
            faer::linalg::matmul::matmul(r.as_mut(), Accum::Replace, a, b.as_ref(), 1.0, Par::Seq);
            let err = (&y - &r).norm_max();
            assert!(err <= 1e-14 * c as f64, "A B, {m}×{c}×{k}: {err:e}");
            let mut p = Mat::zeros(m, k);
            for r0 in (0..m).step_by(PANEL) {
                let rows = PANEL.min(m - r0);
                portable_mul_add_nn(
                    p.as_mut().subrows_mut(r0, rows),
                    a.subrows(r0, rows),
                    b.as_ref(),
                );
            }
            assert!(same_bits(&y, &p), "A B, {m}×{c}×{k}: portable differs");

            // Y + A B, whole and split at an arbitrary row (the parallel
            // products of `ops` split by rows).
            let y0 = random(&mut rng, m, k);
            let mut y = y0.clone();
            mul_add_nn(y.as_mut(), a, b.as_ref());
            let mut r = y0.clone();
            faer::linalg::matmul::matmul(r.as_mut(), Accum::Add, a, b.as_ref(), 1.0, Par::Seq);
            let err = (&y - &r).norm_max();
            assert!(err <= 1e-14 * c as f64, "Y + A B, {m}×{c}×{k}: {err:e}");
            let cut = m / 3;
            let mut split = y0.clone();
            mul_add_nn(
                split.as_mut().subrows_mut(0, cut),
                a.subrows(0, cut),
                b.as_ref(),
            );
            mul_add_nn(
                split.as_mut().subrows_mut(cut, m - cut),
                a.subrows(cut, m - cut),
                b.as_ref(),
            );
            assert!(same_bits(&y, &split), "Y + A B, {m}×{c}×{k}: split differs");

            // Y − Aᵀ X with X by rows (k ≤ ROW).
            let k = k.min(ROW);
            let x = random(&mut rng, m, k);
            let mut rows = vec![0.0; m * ROW];
            for i in 0..m {
                for t in 0..k {
                    rows[i * ROW + t] = x[(i, t)];
                }
            }
            let y0 = random(&mut rng, c, k);
            let mut y = y0.clone();
            sub_mul_tn(y.as_mut(), a, &rows);
            let mut r = y0.clone();
            faer::linalg::matmul::matmul(
                r.as_mut(),
                Accum::Add,
                a.transpose(),
                x.as_ref(),
                -1.0,
                Par::Seq,
            );
            let err = (&y - &r).norm_max();
            assert!(err <= 1e-14 * m as f64, "Y − Aᵀ X, {m}×{c}×{k}: {err:e}");
            let mut p = y0.clone();
            portable_sub_mul_tn(p.as_mut(), a, &rows);
            assert!(same_bits(&y, &p), "Y − Aᵀ X, {m}×{c}×{k}: portable differs");
        }
    }
}
