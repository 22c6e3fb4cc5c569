//! The geometric-stiffening part of the residual: per stiffened body, the
//! interface loads collected from joints and forces, the coefficients
//! `p_j` and the elastic force `(Σ_j p_j K̄_G^j) q_f`
//! ([`crate::runtime::stiffening`]).

use super::System;
use crate::runtime::bodies::SimBody;
use crate::runtime::joints::Marker;
use crate::runtime::kinematics::V3;
use crate::runtime::stiffening::{add_global_wrench, frame_loads, marker_wrench};

/// Work buffers of one body (empty when it is not stiffened).
#[derive(Clone, Debug, Default)]
pub(super) struct LoadBuffers {
    /// `F̄, T̄` per interface.
    pub iface: Vec<f64>,
    /// `p_j`.
    pub p: Vec<f64>,
    /// `(Σ p_j K̄_G^j) q_f`.
    pub y: Vec<f64>,
}

impl LoadBuffers {
    fn fit(&mut self, b: &SimBody) {
        let (ni, nc, nm) = match &b.stiffening {
            Some(s) => (6 * b.interfaces.len(), s.len(), b.nm()),
            None => (0, 0, 0),
        };
        if self.iface.len() != ni || self.p.len() != nc || self.y.len() != nm {
            *self = LoadBuffers {
                iface: vec![0.0; ni],
                p: vec![0.0; nc],
                y: vec![0.0; nm],
            };
        }
    }
}

/// The interface index of marker `m` when its body is stiffened.
pub(super) fn stiffened_interface(bodies: &[SimBody], m: &Marker) -> Option<(usize, usize)> {
    let bi = m.body?;
    let k = m.interface?;
    bodies[bi].stiffening.as_ref().map(|_| (bi, k))
}

/// Adds the reaction `−C_qᵀ λ` of a joint's equations `jac` (`ne` rows of
/// `n` body coordinates) on the marker at interface `k` of body `bi`
/// (evaluated at `local` in the body frame).
#[allow(clippy::too_many_arguments)]
pub(super) fn add_reaction_load(
    bodies: &[SimBody],
    loads: &mut [LoadBuffers],
    (bi, k): (usize, usize),
    local: &V3,
    q: &[f64],
    jac: &[f64],
    lambda: &[f64],
    n: usize,
) {
    let mut gen = [0.0; 7];
    for (e, l) in lambda.iter().enumerate() {
        for (g, j) in gen.iter_mut().zip(&jac[e * n..e * n + 7]) {
            *g -= j * l;
        }
    }
    let o = bodies[bi].offset;
    let (f, t) = marker_wrench(&q[o..o + 7], local, &gen);
    let iface = &mut loads[bi].iface;
    for c in 0..3 {
        iface[6 * k + c] += f[c];
        iface[6 * k + 3 + c] += t[c];
    }
}

/// Adds a global force `f` and torque `tq` at the marker at interface `k`
/// of body `bi`.
pub(super) fn add_applied_load(
    bodies: &[SimBody],
    loads: &mut [LoadBuffers],
    (bi, k): (usize, usize),
    q: &[f64],
    f: &V3,
    tq: &V3,
) {
    let o = bodies[bi].offset;
    add_global_wrench(&q[o..o + 7], k, f, tq, &mut loads[bi].iface);
}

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
            if st.apply(&l.p, &q[o + 7..o + n], &mut l.y) {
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
