//! The intermediate mesh both format parsers fill, the section loop they
//! share, and the shared `$PhysicalNames` reader.
//!
//! [`RawMesh`] holds everything read from the file in file order: all nodes
//! (with their gmsh tags), element blocks of every dimension (node references
//! already resolved to node indices), the entity → physical-tag map and the
//! physical names. `RawMesh::into_mesh` (in `build.rs`) turns it into the
//! public [`Mesh`](super::Mesh).

use super::error::{Location, MeshError};
use super::scan::{Scanner, Section};
use std::collections::{BTreeMap, HashMap};

/// Map from a gmsh tag to a 0-based index, dense for compact tags and
/// hashed for tags far beyond the announced count (sparse numbering).
pub(super) struct TagMap {
    dense: Vec<u32>,
    /// Tags below `limit` live in `dense`; others in `sparse`.
    limit: u64,
    sparse: HashMap<u64, u32>,
}

const ABSENT: u32 = u32::MAX;

impl TagMap {
    /// An empty map for about `count` tags (already checked against the
    /// file size, so the dense table stays proportional to the file).
    pub fn new(count: usize) -> Self {
        let limit = (count as u64).saturating_mul(4).saturating_add(1 << 16);
        TagMap {
            dense: Vec::new(),
            limit,
            sparse: HashMap::new(),
        }
    }

    /// Inserts `tag → index`; on a duplicate tag returns the existing index.
    pub fn insert(&mut self, tag: u64, index: u32) -> Result<(), u32> {
        if tag < self.limit {
            let t = tag as usize;
            if t >= self.dense.len() {
                self.dense.resize(t + 1, ABSENT);
            }
            match self.dense[t] {
                ABSENT => {
                    self.dense[t] = index;
                    Ok(())
                }
                old => Err(old),
            }
        } else {
            match self.sparse.insert(tag, index) {
                None => Ok(()),
                Some(old) => {
                    self.sparse.insert(tag, old);
                    Err(old)
                }
            }
        }
    }

    /// The index of `tag`, if present.
    pub fn get(&self, tag: u64) -> Option<u32> {
        if tag < self.limit {
            self.dense
                .get(tag as usize)
                .copied()
                .filter(|&i| i != ABSENT)
        } else {
            self.sparse.get(&tag).copied()
        }
    }
}

/// Elements of one gmsh type in one elementary entity, in file order.
pub(super) struct RawBlock {
    /// Dimension of the entity (and of the element type).
    pub dim: u8,
    /// Elementary entity tag (0 when a 2.2 file gives none).
    pub entity: i32,
    /// Gmsh element type number.
    pub gmsh_type: i32,
    /// Where the block (or its first element) was read.
    pub loc: Location,
    /// Gmsh element tags.
    pub tags: Vec<u64>,
    /// Node indices into [`RawMesh::node_tags`], one run of the type's
    /// node count per element.
    pub nodes: Vec<u32>,
}

/// Everything read from a gmsh file, before volume filtering and renumbering.
pub(super) struct RawMesh {
    /// `$PhysicalNames` entries: (dim, physical tag, name).
    pub names: Vec<(u8, i32, String)>,
    /// Physical tags of each elementary entity (dim, entity tag): from
    /// `$Entities` in 4.1, from the element tags in 2.2.
    pub entity_physicals: BTreeMap<(u8, i32), Vec<i32>>,
    /// Gmsh tag of each node, in file order.
    pub node_tags: Vec<u64>,
    /// Coordinates of each node, in file order.
    pub coords: Vec<[f64; 3]>,
    node_map: TagMap,
    /// Element blocks of all dimensions, in file order.
    pub blocks: Vec<RawBlock>,
    /// Non-fatal remarks.
    pub warnings: Vec<String>,
    /// A `$Nodes` section has been read.
    pub have_nodes: bool,
    /// An `$Elements` section has been read.
    pub have_elements: bool,
}

impl RawMesh {
    /// An empty mesh, before any section is read.
    pub fn new() -> Self {
        RawMesh {
            names: Vec::new(),
            entity_physicals: BTreeMap::new(),
            node_tags: Vec::new(),
            coords: Vec::new(),
            node_map: TagMap::new(0),
            blocks: Vec::new(),
            warnings: Vec::new(),
            have_nodes: false,
            have_elements: false,
        }
    }

    /// Prepares for `count` nodes (a count already checked against the file size).
    pub fn begin_nodes(&mut self, count: usize) {
        self.node_tags.reserve(count);
        self.coords.reserve(count);
        self.node_map = TagMap::new(count);
    }

    /// Records the tag of the next node; a duplicate tag is an error message.
    pub fn push_node_tag(&mut self, tag: u64) -> Result<(), String> {
        let index = u32::try_from(self.node_tags.len())
            .ok()
            .filter(|&i| i != ABSENT)
            .ok_or_else(|| "too many nodes (more than 4294967294)".to_string())?;
        self.node_map.insert(tag, index).map_err(|old| {
            format!(
                "duplicate node tag {tag}: node {} and node {} of $Nodes have the same tag",
                old as usize + 1,
                index as usize + 1
            )
        })?;
        self.node_tags.push(tag);
        Ok(())
    }

    /// Records the coordinates of the next node (in tag order of
    /// [`RawMesh::push_node_tag`]); non-finite values are an error message.
    pub fn push_coords(&mut self, xyz: [f64; 3]) -> Result<(), String> {
        if !xyz.iter().all(|c| c.is_finite()) {
            let tag = self.node_tags.get(self.coords.len()).copied().unwrap_or(0);
            return Err(format!("node {tag} has a non-finite coordinate {xyz:?}"));
        }
        self.coords.push(xyz);
        Ok(())
    }

    /// The node index of a gmsh node tag, or the error message for an
    /// element (tag `element`) that references a node that does not exist.
    pub fn node_index(&self, tag: u64, element: u64) -> Result<u32, String> {
        self.node_map.get(tag).ok_or_else(|| {
            format!("element {element} references node {tag}, which is not defined in $Nodes")
        })
    }

    /// Adds `phys` to the physical tags of entity (dim, entity).
    pub fn add_entity_physical(&mut self, dim: u8, entity: i32, phys: i32) {
        let v = self.entity_physicals.entry((dim, entity)).or_default();
        if !v.contains(&phys) {
            v.push(phys);
        }
    }
}

/// Runs the section loop shared by both versions: `handle` reads the
/// sections it knows and returns `false` for the others, which are skipped
/// with a warning. `$PhysicalNames` is read here. At the end the file must
/// have had `$Nodes` and `$Elements`.
pub(super) fn read_sections<'a>(
    s: &mut Scanner<'a>,
    raw: &mut RawMesh,
    mut handle: impl FnMut(&mut Scanner<'a>, &mut RawMesh, &Section<'a>) -> Result<bool, MeshError>,
) -> Result<(), MeshError> {
    let mut seen_names = false;
    while let Some(sec) = s.next_section()? {
        match sec.name {
            "MeshFormat" => {
                return Err(s.error_at(sec.loc, "a second $MeshFormat section"));
            }
            "PhysicalNames" => {
                if seen_names {
                    return Err(s.error_at(sec.loc, "a second $PhysicalNames section"));
                }
                seen_names = true;
                read_physical_names(s, raw, &sec)?;
            }
            _ => {
                if !handle(s, raw, &sec)? {
                    let w = s.skip_section(&sec)?;
                    raw.warnings.push(w);
                }
            }
        }
    }
    if !raw.have_nodes {
        return Err(MeshError::new(
            s.path(),
            Location::None,
            "the file has no $Nodes section",
        ));
    }
    if !raw.have_elements {
        return Err(MeshError::new(
            s.path(),
            Location::None,
            "the file has no $Elements section",
        ));
    }
    Ok(())
}

/// Checks the order of `$Nodes` / `$Elements` sections: each at most once,
/// nodes first. `nodes` tells which one `sec` is.
pub(super) fn check_section_order(
    s: &Scanner<'_>,
    raw: &mut RawMesh,
    sec: &Section<'_>,
    nodes: bool,
) -> Result<(), MeshError> {
    let seen = if nodes {
        raw.have_nodes
    } else {
        raw.have_elements
    };
    if seen {
        return Err(s.error_at(sec.loc, format!("a second ${} section", sec.name)));
    }
    if !nodes && !raw.have_nodes {
        return Err(s.error_at(
            sec.loc,
            "$Elements comes before $Nodes; expected the nodes first (as gmsh writes them)",
        ));
    }
    if nodes {
        raw.have_nodes = true;
    } else {
        raw.have_elements = true;
    }
    Ok(())
}

/// `$PhysicalNames` (ASCII in every encoding):
/// `count`, then `dim tag "name"` per line.
fn read_physical_names(
    s: &mut Scanner<'_>,
    raw: &mut RawMesh,
    sec: &Section<'_>,
) -> Result<(), MeshError> {
    let count: u64 = s.parse("the number of physical names")?;
    let count = s.check_count(count, 6, 6, "physical names")?;
    for i in 0..count {
        s.expect_data(|| {
            format!("$PhysicalNames announced {count} names, but only {i} were found")
        })?;
        let dloc = s.loc();
        let dim: u8 = s.parse("a physical dimension (0 to 3)")?;
        if dim > 3 {
            return Err(s.error_at(dloc, format!("physical dimension {dim}: expected 0 to 3")));
        }
        let tag: i32 = s.parse("a physical tag")?;
        let name = s.name("a quoted physical name")?;
        raw.names.push((dim, tag, name));
    }
    s.end_section(sec, &format!("the {count} physical names announced"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tag_map_dense_and_sparse() {
        let mut m = TagMap::new(10);
        assert!(m.insert(3, 0).is_ok());
        assert!(m.insert(1 << 40, 1).is_ok());
        assert!(m.insert(u64::MAX, 2).is_ok());
        assert_eq!(m.insert(3, 7), Err(0));
        assert_eq!(m.insert(1 << 40, 7), Err(1));
        assert_eq!(m.get(3), Some(0));
        assert_eq!(m.get(1 << 40), Some(1));
        assert_eq!(m.get(u64::MAX), Some(2));
        assert_eq!(m.get(4), None);
        assert_eq!(m.get(1_000_000), None);
        assert!(m.dense.len() <= 4);
    }
}
