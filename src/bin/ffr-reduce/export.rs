//! `ffr-reduce export`: a body file in another code's format.

use anyhow::Result;
use clap::{Args, ValueEnum};
use ffr_reduce::body::export::{self, ExportFormat, ExportOptions, OutputFrame};
use ffr_reduce::body::Body;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Format {
    /// SID_FEM standard input data (SIMPACK, MBSim).
    Sid,
    /// MBDyn modal element FEM file.
    Mbdyn,
    /// gmsh MSH 2.2 mesh with one view per mode (needs full modes).
    Msh,
    /// VTK XML unstructured grid with one vector per mode (needs full modes).
    Vtu,
    /// Header and all small invariants as JSON.
    Json,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Frame {
    /// Source mesh coordinates (metres): the export overlays the mesh.
    Mesh,
    /// The body frame of the reference condition.
    Body,
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Body file (.ffrb).
    pub body: PathBuf,
    /// Output format.
    #[arg(long = "to", value_name = "FORMAT")]
    pub format: Format,
    /// Output file (written atomically).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: PathBuf,
    /// Coordinates of msh / vtu exports.
    #[arg(long, value_enum, default_value = "mesh")]
    pub frame: Frame,
    /// mbdyn: write only the interface master nodes even if full modes are
    /// stored (by default every FE node is added with its lumped mass).
    #[arg(long)]
    pub interface_nodes_only: bool,
}

pub fn run(a: ExportArgs) -> Result<()> {
    let body = Body::load(&a.body)?;
    let format = match a.format {
        Format::Sid => ExportFormat::Sid,
        Format::Mbdyn => ExportFormat::Mbdyn,
        Format::Msh => ExportFormat::Msh,
        Format::Vtu => ExportFormat::Vtu,
        Format::Json => ExportFormat::Json,
    };
    let options = ExportOptions {
        frame: match a.frame {
            Frame::Mesh => OutputFrame::Mesh,
            Frame::Body => OutputFrame::Body,
        },
        interface_nodes_only: a.interface_nodes_only,
    };
    export::export(&body, format, &a.output, &options)?;
    Ok(())
}
