//! Body-stage benchmark: invariants of a large body, body-file write and read.
//!
//! ```text
//! tools/.venv/bin/python tools/bench/make_bench_mesh.py      # ≈ 41k nodes, 122k DOF
//! cargo run --release --example body_bench -- MESH [--modes 20] [--synthetic] [--threads N]
//! ```
//!
//! The basis is 20 free-free modes from `eigen::solve` (or, with
//! `--synthetic`, 20 smooth synthetic fields of the same size: the
//! invariants cost does not depend on what the vectors are). Prints the time
//! of `Invariants::compute` (best of 5), of saving and loading the body file
//! without full modes (load: median of 200) and with full modes, each also
//! as a ratio to a reference measured in the same process: the invariants to
//! the basis computation (the eigen solve the invariants follow), a load to
//! `std::fs::read` of the same file (the I/O floor).

#[path = "../tests/body_common/mod.rs"]
mod body_common;

use ffr_reduce::body::{Body, BodySource, Damping, ElementSet, Invariants};
use ffr_reduce::fem::MaterialAssignment;
use ffr_reduce::mesh::Mesh;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut mesh_path, mut modes, mut synthetic, mut threads) = (None, 20usize, false, 0usize);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--modes" => modes = args.next().and_then(|v| v.parse().ok()).expect("--modes N"),
            "--synthetic" => synthetic = true,
            "--threads" => {
                threads = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .expect("--threads N")
            }
            _ => mesh_path = Some(PathBuf::from(a)),
        }
    }
    let mesh_path =
        mesh_path.expect("usage: body_bench MESH [--modes 20] [--synthetic] [--threads N]");
    if threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .unwrap();
    }
    let mesh = Mesh::read(&mesh_path).expect("mesh");
    let materials = MaterialAssignment::default();
    let t = Instant::now();
    let (asm, basis) = if synthetic {
        body_common::synthetic_basis(&mesh, &materials, modes)
    } else {
        body_common::free_basis(
            &mesh,
            &materials,
            modes,
            body_common::Frame::CenterOfMass,
            &[],
        )
    };
    let t_basis = t.elapsed().as_secs_f64();
    println!(
        "mesh {}: {} nodes, {} DOF, {} modes ({}), basis in {:.2} s, {} threads",
        mesh_path.display(),
        mesh.nodes.len(),
        3 * mesh.nodes.len(),
        modes,
        if synthetic {
            "synthetic"
        } else {
            "eigen::solve"
        },
        t_basis,
        rayon::current_num_threads()
    );
    let ms = asm.scalar_mass.as_ref();
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        let inv = Invariants::compute(&basis, ms, &Damping::Uniform(0.01)).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        std::hint::black_box(inv);
    }
    println!(
        "Invariants::compute            {:8.1} ms (best of 5; budget 500 ms), {:.4} × the basis",
        best * 1e3,
        best / t_basis
    );

    let dir = std::env::temp_dir().join(format!("ffr-body-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for full in [false, true] {
        let source =
            BodySource::from_mesh_file(&mesh_path, serde_json::json!({"bench": true})).unwrap();
        let elements = full.then(|| ElementSet::from_mesh(&mesh));
        let body = Body::from_basis(&basis, ms, source, &Damping::Uniform(0.01), elements).unwrap();
        let path = dir.join(if full { "full.ffrb" } else { "small.ffrb" });
        let t = Instant::now();
        body.save(&path).unwrap();
        let save = t.elapsed().as_secs_f64();
        let size = std::fs::metadata(&path).unwrap().len();
        let reps = if full { 5 } else { 200 };
        let mut times: Vec<f64> = (0..reps)
            .map(|_| {
                let t = Instant::now();
                let b = Body::load(&path).unwrap();
                let dt = t.elapsed().as_secs_f64();
                std::hint::black_box(b);
                dt
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let mut raw: Vec<f64> = (0..reps)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(std::fs::read(&path).unwrap());
                t.elapsed().as_secs_f64()
            })
            .collect();
        raw.sort_by(f64::total_cmp);
        println!(
            "{:<30} {:8.3} ms save, {:8.3} ms load (median of {reps}{}), {:.2} × fs::read, {:.1} kB",
            if full {
                "body with full modes"
            } else {
                "body without full modes"
            },
            save * 1e3,
            times[reps / 2] * 1e3,
            if full { "" } else { "; budget 5 ms" },
            times[reps / 2] / raw[reps / 2],
            size as f64 / 1e3
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
