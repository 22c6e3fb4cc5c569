//! Dense kernels of the eigen solver: deterministic parallel Gram products
//! `AᵀB`, tall products `V C` and `X − V C` with the Lanczos basis, copies
//! and column norms. (The symmetric sparse × dense products and the
//! tall-product kernel are `sparse`'s, the seeded generator is `crate::rng`.)
//!
//! All parallel reductions here sum their partial results in a fixed order
//! that does not depend on the number of threads, so the solver's results are
//! bit-for-bit reproducible for the same input.

use crate::sparse::mul_add_nn;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Rows per partial product in [`gram`] (fixed, so the summation order is
/// independent of the thread count).
const GRAM_ROWS: usize = 8192;
/// Rows per task of the tall products `V C` ([`mul`], [`sub_mul`]).
const TALL_ROWS: usize = 4096;
/// Tall products with at most this many columns of `C` use the kernel
/// `sparse::mul_add_nn`; wider ones are compute-bound and go to faer's
/// general product.
const TALL_COLS: usize = 32;

/// `AᵀB` (p × q) for tall `A` (n × p) and `B` (n × q).
///
/// The rows are cut into fixed stretches of `GRAM_ROWS`; the partial products
/// are computed in parallel and summed in stretch order.
pub(crate) fn gram(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    debug_assert!(b.nrows() == n);
    let (p, q) = (a.ncols(), b.ncols());
    let chunks = n.div_ceil(GRAM_ROWS).max(1);
    if chunks == 1 {
        let mut out = Mat::zeros(p, q);
        matmul(
            out.as_mut(),
            Accum::Replace,
            a.transpose(),
            b,
            1.0,
            Par::Seq,
        );
        return out;
    }
    let partials: Vec<Mat<f64>> = (0..chunks)
        .into_par_iter()
        .map(|t| {
            let r0 = t * GRAM_ROWS;
            let len = GRAM_ROWS.min(n - r0);
            let mut out = Mat::zeros(p, q);
            matmul(
                out.as_mut(),
                Accum::Replace,
                a.subrows(r0, len).transpose(),
                b.subrows(r0, len),
                1.0,
                Par::Seq,
            );
            out
        })
        .collect();
    let mut out = Mat::zeros(p, q);
    for part in &partials {
        for j in 0..q {
            for i in 0..p {
                out[(i, j)] += part[(i, j)];
            }
        }
    }
    out
}

/// `X ← X − V C` (dense, parallel over rows).
pub(crate) fn sub_mul(x: MatMut<'_, f64>, v: MatRef<'_, f64>, c: MatRef<'_, f64>, par: Par) {
    if is_tall(x.as_ref(), v, c) {
        // X + V (−C): the negation is exact.
        tall_mul_add(x, v, (-c).as_ref(), par);
    } else {
        matmul(x, Accum::Add, v, c, -1.0, par);
    }
}

/// `V C` into a new matrix.
pub(crate) fn mul(v: MatRef<'_, f64>, c: MatRef<'_, f64>, par: Par) -> Mat<f64> {
    let mut out = Mat::zeros(v.nrows(), c.ncols());
    if is_tall(out.as_ref(), v, c) {
        tall_mul_add(out.as_mut(), v, c, par);
    } else {
        matmul(out.as_mut(), Accum::Replace, v, c, 1.0, par);
    }
    out
}

/// `X ← Y`, stretches of [`TALL_ROWS`] rows in parallel (a sequential copy
/// of one Lanczos block into the basis took 1.5 ms on the benchmark beam).
pub(crate) fn copy(x: MatMut<'_, f64>, y: MatRef<'_, f64>, par: Par) {
    if par.degree() <= 1 || x.nrows() < 2 * TALL_ROWS {
        let mut x = x;
        x.copy_from(y);
        return;
    }
    x.par_row_chunks_mut(TALL_ROWS)
        .enumerate()
        .for_each(|(t, mut xs)| {
            let rows = xs.nrows();
            xs.copy_from(y.subrows(t * TALL_ROWS, rows));
        });
}

/// Whether `X (+)= V C` is a tall product with few columns, on contiguous
/// columns: bound by reading `V`. For this shape faer's general product
/// reached 4.3–5.0 GB/s against 9.9–12.7 GB/s for the kernel (122 760 rows,
/// 32–160 columns of `V`, 8 of `C`, two threads).
fn is_tall(x: MatRef<'_, f64>, v: MatRef<'_, f64>, c: MatRef<'_, f64>) -> bool {
    v.nrows() >= 2 * TALL_ROWS
        && c.ncols() <= TALL_COLS
        && v.row_stride() == 1
        && x.row_stride() == 1
}

/// `X ← X + V C`, stretches of [`TALL_ROWS`] rows in parallel, each by
/// `sparse::mul_add_nn` (the solves' kernel): every entry is one chain of
/// fused multiply–adds in column order, so the result does not depend on
/// the thread count.
fn tall_mul_add(x: MatMut<'_, f64>, v: MatRef<'_, f64>, c: MatRef<'_, f64>, par: Par) {
    if par.degree() <= 1 {
        mul_add_nn(x, v, c);
        return;
    }
    x.par_row_chunks_mut(TALL_ROWS)
        .enumerate()
        .for_each(|(t, xs)| {
            let rows = v.subrows(t * TALL_ROWS, xs.nrows());
            mul_add_nn(xs, rows, c);
        });
}

/// Euclidean norms of the columns of `x` (sequential sums: deterministic).
pub(crate) fn col_norms(x: MatRef<'_, f64>) -> Vec<f64> {
    (0..x.ncols())
        .into_par_iter()
        .map(|j| {
            let col = x.col(j);
            let mut s = 0.0;
            for i in 0..x.nrows() {
                s += col[i] * col[i];
            }
            s.sqrt()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn gram_matches_dense() {
        let mut rng = SplitMix64::new(3);
        // Two stretches of GRAM_ROWS and a part of one.
        let n = 2 * GRAM_ROWS + 811;
        let (mut x, mut y) = (Mat::zeros(n, 11), Mat::zeros(n, 5));
        rng.fill(x.as_mut());
        rng.fill(y.as_mut());
        let g = gram(x.as_ref(), y.as_ref());
        let g_ref = x.transpose() * &y;
        assert!((&g - &g_ref).norm_max() < 1e-12 * g_ref.norm_max());
    }

    /// The tall products `V C` and `X − V C` (the kernel path, and faer's
    /// for a wide `C`) equal the general product, and give the same bits on
    /// one, two and three threads.
    #[test]
    fn tall_products_match_and_do_not_depend_on_threads() {
        let mut rng = SplitMix64::new(11);
        let n = 2 * TALL_ROWS + 1237;
        let mut big = Mat::zeros(n + 5, 40);
        rng.fill(big.as_mut());
        for (p, k) in [(37, 8), (40, 3), (23, TALL_COLS), (16, TALL_COLS + 5)] {
            let v = big.as_ref().submatrix(5, 0, n, p);
            let mut c = Mat::zeros(p, k);
            rng.fill(c.as_mut());
            let mut x0 = Mat::zeros(n, k);
            rng.fill(x0.as_mut());
            let runs: Vec<(Mat<f64>, Mat<f64>)> = [1, 2, 3]
                .iter()
                .map(|&threads| {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .unwrap();
                    pool.install(|| {
                        let par = if threads == 1 {
                            Par::Seq
                        } else {
                            Par::rayon(threads)
                        };
                        let mut x = x0.clone();
                        sub_mul(x.as_mut(), v, c.as_ref(), par);
                        (mul(v, c.as_ref(), par), x)
                    })
                })
                .collect();
            let vc = v * &c;
            let (y, x) = &runs[0];
            let scale = p as f64 * 1e-15;
            assert!((y - &vc).norm_max() < scale, "V C, {p}×{k}");
            assert!((x - (&x0 - &vc)).norm_max() < scale, "X − V C, {p}×{k}");
            for (yt, xt) in &runs[1..] {
                let same = |a: &Mat<f64>, b: &Mat<f64>| {
                    (0..k).all(|j| (0..n).all(|i| a[(i, j)].to_bits() == b[(i, j)].to_bits()))
                };
                assert!(
                    same(y, yt) && same(x, xt),
                    "thread count changed the bits, {p}×{k}"
                );
            }
        }
    }
}
