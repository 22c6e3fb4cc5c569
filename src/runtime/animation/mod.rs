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

pub mod msh;
pub mod vtu;

use super::bodies::SimBody;
use super::kinematics::{rotation, Quat, M3, V3};
use std::io;
use std::path::{Path, PathBuf};

pub use msh::MshAnimation;
pub use vtu::VtuAnimation;

/// Frame placement `(R, A)` of body `b` in `q`.
pub(crate) fn placed(b: &SimBody, q: &[f64]) -> (V3, M3) {
    let o = b.offset;
    (
        V3::new(q[o], q[o + 1], q[o + 2]),
        rotation(&Quat::new(q[o + 3], q[o + 4], q[o + 5], q[o + 6])),
    )
}

/// Global nodal positions `r_i = R + A (x_i + s Φ_i q_f)` of body `b`
/// (which must have full modes).
pub(crate) fn nodal_positions(b: &SimBody, q: &[f64], scale: f64) -> Vec<V3> {
    let f = b
        .full_modes
        .as_ref()
        .expect("animated bodies have full modes");
    let (r, a) = placed(b, q);
    let qf = &q[b.offset + 7..b.offset + 7 + b.nm()];
    (0..f.node_count())
        .map(|i| {
            let mut u = V3::from(f.positions[i]);
            for (j, qj) in qf.iter().enumerate() {
                let d = f.displacement(i, j);
                u += scale * qj * V3::new(d[0], d[1], d[2]);
            }
            r + a * u
        })
        .collect()
}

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
