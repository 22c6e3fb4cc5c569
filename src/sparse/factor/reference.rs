//! faer's own numeric factorisation and solve on faer's analysis of the
//! whole pattern ([`Pencil::with_faer_analysis`]): the references of the
//! tests of the tree-parallel ones.

use super::{Factor, FactorKind, Pencil, Union};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{MatMut, Par, Side};

impl Pencil {
    /// faer's own (sequential over supernodes) numeric factorisation, the
    /// reference of the tests.
    pub(crate) fn faer_factor(&self, sigma: f64, kind: FactorKind) -> Option<Vec<f64>> {
        use faer::dyn_stack::{MemBuffer, MemStack};
        let Union {
            col_ptr,
            row_idx,
            k_val,
            m_val,
        } = &self.original;
        let n = col_ptr.len() - 1;
        let a_val: Vec<f64> = k_val
            .iter()
            .zip(m_val)
            .map(|(&k, &m)| k - sigma * m)
            .collect();
        let a = SparseColMatRef::new(
            unsafe { SymbolicSparseColMatRef::new_unchecked(n, n, col_ptr, None, row_idx) },
            &a_val,
        );
        let symbolic = self.faer.as_ref().expect("built by with_faer_analysis");
        let mut values = vec![0.0f64; symbolic.len_val()];
        let par = Par::Seq;
        let ok = match kind {
            FactorKind::Llt => {
                let req = symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default());
                let mut mem = MemBuffer::new(req);
                symbolic
                    .factorize_numeric_llt(
                        &mut values,
                        a,
                        Side::Lower,
                        faer::linalg::cholesky::llt::factor::LltRegularization::default(),
                        par,
                        MemStack::new(&mut mem),
                        Default::default(),
                    )
                    .is_ok()
            }
            FactorKind::Ldlt => {
                let req = symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default());
                let mut mem = MemBuffer::new(req);
                symbolic
                    .factorize_numeric_ldlt(
                        &mut values,
                        a,
                        Side::Lower,
                        faer::linalg::cholesky::ldlt::factor::LdltRegularization::default(),
                        par,
                        MemStack::new(&mut mem),
                        Default::default(),
                    )
                    .is_ok()
            }
        };
        ok.then_some(values)
    }
}

impl Factor<'_> {
    /// faer's solve with this factor (the reference of the tests).
    pub(crate) fn faer_solve_in_place(&self, x: MatMut<'_, f64>) {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::sparse::linalg::cholesky::{LdltRef, LltRef};
        use faer::Conj;
        let symbolic = self
            .pencil
            .faer
            .as_ref()
            .expect("built by with_faer_analysis");
        let req = symbolic.solve_in_place_scratch::<f64>(x.ncols(), Par::Seq);
        let mut mem = MemBuffer::new(req);
        let stack = MemStack::new(&mut mem);
        match self.kind {
            FactorKind::Llt => LltRef::new(symbolic, &self.values).solve_in_place_with_conj(
                Conj::No,
                x,
                Par::Seq,
                stack,
            ),
            FactorKind::Ldlt => LdltRef::new(symbolic, &self.values).solve_in_place_with_conj(
                Conj::No,
                x,
                Par::Seq,
                stack,
            ),
        }
    }
}
