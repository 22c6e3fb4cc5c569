//! gmsh MSH 2.2 (ASCII) with one `$NodeData` view per mode.
//!
//! `$Nodes` carries the gmsh node tags of the source mesh, `$Elements` the
//! volume elements (gmsh node order, physical group 1 `"body"`), and each mode
//! `j` is a 3-component `$NodeData` named `mode j (f Hz)`: gmsh shows one view
//! per mode and animates it (Tools → Options → View → Displacement). Numbers
//! are written with Rust's shortest round-trip formatting; the blocks are
//! [`crate::io::msh`]'s.

use super::super::types::Body;
use super::frame::{mode_title, FrameMap};
use super::options::OutputFrame;
use crate::io::msh::{self, ElementBlock};
use std::io::{self, Write};

/// Writes the mesh and mode views (full modes required).
pub fn write(body: &Body, frame: OutputFrame, w: &mut dyn Write) -> io::Result<()> {
    let f = body
        .full_modes
        .as_ref()
        .ok_or_else(|| io::Error::other("no full modes"))?;
    let map = FrameMap::new(body, frame);
    let points: Vec<[f64; 3]> = f.positions.iter().map(|p| map.point(*p)).collect();
    let blocks: Vec<ElementBlock> = f
        .elements
        .iter()
        .map(|s| ElementBlock {
            gmsh_type: s.kind.gmsh_type(),
            nodes: s.kind.node_count(),
            connectivity: &s.connectivity,
            tags: &s.tags,
        })
        .collect();
    msh::mesh(w, "body", &f.node_tags, &points, &blocks)?;
    for j in 0..body.mode_count() {
        let d: Vec<[f64; 3]> = (0..f.node_count())
            .map(|i| map.vector(f.displacement(i, j)))
            .collect();
        msh::node_data(w, &mode_title(body, j), 0, 0, &f.node_tags, &d)?;
    }
    Ok(())
}
