//! Shared helpers of the runtime tests: a tiny "FE model" (nodes, a
//! consistent scalar mass matrix, made-up mode shapes) whose inertia
//! invariants are plain sums, so the full kinetic energy
//! `T = ½ Σ_ij Ms_ij ṙ_i·ṙ_j` is available as an exact reference.
#![allow(dead_code, clippy::needless_range_loop)]

use faer::Mat;
use ffr_reduce::body::{Interface, Invariants};
use ffr_reduce::reduce::Coupling;
use ffr_reduce::runtime::{BodyInit, Integrator, State, System};

/// Deterministic pseudo-random numbers in [-1, 1).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407)
            | 1)
    }
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Nodes `x` (body frame), scalar mass `ms` (n × n, SPD) and basis `phi`
/// (3n × m, node-major).
pub struct FeModel {
    pub x: Vec<[f64; 3]>,
    pub ms: Vec<Vec<f64>>,
    pub phi: Vec<Vec<f64>>,
}

impl FeModel {
    pub fn n(&self) -> usize {
        self.x.len()
    }
    pub fn m(&self) -> usize {
        self.phi[0].len()
    }

    /// `u ↦ uᵀ (Ms ⊗ I3) w` for two nodal vector fields (3n).
    pub fn m_dot(&self, u: &[f64], w: &[f64]) -> f64 {
        let n = self.n();
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                if self.ms[i][j] != 0.0 {
                    for k in 0..3 {
                        s += self.ms[i][j] * u[3 * i + k] * w[3 * j + k];
                    }
                }
            }
        }
        s
    }

    pub fn column(&self, c: usize) -> Vec<f64> {
        self.phi.iter().map(|r| r[c]).collect()
    }

    pub fn set_column(&mut self, c: usize, v: &[f64]) {
        for (r, x) in self.phi.iter_mut().zip(v) {
            r[c] = *x;
        }
    }

    /// The six rigid-body fields: translations, then rotations `e_k × x`.
    pub fn rigid_fields(&self) -> Vec<Vec<f64>> {
        let n = self.n();
        let mut out = Vec::new();
        for k in 0..3 {
            let mut v = vec![0.0; 3 * n];
            for i in 0..n {
                v[3 * i + k] = 1.0;
            }
            out.push(v);
        }
        for k in 0..3 {
            let mut v = vec![0.0; 3 * n];
            for i in 0..n {
                let x = self.x[i];
                let e = [
                    (k == 0) as i32 as f64,
                    (k == 1) as i32 as f64,
                    (k == 2) as i32 as f64,
                ];
                let c = [
                    e[1] * x[2] - e[2] * x[1],
                    e[2] * x[0] - e[0] * x[2],
                    e[0] * x[1] - e[1] * x[0],
                ];
                v[3 * i..3 * i + 3].copy_from_slice(&c);
            }
            out.push(v);
        }
        out
    }

    /// M-orthonormalises the basis after removing the fields in `against`
    /// (Gram–Schmidt twice).
    pub fn orthonormalise(&mut self, against: &[Vec<f64>]) {
        let mut basis: Vec<Vec<f64>> = Vec::new();
        for f in against {
            let mut v = f.clone();
            for _ in 0..2 {
                for b in &basis {
                    let d = self.m_dot(b, &v);
                    v.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
                }
            }
            let nrm = self.m_dot(&v, &v).sqrt();
            v.iter_mut().for_each(|x| *x /= nrm);
            basis.push(v);
        }
        for c in 0..self.m() {
            let mut v = self.column(c);
            for _ in 0..2 {
                for b in &basis {
                    let d = self.m_dot(b, &v);
                    v.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
                }
            }
            let nrm = self.m_dot(&v, &v).sqrt();
            v.iter_mut().for_each(|x| *x /= nrm);
            self.set_column(c, &v);
            basis.push(v);
        }
    }

    /// Moves the nodes so that the centre of mass is at the origin.
    pub fn center(&mut self) {
        let n = self.n();
        let mut c = [0.0; 3];
        let mut m = 0.0;
        for i in 0..n {
            for j in 0..n {
                m += self.ms[i][j];
                for k in 0..3 {
                    c[k] += self.ms[i][j] * self.x[i][k];
                }
            }
        }
        for x in self.x.iter_mut() {
            for k in 0..3 {
                x[k] -= c[k] / m;
            }
        }
    }

    /// Invariants by their definitions (DESIGN.md table) with the given
    /// K_ff and D_ff.
    pub fn invariants(&self, k_ff: Mat<f64>, d_ff: Mat<f64>) -> Invariants {
        let n = self.n();
        let m = self.m();
        let ones = vec![1.0; n];
        let xk = |k: usize| (0..n).map(|i| self.x[i][k]).collect::<Vec<_>>();
        let phik = |k: usize, c: usize| (0..n).map(|i| self.phi[3 * i + k][c]).collect::<Vec<_>>();
        let q = |a: &[f64], b: &[f64]| {
            let mut s = 0.0;
            for i in 0..n {
                for j in 0..n {
                    s += a[i] * self.ms[i][j] * b[j];
                }
            }
            s
        };
        let mass = q(&ones, &ones);
        let first_moment = [q(&xk(0), &ones), q(&xk(1), &ones), q(&xk(2), &ones)];
        let mut second_moment = [[0.0; 3]; 3];
        for k in 0..3 {
            for l in 0..3 {
                second_moment[k][l] = q(&xk(k), &xk(l));
            }
        }
        let s_bar = Mat::from_fn(3, m, |k, c| q(&ones, &phik(k, c)));
        let s_kl: [Mat<f64>; 9] = std::array::from_fn(|kl| {
            Mat::from_fn(m, m, |a, b| q(&phik(kl / 3, a), &phik(kl % 3, b)))
        });
        let i_kl: [Vec<f64>; 9] =
            std::array::from_fn(|kl| (0..m).map(|c| q(&xk(kl / 3), &phik(kl % 3, c))).collect());
        let m_ff = Mat::from_fn(m, m, |a, b| {
            s_kl[0][(a, b)] + s_kl[4][(a, b)] + s_kl[8][(a, b)]
        });
        Invariants {
            mass,
            first_moment,
            second_moment,
            s_bar,
            s_kl,
            i_kl,
            m_ff,
            k_ff,
            d_ff,
        }
    }

    /// The interface of node `i` (RBE2-like: its translation shapes; the
    /// rotation shapes are given).
    pub fn node_interface(&self, name: &str, i: usize, rotation: Mat<f64>) -> Interface {
        let m = self.m();
        Interface {
            name: name.into(),
            coupling: Coupling::Rbe2,
            position: self.x[i],
            translation: Mat::from_fn(3, m, |k, c| self.phi[3 * i + k][c]),
            rotation,
        }
    }
}

/// A random model: `n` nodes in a box of size `dims`, a random consistent
/// (diagonally dominant, SPD) scalar mass of total about `mass`, `m` random
/// shapes of magnitude `amp`.
pub fn random_model(
    rng: &mut Rng,
    n: usize,
    m: usize,
    dims: [f64; 3],
    mass: f64,
    amp: f64,
) -> FeModel {
    let x: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            [
                dims[0] * rng.next(),
                dims[1] * rng.next(),
                dims[2] * rng.next(),
            ]
        })
        .collect();
    let mut ms = vec![vec![0.0; n]; n];
    let mi = mass / n as f64;
    for i in 0..n {
        for j in 0..i {
            if rng.next() > 0.3 {
                let v = 0.1 * mi * rng.next() / n as f64;
                ms[i][j] = v;
                ms[j][i] = v;
            }
        }
    }
    for i in 0..n {
        let off: f64 = (0..n).filter(|&j| j != i).map(|j| ms[i][j].abs()).sum();
        ms[i][i] = mi * (1.0 + 0.3 * rng.next()) + off;
    }
    let phi = (0..3 * n)
        .map(|_| (0..m).map(|_| amp * rng.next()).collect())
        .collect();
    FeModel { x, ms, phi }
}

/// `diag(d)` as a faer matrix.
pub fn diag(d: &[f64]) -> Mat<f64> {
    Mat::from_fn(d.len(), d.len(), |i, j| if i == j { d[i] } else { 0.0 })
}

/// A straight "beam" along x from 0 to `len`: `n` cross-sections of four
/// lumped nodes at (±w/2, ±w/2), lumped masses, and `m` bending-like shapes
/// `sin((2c+1)πx/2L)`-ish that vanish at x = 0 (clamped there), then
/// M-orthonormalised; K_ff = diag(ω²).
pub fn beam_model(n: usize, len: f64, w: f64, mass: f64, m: usize) -> FeModel {
    let mut x = Vec::new();
    for s in 0..n {
        let xs = len * s as f64 / (n - 1) as f64;
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            x.push([xs, 0.5 * w * a, 0.5 * w * b]);
        }
    }
    let nn = x.len();
    let mut ms = vec![vec![0.0; nn]; nn];
    for i in 0..nn {
        let s = i / 4;
        let end = s == 0 || s == n - 1;
        ms[i][i] = mass / (4.0 * (n - 1) as f64) * if end { 0.5 } else { 1.0 };
    }
    let mut phi = vec![vec![0.0; m]; 3 * nn];
    for c in 0..m {
        let dir = if c % 2 == 0 { 2 } else { 1 };
        let kk = (c / 2) as f64;
        for i in 0..nn {
            let xi = x[i][0] / len;
            let k = (2.0 * kk + 1.0) * std::f64::consts::PI / 2.0;
            let wdef = 1.0 - (k * xi).cos() + 0.1 * (kk + 1.0) * xi * xi;
            let slope = (k * (k * xi).sin() + 0.2 * (kk + 1.0) * xi) / len;
            phi[3 * i + dir][c] = wdef;
            // rotation of the cross-section: axial displacement −y·slope (or −z·slope)
            phi[3 * i][c] = -x[i][dir] * slope;
        }
    }
    let mut fe = FeModel { x, ms, phi };
    fe.orthonormalise(&[]);
    fe
}

/// A `Body` (as a body file holds it) from a test model: invariants by
/// definition, the given interfaces, and, if `elements`, full modes with
/// hexahedra between consecutive groups of four nodes (the cross-sections of
/// [`beam_model`]).
pub fn synthetic_body(
    fe: &FeModel,
    k_ff: Mat<f64>,
    d_ff: Mat<f64>,
    interfaces: Vec<Interface>,
    elements: bool,
) -> ffr_reduce::body::Body {
    use ffr_reduce::body::{Body, BodyMetadata, ElementSet, FullModes};
    use ffr_reduce::reduce::{ModeInfo, ModeKind};
    let m = fe.m();
    let inv = fe.invariants(k_ff.clone(), d_ff);
    let modes = (0..m)
        .map(|i| ModeInfo {
            frequency_hz: k_ff[(i, i)].max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
            kind: ModeKind::Elastic,
        })
        .collect();
    let full_modes = elements.then(|| {
        let n = fe.n();
        let sections = n / 4;
        let mut connectivity = Vec::new();
        for s in 0..sections - 1 {
            connectivity.extend((0..4).map(|k| 4 * s + k));
            connectivity.extend((0..4).map(|k| 4 * (s + 1) + k));
        }
        FullModes {
            node_tags: (1..=n as u64).collect(),
            positions: fe.x.clone(),
            modes: Mat::from_fn(3 * n, m, |r, c| fe.phi[r][c]),
            elements: vec![ElementSet {
                kind: ffr_reduce::mesh::ElementKind::Hex8,
                tags: (1..sections as u64).collect(),
                connectivity,
            }],
            lumped_mass: (0..n).map(|i| fe.ms[i][i]).collect(),
        }
    });
    Body {
        metadata: BodyMetadata {
            tool_version: "test".into(),
            mesh_name: "synthetic".into(),
            frame_axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            modes,
            ..Default::default()
        },
        invariants: inv,
        interfaces,
        full_modes,
        stiffening: None,
    }
}

/// The initial state of `sys` for the per-body initial conditions `inits`.
pub fn state_of(sys: &System, inits: &[BodyInit]) -> State {
    let n = sys.nq();
    let (mut q, mut v) = (vec![0.0; n], vec![0.0; n]);
    for (i, init) in inits.iter().enumerate() {
        sys.set_initial(i, init, &mut q, &mut v).unwrap();
    }
    State {
        t: 0.0,
        q,
        v,
        qdd: vec![],
        lambda: vec![],
    }
}

/// Largest joint or Euler-parameter constraint violation at the current step.
pub fn max_violation(it: &mut Integrator) -> f64 {
    let (t, q) = (it.state.t, it.state.q.clone());
    let (j, b) = it.sys.violations(t, &q);
    j.iter().chain(&b).fold(0.0f64, |m, x| m.max(*x))
}
