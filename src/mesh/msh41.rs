//! MSH 4.1, ASCII and binary.
//!
//! Both encodings have the same layout; in binary files every value of
//! `$Entities`, `$Nodes` and `$Elements` (counts included) is binary:
//! `int` is 4 bytes, `size_t` and `double` are 8 bytes (data-size 8), in the
//! byte order given by `$MeshFormat`. `$PhysicalNames` stays ASCII.
//!
//! - `$Entities`: `numPoints numCurves numSurfaces numVolumes` (size_t),
//!   then per point `tag(int) x y z(double) numPhysicalTags(size_t)
//!   physicalTag(int)...`, and per curve / surface / volume
//!   `tag(int) minX minY minZ maxX maxY maxZ(double) numPhysicalTags(size_t)
//!   physicalTag(int)... numBounding(size_t) boundingTag(int)...`.
//! - `$Nodes`: `numEntityBlocks numNodes minNodeTag maxNodeTag` (size_t),
//!   then per block `entityDim entityTag parametric(int) numNodesInBlock(size_t)`,
//!   the block's node tags (size_t), then per node `x y z` (double) followed,
//!   when `parametric` is 1, by `entityDim` parametric coordinates (skipped).
//! - `$Elements`: `numEntityBlocks numElements minTag maxTag` (size_t), then
//!   per block `entityDim entityTag elementType(int) numElementsInBlock(size_t)`
//!   and per element `tag nodeTag...` (size_t).
//!
//! Node and element tags may be sparse. Other sections are skipped.

use super::error::MeshError;
use super::kind::gmsh_type_info;
use super::raw::{check_section_order, read_sections, RawBlock, RawMesh};
use super::scan::{Scanner, Section};

/// Reads the sections after `$MeshFormat` of a 4.1 file.
pub(super) fn parse(s: &mut Scanner<'_>, raw: &mut RawMesh) -> Result<(), MeshError> {
    let mut seen_entities = false;
    read_sections(s, raw, |s, raw, sec| match sec.name {
        "Entities" => {
            if seen_entities {
                return Err(s.error_at(sec.loc, "a second $Entities section"));
            }
            seen_entities = true;
            read_entities(s, raw, sec)?;
            Ok(true)
        }
        "Nodes" => {
            check_section_order(s, raw, sec, true)?;
            read_nodes(s, raw, sec)?;
            Ok(true)
        }
        "Elements" => {
            check_section_order(s, raw, sec, false)?;
            read_elements(s, raw, sec)?;
            Ok(true)
        }
        _ => Ok(false),
    })
}

const ENTITY_KINDS: [&str; 4] = ["points", "curves", "surfaces", "volumes"];

/// `$Entities`: records the physical tags of every entity.
fn read_entities(
    s: &mut Scanner<'_>,
    raw: &mut RawMesh,
    sec: &Section<'_>,
) -> Result<(), MeshError> {
    let mut counts = [0u64; 4];
    for (c, kind) in counts.iter_mut().zip(ENTITY_KINDS) {
        *c = s.size(&format!("the number of {kind} in $Entities"))?;
    }
    for (dim, (&count, kind)) in counts.iter().zip(ENTITY_KINDS).enumerate() {
        // Smallest record: tag, 3 (points) or 6 doubles, two counts.
        let (ascii, binary) = if dim == 0 { (10, 36) } else { (18, 68) };
        let n = s.check_count(count, ascii, binary, kind)?;
        for i in 0..n {
            s.expect_data(|| format!("$Entities announced {n} {kind}, but only {i} were found"))?;
            let tag = s.int("an entity tag")?;
            let ncoords = if dim == 0 { 3 } else { 6 };
            for _ in 0..ncoords {
                s.double("an entity coordinate or bounding-box value")?;
            }
            let np = s.size("the number of physical tags of an entity")?;
            let np = s.check_count(np, 2, 4, "physical tags of an entity")?;
            for _ in 0..np {
                let p = s.int("a physical tag")?;
                raw.add_entity_physical(dim as u8, tag, p);
            }
            if dim > 0 {
                let nb = s.size("the number of bounding entities of an entity")?;
                let nb = s.check_count(nb, 2, 4, "bounding entities of an entity")?;
                for _ in 0..nb {
                    s.int("a bounding entity tag")?;
                }
            }
        }
    }
    let total: u64 = counts.iter().fold(0u64, |a, &c| a.saturating_add(c));
    s.end_section(sec, &format!("the {total} entities announced"))
}

/// `$Nodes`: entity blocks of node tags then coordinates.
fn read_nodes(s: &mut Scanner<'_>, raw: &mut RawMesh, sec: &Section<'_>) -> Result<(), MeshError> {
    let nblocks = s.size("the number of node entity blocks")?;
    let nnodes = s.size("the number of nodes")?;
    s.size("the minimum node tag")?;
    s.size("the maximum node tag")?;
    let nblocks = s.check_count(nblocks, 8, 20, "node entity blocks")?;
    let nnodes = s.check_count(nnodes, 8, 32, "nodes")?;
    raw.begin_nodes(nnodes);
    let mut total = 0usize;
    for b in 1..=nblocks {
        s.expect_data(|| {
            format!(
                "$Nodes announced {nblocks} entity blocks, but only {} were found",
                b - 1
            )
        })?;
        let bloc = s.loc();
        let edim = s.int("the entity dimension of a node block")?;
        s.int("the entity tag of a node block")?;
        let param = s.int("the parametric flag (0 or 1) of a node block")?;
        let n = s.size("the number of nodes in a node block")?;
        if !(0..=3).contains(&edim) {
            return Err(s.error_at(
                bloc,
                format!("node block {b}: entity dimension {edim}, expected 0 to 3"),
            ));
        }
        if param != 0 && param != 1 {
            return Err(s.error_at(
                bloc,
                format!("node block {b}: parametric flag {param}, expected 0 or 1"),
            ));
        }
        // Parametric coordinates u (dim >= 1), v (dim >= 2), w (dim 3).
        let extra = if param == 1 { edim as usize } else { 0 };
        let n = s.check_count(n, 8 + 2 * extra, 32 + 8 * extra, "nodes in a node block")?;
        total = total.saturating_add(n);
        if total > nnodes {
            return Err(s.error_at(
                bloc,
                format!(
                    "node block {b} brings the number of nodes to {total}, more than the \
                     {nnodes} announced in the $Nodes header"
                ),
            ));
        }
        for i in 0..n {
            s.expect_data(|| {
                format!("node block {b} announced {n} nodes, but only {i} node tags were found")
            })?;
            let loc = s.loc();
            let tag = s.size("a node tag")?;
            raw.push_node_tag(tag).map_err(|m| s.error_at(loc, m))?;
        }
        for i in 0..n {
            s.expect_data(|| {
                format!("node block {b} announced {n} nodes, but only {i} coordinates were found")
            })?;
            let loc = s.loc();
            let x = s.double("a node x coordinate")?;
            let y = s.double("a node y coordinate")?;
            let z = s.double("a node z coordinate")?;
            for _ in 0..extra {
                s.double("a parametric coordinate of a node")?;
            }
            raw.push_coords([x, y, z]).map_err(|m| s.error_at(loc, m))?;
        }
    }
    if total != nnodes {
        return Err(s.error(format!(
            "the $Nodes header announced {nnodes} nodes, but its {nblocks} blocks hold {total}"
        )));
    }
    s.end_section(sec, &format!("the {nnodes} nodes announced"))
}

/// `$Elements`: entity blocks of one element type each.
fn read_elements(
    s: &mut Scanner<'_>,
    raw: &mut RawMesh,
    sec: &Section<'_>,
) -> Result<(), MeshError> {
    let nblocks = s.size("the number of element entity blocks")?;
    let nelems = s.size("the number of elements")?;
    s.size("the minimum element tag")?;
    s.size("the maximum element tag")?;
    let nblocks = s.check_count(nblocks, 8, 20, "element entity blocks")?;
    let nelems = s.check_count(nelems, 4, 16, "elements")?;
    let mut total = 0usize;
    for b in 1..=nblocks {
        s.expect_data(|| {
            format!(
                "$Elements announced {nblocks} entity blocks, but only {} were found",
                b - 1
            )
        })?;
        let bloc = s.loc();
        let edim = s.int("the entity dimension of an element block")?;
        let etag = s.int("the entity tag of an element block")?;
        let tloc = s.loc();
        let etype = s.int("the element type of an element block")?;
        let n = s.size("the number of elements in an element block")?;
        let (dim, nn, tname) = gmsh_type_info(etype).ok_or_else(|| {
            s.error_at(
                tloc,
                format!(
                    "element block {b} (entity {edim}:{etag}): unknown gmsh element type \
                     {etype}; expected a gmsh type number such as 4 (4-node tetrahedron)"
                ),
            )
        })?;
        if i32::from(dim) != edim {
            return Err(s.error_at(
                bloc,
                format!(
                    "element block {b}: type {etype} ({tname}) has dimension {dim}, but the \
                     block's entity has dimension {edim}"
                ),
            ));
        }
        let n = s.check_count(
            n,
            2 * (1 + nn),
            8 * (1 + nn),
            "elements in an element block",
        )?;
        total = total.saturating_add(n);
        if total > nelems {
            return Err(s.error_at(
                bloc,
                format!(
                    "element block {b} brings the number of elements to {total}, more than \
                     the {nelems} announced in the $Elements header"
                ),
            ));
        }
        let mut block = RawBlock {
            dim,
            entity: etag,
            gmsh_type: etype,
            loc: bloc,
            tags: Vec::with_capacity(n),
            nodes: Vec::with_capacity(n * nn),
        };
        for i in 0..n {
            s.expect_data(|| {
                format!("element block {b} announced {n} elements, but only {i} were found")
            })?;
            let tag = s.size("an element tag")?;
            for _ in 0..nn {
                let loc = s.loc();
                let nt = s.size("a node tag of an element")?;
                let idx = raw.node_index(nt, tag).map_err(|m| s.error_at(loc, m))?;
                block.nodes.push(idx);
            }
            block.tags.push(tag);
        }
        raw.blocks.push(block);
    }
    if total != nelems {
        return Err(s.error(format!(
            "the $Elements header announced {nelems} elements, but its {nblocks} blocks hold {total}"
        )));
    }
    s.end_section(sec, &format!("the {nelems} elements announced"))
}
