//! The geometric-stiffening part of the residual: per stiffened body, the
//! interface loads collected from joints and forces, the coefficients
//! `p_j` and the elastic force `(Σ_j p_j K̄_G^j) q_f`
//! ([`crate::runtime::stiffening`]).

use super::loads::{stiffened_interface, wrench_of_row, LoadBuffers};
use super::System;
use crate::runtime::kinematics::{g_bar, rotation, Quat};
use crate::runtime::stiffening::{frame_loads, LoadKind};
use faer::MatMut;

impl System {
    /// Sizes the buffers to the bodies (allocates only when a body's
    /// stiffening changed) and clears the interface loads; true when some
    /// body is stiffened.
    pub(super) fn start_stiffening(&mut self) -> bool {
        self.loads
            .resize_with(self.bodies.len(), LoadBuffers::default);
        let mut any = false;
        for (b, l) in self.bodies.iter().zip(self.loads.iter_mut()) {
            l.fit(b);
            l.iface.fill(0.0);
            any |= b.stiffening.is_some();
        }
        any
    }

    /// Adds `(Σ_j p_j K̄_G^j) q_f` of every stiffened body to its elastic
    /// rows of `r` (and the magnitudes to `absr`).
    pub(super) fn add_stiffening(&mut self, q: &[f64], v: &[f64], a: &[f64], r: &mut [f64]) {
        let g = self.gravity;
        for (b, l) in self.bodies.iter().zip(self.loads.iter_mut()) {
            let Some(st) = &b.stiffening else { continue };
            let (o, n) = (b.offset, b.nq());
            let (acc, alpha, omega) = frame_loads(&q[o..o + n], &v[o..o + n], &a[o..o + n], &g);
            st.coefficients(&acc, &alpha, &omega, &l.iface, &mut l.p);
            if st.apply(&l.p, &q[o + 7..o + n], &mut l.work, &mut l.y) {
                for (k, y) in l.y.iter().enumerate() {
                    r[o + 7 + k] += y;
                    self.absr[o + 7 + k] += y.abs();
                }
            }
        }
    }

    /// The load coefficients `p_j` of every body (empty for bodies without
    /// stiffening) at this state, physical multipliers `lambda`.
    pub fn stiffening_loads(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
    ) -> Vec<Vec<f64>> {
        let mut r = vec![0.0; self.nq()];
        self.residual(t, q, v, a, lambda, true, &mut r, None, None);
        self.loads.iter().map(|l| l.p.clone()).collect()
    }
}

impl System {
    /// Adds the derivatives of the stiffening forces that the finite
    /// differences in `q` and `q̇` do not see: `acc_scale · ∂/∂q̈` (frame
    /// and angular accelerations, into the body's R and θ columns of the
    /// leading nq × nq block) and `∂/∂λ` (joint reactions at interfaces,
    /// into the columns `nq + row` of the constraint equations).
    pub fn add_stiffening_tangent(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        acc_scale: f64,
        mut out: MatMut<'_, f64>,
    ) {
        if self.bodies.iter().all(|b| b.stiffening.is_none()) {
            return;
        }
        let nq = self.nq();
        // y_j = K̄_G^j q_f of every case of every stiffened body.
        let mut ys: Vec<Vec<f64>> = Vec::with_capacity(self.bodies.len());
        for b in &self.bodies {
            let Some(st) = &b.stiffening else {
                ys.push(Vec::new());
                continue;
            };
            let (o, nm) = (b.offset, b.nm());
            let mut y = vec![0.0; st.len() * nm];
            for j in 0..st.len() {
                st.case_times(j, &q[o + 7..o + 7 + nm], &mut y[j * nm..(j + 1) * nm]);
            }
            let theta = Quat::new(q[o + 3], q[o + 4], q[o + 5], q[o + 6]);
            let (a, gb) = (rotation(&theta), g_bar(&theta));
            for (j, kind) in st.kinds.iter().enumerate() {
                // ∂p/∂R̈_k = A_k,axis; ∂p/∂θ̈_i = Ḡ_axis,i.
                let (cols, coef): (std::ops::Range<usize>, Vec<f64>) = match *kind {
                    LoadKind::Acceleration(ax) => (0..3, (0..3).map(|k| a[(k, ax)]).collect()),
                    LoadKind::AngularAcceleration(ax) => {
                        (3..7, (0..4).map(|i| gb[(ax, i)]).collect())
                    }
                    _ => continue,
                };
                for (c, w) in cols.zip(coef) {
                    for r in 0..nm {
                        out[(o + 7 + r, o + c)] += acc_scale * w * y[j * nm + r];
                    }
                }
            }
            ys.push(y);
        }
        let mut row = self.bodies.len();
        for j in &self.joints {
            let ne = j.kind.equations();
            Self::eval_marker(&self.bodies, &j.a, q, v, &mut self.ea);
            Self::eval_marker(&self.bodies, &j.b, q, v, &mut self.eb);
            let (na, nb) = (self.ea.dp.len(), self.eb.dp.len());
            j.evaluate(
                &self.ea,
                &self.eb,
                t,
                &mut self.vals,
                &mut self.ja,
                &mut self.jb,
            );
            for (m, e, jac, n) in [
                (&j.a, &self.ea, &self.ja, na),
                (&j.b, &self.eb, &self.jb, nb),
            ] {
                let Some((bi, k)) = stiffened_interface(&self.bodies, m) else {
                    continue;
                };
                let b = &self.bodies[bi];
                let (o, nm) = (b.offset, b.nm());
                let Some(st) = &b.stiffening else { continue };
                for eq in 0..ne {
                    let w = wrench_of_row(&q[o..o + 7], &e.local, &jac[eq * n..eq * n + 7]);
                    for (jc, kind) in st.kinds.iter().enumerate() {
                        let LoadKind::Interface { index, dof } = *kind else {
                            continue;
                        };
                        if index != k || w[dof] == 0.0 {
                            continue;
                        }
                        for r in 0..nm {
                            out[(o + 7 + r, nq + row + eq)] += w[dof] * ys[bi][jc * nm + r];
                        }
                    }
                }
            }
            row += ne;
        }
    }
}
