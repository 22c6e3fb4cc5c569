//! gmsh MSH 2.2 (ASCII) with one `$NodeData` view per mode.
//!
//! `$Nodes` carries the gmsh node tags of the source mesh, `$Elements` the
//! volume elements (gmsh node order, physical group 1 `"body"`), and each mode
//! `j` is a 3-component `$NodeData` named `mode j (f Hz)`: gmsh shows one view
//! per mode and animates it (Tools → Options → View → Displacement). Numbers
//! are written with Rust's shortest round-trip formatting.

use super::super::types::Body;
use super::{mode_title, FrameMap, OutputFrame};
use std::io::{self, Write};

/// Writes the mesh and mode views (full modes required).
pub fn write(body: &Body, frame: OutputFrame, w: &mut dyn Write) -> io::Result<()> {
    let f = body
        .full_modes
        .as_ref()
        .ok_or_else(|| io::Error::other("no full modes"))?;
    let map = FrameMap::new(body, frame);
    writeln!(w, "$MeshFormat\n2.2 0 8\n$EndMeshFormat")?;
    writeln!(w, "$PhysicalNames\n1\n3 1 \"body\"\n$EndPhysicalNames")?;
    writeln!(w, "$Nodes\n{}", f.node_count())?;
    for (tag, p) in f.node_tags.iter().zip(&f.positions) {
        let x = map.point(*p);
        writeln!(w, "{tag} {:e} {:e} {:e}", x[0], x[1], x[2])?;
    }
    writeln!(w, "$EndNodes")?;
    let count: usize = f.elements.iter().map(|s| s.len()).sum();
    writeln!(w, "$Elements\n{count}")?;
    for s in &f.elements {
        let t = s.kind.gmsh_type();
        for e in 0..s.len() {
            write!(w, "{} {t} 2 1 1", s.tags[e])?;
            for &i in s.element(e) {
                write!(w, " {}", f.node_tags[i])?;
            }
            writeln!(w)?;
        }
    }
    writeln!(w, "$EndElements")?;
    for j in 0..body.mode_count() {
        writeln!(
            w,
            "$NodeData\n1\n\"{}\"\n1\n0\n3\n0\n3\n{}",
            mode_title(body, j),
            f.node_count()
        )?;
        for (i, tag) in f.node_tags.iter().enumerate() {
            let d = map.vector(f.displacement(i, j));
            writeln!(w, "{tag} {:e} {:e} {:e}", d[0], d[1], d[2])?;
        }
        writeln!(w, "$EndNodeData")?;
    }
    Ok(())
}
