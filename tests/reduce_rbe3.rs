//! RBE3 interfaces and tributary weights: the master is the weighted
//! least-squares rigid fit of the group's motion, the group stays
//! deformable; weights are tributary areas. Also the three-point condition
//! with a Craig–Bampton basis.

mod reduce_support;

use ffr_reduce::reduce::facets::{tributary, WeightKind};
use ffr_reduce::reduce::{
    self, ConstrainedModel, Coupling, InterfaceSpec, Method, ReductionConfig, Reference,
};
use nalgebra::{Matrix6, Vector6};
use reduce_support::*;

#[test]
fn tributary_weights_are_areas() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [4, 4, 2], 0.0);
    let g = mesh.group("tip").unwrap();
    let t = tributary(&mesh, g);
    assert_eq!(t.kind, WeightKind::Area);
    assert_eq!(t.facets, 8);
    let total: f64 = t.weights.iter().sum();
    assert!((total - 0.005).abs() < 1e-15, "{total}");
    assert!(t.weights.iter().all(|&w| w > 0.0));
    // HRZ gives the corners of an 8-node face a smaller share than the
    // mid-side nodes (consistent nodal areas would be negative there).
    let (mut corner, mut mid) = (f64::INFINITY, 0.0f64);
    for (&a, &w) in g.nodes.iter().zip(&t.weights) {
        let p = mesh.nodes[a];
        let on_grid = |v: f64, h: f64| ((v / h).round() * h - v).abs() < 1e-12;
        if on_grid(p[1], 0.025) && on_grid(p[2], 0.025) {
            corner = corner.min(w);
        } else {
            mid = mid.max(w);
        }
    }
    assert!(corner < mid);
    let point = tributary(&mesh, mesh.group("C").unwrap());
    assert_eq!(
        (point.kind, point.weights.clone()),
        (WeightKind::Equal, vec![1.0])
    );
}

#[test]
fn rbe3_master_is_the_weighted_least_squares_fit() {
    let mesh = beam_hex20([1.0, 0.1, 0.05], [10, 2, 2], 0.0);
    let asm = assemble(&mesh);
    let master = [1.02, 0.04, 0.03]; // off the centroid on purpose
    let config = ReductionConfig {
        modes: Some(6),
        interfaces: vec![
            iface("fixed", Coupling::Rbe2),
            InterfaceSpec {
                name: "tip".into(),
                coupling: Coupling::Rbe3,
                master: Some(master),
            },
        ],
        reference: Reference::Clamped {
            interface: "fixed".into(),
        },
        ..Default::default()
    };
    let b = reduce::reduce(&mesh, &asm, &config, &mut quiet).unwrap();
    let g = mesh.group("tip").unwrap();
    let w = tributary(&mesh, g).weights;
    let t = &b.interfaces[1];
    // Body frame = mesh axes for the clamped reference; positions relative to the master.
    let xm = t.position;
    for j in 0..b.modes.ncols() {
        // min Σ w_i |u_i − (t + θ × r_i)|²  ⇒  N q = Σ w_i H_iᵀ u_i
        let mut n = Matrix6::<f64>::zeros();
        let mut rhs = Vector6::<f64>::zeros();
        for (&a, &wi) in g.nodes.iter().zip(&w) {
            let r = [0, 1, 2].map(|k| b.nodes[a][k] - xm[k]);
            let h = nalgebra::Matrix3x6::new(
                1.0, 0.0, 0.0, 0.0, r[2], -r[1], //
                0.0, 1.0, 0.0, -r[2], 0.0, r[0], //
                0.0, 0.0, 1.0, r[1], -r[0], 0.0,
            );
            let u = nalgebra::Vector3::new(
                b.modes[(3 * a, j)],
                b.modes[(3 * a + 1, j)],
                b.modes[(3 * a + 2, j)],
            );
            n += h.transpose() * h * wi;
            rhs += h.transpose() * u * wi;
        }
        let q = n.try_inverse().unwrap() * rhs;
        let scale = q.amax();
        for d in 0..6 {
            let got = if d < 3 {
                t.translation[(d, j)]
            } else {
                t.rotation[(d - 3, j)]
            };
            assert!(
                (got - q[d]).abs() < 1e-10 * scale,
                "mode {j} dof {d}: {got} vs {}",
                q[d]
            );
        }
    }
    // The tip face deforms (an RBE2 would keep it plane and rigid).
    let j = 0;
    let fit_residual: f64 = g
        .nodes
        .iter()
        .map(|&a| {
            let r = [0, 1, 2].map(|k| b.nodes[a][k] - xm[k]);
            let th = [t.rotation[(0, j)], t.rotation[(1, j)], t.rotation[(2, j)]];
            let rigid = [
                t.translation[(0, j)] + th[1] * r[2] - th[2] * r[1],
                t.translation[(1, j)] + th[2] * r[0] - th[0] * r[2],
                t.translation[(2, j)] + th[0] * r[1] - th[1] * r[0],
            ];
            (0..3)
                .map(|k| (b.modes[(3 * a + k, j)] - rigid[k]).powi(2))
                .sum::<f64>()
        })
        .sum::<f64>()
        .sqrt();
    assert!(fit_residual > 1e-8, "{fit_residual}");
    let expected = b.frame.to_body(master);
    assert!((0..3).all(|k| (b.interfaces[1].position[k] - expected[k]).abs() < 1e-15));
}

#[test]
fn rbe3_clamp_and_three_point_craig_bampton() {
    let mesh = beam_hex20([1.0, 0.05, 0.05], [12, 2, 2], 0.0);
    let asm = assemble(&mesh);
    // Three-point with A, B RBE3 interfaces and C a node; the two interfaces'
    // remaining master DOFs (3 + 4) are the Craig–Bampton boundary.
    let base = ReductionConfig {
        interfaces: vec![iface("fixed", Coupling::Rbe3), iface("tip", Coupling::Rbe3)],
        reference: Reference::ThreePoint {
            points: ["fixed".into(), "tip".into(), "C".into()],
        },
        ..Default::default()
    };
    let model = ConstrainedModel::build(&mesh, &asm, &base).unwrap();
    assert_eq!(model.boundary().len(), 3 + 4);
    let opts = ffr_reduce::eigen::EigenOptions {
        count: 8,
        ..Default::default()
    };
    let full = ffr_reduce::eigen::solve(
        model.stiffness.as_ref(),
        model.mass.as_ref(),
        &opts,
        &mut |_| {},
    )
    .unwrap()
    .frequencies_hz();
    let cb = ReductionConfig {
        method: Method::CraigBampton,
        modes: Some(30),
        ..base.clone()
    };
    let r = reduce::run(&mesh, &asm, &cb, &mut quiet).unwrap();
    assert_eq!(r.report.boundary_dofs, 7);
    for k in 0..8 {
        let f = r.basis.mode_info[k].frequency_hz;
        assert!(
            f >= full[k] * (1.0 - 1e-9) && rel(f, full[k]) < 1e-3,
            "mode {k}: {f} vs {}",
            full[k]
        );
    }
    // Clamping an RBE3 master fixes only the weighted average motion of the face.
    let clamped = ReductionConfig {
        reference: Reference::Clamped {
            interface: "fixed".into(),
        },
        modes: Some(4),
        ..base
    };
    let b = reduce::reduce(&mesh, &asm, &clamped, &mut quiet).unwrap();
    let face = &mesh.group("fixed").unwrap().nodes;
    let moving = face
        .iter()
        .any(|&a| (0..3).any(|c| b.modes[(3 * a + c, 0)].abs() > 1e-12));
    assert!(moving, "an RBE3 clamp must leave the face deformable");
    assert!((0..6).all(|d| if d < 3 {
        b.interfaces[0].translation[(d, 0)]
    } else {
        b.interfaces[0].rotation[(d - 3, 0)]
    } == 0.0));
}
