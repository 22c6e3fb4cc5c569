//! The `[[body]]` tables: a flexible body from a body file or a rigid body
//! from its mass properties, modal adjustments and initial conditions.

use super::error::{Ctx, ScenarioError};
use super::raw::RawBody;
use super::values::{finite, orientation, vec3};
use crate::body::Body;
use crate::runtime::bodies::{BodyInit, SimBody};
use crate::runtime::kinematics::M3;
use crate::runtime::system::System;
use std::path::Path;

/// Reads `[[body]]` number `i`, adds it to `sys` and returns its initial
/// conditions; `base` resolves a relative body file, `loader` reads it.
pub(super) fn add_body(
    ctx: &Ctx,
    sys: &mut System,
    i: usize,
    b: &RawBody,
    base: &Path,
    loader: &mut dyn FnMut(&Path) -> Result<Body, String>,
) -> Result<BodyInit, ScenarioError> {
    let key = format!("body[{i}]");
    if b.name.is_empty() || b.name == "ground" {
        return Err(ctx.err(
            format!("{key}.name"),
            "expected a non-empty name other than \"ground\"",
        ));
    }
    if sys.body_index(&b.name).is_some() {
        return Err(ctx.err(
            format!("{key}.name"),
            format!("body \"{}\" is defined twice", b.name),
        ));
    }
    let rigid = b.mass.is_some() || b.center_of_mass.is_some() || b.inertia.is_some();
    let mut body = match (&b.file, rigid) {
        (Some(_), true) => return Err(ctx.err(&key, "expected either `file` (flexible body) or `mass`, `center_of_mass`, `inertia` (rigid body), not both")),
        (None, false) => return Err(ctx.err(&key, "expected `file = \"body.ffrb\"` (flexible body) or `mass`, `center_of_mass` and `inertia` (rigid body)")),
        (Some(f), false) => {
            let p = if f.is_absolute() { f.clone() } else { base.join(f) };
            let loaded = loader(&p).map_err(|e| ctx.err(format!("{key}.file"), format!("cannot load body file {}: {e}", p.display())))?;
            SimBody::flexible(&b.name, &loaded).map_err(|e| ctx.err(format!("{key}.file"), format!("invalid body {}: {e}", p.display())))?
        }
        (None, true) => rigid_body(ctx, &key, b)?,
    };
    if let Some(sc) = b.stiffness_scale {
        if !(sc > 0.0 && sc.is_finite()) {
            return Err(ctx.err(
                format!("{key}.stiffness_scale"),
                "expected a positive factor",
            ));
        }
        body.scale_stiffness(sc);
    }
    if let Some(z) = b.damping_ratio {
        if !(z >= 0.0 && z.is_finite()) {
            return Err(ctx.err(
                format!("{key}.damping_ratio"),
                "expected a non-negative modal damping ratio",
            ));
        }
        body.set_modal_damping(z);
    }
    match b.stiffening {
        Some(false) => body.disable_stiffening(),
        Some(true) if body.stiffening.is_none() => {
            return Err(ctx.err(
                format!("{key}.stiffening"),
                if body.nm() == 0 {
                    "a rigid body has no stiffening".to_string()
                } else {
                    format!(
                        "stiffening = true, but {}",
                        crate::runtime::bodies::NO_TENSORS
                    )
                },
            ))
        }
        _ => {}
    }
    let init = initial_conditions(ctx, &key, b, body.nm())?;
    sys.add_body(body);
    Ok(init)
}

/// A rigid body from `mass`, `center_of_mass` (default the frame origin)
/// and `inertia` about the centre of mass in body axes: `m > 0`, `J`
/// symmetric with principal moments `J_k ≥ 0` that obey the triangle
/// inequality `J_i + J_j ≥ J_k`.
fn rigid_body(ctx: &Ctx, key: &str, b: &RawBody) -> Result<SimBody, ScenarioError> {
    let m = b.mass.ok_or_else(|| {
        ctx.err(
            format!("{key}.mass"),
            "missing key `mass` [kg] of the rigid body",
        )
    })?;
    let inertia = b.inertia.ok_or_else(|| ctx.err(format!("{key}.inertia"), "missing key `inertia`: the 3×3 inertia tensor about the centre of mass in body axes [kg m²]"))?;
    let com = b.center_of_mass.unwrap_or([0.0; 3]);
    finite(ctx, &format!("{key}.inertia"), &inertia.concat())?;
    finite(ctx, &format!("{key}.center_of_mass"), &com)?;
    if !(m > 0.0 && m.is_finite()) {
        return Err(ctx.err(
            format!("{key}.mass"),
            format!("expected a positive mass, got {m}"),
        ));
    }
    let j = M3::from_fn(|r, c| inertia[r][c]);
    if (j - j.transpose()).norm() > 1e-9 * j.norm() {
        return Err(ctx.err(
            format!("{key}.inertia"),
            "expected a symmetric inertia tensor",
        ));
    }
    let ev = j.symmetric_eigenvalues();
    let (lo, hi) = (ev.min(), ev.max());
    if lo < -1e-12 * hi
        || ev[0] + ev[1] < ev[2] * (1.0 - 1e-9)
        || ev[1] + ev[2] < ev[0] * (1.0 - 1e-9)
        || ev[0] + ev[2] < ev[1] * (1.0 - 1e-9)
    {
        return Err(ctx.err(format!("{key}.inertia"), format!("expected a physical inertia tensor (principal moments ≥ 0 obeying the triangle inequality), got principal moments {:.4e}, {:.4e}, {:.4e}", ev[0], ev[1], ev[2])));
    }
    SimBody::rigid(&b.name, m, com, inertia).map_err(|e| ctx.err(key, e))
}

/// Frame position, orientation, velocity and angular velocity, and the
/// modal coordinates and velocities (none, or one per mode of the `nm`).
fn initial_conditions(
    ctx: &Ctx,
    key: &str,
    b: &RawBody,
    nm: usize,
) -> Result<BodyInit, ScenarioError> {
    for (name, v) in [
        ("modal_coordinates", &b.modal_coordinates),
        ("modal_velocities", &b.modal_velocities),
    ] {
        if !v.is_empty() && v.len() != nm {
            return Err(ctx.err(
                format!("{key}.{name}"),
                format!(
                    "expected {nm} values (the body has {nm} modes), got {}",
                    v.len()
                ),
            ));
        }
        finite(ctx, &format!("{key}.{name}"), v)?;
    }
    for (name, v) in [
        ("position", &b.position),
        ("velocity", &b.velocity),
        ("angular_velocity", &b.angular_velocity),
    ] {
        finite(ctx, &format!("{key}.{name}"), v)?;
    }
    Ok(BodyInit {
        position: vec3(b.position),
        orientation: orientation(ctx, &format!("{key}.orientation"), &b.orientation)?,
        velocity: vec3(b.velocity),
        angular_velocity: vec3(b.angular_velocity),
        modal: b.modal_coordinates.clone(),
        modal_velocity: b.modal_velocities.clone(),
    })
}
