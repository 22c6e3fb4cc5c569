//! Markers (points with frames on bodies or the ground) and joints: the
//! constraint equations `C(q, t) = 0` of eq. (9), their Jacobians `C_q` and
//! reactions `C_qᵀ λ`.
//!
//! A body marker sits at an interface master node (position `ū₀ + Φ_t q_f`,
//! small rotation `ψ = Φ_r q_f`) or at a point fixed in the body frame. Its
//! global position, frame and their derivatives with respect to the body
//! coordinates `q = [R, θ, q_f]` are (eq. 19)
//!
//! ```text
//! p = R + A ū,            ∂p/∂q = [I, −A ũ Ḡ, A Φ_t]
//! a_k = A (ā_k + ψ × ā_k), ∂a_k/∂q = [0, −A ã_k,b Ḡ, −A ā̃_k Φ_r]   (ā_k,b = ā_k + ψ × ā_k)
//! δφ = [0, A Ḡ, A Φ_r] δq  (global small rotation)
//! ```
//!
//! Joint equations between marker `a` (first body) and `b` (second body or
//! the ground), with frames `[x, y, z]` (z the joint axis):
//!
//! | joint | equations |
//! |---|---|
//! | spherical | `p_a − p_b = 0` (3) |
//! | revolute | spherical + `z_a·x_b = 0`, `z_a·y_b = 0` (5) |
//! | fixed | spherical + `x_a·y_b = 0`, `y_a·z_b = 0`, `z_a·x_b = 0` (6) |
//! | prismatic | `x_a·y_b`, `y_a·z_b`, `z_a·x_b`, `(p_a − p_b)·x_b`, `(p_a − p_b)·y_b` (5) |
//! | rotation driver (revolute with `angle(t)`) | revolute + `cos φ (x_a·y_b) − sin φ (x_a·x_b) = 0` (6) |
//!
//! The driver makes `a` turn by `φ(t)` about `z_b` relative to `b`:
//! `x_a = cos φ x_b + sin φ y_b`.

use super::bodies::SimBody;
use super::kinematics::{g_bar, rotation, skew, Quat, M3, V3};
use super::timefn::TimeFn;

/// A point with a frame on a body or on the ground.
#[derive(Clone, Debug)]
pub struct Marker {
    /// Body index, `None` for the ground.
    pub body: Option<usize>,
    /// Undeformed position: body frame (body) or global (ground) \[m\].
    pub point: V3,
    /// Translation shapes (3 × m, row-major; empty = rigidly attached).
    pub translation: Vec<f64>,
    /// Rotation shapes (3 × m, row-major; empty = rigidly attached).
    pub rotation: Vec<f64>,
    /// Frame axes (columns): body axes (body) or global (ground).
    pub axes: M3,
    /// Human-readable description for messages, e.g. `beam.tip`.
    pub label: String,
    /// Index of the body's interface whose master node this is (`None`
    /// for the ground and for body points). Loads at an interface marker
    /// enter its body's geometric stiffening ([`super::stiffening`]).
    pub interface: Option<usize>,
}

impl Marker {
    /// A marker on the ground.
    pub fn ground(point: V3, axes: M3) -> Self {
        Marker {
            body: None,
            point,
            translation: Vec::new(),
            rotation: Vec::new(),
            axes,
            label: "ground".into(),
            interface: None,
        }
    }

    /// A point fixed in the frame of body `body`.
    pub fn body_point(body: usize, b: &SimBody, point: V3, axes: M3) -> Self {
        Marker {
            body: Some(body),
            point,
            translation: Vec::new(),
            rotation: Vec::new(),
            axes,
            label: format!("{}.pt_{}_{}_{}", b.name, point.x, point.y, point.z),
            interface: None,
        }
    }

    /// The interface master node `iface` of body `body`.
    pub fn interface(body: usize, b: &SimBody, iface: usize, axes: M3) -> Self {
        let i = &b.interfaces[iface];
        let nm = b.nm();
        let rows = |m: &faer::Mat<f64>| {
            (0..3)
                .flat_map(|r| (0..nm).map(move |c| m[(r, c)]))
                .collect::<Vec<_>>()
        };
        Marker {
            body: Some(body),
            point: V3::from(i.position),
            translation: rows(&i.translation),
            rotation: rows(&i.rotation),
            axes,
            label: format!("{}.{}", b.name, i.name),
            interface: Some(iface),
        }
    }
}

/// A marker's global position, frame, velocity and their derivatives with
/// respect to its body's coordinates (empty for the ground).
#[derive(Clone, Debug, Default)]
pub struct MarkerEval {
    /// Position p.
    pub p: V3,
    /// Position in the body frame, `ū = ū₀ + Φ_t q_f` (body markers).
    pub local: V3,
    /// Frame axes (columns) in global coordinates.
    pub axes: M3,
    /// ∂p/∂q, one column per body coordinate.
    pub dp: Vec<V3>,
    /// ∂a_k/∂q for k = x, y, z.
    pub dax: [Vec<V3>; 3],
    /// Global rotation Jacobian δφ/δq.
    pub drot: Vec<V3>,
    /// Velocity ṗ.
    pub vel: V3,
    /// Angular velocity.
    pub omega: V3,
}

impl MarkerEval {
    /// Evaluates marker `m` for body coordinates `q`, velocities `v`
    /// (`bodies` gives the body; unused for the ground).
    pub fn update(&mut self, m: &Marker, body: Option<&SimBody>, q: &[f64], v: &[f64]) {
        let Some(b) = body else {
            self.p = m.point;
            self.local = m.point;
            self.axes = m.axes;
            self.vel = V3::zeros();
            self.omega = V3::zeros();
            self.dp.clear();
            self.drot.clear();
            self.dax.iter_mut().for_each(|d| d.clear());
            return;
        };
        let nm = b.nm();
        let nq = 7 + nm;
        let theta = Quat::new(q[3], q[4], q[5], q[6]);
        let a = rotation(&theta);
        let gb = g_bar(&theta);
        let qf = &q[7..nq];
        let mut ub = m.point;
        let mut psi = V3::zeros();
        let flex = !m.translation.is_empty();
        if flex {
            for c in 0..nm {
                ub += V3::new(
                    m.translation[c],
                    m.translation[nm + c],
                    m.translation[2 * nm + c],
                ) * qf[c];
                psi += V3::new(m.rotation[c], m.rotation[nm + c], m.rotation[2 * nm + c]) * qf[c];
            }
        }
        let axes_b = m.axes + skew(&psi) * m.axes;
        self.p = V3::new(q[0], q[1], q[2]) + a * ub;
        self.local = ub;
        self.axes = a * axes_b;
        self.dp.resize(nq, V3::zeros());
        self.drot.resize(nq, V3::zeros());
        for d in self.dax.iter_mut() {
            d.resize(nq, V3::zeros());
        }
        for k in 0..3 {
            self.dp[k] = V3::ith(k, 1.0);
            self.drot[k] = V3::zeros();
            for d in self.dax.iter_mut() {
                d[k] = V3::zeros();
            }
        }
        for i in 0..4 {
            let gi = V3::new(gb[(0, i)], gb[(1, i)], gb[(2, i)]);
            self.dp[3 + i] = a * gi.cross(&ub);
            self.drot[3 + i] = a * gi;
            for k in 0..3 {
                self.dax[k][3 + i] = a * gi.cross(&axes_b.column(k).into_owned());
            }
        }
        for c in 0..nm {
            if flex {
                let t = V3::new(
                    m.translation[c],
                    m.translation[nm + c],
                    m.translation[2 * nm + c],
                );
                let r = V3::new(m.rotation[c], m.rotation[nm + c], m.rotation[2 * nm + c]);
                self.dp[7 + c] = a * t;
                self.drot[7 + c] = a * r;
                for k in 0..3 {
                    self.dax[k][7 + c] = a * r.cross(&m.axes.column(k).into_owned());
                }
            } else {
                self.dp[7 + c] = V3::zeros();
                self.drot[7 + c] = V3::zeros();
                for k in 0..3 {
                    self.dax[k][7 + c] = V3::zeros();
                }
            }
        }
        let mut vel = V3::zeros();
        let mut om = V3::zeros();
        for j in 0..nq {
            vel += self.dp[j] * v[j];
            om += self.drot[j] * v[j];
        }
        self.vel = vel;
        self.omega = om;
    }
}

/// Kind of joint.
#[derive(Clone, Debug, PartialEq)]
pub enum JointKind {
    /// All six relative motions locked.
    Fixed,
    /// Relative translation locked.
    Spherical,
    /// Rotation about the joint axis z free.
    Revolute,
    /// Translation along the joint axis z free.
    Prismatic,
    /// Revolute whose rotation angle follows `φ(t)` \[rad\].
    RotationDriver(TimeFn),
}

impl JointKind {
    /// Number of constraint equations.
    pub fn equations(&self) -> usize {
        match self {
            JointKind::Fixed | JointKind::RotationDriver(_) => 6,
            JointKind::Spherical => 3,
            JointKind::Revolute | JointKind::Prismatic => 5,
        }
    }

    /// Lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            JointKind::Fixed => "fixed",
            JointKind::Spherical => "spherical",
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
            JointKind::RotationDriver(_) => "rotation driver",
        }
    }
}

/// A joint between marker `a` and marker `b`.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: JointKind,
    /// First marker (on a body).
    pub a: Marker,
    /// Second marker (body or ground).
    pub b: Marker,
}

/// One constraint equation's value and gradients with respect to the
/// coordinates of body a and body b.
pub(crate) struct EqOut<'a> {
    pub value: &'a mut f64,
    pub ja: &'a mut [f64],
    pub jb: &'a mut [f64],
}

impl Joint {
    /// Evaluates the equations: `values[e]`, `ja[e * na + j]`, `jb[e * nb + j]`.
    pub(crate) fn evaluate(
        &self,
        ea: &MarkerEval,
        eb: &MarkerEval,
        t: f64,
        values: &mut [f64],
        ja: &mut [f64],
        jb: &mut [f64],
    ) {
        let na = ea.dp.len();
        let nb = eb.dp.len();
        let mut e = 0usize;
        let mut next = |f: &mut dyn FnMut(EqOut)| {
            f(EqOut {
                value: &mut values[e],
                ja: &mut ja[e * na..(e + 1) * na],
                jb: &mut jb[e * nb..(e + 1) * nb],
            });
            e += 1;
        };
        let pos = |k: usize, o: EqOut| {
            *o.value = ea.p[k] - eb.p[k];
            for (j, d) in ea.dp.iter().enumerate() {
                o.ja[j] = d[k];
            }
            for (j, d) in eb.dp.iter().enumerate() {
                o.jb[j] = -d[k];
            }
        };
        // u_a · w_b with u = axis ka of a, w = axis kb of b.
        let perp = |ka: usize, kb: usize, o: EqOut| {
            let u = ea.axes.column(ka).into_owned();
            let w = eb.axes.column(kb).into_owned();
            *o.value = u.dot(&w);
            for (j, d) in ea.dax[ka].iter().enumerate() {
                o.ja[j] = w.dot(d);
            }
            for (j, d) in eb.dax[kb].iter().enumerate() {
                o.jb[j] = u.dot(d);
            }
        };
        // (p_a − p_b) · w_b.
        let slide = |kb: usize, o: EqOut| {
            let d = ea.p - eb.p;
            let w = eb.axes.column(kb).into_owned();
            *o.value = d.dot(&w);
            for (j, dp) in ea.dp.iter().enumerate() {
                o.ja[j] = w.dot(dp);
            }
            for j in 0..eb.dp.len() {
                o.jb[j] = -w.dot(&eb.dp[j]) + d.dot(&eb.dax[kb][j]);
            }
        };
        match &self.kind {
            JointKind::Spherical => {
                for k in 0..3 {
                    next(&mut |o| pos(k, o));
                }
            }
            JointKind::Revolute | JointKind::RotationDriver(_) => {
                for k in 0..3 {
                    next(&mut |o| pos(k, o));
                }
                next(&mut |o| perp(2, 0, o));
                next(&mut |o| perp(2, 1, o));
                if let JointKind::RotationDriver(f) = &self.kind {
                    let phi = f.value(t);
                    let (s, c) = phi.sin_cos();
                    next(&mut |o| {
                        let xa = ea.axes.column(0).into_owned();
                        let xb = eb.axes.column(0).into_owned();
                        let yb = eb.axes.column(1).into_owned();
                        *o.value = c * xa.dot(&yb) - s * xa.dot(&xb);
                        let w = c * yb - s * xb;
                        for (j, d) in ea.dax[0].iter().enumerate() {
                            o.ja[j] = w.dot(d);
                        }
                        for j in 0..eb.dp.len() {
                            o.jb[j] = xa.dot(&(c * eb.dax[1][j] - s * eb.dax[0][j]));
                        }
                    });
                }
            }
            JointKind::Fixed => {
                for k in 0..3 {
                    next(&mut |o| pos(k, o));
                }
                next(&mut |o| perp(0, 1, o));
                next(&mut |o| perp(1, 2, o));
                next(&mut |o| perp(2, 0, o));
            }
            JointKind::Prismatic => {
                next(&mut |o| perp(0, 1, o));
                next(&mut |o| perp(1, 2, o));
                next(&mut |o| perp(2, 0, o));
                next(&mut |o| slide(0, o));
                next(&mut |o| slide(1, o));
            }
        }
        debug_assert_eq!(e, self.kind.equations());
    }
}
