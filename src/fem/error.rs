//! Errors of the finite-element stage.

use crate::mesh::Mesh;
use std::path::PathBuf;

/// Why assembly, stress recovery or the geometric stiffness could not be done.
#[derive(Debug, thiserror::Error)]
pub enum FemError {
    /// A material parameter is out of its physical range.
    #[error("invalid material{}: {message}", group.as_ref().map(|g| format!(" for group '{g}'")).unwrap_or_default())]
    InvalidMaterial {
        /// The physical group the material was given for, if any.
        group: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A material names a group the mesh does not have as a volume group.
    #[error("{}: material given for '{name}', which is not a physical volume group of the mesh; volume groups: {}", path.display(), if valid.is_empty() { "none".to_string() } else { valid.join(", ") })]
    UnknownGroup {
        /// The mesh file.
        path: PathBuf,
        /// The name given.
        name: String,
        /// The physical volume groups that exist.
        valid: Vec<String>,
    },
    /// Two materials claim the same element.
    #[error("{}: element {tag} belongs to groups '{first}' and '{second}', which are given different materials", path.display())]
    ConflictingMaterials {
        /// The mesh file.
        path: PathBuf,
        /// Gmsh tag of the element.
        tag: u64,
        /// First group.
        first: String,
        /// Second group.
        second: String,
    },
    /// Elements whose Jacobian determinant is not positive at some quadrature point.
    #[error("{}: {count} element(s) with a non-positive Jacobian determinant (inverted or degenerate), first gmsh element tags: {}; expected positively oriented elements in gmsh node order", path.display(), tags.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(", "))]
    InvertedElements {
        /// The mesh file.
        path: PathBuf,
        /// Number of offending elements.
        count: usize,
        /// Tags of the first offending elements (at most 10).
        tags: Vec<u64>,
    },
    /// An input's dimensions do not fit the mesh or the assembly.
    #[error("{}: {what} has {got}, expected {expected}", path.display())]
    DimensionMismatch {
        /// The mesh file.
        path: PathBuf,
        /// Which input.
        what: String,
        /// What it should have.
        expected: String,
        /// What it has.
        got: String,
    },
}

impl FemError {
    /// The [`FemError::InvertedElements`] error of the `(block, element)`
    /// pairs in `found` (any order): their count and the gmsh tags of the
    /// first 10 in block and element order.
    pub(crate) fn inverted(mesh: &Mesh, mut found: Vec<(u32, u32)>) -> FemError {
        found.sort_unstable();
        let tags = found
            .iter()
            .take(10)
            .map(|&(b, e)| mesh.blocks[b as usize].tags[e as usize])
            .collect();
        FemError::InvertedElements {
            path: mesh.path.clone(),
            count: found.len(),
            tags,
        }
    }
}
