//! Options shared by several commands: the mesh, its unit, materials.

use anyhow::{bail, Context, Result};
use clap::Args;
use ffr_reduce::fem::{Material, MaterialAssignment};
use ffr_reduce::mesh::{LengthUnit, Mesh};
use std::path::PathBuf;

/// The mesh to read.
#[derive(Args, Debug)]
pub struct MeshArgs {
    /// Gmsh mesh file (.msh, format 2.2 or 4.1, ASCII or binary).
    pub mesh: PathBuf,
    /// Length unit of the mesh coordinates: m, cm, mm or in. Everything is
    /// converted to SI (metres) when read.
    #[arg(long, value_name = "UNIT", default_value = "m")]
    pub length_unit: LengthUnit,
}

impl MeshArgs {
    /// Reads the mesh, scales it to metres and prints the reader's warnings.
    pub fn read(&self, quiet: bool) -> Result<Mesh> {
        let mut mesh = Mesh::read(&self.mesh)?;
        mesh.scale(self.length_unit.to_metres());
        if !quiet {
            for w in &mesh.warnings {
                eprintln!("warning: {}: {w}", self.mesh.display());
            }
        }
        Ok(mesh)
    }
}

/// Isotropic linear elastic materials.
#[derive(Args, Debug)]
pub struct MaterialArgs {
    /// Young's modulus E of the default material [Pa].
    #[arg(long, value_name = "PA", default_value_t = Material::STEEL.youngs_modulus)]
    pub youngs_modulus: f64,
    /// Poisson's ratio ν of the default material [-].
    #[arg(long, value_name = "NU", default_value_t = Material::STEEL.poisson_ratio)]
    pub poisson_ratio: f64,
    /// Density ρ of the default material [kg/m³].
    #[arg(long, value_name = "KG_M3", default_value_t = Material::STEEL.density)]
    pub density: f64,
    /// Material of one physical volume group, as GROUP=E,NU,RHO in Pa, -, kg/m³
    /// (e.g. `--material housing=70e9,0.33,2700`). Repeatable; elements of no
    /// listed group get the default material (steel unless changed above).
    #[arg(long, value_name = "GROUP=E,NU,RHO")]
    pub material: Vec<String>,
}

impl MaterialArgs {
    /// The material assignment these options describe.
    pub fn assignment(&self) -> Result<MaterialAssignment> {
        let default = Material::try_new(self.youngs_modulus, self.poisson_ratio, self.density)
            .context("in the default material (--youngs-modulus, --poisson-ratio, --density)")?;
        let mut groups = Vec::new();
        for spec in &self.material {
            let Some((name, values)) = spec.split_once('=') else {
                bail!("--material '{spec}': expected GROUP=E,NU,RHO");
            };
            let v: Vec<f64> = values
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .with_context(|| format!("--material '{spec}': E, NU and RHO must be numbers"))?;
            let [e, nu, rho] = v[..] else {
                bail!(
                    "--material '{spec}': expected three numbers E,NU,RHO, got {}",
                    v.len()
                );
            };
            let m =
                Material::try_new(e, nu, rho).with_context(|| format!("--material '{spec}'"))?;
            groups.push((name.trim().to_string(), m));
        }
        Ok(MaterialAssignment { default, groups })
    }
}
