//! `ffr-reduce assemble`: K, M and M_s to Matrix Market files.

use crate::args::{MaterialArgs, MeshArgs};
use anyhow::{Context, Result};
use clap::Args;
use ffr_reduce::fem;
use ffr_reduce::io::{mtx, StagedFile};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct AssembleArgs {
    #[command(flatten)]
    pub mesh: MeshArgs,
    #[command(flatten)]
    pub materials: MaterialArgs,
    /// Directory to write K.mtx, M.mtx (3n × 3n, N/m and kg), Ms.mtx (scalar
    /// mass n × n, M = Ms ⊗ I3) and nodes.txt (gmsh node tag of each node, in
    /// DOF order: DOF 3i+c is component c of the node on line i+1). Matrix
    /// Market `coordinate real symmetric`, lower triangle. Created if missing.
    #[arg(long, value_name = "DIR")]
    pub export_mtx: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(a: AssembleArgs) -> Result<()> {
    let t0 = Instant::now();
    let mesh = a.mesh.read(a.quiet)?;
    let materials = a.materials.assignment()?;
    let t1 = Instant::now();
    let asm = fem::assemble(&mesh, &materials)?;
    let mass = asm.mass();
    let t2 = Instant::now();
    if !a.quiet {
        eprintln!(
            "{}: {} nodes, {} elements, {} DOF; read {:.3} s, assembled K and M in {:.3} s ({:.0} elements/s)",
            a.mesh.mesh.display(),
            mesh.nodes.len(),
            mesh.element_count(),
            asm.dof_count(),
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            mesh.element_count() as f64 / (t2 - t1).as_secs_f64()
        );
    }
    let Some(dir) = a.export_mtx else {
        return Ok(());
    };
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create directory {}", dir.display()))?;
    let source = format!(
        "assembled by ffr-reduce {} from {}",
        env!("CARGO_PKG_VERSION"),
        a.mesh.mesh.display()
    );
    let files: [(&str, &faer::sparse::SparseColMat<usize, f64>, &str); 3] = [
        (
            "K.mtx",
            &asm.stiffness,
            "stiffness K [N/m], DOF 3i+c = component c of node i (nodes.txt)",
        ),
        (
            "M.mtx",
            &mass,
            "consistent mass M = Ms (x) I3 [kg], DOF 3i+c = component c of node i (nodes.txt)",
        ),
        (
            "Ms.mtx",
            &asm.scalar_mass,
            "scalar consistent mass Ms [kg], row i = node i (nodes.txt)",
        ),
    ];
    // Stage all four files, then rename them: a failure leaves the previous
    // export of DIR, if any, whole.
    let mut staged = Vec::with_capacity(4);
    for (name, matrix, what) in files {
        let path = dir.join(name);
        staged.push(
            StagedFile::write(&path, |w| mtx::write_symmetric(w, matrix, &[what, &source]))
                .with_context(|| format!("cannot write {}", path.display()))?,
        );
    }
    let path = dir.join("nodes.txt");
    staged.push(
        StagedFile::write(&path, |w| {
            for t in &mesh.node_tags {
                writeln!(w, "{t}")?;
            }
            Ok(())
        })
        .with_context(|| format!("cannot write {}", path.display()))?,
    );
    StagedFile::commit_all(staged).with_context(|| {
        format!(
            "export to {} failed; its previous content is unchanged",
            dir.display()
        )
    })?;
    if !a.quiet {
        eprintln!("wrote K.mtx, M.mtx, Ms.mtx, nodes.txt to {}", dir.display());
    }
    Ok(())
}
