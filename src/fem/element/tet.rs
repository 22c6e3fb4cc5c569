//! Tetrahedra: 4-node linear (gmsh type 4) and 10-node quadratic (gmsh type 11).
//!
//! Reference element (gmsh's): the unit tetrahedron with vertices
//! (0,0,0), (1,0,0), (0,1,0), (0,0,1). With barycentric coordinates
//! `L0 = 1 − ξ − η − ζ`, `L1 = ξ`, `L2 = η`, `L3 = ζ`:
//!
//! * **tet4**: `N_i = L_i`.
//! * **tet10**: corners `N_i = L_i (2 L_i − 1)` (i = 0..3); mid-edge nodes
//!   `N = 4 L_a L_b` on edge (a, b), gmsh order of the edges:
//!
//! | node | 4 | 5 | 6 | 7 | 8 | 9 |
//! |---|---|---|---|---|---|---|
//! | edge | 0-1 | 1-2 | 2-0 | 0-3 | **2-3** | **1-3** |
//!
//! Permutations (`other[i] = gmsh[perm[i]]`):
//!
//! | kind | VTK (`VTK_TETRA` 10 / `VTK_QUADRATIC_TETRA` 24) | scikit-fem (`ElementTetP1` / `ElementTetP2`) |
//! |---|---|---|
//! | tet4 | identity | identity |
//! | tet10 | `[0,1,2,3,4,5,6,7,9,8]` | `[0,1,2,3,4,5,6,7,9,8]` |
//!
//! VTK and scikit-fem both put edge 1-3 before edge 2-3 (VTK: edges 01, 12,
//! 20, 03, 13, 23); gmsh swaps the last two. The four vertices are in the
//! same order in all three. scikit-fem's P2 local DOFs are the 4 vertex DOFs,
//! then one DOF per edge in its reference edge order `[0,1],[1,2],[0,2],
//! [0,3],[1,3],[2,3]` (of the element's own vertex order; the mesh is not
//! re-sorted unless `sort_t=True`), which is the VTK order above. Globally
//! scikit-fem numbers all vertex DOFs first, then all edge DOFs by its global
//! edge numbering, so compare global matrices through `basis.doflocs`.

/// Reference nodes of the 4-node tetrahedron, gmsh order.
pub(super) const TET4_NODES: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];

/// Reference nodes of the 10-node tetrahedron, gmsh order.
pub(super) const TET10_NODES: [[f64; 3]; 10] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.5, 0.0, 0.0],
    [0.5, 0.5, 0.0],
    [0.0, 0.5, 0.0],
    [0.0, 0.0, 0.5],
    [0.0, 0.5, 0.5],
    [0.5, 0.0, 0.5],
];

/// Vertex pair of each tet10 mid-edge node 4..9, gmsh order.
const TET10_EDGES: [[usize; 2]; 6] = [[0, 1], [1, 2], [2, 0], [0, 3], [2, 3], [1, 3]];

pub(super) const TET4_TO_VTK: [usize; 4] = [0, 1, 2, 3];
pub(super) const TET10_TO_VTK: [usize; 10] = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8];
pub(super) const TET4_TO_SKFEM: [usize; 4] = [0, 1, 2, 3];
pub(super) const TET10_TO_SKFEM: [usize; 10] = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8];

/// Barycentric coordinates and their (constant) reference gradients.
#[inline]
fn barycentric(xi: [f64; 3]) -> ([f64; 4], [[f64; 3]; 4]) {
    let l = [1.0 - xi[0] - xi[1] - xi[2], xi[0], xi[1], xi[2]];
    let dl = [
        [-1.0, -1.0, -1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    (l, dl)
}

pub(super) fn shape_tet4(xi: [f64; 3], n: &mut [f64], dn: &mut [[f64; 3]]) {
    let (l, dl) = barycentric(xi);
    n[..4].copy_from_slice(&l);
    dn[..4].copy_from_slice(&dl);
}

pub(super) fn shape_tet10(xi: [f64; 3], n: &mut [f64], dn: &mut [[f64; 3]]) {
    let (l, dl) = barycentric(xi);
    for i in 0..4 {
        n[i] = l[i] * (2.0 * l[i] - 1.0);
        let f = 4.0 * l[i] - 1.0;
        dn[i] = [f * dl[i][0], f * dl[i][1], f * dl[i][2]];
    }
    for (k, &[a, b]) in TET10_EDGES.iter().enumerate() {
        n[4 + k] = 4.0 * l[a] * l[b];
        for j in 0..3 {
            dn[4 + k][j] = 4.0 * (l[a] * dl[b][j] + l[b] * dl[a][j]);
        }
    }
}
