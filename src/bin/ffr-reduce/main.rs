//! `ffr-reduce`: command-line front end. Argument parsing, progress and
//! printing only; all numerics live in the library.

#[macro_use]
mod out;
mod args;
mod assemble;
mod body;
mod config;
mod export;
mod fmt;
mod info;
mod inspect;
mod memory;
mod modes;
mod progress;
mod reduce;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

/// Turn a finite-element mesh of an elastic part into a reduced
/// floating-frame-of-reference body file (.ffrb).
///
/// `ffr-reduce MESH [--config ffr.toml] [-o body.ffrb] [OPTIONS]` reads the
/// mesh, assembles, reduces, computes the inertia invariants and writes the
/// body file, then prints its summary and the time of each phase. The
/// subcommands run single stages or work on body files.
#[derive(Parser)]
#[command(
    name = "ffr-reduce",
    version,
    about,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    subcommand_value_name = "COMMAND",
    subcommand_help_heading = "Commands"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    body: body::BodyArgs,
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
    progress::start_clock();
    memory::keep_freed_memory();
    // `Cli::parse()` would also build the main command's arguments (with
    // its required MESH) for a subcommand: build only the ones given.
    let matches = Cli::command().get_matches();
    let command = if matches.subcommand().is_some() {
        Command::from_arg_matches(&matches)
    } else {
        match body::BodyArgs::from_arg_matches(&matches) {
            Ok(b) => return exit(body::run(b)),
            Err(e) => Err(e),
        }
    };
    let command = command.unwrap_or_else(|e| e.format(&mut Cli::command()).exit());
    let result = match command {
        Command::Info(a) => info::run(a),
        Command::Assemble(a) => assemble::run(a),
        Command::Modes(a) => modes::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Export(a) => export::run(a),
        Command::Reduce(a) => reduce::run(a),
        Command::Config(a) => config::run(a),
    };
    exit(result)
}

/// Exit status 0, or 1 with the error on stderr; a closed standard output
/// (`| head`) is a quiet success.
fn exit(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if out::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", out::error_message(&e));
            ExitCode::FAILURE
        }
    }
}
