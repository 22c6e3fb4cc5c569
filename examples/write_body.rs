//! Development tool: mesh → assemble → free-free modes → body file in a
//! chosen frame, without the `reduce` stage. Body files are made by the main
//! command `ffr-reduce MESH`; the Python tests use this tool only for frames
//! the main command cannot produce: the mesh frame and an arbitrary rotated
//! frame (which checks the frame transformation of the invariants and of the
//! exports).
//!
//! ```text
//! cargo run --release --example write_body -- MESH OUT.ffrb [--modes 12]
//!     [--frame mesh|com|rotated] [--interface GROUP]... [--no-full-modes]
//!     [--rayleigh ALPHA,BETA | --zeta Z] [--material E,NU,RHO] [--threads N]
//! ```
//!
//! `--frame rotated` puts the origin at the centre of mass with axes rotated
//! by 0.7 rad about (1, 2, 3). Interfaces are least-squares rigid fits of the
//! named physical groups. Full modes (with element connectivity) are stored
//! unless `--no-full-modes`.

#[path = "../tests/body_common/mod.rs"]
mod body_common;

use ffr_reduce::body::{Body, BodySource, Damping, ElementSet};
use ffr_reduce::fem::{Material, MaterialAssignment};
use ffr_reduce::mesh::Mesh;
use std::path::PathBuf;

fn main() {
    if let Err(e) = run() {
        eprintln!("write_body: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let mut positional = Vec::new();
    let (mut modes, mut frame, mut full, mut damping) =
        (12usize, body_common::Frame::Mesh, true, Damping::None);
    let mut interfaces: Vec<String> = Vec::new();
    let mut material = Material::STEEL;
    let mut threads = 0usize;
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--modes" => modes = value()?.parse().map_err(|e| format!("--modes: {e}"))?,
            "--frame" => {
                frame = match value()?.as_str() {
                    "mesh" => body_common::Frame::Mesh,
                    "com" => body_common::Frame::CenterOfMass,
                    "rotated" => {
                        body_common::Frame::Rotated(body_common::rotation([1.0, 2.0, 3.0], 0.7))
                    }
                    f => return Err(format!("unknown frame {f}")),
                }
            }
            "--interface" => interfaces.push(value()?),
            "--no-full-modes" => full = false,
            "--threads" => threads = value()?.parse().map_err(|e| format!("--threads: {e}"))?,
            "--zeta" => {
                damping = Damping::Uniform(value()?.parse().map_err(|e| format!("--zeta: {e}"))?)
            }
            "--rayleigh" => {
                let v = value()?;
                let (x, y) = v.split_once(',').ok_or("--rayleigh ALPHA,BETA")?;
                damping = Damping::Rayleigh {
                    alpha: x.parse().map_err(|e| format!("--rayleigh: {e}"))?,
                    beta: y.parse().map_err(|e| format!("--rayleigh: {e}"))?,
                };
            }
            "--material" => {
                let v: Vec<f64> = value()?
                    .split(',')
                    .map(|x| x.parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|e| e.to_string())?;
                let [e, nu, rho] = v[..] else {
                    return Err("--material E,NU,RHO".into());
                };
                material = Material::try_new(e, nu, rho).map_err(|e| e.to_string())?;
            }
            _ => positional.push(PathBuf::from(a)),
        }
    }
    let [mesh_path, out] = &positional[..] else {
        return Err("usage: write_body MESH OUT.ffrb [options]".into());
    };
    if threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .map_err(|e| e.to_string())?;
    }
    let mesh = Mesh::read(mesh_path).map_err(|e| e.to_string())?;
    let names: Vec<&str> = interfaces.iter().map(String::as_str).collect();
    let (asm, basis) = body_common::free_basis(
        &mesh,
        &MaterialAssignment::uniform(material),
        modes,
        frame,
        &names,
    );
    let config = serde_json::json!({
        "tool": "examples/write_body",
        "modes": modes,
        "material": {"E": material.youngs_modulus, "nu": material.poisson_ratio, "rho": material.density},
        "interfaces": interfaces,
    });
    let source = BodySource::from_mesh_file(mesh_path, config).map_err(|e| e.to_string())?;
    let elements = full.then(|| ElementSet::from_mesh(&mesh));
    let body = Body::from_basis(&basis, asm.scalar_mass.as_ref(), source, &damping, elements)
        .map_err(|e| e.to_string())?;
    body.save(out).map_err(|e| e.to_string())?;
    println!("{}", out.display());
    Ok(())
}
