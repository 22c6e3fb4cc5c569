//! `ffr-reduce inspect`: the summary of a body file.

use crate::fmt::{g, v3};
use anyhow::Result;
use clap::Args;
use ffr_reduce::body::{export::json, header, Body};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct InspectArgs {
    /// Body file (.ffrb).
    pub body: PathBuf,
    /// Print JSON (SI units) instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: InspectArgs) -> Result<()> {
    let body = Body::load(&a.body)?;
    if a.json {
        let mut v = json::summary(&body);
        v.as_object_mut()
            .expect("object")
            .insert("file".into(), a.body.display().to_string().into());
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print_table(&a, &body);
    }
    Ok(())
}

fn print_table(a: &InspectArgs, body: &Body) {
    let md = &body.metadata;
    let mp = body.invariants.mass_properties();
    println!("body file        {}", a.body.display());
    println!(
        "format           {} {} (written by ffr-reduce {})",
        header::FORMAT,
        header::FORMAT_VERSION,
        md.tool_version
    );
    println!(
        "mesh             {} (sha256 {})",
        md.mesh_name, md.mesh_sha256
    );
    println!(
        "body frame       origin {} m in mesh coordinates",
        v3(md.frame_origin, 9)
    );
    for (k, axis) in md.frame_axes.iter().enumerate() {
        println!("  axis {}         {}", ["x", "y", "z"][k], v3(*axis, 9));
    }
    println!("mass             {} kg", g(mp.mass, 9));
    println!(
        "centre of mass   {} m (body frame)",
        v3(mp.center_of_mass, 9)
    );
    println!("inertia tensor about the centre of mass, body axes [kg m^2]");
    for row in mp.inertia {
        println!(
            "  {:>16} {:>16} {:>16}",
            g(row[0], 9),
            g(row[1], 9),
            g(row[2], 9)
        );
    }
    println!("damping          {}", md.damping.describe());
    println!("modes            {}", body.mode_count());
    if body.mode_count() > 0 {
        println!("  {:>4} {:>16}  kind", "#", "frequency [Hz]");
        for (j, m) in md.modes.iter().enumerate() {
            println!(
                "  {:>4} {:>16}  {}",
                j + 1,
                g(m.frequency_hz, 9),
                header::mode_kind_label(&m.kind)
            );
        }
    }
    println!("interfaces       {}", body.interfaces.len());
    if !body.interfaces.is_empty() {
        println!(
            "  {:<24} {:<8} position [m] (body frame)",
            "name", "coupling"
        );
        for i in &body.interfaces {
            let c = format!("{:?}", i.coupling).to_uppercase();
            println!("  {:<24} {:<8} {}", i.name, c, v3(i.position, 9));
        }
    }
    match &body.full_modes {
        None => println!("full modes       not stored"),
        Some(f) => {
            let blocks: Vec<String> = f
                .elements
                .iter()
                .map(|s| format!("{} {}", s.len(), s.kind))
                .collect();
            println!(
                "full modes       {} nodes, elements: {}",
                f.node_count(),
                if blocks.is_empty() {
                    "none".into()
                } else {
                    blocks.join(", ")
                }
            );
        }
    }
}
