//! gmsh MSH 2.2 (ASCII) animation, one file per body: the mesh at its
//! undeformed initial placement `R₀ + A₀ x_i` and one `$NodeData` block per
//! output time (view "displacement", time step k, time t) holding
//! `r_i(t) − (R₀ + A₀ x_i)` (see the module above). gmsh merges the blocks
//! into one view with time steps; with Tools → Options → View →
//! "Displacement" (factor 1) it plays the motion. The blocks are
//! [`crate::io::msh`]'s.

use super::super::bodies::SimBody;
use super::super::kinematics::V3;
use super::super::outfile::StagedStream;
use super::nodes::{nodal_positions, placed};
use crate::io::msh::{self, ElementBlock};
use std::io;
use std::path::{Path, PathBuf};

/// One animated body's open file.
pub struct MshAnimation {
    w: StagedStream,
    body: usize,
    base: Vec<V3>,
    frames: usize,
    scale: f64,
    /// File name.
    pub path: PathBuf,
}

impl MshAnimation {
    /// Writes the mesh of body `body` (index into `bodies`) at the placement
    /// of `q` (undeformed); `None` if the body has no full modes.
    pub fn create(
        path: &Path,
        bodies: &[SimBody],
        body: usize,
        q: &[f64],
        scale: f64,
    ) -> io::Result<Option<Self>> {
        let b = &bodies[body];
        let Some(f) = b.full_modes.as_ref() else {
            return Ok(None);
        };
        let (r0, a0) = placed(b, q);
        let base: Vec<V3> = f.positions.iter().map(|p| r0 + a0 * V3::from(*p)).collect();
        let mut w = StagedStream::create(path)?;
        let points: Vec<[f64; 3]> = base.iter().map(|x| (*x).into()).collect();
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
        msh::mesh(&mut w, &b.name, &f.node_tags, &points, &blocks)?;
        Ok(Some(MshAnimation {
            w,
            body,
            base,
            frames: 0,
            scale,
            path: path.to_path_buf(),
        }))
    }

    /// Appends the displacement view of time `t`.
    pub fn frame(&mut self, bodies: &[SimBody], t: f64, q: &[f64]) -> io::Result<()> {
        let b = &bodies[self.body];
        let f = b.full_modes.as_ref().expect("checked at creation");
        let r = nodal_positions(b, q, self.scale);
        let d: Vec<[f64; 3]> = r
            .iter()
            .zip(&self.base)
            .map(|(x, x0)| (x - x0).into())
            .collect();
        msh::node_data(
            &mut self.w,
            "displacement",
            format_args!("{t:e}"),
            self.frames,
            &f.node_tags,
            &d,
        )?;
        self.frames += 1;
        Ok(())
    }

    /// Writes the file and renames it to its target name.
    pub fn finish(&mut self) -> io::Result<()> {
        self.w.commit()
    }
}
