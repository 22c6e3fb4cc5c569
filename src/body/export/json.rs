//! JSON views of a body: the `inspect --json` summary and the `json` export
//! (the header and every small invariant, for scripting).
//!
//! Matrices are lists of rows; `S_kl` is `[k][l]` → m × m, `I_kl` `[k][l]` →
//! m values (k, l = 0, 1, 2 for x̄, ȳ, z̄). `stiffening` is `null` or the
//! load-case names in stored order (summary), or (export) a list of
//! `{"case": name, "K_G": m × m}`.

use super::super::header::{self, coupling_name};
use super::super::types::{Body, Stiffening};
use faer::Mat;
use serde_json::{json, Value};

/// A matrix as a list of rows.
pub fn matrix(a: &Mat<f64>) -> Value {
    Value::Array(
        (0..a.nrows())
            .map(|i| json!((0..a.ncols()).map(|j| a[(i, j)]).collect::<Vec<_>>()))
            .collect(),
    )
}

/// The load-case names of `s` in stored order.
pub fn stiffening_names(s: &Stiffening) -> Vec<String> {
    s.cases.iter().map(|c| c.load.name()).collect()
}

/// The summary printed by `ffr-reduce inspect --json`: header, mass
/// properties, mode table, interfaces and stiffening cases (no matrices).
pub fn summary(body: &Body) -> Value {
    let mp = body.invariants.mass_properties();
    let md = &body.metadata;
    let modes: Vec<Value> = md
        .modes
        .iter()
        .enumerate()
        .map(|(j, m)| {
            let mut v = header::mode_json(m);
            v.as_object_mut()
                .expect("object")
                .insert("index".into(), json!(j + 1));
            v
        })
        .collect();
    let interfaces: Vec<Value> = body
        .interfaces
        .iter()
        .map(|i| json!({"name": i.name, "coupling": coupling_name(i.coupling), "position": i.position}))
        .collect();
    let full = body.full_modes.as_ref().map(|f| {
        json!({
            "node_count": f.node_count(),
            "element_blocks": f.elements.iter().map(|s| json!({"kind": s.kind.name(), "count": s.len()})).collect::<Vec<_>>(),
        })
    });
    json!({
        "format": header::FORMAT,
        "format_version": header::FORMAT_VERSION,
        "tool_version": md.tool_version,
        "mesh": {"name": md.mesh_name, "sha256": md.mesh_sha256},
        "units": {"length": "m", "mass": "kg", "time": "s", "angle": "rad", "frequency": "Hz"},
        "frame": {"origin": md.frame_origin, "axes": md.frame_axes},
        "mass": mp.mass,
        "center_of_mass": mp.center_of_mass,
        "inertia": mp.inertia,
        "mode_count": body.mode_count(),
        "modes": modes,
        "damping": md.damping.to_json(),
        "interfaces": interfaces,
        "full_modes": full,
        "stiffening": body.stiffening.as_ref().map(stiffening_names),
    })
}

/// The `json` export: the header document, the mass properties, every
/// invariant except the full mode shapes, and the stiffening matrices.
pub fn document(body: &Body) -> Value {
    let inv = &body.invariants;
    let mp = inv.mass_properties();
    let m = inv.mode_count();
    let s_kl: Vec<Value> = (0..3)
        .map(|k| Value::Array((0..3).map(|l| matrix(&inv.s_kl[3 * k + l])).collect()))
        .collect();
    let i_kl: Vec<Value> = (0..3)
        .map(|k| json!((0..3).map(|l| inv.i_kl(k, l).to_vec()).collect::<Vec<_>>()))
        .collect();
    let interfaces: Vec<Value> = body
        .interfaces
        .iter()
        .map(|i| {
            json!({
                "name": i.name,
                "coupling": coupling_name(i.coupling),
                "position": i.position,
                "translation": matrix(&i.translation),
                "rotation": matrix(&i.rotation),
            })
        })
        .collect();
    let mut doc = header::document(body);
    let o = doc.as_object_mut().expect("object");
    o.insert("interfaces".into(), Value::Array(interfaces));
    o.insert(
        "invariants".into(),
        json!({
            "mass": inv.mass,
            "first_moment": inv.first_moment,
            "second_moment": inv.second_moment,
            "center_of_mass": mp.center_of_mass,
            "inertia_about_center_of_mass": mp.inertia,
            "inertia_about_origin": inv.inertia_about_origin(),
            "S_bar": matrix(&inv.s_bar),
            "I_kl": i_kl,
            "S_kl": s_kl,
            "m_ff": matrix(&inv.m_ff),
            "K_ff": matrix(&inv.k_ff),
            "D_ff": matrix(&inv.d_ff),
        }),
    );
    o.insert("mode_count".into(), json!(m));
    let stiffening = body.stiffening.as_ref().map(|s| {
        s.cases
            .iter()
            .map(|c| json!({"case": c.load.name(), "K_G": matrix(&c.matrix)}))
            .collect::<Vec<_>>()
    });
    o.insert("stiffening".into(), json!(stiffening));
    doc
}
