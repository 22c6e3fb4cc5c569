//! Dynamics of small systems built in memory: modal frequency of a clamped
//! body, conservation laws of a free spinning flexible body, the rigid limit
//! of a flexible pendulum, and the constraint violation of every joint type.

#![allow(clippy::needless_range_loop)]

mod runtime_support;

use ffr_reduce::runtime::kinematics::{frame_from_axis, from_axis_angle, M3, V3};
use ffr_reduce::runtime::{
    BodyInit, Integrator, Joint, JointKind, Marker, Options, SimBody, System,
};
use runtime_support::{beam_model, diag, max_violation, random_model, state_of, Rng};

/// Rigid pendulum: energy and constraint checks, as a smoke test of the
/// integrator.
#[test]
fn rigid_pendulum_conserves_energy() {
    let mut sys = System::new([0.0, 0.0, -9.81]);
    let l = 1.0;
    let body = SimBody::rigid(
        "bob",
        2.0,
        [l, 0.0, 0.0],
        [[0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]],
    )
    .unwrap();
    let b = sys.add_body(body);
    let axes = frame_from_axis(&V3::y());
    let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), axes);
    sys.add_joint(Joint {
        name: "hinge".into(),
        kind: JointKind::Revolute,
        a,
        b: Marker::ground(V3::zeros(), axes),
    })
    .unwrap();
    let st = state_of(&sys, &[BodyInit::default()]);
    let opts = Options {
        step: 1e-3,
        rho_inf: 1.0,
        ..Default::default()
    };
    let mut it = Integrator::new(sys, st, opts).unwrap();
    let e0 = it
        .sys
        .energies(&it.state.q.clone(), &it.state.v.clone())
        .total();
    let mut worst_e = 0.0f64;
    let mut worst_c = 0.0f64;
    it.run(2.0, |it| -> Result<(), ffr_reduce::runtime::SimError> {
        let (q, v) = (it.state.q.clone(), it.state.v.clone());
        let e = it.sys.energies(&q, &v).total();
        worst_e = worst_e.max((e - e0).abs());
        worst_c = worst_c.max(max_violation(it));
        Ok(())
    })
    .unwrap();
    eprintln!(
        "rigid pendulum: |ΔE| ≤ {worst_e:.3e} J, violation ≤ {worst_c:.3e}, stats {:?}",
        it.stats
    );
    assert!(worst_c < 1e-10);
    assert!(worst_e < 1e-3 * 2.0 * 9.81);
}

/// A body clamped to the ground at its frame, started in mode k: the
/// oscillation frequency equals the modal frequency (ρ∞ = 1, small step).
#[test]
fn clamped_body_oscillates_at_modal_frequency() {
    let fe = beam_model(6, 1.0, 0.1, 10.0, 3);
    let freqs = [5.0, 12.0, 31.0];
    let k = diag(
        &freqs
            .iter()
            .map(|f| (2.0 * std::f64::consts::PI * f).powi(2))
            .collect::<Vec<_>>(),
    );
    let inv = fe.invariants(k, diag(&[0.0; 3]));
    for mode in 0..3 {
        let mut sys = System::new([0.0, 0.0, -9.81 * 0.0]);
        let b = sys.add_body(SimBody::from_invariants("beam", &inv, vec![]).unwrap());
        let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), M3::identity());
        sys.add_joint(Joint {
            name: "clamp".into(),
            kind: JointKind::Fixed,
            a,
            b: Marker::ground(V3::zeros(), M3::identity()),
        })
        .unwrap();
        let mut init = BodyInit::default();
        init.modal = vec![0.0; 3];
        init.modal[mode] = 0.01;
        let st = state_of(&sys, &[init]);
        let period = 1.0 / freqs[mode];
        let opts = Options {
            step: period / 400.0,
            rho_inf: 1.0,
            ..Default::default()
        };
        let mut it = Integrator::new(sys, st, opts).unwrap();
        let o = 7 + mode;
        let mut prev = (0.0, it.state.q[o]);
        let mut crossings = Vec::new();
        let mut worst_c = 0.0f64;
        it.run(
            20.3 * period,
            |it| -> Result<(), ffr_reduce::runtime::SimError> {
                let cur = (it.state.t, it.state.q[o]);
                if prev.1 > 0.0 && cur.1 <= 0.0 {
                    crossings.push(prev.0 + (cur.0 - prev.0) * prev.1 / (prev.1 - cur.1));
                }
                prev = cur;
                worst_c = worst_c.max(max_violation(it));
                Ok(())
            },
        )
        .unwrap();
        let n = crossings.len();
        let f = (n - 1) as f64 / (crossings[n - 1] - crossings[0]);
        let rel = (f - freqs[mode]).abs() / freqs[mode];
        eprintln!(
            "mode {mode}: f = {f:.8} Hz vs {} Hz (rel {rel:.2e}), violation ≤ {worst_c:.2e}, {:?}",
            freqs[mode], it.stats
        );
        assert!(rel < 1e-4);
        assert!(worst_c <= 1e-10);
    }
}

/// A free-floating flexible body (mean axes) spinning about a non-principal
/// axis with initial deformation, no damping, no gravity, ρ∞ = 1: linear and
/// angular momentum conserved, energy drift small over 100 periods of its
/// first mode. Linear momentum is exact (the R equation is linear for mean
/// axes); angular momentum and energy carry the O(h²) error of the
/// trapezoidal rule (about (ω h)²/12 times the part of H that oscillates with
/// the modes), hence the step of 1/2000 of the first period.
#[test]
fn free_spinning_flexible_body_conserves_momentum_and_energy() {
    let mut rng = Rng::new(11);
    let mut fe = random_model(&mut rng, 8, 3, [0.5, 0.3, 0.2], 4.0, 0.3);
    fe.center();
    let rigid = fe.rigid_fields();
    fe.orthonormalise(&rigid);
    let f1 = 10.0;
    let freqs = [f1, 14.0, 19.0];
    let k = diag(
        &freqs
            .iter()
            .map(|f| (2.0 * std::f64::consts::PI * f).powi(2))
            .collect::<Vec<_>>(),
    );
    let inv = fe.invariants(k, diag(&[0.0; 3]));
    assert!(inv.s_bar.norm_max() < 1e-12 && inv.first_moment.iter().all(|x| x.abs() < 1e-12));
    let mut sys = System::new([0.0; 3]);
    sys.add_body(SimBody::from_invariants("free", &inv, vec![]).unwrap());
    let init = BodyInit {
        position: V3::new(0.3, -0.2, 0.1),
        orientation: from_axis_angle(&V3::new(1.0, 2.0, 0.5), 0.7),
        velocity: V3::new(0.2, 0.1, -0.05),
        angular_velocity: V3::new(0.4, 1.0, -0.6),
        modal: vec![0.001, -0.0005, 0.00025],
        modal_velocity: vec![],
    };
    let st = state_of(&sys, &[init]);
    let opts = Options {
        step: 5e-5,
        rho_inf: 1.0,
        newton_tol: 1e-10,
        estimate_convergence: false,
        ..Default::default()
    };
    let mut it = Integrator::new(sys, st, opts).unwrap();
    let (q0, v0) = (it.state.q.clone(), it.state.v.clone());
    let (p0, h0) = it.sys.momenta(&q0, &v0);
    let e0 = it.sys.energies(&q0, &v0).total();
    let (mut dp, mut dh, mut de) = (0.0f64, 0.0f64, 0.0f64);
    let mut k = 0usize;
    it.run(
        100.0 / f1,
        |it| -> Result<(), ffr_reduce::runtime::SimError> {
            k += 1;
            if k % 10 == 0 {
                let (q, v) = (it.state.q.clone(), it.state.v.clone());
                let (p, h) = it.sys.momenta(&q, &v);
                dp = dp.max((p - p0).norm() / p0.norm());
                dh = dh.max((h - h0).norm() / h0.norm());
                de = de.max((it.sys.energies(&q, &v).total() - e0).abs() / e0);
            }
            Ok(())
        },
    )
    .unwrap();
    eprintln!("free body over 100 periods: |Δp|/|p| ≤ {dp:.2e}, |ΔH|/|H| ≤ {dh:.2e}, |ΔE|/E ≤ {de:.2e}, {:?}", it.stats);
    assert!(dp < 1e-9, "linear momentum {dp:.2e}");
    assert!(dh < 1e-9, "angular momentum {dh:.2e}");
    assert!(de < 1e-6, "energy {de:.2e}");
}

/// Rigid limit: a flexible pendulum (hinged at its clamped end) with the
/// stiffness × 1e6 (Young's modulus × 1e6) follows the rigid pendulum with
/// the same mass properties.
#[test]
fn stiff_flexible_pendulum_follows_rigid_pendulum() {
    let fe = beam_model(6, 1.0, 0.1, 10.0, 4);
    let freqs = [8.0, 9.5, 50.0, 56.0];
    let k = diag(
        &freqs
            .iter()
            .map(|f| (2.0 * std::f64::consts::PI * f).powi(2))
            .collect::<Vec<_>>(),
    );
    let inv = fe.invariants(k, diag(&[0.0; 4]));
    let mp = inv.mass_properties();
    let tip = fe.node_interface("tip", fe.n() - 2, faer::Mat::zeros(3, 4));
    let run = |stiffness: Option<f64>| {
        let mut sys = System::new([0.0, 0.0, -9.81]);
        let body = match stiffness {
            Some(s) => {
                let mut b = SimBody::from_invariants("beam", &inv, vec![tip.clone()]).unwrap();
                b.scale_stiffness(s);
                b
            }
            None => {
                let mut b = SimBody::rigid("beam", mp.mass, mp.center_of_mass, mp.inertia).unwrap();
                b.interfaces = vec![];
                b
            }
        };
        let b = sys.add_body(body);
        let axes = frame_from_axis(&V3::y());
        let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), axes);
        sys.add_joint(Joint {
            name: "hinge".into(),
            kind: JointKind::Revolute,
            a,
            b: Marker::ground(V3::zeros(), axes),
        })
        .unwrap();
        let tipm = Marker::body_point(b, &sys.bodies[b], V3::from(tip.position), M3::identity());
        let st = state_of(&sys, &[BodyInit::default()]);
        let opts = Options {
            step: 1e-3,
            rho_inf: 0.8,
            newton_tol: 1e-10,
            ..Default::default()
        };
        let mut it = Integrator::new(sys, st, opts).unwrap();
        let mut out = Vec::new();
        let mut worst_c = 0.0f64;
        it.run(1.5, |it| -> Result<(), ffr_reduce::runtime::SimError> {
            let (q, v) = (it.state.q.clone(), it.state.v.clone());
            out.push((it.sys.marker(&tipm, &q, &v).p, q[3..7].to_vec()));
            worst_c = worst_c.max(max_violation(it));
            Ok(())
        })
        .unwrap();
        (out, worst_c, it.stats)
    };
    let (rigid, c_r, s_r) = run(None);
    let (stiff, c_s, s_s) = run(Some(1e6));
    let (soft, _, _) = run(Some(1.0));
    let dev = |a: &[(V3, Vec<f64>)]| {
        a.iter()
            .zip(&rigid)
            .map(|(x, y)| (x.0 - y.0).norm())
            .fold(0.0f64, f64::max)
    };
    let dth = stiff
        .iter()
        .zip(&rigid)
        .map(|(x, y)| {
            x.1.iter()
                .zip(&y.1)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f64, f64::max)
        })
        .fold(0.0f64, f64::max);
    eprintln!(
        "rigid limit over 1.5 s: tip deviation {:.2e} m (E×1e6), {:.2e} m (E×1); Euler parameters {dth:.2e}; violations {c_r:.1e} / {c_s:.1e}; {s_r:?} {s_s:?}",
        dev(&stiff),
        dev(&soft)
    );
    assert!(dev(&stiff) < 1e-6, "tip deviation {:.3e}", dev(&stiff));
    assert!(dth < 1e-6);
    assert!(
        dev(&soft) > 1e-4,
        "the soft pendulum should deviate visibly"
    );
    assert!(c_r <= 1e-10 && c_s <= 1e-10);
}
