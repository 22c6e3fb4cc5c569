//! `ffr-reduce modes`: the lowest eigenmodes of a mesh, free-free or clamped.

use crate::args::{MaterialArgs, MeshArgs};
use crate::fmt::g;
use crate::progress::Spinner;
use anyhow::{bail, Result};
use clap::Args;
use ffr_reduce::eigen::{self, EigenOptions, EigenSolution, Progress};
use ffr_reduce::fem;
use serde_json::json;
use std::io::Write as _;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct ModesArgs {
    #[command(flatten)]
    pub mesh: MeshArgs,
    #[command(flatten)]
    pub materials: MaterialArgs,
    /// Number of modes: elastic modes of a free body (the rigid-body modes are
    /// reported in addition), all modes of a clamped one. With --fmax, an
    /// upper bound. Default: 20, or all modes below --fmax when that is given.
    #[arg(short = 'n', long = "modes", value_name = "N")]
    pub count: Option<usize>,
    /// Only modes below this frequency [Hz]. Without -n, all modes below it.
    #[arg(long, value_name = "HZ")]
    pub fmax: Option<f64>,
    /// Fix all three displacements of the nodes of this physical group
    /// (point, curve, surface or volume). Repeatable. Without it, the body is
    /// free-free.
    #[arg(long, value_name = "GROUP")]
    pub clamp: Vec<String>,
    /// Skip the Sturm-sequence check (one extra LDLᵀ factorisation that proves
    /// no mode below the last one was missed; on by default).
    #[arg(long)]
    pub no_sturm: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Print nothing but the result (no progress, no warnings).
    #[arg(short, long)]
    pub quiet: bool,
    /// Also print the time of each phase; when stderr is not a terminal,
    /// log the progress there with timestamps.
    #[arg(short, long)]
    pub verbose: bool,
}

pub fn run(a: ModesArgs) -> Result<()> {
    let count = match (a.count, a.fmax) {
        (Some(0), _) => bail!("-n/--modes must be at least 1"),
        (Some(c), _) => c,
        (None, Some(_)) => 0,
        (None, None) => 20,
    };
    if let Some(f) = a.fmax {
        if !(f.is_finite() && f > 0.0) {
            bail!("--fmax must be a positive frequency in Hz, got {f}");
        }
    }
    let t0 = Instant::now();
    let mesh = a.mesh.read(a.quiet)?;
    let t_read = t0.elapsed().as_secs_f64();
    let materials = a.materials.assignment()?;
    let t1 = Instant::now();
    let asm = fem::assemble(&mesh, &materials)?;
    let mass = asm.mass();
    let t_assemble = t1.elapsed().as_secs_f64();
    let n = asm.dof_count();

    // Clamped DOFs.
    let mut keep = vec![true; n];
    for name in &a.clamp {
        let group = mesh.require_group(name)?;
        for &node in &group.nodes {
            keep[3 * node..3 * node + 3].fill(false);
        }
    }
    let clamped = keep.iter().filter(|&&k| !k).count();
    if !a.clamp.is_empty() && clamped == 0 {
        bail!("the clamped groups {} have no nodes", a.clamp.join(", "));
    }
    let free = a.clamp.is_empty();
    let (_, parts) = asm.pattern.components();

    let options = EigenOptions {
        count,
        max_eigenvalue: a.fmax.map(eigen::eigenvalue_of_hz),
        exclude_rigid: free,
        sturm_check: !a.no_sturm,
        rigid_modes: free.then(|| eigen::rigid_body_modes(&mesh.nodes)),
        ..EigenOptions::default()
    };
    let spinner = Spinner::new(!a.quiet, a.verbose, "eigen");
    let mut on_progress = |p: Progress| spinner.message(&describe(&p));
    let t2 = Instant::now();
    let solution = if free {
        eigen::solve(
            asm.stiffness.as_ref(),
            mass.as_ref(),
            &options,
            &mut on_progress,
        )?
    } else {
        let (k, m) = rayon::join(
            || eigen::restrict(asm.stiffness.as_ref(), &keep),
            || eigen::restrict(mass.as_ref(), &keep),
        );
        let (k, m) = (k?, m?);
        // The full matrices are not needed any more: their memory is reused
        // by the solver instead of fresh pages (≈ 0.3 GB on the benchmark
        // beam).
        drop((asm, mass));
        eigen::solve(k.as_ref(), m.as_ref(), &options, &mut on_progress)?
    };
    let t_eigen = t2.elapsed().as_secs_f64();
    spinner.finish();

    let rigid = solution.rigid_count();
    let mut warnings = Vec::new();
    if free && rigid != 6 * parts {
        warnings.push(format!(
            "found {rigid} rigid-body modes; expected {} for {parts} connected part(s)",
            6 * parts
        ));
    } else if free && parts > 1 {
        warnings.push(format!(
            "found {rigid} rigid-body modes: the mesh has {parts} disconnected parts (6 rigid-body modes each)"
        ));
    } else if !free && rigid > 0 {
        warnings.push(format!(
            "{rigid} rigid-body mode(s) remain: the clamped groups do not fix the body"
        ));
    }
    if let Some(s) = &solution.sturm {
        if !s.passed {
            warnings.push(format!(
                "Sturm check failed: {} eigenvalues below {:.6e}, {} found; modes may be missing",
                s.negatives, s.shift, s.expected
            ));
        }
    }
    // The solver's own remarks (a Sturm check that could not be made, modes
    // accepted at the rounding level of their residual).
    warnings.extend(solution.stats.warnings.iter().cloned());
    let timings = [
        ("read", t_read),
        ("assemble", t_assemble),
        ("eigen", t_eigen),
    ];
    if a.json {
        print_json(&a, n, clamped, parts, &solution, &warnings, &timings)?;
    } else {
        if !a.quiet {
            for w in &warnings {
                eprintln!("warning: {w}");
            }
        }
        print_table(&a, n, clamped, &solution, &timings)?;
    }
    Ok(())
}

/// One line for a progress event of the eigen solver (spinner and log).
pub(crate) fn describe(p: &Progress) -> String {
    match p {
        Progress::Analysed {
            dofs, factor_nnz, ..
        } => format!("analysed {dofs} DOF, factor {factor_nnz} entries"),
        Progress::Factorised {
            shift,
            ldlt,
            seconds,
        } => {
            format!(
                "factorised K − σM ({}) at σ = {shift:.3e} in {seconds:.2} s",
                if *ldlt { "LDLᵀ" } else { "LLᵀ" }
            )
        }
        Progress::Iteration {
            cycle,
            basis,
            wanted,
            converged,
            worst_estimate,
        } => {
            format!("Lanczos cycle {cycle}: basis {basis}, {converged}/{wanted} converged, worst {worst_estimate:.1e}")
        }
        Progress::Verified {
            cycle,
            accepted,
            wanted,
            worst_residual,
        } => {
            format!("cycle {cycle}: {accepted}/{wanted} modes accepted, worst residual {worst_residual:.1e}")
        }
        Progress::SturmCount { shift, negatives } => {
            format!("Sturm count at σ = {shift:.3e}: {negatives}")
        }
    }
}

fn kind(rigid: bool) -> &'static str {
    if rigid {
        "rigid"
    } else {
        "elastic"
    }
}

fn print_table(
    a: &ModesArgs,
    n: usize,
    clamped: usize,
    s: &EigenSolution,
    timings: &[(&str, f64)],
) -> std::io::Result<()> {
    let mut o = crate::out::stdout();
    writeln!(o, "mesh        {}", a.mesh.mesh.display())?;
    if a.clamp.is_empty() {
        writeln!(o, "condition   free-free, {n} DOF")?;
    } else {
        writeln!(
            o,
            "condition   clamped ({}): {clamped} of {n} DOF fixed",
            a.clamp.join(", ")
        )?;
    }
    writeln!(
        o,
        "{:>5} {:>16} {:>10}  kind",
        "mode", "frequency [Hz]", "residual"
    )?;
    for (i, ((&l, &r), &rigid)) in s
        .eigenvalues
        .iter()
        .zip(&s.residuals)
        .zip(&s.rigid)
        .enumerate()
    {
        let f = if rigid {
            "0".to_string()
        } else {
            g(eigen::frequency_hz(l), 9)
        };
        writeln!(o, "{:>5} {:>16} {:>10.2e}  {}", i + 1, f, r, kind(rigid))?;
    }
    if let Some(st) = &s.sturm {
        writeln!(
            o,
            "Sturm check: {} eigenvalues below {} Hz, {} found: {}",
            st.negatives,
            g(eigen::frequency_hz(st.shift), 6),
            st.expected,
            if st.passed {
                "passed (no mode missed)"
            } else {
                "FAILED"
            }
        )?;
    }
    if a.verbose {
        let st = &s.stats;
        let phases: Vec<String> = timings
            .iter()
            .map(|(name, t)| format!("{name} {t:.3} s"))
            .collect();
        writeln!(o, "time        {}", phases.join(", "))?;
        writeln!(o,
            "eigen       symbolic {:.3} s, factor {:.3} s, solves {:.3} s, orthogonalisation {:.3} s, Rayleigh-Ritz {:.3} s, Sturm {:.3} s (count {:.3} s); σ = {:.3e}, block {}, {} cycles, {} factorisations",
            st.symbolic_seconds, st.factor_seconds, st.solve_seconds, st.ortho_seconds, st.ritz_seconds, st.sturm_seconds, st.sturm_count_seconds,
            st.shift, st.block_size, st.cycles, st.factorisations
        )?;
        writeln!(
            o,
            "lanczos     {} block solves ({} columns, {:.3} s per column), {} M/K column products ({:.3} s), Gram-Schmidt {:.3} s ({} extra passes), restarts {:.3} s, {} refinements",
            st.block_solves,
            st.rhs_solved,
            st.solve_seconds / st.rhs_solved.max(1) as f64,
            st.spmm_columns,
            st.spmm_seconds,
            st.gs_seconds,
            st.second_passes,
            st.restart_seconds,
            st.refinements
        )?;
    }
    Ok(())
}

fn print_json(
    a: &ModesArgs,
    n: usize,
    clamped: usize,
    parts: usize,
    s: &EigenSolution,
    warnings: &[String],
    timings: &[(&str, f64)],
) -> std::io::Result<()> {
    let mut o = crate::out::stdout();
    let modes: Vec<_> = s
        .eigenvalues
        .iter()
        .zip(&s.residuals)
        .zip(&s.rigid)
        .enumerate()
        .map(|(i, ((&l, &r), &rigid))| {
            json!({"mode": i + 1, "eigenvalue": l, "frequency_hz": if rigid { 0.0 } else { eigen::frequency_hz(l) }, "residual": r, "kind": kind(rigid)})
        })
        .collect();
    let sturm = s.sturm.as_ref().map(|st| {
        json!({"shift": st.shift, "negatives": st.negatives, "expected": st.expected, "passed": st.passed})
    });
    let st = &s.stats;
    let mut time: serde_json::Map<String, serde_json::Value> = timings
        .iter()
        .map(|(k, v)| (k.to_string(), json!(v)))
        .collect();
    time.insert(
        "eigen_phases".into(),
        json!({"symbolic": st.symbolic_seconds, "factor": st.factor_seconds, "solve": st.solve_seconds,
               "orthogonalisation": st.ortho_seconds, "rayleigh_ritz": st.ritz_seconds, "sturm": st.sturm_seconds,
               "sturm_count": st.sturm_count_seconds, "block_solves": st.block_solves, "rhs_solved": st.rhs_solved, "cycles": st.cycles}),
    );
    let out = json!({
        "file": a.mesh.mesh.display().to_string(),
        "dofs": n,
        "clamped_groups": a.clamp,
        "clamped_dofs": clamped,
        "parts": parts,
        "rigid_modes": s.rigid_count(),
        "modes": modes,
        "sturm": sturm,
        "shift": st.shift,
        "warnings": warnings,
        "timings": time,
    });
    writeln!(
        o,
        "{}",
        serde_json::to_string_pretty(&out).expect("JSON of plain values")
    )?;
    Ok(())
}
