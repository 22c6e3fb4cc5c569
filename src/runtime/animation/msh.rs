//! gmsh MSH 2.2 (ASCII) animation, one file per body: the mesh at its
//! undeformed initial placement `R₀ + A₀ x_i` and one `$NodeData` block per
//! output time (view "displacement", time step k, time t) holding
//! `r_i(t) − (R₀ + A₀ x_i)` (see the module above). gmsh merges the blocks
//! into one view with time steps; with Tools → Options → View →
//! "Displacement" (factor 1) it plays the motion.

use super::super::bodies::SimBody;
use super::super::kinematics::V3;
use super::super::outfile::StagedStream;
use super::{nodal_positions, placed};
use std::io::{self, Write};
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
        writeln!(w, "$MeshFormat\n2.2 0 8\n$EndMeshFormat")?;
        writeln!(
            w,
            "$PhysicalNames\n1\n3 1 \"{}\"\n$EndPhysicalNames",
            b.name
        )?;
        writeln!(w, "$Nodes\n{}", base.len())?;
        for (tag, x) in f.node_tags.iter().zip(&base) {
            writeln!(w, "{tag} {:e} {:e} {:e}", x.x, x.y, x.z)?;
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
        writeln!(
            self.w,
            "$NodeData\n1\n\"displacement\"\n1\n{t:e}\n3\n{}\n3\n{}",
            self.frames,
            f.node_count()
        )?;
        let r = nodal_positions(b, q, self.scale);
        for ((tag, x), x0) in f.node_tags.iter().zip(&r).zip(&self.base) {
            let d: V3 = x - x0;
            writeln!(self.w, "{tag} {:e} {:e} {:e}", d.x, d.y, d.z)?;
        }
        writeln!(self.w, "$EndNodeData")?;
        self.frames += 1;
        Ok(())
    }

    /// Writes the file and renames it to its target name.
    pub fn finish(&mut self) -> io::Result<()> {
        self.w.commit()
    }
}
