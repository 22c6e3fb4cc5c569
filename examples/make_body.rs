//! Builds a body file (`.ffrb`) from a gmsh mesh and an `ffr-reduce`
//! configuration through the library: mesh → K, M → reduction → body →
//! `Body::save`. A stopgap for the runtime example and benchmark until the
//! `ffr-reduce` command line writes body files itself.
//!
//! ```sh
//! cargo run --release --example make_body -- meshes/beam_tet10.msh examples/pendulum/beam.toml examples/pendulum/beam.ffrb
//! ```

use ffr_reduce::body::{Body, BodySource, Damping, ElementSet};
use ffr_reduce::config::{Config, Damping as ConfigDamping};
use std::path::Path;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 4 {
        eprintln!("usage: make_body MESH CONFIG.toml OUT.ffrb");
        std::process::exit(2);
    }
    if let Err(e) = run(Path::new(&a[1]), Path::new(&a[2]), Path::new(&a[3])) {
        eprintln!("make_body: error: {e}");
        std::process::exit(1);
    }
}

fn run(mesh_path: &Path, config: &Path, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let cfg = Config::load(config)?;
    let mut mesh = ffr_reduce::mesh::Mesh::read(mesh_path)?;
    mesh.scale(cfg.length_unit.to_metres());
    cfg.check_mesh(&mesh)?;
    let asm = ffr_reduce::fem::assemble(&mesh, &cfg.materials)?;
    let basis = ffr_reduce::reduce::reduce(&mesh, &asm, &cfg.reduction(), &mut |_| {})?;
    let source = BodySource::from_mesh_file(mesh_path, cfg.to_json())?;
    let damping = match &cfg.damping {
        ConfigDamping::None => Damping::None,
        ConfigDamping::Ratio(z) => Damping::Uniform(*z),
        ConfigDamping::Ratios(v) => Damping::Ratios(v.clone()),
        ConfigDamping::Rayleigh { alpha, beta } => Damping::Rayleigh {
            alpha: *alpha,
            beta: *beta,
        },
    };
    let elements = cfg
        .output
        .store_full_modes
        .then(|| ElementSet::from_mesh(&mesh));
    let body = Body::from_basis(&basis, asm.scalar_mass.as_ref(), source, &damping, elements)?;
    body.save(out)?;
    let f: Vec<String> = body
        .metadata
        .modes
        .iter()
        .map(|m| format!("{:.2}", m.frequency_hz))
        .collect();
    eprintln!(
        "wrote {}: {} modes ({} Hz), mass {:.4} kg",
        out.display(),
        body.mode_count(),
        f.join(", "),
        body.mass()
    );
    Ok(())
}
