//! Shared helpers of the reduction tests (`mod reduce_support;` in the
//! `reduce_*` and `config` test files; no tests of its own).
#![allow(dead_code)]

use faer::sparse::SparseColMat;
use faer::Mat;
use ffr_reduce::fem::{self, Assembly, Material, MaterialAssignment};
use ffr_reduce::mesh::{ElementBlock, ElementKind, Mesh, PhysicalGroup};
use ffr_reduce::reduce::{Coupling, InterfaceSpec};
use std::collections::HashMap;
use std::path::PathBuf;

/// A structured hex20 mesh of `[0, L] × [0, W] × [0, H]` with `n` elements
/// per axis (gmsh hex20 node order), optionally rotated about z by `angle`
/// (radians) about the origin. Groups: volume `beam`; surfaces `fixed`
/// (x = 0) and `tip` (x = L); points `C` (0, W/2, 0) and `D` (L, W/2, 0)
/// when `n[1]` is even.
pub fn beam_hex20(dims: [f64; 3], n: [usize; 3], angle: f64) -> Mesh {
    let g = [2 * n[0], 2 * n[1], 2 * n[2]];
    let mut index: HashMap<[usize; 3], usize> = HashMap::new();
    let mut nodes = Vec::new();
    for k in 0..=g[2] {
        for j in 0..=g[1] {
            for i in 0..=g[0] {
                let odd = (i % 2) + (j % 2) + (k % 2);
                if odd <= 1 {
                    index.insert([i, j, k], nodes.len());
                    let x = [
                        dims[0] * i as f64 / g[0] as f64,
                        dims[1] * j as f64 / g[1] as f64,
                        dims[2] * k as f64 / g[2] as f64,
                    ];
                    let (c, s) = (angle.cos(), angle.sin());
                    nodes.push([c * x[0] - s * x[1], s * x[0] + c * x[1], x[2]]);
                }
            }
        }
    }
    let corners: [[usize; 3]; 8] = [
        [0, 0, 0],
        [2, 0, 0],
        [2, 2, 0],
        [0, 2, 0],
        [0, 0, 2],
        [2, 0, 2],
        [2, 2, 2],
        [0, 2, 2],
    ];
    let edges: [(usize, usize); 12] = [
        (0, 1),
        (0, 3),
        (0, 4),
        (1, 2),
        (1, 5),
        (2, 3),
        (2, 6),
        (3, 7),
        (4, 5),
        (4, 7),
        (5, 6),
        (6, 7),
    ];
    let mut conn = Vec::new();
    for ez in 0..n[2] {
        for ey in 0..n[1] {
            for ex in 0..n[0] {
                let base = [2 * ex, 2 * ey, 2 * ez];
                let at = |o: [usize; 3]| index[&[base[0] + o[0], base[1] + o[1], base[2] + o[2]]];
                for c in corners {
                    conn.push(at(c));
                }
                for (a, b) in edges {
                    let m = [0, 1, 2].map(|d| (corners[a][d] + corners[b][d]) / 2);
                    conn.push(at(m));
                }
            }
        }
    }
    let ne = n[0] * n[1] * n[2];
    let nn = nodes.len();
    let on = |pred: &dyn Fn(&[usize; 3]) -> bool| -> Vec<usize> {
        let mut v: Vec<usize> = index
            .iter()
            .filter(|(ijk, _)| pred(ijk))
            .map(|(_, &a)| a)
            .collect();
        v.sort_unstable();
        v
    };
    let mut groups = vec![
        PhysicalGroup {
            dim: 3,
            tag: 1,
            name: "beam".into(),
            entities: vec![1],
            element_count: ne,
            nodes: (0..nn).collect(),
        },
        PhysicalGroup {
            dim: 2,
            tag: 2,
            name: "fixed".into(),
            entities: vec![1],
            element_count: n[1] * n[2],
            nodes: on(&|p| p[0] == 0),
        },
        PhysicalGroup {
            dim: 2,
            tag: 3,
            name: "tip".into(),
            entities: vec![2],
            element_count: n[1] * n[2],
            nodes: on(&|p| p[0] == g[0]),
        },
    ];
    if n[1] % 2 == 0 {
        groups.insert(
            0,
            PhysicalGroup {
                dim: 0,
                tag: 4,
                name: "C".into(),
                entities: vec![1],
                element_count: 1,
                nodes: vec![index[&[0, g[1] / 2, 0]]],
            },
        );
        groups.insert(
            1,
            PhysicalGroup {
                dim: 0,
                tag: 5,
                name: "D".into(),
                entities: vec![2],
                element_count: 1,
                nodes: vec![index[&[g[0], g[1] / 2, 0]]],
            },
        );
    }
    Mesh {
        path: PathBuf::from("beam_hex20.msh"),
        node_tags: (1..=nn as u64).collect(),
        nodes,
        blocks: vec![ElementBlock {
            kind: ElementKind::Hex20,
            tags: (1..=ne as u64).collect(),
            entities: vec![1; ne],
            connectivity: conn,
        }],
        groups,
        dropped_nodes: 0,
        warnings: vec![],
    }
}

/// Assembles with steel.
pub fn assemble(mesh: &Mesh) -> Assembly {
    fem::assemble(mesh, &MaterialAssignment::uniform(Material::STEEL)).expect("assembly")
}

/// An interface spec at the group's centroid.
pub fn iface(name: &str, coupling: Coupling) -> InterfaceSpec {
    InterfaceSpec {
        name: name.into(),
        coupling,
        master: None,
    }
}

/// No progress output.
pub fn quiet(_: ffr_reduce::reduce::ReduceProgress) {}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// `Φᵀ A Φ` (dense) for a sparse symmetric `A`.
pub fn project(a: &SparseColMat<usize, f64>, phi: &Mat<f64>) -> Mat<f64> {
    let ap = a * phi;
    phi.transpose() * ap
}

/// Euler–Bernoulli frequency [Hz] for `βL`, steel, rectangular section `w × h`, bending about the `h` axis.
pub fn euler_bernoulli_hz(beta_l: f64, l: f64, w: f64, h: f64) -> f64 {
    let m = Material::STEEL;
    let area = w * h;
    let i = w * h.powi(3) / 12.0;
    (beta_l / l).powi(2) * (m.youngs_modulus * i / (m.density * area)).sqrt()
        / (2.0 * std::f64::consts::PI)
}

/// Timoshenko pinned–pinned frequency [Hz] of mode `n` (exact, lower branch),
/// steel, square section of side `h`, shear coefficient `κ = 10(1+ν)/(12+11ν)`.
pub fn timoshenko_pinned_hz(n: usize, l: f64, h: f64) -> f64 {
    let mat = Material::STEEL;
    let (e, rho, nu) = (mat.youngs_modulus, mat.density, mat.poisson_ratio);
    let g = e / (2.0 * (1.0 + nu));
    let kappa = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu);
    let a = h * h;
    let i = h.powi(4) / 12.0;
    let k = n as f64 * std::f64::consts::PI / l;
    // (ρ²I/κG) ω⁴ − (ρA + ρI k² (1 + E/κG)) ω² + EI k⁴ = 0
    let qa = rho * rho * i / (kappa * g);
    let qb = -(rho * a + rho * i * k * k * (1.0 + e / (kappa * g)));
    let qc = e * i * k.powi(4);
    let w2 = (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
    w2.sqrt() / (2.0 * std::f64::consts::PI)
}

/// First-order Timoshenko correction of an Euler–Bernoulli frequency:
/// `f ≈ f_EB (1 − ½ (β r)² (1 + E/κG))`, `r² = I/A` (square section `h`).
pub fn timoshenko_corrected_hz(beta_l: f64, l: f64, h: f64) -> f64 {
    let mat = Material::STEEL;
    let nu = mat.poisson_ratio;
    let kappa = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu);
    let e_over_kg = 2.0 * (1.0 + nu) / kappa;
    let r2 = h * h / 12.0;
    let b = beta_l / l;
    euler_bernoulli_hz(beta_l, l, h, h) * (1.0 - 0.5 * b * b * r2 * (1.0 + e_over_kg))
}

/// End condition of a Timoshenko beam.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    Clamped,
    Pinned,
    Free,
}

/// The lowest `count` bending frequencies [Hz] of a Timoshenko beam (steel,
/// square section `h`, `κ = 10(1+ν)/(12+11ν)`), solved exactly: the state
/// `y = [w, w', ψ, ψ']` obeys `y' = A(ω) y` with
/// `w'' = ψ' − (ρω²/κG) w`, `ψ'' = −(κGA/EI)(w' − ψ) − (ρω²/E) ψ`, so
/// `y(L) = e^{A L} y(0)`; the frequencies are the roots of the 2 × 2
/// boundary determinant (clamped: `w = ψ = 0`; pinned: `w = ψ' = 0`;
/// free: `w' − ψ = ψ' = 0`), bracketed on a fine grid and bisected.
pub fn timoshenko_hz(left: End, right: End, l: f64, h: f64, count: usize) -> Vec<f64> {
    use nalgebra::{Matrix2, Matrix4, Vector4};
    let mat = Material::STEEL;
    let (e, rho, nu) = (mat.youngs_modulus, mat.density, mat.poisson_ratio);
    let g = e / (2.0 * (1.0 + nu));
    let kappa = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu);
    let (a, i) = (h * h, h.powi(4) / 12.0);
    // y(0) = B c for the two free constants c, per end condition
    let start = |end: End| -> [Vector4<f64>; 2] {
        match end {
            End::Clamped => [
                Vector4::new(0.0, 1.0, 0.0, 0.0),
                Vector4::new(0.0, 0.0, 0.0, 1.0),
            ],
            End::Pinned => [
                Vector4::new(0.0, 1.0, 0.0, 0.0),
                Vector4::new(0.0, 0.0, 1.0, 0.0),
            ],
            End::Free => [
                Vector4::new(1.0, 0.0, 0.0, 0.0),
                Vector4::new(0.0, 1.0, 1.0, 0.0),
            ],
        }
    };
    // conditions at x = L as row vectors on y(L)
    let ends = |end: End| -> [Vector4<f64>; 2] {
        match end {
            End::Clamped => [
                Vector4::new(1.0, 0.0, 0.0, 0.0),
                Vector4::new(0.0, 0.0, 1.0, 0.0),
            ],
            End::Pinned => [
                Vector4::new(1.0, 0.0, 0.0, 0.0),
                Vector4::new(0.0, 0.0, 0.0, 1.0),
            ],
            End::Free => [
                Vector4::new(0.0, 1.0, -1.0, 0.0),
                Vector4::new(0.0, 0.0, 0.0, 1.0),
            ],
        }
    };
    let det = |f: f64| -> f64 {
        let w2 = (2.0 * std::f64::consts::PI * f).powi(2);
        #[rustfmt::skip]
        let m = Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            -rho * w2 / (kappa * g), 0.0, 0.0, 1.0,
            0.0, 0.0, 0.0, 1.0,
            0.0, -kappa * g * a / (e * i), kappa * g * a / (e * i) - rho * w2 / e, 0.0,
        );
        let t = (m * l).exp();
        let (b, c) = (start(left), ends(right));
        let d = Matrix2::from_fn(|r, k| c[r].dot(&(t * b[k])));
        d.determinant()
    };
    let mut roots = Vec::new();
    let df = 0.25;
    let mut f0 = df;
    let mut d0 = det(f0);
    while roots.len() < count && f0 < 1e6 {
        let f1 = f0 + df;
        let d1 = det(f1);
        if d0 == 0.0 || d0.signum() != d1.signum() {
            let (mut lo, mut hi, mut dlo) = (f0, f1, d0);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                let dm = det(mid);
                if dm.signum() == dlo.signum() {
                    lo = mid;
                    dlo = dm;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        f0 = f1;
        d0 = d1;
    }
    roots
}

/// The mean-axis residuals of each column of `modes` (nodal shapes in body
/// axes at the body-frame nodes `nodes`), computed here from the assembled
/// `M` (isotropic, `M_s ⊗ I₃`, so body and mesh axes give the same
/// integrals), independently of `reduce::mean_axis_check`:
/// `max_j |∫ρ u_j dV| / √(m ∫ρ|u_j|² dV)` and
/// `max_j |∫ρ x̄ × u_j dV| / √(∫ρ|x̄|² dV ∫ρ|u_j|² dV)`.
pub fn mean_axis_residuals(asm: &Assembly, nodes: &[[f64; 3]], modes: &Mat<f64>) -> (f64, f64) {
    let m = asm.mass();
    let n = nodes.len();
    let mphi = &m * modes;
    let x = Mat::from_fn(3 * n, 1, |i, _| nodes[i / 3][i % 3]);
    let ones = Mat::from_fn(3 * n, 1, |i, _| if i % 3 == 0 { 1.0 } else { 0.0 });
    let mass: f64 = (&ones.transpose() * (&m * &ones))[(0, 0)];
    let polar: f64 = (&x.transpose() * (&m * &x))[(0, 0)];
    let (mut et, mut er) = (0.0f64, 0.0f64);
    for j in 0..modes.ncols() {
        let (mut lin, mut ang, mut energy) = ([0.0f64; 3], [0.0f64; 3], 0.0);
        for a in 0..n {
            let f = [0, 1, 2].map(|k| mphi[(3 * a + k, j)]);
            let p = nodes[a];
            for k in 0..3 {
                lin[k] += f[k];
                energy += modes[(3 * a + k, j)] * f[k];
            }
            ang[0] += p[1] * f[2] - p[2] * f[1];
            ang[1] += p[2] * f[0] - p[0] * f[2];
            ang[2] += p[0] * f[1] - p[1] * f[0];
        }
        let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        et = et.max(norm(lin) / (mass * energy).sqrt());
        er = er.max(norm(ang) / (polar * energy).sqrt());
    }
    (et, er)
}

/// Asserts the mean-axis conditions `∫ρ u_f dV = 0`, `∫ρ x̄ × u_f dV = 0`
/// of every mode of `b` to 1e-10 relative ([`mean_axis_residuals`]).
pub fn assert_mean_axes(asm: &Assembly, b: &ffr_reduce::reduce::ReducedBasis) {
    let (et, er) = mean_axis_residuals(asm, &b.nodes, &b.modes);
    assert!(
        et < 1e-10 && er < 1e-10,
        "mean-axis residuals {et:e}, {er:e}"
    );
}
