//! Wedges (prisms): 6-node linear (gmsh type 6) and 15-node serendipity
//! (gmsh type 18).
//!
//! Reference element (gmsh's): the triangle (0,0), (1,0), (0,1) in (ξ, η)
//! times ζ ∈ [−1, 1]. With the triangle's barycentric coordinates
//! `L0 = 1 − ξ − η`, `L1 = ξ`, `L2 = η`, and `c = ζ_a = ±1` the level of a
//! node:
//!
//! * **wedge6**: `N_i = ½ L_i (1 − ζ)` (nodes 0–2, ζ = −1),
//!   `N_{i+3} = ½ L_i (1 + ζ)` (nodes 3–5, ζ = +1).
//! * **wedge15**: corners `N = ½ L_i (1 + cζ)(2 L_i + cζ − 2)`;
//!   mid-edge of a triangle edge (i, j) on level c: `N = 2 L_i L_j (1 + cζ)`;
//!   mid-edge of a vertical edge above vertex i: `N = L_i (1 − ζ²)`.
//!
//! gmsh node order: 0, 1, 2 at ζ = −1 (counter-clockwise seen from +ζ, so the
//! triangle's right-hand normal points *into* the wedge), 3, 4, 5 above them.
//! wedge15 mid-edge nodes, in gmsh's (edge-list, not face-by-face) order:
//!
//! | node | 6 | 7 | 8 | 9 | 10 | 11 | 12 | 13 | 14 |
//! |---|---|---|---|---|---|---|---|---|---|
//! | edge | 0-1 | 0-2 | 0-3 | 1-2 | 1-4 | 2-5 | 3-4 | 3-5 | 4-5 |
//!
//! Permutations (`other[i] = gmsh[perm[i]]`):
//!
//! | kind | VTK (`VTK_WEDGE` 13 / `VTK_QUADRATIC_WEDGE` 26) | scikit-fem (`ElementWedge1` on `MeshWedge1`) |
//! |---|---|---|
//! | wedge6 | `[0,2,1,3,5,4]` | identity |
//! | wedge15 | `[0,2,1,3,5,4, 7,9,6, 13,14,12, 8,11,10]` | — (no quadratic wedge) |
//!
//! **VTK orientation.** VTK's wedges have the opposite handedness: the
//! triangle (0,1,2) must have its right-hand normal pointing *away* from
//! (3,4,5) (vtkWedge docs; VTK's face lists and its triangulation of both
//! wedge cells give negative volumes otherwise). Hence the swap 1↔2, 4↔5 of
//! both wedges. VTK's quadratic wedge edges are then 01, 12, 20, 34, 45, 53,
//! 03, 14, 25 in VTK numbering. meshio (5.3.5) applies this swap to the
//! linear wedge only (`meshio._vtk_common.meshio_to_vtk_order`); for wedge15
//! its gmsh→VTK chain is `[0,1,2,3,4,5,6,9,7,12,14,13,8,10,11]`, the same
//! nodes but with VTK's inverted orientation. The swap keeps every node on
//! its right edge; only the handedness differs.
//!
//! scikit-fem's `RefWedge` is gmsh's with ζ = 2z − 1 (z ∈ [0, 1]), same node
//! order and orientation.

/// Reference nodes of the 6-node wedge, gmsh order.
pub(super) const WEDGE6_NODES: [[f64; 3]; 6] = [
    [0.0, 0.0, -1.0],
    [1.0, 0.0, -1.0],
    [0.0, 1.0, -1.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
];

/// Reference nodes of the 15-node wedge, gmsh order.
pub(super) const WEDGE15_NODES: [[f64; 3]; 15] = [
    [0.0, 0.0, -1.0],
    [1.0, 0.0, -1.0],
    [0.0, 1.0, -1.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
    [0.5, 0.0, -1.0],
    [0.0, 0.5, -1.0],
    [0.0, 0.0, 0.0],
    [0.5, 0.5, -1.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.5, 0.0, 1.0],
    [0.0, 0.5, 1.0],
    [0.5, 0.5, 1.0],
];

pub(super) const WEDGE6_TO_VTK: [usize; 6] = [0, 2, 1, 3, 5, 4];
pub(super) const WEDGE15_TO_VTK: [usize; 15] = [0, 2, 1, 3, 5, 4, 7, 9, 6, 13, 14, 12, 8, 11, 10];
pub(super) const WEDGE6_TO_SKFEM: [usize; 6] = [0, 1, 2, 3, 4, 5];

/// Role of a wedge15 node.
#[derive(Clone, Copy)]
enum Node {
    /// Triangle vertex i at level c = ±1.
    Corner(usize, f64),
    /// Mid-point of triangle edge (i, j) at level c.
    TriEdge(usize, usize, f64),
    /// Mid-point of the vertical edge above triangle vertex i.
    Vertical(usize),
}

const WEDGE15_ROLES: [Node; 15] = [
    Node::Corner(0, -1.0),
    Node::Corner(1, -1.0),
    Node::Corner(2, -1.0),
    Node::Corner(0, 1.0),
    Node::Corner(1, 1.0),
    Node::Corner(2, 1.0),
    Node::TriEdge(0, 1, -1.0),
    Node::TriEdge(0, 2, -1.0),
    Node::Vertical(0),
    Node::TriEdge(1, 2, -1.0),
    Node::Vertical(1),
    Node::Vertical(2),
    Node::TriEdge(0, 1, 1.0),
    Node::TriEdge(0, 2, 1.0),
    Node::TriEdge(1, 2, 1.0),
];

/// Triangle barycentric coordinates and their (ξ, η) gradients.
const DL: [[f64; 2]; 3] = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];

#[inline]
fn tri_barycentric(xi: [f64; 3]) -> [f64; 3] {
    [1.0 - xi[0] - xi[1], xi[0], xi[1]]
}

pub(super) fn shape_wedge6(xi: [f64; 3], n: &mut [f64], dn: &mut [[f64; 3]]) {
    let l = tri_barycentric(xi);
    let z = xi[2];
    for i in 0..3 {
        for (k, c) in [(i, -1.0), (i + 3, 1.0)] {
            let h = 0.5 * (1.0 + c * z);
            n[k] = l[i] * h;
            dn[k] = [DL[i][0] * h, DL[i][1] * h, 0.5 * c * l[i]];
        }
    }
}

pub(super) fn shape_wedge15(xi: [f64; 3], n: &mut [f64], dn: &mut [[f64; 3]]) {
    let l = tri_barycentric(xi);
    let z = xi[2];
    for (a, role) in WEDGE15_ROLES.iter().enumerate() {
        match *role {
            Node::Corner(i, c) => {
                let t = c * z;
                n[a] = 0.5 * l[i] * (1.0 + t) * (2.0 * l[i] + t - 2.0);
                let dndl = 0.5 * (1.0 + t) * (4.0 * l[i] + t - 2.0);
                dn[a] = [
                    dndl * DL[i][0],
                    dndl * DL[i][1],
                    0.5 * c * l[i] * (2.0 * l[i] + 2.0 * t - 1.0),
                ];
            }
            Node::TriEdge(i, j, c) => {
                let h = 1.0 + c * z;
                n[a] = 2.0 * l[i] * l[j] * h;
                dn[a] = [
                    2.0 * h * (l[i] * DL[j][0] + l[j] * DL[i][0]),
                    2.0 * h * (l[i] * DL[j][1] + l[j] * DL[i][1]),
                    2.0 * c * l[i] * l[j],
                ];
            }
            Node::Vertical(i) => {
                let h = 1.0 - z * z;
                n[a] = l[i] * h;
                dn[a] = [DL[i][0] * h, DL[i][1] * h, -2.0 * z * l[i]];
            }
        }
    }
}
