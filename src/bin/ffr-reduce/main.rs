//! `ffr-reduce`: command-line front end. Argument parsing, progress and
//! printing only; all numerics live in the library.

mod args;
mod assemble;
mod config;
mod export;
mod fmt;
mod info;
mod inspect;
mod modes;
mod progress;
mod reduce;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Turn a finite-element mesh of an elastic part into a reduced
/// floating-frame-of-reference body (this release: read gmsh meshes,
/// assemble linear elastic stiffness and consistent mass).
#[derive(Parser)]
#[command(name = "ffr-reduce", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Summarise a mesh: nodes, elements by type, physical groups, bounding
    /// box, volume, mass, centre of mass and inertia tensor.
    Info(info::InfoArgs),
    /// Assemble stiffness K and consistent mass M and export them.
    Assemble(assemble::AssembleArgs),
    /// Lowest eigenmodes (free-free or clamped) by shift-invert block Lanczos,
    /// with residuals and a Sturm-sequence check.
    Modes(modes::ModesArgs),
    /// Summarise a body file: mass, centre of mass, inertia tensor, mode
    /// table, interfaces.
    Inspect(inspect::InspectArgs),
    /// Export a body file: SID (SIMPACK/MBSim), MBDyn .fem, gmsh .msh or
    /// VTK .vtu mode views, JSON.
    Export(export::ExportArgs),
    /// Reduce: interfaces (RBE2/RBE3), reference condition (free, clamped,
    /// three-point) and a modal, Craig-Bampton or Guyan basis; prints the
    /// reduced frequencies and the interfaces.
    Reduce(reduce::ReduceArgs),
    /// Print a commented example configuration (--example), or check a
    /// configuration file and print its effective settings.
    Config(config::ConfigArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(a) => info::run(a),
        Command::Assemble(a) => assemble::run(a),
        Command::Modes(a) => modes::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Export(a) => export::run(a),
        Command::Reduce(a) => reduce::run(a),
        Command::Config(a) => config::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
