//! MSH 2.2, ASCII and binary.
//!
//! - `$Nodes`: `number-of-nodes` (an ASCII line in both encodings), then
//!   per node `tag x y z`; binary: `tag(int) x y z(double)`.
//!   `$ParametricNodes` (written with `Mesh.SaveParametric`) adds
//!   `entity-dim entity-tag` (int) and `entity-dim` parametric coordinates
//!   for curve and surface nodes (none for point and volume nodes).
//! - `$Elements`: `number-of-elements` (ASCII line), then in ASCII one line
//!   per element `tag type number-of-tags tag... node...`; in binary,
//!   blocks with the header `type count number-of-tags` (int) followed by
//!   `count` records `tag(int) tag(int)... node(int)...`.
//!   The first tag is the physical tag (0: none), the second the elementary
//!   entity; further (partition) tags are ignored.
//!
//! Gmsh writes an element that belongs to several physical groups once per
//! group, in consecutive records with different element tags; such a copy
//! (same type, entity and nodes as the element just before it) is not a new
//! element: only its physical tag is recorded. The entity → physical map of
//! a 2.2 file comes from these element tags.

use super::error::{Location, MeshError};
use super::kind::gmsh_type_info;
use super::raw::{check_section_order, read_sections, RawBlock, RawMesh};
use super::scan::{Scanner, Section};

/// Reads the sections after `$MeshFormat` of a 2.2 file.
pub(super) fn parse(s: &mut Scanner<'_>, raw: &mut RawMesh) -> Result<(), MeshError> {
    read_sections(s, raw, |s, raw, sec| match sec.name {
        "Nodes" | "ParametricNodes" => {
            check_section_order(s, raw, sec, true)?;
            read_nodes(s, raw, sec, sec.name == "ParametricNodes")?;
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

/// A non-negative tag: an ASCII token, or a binary int.
fn tag(s: &mut Scanner<'_>, what: &str) -> Result<u64, MeshError> {
    if s.is_binary() {
        let loc = s.loc();
        let t = s.bin_i32(what)?;
        u64::try_from(t).map_err(|_| s.error_at(loc, format!("expected {what}, found {t}")))
    } else {
        s.parse(what)
    }
}

/// The ASCII count line of `$Nodes` / `$Elements`; in binary files the
/// binary data starts after its newline.
fn count_line(s: &mut Scanner<'_>, what: &str) -> Result<u64, MeshError> {
    let n: u64 = s.parse(what)?;
    if s.is_binary() {
        s.end_line(what)?;
    }
    Ok(n)
}

fn read_nodes(
    s: &mut Scanner<'_>,
    raw: &mut RawMesh,
    sec: &Section<'_>,
    parametric: bool,
) -> Result<(), MeshError> {
    let count = count_line(s, "the number of nodes")?;
    let (ascii, binary) = if parametric { (12, 36) } else { (8, 28) };
    let n = s.check_count(count, ascii, binary, "nodes")?;
    raw.begin_nodes(n);
    for i in 0..n {
        s.expect_data(|| format!("${} announced {n} nodes, but only {i} were found", sec.name))?;
        let loc = s.loc();
        let t = tag(s, "a node tag")?;
        raw.push_node_tag(t).map_err(|m| s.error_at(loc, m))?;
        let x = s.double("a node x coordinate")?;
        let y = s.double("a node y coordinate")?;
        let z = s.double("a node z coordinate")?;
        if parametric {
            let dloc = s.loc();
            let dim = s.int("the entity dimension of a parametric node")?;
            s.int("the entity tag of a parametric node")?;
            let np = match dim {
                0 | 3 => 0,
                1 => 1,
                2 => 2,
                _ => {
                    return Err(s.error_at(
                        dloc,
                        format!("node {t}: entity dimension {dim}, expected 0 to 3"),
                    ))
                }
            };
            for _ in 0..np {
                s.double("a parametric coordinate of a node")?;
            }
        }
        raw.push_coords([x, y, z]).map_err(|m| s.error_at(loc, m))?;
    }
    s.end_section(sec, &format!("the {n} nodes announced"))
}

/// One element record, before it is added to the blocks.
struct Record<'n> {
    loc: Location,
    tag: u64,
    gmsh_type: i32,
    dim: u8,
    phys: i32,
    entity: i32,
    nodes: &'n [u32],
}

/// Adds an element, merging it into the last block when type and entity
/// match, and dropping it when it is a copy of the previous element written
/// for another physical group.
fn push(raw: &mut RawMesh, r: Record<'_>) {
    if r.phys != 0 {
        raw.add_entity_physical(r.dim, r.entity, r.phys);
    }
    if let Some(b) = raw.blocks.last_mut() {
        if b.gmsh_type == r.gmsh_type && b.entity == r.entity {
            let nn = r.nodes.len();
            let prev = b
                .nodes
                .len()
                .checked_sub(nn)
                .and_then(|start| b.nodes.get(start..));
            if !b.tags.is_empty() && prev == Some(r.nodes) {
                return;
            }
            b.tags.push(r.tag);
            b.nodes.extend_from_slice(r.nodes);
            return;
        }
    }
    raw.blocks.push(RawBlock {
        dim: r.dim,
        entity: r.entity,
        gmsh_type: r.gmsh_type,
        loc: r.loc,
        tags: vec![r.tag],
        nodes: r.nodes.to_vec(),
    });
}

fn unknown_type(s: &Scanner<'_>, loc: Location, etype: i32, tag: Option<u64>) -> MeshError {
    let which = tag.map_or(String::new(), |t| format!("element {t}: "));
    s.error_at(
        loc,
        format!(
            "{which}unknown gmsh element type {etype}; expected a gmsh type number such as 4 \
             (4-node tetrahedron)"
        ),
    )
}

fn read_elements(
    s: &mut Scanner<'_>,
    raw: &mut RawMesh,
    sec: &Section<'_>,
) -> Result<(), MeshError> {
    let count = count_line(s, "the number of elements")?;
    // Smallest record: tag, type, number of tags, one node (ASCII); tag and
    // one node (binary, headers aside).
    let n = s.check_count(count, 8, 8, "elements")?;
    let mut nodes: Vec<u32> = Vec::new();
    if !s.is_binary() {
        for i in 0..n {
            s.expect_data(|| format!("$Elements announced {n} elements, but only {i} were found"))?;
            let loc = s.loc();
            let tag: u64 = s.parse("an element tag")?;
            let tloc = s.loc();
            let etype: i32 = s.parse("an element type")?;
            let (dim, nn, _) =
                gmsh_type_info(etype).ok_or_else(|| unknown_type(s, tloc, etype, Some(tag)))?;
            let ntags: u64 = s.parse("the number of tags of an element")?;
            let ntags = s.check_count(ntags, 2, 2, "tags of an element")?;
            let (mut phys, mut entity) = (0, 0);
            for k in 0..ntags {
                let t: i32 = s.parse("an element tag value (physical, elementary, ...)")?;
                match k {
                    0 => phys = t,
                    1 => entity = t,
                    _ => {}
                }
            }
            nodes.clear();
            for _ in 0..nn {
                let nloc = s.loc();
                let nt: u64 = s.parse("a node tag of an element")?;
                nodes.push(raw.node_index(nt, tag).map_err(|m| s.error_at(nloc, m))?);
            }
            push(
                raw,
                Record {
                    loc,
                    tag,
                    gmsh_type: etype,
                    dim,
                    phys,
                    entity,
                    nodes: &nodes,
                },
            );
        }
    } else {
        let mut done = 0usize;
        while done < n {
            let hloc = s.loc();
            let etype = s.bin_i32("the element type of a binary element block header")?;
            let cnt = s.bin_i32("the element count of a binary element block header")?;
            let ntags = s.bin_i32("the number of tags of a binary element block header")?;
            let (dim, nn, _) =
                gmsh_type_info(etype).ok_or_else(|| unknown_type(s, hloc, etype, None))?;
            let (cnt, ntags) = match (usize::try_from(cnt), usize::try_from(ntags)) {
                (Ok(c), Ok(t)) if c <= n - done => (c, t),
                _ => {
                    return Err(s.error_at(
                        hloc,
                        format!(
                            "binary element block header: {cnt} elements with {ntags} tags each; \
                             expected non-negative numbers, with at most the {} elements \
                             still to come of the {n} announced",
                            n - done
                        ),
                    ))
                }
            };
            let per = ntags.saturating_add(1 + nn).saturating_mul(4);
            s.check_count(cnt as u64, per, per, "elements in a binary element block")?;
            for _ in 0..cnt {
                let loc = s.loc();
                let tag = tag(s, "an element tag")?;
                let (mut phys, mut entity) = (0, 0);
                for k in 0..ntags {
                    let t = s.bin_i32("an element tag value (physical, elementary, ...)")?;
                    match k {
                        0 => phys = t,
                        1 => entity = t,
                        _ => {}
                    }
                }
                nodes.clear();
                for _ in 0..nn {
                    let nloc = s.loc();
                    let nt = self::tag(s, "a node tag of an element")?;
                    nodes.push(raw.node_index(nt, tag).map_err(|m| s.error_at(nloc, m))?);
                }
                push(
                    raw,
                    Record {
                        loc,
                        tag,
                        gmsh_type: etype,
                        dim,
                        phys,
                        entity,
                        nodes: &nodes,
                    },
                );
            }
            done += cnt;
        }
    }
    s.end_section(sec, &format!("the {n} elements announced"))
}

#[cfg(test)]
mod tests {
    use super::super::raw::RawMesh;
    use super::super::scan::Scanner;
    use std::path::Path;

    #[test]
    fn per_group_copies_are_merged() {
        // The sections after `$MeshFormat` of an ASCII 2.2 file.
        let text = "$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n\
                    4 0 0 1\n$EndNodes\n$Elements\n4\n1 4 2 1 1 1 2 3 4\n2 4 2 5 1 1 2 3 4\n\
                    3 4 2 1 1 1 2 4 3\n4 2 2 9 1 1 2 3\n$EndElements\n";
        let mut s = Scanner::new(Path::new("m.msh"), text.as_bytes());
        let mut raw = RawMesh::new();
        super::parse(&mut s, &mut raw).unwrap();
        // Elements 1 and 2 are one element in groups 1 and 5; 3 is another.
        assert_eq!(raw.blocks.len(), 2);
        assert_eq!(raw.blocks[0].tags, [1, 3]);
        assert_eq!(raw.blocks[0].nodes, [0, 1, 2, 3, 0, 1, 3, 2]);
        assert_eq!(raw.entity_physicals[&(3, 1)], [1, 5]);
        assert_eq!(raw.entity_physicals[&(2, 1)], [9]);
    }
}
