//! Joints and forces: constraint Jacobians against finite differences, the
//! physics of each joint type and force element, and the constraint
//! violation of every joint along each run (≤ 1e-10).

#![allow(clippy::needless_range_loop)]

mod runtime_support;

use faer::Mat;
use ffr_reduce::runtime::kinematics::{frame_from_axis, from_axis_angle, rotation, Quat, M3, V3};
use ffr_reduce::runtime::{
    BodyInit, Force, Integrator, Joint, JointKind, Marker, Options, SimBody, SimError, System,
    TimeFn, VecFn,
};
use runtime_support::{beam_model, diag, max_violation, state_of, Rng};

/// A flexible beam (4 modes, clamped at x = 0) with interfaces "root"
/// (x = 0, zero shapes) and "tip" (a tip node, made-up rotation shapes).
fn flex_beam(name: &str) -> SimBody {
    let fe = beam_model(5, 1.0, 0.1, 6.0, 4);
    let freqs = [6.0, 7.0, 40.0, 45.0];
    let k = diag(
        &freqs
            .iter()
            .map(|f| (2.0 * std::f64::consts::PI * f).powi(2))
            .collect::<Vec<_>>(),
    );
    let inv = fe.invariants(k, diag(&[0.0; 4]));
    let tip = fe.n() - 2;
    let mut rng = Rng::new(3);
    let rot = Mat::from_fn(3, 4, |_, _| 0.3 * rng.next());
    let root = ffr_reduce::body::Interface {
        name: "root".into(),
        coupling: ffr_reduce::reduce::Coupling::Rbe2,
        position: [0.0; 3],
        translation: Mat::zeros(3, 4),
        rotation: Mat::zeros(3, 4),
    };
    SimBody::from_invariants(name, &inv, vec![root, fe.node_interface("tip", tip, rot)]).unwrap()
}

fn rigid(name: &str, m: f64, c: [f64; 3]) -> SimBody {
    SimBody::rigid(
        name,
        m,
        c,
        [
            [0.02, 0.001, 0.0],
            [0.001, 0.03, 0.002],
            [0.0, 0.002, 0.025],
        ],
    )
    .unwrap()
}

/// `C_q v` equals the central difference of `C` along random tangent
/// directions, for every joint kind with flexible markers on both sides.
#[test]
fn constraint_jacobians_match_finite_differences() {
    let kinds = [
        JointKind::Fixed,
        JointKind::Spherical,
        JointKind::Revolute,
        JointKind::Prismatic,
        JointKind::RotationDriver(TimeFn::Sine {
            amplitude: 0.3,
            frequency: 1.0,
            phase: 0.2,
            offset: 0.1,
        }),
    ];
    let mut rng = Rng::new(5);
    for kind in kinds {
        let mut sys = System::new([0.0; 3]);
        let a = sys.add_body(flex_beam("a"));
        let b = sys.add_body(flex_beam("b"));
        let axes = frame_from_axis(&V3::new(0.3, 1.0, -0.2));
        let ma = Marker::interface(a, &sys.bodies[a], 1, axes);
        let mb = Marker::interface(b, &sys.bodies[b], 1, axes.transpose());
        sys.add_joint(Joint {
            name: "j".into(),
            kind: kind.clone(),
            a: ma,
            b: mb,
        })
        .unwrap();
        let nq = sys.nq();
        let mut q: Vec<f64> = (0..nq).map(|_| 0.5 * rng.next()).collect();
        for body in [0, 1] {
            let o = sys.bodies[body].offset + 3;
            let n = (0..4).map(|k| q[o + k] * q[o + k]).sum::<f64>().sqrt();
            (0..4).for_each(|k| q[o + k] /= n);
        }
        let nc = sys.nc();
        let (z, lam) = (vec![0.0; nq], vec![0.0; nc]);
        let (mut r, mut c) = (vec![0.0; nq], vec![0.0; nc]);
        let mut cq = Mat::<f64>::zeros(nc, nq);
        sys.residual(
            0.7,
            &q,
            &z,
            &z,
            &lam,
            false,
            &mut r,
            Some(&mut c),
            Some(cq.as_mut()),
        );
        for _ in 0..4 {
            let mut d: Vec<f64> = (0..nq).map(|_| rng.next()).collect();
            for body in [0, 1] {
                let o = sys.bodies[body].offset + 3;
                let p: f64 = (0..4).map(|k| q[o + k] * d[o + k]).sum();
                (0..4).for_each(|k| d[o + k] -= p * q[o + k]);
            }
            let h = 1e-6;
            let qp: Vec<f64> = q.iter().zip(&d).map(|(a, b)| a + h * b).collect();
            let qm: Vec<f64> = q.iter().zip(&d).map(|(a, b)| a - h * b).collect();
            let (cp, cm) = (sys.constraints(0.7, &qp), sys.constraints(0.7, &qm));
            for i in 2..nc {
                let fd = (cp[i] - cm[i]) / (2.0 * h);
                let an: f64 = (0..nq).map(|j| cq[(i, j)] * d[j]).sum();
                assert!(
                    (fd - an).abs() < 1e-7 * (1.0 + an.abs()),
                    "{kind:?} row {i}: C_q d = {an}, finite difference {fd}"
                );
            }
        }
    }
}

/// Prismatic joint on an inclined axis under gravity: constant acceleration
/// `g · n` along the axis (integrated exactly by generalised-α), no motion
/// across it, orientation locked.
#[test]
fn prismatic_slider_under_gravity() {
    let mut sys = System::new([0.0, 0.0, -9.81]);
    let b = sys.add_body(rigid("slider", 2.0, [0.1, 0.05, 0.0]));
    let n = V3::new(1.0, 0.0, -1.0).normalize();
    let axes = frame_from_axis(&n);
    let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), axes);
    sys.add_joint(Joint {
        name: "rail".into(),
        kind: JointKind::Prismatic,
        a,
        b: Marker::ground(V3::zeros(), axes),
    })
    .unwrap();
    let st = state_of(&sys, &[BodyInit::default()]);
    let mut it = Integrator::new(
        sys,
        st,
        Options {
            step: 1e-3,
            rho_inf: 0.7,
            newton_tol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let mut worst = 0.0f64;
    it.run(1.0, |it| -> Result<(), SimError> {
        worst = worst.max(max_violation(it));
        Ok(())
    })
    .unwrap();
    let r = V3::new(it.state.q[0], it.state.q[1], it.state.q[2]);
    let s_exact = 0.5 * 9.81 * n.z.abs() * 1.0;
    let s = r.dot(&n);
    eprintln!(
        "prismatic: s = {s:.12} vs {s_exact:.12}, off-axis {:.2e}, violation ≤ {worst:.2e}",
        (r - s * n).norm()
    );
    assert!((s - s_exact).abs() < 1e-9 * s_exact);
    assert!((r - s * n).norm() < 1e-10 && worst <= 1e-10);
}

/// A heavy top on a spherical joint (ρ∞ = 1, no damping): energy conserved,
/// violation ≤ 1e-10.
#[test]
fn spherical_top_conserves_energy() {
    let mut sys = System::new([0.0, 0.0, -9.81]);
    let b = sys.add_body(
        SimBody::rigid(
            "top",
            1.5,
            [0.0, 0.0, 0.2],
            [[0.02, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.035]],
        )
        .unwrap(),
    );
    let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), M3::identity());
    sys.add_joint(Joint {
        name: "tip".into(),
        kind: JointKind::Spherical,
        a,
        b: Marker::ground(V3::zeros(), M3::identity()),
    })
    .unwrap();
    let init = BodyInit {
        orientation: from_axis_angle(&V3::x(), 0.4),
        angular_velocity: rotation(&from_axis_angle(&V3::x(), 0.4)) * V3::new(0.0, 0.0, 30.0),
        ..Default::default()
    };
    let st = state_of(&sys, &[init]);
    let mut it = Integrator::new(
        sys,
        st,
        Options {
            step: 2e-4,
            rho_inf: 1.0,
            newton_tol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let e0 = it
        .sys
        .energies(&it.state.q.clone(), &it.state.v.clone())
        .total();
    let (mut de, mut worst) = (0.0f64, 0.0f64);
    it.run(2.0, |it| -> Result<(), SimError> {
        let (q, v) = (it.state.q.clone(), it.state.v.clone());
        de = de.max((it.sys.energies(&q, &v).total() - e0).abs() / e0.abs());
        worst = worst.max(max_violation(it));
        Ok(())
    })
    .unwrap();
    eprintln!(
        "spherical top: |ΔE|/E ≤ {de:.2e}, violation ≤ {worst:.2e}, {:?}",
        it.stats
    );
    assert!(de < 1e-6 && worst <= 1e-10);
}

/// Body B fixed to body A, A hinged to the ground: A moves as one body with
/// the combined invariants (their frames coincide at t = 0).
#[test]
fn fixed_joint_merges_bodies() {
    let (ma, ca, mb, cb) = (2.0, [0.4, 0.0, 0.0], 1.0, [0.9, 0.1, -0.05]);
    let build = |merged: bool| {
        let mut sys = System::new([0.0, 0.0, -9.81]);
        let a = if merged {
            let mut inv = ffr_reduce::runtime::rigid_invariants(
                ma,
                ca,
                [
                    [0.02, 0.001, 0.0],
                    [0.001, 0.03, 0.002],
                    [0.0, 0.002, 0.025],
                ],
            );
            let ib = ffr_reduce::runtime::rigid_invariants(
                mb,
                cb,
                [
                    [0.02, 0.001, 0.0],
                    [0.001, 0.03, 0.002],
                    [0.0, 0.002, 0.025],
                ],
            );
            inv.mass += ib.mass;
            for k in 0..3 {
                inv.first_moment[k] += ib.first_moment[k];
                for l in 0..3 {
                    inv.second_moment[k][l] += ib.second_moment[k][l];
                }
            }
            sys.add_body(SimBody::from_invariants("a", &inv, vec![]).unwrap())
        } else {
            sys.add_body(rigid("a", ma, ca))
        };
        let axes = frame_from_axis(&V3::new(0.0, 1.0, 0.3));
        let m = Marker::body_point(a, &sys.bodies[a], V3::zeros(), axes);
        sys.add_joint(Joint {
            name: "hinge".into(),
            kind: JointKind::Revolute,
            a: m,
            b: Marker::ground(V3::zeros(), axes),
        })
        .unwrap();
        let mut inits = vec![BodyInit::default()];
        if !merged {
            let b = sys.add_body(rigid("b", mb, cb));
            let pa = Marker::body_point(a, &sys.bodies[a], V3::new(0.7, 0.0, 0.0), M3::identity());
            let pb = Marker::body_point(b, &sys.bodies[b], V3::new(0.7, 0.0, 0.0), M3::identity());
            sys.add_joint(Joint {
                name: "weld".into(),
                kind: JointKind::Fixed,
                a: pb,
                b: pa,
            })
            .unwrap();
            inits.push(BodyInit::default());
        }
        let st = state_of(&sys, &inits);
        Integrator::new(
            sys,
            st,
            Options {
                step: 1e-3,
                rho_inf: 0.9,
                newton_tol: 1e-10,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let (mut one, mut two) = (build(true), build(false));
    let mut dev = 0.0f64;
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        one.step().unwrap();
        two.step().unwrap();
        dev = dev.max(
            (0..7)
                .map(|k| (one.state.q[k] - two.state.q[k]).abs())
                .fold(0.0, f64::max),
        );
        worst = worst.max(max_violation(&mut two));
    }
    eprintln!("fixed joint: deviation from merged body {dev:.2e}, violation ≤ {worst:.2e}");
    assert!(dev < 1e-9 && worst <= 1e-10);
}

/// Rotation driver: the joint angle follows φ(t); no gravity.
#[test]
fn rotation_driver_tracks_angle() {
    let mut sys = System::new([0.0; 3]);
    let b = sys.add_body(rigid("crank", 1.0, [0.3, 0.0, 0.0]));
    let axes = frame_from_axis(&V3::z());
    let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), axes);
    let phi = TimeFn::Sine {
        amplitude: 0.8,
        frequency: 0.5,
        phase: 0.0,
        offset: 0.0,
    };
    sys.add_joint(Joint {
        name: "motor".into(),
        kind: JointKind::RotationDriver(phi.clone()),
        a,
        b: Marker::ground(V3::zeros(), axes),
    })
    .unwrap();
    let st = state_of(&sys, &[BodyInit::default()]);
    let mut it = Integrator::new(
        sys,
        st,
        Options {
            step: 1e-3,
            rho_inf: 0.8,
            newton_tol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let (mut dev, mut worst) = (0.0f64, 0.0f64);
    it.run(2.0, |it| -> Result<(), SimError> {
        let q = &it.state.q;
        let ang = 2.0 * q[6].atan2(q[3]);
        dev = dev.max((ang - phi.value(it.state.t)).abs());
        worst = worst.max(max_violation(it));
        Ok(())
    })
    .unwrap();
    eprintln!("rotation driver: angle error ≤ {dev:.2e} rad, violation ≤ {worst:.2e}");
    assert!(dev < 1e-9 && worst <= 1e-10);
}

/// Spring-damper: a mass on a prismatic joint with a spring to the ground
/// oscillates at √(k/m); with damping the amplitude decays by exp(−ζωt).
#[test]
fn spring_damper_oscillator() {
    for c in [0.0, 2.0] {
        let (m, k) = (2.0, 800.0);
        let mut sys = System::new([0.0; 3]);
        let b = sys.add_body(rigid("mass", m, [0.0; 3]));
        let axes = frame_from_axis(&V3::x());
        let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), axes);
        sys.add_joint(Joint {
            name: "rail".into(),
            kind: JointKind::Prismatic,
            a,
            b: Marker::ground(V3::zeros(), axes),
        })
        .unwrap();
        let pa = Marker::body_point(b, &sys.bodies[b], V3::zeros(), M3::identity());
        sys.add_force(Force::SpringDamper {
            name: "spring".into(),
            a: pa,
            b: Marker::ground(V3::new(-0.5, 0.0, 0.0), M3::identity()),
            stiffness: k,
            damping: c,
            length: 0.5,
        })
        .unwrap();
        let init = BodyInit {
            position: V3::new(0.01, 0.0, 0.0),
            ..Default::default()
        };
        let st = state_of(&sys, &[init]);
        let w = (k / m).sqrt();
        let period = 2.0 * std::f64::consts::PI / w;
        let mut it = Integrator::new(
            sys,
            st,
            Options {
                step: period / 500.0,
                rho_inf: 1.0,
                newton_tol: 1e-10,
                ..Default::default()
            },
        )
        .unwrap();
        let mut prev = (0.0, it.state.q[0]);
        let mut cross = Vec::new();
        let mut worst = 0.0f64;
        it.run(10.2 * period, |it| -> Result<(), SimError> {
            let cur = (it.state.t, it.state.q[0]);
            if prev.1 > 0.0 && cur.1 <= 0.0 {
                cross.push(prev.0 + (cur.0 - prev.0) * prev.1 / (prev.1 - cur.1));
            }
            prev = cur;
            worst = worst.max(max_violation(it));
            Ok(())
        })
        .unwrap();
        let zeta = c / (2.0 * (k * m).sqrt());
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let f = (cross.len() - 1) as f64 / (cross[cross.len() - 1] - cross[0]);
        let rel = (2.0 * std::f64::consts::PI * f - wd).abs() / wd;
        let x_end = it.state.q[0];
        let t_end = it.state.t;
        let exact = 0.01
            * (-zeta * w * t_end).exp()
            * ((wd * t_end).cos() + zeta * w / wd * (wd * t_end).sin());
        eprintln!("spring c = {c}: frequency error {rel:.2e}, x(T) = {x_end:.6e} vs {exact:.6e}, violation ≤ {worst:.2e}");
        assert!(rel < 1e-4 && (x_end - exact).abs() < 1e-3 * 0.01 && worst <= 1e-10);
    }
}

/// Point force and torque (eq. 20) on the tip interface of a clamped,
/// heavily damped flexible beam: the modal coordinates settle at
/// `K_ff⁻¹ (Φ_tᵀ F + Φ_rᵀ T)` (frame fixed, so the modal equations are linear).
#[test]
fn point_load_static_deflection() {
    let mut sys = System::new([0.0; 3]);
    let mut beam = flex_beam("beam");
    beam.set_modal_damping(0.9);
    let b = sys.add_body(beam);
    let root = Marker::interface(b, &sys.bodies[b], 0, M3::identity());
    sys.add_joint(Joint {
        name: "clamp".into(),
        kind: JointKind::Fixed,
        a: root,
        b: Marker::ground(V3::zeros(), M3::identity()),
    })
    .unwrap();
    let tip = Marker::interface(b, &sys.bodies[b], 1, M3::identity());
    let (f, t) = (V3::new(0.0, 3.0, -20.0), V3::new(1.0, -2.0, 0.5));
    sys.add_force(Force::Point {
        name: "load".into(),
        marker: tip,
        force: Some(VecFn::Scaled(
            f,
            TimeFn::SmoothStep {
                t0: 0.0,
                t1: 0.2,
                v0: 0.0,
                v1: 1.0,
            },
        )),
        torque: Some(VecFn::Table(vec![(0.0, V3::zeros()), (0.2, t)])),
        follower: false,
    })
    .unwrap();
    let st = state_of(&sys, &[BodyInit::default()]);
    let mut it = Integrator::new(
        sys,
        st,
        Options {
            step: 1e-3,
            rho_inf: 0.6,
            newton_tol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let mut worst = 0.0f64;
    it.run(4.0, |it| -> Result<(), SimError> {
        worst = worst.max(max_violation(it));
        Ok(())
    })
    .unwrap();
    let body = &it.sys.bodies[0];
    let i = &body.interfaces[1];
    let nm = 4;
    let rhs: Vec<f64> = (0..nm)
        .map(|c| {
            (0..3)
                .map(|k| i.translation[(k, c)] * f[k] + i.rotation[(k, c)] * t[k])
                .sum()
        })
        .collect();
    let mut worst_rel = 0.0f64;
    for c in 0..nm {
        let expect = rhs[c] / body.k_ff[c * nm + c];
        let got = it.state.q[7 + c];
        worst_rel = worst_rel.max(
            (got - expect).abs()
                / rhs
                    .iter()
                    .zip(0..nm)
                    .map(|(r, d)| (r / body.k_ff[d * nm + d]).abs())
                    .fold(0.0, f64::max),
        );
    }
    eprintln!("point load: static modal coordinates within {worst_rel:.2e} (relative), violation ≤ {worst:.2e}");
    assert!(worst_rel < 1e-8 && worst <= 1e-10);
}

/// A flexible pendulum hinged at a deforming interface (the tip node), no
/// damping, ρ∞ = 1: energy conserved (the reactions do no work), violation
/// ≤ 1e-10.
#[test]
fn flexible_pendulum_on_flexible_interface() {
    let mut sys = System::new([0.0, 0.0, -9.81]);
    let b = sys.add_body(flex_beam("beam"));
    let axes = frame_from_axis(&V3::y());
    let init = BodyInit {
        orientation: from_axis_angle(&V3::y(), 0.3),
        ..Default::default()
    };
    let a0 = rotation(&init.orientation);
    let tip = Marker::interface(b, &sys.bodies[b], 1, a0.transpose() * axes);
    let p0 = sys
        .marker(
            &tip,
            &state_of(&sys, &[init.clone()]).q,
            &vec![0.0; sys.nq()],
        )
        .p;
    sys.add_joint(Joint {
        name: "hinge".into(),
        kind: JointKind::Revolute,
        a: tip,
        b: Marker::ground(p0, axes),
    })
    .unwrap();
    let st = state_of(&sys, &[init]);
    let mut it = Integrator::new(
        sys,
        st,
        Options {
            step: 2e-4,
            rho_inf: 1.0,
            newton_tol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        it.initial_correction.0 < 1e-12,
        "consistent start: {:?}",
        it.initial_correction
    );
    let e0 = it.sys.energies(&it.state.q.clone(), &it.state.v.clone());
    let (mut de, mut worst) = (0.0f64, 0.0f64);
    let scale = 6.0 * 9.81 * 1.0;
    it.run(1.0, |it| -> Result<(), SimError> {
        let (q, v) = (it.state.q.clone(), it.state.v.clone());
        de = de.max((it.sys.energies(&q, &v).total() - e0.total()).abs() / scale);
        worst = worst.max(max_violation(it));
        Ok(())
    })
    .unwrap();
    let q = Quat::new(it.state.q[3], it.state.q[4], it.state.q[5], it.state.q[6]);
    eprintln!("flexible pendulum at a flexible interface: |ΔE|/(m g L) ≤ {de:.2e}, violation ≤ {worst:.2e}, θ = {q:?}, {:?}", it.stats);
    assert!(de < 1e-5 && worst <= 1e-10);
}
