//! Dense LU with partial pivoting (faer, sequential) for the Newton matrix,
//! keeping the factorisation so that it can be reused over several
//! iterations and steps (modified Newton).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::{Mat, MatMut, Par};

/// A factored square matrix.
pub struct DenseLu {
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    buf: MemBuffer,
    n: usize,
    /// Smallest `|U_ii| / max |U_ii|` of the last factorisation.
    pub pivot_ratio: f64,
}

impl DenseLu {
    /// Workspace for `n × n` matrices.
    pub fn new(n: usize) -> Self {
        let req = factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default())
            .or(solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq));
        DenseLu {
            lu: Mat::zeros(n, n),
            perm: vec![0; n],
            perm_inv: vec![0; n],
            buf: MemBuffer::new(req),
            n,
            pivot_ratio: 0.0,
        }
    }

    /// Matrix to fill before [`DenseLu::factor`].
    pub fn matrix_mut(&mut self) -> MatMut<'_, f64> {
        self.lu.as_mut()
    }

    /// Factors the matrix filled through [`DenseLu::matrix_mut`] in place.
    /// Returns `false` if it is singular to working precision or not finite.
    pub fn factor(&mut self) -> bool {
        let n = self.n;
        let finite = (0..n).all(|j| (0..n).all(|i| self.lu[(i, j)].is_finite()));
        if !finite {
            self.pivot_ratio = 0.0;
            return false;
        }
        let stack = MemStack::new(&mut self.buf);
        factor::lu_in_place(
            self.lu.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            stack,
            Default::default(),
        );
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..n {
            let d = self.lu[(i, i)].abs();
            lo = lo.min(d);
            hi = hi.max(d);
        }
        self.pivot_ratio = if hi > 0.0 { lo / hi } else { 0.0 };
        self.pivot_ratio > 1e-15
    }

    /// Solves `A x = b` in place (`b` has length n).
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        let n = self.n;
        let stack = MemStack::new(&mut self.buf);
        let perm = faer::perm::PermRef::new_checked(&self.perm, &self.perm_inv, n);
        let rhs = faer::MatMut::from_column_major_slice_mut(b, n, 1);
        solve::solve_in_place(
            self.lu.as_ref(),
            self.lu.as_ref(),
            perm,
            rhs,
            Par::Seq,
            stack,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves() {
        let n = 7;
        let mut lu = DenseLu::new(n);
        let a = Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                0.1
            } else {
                ((i * 3 + j * 5) % 7) as f64 - 3.0
            }
        });
        lu.matrix_mut().copy_from(&a);
        assert!(lu.factor());
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
        let mut b: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| a[(i, j)] * x[j]).sum())
            .collect();
        lu.solve_in_place(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "{b:?}");
        }
    }
}
