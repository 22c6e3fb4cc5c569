//! Free body (mean axes): frame, mean-axis conditions, agreement with the
//! plain free-free eigen solve, body-frame components.

mod reduce_support;

use faer::Mat;
use ffr_reduce::eigen::{self, EigenOptions};
use ffr_reduce::fem::MassProperties;
use ffr_reduce::reduce::{self, Coupling, ModeKind, ReductionConfig};
use reduce_support::*;

fn free(n: usize) -> ReductionConfig {
    ReductionConfig {
        modes: Some(n),
        ..Default::default()
    }
}

#[test]
fn free_modal_matches_free_free_eigen_solve_and_mean_axes() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [12, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let r = reduce::run(&mesh, &asm, &free(12), &mut quiet).unwrap();
    let b = &r.basis;
    assert_eq!(b.modes.ncols(), 12);
    assert_eq!(r.report.dropped_rigid_hz.len(), 6);
    // The plain free-free solve of the eigen stage.
    let k = asm.stiffness.clone();
    let m = asm.mass();
    let sol = eigen::solve(
        k.as_ref(),
        m.as_ref(),
        &EigenOptions {
            count: 12,
            exclude_rigid: true,
            ..Default::default()
        },
        &mut |_| {},
    )
    .unwrap();
    let elastic: Vec<f64> = sol
        .frequencies_hz()
        .iter()
        .zip(&sol.rigid)
        .filter(|(_, &r)| !r)
        .map(|(&f, _)| f)
        .collect();
    assert_eq!(elastic.len(), 12);
    for (i, (info, f)) in b.mode_info.iter().zip(&elastic).enumerate() {
        assert_eq!(info.kind, ModeKind::Elastic);
        assert!(
            rel(info.frequency_hz, *f) < 1e-8,
            "mode {i}: {} vs {f}",
            info.frequency_hz
        );
    }
    // Frame: centre of mass, principal axes (beam along x: x̄ = x).
    let mp = MassProperties::from_scalar_mass(&asm.scalar_mass, &mesh.nodes);
    for k in 0..3 {
        assert!((b.frame.origin[k] - mp.center_of_mass[k]).abs() < 1e-12);
    }
    for r in 0..3 {
        for c in 0..3 {
            let id = if r == c { 1.0 } else { 0.0 };
            assert!(
                (b.frame.axes[r][c] - id).abs() < 1e-12,
                "{:?}",
                b.frame.axes
            );
        }
    }
    // Mean-axis conditions ∫ρ u_f dV = 0, ∫ρ x̄ × u_f dV = 0 per mode, 1e-10 relative.
    let check = reduce::mean_axis_check(asm.scalar_mass.as_ref(), &b.nodes, &b.modes);
    assert!(
        check.translation < 1e-10 && check.rotation < 1e-10,
        "{check:?}"
    );
    assert!(r.report.mean_axis.translation < 1e-10);
    // All six integrals per mode, independent of mean_axis_check; and the
    // check is not vacuous: a rigid translation and a rotation fail it.
    assert_mean_axes(&asm, b);
    let n = b.nodes.len();
    let rigid = Mat::from_fn(3 * n, 2, |i, j| match j {
        0 => f64::from(u8::from(i % 3 == 1)),
        _ => {
            if i % 3 == 1 {
                b.nodes[i / 3][0]
            } else {
                0.0
            }
        }
    });
    let (et, er) = mean_axis_residuals(&asm, &b.nodes, &rigid);
    assert!(et > 0.5 && er > 0.5, "{et} {er}");
    // M-orthonormal, K-diagonal, reduced matrices = Φᵀ K Φ, Φᵀ M Φ with the full K, M.
    let mff = project(&m, &b.modes);
    let kff = project(&k, &b.modes);
    for i in 0..12 {
        for j in 0..12 {
            let id = if i == j { 1.0 } else { 0.0 };
            assert!((mff[(i, j)] - id).abs() < 1e-10);
            assert!((b.mass[(i, j)] - mff[(i, j)]).abs() < 1e-10);
            assert!((b.stiffness[(i, j)] - kff[(i, j)]).abs() < 1e-8 * kff[(11, 11)]);
        }
    }
    // Nodes in the body frame.
    for (x, xb) in mesh.nodes.iter().zip(&b.nodes) {
        for k in 0..3 {
            assert!((xb[k] - (x[k] - mp.center_of_mass[k])).abs() < 1e-14);
        }
    }
}

#[test]
fn rotated_part_gives_the_same_body_frame_description() {
    let angle = 0.5f64;
    let a = beam_hex20([1.0, 0.1, 0.05], [10, 2, 2], 0.0);
    let b = beam_hex20([1.0, 0.1, 0.05], [10, 2, 2], angle);
    let ra = reduce::reduce(&a, &assemble(&a), &free(8), &mut quiet).unwrap();
    let rb = reduce::reduce(&b, &assemble(&b), &free(8), &mut quiet).unwrap();
    // x̄ is the beam axis in both.
    let ax = rb.frame.axes[0];
    assert!(
        (ax[0] - angle.cos()).abs() < 1e-9 && (ax[1] - angle.sin()).abs() < 1e-9,
        "{ax:?}"
    );
    assert_mean_axes(&assemble(&b), &rb);
    for (ia, ib) in ra.mode_info.iter().zip(&rb.mode_info) {
        assert!(rel(ib.frequency_hz, ia.frequency_hz) < 1e-7);
    }
    // Same nodes and same mode shapes in body coordinates (distinct frequencies: unique up to sign; sign fixed).
    for (pa, pb) in ra.nodes.iter().zip(&rb.nodes) {
        for k in 0..3 {
            assert!((pa[k] - pb[k]).abs() < 1e-12);
        }
    }
    for j in 0..8 {
        let d = (0..ra.modes.nrows())
            .map(|i| (ra.modes[(i, j)] - rb.modes[(i, j)]).abs())
            .fold(0.0, f64::max);
        let s = (0..ra.modes.nrows())
            .map(|i| ra.modes[(i, j)].abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-5 * s, "mode {j}: {d} vs {s}");
    }
}

#[test]
fn free_body_with_interfaces_rbe2_stiffens_rbe3_does_not() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [10, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let plain = reduce::reduce(&mesh, &asm, &free(6), &mut quiet).unwrap();
    let with = |c: Coupling| {
        let cfg = ReductionConfig {
            interfaces: vec![iface("fixed", c), iface("tip", c)],
            ..free(6)
        };
        reduce::run(&mesh, &asm, &cfg, &mut quiet).unwrap()
    };
    let rbe3 = with(Coupling::Rbe3);
    let rbe2 = with(Coupling::Rbe2);
    for j in 0..6 {
        let (f0, f2, f3) = (
            plain.mode_info[j].frequency_hz,
            rbe2.basis.mode_info[j].frequency_hz,
            rbe3.basis.mode_info[j].frequency_hz,
        );
        // RBE3 adds 6 constraints on 6 new DOFs: no stiffening at all.
        assert!(rel(f3, f0) < 1e-8, "mode {j}: rbe3 {f3} vs {f0}");
        assert!(f2 >= f0 * (1.0 - 1e-9), "mode {j}: rbe2 {f2} below {f0}");
    }
    for r in [&rbe2, &rbe3] {
        assert_mean_axes(&asm, &r.basis);
        assert!(
            r.report.mean_axis.translation < 1e-10 && r.report.mean_axis.rotation < 1e-10,
            "{:?}",
            r.report.mean_axis
        );
        assert_eq!(r.basis.interfaces.len(), 2);
        // Face area of the end faces, as tributary weights.
        assert!((r.report.interfaces[0].measure - 0.005).abs() < 1e-14);
        // Each master: its body-frame position (the face centroid) and, per
        // basis vector, 3 translation and 3 rotation rows.
        for (k, x) in [0.0, 1.0].into_iter().enumerate() {
            let t = &r.basis.interfaces[k];
            let expected = r.basis.frame.to_body([x, 0.05, 0.025]);
            assert!(
                (0..3).all(|c| (t.position[c] - expected[c]).abs() < 1e-12),
                "{:?}",
                t.position
            );
            assert_eq!((t.translation.nrows(), t.translation.ncols()), (3, 6));
            assert_eq!((t.rotation.nrows(), t.rotation.ncols()), (3, 6));
        }
    }
    // RBE2 with a modal basis too: the face nodes move rigidly with the
    // master, u = t + θ × (x̄ − x̄_m), in body axes.
    let b = &rbe2.basis;
    for (k, name) in ["fixed", "tip"].into_iter().enumerate() {
        let t = &b.interfaces[k];
        for &a in &mesh.group(name).unwrap().nodes {
            let r = [0, 1, 2].map(|c| b.nodes[a][c] - t.position[c]);
            for j in 0..6 {
                let (tr, th) = (
                    [0, 1, 2].map(|c| t.translation[(c, j)]),
                    [0, 1, 2].map(|c| t.rotation[(c, j)]),
                );
                let u = [
                    tr[0] + th[1] * r[2] - th[2] * r[1],
                    tr[1] + th[2] * r[0] - th[0] * r[2],
                    tr[2] + th[0] * r[1] - th[1] * r[0],
                ];
                let scale = (0..b.modes.nrows())
                    .map(|i| b.modes[(i, j)].abs())
                    .fold(0.0, f64::max);
                for c in 0..3 {
                    assert!((b.modes[(3 * a + c, j)] - u[c]).abs() < 1e-12 * scale);
                }
            }
        }
    }
}

#[test]
fn frequency_cutoff_gives_all_modes_below_it() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [8, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let all = reduce::reduce(&mesh, &asm, &free(10), &mut quiet).unwrap();
    let f: Vec<f64> = all.mode_info.iter().map(|m| m.frequency_hz).collect();
    // A cutoff midway between modes 6 and 7 (distinct frequencies there).
    let k = (4..9).find(|&k| rel(f[k], f[k - 1]) > 1e-3).unwrap();
    let fmax = 0.5 * (f[k - 1] + f[k]);
    let cut = |modes: Option<usize>| {
        let c = ReductionConfig {
            modes,
            fmax: Some(fmax),
            ..Default::default()
        };
        reduce::reduce(&mesh, &asm, &c, &mut quiet).unwrap()
    };
    let b = cut(None);
    assert_eq!(b.mode_info.len(), k, "{f:?}, fmax {fmax}");
    for (m, f) in b.mode_info.iter().zip(&f) {
        assert!(rel(m.frequency_hz, *f) < 1e-8);
    }
    // With a count too, the count is an upper bound.
    assert_eq!(cut(Some(2)).mode_info.len(), 2);
    assert_eq!(cut(Some(k + 3)).mode_info.len(), k);
}
