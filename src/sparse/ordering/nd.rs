//! Nested dissection (George 1973) with multilevel vertex separators.
//!
//! `order(G)`: if `G` has at most [`LEAF`] vertices, AMD of `G`; if it is
//! disconnected, the orders of its components one after the other; else a
//! vertex separator `S` splits it into `G₀`, `G₁` (no edge between them) and
//! the order is `order(G₀), order(G₁), S`. Eliminating `S` last confines the
//! fill of `G₀` and `G₁` to their own blocks and to the rows of `S`. The two
//! halves are ordered in parallel (`rayon::join`); the result does not
//! depend on the thread count (each half is a pure function of its graph).

use super::separator::{separator, Graph, SEP};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;

/// Parts with at most this many vertices are ordered by AMD.
pub(super) const LEAF: usize = 120;
/// Below this size the two halves are ordered on the calling thread.
const PAR_MIN: usize = 2000;

/// Nested-dissection order of the vertices of `g` (`order[new] = old`).
pub(super) fn order(g: &Graph) -> Vec<usize> {
    let ids: Vec<usize> = (0..g.n()).collect();
    dissect(g, &ids, 0)
}

fn dissect(g: &Graph, ids: &[usize], depth: u64) -> Vec<usize> {
    let n = g.n();
    if n <= LEAF {
        return leaf(g).into_iter().map(|v| ids[v]).collect();
    }
    let comps = components(g);
    let mut map = vec![usize::MAX; n];
    if comps.len() > 1 {
        let mut out = Vec::with_capacity(n);
        for c in &comps {
            let sub = g.induced(c, &mut map);
            let sub_ids: Vec<usize> = c.iter().map(|&v| ids[v]).collect();
            out.extend(dissect(&sub, &sub_ids, depth + 1));
        }
        return out;
    }
    // Every part, the whole graph too, keeps the lightest of the separators
    // of `separator` (two tries on large parts, in parallel): on a cube the
    // first try's top separator was a third heavier than the mid-plane.
    let side = separator(g, depth.wrapping_mul(0x2545_F491_4F6C_DD1D));
    let mut parts: [Vec<usize>; 3] = Default::default();
    for (v, &s) in side.iter().enumerate() {
        parts[s as usize].push(v);
    }
    if parts[0].len().max(parts[1].len()) == n || parts[0].is_empty() && parts[1].is_empty() {
        // No useful split (cannot happen for a connected graph with a
        // balanced separator; kept as a guard against infinite recursion).
        return leaf(g).into_iter().map(|v| ids[v]).collect();
    }
    let g0 = g.induced(&parts[0], &mut map);
    let g1 = g.induced(&parts[1], &mut map);
    let ids0: Vec<usize> = parts[0].iter().map(|&v| ids[v]).collect();
    let ids1: Vec<usize> = parts[1].iter().map(|&v| ids[v]).collect();
    let (o0, o1) = if n >= PAR_MIN {
        rayon::join(
            || dissect(&g0, &ids0, depth + 1),
            || dissect(&g1, &ids1, depth + 1),
        )
    } else {
        (
            dissect(&g0, &ids0, depth + 1),
            dissect(&g1, &ids1, depth + 1),
        )
    };
    let mut out = o0;
    out.extend(o1);
    out.extend(parts[SEP as usize].iter().map(|&v| ids[v]));
    out
}

/// Connected components, each sorted, in order of their smallest vertex.
fn components(g: &Graph) -> Vec<Vec<usize>> {
    let n = g.n();
    let mut seen = vec![false; n];
    let mut comps = Vec::new();
    for s in 0..n {
        if seen[s] {
            continue;
        }
        seen[s] = true;
        let mut comp = vec![s];
        let mut head = 0;
        while head < comp.len() {
            let v = comp[head];
            head += 1;
            for u in g.nbrs(v) {
                if !seen[u] {
                    seen[u] = true;
                    comp.push(u);
                }
            }
        }
        comp.sort_unstable();
        comps.push(comp);
    }
    comps
}

/// AMD order of a small graph (`order[new] = old`).
pub(super) fn leaf(g: &Graph) -> Vec<usize> {
    let n = g.n();
    if n <= 2 {
        return (0..n).collect();
    }
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let mut col_ptr = Vec::with_capacity(n + 1);
    col_ptr.push(0usize);
    let mut row_idx = Vec::with_capacity(g.adj.len() + n);
    for v in 0..n {
        row_idx.push(v);
        row_idx.extend(g.nbrs(v));
        col_ptr.push(row_idx.len());
    }
    let a = unsafe { SymbolicSparseColMatRef::new_unchecked(n, n, &col_ptr, None, &row_idx) };
    let req = amd::order_maybe_unsorted_scratch::<usize>(n, row_idx.len());
    let mut mem = MemBuffer::new(req);
    match amd::order_maybe_unsorted(
        &mut perm,
        &mut perm_inv,
        a,
        amd::Control::default(),
        MemStack::new(&mut mem),
    ) {
        Ok(_) => perm,
        // AMD only fails on index overflow, impossible at leaf size; any
        // order is still valid.
        Err(_) => (0..n).collect(),
    }
}
