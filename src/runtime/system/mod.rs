//! A multibody system: bodies, joints and forces, and the equations of
//! motion of eq. (21) with the constraints of eq. (9):
//!
//! ```text
//! M(q) q̈ + D q̇ + K q + C_qᵀ λ = Q_a + Q_v,     C(q, t) = 0
//! ```
//!
//! assembled as the residual `r = M q̈ − Q_v − Q_g − Q_a + K q + D q̇ + C_qᵀ λ`.
//! Every body contributes its Euler-parameter normalisation `θᵀθ − 1 = 0`
//! (first `n_bodies` constraint rows), then each joint its equations.

use super::bodies::{BodyInit, SimBody};
use super::forces::{add_marker_load, point_load, spring, Force};
use super::inertia::InertiaAt;
use super::joints::{Joint, Marker, MarkerEval};
use super::kinematics::{rotation, theta_dot_from_omega, Quat, V3};
use faer::MatMut;

mod energies;
mod loads;
mod measures;
mod stiffen;
pub use energies::Energies;
use loads::{add_applied_load, add_reaction_load, stiffened_interface, LoadBuffers};

/// A system of bodies, joints and forces.
#[derive(Clone, Debug)]
pub struct System {
    /// Bodies; body `i` owns coordinates `offset..offset + 7 + m`.
    pub bodies: Vec<SimBody>,
    /// Joints.
    pub joints: Vec<Joint>,
    /// Applied forces.
    pub forces: Vec<Force>,
    /// Gravity \[m/s²\].
    pub gravity: V3,
    nq: usize,
    ws: Vec<InertiaAt>,
    ea: MarkerEval,
    eb: MarkerEval,
    vals: Vec<f64>,
    ja: Vec<f64>,
    jb: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
    loads: Vec<LoadBuffers>,
    /// Per coordinate, the sum of the magnitudes of the terms of the last
    /// residual (a scale for convergence tests).
    pub(crate) absr: Vec<f64>,
}

impl System {
    /// An empty system with gravity `g`.
    pub fn new(gravity: [f64; 3]) -> Self {
        System {
            bodies: Vec::new(),
            joints: Vec::new(),
            forces: Vec::new(),
            gravity: V3::from(gravity),
            nq: 0,
            ws: Vec::new(),
            ea: MarkerEval::default(),
            eb: MarkerEval::default(),
            vals: vec![0.0; 6],
            ja: Vec::new(),
            jb: Vec::new(),
            tmp: Vec::new(),
            tmp2: Vec::new(),
            loads: Vec::new(),
            absr: Vec::new(),
        }
    }

    /// Adds a body and returns its index.
    pub fn add_body(&mut self, mut b: SimBody) -> usize {
        b.offset = self.nq;
        self.nq += b.nq();
        self.absr.resize(self.nq, 0.0);
        self.ws.push(b.inertia.workspace());
        let n = b.nq();
        if self.tmp.len() < n {
            self.tmp.resize(n, 0.0);
            self.tmp2.resize(n, 0.0);
            self.ja.resize(6 * n, 0.0);
            self.jb.resize(6 * n, 0.0);
        }
        self.bodies.push(b);
        self.bodies.len() - 1
    }

    /// Index of the body called `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    fn check_marker(&self, m: &Marker) -> Result<(), String> {
        if let Some(b) = m.body {
            let body = self.bodies.get(b).ok_or_else(|| {
                format!(
                    "marker {} refers to body {b}, which does not exist",
                    m.label
                )
            })?;
            let nm = body.nm();
            if !m.translation.is_empty()
                && (m.translation.len() != 3 * nm || m.rotation.len() != 3 * nm)
            {
                return Err(format!(
                    "marker {}: shapes do not match the body's {nm} modes",
                    m.label
                ));
            }
        }
        Ok(())
    }

    /// Adds a joint; marker `a` must be on a body.
    pub fn add_joint(&mut self, j: Joint) -> Result<usize, String> {
        if j.a.body.is_none() {
            return Err(format!(
                "joint '{}': its first marker must be on a body",
                j.name
            ));
        }
        if j.a.body == j.b.body {
            return Err(format!(
                "joint '{}' connects body {} with itself",
                j.name, j.a.label
            ));
        }
        self.check_marker(&j.a)?;
        self.check_marker(&j.b)?;
        self.joints.push(j);
        Ok(self.joints.len() - 1)
    }

    /// Adds an applied force.
    pub fn add_force(&mut self, f: Force) -> Result<(), String> {
        let (a, b) = f.markers();
        self.check_marker(a)?;
        if let Some(b) = b {
            self.check_marker(b)?;
        }
        self.forces.push(f);
        Ok(())
    }

    /// Number of coordinates.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of constraint equations (Euler normalisations + joints).
    pub fn nc(&self) -> usize {
        self.bodies.len()
            + self
                .joints
                .iter()
                .map(|j| j.kind.equations())
                .sum::<usize>()
    }

    /// First constraint row of each joint.
    pub fn joint_rows(&self) -> Vec<usize> {
        let mut r = self.bodies.len();
        self.joints
            .iter()
            .map(|j| {
                let r0 = r;
                r += j.kind.equations();
                r0
            })
            .collect()
    }

    /// Coordinate range of body `i`.
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        let b = &self.bodies[i];
        b.offset..b.offset + b.nq()
    }

    /// Scale of each coordinate for norms and finite differences: body
    /// length for R, 1 for θ, length / mode scale for q_f.
    pub fn coordinate_scales(&self) -> Vec<f64> {
        let mut s = vec![1.0; self.nq];
        for b in &self.bodies {
            for k in 0..3 {
                s[b.offset + k] = b.length;
            }
            for (c, ms) in b.mode_scale.iter().enumerate() {
                s[b.offset + 7 + c] = b.length / ms;
            }
        }
        s
    }

    /// Writes body `i`'s initial conditions into `q`, `v` (θ normalised,
    /// `θ̇ = ¼ Gᵀ ω`).
    pub fn set_initial(
        &self,
        i: usize,
        init: &BodyInit,
        q: &mut [f64],
        v: &mut [f64],
    ) -> Result<(), String> {
        let b = &self.bodies[i];
        let nm = b.nm();
        let o = b.offset;
        let n = init.orientation.norm();
        if !(n > 0.0) {
            return Err(format!("body '{}': orientation has zero norm", b.name));
        }
        let theta = init.orientation / n;
        for (name, v) in [
            ("modal coordinates", &init.modal),
            ("modal velocities", &init.modal_velocity),
        ] {
            if !v.is_empty() && v.len() != nm {
                return Err(format!(
                    "body '{}': {} {name} given, the body has {nm} modes",
                    b.name,
                    v.len()
                ));
            }
        }
        q[o..o + 3].copy_from_slice(init.position.as_slice());
        q[o + 3..o + 7].copy_from_slice(theta.as_slice());
        v[o..o + 3].copy_from_slice(init.velocity.as_slice());
        v[o + 3..o + 7]
            .copy_from_slice(theta_dot_from_omega(&theta, &init.angular_velocity).as_slice());
        for c in 0..nm {
            q[o + 7 + c] = init.modal.get(c).copied().unwrap_or(0.0);
            v[o + 7 + c] = init.modal_velocity.get(c).copied().unwrap_or(0.0);
        }
        Ok(())
    }

    fn eval_marker(bodies: &[SimBody], m: &Marker, q: &[f64], v: &[f64], out: &mut MarkerEval) {
        match m.body {
            Some(i) => {
                let b = &bodies[i];
                let r = b.offset..b.offset + b.nq();
                out.update(m, Some(b), &q[r.clone()], &v[r]);
            }
            None => out.update(m, None, &[], &[]),
        }
    }

    /// Evaluates a marker (position, frame, velocity and Jacobians).
    pub fn marker(&self, m: &Marker, q: &[f64], v: &[f64]) -> MarkerEval {
        let mut e = MarkerEval::default();
        Self::eval_marker(&self.bodies, m, q, v, &mut e);
        e
    }

    /// Residual of the equations of motion into `r` (length nq):
    /// `M a − Q_v − Q_g − Q_a + C_qᵀ λ + (Σ_j p_j K̄_G^j) q_f`, plus
    /// `K q_f + D v_f` if `linear`. The stiffening term (stiffened bodies
    /// only) uses the loads of this `a` and physical `lambda`.
    /// With `c`, the constraint values; with `cq`, the Jacobian `C_q`
    /// (nc × nq, overwritten).
    #[allow(clippy::too_many_arguments)]
    pub fn residual(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        linear: bool,
        r: &mut [f64],
        mut c: Option<&mut [f64]>,
        mut cq: Option<MatMut<'_, f64>>,
    ) {
        r[..self.nq].fill(0.0);
        self.absr.fill(0.0);
        if let Some(cq) = cq.as_mut() {
            cq.fill(0.0);
        }
        let stiff = self.start_stiffening();
        let absr = &mut self.absr;
        let g = self.gravity;
        for (i, b) in self.bodies.iter().enumerate() {
            let o = b.offset;
            let n = b.nq();
            let nm = b.nm();
            let (qb, vb, ab) = (&q[o..o + n], &v[o..o + n], &a[o..o + n]);
            let at = &mut self.ws[i];
            b.inertia.eval(&qb[7..], at);
            let theta = Quat::new(qb[3], qb[4], qb[5], qb[6]);
            let rb = &mut r[o..o + n];
            b.inertia.mass_times(&theta, at, ab, &mut self.tmp);
            b.inertia.quadratic_velocity(&theta, at, vb, &mut self.tmp2);
            for k in 0..n {
                rb[k] += self.tmp[k] - self.tmp2[k];
                absr[o + k] += self.tmp[k].abs() + self.tmp2[k].abs();
            }
            if g != V3::zeros() {
                b.inertia.gravity(qb, at, &g, &mut self.tmp);
                for k in 0..n {
                    rb[k] -= self.tmp[k];
                    absr[o + k] += self.tmp[k].abs();
                }
            }
            if linear && nm > 0 {
                let kq = &mut self.tmp[..nm];
                super::inertia::gemv_cm(&b.k_ff, &qb[7..], kq);
                let dv = &mut self.tmp2[..nm];
                super::inertia::gemv_cm(&b.d_ff, &vb[7..], dv);
                for k in 0..nm {
                    let s = kq[k] + dv[k];
                    rb[7 + k] += s;
                    absr[o + 7 + k] += s.abs();
                }
            }
            // Euler-parameter normalisation θᵀθ − 1 = 0, C_θ = 2θᵀ.
            let th2 = theta.norm_squared();
            for k in 0..4 {
                rb[3 + k] += 2.0 * theta[k] * lambda[i];
                absr[o + 3 + k] += (2.0 * theta[k] * lambda[i]).abs();
            }
            if let Some(c) = c.as_deref_mut() {
                c[i] = th2 - 1.0;
            }
            if let Some(cq) = cq.as_mut() {
                for k in 0..4 {
                    cq[(i, o + 3 + k)] = 2.0 * theta[k];
                }
            }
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
            for (side, n, jac) in [(j.a.body, na, &self.ja), (j.b.body, nb, &self.jb)] {
                let Some(bi) = side else { continue };
                let o = self.bodies[bi].offset;
                for e in 0..ne {
                    let l = lambda[row + e];
                    for k in 0..n {
                        r[o + k] += jac[e * n + k] * l;
                        absr[o + k] += (jac[e * n + k] * l).abs();
                    }
                    if let Some(cq) = cq.as_mut() {
                        for k in 0..n {
                            cq[(row + e, o + k)] += jac[e * n + k];
                        }
                    }
                }
            }
            if let Some(c) = c.as_deref_mut() {
                c[row..row + ne].copy_from_slice(&self.vals[..ne]);
            }
            if stiff {
                let lam = &lambda[row..row + ne];
                for (m, e, jac, n) in [
                    (&j.a, &self.ea, &self.ja, na),
                    (&j.b, &self.eb, &self.jb, nb),
                ] {
                    if let Some(at) = stiffened_interface(&self.bodies, m) {
                        add_reaction_load(
                            &self.bodies,
                            &mut self.loads,
                            at,
                            &e.local,
                            q,
                            jac,
                            lam,
                            n,
                        );
                    }
                }
            }
            row += ne;
        }
        self.add_forces(t, q, v, r);
        if stiff {
            self.add_stiffening(q, v, a, r);
        }
    }

    /// Adds the applied forces (`−Q_a`) to `r` and their magnitudes to
    /// `absr`; loads at interface markers of stiffened bodies also into
    /// those bodies' interface loads.
    fn add_forces(&mut self, t: f64, q: &[f64], v: &[f64], r: &mut [f64]) {
        let absr = &mut self.absr;
        for f in &self.forces {
            match f {
                Force::Point {
                    marker,
                    force,
                    torque,
                    follower,
                    ..
                } => {
                    Self::eval_marker(&self.bodies, marker, q, v, &mut self.ea);
                    let Some(bi) = marker.body else { continue };
                    let o = self.bodies[bi].offset;
                    let rot = rotation(&Quat::new(q[o + 3], q[o + 4], q[o + 5], q[o + 6]));
                    let (fv, tv) = point_load(force, torque, *follower, &rot, t);
                    let n = self.ea.dp.len();
                    self.tmp[..n].fill(0.0);
                    add_marker_load(&self.ea, &fv, &tv, &mut self.tmp);
                    for k in 0..n {
                        r[o + k] -= self.tmp[k];
                        absr[o + k] += self.tmp[k].abs();
                    }
                    if let Some(at) = stiffened_interface(&self.bodies, marker) {
                        add_applied_load(&self.bodies, &mut self.loads, at, q, &fv, &tv);
                    }
                }
                Force::SpringDamper {
                    a,
                    b,
                    stiffness,
                    damping,
                    length,
                    ..
                } => {
                    Self::eval_marker(&self.bodies, a, q, v, &mut self.ea);
                    Self::eval_marker(&self.bodies, b, q, v, &mut self.eb);
                    let (f, nvec, _) = spring(&self.ea, &self.eb, *stiffness, *damping, *length);
                    for (m, e, sign) in [(a, &self.ea, -1.0), (b, &self.eb, 1.0)] {
                        let Some(bi) = m.body else { continue };
                        let o = self.bodies[bi].offset;
                        let fv = nvec * (sign * f);
                        for (k, d) in e.dp.iter().enumerate() {
                            r[o + k] -= d.dot(&fv);
                            absr[o + k] += d.dot(&fv).abs();
                        }
                        if let Some(at) = stiffened_interface(&self.bodies, m) {
                            let z = V3::zeros();
                            add_applied_load(&self.bodies, &mut self.loads, at, q, &fv, &z);
                        }
                    }
                }
            }
        }
    }

    /// Adds `scale · M(q)` into the leading nq × nq block of `out`.
    pub fn add_mass_matrix(&mut self, q: &[f64], scale: f64, mut out: MatMut<'_, f64>) {
        let mut buf = Vec::new();
        for (i, b) in self.bodies.iter().enumerate() {
            let o = b.offset;
            let n = b.nq();
            let qb = &q[o..o + n];
            b.inertia.eval(&qb[7..], &mut self.ws[i]);
            buf.resize(n * n, 0.0);
            b.inertia.mass_matrix_into(
                &Quat::new(qb[3], qb[4], qb[5], qb[6]),
                &self.ws[i],
                &mut buf,
            );
            for r in 0..n {
                for c in 0..n {
                    out[(o + r, o + c)] += scale * buf[r * n + c];
                }
            }
        }
    }

    /// Adds `k_scale · K + d_scale · D` into the leading block of `out`.
    pub fn add_linear_tangent(&self, k_scale: f64, d_scale: f64, mut out: MatMut<'_, f64>) {
        for b in &self.bodies {
            let nm = b.nm();
            let o = b.offset + 7;
            for r in 0..nm {
                for c in 0..nm {
                    out[(o + r, o + c)] +=
                        k_scale * b.k_ff[c * nm + r] + d_scale * b.d_ff[c * nm + r];
                }
            }
        }
    }

    /// Constraint values at `(q, t)` (length nc).
    pub fn constraints(&mut self, t: f64, q: &[f64]) -> Vec<f64> {
        let n = self.nq;
        let nc = self.nc();
        let (v, lam) = (vec![0.0; n], vec![0.0; nc]);
        let mut r = vec![0.0; n];
        let mut c = vec![0.0; nc];
        self.residual(t, q, &v, &v, &lam, false, &mut r, Some(&mut c), None);
        c
    }
}
