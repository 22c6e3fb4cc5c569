//! Sparse kernels of the reduction: the constraint transformation `y = T z`,
//! the congruence `Tᵀ A T`, sub-matrices, and sparse × dense products.
//!
//! Constraint elimination (RBE2, RBE3, reference conditions) is expressed as
//! a sparse map `T` from the retained generalised coordinates `z` to the
//! nodal DOFs `y`. `T` is the identity on most DOFs; its other rows are short
//! (RBE2 slaves: 6 entries; RBE3 dependent DOFs: one per group DOF). The
//! reduced operators are `A_z = Tᵀ A T`, formed column by column with dense
//! accumulators, in parallel, without forming `A T`.

use faer::linalg::matmul::matmul;
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::{Accum, Mat, MatRef, Par};
use rayon::prelude::*;

/// A sparse linear map (`n_out × n_in`) stored by rows.
#[derive(Clone, Debug, Default)]
pub(crate) struct RowMap {
    pub n_out: usize,
    pub n_in: usize,
    pub row_ptr: Vec<usize>,
    pub col: Vec<usize>,
    pub val: Vec<f64>,
}

impl RowMap {
    /// The map from rows given as `(column, value)` lists.
    pub fn from_rows(n_in: usize, rows: &[Vec<(usize, f64)>]) -> RowMap {
        let mut m = RowMap {
            n_out: rows.len(),
            n_in,
            row_ptr: Vec::with_capacity(rows.len() + 1),
            ..Default::default()
        };
        m.row_ptr.push(0);
        for r in rows {
            for &(c, v) in r {
                m.col.push(c);
                m.val.push(v);
            }
            m.row_ptr.push(m.col.len());
        }
        m
    }

    /// Entries of row `i`.
    pub fn row(&self, i: usize) -> (&[usize], &[f64]) {
        let (a, b) = (self.row_ptr[i], self.row_ptr[i + 1]);
        (&self.col[a..b], &self.val[a..b])
    }

    /// The transposed map (rows of `Tᵀ` = columns of `T`), rows sorted.
    pub fn transpose(&self) -> RowMap {
        let mut count = vec![0usize; self.n_in + 1];
        for &c in &self.col {
            count[c + 1] += 1;
        }
        for c in 0..self.n_in {
            count[c + 1] += count[c];
        }
        let mut next = count.clone();
        let mut col = vec![0usize; self.col.len()];
        let mut val = vec![0.0; self.col.len()];
        for i in 0..self.n_out {
            let (cs, vs) = self.row(i);
            for (&c, &v) in cs.iter().zip(vs) {
                col[next[c]] = i;
                val[next[c]] = v;
                next[c] += 1;
            }
        }
        RowMap {
            n_out: self.n_in,
            n_in: self.n_out,
            row_ptr: count,
            col,
            val,
        }
    }

    /// Whether the map is the identity (square, one unit entry per row on
    /// the diagonal).
    pub fn is_identity(&self) -> bool {
        self.n_out == self.n_in
            && self.col.len() == self.n_out
            && (0..self.n_out)
                .all(|i| self.row_ptr[i] == i && self.col[i] == i && self.val[i] == 1.0)
    }

    /// `Y = T Z` (dense), parallel over the columns of `Z`.
    pub fn apply(&self, z: MatRef<'_, f64>) -> Mat<f64> {
        let cols: Vec<Vec<f64>> = (0..z.ncols())
            .into_par_iter()
            .map(|j| {
                let zj = z.col(j);
                (0..self.n_out)
                    .map(|i| {
                        let (cs, vs) = self.row(i);
                        cs.iter().zip(vs).map(|(&c, &v)| v * zj[c]).sum()
                    })
                    .collect()
            })
            .collect();
        Mat::from_fn(self.n_out, z.ncols(), |i, j| cols[j][i])
    }

    /// `Z = Tᵀ Y` (dense), parallel over the columns of `Y`; each entry is
    /// summed over the rows of `T` in order (the same bits on any number of
    /// threads).
    pub fn apply_transpose(&self, y: MatRef<'_, f64>) -> Mat<f64> {
        debug_assert_eq!(y.nrows(), self.n_out);
        let cols: Vec<Vec<f64>> = (0..y.ncols())
            .into_par_iter()
            .map(|j| {
                let yj = y.col(j);
                let mut out = vec![0.0; self.n_in];
                for i in 0..self.n_out {
                    let v = yj[i];
                    if v != 0.0 {
                        let (cs, vs) = self.row(i);
                        for (&c, &t) in cs.iter().zip(vs) {
                            out[c] += t * v;
                        }
                    }
                }
                out
            })
            .collect();
        Mat::from_fn(self.n_in, y.ncols(), |i, j| cols[j][i])
    }
}

/// Columns of `Tᵀ A T` computed per parallel task.
const CHUNK: usize = 512;

/// `C = Tᵀ A T` for a symmetric `A` (both triangles stored).
///
/// Column `j`: `w = A T[:, j] = Σ_r T_rj A[:, r]`, then `C[i, j] = Σ_r T_ri w_r`
/// for `i ≥ j`; the upper triangle is the mirror of the lower one, so `C` is
/// exactly symmetric. Rows are sorted; both triangles are stored.
pub(crate) fn congruence(
    a: SparseColMatRef<'_, usize, f64>,
    t: &RowMap,
) -> SparseColMat<usize, f64> {
    let n = a.nrows();
    let m = t.n_in;
    debug_assert_eq!(t.n_out, n);
    let tc = t.transpose();
    let chunks: Vec<(usize, usize)> = (0..m)
        .step_by(CHUNK)
        .map(|s| (s, (s + CHUNK).min(m)))
        .collect();
    let parts: Vec<(Vec<usize>, Vec<usize>, Vec<f64>)> = chunks
        .par_iter()
        .map_init(
            || {
                (
                    vec![0.0f64; n],
                    vec![false; n],
                    Vec::<usize>::new(),
                    vec![0.0f64; m],
                    vec![false; m],
                    Vec::<usize>::new(),
                )
            },
            |(w, wmark, wlist, acc, amark, alist), &(c0, c1)| {
                let mut counts = Vec::with_capacity(c1 - c0);
                let mut rows = Vec::new();
                let mut vals = Vec::new();
                for j in c0..c1 {
                    let (rs, ts) = tc.row(j);
                    for (&r, &trj) in rs.iter().zip(ts) {
                        for (&i, &v) in a.row_idx_of_col_raw(r).iter().zip(a.val_of_col(r)) {
                            if !wmark[i] {
                                wmark[i] = true;
                                wlist.push(i);
                            }
                            w[i] += v * trj;
                        }
                    }
                    for &i in wlist.iter() {
                        let (zs, tv) = t.row(i);
                        for (&z, &tz) in zs.iter().zip(tv) {
                            if z >= j {
                                if !amark[z] {
                                    amark[z] = true;
                                    alist.push(z);
                                }
                                acc[z] += tz * w[i];
                            }
                        }
                        w[i] = 0.0;
                        wmark[i] = false;
                    }
                    wlist.clear();
                    alist.sort_unstable();
                    counts.push(alist.len());
                    for &z in alist.iter() {
                        rows.push(z);
                        vals.push(acc[z]);
                        acc[z] = 0.0;
                        amark[z] = false;
                    }
                    alist.clear();
                }
                (counts, rows, vals)
            },
        )
        .collect();
    // Lower triangle in CSC.
    let mut lp = vec![0usize];
    let mut li = Vec::new();
    let mut lv = Vec::new();
    for (counts, rows, vals) in parts {
        for c in counts {
            lp.push(lp.last().copied().unwrap_or(0) + c);
        }
        li.extend(rows);
        lv.extend(vals);
    }
    mirror_lower(m, &lp, &li, &lv)
}

/// Full symmetric storage from a lower triangle (CSC, rows sorted, `i ≥ j`).
fn mirror_lower(m: usize, lp: &[usize], li: &[usize], lv: &[f64]) -> SparseColMat<usize, f64> {
    // Upper part of column j = row j of the lower triangle, columns k < j.
    let mut upper_count = vec![0usize; m];
    for j in 0..m {
        for &i in &li[lp[j]..lp[j + 1]] {
            if i > j {
                upper_count[i] += 1;
            }
        }
    }
    let mut col_ptr = vec![0usize; m + 1];
    for j in 0..m {
        col_ptr[j + 1] = col_ptr[j] + upper_count[j] + (lp[j + 1] - lp[j]);
    }
    let nnz = col_ptr[m];
    let mut row_idx = vec![0usize; nnz];
    let mut val = vec![0.0; nnz];
    let mut next: Vec<usize> = col_ptr[..m].to_vec();
    // Upper entries first: iterating columns k ascending gives rows k ascending.
    for k in 0..m {
        for p in lp[k]..lp[k + 1] {
            let i = li[p];
            if i > k {
                row_idx[next[i]] = k;
                val[next[i]] = lv[p];
                next[i] += 1;
            }
        }
    }
    for j in 0..m {
        for p in lp[j]..lp[j + 1] {
            row_idx[next[j]] = li[p];
            val[next[j]] = lv[p];
            next[j] += 1;
        }
    }
    let symbolic = SymbolicSparseColMat::new_checked(m, m, col_ptr, None, row_idx);
    SparseColMat::new(symbolic, val)
}

/// `A[rows, cols]`: `new_row[i]` is the new index of row `i` (`usize::MAX`:
/// dropped), `cols` the kept columns in their new order. Row order within a
/// column follows the input (sorted input and increasing `new_row` give
/// sorted output).
pub(crate) fn submatrix(
    a: SparseColMatRef<'_, usize, f64>,
    new_row: &[usize],
    n_rows: usize,
    cols: &[usize],
) -> SparseColMat<usize, f64> {
    let mut col_ptr = Vec::with_capacity(cols.len() + 1);
    col_ptr.push(0);
    let mut row_idx = Vec::new();
    let mut val = Vec::new();
    for &j in cols {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            let r = new_row[i];
            if r != usize::MAX {
                row_idx.push(r);
                val.push(v);
            }
        }
        col_ptr.push(row_idx.len());
    }
    let symbolic =
        SymbolicSparseColMat::new_unsorted_checked(n_rows, cols.len(), col_ptr, None, row_idx);
    SparseColMat::new(symbolic, val)
}

/// Rows of `A X` per parallel task in [`spmm`].
const SPMM_ROWS: usize = 256;

/// `Y = A X` for a symmetric sparse `A` with both triangles stored, parallel.
///
/// By symmetry row `i` of `Y` is column `i` of `A` applied to `X`,
/// `Y_ik = Σ_r A_ri X_rk`: a gather over the rows of `X` held row-major, so
/// `A` is read once for all columns of `X` (a column-by-column product reads
/// it once per column). Each entry is summed in storage order by one task:
/// the result does not depend on the thread count.
pub(crate) fn spmm(a: SparseColMatRef<'_, usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.ncols();
    let m = x.ncols();
    debug_assert_eq!(a.nrows(), n);
    debug_assert_eq!(x.nrows(), n);
    if m == 0 || n == 0 {
        return Mat::zeros(n, m);
    }
    let mut xt = vec![0.0f64; n * m];
    for k in 0..m {
        for (r, &v) in x.col(k).iter().enumerate() {
            xt[r * m + k] = v;
        }
    }
    let mut yt = vec![0.0f64; n * m];
    yt.par_chunks_mut(SPMM_ROWS * m)
        .enumerate()
        .for_each(|(b, block)| {
            for (d, y) in block.chunks_mut(m).enumerate() {
                let i = b * SPMM_ROWS + d;
                for (&r, &v) in a.row_idx_of_col_raw(i).iter().zip(a.val_of_col(i)) {
                    for (yk, &xk) in y.iter_mut().zip(&xt[r * m..(r + 1) * m]) {
                        *yk += v * xk;
                    }
                }
            }
        });
    Mat::from_fn(n, m, |i, k| yt[i * m + k])
}

/// `Aᵀ B` (dense), parallel.
pub(crate) fn gram(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut out = Mat::zeros(a.ncols(), b.ncols());
    matmul(
        out.as_mut(),
        Accum::Replace,
        a.transpose(),
        b,
        1.0,
        Par::rayon(0),
    );
    out
}

/// `Xᵀ A X` for a symmetric sparse `A`, symmetrised.
pub(crate) fn project(a: SparseColMatRef<'_, usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    let ax = spmm(a, x);
    symmetrize(&gram(x, ax.as_ref()))
}

/// `(A + Aᵀ) / 2`.
pub(crate) fn symmetrize(a: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    #[test]
    fn congruence_matches_dense() {
        let n = 7;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 4.0 + i as f64));
            if i + 1 < n {
                t.push(Triplet::new(i, i + 1, -1.0 - 0.1 * i as f64));
                t.push(Triplet::new(i + 1, i, -1.0 - 0.1 * i as f64));
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        // z has 5 coordinates: rows 0..4 identity-ish, rows 5, 6 combinations.
        let rows: Vec<Vec<(usize, f64)>> = vec![
            vec![(0, 1.0)],
            vec![(1, 1.0)],
            vec![],
            vec![(2, 1.0)],
            vec![(3, 1.0)],
            vec![(4, 1.0), (0, 0.5)],
            vec![(4, 2.0), (1, -0.25), (3, 0.125)],
        ];
        let tm = RowMap::from_rows(5, &rows);
        let c = congruence(a.as_ref(), &tm);
        let td = Mat::from_fn(n, 5, |i, j| {
            rows[i]
                .iter()
                .filter(|e| e.0 == j)
                .map(|e| e.1)
                .sum::<f64>()
        });
        let ref_c = td.transpose() * a.to_dense() * &td;
        let cd = c.to_dense();
        assert!((&cd - &ref_c).norm_max() < 1e-13);
        for i in 0..5 {
            for j in 0..5 {
                assert_eq!(cd[(i, j)], cd[(j, i)]);
            }
        }
        let y = tm.apply(Mat::<f64>::identity(5, 5).as_ref());
        assert!((&y - &td).norm_max() == 0.0);
        let w = Mat::from_fn(n, 2, |i, j| (i as f64 - 2.5) * (j as f64 + 1.0));
        let tw = tm.apply_transpose(w.as_ref());
        assert!((&tw - td.transpose() * &w).norm_max() < 1e-14);
        // A X by the symmetric gather against the dense product.
        let x = Mat::from_fn(n, 3, |i, j| (i as f64 + 1.0).sin() * (j as f64 + 0.5));
        let ax = spmm(a.as_ref(), x.as_ref());
        let ref_ax = a.to_dense() * &x;
        assert!((&ax - &ref_ax).norm_max() < 1e-13);
    }

    #[test]
    fn spmm_spans_several_row_blocks() {
        // Symmetric, irregular pattern, more rows than one parallel task holds.
        let n = 3 * SPMM_ROWS + 17;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 2.0 + (i % 5) as f64));
            for d in [1usize, 7, 300] {
                if i + d < n && (i + d) % 3 != 0 {
                    let v = -1.0 / (1.0 + ((i * d) % 11) as f64);
                    t.push(Triplet::new(i, i + d, v));
                    t.push(Triplet::new(i + d, i, v));
                }
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        let x = Mat::from_fn(n, 5, |i, j| ((i * 31 + j * 7) % 13) as f64 - 6.0);
        let ax = spmm(a.as_ref(), x.as_ref());
        let ref_ax = a.to_dense() * &x;
        assert!((&ax - &ref_ax).norm_max() < 1e-12);
        assert_eq!(spmm(a.as_ref(), x.as_ref().subcols(0, 0)).ncols(), 0);
    }
}
