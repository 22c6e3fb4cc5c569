//! Values of a scenario file: vectors, time functions, orientations and
//! markers, checked with key-path errors.

use super::error::{Ctx, ScenarioError};
use super::raw::*;
use crate::runtime::joints::Marker;
use crate::runtime::kinematics::{from_axis_angle, from_matrix, rotation, Quat, M3, V3};
use crate::runtime::system::System;
use crate::runtime::timefn::TimeFn;

pub(super) fn vec3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

pub(super) fn finite(ctx: &Ctx, key: &str, v: &[f64]) -> Result<(), ScenarioError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ctx.err(key, "expected finite numbers"))
    }
}

pub(super) fn time_fn(ctx: &Ctx, key: &str, raw: &RawTimeFn) -> Result<TimeFn, ScenarioError> {
    let t = match raw {
        RawTimeFn::Number(v) => TimeFn::Constant(*v),
        RawTimeFn::Table(t) => {
            let need = |v: Option<f64>, name: &str| {
                v.ok_or_else(|| {
                    ctx.err(
                        format!("{key}.{name}"),
                        format!("missing key `{name}` (a number) for type \"{:?}\"", t.kind)
                            .to_lowercase(),
                    )
                })
            };
            match t.kind {
                RawTimeFnType::Constant => TimeFn::Constant(need(t.value, "value")?),
                RawTimeFnType::Table => {
                    let pts = t.points.as_ref().ok_or_else(|| {
                        ctx.err(
                            format!("{key}.points"),
                            "missing key `points`: [[t, value], ...] with increasing t",
                        )
                    })?;
                    TimeFn::Table(pts.iter().map(|p| (p[0], p[1])).collect())
                }
                RawTimeFnType::Sine => TimeFn::Sine {
                    amplitude: need(t.amplitude, "amplitude")?,
                    frequency: need(t.frequency, "frequency")?,
                    phase: t.phase.unwrap_or(0.0),
                    offset: t.offset.unwrap_or(0.0),
                },
                RawTimeFnType::Polynomial => {
                    TimeFn::Polynomial(t.coefficients.clone().ok_or_else(|| {
                        ctx.err(
                            format!("{key}.coefficients"),
                            "missing key `coefficients`: [c0, c1, ...] of c0 + c1 t + ...",
                        )
                    })?)
                }
                RawTimeFnType::SmoothStep => TimeFn::SmoothStep {
                    t0: need(t.t0, "t0")?,
                    t1: need(t.t1, "t1")?,
                    v0: t.v0.unwrap_or(0.0),
                    v1: t.v1.unwrap_or(1.0),
                },
                RawTimeFnType::SpinUp => TimeFn::SpinUp {
                    omega: need(t.omega, "omega")?,
                    duration: need(t.duration, "duration")?,
                },
            }
        }
    };
    t.validate().map_err(|m| ctx.err(key, m))?;
    Ok(t)
}

pub(super) fn orientation(
    ctx: &Ctx,
    key: &str,
    o: &Option<RawOrientation>,
) -> Result<Quat, ScenarioError> {
    let Some(o) = o else {
        return Ok(Quat::new(1.0, 0.0, 0.0, 0.0));
    };
    let given = [
        o.axis.is_some() || o.angle.is_some(),
        o.euler_parameters.is_some(),
        o.matrix.is_some(),
    ];
    if given.iter().filter(|g| **g).count() != 1 {
        return Err(ctx.err(key, "expected exactly one of { axis = [x, y, z], angle = rad }, { euler_parameters = [e0, e1, e2, e3] } or { matrix = [[...], [...], [...]] } (columns: body axes in global coordinates)"));
    }
    if let Some(e) = o.euler_parameters {
        let q = Quat::new(e[0], e[1], e[2], e[3]);
        if !(q.norm() > 0.0 && q.norm().is_finite()) {
            return Err(ctx.err(
                format!("{key}.euler_parameters"),
                "expected four finite numbers, not all zero",
            ));
        }
        return Ok(q / q.norm());
    }
    if let Some(m) = o.matrix {
        let a = M3::from_fn(|i, j| m[i][j]);
        if (a.transpose() * a - M3::identity()).norm() > 1e-6 || a.determinant() < 0.0 {
            return Err(ctx.err(
                format!("{key}.matrix"),
                "expected a proper rotation matrix (orthonormal, determinant +1, within 1e-6)",
            ));
        }
        return Ok(from_matrix(&a));
    }
    let axis = o.axis.ok_or_else(|| {
        ctx.err(
            format!("{key}.axis"),
            "missing key `axis` (a 3-vector) next to `angle`",
        )
    })?;
    let angle = o.angle.ok_or_else(|| {
        ctx.err(
            format!("{key}.angle"),
            "missing key `angle` [rad] next to `axis`",
        )
    })?;
    if vec3(axis).norm() == 0.0 && angle != 0.0 {
        return Err(ctx.err(format!("{key}.axis"), "expected a non-zero axis"));
    }
    Ok(from_axis_angle(&vec3(axis), angle))
}

/// Resolves a marker table: the ground (a global point, by default
/// `default_point`), an interface master node or a point of a body. The frame
/// axes are given in global coordinates at the initial state `q`.
pub(super) fn marker(
    ctx: &Ctx,
    sys: &System,
    q: &[f64],
    key: &str,
    m: &RawMarker,
    axes_global: &M3,
    default_point: Option<V3>,
) -> Result<Marker, ScenarioError> {
    let body = m.body.as_deref().unwrap_or("ground");
    if body == "ground" {
        if m.interface.is_some() {
            return Err(ctx.err(
                format!("{key}.interface"),
                "the ground has no interfaces; give `point = [x, y, z]` (global) or a body",
            ));
        }
        let p = match (m.point, default_point) {
            (Some(p), _) => vec3(p),
            (None, Some(p)) => p,
            (None, None) => {
                return Err(ctx.err(
                    format!("{key}.point"),
                    "missing key `point = [x, y, z]` (global position on the ground)",
                ))
            }
        };
        return Ok(Marker::ground(p, *axes_global));
    }
    let bi = sys.body_index(body).ok_or_else(|| {
        let names: Vec<&str> = sys.bodies.iter().map(|b| b.name.as_str()).collect();
        ctx.err(
            format!("{key}.body"),
            format!(
                "no body called \"{body}\" (expected \"ground\" or one of: {})",
                names.join(", ")
            ),
        )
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
                ctx.err(
                    format!("{key}.interface"),
                    format!(
                        "body \"{body}\" has no interface \"{name}\" (available: {})",
                        if names.is_empty() {
                            "none".to_string()
                        } else {
                            names.join(", ")
                        }
                    ),
                )
            })?;
            Ok(Marker::interface(bi, b, ii, local))
        }
        (None, p) => Ok(Marker::body_point(
            bi,
            b,
            vec3(p.unwrap_or([0.0; 3])),
            local,
        )),
    }
}
