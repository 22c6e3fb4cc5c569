//! The supernodal structure of the factor: the supernodes (runs of
//! consecutive columns of `L`), the row pattern below each diagonal block,
//! and the offsets of their value blocks.
//!
//! It is computed by faer's symbolic analysis (elimination tree, column
//! counts, fundamental supernodes, relaxed amalgamation) on the **quotient
//! graph** of the supervariables, then expanded to the columns. The columns
//! of a supervariable have the same pattern and are eliminated one after the
//! other, so they stay identical in `L` (George & Liu): column `(g, d)` of
//! `L` holds the rows of `g` below `d` and all rows of the supervariables in
//! the structure of `g`. A supernode of the quotient is thus a supernode of
//! the columns, and the expanded structure is exactly the one of the whole
//! pattern without amalgamation (test `quotient_structure_is_faers`). In
//! general it is the structure of the quotient's expanded pattern (every
//! column of a supervariable coupled to every column of its own and of the
//! neighbouring supervariables), which contains the pattern: a valid
//! structure, with explicit zeros where a supervariable's columns differ. On a
//! mesh with three unknowns per node the quotient has a ninth of the entries:
//! the analysis of the benchmark beam took 0.035 s instead of 0.25 s, on the
//! one stretch of the run that is sequential.
//!
//! Amalgamation merges a child into its parent when the explicit zeros it
//! adds stay below a fraction of the merged supernode's entries, a fraction
//! that depends on the merged size ([`RELAX`], CHOLMOD's and faer's
//! defaults). The fractions hardly change under the expansion; the sizes are
//! divided by the mean supervariable size. On the free benchmark beam (in
//! the order of the earlier two-sided separator refinement) the expanded
//! structure stored 68 909 355 entries in 6 231 supernodes against
//! 68 904 873 in 6 238 for faer's analysis of the whole pattern.

use crate::sparse::ordering::Quotient;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::{SupernodalThreshold, SymbolicSupernodalParams};
use faer::sparse::SymbolicSparseColMatRef;
use faer::Side;

/// Amalgamation on the columns: a merged supernode of at most `.0` columns
/// may hold a fraction `.1` of explicit zeros (faer's default table).
pub(crate) const RELAX: [(usize, f64); 4] = [(4, 1.0), (16, 0.8), (48, 0.1), (usize::MAX, 0.05)];

/// Supernodes of `L` in the permuted numbering.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Structure {
    /// First column of each supernode, and `n` (`n_s + 1` entries).
    pub begin: Vec<usize>,
    /// Row pattern below the diagonal block of supernode `s`:
    /// `rows[row_ptr[s]..row_ptr[s + 1]]`, ascending.
    pub row_ptr: Vec<usize>,
    pub rows: Vec<usize>,
    /// Values of supernode `s`, column-major `(ncols + |P_s|) × ncols`:
    /// `val_ptr[s]..val_ptr[s + 1]`.
    pub val_ptr: Vec<usize>,
}

/// faer's symbolic analysis of the lower pattern `(col_ptr, row_idx)` (rows
/// sorted, diagonal included) of an `n × n` matrix in the order `order`
/// (`order[new] = old`), supernodal, with the amalgamation table `relax`
/// (`None`: none).
pub(crate) fn analyse(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
    order: &[usize],
    relax: Option<&[(usize, f64)]>,
) -> Result<SymbolicCholesky<usize>, String> {
    let mut inv = vec![0usize; n];
    for (new, &old) in order.iter().enumerate() {
        inv[old] = new;
    }
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        supernodal_params: SymbolicSupernodalParams { relax },
        ..Default::default()
    };
    // SAFETY: the callers pass sorted rows `i ≥ j` below `n`, diagonal first
    // (`lower_union`, `ordering::lower_pattern`).
    let pattern = unsafe { SymbolicSparseColMatRef::new_unchecked(n, n, col_ptr, None, row_idx) };
    factorize_symbolic_cholesky(
        pattern,
        Side::Lower,
        SymmetricOrdering::Custom(PermRef::new_checked(order, &inv, n)),
        params,
    )
    .map_err(|e| format!("symbolic analysis failed: {e:?}"))
}

impl Structure {
    /// The structure of a supernodal symbolic factorisation of faer's.
    pub(crate) fn of_symbolic(symbolic: &SymbolicCholesky<usize>) -> Result<Self, String> {
        let SymbolicCholeskyRaw::Supernodal(sym) = symbolic.raw() else {
            return Err("the symbolic factor is not supernodal".into());
        };
        let ns = sym.n_supernodes();
        let mut begin = sym.supernode_begin()[..ns].to_vec();
        begin.push(sym.nrows());
        let row_ptr = sym.col_ptr_for_row_idx()[..=ns].to_vec();
        let rows = sym.row_idx()[..row_ptr[ns]].to_vec();
        let val_ptr = sym.col_ptr_for_val()[..=ns].to_vec();
        Ok(Self {
            begin,
            row_ptr,
            rows,
            val_ptr,
        })
    }

    /// faer's analysis of the quotient graph in the order `q.order`, with
    /// `relax` (on the columns; `None`: no amalgamation), expanded to the
    /// columns (see the module documentation).
    pub(crate) fn of_quotient(
        q: &Quotient,
        relax: Option<&[(usize, f64)]>,
    ) -> Result<Self, String> {
        let ng = q.order.len();
        let n = q.group_start[ng];
        // The cut-offs in supervariables (at least one).
        let mean = n as f64 / ng.max(1) as f64;
        let table: Option<Vec<(usize, f64)>> = relax.map(|r| {
            r.iter()
                .map(|&(size, fraction)| {
                    let size = if size == usize::MAX {
                        size
                    } else {
                        ((size as f64 / mean).round() as usize).max(1)
                    };
                    (size, fraction)
                })
                .collect()
        });
        let quotient = Self::of_symbolic(&analyse(
            ng,
            &q.col_ptr,
            &q.row_idx,
            &q.order,
            table.as_deref(),
        )?)?;
        // First column of each supervariable in elimination order, and n.
        let mut first = Vec::with_capacity(ng + 1);
        first.push(0usize);
        for &g in &q.order {
            let size = q.group_start[g + 1] - q.group_start[g];
            first.push(first[first.len() - 1] + size);
        }
        let ns = quotient.begin.len() - 1;
        let begin: Vec<usize> = quotient.begin.iter().map(|&b| first[b]).collect();
        let mut row_ptr = Vec::with_capacity(ns + 1);
        row_ptr.push(0usize);
        let mut rows = Vec::new();
        let mut val_ptr = Vec::with_capacity(ns + 1);
        val_ptr.push(0usize);
        for s in 0..ns {
            for &r in &quotient.rows[quotient.row_ptr[s]..quotient.row_ptr[s + 1]] {
                rows.extend(first[r]..first[r + 1]);
            }
            row_ptr.push(rows.len());
            let (cols, below) = (begin[s + 1] - begin[s], row_ptr[s + 1] - row_ptr[s]);
            val_ptr.push(val_ptr[s] + (cols + below) * cols);
        }
        Ok(Self {
            begin,
            row_ptr,
            rows,
            val_ptr,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::ordering::tests::grid;
    use crate::sparse::ordering::{select, FillOrdering};

    /// The lower pattern (diagonal first, rows sorted) of a grid whose
    /// vertex `v` has `1 + v % 3` unknowns, coupled to each other and to
    /// those of the neighbouring vertices: supervariables of sizes 1, 2, 3.
    fn mixed_pattern(nx: usize, ny: usize, nz: usize) -> (usize, Vec<usize>, Vec<usize>) {
        let nv = nx * ny * nz;
        let mut first = vec![0usize];
        for v in 0..nv {
            first.push(first[v] + 1 + v % 3);
        }
        let mut adj = vec![vec![]; nv];
        for (u, v) in grid(nx, ny, nz) {
            adj[u].push(v);
            adj[v].push(u);
        }
        let (mut col_ptr, mut row_idx) = (vec![0usize], Vec::new());
        for v in 0..nv {
            let mut near: Vec<usize> = adj[v].iter().copied().filter(|&u| u > v).collect();
            near.sort_unstable();
            for j in first[v]..first[v + 1] {
                row_idx.extend(j..first[v + 1]);
                for &u in &near {
                    row_idx.extend(first[u]..first[u + 1]);
                }
                col_ptr.push(row_idx.len());
            }
        }
        (first[nv], col_ptr, row_idx)
    }

    /// Without amalgamation the expanded structure of the quotient is
    /// faer's structure of the whole pattern, entry for entry, for both
    /// orderings and supervariables of several sizes. With it, the two
    /// amalgamations differ a little (the cut-offs are on supervariables,
    /// and the diagonal blocks count differently): here by 2.5 % of the
    /// entries at most, on the benchmark beam by 0.007 %.
    #[test]
    fn quotient_structure_is_faers() {
        let (n, col_ptr, row_idx) = mixed_pattern(9, 7, 6);
        let vertices = 9 * 7 * 6;
        for choice in [FillOrdering::Amd, FillOrdering::NestedDissection] {
            let ord = select(n, &col_ptr, &row_idx, choice).unwrap();
            assert!(
                ord.quotient.order.len() <= vertices && vertices < n,
                "{choice:?}"
            );
            let ours = Structure::of_quotient(&ord.quotient, None).unwrap();
            let theirs =
                Structure::of_symbolic(&analyse(n, &col_ptr, &row_idx, &ord.perm, None).unwrap())
                    .unwrap();
            assert_eq!(ours, theirs, "{choice:?}");
            let ours = Structure::of_quotient(&ord.quotient, Some(&RELAX)).unwrap();
            let theirs = Structure::of_symbolic(
                &analyse(n, &col_ptr, &row_idx, &ord.perm, Some(&RELAX)).unwrap(),
            )
            .unwrap();
            let (a, b) = (
                ours.val_ptr[ours.val_ptr.len() - 1],
                theirs.val_ptr[theirs.val_ptr.len() - 1],
            );
            assert!(
                a.abs_diff(b) as f64 <= 0.05 * b as f64,
                "{choice:?}: {a} against {b} entries"
            );
            assert!(a > ours.begin.len(), "{choice:?}: amalgamated supernodes");
        }
    }
}
