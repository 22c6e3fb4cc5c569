//! VTK XML unstructured grid (`.vtu`, ASCII) for ParaView: the volume
//! elements in VTK node order ([`crate::fem::element::gmsh_to_vtk`], cell
//! types [`crate::fem::element::vtk_cell_type`]), one 3-component point array
//! `mode_j` per mode (frequencies in the `mode_frequencies_hz` field
//! array), plus `gmsh_node_tag` point data and `gmsh_element_tag` cell
//! data. The file layout is [`crate::io::vtu`]'s.

use super::super::types::Body;
use super::frame::FrameMap;
use super::options::OutputFrame;
use crate::fem::element::{gmsh_to_vtk, vtk_cell_type};
use crate::io::vtu::{self, CellBlock, Field, Grid};
use std::io::{self, Write};

/// Writes the grid and mode arrays (full modes required).
pub fn write(body: &Body, frame: OutputFrame, w: &mut dyn Write) -> io::Result<()> {
    let f = body
        .full_modes
        .as_ref()
        .ok_or_else(|| io::Error::other("no full modes"))?;
    let map = FrameMap::new(body, frame);
    let n = f.node_count();
    let freqs: Vec<f64> = body.metadata.modes.iter().map(|m| m.frequency_hz).collect();
    let names: Vec<String> = (1..=body.mode_count())
        .map(|j| format!("mode_{j}"))
        .collect();
    let modes: Vec<Vec<[f64; 3]>> = (0..body.mode_count())
        .map(|j| (0..n).map(|i| map.vector(f.displacement(i, j))).collect())
        .collect();
    let vectors: Vec<(&str, &[[f64; 3]])> = names
        .iter()
        .zip(&modes)
        .map(|(name, m)| (name.as_str(), m.as_slice()))
        .collect();
    let points: Vec<[f64; 3]> = f.positions.iter().map(|p| map.point(*p)).collect();
    let cells: Vec<CellBlock> = f
        .elements
        .iter()
        .map(|s| CellBlock {
            vtk_type: vtk_cell_type(s.kind),
            perm: gmsh_to_vtk(s.kind),
            connectivity: &s.connectivity,
            tags: &s.tags,
        })
        .collect();
    let grid = Grid {
        points: &points,
        cells: &cells,
        vectors: &vectors,
        node_tags: &f.node_tags,
        element_tags: true,
    };
    vtu::write(w, Field::Values("mode_frequencies_hz", &freqs), &grid)
}
