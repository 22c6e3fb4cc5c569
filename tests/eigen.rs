//! Shift-invert block Lanczos (`ffr_reduce::eigen`) against dense references:
//! eigenvalues, residuals, M-orthonormality, rigid modes, multiplicities,
//! cutoffs, Sturm verdicts and input errors.

mod common;
mod eigen_support;

use eigen_support::*;
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Par, Side};
use ffr_reduce::eigen::{self, EigenError, EigenOptions};
use ffr_reduce::sparse::{self, SparseError};

// ------------------------------------------------------------------ tests

#[test]
fn spring_mass_chain_matches_analytic_and_dense() {
    // Fixed–free chain of n unit masses and unit springs, lumped mass:
    // λ_k = 2 − 2 cos((2k − 1)π / (2n + 1)).
    let n = 600;
    let mut tk = Vec::new();
    let mut tm = Vec::new();
    for i in 0..n {
        let d = if i + 1 < n { 2.0 } else { 1.0 };
        tk.push(Triplet::new(i, i, d));
        if i + 1 < n {
            tk.push(Triplet::new(i, i + 1, -1.0));
            tk.push(Triplet::new(i + 1, i, -1.0));
        }
        tm.push(Triplet::new(i, i, 1.0));
    }
    let k = SparseColMat::try_new_from_triplets(n, n, &tk).unwrap();
    let m = SparseColMat::try_new_from_triplets(n, n, &tm).unwrap();
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 12,
            ..Default::default()
        },
    );
    let exact: Vec<f64> = (1..=n)
        .map(|j| 2.0 - 2.0 * ((2 * j - 1) as f64 * std::f64::consts::PI / (2 * n + 1) as f64).cos())
        .collect();
    assert_eq!(sol.eigenvalues.len(), 12);
    assert_eq!(sol.rigid_count(), 0);
    for (i, &e) in exact.iter().enumerate().take(12) {
        assert!(
            rel(sol.eigenvalues[i], e) < 1e-9,
            "{i}: {} vs {}",
            sol.eigenvalues[i],
            e
        );
    }
    assert!(orthonormality(m.as_ref(), sol.modes.as_ref()) < 1e-10);
    let sturm = sol.sturm.unwrap();
    assert!(sturm.passed, "{sturm:?}");
    assert_eq!(sturm.negatives, 12);
}

#[test]
fn clamped_beam_matches_dense_reference() {
    let mesh = common::box_hex8([1.0, 0.15, 0.1], [10, 2, 2], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let keep = clamp_x0(&mesh);
    let kr = eigen::restrict(k.as_ref(), &keep).unwrap();
    let mr = eigen::restrict(m.as_ref(), &keep).unwrap();
    let exact = dense_eigenvalues(kr.as_ref(), mr.as_ref());
    let sol = solve(
        &kr,
        &mr,
        &EigenOptions {
            count: 15,
            ..Default::default()
        },
    );
    assert_eq!(sol.eigenvalues.len(), 15);
    assert_eq!(sol.rigid_count(), 0);
    check_against(&sol, &kr, &mr, &exact, 0);
    assert!(sol.sturm.as_ref().unwrap().passed);
    // Expanded modes vanish on the clamped DOFs.
    let full = eigen::expand(sol.modes.as_ref(), &keep).unwrap();
    assert_eq!(full.nrows(), k.nrows());
    for (i, &kept) in keep.iter().enumerate() {
        if !kept {
            assert_eq!(full[(i, 0)], 0.0);
        }
    }
}

#[test]
fn free_beam_has_six_rigid_modes() {
    let mesh = common::box_hex8([1.2, 0.2, 0.12], [12, 3, 2], [0.3, -0.1, 0.05]);
    let (k, m) = assemble(&mesh);
    let exact = dense_eigenvalues(k.as_ref(), m.as_ref());
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 10,
            exclude_rigid: true,
            ..Default::default()
        },
    );
    assert_eq!(sol.rigid_count(), 6, "{:?}", sol.eigenvalues);
    assert_eq!(sol.eigenvalues.len(), 16);
    assert!(sol.rigid[..6].iter().all(|&r| r) && sol.rigid[6..].iter().all(|&r| !r));
    check_against(&sol, &k, &m, &exact, 0);
    assert!(sol.stats.shift < 0.0);
    let sturm = sol.sturm.as_ref().unwrap();
    assert!(sturm.passed, "{sturm:?}");
    assert_eq!(sturm.negatives, 16);

    // Without exclusion, `count` includes the rigid modes.
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 8,
            ..Default::default()
        },
    );
    assert_eq!(sol.eigenvalues.len(), 8);
    assert_eq!(sol.rigid_count(), 6);
    check_against(&sol, &k, &m, &exact, 0);
}

#[test]
fn symmetric_cube_multiplicities() {
    let mesh = common::box_hex8([1.0; 3], [4, 4, 4], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let exact = dense_eigenvalues(k.as_ref(), m.as_ref());
    // 24 elastic modes or a little more, so that no eigenspace is cut.
    let mut count = 24;
    while rel(exact[6 + count], exact[5 + count]) < 1e-6 {
        count += 1;
    }
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count,
            exclude_rigid: true,
            block_size: 6,
            ..Default::default()
        },
    );
    assert_eq!(sol.rigid_count(), 6);
    // Compare the whole cluster structure with the dense reference: every
    // returned eigenvalue matches, in order, so multiplicities agree.
    check_against(&sol, &k, &m, &exact, 0);
    let count_cluster = |v: &[f64], x: f64| v.iter().filter(|&&l| rel(l, x) < 1e-7).count();
    let last = *sol.eigenvalues.last().unwrap();
    let mut clusters = 0;
    let mut i = 6;
    while i < sol.eigenvalues.len() {
        let x = sol.eigenvalues[i];
        let ours = count_cluster(&sol.eigenvalues, x);
        let theirs = count_cluster(&exact, x);
        // A cluster cut by the count may be incomplete only at the end.
        if rel(x, last) > 1e-7 {
            assert_eq!(ours, theirs, "multiplicity of λ = {x}");
        }
        if ours > 1 {
            clusters += 1;
        }
        i += ours;
    }
    assert!(clusters >= 3, "a cube has degenerate modes");
    // Eigenspace bases are M-orthonormal (checked above) and complete: the
    // Sturm count sees no missing copy.
    let sturm = sol.sturm.as_ref().unwrap();
    assert!(sturm.passed, "{sturm:?}");
    // A count that cuts a multiple eigenvalue is flagged by the Sturm check
    // (the returned modes do not span the eigenspace).
    let cut = (7..count)
        .find(|&c| rel(exact[6 + c], exact[5 + c]) < 1e-9)
        .expect("a cluster to cut");
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: cut,
            exclude_rigid: true,
            block_size: 6,
            ..Default::default()
        },
    );
    assert!(!sol.sturm.as_ref().unwrap().passed, "{:?}", sol.sturm);
}

/// Also with the rigid motions of the two pieces together (one rigid body)
/// given as known modes: the second piece still shows its own six.
#[test]
fn two_bodies_have_twelve_rigid_modes() {
    let (k, m, nodes) = two_pieces();
    let exact = dense_eigenvalues(k.as_ref(), m.as_ref());
    for rigid_modes in [None, Some(eigen::rigid_body_modes(&nodes))] {
        let sol = solve(
            &k,
            &m,
            &EigenOptions {
                count: 6,
                exclude_rigid: true,
                rigid_modes,
                ..Default::default()
            },
        );
        assert_eq!(sol.rigid_count(), 12, "{:?}", sol.eigenvalues);
        assert_eq!(sol.eigenvalues.len(), 18);
        check_against(&sol, &k, &m, &exact, 0);
        assert!(sol.sturm.as_ref().unwrap().passed);
    }
}

#[test]
fn sturm_verdict_detects_a_dropped_mode() {
    let mesh = common::box_hex8([1.0, 0.2, 0.1], [10, 2, 2], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let keep = clamp_x0(&mesh);
    let (k, m) = (
        eigen::restrict(k.as_ref(), &keep).unwrap(),
        eigen::restrict(m.as_ref(), &keep).unwrap(),
    );
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 10,
            ..Default::default()
        },
    );
    let ok = eigen::sturm_check(k.as_ref(), m.as_ref(), &sol.eigenvalues, None).unwrap();
    assert!(
        ok.passed && ok.negatives == 10 && ok.expected == 10,
        "{ok:?}"
    );
    let mut corrupted = sol.eigenvalues.clone();
    corrupted.remove(4);
    let bad = eigen::sturm_check(k.as_ref(), m.as_ref(), &corrupted, None).unwrap();
    assert!(!bad.passed, "{bad:?}");
    assert_eq!((bad.negatives, bad.expected), (10, 9));
    assert_eq!(
        sparse::negative_pivots(
            k.as_ref(),
            m.as_ref(),
            0.5 * (sol.eigenvalues[2] + sol.eigenvalues[3]),
            Par::rayon(0)
        )
        .unwrap(),
        3
    );
}

#[test]
fn frequency_cutoff_returns_exactly_the_modes_below() {
    let mesh = common::box_hex8([1.0, 0.2, 0.1], [10, 2, 2], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let keep = clamp_x0(&mesh);
    let (k, m) = (
        eigen::restrict(k.as_ref(), &keep).unwrap(),
        eigen::restrict(m.as_ref(), &keep).unwrap(),
    );
    let exact = dense_eigenvalues(k.as_ref(), m.as_ref());
    let fmax = 0.5 * (eigen::frequency_hz(exact[6]) + eigen::frequency_hz(exact[7]));
    let lmax = eigen::eigenvalue_of_hz(fmax);
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 0,
            max_eigenvalue: Some(lmax),
            ..Default::default()
        },
    );
    assert_eq!(sol.eigenvalues.len(), 7);
    check_against(&sol, &k, &m, &exact, 0);
    assert!(sol.eigenvalues.iter().all(|&l| l <= lmax));
    assert!(sol.sturm.as_ref().unwrap().passed);
    // Both given: count is an upper bound.
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 4,
            max_eigenvalue: Some(lmax),
            ..Default::default()
        },
    );
    assert_eq!(sol.eigenvalues.len(), 4);
    assert!(sol.sturm.as_ref().unwrap().passed);
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 30,
            max_eigenvalue: Some(lmax),
            ..Default::default()
        },
    );
    assert_eq!(sol.eigenvalues.len(), 7);
    // A cutoff below the first mode gives nothing, and says so.
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 0,
            max_eigenvalue: Some(0.5 * exact[0]),
            ..Default::default()
        },
    );
    assert!(sol.eigenvalues.is_empty());
    assert!(sol.sturm.unwrap().passed);
}

#[test]
fn interior_shift_returns_the_modes_nearest_it() {
    let mesh = common::box_hex8([1.0, 0.2, 0.1], [10, 2, 2], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let keep = clamp_x0(&mesh);
    let (k, m) = (
        eigen::restrict(k.as_ref(), &keep).unwrap(),
        eigen::restrict(m.as_ref(), &keep).unwrap(),
    );
    let exact = dense_eigenvalues(k.as_ref(), m.as_ref());
    let sigma = 0.5 * (exact[9] + exact[10]);
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 6,
            shift: Some(sigma),
            ..Default::default()
        },
    );
    let mut nearest: Vec<f64> = exact.clone();
    nearest.sort_by(|a, b| (a - sigma).abs().total_cmp(&(b - sigma).abs()));
    let mut want = nearest[..6].to_vec();
    want.sort_by(f64::total_cmp);
    let first = exact.iter().position(|&l| l == want[0]).unwrap();
    check_against(&sol, &k, &m, &exact, first);
    let sturm = sol.sturm.as_ref().unwrap();
    assert!(sturm.passed && sturm.lower.is_some(), "{sturm:?}");
}

#[test]
fn larger_problem_with_restarts_is_deterministic() {
    let mesh = common::box_hex8([2.0, 0.2, 0.2], [24, 3, 3], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let o = EigenOptions {
        count: 20,
        exclude_rigid: true,
        block_size: 4,
        // The minimum basis, 2 nev: restarts (the default basis, 5 nev,
        // converges without one).
        max_basis: Some(52),
        ..Default::default()
    };
    let a = solve(&k, &m, &o);
    let b = solve(&k, &m, &o);
    assert!(a.stats.cycles > 1, "expected restarts, got {:?}", a.stats);
    assert_eq!(a.eigenvalues, b.eigenvalues);
    assert_eq!(a.modes, b.modes);
    assert_eq!(a.rigid_count(), 6);
    let exact = dense_eigenvalues(k.as_ref(), m.as_ref());
    check_against(&a, &k, &m, &exact, 0);
    assert!(a.sturm.as_ref().unwrap().passed);
}

#[test]
fn bad_inputs_are_errors() {
    let mesh = common::box_hex8([1.0, 0.2, 0.1], [4, 1, 1], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let n = k.nrows();
    let opts = EigenOptions {
        count: 3,
        ..Default::default()
    };
    let run = |k: &SparseColMat<usize, f64>, m: &SparseColMat<usize, f64>, o: &EigenOptions| {
        eigen::solve(k.as_ref(), m.as_ref(), o, &mut |_| {})
    };

    let small = eigen::restrict(m.as_ref(), &(0..n).map(|i| i > 2).collect::<Vec<_>>()).unwrap();
    assert!(matches!(
        run(&k, &small, &opts),
        Err(EigenError::Dimension(_))
    ));
    assert!(matches!(
        run(
            &k,
            &m,
            &EigenOptions {
                count: n + 1,
                ..Default::default()
            }
        ),
        Err(EigenError::CountTooLarge { .. })
    ));
    let invalid = [
        (
            "count 0",
            EigenOptions {
                count: 0,
                ..Default::default()
            },
        ),
        (
            "tolerance 0",
            EigenOptions {
                tolerance: 0.0,
                ..opts.clone()
            },
        ),
        (
            "block size 0",
            EigenOptions {
                block_size: 0,
                ..opts.clone()
            },
        ),
        (
            "NaN shift",
            EigenOptions {
                shift: Some(f64::NAN),
                ..opts.clone()
            },
        ),
    ];
    for (what, o) in &invalid {
        let r = run(&k, &m, o);
        assert!(
            matches!(r, Err(EigenError::InvalidOption(_))),
            "{what}: {:?}",
            r.err()
        );
    }

    let mut kn = k.clone();
    kn.val_mut()[5] = f64::NAN;
    assert!(matches!(
        run(&kn, &m, &opts),
        Err(EigenError::NonFinite { matrix: "K", .. })
    ));
    let tz: Vec<Triplet<usize, usize, f64>> = m
        .triplet_iter()
        .map(|e| {
            Triplet::new(
                e.row,
                e.col,
                if e.row == 7 && e.col == 7 {
                    0.0
                } else {
                    *e.val
                },
            )
        })
        .collect();
    let mz = SparseColMat::try_new_from_triplets(n, n, &tz).unwrap();
    assert!(matches!(
        run(&k, &mz, &opts),
        Err(EigenError::MassNotPositive { dof: 7, .. })
    ));
    // K negative definite: no shift below the spectrum makes K − σM SPD.
    let mut kneg = k.clone();
    for v in kneg.val_mut() {
        *v = -*v;
    }
    let e = run(&kneg, &m, &opts).unwrap_err();
    assert!(matches!(e, EigenError::NotPositiveDefinite { .. }), "{e}");
    assert!(e.to_string().contains("positive"));
    // Non-square.
    let rect = SparseColMat::<usize, f64>::try_new_from_triplets(3, 4, &[Triplet::new(0, 0, 1.0)])
        .unwrap();
    assert!(matches!(
        run(&rect, &rect, &opts),
        Err(EigenError::Dimension(_))
    ));
    // Constraint helpers.
    assert!(eigen::restrict(k.as_ref(), &[true; 3]).is_err());
    assert!(eigen::expand(Mat::<f64>::zeros(4, 1).as_ref(), &[true; 3]).is_err());
}

#[test]
fn frequency_conversions() {
    assert_eq!(eigen::frequency_hz(-1.0), 0.0);
    let f = 123.4;
    assert!(rel(eigen::frequency_hz(eigen::eigenvalue_of_hz(f)), f) < 1e-15);
}

/// A free-free problem is solved to full accuracy whatever the (negative)
/// shift, from `|σ| ≈ 1e-12 λ_d` (where the rigid modes dominate `T` by a
/// factor ~1e8 and are purified) to `|σ|` above the first elastic eigenvalue.
#[test]
fn free_free_accuracy_does_not_depend_on_the_shift() {
    let (k, m, _) = two_pieces();
    let exact = dense_eigenvalues(k.as_ref(), m.as_ref());
    let lambda_d = solve(
        &k,
        &m,
        &EigenOptions {
            count: 1,
            sturm_check: false,
            ..Default::default()
        },
    )
    .stats
    .lambda_diag;
    let mut purified = 0;
    for eps in [1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2] {
        let o = EigenOptions {
            count: 6,
            exclude_rigid: true,
            shift: Some(-eps * lambda_d),
            ..Default::default()
        };
        let sol = solve(&k, &m, &o);
        assert_eq!(sol.rigid_count(), 12, "ε = {eps:e}");
        check_against(&sol, &k, &m, &exact, 0);
        assert!(sol.sturm.as_ref().unwrap().passed, "ε = {eps:e}");
        purified += sol.stats.purifications;
    }
    assert!(purified >= 3, "small shifts purify the rigid modes");
}

/// A slender free part (tiny |σ|/λ_e: purification, locked rigid modes
/// refined by a residual correction when needed) still meets the tolerance.
#[test]
fn slender_free_part() {
    let mesh = common::box_hex8([1.0, 0.05, 0.025], [40, 2, 1], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let exact = dense_eigenvalues(k.as_ref(), m.as_ref());
    let sol = solve(
        &k,
        &m,
        &EigenOptions {
            count: 8,
            exclude_rigid: true,
            ..Default::default()
        },
    );
    assert_eq!(sol.rigid_count(), 6);
    check_against(&sol, &k, &m, &exact, 0);
    assert!(sol.sturm.as_ref().unwrap().passed);
}

#[test]
fn solve_with_rhs_and_solve_spd_solve_k() {
    let mesh = common::box_hex8([1.0, 0.15, 0.1], [10, 2, 2], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let keep = clamp_x0(&mesh);
    let kr = eigen::restrict(k.as_ref(), &keep).unwrap();
    let mr = eigen::restrict(m.as_ref(), &keep).unwrap();
    let n = kr.nrows();
    let exact = dense_eigenvalues(kr.as_ref(), mr.as_ref());
    let b = Mat::from_fn(n, 3, |i, j| ((7 * i + 3 * j) % 11) as f64 - 5.0);
    let options = EigenOptions {
        count: 8,
        shift: Some(0.0),
        ..Default::default()
    };
    let mut x = b.clone();
    let (sol, solved) =
        eigen::solve_with_rhs(kr.as_ref(), mr.as_ref(), &options, x.as_mut(), &mut |_| {}).unwrap();
    assert!(
        solved,
        "a sparse LLᵀ of K was made, so the RHS must be solved"
    );
    assert_eq!(sol.eigenvalues.len(), 8);
    check_against(&sol, &kr, &mr, &exact, 0);
    // K X = B, against the dense solve.
    let kx = spmm(kr.as_ref(), x.as_ref());
    let reference = kr.to_dense().llt(Side::Lower).unwrap().solve(&b);
    for j in 0..3 {
        let (mut e, mut r, mut nb, mut nx) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for i in 0..n {
            e += (kx[(i, j)] - b[(i, j)]).powi(2);
            r += (x[(i, j)] - reference[(i, j)]).powi(2);
            nb += b[(i, j)].powi(2);
            nx += reference[(i, j)].powi(2);
        }
        assert!(
            (e / nb).sqrt() < 1e-12,
            "residual of column {j}: {}",
            (e / nb).sqrt()
        );
        assert!(
            (r / nx).sqrt() < 1e-10,
            "column {j} vs dense: {}",
            (r / nx).sqrt()
        );
    }
    // The static solve alone gives the same X; an indefinite K is refused.
    let mut y = b.clone();
    sparse::solve_spd(kr.as_ref(), y.as_mut(), Par::rayon(0)).unwrap();
    let diff = (0..n)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| (y[(i, j)] - x[(i, j)]).abs())
        .fold(0.0f64, f64::max);
    let scale = x.norm_max();
    assert!(
        diff <= 1e-12 * scale,
        "solve_spd vs solve_with_rhs: {diff:e}"
    );
    let mut kneg = kr.clone();
    for v in kneg.val_mut() {
        *v = -*v;
    }
    assert!(matches!(
        sparse::solve_spd(kneg.as_ref(), b.clone().as_mut(), Par::rayon(0)),
        Err(SparseError::NotPositiveDefinite { .. })
    ));
    // The same modes as the plain solve at the same shift.
    let plain = solve(&kr, &mr, &options);
    assert_eq!(plain.eigenvalues, sol.eigenvalues);

    // Any other shift is refused; a problem small enough for the dense path
    // leaves the RHS untouched and says so.
    let err = eigen::solve_with_rhs(
        kr.as_ref(),
        mr.as_ref(),
        &EigenOptions {
            count: 8,
            ..Default::default()
        },
        b.clone().as_mut(),
        &mut |_| {},
    )
    .unwrap_err();
    assert!(matches!(err, EigenError::InvalidOption(_)), "{err}");
    let small = common::box_hex8([1.0, 1.0, 1.0], [1, 1, 1], [0.0; 3]);
    let (k, m) = assemble(&small);
    let keep = clamp_x0(&small);
    let (ks, ms) = (
        eigen::restrict(k.as_ref(), &keep).unwrap(),
        eigen::restrict(m.as_ref(), &keep).unwrap(),
    );
    let b = Mat::from_fn(ks.nrows(), 2, |i, j| (i + j) as f64);
    let mut x = b.clone();
    let (_, solved) = eigen::solve_with_rhs(
        ks.as_ref(),
        ms.as_ref(),
        &EigenOptions {
            count: 3,
            shift: Some(0.0),
            ..Default::default()
        },
        x.as_mut(),
        &mut |_| {},
    )
    .unwrap();
    assert!(!solved);
    assert_eq!(x, b);
}

#[test]
fn nested_dissection_and_amd_give_the_same_modes() {
    // 13 × 7 × 7 nodes: 637 supervariables, dissected down to AMD leaves.
    let mesh = common::box_hex8([1.0, 0.5, 0.5], [12, 6, 6], [0.0; 3]);
    let (k, m) = assemble(&mesh);
    let keep = clamp_x0(&mesh);
    let (k, m) = (
        eigen::restrict(k.as_ref(), &keep).unwrap(),
        eigen::restrict(m.as_ref(), &keep).unwrap(),
    );
    let run = |ordering| {
        solve(
            &k,
            &m,
            &EigenOptions {
                count: 12,
                ordering,
                ..Default::default()
            },
        )
    };
    let amd = run(eigen::FillOrdering::Amd);
    let nd = run(eigen::FillOrdering::NestedDissection);
    assert_eq!(amd.stats.ordering, eigen::FillOrdering::Amd);
    assert_eq!(nd.stats.ordering, eigen::FillOrdering::NestedDissection);
    assert_eq!(amd.eigenvalues.len(), 12);
    assert_eq!(nd.eigenvalues.len(), 12);
    for (a, b) in amd.eigenvalues.iter().zip(&nd.eigenvalues) {
        assert!(rel(*a, *b) < 1e-10, "λ: AMD {a}, ND {b}");
    }
    assert!(
        nd.residuals.iter().all(|&r| r <= 1e-8),
        "{:?}",
        nd.residuals
    );
    let (sa, sn) = (amd.sturm.unwrap(), nd.sturm.unwrap());
    assert!(sa.passed && sn.passed);
    assert_eq!(sa.negatives, sn.negatives);
    // The inertia below a shift between modes 6 and 7 is the same count.
    let mid = 0.5 * (nd.eigenvalues[5] + nd.eigenvalues[6]);
    assert_eq!(
        sparse::negative_pivots(k.as_ref(), m.as_ref(), mid, Par::rayon(0)).unwrap(),
        6
    );
}
