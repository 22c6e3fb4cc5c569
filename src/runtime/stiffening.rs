//! Geometric stiffening of a flexible body at run time (DESIGN.md
//! "Geometric stiffening and stresses"; the unit load cases are those of
//! [`crate::body::LoadCase`]).
//!
//! The elastic forces of a stiffened body are
//!
//! ```text
//! K_eff q_f = (K_ff + Σ_j p_j K̄_G^j) q_f
//! ```
//!
//! with `p_j` the current loads in body axes, the coefficients of the unit
//! load cases:
//!
//! | case | `p_j` |
//! |---|---|
//! | acceleration x, y, z | `Aᵀ (R̈ − g)` (frame origin acceleration minus gravity) |
//! | angular acceleration x, y, z | `ω̄̇ = Ḡ θ̈` (`Ḡ̇ θ̇ = 0`) |
//! | centrifugal `ω_i ω_j` (`i ≤ j`) | `ω̄_i ω̄_j`, `ω̄ = Ḡ θ̇` |
//! | interface force / moment | `F̄`, `T̄` acting on the body at the master |
//!
//! The interface loads are those of the markers at an interface master
//! node: applied point loads and spring-dampers, and joint reactions. A
//! joint's generalised reaction on the body is `Q = −C_qᵀ λ` (physical λ).
//! With `∂p/∂q = [I, −A ũ Ḡ, A Φ_t]` and `δφ = [0, A Ḡ, A Φ_r] δq`, a force `F`
//! and moment `T` at the marker give `Q_R = F`, `Q_θ = Ḡᵀ (ū × F̄ + T̄)`
//! (eq. 20), so that, with `Ḡ Ḡᵀ = 4 |θ|² I`,
//!
//! ```text
//! F̄ = Aᵀ Q_R,      T̄ = Ḡ Q_θ / (4 |θ|²) − ū × F̄
//! ```
//!
//! for any joint type (moment about the master node's current position ū).
//! Loads at markers that are not interfaces (points fixed in the body
//! frame) do not enter: their stress is not represented by the load cases,
//! only interface loads are.

use super::kinematics::{g_bar, rotation, Quat, V3};
use crate::body::{Interface, LoadCase, Stiffening};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// A load case resolved for one body: what its coefficient `p_j` is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoadKind {
    /// `(Aᵀ (R̈ − g))_axis`.
    Acceleration(usize),
    /// `ω̄̇_axis`.
    AngularAcceleration(usize),
    /// `ω̄_i ω̄_j`.
    Centrifugal(usize, usize),
    /// Force (`dof` 0–2) or moment (3–5) at the body's interface `index`.
    Interface {
        /// Interface index in the body's list.
        index: usize,
        /// Master DOF.
        dof: usize,
    },
}

/// The geometric stiffness of one body's load cases, resolved against its
/// interfaces, in the layout the residual uses.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyStiffening {
    /// The cases, in the body file's order.
    pub kinds: Vec<LoadKind>,
    /// The `K̄_G^j` side by side as a row-major `m × (n·m)` matrix `G`
    /// (entry `(r, c·n + j)` is `K̄_G^j[r, c]`), so that each row is one
    /// contiguous dot product with `s_(c·n + j) = q_c p_j`.
    stack: Vec<f64>,
    nm: usize,
}

impl BodyStiffening {
    /// Resolves `st` for a body with `nm` modes and these interfaces: every
    /// matrix must be `nm × nm` and finite, every interface case name one
    /// of the interfaces.
    pub fn resolve(st: &Stiffening, interfaces: &[Interface], nm: usize) -> Result<Self, String> {
        let n = st.cases.len();
        let rows = n * nm;
        let mut stack = vec![0.0; rows * nm];
        let mut kinds = Vec::with_capacity(n);
        for (j, case) in st.cases.iter().enumerate() {
            let name = case.load.name();
            let mat = &case.matrix;
            if mat.nrows() != nm || mat.ncols() != nm {
                return Err(format!(
                    "stiffening case {name} is {}×{}, expected {nm}×{nm} (one row and column per mode)",
                    mat.nrows(),
                    mat.ncols()
                ));
            }
            kinds.push(match &case.load {
                LoadCase::Acceleration { axis } => LoadKind::Acceleration(*axis as usize),
                LoadCase::AngularAcceleration { axis } => {
                    LoadKind::AngularAcceleration(*axis as usize)
                }
                LoadCase::Centrifugal { i, j } => LoadKind::Centrifugal(*i as usize, *j as usize),
                LoadCase::Interface { interface, dof } => LoadKind::Interface {
                    index: interfaces
                        .iter()
                        .position(|i| &i.name == interface)
                        .ok_or_else(|| {
                            format!(
                                "stiffening case {name}: the body has no interface \"{interface}\""
                            )
                        })?,
                    dof: *dof as usize,
                },
            });
            for c in 0..nm {
                for r in 0..nm {
                    let v = mat[(r, c)];
                    if !v.is_finite() {
                        return Err(format!("stiffening case {name}: entry ({r}, {c}) is {v}"));
                    }
                    stack[r * rows + c * n + j] = v;
                }
            }
        }
        Ok(BodyStiffening { kinds, stack, nm })
    }

    /// Number of load cases.
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    /// True when there is no case.
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// Entry `(r, c)` of `K̄_G^j`.
    pub fn entry(&self, j: usize, r: usize, c: usize) -> f64 {
        let n = self.kinds.len();
        self.stack[r * n * self.nm + c * n + j]
    }

    /// The coefficients `p` (one per case) from the frame acceleration minus
    /// gravity `acc`, the angular acceleration `alpha` and velocity `omega`
    /// (all body axes) and the interface loads `iface` (6 per interface:
    /// `F̄`, `T̄`).
    pub fn coefficients(&self, acc: &V3, alpha: &V3, omega: &V3, iface: &[f64], p: &mut [f64]) {
        for (pj, k) in p.iter_mut().zip(&self.kinds) {
            *pj = match *k {
                LoadKind::Acceleration(a) => acc[a],
                LoadKind::AngularAcceleration(a) => alpha[a],
                LoadKind::Centrifugal(i, j) => omega[i] * omega[j],
                LoadKind::Interface { index, dof } => iface[6 * index + dof],
            };
        }
    }

    /// `y = (Σ_j p_j K̄_G^j) q_f`; false (and `y` untouched) when every
    /// `p_j` or every `q_f` is zero, so that a body without loads is
    /// computed exactly as without stiffening. One matrix-vector product
    /// of the `m × (n·m)` stack with `s_(c·n + j) = q_c p_j` (`work`,
    /// length n·m).
    pub fn apply(&self, p: &[f64], qf: &[f64], work: &mut [f64], y: &mut [f64]) -> bool {
        if p.iter().all(|x| *x == 0.0) || qf.iter().all(|x| *x == 0.0) {
            return false;
        }
        let (n, m) = (self.kinds.len(), self.nm);
        for (c, qc) in qf.iter().enumerate() {
            for (s, pj) in work[c * n..(c + 1) * n].iter_mut().zip(p) {
                *s = qc * pj;
            }
        }
        let gt = MatRef::from_column_major_slice(&self.stack, n * m, m);
        let s = MatRef::from_column_major_slice(&work[..n * m], n * m, 1);
        let out = MatMut::from_column_major_slice_mut(y, m, 1);
        matmul(out, Accum::Replace, gt.transpose(), s, 1.0, Par::Seq);
        true
    }

    /// Length of the `work` buffer of [`BodyStiffening::apply`].
    pub fn work_len(&self) -> usize {
        self.kinds.len() * self.nm
    }

    /// `Σ_j p_j K̄_G^j` (m × m, column-major), e.g. for a linearisation.
    pub fn combined(&self, p: &[f64]) -> Vec<f64> {
        let m = self.nm;
        let mut out = vec![0.0; m * m];
        let mut e = vec![0.0; m];
        let mut work = vec![0.0; self.work_len()];
        for c in 0..m {
            e.fill(0.0);
            e[c] = 1.0;
            if !self.apply(p, &e, &mut work, &mut out[c * m..(c + 1) * m]) {
                out[c * m..(c + 1) * m].fill(0.0);
            }
        }
        out
    }
}

/// The rigid-motion coefficients of a body with coordinates `q`,
/// velocities `v`, accelerations `a` (`[R, θ, q_f]`) under gravity `g`:
/// `(Aᵀ (R̈ − g), ω̄̇, ω̄)`.
pub(crate) fn frame_loads(q: &[f64], v: &[f64], a: &[f64], g: &V3) -> (V3, V3, V3) {
    let theta = Quat::new(q[3], q[4], q[5], q[6]);
    let rot = rotation(&theta);
    let gb = g_bar(&theta);
    let acc = rot.transpose() * (V3::new(a[0], a[1], a[2]) - g);
    let alpha = gb * Quat::new(a[3], a[4], a[5], a[6]);
    let omega = gb * Quat::new(v[3], v[4], v[5], v[6]);
    (acc, alpha, omega)
}

/// Force and moment about the marker (body axes) of the generalised force
/// `gen` (`[Q_R, Q_θ]`, 7 values) acting at a marker at `local` on a body
/// with Euler parameters `q[3..7]` (module documentation).
pub(crate) fn marker_wrench(q: &[f64], local: &V3, gen: &[f64]) -> (V3, V3) {
    let theta = Quat::new(q[3], q[4], q[5], q[6]);
    let f = rotation(&theta).transpose() * V3::new(gen[0], gen[1], gen[2]);
    let qt = Quat::new(gen[3], gen[4], gen[5], gen[6]);
    let t = g_bar(&theta) * qt / (4.0 * theta.norm_squared()) - local.cross(&f);
    (f, t)
}

/// Adds a global force `f` and torque `tq` at a marker into the interface
/// loads `iface` (6 per interface) of a body with Euler parameters `q[3..7]`.
pub(crate) fn add_global_wrench(q: &[f64], index: usize, f: &V3, tq: &V3, iface: &mut [f64]) {
    let at = rotation(&Quat::new(q[3], q[4], q[5], q[6])).transpose();
    let (fb, tb) = (at * f, at * tq);
    for k in 0..3 {
        iface[6 * index + k] += fb[k];
        iface[6 * index + 3 + k] += tb[k];
    }
}

impl BodyStiffening {
    /// `y = K̄_G^j q_f` of case `j` alone.
    pub fn case_times(&self, j: usize, qf: &[f64], y: &mut [f64]) {
        for (r, yr) in y.iter_mut().enumerate() {
            *yr = qf
                .iter()
                .enumerate()
                .map(|(c, qc)| self.entry(j, r, c) * qc)
                .sum();
        }
    }
}
