//! The tree-parallel factor against faer's sequential one, its
//! independence of the schedule, and its failures.

use super::*;
use crate::sparse::kind::FactorFailure;
use crate::sparse::ordering::tests::grid;
use crate::sparse::{FactorKind, FillOrdering, Pencil, SparseError};
use faer::sparse::{SparseColMat, Triplet};
use faer::Par;

/// A 3-D grid of nodes with 3 unknowns each: `K` a block graph Laplacian
/// (PSD, edge blocks varying from edge to edge), `M` diagonally dominant
/// with node couplings (SPD). Most eigenvalues of the pencil lie in [0, 20].
fn grid_pencil(
    nx: usize,
    ny: usize,
    nz: usize,
) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let edges = grid(nx, ny, nz);
    let (mut kt, mut mt) = (Vec::new(), Vec::new());
    for (e, &(u, v)) in edges.iter().enumerate() {
        let c = 1.0 + 0.5 * ((e * 7919) % 13) as f64 / 13.0;
        // SPD 3×3 coupling block of the edge.
        let b = [
            [2.0 * c, 0.5, 0.0],
            [0.5, 2.0, 0.3 * c],
            [0.0, 0.3 * c, 1.5],
        ];
        for (r, row) in b.iter().enumerate() {
            for (q, &x) in row.iter().enumerate() {
                let (ur, uq, vr, vq) = (3 * u + r, 3 * u + q, 3 * v + r, 3 * v + q);
                kt.push(Triplet::new(ur, uq, x));
                kt.push(Triplet::new(vr, vq, x));
                kt.push(Triplet::new(ur, vq, -x));
                kt.push(Triplet::new(vr, uq, -x));
            }
        }
        for r in 0..3 {
            mt.push(Triplet::new(3 * u + r, 3 * v + r, 0.1));
            mt.push(Triplet::new(3 * v + r, 3 * u + r, 0.1));
        }
    }
    let n = 3 * nx * ny * nz;
    for i in 0..n {
        mt.push(Triplet::new(i, i, 1.0 + 0.01 * (i % 7) as f64));
    }
    (
        SparseColMat::try_new_from_triplets(n, n, &kt).unwrap(),
        SparseColMat::try_new_from_triplets(n, n, &mt).unwrap(),
    )
}

fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn tree_has_a_valid_postorder_and_update_lists() {
    let (k, m) = grid_pencil(9, 8, 7);
    let p = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
    let t = p.tree();
    let ns = t.n_supernodes();
    assert!(ns > 20, "{ns} supernodes: the test needs a real tree");
    // Every supernode once in the postorder, after all its descendants.
    let mut seen = vec![false; ns];
    let mut pos = vec![0; ns];
    for (i, &s) in t.post.iter().enumerate() {
        assert!(!seen[s]);
        seen[s] = true;
        pos[s] = i;
    }
    assert!(seen.iter().all(|&x| x));
    for s in 0..ns {
        for &c in t.children(s) {
            assert!(pos[c] < pos[s] && c < s);
            assert!(t.first[s] <= t.first[c] && pos[c] < t.at_post[s] + 1);
        }
        // Each updating descendant has a row in J_s and lies in s's subtree.
        for &d in &t.updates[t.upd_ptr[s]..t.upd_ptr[s + 1]] {
            assert!(d < s);
            assert!(t
                .pattern(d)
                .iter()
                .any(|&r| (t.begin[s]..t.begin[s + 1]).contains(&r)));
            assert!((t.first[s]..=t.at_post[s]).contains(&pos[d]));
        }
    }
}

/// Largest difference on the lower trapezoid of each block (faer leaves
/// work values above the diagonal of its `LLᵀ` blocks; ours are zero),
/// and the number of negative diagonal entries of `values`.
fn compare(t: &Tree, ours: &[f64], reference: &[f64]) -> (f64, usize) {
    let mut worst = 0.0f64;
    let mut negatives = 0;
    for s in 0..t.n_supernodes() {
        let c = t.begin[s + 1] - t.begin[s];
        let r = c + t.pattern(s).len();
        for j in 0..c {
            negatives += usize::from(reference[t.val_ptr[s] + j * r + j] < 0.0);
            for i in j..r {
                let at = t.val_ptr[s] + j * r + i;
                worst = worst.max((ours[at] - reference[at]).abs());
            }
        }
    }
    (worst, negatives)
}

#[test]
fn equals_faer_factorisation() {
    let (k, m) = grid_pencil(9, 8, 7);
    let p = Pencil::with_faer_analysis(k.as_ref(), m.as_ref()).unwrap();
    // σ < 0, A SPD: the same factor to rounding, LLᵀ and LDLᵀ.
    for kind in [FactorKind::Llt, FactorKind::Ldlt] {
        let reference = p.faer_factor(-0.5, kind).unwrap();
        let scale = reference.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for task_flops in [0.0, TASK_FLOPS] {
            let ours = in_pool(2, || p.tree_factor(-0.5, kind, Par::rayon(2), task_flops)).unwrap();
            let (worst, _) = compare(p.tree(), &ours, &reference);
            assert!(
                worst <= 1e-13 * scale,
                "{kind:?}, tasks {task_flops}: max difference {worst:e} (scale {scale:e})"
            );
        }
    }
    // σ = 1.3, interior: LDLᵀ without pivoting has element growth, so
    // the two summation orders differ by more than ε·|L|; the inertia is
    // faer's, and the factor solves A x = b to rounding.
    let sigma = 1.3;
    let reference = p.faer_factor(sigma, FactorKind::Ldlt).unwrap();
    let f = in_pool(2, || p.factor(sigma, FactorKind::Ldlt, Par::rayon(2))).unwrap();
    let (_, faer_negatives) = compare(p.tree(), &reference, &reference);
    assert!(faer_negatives > 10);
    assert_eq!(f.negative_pivots(), faer_negatives);
    let n = k.nrows();
    let b = faer::Mat::from_fn(n, 2, |i, j| ((i * 37 + j * 11) % 17) as f64 - 8.0);
    let mut x = b.clone();
    f.solve_in_place(x.as_mut(), Par::Seq);
    let r = &k * &x - (&m * &x) * faer::Scale(sigma) - &b;
    assert!(
        r.norm_max() <= 1e-10 * b.norm_max(),
        "residual {:e}",
        r.norm_max()
    );
}

#[test]
fn independent_of_threads_and_tasks() {
    let (k, m) = grid_pencil(10, 9, 8);
    let p = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
    for (sigma, kind) in [(-0.5, FactorKind::Llt), (1.3, FactorKind::Ldlt)] {
        let sequential = p.tree_factor(sigma, kind, Par::Seq, TASK_FLOPS).unwrap();
        for threads in [1, 2, 3] {
            for task_flops in [0.0, 1e5, TASK_FLOPS] {
                let ours = in_pool(threads, || {
                    p.tree_factor(sigma, kind, Par::rayon(threads), task_flops)
                })
                .unwrap();
                assert!(
                    ours.iter()
                        .zip(&sequential)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "σ {sigma} {kind:?}: {threads} threads, tasks {task_flops} differ"
                );
            }
        }
    }
}

#[test]
fn solves_equal_faer_and_do_not_depend_on_threads() {
    // 3 · 11 · 7 · 5 = 1155 rows: not a multiple of any SIMD width.
    let (k, m) = grid_pencil(11, 7, 5);
    let p = Pencil::with_faer_analysis(k.as_ref(), m.as_ref()).unwrap();
    let n = k.nrows();
    for (sigma, kind) in [(-0.5, FactorKind::Llt), (1.3, FactorKind::Ldlt)] {
        let f = p.factor(sigma, kind, Par::Seq).unwrap();
        // 41 columns: two passes of at most SOLVE_COLUMNS.
        for cols in [1, 3, 8, 17, 41] {
            let b = faer::Mat::from_fn(n, cols, |i, j| ((i * 31 + j * 7) % 23) as f64 - 11.0);
            let mut reference = b.clone();
            f.faer_solve_in_place(reference.as_mut());
            let mut sequential = b.clone();
            f.solve_in_place(sequential.as_mut(), Par::Seq);
            let diff = (&sequential - &reference).norm_max();
            assert!(
                diff <= 1e-10 * reference.norm_max(),
                "σ {sigma}, {cols} columns: differs from faer's solve by {diff:e}"
            );
            let r = &k * &sequential - (&m * &sequential) * faer::Scale(sigma) - &b;
            assert!(
                r.norm_max() <= 1e-10 * b.norm_max(),
                "residual {:e}",
                r.norm_max()
            );
            for (threads, grain) in [(2, 0.0), (3, 0.0), (2, 1e3), (2, SOLVE_GRAIN)] {
                let mut x = b.clone();
                in_pool(threads, || {
                    p.tree().solve_in_tasks(
                        f.values(),
                        kind,
                        x.as_mut(),
                        Par::rayon(threads),
                        grain,
                    )
                });
                assert!(
                    (0..cols).all(|j| (0..n).all(|i| x[(i, j)].to_bits() == sequential[(i, j)].to_bits())),
                    "σ {sigma}, {cols} columns, {threads} threads, grain {grain}: differs from one thread"
                );
            }
        }
    }
}

/// The structure computed on the quotient graph (the solver's) factors and
/// solves like faer's analysis of the whole pattern: the same solutions to
/// rounding and the same inertia, with a factor of about the same size.
#[test]
fn quotient_analysis_solves_like_faers() {
    let (k, m) = grid_pencil(11, 7, 5);
    let ours = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
    let theirs = Pencil::with_faer_analysis(k.as_ref(), m.as_ref()).unwrap();
    let (a, b) = (ours.factor_nnz(), theirs.factor_nnz());
    assert!(
        a.abs_diff(b) as f64 <= 0.05 * b as f64,
        "{a} against {b} entries"
    );
    let n = k.nrows();
    let rhs = faer::Mat::from_fn(n, 5, |i, j| ((i * 31 + j * 7) % 23) as f64 - 11.0);
    for (sigma, kind) in [(-0.5, FactorKind::Llt), (1.3, FactorKind::Ldlt)] {
        let f = ours.factor(sigma, kind, Par::rayon(2)).unwrap();
        let g = theirs.factor(sigma, kind, Par::rayon(2)).unwrap();
        assert_eq!(f.negative_pivots(), g.negative_pivots(), "σ {sigma}");
        let (mut x, mut y) = (rhs.clone(), rhs.clone());
        f.solve_in_place(x.as_mut(), Par::rayon(2));
        g.faer_solve_in_place(y.as_mut());
        let diff = (&x - &y).norm_max();
        assert!(
            diff <= 1e-10 * y.norm_max(),
            "σ {sigma}: differs from faer's by {diff:e}"
        );
    }
}

#[test]
fn failures_are_reported() {
    // Interior shift: LLᵀ fails, on every schedule.
    let (k, m) = grid_pencil(6, 5, 4);
    let p = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
    for par in [Par::Seq, Par::rayon(2)] {
        assert_eq!(
            in_pool(2, || p.tree_factor(1.3, FactorKind::Llt, par, 0.0)).err(),
            Some(FactorFailure::NotPositiveDefinite)
        );
    }
    // σ an exact eigenvalue of a diagonal pencil: an exact zero pivot.
    let diag = |v: &[f64]| {
        let t: Vec<_> = v
            .iter()
            .enumerate()
            .map(|(i, &x)| Triplet::new(i, i, x))
            .collect();
        SparseColMat::try_new_from_triplets(v.len(), v.len(), &t).unwrap()
    };
    let (k, m) = (diag(&[1.0, 2.0, 3.0, 4.0]), diag(&[1.0; 4]));
    let p = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
    assert!(matches!(
        p.factor(2.0, FactorKind::Ldlt, Par::Seq),
        Err(SparseError::ZeroPivot { shift }) if shift == 2.0
    ));
    assert_eq!(
        p.factor(2.5, FactorKind::Ldlt, Par::Seq)
            .unwrap()
            .negative_pivots(),
        2
    );
    assert_eq!(
        p.negative_pivots(2.0, Par::Seq),
        Err(SparseError::ZeroPivot { shift: 2.0 })
    );
    assert_eq!(p.negative_pivots(2.5, Par::Seq), Ok(2));
}

/// The multifrontal count (`inertia.rs`) against the pivots of the stored
/// left-looking factor, across the spectrum, for any schedule; on one
/// thread its memory is the estimate that decides whether it runs beside
/// the iteration.
#[test]
fn inertia_count_equals_factor_pivots() {
    let (k, m) = grid_pencil(10, 9, 8);
    let p = Pencil::try_new(k.as_ref(), m.as_ref(), FillOrdering::Auto).unwrap();
    let mut previous = 0;
    // 1e3 is above the spectrum (Gershgorin: λ ≤ max row sum of |K| / min of M's).
    for sigma in [-0.5, 0.2, 1.3, 2.7, 6.0, 20.0, 1e3] {
        let f = p.factor(sigma, FactorKind::Ldlt, Par::Seq).unwrap();
        let reference = f.negative_pivots();
        // The count grows with σ and reaches n above the spectrum.
        assert!(reference >= previous, "σ {sigma}: {reference} < {previous}");
        previous = reference;
        for threads in [1, 2, 3] {
            for task_flops in [0.0, 1e5, TASK_FLOPS] {
                let (count, peak) = in_pool(threads, || {
                    p.tree_negatives(sigma, Par::rayon(threads), task_flops)
                })
                .unwrap();
                assert_eq!(
                    count, reference,
                    "σ {sigma}: {threads} threads, tasks {task_flops}"
                );
                // Exact on one thread; an estimate on more (measured here:
                // within 5 % of the one-thread peak).
                let estimate = p.tree().negatives_memory(threads);
                if threads == 1 {
                    assert_eq!(peak as f64, estimate, "tasks {task_flops}");
                } else {
                    assert!(
                        peak as f64 <= estimate,
                        "{threads} threads, tasks {task_flops}: peak {peak} B, estimate {estimate} B"
                    );
                }
            }
        }
    }
    assert_eq!(previous, k.nrows());
}
