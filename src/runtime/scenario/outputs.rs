//! The `[output]` and `[animation]` tables: sensors, CSV file, intervals.

use super::error::{Ctx, ScenarioError};
use super::raw::*;
use super::types::{AnimationSpec, OutputSpec, Sensor};
use super::values::marker;
use crate::runtime::joints::JointKind;
use crate::runtime::kinematics::M3;
use crate::runtime::system::System;
use std::path::{Path, PathBuf};

/// Resolves the outputs against the built system (`q`: initial state).
pub(super) fn outputs(
    ctx: &Ctx,
    sys: &System,
    q: &[f64],
    step: f64,
    base: &Path,
    raw_output: Option<RawOutput>,
    raw_animation: Option<RawAnimation>,
) -> Result<(OutputSpec, Option<AnimationSpec>), ScenarioError> {
    let ro = raw_output.unwrap_or(RawOutput {
        file: None,
        interval: None,
        sensors: Vec::new(),
    });
    let out_file = ro.file.clone().unwrap_or_else(|| {
        PathBuf::from(
            ctx.file
                .file_stem()
                .map(|s| format!("{}.csv", s.to_string_lossy()))
                .unwrap_or_else(|| "output.csv".into()),
        )
    });
    let out_file = if out_file.is_absolute() {
        out_file
    } else {
        base.join(out_file)
    };
    let mut sensors = Vec::new();
    for (i, sr) in ro.sensors.iter().enumerate() {
        sensors.push(sensor(ctx, sys, q, &format!("output.sensors[{i}]"), sr)?);
    }
    let output = OutputSpec {
        file: out_file,
        every: every(ctx, step, "output.interval", ro.interval)?,
        sensors,
    };
    let animation = raw_animation
        .map(|a| animation(ctx, sys, step, base, a))
        .transpose()?;
    Ok((output, animation))
}

/// Steps between two outputs: the interval (default: every step) must be a
/// positive multiple of the time step (to 10⁻⁶ relative).
fn every(ctx: &Ctx, step: f64, key: &str, interval: Option<f64>) -> Result<usize, ScenarioError> {
    let iv = interval.unwrap_or(step);
    if !(iv > 0.0 && iv.is_finite()) {
        return Err(ctx.err(key, "expected a positive output interval [s]"));
    }
    let k = (iv / step).round().max(1.0);
    if ((k * step - iv) / iv).abs() > 1e-6 {
        return Err(ctx.err(
            key,
            format!("expected a multiple of the step {} s, got {iv}", step),
        ));
    }
    Ok(k as usize)
}

/// The index of the body a sensor `key` records.
fn body_of(ctx: &Ctx, sys: &System, key: &str, b: &Option<String>) -> Result<usize, ScenarioError> {
    let name = b.as_deref().ok_or_else(|| {
        ctx.err(
            format!("{key}.body"),
            "missing key `body` (the body to record)",
        )
    })?;
    sys.body_index(name)
        .ok_or_else(|| ctx.err(format!("{key}.body"), format!("no body called \"{name}\"")))
}

/// One sensor of `output.sensors` (at `key`): only the keys of its type,
/// then what it records resolved against the system.
fn sensor(
    ctx: &Ctx,
    sys: &System,
    q: &[f64],
    key: &str,
    sr: &RawSensor,
) -> Result<Sensor, ScenarioError> {
    let takes_body = !matches!(
        sr.kind,
        RawSensorType::ConstraintViolation
            | RawSensorType::Energy
            | RawSensorType::Momentum
            | RawSensorType::JointAngle
    );
    if sr.kind != RawSensorType::JointAngle && sr.joint.is_some() {
        return Err(ctx.err(
            format!("{key}.joint"),
            "`joint` applies to joint_angle sensors only",
        ));
    }
    if !takes_body && sr.body.is_some() {
        return Err(ctx.err(
            format!("{key}.body"),
            "this sensor records the whole system and takes no `body`",
        ));
    }
    if sr.kind != RawSensorType::NodePosition && (sr.interface.is_some() || sr.point.is_some()) {
        return Err(ctx.err(
            key,
            "`interface` / `point` apply to node_position sensors only",
        ));
    }
    if sr.kind != RawSensorType::ModalCoordinates && sr.modes.is_some() {
        return Err(ctx.err(
            format!("{key}.modes"),
            "`modes` applies to modal_coordinates sensors only",
        ));
    }
    Ok(match sr.kind {
        RawSensorType::Position => Sensor::Position(body_of(ctx, sys, key, &sr.body)?),
        RawSensorType::Orientation => Sensor::Orientation(body_of(ctx, sys, key, &sr.body)?),
        RawSensorType::Velocity => Sensor::Velocity(body_of(ctx, sys, key, &sr.body)?),
        RawSensorType::AngularVelocity => {
            Sensor::AngularVelocity(body_of(ctx, sys, key, &sr.body)?)
        }
        RawSensorType::NodePosition => {
            body_of(ctx, sys, key, &sr.body)?;
            if sr.interface.is_none() && sr.point.is_none() {
                return Err(ctx.err(
                    format!("{key}.interface"),
                    "missing key `interface` (or `point = [x, y, z]` in the body frame)",
                ));
            }
            let rm = RawMarker {
                body: sr.body.clone(),
                interface: sr.interface.clone(),
                point: sr.point,
            };
            Sensor::Marker(marker(ctx, sys, q, key, &rm, &M3::identity(), None)?)
        }
        RawSensorType::ModalCoordinates => {
            let bi = body_of(ctx, sys, key, &sr.body)?;
            Sensor::Modal(bi, modes(ctx, key, &sr.modes, sys.bodies[bi].nm())?)
        }
        RawSensorType::ConstraintViolation => Sensor::ConstraintViolation,
        RawSensorType::Energy => Sensor::Energy,
        RawSensorType::Momentum => Sensor::Momentum,
        RawSensorType::JointAngle => Sensor::JointAngle(revolute(ctx, sys, key, &sr.joint)?),
    })
}

/// The 0-based indices of the 1-based `modes` (default all `nm`) of a
/// modal_coordinates sensor.
fn modes(
    ctx: &Ctx,
    key: &str,
    modes: &Option<Vec<usize>>,
    nm: usize,
) -> Result<Vec<usize>, ScenarioError> {
    Ok(match modes {
        Some(ms) => {
            for &m in ms {
                if m == 0 || m > nm {
                    return Err(ctx.err(
                        format!("{key}.modes"),
                        format!("mode numbers run from 1 to {nm}, got {m}"),
                    ));
                }
            }
            ms.iter().map(|m| m - 1).collect()
        }
        None => (0..nm).collect(),
    })
}

/// The index of the revolute joint (plain or driven) a joint_angle sensor
/// names.
fn revolute(
    ctx: &Ctx,
    sys: &System,
    key: &str,
    joint: &Option<String>,
) -> Result<usize, ScenarioError> {
    let name = joint.as_deref().ok_or_else(|| {
        ctx.err(
            format!("{key}.joint"),
            "missing key `joint` (the name of a revolute joint)",
        )
    })?;
    let j = sys
        .joints
        .iter()
        .position(|j| j.name == name)
        .ok_or_else(|| {
            ctx.err(
                format!("{key}.joint"),
                format!("no joint called \"{name}\""),
            )
        })?;
    if !matches!(
        sys.joints[j].kind,
        JointKind::Revolute | JointKind::RotationDriver(_)
    ) {
        return Err(ctx.err(
            format!("{key}.joint"),
            format!("joint \"{name}\" is not revolute"),
        ));
    }
    Ok(j)
}

/// The `[animation]` table: the bodies to draw (default: every body with
/// full modes and elements), the file (`.msh` or `.pvd`), interval and scale.
fn animation(
    ctx: &Ctx,
    sys: &System,
    step: f64,
    base: &Path,
    a: RawAnimation,
) -> Result<AnimationSpec, ScenarioError> {
    let bodies: Vec<usize> = match &a.bodies {
        Some(names) => names
            .iter()
            .enumerate()
            .map(|(k, nme)| {
                sys.body_index(nme).ok_or_else(|| {
                    ctx.err(
                        format!("animation.bodies[{k}]"),
                        format!("no body called \"{nme}\""),
                    )
                })
            })
            .collect::<Result<_, _>>()?,
        None => (0..sys.bodies.len())
            .filter(|&i| sys.bodies[i].full_modes.is_some())
            .collect(),
    };
    for (k, &bi) in bodies.iter().enumerate() {
        let fm = sys.bodies[bi].full_modes.as_ref();
        if fm.is_none_or(|f| f.elements.iter().all(|e| e.is_empty())) {
            return Err(ctx.err(format!("animation.bodies[{k}]"), format!("body \"{}\" has no full modes with elements in its body file (write it with full modes to animate it)", sys.bodies[bi].name)));
        }
    }
    if bodies.is_empty() {
        return Err(ctx.err("animation", "no body has full modes with elements; the animation needs body files written with full modes"));
    }
    if !(a.scale.is_finite()) {
        return Err(ctx.err("animation.scale", "expected a finite number"));
    }
    let file = if a.file.is_absolute() {
        a.file.clone()
    } else {
        base.join(&a.file)
    };
    if !matches!(
        file.extension().and_then(|e| e.to_str()),
        Some("msh" | "pvd")
    ) {
        return Err(ctx.err(
            "animation.file",
            "expected a gmsh file name ending in .msh or a ParaView index ending in .pvd (VTU series)",
        ));
    }
    Ok(AnimationSpec {
        file,
        every: every(ctx, step, "animation.interval", a.interval)?,
        bodies,
        scale: a.scale,
    })
}
