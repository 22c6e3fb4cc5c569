//! `ffr-reduce inspect`: the summary of a body file, after every check of
//! `Body::load` (content digests included). [`print_summary`] and
//! [`json_summary`] are shared with the main command, which prints the same
//! summary of the body it wrote.

use crate::fmt::{g, v3};
use anyhow::Result;
use clap::Args;
use ffr_reduce::body::{
    export::json, header, Body, FileInfo, HashAlgorithm, Integrity, LoadCase, LoadOptions,
};
use serde_json::{json, Value};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub struct InspectArgs {
    /// Body file (.ffrb).
    pub body: PathBuf,
    /// Print JSON (SI units) instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: InspectArgs) -> Result<()> {
    let (body, info) = Body::load_with(&a.body, LoadOptions::default())?;
    let status = FileStatus::loaded(info);
    let mut o = crate::out::stdout();
    if a.json {
        let v = json_summary(&a.body, &body, &status);
        writeln!(o, "{}", serde_json::to_string_pretty(&v)?)?;
    } else {
        print_summary(&mut o, &a.body, &body, &status)?;
    }
    o.flush()?;
    Ok(())
}

/// A body file's format version and content-hash status, as the summary
/// shows them.
pub struct FileStatus {
    pub format_version: u64,
    /// The hash algorithm; `None`: the file carries no content hash.
    pub algorithm: Option<&'static str>,
    /// `verified`, `not checked`, `written` (by this process) or `absent`.
    pub status: &'static str,
}

impl FileStatus {
    /// What loading found.
    pub fn loaded(info: FileInfo) -> FileStatus {
        let status = match info.integrity {
            Integrity::Verified(_) => "verified",
            Integrity::NotChecked(_) => "not checked",
            Integrity::Absent => "absent",
        };
        FileStatus {
            format_version: info.format_version,
            algorithm: info.integrity.algorithm().map(HashAlgorithm::name),
            status,
        }
    }

    /// A file this process has just written.
    pub fn written() -> FileStatus {
        FileStatus {
            format_version: header::FORMAT_VERSION,
            algorithm: Some(HashAlgorithm::WRITTEN.name()),
            status: "written",
        }
    }

    /// The `content hash` line of the table.
    fn describe(&self) -> String {
        match self.algorithm {
            Some(a) => format!(
                "{a} ({}: every tensor and the header document)",
                self.status
            ),
            None => format!(
                "none (format version {} files carry no content hash: the data cannot be checked)",
                self.format_version
            ),
        }
    }
}

/// The JSON summary of `body` (`json::summary`) with its `file` path, the
/// file's `format_version` and `content_hash` (`{"algorithm": name or null,
/// "status": ...}`, see [`FileStatus`]).
pub fn json_summary(file: &Path, body: &Body, status: &FileStatus) -> Value {
    let mut v = json::summary(body);
    let o = v.as_object_mut().expect("object");
    o.insert("file".into(), file.display().to_string().into());
    o.insert("format_version".into(), json!(status.format_version));
    o.insert(
        "content_hash".into(),
        json!({"algorithm": status.algorithm, "status": status.status}),
    );
    v
}

/// The `stiffening` line of the table: `none`, or the number of load cases
/// and how they split (`24 load cases (12 inertial, 2 interfaces × 6)`).
fn describe_stiffening(body: &Body) -> String {
    let Some(s) = &body.stiffening else {
        return "none".into();
    };
    let mut per_interface: Vec<(&str, usize)> = Vec::new();
    for c in &s.cases {
        if let LoadCase::Interface { interface, .. } = &c.load {
            match per_interface.iter_mut().find(|(n, _)| n == interface) {
                Some((_, k)) => *k += 1,
                None => per_interface.push((interface, 1)),
            }
        }
    }
    let on_interfaces: usize = per_interface.iter().map(|p| p.1).sum();
    let inertial = s.len() - on_interfaces;
    let plural = |n: usize, word: &str| format!("{n} {word}{}", if n == 1 { "" } else { "s" });
    let split = match per_interface.first() {
        None => format!("{inertial} inertial"),
        Some(&(_, k)) if per_interface.iter().all(|p| p.1 == k) => format!(
            "{inertial} inertial, {} × {k}",
            plural(per_interface.len(), "interface")
        ),
        Some(_) => format!(
            "{inertial} inertial, {on_interfaces} on {}",
            plural(per_interface.len(), "interface")
        ),
    };
    format!("{} ({split})", plural(s.len(), "load case"))
}

/// The table: header, content hash, body frame, mass properties, damping,
/// mode table, interfaces, full modes, stiffening.
pub fn print_summary(
    o: &mut dyn Write,
    file: &Path,
    body: &Body,
    status: &FileStatus,
) -> io::Result<()> {
    let md = &body.metadata;
    let mp = body.invariants.mass_properties();
    writeln!(o, "body file        {}", file.display())?;
    writeln!(
        o,
        "format           {} {} (written by ffr-reduce {})",
        header::FORMAT,
        status.format_version,
        md.tool_version
    )?;
    writeln!(o, "content hash     {}", status.describe())?;
    writeln!(
        o,
        "mesh             {} (sha256 {})",
        md.mesh_name, md.mesh_sha256
    )?;
    writeln!(
        o,
        "body frame       origin {} m in mesh coordinates",
        v3(md.frame_origin, 9)
    )?;
    for (k, axis) in md.frame_axes.iter().enumerate() {
        writeln!(o, "  axis {}         {}", ["x", "y", "z"][k], v3(*axis, 9))?;
    }
    writeln!(o, "mass             {} kg", g(mp.mass, 9))?;
    writeln!(
        o,
        "centre of mass   {} m (body frame)",
        v3(mp.center_of_mass, 9)
    )?;
    writeln!(
        o,
        "inertia tensor about the centre of mass, body axes [kg m^2]"
    )?;
    for row in mp.inertia {
        writeln!(
            o,
            "  {:>16} {:>16} {:>16}",
            g(row[0], 9),
            g(row[1], 9),
            g(row[2], 9)
        )?;
    }
    writeln!(o, "damping          {}", md.damping.describe())?;
    writeln!(o, "modes            {}", body.mode_count())?;
    if body.mode_count() > 0 {
        writeln!(o, "  {:>4} {:>16}  kind", "#", "frequency [Hz]")?;
        for (j, m) in md.modes.iter().enumerate() {
            writeln!(
                o,
                "  {:>4} {:>16}  {}",
                j + 1,
                g(m.frequency_hz, 9),
                header::mode_kind_label(&m.kind)
            )?;
        }
    }
    writeln!(o, "interfaces       {}", body.interfaces.len())?;
    if !body.interfaces.is_empty() {
        writeln!(
            o,
            "  {:<24} {:<8} position [m] (body frame)",
            "name", "coupling"
        )?;
        for i in &body.interfaces {
            let c = format!("{:?}", i.coupling).to_uppercase();
            writeln!(o, "  {:<24} {:<8} {}", i.name, c, v3(i.position, 9))?;
        }
    }
    match &body.full_modes {
        None => writeln!(o, "full modes       not stored")?,
        Some(f) => {
            let blocks: Vec<String> = f
                .elements
                .iter()
                .map(|s| format!("{} {}", s.len(), s.kind))
                .collect();
            writeln!(
                o,
                "full modes       {} nodes, elements: {}",
                f.node_count(),
                if blocks.is_empty() {
                    "none".into()
                } else {
                    blocks.join(", ")
                }
            )?
        }
    }
    writeln!(o, "stiffening       {}", describe_stiffening(body))
}
