//! The lower triangle of the union pattern of `K` and `M`, with the values
//! of both on it: what the analysis orders and the factorisations read.

use super::error::SparseError;
use faer::sparse::SparseColMatRef;
use rayon::prelude::*;

/// Columns per task of [`lower_union`].
const UNION_CHUNK: usize = 2048;

/// The lower triangle (`i ≥ j`) of the union pattern of `K` and `M`, in
/// compressed columns, and the values of `K` and `M` on it.
pub(super) struct Union {
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    pub k_val: Vec<f64>,
    pub m_val: Vec<f64>,
}

/// The lower triangle of the union pattern of `K` and `M` (structural
/// diagonal always present, rows sorted per column) and the values of `K`
/// and `M` on it (duplicates summed). Columns in parallel, in chunks: a count
/// pass, then each chunk fills its own range and checks that its values are
/// finite (the upper triangles are not read). `K` and `M` are square of the
/// same size.
pub(super) fn lower_union(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
) -> Result<Union, SparseError> {
    let n = k.nrows();
    // Sorted distinct rows `i ≥ j` of column `j` into `buf`: a merge when
    // both columns are sorted (as assembled), else a sort.
    let column = |j: usize, buf: &mut Vec<usize>| {
        buf.clear();
        buf.push(j);
        let (kr, mr) = (k.row_idx_of_col_raw(j), m.row_idx_of_col_raw(j));
        if !(kr.is_sorted() && mr.is_sorted()) {
            buf.extend(kr.iter().chain(mr).filter(|&&i| i > j));
            buf.sort_unstable();
            buf.dedup();
            return;
        }
        let (mut a, mut b) = (
            kr.partition_point(|&i| i <= j),
            mr.partition_point(|&i| i <= j),
        );
        loop {
            let i = match (kr.get(a), mr.get(b)) {
                (Some(&x), Some(&y)) => x.min(y),
                (Some(&x), None) => x,
                (None, Some(&y)) => y,
                (None, None) => break,
            };
            while kr.get(a) == Some(&i) {
                a += 1;
            }
            while mr.get(b) == Some(&i) {
                b += 1;
            }
            buf.push(i);
        }
    };
    let mut col_ptr = vec![0usize; n + 1];
    col_ptr[1..]
        .par_chunks_mut(UNION_CHUNK)
        .enumerate()
        .for_each(|(c, counts)| {
            let mut buf = Vec::new();
            for (q, count) in counts.iter_mut().enumerate() {
                column(c * UNION_CHUNK + q, &mut buf);
                *count = buf.len();
            }
        });
    for j in 0..n {
        col_ptr[j + 1] += col_ptr[j];
    }
    let nnz = col_ptr[n];
    let mut row_idx = vec![0usize; nnz];
    let mut k_val = vec![0.0f64; nnz];
    let mut m_val = vec![0.0f64; nnz];
    // Each chunk of columns owns one range of the three arrays.
    let mut parts = Vec::with_capacity(n.div_ceil(UNION_CHUNK));
    let (mut rows, mut kv, mut mv) = (&mut row_idx[..], &mut k_val[..], &mut m_val[..]);
    for first in (0..n).step_by(UNION_CHUNK) {
        let last = (first + UNION_CHUNK).min(n);
        let len = col_ptr[last] - col_ptr[first];
        let (r, rest_r) = std::mem::take(&mut rows).split_at_mut(len);
        let (a, rest_k) = std::mem::take(&mut kv).split_at_mut(len);
        let (b, rest_m) = std::mem::take(&mut mv).split_at_mut(len);
        (rows, kv, mv) = (rest_r, rest_k, rest_m);
        parts.push((first..last, r, a, b));
    }
    // The first column with a non-finite value of K, and of M.
    let bad = parts
        .into_par_iter()
        .map(|(cols, rows, kv, mv)| {
            let base = col_ptr[cols.start];
            let mut buf = Vec::new();
            let mut bad = [None; 2];
            for j in cols {
                let range = col_ptr[j] - base..col_ptr[j + 1] - base;
                column(j, &mut buf);
                rows[range.clone()].copy_from_slice(&buf);
                let rows = &rows[range.clone()];
                for ((dst, a), bad) in [(&mut kv[range.clone()], k), (&mut mv[range.clone()], m)]
                    .into_iter()
                    .zip(&mut bad)
                {
                    for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                        if i >= j {
                            // `i` is in the column's rows by construction.
                            dst[rows.binary_search(&i).unwrap_or(0)] += v;
                        }
                    }
                    if bad.is_none() && dst.iter().any(|v| !v.is_finite()) {
                        *bad = Some(j);
                    }
                }
            }
            bad
        })
        .reduce(
            || [None; 2],
            |a, b| [0, 1].map(|q| a[q].into_iter().chain(b[q]).min()),
        );
    for (matrix, column) in ["K", "M"].into_iter().zip(bad) {
        if let Some(column) = column {
            return Err(SparseError::NonFinite { matrix, column });
        }
    }
    Ok(Union {
        col_ptr,
        row_idx,
        k_val,
        m_val,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// The union pattern and its values against dense sums, for sorted and
    /// unsorted columns, duplicate entries and entries of `M` outside `K`'s
    /// pattern (a fixed-seed generator, spread over several chunks).
    #[test]
    fn lower_union_matches_dense_sums() {
        let n = 2 * UNION_CHUNK + 37;
        let mut state = 0x1234_5678_9abc_def0u64;
        let mut next = move |bound: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % bound as u64) as usize
        };
        let (mut tk, mut tm) = (Vec::new(), Vec::new());
        for j in 0..n {
            tk.push(Triplet::new(j, j, 4.0));
            for _ in 0..3 {
                let i = (j + next(9)).min(n - 1);
                let v = 1.0 + next(5) as f64;
                tk.push(Triplet::new(i, j, v));
                tk.push(Triplet::new(j, i, v));
                let i = (j + next(13)).min(n - 1);
                tm.push(Triplet::new(i, j, 0.5));
                tm.push(Triplet::new(j, i, 0.5));
            }
        }
        let sorted_k = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &tk).unwrap();
        let sorted_m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &tm).unwrap();
        // The same matrices with every column reversed and one entry split
        // into two duplicates.
        let unsorted = |a: &SparseColMat<usize, f64>| {
            let (mut col_ptr, mut rows, mut vals) = (vec![0usize], Vec::new(), Vec::new());
            for j in 0..n {
                let (r, v) = (a.row_idx_of_col_raw(j), a.val_of_col(j));
                for q in (0..r.len()).rev() {
                    rows.push(r[q]);
                    vals.push(v[q] / 2.0);
                    rows.push(r[q]);
                    vals.push(v[q] / 2.0);
                }
                col_ptr.push(rows.len());
            }
            let sym =
                faer::sparse::SymbolicSparseColMat::new_unsorted_checked(n, n, col_ptr, None, rows);
            SparseColMat::new(sym, vals)
        };
        let (unsorted_k, unsorted_m) = (unsorted(&sorted_k), unsorted(&sorted_m));
        let dense = |a: &SparseColMat<usize, f64>| {
            let mut d = std::collections::BTreeMap::new();
            for j in 0..n {
                for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                    if i >= j {
                        *d.entry((j, i)).or_insert(0.0) += v;
                    }
                }
            }
            d
        };
        let (dk, dm) = (dense(&sorted_k), dense(&sorted_m));
        for (k, m) in [(&sorted_k, &sorted_m), (&unsorted_k, &unsorted_m)] {
            let Union {
                col_ptr,
                row_idx: rows,
                k_val: kv,
                m_val: mv,
            } = lower_union(k.as_ref(), m.as_ref()).unwrap();
            let mut seen = 0;
            for j in 0..n {
                let col = &rows[col_ptr[j]..col_ptr[j + 1]];
                assert_eq!(col[0], j, "diagonal first in column {j}");
                assert!(col.windows(2).all(|w| w[0] < w[1]), "column {j} sorted");
                for (q, &i) in col.iter().enumerate() {
                    let p = col_ptr[j] + q;
                    let (ek, em) = (dk.get(&(j, i)), dm.get(&(j, i)));
                    assert!(
                        i == j || ek.is_some() || em.is_some(),
                        "({i}, {j}) in neither"
                    );
                    assert_eq!(kv[p], ek.copied().unwrap_or(0.0), "K({i}, {j})");
                    assert_eq!(mv[p], em.copied().unwrap_or(0.0), "M({i}, {j})");
                    seen += 1;
                }
            }
            let union: std::collections::BTreeSet<_> = dk.keys().chain(dm.keys()).collect();
            let diagonal_only = (0..n).filter(|&j| !union.contains(&(j, j))).count();
            assert_eq!(seen, union.len() + diagonal_only);
        }
    }
}
