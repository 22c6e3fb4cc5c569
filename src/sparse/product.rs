//! Symmetric sparse × dense block products `Y = A X` (and `|A| |X|`, the
//! scale of their rounding errors) for `A` stored with both triangles: the
//! products with `K` and `M` of the Lanczos iteration, its residuals and any
//! residual `K X − B` of a static solve.
//!
//! Each row of `Y` is one sum in storage order computed by one task, so the
//! result does not depend on the number of threads.

use faer::reborrow::ReborrowMut;
use faer::sparse::SparseColMatRef;
use faer::{MatMut, MatRef};
use rayon::prelude::*;

/// Columns processed together by [`sym_spmm`]: one 64-byte cache line of
/// `f64` per matrix entry.
const SPMM_GROUP: usize = 8;
/// Rows per task in [`sym_spmm`].
const SPMM_ROWS: usize = 2048;

/// `Y = A X` for a symmetric `A` stored with both triangles.
///
/// Row `j` of `A` equals its column `j`, so `Y[j, :] = Σ_p a_pj X[i_p, :]`
/// reads column `j` only: rows are independent and are computed in parallel.
/// `X` is copied into a row-major buffer (`SPMM_GROUP` columns at a time, a
/// last group of at most half as many in half the width) so that each matrix
/// entry touches one contiguous stretch of `X`. The rows are computed with
/// AVX2 where the CPU has it (the crate is built for the baseline x86-64,
/// whose SSE2 holds two entries per register, not four), and each task
/// copies its rows out into the columns of `Y` while they are in cache.
/// `K X` with `|K| |X|` for the 20 candidate modes of the benchmark beam
/// takes 0.052–0.055 s (0.07–0.09 s with one pass per column of `Y` over the
/// whole row-major result, 0.135 s without AVX2), `M X` with `|M| |X|`
/// 0.031–0.037 s (0.048–0.061 s); for the single column of a residual
/// correction 0.012–0.015 s and 0.006–0.007 s (0.018–0.024 s and
/// 0.012–0.015 s in groups of eight). The same bits in every case.
pub(crate) fn sym_spmm(a: SparseColMatRef<'_, usize, f64>, x: MatRef<'_, f64>, y: MatMut<'_, f64>) {
    spmm_impl(a, x, y, None);
}

/// `Y = A X` and `Y_abs = |A| |X|` (the scale of the rounding errors of `Y`)
/// in one pass over `A`.
pub(crate) fn sym_spmm_abs(
    a: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    y: MatMut<'_, f64>,
    y_abs: MatMut<'_, f64>,
) {
    spmm_impl(a, x, y, Some(y_abs));
}

fn spmm_impl(
    a: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    y: MatMut<'_, f64>,
    y_abs: Option<MatMut<'_, f64>>,
) {
    // Groups of SPMM_GROUP columns, and a last group of at most half as
    // many (e.g. the residual correction's single column) in one AVX2
    // register instead of two: no lanes computed for nothing.
    let cols = x.ncols();
    let tail = cols % SPMM_GROUP;
    let narrow = if tail > 0 && tail <= SPMM_GROUP / 2 {
        tail
    } else {
        0
    };
    let head = cols - narrow;
    let (y_head, y_tail) = y.split_at_col_mut(head);
    let (abs_head, abs_tail) = y_abs.map(|ya| ya.split_at_col_mut(head)).unzip();
    if head > 0 {
        spmm_groups::<SPMM_GROUP>(a, x.subcols(0, head), y_head, abs_head);
    }
    if narrow > 0 {
        spmm_groups::<{ SPMM_GROUP / 2 }>(a, x.subcols(head, narrow), y_tail, abs_tail);
    }
}

/// [`spmm_impl`] with `G` columns per pass.
fn spmm_groups<const G: usize>(
    a: SparseColMatRef<'_, usize, f64>,
    x: MatRef<'_, f64>,
    mut y: MatMut<'_, f64>,
    mut y_abs: Option<MatMut<'_, f64>>,
) {
    let n = a.nrows();
    debug_assert!(a.ncols() == n && x.nrows() == n && y.nrows() == n && x.ncols() == y.ncols());
    let want_abs = y_abs.is_some();
    let width = if want_abs { 2 * G } else { G };
    let cols = x.ncols();
    let mut xt = vec![0.0f64; n * G];
    let mut yt = vec![0.0f64; n * width];
    let mut c0 = 0;
    while c0 < cols {
        let w = G.min(cols - c0);
        // Contiguous column slices when available (the usual case).
        let xcols: Option<Vec<&[f64]>> = (0..w)
            .map(|c| x.col(c0 + c).try_as_col_major().map(|col| col.as_slice()))
            .collect();
        xt.par_chunks_mut(SPMM_ROWS * G)
            .enumerate()
            .for_each(|(t, chunk)| {
                let r0 = t * SPMM_ROWS;
                for (r, row) in chunk.chunks_mut(G).enumerate() {
                    match &xcols {
                        Some(cols) => {
                            for c in 0..G {
                                row[c] = if c < w { cols[c][r0 + r] } else { 0.0 };
                            }
                        }
                        None => {
                            for c in 0..G {
                                row[c] = if c < w { x[(r0 + r, c0 + c)] } else { 0.0 };
                            }
                        }
                    }
                }
            });
        let xt_ref = &xt;
        // Each task computes its rows into its stretch of `yt` and copies
        // them into the columns of `Y` while they are in cache (one pass
        // per column over the whole of `yt` reads each of its lines once
        // per column).
        let copy = |rows: &[f64], mut dst: MatMut<'_, f64>, off: usize| {
            for c in 0..w {
                let mut col = dst.rb_mut().col_mut(c);
                for r in 0..col.nrows() {
                    col[r] = rows[r * width + off + c];
                }
            }
        };
        let ys = y.rb_mut().subcols_mut(c0, w).par_row_chunks_mut(SPMM_ROWS);
        let chunks = yt.par_chunks_mut(SPMM_ROWS * width).zip(ys).enumerate();
        match y_abs.as_mut() {
            Some(ya) => {
                let yas = ya.rb_mut().subcols_mut(c0, w).par_row_chunks_mut(SPMM_ROWS);
                chunks.zip(yas).for_each(|((t, (chunk, yb)), yab)| {
                    spmm_rows::<G>(a, xt_ref, t * SPMM_ROWS, chunk, true);
                    copy(chunk, yb, 0);
                    copy(chunk, yab, G);
                });
            }
            None => chunks.for_each(|(t, (chunk, yb))| {
                spmm_rows::<G>(a, xt_ref, t * SPMM_ROWS, chunk, false);
                copy(chunk, yb, 0);
            }),
        }
        c0 += w;
    }
}

/// Rows `r0..` of `Y = A X` (and `|A| |X|` beside them when `want_abs`),
/// from `X` by rows (`G` per row), into `out` by rows (one or two groups per
/// row). Vectorised with AVX2 where the CPU has it: the same
/// separate products and sums in the same order, so the same bits.
fn spmm_rows<const G: usize>(
    a: SparseColMatRef<'_, usize, f64>,
    xt: &[f64],
    r0: usize,
    out: &mut [f64],
    want_abs: bool,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked above).
            unsafe { spmm_rows_avx2::<G>(a, xt, r0, out, want_abs) };
            return;
        }
    }
    spmm_rows_impl::<G>(a, xt, r0, out, want_abs);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn spmm_rows_avx2<const G: usize>(
    a: SparseColMatRef<'_, usize, f64>,
    xt: &[f64],
    r0: usize,
    out: &mut [f64],
    want_abs: bool,
) {
    spmm_rows_impl::<G>(a, xt, r0, out, want_abs);
}

#[inline(always)]
fn spmm_rows_impl<const G: usize>(
    a: SparseColMatRef<'_, usize, f64>,
    xt: &[f64],
    r0: usize,
    out: &mut [f64],
    want_abs: bool,
) {
    if want_abs {
        spmm_rows_of::<G, true>(a, xt, r0, out);
    } else {
        spmm_rows_of::<G, false>(a, xt, r0, out);
    }
}

/// [`spmm_rows_impl`] with `|A| |X|` (`ABS`) or without.
#[inline(always)]
fn spmm_rows_of<const G: usize, const ABS: bool>(
    a: SparseColMatRef<'_, usize, f64>,
    xt: &[f64],
    r0: usize,
    out: &mut [f64],
) {
    let width = if ABS { 2 * G } else { G };
    for (r, out) in out.chunks_exact_mut(width).enumerate() {
        let j = r0 + r;
        let (mut acc, mut acc_abs) = ([0.0f64; G], [0.0f64; G]);
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            let xi: &[f64; G] = xt[i * G..i * G + G].try_into().unwrap();
            for c in 0..G {
                acc[c] += v * xi[c];
            }
            if ABS {
                let va = v.abs();
                for c in 0..G {
                    acc_abs[c] += va * xi[c].abs();
                }
            }
        }
        out[..G].copy_from_slice(&acc);
        if ABS {
            out[G..].copy_from_slice(&acc_abs);
        }
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use faer::sparse::{SparseColMat, Triplet};
    use faer::{Accum, Mat, Par};

    #[test]
    fn spmm_matches_dense() {
        let n = 5000;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 4.0 + i as f64 * 1e-3));
            if i + 1 < n {
                t.push(Triplet::new(i, i + 1, -1.0));
                t.push(Triplet::new(i + 1, i, -1.0));
            }
            if i + 97 < n {
                t.push(Triplet::new(i, i + 97, 0.5));
                t.push(Triplet::new(i + 97, i, 0.5));
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        let mut rng = SplitMix64::new(3);
        let mut x = Mat::zeros(n, 11);
        rng.fill(x.as_mut());
        let mut y = Mat::zeros(n, 11);
        sym_spmm(a.as_ref(), x.as_ref(), y.as_mut());
        let mut y_ref = Mat::zeros(n, 11);
        faer::sparse::linalg::matmul::sparse_dense_matmul(
            y_ref.as_mut(),
            Accum::Replace,
            a.as_ref(),
            x.as_ref(),
            1.0,
            Par::Seq,
        );
        let err = (&y - &y_ref).norm_max();
        assert!(err < 1e-12, "{err}");
    }

    /// `A X` and `|A| |X|` of [`sym_spmm_abs`] against their definitions,
    /// and the vectorised rows (where the CPU has AVX2) equal the portable
    /// ones bit for bit, with and without `|A| |X|`.
    #[test]
    fn spmm_abs_matches_its_definition_and_the_portable_rows() {
        let n = 3001;
        let mut rng = SplitMix64::new(5);
        let mut t = Vec::new();
        let mut v = Mat::zeros(n, 3);
        rng.fill(v.as_mut());
        for i in 0..n {
            t.push(Triplet::new(i, i, 3.0 + v[(i, 0)]));
            for (d, col) in [(1usize, 1usize), (53, 2)] {
                if i + d < n {
                    t.push(Triplet::new(i, i + d, v[(i, col)] - 0.5));
                    t.push(Triplet::new(i + d, i, v[(i, col)] - 0.5));
                }
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        let mut x = Mat::zeros(n, 13);
        rng.fill(x.as_mut());
        x -= Mat::<f64>::full(n, 13, 0.5);
        // 13 columns (groups of SPMM_GROUP), 12 (one such group and one of
        // half the width) and 3 (a narrow group alone).
        for cols in [13, 12, 3] {
            let x = x.subcols(0, cols);
            let (mut y, mut y_abs) = (Mat::zeros(n, cols), Mat::zeros(n, cols));
            sym_spmm_abs(a.as_ref(), x, y.as_mut(), y_abs.as_mut());
            let mut y_plain = Mat::zeros(n, cols);
            sym_spmm(a.as_ref(), x, y_plain.as_mut());
            for c in 0..cols {
                for j in 0..n {
                    let (mut sum, mut abs) = (0.0, 0.0);
                    for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                        sum += v * x[(i, c)];
                        abs += v.abs() * x[(i, c)].abs();
                    }
                    // The same operations in the same order: the same bits.
                    assert_eq!(y[(j, c)].to_bits(), sum.to_bits(), "A X ({j}, {c})");
                    assert_eq!(
                        y_plain[(j, c)].to_bits(),
                        sum.to_bits(),
                        "plain A X ({j}, {c})"
                    );
                    assert_eq!(y_abs[(j, c)].to_bits(), abs.to_bits(), "|A| |X| ({j}, {c})");
                }
            }
        }
        fn same_rows<const G: usize>(a: SparseColMatRef<'_, usize, f64>, x: MatRef<'_, f64>) {
            let n = a.nrows();
            let xt: Vec<f64> = (0..n * G).map(|e| x[(e / G, e % G)]).collect();
            for want_abs in [false, true] {
                let width = if want_abs { 2 * G } else { G };
                let (mut fast, mut portable) = (vec![0.0; n * width], vec![0.0; n * width]);
                spmm_rows::<G>(a, &xt, 0, &mut fast, want_abs);
                spmm_rows_impl::<G>(a, &xt, 0, &mut portable, want_abs);
                assert!(fast
                    .iter()
                    .zip(&portable)
                    .all(|(p, q)| p.to_bits() == q.to_bits()));
            }
        }
        same_rows::<SPMM_GROUP>(a.as_ref(), x.as_ref());
        same_rows::<{ SPMM_GROUP / 2 }>(a.as_ref(), x.as_ref());
    }
}
