//! Matrix Market (`coordinate real symmetric`) export of sparse symmetric matrices.
//!
//! Only the lower triangle is written, 1-based, column by column; values use
//! Rust's shortest round-trip formatting, so reading the file back gives the
//! same `f64`s bit for bit and equal matrices give byte-identical files.

use faer::sparse::SparseColMat;
use std::io::{self, Write};

/// Writes the lower triangle of the symmetric matrix `a` as Matrix Market.
/// `comment` lines (without the leading `%`) are written after the banner.
pub fn write_symmetric(
    w: &mut dyn Write,
    a: &SparseColMat<usize, f64>,
    comment: &[&str],
) -> io::Result<()> {
    let a = a.as_ref();
    let (col_ptr, row_idx, val) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    let ncols = a.ncols();
    let lower = (0..ncols)
        .map(|j| {
            (col_ptr[j]..col_ptr[j + 1])
                .filter(|&p| row_idx[p] >= j)
                .count()
        })
        .sum::<usize>();
    writeln!(w, "%%MatrixMarket matrix coordinate real symmetric")?;
    for c in comment {
        writeln!(w, "% {c}")?;
    }
    writeln!(w, "{} {} {}", a.nrows(), ncols, lower)?;
    for j in 0..ncols {
        for p in col_ptr[j]..col_ptr[j + 1] {
            let i = row_idx[p];
            if i >= j {
                writeln!(w, "{} {} {:e}", i + 1, j + 1, val[p])?;
            }
        }
    }
    Ok(())
}
