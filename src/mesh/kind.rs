//! Volume element kinds read from gmsh, with their gmsh type numbers.

/// A solid (volume) element supported by the assembly.
///
/// Node order is always gmsh's (see the `fem::element` docs for each kind
/// and its permutation against VTK / scikit-fem).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ElementKind {
    /// 4-node linear tetrahedron (gmsh type 4, CalculiX C3D4).
    Tet4,
    /// 10-node quadratic tetrahedron (gmsh type 11, CalculiX C3D10).
    Tet10,
    /// 8-node trilinear hexahedron (gmsh type 5, CalculiX C3D8).
    Hex8,
    /// 20-node serendipity hexahedron (gmsh type 17, CalculiX C3D20).
    Hex20,
    /// 27-node triquadratic hexahedron (gmsh type 12).
    Hex27,
    /// 6-node linear wedge / prism (gmsh type 6, CalculiX C3D6).
    Wedge6,
    /// 15-node quadratic serendipity wedge (gmsh type 18, CalculiX C3D15).
    Wedge15,
}

impl ElementKind {
    /// All supported kinds, in a fixed order (used for deterministic output).
    pub const ALL: [ElementKind; 7] = [
        ElementKind::Tet4,
        ElementKind::Tet10,
        ElementKind::Hex8,
        ElementKind::Hex20,
        ElementKind::Hex27,
        ElementKind::Wedge6,
        ElementKind::Wedge15,
    ];

    /// The gmsh element type number.
    pub fn gmsh_type(self) -> i32 {
        match self {
            ElementKind::Tet4 => 4,
            ElementKind::Tet10 => 11,
            ElementKind::Hex8 => 5,
            ElementKind::Hex20 => 17,
            ElementKind::Hex27 => 12,
            ElementKind::Wedge6 => 6,
            ElementKind::Wedge15 => 18,
        }
    }

    /// The kind for a gmsh element type number, if it is a supported volume element.
    pub fn from_gmsh_type(t: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.gmsh_type() == t)
    }

    /// Number of nodes of one element.
    pub fn node_count(self) -> usize {
        match self {
            ElementKind::Tet4 => 4,
            ElementKind::Tet10 => 10,
            ElementKind::Hex8 => 8,
            ElementKind::Hex20 => 20,
            ElementKind::Hex27 => 27,
            ElementKind::Wedge6 => 6,
            ElementKind::Wedge15 => 15,
        }
    }

    /// Number of corner (vertex) nodes; gmsh lists them first.
    pub fn corner_count(self) -> usize {
        match self {
            ElementKind::Tet4 | ElementKind::Tet10 => 4,
            ElementKind::Hex8 | ElementKind::Hex20 | ElementKind::Hex27 => 8,
            ElementKind::Wedge6 | ElementKind::Wedge15 => 6,
        }
    }

    /// Short name used in messages and tables (`tet10`, `hex20`, ...).
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Tet4 => "tet4",
            ElementKind::Tet10 => "tet10",
            ElementKind::Hex8 => "hex8",
            ElementKind::Hex20 => "hex20",
            ElementKind::Hex27 => "hex27",
            ElementKind::Wedge6 => "wedge6",
            ElementKind::Wedge15 => "wedge15",
        }
    }
}

impl std::fmt::Display for ElementKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Dimension, node count and name of any gmsh element type (not only volume
/// elements), for skipping lower-dimensional elements and naming unsupported
/// ones in errors. `None` for a type number gmsh does not define here.
pub fn gmsh_type_info(t: i32) -> Option<(u8, usize, &'static str)> {
    Some(match t {
        1 => (1, 2, "2-node line"),
        2 => (2, 3, "3-node triangle"),
        3 => (2, 4, "4-node quadrangle"),
        4 => (3, 4, "4-node tetrahedron"),
        5 => (3, 8, "8-node hexahedron"),
        6 => (3, 6, "6-node prism"),
        7 => (3, 5, "5-node pyramid"),
        8 => (1, 3, "3-node line"),
        9 => (2, 6, "6-node triangle"),
        10 => (2, 9, "9-node quadrangle"),
        11 => (3, 10, "10-node tetrahedron"),
        12 => (3, 27, "27-node hexahedron"),
        13 => (3, 18, "18-node prism"),
        14 => (3, 14, "14-node pyramid"),
        15 => (0, 1, "1-node point"),
        16 => (2, 8, "8-node quadrangle"),
        17 => (3, 20, "20-node hexahedron"),
        18 => (3, 15, "15-node prism"),
        19 => (3, 13, "13-node pyramid"),
        20 => (2, 9, "9-node incomplete triangle"),
        21 => (2, 10, "10-node triangle"),
        22 => (2, 12, "12-node incomplete triangle"),
        23 => (2, 15, "15-node triangle"),
        24 => (2, 15, "15-node incomplete triangle"),
        25 => (2, 21, "21-node triangle"),
        26 => (1, 4, "4-node edge"),
        27 => (1, 5, "5-node edge"),
        28 => (1, 6, "6-node edge"),
        29 => (3, 20, "20-node tetrahedron"),
        30 => (3, 35, "35-node tetrahedron"),
        31 => (3, 56, "56-node tetrahedron"),
        92 => (3, 64, "64-node hexahedron"),
        93 => (3, 125, "125-node hexahedron"),
        _ => return None,
    })
}
