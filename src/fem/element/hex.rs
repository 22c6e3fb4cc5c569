//! Hexahedra: 8-node trilinear (gmsh type 5), 20-node serendipity (gmsh
//! type 17) and 27-node triquadratic (gmsh type 12).
//!
//! Reference element (gmsh's): the cube `[-1, 1]³`. Each node `a` has
//! reference coordinates `(ξ_a, η_a, ζ_a)` with entries in {−1, 0, 1}
//! (the tables below); the shape functions are written with them:
//!
//! * **hex8**: `N_a = ⅛ (1 + ξ_a ξ)(1 + η_a η)(1 + ζ_a ζ)`.
//! * **hex20** (serendipity): corners
//!   `N_a = ⅛ (1 + ξ_a ξ)(1 + η_a η)(1 + ζ_a ζ)(ξ_a ξ + η_a η + ζ_a ζ − 2)`;
//!   a mid-edge node with `ξ_a = 0`:
//!   `N_a = ¼ (1 − ξ²)(1 + η_a η)(1 + ζ_a ζ)`, and likewise for `η_a = 0`,
//!   `ζ_a = 0`.
//! * **hex27** (Lagrange): `N_a = l_{ξ_a}(ξ) l_{η_a}(η) l_{ζ_a}(ζ)` with the
//!   1-D quadratic Lagrange polynomials on {−1, 0, 1}:
//!   `l₋₁(s) = s(s − 1)/2`, `l₀(s) = 1 − s²`, `l₁(s) = s(s + 1)/2`.
//!
//! gmsh node order: corners 0–3 on ζ = −1 counter-clockwise seen from +ζ
//! (0 at (−1,−1,−1), 1 at (1,−1,−1), 2 at (1,1,−1), 3 at (−1,1,−1)), 4–7 above
//! them on ζ = +1. Mid-edge nodes (note: *not* edge by edge around the faces):
//!
//! | node | 8 | 9 | 10 | 11 | 12 | 13 | 14 | 15 | 16 | 17 | 18 | 19 |
//! |---|---|---|---|---|---|---|---|---|---|---|---|---|
//! | edge | 0-1 | 0-3 | 0-4 | 1-2 | 1-5 | 2-3 | 2-6 | 3-7 | 4-5 | 4-7 | 5-6 | 6-7 |
//!
//! hex27 face centres 20: ζ = −1, 21: η = −1, 22: ξ = −1, 23: ξ = +1,
//! 24: η = +1, 25: ζ = +1; 26: the centre.
//!
//! Permutations (`other[i] = gmsh[perm[i]]`):
//!
//! | kind | VTK (`VTK_HEXAHEDRON` 12 / `VTK_QUADRATIC_HEXAHEDRON` 25 / `VTK_TRIQUADRATIC_HEXAHEDRON` 29) | scikit-fem (`ElementHex1` / `ElementHexS2` / `ElementHex2`) |
//! |---|---|---|
//! | hex8 | identity | `[0,4,3,1,7,5,2,6]` |
//! | hex20 | `[0,1,2,3,4,5,6,7, 8,11,13,9, 16,18,19,17, 10,12,14,15]` | `[0,4,3,1,7,5,2,6, 10,9,8,17,16,15,13,12,11,19,18,14]` |
//! | hex27 | hex20's, then `22,23,21,24,20,25,26` | hex20's, then `22,20,21,24,25,23,26` |
//!
//! VTK's edges are 01, 12, 23, 30 (bottom), 45, 56, 67, 74 (top), 04, 15, 26,
//! 37 (vertical); its face centres ξ−, ξ+, η−, η+, ζ−, ζ+, then the centre.
//!
//! scikit-fem: local vertex `k` of a `MeshHex1`/`MeshHex2` element sits at
//! `MeshHex1.doflocs[k]` of the unit cube `[0,1]³` — (0,0,0), (0,0,1),
//! (0,1,0), (1,0,0), (0,1,1), (1,0,1), (1,1,0), (1,1,1) — i.e. at gmsh
//! `ξ = 2x − 1`; this is what `skfem.io.from_meshio` produces
//! (`INV_HEX_MAPPING`). The element's own reference cube `RefHex` lists the
//! vertices mirrored (`RefHex.p[k] = 1 − doflocs[k]`), a point reflection, so
//! scikit-fem's reference Jacobian of such an element is negative; it only uses
//! `|det J|`. `ElementHexS2` / `ElementHex2` local DOFs: the 8 vertex DOFs,
//! then one per edge in `RefHex.edges` order `[0,1],[0,2],[0,3],[1,4],[1,5],
//! [2,4],[2,6],[3,5],[3,6],[4,7],[5,7],[6,7]` (local vertex numbers), then
//! (Hex2 only) one per face in `RefHex.facets` order, then the interior DOF.
//! Global DOFs are vertices, then edges, faces, interiors by scikit-fem's
//! global entity numbering: map them through `basis.doflocs`. scikit-fem has
//! no 20-node mesh type; a hex20 mesh is its `MeshHex1` (corners) with an
//! `ElementHexS2` basis.

/// Reference nodes of the 27-node hexahedron, gmsh order; hex8 and hex20 use
/// its first 8 and 20 rows.
pub(super) const HEX27_NODES: [[f64; 3]; 27] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
    [0.0, -1.0, -1.0],
    [-1.0, 0.0, -1.0],
    [-1.0, -1.0, 0.0],
    [1.0, 0.0, -1.0],
    [1.0, -1.0, 0.0],
    [0.0, 1.0, -1.0],
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [0.0, -1.0, 1.0],
    [-1.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
    [0.0, 0.0, -1.0],
    [0.0, -1.0, 0.0],
    [-1.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0],
];

pub(super) const HEX8_TO_VTK: [usize; 8] = [0, 1, 2, 3, 4, 5, 6, 7];
pub(super) const HEX20_TO_VTK: [usize; 20] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15,
];
pub(super) const HEX27_TO_VTK: [usize; 27] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15, 22, 23, 21, 24, 20, 25,
    26,
];
pub(super) const HEX8_TO_SKFEM: [usize; 8] = [0, 4, 3, 1, 7, 5, 2, 6];
pub(super) const HEX20_TO_SKFEM: [usize; 20] = [
    0, 4, 3, 1, 7, 5, 2, 6, 10, 9, 8, 17, 16, 15, 13, 12, 11, 19, 18, 14,
];
pub(super) const HEX27_TO_SKFEM: [usize; 27] = [
    0, 4, 3, 1, 7, 5, 2, 6, 10, 9, 8, 17, 16, 15, 13, 12, 11, 19, 18, 14, 22, 20, 21, 24, 25, 23,
    26,
];

pub(super) fn shape_hex8(xi: [f64; 3], n: &mut [f64], dn: &mut [[f64; 3]]) {
    for (a, c) in HEX27_NODES[..8].iter().enumerate() {
        let f = [1.0 + c[0] * xi[0], 1.0 + c[1] * xi[1], 1.0 + c[2] * xi[2]];
        n[a] = 0.125 * f[0] * f[1] * f[2];
        dn[a] = [
            0.125 * c[0] * f[1] * f[2],
            0.125 * f[0] * c[1] * f[2],
            0.125 * f[0] * f[1] * c[2],
        ];
    }
}

pub(super) fn shape_hex20(xi: [f64; 3], n: &mut [f64], dn: &mut [[f64; 3]]) {
    // corners
    for (a, c) in HEX27_NODES[..8].iter().enumerate() {
        let f = [1.0 + c[0] * xi[0], 1.0 + c[1] * xi[1], 1.0 + c[2] * xi[2]];
        let s = c[0] * xi[0] + c[1] * xi[1] + c[2] * xi[2];
        n[a] = 0.125 * f[0] * f[1] * f[2] * (s - 2.0);
        // d/dξ_j: ⅛ c_j Π_{i≠j} f_i (s − 2 + f_j) = ⅛ c_j Π_{i≠j} f_i (s − 1 + c_j ξ_j)
        for j in 0..3 {
            let (p, q) = ((j + 1) % 3, (j + 2) % 3);
            dn[a][j] = 0.125 * c[j] * f[p] * f[q] * (s - 1.0 + c[j] * xi[j]);
        }
    }
    // mid-edge nodes: factor (1 − s²) along the edge direction, (1 + c s) across
    for (a, c) in HEX27_NODES.iter().enumerate().take(20).skip(8) {
        let mut f = [0.0; 3];
        let mut df = [0.0; 3];
        for j in 0..3 {
            if c[j] == 0.0 {
                f[j] = 1.0 - xi[j] * xi[j];
                df[j] = -2.0 * xi[j];
            } else {
                f[j] = 1.0 + c[j] * xi[j];
                df[j] = c[j];
            }
        }
        n[a] = 0.25 * f[0] * f[1] * f[2];
        dn[a] = [
            0.25 * df[0] * f[1] * f[2],
            0.25 * f[0] * df[1] * f[2],
            0.25 * f[0] * f[1] * df[2],
        ];
    }
}

/// 1-D quadratic Lagrange values and derivatives at `s` for the nodes
/// −1, 0, 1 (index 0, 1, 2).
#[inline]
fn lagrange2(s: f64) -> ([f64; 3], [f64; 3]) {
    (
        [0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)],
        [s - 0.5, -2.0 * s, s + 0.5],
    )
}

pub(super) fn shape_hex27(xi: [f64; 3], n: &mut [f64], dn: &mut [[f64; 3]]) {
    let l = [lagrange2(xi[0]), lagrange2(xi[1]), lagrange2(xi[2])];
    for (a, c) in HEX27_NODES.iter().enumerate() {
        // node coordinate −1, 0, 1 → index 0, 1, 2
        let i = [
            (c[0] + 1.0) as usize,
            (c[1] + 1.0) as usize,
            (c[2] + 1.0) as usize,
        ];
        let (v0, v1, v2) = (l[0].0[i[0]], l[1].0[i[1]], l[2].0[i[2]]);
        let (d0, d1, d2) = (l[0].1[i[0]], l[1].1[i[1]], l[2].1[i[2]]);
        n[a] = v0 * v1 * v2;
        dn[a] = [d0 * v1 * v2, v0 * d1 * v2, v0 * v1 * d2];
    }
}
