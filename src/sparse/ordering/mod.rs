//! Fill-reducing orderings of the pencil `K − σM` for its sparse `LLᵀ`/`LDLᵀ`.
//!
//! # Compression
//!
//! Columns with identical patterns (the 3 DOFs of a node) are merged into one
//! supervariable; the orderings work on the quotient graph (≈ 9× fewer
//! entries for 3-D solids) and the permutation is expanded with the members
//! of each supervariable kept together. No mesh knowledge is used: the
//! grouping is found from the pattern.
//!
//! # Orderings
//!
//! * **AMD** — approximate minimum degree (Amestoy, Davis & Duff 1996,
//!   faer's `amd`) on the quotient graph.
//! * **Nested dissection** (George 1973) with multilevel vertex separators
//!   (Karypis & Kumar 1998): `nd.rs`, `separator.rs`. Parts of at most
//!   120 supervariables are ordered by AMD.
//!
//! # Selection ([`FillOrdering::Auto`])
//!
//! Graphs of fewer than [`ND_MIN`] supervariables use AMD (on the small
//! meshes measured below AMD was as good or better, and nested dissection
//! would only cost time). Larger ones compute both orders in parallel and
//! keep the one with fewer factorisation flops `Σ_j c_j²` (`c_j` the column
//! counts of `L`), counted exactly on the quotient graph with supervariable
//! weights (elimination tree by Liu's algorithm, then the row subtrees of
//! `L`: `O(nnz(L)/9)`, ≈ 0.06 s on the benchmark beam). Both orderings are
//! deterministic, and so is the choice.
//!
//! # Measured
//!
//! Exact nnz(L) and flops on the compressed graph:
//!
//! | mesh (DOF)                         | AMD nnz / flops   | ND nnz / flops    |
//! |------------------------------------|-------------------|-------------------|
//! | tet10 beam h = 0.01, clamped (122k)| 67.7M / 7.85e10   | 56.1M / 5.14e10   |
//! | tet10 cube 0.3 m, h = 0.02 (75k)   | 90.8M / 3.31e11   | 52.6M / 9.17e10   |
//! | hex20 cube 0.3 m, 20³ (107k)       | 245M / 1.38e12    | 140M / 3.66e11    |
//! | meshes/beam_tet10 (11.7k)          | 1.68M / 3.33e8    | 1.97M / 4.73e8    |
//! | meshes/bracket_tet10 (9.2k)        | 1.43M / 3.29e8    | 1.49M / 3.43e8    |
//! | tet10 beam h = 0.02 (19k)          | 3.64M / 1.03e9    | 3.97M / 1.20e9    |
//!
//! On the clamped beam's `K`, CHOLMOD's METIS order gives 55.4M / 5.13e10
//! and its AMD order the same as ours (counted the same way). The ND column
//! is the one-sided refinement of `separator.rs`; with the two-sided one it
//! was 58.3M / 5.52e10, 57.9M / 1.14e11 and 169M / 5.69e11 on the first
//! three meshes. The ordering took 0.15 s (AMD) and 0.9–1.1 s (ND) on one
//! thread of a loaded machine, 0.5–0.55 s for ND on two.
//!
//! `eigen_bench`, 20 modes, 2 threads, AMD and Auto alternating in one run
//! (`tools/bench/ordering.py`, best of 3 for the beams, load average 2.0–2.3
//! from other jobs; best of 2 for the cubes, load 2.5–4.7), with the earlier
//! two-sided refinement. nnz(L) is faer's supernodal count (dense diagonal
//! blocks, relaxed supernodes):
//!
//! | mesh                     | nnz(L) AMD → ND | symbolic s  | 1st LLᵀ s   | eigen phase s |
//! |--------------------------|-----------------|-------------|-------------|---------------|
//! | beam h = 0.01, clamped   | 79.3M → 68.8M   | 0.43 → 0.68 | 2.17 → 1.88 | 7.95 → 7.67   |
//! | beam h = 0.01, free      | 80.5M → 69.1M   | 0.46 → 0.75 | 2.36 → 1.86 | 8.82 → 8.03   |
//! | tet10 cube h = 0.02      | 120M → 72.0M    | 1.12 → 0.49 | 12.2 → 2.53 | 36.1 → 9.37   |
//! | hex20 cube 15³ (47k DOF) | 97.2M → 63.8M   | 0.35 → 0.47 | 4.31 → 2.29 | 15.3 → 10.9   |
//!
//! On a 70³-node 27-point graph with 3 DOFs per node (1.03M DOF) the
//! orderings took 0.3 s (AMD) and 2.7 s (ND), for 8.9e13 and 3.9e13 flops.
//! The small meshes (≤ 19k DOF) keep AMD (identical permutation).

mod nd;
mod separator;

use super::error::SparseError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;
use separator::Graph;

/// Which fill-reducing ordering the factorisations of `K − σM` use.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum FillOrdering {
    /// Nested dissection or AMD, whichever needs fewer factorisation flops
    /// (AMD alone on small problems).
    #[default]
    Auto,
    /// Approximate minimum degree on the compressed node graph.
    Amd,
    /// Nested dissection with multilevel vertex separators.
    NestedDissection,
}

/// Quotient graphs with fewer supervariables are ordered by AMD alone.
pub(crate) const ND_MIN: usize = 5000;
/// Patterns with this many lower entries or more are beyond the 32-bit
/// graphs of the ordering (`separator::Graph`): the entries bound the
/// vertex count, the total vertex weight and every edge weight.
const GRAPH_LIMIT: usize = 1 << 31;

/// The chosen permutation and what was measured to choose it.
pub(crate) struct Ordering {
    /// `perm[new] = old` on the DOFs.
    pub perm: Vec<usize>,
    /// The ordering used (never `Auto`).
    pub used: FillOrdering,
    /// The supervariables in the same order, on which the supernodal
    /// structure is computed (`supernodal::Structure::of_quotient`).
    pub quotient: Quotient,
}

/// The quotient graph of the supervariables (runs of consecutive columns
/// with identical patterns) and their elimination order: `perm` is `order`
/// with each supervariable expanded into its columns.
pub(crate) struct Quotient {
    /// Supervariable `g` is the columns `group_start[g]..group_start[g + 1]`.
    pub group_start: Vec<usize>,
    /// `order[new] = old` on the supervariables.
    pub order: Vec<usize>,
    /// The lower triangle of the quotient graph with its diagonal (rows
    /// sorted), in the original numbering of the supervariables.
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
}

/// The quotient graph of columns with identical patterns.
struct Compressed {
    /// Supervariable `g` is the columns `group_start[g]..group_start[g + 1]`.
    group_start: Vec<usize>,
    /// Symmetric adjacency without the diagonal, sorted; vertex weights are
    /// the supervariable sizes, edge weights 1.
    graph: Graph,
}

/// Fill-reducing order of the symmetric pattern given by its lower triangle
/// `col_ptr`/`row_idx` (sorted, diagonal first).
pub(crate) fn select(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
    choice: FillOrdering,
) -> Result<Ordering, SparseError> {
    if row_idx.len() >= GRAPH_LIMIT {
        return Err(SparseError::Analysis(format!(
            "the matrix has {} stored entries in its lower triangle; the ordering \
             handles fewer than 2³¹",
            row_idx.len()
        )));
    }
    let c = compress(n, col_ptr, row_idx);
    let ng = c.graph.n();
    let (q_ptr, q_idx) = lower_pattern(&c.graph);
    let amd = || amd_order(ng, &q_ptr, &q_idx);
    let (groups, used) = match choice {
        FillOrdering::Amd => (amd()?, FillOrdering::Amd),
        FillOrdering::NestedDissection => (nd::order(&c.graph), FillOrdering::NestedDissection),
        FillOrdering::Auto if ng < ND_MIN => (amd()?, FillOrdering::Amd),
        FillOrdering::Auto => {
            let (a, d) = rayon::join(amd, || nd::order(&c.graph));
            let a = a?;
            let ((_, fa), (_, fd)) =
                rayon::join(|| factor_cost(&c.graph, &a), || factor_cost(&c.graph, &d));
            if fd < fa {
                (d, FillOrdering::NestedDissection)
            } else {
                (a, FillOrdering::Amd)
            }
        }
    };
    let mut perm = Vec::with_capacity(n);
    for &g in &groups {
        perm.extend(c.group_start[g]..c.group_start[g + 1]);
    }
    Ok(Ordering {
        perm,
        used,
        quotient: Quotient {
            group_start: c.group_start,
            order: groups,
            col_ptr: q_ptr,
            row_idx: q_idx,
        },
    })
}

/// Consecutive columns `j − 1, j` are merged into one supervariable when
/// their full symmetric patterns (with the diagonal) coincide. For the lower
/// parts that is `lower(j − 1) = {j − 1} ∪ lower(j)`; for the upper parts a
/// commutative 64-bit hash of the full pattern and the entry counts are
/// compared. A (astronomically unlikely) hash collision would merge two
/// columns with different neighbours: that changes the ordering's quality,
/// never its validity. The supernodal structure computed on the quotient
/// (`supernodal::Structure::of_quotient`) is then the structure of a larger
/// pattern (each column of a supervariable coupled to every column of its
/// own and of the neighbouring supervariables), and the fill of a pattern
/// contains the fill of any pattern inside it: some explicit zeros more.
fn compress(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Compressed {
    fn mix(i: usize) -> u64 {
        let mut z = (i as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    let mut hash = vec![0u64; n];
    let mut count = vec![0usize; n];
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            hash[j] = hash[j].wrapping_add(mix(i));
            count[j] += 1;
            if i != j {
                hash[i] = hash[i].wrapping_add(mix(j));
                count[i] += 1;
            }
        }
    }
    let mut group_of = vec![0usize; n];
    let mut group_start = vec![0usize];
    for j in 1..n {
        let prev = &row_idx[col_ptr[j - 1]..col_ptr[j]];
        let cur = &row_idx[col_ptr[j]..col_ptr[j + 1]];
        let same = hash[j] == hash[j - 1]
            && count[j] == count[j - 1]
            && prev.len() == cur.len() + 1
            && prev[1..] == *cur;
        if same {
            group_of[j] = group_of[j - 1];
        } else {
            group_of[j] = group_start.len();
            group_start.push(j);
        }
    }
    let ng = if n == 0 { 0 } else { group_start.len() };
    group_start.truncate(ng);
    group_start.push(n);
    // Lower quotient pattern (groups h > g adjacent to g), then symmetrised.
    let mut lower: Vec<Vec<usize>> = vec![Vec::new(); ng];
    let mut mark = vec![usize::MAX; ng];
    let mut degree = vec![0usize; ng];
    for (g, row) in lower.iter_mut().enumerate() {
        let j = group_start[g];
        mark[g] = g;
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            let h = group_of[i];
            if mark[h] != g {
                mark[h] = g;
                row.push(h);
                degree[h] += 1;
            }
        }
        row.sort_unstable();
        degree[g] += row.len();
    }
    let mut xadj = Vec::with_capacity(ng + 1);
    xadj.push(0usize);
    for g in 0..ng {
        xadj.push(xadj[g] + degree[g]);
    }
    // Column g: first the upper neighbours h < g (in increasing h, since h
    // is visited in order), then its lower ones: sorted.
    let mut fill = xadj[..ng].to_vec();
    let mut adj = vec![0u32; xadj[ng]];
    for (h, row) in lower.iter().enumerate() {
        for &g in row {
            adj[fill[g]] = h as u32;
            fill[g] += 1;
        }
    }
    for (g, row) in lower.iter().enumerate() {
        for (a, &h) in adj[fill[g]..fill[g] + row.len()].iter_mut().zip(row) {
            *a = h as u32;
        }
    }
    let vwgt = (0..ng)
        .map(|g| (group_start[g + 1] - group_start[g]) as u32)
        .collect();
    let ewgt = vec![1u32; adj.len()];
    Compressed {
        group_start,
        graph: Graph {
            xadj,
            adj,
            ewgt,
            vwgt,
        },
    }
}

/// The lower triangle of a graph with the diagonal, rows sorted.
fn lower_pattern(g: &Graph) -> (Vec<usize>, Vec<usize>) {
    let ng = g.n();
    let mut q_ptr = Vec::with_capacity(ng + 1);
    q_ptr.push(0usize);
    let mut q_idx = Vec::with_capacity(g.adj.len() / 2 + ng);
    for v in 0..ng {
        q_idx.push(v);
        q_idx.extend(g.nbrs(v).filter(|&u| u > v));
        q_ptr.push(q_idx.len());
    }
    (q_ptr, q_idx)
}

/// AMD on the quotient graph, given by its lower triangle with the diagonal
/// ([`lower_pattern`]; AMD symmetrises `A + Aᵀ` itself).
fn amd_order(ng: usize, q_ptr: &[usize], q_idx: &[usize]) -> Result<Vec<usize>, SparseError> {
    let q = unsafe { SymbolicSparseColMatRef::new_unchecked(ng, ng, q_ptr, None, q_idx) };
    let mut perm = vec![0usize; ng];
    let mut perm_inv = vec![0usize; ng];
    let req = amd::order_maybe_unsorted_scratch::<usize>(ng, q_idx.len());
    let mut mem = MemBuffer::new(req);
    amd::order_maybe_unsorted(
        &mut perm,
        &mut perm_inv,
        q,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| SparseError::Analysis(format!("AMD ordering failed: {e:?}")))?;
    Ok(perm)
}

/// `(nnz(L), Σ_j c_j²)` of the Cholesky factor for the vertex order `perm`
/// (`perm[new] = old`), each vertex of weight `w` standing for `w` columns
/// with identical patterns kept together.
///
/// Elimination tree by Liu's algorithm with path compression; the
/// structure of row `k` of `L` is the union of the tree paths from the
/// neighbours `j < k` of `k` up to `k` (row subtree), each column met gains
/// `w(k)` rows. A supervariable of size `s` with `W` rows below it has
/// columns of counts `W + 1, …, W + s`.
fn factor_cost(g: &Graph, perm: &[usize]) -> (f64, f64) {
    const NONE: usize = usize::MAX;
    let n = g.n();
    let mut iperm = vec![0usize; n];
    for (k, &v) in perm.iter().enumerate() {
        iperm[v] = k;
    }
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for (k, &v) in perm.iter().enumerate() {
        for u in g.nbrs(v) {
            let mut i = iperm[u];
            while i != NONE && i < k {
                let next = ancestor[i];
                ancestor[i] = k;
                if next == NONE {
                    parent[i] = k;
                }
                i = next;
            }
        }
    }
    let mut below = vec![0u64; n];
    let mut mark = ancestor;
    mark.fill(NONE);
    for k in 0..n {
        mark[k] = k;
        let w = g.w(perm[k]);
        for u in g.nbrs(perm[k]) {
            let mut i = iperm[u];
            if i > k {
                continue;
            }
            while mark[i] != k {
                mark[i] = k;
                below[i] += w;
                i = parent[i];
            }
        }
    }
    let (mut nnz, mut flops) = (0.0, 0.0);
    for k in 0..n {
        let s = g.vwgt[perm[k]] as f64;
        let w = below[k] as f64;
        nnz += s * (s + 1.0) / 2.0 + s * w;
        // Σ_{m=1..s} (w + m)²
        flops += s * w * w + w * s * (s + 1.0) + s * (s + 1.0) * (2.0 * s + 1.0) / 6.0;
    }
    (nnz, flops)
}

#[cfg(test)]
pub(crate) mod tests;
