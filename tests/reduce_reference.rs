//! Each reference condition on a slender beam (1 × 0.05 × 0.05 m, hex20,
//! 2 × 2 elements across) gives the analytic bending pattern and converges
//! with mesh refinement (nx = 10, 20, 40):
//!
//! * free (mean axes) → free–free (βL = 4.730, 7.853, 10.996),
//! * clamped at an RBE2 interface on the end face → clamped–free
//!   (βL = 1.8751, 4.6941, 7.8548),
//! * three-point, A and B RBE3 interfaces on the end faces, C a node of the
//!   end face A → pinned–pinned (βL = nπ).
//!
//! The reference is the exact Timoshenko beam (shear and rotary inertia,
//! `timoshenko_hz`), which differs from Euler–Bernoulli by 0.2–3 % here; the
//! Euler–Bernoulli ratios f₂/f₁, f₃/f₁ are checked to the same tolerance.
//! The meshes are nested, so each frequency decreases monotonically
//! (Rayleigh–Ritz), and the changes shrink.

mod reduce_support;

use ffr_reduce::reduce::{self, Coupling, ReductionConfig, Reference};
use reduce_support::*;
use std::f64::consts::PI;

const H: f64 = 0.05;

/// The three lowest bending frequencies (each a y/z pair of the square
/// section; the pair is checked to coincide).
fn bending(config: &ReductionConfig, nx: usize) -> Vec<f64> {
    let mesh = beam_hex20([1.0, H, H], [nx, 2, 2], 0.0);
    let r = reduce::run(&mesh, &assemble(&mesh), config, &mut quiet).unwrap();
    let f: Vec<f64> = r.basis.mode_info.iter().map(|m| m.frequency_hz).collect();
    // Axial and torsion modes lie between the pairs for some conditions:
    // keep frequencies that come in pairs.
    let mut out = Vec::new();
    let mut i = 0;
    while i + 1 < f.len() && out.len() < 3 {
        if rel(f[i + 1], f[i]) < 1e-6 {
            out.push(0.5 * (f[i] + f[i + 1]));
            i += 2;
        } else {
            i += 1;
        }
    }
    assert_eq!(out.len(), 3, "bending pairs not found in {f:?}");
    out
}

fn check(name: &str, config: ReductionConfig, exact: Vec<f64>, betas: [f64; 3], tolerance: f64) {
    let runs: Vec<Vec<f64>> = [10, 20, 40]
        .iter()
        .map(|&nx| bending(&config, nx))
        .collect();
    for k in 0..3 {
        let f: Vec<f64> = runs.iter().map(|r| r[k]).collect();
        eprintln!(
            "{name} mode {}: {f:?}, Timoshenko {:.4}, errors {:?}",
            k + 1,
            exact[k],
            f.iter().map(|x| rel(*x, exact[k])).collect::<Vec<_>>()
        );
        assert!(
            f[0] > f[1] && f[1] > f[2],
            "{name} mode {}: not monotone under refinement: {f:?}",
            k + 1
        );
        assert!(
            (f[1] - f[2]) < 0.6 * (f[0] - f[1]),
            "{name} mode {}: not converging: {f:?}",
            k + 1
        );
        assert!(
            rel(f[2], exact[k]) < tolerance,
            "{name} mode {}: {} vs Timoshenko {}",
            k + 1,
            f[2],
            exact[k]
        );
    }
    // Euler–Bernoulli pattern: f_k / f_1 = (β_k / β_1)², up to the shear
    // correction (≤ 3 % at mode 3 for L/h = 20) — compared via Timoshenko.
    let fine = &runs[2];
    for k in 1..3 {
        let eb_ratio = (betas[k] / betas[0]).powi(2);
        let t_ratio = exact[k] / exact[0];
        assert!(
            rel(fine[k] / fine[0], t_ratio) < 2.0 * tolerance,
            "{name}: ratio f{}/f1",
            k + 1
        );
        assert!(
            rel(t_ratio, eb_ratio) < 0.04,
            "{name}: Timoshenko vs Euler–Bernoulli ratio"
        );
    }
}

#[test]
fn free_free_pattern() {
    let config = ReductionConfig {
        modes: Some(8),
        ..Default::default()
    };
    check(
        "free",
        config,
        timoshenko_hz(End::Free, End::Free, 1.0, H, 3),
        [4.7300407, 7.8532046, 10.9956078],
        0.0015,
    );
}

#[test]
fn clamped_free_pattern() {
    let config = ReductionConfig {
        modes: Some(8),
        interfaces: vec![iface("fixed", Coupling::Rbe2)],
        reference: Reference::Clamped {
            interface: "fixed".into(),
        },
        ..Default::default()
    };
    // The rigid (RBE2) root face also prevents the Poisson contraction of the
    // root section: +0.35 % against the beam theory at L/h = 20.
    check(
        "clamped",
        config,
        timoshenko_hz(End::Clamped, End::Free, 1.0, H, 3),
        [1.8751041, 4.6940911, 7.8547574],
        0.005,
    );
}

#[test]
fn three_point_pinned_pinned_pattern() {
    let config = ReductionConfig {
        modes: Some(8),
        interfaces: vec![iface("fixed", Coupling::Rbe3), iface("tip", Coupling::Rbe3)],
        reference: Reference::ThreePoint {
            points: ["fixed".into(), "tip".into(), "C".into()],
        },
        ..Default::default()
    };
    let exact = timoshenko_hz(End::Pinned, End::Pinned, 1.0, H, 3);
    for (n, f) in exact.iter().enumerate() {
        assert!(
            rel(*f, timoshenko_pinned_hz(n + 1, 1.0, H)) < 1e-9,
            "transfer-matrix reference"
        );
    }
    check(
        "three-point",
        config,
        exact,
        [PI, 2.0 * PI, 3.0 * PI],
        0.001,
    );
}

#[test]
fn three_point_frame() {
    let mesh = beam_hex20([1.0, H, H], [10, 2, 2], 0.0);
    let config = ReductionConfig {
        modes: Some(4),
        interfaces: vec![iface("fixed", Coupling::Rbe3), iface("tip", Coupling::Rbe3)],
        reference: Reference::ThreePoint {
            points: ["fixed".into(), "tip".into(), "C".into()],
        },
        ..Default::default()
    };
    let b = reduce::reduce(&mesh, &assemble(&mesh), &config, &mut quiet).unwrap();
    // A = centre of the x = 0 face, x̄ toward B, C = (0, W/2, 0) below A: z̄ = x̄ × (C − A) ∝ +y.
    let close = |a: [f64; 3], e: [f64; 3]| (0..3).all(|k| (a[k] - e[k]).abs() < 1e-12);
    assert!(
        close(b.frame.origin, [0.0, H / 2.0, H / 2.0]),
        "{:?}",
        b.frame.origin
    );
    assert!(
        close(b.frame.axes[0], [1.0, 0.0, 0.0]) && close(b.frame.axes[2], [0.0, 1.0, 0.0]),
        "{:?}",
        b.frame.axes
    );
    // A's translations and B's ȳ, z̄ translations are zero in every mode.
    let (a, bb) = (&b.interfaces[0], &b.interfaces[1]);
    for j in 0..b.modes.ncols() {
        for k in 0..3 {
            assert!(a.translation[(k, j)].abs() < 1e-14);
        }
        assert!(bb.translation[(1, j)].abs() < 1e-14 && bb.translation[(2, j)].abs() < 1e-14);
        assert!(bb.translation[(0, j)].abs() + bb.rotation[(1, j)].abs() > 0.0);
    }
    assert!(close(bb.position, [1.0, 0.0, 0.0]));
    // C (a node) does not move along z̄ (normal to ABC), which fixes the
    // rotation about AB; it moves along x̄ and ȳ.
    let c = mesh.group("C").unwrap().nodes[0];
    let mut free_motion = 0.0f64;
    for j in 0..b.modes.ncols() {
        assert!(b.modes[(3 * c + 2, j)].abs() < 1e-14, "mode {j}");
        free_motion = free_motion.max(b.modes[(3 * c, j)].abs() + b.modes[(3 * c + 1, j)].abs());
    }
    assert!(free_motion > 0.0);
}
