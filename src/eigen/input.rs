//! The solver's input: checks, the spectrum scale `λ_d` and the connected
//! parts of the pattern.

use super::error::EigenError;
use super::options::EigenOptions;
use faer::sparse::SparseColMatRef;
use faer::Par;
use rayon::prelude::*;

/// A checked problem `K φ = λ M φ` with its options and spectrum scale: what
/// every step of a solve reads.
#[derive(Clone, Copy)]
pub(crate) struct Problem<'a> {
    pub k: SparseColMatRef<'a, usize, f64>,
    pub m: SparseColMatRef<'a, usize, f64>,
    pub options: &'a EigenOptions,
    /// `λ_d = median_j K_jj / M_jj` ([`diagonal_scale`]).
    pub lambda_diag: f64,
    /// Parallelism of the factorisations, solves and products.
    pub par: Par,
}

impl<'a> Problem<'a> {
    /// Checks the input ([`validate`], `M_jj > 0`) and computes `λ_d`.
    pub fn new(
        k: SparseColMatRef<'a, usize, f64>,
        m: SparseColMatRef<'a, usize, f64>,
        options: &'a EigenOptions,
    ) -> Result<Self, EigenError> {
        validate(k, m, options)?;
        let lambda_diag = diagonal_scale(k, m)?;
        Ok(Self {
            k,
            m,
            options,
            lambda_diag,
            par: Par::rayon(0),
        })
    }

    /// Degrees of freedom.
    pub fn n(&self) -> usize {
        self.k.nrows()
    }
}

/// Checks the shapes of `K` and `M`, the options, and that the stored
/// entries are finite with row indices in range.
pub(crate) fn validate(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
    o: &EigenOptions,
) -> Result<(), EigenError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != m.ncols() {
        return Err(EigenError::Dimension(format!(
            "K is {}×{}, M is {}×{}: both must be square",
            k.nrows(),
            k.ncols(),
            m.nrows(),
            m.ncols()
        )));
    }
    if m.nrows() != n {
        return Err(EigenError::Dimension(format!(
            "K is {n}×{n} but M is {0}×{0}",
            m.nrows()
        )));
    }
    if n == 0 {
        return Err(EigenError::Dimension(
            "the problem has no degrees of freedom".into(),
        ));
    }
    if o.count == 0 && o.max_eigenvalue.is_none() {
        return Err(EigenError::InvalidOption(
            "count = 0 and no max_eigenvalue: nothing to compute".into(),
        ));
    }
    if o.count > n {
        return Err(EigenError::CountTooLarge { count: o.count, n });
    }
    if !(o.tolerance > 0.0 && o.tolerance < 1.0) {
        return Err(EigenError::InvalidOption(format!(
            "tolerance {} must be in (0, 1)",
            o.tolerance
        )));
    }
    if o.block_size == 0 || o.block_size > 64 {
        return Err(EigenError::InvalidOption(format!(
            "block size {} must be in 1..=64",
            o.block_size
        )));
    }
    if o.max_iterations == 0 {
        return Err(EigenError::InvalidOption(
            "max_iterations must be positive".into(),
        ));
    }
    if let Some(l) = o.max_eigenvalue {
        if !l.is_finite() {
            return Err(EigenError::InvalidOption(format!(
                "max_eigenvalue {l} is not finite"
            )));
        }
    }
    if let Some(s) = o.shift {
        if !s.is_finite() {
            return Err(EigenError::InvalidOption(format!(
                "shift {s} is not finite"
            )));
        }
    }
    // The first bad column of K, else of M (columns checked in parallel).
    for (name, a) in [("K", k), ("M", m)] {
        let bad = (0..n).into_par_iter().find_first(|&j| {
            a.val_of_col(j).iter().any(|v| !v.is_finite())
                || a.row_idx_of_col_raw(j).iter().any(|&i| i >= n)
        });
        if let Some(j) = bad {
            if a.val_of_col(j).iter().any(|v| !v.is_finite()) {
                return Err(EigenError::NonFinite {
                    matrix: name,
                    column: j,
                });
            }
            return Err(EigenError::Dimension(format!(
                "{name} has a row index out of range in column {j}"
            )));
        }
    }
    Ok(())
}

/// Diagonal entry of column `j` (summing duplicates).
pub(crate) fn diag(a: SparseColMatRef<'_, usize, f64>, j: usize) -> f64 {
    a.row_idx_of_col_raw(j)
        .iter()
        .zip(a.val_of_col(j))
        .filter(|(&i, _)| i == j)
        .map(|(_, &v)| v)
        .sum()
}

/// `λ_d = |median_j K_jj / M_jj|` (at least the smallest positive double),
/// the spectrum scale, after checking that every `M_jj > 0`.
pub(crate) fn diagonal_scale(
    k: SparseColMatRef<'_, usize, f64>,
    m: SparseColMatRef<'_, usize, f64>,
) -> Result<f64, EigenError> {
    let n = k.nrows();
    let not_positive = |mj: f64| mj.is_nan() || mj <= 0.0;
    if let Some(j) = (0..n)
        .into_par_iter()
        .find_first(|&j| not_positive(diag(m, j)))
    {
        return Err(EigenError::MassNotPositive {
            dof: j,
            value: diag(m, j),
        });
    }
    let mut ratios = (0..n)
        .into_par_iter()
        .map(|j| diag(k, j) / diag(m, j))
        .collect::<Vec<f64>>();
    let (_, &mut median, _) = ratios.select_nth_unstable_by(n / 2, f64::total_cmp);
    Ok(median.abs().max(f64::MIN_POSITIVE))
}

/// Number of connected components of the pattern of `K` (union–find).
pub(crate) fn components(k: SparseColMatRef<'_, usize, f64>) -> usize {
    let n = k.nrows();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for j in 0..n {
        // The root of j, kept up to date through the column.
        let mut b = find(&mut parent, j);
        for &i in k.row_idx_of_col_raw(j) {
            let a = find(&mut parent, i);
            if a != b {
                let root = a.min(b);
                parent[a.max(b)] = root;
                b = root;
            }
        }
    }
    (0..n).filter(|&i| find(&mut parent, i) == i).count()
}
