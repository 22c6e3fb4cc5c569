//! VTU series animation for ParaView: per output time k a VTK XML
//! unstructured grid `<stem>_<k>.vtu` (ASCII, beside the index) whose points
//! are the deformed nodal positions `r_i(t)` and whose point array
//! "displacement" is `r_i(t) − (R₀ + A₀ x_i)` (see the module above), plus
//! "gmsh_node_tag"; and the index `<stem>.pvd` (a `Collection` of the frames
//! with their times), written by [`VtuAnimation::finish`]. Every file is
//! written atomically.
//!
//! Cells are the body file's volume elements, reordered from gmsh to VTK
//! node order by [`gmsh_to_vtk`] (the same tables as the body file's own VTU
//! export, keyed here by the gmsh type number so that the runtime needs no
//! FE code). The file layout is [`crate::io::vtu`]'s.

use super::super::bodies::SimBody;
use super::super::kinematics::V3;
use super::nodes::nodal_positions;
use crate::io::vtu::{self, CellBlock, Field, Grid};
use crate::io::write_atomic;
use std::io;
use std::path::{Path, PathBuf};

/// VTK cell type and the permutation `vtk_local[i] = gmsh_conn[perm[i]]`
/// for a gmsh volume element type: tet4 (VTK 10), tet10 (24), hex8 (12),
/// hex20 (25), hex27 (29), wedge6 (13), wedge15 (26; both wedges mirrored,
/// VTK's wedge has the other handedness). `None` for other types.
pub fn gmsh_to_vtk(gmsh_type: i32) -> Option<(u8, &'static [usize])> {
    Some(match gmsh_type {
        4 => (10, &[0, 1, 2, 3]),
        11 => (24, &[0, 1, 2, 3, 4, 5, 6, 7, 9, 8]),
        5 => (12, &[0, 1, 2, 3, 4, 5, 6, 7]),
        17 => (
            25,
            &[
                0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15,
            ],
        ),
        12 => (
            29,
            &[
                0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15, 22, 23, 21,
                24, 20, 25, 26,
            ],
        ),
        6 => (13, &[0, 2, 1, 3, 5, 4]),
        18 => (26, &[0, 2, 1, 3, 5, 4, 7, 9, 6, 13, 14, 12, 8, 11, 10]),
        _ => return None,
    })
}

/// One animated body's VTU series.
pub struct VtuAnimation {
    body: usize,
    base: Vec<V3>,
    scale: f64,
    /// Frames written so far: time and file name (relative to the index).
    frames: Vec<(f64, String)>,
    stem: String,
    dir: PathBuf,
    /// The `.pvd` index.
    pub path: PathBuf,
}

impl VtuAnimation {
    /// Prepares the series of body `body` (index into `bodies`), initial
    /// placement from `q`; `None` if the body has no full modes.
    pub fn create(
        path: &Path,
        bodies: &[SimBody],
        body: usize,
        q: &[f64],
        scale: f64,
    ) -> io::Result<Option<Self>> {
        let b = &bodies[body];
        if b.full_modes.is_none() {
            return Ok(None);
        }
        let f = b.full_modes.as_ref().expect("checked");
        for s in &f.elements {
            let t = s.kind.gmsh_type();
            if gmsh_to_vtk(t).is_none() {
                return Err(io::Error::other(format!(
                    "gmsh element type {t} has no VTK equivalent"
                )));
            }
        }
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not a file path"))?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        Ok(Some(VtuAnimation {
            body,
            base: nodal_positions(b, q, 0.0),
            scale,
            frames: Vec::new(),
            stem,
            dir,
            path: path.to_path_buf(),
        }))
    }

    /// Writes the grid of time `t` as the next `<stem>_<k>.vtu`.
    pub fn frame(&mut self, bodies: &[SimBody], t: f64, q: &[f64]) -> io::Result<()> {
        let b = &bodies[self.body];
        let f = b.full_modes.as_ref().expect("checked at creation");
        let r = nodal_positions(b, q, self.scale);
        let name = format!("{}_{:05}.vtu", self.stem, self.frames.len());
        let points: Vec<[f64; 3]> = r.iter().map(|x| (*x).into()).collect();
        let d: Vec<[f64; 3]> = r
            .iter()
            .zip(&self.base)
            .map(|(x, x0)| (x - x0).into())
            .collect();
        let cells: Vec<CellBlock> = f
            .elements
            .iter()
            .map(|s| {
                let (vtk_type, perm) =
                    gmsh_to_vtk(s.kind.gmsh_type()).expect("checked at creation");
                CellBlock {
                    vtk_type,
                    perm,
                    connectivity: &s.connectivity,
                    tags: &s.tags,
                }
            })
            .collect();
        let grid = Grid {
            points: &points,
            cells: &cells,
            vectors: &[("displacement", &d)],
            node_tags: &f.node_tags,
            element_tags: false,
        };
        write_atomic(&self.dir.join(&name), |w| {
            vtu::write(w, Field::Value("TimeValue", t), &grid)
        })?;
        self.frames.push((t, name));
        Ok(())
    }

    /// Writes the `.pvd` index of the frames written so far.
    pub fn finish(&mut self) -> io::Result<()> {
        write_atomic(&self.path, |w| {
            writeln!(w, "<?xml version=\"1.0\"?>")?;
            writeln!(
                w,
                "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
            )?;
            writeln!(w, "  <Collection>")?;
            for (t, name) in &self.frames {
                writeln!(
                    w,
                    "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{name}\"/>"
                )?;
            }
            writeln!(w, "  </Collection>")?;
            writeln!(w, "</VTKFile>")
        })
    }
}
