//! `ffr-reduce reduce`: reference condition, interfaces and reduced basis;
//! prints the reduced frequency table and the interfaces.

use crate::fmt::{g, v3};
use crate::progress::Spinner;
use anyhow::{bail, Context, Result};
use clap::Args;
use ffr_reduce::config::{Config, Overrides};
use ffr_reduce::fem::{self, Assembly, Material};
use ffr_reduce::mesh::{LengthUnit, Mesh};
use ffr_reduce::reduce::{
    self, Coupling, InterfaceSpec, Method, ModeKind, ReduceProgress, Reduction, ReductionReport,
    Reference,
};
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct ReduceArgs {
    /// Gmsh mesh file (.msh, format 2.2 or 4.1, ASCII or binary).
    pub mesh: PathBuf,
    /// Configuration file (TOML; `ffr-reduce config --example` prints one).
    /// Default: ffr.toml beside the mesh, if present; else a free body with
    /// 12 elastic modes, steel. The options below override the file.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Ignore an ffr.toml beside the mesh.
    #[arg(long, conflicts_with = "config")]
    pub no_config: bool,
    /// Length unit of the mesh coordinates (and interface master positions):
    /// m, cm, mm or in.
    #[arg(long, value_name = "UNIT")]
    pub length_unit: Option<LengthUnit>,
    /// Material of a physical volume group, GROUP=E,NU,RHO in Pa, -, kg/m³;
    /// GROUP `default` for elements of no listed group. Repeatable.
    #[arg(long, value_name = "GROUP=E,NU,RHO")]
    pub material: Vec<String>,
    /// Reduction method: modal, craig-bampton or guyan.
    #[arg(long, value_name = "METHOD", value_parser = ["modal", "craig-bampton", "guyan"])]
    pub method: Option<String>,
    /// Number of elastic modes (modal) or fixed-interface normal modes
    /// (craig-bampton). Replaces the file's `modes` and `fmax`.
    #[arg(short = 'n', long = "modes", value_name = "N")]
    pub modes: Option<usize>,
    /// Frequency cutoff [Hz]: all (normal) modes below it; with -n at most N.
    /// Replaces the file's `modes` and `fmax`.
    #[arg(long, value_name = "HZ")]
    pub fmax: Option<f64>,
    /// Reference condition: `free`, `clamped:INTERFACE` or
    /// `three-point:A,B,C` (interfaces or physical point groups).
    #[arg(long, value_name = "CONDITION")]
    pub reference: Option<String>,
    /// An interface, GROUP=rbe2 or GROUP=rbe3 (master at the group's
    /// centroid; GROUP=rbe2@x,y,z to place it, mesh units). Repeatable;
    /// replaces the coupling of an interface of the file.
    #[arg(long, value_name = "GROUP=COUPLING")]
    pub interface: Vec<String>,
    /// Solve the reduced eigenproblem of a Craig-Bampton/Guyan basis
    /// (M-orthonormal, K-diagonal basis). Default: true.
    #[arg(long, value_name = "BOOL")]
    pub orthonormalize: Option<bool>,
    /// Run the eigen solver's Sturm check (proves no mode was skipped; one
    /// more factorisation). Default: true for modal, false for the
    /// fixed-interface modes of craig-bampton.
    #[arg(long, value_name = "BOOL")]
    pub sturm_check: Option<bool>,
    /// Do not compute the geometric stiffening of the unit load cases
    /// (the configuration's `[stiffening] enabled = false`): no extra static
    /// solve, and a body file without stiffening tensors.
    #[arg(long)]
    pub no_stiffening: bool,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Print nothing but the result (no progress, no warnings).
    #[arg(short, long)]
    pub quiet: bool,
    /// Also print timings and solver statistics (the main command always
    /// prints the time of each phase; -v adds the eigen solves); when stderr
    /// is not a terminal, log the progress there with timestamps.
    #[arg(short, long)]
    pub verbose: bool,
}

fn parse_reference(s: &str) -> Result<Reference> {
    let (kind, rest) = s.split_once(':').map_or((s, None), |(k, r)| (k, Some(r)));
    Ok(match (kind, rest) {
        ("free", None) => Reference::Free,
        ("clamped", Some(i)) if !i.is_empty() => Reference::Clamped {
            interface: i.to_string(),
        },
        ("three-point", Some(p)) => {
            let v: Vec<String> = p.split(',').map(|x| x.trim().to_string()).collect();
            let Ok(points) = <[String; 3]>::try_from(v) else {
                bail!("--reference three-point:A,B,C needs exactly three names, got '{p}'")
            };
            Reference::ThreePoint { points }
        }
        _ => bail!("--reference '{s}': expected free, clamped:INTERFACE or three-point:A,B,C"),
    })
}

fn parse_interface(s: &str) -> Result<InterfaceSpec> {
    let Some((name, spec)) = s.split_once('=') else {
        bail!("--interface '{s}': expected GROUP=rbe2 or GROUP=rbe3")
    };
    let (coupling, master) = spec
        .split_once('@')
        .map_or((spec, None), |(c, m)| (c, Some(m)));
    let coupling = match coupling.trim() {
        "rbe2" => Coupling::Rbe2,
        "rbe3" => Coupling::Rbe3,
        c => bail!("--interface '{s}': unknown coupling '{c}'; expected rbe2 or rbe3"),
    };
    let master = match master {
        None => None,
        Some(m) => {
            let v: Vec<f64> = m
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .with_context(|| format!("--interface '{s}': the master must be x,y,z"))?;
            let Ok(p) = <[f64; 3]>::try_from(v) else {
                bail!("--interface '{s}': the master must be three numbers x,y,z")
            };
            Some(p)
        }
    };
    Ok(InterfaceSpec {
        name: name.trim().to_string(),
        coupling,
        master,
    })
}

fn parse_material(s: &str) -> Result<(String, Material)> {
    let Some((name, values)) = s.split_once('=') else {
        bail!("--material '{s}': expected GROUP=E,NU,RHO")
    };
    let v: Vec<f64> = values
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--material '{s}': E, NU and RHO must be numbers"))?;
    let [e, nu, rho] = v[..] else {
        bail!(
            "--material '{s}': expected three numbers E,NU,RHO, got {}",
            v.len()
        )
    };
    Ok((
        name.trim().to_string(),
        Material::try_new(e, nu, rho).with_context(|| format!("--material '{s}'"))?,
    ))
}

impl ReduceArgs {
    /// The effective configuration: the file (given, or beside the mesh),
    /// then the command-line overrides.
    pub fn config(&self) -> Result<Config> {
        let path = match (&self.config, self.no_config) {
            (Some(p), _) => Some(p.clone()),
            (None, false) => Config::find_beside(&self.mesh),
            (None, true) => None,
        };
        let mut config = match &path {
            Some(p) => Config::load(p)?,
            None => Config::default(),
        };
        let method = self.method.as_deref().map(|m| match m {
            "craig-bampton" => Method::CraigBampton,
            "guyan" => Method::Guyan,
            _ => Method::Modal,
        });
        config.apply(Overrides {
            length_unit: self.length_unit,
            materials: self
                .material
                .iter()
                .map(|m| parse_material(m))
                .collect::<Result<_>>()?,
            interfaces: self
                .interface
                .iter()
                .map(|i| parse_interface(i))
                .collect::<Result<_>>()?,
            reference: self.reference.as_deref().map(parse_reference).transpose()?,
            method,
            modes: self.modes,
            fmax: self.fmax,
            orthonormalize: self.orthonormalize,
            sturm_check: self.sturm_check,
            stiffening: self.no_stiffening.then_some(false),
            output_file: None,
        })?;
        Ok(config)
    }
}

/// Reads the mesh, assembles and reduces as configured (shared with the
/// main command, which writes the body file).
pub fn prepare(a: &ReduceArgs) -> Result<(Mesh, Config, Reduction)> {
    let config = a.config()?;
    let (mesh, config, _, reduction) = prepare_with(a, config)?;
    Ok((mesh, config, reduction))
}

/// [`prepare`] with an effective configuration already made from `a`.
/// Also returns the assembly (its `M_s` gives the body's invariants). The
/// report's timings start with `read` and `assemble`.
pub fn prepare_with(a: &ReduceArgs, config: Config) -> Result<(Mesh, Config, Assembly, Reduction)> {
    let spinner = Spinner::new(!a.quiet, a.verbose, "read");
    spinner.message(&a.mesh.display().to_string());
    let t = Instant::now();
    let mut mesh = Mesh::read(&a.mesh)?;
    let t_read = t.elapsed().as_secs_f64();
    mesh.scale(config.length_unit.to_metres());
    if !a.quiet {
        for w in &mesh.warnings {
            spinner.println(&format!("warning: {}: {w}", a.mesh.display()));
        }
    }
    config.check_mesh(&mesh)?;
    spinner.prefix("assemble");
    spinner.message(&format!("{} nodes", mesh.nodes.len()));
    let t = Instant::now();
    let asm = fem::assemble(&mesh, &config.materials)?;
    let t_assemble = t.elapsed().as_secs_f64();
    spinner.prefix("reduce");
    spinner.message("");
    let mut on_progress = |p: ReduceProgress| match p {
        ReduceProgress::Stage { stage } => spinner.message(stage),
        ReduceProgress::Eigen { stage, progress } => {
            spinner.message(&format!("{stage}: {}", crate::modes::describe(&progress)))
        }
    };
    let result = reduce::run(&mesh, &asm, &config.reduction(), &mut on_progress);
    spinner.finish();
    // Errors about a configured item name the file (or command line) and key.
    let mut reduction = result.map_err(|e| match config.locate(&e) {
        Some(located) => anyhow::Error::new(located),
        None => anyhow::Error::new(e),
    })?;
    reduction.report.timings.insert(0, ("assemble", t_assemble));
    reduction.report.timings.insert(0, ("read", t_read));
    Ok((mesh, config, asm, reduction))
}

fn kind_name(k: &ModeKind) -> String {
    match k {
        ModeKind::Elastic => "elastic".into(),
        ModeKind::FixedInterface => "fixed-interface".into(),
        ModeKind::Constraint { interface, dof } => format!(
            "constraint {interface} {}",
            ["x", "y", "z", "rx", "ry", "rz"][*dof]
        ),
    }
}

fn coupling_name(c: Coupling) -> &'static str {
    match c {
        Coupling::Rbe2 => "rbe2",
        Coupling::Rbe3 => "rbe3",
    }
}

pub fn run(a: ReduceArgs) -> Result<()> {
    let mut o = crate::out::stdout();
    let (mesh, config, r) = prepare(&a)?;
    let done = Outcome {
        args: &a,
        mesh: &mesh,
        config: &config,
        reduction: &r,
    };
    if a.json {
        writeln!(o, "{}", serde_json::to_string_pretty(&done.json())?)?;
        return Ok(());
    }
    if !a.quiet {
        for w in &r.report.warnings {
            eprintln!("warning: {w}");
        }
    }
    done.print_setup(&mut o)?;
    print_interfaces(&mut o, &r.report)?;
    done.print_modes(&mut o)?;
    Ok(())
}

/// What the `reduce` command reports on: its arguments, the mesh, the
/// effective configuration and the reduction.
struct Outcome<'a> {
    args: &'a ReduceArgs,
    mesh: &'a Mesh,
    config: &'a Config,
    reduction: &'a Reduction,
}

impl Outcome<'_> {
    /// Everything as one JSON document (`--json`).
    fn json(&self) -> serde_json::Value {
        let (a, mesh, config) = (self.args, self.mesh, self.config);
        let (b, rep) = (&self.reduction.basis, &self.reduction.report);
        let modes: Vec<_> = b
        .mode_info
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let (kind, iface, dof) = match &m.kind {
                ModeKind::Elastic => ("elastic", None, None),
                ModeKind::FixedInterface => ("fixed-interface", None, None),
                ModeKind::Constraint { interface, dof } => ("constraint", Some(interface.clone()), Some(*dof)),
            };
            json!({ "mode": i + 1, "frequency_hz": m.frequency_hz, "kind": kind, "interface": iface, "dof": dof })
        })
        .collect();
        let interfaces: Vec<_> = rep
        .interfaces
        .iter()
        .map(|i| {
            json!({ "name": i.name, "coupling": coupling_name(i.coupling), "nodes": i.nodes, "weights": i.weights,
                    "measure": i.measure, "master_mesh": i.master_mesh, "master_body": i.master_body })
        })
        .collect();
        let eigen: Vec<_> = rep
        .eigen
        .iter()
        .map(|e| json!({ "stage": e.stage, "modes": e.modes, "max_residual": e.max_residual, "sturm_passed": e.sturm_passed, "seconds": e.stats.total_seconds }))
        .collect();
        json!({
            "mesh": a.mesh.display().to_string(),
            "nodes": mesh.nodes.len(),
            "config_file": config.source.as_ref().map(|p| p.display().to_string()),
            "config": config.to_json(),
            "frame": { "origin": b.frame.origin, "axes": b.frame.axes },
            "dofs": { "full": rep.full_dofs, "constrained": rep.constrained_dofs, "boundary": rep.boundary_dofs },
            "modes": modes,
            "interfaces": interfaces,
            "dropped_rigid_hz": rep.dropped_rigid_hz,
            "normal_mode_hz": rep.normal_mode_hz,
            "mean_axis": { "translation": rep.mean_axis.translation, "rotation": rep.mean_axis.rotation },
            "stiffening": rep.stiffening.map(|s| json!({ "cases": s.cases, "residual": s.residual, "reaction": s.reaction })),
            "eigen": eigen,
            "timings": rep.timings.iter().map(|(k, v)| json!({ "stage": k, "seconds": v })).collect::<Vec<_>>(),
            "warnings": rep.warnings,
        })
    }

    /// Mesh, configuration, reference condition, body frame and method.
    fn print_setup(&self, o: &mut dyn Write) -> std::io::Result<()> {
        let (a, mesh, config) = (self.args, self.mesh, self.config);
        let (b, rep) = (&self.reduction.basis, &self.reduction.report);
        let cfg = config.reduction();
        writeln!(
            o,
            "mesh         {} ({} nodes, {} DOF; {} retained after constraints)",
            a.mesh.display(),
            mesh.nodes.len(),
            rep.full_dofs,
            rep.constrained_dofs
        )?;
        writeln!(
            o,
            "config       {}",
            config.source.as_ref().map_or_else(
                || "defaults (no configuration file)".to_string(),
                |p| p.display().to_string()
            )
        )?;
        let reference = match &cfg.reference {
            Reference::Free => "free (mean axes: centre of mass, principal axes)".to_string(),
            Reference::Clamped { interface } => format!("clamped at '{interface}'"),
            Reference::ThreePoint { points } => format!(
                "three-point A '{}', B '{}', C '{}'",
                points[0], points[1], points[2]
            ),
        };
        writeln!(o, "reference    {reference}")?;
        writeln!(
            o,
            "frame        origin {} m, axes x̄ {} ȳ {} z̄ {}",
            v3(b.frame.origin, 6),
            v3(b.frame.axes[0], 6),
            v3(b.frame.axes[1], 6),
            v3(b.frame.axes[2], 6)
        )?;
        let size = match (cfg.method, cfg.modes, cfg.fmax) {
            (Method::Guyan, _, _) => String::new(),
            (_, _, Some(f)) => format!(
                ", modes below {} Hz{}",
                g(f, 6),
                cfg.modes
                    .map_or(String::new(), |n| format!(" (at most {n})"))
            ),
            _ => format!(", {} modes", cfg.mode_count()),
        };
        let ortho = if cfg.method == Method::Modal {
            String::new()
        } else {
            format!(", orthonormalize {}", cfg.orthonormalize)
        };
        writeln!(
            o,
            "method       {}{size}{ortho}: {} basis vectors",
            cfg.method.name(),
            b.modes.ncols()
        )?;
        match &rep.stiffening {
            Some(s) if cfg.reference == Reference::Free => writeln!(o, "stiffening   {} load cases (inertia relief), static residual {:.1e}, support reactions {:.1e}", s.cases, s.residual, s.reaction)?,
            Some(s) => writeln!(o, "stiffening   {} load cases, static residual {:.1e}", s.cases, s.residual)?,
            None => writeln!(o, "stiffening   off")?,
        }
        if !rep.dropped_rigid_hz.is_empty() {
            writeln!(o, "rigid modes  6 dropped (mean axes); mean-axis residuals {:.1e} (translation), {:.1e} (rotation)", rep.mean_axis.translation, rep.mean_axis.rotation)?;
        }
        Ok(())
    }

    /// The mode table, then (`--verbose`) the timings and eigen solves.
    fn print_modes(&self, o: &mut dyn Write) -> std::io::Result<()> {
        let (b, rep) = (&self.reduction.basis, &self.reduction.report);
        writeln!(o, "{:>5} {:>16}  kind", "mode", "frequency [Hz]")?;
        for (i, m) in b.mode_info.iter().enumerate() {
            writeln!(
                o,
                "{:>5} {:>16}  {}",
                i + 1,
                g(m.frequency_hz, 9),
                kind_name(&m.kind)
            )?;
        }
        if self.args.verbose {
            let t: Vec<String> = rep
                .timings
                .iter()
                .map(|(k, v)| format!("{k} {v:.3} s"))
                .collect();
            writeln!(o, "time         {}", t.join(", "))?;
            print_eigen(o, rep, "eigen        ")?;
        }
        Ok(())
    }
}

/// The interfaces: coupling, nodes, weights and master node in both frames.
fn print_interfaces(o: &mut dyn Write, rep: &ReductionReport) -> std::io::Result<()> {
    if !rep.interfaces.is_empty() {
        writeln!(o, "interfaces")?;
        writeln!(
            o,
            "  {:<20} {:<8} {:>7} {:<8} {:>12}  {:<34} {}",
            "name",
            "coupling",
            "nodes",
            "weights",
            "measure",
            "master (mesh frame) [m]",
            "master (body frame) [m]"
        )?;
        for i in &rep.interfaces {
            writeln!(
                o,
                "  {:<20} {:<8} {:>7} {:<8} {:>12}  {:<34} {}",
                i.name,
                coupling_name(i.coupling),
                i.nodes,
                i.weights,
                g(i.measure, 6),
                v3(i.master_mesh, 6),
                v3(i.master_body, 6)
            )?;
        }
    }
    Ok(())
}

/// One line per eigen solve of the reduction: modes, largest residual,
/// Sturm check, time; each line starts with `label`.
pub fn print_eigen(
    o: &mut dyn std::io::Write,
    rep: &ffr_reduce::reduce::ReductionReport,
    label: &str,
) -> std::io::Result<()> {
    for e in &rep.eigen {
        writeln!(
            o,
            "{label}{}: {} modes, max residual {:.1e}, Sturm {}, {:.3} s",
            e.stage,
            e.modes,
            e.max_residual,
            e.sturm_passed
                .map_or("not run", |p| if p { "passed" } else { "FAILED" }),
            e.stats.total_seconds
        )?;
    }
    Ok(())
}
