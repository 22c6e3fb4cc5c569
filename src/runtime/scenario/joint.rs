//! The `[[joint]]` tables: kind, axis, the two markers and an optional
//! rotation driver.

use super::error::{Ctx, ScenarioError};
use super::raw::{RawJoint, RawJointType};
use super::values::{marker, time_fn, vec3};
use crate::runtime::joints::{Joint, JointKind};
use crate::runtime::kinematics::{frame_from_axis, M3};
use crate::runtime::system::System;

/// Reads `[[joint]]` number `i` and adds it to `sys`; its markers are
/// placed at the initial positions `q` (a ground marker `b` defaults to
/// the position of `a`).
pub(super) fn add_joint(
    ctx: &Ctx,
    sys: &mut System,
    q: &[f64],
    i: usize,
    j: &RawJoint,
) -> Result<(), ScenarioError> {
    let key = format!("joint[{i}]");
    let name = j.name.clone().unwrap_or_else(|| format!("joint{i}"));
    let axes = axes(ctx, &key, j)?;
    let a = marker(ctx, sys, q, &format!("{key}.a"), &j.a, &axes, None)?;
    if a.body.is_none() {
        return Err(ctx.err(
            format!("{key}.a.body"),
            "the first marker `a` must be on a body; put the ground in `b`",
        ));
    }
    let zeros = vec![0.0; q.len()];
    let pa = sys.marker(&a, q, &zeros).p;
    let b = marker(
        ctx,
        sys,
        q,
        &format!("{key}.b"),
        &j.b.clone().unwrap_or_default(),
        &axes,
        Some(pa),
    )?;
    if a.body == b.body {
        return Err(ctx.err(
            format!("{key}.b"),
            "a joint must connect two different bodies (or a body and the ground)",
        ));
    }
    let kind = match (j.kind, &j.angle) {
        (RawJointType::Revolute, Some(f)) => {
            JointKind::RotationDriver(time_fn(ctx, &format!("{key}.angle"), f)?)
        }
        (_, Some(_)) => {
            return Err(ctx.err(
                format!("{key}.angle"),
                "`angle` (rotation driver) applies to revolute joints only",
            ))
        }
        (RawJointType::Fixed, None) => JointKind::Fixed,
        (RawJointType::Spherical, None) => JointKind::Spherical,
        (RawJointType::Revolute, None) => JointKind::Revolute,
        (RawJointType::Prismatic, None) => JointKind::Prismatic,
    };
    if sys.joints.iter().any(|x| x.name == name) {
        return Err(ctx.err(
            format!("{key}.name"),
            format!("joint \"{name}\" is defined twice"),
        ));
    }
    sys.add_joint(Joint { name, kind, a, b })
        .map_err(|e| ctx.err(&key, e))?;
    Ok(())
}

/// The joint frame's axes (global, at t = 0): a frame whose z̄ is `axis`
/// for revolute and prismatic joints (which need it), the global axes for
/// the others (which take none).
fn axes(ctx: &Ctx, key: &str, j: &RawJoint) -> Result<M3, ScenarioError> {
    let needs_axis = matches!(j.kind, RawJointType::Revolute | RawJointType::Prismatic);
    Ok(match (j.axis, needs_axis) {
        (Some(ax), true) => {
            if !(vec3(ax).norm() > 0.0) || !ax.iter().all(|x| x.is_finite()) {
                return Err(ctx.err(format!("{key}.axis"), "expected a non-zero 3-vector"));
            }
            frame_from_axis(&vec3(ax))
        }
        (None, true) => {
            return Err(ctx.err(
                format!("{key}.axis"),
                format!(
                    "missing key `axis = [x, y, z]` (global direction at t = 0) for a {:?} joint",
                    j.kind
                )
                .to_lowercase(),
            ))
        }
        (Some(_), false) => {
            return Err(ctx.err(
                format!("{key}.axis"),
                "`axis` applies to revolute and prismatic joints only",
            ))
        }
        (None, false) => M3::identity(),
    })
}
