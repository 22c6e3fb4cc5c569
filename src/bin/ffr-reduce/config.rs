//! `ffr-reduce config`: the commented example, or a file's effective
//! configuration (checked against a mesh when given).

use anyhow::{bail, Result};
use clap::Args;
use ffr_reduce::config::Config;
use ffr_reduce::mesh::Mesh;
use std::io::Write as _;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ConfigArgs {
    /// Print a commented example configuration.
    #[arg(long)]
    pub example: bool,
    /// A configuration file to check; prints its effective configuration
    /// (every default filled in) as JSON.
    #[arg(conflicts_with = "example")]
    pub file: Option<PathBuf>,
    /// Also check the group names against this mesh.
    #[arg(long, value_name = "MESH", requires = "file")]
    pub mesh: Option<PathBuf>,
}

pub fn run(a: ConfigArgs) -> Result<()> {
    let mut o = crate::out::stdout();
    if a.example {
        write!(o, "{}", Config::example())?;
        return Ok(());
    }
    let Some(file) = a.file else {
        bail!("give --example, or a configuration FILE to check")
    };
    let config = Config::load(&file)?;
    if let Some(m) = &a.mesh {
        let mut mesh = Mesh::read(m)?;
        mesh.scale(config.length_unit.to_metres());
        config.check_mesh(&mesh)?;
    }
    writeln!(o, "{}", serde_json::to_string_pretty(&config.to_json())?)?;
    Ok(())
}
