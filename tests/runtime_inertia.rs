//! The mass matrix (TR05 eq. 12) and quadratic velocity vector (eqs. 14–16)
//! built from the inertia invariants equal those obtained by differentiating
//! the kinetic energy of the full FE model, `T = ½ Σ_ij Ms_ij ṙ_i·ṙ_j` with
//! nodal positions `r_i = R + A(θ/|θ|)(x_i + Φ_i q_f)` (eq. 5, velocities
//! eq. 7), by hyper-dual numbers (exact second derivatives), at random
//! states: Lagrange's `M = ∂²T/∂q̇²`, `Q_v = ∂T/∂q − d/dt(∂T/∂q̇)|_{q̈=0}`.

#![allow(clippy::needless_range_loop)]

mod runtime_support;

use ffr_reduce::runtime::BodyInertia;
use runtime_support::{diag, random_model, FeModel, Rng};
use std::ops::{Add, Div, Mul, Sub};

/// Hyper-dual number `a + b ε₁ + c ε₂ + d ε₁ε₂` (ε₁² = ε₂² = 0).
#[derive(Clone, Copy, Debug)]
struct Hd(f64, f64, f64, f64);

impl Hd {
    fn c(a: f64) -> Self {
        Hd(a, 0.0, 0.0, 0.0)
    }
}
impl Add for Hd {
    type Output = Hd;
    fn add(self, o: Hd) -> Hd {
        Hd(self.0 + o.0, self.1 + o.1, self.2 + o.2, self.3 + o.3)
    }
}
impl Sub for Hd {
    type Output = Hd;
    fn sub(self, o: Hd) -> Hd {
        Hd(self.0 - o.0, self.1 - o.1, self.2 - o.2, self.3 - o.3)
    }
}
impl Mul for Hd {
    type Output = Hd;
    fn mul(self, o: Hd) -> Hd {
        Hd(
            self.0 * o.0,
            self.0 * o.1 + self.1 * o.0,
            self.0 * o.2 + self.2 * o.0,
            self.0 * o.3 + self.1 * o.2 + self.2 * o.1 + self.3 * o.0,
        )
    }
}
impl Div for Hd {
    type Output = Hd;
    fn div(self, o: Hd) -> Hd {
        let a = o.0;
        let inv = Hd(
            1.0 / a,
            -o.1 / (a * a),
            -o.2 / (a * a),
            -o.3 / (a * a) + 2.0 * o.1 * o.2 / (a * a * a),
        );
        self * inv
    }
}

/// Nodal positions `r_i(q)` for hyper-dual coordinates.
fn positions(fe: &FeModel, q: &[Hd]) -> Vec<[Hd; 3]> {
    let m = fe.m();
    let (e0, e1, e2, e3) = (q[3], q[4], q[5], q[6]);
    let two = Hd::c(2.0);
    let d = e0 * e0 - e1 * e1 - e2 * e2 - e3 * e3;
    let nn = e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3;
    // A(θ/|θ|) = A(θ)/|θ|², A(θ) the quadratic form.
    let a = [
        [
            d + two * e1 * e1,
            two * (e1 * e2 - e0 * e3),
            two * (e1 * e3 + e0 * e2),
        ],
        [
            two * (e1 * e2 + e0 * e3),
            d + two * e2 * e2,
            two * (e2 * e3 - e0 * e1),
        ],
        [
            two * (e1 * e3 - e0 * e2),
            two * (e2 * e3 + e0 * e1),
            d + two * e3 * e3,
        ],
    ];
    (0..fe.n())
        .map(|i| {
            let mut u = [Hd::c(fe.x[i][0]), Hd::c(fe.x[i][1]), Hd::c(fe.x[i][2])];
            for k in 0..3 {
                for c in 0..m {
                    u[k] = u[k] + Hd::c(fe.phi[3 * i + k][c]) * q[7 + c];
                }
            }
            let mut r = [q[0], q[1], q[2]];
            for k in 0..3 {
                r[k] = r[k] + (a[k][0] * u[0] + a[k][1] * u[1] + a[k][2] * u[2]) / nn;
            }
            r
        })
        .collect()
}

/// `r_i(q + ε₁ d1 + ε₂ d2)`.
fn eval(fe: &FeModel, q: &[f64], d1: &[f64], d2: &[f64]) -> Vec<[Hd; 3]> {
    let qh: Vec<Hd> = (0..q.len()).map(|j| Hd(q[j], d1[j], d2[j], 0.0)).collect();
    positions(fe, &qh)
}

/// Lagrange's M and Q_v of the FE kinetic energy at (q, v).
fn reference(fe: &FeModel, q: &[f64], v: &[f64]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let nq = q.len();
    let n = fe.n();
    let unit = |a: usize| (0..nq).map(|j| (j == a) as i32 as f64).collect::<Vec<_>>();
    // For each a: ∂_a r_i (ε₁), ṙ_i (ε₂), H_i[a, v] (ε₁ε₂).
    let per_a: Vec<Vec<[Hd; 3]>> = (0..nq).map(|a| eval(fe, q, &unit(a), v)).collect();
    let hvv = eval(fe, q, v, v); // ε₁ε₂: H_i[v, v]
    let rdot: Vec<[f64; 3]> = per_a[0].iter().map(|r| [r[0].2, r[1].2, r[2].2]).collect();
    let dot_ms = |f: &dyn Fn(usize, usize) -> f64| {
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                if fe.ms[i][j] != 0.0 {
                    s += fe.ms[i][j] * f(i, j);
                }
            }
        }
        s
    };
    let d3 = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let da = |a: usize, i: usize| [per_a[a][i][0].1, per_a[a][i][1].1, per_a[a][i][2].1];
    let hav = |a: usize, i: usize| [per_a[a][i][0].3, per_a[a][i][1].3, per_a[a][i][2].3];
    let hv = |i: usize| [hvv[i][0].3, hvv[i][1].3, hvv[i][2].3];
    let mut mm = vec![vec![0.0; nq]; nq];
    for a in 0..nq {
        for b in 0..nq {
            mm[a][b] = dot_ms(&|i, j| d3(da(a, i), da(b, j)));
        }
    }
    let qv = (0..nq)
        .map(|a| {
            let dt_dq = dot_ms(&|i, j| d3(hav(a, i), rdot[j]));
            let ddt = dot_ms(&|i, j| d3(hav(a, i), rdot[j]) + d3(da(a, i), hv(j)));
            dt_dq - ddt
        })
        .collect();
    (mm, qv)
}

fn random_state(rng: &mut Rng, m: usize) -> (Vec<f64>, Vec<f64>) {
    let nq = 7 + m;
    let mut q: Vec<f64> = (0..nq).map(|_| rng.next()).collect();
    let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
    q[3..7].iter_mut().for_each(|x| *x /= n);
    for c in 0..m {
        q[7 + c] *= 0.3;
    }
    let mut v: Vec<f64> = (0..nq).map(|_| 2.0 * rng.next()).collect();
    let d: f64 = (0..4).map(|k| q[3 + k] * v[3 + k]).sum();
    for k in 0..4 {
        v[3 + k] -= d * q[3 + k];
    }
    (q, v)
}

#[test]
fn mass_matrix_and_quadratic_velocity_match_fe_kinetic_energy() {
    let mut rng = Rng::new(7);
    let mut worst_m = 0.0f64;
    let mut worst_q = 0.0f64;
    for (case, (n, m)) in [(6, 3), (9, 5), (5, 1), (7, 0)].into_iter().enumerate() {
        let fe = random_model(&mut rng, n, m, [0.8, 0.3, 0.2], 5.0, 0.2);
        let inv = fe.invariants(diag(&vec![1.0; m]), diag(&vec![0.0; m]));
        let body = BodyInertia::from_invariants(&inv).unwrap();
        for _ in 0..5 {
            let (q, v) = random_state(&mut rng, m);
            let (mr, qr) = reference(&fe, &q, &v);
            let mb = body.mass_matrix(&q);
            let qb = body.quadratic_velocity_at(&q, &v);
            let nq = 7 + m;
            let mscale = (0..nq).map(|a| mr[a][a].abs()).fold(0.0, f64::max);
            let qscale = qr.iter().map(|x| x.abs()).fold(0.0, f64::max);
            for a in 0..nq {
                for b in 0..nq {
                    let e = (mb[(a, b)] - mr[a][b]).abs() / mscale;
                    worst_m = worst_m.max(e);
                    assert!(
                        e < 1e-8,
                        "case {case}: M[{a}][{b}] = {} vs FE {} (rel {e:.2e})",
                        mb[(a, b)],
                        mr[a][b]
                    );
                }
                let e = (qb[a] - qr[a]).abs() / qscale;
                worst_q = worst_q.max(e);
                assert!(
                    e < 1e-8,
                    "case {case}: Q_v[{a}] = {} vs FE {} (rel {e:.2e})",
                    qb[a],
                    qr[a]
                );
            }
        }
    }
    eprintln!("largest relative deviation: M {worst_m:.2e}, Q_v {worst_q:.2e}");
}
