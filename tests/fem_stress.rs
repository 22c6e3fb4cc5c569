//! Stresses at the quadrature points against analytic constant-strain states,
//! for every element kind, on affine and distorted box meshes.

mod fem_support;

use fem_support::{box_mesh, distort, nodal, split_groups};
use ffr_reduce::fem::{self, FemError, Material, MaterialAssignment};
use ffr_reduce::mesh::ElementKind;

const L: [f64; 3] = [1.2, 0.5, 0.4];
const MAT: Material = Material {
    youngs_modulus: 7.0e4,
    poisson_ratio: 0.31,
    density: 2.7,
};

/// The analytic stress of `u = E x + t`, in the order xx, yy, zz, yz, xz, xy,
/// from the 3 × 3 tensor `σ = λ tr(ε) I + 2μ ε`.
fn analytic(mat: &Material, e: [[f64; 3]; 3]) -> [f64; 6] {
    let nu = mat.poisson_ratio;
    let lambda = mat.youngs_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let mu = mat.youngs_modulus / (2.0 * (1.0 + nu));
    let mut s = [[0.0; 3]; 3];
    let tr = e[0][0] + e[1][1] + e[2][2];
    for i in 0..3 {
        for j in 0..3 {
            s[i][j] = mu * (e[i][j] + e[j][i]) + if i == j { lambda * tr } else { 0.0 };
        }
    }
    [s[0][0], s[1][1], s[2][2], s[1][2], s[0][2], s[0][1]]
}

fn linear(e: [[f64; 3]; 3], t: [f64; 3]) -> impl Fn([f64; 3]) -> [f64; 3] {
    move |x| [0, 1, 2].map(|i| t[i] + e[i][0] * x[0] + e[i][1] * x[1] + e[i][2] * x[2])
}

const E1: [[f64; 3]; 3] = [
    [1e-3, 2e-4, -3e-4],
    [-1e-4, -5e-4, 4e-4],
    [6e-4, 1e-4, 2e-4],
];
const E2: [[f64; 3]; 3] = [[-2e-4, 0.0, 1e-4], [3e-4, 8e-4, 0.0], [0.0, -7e-4, -4e-4]];

fn check_uniform(kind: ElementKind, distorted: bool) {
    let mut mesh = box_mesh(kind, L, [2, 2, 1], [0.1, -0.2, 0.3]);
    if distorted {
        distort(&mut mesh, L, 0.04);
    }
    let asm = fem::assemble(&mesh, &MaterialAssignment::uniform(MAT)).unwrap();
    let f1 = linear(E1, [1e-4, -3e-4, 2e-4]);
    let f2 = linear(E2, [0.0; 3]);
    let u = nodal(&mesh, &[&f1, &f2]);
    let s = fem::quadrature_stresses(&mesh, &asm, u.as_ref()).unwrap();
    assert_eq!(s.fields, 2);
    let expected = [analytic(&MAT, E1), analytic(&MAT, E2)];
    let scale = expected
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let blk = &s.blocks[0];
    assert_eq!(blk.kind, kind);
    assert_eq!(blk.positions.len(), mesh.blocks[0].len() * blk.points);
    for e in 0..mesh.blocks[0].len() {
        for q in 0..blk.points {
            for (j, want) in expected.iter().enumerate() {
                let got = s.get(0, e, q, j);
                for c in 0..6 {
                    assert!(
                        (got[c] - want[c]).abs() <= 1e-12 * scale,
                        "{kind} distorted={distorted} element {e} point {q} field {j} component {c}: {} vs {}",
                        got[c],
                        want[c]
                    );
                }
            }
        }
    }
    // The weights integrate the volume; the points lie in the (distorted) box.
    let v: f64 = blk.weights.iter().sum();
    assert!(
        (v - asm.volume()).abs() <= 1e-13 * v,
        "{kind}: weights {v} vs volume {}",
        asm.volume()
    );
    if !distorted {
        assert!((v - L[0] * L[1] * L[2]).abs() <= 1e-13 * v);
        for p in &blk.positions {
            let o = [0.1, -0.2, 0.3];
            for i in 0..3 {
                assert!(
                    p[i] > o[i] && p[i] < o[i] + L[i],
                    "{kind}: point {p:?} outside the box"
                );
            }
        }
    }
}

#[test]
fn linear_field_gives_the_analytic_stress_at_every_point_of_every_kind() {
    for kind in ElementKind::ALL {
        check_uniform(kind, false);
        check_uniform(kind, true);
    }
}

#[test]
fn uniaxial_tension_is_positive_and_uniaxial() {
    // u = ε (x, -ν y, -ν z): σ_xx = E ε, every other component 0.
    let mesh = box_mesh(ElementKind::Hex20, L, [2, 1, 1], [0.0; 3]);
    let asm = fem::assemble(&mesh, &MaterialAssignment::uniform(MAT)).unwrap();
    let (eps, nu) = (1e-3, MAT.poisson_ratio);
    let f = move |x: [f64; 3]| [eps * x[0], -nu * eps * x[1], -nu * eps * x[2]];
    let s = fem::quadrature_stresses(&mesh, &asm, nodal(&mesh, &[&f]).as_ref()).unwrap();
    let sxx = MAT.youngs_modulus * eps;
    for sigma in &s.blocks[0].stresses {
        assert!(
            (sigma[0] - sxx).abs() <= 1e-12 * sxx,
            "σ_xx {} vs {sxx}",
            sigma[0]
        );
        for (c, x) in sigma.iter().enumerate().skip(1) {
            assert!(x.abs() <= 1e-12 * sxx, "component {c}: {x}");
        }
    }
}

#[test]
fn each_element_uses_its_own_material() {
    let mut mesh = box_mesh(ElementKind::Tet10, L, [4, 1, 1], [0.0; 3]);
    split_groups(&mut mesh, 0.6);
    let stiff = Material {
        youngs_modulus: 3.0 * MAT.youngs_modulus,
        poisson_ratio: 0.2,
        ..MAT
    };
    let assignment = MaterialAssignment {
        default: MAT,
        groups: vec![("right".into(), stiff)],
    };
    let asm = fem::assemble(&mesh, &assignment).unwrap();
    assert_eq!(asm.materials, vec![MAT, stiff]);
    let f = linear(E1, [0.0; 3]);
    let s = fem::quadrature_stresses(&mesh, &asm, nodal(&mesh, &[&f]).as_ref()).unwrap();
    let block = &mesh.blocks[0];
    let mut seen = [0, 0];
    for e in 0..block.len() {
        let right = block.entities[e] == 2;
        assert_eq!(asm.element_materials[0][e], right as u16);
        seen[right as usize] += 1;
        let want = analytic(if right { &stiff } else { &MAT }, E1);
        let got = s.get(0, e, 0, 0);
        for c in 0..6 {
            assert!((got[c] - want[c]).abs() <= 1e-12 * 3.0 * MAT.youngs_modulus * 1e-3);
        }
    }
    assert!(seen[0] > 0 && seen[1] > 0);
}

#[test]
fn wrong_dimensions_are_errors_naming_the_mesh() {
    let mesh = box_mesh(ElementKind::Tet4, L, [1, 1, 1], [0.0; 3]);
    let asm = fem::assemble(&mesh, &MaterialAssignment::uniform(MAT)).unwrap();
    let n = mesh.nodes.len();
    let u = faer::Mat::<f64>::zeros(3 * n - 1, 2);
    let err = fem::quadrature_stresses(&mesh, &asm, u.as_ref()).unwrap_err();
    assert!(matches!(err, FemError::DimensionMismatch { .. }));
    let msg = err.to_string();
    assert!(
        msg.contains("tet4-box.msh")
            && msg.contains(&format!("3n = {} rows", 3 * n))
            && msg.contains(&format!("{} rows", 3 * n - 1)),
        "{msg}"
    );
    // An assembly of another mesh.
    let other = box_mesh(ElementKind::Tet4, L, [2, 1, 1], [0.0; 3]);
    let u = faer::Mat::<f64>::zeros(3 * n, 1);
    let msg = fem::quadrature_stresses(&other, &asm, u.as_ref())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("the assembly has") && msg.contains("nodes"),
        "{msg}"
    );
    // No fields: positions and weights only.
    let none = faer::Mat::<f64>::zeros(3 * n, 0);
    let s = fem::quadrature_stresses(&mesh, &asm, none.as_ref()).unwrap();
    assert!(s.blocks[0].stresses.is_empty());
    let v: f64 = s.blocks[0].weights.iter().sum();
    assert!((v - L[0] * L[1] * L[2]).abs() < 1e-14);
}
