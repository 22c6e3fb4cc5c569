//! Unit tests of the reference elements (see `fixture` for the gmsh /
//! meshio / scikit-fem oracle).

use super::*;
use crate::mesh::ElementKind::{self, *};

/// Small deterministic generator (SplitMix64) for test points.
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Self {
        Rng(seed)
    }
    /// Uniform in [0, 1).
    pub(crate) fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A random point inside the reference element of `kind`.
fn random_point(kind: ElementKind, rng: &mut Rng) -> [f64; 3] {
    let (u, v, w) = (rng.uniform(), rng.uniform(), rng.uniform());
    match kind {
        Tet4 | Tet10 => {
            // fold the unit cube onto the unit tetrahedron (uniform; Rocchini
            // & Cignoni, "Generating random points in a tetrahedron")
            let (mut x, mut y, mut z) = (u, v, w);
            if x + y > 1.0 {
                (x, y) = (1.0 - x, 1.0 - y);
            }
            if y + z > 1.0 {
                (y, z) = (1.0 - z, 1.0 - x - y);
            } else if x + y + z > 1.0 {
                (x, z) = (1.0 - y - z, x + y + z - 1.0);
            }
            [x, y, z]
        }
        Hex8 | Hex20 | Hex27 => [2.0 * u - 1.0, 2.0 * v - 1.0, 2.0 * w - 1.0],
        Wedge6 | Wedge15 => {
            let (x, y) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            [x, y, 2.0 * w - 1.0]
        }
    }
}

fn eval(kind: ElementKind, xi: [f64; 3]) -> (Vec<f64>, Vec<[f64; 3]>) {
    let mut n = vec![0.0; kind.node_count()];
    let mut dn = vec![[0.0; 3]; kind.node_count()];
    shape(kind, xi, &mut n, &mut dn);
    (n, dn)
}

/// Exponents (a, b, c) of the monomials ξ^a η^b ζ^c spanned by `kind`.
fn space(kind: ElementKind) -> Vec<[u32; 3]> {
    let mut v = Vec::new();
    for a in 0..3 {
        for b in 0..3 {
            for c in 0..3 {
                let twos = [a, b, c].iter().filter(|&&e| e == 2).count();
                let inside = match kind {
                    Tet4 => a + b + c <= 1,
                    Tet10 => a + b + c <= 2,
                    Hex8 => a <= 1 && b <= 1 && c <= 1,
                    Hex20 => twos <= 1,
                    Hex27 => true,
                    Wedge6 => a + b <= 1 && c <= 1,
                    Wedge15 => (a + b <= 2 && c <= 1) || (a + b <= 1 && c == 2),
                };
                if inside {
                    v.push([a, b, c]);
                }
            }
        }
    }
    v
}

/// A monomial of the next family, not spanned by `kind`.
fn outside(kind: ElementKind) -> [u32; 3] {
    match kind {
        Tet4 => [1, 1, 0],
        Tet10 => [1, 1, 1],
        Hex8 => [2, 0, 0],
        Hex20 => [2, 2, 0],
        Hex27 => [3, 0, 0],
        Wedge6 => [1, 1, 0],
        Wedge15 => [2, 0, 2],
    }
}

fn mono(e: [u32; 3], x: [f64; 3]) -> f64 {
    x[0].powi(e[0] as i32) * x[1].powi(e[1] as i32) * x[2].powi(e[2] as i32)
}

fn mono_grad(e: [u32; 3], x: [f64; 3]) -> [f64; 3] {
    let d = |k: usize| -> f64 {
        if e[k] == 0 {
            return 0.0;
        }
        let mut ek = e;
        ek[k] -= 1;
        e[k] as f64 * mono(ek, x)
    };
    [d(0), d(1), d(2)]
}

#[test]
fn node_counts_and_space_dimensions() {
    for kind in ElementKind::ALL {
        assert_eq!(reference_nodes(kind).len(), kind.node_count(), "{kind}");
        assert_eq!(space(kind).len(), kind.node_count(), "{kind}");
        assert!(kind.node_count() <= MAX_NODES);
    }
}

#[test]
fn kronecker_at_reference_nodes() {
    for kind in ElementKind::ALL {
        for (b, &xb) in reference_nodes(kind).iter().enumerate() {
            let (n, _) = eval(kind, xb);
            for (a, &na) in n.iter().enumerate() {
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((na - want).abs() < 1e-14, "{kind}: N_{a}(x_{b}) = {na}");
            }
        }
    }
}

#[test]
fn partition_of_unity_and_zero_gradient_sum() {
    let mut rng = Rng::new(1);
    for kind in ElementKind::ALL {
        for _ in 0..50 {
            let xi = random_point(kind, &mut rng);
            let (n, dn) = eval(kind, xi);
            let s: f64 = n.iter().sum();
            assert!((s - 1.0).abs() < 1e-13, "{kind} at {xi:?}: ΣN = {s}");
            for j in 0..3 {
                let g: f64 = dn.iter().map(|d| d[j]).sum();
                assert!(g.abs() < 1e-13, "{kind} at {xi:?}: Σ dN/dξ{j} = {g}");
            }
        }
    }
}

#[test]
fn gradients_match_central_differences() {
    let mut rng = Rng::new(2);
    let h = 1e-6;
    for kind in ElementKind::ALL {
        for _ in 0..20 {
            let xi = random_point(kind, &mut rng);
            let (_, dn) = eval(kind, xi);
            for j in 0..3 {
                let (mut p, mut m) = (xi, xi);
                p[j] += h;
                m[j] -= h;
                let (np, _) = eval(kind, p);
                let (nm, _) = eval(kind, m);
                for a in 0..kind.node_count() {
                    let fd = (np[a] - nm[a]) / (2.0 * h);
                    assert!(
                        (fd - dn[a][j]).abs() < 1e-8,
                        "{kind}: dN_{a}/dξ{j} = {} vs FD {fd}",
                        dn[a][j]
                    );
                }
            }
        }
    }
}

#[test]
fn reproduces_its_polynomial_space() {
    let mut rng = Rng::new(3);
    for kind in ElementKind::ALL {
        let nodes = reference_nodes(kind);
        for e in space(kind) {
            let vals: Vec<f64> = nodes.iter().map(|&x| mono(e, x)).collect();
            for _ in 0..10 {
                let xi = random_point(kind, &mut rng);
                let (n, dn) = eval(kind, xi);
                let u: f64 = n.iter().zip(&vals).map(|(a, b)| a * b).sum();
                assert!((u - mono(e, xi)).abs() < 1e-13, "{kind} {e:?}");
                let g = mono_grad(e, xi);
                for j in 0..3 {
                    let gj: f64 = dn.iter().zip(&vals).map(|(d, v)| d[j] * v).sum();
                    assert!((gj - g[j]).abs() < 1e-12, "{kind} {e:?} d/dξ{j}");
                }
            }
        }
        // and not the next monomial up (the test would pass trivially otherwise)
        let e = outside(kind);
        let vals: Vec<f64> = nodes.iter().map(|&x| mono(e, x)).collect();
        let worst = (0..20)
            .map(|_| {
                let xi = random_point(kind, &mut rng);
                let (n, _) = eval(kind, xi);
                let u: f64 = n.iter().zip(&vals).map(|(a, b)| a * b).sum();
                (u - mono(e, xi)).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst > 1e-4, "{kind} reproduces {e:?}?");
    }
}

#[test]
fn affine_element_maps_linearly() {
    let a = [[1.3, 0.2, -0.1], [0.1, 0.9, 0.3], [-0.2, 0.15, 1.1]];
    let b = [0.5, -1.0, 2.0];
    let map = |x: [f64; 3]| -> [f64; 3] {
        let mut y = b;
        for r in 0..3 {
            for c in 0..3 {
                y[r] += a[r][c] * x[c];
            }
        }
        y
    };
    let det_a = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    let mut rng = Rng::new(4);
    for kind in ElementKind::ALL {
        let coords: Vec<[f64; 3]> = reference_nodes(kind).iter().map(|&x| map(x)).collect();
        for _ in 0..10 {
            let xi = random_point(kind, &mut rng);
            let (n, dn) = eval(kind, xi);
            let mut x = [0.0; 3];
            for (na, xa) in n.iter().zip(&coords) {
                for r in 0..3 {
                    x[r] += na * xa[r];
                }
            }
            let want = map(xi);
            for r in 0..3 {
                assert!((x[r] - want[r]).abs() < 1e-13, "{kind}");
            }
            let j = jacobian(&dn, &coords);
            let (inv, det) = inverse_and_det(j);
            assert!((det - det_a).abs() < 1e-12, "{kind}: det {det} vs {det_a}");
            for r in 0..3 {
                for c in 0..3 {
                    assert!((j[r][c] - a[r][c]).abs() < 1e-13, "{kind}: J");
                    let ai: f64 = (0..3).map(|k| inv[r][k] * a[k][c]).sum();
                    let id = if r == c { 1.0 } else { 0.0 };
                    assert!((ai - id).abs() < 1e-13, "{kind}: J⁻¹ J");
                }
            }
        }
    }
}

#[test]
fn inverse_and_det_of_singular_matrix() {
    let (_, det) = inverse_and_det([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 0.0]]);
    assert_eq!(det, 0.0);
}

#[test]
#[should_panic(expected = "too short")]
fn short_buffers_panic() {
    let mut n = [0.0; 4];
    let mut dn = [[0.0; 3]; 4];
    shape(Tet10, [0.1; 3], &mut n, &mut dn);
}

fn is_permutation(p: &[usize]) -> bool {
    let mut seen = vec![false; p.len()];
    p.iter()
        .all(|&i| i < p.len() && !std::mem::replace(&mut seen[i], true))
}

fn permuted(kind: ElementKind, perm: &[usize]) -> Vec<[f64; 3]> {
    let x = reference_nodes(kind);
    perm.iter().map(|&i| x[i]).collect()
}

fn mean(points: &[[f64; 3]]) -> [f64; 3] {
    let k = points.len() as f64;
    let mut m = [0.0; 3];
    for p in points {
        for r in 0..3 {
            m[r] += p[r] / k;
        }
    }
    m
}

/// ((p1 − p0) × (p2 − p0)) · (q − p0)
fn side(p0: [f64; 3], p1: [f64; 3], p2: [f64; 3], q: [f64; 3]) -> f64 {
    let u = [p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]];
    let v = [p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]];
    let w = [q[0] - p0[0], q[1] - p0[1], q[2] - p0[2]];
    (u[1] * v[2] - u[2] * v[1]) * w[0]
        + (u[2] * v[0] - u[0] * v[2]) * w[1]
        + (u[0] * v[1] - u[1] * v[0]) * w[2]
}

/// VTK's documented layout: mid-edge node k + offset at the midpoint of
/// VTK edge k; hex27 face nodes at the face centroids; its orientation rule.
#[test]
fn vtk_order_matches_vtk_documentation() {
    let tet_edges: &[[usize; 2]] = &[[0, 1], [1, 2], [2, 0], [0, 3], [1, 3], [2, 3]];
    let hex_edges: &[[usize; 2]] = &[
        [0, 1],
        [1, 2],
        [2, 3],
        [3, 0],
        [4, 5],
        [5, 6],
        [6, 7],
        [7, 4],
        [0, 4],
        [1, 5],
        [2, 6],
        [3, 7],
    ];
    let wedge_edges: &[[usize; 2]] = &[
        [0, 1],
        [1, 2],
        [2, 0],
        [3, 4],
        [4, 5],
        [5, 3],
        [0, 3],
        [1, 4],
        [2, 5],
    ];
    let hex_faces: [[usize; 4]; 6] = [
        [0, 4, 7, 3],
        [1, 2, 6, 5],
        [0, 1, 5, 4],
        [3, 2, 6, 7],
        [0, 1, 2, 3],
        [4, 5, 6, 7],
    ];
    for kind in ElementKind::ALL {
        let perm = gmsh_to_vtk(kind);
        assert_eq!(perm.len(), kind.node_count(), "{kind}");
        assert!(is_permutation(perm), "{kind}");
        let x = permuted(kind, perm);
        let nc = kind.corner_count();
        let edges = match kind {
            Tet10 => tet_edges,
            Hex20 | Hex27 => hex_edges,
            Wedge15 => wedge_edges,
            _ => &[][..],
        };
        for (k, &[a, b]) in edges.iter().enumerate() {
            assert_eq!(x[nc + k], mean(&[x[a], x[b]]), "{kind}: VTK edge {k}");
        }
        if kind == Hex27 {
            for (k, f) in hex_faces.iter().enumerate() {
                let c = mean(&f.map(|i| x[i]));
                assert_eq!(x[20 + k], c, "hex27: VTK face {k}");
            }
            assert_eq!(x[26], [0.0; 3]);
        }
        // orientation: tet (0,1,2) normal toward 3; hex (0,1,2,3) toward 4;
        // wedge (0,1,2) normal away from (3,4,5)
        let s = side(x[0], x[1], x[2], x[3]);
        let s = match kind {
            Hex8 | Hex20 | Hex27 => side(x[0], x[1], x[3], x[4]),
            Wedge6 | Wedge15 => -s,
            _ => s,
        };
        assert!(s > 0.0, "{kind}: VTK orientation");
    }
}

#[test]
fn gmsh_elements_are_positively_oriented() {
    let mut rng = Rng::new(5);
    for kind in ElementKind::ALL {
        for _ in 0..10 {
            let (_, dn) = eval(kind, random_point(kind, &mut rng));
            let (_, det) = inverse_and_det(jacobian(&dn, reference_nodes(kind)));
            assert!((det - 1.0).abs() < 1e-13, "{kind}: det J = {det}");
        }
    }
}

// ---- fixture: gmsh getElementProperties, meshio tables, scikit-fem DOFs ----

#[test]
fn reference_nodes_equal_gmsh() {
    let fx = fixture::reference();
    for kind in ElementKind::ALL {
        let e = fx.get("elements").get(kind.name());
        assert_eq!(e.get("gmsh_type").num() as i32, kind.gmsh_type());
        assert_eq!(
            e.get("reference_nodes").points(),
            reference_nodes(kind),
            "{kind}"
        );
    }
}

#[test]
fn gmsh_to_vtk_equals_meshio() {
    // meshio's gmsh→VTK chain (gmsh→meshio, then meshio→VTK as its VTU writer
    // does) mirrors wedge6 but not wedge15; ours mirrors both (see `wedge`).
    let mirror15 = [0, 2, 1, 3, 5, 4, 8, 7, 6, 11, 10, 9, 12, 14, 13];
    let fx = fixture::reference();
    for kind in ElementKind::ALL {
        let e = fx.get("elements").get(kind.name());
        let chain = e.get("gmsh_to_vtk_via_meshio").usizes();
        if kind == Wedge15 {
            let g2m = e.get("gmsh_to_meshio").usizes();
            let mirrored: Vec<usize> = mirror15.iter().map(|&i| g2m[i]).collect();
            assert_eq!(gmsh_to_vtk(kind), mirrored.as_slice(), "{kind}");
            assert_eq!(chain, g2m, "meshio changed its wedge15 handling");
        } else {
            assert_eq!(gmsh_to_vtk(kind), chain.as_slice(), "{kind}");
        }
    }
}

#[test]
fn gmsh_to_skfem_equals_scikit_fem() {
    let fx = fixture::reference();
    for kind in ElementKind::ALL {
        let e = fx.get("elements").get(kind.name()).get("gmsh_to_skfem");
        match gmsh_to_skfem(kind) {
            None => assert!(e.is_null(), "{kind}"),
            Some(p) => {
                assert!(is_permutation(p), "{kind}");
                assert_eq!(p, e.usizes().as_slice(), "{kind}");
            }
        }
    }
}
