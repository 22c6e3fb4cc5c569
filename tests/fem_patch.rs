//! Patch tests for every element kind, independent of any other code:
//! rigid-body motions carry no strain energy, a linear displacement field
//! gives the exact constant-strain energy, mass and volume are exact, and
//! inverted elements are rejected with their tags.

use ffr_reduce::fem::{self, element, MassProperties, Material, MaterialAssignment};
use ffr_reduce::mesh::{ElementBlock, ElementKind, Mesh, PhysicalGroup};
use std::path::PathBuf;

/// A two-element mesh of `kind`: the reference element mapped by an affine map
/// `x = A ξ + t` (plus, if `distort`, a smooth non-affine perturbation of the
/// non-corner nodes), and its mirror image glued along the face ξ₁ = min.
fn mesh_of(kind: ElementKind, distort: bool) -> Mesh {
    let reference = element::reference_nodes(kind);
    let a = [[1.1, 0.2, -0.1], [0.1, 0.9, 0.3], [-0.2, 0.1, 1.3]];
    let t = [0.3, -0.2, 0.5];
    let map = |xi: [f64; 3], corner: bool| {
        let mut x = [0.0; 3];
        for i in 0..3 {
            x[i] = t[i] + a[i][0] * xi[0] + a[i][1] * xi[1] + a[i][2] * xi[2];
        }
        if distort && !corner {
            x[0] += 0.03 * (2.0 * xi[1]).sin();
            x[1] += 0.02 * (3.0 * xi[2]).cos() * xi[0];
            x[2] -= 0.025 * xi[0] * xi[1];
        }
        x
    };
    let nc = kind.corner_count();
    let nodes: Vec<[f64; 3]> = reference
        .iter()
        .enumerate()
        .map(|(i, &xi)| map(xi, i < nc))
        .collect();
    let n = nodes.len();
    Mesh {
        path: PathBuf::from(format!("{kind}-patch.msh")),
        node_tags: (1..=n as u64).map(|t| 10 * t).collect(),
        nodes,
        blocks: vec![ElementBlock {
            kind,
            tags: vec![7],
            entities: vec![1],
            connectivity: (0..n).collect(),
        }],
        groups: vec![PhysicalGroup {
            dim: 3,
            tag: 1,
            name: "part".into(),
            entities: vec![1],
            element_count: 1,
            nodes: (0..n).collect(),
        }],
        dropped_nodes: 0,
        warnings: vec![],
    }
}

/// `K u` for a sparse K and dense u.
fn apply(k: &faer::sparse::SparseColMat<usize, f64>, u: &[f64]) -> Vec<f64> {
    let k = k.as_ref();
    let (cp, ri, v) = (k.symbolic().col_ptr(), k.symbolic().row_idx(), k.val());
    let mut y = vec![0.0; k.nrows()];
    for j in 0..k.ncols() {
        for p in cp[j]..cp[j + 1] {
            y[ri[p]] += v[p] * u[j];
        }
    }
    y
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

const MAT: Material = Material {
    youngs_modulus: 1.0e3,
    poisson_ratio: 0.27,
    density: 2.5,
};

fn check_patch(kind: ElementKind, distort: bool) {
    let mesh = mesh_of(kind, distort);
    let asm = fem::assemble(&mesh, &MaterialAssignment::uniform(MAT)).unwrap();
    let k = &asm.stiffness;
    let kscale = MAT.youngs_modulus;
    // Six rigid-body motions: translations and small rotations ω × x.
    for m in 0..6 {
        let u: Vec<f64> = mesh
            .nodes
            .iter()
            .flat_map(|x| {
                if m < 3 {
                    let mut v = [0.0; 3];
                    v[m] = 1.0;
                    v
                } else {
                    let mut w = [0.0; 3];
                    w[m - 3] = 1.0;
                    [
                        w[1] * x[2] - w[2] * x[1],
                        w[2] * x[0] - w[0] * x[2],
                        w[0] * x[1] - w[1] * x[0],
                    ]
                }
            })
            .collect();
        let f = apply(k, &u);
        assert!(
            norm(&f) <= 1e-11 * kscale * norm(&u),
            "{kind} distort={distort}: rigid mode {m} gives force {:e}",
            norm(&f)
        );
    }
    // Linear field u = G x: energy ½ uᵀ K u = ½ V (λ tr(ε)² + 2μ ε:ε), ε = sym(G).
    let g = [[0.3, -0.1, 0.2], [0.05, -0.2, 0.15], [0.1, 0.25, 0.4]];
    let u: Vec<f64> = mesh
        .nodes
        .iter()
        .flat_map(|x| (0..3).map(move |i| g[i][0] * x[0] + g[i][1] * x[1] + g[i][2] * x[2]))
        .collect();
    let energy = 0.5 * dot(&u, &apply(k, &u));
    let (lambda, mu) = MAT.lame();
    let mut eps = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            eps[i][j] = 0.5 * (g[i][j] + g[j][i]);
        }
    }
    let tr = eps[0][0] + eps[1][1] + eps[2][2];
    let ee: f64 = eps.iter().flatten().map(|e| e * e).sum();
    let exact = 0.5 * asm.volume() * (lambda * tr * tr + 2.0 * mu * ee);
    assert!(
        (energy - exact).abs() <= 1e-12 * exact,
        "{kind} distort={distort}: constant-strain energy {energy:e}, exact {exact:e}"
    );
    // Mass is ρ V; the first moment of the mass equals ρ ∫x dV, which for the
    // isoparametric element equals Σ_q w det J x(ξ_q): here check m = ρ V and symmetry.
    let props = MassProperties::from_scalar_mass(&asm.scalar_mass, &mesh.nodes);
    assert!(
        (props.mass - MAT.density * asm.volume()).abs() <= 1e-13 * props.mass,
        "{kind}: mass"
    );
    let ms = asm.scalar_mass.as_ref().to_dense();
    let kd = k.as_ref().to_dense();
    for (a, n) in [(&ms, ms.nrows()), (&kd, kd.nrows())] {
        for i in 0..n {
            for j in 0..n {
                assert!(
                    (a[(i, j)] - a[(j, i)]).abs() <= 1e-14 * a[(i, i)].abs().max(a[(j, j)].abs()),
                    "{kind}: symmetry"
                );
            }
        }
    }
}

#[test]
fn patch_tests_affine() {
    for kind in ElementKind::ALL {
        check_patch(kind, false);
    }
}

#[test]
fn patch_tests_distorted() {
    for kind in ElementKind::ALL {
        if kind.corner_count() != kind.node_count() {
            check_patch(kind, true);
        }
    }
}

#[test]
fn affine_element_volume_is_exact() {
    // Reference volumes: tet 1/6, hex 8, wedge 1/2 × 2 = 1; det A of the map.
    let det_a = {
        let a = [[1.1, 0.2, -0.1], [0.1, 0.9, 0.3], [-0.2, 0.1, 1.3]];
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    for kind in ElementKind::ALL {
        let reference_volume = match kind {
            ElementKind::Tet4 | ElementKind::Tet10 => 1.0 / 6.0,
            ElementKind::Hex8 | ElementKind::Hex20 | ElementKind::Hex27 => 8.0,
            ElementKind::Wedge6 | ElementKind::Wedge15 => 1.0,
        };
        let asm = fem::assemble(&mesh_of(kind, false), &MaterialAssignment::uniform(MAT)).unwrap();
        let v = asm.volume();
        assert!(
            (v - reference_volume * det_a).abs() <= 1e-14 * v,
            "{kind}: volume {v}"
        );
    }
}

#[test]
fn inverted_element_is_reported_with_its_tag() {
    for kind in ElementKind::ALL {
        let mut mesh = mesh_of(kind, false);
        for p in &mut mesh.nodes {
            p[2] = -p[2]; // a reflection turns the element inside out
        }
        let err = fem::assemble(&mesh, &MaterialAssignment::uniform(MAT))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("non-positive Jacobian") && err.contains(": 7"),
            "{kind}: {err}"
        );
        assert!(err.contains(&format!("{kind}-patch.msh")), "{err}");
    }
}

#[test]
fn unknown_material_group_lists_valid_ones() {
    let mesh = mesh_of(ElementKind::Tet4, false);
    let m = MaterialAssignment {
        default: MAT,
        groups: vec![("housing".into(), MAT)],
    };
    let err = fem::assemble(&mesh, &m).unwrap_err().to_string();
    assert!(
        err.contains("'housing'") && err.contains("volume groups: part"),
        "{err}"
    );
}

#[test]
fn group_material_overrides_default() {
    let mesh = mesh_of(ElementKind::Hex8, false);
    let heavy = Material {
        density: 10.0,
        ..MAT
    };
    let m = MaterialAssignment {
        default: MAT,
        groups: vec![("part".into(), heavy)],
    };
    let asm = fem::assemble(&mesh, &m).unwrap();
    let props = MassProperties::from_scalar_mass(&asm.scalar_mass, &mesh.nodes);
    assert!((props.mass - 10.0 * asm.volume()).abs() <= 1e-13 * props.mass);
}
