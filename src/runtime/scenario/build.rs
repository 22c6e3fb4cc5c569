//! From the raw scenario to a [`System`], initial state, options and
//! outputs, with key-path errors.

use super::raw::*;
use super::{AnimationSpec, Ctx, OutputSpec, Scenario, ScenarioError, Sensor};
use crate::body::Body;
use crate::runtime::bodies::{BodyInit, SimBody};
use crate::runtime::forces::Force;
use crate::runtime::integrator::{Options, State};
use crate::runtime::joints::{Joint, JointKind, Marker};
use crate::runtime::kinematics::{frame_from_axis, from_axis_angle, from_matrix, rotation, Quat, M3, V3};
use crate::runtime::system::System;
use crate::runtime::timefn::{TimeFn, VecFn};
use std::path::{Path, PathBuf};

fn vec3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

fn finite(ctx: &Ctx, key: &str, v: &[f64]) -> Result<(), ScenarioError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ctx.err(key, "expected finite numbers"))
    }
}

fn time_fn(ctx: &Ctx, key: &str, raw: &RawTimeFn) -> Result<TimeFn, ScenarioError> {
    let t = match raw {
        RawTimeFn::Number(v) => TimeFn::Constant(*v),
        RawTimeFn::Table(t) => {
            let need = |v: Option<f64>, name: &str| v.ok_or_else(|| ctx.err(format!("{key}.{name}"), format!("missing key `{name}` (a number) for type \"{:?}\"", t.kind).to_lowercase()));
            match t.kind {
                RawTimeFnType::Constant => TimeFn::Constant(need(t.value, "value")?),
                RawTimeFnType::Table => {
                    let pts = t.points.as_ref().ok_or_else(|| ctx.err(format!("{key}.points"), "missing key `points`: [[t, value], ...] with increasing t"))?;
                    TimeFn::Table(pts.iter().map(|p| (p[0], p[1])).collect())
                }
                RawTimeFnType::Sine => TimeFn::Sine {
                    amplitude: need(t.amplitude, "amplitude")?,
                    frequency: need(t.frequency, "frequency")?,
                    phase: t.phase.unwrap_or(0.0),
                    offset: t.offset.unwrap_or(0.0),
                },
                RawTimeFnType::Polynomial => TimeFn::Polynomial(t.coefficients.clone().ok_or_else(|| ctx.err(format!("{key}.coefficients"), "missing key `coefficients`: [c0, c1, ...] of c0 + c1 t + ..."))?),
                RawTimeFnType::SmoothStep => TimeFn::SmoothStep { t0: need(t.t0, "t0")?, t1: need(t.t1, "t1")?, v0: t.v0.unwrap_or(0.0), v1: t.v1.unwrap_or(1.0) },
            }
        }
    };
    t.validate().map_err(|m| ctx.err(key, m))?;
    Ok(t)
}

fn orientation(ctx: &Ctx, key: &str, o: &Option<RawOrientation>) -> Result<Quat, ScenarioError> {
    let Some(o) = o else { return Ok(Quat::new(1.0, 0.0, 0.0, 0.0)) };
    let given = [o.axis.is_some() || o.angle.is_some(), o.euler_parameters.is_some(), o.matrix.is_some()];
    if given.iter().filter(|g| **g).count() != 1 {
        return Err(ctx.err(key, "expected exactly one of { axis = [x, y, z], angle = rad }, { euler_parameters = [e0, e1, e2, e3] } or { matrix = [[...], [...], [...]] } (columns: body axes in global coordinates)"));
    }
    if let Some(e) = o.euler_parameters {
        let q = Quat::new(e[0], e[1], e[2], e[3]);
        if !(q.norm() > 0.0 && q.norm().is_finite()) {
            return Err(ctx.err(format!("{key}.euler_parameters"), "expected four finite numbers, not all zero"));
        }
        return Ok(q / q.norm());
    }
    if let Some(m) = o.matrix {
        let a = M3::from_fn(|i, j| m[i][j]);
        if (a.transpose() * a - M3::identity()).norm() > 1e-6 || a.determinant() < 0.0 {
            return Err(ctx.err(format!("{key}.matrix"), "expected a proper rotation matrix (orthonormal, determinant +1, within 1e-6)"));
        }
        return Ok(from_matrix(&a));
    }
    let axis = o.axis.ok_or_else(|| ctx.err(format!("{key}.axis"), "missing key `axis` (a 3-vector) next to `angle`"))?;
    let angle = o.angle.ok_or_else(|| ctx.err(format!("{key}.angle"), "missing key `angle` [rad] next to `axis`"))?;
    if vec3(axis).norm() == 0.0 && angle != 0.0 {
        return Err(ctx.err(format!("{key}.axis"), "expected a non-zero axis"));
    }
    Ok(from_axis_angle(&vec3(axis), angle))
}

pub(crate) fn build(ctx: &Ctx, raw: RawScenario, base: &Path, loader: &mut dyn FnMut(&Path) -> Result<Body, String>) -> Result<Scenario, ScenarioError> {
    let s = &raw.simulation;
    for (k, v) in [("simulation.end_time", s.end_time), ("simulation.step", s.step), ("simulation.start_time", s.start_time)] {
        finite(ctx, k, &[v])?;
    }
    if !(s.step > 0.0) {
        return Err(ctx.err("simulation.step", format!("expected a positive time step [s], got {}", s.step)));
    }
    if !(s.end_time > s.start_time) {
        return Err(ctx.err("simulation.end_time", format!("expected an end time after the start time {}, got {}", s.start_time, s.end_time)));
    }
    let rho = s.rho_inf.unwrap_or(0.8);
    if !(0.0..=1.0).contains(&rho) {
        return Err(ctx.err("simulation.rho_inf", format!("expected a spectral radius in [0, 1], got {rho}")));
    }
    finite(ctx, "simulation.gravity", &s.gravity)?;
    let mut options = Options { step: s.step, rho_inf: rho, ..Default::default() };
    if let Some(t) = s.newton_tolerance {
        if !(t > 0.0 && t < 1.0) {
            return Err(ctx.err("simulation.newton_tolerance", "expected a relative tolerance in (0, 1)"));
        }
        options.newton_tol = t;
    }
    if let Some(t) = s.constraint_tolerance {
        if !(t > 0.0) {
            return Err(ctx.err("simulation.constraint_tolerance", "expected a positive tolerance"));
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
            return Err(ctx.err(format!("{key}.name"), "expected a non-empty name other than \"ground\""));
        }
        if sys.body_index(&b.name).is_some() {
            return Err(ctx.err(format!("{key}.name"), format!("body \"{}\" is defined twice", b.name)));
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
                return Err(ctx.err(format!("{key}.stiffness_scale"), "expected a positive factor"));
            }
            body.scale_stiffness(sc);
        }
        if let Some(z) = b.damping_ratio {
            if !(z >= 0.0 && z.is_finite()) {
                return Err(ctx.err(format!("{key}.damping_ratio"), "expected a non-negative modal damping ratio"));
            }
            body.set_modal_damping(z);
        }
        let nm = body.nm();
        for (name, v) in [("modal_coordinates", &b.modal_coordinates), ("modal_velocities", &b.modal_velocities)] {
            if !v.is_empty() && v.len() != nm {
                return Err(ctx.err(format!("{key}.{name}"), format!("expected {nm} values (the body has {nm} modes), got {}", v.len())));
            }
            finite(ctx, &format!("{key}.{name}"), v)?;
        }
        for (name, v) in [("position", &b.position), ("velocity", &b.velocity), ("angular_velocity", &b.angular_velocity)] {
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
        sys.set_initial(i, init, &mut q, &mut v).map_err(|e| ctx.err(format!("body[{i}]"), e))?;
    }
    let marker = |sys: &System, key: &str, m: &RawMarker, axes_global: &M3, default_point: Option<V3>| -> Result<Marker, ScenarioError> {
        let body = m.body.as_deref().unwrap_or("ground");
        if body == "ground" {
            if m.interface.is_some() {
                return Err(ctx.err(format!("{key}.interface"), "the ground has no interfaces; give `point = [x, y, z]` (global) or a body"));
            }
            let p = match (m.point, default_point) {
                (Some(p), _) => vec3(p),
                (None, Some(p)) => p,
                (None, None) => return Err(ctx.err(format!("{key}.point"), "missing key `point = [x, y, z]` (global position on the ground)")),
            };
            return Ok(Marker::ground(p, *axes_global));
        }
        let bi = sys.body_index(body).ok_or_else(|| {
            let names: Vec<&str> = sys.bodies.iter().map(|b| b.name.as_str()).collect();
            ctx.err(format!("{key}.body"), format!("no body called \"{body}\" (expected \"ground\" or one of: {})", names.join(", ")))
        })?;
        let b = &sys.bodies[bi];
        let o = b.offset;
        let a0 = rotation(&Quat::new(q[o + 3], q[o + 4], q[o + 5], q[o + 6]));
        let local = a0.transpose() * axes_global;
        match (&m.interface, m.point) {
            (Some(_), Some(_)) => Err(ctx.err(key, "expected either `interface` or `point`, not both")),
            (Some(name), None) => {
                let ii = b.interface(name).ok_or_else(|| {
                    let names: Vec<&str> = b.interfaces.iter().map(|i| i.name.as_str()).collect();
                    ctx.err(format!("{key}.interface"), format!("body \"{body}\" has no interface \"{name}\" (available: {})", if names.is_empty() { "none".to_string() } else { names.join(", ") }))
                })?;
                Ok(Marker::interface(bi, b, ii, local))
            }
            (None, p) => Ok(Marker::body_point(bi, b, vec3(p.unwrap_or([0.0; 3])), local)),
        }
    };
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
            (None, true) => return Err(ctx.err(format!("{key}.axis"), format!("missing key `axis = [x, y, z]` (global direction at t = 0) for a {:?} joint", j.kind).to_lowercase())),
            (Some(_), false) => return Err(ctx.err(format!("{key}.axis"), "`axis` applies to revolute and prismatic joints only")),
            (None, false) => M3::identity(),
        };
        let a = marker(&sys, &format!("{key}.a"), &j.a, &axes, None)?;
        if a.body.is_none() {
            return Err(ctx.err(format!("{key}.a.body"), "the first marker `a` must be on a body; put the ground in `b`"));
        }
        let pa = sys.marker(&a, &q, &zeros).p;
        let b = marker(&sys, &format!("{key}.b"), &j.b.clone().unwrap_or_default(), &axes, Some(pa))?;
        if a.body == b.body {
            return Err(ctx.err(format!("{key}.b"), "a joint must connect two different bodies (or a body and the ground)"));
        }
        let kind = match (j.kind, &j.angle) {
            (RawJointType::Revolute, Some(f)) => JointKind::RotationDriver(time_fn(ctx, &format!("{key}.angle"), f)?),
            (_, Some(_)) => return Err(ctx.err(format!("{key}.angle"), "`angle` (rotation driver) applies to revolute joints only")),
            (RawJointType::Fixed, None) => JointKind::Fixed,
            (RawJointType::Spherical, None) => JointKind::Spherical,
            (RawJointType::Revolute, None) => JointKind::Revolute,
            (RawJointType::Prismatic, None) => JointKind::Prismatic,
        };
        if sys.joints.iter().any(|x| x.name == name) {
            return Err(ctx.err(format!("{key}.name"), format!("joint \"{name}\" is defined twice")));
        }
        sys.add_joint(Joint { name, kind, a, b }).map_err(|e| ctx.err(&key, e))?;
    }
    for (i, f) in raw.force.iter().enumerate() {
        let key = format!("force[{i}]");
        let name = f.name.clone().unwrap_or_else(|| format!("force{i}"));
        let forbid = |present: bool, k: &str, what: &str| if present { Err(ctx.err(format!("{key}.{k}"), format!("`{k}` does not apply to a {what} force"))) } else { Ok(()) };
        match f.kind {
            RawForceType::Point => {
                for (p, k) in [(f.a.is_some(), "a"), (f.b.is_some(), "b"), (f.stiffness.is_some(), "stiffness"), (f.damping.is_some(), "damping"), (f.length.is_some(), "length")] {
                    forbid(p, k, "point")?;
                }
                let at = f.at.as_ref().ok_or_else(|| ctx.err(format!("{key}.at"), "missing key `at = { body = \"...\", interface = \"...\" }` (or `point = [x, y, z]`)"))?;
                let m = marker(&sys, &format!("{key}.at"), at, &M3::identity(), None)?;
                if m.body.is_none() {
                    return Err(ctx.err(format!("{key}.at.body"), "a point force acts on a body, not on the ground"));
                }
                let scale = f.scale.as_ref().map(|s| time_fn(ctx, &format!("{key}.scale"), s)).transpose()?;
                let vf = |v: Option<[f64; 3]>, table: &Option<Vec<[f64; 4]>>, k: &str| -> Result<Option<VecFn>, ScenarioError> {
                    match (v, table) {
                        (Some(_), Some(_)) => Err(ctx.err(format!("{key}.{k}"), format!("expected either `{k}` or `{k}_table`, not both"))),
                        (Some(v), None) => {
                            finite(ctx, &format!("{key}.{k}"), &v)?;
                            Ok(Some(VecFn::Scaled(vec3(v), scale.clone().unwrap_or(TimeFn::Constant(1.0)))))
                        }
                        (None, Some(t)) => {
                            if scale.is_some() {
                                return Err(ctx.err(format!("{key}.scale"), format!("`scale` applies to `{k}`, not to `{k}_table`")));
                            }
                            let vf = VecFn::Table(t.iter().map(|r| (r[0], V3::new(r[1], r[2], r[3]))).collect());
                            vf.validate().map_err(|e| ctx.err(format!("{key}.{k}_table"), e))?;
                            Ok(Some(vf))
                        }
                        (None, None) => Ok(None),
                    }
                };
                let force = vf(f.force, &f.force_table, "force")?;
                let torque = vf(f.torque, &f.torque_table, "torque")?;
                if force.is_none() && torque.is_none() {
                    return Err(ctx.err(&key, "expected `force`, `force_table`, `torque` or `torque_table`"));
                }
                let follower = f.frame.unwrap_or_default() == RawFrame::Body;
                sys.add_force(Force::Point { name, marker: m, force, torque, follower }).map_err(|e| ctx.err(&key, e))?;
            }
            RawForceType::SpringDamper => {
                for (p, k) in [(f.at.is_some(), "at"), (f.force.is_some(), "force"), (f.torque.is_some(), "torque"), (f.force_table.is_some(), "force_table"), (f.torque_table.is_some(), "torque_table"), (f.scale.is_some(), "scale"), (f.frame.is_some(), "frame")] {
                    forbid(p, k, "spring_damper")?;
                }
                let ra = f.a.as_ref().ok_or_else(|| ctx.err(format!("{key}.a"), "missing key `a = { body = \"...\", ... }` (first end)"))?;
                let a = marker(&sys, &format!("{key}.a"), ra, &M3::identity(), None)?;
                let pa = sys.marker(&a, &q, &zeros).p;
                let rb = f.b.as_ref().ok_or_else(|| ctx.err(format!("{key}.b"), "missing key `b = { body = \"...\", ... }` or `b = { point = [x, y, z] }` (second end)"))?;
                let b = marker(&sys, &format!("{key}.b"), rb, &M3::identity(), None)?;
                let pb = sys.marker(&b, &q, &zeros).p;
                let k = f.stiffness.ok_or_else(|| ctx.err(format!("{key}.stiffness"), "missing key `stiffness` [N/m]"))?;
                let c = f.damping.unwrap_or(0.0);
                let l0 = f.length.unwrap_or((pa - pb).norm());
                for (v, kk) in [(k, "stiffness"), (c, "damping"), (l0, "length")] {
                    if !(v >= 0.0 && v.is_finite()) {
                        return Err(ctx.err(format!("{key}.{kk}"), "expected a non-negative number"));
                    }
                }
                sys.add_force(Force::SpringDamper { name, a, b, stiffness: k, damping: c, length: l0 }).map_err(|e| ctx.err(&key, e))?;
            }
        }
    }
    let every = |key: &str, interval: Option<f64>| -> Result<usize, ScenarioError> {
        let iv = interval.unwrap_or(s.step);
        if !(iv > 0.0 && iv.is_finite()) {
            return Err(ctx.err(key, "expected a positive output interval [s]"));
        }
        let k = (iv / s.step).round().max(1.0);
        if ((k * s.step - iv) / iv).abs() > 1e-6 {
            return Err(ctx.err(key, format!("expected a multiple of the step {} s, got {iv}", s.step)));
        }
        Ok(k as usize)
    };
    let ro = raw.output.unwrap_or(RawOutput { file: None, interval: None, sensors: Vec::new() });
    let out_file = ro.file.clone().unwrap_or_else(|| PathBuf::from(ctx.file.file_stem().map(|s| format!("{}.csv", s.to_string_lossy())).unwrap_or_else(|| "output.csv".into())));
    let out_file = if out_file.is_absolute() { out_file } else { base.join(out_file) };
    let mut sensors = Vec::new();
    let body_of = |key: &str, b: &Option<String>| -> Result<usize, ScenarioError> {
        let name = b.as_deref().ok_or_else(|| ctx.err(format!("{key}.body"), "missing key `body` (the body to record)"))?;
        sys.body_index(name).ok_or_else(|| ctx.err(format!("{key}.body"), format!("no body called \"{name}\"")))
    };
    for (i, sr) in ro.sensors.iter().enumerate() {
        let key = format!("output.sensors[{i}]");
        let takes_body = !matches!(sr.kind, RawSensorType::ConstraintViolation | RawSensorType::Energy | RawSensorType::Momentum | RawSensorType::JointAngle);
        if sr.kind != RawSensorType::JointAngle && sr.joint.is_some() {
            return Err(ctx.err(format!("{key}.joint"), "`joint` applies to joint_angle sensors only"));
        }
        if !takes_body && sr.body.is_some() {
            return Err(ctx.err(format!("{key}.body"), "this sensor records the whole system and takes no `body`"));
        }
        if sr.kind != RawSensorType::NodePosition && (sr.interface.is_some() || sr.point.is_some()) {
            return Err(ctx.err(&key, "`interface` / `point` apply to node_position sensors only"));
        }
        if sr.kind != RawSensorType::ModalCoordinates && sr.modes.is_some() {
            return Err(ctx.err(format!("{key}.modes"), "`modes` applies to modal_coordinates sensors only"));
        }
        sensors.push(match sr.kind {
            RawSensorType::Position => Sensor::Position(body_of(&key, &sr.body)?),
            RawSensorType::Orientation => Sensor::Orientation(body_of(&key, &sr.body)?),
            RawSensorType::Velocity => Sensor::Velocity(body_of(&key, &sr.body)?),
            RawSensorType::AngularVelocity => Sensor::AngularVelocity(body_of(&key, &sr.body)?),
            RawSensorType::NodePosition => {
                body_of(&key, &sr.body)?;
                if sr.interface.is_none() && sr.point.is_none() {
                    return Err(ctx.err(format!("{key}.interface"), "missing key `interface` (or `point = [x, y, z]` in the body frame)"));
                }
                let rm = RawMarker { body: sr.body.clone(), interface: sr.interface.clone(), point: sr.point };
                Sensor::Marker(marker(&sys, &key, &rm, &M3::identity(), None)?)
            }
            RawSensorType::ModalCoordinates => {
                let bi = body_of(&key, &sr.body)?;
                let nm = sys.bodies[bi].nm();
                let modes = match &sr.modes {
                    Some(ms) => {
                        for &m in ms {
                            if m == 0 || m > nm {
                                return Err(ctx.err(format!("{key}.modes"), format!("mode numbers run from 1 to {nm}, got {m}")));
                            }
                        }
                        ms.iter().map(|m| m - 1).collect()
                    }
                    None => (0..nm).collect(),
                };
                Sensor::Modal(bi, modes)
            }
            RawSensorType::ConstraintViolation => Sensor::ConstraintViolation,
            RawSensorType::Energy => Sensor::Energy,
            RawSensorType::Momentum => Sensor::Momentum,
            RawSensorType::JointAngle => {
                let name = sr.joint.as_deref().ok_or_else(|| ctx.err(format!("{key}.joint"), "missing key `joint` (the name of a revolute joint)"))?;
                let j = sys.joints.iter().position(|j| j.name == name).ok_or_else(|| ctx.err(format!("{key}.joint"), format!("no joint called \"{name}\"")))?;
                if !matches!(sys.joints[j].kind, JointKind::Revolute | JointKind::RotationDriver(_)) {
                    return Err(ctx.err(format!("{key}.joint"), format!("joint \"{name}\" is not revolute")));
                }
                Sensor::JointAngle(j)
            }
        });
    }
    let output = OutputSpec { file: out_file, every: every("output.interval", ro.interval)?, sensors };
    let animation = match raw.animation {
        None => None,
        Some(a) => {
            let bodies: Vec<usize> = match &a.bodies {
                Some(names) => names.iter().enumerate().map(|(k, nme)| sys.body_index(nme).ok_or_else(|| ctx.err(format!("animation.bodies[{k}]"), format!("no body called \"{nme}\"")))).collect::<Result<_, _>>()?,
                None => (0..sys.bodies.len()).filter(|&i| sys.bodies[i].full_modes.is_some()).collect(),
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
            let file = if a.file.is_absolute() { a.file.clone() } else { base.join(&a.file) };
            if file.extension().and_then(|e| e.to_str()) != Some("msh") {
                return Err(ctx.err("animation.file", "expected a gmsh file name ending in .msh"));
            }
            Some(AnimationSpec { file, every: every("animation.interval", a.interval)?, bodies, scale: a.scale })
        }
    };
    Ok(Scenario { system: sys, state: State { t: s.start_time, q, v, qdd: Vec::new(), lambda: Vec::new() }, options, end_time: s.end_time, output, animation })
}

