//! The generalised-α integrator against independent references: a scalar
//! implementation of the same recurrences on a clamped one-mode body for
//! ρ∞ ∈ {0, 0.3, 0.8, 1}, the spectral radius ρ∞ at high frequency, the
//! period of a rigid compound pendulum (revolute joint, gravity) against
//! the exact elliptic-integral period, and Newton failure reported with
//! the time and the residual; the VTU cell tables of the animation against
//! those of the FE code.

#![allow(clippy::needless_range_loop)]

mod runtime_support;

use ffr_reduce::runtime::kinematics::{frame_from_axis, M3, V3};
use ffr_reduce::runtime::{
    BodyInit, GenAlpha, Integrator, Joint, JointKind, Marker, Options, SimBody, SimError, System,
};
use runtime_support::{beam_model, diag, state_of};
use std::f64::consts::PI;

/// A one-mode body clamped to the ground at its frame, `q̈_f + ω² q_f = 0`,
/// started at `q_f = q0`.
fn clamped_oscillator(omega: f64, q0: f64, step: f64, rho: f64) -> Integrator {
    let fe = beam_model(5, 1.0, 0.1, 4.0, 1);
    let inv = fe.invariants(diag(&[omega * omega]), diag(&[0.0]));
    let mut sys = System::new([0.0; 3]);
    let b = sys.add_body(SimBody::from_invariants("beam", &inv, vec![]).unwrap());
    let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), M3::identity());
    sys.add_joint(Joint {
        name: "clamp".into(),
        kind: JointKind::Fixed,
        a,
        b: Marker::ground(V3::zeros(), M3::identity()),
    })
    .unwrap();
    let init = BodyInit {
        modal: vec![q0],
        ..Default::default()
    };
    let st = state_of(&sys, &[init]);
    let opts = Options {
        step,
        rho_inf: rho,
        newton_tol: 1e-13,
        constraint_tol: 1e-13,
        estimate_convergence: false,
        ..Default::default()
    };
    Integrator::new(sys, st, opts).unwrap()
}

/// The scalar generalised-α recurrences (Arnold & Brüls form, equilibrium
/// at t_{n+1}) for `q̈ + ω² q = 0`, solved exactly per step.
fn scalar_reference(omega: f64, q0: f64, h: f64, rho: f64, steps: usize) -> Vec<f64> {
    let c = GenAlpha::from_rho_inf(rho);
    let w2 = omega * omega;
    let (mut q, mut v, mut qdd) = (q0, 0.0, -w2 * q0);
    let mut a = qdd;
    let mut out = Vec::new();
    for _ in 0..steps {
        // a1 = (α_f q̈_n − α_m a_n + (1 − α_f) x)/(1 − α_m), x = q̈_{n+1}:
        // q_{n+1} = qp + h²β a1, and x = −ω² q_{n+1}, linear in x.
        let a_const = (c.alpha_f * qdd - c.alpha_m * a) / (1.0 - c.alpha_m);
        let a_lin = (1.0 - c.alpha_f) / (1.0 - c.alpha_m);
        let qp = q + h * v + h * h * (0.5 - c.beta) * a;
        // x = −ω² (qp + h²β (a_const + a_lin x))
        let x = -w2 * (qp + h * h * c.beta * a_const) / (1.0 + w2 * h * h * c.beta * a_lin);
        let a1 = a_const + a_lin * x;
        let q1 = qp + h * h * c.beta * a1;
        v += h * ((1.0 - c.gamma) * a + c.gamma * a1);
        q = q1;
        qdd = x;
        a = a1;
        out.push(q);
    }
    out
}

#[test]
fn modal_response_matches_scalar_generalised_alpha_for_every_rho() {
    let omega = 2.0 * PI * 10.0;
    for rho in [0.0, 0.3, 0.8, 1.0] {
        for wh in [0.5, 50.0] {
            let h = wh / omega;
            let steps = 60;
            let reference = scalar_reference(omega, 0.01, h, rho, steps);
            let mut it = clamped_oscillator(omega, 0.01, h, rho);
            let mut worst = 0.0f64;
            for k in 0..steps {
                it.step().unwrap();
                worst = worst.max((it.state.q[7] - reference[k]).abs());
            }
            eprintln!("rho_inf {rho}, ω h = {wh}: |q_f − scalar reference| ≤ {worst:.2e}");
            assert!(worst < 1e-11 * 0.01, "rho {rho}, ωh {wh}: {worst:.3e}");
        }
    }
}

/// At ω h → ∞ the amplification matrix has the triple eigenvalue −ρ∞:
/// the modal coordinate decays per step by ρ∞ (times a polynomial factor);
/// ρ∞ = 0 annihilates the mode within a few steps, ρ∞ = 1 keeps it
/// (ω h = 10⁴).
#[test]
fn high_frequency_decay_per_step_is_rho_inf() {
    let omega = 2.0 * PI * 1000.0;
    let h = 1e4 / omega;
    for rho in [0.0, 0.5, 0.8, 1.0] {
        let mut it = clamped_oscillator(omega, 0.01, h, rho);
        let mut q = Vec::new();
        for _ in 0..80 {
            it.step().unwrap();
            q.push(it.state.q[7]);
        }
        if rho == 0.0 {
            let late = q[3..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            eprintln!("rho_inf 0: |q_f| ≤ {late:.2e} after 3 steps");
            assert!(late < 1e-6 * 0.01);
        } else if rho == 1.0 {
            // Trapezoidal rule: |λ| = 1, no decay and no growth.
            let all = q.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let late = q[60..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            eprintln!("rho_inf 1: max |q_f| {all:.6e}, over the last 20 steps {late:.6e}");
            assert!(all <= 1.0001 * 0.01 && late >= 0.999 * 0.01);
        } else {
            // (|q_80| / |q_40|)^(1/40) = ρ∞ (80/40)^(2/40) for a triple root.
            let r = (q[79].abs() / q[39].abs()).powf(1.0 / 40.0) / 2f64.powf(2.0 / 40.0);
            eprintln!("rho_inf {rho}: measured spectral radius {r:.4}");
            assert!((r - rho).abs() < 0.02 * rho, "rho {rho}: measured {r}");
        }
    }
}

/// Complete elliptic integral of the first kind K(k) by the AGM.
fn ellip_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..30 {
        let (a1, b1) = (0.5 * (a + b), (a * b).sqrt());
        a = a1;
        b = b1;
    }
    PI / (2.0 * a)
}

/// Rigid compound pendulum released horizontally on a revolute joint under
/// gravity: period `4 √(I_O / (m g d)) K(sin(θ₀/2))`, θ₀ = π/2.
#[test]
fn compound_pendulum_period_is_exact() {
    let (m, d, g) = (3.0, 0.4, 9.81);
    let ic = [[0.01, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05]];
    let mut sys = System::new([0.0, 0.0, -g]);
    let b = sys.add_body(SimBody::rigid("arm", m, [d, 0.0, 0.0], ic).unwrap());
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
    let io = ic[1][1] + m * d * d;
    let period = 4.0 * (io / (m * g * d)).sqrt() * ellip_k((PI / 4.0).sin());
    let opts = Options {
        step: period / 4000.0,
        rho_inf: 1.0,
        newton_tol: 1e-12,
        ..Default::default()
    };
    let mut it = Integrator::new(sys, st, opts).unwrap();
    // Angle about y: x rotates to (cos φ, 0, −sin φ); oscillates about π/2.
    let angle = |q: &[f64]| 2.0 * q[5].atan2(q[3]) - PI / 2.0;
    let mut prev = (0.0, angle(&it.state.q));
    let mut up = Vec::new();
    let mut worst_c = 0.0f64;
    it.run(3.3 * period, |it| -> Result<(), SimError> {
        let cur = (it.state.t, angle(&it.state.q));
        if prev.1 < 0.0 && cur.1 >= 0.0 {
            up.push(prev.0 + (cur.0 - prev.0) * -prev.1 / (cur.1 - prev.1));
        }
        prev = cur;
        let (t, q) = (it.state.t, it.state.q.clone());
        let (j, e) = it.sys.violations(t, &q);
        worst_c = j.iter().chain(&e).fold(worst_c, |w, x| w.max(*x));
        Ok(())
    })
    .unwrap();
    assert!(up.len() >= 3, "{up:?}");
    let measured = (up[up.len() - 1] - up[0]) / (up.len() - 1) as f64;
    let rel = (measured - period).abs() / period;
    eprintln!("compound pendulum: period {measured:.9} s vs exact {period:.9} s (rel {rel:.2e}), violation ≤ {worst_c:.1e}");
    assert!(rel < 1e-5 && worst_c <= 1e-10);
}

/// Newton that cannot converge (one iteration allowed, tolerance 1e-14)
/// stops with the time of the failed step and the residual, and leaves the
/// state at the last accepted step.
#[test]
fn newton_failure_reports_time_and_residual() {
    let mut sys = System::new([0.0, 0.0, -9.81]);
    let b = sys.add_body(
        SimBody::rigid(
            "bob",
            1.0,
            [0.5, 0.0, 0.0],
            [[0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]],
        )
        .unwrap(),
    );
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
    let h = 0.01;
    let opts = Options {
        step: h,
        max_iterations: 1,
        newton_tol: 1e-14,
        estimate_convergence: false,
        ..Default::default()
    };
    let mut it = Integrator::new(sys, st, opts).unwrap();
    let mut last = it.state.clone();
    let err = it.run(1.0, |it| -> Result<(), SimError> {
        last = it.state.clone();
        Ok(())
    });
    let Err(e) = err else {
        panic!("one Newton iteration at tolerance 1e-14 converged over a whole second");
    };
    let SimError::NoConvergence {
        t,
        iterations,
        residual,
        constraint,
    } = e.clone()
    else {
        panic!("expected NoConvergence, got {e:?}");
    };
    // The failed step is the one after the last accepted state.
    assert!(
        (t - (last.t + h)).abs() < 1e-12 && t < 1.0,
        "t = {t}, last {}",
        last.t
    );
    assert_eq!(it.state, last);
    assert_eq!(it.stats.steps as f64, (last.t / h).round());
    assert_eq!(iterations, 1);
    assert!(
        residual.is_finite() && residual > 1e-14,
        "residual {residual}"
    );
    assert!(constraint.is_finite());
    let shown = e.to_string();
    eprintln!("{shown}");
    assert!(shown.contains(&format!("t = {t:.9} s")), "{shown}");
    assert!(shown.contains(&format!("{residual:.3e}")), "{shown}");
}

/// The animation's gmsh → VTK tables equal the FE code's (which the body
/// file's VTU export and the scikit-fem tests use).
#[test]
fn vtu_cell_tables_match_the_fe_code() {
    use ffr_reduce::fem::element::{gmsh_to_vtk, vtk_cell_type};
    use ffr_reduce::mesh::ElementKind;
    for kind in ElementKind::ALL {
        let (t, perm) = ffr_reduce::runtime::animation::vtu::gmsh_to_vtk(kind.gmsh_type()).unwrap();
        assert_eq!(t, vtk_cell_type(kind), "{kind:?}");
        assert_eq!(perm, gmsh_to_vtk(kind), "{kind:?}");
    }
    assert!(ffr_reduce::runtime::animation::vtu::gmsh_to_vtk(7).is_none());
}

/// Redundant joints (the same hinge twice) are reported as such when the
/// integrator starts, instead of being integrated with a singular matrix.
#[test]
fn redundant_joints_are_reported() {
    let mut sys = System::new([0.0, 0.0, -9.81]);
    let b = sys.add_body(
        SimBody::rigid(
            "arm",
            1.0,
            [0.5, 0.0, 0.0],
            [[0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.02]],
        )
        .unwrap(),
    );
    let axes = frame_from_axis(&V3::y());
    for name in ["hinge", "again"] {
        let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), axes);
        sys.add_joint(Joint {
            name: name.into(),
            kind: JointKind::Revolute,
            a,
            b: Marker::ground(V3::zeros(), axes),
        })
        .unwrap();
    }
    let st = state_of(&sys, &[BodyInit::default()]);
    match Integrator::new(sys, st, Options::default()) {
        Err(SimError::Initial(m)) => assert!(m.contains("redundant"), "{m}"),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("redundant joints accepted"),
    }
}

/// Modal damping `D_ff` (from the invariants, and by
/// `SimBody::set_modal_damping` as the scenario's `damping_ratio` does):
/// a clamped mode decays as `q0 e^{−ζωt} (cos ω_d t + ζω/ω_d sin ω_d t)`.
#[test]
fn damped_mode_follows_the_exact_solution() {
    let (omega, zeta, q0): (f64, f64, f64) = (2.0 * PI * 10.0, 0.05, 0.01);
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    for via_ratio in [false, true] {
        let fe = beam_model(5, 1.0, 0.1, 4.0, 1);
        let d = if via_ratio { 0.0 } else { 2.0 * zeta * omega };
        let inv = fe.invariants(diag(&[omega * omega]), diag(&[d]));
        let mut body = SimBody::from_invariants("beam", &inv, vec![]).unwrap();
        if via_ratio {
            body.set_modal_damping(zeta);
        }
        let mut sys = System::new([0.0; 3]);
        let b = sys.add_body(body);
        let a = Marker::body_point(b, &sys.bodies[b], V3::zeros(), M3::identity());
        sys.add_joint(Joint {
            name: "clamp".into(),
            kind: JointKind::Fixed,
            a,
            b: Marker::ground(V3::zeros(), M3::identity()),
        })
        .unwrap();
        let init = BodyInit {
            modal: vec![q0],
            ..Default::default()
        };
        let st = state_of(&sys, &[init]);
        let period = 2.0 * PI / omega;
        let opts = Options {
            step: period / 2000.0,
            rho_inf: 1.0,
            newton_tol: 1e-12,
            ..Default::default()
        };
        let mut it = Integrator::new(sys, st, opts).unwrap();
        let mut worst = 0.0f64;
        it.run(5.0 * period, |it| -> Result<(), SimError> {
            let t = it.state.t;
            let exact = q0
                * (-zeta * omega * t).exp()
                * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin());
            worst = worst.max((it.state.q[7] - exact).abs());
            Ok(())
        })
        .unwrap();
        eprintln!("damped mode (damping_ratio path: {via_ratio}): |q_f − exact| ≤ {worst:.2e}");
        assert!(worst < 1e-5 * q0, "{worst:.3e}");
    }
}
