//! From the raw scenario to a [`System`], initial state, options and
//! outputs, with key-path errors.

use super::raw::*;
use super::values::{finite, marker, orientation, time_fn, vec3};
use super::{Ctx, Scenario, ScenarioError};
use crate::body::Body;
use crate::runtime::bodies::{BodyInit, SimBody};
use crate::runtime::forces::Force;
use crate::runtime::integrator::{Options, State};
use crate::runtime::joints::{Joint, JointKind};
use crate::runtime::kinematics::{frame_from_axis, M3, V3};
use crate::runtime::system::System;
use crate::runtime::timefn::{TimeFn, VecFn};
use std::path::Path;

/// Builds the scenario; `base` resolves relative paths, `loader` reads body files.
pub(crate) fn build(
    ctx: &Ctx,
    raw: RawScenario,
    base: &Path,
    loader: &mut dyn FnMut(&Path) -> Result<Body, String>,
) -> Result<Scenario, ScenarioError> {
    let s = &raw.simulation;
    for (k, v) in [
        ("simulation.end_time", s.end_time),
        ("simulation.step", s.step),
        ("simulation.start_time", s.start_time),
    ] {
        finite(ctx, k, &[v])?;
    }
    if !(s.step > 0.0) {
        return Err(ctx.err(
            "simulation.step",
            format!("expected a positive time step [s], got {}", s.step),
        ));
    }
    if !(s.end_time > s.start_time) {
        return Err(ctx.err(
            "simulation.end_time",
            format!(
                "expected an end time after the start time {}, got {}",
                s.start_time, s.end_time
            ),
        ));
    }
    let rho = s.rho_inf.unwrap_or(0.8);
    if !(0.0..=1.0).contains(&rho) {
        return Err(ctx.err(
            "simulation.rho_inf",
            format!("expected a spectral radius in [0, 1], got {rho}"),
        ));
    }
    finite(ctx, "simulation.gravity", &s.gravity)?;
    let mut options = Options {
        step: s.step,
        rho_inf: rho,
        ..Default::default()
    };
    if let Some(t) = s.newton_tolerance {
        if !(t > 0.0 && t < 1.0) {
            return Err(ctx.err(
                "simulation.newton_tolerance",
                "expected a relative tolerance in (0, 1)",
            ));
        }
        options.newton_tol = t;
    }
    if let Some(t) = s.constraint_tolerance {
        if !(t > 0.0) {
            return Err(ctx.err(
                "simulation.constraint_tolerance",
                "expected a positive tolerance",
            ));
        }
        options.constraint_tol = t;
    }
    if let Some(n) = s.max_iterations {
        if n == 0 {
            return Err(ctx.err("simulation.max_iterations", "expected at least 1"));
        }
        options.max_iterations = n;
    }
    let mut sys = System::new(s.gravity);
    if raw.body.is_empty() {
        return Err(ctx.err("body", "expected at least one [[body]]"));
    }
    let mut inits = Vec::new();
    for (i, b) in raw.body.iter().enumerate() {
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
            (None, true) => {
                let m = b.mass.ok_or_else(|| ctx.err(format!("{key}.mass"), "missing key `mass` [kg] of the rigid body"))?;
                let inertia = b.inertia.ok_or_else(|| ctx.err(format!("{key}.inertia"), "missing key `inertia`: the 3×3 inertia tensor about the centre of mass in body axes [kg m²]"))?;
                let com = b.center_of_mass.unwrap_or([0.0; 3]);
                finite(ctx, &format!("{key}.inertia"), &inertia.concat())?;
                finite(ctx, &format!("{key}.center_of_mass"), &com)?;
                if !(m > 0.0 && m.is_finite()) {
                    return Err(ctx.err(format!("{key}.mass"), format!("expected a positive mass, got {m}")));
                }
                let j = M3::from_fn(|r, c| inertia[r][c]);
                if (j - j.transpose()).norm() > 1e-9 * j.norm() {
                    return Err(ctx.err(format!("{key}.inertia"), "expected a symmetric inertia tensor"));
                }
                let ev = j.symmetric_eigenvalues();
                let (lo, hi) = (ev.min(), ev.max());
                if lo < -1e-12 * hi || ev[0] + ev[1] < ev[2] * (1.0 - 1e-9) || ev[1] + ev[2] < ev[0] * (1.0 - 1e-9) || ev[0] + ev[2] < ev[1] * (1.0 - 1e-9) {
                    return Err(ctx.err(format!("{key}.inertia"), format!("expected a physical inertia tensor (principal moments ≥ 0 obeying the triangle inequality), got principal moments {:.4e}, {:.4e}, {:.4e}", ev[0], ev[1], ev[2])));
                }
                SimBody::rigid(&b.name, m, com, inertia).map_err(|e| ctx.err(&key, e))?
            }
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
        let nm = body.nm();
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
        let init = BodyInit {
            position: vec3(b.position),
            orientation: orientation(ctx, &format!("{key}.orientation"), &b.orientation)?,
            velocity: vec3(b.velocity),
            angular_velocity: vec3(b.angular_velocity),
            modal: b.modal_coordinates.clone(),
            modal_velocity: b.modal_velocities.clone(),
        };
        sys.add_body(body);
        inits.push(init);
    }
    let n = sys.nq();
    let (mut q, mut v) = (vec![0.0; n], vec![0.0; n]);
    for (i, init) in inits.iter().enumerate() {
        sys.set_initial(i, init, &mut q, &mut v)
            .map_err(|e| ctx.err(format!("body[{i}]"), e))?;
    }
    let zeros = vec![0.0; n];
    for (i, j) in raw.joint.iter().enumerate() {
        let key = format!("joint[{i}]");
        let name = j.name.clone().unwrap_or_else(|| format!("joint{i}"));
        let needs_axis = matches!(j.kind, RawJointType::Revolute | RawJointType::Prismatic);
        let axes = match (j.axis, needs_axis) {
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
        };
        let a = marker(ctx, &sys, &q, &format!("{key}.a"), &j.a, &axes, None)?;
        if a.body.is_none() {
            return Err(ctx.err(
                format!("{key}.a.body"),
                "the first marker `a` must be on a body; put the ground in `b`",
            ));
        }
        let pa = sys.marker(&a, &q, &zeros).p;
        let b = marker(
            ctx,
            &sys,
            &q,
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
    }
    for (i, f) in raw.force.iter().enumerate() {
        let key = format!("force[{i}]");
        let name = f.name.clone().unwrap_or_else(|| format!("force{i}"));
        let forbid = |present: bool, k: &str, what: &str| {
            if present {
                Err(ctx.err(
                    format!("{key}.{k}"),
                    format!("`{k}` does not apply to a {what} force"),
                ))
            } else {
                Ok(())
            }
        };
        match f.kind {
            RawForceType::Point => {
                for (p, k) in [
                    (f.a.is_some(), "a"),
                    (f.b.is_some(), "b"),
                    (f.stiffness.is_some(), "stiffness"),
                    (f.damping.is_some(), "damping"),
                    (f.length.is_some(), "length"),
                ] {
                    forbid(p, k, "point")?;
                }
                let at = f.at.as_ref().ok_or_else(|| ctx.err(format!("{key}.at"), "missing key `at = { body = \"...\", interface = \"...\" }` (or `point = [x, y, z]`)"))?;
                let m = marker(
                    ctx,
                    &sys,
                    &q,
                    &format!("{key}.at"),
                    at,
                    &M3::identity(),
                    None,
                )?;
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
                let vf = |v: Option<[f64; 3]>,
                          table: &Option<Vec<[f64; 4]>>,
                          k: &str|
                 -> Result<Option<VecFn>, ScenarioError> {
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
                };
                let force = vf(f.force, &f.force_table, "force")?;
                let torque = vf(f.torque, &f.torque_table, "torque")?;
                if force.is_none() && torque.is_none() {
                    return Err(ctx.err(
                        &key,
                        "expected `force`, `force_table`, `torque` or `torque_table`",
                    ));
                }
                let follower = f.frame.unwrap_or_default() == RawFrame::Body;
                sys.add_force(Force::Point {
                    name,
                    marker: m,
                    force,
                    torque,
                    follower,
                })
                .map_err(|e| ctx.err(&key, e))?;
            }
            RawForceType::SpringDamper => {
                for (p, k) in [
                    (f.at.is_some(), "at"),
                    (f.force.is_some(), "force"),
                    (f.torque.is_some(), "torque"),
                    (f.force_table.is_some(), "force_table"),
                    (f.torque_table.is_some(), "torque_table"),
                    (f.scale.is_some(), "scale"),
                    (f.frame.is_some(), "frame"),
                ] {
                    forbid(p, k, "spring_damper")?;
                }
                let ra = f.a.as_ref().ok_or_else(|| {
                    ctx.err(
                        format!("{key}.a"),
                        "missing key `a = { body = \"...\", ... }` (first end)",
                    )
                })?;
                let a = marker(
                    ctx,
                    &sys,
                    &q,
                    &format!("{key}.a"),
                    ra,
                    &M3::identity(),
                    None,
                )?;
                let pa = sys.marker(&a, &q, &zeros).p;
                let rb = f.b.as_ref().ok_or_else(|| ctx.err(format!("{key}.b"), "missing key `b = { body = \"...\", ... }` or `b = { point = [x, y, z] }` (second end)"))?;
                let b = marker(
                    ctx,
                    &sys,
                    &q,
                    &format!("{key}.b"),
                    rb,
                    &M3::identity(),
                    None,
                )?;
                let pb = sys.marker(&b, &q, &zeros).p;
                let k = f.stiffness.ok_or_else(|| {
                    ctx.err(format!("{key}.stiffness"), "missing key `stiffness` [N/m]")
                })?;
                let c = f.damping.unwrap_or(0.0);
                let l0 = f.length.unwrap_or((pa - pb).norm());
                for (v, kk) in [(k, "stiffness"), (c, "damping"), (l0, "length")] {
                    if !(v >= 0.0 && v.is_finite()) {
                        return Err(
                            ctx.err(format!("{key}.{kk}"), "expected a non-negative number")
                        );
                    }
                }
                sys.add_force(Force::SpringDamper {
                    name,
                    a,
                    b,
                    stiffness: k,
                    damping: c,
                    length: l0,
                })
                .map_err(|e| ctx.err(&key, e))?;
            }
        }
    }
    let (output, animation) =
        super::outputs::outputs(ctx, &sys, &q, s.step, base, raw.output, raw.animation)?;
    Ok(Scenario {
        system: sys,
        state: State {
            t: s.start_time,
            q,
            v,
            qdd: Vec::new(),
            lambda: Vec::new(),
        },
        options,
        end_time: s.end_time,
        output,
        animation,
    })
}
