//! MBDyn modal element FEM file (`.fem`; MBDyn input manual, "Modal
//! element", FEM file format). Lines starting with `**` are comments; the
//! data follow `** RECORD GROUP n` lines:
//!
//! | group | content |
//! |---|---|
//! | 1 | header: `REV0  nodes  modes  0 0 0` (normal, attachment, constraint, rejected) |
//! | 2 | FEM node labels |
//! | 3, 4 | initial modal displacements, velocities (zero) |
//! | 5, 6, 7 | nodal x, y, z coordinates (body frame), one per line |
//! | 8 | mode shapes: per mode, per node `ux uy uz rx ry rz` |
//! | 9, 10 | modal mass `m_ff`, modal stiffness `K_ff` (m × m, rows) |
//! | 11 | diagonal of the lumped mass matrix, per node `m m m 0 0 0` |
//! | 12 | rigid body inertia: mass; centre of mass; inertia tensor about it |
//! | 13 | modal damping `D_ff` |
//!
//! # Nodes
//!
//! The interface master nodes come first (6 DOF: their translation and
//! rotation shapes; lumped mass 0), labelled `L + 1, L + 2, …` where `L` is
//! the largest gmsh node tag exported (0 without FE nodes); the comment
//! block at the top maps labels to interface names. With full modes (unless
//! [`super::ExportOptions::interface_nodes_only`]) all FE nodes follow,
//! labelled by their gmsh tags, with zero rotations and their HRZ-lumped
//! masses ([`crate::body::FullModes::lumped_mass`]).
//!
//! MBDyn takes the rigid-body mass properties from group 12 (exact) and
//! computes the rigid/elastic coupling invariants from the lumped masses of
//! group 11: they approximate the consistent-mass invariants of the body
//! file when all FE nodes are exported, and vanish with interface nodes only.

use super::super::types::Body;
use super::options::ExportOptions;
use std::io::{self, Write};

fn num(v: f64) -> String {
    format!("{v:.16e}")
}

/// Writes the MBDyn FEM file of `body`.
pub fn write(body: &Body, options: &ExportOptions, w: &mut dyn Write) -> io::Result<()> {
    let inv = &body.invariants;
    let m = inv.mode_count();
    let fe = body
        .full_modes
        .as_ref()
        .filter(|_| !options.interface_nodes_only);
    let fe_count = fe.map_or(0, |f| f.node_count());
    let base = fe
        .and_then(|f| f.node_tags.iter().max().copied())
        .unwrap_or(0);
    let masters = body.interfaces.len();
    let nodes = masters + fe_count;

    writeln!(w, "** MBDyn MODAL DATA FILE")?;
    writeln!(
        w,
        "** written by ffr-reduce {} from {}",
        body.metadata.tool_version, body.metadata.mesh_name
    )?;
    writeln!(
        w,
        "** units: SI (m, kg, s, rad); coordinates and shapes in the body frame"
    )?;
    for (k, i) in body.interfaces.iter().enumerate() {
        writeln!(
            w,
            "** interface {} = FEM node {}",
            i.name,
            base + 1 + k as u64
        )?;
    }
    if fe.is_none() {
        writeln!(
            w,
            "** only interface nodes: MBDyn's coupling invariants (from group 11) are zero"
        )?;
    }
    writeln!(w, "**")?;
    writeln!(w, "** RECORD GROUP 1, HEADER")?;
    writeln!(
        w,
        "**   REVISION,  NODE,  NORMAL, ATTACHMENT, CONSTRAINT, REJECTED MODES."
    )?;
    writeln!(w, "      REV0  {nodes}  {m}  0  0  0")?;
    writeln!(w, "**")?;
    writeln!(w, "** RECORD GROUP 2, FINITE ELEMENT NODE LIST")?;
    let mut labels: Vec<u64> = (0..masters as u64).map(|k| base + 1 + k).collect();
    if let Some(f) = fe {
        labels.extend_from_slice(&f.node_tags);
    }
    for chunk in labels.chunks(8) {
        let line: Vec<String> = chunk.iter().map(u64::to_string).collect();
        writeln!(w, "{}", line.join(" "))?;
    }
    writeln!(w, "**")?;
    for (g, what) in [(3, "DISPLACEMENTS"), (4, "VELOCITIES")] {
        writeln!(w, "** RECORD GROUP {g}, INITIAL MODAL {what}")?;
        writeln!(w, "{}", vec!["0"; m].join(" "))?;
        writeln!(w, "**")?;
    }
    for (c, axis) in ["X", "Y", "Z"].iter().enumerate() {
        writeln!(w, "** RECORD GROUP {}, NODAL {axis} COORDINATES", 5 + c)?;
        for i in &body.interfaces {
            writeln!(w, "{}", num(i.position[c]))?;
        }
        if let Some(f) = fe {
            for p in &f.positions {
                writeln!(w, "{}", num(p[c]))?;
            }
        }
        writeln!(w, "**")?;
    }
    writeln!(w, "** RECORD GROUP 8, MODE SHAPES")?;
    for j in 0..m {
        writeln!(w, "**    NORMAL MODE SHAPE #  {}", j + 1)?;
        for i in &body.interfaces {
            let t = [
                i.translation[(0, j)],
                i.translation[(1, j)],
                i.translation[(2, j)],
            ];
            let r = [i.rotation[(0, j)], i.rotation[(1, j)], i.rotation[(2, j)]];
            writeln!(
                w,
                "{} {} {} {} {} {}",
                num(t[0]),
                num(t[1]),
                num(t[2]),
                num(r[0]),
                num(r[1]),
                num(r[2])
            )?;
        }
        if let Some(f) = fe {
            for n in 0..f.node_count() {
                let d = f.displacement(n, j);
                writeln!(w, "{} {} {} 0 0 0", num(d[0]), num(d[1]), num(d[2]))?;
            }
        }
    }
    writeln!(w, "**")?;
    let matrix = |w: &mut dyn Write, g: usize, title: &str, a: &faer::Mat<f64>| -> io::Result<()> {
        writeln!(w, "** RECORD GROUP {g}, {title}")?;
        for r in 0..a.nrows() {
            let row: Vec<String> = (0..a.ncols()).map(|c| num(a[(r, c)])).collect();
            writeln!(w, "{}", row.join(" "))?;
        }
        writeln!(w, "**")
    };
    matrix(w, 9, "MODAL MASS MATRIX", &inv.m_ff)?;
    matrix(w, 10, "MODAL STIFFNESS MATRIX", &inv.k_ff)?;
    writeln!(w, "** RECORD GROUP 11, DIAGONAL OF LUMPED MASS MATRIX")?;
    for _ in &body.interfaces {
        writeln!(w, "0 0 0 0 0 0")?;
    }
    if let Some(f) = fe {
        for &lm in &f.lumped_mass {
            let v = num(lm);
            writeln!(w, "{v} {v} {v} 0 0 0")?;
        }
    }
    writeln!(w, "**")?;
    let mp = inv.mass_properties();
    writeln!(w, "** RECORD GROUP 12, RIGID BODY INERTIA MATRIX")?;
    writeln!(w, "{}", num(mp.mass))?;
    writeln!(
        w,
        "{} {} {}",
        num(mp.center_of_mass[0]),
        num(mp.center_of_mass[1]),
        num(mp.center_of_mass[2])
    )?;
    for row in mp.inertia {
        writeln!(w, "{} {} {}", num(row[0]), num(row[1]), num(row[2]))?;
    }
    writeln!(w, "**")?;
    matrix(w, 13, "MODAL DAMPING MATRIX", &inv.d_ff)
}
