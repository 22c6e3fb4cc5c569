//! The mesh the reader produces: nodes, blocks of volume elements and
//! physical groups, with the queries later stages use.

use super::error::{Location, MeshError};
use super::kind::ElementKind;
use std::path::PathBuf;

/// A block of volume elements of one kind.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementBlock {
    /// Element kind (all elements of the block have it).
    pub kind: ElementKind,
    /// Gmsh element tags, one per element.
    pub tags: Vec<u64>,
    /// Gmsh elementary entity (volume) tag of each element.
    pub entities: Vec<i32>,
    /// Connectivity: `kind.node_count()` node indices (into [`Mesh::nodes`])
    /// per element, in gmsh node order.
    pub connectivity: Vec<usize>,
}

impl ElementBlock {
    /// Number of elements in the block.
    pub fn len(&self) -> usize {
        self.tags.len()
    }

    /// True when the block holds no element.
    pub fn is_empty(&self) -> bool {
        self.tags.is_empty()
    }

    /// Node indices of element `e`.
    pub fn element(&self, e: usize) -> &[usize] {
        let n = self.kind.node_count();
        &self.connectivity[e * n..(e + 1) * n]
    }
}

/// A gmsh physical group.
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicalGroup {
    /// Dimension: 0 points, 1 curves, 2 surfaces, 3 volumes.
    pub dim: u8,
    /// Gmsh physical tag.
    pub tag: i32,
    /// Name from `$PhysicalNames`, or `"<dim>:<tag>"` when it has none.
    pub name: String,
    /// Elementary entities (of dimension `dim`) that belong to the group.
    pub entities: Vec<i32>,
    /// Number of elements of the group's dimension read for it.
    pub element_count: usize,
    /// Sorted, unique node indices (into [`Mesh::nodes`]) of the group's elements.
    pub nodes: Vec<usize>,
}

/// A volume mesh read from a gmsh file.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// The file the mesh was read from (for messages).
    pub path: PathBuf,
    /// Node coordinates, in the length unit of the file.
    pub nodes: Vec<[f64; 3]>,
    /// Gmsh tag of each node.
    pub node_tags: Vec<u64>,
    /// Volume elements, one block per kind present, in [`ElementKind::ALL`] order.
    pub blocks: Vec<ElementBlock>,
    /// Physical groups, sorted by (dimension, tag).
    pub groups: Vec<PhysicalGroup>,
    /// Number of nodes in the file that no volume element uses (dropped).
    pub dropped_nodes: usize,
    /// Non-fatal remarks made while reading (dropped nodes, skipped sections, ...).
    pub warnings: Vec<String>,
}

impl Mesh {
    /// Total number of volume elements.
    pub fn element_count(&self) -> usize {
        self.blocks.iter().map(|b| b.len()).sum()
    }

    /// The physical group with this name (any dimension), if any.
    pub fn group(&self, name: &str) -> Option<&PhysicalGroup> {
        self.groups.iter().find(|g| g.name == name)
    }

    /// Like [`Mesh::group`], but an error that lists the valid names.
    pub fn require_group(&self, name: &str) -> Result<&PhysicalGroup, MeshError> {
        self.group(name).ok_or_else(|| {
            let valid: Vec<String> = self
                .groups
                .iter()
                .map(|g| format!("{} (dim {})", g.name, g.dim))
                .collect();
            MeshError::new(
                &self.path,
                Location::None,
                format!(
                    "no physical group named '{name}'; the mesh has: {}",
                    if valid.is_empty() {
                        "none".to_string()
                    } else {
                        valid.join(", ")
                    }
                ),
            )
        })
    }

    /// Multiplies every coordinate by `factor` (unit conversion to metres).
    pub fn scale(&mut self, factor: f64) {
        for p in &mut self.nodes {
            for c in p.iter_mut() {
                *c *= factor;
            }
        }
    }

    /// Axis-aligned bounding box `(min, max)` of the nodes.
    pub fn bounding_box(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.nodes {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }
}
