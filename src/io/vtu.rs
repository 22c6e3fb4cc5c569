//! VTK XML unstructured grid (`.vtu`, ASCII) writing from plain slices,
//! shared by the body export ([`crate::body::export::vtu`]) and the
//! simulation's animation series ([`crate::runtime::animation::vtu`]).
//!
//! Layout: `FieldData` (one array), one `Piece` with `PointData` (named
//! 3-vectors, the first one marked as the `Vectors` attribute, then
//! `gmsh_node_tag`), optional `CellData` (`gmsh_element_tag`), `Points`,
//! and `Cells` (`connectivity` in VTK node order, `offsets`, `types`).
//! Numbers use Rust's `{:e}` shortest round-trip formatting.

use std::io::{self, Write};

/// The `FieldData` of the grid.
pub enum Field<'a> {
    /// A named array, one value per line.
    Values(&'a str, &'a [f64]),
    /// A named single value written inline (ParaView's `TimeValue`).
    Value(&'a str, f64),
}

/// Cells of one VTK type.
pub struct CellBlock<'a> {
    /// VTK cell type number.
    pub vtk_type: u8,
    /// Permutation to VTK node order: node `i` of cell `c` in VTK order is
    /// `connectivity[c * perm.len() + perm[i]]`.
    pub perm: &'a [usize],
    /// `perm.len()` point indices per cell, in source (gmsh) node order.
    pub connectivity: &'a [usize],
    /// gmsh element tag per cell.
    pub tags: &'a [u64],
}

/// One unstructured grid.
pub struct Grid<'a> {
    /// Point coordinates.
    pub points: &'a [[f64; 3]],
    /// Cell blocks, in output order.
    pub cells: &'a [CellBlock<'a>],
    /// Named 3-vector point arrays (each `points.len()` long).
    pub vectors: &'a [(&'a str, &'a [[f64; 3]])],
    /// gmsh node tag per point (`gmsh_node_tag` point data).
    pub node_tags: &'a [u64],
    /// Whether to write the blocks' tags as `gmsh_element_tag` cell data.
    pub element_tags: bool,
}

fn cell_count(b: &CellBlock) -> usize {
    b.connectivity.len().checked_div(b.perm.len()).unwrap_or(0)
}

fn vec3_rows(w: &mut dyn Write, rows: &[[f64; 3]]) -> io::Result<()> {
    for x in rows {
        writeln!(w, "          {:e} {:e} {:e}", x[0], x[1], x[2])?;
    }
    Ok(())
}

/// Writes the whole `.vtu` file.
pub fn write(w: &mut dyn Write, field: Field, grid: &Grid) -> io::Result<()> {
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(w, "    <FieldData>")?;
    match field {
        Field::Values(name, values) => {
            writeln!(
                w,
                "      <DataArray type=\"Float64\" Name=\"{name}\" NumberOfTuples=\"{}\" format=\"ascii\">",
                values.len()
            )?;
            for v in values {
                writeln!(w, "        {v:e}")?;
            }
            writeln!(w, "      </DataArray>")?;
        }
        Field::Value(name, v) => writeln!(
            w,
            "      <DataArray type=\"Float64\" Name=\"{name}\" NumberOfTuples=\"1\" format=\"ascii\">{v:e}</DataArray>"
        )?,
    }
    writeln!(w, "    </FieldData>")?;
    let cells: usize = grid.cells.iter().map(cell_count).sum();
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{cells}\">",
        grid.points.len()
    )?;
    match grid.vectors.first() {
        Some((name, _)) => writeln!(w, "      <PointData Vectors=\"{name}\">")?,
        None => writeln!(w, "      <PointData>")?,
    }
    for (name, rows) in grid.vectors {
        writeln!(
            w,
            "        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">"
        )?;
        vec3_rows(w, rows)?;
        writeln!(w, "        </DataArray>")?;
    }
    int_array(w, "gmsh_node_tag", "Int64", grid.node_tags.iter())?;
    writeln!(w, "      </PointData>")?;
    if grid.element_tags {
        writeln!(w, "      <CellData>")?;
        let tags = grid.cells.iter().flat_map(|b| b.tags.iter());
        int_array(w, "gmsh_element_tag", "Int64", tags)?;
        writeln!(w, "      </CellData>")?;
    }
    writeln!(w, "      <Points>")?;
    writeln!(
        w,
        "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">"
    )?;
    vec3_rows(w, grid.points)?;
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    )?;
    for b in grid.cells {
        let k = b.perm.len();
        for c in 0..cell_count(b) {
            let conn = &b.connectivity[c * k..(c + 1) * k];
            write!(w, "         ")?;
            for &p in b.perm {
                write!(w, " {}", conn[p])?;
            }
            writeln!(w)?;
        }
    }
    writeln!(w, "        </DataArray>")?;
    let mut offset = 0usize;
    let offsets = grid.cells.iter().flat_map(|b| {
        let k = b.perm.len();
        (0..cell_count(b)).map(move |_| k)
    });
    let offsets = offsets.map(|k| {
        offset += k;
        offset
    });
    int_array(w, "offsets", "Int64", offsets)?;
    let types = grid
        .cells
        .iter()
        .flat_map(|b| std::iter::repeat_n(b.vtk_type, cell_count(b)));
    int_array(w, "types", "UInt8", types)?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}

/// A named integer array, one value per line.
fn int_array<T: std::fmt::Display>(
    w: &mut dyn Write,
    name: &str,
    ty: &str,
    values: impl Iterator<Item = T>,
) -> io::Result<()> {
    writeln!(
        w,
        "        <DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">"
    )?;
    for v in values {
        writeln!(w, "          {v}")?;
    }
    writeln!(w, "        </DataArray>")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn array<'a>(s: &'a str, name: &str) -> Vec<&'a str> {
        let head = format!("Name=\"{name}\"");
        let start = s.lines().position(|l| l.contains(&head)).expect(name);
        s.lines()
            .skip(start + 1)
            .take_while(|l| !l.contains("</DataArray>"))
            .map(str::trim)
            .collect()
    }

    #[test]
    fn cells_are_permuted_and_offsets_accumulate() {
        // A tet4 (identity) and a wedge6 (mirrored) sharing points.
        let points = [[0.0; 3]; 7];
        let d = [[1.5, -2.0, 0.25]; 7];
        let cells = [
            CellBlock {
                vtk_type: 10,
                perm: &[0, 1, 2, 3],
                connectivity: &[0, 1, 2, 3],
                tags: &[7],
            },
            CellBlock {
                vtk_type: 13,
                perm: &[0, 2, 1, 3, 5, 4],
                connectivity: &[1, 2, 3, 4, 5, 6, 0, 1, 2, 3, 4, 5],
                tags: &[8, 9],
            },
        ];
        let grid = Grid {
            points: &points,
            cells: &cells,
            vectors: &[("u", &d)],
            node_tags: &[10, 11, 12, 13, 14, 15, 16],
            element_tags: true,
        };
        let mut out = Vec::new();
        write(&mut out, Field::Value("TimeValue", 0.5), &grid).unwrap();
        let s = String::from_utf8(out).unwrap();
        assert!(s.contains("NumberOfPoints=\"7\" NumberOfCells=\"3\""));
        assert!(s.contains("<PointData Vectors=\"u\">"));
        assert!(s.contains(">5e-1</DataArray>"));
        assert_eq!(
            array(&s, "connectivity"),
            ["0 1 2 3", "1 3 2 4 6 5", "0 2 1 3 5 4"]
        );
        assert_eq!(array(&s, "offsets"), ["4", "10", "16"]);
        assert_eq!(array(&s, "types"), ["10", "13", "13"]);
        assert_eq!(array(&s, "gmsh_element_tag"), ["7", "8", "9"]);
        assert_eq!(array(&s, "u")[0], "1.5e0 -2e0 2.5e-1");
        assert_eq!(array(&s, "gmsh_node_tag").len(), 7);
    }

    #[test]
    fn no_vectors_and_no_cell_data() {
        let grid = Grid {
            points: &[[1.0, 2.0, 3.0]],
            cells: &[],
            vectors: &[],
            node_tags: &[5],
            element_tags: false,
        };
        let mut out = Vec::new();
        write(&mut out, Field::Values("f", &[]), &grid).unwrap();
        let s = String::from_utf8(out).unwrap();
        assert!(s.contains("      <PointData>\n"));
        assert!(!s.contains("CellData"));
        assert!(s.contains("Name=\"f\" NumberOfTuples=\"0\""));
        assert!(s.ends_with("</VTKFile>\n"));
    }
}
