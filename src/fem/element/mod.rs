//! Reference elements: node coordinates, shape functions and their reference
//! gradients, for every [`ElementKind`], in **gmsh's node ordering on gmsh's
//! reference elements** (as returned by gmsh's
//! `gmsh.model.mesh.getElementProperties`, gmsh manual, "Node ordering"):
//!
//! | kind | reference domain | formulas and node tables |
//! |---|---|---|
//! | tet4, tet10 | unit tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1) | [`tet`] |
//! | hex8, hex20, hex27 | cube `[-1, 1]³` | [`hex`] |
//! | wedge6, wedge15 | triangle (0,0), (1,0), (0,1) × ζ ∈ `[-1, 1]` | [`wedge`] |
//!
//! Each submodule documents the shape functions and the permutations from
//! gmsh's order to VTK's ([`gmsh_to_vtk`]) and to scikit-fem's element-local
//! DOF order ([`gmsh_to_skfem`]). All permutations follow one convention:
//! `other_conn[i] = gmsh_conn[perm[i]]`.
//!
//! Everything here is allocation-free: callers pass slices of length
//! [`ElementKind::node_count`] (or use stack buffers of [`MAX_NODES`]).
//!
//! Verified against gmsh 4.15.2, meshio 5.3.5 and scikit-fem 12.0.2 through
//! `tests/data/elements/reference.json` (generator:
//! `tools/make_element_fixtures.py`).

pub mod hex;
pub mod tet;
pub mod wedge;

#[cfg(test)]
pub(crate) mod fixture;

use crate::mesh::ElementKind;

/// Largest node count of any supported element (hex27), for stack buffers.
pub const MAX_NODES: usize = 27;

/// Reference coordinates of the nodes of `kind`, gmsh order
/// (`node_count` rows).
pub fn reference_nodes(kind: ElementKind) -> &'static [[f64; 3]] {
    match kind {
        ElementKind::Tet4 => &tet::TET4_NODES,
        ElementKind::Tet10 => &tet::TET10_NODES,
        ElementKind::Hex8 => &hex::HEX27_NODES[..8],
        ElementKind::Hex20 => &hex::HEX27_NODES[..20],
        ElementKind::Hex27 => &hex::HEX27_NODES,
        ElementKind::Wedge6 => &wedge::WEDGE6_NODES,
        ElementKind::Wedge15 => &wedge::WEDGE15_NODES,
    }
}

/// Shape function values `n[a] = N_a(ξ)` and reference gradients
/// `dn[a][j] = ∂N_a/∂ξ_j` at the reference point `xi`, gmsh node order.
///
/// `n` and `dn` must hold at least `kind.node_count()` entries (only those
/// are written). Panics if they are shorter.
pub fn shape(kind: ElementKind, xi: [f64; 3], n: &mut [f64], dn: &mut [[f64; 3]]) {
    let nn = kind.node_count();
    assert!(
        n.len() >= nn && dn.len() >= nn,
        "shape buffers too short for {kind}"
    );
    match kind {
        ElementKind::Tet4 => tet::shape_tet4(xi, n, dn),
        ElementKind::Tet10 => tet::shape_tet10(xi, n, dn),
        ElementKind::Hex8 => hex::shape_hex8(xi, n, dn),
        ElementKind::Hex20 => hex::shape_hex20(xi, n, dn),
        ElementKind::Hex27 => hex::shape_hex27(xi, n, dn),
        ElementKind::Wedge6 => wedge::shape_wedge6(xi, n, dn),
        ElementKind::Wedge15 => wedge::shape_wedge15(xi, n, dn),
    }
}

/// Permutation from gmsh to VTK node order: `vtk_conn[i] = gmsh_conn[perm[i]]`.
///
/// VTK cell types: tet4 → `VTK_TETRA` (10), tet10 → `VTK_QUADRATIC_TETRA`
/// (24), hex8 → `VTK_HEXAHEDRON` (12), hex20 → `VTK_QUADRATIC_HEXAHEDRON`
/// (25), hex27 → `VTK_TRIQUADRATIC_HEXAHEDRON` (29), wedge6 → `VTK_WEDGE`
/// (13), wedge15 → `VTK_QUADRATIC_WEDGE` (26); see [`vtk_cell_type`]. Both
/// wedges are mirrored (VTK's wedges have the other handedness, see
/// [`wedge`]).
pub fn gmsh_to_vtk(kind: ElementKind) -> &'static [usize] {
    match kind {
        ElementKind::Tet4 => &tet::TET4_TO_VTK,
        ElementKind::Tet10 => &tet::TET10_TO_VTK,
        ElementKind::Hex8 => &hex::HEX8_TO_VTK,
        ElementKind::Hex20 => &hex::HEX20_TO_VTK,
        ElementKind::Hex27 => &hex::HEX27_TO_VTK,
        ElementKind::Wedge6 => &wedge::WEDGE6_TO_VTK,
        ElementKind::Wedge15 => &wedge::WEDGE15_TO_VTK,
    }
}

/// The VTK cell type number used with [`gmsh_to_vtk`].
pub fn vtk_cell_type(kind: ElementKind) -> u8 {
    match kind {
        ElementKind::Tet4 => 10,
        ElementKind::Tet10 => 24,
        ElementKind::Hex8 => 12,
        ElementKind::Hex20 => 25,
        ElementKind::Hex27 => 29,
        ElementKind::Wedge6 => 13,
        ElementKind::Wedge15 => 26,
    }
}

/// Permutation from gmsh node order to scikit-fem's element-local DOF order
/// (`skfem_local[i] = gmsh_conn[perm[i]]`), for the scikit-fem element of the
/// same space: `ElementTetP1`, `ElementTetP2`, `ElementHex1`,
/// `ElementHexS2` (on a `MeshHex1` of the corners), `ElementHex2`,
/// `ElementWedge1`. `None` for wedge15 (scikit-fem has no quadratic wedge).
///
/// This is the order `skfem.io.from_meshio` gives an element read from a gmsh
/// file. scikit-fem's *global* DOFs are all vertex DOFs first, then edge
/// (face, interior) DOFs by its own entity numbering: compare global
/// matrices by matching `basis.doflocs` with node coordinates.
pub fn gmsh_to_skfem(kind: ElementKind) -> Option<&'static [usize]> {
    match kind {
        ElementKind::Tet4 => Some(&tet::TET4_TO_SKFEM),
        ElementKind::Tet10 => Some(&tet::TET10_TO_SKFEM),
        ElementKind::Hex8 => Some(&hex::HEX8_TO_SKFEM),
        ElementKind::Hex20 => Some(&hex::HEX20_TO_SKFEM),
        ElementKind::Hex27 => Some(&hex::HEX27_TO_SKFEM),
        ElementKind::Wedge6 => Some(&wedge::WEDGE6_TO_SKFEM),
        ElementKind::Wedge15 => None,
    }
}

/// Jacobian of the isoparametric map, `J_ij = Σ_a x_a,i ∂N_a/∂ξ_j`
/// (row i: physical coordinate, column j: reference direction).
///
/// `dn` and `coords` are taken up to the shorter of the two lengths (pass
/// exactly `node_count` of each).
#[inline]
pub fn jacobian(dn: &[[f64; 3]], coords: &[[f64; 3]]) -> [[f64; 3]; 3] {
    let mut j = [[0.0; 3]; 3];
    for (d, x) in dn.iter().zip(coords) {
        for r in 0..3 {
            for c in 0..3 {
                j[r][c] += x[r] * d[c];
            }
        }
    }
    j
}

/// Inverse and determinant of a 3×3 matrix (cofactor formula).
///
/// A singular matrix gives `det == 0` and a non-finite inverse: check `det`
/// (for an element Jacobian, `det > 0` means a valid, positively oriented
/// element at that point).
#[inline]
pub fn inverse_and_det(j: [[f64; 3]; 3]) -> ([[f64; 3]; 3], f64) {
    let c00 = j[1][1] * j[2][2] - j[1][2] * j[2][1];
    let c01 = j[1][2] * j[2][0] - j[1][0] * j[2][2];
    let c02 = j[1][0] * j[2][1] - j[1][1] * j[2][0];
    let det = j[0][0] * c00 + j[0][1] * c01 + j[0][2] * c02;
    let r = 1.0 / det;
    let inv = [
        [
            c00 * r,
            (j[0][2] * j[2][1] - j[0][1] * j[2][2]) * r,
            (j[0][1] * j[1][2] - j[0][2] * j[1][1]) * r,
        ],
        [
            c01 * r,
            (j[0][0] * j[2][2] - j[0][2] * j[2][0]) * r,
            (j[0][2] * j[1][0] - j[0][0] * j[1][2]) * r,
        ],
        [
            c02 * r,
            (j[0][1] * j[2][0] - j[0][0] * j[2][1]) * r,
            (j[0][0] * j[1][1] - j[0][1] * j[1][0]) * r,
        ],
    ];
    (inv, det)
}

#[cfg(test)]
mod tests;
