//! gmsh MSH 2.2 (ASCII) writing from plain slices, shared by the body export
//! ([`crate::body::export::msh`]) and the simulation's animation
//! ([`crate::runtime::animation::msh`]): the mesh (one volume physical
//! group, tag 1) and 3-component `$NodeData` views. Numbers use Rust's
//! `{:e}` shortest round-trip formatting.

use std::fmt::Display;
use std::io::{self, Write};

/// Elements of one gmsh type.
pub struct ElementBlock<'a> {
    /// gmsh element type number.
    pub gmsh_type: i32,
    /// Nodes per element.
    pub nodes: usize,
    /// `nodes` node indices (into the node list) per element, gmsh order.
    pub connectivity: &'a [usize],
    /// gmsh element tag per element.
    pub tags: &'a [u64],
}

/// `$MeshFormat`, `$PhysicalNames` (volume group 1 named `group`), `$Nodes`
/// (`node_tags[i]` at `positions[i]`) and `$Elements` (all in group 1,
/// elementary entity 1).
pub fn mesh(
    w: &mut dyn Write,
    group: &str,
    node_tags: &[u64],
    positions: &[[f64; 3]],
    blocks: &[ElementBlock],
) -> io::Result<()> {
    writeln!(w, "$MeshFormat\n2.2 0 8\n$EndMeshFormat")?;
    writeln!(w, "$PhysicalNames\n1\n3 1 \"{group}\"\n$EndPhysicalNames")?;
    writeln!(w, "$Nodes\n{}", positions.len())?;
    for (tag, x) in node_tags.iter().zip(positions) {
        writeln!(w, "{tag} {:e} {:e} {:e}", x[0], x[1], x[2])?;
    }
    writeln!(w, "$EndNodes")?;
    let count: usize = blocks.iter().map(|b| b.tags.len()).sum();
    writeln!(w, "$Elements\n{count}")?;
    for b in blocks {
        let t = b.gmsh_type;
        for (e, tag) in b.tags.iter().enumerate() {
            write!(w, "{tag} {t} 2 1 1")?;
            for &i in &b.connectivity[e * b.nodes..(e + 1) * b.nodes] {
                write!(w, " {}", node_tags[i])?;
            }
            writeln!(w)?;
        }
    }
    writeln!(w, "$EndElements")
}

/// One `$NodeData` block: view `title`, time `time`, time step `step`, the
/// 3-vector `values[i]` at node `node_tags[i]`.
pub fn node_data(
    w: &mut dyn Write,
    title: &str,
    time: impl Display,
    step: usize,
    node_tags: &[u64],
    values: &[[f64; 3]],
) -> io::Result<()> {
    writeln!(
        w,
        "$NodeData\n1\n\"{title}\"\n1\n{time}\n3\n{step}\n3\n{}",
        values.len()
    )?;
    for (tag, d) in node_tags.iter().zip(values) {
        writeln!(w, "{tag} {:e} {:e} {:e}", d[0], d[1], d[2])?;
    }
    writeln!(w, "$EndNodeData")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_use_node_tags_and_views_carry_time_and_step() {
        let tags = [101, 102, 103, 104, 105];
        let pos = [
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0; 3],
        ];
        let blocks = [ElementBlock {
            gmsh_type: 4,
            nodes: 4,
            connectivity: &[0, 1, 2, 3, 4, 3, 2, 1],
            tags: &[7, 9],
        }];
        let mut out = Vec::new();
        mesh(&mut out, "part", &tags, &pos, &blocks).unwrap();
        node_data(
            &mut out,
            "u",
            format_args!("{:e}", 0.25),
            3,
            &tags,
            &[[0.5; 3]; 5],
        )
        .unwrap();
        let s = String::from_utf8(out).unwrap();
        assert!(s.contains("3 1 \"part\""));
        assert!(s.contains("$Nodes\n5\n101 0e0 0e0 0e0\n102 1e0 0e0 0e0\n"));
        assert!(s.contains(
            "$Elements\n2\n7 4 2 1 1 101 102 103 104\n9 4 2 1 1 105 104 103 102\n$EndElements"
        ));
        assert!(s.contains("$NodeData\n1\n\"u\"\n1\n2.5e-1\n3\n3\n3\n5\n101 5e-1 5e-1 5e-1\n"));
        assert!(s.ends_with("105 5e-1 5e-1 5e-1\n$EndNodeData\n"));
    }
}
