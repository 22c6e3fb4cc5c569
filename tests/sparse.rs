//! The direct solver's public API on its own (`ffr_reduce::sparse`): one
//! analysis factored at two shifts, many right-hand sides against dense
//! solves, the inertia against dense eigenvalues, the triangle that is
//! read, thread-count independence, and the errors.

mod common;

use faer::linalg::solvers::Solve;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat, Triplet};
use faer::{Mat, MatRef, Par, Side};
use ffr_reduce::fem::{self, MaterialAssignment};
use ffr_reduce::sparse::{self, FactorKind, FillOrdering, Pencil, SparseError};

/// `K` and `M` of a free-floating hex8 bar (780 DOFs, 260 nodes: enough for
/// the nested dissection to cut it; `K` singular with the six rigid-body
/// modes): `K − σM` is positive definite for σ < 0 and
/// indefinite above the first elastic eigenvalue.
fn free_bar() -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let mesh = common::box_hex8([1.0, 0.3, 0.2], [12, 4, 3], [0.0; 3]);
    let asm = fem::assemble(&mesh, &MaterialAssignment::default()).unwrap();
    let m = asm.mass();
    (asm.stiffness, m)
}

/// All eigenvalues of `K x = λ M x`, ascending (`M = LLᵀ`, eigenvalues of
/// `L⁻¹ K L⁻ᵀ`).
fn pencil_eigenvalues(k: &SparseColMat<usize, f64>, m: &SparseColMat<usize, f64>) -> Vec<f64> {
    let llt = m.to_dense().llt(Side::Lower).expect("M SPD");
    let mut c = k.to_dense();
    solve_lower_triangular_in_place(llt.L(), c.as_mut(), Par::Seq);
    let mut c = c.transpose().to_owned();
    solve_lower_triangular_in_place(llt.L(), c.as_mut(), Par::Seq);
    let c = Mat::from_fn(c.nrows(), c.ncols(), |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    c.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

/// Dense `K − σM`.
fn shifted(k: &SparseColMat<usize, f64>, m: &SparseColMat<usize, f64>, sigma: f64) -> Mat<f64> {
    k.to_dense() - faer::Scale(sigma) * m.to_dense()
}

/// `‖A X − B‖_max / (‖A‖_max ‖X‖_max)`.
fn relative_residual(a: MatRef<'_, f64>, x: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    (a * x - b).norm_max() / (a.norm_max() * x.norm_max())
}

fn rhs(n: usize, cols: usize) -> Mat<f64> {
    Mat::from_fn(n, cols, |i, j| ((7 * i + 13 * j) % 29) as f64 - 14.0)
}

fn same_bits(a: &Mat<f64>, b: &Mat<f64>) -> bool {
    a.nrows() == b.nrows()
        && a.ncols() == b.ncols()
        && (0..a.ncols())
            .all(|j| (0..a.nrows()).all(|i| a[(i, j)].to_bits() == b[(i, j)].to_bits()))
}

/// The lower triangle (`i ≥ j`) of `a` alone.
fn lower(a: &SparseColMat<usize, f64>) -> SparseColMat<usize, f64> {
    let mut t = Vec::new();
    for j in 0..a.ncols() {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            if i >= j {
                t.push(Triplet::new(i, j, v));
            }
        }
    }
    SparseColMat::try_new_from_triplets(a.nrows(), a.ncols(), &t).unwrap()
}

fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// One analysis, `LLᵀ` below the spectrum and `LDLᵀ` inside it; 40
/// right-hand sides (two passes of the solve) against faer's dense solves,
/// for both orderings.
#[test]
fn one_analysis_two_shifts_many_right_hand_sides() {
    let (k, m) = free_bar();
    let n = k.nrows();
    let lambda = pencil_eigenvalues(&k, &m);
    // Rigid modes at ≈ 0, then the elastic ones.
    assert!(lambda[5].abs() < 1e-6 * lambda[6] && lambda[6] > 0.0);
    let below = -0.5 * lambda[6];
    let inside = 0.5 * (lambda[9] + lambda[10]);
    let b = rhs(n, 40);
    let mut sizes = Vec::new();
    for ordering in [FillOrdering::Amd, FillOrdering::NestedDissection] {
        let pencil = Pencil::try_new(k.as_ref(), m.as_ref(), ordering).unwrap();
        assert_eq!(pencil.dim(), n);
        assert_eq!(pencil.ordering(), ordering);
        // At least the lower triangle of K − σM, at most dense.
        let lower_nnz = lower(&k).compute_nnz();
        assert!(pencil.factor_nnz() >= lower_nnz && pencil.factor_nnz() <= n * n);
        sizes.push(pencil.factor_nnz());
        for (sigma, kind) in [(below, FactorKind::Llt), (inside, FactorKind::Ldlt)] {
            let f = pencil.factor(sigma, kind, Par::rayon(2)).unwrap();
            assert_eq!((f.kind(), f.shift()), (kind, sigma));
            let mut x = b.clone();
            f.try_solve_in_place(x.as_mut(), Par::rayon(2)).unwrap();
            let a = shifted(&k, &m, sigma);
            let reference = match kind {
                FactorKind::Llt => a.llt(Side::Lower).unwrap().solve(&b),
                FactorKind::Ldlt => a.partial_piv_lu().solve(&b),
            };
            let diff = (&x - &reference).norm_max() / reference.norm_max();
            let res = relative_residual(a.as_ref(), x.as_ref(), b.as_ref());
            assert!(
                diff < 1e-10 && res < 1e-13,
                "{ordering:?}, σ = {sigma:e} ({kind:?}): {diff:e} from the dense solve, residual {res:e}"
            );
        }
    }
    // Two different orders were tested.
    assert_ne!(sizes[0], sizes[1]);
}

/// `ν(σ)` of the multifrontal count, of a stored `LDLᵀ` and of the one-call
/// count equals the number of negative eigenvalues of the dense `K − σM`,
/// and the number of eigenvalues of the pencil below σ.
#[test]
fn inertia_equals_dense_negative_eigenvalue_count() {
    let (k, m) = free_bar();
    let lambda = pencil_eigenvalues(&k, &m);
    let pencil = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
    let mut counts = Vec::new();
    for j in [6, 7, 12, 40, 150, 300] {
        // Between two distinct eigenvalues (σ itself far from both).
        let sigma = 0.5 * (lambda[j - 1] + lambda[j]);
        assert!(
            lambda[j] - lambda[j - 1] > 1e-6 * lambda[j],
            "λ_{j} is multiple"
        );
        let dense = shifted(&k, &m, sigma)
            .self_adjoint_eigenvalues(Side::Lower)
            .unwrap();
        let negative = dense.iter().filter(|&&d| d < 0.0).count();
        assert_eq!(negative, j, "σ = {sigma:e}: Sylvester on the dense side");
        let counted = pencil.negative_pivots(sigma, Par::rayon(2)).unwrap();
        let stored = pencil
            .factor(sigma, FactorKind::Ldlt, Par::Seq)
            .unwrap()
            .negative_pivots();
        let once = sparse::negative_pivots(k.as_ref(), m.as_ref(), sigma, Par::Seq).unwrap();
        assert_eq!((counted, stored, once), (j, j, j), "σ = {sigma:e}");
        counts.push(counted);
    }
    // An LLᵀ has no negative pivot.
    let f = pencil
        .factor(-lambda[6], FactorKind::Llt, Par::Seq)
        .unwrap();
    assert_eq!(f.negative_pivots(), 0);
    assert!(counts.windows(2).all(|w| w[0] < w[1]));
    assert!(pencil.negative_pivots_memory(1) > 0.0);
}

/// Only the lower triangles are read: lower-only storage gives the same
/// bits as both triangles, and a NaN above the diagonal changes nothing.
/// The solve gives the same bits on one and two threads, and `solve_spd`
/// those of the pencil `(K, K)` at σ = 0.
#[test]
fn reads_the_lower_triangle_and_does_not_depend_on_threads() {
    let (k, m) = free_bar();
    let n = k.nrows();
    let sigma = -1e3;
    let b = rhs(n, 9);
    let solve = |k: SparseColMatRef<'_, usize, f64>, m: SparseColMatRef<'_, usize, f64>| {
        let pencil = Pencil::try_new(k, m, FillOrdering::Auto).unwrap();
        let f = pencil.factor(sigma, FactorKind::Llt, Par::Seq).unwrap();
        let mut x = b.clone();
        f.solve_in_place(x.as_mut(), Par::Seq);
        x
    };
    let full = solve(k.as_ref(), m.as_ref());
    let (kl, ml) = (lower(&k), lower(&m));
    assert!(same_bits(&solve(kl.as_ref(), ml.as_ref()), &full));
    let mut k_nan = k.clone();
    let upper = (0..n)
        .flat_map(|j| k.row_idx_of_col_raw(j).iter().map(move |&i| (i, j)))
        .position(|(i, j)| i < j)
        .unwrap();
    k_nan.val_mut()[upper] = f64::NAN;
    assert!(same_bits(&solve(k_nan.as_ref(), m.as_ref()), &full));

    let pencil = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
    let f = in_pool(2, || pencil.factor(sigma, FactorKind::Llt, Par::rayon(2))).unwrap();
    let mut on_two = b.clone();
    in_pool(2, || f.solve_in_place(on_two.as_mut(), Par::rayon(2)));
    let mut on_one = b.clone();
    f.solve_in_place(on_one.as_mut(), Par::Seq);
    assert!(same_bits(&on_one, &on_two));

    // A = K + |σ| M is positive definite: solve_spd against the pencil
    // (A, A) at σ = 0.
    let mut t = Vec::new();
    for (a, scale) in [(&k, 1.0), (&m, -sigma)] {
        for j in 0..n {
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                t.push(Triplet::new(i, j, scale * v));
            }
        }
    }
    let spd = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
    let mut x = b.clone();
    sparse::solve_spd(spd.as_ref(), x.as_mut(), Par::Seq).unwrap();
    let pencil = Pencil::try_new(spd.as_ref(), spd.as_ref(), FillOrdering::Auto).unwrap();
    let mut y = b.clone();
    pencil
        .factor(0.0, FactorKind::Llt, Par::Seq)
        .unwrap()
        .solve_in_place(y.as_mut(), Par::Seq);
    assert!(same_bits(&x, &y));
    let a = spd.to_dense();
    assert!(relative_residual(a.as_ref(), x.as_ref(), b.as_ref()) < 1e-14);
}

#[test]
fn errors_are_reported_not_panics() {
    let (k, m) = free_bar();
    let n = k.nrows();
    let lambda = pencil_eigenvalues(&k, &m);
    let pencil = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();

    // LLᵀ of an indefinite K − σM, and of −K.
    let sigma = 0.5 * (lambda[9] + lambda[10]);
    let err = pencil
        .factor(sigma, FactorKind::Llt, Par::Seq)
        .err()
        .unwrap();
    assert!(
        matches!(err, SparseError::NotPositiveDefinite { shift } if shift == sigma),
        "{err}"
    );
    assert!(err.to_string().contains("not positive definite"), "{err}");
    let mut negative = k.clone();
    for v in negative.val_mut() {
        *v = -*v;
    }
    assert!(matches!(
        sparse::solve_spd(negative.as_ref(), rhs(n, 2).as_mut(), Par::Seq),
        Err(SparseError::NotPositiveDefinite { .. })
    ));

    // Dimensions: M of another size, a rectangular K, right-hand sides of
    // the wrong height, an empty pencil.
    let small = SparseColMat::<usize, f64>::try_new_from_triplets(
        n - 3,
        n - 3,
        &(0..n - 3)
            .map(|i| Triplet::new(i, i, 1.0))
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let wide = SparseColMat::<usize, f64>::try_new_from_triplets(3, 4, &[Triplet::new(0, 0, 1.0)])
        .unwrap();
    let empty = SparseColMat::<usize, f64>::try_new_from_triplets(0, 0, &[]).unwrap();
    for (a, b) in [
        (k.as_ref(), small.as_ref()),
        (wide.as_ref(), wide.as_ref()),
        (empty.as_ref(), empty.as_ref()),
    ] {
        let err = Pencil::try_new(a, b, FillOrdering::Auto).err().unwrap();
        assert!(matches!(err, SparseError::Dimension(_)), "{err}");
    }
    let f = pencil.factor(-1.0, FactorKind::Llt, Par::Seq).unwrap();
    let err = f
        .try_solve_in_place(rhs(n + 1, 2).as_mut(), Par::Seq)
        .unwrap_err();
    assert!(matches!(err, SparseError::Dimension(_)), "{err}");
    assert!(matches!(
        sparse::solve_spd(k.as_ref(), rhs(n - 1, 2).as_mut(), Par::Seq),
        Err(SparseError::Dimension(_))
    ));

    // A non-finite shift; a NaN in the lower triangle of M (column named).
    for bad in [f64::NAN, f64::INFINITY] {
        assert!(matches!(
            pencil.factor(bad, FactorKind::Ldlt, Par::Seq),
            Err(SparseError::InvalidShift { .. })
        ));
        assert!(matches!(
            pencil.negative_pivots(bad, Par::Seq),
            Err(SparseError::InvalidShift { .. })
        ));
    }
    let column = 17;
    let below = m
        .row_idx_of_col_raw(column)
        .iter()
        .position(|&i| i > column);
    let at = m.as_ref().col_ptr()[column] + below.unwrap();
    let mut m_nan = m.clone();
    m_nan.val_mut()[at] = f64::NAN;
    assert_eq!(
        Pencil::try_new(k.as_ref(), m_nan.as_ref(), FillOrdering::Auto).err(),
        Some(SparseError::NonFinite {
            matrix: "M",
            column
        })
    );

    // σ an exact eigenvalue of a diagonal pencil: a zero pivot.
    let diagonal = |d: &[f64]| {
        let t: Vec<_> = d
            .iter()
            .enumerate()
            .map(|(i, &v)| Triplet::new(i, i, v))
            .collect();
        SparseColMat::<usize, f64>::try_new_from_triplets(d.len(), d.len(), &t).unwrap()
    };
    let (kd, md) = (diagonal(&[1.0, 2.0, 3.0]), diagonal(&[1.0; 3]));
    assert!(matches!(
        sparse::negative_pivots(kd.as_ref(), md.as_ref(), 2.0, Par::Seq),
        Err(SparseError::ZeroPivot { .. })
    ));
    assert_eq!(
        sparse::negative_pivots(kd.as_ref(), md.as_ref(), 2.5, Par::Seq),
        Ok(2)
    );
    // Unsorted columns with duplicates are summed, not refused.
    let sym =
        SymbolicSparseColMat::new_unsorted_checked(3, 3, vec![0, 2, 3, 4], None, vec![0, 0, 1, 2]);
    let dup = SparseColMat::new(sym, vec![0.5, 0.5, 2.0, 3.0]);
    assert_eq!(
        sparse::negative_pivots(dup.as_ref(), md.as_ref(), 1.5, Par::Seq),
        Ok(1)
    );
}
