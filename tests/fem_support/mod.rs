//! Box meshes of every element kind, and small dense helpers, for the tests
//! of stresses and geometric stiffness.
#![allow(dead_code)]

use ffr_reduce::fem::element;
use ffr_reduce::mesh::{ElementBlock, ElementKind, Mesh, PhysicalGroup};
use std::collections::HashMap;
use std::path::PathBuf;

/// `(origin, matrix)` of an affine map in unit-cell coordinates.
type AffineMap = (Vec<[f64; 3]>, [[f64; 3]; 3]);

/// The cells of a box split into elements of `kind`, each given by the affine
/// map `x = o + A ξ'` of its reference element, where `ξ'` is the reference
/// coordinate rescaled so that the reference domain's corners become the
/// simplex/prism/cube vertices below (unit cell).
fn cell_maps(kind: ElementKind) -> Vec<AffineMap> {
    // (origin, columns A e_0, A e_1, A e_2) in unit-cell coordinates
    match kind {
        ElementKind::Hex8 | ElementKind::Hex20 | ElementKind::Hex27 => {
            // ξ ∈ [-1, 1]³ → x = ½ (ξ + 1)
            vec![(
                vec![[0.5; 3]],
                [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]],
            )]
        }
        ElementKind::Wedge6 | ElementKind::Wedge15 => {
            // triangle (0,0),(1,0),(0,1) → P0, P1, P2 in the xy square; ζ ∈ [-1, 1] → z
            let tri = [
                [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
                [[0.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
            ];
            tri.iter()
                .map(|t| {
                    let o = [t[0][0], t[0][1], 0.5];
                    let a = [
                        [t[1][0] - t[0][0], t[2][0] - t[0][0], 0.0],
                        [t[1][1] - t[0][1], t[2][1] - t[0][1], 0.0],
                        [0.0, 0.0, 0.5],
                    ];
                    (vec![o], a)
                })
                .collect()
        }
        ElementKind::Tet4 | ElementKind::Tet10 => {
            // Kuhn's six tetrahedra along the diagonal (0,0,0)–(1,1,1)
            let perms = [
                [0, 1, 2],
                [0, 2, 1],
                [1, 0, 2],
                [1, 2, 0],
                [2, 0, 1],
                [2, 1, 0],
            ];
            perms
                .iter()
                .map(|p| {
                    let mut v = [[0.0; 3]; 4];
                    for s in 1..4 {
                        v[s] = v[s - 1];
                        v[s][p[s - 1]] = 1.0;
                    }
                    let col = |s: usize| [v[s][0] - v[0][0], v[s][1] - v[0][1], v[s][2] - v[0][2]];
                    let (mut c1, mut c2, c3) = (col(1), col(2), col(3));
                    if det([c1, c2, c3]) < 0.0 {
                        std::mem::swap(&mut c1, &mut c2);
                    }
                    let a = [
                        [c1[0], c2[0], c3[0]],
                        [c1[1], c2[1], c3[1]],
                        [c1[2], c2[2], c3[2]],
                    ];
                    (vec![v[0]], a)
                })
                .collect()
        }
    }
}

/// Determinant of three column vectors.
pub fn det(c: [[f64; 3]; 3]) -> f64 {
    c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1])
        - c[1][0] * (c[0][1] * c[2][2] - c[0][2] * c[2][1])
        + c[2][0] * (c[0][1] * c[1][2] - c[0][2] * c[1][1])
}

/// A conforming mesh of the box `origin + [0, l₀] × [0, l₁] × [0, l₂]` with
/// `n[k]` cells along axis k, each cell one hexahedron, two wedges or six
/// (Kuhn) tetrahedra of `kind`, all affine and positively oriented; one
/// volume group "box" (entity 1). Nodes shared by neighbouring elements are
/// merged by position.
pub fn box_mesh(kind: ElementKind, l: [f64; 3], n: [usize; 3], origin: [f64; 3]) -> Mesh {
    let reference = element::reference_nodes(kind);
    let h = [l[0] / n[0] as f64, l[1] / n[1] as f64, l[2] / n[2] as f64];
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    let mut index: HashMap<[i64; 3], usize> = HashMap::new();
    let mut conn = Vec::new();
    let maps = cell_maps(kind);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let cell = [i as f64, j as f64, k as f64];
                for (o, a) in &maps {
                    for xi in reference {
                        let mut u = [0.0; 3];
                        for r in 0..3 {
                            u[r] = o[0][r] + a[r][0] * xi[0] + a[r][1] * xi[1] + a[r][2] * xi[2];
                        }
                        // unit-cell coordinates, exact multiples of ½: the key is exact
                        let key = [0, 1, 2].map(|r| ((cell[r] + u[r]) * 2.0).round() as i64);
                        let id = *index.entry(key).or_insert_with(|| {
                            nodes.push([0, 1, 2].map(|r| origin[r] + h[r] * (cell[r] + u[r])));
                            nodes.len() - 1
                        });
                        conn.push(id);
                    }
                }
            }
        }
    }
    let ne = conn.len() / kind.node_count();
    let nn = nodes.len();
    Mesh {
        path: PathBuf::from(format!("{kind}-box.msh")),
        node_tags: (1..=nn as u64).collect(),
        nodes,
        blocks: vec![ElementBlock {
            kind,
            tags: (1..=ne as u64).collect(),
            entities: vec![1; ne],
            connectivity: conn,
        }],
        groups: vec![PhysicalGroup {
            dim: 3,
            tag: 1,
            name: "box".into(),
            entities: vec![1],
            element_count: ne,
            nodes: (0..nn).collect(),
        }],
        dropped_nodes: 0,
        warnings: vec![],
    }
}

/// Moves every node by a smooth map (`amplitude` relative to the box size
/// `l`), so that the elements become curved (quadratic kinds) or non-affine
/// (hex, wedge) while the mesh stays conforming.
pub fn distort(mesh: &mut Mesh, l: [f64; 3], amplitude: f64) {
    for x in &mut mesh.nodes {
        let s = [x[0] / l[0], x[1] / l[1], x[2] / l[2]];
        x[0] += amplitude * l[0] * (3.0 * s[1]).sin() * (2.0 * s[2]).cos();
        x[1] += amplitude * l[1] * (2.5 * s[0]).sin() * s[2];
        x[2] -= amplitude * l[2] * (2.0 * s[0]).cos() * s[1] * s[1];
    }
}

/// Puts the elements whose centroid has `x > x_split` into a second volume
/// group "right" (entity 2).
pub fn split_groups(mesh: &mut Mesh, x_split: f64) {
    let block = &mut mesh.blocks[0];
    let nn = block.kind.node_count();
    let mut right_nodes = Vec::new();
    for e in 0..block.tags.len() {
        let nodes = &block.connectivity[e * nn..(e + 1) * nn];
        let cx = nodes.iter().map(|&a| mesh.nodes[a][0]).sum::<f64>() / nn as f64;
        if cx > x_split {
            block.entities[e] = 2;
            right_nodes.extend_from_slice(nodes);
        }
    }
    right_nodes.sort_unstable();
    right_nodes.dedup();
    let count = block.entities.iter().filter(|&&e| e == 2).count();
    mesh.groups[0].entities = vec![1, 2];
    mesh.groups.push(PhysicalGroup {
        dim: 3,
        tag: 2,
        name: "right".into(),
        entities: vec![2],
        element_count: count,
        nodes: right_nodes,
    });
}

/// A deterministic pseudo-random number in [-1, 1) (xorshift64*).
pub fn noise(state: &mut u64) -> f64 {
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    let r = state.wrapping_mul(0x2545_F491_4F6C_DD1D);
    (r >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// The nodal matrix (`3n × fields.len()`, node-major) of vector fields `x ↦ f(x)`.
pub fn nodal(mesh: &Mesh, fields: &[&dyn Fn([f64; 3]) -> [f64; 3]]) -> faer::Mat<f64> {
    let n = mesh.nodes.len();
    faer::Mat::from_fn(3 * n, fields.len(), |r, j| {
        fields[j](mesh.nodes[r / 3])[r % 3]
    })
}

/// `max |a - b| / max |b|` over all entries.
pub fn rel_diff(a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) -> f64 {
    let mut d: f64 = 0.0;
    let mut s: f64 = 0.0;
    for j in 0..b.ncols() {
        for i in 0..b.nrows() {
            d = d.max((a[(i, j)] - b[(i, j)]).abs());
            s = s.max(b[(i, j)].abs());
        }
    }
    d / s
}
