//! Geometric-stiffness benchmark: `fem::projected_geometric_stiffness` for
//! `c` stress states and `m` basis vectors against the assembly of `K` and
//! `M_s` of the same mesh, in the same process, alternating.
//!
//! ```text
//! cargo run --release --example geometric_bench -- MESH.msh [--modes 20] [--states 24]
//!     [--repeat 3] [--threads N]
//! ```
//!
//! The fields are smooth and not orthonormal (the kernel's cost does not
//! depend on their values): displacement `j` and basis vector `a` are
//! `sin`/`cos` of the coordinates with field-dependent wave numbers. Prints
//! the best time of each and their ratio.

use ffr_reduce::fem;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut path, mut m, mut c, mut repeat) = (None, 20usize, 24usize, 3usize);
    let mut i = 0;
    while i < args.len() {
        let next = |i: &mut usize| {
            *i += 1;
            args.get(*i)
                .cloned()
                .unwrap_or_else(|| panic!("{} needs a value", args[*i - 1]))
        };
        match args[i].as_str() {
            "--modes" => m = next(&mut i).parse().expect("--modes N"),
            "--states" => c = next(&mut i).parse().expect("--states C"),
            "--repeat" => repeat = next(&mut i).parse().expect("--repeat R"),
            "--threads" => {
                let t: usize = next(&mut i).parse().expect("--threads N");
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build_global()
                    .expect("thread pool");
            }
            other => path = Some(other.to_string()),
        }
        i += 1;
    }
    let path = path.expect("usage: geometric_bench MESH.msh [--modes 20] [--states 24]");
    let mesh = ffr_reduce::mesh::Mesh::read(&path).expect("mesh");
    let materials = fem::MaterialAssignment::default();
    let asm = fem::assemble(&mesh, &materials).expect("assembly");
    let n = mesh.nodes.len();
    let field = |j: usize, scale: f64| {
        faer::Mat::from_fn(3 * n, j, |r, a| {
            let x = mesh.nodes[r / 3];
            let k = 1.0 + a as f64 + (r % 3) as f64;
            scale * ((k * x[0]).sin() + (0.5 * k * x[1]).cos() * x[2])
        })
    };
    let (u, basis) = (field(c, 1e-4), field(m, 1.0));
    let elements: usize = mesh.blocks.iter().map(|b| b.len()).sum();
    println!(
        "mesh {path}: {n} nodes, {} DOF, {elements} elements, m = {m}, c = {c}, threads {}",
        asm.dof_count(),
        rayon::current_num_threads()
    );
    let (mut best_asm, mut best_kg) = (f64::INFINITY, f64::INFINITY);
    for round in 0..repeat {
        let t = Instant::now();
        let a = fem::assemble(&mesh, &materials).expect("assembly");
        let ta = t.elapsed().as_secs_f64();
        drop(a);
        let t = Instant::now();
        let kg = fem::projected_geometric_stiffness(&mesh, &asm, u.as_ref(), basis.as_ref())
            .expect("K_G");
        let tk = t.elapsed().as_secs_f64();
        println!("[{round}] assembly {ta:.3} s, geometric stiffness {tk:.3} s ({} matrices, |K̄_G^0|max {:.3e})", kg.len(), kg[0].norm_max());
        best_asm = best_asm.min(ta);
        best_kg = best_kg.min(tk);
    }
    println!(
        "best: assembly {best_asm:.3} s, geometric stiffness {best_kg:.3} s, ratio {:.2}",
        best_kg / best_asm
    );
}
