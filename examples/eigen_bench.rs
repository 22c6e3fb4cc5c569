//! Eigen-phase benchmark: our shift-invert block Lanczos versus one numeric
//! supernodal `LLᵀ` factorisation of `K` (AMD ordering).
//!
//! ```text
//! cargo run --release --example eigen_bench -- MESH.msh [--modes 20] [--clamp]
//!     [--block 8] [--fmax HZ] [--no-sturm] [--threads N] [--ordering auto|amd|nd]
//!     [--reference-only]
//! cargo run --release --example eigen_bench -- --mtx DIR [...]   # DIR/K.mtx, DIR/M.mtx
//! ```
//!
//! `--clamp` fixes the nodes with `x ≈ x_min` (mesh input only). Matrix
//! Market input is the symmetric coordinate format (lower triangle) written by
//! `ffr-reduce assemble --export-mtx DIR`. Prints the reference factorisation
//! time, our total, the ratio, frequencies, residuals, the Sturm verdict and
//! the peak resident memory (VmHWM).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use faer::{Par, Side};
use ffr_reduce::eigen::{self, EigenOptions, Progress};
use std::time::Instant;

fn read_mtx(path: &std::path::Path) -> Result<SparseColMat<usize, f64>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header = lines.next().ok_or("empty file")?.to_lowercase();
    let symmetric = header.contains("symmetric");
    let mut size = None;
    let mut t = Vec::new();
    for line in lines {
        let line = line.trim();
        if line.is_empty() || line.starts_with('%') {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if size.is_none() {
            size = Some((
                f[0].parse::<usize>().map_err(|e| e.to_string())?,
                f[1].parse::<usize>().map_err(|e| e.to_string())?,
            ));
            continue;
        }
        let i = f[0].parse::<usize>().map_err(|e| e.to_string())? - 1;
        let j = f[1].parse::<usize>().map_err(|e| e.to_string())? - 1;
        let v = f[2].parse::<f64>().map_err(|e| e.to_string())?;
        t.push(Triplet::new(i, j, v));
        if symmetric && i != j {
            t.push(Triplet::new(j, i, v));
        }
    }
    let (r, c) = size.ok_or("no size line")?;
    SparseColMat::try_new_from_triplets(r, c, &t).map_err(|e| format!("{e:?}"))
}

fn vm_hwm_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM")).map(|l| {
                l.split_whitespace()
                    .nth(1)
                    .unwrap_or("0")
                    .parse::<f64>()
                    .unwrap_or(0.0)
            })
        })
        .unwrap_or(0.0)
        / 1024.0
}

/// Symbolic (AMD) and best-of-two numeric LLᵀ of `K + δI`, δ = 1e-8 mean diag.
fn reference_llt(k: SparseColMatRef<'_, usize, f64>) -> (f64, f64, usize) {
    let n = k.nrows();
    let mut t = Vec::new();
    let mut dsum = 0.0;
    for j in 0..n {
        for (&i, &v) in k.row_idx_of_col_raw(j).iter().zip(k.val_of_col(j)) {
            if i >= j {
                t.push(Triplet::new(i, j, v));
            }
            if i == j {
                dsum += v;
            }
        }
    }
    let delta = 1e-8 * dsum / n as f64;
    for j in 0..n {
        t.push(Triplet::new(j, j, delta));
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
    let ts = Instant::now();
    let sym = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .unwrap();
    let symbolic = ts.elapsed().as_secs_f64();
    let par = Par::rayon(0);
    let mut values = vec![0.0; sym.len_val()];
    let mut best = f64::INFINITY;
    for _ in 0..2 {
        let mut mem =
            MemBuffer::new(sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()));
        let tn = Instant::now();
        sym.factorize_numeric_llt(
            &mut values,
            a.as_ref(),
            Side::Lower,
            LltRegularization::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .expect("K + δI should be SPD");
        best = best.min(tn.elapsed().as_secs_f64());
    }
    (symbolic, best, sym.len_val())
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut mesh_path = None;
    let mut mtx_dir = None;
    let mut opts = EigenOptions {
        count: 20,
        ..Default::default()
    };
    let mut clamp = false;
    let mut reference_only = false;
    let mut threads = 0usize;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--modes" => {
                i += 1;
                opts.count = args[i].parse().expect("--modes N");
            }
            "--block" => {
                i += 1;
                opts.block_size = args[i].parse().expect("--block B");
            }
            "--fmax" => {
                i += 1;
                opts.max_eigenvalue =
                    Some(eigen::eigenvalue_of_hz(args[i].parse().expect("--fmax HZ")));
            }
            "--threads" => {
                i += 1;
                threads = args[i].parse().expect("--threads N");
            }
            "--ordering" => {
                i += 1;
                opts.ordering = match args[i].as_str() {
                    "auto" => eigen::FillOrdering::Auto,
                    "amd" => eigen::FillOrdering::Amd,
                    "nd" => eigen::FillOrdering::NestedDissection,
                    other => panic!("--ordering auto|amd|nd, not {other}"),
                };
            }
            "--exclude-rigid" => opts.exclude_rigid = true,
            "--no-sturm" => opts.sturm_check = false,
            "--reference-only" => reference_only = true,
            "--clamp" => clamp = true,
            "--mtx" => {
                i += 1;
                mtx_dir = Some(std::path::PathBuf::from(&args[i]));
            }
            other => mesh_path = Some(other.to_string()),
        }
        i += 1;
    }
    if threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
            .unwrap();
    }
    let t_load = Instant::now();
    let (k, m, keep) = if let Some(dir) = mtx_dir {
        let k = read_mtx(&dir.join("K.mtx")).unwrap_or_else(|e| panic!("K.mtx: {e}"));
        let m = read_mtx(&dir.join("M.mtx")).unwrap_or_else(|e| panic!("M.mtx: {e}"));
        (k, m, None)
    } else {
        let path = mesh_path.expect("usage: eigen_bench MESH.msh | --mtx DIR");
        let mesh = ffr_reduce::mesh::Mesh::read(&path).expect("mesh");
        let asm = ffr_reduce::fem::assemble(&mesh, &ffr_reduce::fem::MaterialAssignment::default())
            .expect("assembly");
        let k = asm.stiffness.clone();
        let m = asm.mass();
        if clamp {
            // Assembly node a is mesh node a (the reader drops unused nodes).
            let used = &asm.pattern;
            assert_eq!(
                used.n,
                mesh.nodes.len(),
                "assembly and mesh node counts differ"
            );
            let xmin = (0..used.n)
                .map(|a| mesh.nodes[a][0])
                .fold(f64::INFINITY, f64::min);
            let (lo, hi) = mesh.bounding_box();
            let tol = 1e-6 * (hi[0] - lo[0]).abs().max(1e-30);
            let mut keep = vec![true; 3 * used.n];
            for a in 0..used.n {
                if (mesh.nodes[a][0] - xmin).abs() <= tol {
                    keep[3 * a..3 * a + 3].fill(false);
                }
            }
            let kr = eigen::restrict(k.as_ref(), &keep).unwrap();
            let mr = eigen::restrict(m.as_ref(), &keep).unwrap();
            (kr, mr, Some(keep))
        } else {
            (k, m, None)
        }
    };
    let n = k.nrows();
    println!(
        "problem: {n} DOFs, nnz(K) = {}, nnz(M) = {}, loaded in {:.2} s",
        k.compute_nnz(),
        m.compute_nnz(),
        t_load.elapsed().as_secs_f64()
    );
    if let Some(keep) = &keep {
        println!(
            "clamped: {} DOFs fixed",
            keep.iter().filter(|&&x| !x).count()
        );
    }
    println!("threads: {}", rayon::current_num_threads());

    let (ref_sym, ref_num, ref_nnz) = reference_llt(k.as_ref());
    println!("reference LLᵀ of K (faer AMD): symbolic {ref_sym:.3} s, numeric {ref_num:.3} s (best of 2), nnz(L) = {ref_nnz}");
    if reference_only {
        return;
    }

    let t = Instant::now();
    let sol = eigen::solve(k.as_ref(), m.as_ref(), &opts, &mut |p| {
        let at = t.elapsed().as_secs_f64();
        match p {
            Progress::Iteration {
                cycle,
                basis,
                wanted,
                converged,
                worst_estimate,
            } => {
                println!("  [{at:7.3} s] cycle {cycle}: basis {basis}, {converged}/{wanted} estimated converged, worst estimate {worst_estimate:.2e}")
            }
            other => println!("  [{at:7.3} s] {other:?}"),
        }
    });
    let total = t.elapsed().as_secs_f64();
    let sol = match sol {
        Ok(s) => s,
        Err(e) => {
            println!("eigen solve failed: {e}");
            std::process::exit(1);
        }
    };
    let s = &sol.stats;
    println!(
        "ours: total {total:.3} s = {:.2} × reference numeric LLᵀ",
        total / ref_num
    );
    println!(
        "  symbolic {:.3} s, factor {:.3} s, solves {:.3} s ({} block solves, {} RHS), ortho {:.3} s, ritz {:.3} s, sturm {:.3} s",
        s.symbolic_seconds, s.factor_seconds, s.solve_seconds, s.block_solves, s.rhs_solved, s.ortho_seconds, s.ritz_seconds, s.sturm_seconds
    );
    println!(
        "  ortho = M-products {:.3} s + Gram–Schmidt {:.3} s + restarts {:.3} s + block normalisation {:.3} s",
        s.spmm_seconds,
        s.gs_seconds,
        s.restart_seconds,
        s.ortho_seconds - s.spmm_seconds - s.gs_seconds - s.restart_seconds
    );
    println!(
        "  ordering {:?}, shift {:.4e}, λ_d {:.4e}, block {}, cycles {}, factorisations {}, nnz(L) = {}, spmm columns {}, second passes {}, deflations {}",
        s.ordering, s.shift, s.lambda_diag, s.block_size, s.cycles, s.factorisations, s.factor_nnz, s.spmm_columns, s.second_passes, s.deflations
    );
    println!("  mode   freq [Hz]        λ              residual   floor      rigid");
    for (i, (&l, &r)) in sol.eigenvalues.iter().zip(&sol.residuals).enumerate() {
        println!(
            "  {:4}  {:14.6}  {:14.8e}  {:9.2e}  {:9.2e}  {}",
            i + 1,
            eigen::frequency_hz(l),
            l,
            r,
            sol.residual_floors[i],
            if sol.rigid[i] { "rigid" } else { "" }
        );
    }
    match &sol.sturm {
        Some(c) => println!(
            "Sturm: σ' = {:.6e}, negatives {}, expected {} → {}",
            c.shift,
            c.negatives,
            c.expected,
            if c.passed { "PASSED" } else { "FAILED" }
        ),
        None => println!("Sturm: not run"),
    }
    println!("peak RSS (VmHWM): {:.1} MB", vm_hwm_mb());
}
