//! `ffr-reduce info`: what is in a mesh, and its rigid-body mass properties.

use crate::args::{MaterialArgs, MeshArgs};
use crate::fmt::{g, v3};
use anyhow::Result;
use clap::Args;
use ffr_reduce::fem::{self, MassProperties};
use ffr_reduce::mesh::{ElementKind, Mesh};
use serde_json::json;
use std::io::Write as _;

#[derive(Args, Debug)]
pub struct InfoArgs {
    #[command(flatten)]
    pub mesh: MeshArgs,
    #[command(flatten)]
    pub materials: MaterialArgs,
    /// Print JSON (SI units) instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: InfoArgs) -> Result<()> {
    let mesh = a.mesh.read(false)?;
    let materials = a.materials.assignment()?;
    let asm = fem::assemble(&mesh, &materials)?;
    let props = MassProperties::from_scalar_mass(&asm.scalar_mass, &mesh.nodes);
    let volume = asm.volume();
    if a.json {
        print_json(&a, &mesh, volume, &props, &materials)?;
    } else {
        print_table(&a, &mesh, volume, &props)?;
    }
    Ok(())
}

fn element_counts(mesh: &Mesh) -> Vec<(ElementKind, usize)> {
    mesh.blocks.iter().map(|b| (b.kind, b.len())).collect()
}

fn print_json(
    a: &InfoArgs,
    mesh: &Mesh,
    volume: f64,
    p: &MassProperties,
    m: &fem::MaterialAssignment,
) -> std::io::Result<()> {
    let mut o = crate::out::stdout();
    let (lo, hi) = mesh.bounding_box();
    let elements: serde_json::Map<String, serde_json::Value> = element_counts(mesh)
        .into_iter()
        .map(|(k, n)| (k.name().to_string(), json!(n)))
        .collect();
    let groups: Vec<_> = mesh
        .groups
        .iter()
        .map(|g| json!({"dim": g.dim, "tag": g.tag, "name": g.name, "elements": g.element_count, "nodes": g.nodes.len()}))
        .collect();
    let material = |mat: &fem::Material| json!({"E": mat.youngs_modulus, "nu": mat.poisson_ratio, "rho": mat.density});
    let mut materials = vec![json!({"group": null, "material": material(&m.default)})];
    materials.extend(
        m.groups
            .iter()
            .map(|(g, mat)| json!({"group": g, "material": material(mat)})),
    );
    let out = json!({
        "file": a.mesh.mesh.display().to_string(),
        "length_unit": a.mesh.length_unit.symbol(),
        "nodes": mesh.nodes.len(),
        "dropped_nodes": mesh.dropped_nodes,
        "elements": elements,
        "groups": groups,
        "bounding_box": {"min": lo, "max": hi},
        "volume": volume,
        "mass": p.mass,
        "center_of_mass": p.center_of_mass,
        "inertia": p.inertia,
        "materials": materials,
        "warnings": mesh.warnings,
    });
    writeln!(
        o,
        "{}",
        serde_json::to_string_pretty(&out).expect("JSON of plain values")
    )?;
    Ok(())
}

fn print_table(a: &InfoArgs, mesh: &Mesh, volume: f64, p: &MassProperties) -> std::io::Result<()> {
    let mut o = crate::out::stdout();
    let (lo, hi) = mesh.bounding_box();
    writeln!(o, "mesh             {}", a.mesh.mesh.display())?;
    write!(o, "nodes            {}", mesh.nodes.len())?;
    if mesh.dropped_nodes > 0 {
        write!(o, " ({} unused nodes dropped)", mesh.dropped_nodes)?;
    }
    writeln!(o)?;
    let counts: Vec<String> = element_counts(mesh)
        .iter()
        .map(|(k, n)| format!("{n} {k}"))
        .collect();
    writeln!(
        o,
        "elements         {} ({})",
        mesh.element_count(),
        counts.join(", ")
    )?;
    writeln!(o, "DOF              {}", 3 * mesh.nodes.len())?;
    if !mesh.groups.is_empty() {
        writeln!(o, "physical groups")?;
        writeln!(
            o,
            "  {:>3} {:>6}  {:<24} {:>9} {:>9}",
            "dim", "tag", "name", "elements", "nodes"
        )?;
        for g in &mesh.groups {
            writeln!(
                o,
                "  {:>3} {:>6}  {:<24} {:>9} {:>9}",
                g.dim,
                g.tag,
                g.name,
                g.element_count,
                g.nodes.len()
            )?;
        }
    }
    writeln!(o, "bounding box     {} .. {} m", v3(lo, 6), v3(hi, 6))?;
    writeln!(o, "volume           {} m^3", g(volume, 9))?;
    writeln!(o, "mass             {} kg", g(p.mass, 9))?;
    writeln!(o, "centre of mass   {} m", v3(p.center_of_mass, 9))?;
    writeln!(
        o,
        "inertia tensor about the centre of mass, global axes [kg m^2]"
    )?;
    for row in p.inertia {
        writeln!(
            o,
            "  {:>16} {:>16} {:>16}",
            g(row[0], 9),
            g(row[1], 9),
            g(row[2], 9)
        )?;
    }
    Ok(())
}
