//! Reduction benchmark: Craig–Bampton with two 6-DOF interfaces and N
//! normal modes against the plain N-mode eigen solve of the same part, in
//! the same process.
//!
//! ```text
//! cargo run --release --example reduce_bench -- MESH.msh [--modes 20]
//!     [--interfaces fixed,tip] [--coupling rbe2|rbe3] [--repeat R] [--threads N]
//!     [--method craig-bampton|modal]
//! ```
//!
//! The plain solve is `eigen::solve(K, M)` with the default options and
//! `count = N` (free-free: the six rigid-body modes are among the N), as in
//! `examples/eigen_bench.rs`. The reduction is `reduce::run` with the two
//! interfaces (default RBE2 on the groups `fixed` and `tip` of the benchmark
//! beam), reference free, `craig-bampton`, N normal modes, orthonormalised —
//! everything after assembly: constraint elimination, the static constraint
//! modes, the fixed-interface eigen solve, the reduced eigenproblem and the
//! expansion. The fixed-interface solve runs without the Sturm check (the
//! reduction's default for Craig–Bampton; `--sturm-check true` to run it).
//! `--method modal`: the free-body modal reduction with no interfaces (the
//! main command's default) against the plain solve of the same problem
//! (`exclude_rigid`, N elastic modes, Sturm check on).
//! With `--repeat R` each is run R times alternately and the best times are
//! compared. Prints both times and their ratio.

use ffr_reduce::eigen::{self, EigenOptions};
use ffr_reduce::reduce::{self, Coupling, InterfaceSpec, Method, ReductionConfig, Reference};
use std::time::Instant;

fn stats(s: &eigen::EigenStats) -> String {
    format!(
        "symbolic {:.2} s, {} factorisations {:.2} s, {} cycles, solves {:.2} s, ortho {:.2} s, ritz {:.2} s, Sturm {:.2} s",
        s.symbolic_seconds, s.factorisations, s.factor_seconds, s.cycles, s.solve_seconds, s.ortho_seconds, s.ritz_seconds, s.sturm_seconds
    )
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut mesh_path = None;
    let mut modes = 20usize;
    let mut names = vec!["fixed".to_string(), "tip".to_string()];
    let mut coupling = Coupling::Rbe2;
    let mut repeat = 1usize;
    let mut sturm_check = None;
    let mut method = Method::CraigBampton;
    let mut i = 0;
    while i < args.len() {
        let next = |i: &mut usize| {
            *i += 1;
            args.get(*i)
                .cloned()
                .unwrap_or_else(|| panic!("{} needs a value", args[*i - 1]))
        };
        match args[i].as_str() {
            "--modes" => modes = next(&mut i).parse().expect("--modes N"),
            "--interfaces" => names = next(&mut i).split(',').map(str::to_string).collect(),
            "--coupling" => {
                coupling = if next(&mut i) == "rbe3" {
                    Coupling::Rbe3
                } else {
                    Coupling::Rbe2
                }
            }
            "--repeat" => repeat = next(&mut i).parse().expect("--repeat R"),
            "--method" => {
                method = match next(&mut i).as_str() {
                    "modal" => Method::Modal,
                    "craig-bampton" => Method::CraigBampton,
                    other => panic!("--method modal|craig-bampton, got {other}"),
                }
            }
            "--sturm-check" => sturm_check = Some(next(&mut i) == "true"),
            "--threads" => {
                let t: usize = next(&mut i).parse().expect("--threads N");
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build_global()
                    .expect("thread pool");
            }
            other => mesh_path = Some(other.to_string()),
        }
        i += 1;
    }
    let path = mesh_path.expect("usage: reduce_bench MESH.msh [--modes 20]");
    let mesh = ffr_reduce::mesh::Mesh::read(&path).expect("mesh");
    let asm = ffr_reduce::fem::assemble(&mesh, &Default::default()).expect("assembly");
    let k = asm.stiffness.clone();
    let m = asm.mass();
    println!(
        "mesh {path}: {} nodes, {} DOF, threads {}",
        mesh.nodes.len(),
        asm.dof_count(),
        rayon::current_num_threads()
    );
    let modal = method == Method::Modal;
    if modal {
        names.clear();
    }
    let config = ReductionConfig {
        interfaces: names
            .iter()
            .map(|n| InterfaceSpec {
                name: n.clone(),
                coupling,
                master: None,
            })
            .collect(),
        reference: Reference::Free,
        method,
        modes: Some(modes),
        fmax: None,
        orthonormalize: true,
        sturm_check,
        ..Default::default()
    };
    let (mut best_eigen, mut best_cb) = (f64::INFINITY, f64::INFINITY);
    for round in 0..repeat {
        let t = Instant::now();
        let sol = eigen::solve(
            k.as_ref(),
            m.as_ref(),
            &EigenOptions {
                count: modes,
                exclude_rigid: modal,
                ..Default::default()
            },
            &mut |_| {},
        );
        let te = t.elapsed().as_secs_f64();
        match &sol {
            Ok(s) => println!(
                "[{round}] eigen: {} modes in {te:.3} s (Sturm {:?}; {})",
                s.eigenvalues.len(),
                s.sturm.as_ref().map(|c| c.passed),
                stats(&s.stats)
            ),
            Err(e) => println!("[{round}] eigen failed after {te:.3} s: {e}"),
        }
        best_eigen = best_eigen.min(te);
        let t = Instant::now();
        let r = reduce::run(&mesh, &asm, &config, &mut |_| {});
        let tc = t.elapsed().as_secs_f64();
        match &r {
            Ok(r) => {
                let stages: Vec<String> = r
                    .report
                    .timings
                    .iter()
                    .map(|(s, v)| format!("{s} {v:.3}"))
                    .collect();
                println!(
                    "[{round}] {}: {} vectors ({} boundary DOF, {} normal modes) in {tc:.3} s: {}",
                    method.name(),
                    r.basis.modes.ncols(),
                    r.report.boundary_dofs,
                    r.report.normal_mode_hz.len(),
                    stages.join(", ")
                );
                for e in &r.report.eigen {
                    println!("      {}: {}", e.stage, stats(&e.stats));
                }
            }
            Err(e) => println!("[{round}] {} failed after {tc:.3} s: {e}", method.name()),
        }
        best_cb = best_cb.min(tc);
    }
    let what = if modal {
        format!("modal (free, no interfaces, {modes} elastic modes)")
    } else {
        format!(
            "craig-bampton ({} interfaces, {modes} normal modes)",
            config.interfaces.len()
        )
    };
    println!(
        "plain {modes}-mode eigen solve{} {best_eigen:.3} s; {what} {best_cb:.3} s; ratio {:.3}",
        if modal { " (rigid excluded)" } else { "" },
        best_cb / best_eigen
    );
}
