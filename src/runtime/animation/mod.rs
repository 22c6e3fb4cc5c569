//! Animation of the deformed meshes of bodies whose body file holds full
//! modes with elements: the nodal positions `r_i = R + A (x_i + s Φ_i q_f)`
//! (TR05 eq. 5, `s` the deformation scale) and displacements
//! `d_i = r_i − (R₀ + A₀ x_i)` from the undeformed initial placement, one
//! frame per output time, written as
//!
//! * gmsh MSH 2.2 ([`msh`], file name `*.msh`): the mesh at its initial
//!   placement and one `$NodeData` block "displacement" per frame, or
//! * a VTU series with a ParaView `.pvd` index ([`vtu`], file name
//!   `*.pvd`): one `<stem>_<k>.vtu` per frame holding the deformed mesh and
//!   the displacement.
//!
//! Uses only the body file's full modes and elements (gmsh node order), no
//! FE code. Files are written under temporary names and renamed on
//! [`Animation::finish`].

// Each file uses only those below it: the writers `msh` and `vtu` place
// the nodes with `nodes`; this file dispatches to them.
pub mod msh;
mod nodes;
pub mod vtu;

use super::bodies::SimBody;
use std::io;
use std::path::{Path, PathBuf};

pub use msh::MshAnimation;
pub use vtu::VtuAnimation;

/// An animation being written, in either format.
pub enum Animation {
    /// gmsh `.msh`.
    Msh(MshAnimation),
    /// VTU series + `.pvd`.
    Vtu(VtuAnimation),
}

impl Animation {
    /// Starts the animation of body `body` at the placement of `q`: the
    /// format from the extension of `path` (`.pvd` → VTU series, otherwise
    /// gmsh MSH). `None` if the body has no full modes.
    pub fn create(
        path: &Path,
        bodies: &[SimBody],
        body: usize,
        q: &[f64],
        scale: f64,
    ) -> io::Result<Option<Self>> {
        Ok(
            if path.extension().and_then(|e| e.to_str()) == Some("pvd") {
                VtuAnimation::create(path, bodies, body, q, scale)?.map(Animation::Vtu)
            } else {
                MshAnimation::create(path, bodies, body, q, scale)?.map(Animation::Msh)
            },
        )
    }

    /// Appends the frame of time `t`.
    pub fn frame(&mut self, bodies: &[SimBody], t: f64, q: &[f64]) -> io::Result<()> {
        match self {
            Animation::Msh(m) => m.frame(bodies, t, q),
            Animation::Vtu(v) => v.frame(bodies, t, q),
        }
    }

    /// Completes the files and renames them to their target names.
    pub fn finish(&mut self) -> io::Result<()> {
        match self {
            Animation::Msh(m) => m.finish(),
            Animation::Vtu(v) => v.finish(),
        }
    }

    /// The main file (`.msh` or `.pvd`).
    pub fn path(&self) -> &PathBuf {
        match self {
            Animation::Msh(m) => &m.path,
            Animation::Vtu(v) => &v.path,
        }
    }
}
