//! Consistent initial conditions: positions and velocities projected onto
//! the constraints, accelerations and multipliers from the saddle-point
//! system `[M C_qᵀ; C_q 0] [q̈; λ] = [Q; γ]`.

use super::{max_abs, Integrator, SimError};
use faer::reborrow::ReborrowMut;

impl Integrator {
    pub(super) fn weighted(&self, dq: &[f64]) -> f64 {
        dq.iter().zip(&self.scales).fold(0.0f64, |m, (d, s)| {
            if d.is_nan() {
                f64::INFINITY
            } else {
                m.max((d / s).abs())
            }
        })
    }

    /// Fills the saddle-point matrix `[W C_qᵀ; C_q 0]` with `W = M(q)` or
    /// the diagonal `1/scale²`, at the current constraint Jacobian.
    fn saddle(&mut self, mass: bool) -> bool {
        let nq = self.sys.nq();
        let nc = self.sys.nc();
        let q = self.state.q.clone();
        let mut m = self.lu.matrix_mut();
        m.fill(0.0);
        if mass {
            self.sys
                .add_mass_matrix(&q, 1.0, m.rb_mut().submatrix_mut(0, 0, nq, nq));
        } else {
            // Least weighted change; modal coordinates cost 10⁶ times more,
            // so that the rigid-body coordinates take up the correction.
            for b in &self.sys.bodies {
                for j in b.offset..b.offset + b.nq() {
                    let w = if j >= b.offset + 7 { 1e6 } else { 1.0 };
                    m[(j, j)] = w / (self.scales[j] * self.scales[j]);
                }
            }
        }
        for i in 0..nc {
            for j in 0..nq {
                m[(nq + i, j)] = self.cq[(i, j)];
                m[(j, nq + i)] = self.cq[(i, j)];
            }
        }
        self.lu.factor()
    }

    fn eval_constraints(&mut self, t: f64) {
        let nq = self.sys.nq();
        let z = vec![0.0; nq];
        let lam = vec![0.0; self.sys.nc()];
        let q = std::mem::take(&mut self.state.q);
        self.sys.residual(
            t,
            &q,
            &z,
            &z,
            &lam,
            false,
            &mut self.r,
            Some(&mut self.c),
            Some(self.cq.as_mut()),
        );
        self.state.q = q;
    }

    pub(super) fn initialise(&mut self) -> Result<(), SimError> {
        let nq = self.sys.nq();
        let nc = self.sys.nc();
        let t = self.state.t;
        // Positions: Gauss-Newton with the least weighted correction.
        let mut total = vec![0.0; nq];
        for iter in 0..=30 {
            self.eval_constraints(t);
            if max_abs(&self.c) <= 1e-13 {
                break;
            }
            if iter == 30 {
                return Err(SimError::Initial(format!("the joints cannot all be satisfied (largest residual {:.3e} after 30 iterations)", max_abs(&self.c))));
            }
            if !self.saddle(false) {
                return Err(SimError::Initial(format!("singular constraint Jacobian (relative pivot {:.2e}): redundant or conflicting joints", self.lu.pivot_ratio)));
            }
            self.rhs[..nq].fill(0.0);
            for i in 0..nc {
                self.rhs[nq + i] = -self.c[i];
            }
            self.lu.solve_in_place(&mut self.rhs);
            for j in 0..nq {
                self.state.q[j] += self.rhs[j];
                total[j] += self.rhs[j];
            }
        }
        self.initial_correction.0 = self.weighted(&total);
        // Velocities: C_q Δv = −(C_q v + C_t) in the kinetic-energy metric.
        self.eval_constraints(t);
        let dt = 1e-6 * self.opts.step.max(1e-3);
        let ct = {
            let q = self.state.q.clone();
            let cp = self.sys.constraints(t + dt, &q);
            let cm = self.sys.constraints(t - dt, &q);
            cp.iter()
                .zip(&cm)
                .map(|(a, b)| (a - b) / (2.0 * dt))
                .collect::<Vec<_>>()
        };
        let mut err = vec![0.0; nc];
        for i in 0..nc {
            err[i] = ct[i]
                + (0..nq)
                    .map(|j| self.cq[(i, j)] * self.state.v[j])
                    .sum::<f64>();
        }
        if max_abs(&err) > 0.0 {
            if !self.saddle(true) && !self.saddle(false) {
                return Err(SimError::Initial("singular velocity projection".into()));
            }
            self.rhs[..nq].fill(0.0);
            for i in 0..nc {
                self.rhs[nq + i] = -err[i];
            }
            self.lu.solve_in_place(&mut self.rhs);
            let dv = self.rhs[..nq].to_vec();
            for j in 0..nq {
                self.state.v[j] += dv[j];
            }
            let hscale = self.opts.step.max(1e-300);
            self.initial_correction.1 = self.weighted(&dv) * hscale;
        }
        // Accelerations: [M C_qᵀ; C_q 0] [q̈; λ] = [Q; −d²C/dε²(q + εq̇, t + ε)].
        let vmax = self.weighted(&self.state.v.clone()).max(1e-12);
        let eps = (1e-4 / vmax).min(1e-4);
        let gam = {
            let (q, v) = (self.state.q.clone(), self.state.v.clone());
            let shift = |s: f64| q.iter().zip(&v).map(|(a, b)| a + s * b).collect::<Vec<_>>();
            let cp = self.sys.constraints(t + eps, &shift(eps));
            let cm = self.sys.constraints(t - eps, &shift(-eps));
            let c0 = self.sys.constraints(t, &q);
            (0..nc)
                .map(|i| -(cp[i] - 2.0 * c0[i] + cm[i]) / (eps * eps))
                .collect::<Vec<_>>()
        };
        let z = vec![0.0; nq];
        let lam = vec![0.0; nc];
        let (q, v) = (self.state.q.clone(), self.state.v.clone());
        self.sys.residual(
            t,
            &q,
            &v,
            &z,
            &lam,
            true,
            &mut self.r,
            Some(&mut self.c),
            Some(self.cq.as_mut()),
        );
        if !self.saddle(true) {
            return Err(SimError::Initial(format!("singular mass-constraint matrix (relative pivot {:.2e}): redundant joints or a massless body", self.lu.pivot_ratio)));
        }
        for j in 0..nq {
            self.rhs[j] = -self.r[j];
        }
        self.rhs[nq..].copy_from_slice(&gam);
        self.lu.solve_in_place(&mut self.rhs);
        self.state.qdd.copy_from_slice(&self.rhs[..nq]);
        self.state.lambda.copy_from_slice(&self.rhs[nq..]);
        self.stiffened_accelerations(t);
        self.acc.copy_from_slice(&self.state.qdd);
        self.have_matrix = false;
        Ok(())
    }

    /// With stiffened bodies, the stiffening forces depend on `q̈` and `λ`
    /// (frame accelerations, joint reactions): a few fixed-point passes of
    /// `[M C_qᵀ; C_q 0] [Δq̈; Δλ] = [−r(q̈, λ); 0]` on the factored saddle
    /// matrix make them consistent (each pass contracts by the ratio of the
    /// stiffening to the inertia, a strain-sized number).
    fn stiffened_accelerations(&mut self, t: f64) {
        if self.sys.bodies.iter().all(|b| b.stiffening.is_none()) {
            return;
        }
        let nq = self.sys.nq();
        let (q, v) = (self.state.q.clone(), self.state.v.clone());
        let mut reference = 0.0f64;
        for _ in 0..20 {
            let (a, lam) = (self.state.qdd.clone(), self.state.lambda.clone());
            self.sys
                .residual(t, &q, &v, &a, &lam, true, &mut self.r, None, None);
            for j in 0..nq {
                self.rhs[j] = -self.r[j];
            }
            self.rhs[nq..].fill(0.0);
            self.lu.solve_in_place(&mut self.rhs);
            let mut change = 0.0f64;
            for j in 0..nq {
                self.state.qdd[j] += self.rhs[j];
                change = change.max((self.rhs[j] / self.scales[j]).abs());
            }
            for (l, d) in self.state.lambda.iter_mut().zip(&self.rhs[nq..]) {
                *l += d;
            }
            // Relative to the accelerations, or (at rest) to the first
            // correction, the size of the stiffening's effect.
            reference = reference.max(self.weighted_acc()).max(change);
            if !(change > 1e-12 * reference) {
                break;
            }
        }
    }

    fn weighted_acc(&self) -> f64 {
        self.state
            .qdd
            .iter()
            .zip(&self.scales)
            .fold(0.0f64, |m, (a, s)| m.max((a / s).abs()))
    }
}
