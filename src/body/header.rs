//! The JSON document of a body file (`__metadata__["ffrb"]`): everything
//! that is not a tensor. See [`super::file`] for the whole layout.

use super::damping::Damping;
use super::types::{Body, BodyMetadata, LoadCase};
use crate::mesh::ElementKind;
use crate::reduce::{Coupling, ModeInfo, ModeKind};
use serde_json::{json, Map, Value};

/// Format name in the header.
pub const FORMAT: &str = "ffrb";
/// The format version this build writes and the newest it reads: 3 (the
/// geometric stiffness of the unit load cases, `stiffening/<case>`);
/// version-2 files (content digests, [`super::integrity`], no stiffening)
/// and version-1 files (neither) are still read, without stiffening.
pub const FORMAT_VERSION: u64 = 3;

/// First format version that can hold `stiffening/` tensors.
pub const STIFFENING_VERSION: u64 = 3;

/// The header fields that describe tensors (shapes are checked against them).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Layout {
    pub mode_count: usize,
    /// Interface names and couplings, in order.
    pub interfaces: Vec<(String, Coupling)>,
    /// `None` without full modes; else the node count and element blocks.
    pub full: Option<FullLayout>,
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FullLayout {
    pub node_count: usize,
    pub blocks: Vec<(ElementKind, usize)>,
}

pub(crate) fn coupling_name(c: Coupling) -> &'static str {
    match c {
        Coupling::Rbe2 => "rbe2",
        Coupling::Rbe3 => "rbe3",
    }
}

/// `{"frequency_hz": f, "kind": "elastic" | "constraint" | "fixed_interface", ...}`.
pub(crate) fn mode_json(mode: &ModeInfo) -> Value {
    let mut v = json!({"frequency_hz": mode.frequency_hz});
    let o = v.as_object_mut().expect("object");
    match &mode.kind {
        ModeKind::Elastic => {
            o.insert("kind".into(), json!("elastic"));
        }
        ModeKind::Constraint { interface, dof } => {
            o.insert("kind".into(), json!("constraint"));
            o.insert("interface".into(), json!(interface));
            o.insert("dof".into(), json!(dof));
        }
        ModeKind::FixedInterface => {
            o.insert("kind".into(), json!("fixed_interface"));
        }
    }
    v
}

/// Short description of a mode kind for tables (`elastic`, `constraint a.rx`).
pub fn mode_kind_label(kind: &ModeKind) -> String {
    match kind {
        ModeKind::Elastic => "elastic".into(),
        ModeKind::FixedInterface => "fixed-interface".into(),
        ModeKind::Constraint { interface, dof } => {
            let d = ["x", "y", "z", "rx", "ry", "rz"]
                .get(*dof)
                .copied()
                .unwrap_or("?");
            format!("constraint {interface}.{d}")
        }
    }
}

/// The header document of `body`.
pub(crate) fn document(body: &Body) -> Value {
    let md = &body.metadata;
    let full = body.full_modes.as_ref().map(|f| {
        let blocks: Vec<Value> = f
            .elements
            .iter()
            .map(|s| json!({"kind": s.kind.name(), "gmsh_type": s.kind.gmsh_type(), "count": s.len()}))
            .collect();
        json!({"node_count": f.node_count(), "element_blocks": blocks})
    });
    json!({
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "units": {"length": "m", "mass": "kg", "time": "s", "angle": "rad", "frequency": "Hz"},
        "tool": {"name": "ffr-reduce", "version": md.tool_version},
        "mesh": {"name": md.mesh_name, "sha256": md.mesh_sha256},
        "config": md.config,
        "frame": {"origin": md.frame_origin, "axes": md.frame_axes},
        "damping": md.damping.to_json(),
        "mode_count": body.mode_count(),
        "modes": md.modes.iter().map(mode_json).collect::<Vec<_>>(),
        "interfaces": body.interfaces.iter()
            .map(|i| json!({"name": i.name, "coupling": coupling_name(i.coupling)}))
            .collect::<Vec<_>>(),
        "full_modes": full,
        "stiffening": body.stiffening.as_ref().map(|s| {
            s.cases.iter().map(|c| c.load.name()).collect::<Vec<_>>()
        }),
    })
}

/// The stiffening cases of a format-3 header document: `None` for `null`,
/// else the cases in stored order (names parsed by
/// [`LoadCase::from_name`], each listed once).
pub(crate) fn stiffening_cases(doc: &Value) -> Result<Option<Vec<LoadCase>>, String> {
    let list = match doc.get("stiffening") {
        None => return Err("header has no 'stiffening' (null or a list of load cases)".into()),
        Some(Value::Null) => return Ok(None),
        Some(Value::Array(a)) => a,
        Some(_) => return Err("header 'stiffening' is neither null nor a list".into()),
    };
    let mut cases = Vec::with_capacity(list.len());
    for (k, v) in list.iter().enumerate() {
        let name = v
            .as_str()
            .ok_or_else(|| format!("stiffening case {} of the header is not a string", k + 1))?;
        let case = LoadCase::from_name(name).ok_or_else(|| {
            format!(
                "the header's stiffening case '{name}' is not a load case name (expected \
                 acceleration_x|y|z, angular_acceleration_x|y|z, omega_ij with i ≤ j, or \
                 interfaces/<interface>/force_x|y|z or moment_x|y|z)"
            )
        })?;
        if cases.contains(&case) {
            return Err(format!("the header lists stiffening case '{name}' twice"));
        }
        cases.push(case);
    }
    Ok(Some(cases))
}

fn field<'a>(o: &'a Map<String, Value>, key: &str) -> Result<&'a Value, String> {
    o.get(key).ok_or_else(|| format!("header has no '{key}'"))
}

fn string(v: &Value, what: &str) -> Result<String, String> {
    v.as_str()
        .map(str::to_string)
        .ok_or_else(|| format!("{what} is not a string"))
}

fn count(v: &Value, what: &str) -> Result<usize, String> {
    v.as_u64()
        .and_then(|x| usize::try_from(x).ok())
        .ok_or_else(|| format!("{what} is not a non-negative integer"))
}

fn vec3(v: &Value, what: &str) -> Result<[f64; 3], String> {
    let a = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| format!("{what} is not a 3-vector"))?;
    let mut out = [0.0; 3];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x
            .as_f64()
            .ok_or_else(|| format!("{what} holds a non-number"))?;
    }
    Ok(out)
}

fn mode_info(v: &Value, i: usize) -> Result<ModeInfo, String> {
    let what = format!("mode {}", i + 1);
    let o = v
        .as_object()
        .ok_or_else(|| format!("{what} is not an object"))?;
    let frequency_hz = o
        .get("frequency_hz")
        .and_then(Value::as_f64)
        .ok_or_else(|| format!("{what} has no frequency"))?;
    let kind = match o.get("kind").and_then(Value::as_str) {
        Some("elastic") => ModeKind::Elastic,
        Some("fixed_interface") => ModeKind::FixedInterface,
        Some("constraint") => ModeKind::Constraint {
            interface: string(field(o, "interface")?, &format!("{what} interface"))?,
            dof: count(field(o, "dof")?, &format!("{what} dof")).and_then(|d| {
                if d < 6 {
                    Ok(d)
                } else {
                    Err(format!("{what} dof {d} is not in 0..6"))
                }
            })?,
        },
        other => return Err(format!("{what} has unknown kind {other:?}")),
    };
    Ok(ModeInfo { frequency_hz, kind })
}

/// Parses the header document into the metadata and the tensor layout.
pub(crate) fn parse(doc: &Value) -> Result<(BodyMetadata, Layout), String> {
    let o = doc
        .as_object()
        .ok_or("the ffrb header is not a JSON object")?;
    let tool = field(o, "tool")?
        .as_object()
        .ok_or("'tool' is not an object")?;
    let mesh = field(o, "mesh")?
        .as_object()
        .ok_or("'mesh' is not an object")?;
    let frame = field(o, "frame")?
        .as_object()
        .ok_or("'frame' is not an object")?;
    let axes_v = field(frame, "axes")?
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or("frame axes are not 3 × 3")?;
    let mut frame_axes = [[0.0; 3]; 3];
    for (row, v) in frame_axes.iter_mut().zip(axes_v) {
        *row = vec3(v, "a frame axis")?;
    }
    let mode_count = count(field(o, "mode_count")?, "mode_count")?;
    let modes_v = field(o, "modes")?
        .as_array()
        .ok_or("'modes' is not an array")?;
    if modes_v.len() != mode_count {
        return Err(format!(
            "the mode table has {} entries, mode_count is {mode_count}",
            modes_v.len()
        ));
    }
    let modes = modes_v
        .iter()
        .enumerate()
        .map(|(i, v)| mode_info(v, i))
        .collect::<Result<Vec<_>, _>>()?;
    let mut interfaces = Vec::new();
    for (i, v) in field(o, "interfaces")?
        .as_array()
        .ok_or("'interfaces' is not an array")?
        .iter()
        .enumerate()
    {
        let io = v
            .as_object()
            .ok_or_else(|| format!("interface {} is not an object", i + 1))?;
        let name = string(field(io, "name")?, "an interface name")?;
        let coupling = match io.get("coupling").and_then(Value::as_str) {
            Some("rbe2") => Coupling::Rbe2,
            Some("rbe3") => Coupling::Rbe3,
            other => return Err(format!("interface '{name}' has unknown coupling {other:?}")),
        };
        if interfaces.iter().any(|(n, _)| *n == name) {
            return Err(format!("interface '{name}' is listed twice"));
        }
        interfaces.push((name, coupling));
    }
    let full = match field(o, "full_modes")? {
        Value::Null => None,
        v => {
            let fo = v.as_object().ok_or("'full_modes' is not an object")?;
            let node_count = count(field(fo, "node_count")?, "full_modes.node_count")?;
            let mut blocks = Vec::new();
            for b in field(fo, "element_blocks")?
                .as_array()
                .ok_or("element_blocks is not an array")?
            {
                let bo = b.as_object().ok_or("an element block is not an object")?;
                let t = bo
                    .get("gmsh_type")
                    .and_then(Value::as_i64)
                    .ok_or("an element block has no gmsh_type")?;
                let kind = i32::try_from(t)
                    .ok()
                    .and_then(ElementKind::from_gmsh_type)
                    .ok_or_else(|| format!("unsupported gmsh element type {t}"))?;
                if blocks.iter().any(|(k, _)| *k == kind) {
                    return Err(format!("element kind {kind} is listed twice"));
                }
                blocks.push((kind, count(field(bo, "count")?, "an element count")?));
            }
            Some(FullLayout { node_count, blocks })
        }
    };
    let damping = Damping::from_json(field(o, "damping")?)?;
    let metadata = BodyMetadata {
        tool_version: string(field(tool, "version")?, "tool.version")?,
        mesh_name: string(field(mesh, "name")?, "mesh.name")?,
        mesh_sha256: string(field(mesh, "sha256")?, "mesh.sha256")?,
        config: o.get("config").cloned().unwrap_or(Value::Null),
        frame_origin: vec3(field(frame, "origin")?, "frame origin")?,
        frame_axes,
        modes,
        damping,
    };
    Ok((
        metadata,
        Layout {
            mode_count,
            interfaces,
            full,
        },
    ))
}
