//! Craig–Bampton and Guyan bases against the full model with the same
//! boundary conditions, RBE2 clamping, interface shapes.

mod reduce_support;

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use ffr_reduce::eigen::{self, EigenOptions};
use ffr_reduce::reduce::{
    self, ConstrainedModel, Coupling, Method, ModeKind, ReduceError, ReductionConfig, Reference,
};
use reduce_support::*;

fn clamped_tip(tip: Coupling) -> ReductionConfig {
    ReductionConfig {
        interfaces: vec![iface("fixed", Coupling::Rbe2), iface("tip", tip)],
        reference: Reference::Clamped {
            interface: "fixed".into(),
        },
        ..Default::default()
    }
}

/// Full-model frequencies (the constrained model, same boundary conditions).
fn full_frequencies(model: &ConstrainedModel, count: usize, free: bool) -> Vec<f64> {
    let opts = EigenOptions {
        count,
        exclude_rigid: free,
        ..Default::default()
    };
    let sol = eigen::solve(
        model.stiffness.as_ref(),
        model.mass.as_ref(),
        &opts,
        &mut |_| {},
    )
    .unwrap();
    sol.frequencies_hz()
        .iter()
        .zip(&sol.rigid)
        .filter(|(_, &r)| !r)
        .map(|(&f, _)| f)
        .collect()
}

/// Reduced frequencies for increasing numbers of normal modes: upper bounds
/// of the full model's, each error non-increasing; the first 10 within
/// 0.1 % with `within` normal modes.
fn convergence(
    mesh: &ffr_reduce::mesh::Mesh,
    base: ReductionConfig,
    free: bool,
    counts: &[usize],
    within: usize,
) {
    let asm = assemble(mesh);
    let model = ConstrainedModel::build(mesh, &asm, &base).unwrap();
    let full = full_frequencies(&model, 10, free);
    let mut previous: Option<Vec<f64>> = None;
    for &n in counts {
        let method = if n == 0 {
            Method::Guyan
        } else {
            Method::CraigBampton
        };
        let config = ReductionConfig {
            method,
            modes: (n > 0).then_some(n),
            ..base.clone()
        };
        let r = reduce::run(mesh, &asm, &config, &mut quiet).unwrap();
        let f: Vec<f64> = r.basis.mode_info.iter().map(|m| m.frequency_hz).collect();
        let errors: Vec<f64> = (0..10.min(f.len()))
            .map(|k| (f[k] - full[k]) / full[k])
            .collect();
        eprintln!("n = {n:2}: {} vectors, errors {errors:?}", f.len());
        for (k, e) in errors.iter().enumerate() {
            // Rayleigh–Ritz: reduced frequencies are upper bounds.
            assert!(*e > -1e-9, "n = {n}: mode {k} below the full model: {e}");
            if let Some(p) = &previous {
                if k < p.len() {
                    assert!(
                        *e <= p[k] * (1.0 + 1e-6) + 1e-12,
                        "n = {n}: mode {k} error grew from {} to {e}",
                        p[k]
                    );
                }
            }
        }
        if n == within {
            assert!(
                errors.len() == 10 && errors.iter().all(|&e| e < 1e-3),
                "{n} normal modes: {errors:?}"
            );
        }
        if free {
            assert_eq!(r.report.dropped_rigid_hz.len(), 6);
            assert_mean_axes(&asm, &r.basis);
            assert!(
                r.report.mean_axis.translation < 1e-10 && r.report.mean_axis.rotation < 1e-10,
                "{:?}",
                r.report.mean_axis
            );
        }
        previous = Some(errors);
    }
}

#[test]
fn craig_bampton_converges_to_the_full_model_clamped() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [16, 2, 2], 0.0);
    convergence(
        &mesh,
        clamped_tip(Coupling::Rbe3),
        false,
        &[0, 5, 10, 20, 30],
        30,
    );
}

#[test]
fn craig_bampton_converges_to_the_full_model_free_floating() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [16, 2, 2], 0.0);
    let base = ReductionConfig {
        interfaces: vec![iface("fixed", Coupling::Rbe2), iface("tip", Coupling::Rbe3)],
        ..Default::default()
    };
    // Free-floating: the fixed-interface modes (both ends held) represent
    // the free–free modes less well; 30 modes give 0.2 % at mode 9.
    convergence(&mesh, base, true, &[0, 5, 10, 20, 30, 40, 50], 50);
}

#[test]
fn guyan_reproduces_the_static_tip_stiffness() {
    // A stocky cantilever (L/h = 4): for the slender 1 × 0.1 × 0.05 beam the
    // full model's tip compliance itself is determined to 1e-10 only (dense
    // LU and sparse Cholesky of K_z differ by 1.1e-10; cond(K_z) ≈ 1e9).
    let mesh = beam_hex20([0.4, 0.1, 0.1], [8, 2, 2], 0.0);
    let asm = assemble(&mesh);
    for tip in [Coupling::Rbe2, Coupling::Rbe3] {
        let base = ReductionConfig {
            method: Method::Guyan,
            ..clamped_tip(tip)
        };
        let model = ConstrainedModel::build(&mesh, &asm, &base).unwrap();
        let llt = model.stiffness.sp_cholesky(Side::Lower).unwrap();
        let tip_dofs: Vec<usize> = (0..6).map(|d| model.master_dof(1, d).unwrap()).collect();
        for orthonormalize in [true, false] {
            let config = ReductionConfig {
                orthonormalize,
                ..base.clone()
            };
            let b = reduce::reduce(&mesh, &asm, &config, &mut quiet).unwrap();
            assert_eq!(b.modes.ncols(), 6);
            let t = &b.interfaces[1];
            // Φ_tip (6 × 6): master translation and rotation rows.
            let phi = Mat::from_fn(6, 6, |r, c| {
                if r < 3 {
                    t.translation[(r, c)]
                } else {
                    t.rotation[(r - 3, c)]
                }
            });
            let kinv = b
                .stiffness
                .llt(Side::Lower)
                .unwrap()
                .solve(Mat::<f64>::identity(6, 6));
            let reduced = &phi * &kinv * phi.transpose();
            // Force along z̄ (DOF 2) and moment about ȳ (DOF 4), plus the rest.
            for load in [2usize, 4, 0, 1, 3, 5] {
                let mut f = Mat::<f64>::zeros(model.dof_count(), 1);
                f[(tip_dofs[load], 0)] = 1.0;
                let mut u = llt.solve(&f);
                let r = &f - &model.stiffness * &u;
                u += llt.solve(&r);
                let scale = (0..6)
                    .map(|d| u[(tip_dofs[d], 0)].abs())
                    .fold(0.0, f64::max);
                for d in 0..6 {
                    let e = (reduced[(d, load)] - u[(tip_dofs[d], 0)]).abs() / scale;
                    assert!(
                        e < 1e-10,
                        "{tip:?} orthonormalize {orthonormalize}: load {load}, response {d}: {e:e}"
                    );
                }
            }
        }
    }
}

#[test]
fn rbe2_clamp_equals_clamping_the_nodes() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [12, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let config = ReductionConfig {
        modes: Some(10),
        ..clamped_tip(Coupling::Rbe3)
    };
    let config = ReductionConfig {
        interfaces: vec![config.interfaces[0].clone()],
        ..config
    };
    let b = reduce::reduce(&mesh, &asm, &config, &mut quiet).unwrap();
    let mut keep = vec![true; 3 * mesh.nodes.len()];
    for &a in &mesh.group("fixed").unwrap().nodes {
        keep[3 * a..3 * a + 3].fill(false);
    }
    let k = eigen::restrict(asm.stiffness.as_ref(), &keep).unwrap();
    let m = eigen::restrict(asm.mass().as_ref(), &keep).unwrap();
    let sol = eigen::solve(
        k.as_ref(),
        m.as_ref(),
        &EigenOptions {
            count: 10,
            ..Default::default()
        },
        &mut |_| {},
    )
    .unwrap();
    assert_eq!((b.mode_info.len(), sol.eigenvalues.len()), (10, 10));
    for (info, f) in b.mode_info.iter().zip(sol.frequencies_hz()) {
        assert!(
            rel(info.frequency_hz, f) < 1e-9,
            "{} vs {f}",
            info.frequency_hz
        );
    }
    // The clamped face does not move; the frame is on the master (face centre).
    for &a in &mesh.group("fixed").unwrap().nodes {
        for j in 0..b.modes.ncols() {
            assert!((0..3).all(|c| b.modes[(3 * a + c, j)] == 0.0));
        }
    }
    let o = b.frame.origin;
    assert!(
        o[0].abs() < 1e-15 && (o[1] - 0.05).abs() < 1e-15 && (o[2] - 0.025).abs() < 1e-15,
        "{o:?}"
    );
}

#[test]
fn unorthonormalized_craig_bampton_and_interface_shapes() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [12, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let config = ReductionConfig {
        method: Method::CraigBampton,
        modes: Some(4),
        orthonormalize: false,
        ..clamped_tip(Coupling::Rbe2)
    };
    let b = reduce::reduce(&mesh, &asm, &config, &mut quiet).unwrap();
    assert_eq!(b.modes.ncols(), 10);
    let t = &b.interfaces[1];
    for j in 0..10 {
        match &b.mode_info[j].kind {
            ModeKind::Constraint { interface, dof } => {
                assert_eq!((interface.as_str(), *dof), ("tip", j));
                for d in 0..6 {
                    let v = if d < 3 {
                        t.translation[(d, j)]
                    } else {
                        t.rotation[(d - 3, j)]
                    };
                    assert!((v - if d == j { 1.0 } else { 0.0 }).abs() < 1e-12);
                }
            }
            ModeKind::FixedInterface => {
                assert!(j >= 6);
                assert!((0..3).all(
                    |d| t.translation[(d, j)].abs() < 1e-14 && t.rotation[(d, j)].abs() < 1e-14
                ));
            }
            k => panic!("unexpected kind {k:?}"),
        }
    }
    // RBE2: every tip node moves rigidly with the master, u = t + θ × (x̄ − x̄_m), body axes.
    for &a in &mesh.group("tip").unwrap().nodes {
        let r = [0, 1, 2].map(|k| b.nodes[a][k] - t.position[k]);
        for j in 0..10 {
            let (tr, th) = (
                [0, 1, 2].map(|k| t.translation[(k, j)]),
                [0, 1, 2].map(|k| t.rotation[(k, j)]),
            );
            let rigid = [
                tr[0] + th[1] * r[2] - th[2] * r[1],
                tr[1] + th[2] * r[0] - th[0] * r[2],
                tr[2] + th[0] * r[1] - th[1] * r[0],
            ];
            for k in 0..3 {
                assert!((b.modes[(3 * a + k, j)] - rigid[k]).abs() < 1e-12);
            }
        }
    }
    // Fixed-interface modes carry their frequencies, constraint modes √(k_ii/m_ii).
    for j in 0..10 {
        let f = (b.stiffness[(j, j)] / b.mass[(j, j)]).sqrt() / (2.0 * std::f64::consts::PI);
        assert!(rel(b.mode_info[j].frequency_hz, f) < 1e-8);
    }
}

#[test]
fn configuration_errors() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [4, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let run = |c: ReductionConfig| {
        reduce::reduce(&mesh, &asm, &c, &mut quiet)
            .unwrap_err()
            .to_string()
    };
    let e = run(ReductionConfig {
        method: Method::CraigBampton,
        ..Default::default()
    });
    assert!(e.contains("needs at least one interface"), "{e}");
    let e = run(ReductionConfig {
        interfaces: vec![iface("nope", Coupling::Rbe2)],
        ..Default::default()
    });
    assert!(
        e.contains("'nope'") && e.contains("fixed (surface)") && e.contains("C (point)"),
        "{e}"
    );
    let e = run(ReductionConfig {
        reference: Reference::Clamped {
            interface: "fixed".into(),
        },
        ..Default::default()
    });
    assert!(
        e.contains("reference.interface") && e.contains("valid: none"),
        "{e}"
    );
    let e = run(ReductionConfig {
        orthonormalize: false,
        method: Method::Guyan,
        ..ReductionConfig {
            interfaces: vec![iface("tip", Coupling::Rbe2)],
            ..Default::default()
        }
    });
    assert!(e.contains("orthonormalize"), "{e}");
    let e = run(ReductionConfig {
        interfaces: vec![iface("C", Coupling::Rbe2)],
        ..Default::default()
    });
    assert!(
        e.contains("interface 'C'")
            && e.contains("has 1 node(s)")
            && e.contains("at least 3 nodes"),
        "{e}"
    );
    let e = run(ReductionConfig {
        interfaces: vec![iface("C", Coupling::Rbe3)],
        ..Default::default()
    });
    assert!(
        e.contains("interface 'C'") && e.contains("has 1 node(s)"),
        "{e}"
    );
    let e = run(ReductionConfig {
        interfaces: vec![
            iface("fixed", Coupling::Rbe2),
            iface("fixed", Coupling::Rbe3),
        ],
        ..Default::default()
    });
    assert!(e.contains("twice"), "{e}");
    let e = run(ReductionConfig {
        interfaces: vec![iface("fixed", Coupling::Rbe3), iface("tip", Coupling::Rbe3)],
        reference: Reference::ThreePoint {
            points: ["fixed".into(), "tip".into(), "nowhere".into()],
        },
        ..Default::default()
    });
    assert!(
        e.contains("'nowhere'") && e.contains("C (point group)") && e.contains("tip (interface)"),
        "{e}"
    );
    let e = run(ReductionConfig {
        method: Method::Guyan,
        modes: Some(3),
        interfaces: vec![iface("tip", Coupling::Rbe2)],
        ..Default::default()
    });
    assert!(e.contains("guyan has no normal modes"), "{e}");
}

#[test]
fn craig_bampton_frequency_cutoff_selects_the_normal_modes_below_it() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [8, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let base = ReductionConfig {
        method: Method::CraigBampton,
        modes: Some(8),
        orthonormalize: false,
        ..clamped_tip(Coupling::Rbe2)
    };
    let all = reduce::run(&mesh, &asm, &base, &mut quiet).unwrap();
    let f = all.report.normal_mode_hz.clone();
    assert_eq!(f.len(), 8);
    let k = (3..8).find(|&k| rel(f[k], f[k - 1]) > 1e-3).unwrap();
    let fmax = 0.5 * (f[k - 1] + f[k]);
    let cut = reduce::run(
        &mesh,
        &asm,
        &ReductionConfig {
            modes: None,
            fmax: Some(fmax),
            ..base.clone()
        },
        &mut quiet,
    )
    .unwrap();
    assert_eq!(cut.report.normal_mode_hz.len(), k, "{f:?}, fmax {fmax}");
    assert_eq!(cut.basis.modes.ncols(), 6 + k);
    for (a, b) in cut.report.normal_mode_hz.iter().zip(&f) {
        assert!(rel(*a, *b) < 1e-8);
    }
    // A cutoff below the first normal mode is an error naming the lowest.
    let e = reduce::run(
        &mesh,
        &asm,
        &ReductionConfig {
            modes: None,
            fmax: Some(0.5 * f[0]),
            ..base
        },
        &mut quiet,
    )
    .unwrap_err();
    let ReduceError::BelowCutoff { lowest_hz, .. } = &e else {
        panic!("{e}")
    };
    assert!(rel(lowest_hz.unwrap(), f[0]) < 1e-8, "{e}");
}

/// The full model built here, independently of `ConstrainedModel`: the
/// nodes of the face `fixed` removed (an RBE2 clamp fixes them), the nodes
/// of `tip` replaced by the rigid motion of the 6-DOF master at the face
/// centre (`u = t + θ × (x − x_m)`), dense `Tᵀ K T`; its static tip
/// compliance against Guyan's `Φ_tip K_ff⁻¹ Φ_tipᵀ`, for unit forces and
/// moments.
#[test]
fn guyan_tip_compliance_equals_an_independent_full_model() {
    let (l, w, h) = (0.4, 0.1, 0.1);
    let mesh = beam_hex20([l, w, h], [8, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let n = mesh.nodes.len();
    let fixed = &mesh.group("fixed").unwrap().nodes;
    let tip = &mesh.group("tip").unwrap().nodes;
    // Coordinates: the DOFs of the other nodes, then the six master DOFs.
    let mut index = vec![usize::MAX; 3 * n];
    let mut nc = 0;
    for a in 0..n {
        if !fixed.contains(&a) && !tip.contains(&a) {
            for c in 0..3 {
                index[3 * a + c] = nc;
                nc += 1;
            }
        }
    }
    let master = [l, w / 2.0, h / 2.0];
    let nz = nc + 6;
    let t = Mat::from_fn(3 * n, nz, |row, col| {
        let (a, c) = (row / 3, row % 3);
        if fixed.contains(&a) {
            0.0
        } else if tip.contains(&a) {
            let r = [0, 1, 2].map(|k| mesh.nodes[a][k] - master[k]);
            match col.checked_sub(nc) {
                Some(d) if d < 3 => f64::from(u8::from(d == c)),
                // (θ × r)_c for unit θ along d - 3
                Some(d) => {
                    let mut th = [0.0; 3];
                    th[d - 3] = 1.0;
                    [
                        th[1] * r[2] - th[2] * r[1],
                        th[2] * r[0] - th[0] * r[2],
                        th[0] * r[1] - th[1] * r[0],
                    ][c]
                }
                None => 0.0,
            }
        } else {
            f64::from(u8::from(index[row] == col))
        }
    });
    let kt = &asm.stiffness * &t;
    let kz = t.transpose() * kt;
    let unit = Mat::from_fn(nz, 6, |r, c| f64::from(u8::from(r == nc + c)));
    let u = kz.partial_piv_lu().solve(&unit);
    let full = Mat::from_fn(6, 6, |r, c| u[(nc + r, c)]);

    let config = ReductionConfig {
        method: Method::Guyan,
        ..clamped_tip(Coupling::Rbe2)
    };
    let b = reduce::reduce(&mesh, &asm, &config, &mut quiet).unwrap();
    let s = &b.interfaces[1];
    assert!((0..3).all(|k| (s.position[k] - (master[k] - b.frame.origin[k])).abs() < 1e-15));
    let phi = Mat::from_fn(6, 6, |r, c| {
        if r < 3 {
            s.translation[(r, c)]
        } else {
            s.rotation[(r - 3, c)]
        }
    });
    let kinv = b
        .stiffness
        .llt(Side::Lower)
        .unwrap()
        .solve(Mat::<f64>::identity(6, 6));
    let guyan = &phi * &kinv * phi.transpose();
    // Force along z (tip deflection), moment about y, and every other load.
    let mut worst = 0.0f64;
    for load in 0..6 {
        let scale = (0..6).map(|d| full[(d, load)].abs()).fold(0.0, f64::max);
        for d in 0..6 {
            let e = (guyan[(d, load)] - full[(d, load)]).abs() / scale;
            assert!(e < 1e-10, "load {load}, response {d}: {e:e}");
            worst = worst.max(e);
        }
    }
    eprintln!("Guyan vs independent full model: largest relative difference {worst:e}");
    // Not vacuous: the tip deflection under F_z is the beam's, roughly
    // (Timoshenko cantilever, L/h = 4, within 10 %).
    let mat = ffr_reduce::fem::Material::STEEL;
    let (e, g) = (
        mat.youngs_modulus,
        mat.youngs_modulus / (2.0 * (1.0 + mat.poisson_ratio)),
    );
    let i = w * h.powi(3) / 12.0;
    let beam = l.powi(3) / (3.0 * e * i) + l / (5.0 / 6.0 * g * w * h);
    assert!(rel(full[(2, 2)], beam) < 0.1, "{} vs {beam}", full[(2, 2)]);
}

/// The reduced matrices of every Craig–Bampton variant are `Φᵀ K Φ`,
/// `Φᵀ M Φ` of the full assembled `K`, `M` and the expanded nodal shapes;
/// orthonormalised, they are `I` and `diag(ω²)` with the reported
/// frequencies.
#[test]
fn craig_bampton_reduced_matrices_are_projections_of_the_full_ones() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [8, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let (k, m) = (asm.stiffness.clone(), asm.mass());
    let free = ReductionConfig {
        interfaces: vec![iface("fixed", Coupling::Rbe2), iface("tip", Coupling::Rbe3)],
        ..Default::default()
    };
    for (name, base) in [("clamped", clamped_tip(Coupling::Rbe3)), ("free", free)] {
        for orthonormalize in [true, false] {
            if name == "free" && !orthonormalize {
                continue; // rejected by validate
            }
            let config = ReductionConfig {
                method: Method::CraigBampton,
                modes: Some(5),
                orthonormalize,
                ..base.clone()
            };
            let b = reduce::reduce(&mesh, &asm, &config, &mut quiet).unwrap();
            let (kp, mp) = (project(&k, &b.modes), project(&m, &b.modes));
            let nv = b.modes.ncols();
            let kscale = (0..nv).map(|i| kp[(i, i)].abs()).fold(0.0, f64::max);
            let mscale = (0..nv).map(|i| mp[(i, i)].abs()).fold(0.0, f64::max);
            for i in 0..nv {
                for j in 0..nv {
                    let what = format!("{name} orthonormalize {orthonormalize} ({i}, {j})");
                    assert!(
                        (b.stiffness[(i, j)] - kp[(i, j)]).abs() < 1e-9 * kscale,
                        "K {what}"
                    );
                    assert!(
                        (b.mass[(i, j)] - mp[(i, j)]).abs() < 1e-10 * mscale,
                        "M {what}"
                    );
                    if orthonormalize {
                        let id = f64::from(u8::from(i == j));
                        assert!((mp[(i, j)] - id).abs() < 1e-10, "M = I {what}");
                        if i != j {
                            assert!(kp[(i, j)].abs() < 1e-9 * kscale, "K diagonal {what}");
                        }
                    }
                }
                if orthonormalize {
                    let w = 2.0 * std::f64::consts::PI * b.mode_info[i].frequency_hz;
                    assert!(rel(w * w, kp[(i, i)]) < 1e-8, "{name} mode {i}");
                }
            }
            let expected = if name == "free" { 6 + 6 + 5 - 6 } else { 6 + 5 };
            assert_eq!(nv, expected, "{name}");
        }
    }
}

#[test]
fn reductions_are_deterministic() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [8, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let config = ReductionConfig {
        interfaces: vec![iface("fixed", Coupling::Rbe2), iface("tip", Coupling::Rbe3)],
        method: Method::CraigBampton,
        modes: Some(6),
        ..Default::default()
    };
    let a = reduce::reduce(&mesh, &asm, &config, &mut quiet).unwrap();
    let b = reduce::reduce(&mesh, &asm, &config, &mut quiet).unwrap();
    let same = |x: &Mat<f64>, y: &Mat<f64>| {
        x.nrows() == y.nrows()
            && x.ncols() == y.ncols()
            && (0..x.nrows())
                .all(|i| (0..x.ncols()).all(|j| x[(i, j)].to_bits() == y[(i, j)].to_bits()))
    };
    assert!(same(&a.modes, &b.modes) && same(&a.stiffness, &b.stiffness) && same(&a.mass, &b.mass));
    for (p, q) in a.interfaces.iter().zip(&b.interfaces) {
        assert!(same(&p.translation, &q.translation) && same(&p.rotation, &q.rotation));
    }
}
