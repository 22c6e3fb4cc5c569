//! Orderings: permutations on awkward graphs, separators, fill counts
//! against faer's symbolic factorisation, nested dissection against AMD,
//! determinism.

use super::separator::{bisect, separator, SEP};
use super::*;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::Side;

/// Lower-triangle pattern (sorted, diagonal first) of the graph with the
/// given edges, each vertex expanded into `b` DOFs coupled to each other and
/// to all DOFs of the neighbouring vertices (a node with `b` unknowns).
fn pattern(nv: usize, edges: &[(usize, usize)], b: usize) -> (usize, Vec<usize>, Vec<usize>) {
    let mut nb = vec![Vec::new(); nv];
    for &(u, v) in edges {
        if u != v {
            nb[u].push(v);
            nb[v].push(u);
        }
    }
    let n = nv * b;
    let mut col_ptr = vec![0];
    let mut row_idx = Vec::new();
    for j in 0..n {
        let (v, r) = (j / b, j % b);
        let mut rows: Vec<usize> = (r..b).map(|s| v * b + s).collect();
        for &u in &nb[v] {
            if u > v {
                rows.extend((0..b).map(|s| u * b + s));
            }
        }
        rows.sort_unstable();
        rows.dedup();
        row_idx.extend(rows);
        col_ptr.push(row_idx.len());
    }
    (n, col_ptr, row_idx)
}

/// Edges of the `nx × ny × nz` grid graph (vertex `i + nx (j + ny k)`).
pub(crate) fn grid(nx: usize, ny: usize, nz: usize) -> Vec<(usize, usize)> {
    let id = |i, j, k| i + nx * (j + ny * k);
    let mut e = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if i + 1 < nx {
                    e.push((id(i, j, k), id(i + 1, j, k)));
                }
                if j + 1 < ny {
                    e.push((id(i, j, k), id(i, j + 1, k)));
                }
                if k + 1 < nz {
                    e.push((id(i, j, k), id(i, j, k + 1)));
                }
            }
        }
    }
    e
}

/// Node graph of an `nx × ny × nz`-node hex8 mesh (27-point stencil).
fn grid27(nx: usize, ny: usize, nz: usize) -> Vec<(usize, usize)> {
    let id = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
    let mut e = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                for (di, dj, dk) in (0..27).map(|t| (t % 3, (t / 3) % 3, t / 9)) {
                    let (a, b, c) = (i + di, j + dj, k + dk);
                    if (1..=nx).contains(&a) && (1..=ny).contains(&b) && (1..=nz).contains(&c) {
                        let u = id(a - 1, b - 1, c - 1);
                        if u > id(i, j, k) {
                            e.push((id(i, j, k), u));
                        }
                    }
                }
            }
        }
    }
    e
}

fn is_permutation(p: &[usize], n: usize) -> bool {
    let mut seen = vec![false; n];
    p.len() == n
        && p.iter()
            .all(|&i| i < n && !std::mem::replace(&mut seen[i], true))
}

const ALL: [FillOrdering; 3] = [
    FillOrdering::Auto,
    FillOrdering::Amd,
    FillOrdering::NestedDissection,
];

/// `len_val` of faer's simplicial symbolic factorisation: exact nnz(L).
fn faer_nnz(n: usize, col_ptr: &[usize], row_idx: &[usize], perm: &[usize]) -> usize {
    let mut inv = vec![0; n];
    for (k, &v) in perm.iter().enumerate() {
        inv[v] = k;
    }
    let a = SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, row_idx);
    let sym = factorize_symbolic_cholesky(
        a,
        Side::Lower,
        SymmetricOrdering::Custom(PermRef::new_checked(perm, &inv, n)),
        CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        },
    )
    .unwrap();
    sym.len_val()
}

#[test]
fn orderings_are_permutations_on_awkward_graphs() {
    // Two grids, isolated vertices in between, a path, a clique.
    let mut edges = grid(12, 12, 6);
    let off = 12 * 12 * 6;
    edges.extend(
        grid(9, 9, 9)
            .into_iter()
            .map(|(u, v)| (u + off + 5, v + off + 5)),
    );
    let nv_two = off + 5 + 729 + 3;
    let path: Vec<(usize, usize)> = (0..499).map(|i| (i, i + 1)).collect();
    let mut clique = Vec::new();
    for i in 0..300 {
        for j in 0..i {
            clique.push((i, j));
        }
    }
    let mut two_cliques: Vec<(usize, usize)> = clique.clone();
    two_cliques.extend(clique.iter().map(|&(i, j)| (i + 300, j + 300)));
    two_cliques.push((0, 599));
    type Case = (&'static str, usize, Vec<(usize, usize)>);
    let cases: Vec<Case> = vec![
        ("empty", 0, vec![]),
        ("single vertex", 1, vec![]),
        ("isolated vertices", 7000, vec![]),
        ("components", nv_two, edges),
        ("path", 500, path),
        ("clique", 300, clique),
        ("star", 3000, (1..3000).map(|i| (0, i)).collect()),
        ("two cliques and a bridge", 600, two_cliques),
    ];
    for (name, nv, e) in &cases {
        for b in [1, 3] {
            let (n, cp, ri) = pattern(*nv, e, b);
            for choice in ALL {
                let o = select(n, &cp, &ri, choice).unwrap();
                assert!(is_permutation(&o.perm, n), "{name}, b = {b}, {choice:?}");
                assert_ne!(o.used, FillOrdering::Auto);
                // Supervariables stay together.
                if b == 3 {
                    for c in o.perm.chunks(3) {
                        assert!(c[0] % 3 == 0 && c[1] == c[0] + 1 && c[2] == c[0] + 2);
                    }
                }
            }
        }
    }
}

/// Side weights `[w₀, w₁, w_S]` of a separator, after checking that no edge
/// joins the two sides and that each side holds at most 60 % of the graph.
fn checked_weights(g: &separator::Graph, side: &[u8]) -> [usize; 3] {
    let mut w = [0usize; 3];
    for v in 0..g.n() {
        w[side[v] as usize] += 1;
        for u in g.nbrs(v) {
            assert!(side[v] == SEP || side[u] == SEP || side[u] == side[v]);
        }
    }
    assert!(w[0].max(w[1]) as f64 <= 0.6 * g.n() as f64 + 1.0, "{w:?}");
    w
}

#[test]
fn separator_separates_and_is_balanced() {
    let (nx, ny, nz) = (30, 20, 10);
    let (n, cp, ri) = pattern(nx * ny * nz, &grid(nx, ny, nz), 1);
    let g = compress(n, &cp, &ri).graph;
    let w = checked_weights(&g, &bisect(&g, 7));
    // The best plane cut is 20 × 10 = 200 vertices.
    assert!(w[2] <= 300, "separator of {} vertices", w[2]);
    // The kept separator of several tries is valid, no heavier than the
    // first try (which is `bisect` with the same seed), and reproducible.
    let best = separator(&g, 7);
    let wb = checked_weights(&g, &best);
    assert!(wb[2] <= w[2], "{} against {}", wb[2], w[2]);
    assert_eq!(best, separator(&g, 7));
}

#[test]
fn fill_count_matches_faer_symbolic() {
    let (n, cp, ri) = pattern(8 * 7 * 6, &grid(8, 7, 6), 3);
    let c = compress(n, &cp, &ri);
    for choice in [FillOrdering::Amd, FillOrdering::NestedDissection] {
        let groups = match choice {
            FillOrdering::Amd => {
                let (q_ptr, q_idx) = lower_pattern(&c.graph);
                amd_order(c.graph.n(), &q_ptr, &q_idx).unwrap()
            }
            _ => nd::order(&c.graph),
        };
        let (nnz, flops) = factor_cost(&c.graph, &groups);
        let perm = select(n, &cp, &ri, choice).unwrap().perm;
        assert_eq!(nnz as usize, faer_nnz(n, &cp, &ri, &perm), "{choice:?}");
        assert!(flops > nnz);
    }
}

#[test]
fn nested_dissection_beats_amd_on_3d_grids() {
    // ND / AMD, measured over 8 seeds of the dissection: for the 20³
    // 7-point Laplacian the flops are 0.45–0.77 of AMD's and nnz(L)
    // 0.73–0.94 (checked on flops only: at 8000 unknowns fill is no reason
    // to prefer ND). For the 15³ 27-point (hex8 node) graph with 3 DOFs per
    // node nnz(L) is 0.70–0.74 and the flops 0.39–0.43 (0.76–0.83 and
    // 0.47–0.59 with two-sided refinement).
    let cases = [
        (
            "20³ 7-point",
            8000,
            pattern(8000, &grid(20, 20, 20), 1),
            None,
            0.85,
        ),
        (
            "15³ 27-point × 3",
            3375,
            pattern(3375, &grid27(15, 15, 15), 3),
            Some(0.78),
            0.5,
        ),
    ];
    for (name, nodes, (n, cp, ri), nnz_bound, flops_bound) in cases {
        let amd = select(n, &cp, &ri, FillOrdering::Amd).unwrap().perm;
        let nd = select(n, &cp, &ri, FillOrdering::NestedDissection)
            .unwrap()
            .perm;
        if let Some(bound) = nnz_bound {
            let (a, d) = (faer_nnz(n, &cp, &ri, &amd), faer_nnz(n, &cp, &ri, &nd));
            assert!(
                (d as f64) < bound * a as f64,
                "{name}: nnz(L) ND {d}, AMD {a}"
            );
        }
        let c = compress(n, &cp, &ri);
        let flops = |perm: &[usize]| {
            // The supervariable order of a DOF permutation (each group's
            // columns are consecutive in `select`'s expansion).
            let groups: Vec<usize> = perm
                .iter()
                .filter_map(|&j| c.group_start.binary_search(&j).ok())
                .collect();
            factor_cost(&c.graph, &groups).1
        };
        let (fa, fd) = (flops(&amd), flops(&nd));
        assert!(fd < flops_bound * fa, "{name}: flops ND {fd:e}, AMD {fa:e}");
        if nodes >= ND_MIN {
            let auto = select(n, &cp, &ri, FillOrdering::Auto).unwrap();
            assert_eq!(auto.used, FillOrdering::NestedDissection, "{name}");
            assert_eq!(auto.perm, nd);
        }
    }
    // Below ND_MIN supervariables Auto is AMD.
    let (n, cp, ri) = pattern(1000, &grid(10, 10, 10), 3);
    let auto = select(n, &cp, &ri, FillOrdering::Auto).unwrap();
    assert_eq!(auto.used, FillOrdering::Amd);
    assert_eq!(
        auto.perm,
        select(n, &cp, &ri, FillOrdering::Amd).unwrap().perm
    );
}

#[test]
fn nested_dissection_is_deterministic_across_thread_counts() {
    let (n, cp, ri) = pattern(24 * 16 * 12, &grid(24, 16, 12), 3);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                select(n, &cp, &ri, FillOrdering::NestedDissection)
                    .unwrap()
                    .perm
            })
    };
    let a = run(1);
    assert_eq!(a, run(1));
    assert_eq!(a, run(2));
    assert_eq!(a, run(3));
}

/// Geometric nested dissection of the `nx × ny × nz` grid: the middle plane
/// across the longest side is the separator, recursively; boxes of at most
/// two nodes a side in natural order (`order[new] = vertex`).
fn geometric_nd(nx: usize, ny: usize, nz: usize) -> Vec<usize> {
    fn rec(lo: [usize; 3], hi: [usize; 3], n: [usize; 3], out: &mut Vec<usize>) {
        let len = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let axis = (0..3).max_by_key(|&a| (len[a], a)).unwrap_or(0);
        let id = |p: [usize; 3]| p[0] + n[0] * (p[1] + n[1] * p[2]);
        if len[axis] <= 2 {
            for k in lo[2]..hi[2] {
                for j in lo[1]..hi[1] {
                    for i in lo[0]..hi[0] {
                        out.push(id([i, j, k]));
                    }
                }
            }
            return;
        }
        let mid = lo[axis] + len[axis] / 2;
        let (mut h0, mut l1) = (hi, lo);
        h0[axis] = mid;
        l1[axis] = mid + 1;
        rec(lo, h0, n, out);
        rec(l1, hi, n, out);
        let (mut ls, mut hs) = (lo, hi);
        ls[axis] = mid;
        hs[axis] = mid + 1;
        rec(ls, hs, n, out);
    }
    let mut out = Vec::new();
    rec([0, 0, 0], [nx, ny, nz], [nx, ny, nz], &mut out);
    out
}

/// On the node graphs of hex meshes (27-point stencils, three DOFs a node)
/// the dissection's flops stay close to those of cutting the box by its
/// mid-planes. Measured over 8 seeds of the dissection: 1.05–1.15 of the
/// geometric flops on the 15³ cube and 1.14–1.22 on the 40 × 12 × 6 bar
/// (whose parts ND sometimes cuts across their long side instead of along
/// it, 72 against 54 nodes). With two-sided refinement and a single try at
/// the top they were 1.29 and 1.40.
#[test]
fn nested_dissection_is_close_to_geometric_dissection_on_grids() {
    for (dims, bound) in [((15, 15, 15), 1.2), ((40, 12, 6), 1.3)] {
        let (n, cp, ri) = pattern(dims.0 * dims.1 * dims.2, &grid27(dims.0, dims.1, dims.2), 3);
        let c = compress(n, &cp, &ri);
        let nd = select(n, &cp, &ri, FillOrdering::NestedDissection)
            .unwrap()
            .perm;
        let groups: Vec<usize> = nd
            .iter()
            .filter_map(|&j| c.group_start.binary_search(&j).ok())
            .collect();
        let (_, fd) = factor_cost(&c.graph, &groups);
        let (_, fg) = factor_cost(&c.graph, &geometric_nd(dims.0, dims.1, dims.2));
        assert!(
            fd < bound * fg,
            "{dims:?}: flops ND {fd:e}, mid-planes {fg:e}"
        );
    }
}
