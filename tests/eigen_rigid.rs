//! Known rigid-body modes deflated from the start (`EigenOptions::rigid_modes`):
//! the same modes as the plain solve and the dense reference, the given
//! span returned as the rigid modes, and invalid inputs rejected (a second
//! piece's own rigid modes: `tests/eigen.rs`, two bodies).

mod common;
mod eigen_support;

use eigen_support::*;
use faer::linalg::solvers::Solve;
use faer::Mat;
use ffr_reduce::eigen::{self, EigenError, EigenOptions};

/// `‖(I − P_R) x‖_M` of each column `x` of `phi`, `P_R` the M-orthogonal
/// projector onto span(R).
fn distance_from_span(
    m: faer::sparse::SparseColMatRef<'_, usize, f64>,
    r: &Mat<f64>,
    phi: faer::MatRef<'_, f64>,
) -> f64 {
    let mr = spmm(m, r.as_ref());
    let g = r.transpose() * &mr;
    let c = g
        .llt(faer::Side::Lower)
        .unwrap()
        .solve(mr.transpose() * phi);
    let d = phi - r * &c;
    let md = spmm(m, d.as_ref());
    (0..d.ncols())
        .map(|j| (d.col(j).transpose() * md.col(j)).sqrt())
        .fold(0.0, f64::max)
}

#[test]
fn rigid_body_modes_are_in_the_null_space_of_k() {
    let mesh = common::box_hex8([1.2, 0.2, 0.12], [6, 2, 2], [3.0, -1.0, 0.5]);
    let (k, m) = assemble(&mesh);
    let r = eigen::rigid_body_modes(&mesh.nodes);
    assert_eq!((r.nrows(), r.ncols()), (3 * mesh.nodes.len(), 6));
    let kr = spmm(k.as_ref(), r.as_ref());
    let mr = spmm(m.as_ref(), r.as_ref());
    // ‖K r‖ against the scale of an elastic deformation: ‖K‖ ‖r‖ ≈ max|K_ij|·√n.
    let scale = k.val().iter().fold(0.0f64, |a, &v| a.max(v.abs()));
    for j in 0..6 {
        assert!(
            kr.col(j).norm_l2() <= 1e-12 * scale * r.col(j).norm_l2(),
            "column {j}"
        );
        assert!(mr.col(j).norm_l2() > 0.0);
    }
    // Independent: M-Gram matrix nonsingular.
    let g = r.transpose() * &mr;
    assert!(g.llt(faer::Side::Lower).is_ok());
}

#[test]
fn deflated_free_solve_equals_the_plain_one_and_the_dense_reference() {
    let mesh = common::box_hex8([1.2, 0.2, 0.12], [12, 3, 2], [0.3, -0.1, 0.05]);
    let (k, m) = assemble(&mesh);
    let exact = dense_eigenvalues(k.as_ref(), m.as_ref());
    let r = eigen::rigid_body_modes(&mesh.nodes);
    let base = EigenOptions {
        count: 10,
        exclude_rigid: true,
        ..Default::default()
    };
    let plain = solve(&k, &m, &base);
    let deflated = solve(
        &k,
        &m,
        &EigenOptions {
            rigid_modes: Some(r.clone()),
            ..base.clone()
        },
    );
    assert_eq!(deflated.rigid_count(), 6);
    assert_eq!(deflated.eigenvalues.len(), 16);
    check_against(&deflated, &k, &m, &exact, 0);
    for i in 6..16 {
        assert!(
            rel(deflated.eigenvalues[i], plain.eigenvalues[i]) < 1e-10,
            "mode {i}: {} vs {}",
            deflated.eigenvalues[i],
            plain.eigenvalues[i]
        );
    }
    // The rigid modes returned span exactly the given ones; the elastic
    // modes are M-orthogonal to them.
    let rigid = deflated.modes.as_ref().subcols(0, 6);
    assert!(distance_from_span(m.as_ref(), &r, rigid) < 1e-12);
    let elastic = deflated.modes.as_ref().subcols(6, 10);
    let cross = rigid.transpose() * spmm(m.as_ref(), elastic);
    assert!(cross.norm_max() < 1e-10, "{:e}", cross.norm_max());
    let sturm = deflated.sturm.as_ref().unwrap();
    assert!(sturm.passed && sturm.negatives == 16, "{sturm:?}");
    // No iteration work on the rigid modes: at most as many block solves.
    assert!(deflated.stats.block_solves <= plain.stats.block_solves);
}

#[test]
fn invalid_rigid_modes_are_errors() {
    let mesh = common::box_hex8([1.0, 0.2, 0.1], [5, 2, 2], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let n = k.nrows();
    let r = eigen::rigid_body_modes(&mesh.nodes);
    let mut dependent = r.clone();
    let c0 = dependent.col(0).to_owned();
    dependent.col_mut(1).copy_from(&c0);
    // A bending shape is not in the null space.
    let bending = Mat::from_fn(n, 1, |i, _| {
        let x = mesh.nodes[i / 3][0];
        if i % 3 == 2 {
            x * x
        } else {
            0.0
        }
    });
    let mut nan = r.clone();
    nan[(3, 2)] = f64::NAN;
    let cases: Vec<(Mat<f64>, &str)> = vec![
        (Mat::zeros(n - 3, 6), "rows"),
        (dependent, "linearly dependent"),
        (bending, "null space"),
        (nan, "non-finite"),
        (Mat::zeros(n, 0), "columns"),
    ];
    for (modes, expected) in cases {
        let o = EigenOptions {
            count: 4,
            exclude_rigid: true,
            rigid_modes: Some(modes),
            ..Default::default()
        };
        match eigen::solve(k.as_ref(), m.as_ref(), &o, &mut |_| {}) {
            Err(EigenError::InvalidOption(msg)) => {
                assert!(
                    msg.contains(expected),
                    "{msg:?} should mention {expected:?}"
                )
            }
            other => panic!("{expected}: expected InvalidOption, got {other:?}"),
        }
    }
}
