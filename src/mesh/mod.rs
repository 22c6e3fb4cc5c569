//! Reading gmsh meshes (MSH 2.2 and 4.1, ASCII and binary).
//!
//! The reader produces a [`Mesh`]: nodes in mesh order (nodes that no volume
//! element uses are dropped), volume elements grouped by [`ElementKind`] in
//! [`ElementBlock`]s, and [`PhysicalGroup`]s. Lower-dimensional physical
//! groups (points, curves, surfaces) become node sets, later used for
//! boundary conditions and interfaces. Gmsh node tags are kept beside the
//! nodal arrays so that every output can name nodes.
//!
//! This stage knows nothing of materials or degrees of freedom.
//!
//! # What is read
//!
//! - MSH 2.2 and 4.1, ASCII or binary (data-size 8; binary files of either
//!   byte order). Other versions (4.0, 3.0, ...) are rejected with a message
//!   naming the version and the supported ones.
//! - `$PhysicalNames`, `$Entities` (4.1: the entity → physical map),
//!   `$Nodes` (4.1 parametric blocks and 2.2 `$ParametricNodes` included:
//!   parametric coordinates are skipped), `$Elements`. Any other section is
//!   skipped with a warning. Node and element tags may be sparse.
//! - In MSH 2.2 the physical tag of an element is its first tag, its
//!   elementary entity the second; gmsh writes an element that belongs to
//!   several physical groups once per group (with a new tag each time): such
//!   consecutive copies count as one element, the first tag is kept.
//! - Kept: volume elements of the kinds of [`ElementKind`]; any other volume
//!   element (pyramids, 18-node prisms, cubic tetrahedra, ...) is an error
//!   naming its type and tag. Lower-dimensional elements (point elements
//!   included) only define the node sets of physical groups.
//! - Errors ([`MeshError`]) name the file, the line (ASCII) or byte offset
//!   (binary) and what was expected. Malformed input never panics: every
//!   count is checked against the bytes left before anything is allocated.
//! - Element Jacobians are not checked here (the `fem` stage does it).

// Each file uses only those below it: `format` (`$MeshFormat`) dispatches
// to `msh22` / `msh41`, which fill the intermediate mesh of `raw` through
// the cursor of `scan`; `build` turns it into the public mesh of `types`.
/// `RawMesh::into_mesh`: volume filtering, renumbering, physical groups.
mod build;
mod error;
mod format;
mod kind;
mod msh22;
mod msh41;
mod raw;
mod scan;
mod types;
mod units;

pub use error::{Location, MeshError};
pub use kind::{gmsh_type_info, ElementKind};
pub use types::{ElementBlock, Mesh, PhysicalGroup};
pub use units::LengthUnit;

use std::path::Path;

impl Mesh {
    /// Reads a gmsh mesh of any supported version and encoding.
    ///
    /// Errors name the file, the line (ASCII) or byte offset (binary) and what
    /// was expected. A mesh with no supported volume element is an error.
    pub fn read(path: impl AsRef<Path>) -> Result<Mesh, MeshError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| MeshError::io(path, e))?;
        Self::from_bytes(path, &bytes)
    }

    /// Parses a gmsh mesh held in memory; `path` is used for messages only.
    pub fn from_bytes(path: impl AsRef<Path>, bytes: &[u8]) -> Result<Mesh, MeshError> {
        let path = path.as_ref();
        let raw = format::parse(path, bytes)?;
        raw.into_mesh(path)
    }
}
