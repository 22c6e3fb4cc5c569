//! `ffr-sim SCENARIO.toml`: simulates a system of reduced FFR bodies (body
//! files written by `ffr-reduce`) and writes the requested sensors as CSV,
//! optionally an animation of the deformed meshes. A thin shell over
//! `ffr_reduce::runtime`.
//!
//! Messages go to stderr with fallible writes (a closed pipe never makes it
//! panic); errors exit with status 1. The CSV and animation files are
//! written under temporary names and renamed when the run ends, also when
//! Newton fails (then they hold the output up to the failure).

/// Non-panicking stderr printing (shared with `ffr-reduce`).
#[path = "../ffr-reduce/out.rs"]
#[macro_use]
#[allow(dead_code)]
mod out;

use anyhow::{Context, Result};
use clap::Parser;
use ffr_reduce::runtime::animation::Animation;
use ffr_reduce::runtime::output::CsvOutput;
use ffr_reduce::runtime::{Integrator, Scenario, SimError};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;

/// Simulate flexible multibody systems of reduced FFR bodies.
#[derive(Parser, Debug)]
#[command(name = "ffr-sim", version, about)]
struct Cli {
    /// Scenario file (TOML): bodies, joints, forces, initial conditions,
    /// time span, step, rho_inf, outputs.
    scenario: PathBuf,
    /// Write the CSV here instead of the scenario's `output.file`.
    #[arg(short, long, value_name = "CSV")]
    output: Option<PathBuf>,
    /// Check and build the scenario (including the initial conditions),
    /// then stop without integrating.
    #[arg(long)]
    check: bool,
    /// Skip the animation even if the scenario asks for one.
    #[arg(long)]
    no_animation: bool,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(&cli) {
        eprintln!("ffr-sim: error: {}", out::error_message(&e));
        std::process::exit(1);
    }
}

fn run(cli: &Cli) -> Result<()> {
    let sc = Scenario::load(&cli.scenario)?;
    let Scenario {
        system,
        state,
        options,
        end_time,
        mut output,
        animation,
    } = sc;
    if let Some(o) = &cli.output {
        output.file = o.clone();
    }
    let nq = system.nq();
    let nc = system.nc();
    let nb = system.bodies.len();
    let mut it = Integrator::new(system, state, options)
        .with_context(|| format!("{}: initial conditions", cli.scenario.display()))?;
    let (dq, dv) = it.initial_correction;
    if !cli.quiet {
        let bodies = if nb == 1 { "body" } else { "bodies" };
        eprintln!(
            "{}: {nb} {bodies}, {nq} coordinates, {nc} constraint equations",
            cli.scenario.display()
        );
        for b in it.sys.bodies.iter().filter(|b| b.nm() > 0) {
            eprintln!("body '{}': {}", b.name, b.stiffening_summary());
        }
        if dq > 1e-9 || dv > 1e-9 {
            eprintln!("note: initial positions / velocities were moved onto the joints (largest correction {dq:.2e} / {dv:.2e}, relative to the body size)");
        }
    }
    if cli.check {
        if !cli.quiet {
            eprintln!("scenario OK");
        }
        return Ok(());
    }
    let mut csv = CsvOutput::create(&output.file, &output.sensors, &it.sys)
        .with_context(|| format!("cannot create {}", output.file.display()))?;
    let (sys, st) = (&mut it.sys, &it.state);
    csv.row(sys, st)?;
    let mut anims = Vec::new();
    if let (Some(a), false) = (&animation, cli.no_animation) {
        for &b in &a.bodies {
            let path = if a.bodies.len() == 1 {
                a.file.clone()
            } else {
                let stem = a
                    .file
                    .file_stem()
                    .map(|s| s.to_string_lossy().to_string())
                    .unwrap_or_default();
                let ext = a
                    .file
                    .extension()
                    .map(|s| s.to_string_lossy().to_string())
                    .unwrap_or_default();
                a.file
                    .with_file_name(format!("{stem}_{}.{ext}", it.sys.bodies[b].name))
            };
            let mut m = Animation::create(&path, &it.sys.bodies, b, &it.state.q, a.scale)
                .with_context(|| format!("cannot create {}", path.display()))?
                .context("no full modes")?;
            m.frame(&it.sys.bodies, it.state.t, &it.state.q)?;
            anims.push(m);
        }
    }
    let anim_every = animation.as_ref().map_or(usize::MAX, |a| a.every);
    let n_steps = ((end_time - it.state.t) / it.opts.step + 0.1).floor() as u64;
    let bar = if cli.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(n_steps)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} steps  t = {msg}  [{elapsed_precise} / ETA {eta}]",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = Instant::now();
    let mut worst = 0.0f64;
    let result = it.run(end_time, |it| -> Result<(), anyhow::Error> {
        let k = it.stats.steps;
        if k % output.every == 0 {
            csv.row(&mut it.sys, &it.state)?;
        }
        if k % anim_every == 0 {
            for m in anims.iter_mut() {
                m.frame(&it.sys.bodies, it.state.t, &it.state.q)?;
            }
        }
        if k % 64 == 0 {
            bar.set_position(k as u64);
            bar.set_message(format!("{:.4} s", it.state.t));
            let (t, q) = (it.state.t, it.state.q.clone());
            let (j, b) = it.sys.violations(t, &q);
            worst = j.iter().chain(&b).fold(worst, |m, x| m.max(*x));
        }
        Ok(())
    });
    bar.finish_and_clear();
    if let Err(e) = result {
        if let Some(se) = e.downcast_ref::<SimError>() {
            csv.commit()
                .with_context(|| format!("cannot write {}", output.file.display()))?;
            for m in anims.iter_mut() {
                m.finish()
                    .with_context(|| format!("cannot write {}", m.path().display()))?;
            }
            anyhow::bail!(
                "{se}; the output up to t = {:.6} s is in {}",
                it.state.t,
                output.file.display()
            );
        }
        return Err(e);
    }
    csv.commit()
        .with_context(|| format!("cannot write {}", output.file.display()))?;
    for m in anims.iter_mut() {
        m.finish()
            .with_context(|| format!("cannot write {}", m.path().display()))?;
    }
    if !cli.quiet {
        let s = it.stats;
        let wall = start.elapsed().as_secs_f64();
        eprintln!(
            "{} steps to t = {:.6} s in {wall:.2} s ({:.1} µs/step): {} Newton iterations ({:.2}/step, at most {}), {} matrix factorisations; largest constraint violation {worst:.1e}",
            s.steps,
            it.state.t,
            1e6 * wall / s.steps.max(1) as f64,
            s.iterations,
            s.iterations as f64 / s.steps.max(1) as f64,
            s.max_step_iterations,
            s.jacobians
        );
        eprintln!("wrote {}", output.file.display());
        for m in &anims {
            eprintln!("wrote {}", m.path().display());
        }
    }
    Ok(())
}
