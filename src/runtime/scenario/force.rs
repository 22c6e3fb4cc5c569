//! The `[[force]]` tables: point forces and torques (constant, scaled by a
//! time function, or tabulated) and spring-dampers between two markers.

use super::error::{Ctx, ScenarioError};
use super::raw::{RawForce, RawForceType, RawFrame};
use super::values::{finite, marker, time_fn, vec3};
use crate::runtime::forces::Force;
use crate::runtime::kinematics::{M3, V3};
use crate::runtime::system::System;
use crate::runtime::timefn::{TimeFn, VecFn};

/// Reads `[[force]]` number `i` and adds it to `sys`; its markers are
/// placed at the initial positions `q`.
pub(super) fn add_force(
    ctx: &Ctx,
    sys: &mut System,
    q: &[f64],
    i: usize,
    f: &RawForce,
) -> Result<(), ScenarioError> {
    let key = format!("force[{i}]");
    let name = f.name.clone().unwrap_or_else(|| format!("force{i}"));
    let force = match f.kind {
        RawForceType::Point => point(ctx, sys, q, &key, name, f)?,
        RawForceType::SpringDamper => spring_damper(ctx, sys, q, &key, name, f)?,
    };
    sys.add_force(force).map_err(|e| ctx.err(&key, e))
}

/// An error at the first of `keys` that is present: it does not apply to
/// a force of type `what`.
fn forbid(ctx: &Ctx, key: &str, keys: &[(bool, &str)], what: &str) -> Result<(), ScenarioError> {
    for &(present, k) in keys {
        if present {
            return Err(ctx.err(
                format!("{key}.{k}"),
                format!("`{k}` does not apply to a {what} force"),
            ));
        }
    }
    Ok(())
}

/// A force and / or torque at a marker of a body, in global axes or
/// (`frame = "body"`) following the body.
fn point(
    ctx: &Ctx,
    sys: &System,
    q: &[f64],
    key: &str,
    name: String,
    f: &RawForce,
) -> Result<Force, ScenarioError> {
    forbid(
        ctx,
        key,
        &[
            (f.a.is_some(), "a"),
            (f.b.is_some(), "b"),
            (f.stiffness.is_some(), "stiffness"),
            (f.damping.is_some(), "damping"),
            (f.length.is_some(), "length"),
        ],
        "point",
    )?;
    let at = f.at.as_ref().ok_or_else(|| {
        ctx.err(
            format!("{key}.at"),
            "missing key `at = { body = \"...\", interface = \"...\" }` (or `point = [x, y, z]`)",
        )
    })?;
    let m = marker(ctx, sys, q, &format!("{key}.at"), at, &M3::identity(), None)?;
    if m.body.is_none() {
        return Err(ctx.err(
            format!("{key}.at.body"),
            "a point force acts on a body, not on the ground",
        ));
    }
    let scale = f
        .scale
        .as_ref()
        .map(|s| time_fn(ctx, &format!("{key}.scale"), s))
        .transpose()?;
    let force = vector_fn(ctx, key, "force", f.force, &f.force_table, &scale)?;
    let torque = vector_fn(ctx, key, "torque", f.torque, &f.torque_table, &scale)?;
    if force.is_none() && torque.is_none() {
        return Err(ctx.err(
            key,
            "expected `force`, `force_table`, `torque` or `torque_table`",
        ));
    }
    let follower = f.frame.unwrap_or_default() == RawFrame::Body;
    Ok(Force::Point {
        name,
        marker: m,
        force,
        torque,
        follower,
    })
}

/// The vector `k` (`force` or `torque`) of a point force: a constant
/// vector times `scale(t)` (default 1), or a table `k_table` of rows
/// `[t, x, y, z]` (which takes no `scale`); `None` when neither is given.
fn vector_fn(
    ctx: &Ctx,
    key: &str,
    k: &str,
    v: Option<[f64; 3]>,
    table: &Option<Vec<[f64; 4]>>,
    scale: &Option<TimeFn>,
) -> Result<Option<VecFn>, ScenarioError> {
    match (v, table) {
        (Some(_), Some(_)) => Err(ctx.err(
            format!("{key}.{k}"),
            format!("expected either `{k}` or `{k}_table`, not both"),
        )),
        (Some(v), None) => {
            finite(ctx, &format!("{key}.{k}"), &v)?;
            Ok(Some(VecFn::Scaled(
                vec3(v),
                scale.clone().unwrap_or(TimeFn::Constant(1.0)),
            )))
        }
        (None, Some(t)) => {
            if scale.is_some() {
                return Err(ctx.err(
                    format!("{key}.scale"),
                    format!("`scale` applies to `{k}`, not to `{k}_table`"),
                ));
            }
            let vf = VecFn::Table(
                t.iter()
                    .map(|r| (r[0], V3::new(r[1], r[2], r[3])))
                    .collect(),
            );
            vf.validate()
                .map_err(|e| ctx.err(format!("{key}.{k}_table"), e))?;
            Ok(Some(vf))
        }
        (None, None) => Ok(None),
    }
}

/// A linear spring-damper between markers `a` and `b`: stiffness `k`,
/// damping `c` and free length `l0` (default: the initial distance), each
/// finite and non-negative.
fn spring_damper(
    ctx: &Ctx,
    sys: &System,
    q: &[f64],
    key: &str,
    name: String,
    f: &RawForce,
) -> Result<Force, ScenarioError> {
    forbid(
        ctx,
        key,
        &[
            (f.at.is_some(), "at"),
            (f.force.is_some(), "force"),
            (f.torque.is_some(), "torque"),
            (f.force_table.is_some(), "force_table"),
            (f.torque_table.is_some(), "torque_table"),
            (f.scale.is_some(), "scale"),
            (f.frame.is_some(), "frame"),
        ],
        "spring_damper",
    )?;
    let zeros = vec![0.0; q.len()];
    let ra = f.a.as_ref().ok_or_else(|| {
        ctx.err(
            format!("{key}.a"),
            "missing key `a = { body = \"...\", ... }` (first end)",
        )
    })?;
    let a = marker(ctx, sys, q, &format!("{key}.a"), ra, &M3::identity(), None)?;
    let pa = sys.marker(&a, q, &zeros).p;
    let rb = f.b.as_ref().ok_or_else(|| {
        ctx.err(
            format!("{key}.b"),
            "missing key `b = { body = \"...\", ... }` or `b = { point = [x, y, z] }` (second end)",
        )
    })?;
    let b = marker(ctx, sys, q, &format!("{key}.b"), rb, &M3::identity(), None)?;
    let pb = sys.marker(&b, q, &zeros).p;
    let k = f
        .stiffness
        .ok_or_else(|| ctx.err(format!("{key}.stiffness"), "missing key `stiffness` [N/m]"))?;
    let c = f.damping.unwrap_or(0.0);
    let l0 = f.length.unwrap_or((pa - pb).norm());
    for (v, kk) in [(k, "stiffness"), (c, "damping"), (l0, "length")] {
        if !(v >= 0.0 && v.is_finite()) {
            return Err(ctx.err(format!("{key}.{kk}"), "expected a non-negative number"));
        }
    }
    Ok(Force::SpringDamper {
        name,
        a,
        b,
        stiffness: k,
        damping: c,
        length: l0,
    })
}
