//! Multilevel vertex separators (Karypis & Kumar 1998, the node-bisection
//! scheme of METIS's `onmetis`).
//!
//! 1. **Coarsen** by heavy-edge matching: vertices are visited by increasing
//!    degree (a counting sort; within a degree from a seeded starting index),
//!    each unmatched vertex is merged with the unmatched neighbour joined by
//!    the heaviest edge, unless their weight would exceed `1.5 w(V) / c`;
//!    vertex and edge weights add up. Stops at `c = clamp(n/8, 40, 100)`
//!    vertices or when a level shrinks the graph by less than 10 %.
//! 2. **Initial separator** on the coarsest graph: a breadth-first region is
//!    grown from a pseudo-peripheral vertex and from [`TRIALS`] hashed start
//!    vertices until it holds half the weight; its outer boundary is the
//!    separator. Each trial is refined (step 3) and the lightest kept.
//! 3. **Refine** while projecting back (a separator vertex of a coarse level
//!    puts both its fine vertices into the separator — still a separator):
//!    one-sided Fiduccia–Mattheyses passes on the vertex separator ([`refine`],
//!    METIS's default for orderings). Moving separator vertex `v` to side `s`
//!    pulls its neighbours on the other side `s̄` into the separator: gain
//!    `w(v) − Σ_{u ∈ N(v), side(u) = s̄} w(u)`. A pass moves vertices to one
//!    side only, the best gain first, negative ones too (up to a limit),
//!    under the balance bound `w(side) ≤ 0.6 · w(V)`, and is rolled back to
//!    its lightest balanced state; the sides alternate. Up to 16 passes per
//!    level (20 on the coarsest), until two in a row do not lighten the
//!    separator; a pass stops after `clamp(|S|, 20, 100)` moves without
//!    improvement.
//! 4. **Tries:** parts of at least [`TRIES_MIN`] vertices, the whole graph
//!    included, are bisected [`TRIES`] times with different seeds (different
//!    matchings and initial regions), in parallel, and the lightest
//!    separator is kept (ties: the better balance, then the first try), as
//!    METIS does with `nseps`. On the benchmark beam the second try cuts the
//!    factorisation flops by 5 % (5.41e10 → 5.14e10), on the tet10 and hex20
//!    cubes of `ordering/mod.rs` by 6 % and 10 %. At the top it changed
//!    nothing on the meshes measured but a 15³ hex8 grid, whose first top
//!    separator was a third heavier than the mid-plane (flops −18 %).
//!
//! Everything is deterministic: no thread-dependent choice, ties broken by
//! index or by a fixed hash.

use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Undirected weighted graph in compressed rows, no self loops. Vertices and
/// weights are 32-bit: half the memory of `usize` and `u64`, and the
/// ordering of the benchmark beam 3–7 % faster on one or two threads.
/// [`super::select`] only orders patterns of fewer than 2³¹ lower entries, so
/// the vertex count, the total vertex weight (the number of columns) and any
/// coarse edge weight (at most the number of edges) stay below 2³¹; the sums
/// of weights here are formed in `u64`.
pub(super) struct Graph {
    pub xadj: Vec<usize>,
    pub adj: Vec<u32>,
    pub ewgt: Vec<u32>,
    pub vwgt: Vec<u32>,
}

impl Graph {
    pub fn n(&self) -> usize {
        self.vwgt.len()
    }

    pub fn neighbours(&self, v: usize) -> &[u32] {
        &self.adj[self.xadj[v]..self.xadj[v + 1]]
    }

    /// The neighbours of `v` as indices.
    pub fn nbrs(&self, v: usize) -> impl Iterator<Item = usize> + '_ {
        self.neighbours(v).iter().map(|&u| u as usize)
    }

    /// The weight of `v`.
    pub fn w(&self, v: usize) -> u64 {
        u64::from(self.vwgt[v])
    }

    /// Sum of the vertex weights.
    pub fn total(&self) -> u64 {
        self.vwgt.iter().map(|&w| u64::from(w)).sum()
    }

    fn edges(&self, v: usize) -> impl Iterator<Item = (usize, u32)> + '_ {
        let r = self.xadj[v]..self.xadj[v + 1];
        self.adj[r.clone()]
            .iter()
            .map(|&u| u as usize)
            .zip(self.ewgt[r].iter().copied())
    }

    /// The subgraph induced by `verts` (new vertex `k` is `verts[k]`).
    pub fn induced(&self, verts: &[usize], map: &mut [usize]) -> Graph {
        for (k, &v) in verts.iter().enumerate() {
            map[v] = k;
        }
        let mut xadj = Vec::with_capacity(verts.len() + 1);
        xadj.push(0);
        let mut adj = Vec::new();
        let mut ewgt = Vec::new();
        for &v in verts {
            for (u, w) in self.edges(v) {
                if map[u] != usize::MAX {
                    adj.push(map[u] as u32);
                    ewgt.push(w);
                }
            }
            xadj.push(adj.len());
        }
        let vwgt = verts.iter().map(|&v| self.vwgt[v]).collect();
        for &v in verts {
            map[v] = usize::MAX;
        }
        Graph {
            xadj,
            adj,
            ewgt,
            vwgt,
        }
    }
}

/// Initial separators tried besides the one from a pseudo-peripheral vertex.
const TRIALS: usize = 4;

/// Side of a vertex in a bisection: 0, 1, or [`SEP`].
pub(super) const SEP: u8 = 2;

fn hash(v: usize, seed: u64) -> u64 {
    let mut z = (v as u64 ^ seed.rotate_left(32)).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One level of heavy-edge matching: the coarse graph and the fine → coarse map.
fn coarsen(g: &Graph, max_vwgt: u64, seed: u64) -> (Graph, Vec<usize>) {
    let n = g.n();
    // Counting sort by degree; within a degree, by a seeded rotation of the
    // index so that the sweep does not always start at the same end.
    let deg = |v: usize| g.xadj[v + 1] - g.xadj[v];
    let max_deg = (0..n).map(deg).max().unwrap_or(0);
    let mut start = vec![0usize; max_deg + 2];
    for v in 0..n {
        start[deg(v) + 1] += 1;
    }
    for d in 0..=max_deg {
        start[d + 1] += start[d];
    }
    let mut order = vec![0usize; n];
    let shift = (hash(n, seed) % n.max(1) as u64) as usize;
    for k in 0..n {
        let v = (k + shift) % n;
        order[start[deg(v)]] = v;
        start[deg(v)] += 1;
    }
    let mut mate = vec![usize::MAX; n];
    for &v in &order {
        if mate[v] != usize::MAX {
            continue;
        }
        let mut best = v;
        let mut best_w = 0;
        for (u, w) in g.edges(v) {
            if mate[u] == usize::MAX && w > best_w && g.w(v) + g.w(u) <= max_vwgt {
                best = u;
                best_w = w;
            }
        }
        mate[v] = best;
        mate[best] = v;
    }
    let mut cmap = vec![usize::MAX; n];
    let mut nc = 0;
    for v in 0..n {
        if cmap[v] == usize::MAX {
            cmap[v] = nc;
            cmap[mate[v]] = nc;
            nc += 1;
        }
    }
    let mut xadj = Vec::with_capacity(nc + 1);
    xadj.push(0);
    let mut adj = Vec::with_capacity(g.adj.len() / 2);
    let mut ewgt = Vec::with_capacity(g.adj.len() / 2);
    let mut vwgt = Vec::with_capacity(nc);
    let mut slot = vec![usize::MAX; nc];
    for v in 0..n {
        let c = cmap[v];
        if mate[v] < v {
            continue; // the pair was written when its first member was met
        }
        let start = adj.len();
        let pair = [v, mate[v]];
        let members = if mate[v] == v { &pair[..1] } else { &pair[..] };
        for &x in members {
            for (u, w) in g.edges(x) {
                let cu = cmap[u];
                if cu == c {
                    continue;
                }
                if slot[cu] == usize::MAX || slot[cu] < start {
                    slot[cu] = adj.len();
                    adj.push(cu as u32);
                    ewgt.push(w);
                } else {
                    ewgt[slot[cu]] += w;
                }
            }
        }
        // At most the total weight (< 2³¹).
        vwgt.push(members.iter().map(|&x| g.vwgt[x]).sum());
        xadj.push(adj.len());
    }
    debug_assert_eq!(vwgt.len(), nc);
    (
        Graph {
            xadj,
            adj,
            ewgt,
            vwgt,
        },
        cmap,
    )
}

/// Bisections tried per graph of at least [`TRIES_MIN`] vertices.
const TRIES: u64 = 2;
/// Smaller graphs are bisected once.
const TRIES_MIN: usize = 1000;

/// The lightest of [`TRIES`] vertex separators of a connected graph with at
/// least two vertices (one below [`TRIES_MIN`] vertices): `side[v]` is 0, 1
/// or [`SEP`]; no edge joins side 0 and side 1. Try `t` uses the seed
/// `seed + t·φ` (φ the 64-bit golden ratio), so the first try is
/// [`bisect`]`(g, seed)`.
pub(super) fn separator(g: &Graph, seed: u64) -> Vec<u8> {
    let tries = if g.n() >= TRIES_MIN { TRIES } else { 1 };
    let sides: Vec<Vec<u8>> = (0..tries)
        .into_par_iter()
        .map(|t| bisect(g, seed.wrapping_add(t.wrapping_mul(0x9E37_79B9_7F4A_7C15))))
        .collect();
    let best = lightest(g, &sides);
    sides
        .into_iter()
        .nth(best)
        .unwrap_or_else(|| vec![0; g.n()])
}

/// Index of the lightest separator (ties: the smaller imbalance, then the
/// first).
fn lightest(g: &Graph, sides: &[Vec<u8>]) -> usize {
    (0..sides.len())
        .min_by_key(|&t| rank(g, &sides[t]))
        .unwrap_or(0)
}

/// How separators are compared: separator weight, then imbalance (smaller
/// is better).
fn rank(g: &Graph, side: &[u8]) -> (u64, u64) {
    let pw = weights(g, side);
    (pw[2], pw[0].abs_diff(pw[1]))
}

/// A vertex separator of a connected graph with at least two vertices, by
/// one multilevel bisection (steps 1–3 of the module documentation).
pub(super) fn bisect(g: &Graph, seed: u64) -> Vec<u8> {
    let total = g.total();
    let coarsen_to = (g.n() / 8).clamp(40, 100);
    let max_vwgt = (3 * total / (2 * coarsen_to as u64)).max(1);
    let mut levels: Vec<(Graph, Vec<usize>)> = Vec::new();
    loop {
        let cur = levels.last().map_or(g, |l| &l.0);
        if cur.n() <= coarsen_to {
            break;
        }
        let (coarse, cmap) = coarsen(cur, max_vwgt, seed.wrapping_add(levels.len() as u64));
        if coarse.n() * 10 > cur.n() * 9 {
            break;
        }
        levels.push((coarse, cmap));
    }
    let coarsest = levels.last().map_or(g, |l| &l.0);
    let mut side = initial(coarsest, total, TRIALS, seed);
    for k in (0..levels.len()).rev() {
        let fine = if k == 0 { g } else { &levels[k - 1].0 };
        let cmap = &levels[k].1;
        side = cmap.iter().map(|&c| side[c]).collect();
        refine(fine, &mut side, total, 8);
    }
    side
}

/// Breadth-first distances from `start`; returns the last vertex reached and
/// its level.
fn bfs_far(g: &Graph, start: usize, level: &mut [usize]) -> (usize, usize) {
    level.fill(usize::MAX);
    let mut queue = vec![start];
    level[start] = 0;
    let mut head = 0;
    while head < queue.len() {
        let v = queue[head];
        head += 1;
        for u in g.nbrs(v) {
            if level[u] == usize::MAX {
                level[u] = level[v] + 1;
                queue.push(u);
            }
        }
    }
    let last = *queue.last().unwrap_or(&start);
    (last, level[last])
}

/// Best of several grown-region separators of the coarsest graph.
fn initial(g: &Graph, total: u64, trials: usize, seed: u64) -> Vec<u8> {
    let n = g.n();
    let mut level = vec![0; n];
    // Pseudo-peripheral vertex (George & Liu): BFS to the far end and back
    // while the eccentricity grows.
    let (mut start, _) = bfs_far(g, 0, &mut level);
    let (mut far, mut ecc) = bfs_far(g, start, &mut level);
    for _ in 0..3 {
        let (next, e) = bfs_far(g, far, &mut level);
        if e <= ecc {
            break;
        }
        start = far;
        far = next;
        ecc = e;
    }
    let mut starts = vec![start];
    starts.extend((0..trials).map(|t| (hash(t, seed) % n as u64) as usize));
    let mut best: Option<((u64, u64), Vec<u8>)> = None;
    for &s in &starts {
        let mut side = vec![1u8; n];
        let mut queue = vec![s];
        side[s] = 0;
        let mut w0 = g.w(s);
        let mut head = 0;
        'grow: while head < queue.len() {
            let v = queue[head];
            head += 1;
            for u in g.nbrs(v) {
                if w0 >= total / 2 {
                    break 'grow;
                }
                if side[u] == 1 {
                    side[u] = 0;
                    w0 += g.w(u);
                    queue.push(u);
                }
            }
        }
        for v in 0..n {
            if side[v] == 1 && g.nbrs(v).any(|u| side[u] == 0) {
                side[v] = SEP;
            }
        }
        refine(g, &mut side, total, 10);
        let key = rank(g, &side);
        if best.as_ref().is_none_or(|b| key < b.0) {
            best = Some((key, side));
        }
    }
    best.map(|b| b.1).unwrap_or_else(|| vec![0; n])
}

fn weights(g: &Graph, side: &[u8]) -> [u64; 3] {
    let mut pw = [0u64; 3];
    for (v, &s) in side.iter().enumerate() {
        pw[s as usize] += g.w(v);
    }
    pw
}

/// One-sided Fiduccia–Mattheyses passes on a vertex separator (METIS's
/// `FM_2WayNodeRefine1Sided`): each pass moves separator vertices to one
/// side `s` only, the sides alternating from pass to pass (the lighter one
/// first), for up to `2 · passes` passes; refinement stops after two passes
/// in a row (one to each side) that do not lighten the separator.
///
/// Moving `v` to `s` pulls its neighbours on `s̄` into the separator, so its
/// gain is `w(v) − Σ_{u ∈ N(v), side(u) = s̄} w(u)`. With the moves of a pass
/// all going one way, a vertex that leaves the separator cannot come back in
/// the same pass, and the only gains that change are those of the separator
/// neighbours of a vertex pulled in (they lose a neighbour on `s̄`). The best
/// move is made while it keeps `w(s) ≤ 0.6 · w(V)`, negative gains too, and
/// the pass is rolled back to its lightest state (ties: the better balance);
/// it stops after `clamp(|S|, 20, 100)` moves without improvement.
///
/// The two-sided passes used before (each vertex to its better side, both
/// sides in one pass) left 7–56 % more factorisation flops on 3-D solids:
/// one-sided, 5.52e10 → 5.14e10 on the benchmark beam (METIS: 5.13e10),
/// 1.14e11 → 9.17e10 and 5.69e11 → 3.66e11 on the tet10 and hex20 cubes of
/// `ordering/mod.rs`, −11 %, −9 % and −18 % on a hex8 beam, a fine bracket
/// and a cylinder; +1 % on a thin tet10 plate.
fn refine(g: &Graph, side: &mut [u8], total: u64, passes: usize) {
    let n = g.n();
    let max_pw = (total * 3).div_ceil(5);
    // ed[v][s]: weight of v's neighbours on side s (kept for separator vertices).
    let mut ed = vec![[0u64; 2]; n];
    let mut stamp = vec![0u32; n];
    let mut to = {
        let pw = weights(g, side);
        usize::from(pw[1] < pw[0])
    };
    let mut idle = 0;
    for _ in 0..2 * passes {
        let other = 1 - to;
        let mut pw = weights(g, side);
        // Entries (gain, vertex, stamp); an entry is current while its stamp is.
        let mut heap = Queue::new();
        let mut nsep = 0;
        for v in 0..n {
            if side[v] == SEP {
                nsep += 1;
                ed[v] = [0, 0];
                for u in g.nbrs(v) {
                    if side[u] != SEP {
                        ed[v][side[u] as usize] += g.w(u);
                    }
                }
                enqueue(&mut heap, g, &ed, &mut stamp, v, other);
            }
        }
        let limit = nsep.clamp(20, 100);
        let init_sep = pw[2];
        let balanced = |pw: &[u64; 3]| pw[0].max(pw[1]) <= max_pw;
        let mut best = (pw[2], pw[0].abs_diff(pw[1]), balanced(&pw));
        let mut best_len = 0;
        // Move log: (v, index of its first pulled vertex in `pulled`).
        let mut log: Vec<(usize, usize)> = Vec::new();
        let mut pulled: Vec<usize> = Vec::new();
        while let Some(&(_, Reverse(v), st)) = heap.peek() {
            if side[v] != SEP || st != stamp[v] {
                heap.pop();
                continue;
            }
            if pw[to] + g.w(v) > max_pw {
                break;
            }
            heap.pop();
            side[v] = to as u8;
            pw[2] -= g.w(v);
            pw[to] += g.w(v);
            log.push((v, pulled.len()));
            for u in g.nbrs(v) {
                if side[u] == SEP {
                    ed[u][to] += g.w(v);
                } else if side[u] as usize == other {
                    side[u] = SEP;
                    pw[other] -= g.w(u);
                    pw[2] += g.w(u);
                    pulled.push(u);
                    ed[u] = [0, 0];
                    for x in g.nbrs(u) {
                        match side[x] {
                            SEP => {
                                ed[x][other] -= g.w(u);
                                enqueue(&mut heap, g, &ed, &mut stamp, x, other);
                            }
                            s => ed[u][s as usize] += g.w(x),
                        }
                    }
                    enqueue(&mut heap, g, &ed, &mut stamp, u, other);
                }
            }
            let key = (pw[2], pw[0].abs_diff(pw[1]), balanced(&pw));
            let better = match (key.2, best.2) {
                (true, false) => true,
                (false, true) => false,
                _ => (key.0, key.1) < (best.0, best.1),
            };
            if better {
                best = key;
                best_len = log.len();
            } else if log.len() - best_len > limit {
                break;
            }
        }
        // Roll back to the best state.
        while log.len() > best_len {
            let (v, first) = log.pop().unwrap_or_default();
            for &u in &pulled[first..] {
                side[u] = other as u8;
            }
            pulled.truncate(first);
            side[v] = SEP;
        }
        if best.0 < init_sep {
            idle = 0;
        } else {
            idle += 1;
            if idle == 2 {
                break;
            }
        }
        to = other;
    }
}

/// Queue entries of [`refine`]: (gain of moving to the side opposite
/// `other`, vertex, stamp).
type Queue = BinaryHeap<(i64, Reverse<usize>, u32)>;

/// (Re)queues separator vertex `v` with its current gain `w(v) − ed[v][other]`;
/// its earlier entries go stale with the new stamp.
fn enqueue(
    heap: &mut Queue,
    g: &Graph,
    ed: &[[u64; 2]],
    stamp: &mut [u32],
    v: usize,
    other: usize,
) {
    stamp[v] = stamp[v].wrapping_add(1);
    heap.push((g.w(v) as i64 - ed[v][other] as i64, Reverse(v), stamp[v]));
}
