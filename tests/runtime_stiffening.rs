//! Geometric stiffening at run time with synthetic bodies: the loads `p_j`
//! against statics and kinematics computed independently (equilibrium of
//! the whole body, the prescribed rotation, the applied loads), a static
//! deflection with `K_eff`, the frequency of a spinning one-mode body
//! against `k + Ω² k̄_G`, and "no loads, no change".

#![allow(clippy::needless_range_loop)]

mod runtime_support;

use faer::Mat;
use ffr_reduce::body::{Interface, LoadCase, Stiffening, StiffeningCase};
use ffr_reduce::runtime::kinematics::{frame_from_axis, from_axis_angle, rotation, M3, V3};
use ffr_reduce::runtime::{
    BodyInit, Force, Integrator, Joint, JointKind, Marker, Options, SimBody, System, TimeFn, VecFn,
};
use nalgebra::{DMatrix, DVector};
use runtime_support::{beam_model, diag, state_of, FeModel, Rng};

/// Index of `load` in `LoadCase::all(["root", "tip"])`.
fn idx(load: &LoadCase) -> usize {
    LoadCase::all(["root", "tip"])
        .iter()
        .position(|c| c == load)
        .unwrap()
}

/// Stiffening with every case of a two-interface body; `fill(case)` gives
/// each case's matrix (None = zero).
fn stiffening(nm: usize, mut fill: impl FnMut(&LoadCase) -> Option<Mat<f64>>) -> Stiffening {
    Stiffening {
        cases: LoadCase::all(["root", "tip"])
            .into_iter()
            .map(|load| StiffeningCase {
                matrix: fill(&load).unwrap_or_else(|| Mat::zeros(nm, nm)),
                load,
            })
            .collect(),
    }
}

/// A random symmetric m × m matrix of size `s`.
fn sym(rng: &mut Rng, m: usize, s: f64) -> Mat<f64> {
    let a = Mat::from_fn(m, m, |_, _| s * rng.next());
    Mat::from_fn(m, m, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

/// The 4-mode beam of the joint tests (1 m along x, 6 kg, clamped shapes at
/// x = 0) with interfaces "root" (x = 0) and "tip".
fn beam() -> (FeModel, SimBody) {
    let fe = beam_model(5, 1.0, 0.1, 6.0, 4);
    let k = diag(&[6.0f64, 7.0, 40.0, 45.0].map(|f| (2.0 * std::f64::consts::PI * f).powi(2)));
    let inv = fe.invariants(k, diag(&[0.0; 4]));
    let mut rng = Rng::new(3);
    let rot = Mat::from_fn(3, 4, |_, _| 0.3 * rng.next());
    let root = Interface {
        name: "root".into(),
        coupling: ffr_reduce::reduce::Coupling::Rbe2,
        position: [0.0; 3],
        translation: Mat::zeros(3, 4),
        rotation: Mat::zeros(3, 4),
    };
    let tip = fe.node_interface("tip", fe.n() - 2, rot);
    let b = SimBody::from_invariants("beam", &inv, vec![root, tip]).unwrap();
    (fe, b)
}

fn opts(h: f64) -> Options {
    Options {
        step: h,
        ..Default::default()
    }
}

fn v3(v: &[f64]) -> V3 {
    V3::new(v[0], v[1], v[2])
}

fn close(a: &V3, b: &V3, tol: f64, what: &str) {
    assert!(
        (a - b).norm() <= tol * b.norm().max(1e-300),
        "{what}: {a:?} vs {b:?} (difference {:.3e})",
        (a - b).norm()
    );
}

/// The beam clamped at its root to `base` (the ground, or a rigid body fixed
/// to the ground; the beam is marker b there), tilted, under gravity, at
/// its static deflection with `K_eff = K + Σ p_j K̄_G^j` computed here from
/// `p_acc = −ḡ` and the root reaction `p_F = −m ḡ` (whole-body
/// equilibrium). The integrator keeps it there, so the residual uses the
/// physical multipliers and these `p`, and the loads it reports are those of
/// statics: the root force `−m ḡ` and moment `−(c − x_root) × m ḡ`.
#[test]
fn clamped_beam_at_rest_carries_its_weight_at_the_root() {
    for on_base in [false, true] {
        let (_, mut b) = beam();
        let nm = b.nm();
        let mut rng = Rng::new(11);
        // Stiffening of the accelerations and the root forces only, so that
        // the static solution is linear; the other cases get matrices too
        // (their loads vanish at rest).
        let st = stiffening(nm, |c| match c {
            LoadCase::Interface { interface, dof } if interface == "root" && *dof >= 3 => None,
            LoadCase::Interface { interface, .. } if interface == "tip" => None,
            LoadCase::Interface { .. } => Some(sym(&mut rng, nm, 4.0)),
            _ => Some(sym(&mut rng, nm, 20.0)),
        });
        b.set_stiffening(&st).unwrap();
        let g = V3::new(0.0, 0.0, -9.81);
        let mut sys = System::new([g.x, g.y, g.z]);
        let theta = from_axis_angle(&V3::new(0.3, 1.0, 0.2), 0.4);
        let a0 = rotation(&theta);
        let gb = a0.transpose() * g;
        let mass = b.inertia.mass;
        // Static deflection: (K + Σ p_j K̄_j) q_f = S̄ᵀ ḡ.
        let mut keff = DMatrix::from_fn(nm, nm, |r, c| b.k_ff[c * nm + r]);
        let kg = |load: LoadCase| {
            let j = idx(&load);
            DMatrix::from_fn(nm, nm, |r, c| st.cases[j].matrix[(r, c)])
        };
        for k in 0..3u8 {
            keff += kg(LoadCase::Acceleration { axis: k }) * (-gb[k as usize]);
            keff += kg(LoadCase::Interface {
                interface: "root".into(),
                dof: k,
            }) * (-mass * gb[k as usize]);
        }
        let kplain = DMatrix::from_fn(nm, nm, |r, c| b.k_ff[c * nm + r]);
        let sg = DVector::from_fn(nm, |c, _| {
            (0..3).map(|k| b.inertia.s_bar[k][c] * gb[k]).sum::<f64>()
        });
        let qf = keff.clone().lu().solve(&sg).unwrap();
        let q_plain = kplain.lu().solve(&sg).unwrap();
        assert!(
            (&qf - &q_plain).norm() > 0.05 * q_plain.norm(),
            "the stiffening must change the deflection"
        );
        let mut inits = Vec::new();
        let bi = if on_base {
            sys.add_body(
                SimBody::rigid(
                    "base",
                    2.0,
                    [0.0; 3],
                    [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]],
                )
                .unwrap(),
            );
            inits.push(BodyInit::default());
            1
        } else {
            0
        };
        sys.add_body(b);
        inits.push(BodyInit {
            orientation: theta,
            modal: qf.iter().copied().collect(),
            ..Default::default()
        });
        let st0 = state_of(&sys, &inits);
        let root = Marker::interface(bi, &sys.bodies[bi], 0, M3::identity());
        if on_base {
            let base = Marker::body_point(0, &sys.bodies[0], V3::zeros(), a0);
            sys.add_joint(Joint {
                name: "base".into(),
                kind: JointKind::Fixed,
                a: Marker::body_point(0, &sys.bodies[0], V3::zeros(), M3::identity()),
                b: Marker::ground(V3::zeros(), M3::identity()),
            })
            .unwrap();
            sys.add_joint(Joint {
                name: "clamp".into(),
                kind: JointKind::Fixed,
                a: base,
                b: root,
            })
            .unwrap();
        } else {
            sys.add_joint(Joint {
                name: "clamp".into(),
                kind: JointKind::Fixed,
                a: root,
                b: Marker::ground(V3::zeros(), a0),
            })
            .unwrap();
        }
        let mut it = Integrator::new(sys, st0, opts(1e-3)).unwrap();
        for _ in 0..200 {
            it.step().unwrap();
        }
        let o = it.sys.bodies[bi].offset;
        let q_now = &it.state.q[o + 7..o + 7 + nm];
        let dev = (0..nm)
            .map(|c| (q_now[c] - qf[c]).abs())
            .fold(0.0, f64::max);
        assert!(
            dev < 1e-9 * qf.amax(),
            "on_base {on_base}: the static deflection drifts by {dev:.3e} (of {:.3e})",
            qf.amax()
        );
        let s = it.state.clone();
        let p = it.sys.stiffening_loads(s.t, &s.q, &s.v, &s.qdd, &s.lambda)[bi].clone();
        let inv = &it.sys.bodies[bi].inertia;
        let mut c = inv.s0;
        for k in 0..3 {
            for m in 0..nm {
                c[k] += inv.s_bar[k][m] * q_now[m];
            }
        }
        c /= mass;
        let root_f = idx(&LoadCase::Interface {
            interface: "root".into(),
            dof: 0,
        });
        close(&v3(&p[0..3]), &(-gb), 1e-9, "acceleration minus gravity");
        close(&v3(&p[root_f..]), &(-mass * gb), 1e-8, "root force");
        close(
            &v3(&p[root_f + 3..]),
            &(-c.cross(&(mass * gb))),
            1e-8,
            "root moment",
        );
        assert!(p[3..12].iter().all(|x| x.abs() < 1e-9), "{p:?}");
        assert!(p[root_f + 6..].iter().all(|x| *x == 0.0), "tip: {p:?}");
    }
}

/// A rotation driver turns the beam at a constant rate Ω about the global
/// z axis through its root, tilted: the centrifugal coefficients are
/// `ω̄_i ω̄_j` with `ω̄ = Ω A₀ᵀ ẑ`, the angular accelerations vanish; the
/// reaction at a body point (not an interface) does not enter.
#[test]
fn spinning_beam_has_centrifugal_loads() {
    let (_, mut b) = beam();
    let nm = b.nm();
    b.set_stiffening(&stiffening(nm, |_| None)).unwrap();
    let omega = 5.0;
    let mut sys = System::new([0.0; 3]);
    let theta = from_axis_angle(&V3::new(1.0, 0.2, 0.0), 0.5);
    let a0 = rotation(&theta);
    sys.add_body(b);
    let st0 = state_of(
        &sys,
        &[BodyInit {
            orientation: theta,
            angular_velocity: V3::new(0.0, 0.0, omega),
            ..Default::default()
        }],
    );
    let axes = frame_from_axis(&V3::z());
    sys.add_joint(Joint {
        name: "drive".into(),
        kind: JointKind::RotationDriver(TimeFn::Polynomial(vec![0.0, omega])),
        a: Marker::body_point(0, &sys.bodies[0], V3::zeros(), a0.transpose() * axes),
        b: Marker::ground(V3::zeros(), axes),
    })
    .unwrap();
    let it = Integrator::new(sys, st0, opts(1e-3)).unwrap();
    let mut it = it;
    let s = it.state.clone();
    let p = it.sys.stiffening_loads(s.t, &s.q, &s.v, &s.qdd, &s.lambda)[0].clone();
    let wb = omega * a0.transpose() * V3::z();
    // The centrifugal loads come from the projected velocities (exact to
    // round-off); the (zero) accelerations from the initial accelerations,
    // whose constraint term is a second difference (step 1e-4 in time):
    // accurate to ~1e-8 Ω².
    for c in LoadCase::inertial() {
        let (expected, tol) = match c {
            LoadCase::Centrifugal { i, j } => (wb[i as usize] * wb[j as usize], 1e-12),
            _ => (0.0, 1e-6),
        };
        let j = idx(&c);
        assert!(
            (p[j] - expected).abs() < tol * omega * omega,
            "{}: {} vs {expected}",
            c.name(),
            p[j]
        );
    }
    assert!(p[12..].iter().all(|x| *x == 0.0), "{p:?}");
}

/// Point loads at an interface are its `p` in body axes (global and
/// follower), and a load at a body point is no interface load.
#[test]
fn point_loads_at_an_interface_are_its_loads() {
    for follower in [false, true] {
        let (_, mut b) = beam();
        let nm = b.nm();
        b.set_stiffening(&stiffening(nm, |_| None)).unwrap();
        let mut sys = System::new([0.0; 3]);
        let theta = from_axis_angle(&V3::new(0.2, -0.4, 1.0), 0.7);
        let a0 = rotation(&theta);
        sys.add_body(b);
        let st0 = state_of(
            &sys,
            &[BodyInit {
                orientation: theta,
                ..Default::default()
            }],
        );
        let (f, t) = (V3::new(3.0, -2.0, 5.0), V3::new(-0.5, 0.7, 0.2));
        let tip = Marker::interface(0, &sys.bodies[0], 1, M3::identity());
        let point = Marker::body_point(0, &sys.bodies[0], V3::new(0.5, 0.0, 0.0), M3::identity());
        for (name, marker, scale) in [("tip", tip, 1.0), ("mid", point, 10.0)] {
            sys.add_force(Force::Point {
                name: name.into(),
                marker,
                force: Some(VecFn::Scaled(f * scale, TimeFn::Constant(1.0))),
                torque: Some(VecFn::Scaled(t * scale, TimeFn::Constant(1.0))),
                follower,
            })
            .unwrap();
        }
        let mut it = Integrator::new(sys, st0, opts(1e-3)).unwrap();
        let s = it.state.clone();
        let p = it.sys.stiffening_loads(s.t, &s.q, &s.v, &s.qdd, &s.lambda)[0].clone();
        let (fb, tb) = if follower {
            (f, t)
        } else {
            (a0.transpose() * f, a0.transpose() * t)
        };
        let k = idx(&LoadCase::Interface {
            interface: "tip".into(),
            dof: 0,
        });
        close(&v3(&p[k..]), &fb, 1e-12, "tip force");
        close(&v3(&p[k + 3..]), &tb, 1e-12, "tip moment");
        assert!(p[12..18].iter().all(|x| *x == 0.0), "root: {p:?}");
    }
}

/// A one-mode body (shape along z only, so that a spin about z neither
/// softens nor loads it) with `K̄_G` of the centrifugal case ω_z ω_z set by
/// hand, spun at Ω by a rotation driver: the period measured from the
/// motion follows `ω² = (k + Ω² k̄) / m_ff`, for stiffening (k̄ > 0) and
/// softening (k̄ < 0); without stiffening it stays `k / m_ff`.
#[test]
fn spinning_one_mode_body_follows_k_plus_omega_squared_kg() {
    let mut fe = beam_model(5, 1.0, 0.1, 6.0, 1);
    for i in 0..fe.n() {
        fe.phi[3 * i][0] = 0.0;
        fe.phi[3 * i + 1][0] = 0.0;
    }
    fe.orthonormalise(&[]);
    let k = (2.0 * std::f64::consts::PI * 8.0f64).powi(2);
    let inv = fe.invariants(diag(&[k]), diag(&[0.0]));
    let omega = 6.0;
    let zz = LoadCase::Centrifugal { i: 2, j: 2 };
    for kbar in [0.0, 0.4 * k / (omega * omega), -0.3 * k / (omega * omega)] {
        for on in [true, false] {
            let mut b = SimBody::from_invariants("blade", &inv, vec![]).unwrap();
            let st = Stiffening {
                cases: LoadCase::inertial()
                    .into_iter()
                    .map(|load| StiffeningCase {
                        matrix: Mat::from_fn(1, 1, |_, _| if load == zz { kbar } else { 0.0 }),
                        load,
                    })
                    .collect(),
            };
            b.set_stiffening(&st).unwrap();
            if !on {
                b.disable_stiffening();
            }
            let mff = b.inertia.m_ff[0];
            let mut sys = System::new([0.0; 3]);
            sys.add_body(b);
            let st0 = state_of(
                &sys,
                &[BodyInit {
                    angular_velocity: V3::new(0.0, 0.0, omega),
                    modal: vec![1e-3],
                    ..Default::default()
                }],
            );
            let axes = frame_from_axis(&V3::z());
            sys.add_joint(Joint {
                name: "drive".into(),
                kind: JointKind::RotationDriver(TimeFn::Polynomial(vec![0.0, omega])),
                a: Marker::body_point(0, &sys.bodies[0], V3::zeros(), axes),
                b: Marker::ground(V3::zeros(), axes),
            })
            .unwrap();
            let w_expected = ((k + if on { omega * omega * kbar } else { 0.0 }) / mff).sqrt();
            let h = 2e-3 / w_expected * 2.0 * std::f64::consts::PI / 8.0;
            let mut it = Integrator::new(sys, st0, opts(h)).unwrap();
            // Upward zero crossings of q_f over ~6 periods, linearly interpolated.
            let mut crossings = Vec::new();
            let mut prev = (it.state.t, it.state.q[7]);
            while crossings.len() < 7 {
                it.step().unwrap();
                let cur = (it.state.t, it.state.q[7]);
                if prev.1 < 0.0 && cur.1 >= 0.0 {
                    crossings.push(prev.0 + (cur.0 - prev.0) * prev.1 / (prev.1 - cur.1));
                }
                prev = cur;
            }
            let period = (crossings[6] - crossings[0]) / 6.0;
            let w = 2.0 * std::f64::consts::PI / period;
            assert!(
                (w / w_expected - 1.0).abs() < 1e-4,
                "k̄ = {kbar}, stiffening {on}: ω = {w}, expected {w_expected}"
            );
        }
    }
}

/// A free body without gravity, rotation or forces, vibrating in a
/// "breathing" mode of its cross-sections (`φ = (0, y, z) s(x)`, exactly
/// symmetric, so that the mode moves neither the centre of mass nor the
/// frame; axes aligned with the global ones, so that `θᵀθ = 1` holds
/// exactly): its loads vanish, and with stiffening (every case, large
/// random `K̄_G`) the trajectory is that without. Not bitwise: the Newton
/// matrix holds `∂/∂q̈` of the stiffening forces (`K̄_G q_f`, not zero at
/// zero loads), which changes the round-off of the iterates; the frame
/// moves by round-off (1e-20 m) and the loads stay round-off (1e-16).
#[test]
fn no_loads_no_change() {
    let mut fe = beam_model(5, 1.0, 0.1, 6.0, 1);
    for i in 0..fe.n() {
        let x = fe.x[i];
        fe.phi[3 * i] = vec![0.0];
        fe.phi[3 * i + 1] = vec![x[1] * (1.0 + x[0])];
        fe.phi[3 * i + 2] = vec![x[2] * (1.0 + x[0])];
    }
    fe.orthonormalise(&[]);
    let k = diag(&[(2.0 * std::f64::consts::PI * 30.0f64).powi(2)]);
    let inv = fe.invariants(k, diag(&[0.0]));
    let tip = fe.node_interface("tip", fe.n() - 2, Mat::zeros(3, 1));
    let root = fe.node_interface("root", 1, Mat::zeros(3, 1));
    let mut rng = Rng::new(7);
    let st = stiffening(1, |_| {
        Some(Mat::from_fn(1, 1, |_, _| 50.0 * (1.0 + rng.next())))
    });
    let mut runs = Vec::new();
    for on in [true, false] {
        let mut b =
            SimBody::from_invariants("beam", &inv, vec![root.clone(), tip.clone()]).unwrap();
        b.set_stiffening(&st).unwrap();
        if !on {
            b.disable_stiffening();
        }
        let mut sys = System::new([0.0; 3]);
        sys.add_body(b);
        let st0 = state_of(
            &sys,
            &[BodyInit {
                position: V3::new(0.1, -0.2, 0.3),
                modal: vec![2e-3],
                ..Default::default()
            }],
        );
        let mut it = Integrator::new(sys, st0, opts(5e-4)).unwrap();
        let q0 = it.state.q.clone();
        let mut traj = Vec::new();
        let mut qf_min = 0.0f64;
        for _ in 0..400 {
            it.step().unwrap();
            traj.extend(it.state.q.iter().copied());
            qf_min = qf_min.min(it.state.q[7]);
        }
        assert!(qf_min < -1.9e-3, "the mode vibrates");
        let moved = (0..7)
            .map(|k| (it.state.q[k] - q0[k]).abs())
            .fold(0.0, f64::max);
        assert!(moved < 1e-18, "the frame stays at rest: {moved:e}");
        if on {
            let s = it.state.clone();
            let p = &it.sys.stiffening_loads(s.t, &s.q, &s.v, &s.qdd, &s.lambda)[0];
            assert!(p.len() == 24 && p.iter().all(|x| x.abs() < 1e-15), "{p:?}");
        }
        runs.push((traj, it.stats));
    }
    let d = (runs[0].0.iter().zip(&runs[1].0))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-16, "the trajectories differ by {d:e}");
    assert_eq!(runs[0].1, runs[1].1, "same Newton iterations and matrices");
}

/// Resolution errors name the case: a wrong shape, an unknown interface.
#[test]
fn bad_stiffening_is_rejected() {
    let (_, mut b) = beam();
    let wrong = Stiffening {
        cases: vec![StiffeningCase {
            load: LoadCase::Acceleration { axis: 0 },
            matrix: Mat::zeros(3, 3),
        }],
    };
    let e = b.set_stiffening(&wrong).unwrap_err();
    assert!(e.contains("acceleration_x") && e.contains("4×4"), "{e}");
    let unknown = Stiffening {
        cases: vec![StiffeningCase {
            load: LoadCase::Interface {
                interface: "hub".into(),
                dof: 1,
            },
            matrix: Mat::zeros(4, 4),
        }],
    };
    let e = b.set_stiffening(&unknown).unwrap_err();
    assert!(e.contains("hub"), "{e}");
}

/// The derivatives of the stiffening forces with respect to `q̈` and `λ`
/// that the Newton matrix adds equal central differences of the residual
/// (minus `M` and `C_qᵀ`), for a beam on a rotation driver and a spherical
/// joint at its tip, at a random state.
#[test]
fn stiffening_tangent_matches_differences() {
    let (_, mut b) = beam();
    let nm = b.nm();
    let mut rng = Rng::new(21);
    b.set_stiffening(&stiffening(nm, |_| Some(sym(&mut rng, nm, 30.0))))
        .unwrap();
    let mut sys = System::new([0.0, 0.0, -9.81]);
    sys.add_body(b);
    let theta = from_axis_angle(&V3::new(0.3, 1.0, 0.2), 0.4);
    let st0 = state_of(
        &sys,
        &[BodyInit {
            orientation: theta,
            ..Default::default()
        }],
    );
    let a0 = rotation(&theta);
    let axes = frame_from_axis(&V3::z());
    sys.add_joint(Joint {
        name: "drive".into(),
        kind: JointKind::RotationDriver(TimeFn::Polynomial(vec![0.0, 2.0])),
        a: Marker::interface(0, &sys.bodies[0], 0, a0.transpose() * axes),
        b: Marker::ground(V3::zeros(), axes),
    })
    .unwrap();
    let tip = Marker::interface(0, &sys.bodies[0], 1, M3::identity());
    let p_tip = sys.marker(&tip, &st0.q, &st0.v).p;
    sys.add_joint(Joint {
        name: "tip".into(),
        kind: JointKind::Spherical,
        a: tip,
        b: Marker::ground(p_tip, M3::identity()),
    })
    .unwrap();
    let (nq, nc) = (sys.nq(), sys.nc());
    let mut q = st0.q.clone();
    for c in 0..nm {
        q[7 + c] = 0.01 * rng.next();
    }
    let v: Vec<f64> = (0..nq).map(|_| rng.next()).collect();
    let a: Vec<f64> = (0..nq).map(|_| 10.0 * rng.next()).collect();
    let lam: Vec<f64> = (0..nc).map(|_| 50.0 * rng.next()).collect();
    let mut tangent = Mat::zeros(nq + nc, nq + nc);
    sys.add_stiffening_tangent(0.3, &q, &v, 1.0, tangent.as_mut());
    let mut mass = Mat::zeros(nq, nq);
    sys.add_mass_matrix(&q, 1.0, mass.as_mut());
    let mut cq = Mat::zeros(nc, nq);
    let mut r0 = vec![0.0; nq];
    let mut c0 = vec![0.0; nc];
    sys.residual(
        0.3,
        &q,
        &v,
        &a,
        &lam,
        true,
        &mut r0,
        Some(&mut c0),
        Some(cq.as_mut()),
    );
    let mut res = |a: &[f64], l: &[f64]| {
        let mut r = vec![0.0; nq];
        sys.residual(0.3, &q, &v, a, l, true, &mut r, None, None);
        r
    };
    let mut worst = 0.0f64;
    let mut largest = 0.0f64;
    for k in 0..nq + nc {
        let e = if k < nq { 1e-3 } else { 1e-2 };
        let (mut ap, mut am, mut lp, mut lm) = (a.clone(), a.clone(), lam.clone(), lam.clone());
        if k < nq {
            ap[k] += e;
            am[k] -= e;
        } else {
            lp[k - nq] += e;
            lm[k - nq] -= e;
        }
        let (rp, rm) = (res(&ap, &lp), res(&am, &lm));
        for i in 0..nq {
            let known = if k < nq {
                mass[(i, k)]
            } else {
                cq[(k - nq, i)]
            };
            let fd = (rp[i] - rm[i]) / (2.0 * e) - known;
            worst = worst.max((fd - tangent[(i, k)]).abs());
            largest = largest.max(tangent[(i, k)].abs());
        }
    }
    assert!(
        largest > 1e-3,
        "the stiffening derivatives are exercised: {largest:e}"
    );
    assert!(
        worst < 1e-7 * largest.max(1.0),
        "worst {worst:e} of {largest:e}"
    );
}
