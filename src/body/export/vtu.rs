//! VTK XML unstructured grid (`.vtu`, ASCII) for ParaView: the volume
//! elements in VTK node order ([`crate::fem::element::gmsh_to_vtk`], cell
//! types [`crate::fem::element::vtk_cell_type`]), one 3-component point array
//! `mode_j` per mode (frequencies in the `mode_frequencies_hz` field
//! array), plus `gmsh_node_tag` point data and `gmsh_element_tag` cell
//! data.

use super::super::types::Body;
use super::{FrameMap, OutputFrame};
use crate::fem::element::{gmsh_to_vtk, vtk_cell_type};
use std::io::{self, Write};

/// Writes the grid and mode arrays (full modes required).
pub fn write(body: &Body, frame: OutputFrame, w: &mut dyn Write) -> io::Result<()> {
    let f = body
        .full_modes
        .as_ref()
        .ok_or_else(|| io::Error::other("no full modes"))?;
    let map = FrameMap::new(body, frame);
    let n = f.node_count();
    let cells: usize = f.elements.iter().map(|s| s.len()).sum();
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(w, "    <FieldData>")?;
    let m = body.mode_count();
    writeln!(
        w,
        "      <DataArray type=\"Float64\" Name=\"mode_frequencies_hz\" NumberOfTuples=\"{m}\" format=\"ascii\">"
    )?;
    for mode in &body.metadata.modes {
        writeln!(w, "        {:e}", mode.frequency_hz)?;
    }
    writeln!(w, "      </DataArray>")?;
    writeln!(w, "    </FieldData>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{cells}\">"
    )?;
    writeln!(
        w,
        "      <PointData{}>",
        if m > 0 { " Vectors=\"mode_1\"" } else { "" }
    )?;
    for j in 0..m {
        writeln!(
            w,
            "        <DataArray type=\"Float64\" Name=\"mode_{}\" NumberOfComponents=\"3\" format=\"ascii\">",
            j + 1
        )?;
        for i in 0..n {
            let d = map.vector(f.displacement(i, j));
            writeln!(w, "          {:e} {:e} {:e}", d[0], d[1], d[2])?;
        }
        writeln!(w, "        </DataArray>")?;
    }
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"gmsh_node_tag\" format=\"ascii\">"
    )?;
    for tag in &f.node_tags {
        writeln!(w, "          {tag}")?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </PointData>")?;
    writeln!(w, "      <CellData>")?;
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"gmsh_element_tag\" format=\"ascii\">"
    )?;
    for s in &f.elements {
        for tag in &s.tags {
            writeln!(w, "          {tag}")?;
        }
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </CellData>")?;
    writeln!(w, "      <Points>")?;
    writeln!(
        w,
        "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">"
    )?;
    for p in &f.positions {
        let x = map.point(*p);
        writeln!(w, "          {:e} {:e} {:e}", x[0], x[1], x[2])?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    )?;
    for s in &f.elements {
        let perm = gmsh_to_vtk(s.kind);
        for e in 0..s.len() {
            let conn = s.element(e);
            let line: Vec<String> = perm.iter().map(|&p| conn[p].to_string()).collect();
            writeln!(w, "          {}", line.join(" "))?;
        }
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    )?;
    let mut offset = 0usize;
    for s in &f.elements {
        for _ in 0..s.len() {
            offset += s.kind.node_count();
            writeln!(w, "          {offset}")?;
        }
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        "        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    )?;
    for s in &f.elements {
        let t = vtk_cell_type(s.kind);
        for _ in 0..s.len() {
            writeln!(w, "          {t}")?;
        }
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}
