//! Quantities measured on a state of the [`System`]: energies, momenta
//! and constraint violations (sensors, tests).

use super::super::forces::{spring, Force};
use super::super::kinematics::V3;
use super::energies::Energies;
use super::System;

impl System {
    /// Energies at `(q, v)`.
    pub fn energies(&mut self, q: &[f64], v: &[f64]) -> Energies {
        let mut e = Energies::default();
        let g = self.gravity;
        for (i, b) in self.bodies.iter().enumerate() {
            let o = b.offset;
            let n = b.nq();
            let nm = b.nm();
            let (qb, vb) = (&q[o..o + n], &v[o..o + n]);
            b.inertia.eval(&qb[7..], &mut self.ws[i]);
            e.kinetic += b.inertia.kinetic_energy(qb, vb, &self.ws[i]);
            for r in 0..nm {
                for c in 0..nm {
                    e.strain += 0.5 * qb[7 + r] * b.k_ff[c * nm + r] * qb[7 + c];
                }
            }
            e.potential += b.inertia.gravity(qb, &self.ws[i], &g, &mut self.tmp);
        }
        for f in &self.forces {
            if let Force::SpringDamper {
                a,
                b,
                stiffness,
                damping,
                length,
                ..
            } = f
            {
                Self::eval_marker(&self.bodies, a, q, v, &mut self.ea);
                Self::eval_marker(&self.bodies, b, q, v, &mut self.eb);
                e.potential += spring(&self.ea, &self.eb, *stiffness, *damping, *length).2;
            }
        }
        e
    }

    /// Total linear momentum and angular momentum about the global origin.
    pub fn momenta(&mut self, q: &[f64], v: &[f64]) -> (V3, V3) {
        let (mut p, mut h) = (V3::zeros(), V3::zeros());
        for (i, b) in self.bodies.iter().enumerate() {
            let o = b.offset;
            let n = b.nq();
            b.inertia.eval(&q[o + 7..o + n], &mut self.ws[i]);
            let (pb, hb) = b.inertia.momenta(&q[o..o + n], &v[o..o + n], &self.ws[i]);
            p += pb;
            h += hb;
        }
        (p, h)
    }

    /// Constraint violation per joint (max |C| of its equations) and per body
    /// (|θᵀθ − 1|): `(joints, bodies)`.
    pub fn violations(&mut self, t: f64, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let c = self.constraints(t, q);
        let nb = self.bodies.len();
        let rows = self.joint_rows();
        let joints = self
            .joints
            .iter()
            .zip(rows)
            .map(|(j, r0)| {
                c[r0..r0 + j.kind.equations()]
                    .iter()
                    .fold(0.0f64, |m, x| m.max(x.abs()))
            })
            .collect();
        (joints, c[..nb].iter().map(|x| x.abs()).collect())
    }
}
