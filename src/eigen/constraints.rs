//! Elimination of degrees of freedom (clamping) and expansion of modes.
//!
//! Fixing the DOFs `F` (`u_F = 0`) of `K φ = λ M φ` leaves the problem on the
//! kept DOFs `R`: `K_RR φ_R = λ M_RR φ_R`. [`restrict`] extracts `A_RR` from
//! a sparse matrix, [`expand`] puts `φ_R` back into full vectors with zeros
//! on `F`. Pure sparse operations: no mesh knowledge.

use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::{Mat, MatRef};
use rayon::prelude::*;

/// Errors of [`restrict`] and [`expand`].
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ConstraintError {
    #[error("keep mask has {mask} entries but the matrix is {rows}×{cols}")]
    Mask {
        mask: usize,
        rows: usize,
        cols: usize,
    },
    #[error("modes have {rows} rows but the keep mask keeps {kept} DOFs")]
    Rows { rows: usize, kept: usize },
}

/// Kept columns per task of [`restrict`].
const RESTRICT_CHUNK: usize = 2048;

/// `A_RR`: rows and columns with `keep[i]`, renumbered in order.
///
/// Entries of each column keep their relative order (sorted input gives
/// sorted output); duplicate entries are kept as they are. The kept columns
/// are processed in parallel, in fixed chunks: a count pass, then each chunk
/// fills its own range of the output, so the result does not depend on the
/// schedule.
pub fn restrict(
    a: SparseColMatRef<'_, usize, f64>,
    keep: &[bool],
) -> Result<SparseColMat<usize, f64>, ConstraintError> {
    let (nr, nc) = (a.nrows(), a.ncols());
    if keep.len() != nr || nr != nc {
        return Err(ConstraintError::Mask {
            mask: keep.len(),
            rows: nr,
            cols: nc,
        });
    }
    let mut new_index = vec![usize::MAX; nr];
    let mut cols = Vec::with_capacity(nr);
    for (i, &k) in keep.iter().enumerate() {
        if k {
            new_index[i] = cols.len();
            cols.push(i);
        }
    }
    let kept = cols.len();
    let kept_rows = |j: usize| {
        a.row_idx_of_col_raw(j)
            .iter()
            .zip(a.val_of_col(j))
            .filter(|(&i, _)| keep[i])
    };
    let mut col_ptr = vec![0usize; kept + 1];
    col_ptr[1..]
        .par_chunks_mut(RESTRICT_CHUNK)
        .zip(cols.par_chunks(RESTRICT_CHUNK))
        .for_each(|(counts, js)| {
            for (count, &j) in counts.iter_mut().zip(js) {
                *count = kept_rows(j).count();
            }
        });
    for c in 0..kept {
        col_ptr[c + 1] += col_ptr[c];
    }
    let nnz = col_ptr[kept];
    let mut row_idx = vec![0usize; nnz];
    let mut val = vec![0.0f64; nnz];
    // Each chunk of kept columns owns one range of the two arrays.
    let mut parts = Vec::with_capacity(kept.div_ceil(RESTRICT_CHUNK));
    let (mut rows, mut vals) = (&mut row_idx[..], &mut val[..]);
    for (c, js) in cols.chunks(RESTRICT_CHUNK).enumerate() {
        let first = c * RESTRICT_CHUNK;
        let len = col_ptr[first + js.len()] - col_ptr[first];
        let (r, rest_r) = std::mem::take(&mut rows).split_at_mut(len);
        let (v, rest_v) = std::mem::take(&mut vals).split_at_mut(len);
        (rows, vals) = (rest_r, rest_v);
        parts.push((js, r, v));
    }
    parts.into_par_iter().for_each(|(js, rows, vals)| {
        let mut at = 0;
        for &j in js {
            for (&i, &v) in kept_rows(j) {
                rows[at] = new_index[i];
                vals[at] = v;
                at += 1;
            }
        }
    });
    debug_assert!(row_idx.iter().all(|&i| i < kept));
    // SAFETY: `col_ptr` has `kept + 1` entries, non-decreasing from 0 to
    // `row_idx.len()`; every row index is `new_index` of a kept row, below
    // `kept`. Rows may be unsorted (as in the input), which faer's symbolic
    // type allows (`new_unsorted_checked` checks only these two facts).
    let symbolic =
        unsafe { SymbolicSparseColMat::new_unchecked(kept, kept, col_ptr, None, row_idx) };
    Ok(SparseColMat::new(symbolic, val))
}

/// Full-size modes: row `i` of the result is the next row of `modes` when
/// `keep[i]`, zero otherwise.
pub fn expand(modes: MatRef<'_, f64>, keep: &[bool]) -> Result<Mat<f64>, ConstraintError> {
    let kept = keep.iter().filter(|&&k| k).count();
    if modes.nrows() != kept {
        return Err(ConstraintError::Rows {
            rows: modes.nrows(),
            kept,
        });
    }
    let mut out = Mat::zeros(keep.len(), modes.ncols());
    let rows: Vec<usize> = (0..keep.len()).filter(|&i| keep[i]).collect();
    for j in 0..modes.ncols() {
        for (r, &i) in rows.iter().enumerate() {
            out[(i, j)] = modes[(r, j)];
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    #[test]
    fn restrict_and_expand() {
        let t: Vec<_> = (0..4)
            .flat_map(|i| (0..4).map(move |j| Triplet::new(i, j, (10 * i + j) as f64)))
            .collect();
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(4, 4, &t).unwrap();
        let keep = [true, false, true, true];
        let r = restrict(a.as_ref(), &keep).unwrap();
        let d = r.to_dense();
        assert_eq!(d.nrows(), 3);
        assert_eq!(d[(0, 1)], 2.0);
        assert_eq!(d[(2, 1)], 32.0);
        let e = expand(d.as_ref(), &keep).unwrap();
        assert_eq!(e[(1, 0)], 0.0);
        assert_eq!(e[(3, 2)], 33.0);
        assert!(restrict(a.as_ref(), &keep[..3]).is_err());
        assert!(expand(d.as_ref(), &[true; 4]).is_err());
    }

    /// The parallel chunks against a column-by-column reference, on a matrix
    /// of several chunks with unsorted columns, duplicates and empty columns.
    #[test]
    fn restrict_matches_the_definition_across_chunks() {
        let n = 3 * RESTRICT_CHUNK + 123;
        let mut rng = crate::rng::SplitMix64::new(5);
        let mut next = move |m: usize| (rng.next_u64() % m as u64) as usize;
        let mut col_ptr = vec![0usize];
        let (mut row_idx, mut val) = (Vec::new(), Vec::new());
        for j in 0..n {
            let len = if j % 97 == 0 { 0 } else { 1 + next(9) };
            for _ in 0..len {
                row_idx.push(next(n));
                val.push(next(1000) as f64 - 500.0);
            }
            if len > 1 && j % 3 == 0 {
                // A duplicate entry.
                row_idx.push(row_idx[row_idx.len() - 1]);
                val.push(0.25);
            }
            col_ptr.push(row_idx.len());
        }
        let symbolic = SymbolicSparseColMat::new_unsorted_checked(n, n, col_ptr, None, row_idx);
        let a = SparseColMat::new(symbolic, val);
        for keep in [
            (0..n)
                .map(|i| i % 5 != 2 && i % 7 != 0)
                .collect::<Vec<bool>>(),
            vec![true; n],
            vec![false; n],
        ] {
            let r = restrict(a.as_ref(), &keep).unwrap();
            let index: Vec<usize> = (0..n)
                .scan(0, |k, i| {
                    let here = *k;
                    *k += keep[i] as usize;
                    Some(here)
                })
                .collect();
            let kept: Vec<usize> = (0..n).filter(|&i| keep[i]).collect();
            assert_eq!((r.nrows(), r.ncols()), (kept.len(), kept.len()));
            for (c, &j) in kept.iter().enumerate() {
                let want: Vec<(usize, f64)> = a
                    .row_idx_of_col_raw(j)
                    .iter()
                    .zip(a.val_of_col(j))
                    .filter(|(&i, _)| keep[i])
                    .map(|(&i, &v)| (index[i], v))
                    .collect();
                let got: Vec<(usize, f64)> = r
                    .row_idx_of_col_raw(c)
                    .iter()
                    .copied()
                    .zip(r.val_of_col(c).iter().copied())
                    .collect();
                assert_eq!(got, want, "column {c} (input column {j})");
            }
        }
    }
}
