//! Applied forces (TR05 eqs. 18–20): point forces and torques at markers
//! and linear spring-dampers between two markers. Gravity and the elastic
//! and damping forces `K_ff q_f + D_ff q̇_f` are per body (see `system`).
//!
//! A force `F` (global) and torque `T` at a marker with position Jacobian
//! `∂p/∂q = [I, −A ũ_P Ḡ, A Φ_t]` and rotation Jacobian `[0, A Ḡ, A Φ_r]`
//! give, from `δW = Fᵀδp + Tᵀδφ` (eq. 20 plus its rotational analogue),
//!
//! ```text
//! Q_R = F,   Q_θ = Ḡᵀ ũ_P Aᵀ F + Ḡᵀ Aᵀ T,   Q_f = Φ_tᵀ Aᵀ F + Φ_rᵀ Aᵀ T.
//! ```
//!
//! A spring-damper with `d = p_a − p_b`, `l = |d|`, `n = d / l`,
//! `l̇ = n · (ṗ_a − ṗ_b)` pulls with `f = k (l − l₀) + c l̇`: `−f n` on `a`,
//! `+f n` on `b`; its potential is `½ k (l − l₀)²`.

use super::joints::{Marker, MarkerEval};
use super::kinematics::V3;
use super::timefn::VecFn;

/// An applied force element.
#[derive(Clone, Debug)]
pub enum Force {
    /// Force and/or torque at a marker.
    Point {
        /// Name.
        name: String,
        /// Where it acts.
        marker: Marker,
        /// Force \[N\].
        force: Option<VecFn>,
        /// Torque \[N m\].
        torque: Option<VecFn>,
        /// Components in the marker's body frame (rotating with the body)
        /// instead of global axes.
        follower: bool,
    },
    /// Linear spring-damper between two markers.
    SpringDamper {
        /// Name.
        name: String,
        /// First end.
        a: Marker,
        /// Second end.
        b: Marker,
        /// Stiffness k \[N/m\].
        stiffness: f64,
        /// Damping c \[N s/m\].
        damping: f64,
        /// Free length l₀ \[m\].
        length: f64,
    },
}

impl Force {
    /// Name.
    pub fn name(&self) -> &str {
        match self {
            Force::Point { name, .. } | Force::SpringDamper { name, .. } => name,
        }
    }

    /// Markers (one or two).
    pub fn markers(&self) -> (&Marker, Option<&Marker>) {
        match self {
            Force::Point { marker, .. } => (marker, None),
            Force::SpringDamper { a, b, .. } => (a, Some(b)),
        }
    }
}

/// Adds `∂pᵀ F + ∂φᵀ T` of a marker into `out` (the marker's body coordinates).
pub(crate) fn add_marker_load(e: &MarkerEval, f: &V3, tq: &V3, out: &mut [f64]) {
    for j in 0..e.dp.len() {
        out[j] += e.dp[j].dot(f) + e.drot[j].dot(tq);
    }
}

/// Point load: global force and torque at time `t`.
pub(crate) fn point_load(
    force: &Option<VecFn>,
    torque: &Option<VecFn>,
    follower: bool,
    body_rot: &super::kinematics::M3,
    t: f64,
) -> (V3, V3) {
    let mut f = force.as_ref().map_or(V3::zeros(), |v| v.value(t));
    let mut tq = torque.as_ref().map_or(V3::zeros(), |v| v.value(t));
    if follower {
        f = body_rot * f;
        tq = body_rot * tq;
    }
    (f, tq)
}

/// Spring-damper: tension `f`, unit direction `n` (from b to a) and potential.
pub(crate) fn spring(ea: &MarkerEval, eb: &MarkerEval, k: f64, c: f64, l0: f64) -> (f64, V3, f64) {
    let d = ea.p - eb.p;
    let l = d.norm();
    if l == 0.0 {
        return (0.0, V3::zeros(), 0.5 * k * l0 * l0);
    }
    let n = d / l;
    let ld = n.dot(&(ea.vel - eb.vel));
    (k * (l - l0) + c * ld, n, 0.5 * k * (l - l0) * (l - l0))
}
