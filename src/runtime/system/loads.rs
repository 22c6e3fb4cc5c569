//! Work buffers and load collection of the geometric-stiffening part of
//! the residual (no dependence on the system): the interface loads of
//! joint reactions and applied loads, per stiffened body.

use crate::runtime::bodies::SimBody;
use crate::runtime::joints::Marker;
use crate::runtime::kinematics::V3;
use crate::runtime::stiffening::{add_global_wrench, marker_wrench};

/// Work buffers of one body (empty when it is not stiffened).
#[derive(Clone, Debug, Default)]
pub(crate) struct LoadBuffers {
    /// `F̄, T̄` per interface.
    pub iface: Vec<f64>,
    /// `p_j`.
    pub p: Vec<f64>,
    /// `(Σ p_j K̄_G^j) q_f`.
    pub y: Vec<f64>,
    /// `q_c p_j`.
    pub work: Vec<f64>,
}

impl LoadBuffers {
    pub(crate) fn fit(&mut self, b: &SimBody) {
        let (ni, nc, nm, nw) = match &b.stiffening {
            Some(s) => (6 * b.interfaces.len(), s.len(), b.nm(), s.work_len()),
            None => (0, 0, 0, 0),
        };
        if self.iface.len() != ni || self.p.len() != nc || self.y.len() != nm {
            *self = LoadBuffers {
                iface: vec![0.0; ni],
                p: vec![0.0; nc],
                y: vec![0.0; nm],
                work: vec![0.0; nw],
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

/// `∂(F̄, T̄)/∂λ_e` of one joint equation with gradient `jac_e` (first 7
/// body coordinates) at a marker at `local`: the wrench of `−jac_e`.
pub(super) fn wrench_of_row(q: &[f64], local: &V3, jac_e: &[f64]) -> [f64; 6] {
    let mut gen = [0.0; 7];
    for (g, j) in gen.iter_mut().zip(jac_e) {
        *g = -j;
    }
    let (f, t) = marker_wrench(q, local, &gen);
    [f.x, f.y, f.z, t.x, t.y, t.z]
}
