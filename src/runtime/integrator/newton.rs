//! The Newton matrix of the scaled index-3 system (module docs of
//! [`super`]): analytic `M`, `K`, `D` and `C_q`, finite differences of the
//! rest in `q` and `q̇`, and the analytic derivatives of the stiffening
//! forces with respect to `q̈` and `λ` (which the differences do not see).

use super::{Integrator, SimError, State};
use faer::reborrow::ReborrowMut;

impl Integrator {
    /// Builds and factors the Newton matrix at the current iterate
    /// (`q`, `v`, `qdd`, `lambda` of `trial`).
    pub(super) fn build_matrix(&mut self, t: f64, trial: &mut State) -> Result<(), SimError> {
        let nq = self.sys.nq();
        let nc = self.sys.nc();
        let (bh2, bp, gp) = self.coefficients();
        self.stats.jacobians += 1;
        self.sys.residual(
            t,
            &trial.q,
            &trial.v,
            &trial.qdd,
            &trial.lambda,
            false,
            &mut self.r0,
            Some(&mut self.c),
            Some(self.cq.as_mut()),
        );
        {
            let mut m = self.lu.matrix_mut();
            m.fill(0.0);
            self.sys
                .add_mass_matrix(&trial.q, bh2 * bp, m.rb_mut().submatrix_mut(0, 0, nq, nq));
            self.sys
                .add_linear_tangent(bh2, bh2 * gp, m.rb_mut().submatrix_mut(0, 0, nq, nq));
            if self.opts.stiffening_tangent {
                self.sys
                    .add_stiffening_tangent(t, &trial.q, &trial.v, bh2 * bp, m.rb_mut());
            }
            for j in 0..nq {
                let e = 1e-7 * self.scales[j].max(trial.q[j].abs());
                let (q0, v0) = (trial.q[j], trial.v[j]);
                trial.q[j] = q0 + e;
                trial.v[j] = v0 + gp * e;
                self.sys.residual(
                    t,
                    &trial.q,
                    &trial.v,
                    &trial.qdd,
                    &trial.lambda,
                    false,
                    &mut self.rfd,
                    None,
                    None,
                );
                trial.q[j] = q0;
                trial.v[j] = v0;
                for i in 0..nq {
                    let d = self.rfd[i] - self.r0[i];
                    if d != 0.0 {
                        m[(i, j)] += bh2 * d / e;
                    }
                }
            }
            for i in 0..nc {
                for j in 0..nq {
                    m[(nq + i, j)] = self.cq[(i, j)];
                    m[(j, nq + i)] = self.cq[(i, j)];
                }
            }
        }
        let ok = self.lu.factor();
        self.have_matrix = ok;
        if ok {
            Ok(())
        } else {
            Err(SimError::Singular {
                t,
                pivot_ratio: self.lu.pivot_ratio,
            })
        }
    }

    /// Builds the matrix with the multipliers of `trial` unscaled for the
    /// finite differences of `C_qᵀλ`.
    pub(super) fn build_scaled(&mut self, t: f64, trial: &mut State) -> Result<(), SimError> {
        let (bh2, _, _) = self.coefficients();
        let saved = trial.lambda.clone();
        trial.lambda.iter_mut().for_each(|l| *l /= bh2);
        let r = self.build_matrix(t, trial);
        trial.lambda = saved;
        r
    }
}
