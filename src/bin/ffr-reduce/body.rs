//! The main command, `ffr-reduce MESH`: read → assemble → reduce →
//! invariants → write the body file (`.ffrb`), then print the body's summary
//! (the same as `inspect`'s), where the file went and how long each phase
//! took.
//!
//! Options are those of `reduce` (shared: [`ReduceArgs`], [`prepare_with`])
//! plus the output. The body file is written atomically (`Body::save`): a
//! failure leaves any previous file untouched. The header records the
//! effective configuration without the output path, so the same input gives
//! the same bytes wherever the file goes.

use crate::inspect::{json_summary, print_summary, FileStatus};
use crate::reduce::{prepare_with, ReduceArgs};
use anyhow::{bail, Result};
use clap::Args;
use ffr_reduce::body::{Body, BodySource, Damping, ElementSet};
use ffr_reduce::config::{Config, Damping as ConfigDamping};
use ffr_reduce::reduce::ReductionReport;
use serde_json::json;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of the main command.
#[derive(Args, Debug)]
pub struct BodyArgs {
    #[command(flatten)]
    pub reduce: ReduceArgs,
    /// Body file to write. Default: the configuration's `[output] file`
    /// (relative to the configuration file), else the mesh path with the
    /// extension `.ffrb`.
    #[arg(short = 'o', long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Store the full mode shapes and the element connectivity (needed by
    /// `export --to msh|vtu`). Default: the configuration's
    /// `[output] store_full_modes`, else off.
    #[arg(long)]
    pub store_full_modes: bool,
}

/// Where the body file goes: `-o`, the configuration's `[output] file`
/// (relative to the configuration file's directory), or `MESH.ffrb`.
fn output_path(a: &BodyArgs, config: &Config) -> PathBuf {
    if let Some(o) = &a.output {
        return o.clone();
    }
    if let Some(f) = &config.output.file {
        let dir = config.source.as_deref().and_then(Path::parent);
        return match dir {
            Some(d) if f.is_relative() => d.join(f),
            _ => f.clone(),
        };
    }
    a.reduce.mesh.with_extension("ffrb")
}

/// Fails early (before the reduction) when the body file cannot be
/// created: its directory is missing, or the path is a directory.
fn check_output(path: &Path) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        bail!(
            "cannot write {}: {} is not a directory",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        bail!(
            "cannot write {}: it is a directory; give a file name (-o FILE.ffrb)",
            path.display()
        );
    }
    Ok(())
}

/// Whether `a` and `b` name the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// The body's damping from the configuration's `[damping]`; a `ratios`
/// list shorter than the mode count repeats its last ratio.
fn damping(d: &ConfigDamping, modes: usize) -> Damping {
    match d {
        ConfigDamping::None => Damping::None,
        ConfigDamping::Ratio(z) => Damping::Uniform(*z),
        ConfigDamping::Ratios(v) => {
            let mut v = v.clone();
            if let Some(&last) = v.last() {
                v.resize(v.len().max(modes), last);
            }
            Damping::Ratios(v)
        }
        ConfigDamping::Rayleigh { alpha, beta } => Damping::Rayleigh {
            alpha: *alpha,
            beta: *beta,
        },
    }
}

pub fn run(a: BodyArgs) -> Result<()> {
    let t_total = Instant::now();
    let r = &a.reduce;
    let mut config = r.config()?;
    config.output.store_full_modes |= a.store_full_modes;
    let out = output_path(&a, &config);
    check_output(&out)?;
    if same_file(&out, &r.mesh) {
        bail!(
            "cannot write {}: it is the mesh; give another body file (-o FILE.ffrb)",
            out.display()
        );
    }
    let mut recorded = config.to_json();
    if let Some(output) = recorded.get_mut("output").and_then(|v| v.as_object_mut()) {
        output.insert("file".into(), serde_json::Value::Null);
    }
    let (mesh, config, asm, reduction) = prepare_with(r, config)?;
    let source = BodySource::from_mesh_file(&r.mesh, recorded)?;
    let mut rep = reduction.report;
    let spinner = crate::progress::Spinner::new(!r.quiet, r.verbose, "body");
    spinner.message("invariants");
    let t = Instant::now();
    let elements = config
        .output
        .store_full_modes
        .then(|| ElementSet::from_mesh(&mesh));
    let damping = damping(&config.damping, reduction.basis.modes.ncols());
    let body = Body::from_basis(
        &reduction.basis,
        asm.scalar_mass.as_ref(),
        source,
        &damping,
        elements,
    )?;
    rep.timings.push(("invariants", t.elapsed().as_secs_f64()));
    drop(asm);
    spinner.message(&format!("write {}", out.display()));
    let t = Instant::now();
    body.save(&out)?;
    rep.timings.push(("write", t.elapsed().as_secs_f64()));
    spinner.finish();
    let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    let total = t_total.elapsed().as_secs_f64();
    if !r.quiet && !r.json {
        for w in &rep.warnings {
            spinner.println(&format!("warning: {w}"));
        }
    }
    let mut o = crate::out::stdout();
    let info = Written {
        mesh_file: &r.mesh,
        nodes: mesh.nodes.len(),
        config: &config,
        report: &rep,
        file: &out,
        size,
        total,
        verbose: r.verbose,
    };
    if r.json {
        let mut v = json_summary(&out, &body, &FileStatus::written());
        let m = v.as_object_mut().expect("object");
        m.insert("size_bytes".into(), json!(size));
        m.insert("mesh_file".into(), json!(r.mesh.display().to_string()));
        m.insert(
            "config_file".into(),
            json!(config.source.as_ref().map(|p| p.display().to_string())),
        );
        m.insert(
            "dofs".into(),
            json!({"full": rep.full_dofs, "constrained": rep.constrained_dofs, "boundary": rep.boundary_dofs}),
        );
        m.insert(
            "timings".into(),
            json!(rep
                .timings
                .iter()
                .map(|(k, s)| json!({"stage": k, "seconds": s}))
                .collect::<Vec<_>>()),
        );
        m.insert("total_seconds".into(), json!(total));
        m.insert("warnings".into(), json!(rep.warnings));
        writeln!(o, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        print_table(&mut o, &info, &body)?;
    }
    o.flush()?;
    Ok(())
}

/// What the table prints besides the body summary.
struct Written<'a> {
    mesh_file: &'a Path,
    nodes: usize,
    config: &'a Config,
    report: &'a ReductionReport,
    file: &'a Path,
    size: u64,
    total: f64,
    verbose: bool,
}

fn print_table(o: &mut dyn Write, w: &Written, body: &Body) -> io::Result<()> {
    let rep = w.report;
    writeln!(
        o,
        "mesh file        {} ({} nodes, {} DOF; {} retained after constraints)",
        w.mesh_file.display(),
        w.nodes,
        rep.full_dofs,
        rep.constrained_dofs
    )?;
    writeln!(
        o,
        "config           {}",
        w.config.source.as_ref().map_or_else(
            || "defaults (no configuration file)".to_string(),
            |p| p.display().to_string()
        )
    )?;
    print_summary(o, w.file, body, &FileStatus::written())?;
    writeln!(o, "file size        {} bytes", w.size)?;
    let t: Vec<String> = rep
        .timings
        .iter()
        .map(|(k, v)| format!("{k} {v:.3} s"))
        .collect();
    writeln!(
        o,
        "time             {}; total {:.3} s",
        t.join(", "),
        w.total
    )?;
    if w.verbose {
        crate::reduce::print_eigen(o, rep, "eigen            ")?;
    }
    Ok(())
}
