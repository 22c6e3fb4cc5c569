//! A reduced basis built without the `reduce` module, for the body tests and
//! the `write_body` / `body_bench` examples: free-free modes from
//! `eigen::solve` with the rigid modes dropped, in a chosen body frame, and
//! interfaces as least-squares rigid fits of physical groups (not RBE2/RBE3:
//! only the data flow is tested here).
#![allow(dead_code)]

use faer::Mat;
use ffr_reduce::eigen::{self, EigenOptions};
use ffr_reduce::fem::{self, Assembly, MassProperties, MaterialAssignment};
use ffr_reduce::mesh::Mesh;
use ffr_reduce::reduce::{BodyFrame, Coupling, Interface, ModeInfo, ModeKind, ReducedBasis};

/// Where the test body frame sits.
#[derive(Clone, Copy, Debug)]
pub enum Frame {
    /// The mesh frame.
    Mesh,
    /// Origin at the centre of mass, mesh axes.
    CenterOfMass,
    /// Origin at the centre of mass, axes rotated by `axes` (rows).
    Rotated([[f64; 3]; 3]),
}

/// A rotation matrix (rows = body axes in mesh coordinates) about `axis` by `angle`.
pub fn rotation(axis: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let a = [axis[0] / n, axis[1] / n, axis[2] / n];
    let (s, c) = angle.sin_cos();
    let k = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let kk: f64 = (0..3).map(|t| k[i][t] * k[t][j]).sum();
            r[i][j] = if i == j { 1.0 } else { 0.0 } + s * k[i][j] + (1.0 - c) * kk;
        }
    }
    r
}

/// Assembles `mesh` and computes `modes` elastic free-free modes.
pub fn free_basis(
    mesh: &Mesh,
    materials: &MaterialAssignment,
    modes: usize,
    frame: Frame,
    interfaces: &[&str],
) -> (Assembly, ReducedBasis) {
    let asm = fem::assemble(mesh, materials).expect("assembly");
    let m = asm.mass();
    let sol = if asm.dof_count() <= DENSE_DOFS {
        dense_modes(&asm, modes)
    } else {
        let opts = EigenOptions {
            count: modes,
            exclude_rigid: true,
            ..Default::default()
        };
        match eigen::solve(asm.stiffness.as_ref(), m.as_ref(), &opts, &mut |_| {}) {
            Ok(s) => Modes {
                eigenvalues: s.eigenvalues,
                modes: s.modes,
                rigid: s.rigid,
            },
            Err(e) if asm.dof_count() <= DENSE_FALLBACK_DOFS => {
                eprintln!("body_common: eigen::solve failed ({e}); dense fallback");
                dense_modes(&asm, modes)
            }
            Err(e) => panic!("eigen: {e}"),
        }
    };
    let elastic: Vec<usize> = (0..sol.eigenvalues.len())
        .filter(|&j| !sol.rigid[j])
        .take(modes)
        .collect();
    assert_eq!(elastic.len(), modes, "not enough elastic modes");
    let mp = MassProperties::from_scalar_mass(&asm.scalar_mass, &mesh.nodes);
    let body_frame = match frame {
        Frame::Mesh => BodyFrame::identity(),
        Frame::CenterOfMass => BodyFrame {
            origin: mp.center_of_mass,
            ..BodyFrame::identity()
        },
        Frame::Rotated(axes) => BodyFrame {
            origin: mp.center_of_mass,
            axes,
        },
    };
    let a = body_frame.axes;
    let n = mesh.nodes.len();
    let nodes: Vec<[f64; 3]> = mesh.nodes.iter().map(|&x| body_frame.to_body(x)).collect();
    let phi_ritz = rayleigh_ritz(
        &asm,
        Mat::from_fn(3 * n, modes, |r, j| sol.modes[(r, elastic[j])]),
    );
    let phi = Mat::from_fn(3 * n, modes, |r, j| {
        let (i, c) = (r / 3, r % 3);
        (0..3).map(|t| a[c][t] * phi_ritz[(3 * i + t, j)]).sum()
    });
    // K_ff = Φᵀ K Φ and M_ff = Φᵀ M Φ of the stored (rotated) basis, as the
    // reduce stage computes them; frequencies √(k_ii / m_ii) / 2π.
    let phi_mesh = phi_ritz;
    let stiffness = project(asm.stiffness.as_ref(), &phi_mesh);
    let mass = project(m.as_ref(), &phi_mesh);
    let mode_info = (0..modes)
        .map(|j| ModeInfo {
            frequency_hz: (stiffness[(j, j)] / mass[(j, j)]).max(0.0).sqrt()
                / (2.0 * std::f64::consts::PI),
            kind: ModeKind::Elastic,
        })
        .collect();
    let interfaces = interfaces
        .iter()
        .map(|name| {
            let g = mesh
                .groups
                .iter()
                .find(|g| g.name == *name)
                .unwrap_or_else(|| panic!("no group {name}"));
            rigid_fit(name, &g.nodes, &nodes, &phi)
        })
        .collect();
    let basis = ReducedBasis {
        frame: body_frame,
        nodes,
        node_tags: mesh.node_tags.clone(),
        modes: phi,
        stiffness,
        mass,
        mode_info,
        interfaces,
        stiffening: None,
    };
    (asm, basis)
}

/// `Φ K Φ`-products of a sparse matrix: `Aᵀ S A` (symmetrised).
fn project(s: faer::sparse::SparseColMatRef<'_, usize, f64>, a: &Mat<f64>) -> Mat<f64> {
    let mut y = Mat::zeros(a.nrows(), a.ncols());
    faer::sparse::linalg::matmul::sparse_dense_matmul(
        y.as_mut(),
        faer::Accum::Replace,
        s,
        a.as_ref(),
        1.0,
        faer::Par::Seq,
    );
    let p = a.transpose() * &y;
    Mat::from_fn(a.ncols(), a.ncols(), |i, j| 0.5 * (p[(i, j)] + p[(j, i)]))
}

/// Rayleigh–Ritz on span(Φ): the reduced problem `(ΦᵀKΦ, ΦᵀMΦ)` solved
/// densely, `Φ ← Φ L⁻ᵀ Q`, so that the returned basis is M-orthonormal and
/// K-diagonal to rounding; ascending, each column's largest entry positive.
pub fn rayleigh_ritz(asm: &Assembly, phi: Mat<f64>) -> Mat<f64> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let m = phi.ncols();
    let kr = project(asm.stiffness.as_ref(), &phi);
    let mr = project(asm.mass().as_ref(), &phi);
    let llt = mr
        .llt(faer::Side::Lower)
        .expect("reduced mass positive definite");
    let l = llt.L();
    let mut c = kr.clone();
    solve_lower_triangular_in_place(l, c.as_mut(), faer::Par::Seq);
    let mut ct = c.transpose().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), faer::Par::Seq);
    let cs = Mat::from_fn(m, m, |i, j| 0.5 * (ct[(i, j)] + ct[(j, i)]));
    let e = cs
        .self_adjoint_eigen(faer::Side::Lower)
        .expect("reduced eigenproblem");
    let mut q = e.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), q.as_mut(), faer::Par::Seq);
    let mut out = &phi * &q;
    for j in 0..m {
        let big = (0..out.nrows())
            .max_by(|&a, &b| out[(a, j)].abs().total_cmp(&out[(b, j)].abs()))
            .unwrap();
        if out[(big, j)] < 0.0 {
            for i in 0..out.nrows() {
                out[(i, j)] = -out[(i, j)];
            }
        }
    }
    out
}

/// Problems up to this size are solved densely (exact and independent of
/// the iterative solver); larger ones with `eigen::solve`.
pub const DENSE_DOFS: usize = 1800;
/// Dense fallback when `eigen::solve` fails, up to this size.
pub const DENSE_FALLBACK_DOFS: usize = 4000;

pub struct Modes {
    pub eigenvalues: Vec<f64>,
    pub modes: Mat<f64>,
    pub rigid: Vec<bool>,
}

/// Dense `K φ = λ M φ`: `M = LLᵀ`, `L⁻¹KL⁻ᵀ = QΛQᵀ`, `Φ = L⁻ᵀQ`; the six
/// lowest (rigid) modes flagged; each mode's largest entry made positive.
pub fn dense_modes(asm: &Assembly, modes: usize) -> Modes {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let k = asm.stiffness.as_ref().to_dense();
    let m = asm.mass().as_ref().to_dense();
    let n = k.nrows();
    let sym = |a: &Mat<f64>| Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let llt = sym(&m).llt(faer::Side::Lower).expect("M positive definite");
    let l = llt.L();
    let mut c = sym(&k);
    solve_lower_triangular_in_place(l, c.as_mut(), faer::Par::Seq);
    let mut ct = c.transpose().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), faer::Par::Seq);
    let e = sym(&ct)
        .self_adjoint_eigen(faer::Side::Lower)
        .expect("eigen");
    let count = (6 + modes).min(n);
    let mut y = e.U().subcols(0, count).to_owned();
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), faer::Par::Seq);
    for j in 0..count {
        let big = (0..n)
            .max_by(|&a, &b| y[(a, j)].abs().total_cmp(&y[(b, j)].abs()))
            .unwrap();
        if y[(big, j)] < 0.0 {
            for i in 0..n {
                y[(i, j)] = -y[(i, j)];
            }
        }
    }
    Modes {
        eigenvalues: (0..count).map(|j| e.S()[j]).collect(),
        modes: y,
        rigid: (0..count).map(|j| j < 6).collect(),
    }
}

/// A basis of `modes` smooth synthetic fields (no eigen solve): vector `j`
/// is `sin((j+1)·x̂ + c)` along axis `j mod 3`, with `x̂` the position scaled
/// to the bounding box. `K_ff = diag(j + 1)`, `m_ff` not normalised.
pub fn synthetic_basis(
    mesh: &Mesh,
    materials: &MaterialAssignment,
    modes: usize,
) -> (Assembly, ReducedBasis) {
    let asm = fem::assemble(mesh, materials).expect("assembly");
    let (lo, hi) = mesh.bounding_box();
    let n = mesh.nodes.len();
    let phi = Mat::from_fn(3 * n, modes, |r, j| {
        let (i, c) = (r / 3, r % 3);
        if c != j % 3 {
            return 0.0;
        }
        let x = mesh.nodes[i];
        let t: f64 = (0..3)
            .map(|k| (x[k] - lo[k]) / (hi[k] - lo[k]).max(1e-300) * (k + 1) as f64)
            .sum();
        ((j + 1) as f64 * t + 0.3 * c as f64).sin()
    });
    let basis = ReducedBasis {
        frame: BodyFrame::identity(),
        nodes: mesh.nodes.clone(),
        node_tags: mesh.node_tags.clone(),
        modes: phi,
        stiffness: Mat::from_fn(
            modes,
            modes,
            |i, j| if i == j { (i + 1) as f64 } else { 0.0 },
        ),
        mass: Mat::identity(modes, modes),
        mode_info: (0..modes)
            .map(|j| ModeInfo {
                frequency_hz: (j + 1) as f64,
                kind: ModeKind::Elastic,
            })
            .collect(),
        interfaces: vec![],
        stiffening: None,
    };
    (asm, basis)
}

/// Least-squares rigid motion of the group's nodes: `u_i ≈ t + θ × r_i`.
pub fn rigid_fit(name: &str, group: &[usize], nodes: &[[f64; 3]], phi: &Mat<f64>) -> Interface {
    let k = group.len() as f64;
    let mut p = [0.0; 3];
    for &i in group {
        for c in 0..3 {
            p[c] += nodes[i][c] / k;
        }
    }
    let mut j = [[0.0; 3]; 3];
    for &i in group {
        let r = [nodes[i][0] - p[0], nodes[i][1] - p[1], nodes[i][2] - p[2]];
        let rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        for a in 0..3 {
            for b in 0..3 {
                j[a][b] += if a == b { rr } else { 0.0 } - r[a] * r[b];
            }
        }
    }
    let jinv = invert(j);
    let m = phi.ncols();
    let mut translation = Mat::zeros(3, m);
    let mut rotation = Mat::zeros(3, m);
    for col in 0..m {
        let mut t = [0.0; 3];
        for &i in group {
            for c in 0..3 {
                t[c] += phi[(3 * i + c, col)] / k;
            }
        }
        let mut h = [0.0; 3];
        for &i in group {
            let r = [nodes[i][0] - p[0], nodes[i][1] - p[1], nodes[i][2] - p[2]];
            let u = [
                phi[(3 * i, col)] - t[0],
                phi[(3 * i + 1, col)] - t[1],
                phi[(3 * i + 2, col)] - t[2],
            ];
            h[0] += r[1] * u[2] - r[2] * u[1];
            h[1] += r[2] * u[0] - r[0] * u[2];
            h[2] += r[0] * u[1] - r[1] * u[0];
        }
        for a in 0..3 {
            translation[(a, col)] = t[a];
            rotation[(a, col)] = (0..3).map(|b| jinv[a][b] * h[b]).sum();
        }
    }
    Interface {
        name: name.to_string(),
        coupling: Coupling::Rbe3,
        position: p,
        translation,
        rotation,
    }
}

fn invert(a: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    let mut inv = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let (r0, r1) = ([1, 0, 0][j], [2, 2, 1][j]);
            let (c0, c1) = ([1, 0, 0][i], [2, 2, 1][i]);
            let minor = a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0];
            inv[i][j] = if (i + j) % 2 == 0 { minor } else { -minor } / det;
        }
    }
    inv
}
