//! From [`RawMesh`] to [`Mesh`]: keep the volume elements, drop the nodes
//! they do not use, renumber, and build the physical groups.

use super::error::{Location, MeshError};
use super::kind::{gmsh_type_info, ElementKind};
use super::raw::{RawBlock, RawMesh};
use super::types::{ElementBlock, Mesh, PhysicalGroup};
use std::collections::BTreeMap;
use std::path::Path;

const UNUSED: u32 = u32::MAX;

impl RawMesh {
    /// Builds the public mesh.
    ///
    /// - Volume (dimension-3) elements of the supported kinds are kept, one
    ///   [`ElementBlock`] per kind in [`ElementKind::ALL`] order, elements in
    ///   file order. A volume element of any other type is an error.
    /// - Nodes that no volume element uses are dropped (counted in
    ///   `dropped_nodes`, with a warning); the others are numbered 0..n in
    ///   file order, their gmsh tags kept in `node_tags`.
    /// - Each physical group (from the entity map and `$PhysicalNames`)
    ///   gets its entities, the number of its elements (of the group's
    ///   dimension, in those entities; point elements count) and the sorted
    ///   node indices of those elements that survived the node filter.
    /// - A mesh without volume elements is an error.
    pub(super) fn into_mesh(self, path: &Path) -> Result<Mesh, MeshError> {
        self.check_volume_elements(path)?;
        let RawMesh {
            names,
            entity_physicals,
            node_tags,
            coords,
            blocks,
            mut warnings,
            ..
        } = self;
        let kept = KeptNodes::new(&blocks, &node_tags, &coords);
        let dropped_nodes = node_tags.len() - kept.nodes.len();
        if dropped_nodes > 0 {
            warnings.push(format!(
                "{dropped_nodes} nodes are used by no volume element and were dropped"
            ));
        }
        let out_blocks = volume_blocks(&blocks, &kept.new_index);
        let sources = GroupSources {
            names: &names,
            blocks: &blocks,
            new_index: &kept.new_index,
        };
        let groups = sources.groups(&entity_physicals, &mut warnings);
        Ok(Mesh {
            path: path.to_path_buf(),
            nodes: kept.nodes,
            node_tags: kept.tags,
            blocks: out_blocks,
            groups,
            dropped_nodes,
            warnings,
        })
    }

    /// Every volume element is of a supported kind, and there is one.
    fn check_volume_elements(&self, path: &Path) -> Result<(), MeshError> {
        let mut by_dim = [0usize; 4];
        for b in &self.blocks {
            by_dim[usize::from(b.dim.min(3))] += b.tags.len();
            if b.dim == 3
                && !b.tags.is_empty()
                && ElementKind::from_gmsh_type(b.gmsh_type).is_none()
            {
                let name = gmsh_type_info(b.gmsh_type).map_or("unknown type", |i| i.2);
                let supported: Vec<String> = ElementKind::ALL
                    .iter()
                    .map(|k| format!("{k} ({})", k.gmsh_type()))
                    .collect();
                return Err(MeshError::new(
                    path,
                    b.loc,
                    format!(
                        "element {} (block of volume {}): gmsh element type {} ({name}) is not \
                         supported; supported volume elements: {}",
                        b.tags[0],
                        b.entity,
                        b.gmsh_type,
                        supported.join(", ")
                    ),
                ));
            }
        }
        if by_dim[3] == 0 {
            return Err(MeshError::new(
                path,
                Location::None,
                format!(
                    "no volume elements (tetrahedra, hexahedra, prisms) in the mesh; found: \
                     {} point, {} curve and {} surface elements",
                    by_dim[0], by_dim[1], by_dim[2]
                ),
            ));
        }
        Ok(())
    }
}

/// The nodes that volume elements use, renumbered 0..n in file order.
struct KeptNodes {
    /// New index of each raw node ([`UNUSED`]: dropped).
    new_index: Vec<u32>,
    /// Coordinates of the kept nodes.
    nodes: Vec<[f64; 3]>,
    /// Gmsh tags of the kept nodes.
    tags: Vec<u64>,
}

impl KeptNodes {
    fn new(blocks: &[RawBlock], node_tags: &[u64], coords: &[[f64; 3]]) -> KeptNodes {
        let n_raw = node_tags.len();
        let mut new_index = vec![UNUSED; n_raw];
        for b in blocks.iter().filter(|b| b.dim == 3) {
            for &n in &b.nodes {
                if let Some(slot) = new_index.get_mut(n as usize) {
                    *slot = 0;
                }
            }
        }
        let mut nodes = Vec::new();
        let mut tags = Vec::new();
        for (i, slot) in new_index.iter_mut().enumerate() {
            if *slot != UNUSED {
                *slot = nodes.len() as u32;
                if let (Some(&t), Some(&x)) = (node_tags.get(i), coords.get(i)) {
                    tags.push(t);
                    nodes.push(x);
                }
            }
        }
        KeptNodes {
            new_index,
            nodes,
            tags,
        }
    }
}

/// The volume elements, one block per kind in [`ElementKind::ALL`] order
/// (elements in file order), connectivity in kept-node indices.
fn volume_blocks(blocks: &[RawBlock], new_index: &[u32]) -> Vec<ElementBlock> {
    let mut out_blocks = Vec::new();
    for kind in ElementKind::ALL {
        let mut eb = ElementBlock {
            kind,
            tags: Vec::new(),
            entities: Vec::new(),
            connectivity: Vec::new(),
        };
        for b in blocks
            .iter()
            .filter(|b| b.dim == 3 && b.gmsh_type == kind.gmsh_type())
        {
            eb.tags.extend_from_slice(&b.tags);
            eb.entities
                .extend(std::iter::repeat_n(b.entity, b.tags.len()));
            eb.connectivity.extend(
                b.nodes
                    .iter()
                    .map(|&n| new_index.get(n as usize).map_or(0, |&i| i as usize)),
            );
        }
        if !eb.is_empty() {
            out_blocks.push(eb);
        }
    }
    out_blocks
}

/// What the physical groups are made from.
struct GroupSources<'a> {
    /// `$PhysicalNames` entries: (dim, physical tag, name).
    names: &'a [(u8, i32, String)],
    /// Element blocks of all dimensions.
    blocks: &'a [RawBlock],
    /// New index of each raw node ([`UNUSED`]: dropped).
    new_index: &'a [u32],
}

impl GroupSources<'_> {
    /// The physical groups, sorted by (dimension, tag): from the entity →
    /// physical map and `$PhysicalNames` (a name without elements is a
    /// group with none); groups without elements or with dropped nodes are
    /// warned of.
    fn groups(
        &self,
        entity_physicals: &BTreeMap<(u8, i32), Vec<i32>>,
        warnings: &mut Vec<String>,
    ) -> Vec<PhysicalGroup> {
        // (dim, tag) → entities.
        let mut groups_map: BTreeMap<(u8, i32), Vec<i32>> = BTreeMap::new();
        for (&(dim, ent), phys) in entity_physicals {
            for &p in phys {
                groups_map.entry((dim, p)).or_default().push(ent);
            }
        }
        for (dim, tag, _) in self.names {
            groups_map.entry((*dim, *tag)).or_default();
        }
        let mut groups = Vec::with_capacity(groups_map.len());
        for ((dim, tag), entities) in groups_map {
            let (group, warning) = self.group(dim, tag, entities);
            warnings.extend(warning);
            groups.push(group);
        }
        groups
    }

    /// One physical group: its sorted entities, name (the last one given,
    /// else `dim:tag`), element count and the kept nodes of its elements;
    /// and the warning about it, if any.
    fn group(&self, dim: u8, tag: i32, mut entities: Vec<i32>) -> (PhysicalGroup, Option<String>) {
        entities.sort_unstable();
        entities.dedup();
        let name = self
            .names
            .iter()
            .rev()
            .find(|n| n.0 == dim && n.1 == tag)
            .map_or_else(|| format!("{dim}:{tag}"), |n| n.2.clone());
        let mut element_count = 0;
        let mut raw_nodes: Vec<u32> = Vec::new();
        for b in self.blocks {
            if b.dim == dim && entities.binary_search(&b.entity).is_ok() {
                element_count += b.tags.len();
                raw_nodes.extend_from_slice(&b.nodes);
            }
        }
        raw_nodes.sort_unstable();
        raw_nodes.dedup();
        let mut group_nodes = Vec::with_capacity(raw_nodes.len());
        let mut lost = 0usize;
        for n in raw_nodes {
            match self.new_index.get(n as usize) {
                Some(&i) if i != UNUSED => group_nodes.push(i as usize),
                _ => lost += 1,
            }
        }
        let warning = if element_count == 0 {
            Some(format!(
                "physical group '{name}' (dim {dim}, tag {tag}) has no elements"
            ))
        } else if lost > 0 {
            Some(format!(
                "physical group '{name}' (dim {dim}, tag {tag}): {lost} of its nodes are \
                 used by no volume element and were dropped from it"
            ))
        } else {
            None
        };
        let group = PhysicalGroup {
            dim,
            tag,
            name,
            entities,
            element_count,
            nodes: group_nodes,
        };
        (group, warning)
    }
}
