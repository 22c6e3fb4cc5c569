//! Elimination of degrees of freedom (clamping) and expansion of modes.
//!
//! Fixing the DOFs `F` (`u_F = 0`) of `K φ = λ M φ` leaves the problem on the
//! kept DOFs `R`: `K_RR φ_R = λ M_RR φ_R`. [`restrict`] extracts `A_RR` from
//! a sparse matrix, [`expand`] puts `φ_R` back into full vectors with zeros
//! on `F`. Pure sparse operations: no mesh knowledge.

use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use faer::{Mat, MatRef};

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

/// `A_RR`: rows and columns with `keep[i]`, renumbered in order.
///
/// Entries of each column keep their relative order (sorted input gives
/// sorted output); duplicate entries are kept as they are.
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
    let mut kept = 0;
    for (i, &k) in keep.iter().enumerate() {
        if k {
            new_index[i] = kept;
            kept += 1;
        }
    }
    let mut col_ptr = Vec::with_capacity(kept + 1);
    col_ptr.push(0);
    let mut row_idx = Vec::with_capacity(a.compute_nnz());
    let mut val = Vec::with_capacity(a.compute_nnz());
    for j in (0..nc).filter(|&j| keep[j]) {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            if keep[i] {
                row_idx.push(new_index[i]);
                val.push(v);
            }
        }
        col_ptr.push(row_idx.len());
    }
    // Column entries stay in input order; the symbolic type accepts unsorted rows.
    let symbolic = SymbolicSparseColMat::new_unsorted_checked(kept, kept, col_ptr, None, row_idx);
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
}
