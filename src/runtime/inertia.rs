//! Mass matrix (TR05 eq. 12) and quadratic velocity vector (eqs. 14–16) of
//! one FFR body, built from the stored inertia invariants at the current
//! modal coordinates `q_f` (Shabana, *Dynamics of Multibody Systems*, ch. 5).
//!
//! Body coordinates `q = [R (3), θ (4), q_f (m)]`. With `ū = ū₀ + S q_f` the
//! position of a material point in the body frame, every volume integral the
//! equations need is a contraction of the invariants of DESIGN.md:
//!
//! | integral | from invariants |
//! |---|---|
//! | `u = ∫ρ ū dV` | `s̄ + S̄ q_f` |
//! | `P_kl = ∫ρ ū_k S_l dV` (1 × m) | `Ī_kl + q_fᵀ S̄_kl` |
//! | `Π_kl = ∫ρ ū_k ū_l dV` | `I_kl + Ī_kl q_f + Ī_lk q_f + q_fᵀ S̄_kl q_f` |
//! | `J = ∫ρ ũᵀũ dV` | `tr(Π) I − Π` (inertia tensor about the frame origin) |
//! | `Ŝ = ∫ρ ũ S dV` (3 × m) | rows `P_yz − P_zy`, `P_zx − P_xz`, `P_xy − P_yx` |
//! | `∫ρ SᵀS dV` | `m_ff = Σ_k S̄_kk` |
//!
//! (`q_fᵀ S̄_kl = (S̄_lk q_f)ᵀ` because `S̄_klᵀ = S̄_lk`.) Then eq. (12) is
//!
//! ```text
//! m_RR = m I         m_Rθ = −A ũ Ḡ      m_Rf = A S̄
//!                    m_θθ = Ḡᵀ J Ḡ      m_θf = Ḡᵀ Ŝ
//!                                       m_ff
//! ```
//!
//! and, with `ω̄ = Ḡ θ̇`, `w̄ = S̄ q̇_f` and `Q_kl = P_kl q̇_f = ∫ρ ū_k (S q̇_f)_l`,
//! eqs. (14)–(16) become
//!
//! ```text
//! (Q_v)_R = −A [ω̄ × (ω̄ × u) + 2 ω̄ × w̄]
//! (Q_v)_θ = Ḡᵀ [−ω̄ × (J ω̄) − 2 (ω̄ tr Q − Qᵀ ω̄)]
//! (Q_v)_f = −[Σ_kl ω̄_k ω̄_l P_lkᵀ − |ω̄|² Σ_k P_kkᵀ]
//!           − 2 [ω̄_x (S̄_zy − S̄_yz) + ω̄_y (S̄_xz − S̄_zx) + ω̄_z (S̄_yx − S̄_xy)] q̇_f
//! ```
//!
//! using `∫ρ ū × (ω̄ × (ω̄ × ū)) = ω̄ × J ω̄` and `∫ρ Sᵀ ω̃ S q̇_f = Σ_kl ω̃_kl S̄_kl q̇_f`.
//! These equal `−Ṁ q̇ + ∂T/∂q` of the kinetic energy of eq. (10) for unit `θ`
//! and `θᵀθ̇ = 0` (tests/runtime_inertia.rs checks this against the full FE
//! kinetic energy with hyper-dual numbers).

use super::kinematics::{g_bar, rotation, skew, Quat, M3, V3};
use crate::body::Invariants;
use faer::Mat;

/// The inertia invariants of one body in the layout the runtime uses.
#[derive(Clone, Debug)]
pub struct BodyInertia {
    /// Number of modal coordinates m.
    pub nm: usize,
    /// Mass m \[kg\].
    pub mass: f64,
    /// `s̄ = ∫ρ ū₀ dV` \[kg m\].
    pub s0: V3,
    /// `I_kl = ∫ρ x_k x_l dV` \[kg m²\].
    pub i0: M3,
    /// Rows of `S̄` (3 × m).
    pub s_bar: [Vec<f64>; 3],
    /// `S̄_kl` (m × m, row-major), index `3k + l`.
    pub s_kl: [Vec<f64>; 9],
    /// `Ī_kl` (length m), index `3k + l`.
    pub i_bar: [Vec<f64>; 9],
    /// `m_ff` (m × m, row-major).
    pub m_ff: Vec<f64>,
    /// Skew parts `S̄_zy − S̄_yz`, `S̄_xz − S̄_zx`, `S̄_yx − S̄_xy` (m × m each).
    pub skew_s: [Vec<f64>; 3],
    /// Column-major 9m × m stack whose block `3k + l` is `S̄_lk`, so that one
    /// product with `q_f` gives every `q_fᵀ S̄_kl` (fast path of `eval`).
    stack_s: Vec<f64>,
    /// Column-major 3m × m stack of `skew_s`.
    stack_skew: Vec<f64>,
    /// `m_ff`, column-major.
    m_ff_cm: Vec<f64>,
}

/// The `q_f`-dependent integrals of the module table at one `q_f`.
#[derive(Clone, Debug)]
pub struct InertiaAt {
    /// `u = ∫ρ ū dV`.
    pub u: V3,
    /// `Π = ∫ρ ū ūᵀ dV`.
    pub pi: M3,
    /// `J = tr(Π) I − Π`.
    pub j: M3,
    /// `P_kl = ∫ρ ū_k S_l dV` (length m), index `3k + l`.
    pub p: [Vec<f64>; 9],
    /// Rows of `Ŝ = ∫ρ ũ S dV` (3 × m).
    pub s_hat: [Vec<f64>; 3],
    sq: Vec<f64>,
    skq: Vec<f64>,
}

fn mat_rows(m: &Mat<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(m.nrows() * m.ncols());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v.push(m[(i, j)]);
        }
    }
    v
}

/// `y = A x` for a column-major `A` (`y.len()` rows, `x.len()` columns):
/// axpy form, which vectorises.
#[inline]
pub(crate) fn gemv_cm(a: &[f64], x: &[f64], y: &mut [f64]) {
    let rows = y.len();
    y.fill(0.0);
    for (j, xj) in x.iter().enumerate() {
        if *xj != 0.0 {
            let col = &a[j * rows..(j + 1) * rows];
            for (yi, aij) in y.iter_mut().zip(col) {
                *yi += aij * xj;
            }
        }
    }
}

/// Column-major stack of square row-major blocks (each m × m) on top of each other.
fn stack_cm(blocks: &[&Vec<f64>], m: usize) -> Vec<f64> {
    let rows = blocks.len() * m;
    let mut out = vec![0.0; rows * m];
    for (b, blk) in blocks.iter().enumerate() {
        for r in 0..m {
            for c in 0..m {
                out[c * rows + b * m + r] = blk[r * m + c];
            }
        }
    }
    out
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `Invariants` of a rigid body (no modes) from its mass, centre of mass `c`
/// and inertia tensor `J_c` about the centre of mass, both in body axes:
/// `s̄ = m c`, `I_kl = ½ tr(J_c) δ_kl − (J_c)_kl + m c_k c_l`
/// (from `J_c = ∫ρ (|x|² I − x xᵀ) dV` about the centre of mass).
pub fn rigid_invariants(mass: f64, com: [f64; 3], inertia: [[f64; 3]; 3]) -> Invariants {
    let jc = M3::from_fn(|i, j| 0.5 * (inertia[i][j] + inertia[j][i]));
    let c = V3::from(com);
    let i0 = M3::identity() * (0.5 * jc.trace()) - jc + mass * c * c.transpose();
    let empty = || Mat::<f64>::zeros(0, 0);
    Invariants {
        mass,
        first_moment: [mass * c.x, mass * c.y, mass * c.z],
        second_moment: [
            [i0[(0, 0)], i0[(0, 1)], i0[(0, 2)]],
            [i0[(1, 0)], i0[(1, 1)], i0[(1, 2)]],
            [i0[(2, 0)], i0[(2, 1)], i0[(2, 2)]],
        ],
        s_bar: Mat::zeros(3, 0),
        s_kl: std::array::from_fn(|_| empty()),
        i_kl: std::array::from_fn(|_| Vec::new()),
        m_ff: empty(),
        k_ff: empty(),
        d_ff: empty(),
    }
}

impl BodyInertia {
    /// Copies and checks the invariants (sizes agree with `K_ff`, finite values,
    /// positive mass).
    pub fn from_invariants(inv: &Invariants) -> Result<Self, String> {
        let nm = inv.k_ff.nrows();
        let sq = |name: &str, m: &Mat<f64>| -> Result<(), String> {
            if m.nrows() != nm || m.ncols() != nm {
                return Err(format!(
                    "{name} is {}×{}, expected {nm}×{nm}",
                    m.nrows(),
                    m.ncols()
                ));
            }
            Ok(())
        };
        sq("K_ff", &inv.k_ff)?;
        sq("m_ff", &inv.m_ff)?;
        sq("D_ff", &inv.d_ff)?;
        for (k, s) in inv.s_kl.iter().enumerate() {
            sq(&format!("S_kl[{k}]"), s)?;
        }
        if inv.s_bar.nrows() != 3 || inv.s_bar.ncols() != nm {
            return Err(format!(
                "S̄ is {}×{}, expected 3×{nm}",
                inv.s_bar.nrows(),
                inv.s_bar.ncols()
            ));
        }
        for (k, v) in inv.i_kl.iter().enumerate() {
            if v.len() != nm {
                return Err(format!("Ī_kl[{k}] has length {}, expected {nm}", v.len()));
            }
        }
        if !(inv.mass > 0.0 && inv.mass.is_finite()) {
            return Err(format!("mass {} is not positive", inv.mass));
        }
        let s_kl: [Vec<f64>; 9] = std::array::from_fn(|k| mat_rows(&inv.s_kl[k]));
        let sub = |a: usize, b: usize| -> Vec<f64> {
            s_kl[a].iter().zip(&s_kl[b]).map(|(x, y)| x - y).collect()
        };
        let skew_s = [sub(7, 5), sub(2, 6), sub(3, 1)];
        let order: Vec<&Vec<f64>> = (0..9).map(|b| &s_kl[3 * (b % 3) + b / 3]).collect();
        let stack_s = stack_cm(&order, nm);
        let stack_skew = stack_cm(&skew_s.iter().collect::<Vec<_>>(), nm);
        let m_ff_rows = mat_rows(&inv.m_ff);
        let m_ff_cm = stack_cm(&[&m_ff_rows], nm);
        let out = BodyInertia {
            stack_s,
            stack_skew,
            m_ff_cm,
            nm,
            mass: inv.mass,
            s0: V3::from(inv.first_moment),
            i0: M3::from_fn(|i, j| inv.second_moment[i][j]),
            s_bar: std::array::from_fn(|k| (0..nm).map(|j| inv.s_bar[(k, j)]).collect()),
            i_bar: inv.i_kl.clone(),
            m_ff: mat_rows(&inv.m_ff),
            skew_s,
            s_kl,
        };
        let finite = out.s0.iter().chain(out.i0.iter()).all(|x| x.is_finite())
            && out
                .s_kl
                .iter()
                .chain(&out.i_bar)
                .chain(&out.s_bar)
                .chain([&out.m_ff])
                .all(|v| v.iter().all(|x| x.is_finite()));
        if !finite {
            return Err("the invariants contain non-finite values".into());
        }
        Ok(out)
    }

    /// Workspace for [`BodyInertia::eval`].
    pub fn workspace(&self) -> InertiaAt {
        let z = || vec![0.0; self.nm];
        InertiaAt {
            u: V3::zeros(),
            pi: M3::zeros(),
            j: M3::zeros(),
            p: std::array::from_fn(|_| z()),
            s_hat: std::array::from_fn(|_| z()),
            sq: vec![0.0; 9 * self.nm],
            skq: vec![0.0; 3 * self.nm],
        }
    }

    /// The `q_f`-dependent integrals (module table) at `qf`.
    pub fn eval(&self, qf: &[f64], at: &mut InertiaAt) {
        let nm = self.nm;
        debug_assert_eq!(qf.len(), nm);
        // Block 3k + l of sq = S̄_lk q_f = (q_fᵀ S̄_kl)ᵀ; P_kl = Ī_kl + that.
        let mut v: [f64; 9] = [0.0; 9];
        gemv_cm(&self.stack_s, qf, &mut at.sq);
        for b in 0..9 {
            let blk = &at.sq[b * nm..(b + 1) * nm];
            // q_fᵀ S̄_kl q_f = q_f · (S̄_lk q_f)
            v[b] = dot(qf, blk);
            for ((d, x), y) in at.p[b].iter_mut().zip(blk).zip(&self.i_bar[b]) {
                *d = x + y;
            }
        }
        let mut u = self.s0;
        for k in 0..3 {
            u[k] += dot(&self.s_bar[k], qf);
        }
        at.u = u;
        let mut pi = self.i0;
        for k in 0..3 {
            for l in 0..3 {
                pi[(k, l)] += dot(&self.i_bar[3 * k + l], qf)
                    + dot(&self.i_bar[3 * l + k], qf)
                    + v[3 * k + l];
            }
        }
        at.pi = pi;
        at.j = M3::identity() * pi.trace() - pi;
        let pairs = [(5, 7), (6, 2), (1, 3)];
        for (r, (a, b)) in pairs.iter().enumerate() {
            for i in 0..nm {
                at.s_hat[r][i] = at.p[*a][i] - at.p[*b][i];
            }
        }
    }

    /// Number of body coordinates `7 + m`.
    pub fn nq(&self) -> usize {
        7 + self.nm
    }

    /// Mass matrix of eq. (12), dense `nq × nq` row-major, into `out`.
    pub fn mass_matrix_into(&self, theta: &Quat, at: &InertiaAt, out: &mut [f64]) {
        let n = self.nq();
        let nm = self.nm;
        out[..n * n].fill(0.0);
        let a = rotation(theta);
        let gb = g_bar(theta);
        let m_rt = -(a * skew(&at.u) * gb);
        let m_tt = gb.transpose() * at.j * gb;
        for i in 0..3 {
            out[i * n + i] = self.mass;
            for j in 0..4 {
                out[i * n + 3 + j] = m_rt[(i, j)];
                out[(3 + j) * n + i] = m_rt[(i, j)];
            }
        }
        for i in 0..4 {
            for j in 0..4 {
                out[(3 + i) * n + 3 + j] = m_tt[(i, j)];
            }
        }
        for c in 0..nm {
            let sb = V3::new(self.s_bar[0][c], self.s_bar[1][c], self.s_bar[2][c]);
            let rf = a * sb;
            let sh = V3::new(at.s_hat[0][c], at.s_hat[1][c], at.s_hat[2][c]);
            let tf = gb.transpose() * sh;
            for i in 0..3 {
                out[i * n + 7 + c] = rf[i];
                out[(7 + c) * n + i] = rf[i];
            }
            for i in 0..4 {
                out[(3 + i) * n + 7 + c] = tf[i];
                out[(7 + c) * n + 3 + i] = tf[i];
            }
            for d in 0..nm {
                out[(7 + c) * n + 7 + d] = self.m_ff[c * nm + d];
            }
        }
    }

    /// `M(q) q̈` without forming `M`: with `b = Aᵀ R̈`, `α = Ḡ θ̈`,
    /// `[m R̈ − A (u × α) + A S̄ q̈_f,  Ḡᵀ(u × b + J α + Ŝ q̈_f),  S̄ᵀ b + Ŝᵀ α + m_ff q̈_f]`.
    pub fn mass_times(&self, theta: &Quat, at: &InertiaAt, acc: &[f64], out: &mut [f64]) {
        let nm = self.nm;
        let a = rotation(theta);
        let gb = g_bar(theta);
        let rdd = V3::new(acc[0], acc[1], acc[2]);
        let alpha = gb * Quat::new(acc[3], acc[4], acc[5], acc[6]);
        let qfdd = &acc[7..7 + nm];
        let b = a.transpose() * rdd;
        let sq = V3::new(
            dot(&self.s_bar[0], qfdd),
            dot(&self.s_bar[1], qfdd),
            dot(&self.s_bar[2], qfdd),
        );
        let shq = V3::new(
            dot(&at.s_hat[0], qfdd),
            dot(&at.s_hat[1], qfdd),
            dot(&at.s_hat[2], qfdd),
        );
        let r = self.mass * rdd + a * (sq - at.u.cross(&alpha));
        let t = gb.transpose() * (at.u.cross(&b) + at.j * alpha + shq);
        out[..3].copy_from_slice(r.as_slice());
        out[3..7].copy_from_slice(t.as_slice());
        let of = &mut out[7..7 + nm];
        gemv_cm(&self.m_ff_cm, qfdd, of);
        for c in 0..nm {
            of[c] += self.s_bar[0][c] * b.x
                + self.s_bar[1][c] * b.y
                + self.s_bar[2][c] * b.z
                + at.s_hat[0][c] * alpha.x
                + at.s_hat[1][c] * alpha.y
                + at.s_hat[2][c] * alpha.z;
        }
    }

    /// Quadratic velocity vector `Q_v` of eqs. (14)–(16) (module docs) into `out`.
    pub fn quadratic_velocity(
        &self,
        theta: &Quat,
        at: &mut InertiaAt,
        qd: &[f64],
        out: &mut [f64],
    ) {
        let nm = self.nm;
        let a = rotation(theta);
        let gb = g_bar(theta);
        let w = gb * Quat::new(qd[3], qd[4], qd[5], qd[6]);
        let qfd = &qd[7..7 + nm];
        let wb = V3::new(
            dot(&self.s_bar[0], qfd),
            dot(&self.s_bar[1], qfd),
            dot(&self.s_bar[2], qfd),
        );
        let q = M3::from_fn(|k, l| dot(&at.p[3 * k + l], qfd));
        let r = -(a * (w.cross(&w.cross(&at.u)) + 2.0 * w.cross(&wb)));
        let t =
            gb.transpose() * (-w.cross(&(at.j * w)) - 2.0 * (w * q.trace() - q.transpose() * w));
        out[..3].copy_from_slice(r.as_slice());
        out[3..7].copy_from_slice(t.as_slice());
        let w2 = w.norm_squared();
        gemv_cm(&self.stack_skew, qfd, &mut at.skq);
        let mut ww = [0.0; 9];
        for k in 0..3 {
            for l in 0..3 {
                ww[3 * l + k] = w[k] * w[l] - if k == l { w2 } else { 0.0 };
            }
        }
        let of = &mut out[7..7 + nm];
        for c in 0..nm {
            let s: f64 = (0..9).map(|b| ww[b] * at.p[b][c]).sum();
            let g = w[0] * at.skq[c] + w[1] * at.skq[nm + c] + w[2] * at.skq[2 * nm + c];
            of[c] = -s - 2.0 * g;
        }
    }

    /// Generalised gravity force `[m g, Ḡᵀ(u × Aᵀg), S̄ᵀ Aᵀ g]` (eq. 20 integrated
    /// over the body) into `out`; returns the potential `−gᵀ(m R + A u)`.
    pub fn gravity(&self, q: &[f64], at: &InertiaAt, g: &V3, out: &mut [f64]) -> f64 {
        let theta = Quat::new(q[3], q[4], q[5], q[6]);
        let a = rotation(&theta);
        let gb = g_bar(&theta);
        let gl = a.transpose() * g;
        let r = self.mass * g;
        let t = gb.transpose() * at.u.cross(&gl);
        out[..3].copy_from_slice(r.as_slice());
        out[3..7].copy_from_slice(t.as_slice());
        for c in 0..self.nm {
            out[7 + c] =
                self.s_bar[0][c] * gl.x + self.s_bar[1][c] * gl.y + self.s_bar[2][c] * gl.z;
        }
        let rr = V3::new(q[0], q[1], q[2]);
        -g.dot(&(self.mass * rr + a * at.u))
    }

    /// Linear momentum `∫ρ ṙ dV = m Ṙ + A (ω̄ × u + S̄ q̇_f)` and angular
    /// momentum about the global origin
    /// `∫ρ r × ṙ dV = R × p + A [u × (AᵀṘ) + J ω̄ + Ŝ q̇_f]`.
    pub fn momenta(&self, q: &[f64], qd: &[f64], at: &InertiaAt) -> (V3, V3) {
        let theta = Quat::new(q[3], q[4], q[5], q[6]);
        let a = rotation(&theta);
        let w = g_bar(&theta) * Quat::new(qd[3], qd[4], qd[5], qd[6]);
        let qfd = &qd[7..7 + self.nm];
        let rd = V3::new(qd[0], qd[1], qd[2]);
        let wb = V3::new(
            dot(&self.s_bar[0], qfd),
            dot(&self.s_bar[1], qfd),
            dot(&self.s_bar[2], qfd),
        );
        let shq = V3::new(
            dot(&at.s_hat[0], qfd),
            dot(&at.s_hat[1], qfd),
            dot(&at.s_hat[2], qfd),
        );
        let p = self.mass * rd + a * (w.cross(&at.u) + wb);
        let hb = at.u.cross(&(a.transpose() * rd)) + at.j * w + shq;
        let r = V3::new(q[0], q[1], q[2]);
        (p, r.cross(&p) + a * hb)
    }

    /// Kinetic energy `½ q̇ᵀ M q̇` (eq. 11).
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64], at: &InertiaAt) -> f64 {
        let theta = Quat::new(q[3], q[4], q[5], q[6]);
        let mut mq = vec![0.0; self.nq()];
        self.mass_times(&theta, at, qd, &mut mq);
        0.5 * dot(&mq, qd)
    }

    /// Convenience: the dense mass matrix at `q = [R, θ, q_f]` (allocates).
    pub fn mass_matrix(&self, q: &[f64]) -> Mat<f64> {
        let n = self.nq();
        let mut at = self.workspace();
        self.eval(&q[7..], &mut at);
        let mut buf = vec![0.0; n * n];
        self.mass_matrix_into(&Quat::new(q[3], q[4], q[5], q[6]), &at, &mut buf);
        Mat::from_fn(n, n, |i, j| buf[i * n + j])
    }

    /// Convenience: `Q_v` at `(q, q̇)` (allocates).
    pub fn quadratic_velocity_at(&self, q: &[f64], qd: &[f64]) -> Vec<f64> {
        let mut at = self.workspace();
        self.eval(&q[7..], &mut at);
        let mut out = vec![0.0; self.nq()];
        self.quadratic_velocity(&Quat::new(q[3], q[4], q[5], q[6]), &mut at, qd, &mut out);
        out
    }
}
