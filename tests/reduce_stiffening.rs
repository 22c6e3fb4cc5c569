//! The stiffening stage: static solutions of the unit load cases against
//! the full model (loads formed here from the body-force definitions),
//! inertia relief and the mean-axis conditions, bar theory for an axial tip
//! force and a spinning bar, the projected geometric stiffness, determinism
//! and the switches that turn the stage off.

mod reduce_support;

use faer::Mat;
use ffr_reduce::config::{Config, Overrides};
use ffr_reduce::fem::{Assembly, Material};
use ffr_reduce::mesh::Mesh;
use ffr_reduce::reduce::stiffening::{nodal_displacements, static_solution, StaticSolution};
use ffr_reduce::reduce::{
    self, ConstrainedModel, Coupling, LoadCase, Method, ReductionConfig, Reference,
};
use reduce_support::*;

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `ω × (ω × x)`.
fn centripetal(w: [f64; 3], x: [f64; 3]) -> [f64; 3] {
    cross(w, cross(w, x))
}

fn unit(k: u8) -> [f64; 3] {
    let mut e = [0.0; 3];
    e[k as usize] = 1.0;
    e
}

/// The rigid-frame acceleration of a unit case at the body point `x`, from
/// `a = a_O + α × x + ω × (ω × x)`: the coefficient of `ω_i ω_j` by
/// polarisation, `W(e_i + e_j) − W(e_i) − W(e_j)` (`i < j`) and `W(e_i)`.
fn field(case: &LoadCase, x: [f64; 3]) -> [f64; 3] {
    match *case {
        LoadCase::Acceleration { axis } => unit(axis),
        LoadCase::AngularAcceleration { axis } => cross(unit(axis), x),
        LoadCase::Centrifugal { i, j } if i == j => centripetal(unit(i), x),
        LoadCase::Centrifugal { i, j } => {
            let s = [0, 1, 2].map(|k| unit(i)[k] + unit(j)[k]);
            let (a, b, c) = (
                centripetal(s, x),
                centripetal(unit(i), x),
                centripetal(unit(j), x),
            );
            [0, 1, 2].map(|k| a[k] - b[k] - c[k])
        }
        LoadCase::Interface { .. } => [0.0; 3],
    }
}

/// `f_z = Tᵀ f_y` with `f_y` from the dense `M` (nodal part: `−M a`, mesh
/// axes) and a unit master entry; `T` from the model's expansion of `I`.
fn loads_z(mesh: &Mesh, asm: &Assembly, model: &ConstrainedModel, cases: &[LoadCase]) -> Mat<f64> {
    let n = mesh.nodes.len();
    let nz = model.dof_count();
    let (tn, tm) = model.expand(Mat::<f64>::identity(nz, nz).as_ref());
    let m = asm.mass().to_dense();
    let ax = model.frame.axes;
    let mut f = Mat::<f64>::zeros(nz, cases.len());
    for (k, case) in cases.iter().enumerate() {
        let fy = if let LoadCase::Interface { interface, dof } = case {
            let i = model
                .interfaces
                .iter()
                .position(|g| &g.name == interface)
                .unwrap();
            let mut e = Mat::<f64>::zeros(tm.nrows(), 1);
            e[(6 * i + *dof as usize, 0)] = 1.0;
            tm.transpose() * &e
        } else {
            let acc = Mat::from_fn(3 * n, 1, |r, _| {
                let ab = field(case, model.frame.to_body(mesh.nodes[r / 3]));
                (0..3).map(|q| ax[q][r % 3] * ab[q]).sum::<f64>()
            });
            let nodal = -(&m * &acc);
            tn.transpose() * &nodal
        };
        f.col_mut(k).copy_from(fy.col(0));
    }
    f
}

fn col_norm(a: &Mat<f64>, j: usize) -> f64 {
    a.col(j).norm_l2()
}

/// Solves `config`'s cases; checks `K_z u = f` (free: `f̃`) to 1e-10
/// relative and returns the model, the solution and the reference loads.
fn solve_and_check(
    mesh: &Mesh,
    config: &ReductionConfig,
) -> (ConstrainedModel, StaticSolution, Mat<f64>) {
    let asm = assemble(mesh);
    let model = ConstrainedModel::build(mesh, &asm, config).unwrap();
    let cases = LoadCase::all(config.interfaces.iter().map(|i| i.name.as_str()));
    let sol = static_solution(mesh, &asm, &model, &config.reference, &cases).unwrap();
    let f = loads_z(mesh, &asm, &model, &cases);
    let k = &model.stiffness;
    let target = if config.reference == Reference::Free {
        let r = model.rigid_modes(mesh);
        let m = &model.mass;
        let mr = m * &r;
        let rmr = r.transpose() * &mr;
        let coef = faer::linalg::solvers::Solve::solve(
            &rmr.llt(faer::Side::Lower).unwrap(),
            &(r.transpose() * &f),
        );
        &f - &mr * &coef
    } else {
        f.clone()
    };
    // normwise backward error ‖K u − f‖ / ‖ |K| |u| + |f| ‖ (the scale of the
    // rounding errors of K u: bending loads on a slender part make ‖K u‖
    // sums of terms 10⁷ times larger than f)
    let res = k * &sol.displacements - &target;
    let kd = k.to_dense();
    let abs = |a: &Mat<f64>| Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)].abs());
    let scale = &abs(&kd) * &abs(&sol.displacements) + abs(&target);
    for j in 0..cases.len() {
        let fj = col_norm(&f, j);
        if fj == 0.0 || col_norm(&sol.loads, j) == 0.0 {
            // nothing to carry (a load on the clamp), or balanced by the
            // rigid-body inertia alone
            assert!(col_norm(&target, j) <= 1e-12 * fj, "{}", cases[j].name());
            assert_eq!(col_norm(&sol.displacements, j), 0.0, "{}", cases[j].name());
            continue;
        }
        let r = col_norm(&res, j) / col_norm(&scale, j);
        assert!(
            r < 1e-10,
            "{:?} {}: residual {r:e}",
            config.reference,
            cases[j].name()
        );
        let load_err = (0..f.nrows())
            .map(|i| (sol.loads[(i, j)] - target[(i, j)]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            load_err <= 1e-11 * fj,
            "{}: loads differ by {load_err:e}",
            cases[j].name()
        );
    }
    assert!(sol.residual < 1e-10, "reported residual {:e}", sol.residual);
    (model, sol, f)
}

#[test]
fn statics_satisfy_the_full_model_under_every_reference() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [8, 2, 2], 0.0);
    let ifs = vec![iface("fixed", Coupling::Rbe2), iface("tip", Coupling::Rbe3)];
    let clamped = ReductionConfig {
        interfaces: ifs.clone(),
        reference: Reference::Clamped {
            interface: "fixed".into(),
        },
        ..Default::default()
    };
    let (model, sol, f) = solve_and_check(&mesh, &clamped);
    // the loads on the clamp go into the support: zero
    assert_eq!(col_norm(&f, 12), 0.0);
    assert!(model.master_dof(0, 0).is_none());
    assert!(col_norm(&sol.displacements, 18) > 0.0);
    let three_point = ReductionConfig {
        interfaces: vec![iface("fixed", Coupling::Rbe3), iface("tip", Coupling::Rbe3)],
        reference: Reference::ThreePoint {
            points: ["fixed".into(), "tip".into(), "C".into()],
        },
        ..Default::default()
    };
    solve_and_check(&mesh, &three_point);
}

#[test]
fn inertia_relief_balances_the_loads_and_keeps_mean_axes() {
    // rotated in the mesh so that the body axes differ from the mesh axes
    let mesh = beam_hex20([1.0, 0.1, 0.05], [8, 2, 2], 0.4);
    for ifs in [
        vec![],
        vec![iface("fixed", Coupling::Rbe2), iface("tip", Coupling::Rbe3)],
    ] {
        let config = ReductionConfig {
            interfaces: ifs,
            ..Default::default()
        };
        let (model, sol, f) = solve_and_check(&mesh, &config);
        assert!(sol.reaction < 1e-10, "support reactions {:e}", sol.reaction);
        let r = model.rigid_modes(&mesh);
        let scale_r = r.norm_l2();
        let balance = r.transpose() * &sol.loads;
        let mean = r.transpose() * (&model.mass * &sol.displacements);
        let mut nontrivial = 0;
        for j in 0..sol.loads.ncols() {
            let fj = col_norm(&f, j);
            let b = balance.col(j).norm_l2();
            assert!(b <= 1e-12 * scale_r * fj, "case {j}: Rᵀf̃ = {b:e}");
            let u = col_norm(&sol.displacements, j);
            let mu = (&model.mass * &sol.displacements).col(j).norm_l2();
            assert!(
                mean.col(j).norm_l2() <= 1e-12 * scale_r * mu.max(f64::MIN_POSITIVE),
                "case {j}: RᵀMu"
            );
            if u > 0.0 {
                nontrivial += 1;
            }
        }
        // the 6 rigid-acceleration cases are balanced by the inertia alone;
        // the 6 centrifugal ones and every interface load deform the body
        for j in 0..6 {
            assert_eq!(col_norm(&sol.displacements, j), 0.0, "case {j}");
        }
        assert_eq!(nontrivial, sol.loads.ncols() - 6);
    }
}

const BAR: [f64; 3] = [1.0, 0.05, 0.05];

fn bar_model(tip: Coupling) -> (Mesh, Assembly, ConstrainedModel, ReductionConfig) {
    let mesh = beam_hex20(BAR, [20, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let config = ReductionConfig {
        interfaces: vec![iface("fixed", Coupling::Rbe2), iface("tip", tip)],
        reference: Reference::Clamped {
            interface: "fixed".into(),
        },
        ..Default::default()
    };
    let model = ConstrainedModel::build(&mesh, &asm, &config).unwrap();
    (mesh, asm, model, config)
}

/// Mean axial displacement of the cross-section nodes at `x`.
fn section_mean(mesh: &Mesh, u: &Mat<f64>, col: usize, x: f64) -> f64 {
    let nodes: Vec<usize> = (0..mesh.nodes.len())
        .filter(|&a| (mesh.nodes[a][0] - x).abs() < 1e-9)
        .collect();
    assert!(!nodes.is_empty());
    nodes.iter().map(|&a| u[(3 * a, col)]).sum::<f64>() / nodes.len() as f64
}

#[test]
fn axial_tip_force_gives_bar_stress_and_elongation() {
    let (mesh, asm, model, config) = bar_model(Coupling::Rbe3);
    let case = LoadCase::Interface {
        interface: "tip".into(),
        dof: 0,
    };
    let sol = static_solution(&mesh, &asm, &model, &config.reference, &[case]).unwrap();
    let u = nodal_displacements(&model, &sol);
    let (_, master) = model.expand(sol.displacements.as_ref());
    let steel = Material::STEEL;
    let area = BAR[1] * BAR[2];
    let (p, l) = (1.0, BAR[0]);
    // strain of the middle part (nodes every 0.025 m), σ = E ε, times A
    let (x0, x1) = (0.3, 0.7);
    let strain = (section_mean(&mesh, &u, 0, x1) - section_mean(&mesh, &u, 0, x0)) / (x1 - x0);
    let force = steel.youngs_modulus * strain * area;
    assert!(rel(force, p) < 0.01, "σA = {force}");
    let tip = master[(6, 0)];
    let bar = p * l / (steel.youngs_modulus * area);
    assert!(rel(tip, bar) < 0.01, "tip {tip:e}, bar theory {bar:e}");
}

#[test]
fn spinning_bar_stretches_as_bar_theory() {
    let (mesh, asm, model, config) = bar_model(Coupling::Rbe3);
    // body frame on the clamp's master (x = 0, section centre): the bar
    // spins about z̄ through its root
    let case = LoadCase::Centrifugal { i: 2, j: 2 };
    let sol = static_solution(&mesh, &asm, &model, &config.reference, &[case]).unwrap();
    let (_, master) = model.expand(sol.displacements.as_ref());
    let steel = Material::STEEL;
    let l = BAR[0];
    let bar = steel.density * l.powi(3) / (3.0 * steel.youngs_modulus);
    let tip = master[(6, 0)];
    assert!(rel(tip, bar) < 0.01, "tip {tip:e}, ρΩ²L³/(3E) = {bar:e}");
}

fn small_config() -> ReductionConfig {
    ReductionConfig {
        interfaces: vec![iface("fixed", Coupling::Rbe2), iface("tip", Coupling::Rbe3)],
        reference: Reference::Clamped {
            interface: "fixed".into(),
        },
        method: Method::CraigBampton,
        modes: Some(4),
        ..Default::default()
    }
}

#[test]
fn stage_stores_every_case_in_storage_order() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [6, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let config = small_config();
    let r = reduce::run(&mesh, &asm, &config, &mut quiet).unwrap();
    let s = r.basis.stiffening.as_ref().expect("stiffening");
    let expected = LoadCase::all(["fixed", "tip"]);
    assert_eq!(
        s.cases.iter().map(|c| c.load.clone()).collect::<Vec<_>>(),
        expected
    );
    let m = r.basis.modes.ncols();
    for c in &s.cases {
        assert_eq!(
            (c.matrix.nrows(), c.matrix.ncols()),
            (m, m),
            "{}",
            c.load.name()
        );
        for i in 0..m {
            for j in 0..m {
                assert_eq!(
                    c.matrix[(i, j)],
                    c.matrix[(j, i)],
                    "{} not symmetric",
                    c.load.name()
                );
            }
        }
    }
    // the clamp carries its own loads: no stress
    for c in &s.cases[12..18] {
        assert_eq!(c.matrix.norm_max(), 0.0, "{}", c.load.name());
    }
    // spin about z̄ through the root stretches the bar along x̄: a tension
    // field, whose geometric stiffness is positive semi-definite
    let spin = &s
        .case(&LoadCase::Centrifugal { i: 2, j: 2 })
        .unwrap()
        .matrix;
    let eig = spin.self_adjoint_eigen(faer::Side::Lower).unwrap();
    let lmax = (0..m).map(|k| eig.S()[k]).fold(0.0, f64::max);
    assert!(lmax > 0.0);
    for k in 0..m {
        assert!(
            eig.S()[k] > -1e-10 * lmax,
            "eigenvalue {} of omega_zz",
            eig.S()[k]
        );
    }
    let summary = r.report.stiffening.expect("summary");
    assert_eq!(summary.cases, 24);
    assert!(r.report.timings.iter().any(|(k, _)| *k == "stiffening"));
    let off = ReductionConfig {
        stiffening: false,
        ..config
    };
    let r = reduce::run(&mesh, &asm, &off, &mut quiet).unwrap();
    assert!(r.basis.stiffening.is_none() && r.report.stiffening.is_none());
    assert!(!r.report.timings.iter().any(|(k, _)| *k == "stiffening"));
}

#[test]
fn craig_bampton_solves_the_statics_with_its_interior_factor() {
    // the stage's statics come from K_ii's factor and the Schur complement;
    // the reported backward error is that of K_z u = f (free: f̃) on every row
    let mesh = beam_hex20([1.0, 0.1, 0.05], [8, 2, 2], 0.3);
    let asm = assemble(&mesh);
    let ifs = vec![iface("fixed", Coupling::Rbe3), iface("tip", Coupling::Rbe3)];
    for reference in [
        Reference::Free,
        Reference::Clamped {
            interface: "fixed".into(),
        },
        Reference::ThreePoint {
            points: ["fixed".into(), "tip".into(), "C".into()],
        },
    ] {
        for method in [Method::CraigBampton, Method::Guyan] {
            let config = ReductionConfig {
                interfaces: ifs.clone(),
                reference: reference.clone(),
                method,
                modes: (method == Method::CraigBampton).then_some(4),
                ..Default::default()
            };
            let r = reduce::run(&mesh, &asm, &config, &mut quiet).unwrap();
            let s = r.report.stiffening.expect("stiffening");
            assert!(
                s.residual < 1e-10,
                "{reference:?} {method:?}: {:e}",
                s.residual
            );
            assert_eq!(s.reaction, 0.0);
        }
    }
}

#[test]
fn stored_matrices_are_the_projection_of_the_direct_statics() {
    // the stage (Craig–Bampton: statics through K_ii's factor) against the
    // direct solve of K_z (free: 3-2-1 support) projected on the same basis
    let mesh = beam_hex20([1.0, 0.1, 0.05], [8, 2, 2], 0.3);
    let asm = assemble(&mesh);
    for reference in [
        Reference::Free,
        Reference::Clamped {
            interface: "fixed".into(),
        },
    ] {
        let config = ReductionConfig {
            interfaces: vec![iface("fixed", Coupling::Rbe2), iface("tip", Coupling::Rbe3)],
            reference,
            method: Method::CraigBampton,
            modes: Some(4),
            ..Default::default()
        };
        let b = reduce::reduce(&mesh, &asm, &config, &mut quiet).unwrap();
        let model = ConstrainedModel::build(&mesh, &asm, &config).unwrap();
        let cases = LoadCase::all(["fixed", "tip"]);
        let sol = static_solution(&mesh, &asm, &model, &config.reference, &cases).unwrap();
        let u = nodal_displacements(&model, &sol);
        let direct = ffr_reduce::fem::projected_geometric_stiffness(
            &mesh,
            &asm,
            u.as_ref(),
            b.modes.as_ref(),
        )
        .unwrap();
        let stored = b.stiffening.unwrap();
        let scale = direct.iter().map(|g| g.norm_max()).fold(0.0, f64::max);
        for (c, g) in stored.cases.iter().zip(&direct) {
            let d = (&c.matrix - g).norm_max();
            assert!(
                d <= 1e-8 * scale,
                "{:?} {}: {d:e} of {scale:e}",
                config.reference,
                c.load.name()
            );
        }
    }
}

#[test]
fn same_bits_on_one_and_two_threads() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [6, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let run = |threads: usize, config: &ReductionConfig| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let model = ConstrainedModel::build(&mesh, &asm, config).unwrap();
            let cases = LoadCase::all(config.interfaces.iter().map(|i| i.name.as_str()));
            let sol = static_solution(&mesh, &asm, &model, &config.reference, &cases).unwrap();
            let b = reduce::reduce(&mesh, &asm, config, &mut quiet).unwrap();
            let mut bits: Vec<u64> = sol
                .displacements
                .col_iter()
                .flat_map(|c| c.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
                .collect();
            for c in &b.stiffening.unwrap().cases {
                bits.extend(
                    c.matrix
                        .col_iter()
                        .flat_map(|c| c.iter().map(|v| v.to_bits()).collect::<Vec<_>>()),
                );
            }
            bits
        })
    };
    for config in [
        small_config(),
        ReductionConfig {
            interfaces: small_config().interfaces,
            modes: Some(4),
            ..Default::default()
        },
    ] {
        assert_eq!(run(1, &config), run(2, &config), "{:?}", config.reference);
    }
}

#[test]
fn configuration_and_command_line_turn_stiffening_off() {
    assert!(Config::from_str("").unwrap().stiffening);
    assert!(
        Config::from_str("[stiffening]\nenabled = true\n")
            .unwrap()
            .stiffening
    );
    let c = Config::from_str("[stiffening]\nenabled = false\n").unwrap();
    assert!(!c.stiffening && !c.reduction().stiffening);
    assert_eq!(
        c.to_json()["stiffening"]["enabled"],
        serde_json::json!(false)
    );
    let e = Config::from_str("[stiffening]\nenable = false\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("stiffening.enable") && e.contains("enabled"),
        "{e}"
    );
    let e = Config::from_str("[stiffening]\nenabled = 1\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("stiffening.enabled"), "{e}");
    let mut c = Config::default();
    c.apply(Overrides {
        stiffening: Some(false),
        ..Default::default()
    })
    .unwrap();
    assert!(!c.reduction().stiffening);
    assert_eq!(c.origin_of("stiffening.enabled"), "command line");
    // the command: `reduce --no-stiffening` reports no stiffening
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let run = |extra: &[&str]| -> serde_json::Value {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_ffr-reduce"))
            .arg("reduce")
            .arg(root.join("meshes/beam_tet10.msh"))
            .arg("--config")
            .arg(root.join("meshes/beam_tet10.toml"))
            .args(["-n", "2", "--json", "-q"])
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let on = run(&[]);
    assert_eq!(on["stiffening"]["cases"], serde_json::json!(24));
    assert!(on["stiffening"]["residual"].as_f64().unwrap() < 1e-10);
    assert_eq!(
        on["config"]["stiffening"]["enabled"],
        serde_json::json!(true)
    );
    let off = run(&["--no-stiffening"]);
    assert!(off["stiffening"].is_null());
    assert_eq!(
        off["config"]["stiffening"]["enabled"],
        serde_json::json!(false)
    );
}
