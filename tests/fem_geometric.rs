//! The projected geometric stiffness `Φᵀ (G(σ) ⊗ I₃) Φ` against closed forms
//! (uniform stress on a box, uniaxial tension of a bar) and against a dense
//! assembly of `G(σ)` written here from the shape functions; exact symmetry
//! and bitwise independence of the thread count.

mod fem_support;

use faer::Mat;
use fem_support::{box_mesh, distort, nodal, noise, rel_diff, split_groups};
use ffr_reduce::fem::{self, element, quadrature, FemError, Material, MaterialAssignment};
use ffr_reduce::mesh::{ElementKind, Mesh};

const MAT: Material = Material {
    youngs_modulus: 2.0e5,
    poisson_ratio: 0.28,
    density: 7.8,
};

/// A vector field with components `φ_k(x) = t_k + g_k·x + ½ xᵀ H_k x`.
#[derive(Clone, Copy)]
struct Poly {
    t: [f64; 3],
    g: [[f64; 3]; 3],
    h: [[[f64; 3]; 3]; 3],
}

impl Poly {
    fn eval(&self, x: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|k| {
            let mut v = self.t[k];
            for i in 0..3 {
                v += self.g[k][i] * x[i];
                for j in 0..3 {
                    v += 0.5 * self.h[k][i][j] * x[i] * x[j];
                }
            }
            v
        })
    }
}

fn poly(seed: u64, quadratic: bool) -> Poly {
    let mut s = seed;
    let mut p = Poly {
        t: [0.0; 3],
        g: [[0.0; 3]; 3],
        h: [[[0.0; 3]; 3]; 3],
    };
    for k in 0..3 {
        p.t[k] = noise(&mut s);
        for i in 0..3 {
            p.g[k][i] = noise(&mut s);
            for j in 0..=i {
                let v = if quadratic { noise(&mut s) } else { 0.0 };
                p.h[k][i][j] = v;
                p.h[k][j][i] = v;
            }
        }
    }
    p
}

/// Stress of the linear displacement `u = E x`: `λ tr(ε) I + 2μ ε`, 3 × 3.
fn stress_of(e: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let (lambda, mu) = MAT.lame();
    let tr = e[0][0] + e[1][1] + e[2][2];
    let mut s = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            s[i][j] = mu * (e[i][j] + e[j][i]) + if i == j { lambda * tr } else { 0.0 };
        }
    }
    s
}

/// `Σ_k ∫_box ∇φ_kᵀ σ ∇ψ_k dV` for uniform `σ` on the box `o + [0, l]`:
/// with `∇φ_k = p + P x`, `∇ψ_k = q + Q x` it is
/// `V pᵀσq + pᵀσQ m₁ + m₁ᵀPᵀσq + tr(PᵀσQ M₂)`, `m₁ = ∫x dV`, `M₂ = ∫x xᵀ dV`.
fn closed_form(phi: &Poly, psi: &Poly, sigma: &[[f64; 3]; 3], o: [f64; 3], l: [f64; 3]) -> f64 {
    let v = l[0] * l[1] * l[2];
    let c = [0, 1, 2].map(|i| o[i] + 0.5 * l[i]);
    let m1 = c.map(|ci| v * ci);
    let m2 = |i: usize, j: usize| v * (c[i] * c[j] + if i == j { l[i] * l[i] / 12.0 } else { 0.0 });
    let mut total = 0.0;
    for k in 0..3 {
        let (p, pm, q, qm) = (phi.g[k], phi.h[k], psi.g[k], psi.h[k]);
        for a in 0..3 {
            for b in 0..3 {
                let s = sigma[a][b];
                total += s * v * p[a] * q[b];
                for i in 0..3 {
                    total += s * (p[a] * qm[b][i] + pm[a][i] * q[b]) * m1[i];
                    for (j, qbj) in qm[b].iter().enumerate() {
                        total += s * pm[a][i] * qbj * m2(i, j);
                    }
                }
            }
        }
    }
    total
}

const E1: [[f64; 3]; 3] = [
    [1e-3, 2e-4, -3e-4],
    [-1e-4, -5e-4, 4e-4],
    [6e-4, 1e-4, 2e-4],
];
const E2: [[f64; 3]; 3] = [[-2e-4, 0.0, 1e-4], [3e-4, 8e-4, 0.0], [0.0, -7e-4, -4e-4]];

fn linear_field(e: [[f64; 3]; 3]) -> impl Fn([f64; 3]) -> [f64; 3] {
    move |x| [0, 1, 2].map(|i| e[i][0] * x[0] + e[i][1] * x[1] + e[i][2] * x[2])
}

#[test]
fn uniform_stress_matches_the_closed_form_on_a_box_for_every_kind() {
    let (o, l) = ([0.2, -0.1, 0.05], [1.1, 0.6, 0.45]);
    for kind in ElementKind::ALL {
        let mesh = box_mesh(kind, l, [2, 2, 2], o);
        let asm = fem::assemble(&mesh, &MaterialAssignment::uniform(MAT)).unwrap();
        let (u1, u2) = (linear_field(E1), linear_field(E2));
        let u = nodal(&mesh, &[&u1, &u2]);
        // Linear fields for every kind; quadratic ones where the element holds them.
        let quadratic = kind.node_count() > kind.corner_count();
        let polys: Vec<Poly> = (0..4).map(|i| poly(11 + i, quadratic && i >= 2)).collect();
        let basis = faer::Mat::from_fn(3 * mesh.nodes.len(), polys.len(), |r, a| {
            polys[a].eval(mesh.nodes[r / 3])[r % 3]
        });
        let kg =
            fem::projected_geometric_stiffness(&mesh, &asm, u.as_ref(), basis.as_ref()).unwrap();
        assert_eq!(kg.len(), 2);
        for (j, e) in [E1, E2].iter().enumerate() {
            let sigma = stress_of(*e);
            let want = Mat::from_fn(4, 4, |a, b| closed_form(&polys[a], &polys[b], &sigma, o, l));
            let d = rel_diff(kg[j].as_ref(), want.as_ref());
            assert!(
                d <= 1e-12,
                "{kind}: state {j}: relative difference {d:e}\n{:?}\n{want:?}",
                kg[j]
            );
        }
        // The same rotation of every node's components leaves K̄_G unchanged.
        let r = rotation([0.3, -0.5, 0.8], 0.9);
        let rotated = Mat::from_fn(basis.nrows(), basis.ncols(), |row, a| {
            let (i, k) = (row / 3, row % 3);
            (0..3).map(|c| r[k][c] * basis[(3 * i + c, a)]).sum()
        });
        let kr =
            fem::projected_geometric_stiffness(&mesh, &asm, u.as_ref(), rotated.as_ref()).unwrap();
        for j in 0..2 {
            let d = rel_diff(kr[j].as_ref(), kg[j].as_ref());
            assert!(d <= 1e-13, "{kind}: rotated basis differs by {d:e}");
        }
    }
}

fn rotation(axis: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let [x, y, z] = axis.map(|a| a / n);
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    [
        [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
        [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
        [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
    ]
}

#[test]
fn uniaxial_tension_of_a_bar_gives_p_times_the_integral_of_the_slope_squared() {
    // u = ε (x, -ν y, -ν z): σ = σ₀ e_x e_x, P = σ₀ A; for transverse fields
    // v(x) e_y the form is P ∫ v'(x)² dx (and 0 between different components).
    let (len, b, h) = (2.0, 0.1, 0.08);
    let mesh = box_mesh(ElementKind::Tet10, [len, b, h], [20, 1, 1], [0.0; 3]);
    let asm = fem::assemble(&mesh, &MaterialAssignment::uniform(MAT)).unwrap();
    let (eps, nu) = (1e-3, MAT.poisson_ratio);
    let tension = move |x: [f64; 3]| [eps * x[0], -nu * eps * x[1], -nu * eps * x[2]];
    let u = nodal(&mesh, &[&tension]);
    let v1 = move |x: [f64; 3]| [0.0, x[0] * (len - x[0]), 0.0];
    let v2 = |x: [f64; 3]| [0.0, x[0] * x[0], 0.0];
    let w = |x: [f64; 3]| [0.0, 0.0, x[0]];
    let basis = nodal(&mesh, &[&v1, &v2, &w]);
    let kg = fem::projected_geometric_stiffness(&mesh, &asm, u.as_ref(), basis.as_ref()).unwrap();
    let p = MAT.youngs_modulus * eps * b * h;
    let l3 = len * len * len;
    // ∫(L-2x)² = L³/3, ∫(2x)² = 4L³/3, ∫(L-2x)(2x) = -L³/3, ∫1 = L
    let want = [
        [l3 / 3.0, -l3 / 3.0, 0.0],
        [-l3 / 3.0, 4.0 * l3 / 3.0, 0.0],
        [0.0, 0.0, len],
    ];
    let want = Mat::from_fn(3, 3, |a, c| p * want[a][c]);
    let d = rel_diff(kg[0].as_ref(), want.as_ref());
    assert!(
        d <= 1e-12,
        "relative difference {d:e}: {:?} vs {want:?}",
        kg[0]
    );
}

/// `G(σ) ⊗ I₃` projected densely: the test's own quadrature loop over the
/// shape functions, with `G` assembled as a dense n × n matrix per field.
fn dense_reference(
    mesh: &Mesh,
    asm: &fem::Assembly,
    u: &Mat<f64>,
    basis: &Mat<f64>,
) -> Vec<Mat<f64>> {
    let n = mesh.nodes.len();
    let mut out = Vec::new();
    for j in 0..u.ncols() {
        let mut g = Mat::<f64>::zeros(n, n);
        for (bi, block) in mesh.blocks.iter().enumerate() {
            let kind = block.kind;
            let nn = kind.node_count();
            let rule = quadrature::rule(kind, quadrature::geometric_degree(kind));
            for e in 0..block.len() {
                let nodes = block.element(e);
                let coords: Vec<[f64; 3]> = nodes.iter().map(|&a| mesh.nodes[a]).collect();
                let mat = asm.materials[asm.element_materials[bi][e] as usize];
                for (xi, wq) in rule.iter() {
                    let (mut nv, mut dn) = (vec![0.0; nn], vec![[0.0; 3]; nn]);
                    element::shape(kind, xi, &mut nv, &mut dn);
                    let (inv, det) = element::inverse_and_det(element::jacobian(&dn, &coords));
                    let grad: Vec<[f64; 3]> = dn
                        .iter()
                        .map(|d| [0, 1, 2].map(|i| (0..3).map(|r| d[r] * inv[r][i]).sum()))
                        .collect();
                    let mut du = [[0.0; 3]; 3];
                    for (a, &node) in nodes.iter().enumerate() {
                        for k in 0..3 {
                            for i in 0..3 {
                                du[k][i] += u[(3 * node + k, j)] * grad[a][i];
                            }
                        }
                    }
                    let (lambda, mu) = mat.lame();
                    let tr = du[0][0] + du[1][1] + du[2][2];
                    for (a, &na) in nodes.iter().enumerate() {
                        for (b, &nb) in nodes.iter().enumerate() {
                            let mut s = 0.0;
                            for i in 0..3 {
                                for k in 0..3 {
                                    let sik = mu * (du[i][k] + du[k][i])
                                        + if i == k { lambda * tr } else { 0.0 };
                                    s += grad[a][i] * sik * grad[b][k];
                                }
                            }
                            g[(na, nb)] += wq * det * s;
                        }
                    }
                }
            }
        }
        let m = basis.ncols();
        out.push(Mat::from_fn(m, m, |a, b| {
            let mut s = 0.0;
            for p in 0..n {
                for q in 0..n {
                    for k in 0..3 {
                        s += basis[(3 * p + k, a)] * g[(p, q)] * basis[(3 * q + k, b)];
                    }
                }
            }
            s
        }));
    }
    out
}

fn random(rows: usize, cols: usize, seed: u64) -> Mat<f64> {
    let mut s = seed;
    Mat::from_fn(rows, cols, |_, _| noise(&mut s))
}

#[test]
fn matches_a_dense_assembly_of_g_on_curved_meshes_with_two_materials() {
    for kind in [
        ElementKind::Tet10,
        ElementKind::Hex20,
        ElementKind::Wedge15,
        ElementKind::Hex8,
    ] {
        let l = [1.0, 0.5, 0.4];
        let mut mesh = box_mesh(kind, l, [2, 1, 1], [0.0; 3]);
        distort(&mut mesh, l, 0.05);
        split_groups(&mut mesh, 0.5);
        let other = Material {
            youngs_modulus: 5.0e5,
            poisson_ratio: 0.1,
            density: 1.0,
        };
        let assignment = MaterialAssignment {
            default: MAT,
            groups: vec![("right".into(), other)],
        };
        let asm = fem::assemble(&mesh, &assignment).unwrap();
        let n = mesh.nodes.len();
        let u = random(3 * n, 3, 5);
        let basis = random(3 * n, 5, 9);
        let fast =
            fem::projected_geometric_stiffness(&mesh, &asm, u.as_ref(), basis.as_ref()).unwrap();
        let dense = dense_reference(&mesh, &asm, &u, &basis);
        for j in 0..3 {
            let d = rel_diff(fast[j].as_ref(), dense[j].as_ref());
            assert!(d <= 1e-13, "{kind}: state {j}: relative difference {d:e}");
        }
    }
}

#[test]
fn result_is_exactly_symmetric_and_independent_of_the_thread_count() {
    let mesh = box_mesh(ElementKind::Tet10, [1.0, 0.3, 0.3], [10, 3, 3], [0.0; 3]);
    assert!(
        mesh.blocks[0].len() > 2 * fem::geometric::GROUP,
        "several work items"
    );
    let asm = fem::assemble(&mesh, &MaterialAssignment::uniform(MAT)).unwrap();
    let n = mesh.nodes.len();
    let (u, basis) = (random(3 * n, 4, 3), random(3 * n, 7, 4));
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            fem::projected_geometric_stiffness(&mesh, &asm, u.as_ref(), basis.as_ref()).unwrap()
        })
    };
    let one = run(1);
    for threads in [2, 3] {
        let other = run(threads);
        for (a, b) in one.iter().zip(&other) {
            for j in 0..a.ncols() {
                for i in 0..a.nrows() {
                    assert_eq!(
                        a[(i, j)].to_bits(),
                        b[(i, j)].to_bits(),
                        "{threads} threads: entry ({i}, {j})"
                    );
                }
            }
        }
    }
    for k in &one {
        assert!(k.norm_max() > 0.0);
        for j in 0..k.ncols() {
            for i in 0..k.nrows() {
                assert_eq!(k[(i, j)].to_bits(), k[(j, i)].to_bits());
            }
        }
    }
}

#[test]
fn wrong_dimensions_are_errors_and_empty_inputs_give_empty_results() {
    let mesh = box_mesh(ElementKind::Hex8, [1.0; 3], [1, 1, 1], [0.0; 3]);
    let asm = fem::assemble(&mesh, &MaterialAssignment::uniform(MAT)).unwrap();
    let n = mesh.nodes.len();
    let u = Mat::<f64>::zeros(3 * n, 2);
    let bad = Mat::<f64>::zeros(3 * n + 3, 4);
    let err =
        fem::projected_geometric_stiffness(&mesh, &asm, u.as_ref(), bad.as_ref()).unwrap_err();
    assert!(matches!(err, FemError::DimensionMismatch { .. }));
    let msg = err.to_string();
    assert!(
        msg.contains("hex8-box.msh: basis has 27 rows") && msg.contains("3n = 24"),
        "{msg}"
    );
    let msg = fem::projected_geometric_stiffness(&mesh, &asm, bad.as_ref(), u.as_ref())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("displacements has 27 rows"), "{msg}");
    let none = Mat::<f64>::zeros(3 * n, 0);
    assert!(
        fem::projected_geometric_stiffness(&mesh, &asm, none.as_ref(), u.as_ref())
            .unwrap()
            .is_empty()
    );
    let k = fem::projected_geometric_stiffness(&mesh, &asm, u.as_ref(), none.as_ref()).unwrap();
    assert_eq!(k.len(), 2);
    assert!(k.iter().all(|m| m.nrows() == 0 && m.ncols() == 0));
}
