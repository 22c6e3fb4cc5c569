//! The sparsity pattern of the assembled operators, computed once per mesh.
//!
//! The scalar (node) pattern has an entry `(i, j)` whenever nodes `i` and `j`
//! share an element. The vector pattern of `K` (3n × 3n) is that pattern ⊗ a
//! full 3 × 3 block: column `3j + c` holds rows `3i + r` for every `i` in the
//! column `j` of the node pattern, `r = 0, 1, 2`. Positions in the vector
//! pattern follow from positions in the node pattern, so an element needs only
//! its node-pair positions to scatter all of its `3 × 3` blocks.

use crate::mesh::{ElementBlock, Mesh};
use faer::sparse::SymbolicSparseColMat;
use rayon::prelude::*;

/// Column-compressed pattern of the node adjacency graph (both triangles, sorted rows).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NodePattern {
    /// Number of nodes.
    pub n: usize,
    /// Column pointers, length `n + 1`.
    pub col_ptr: Vec<usize>,
    /// Row indices, sorted within each column.
    pub row_idx: Vec<usize>,
}

impl NodePattern {
    /// The node pattern of all volume elements of `mesh`.
    pub fn of_mesh(mesh: &Mesh) -> Self {
        let n = mesh.nodes.len();
        // Node → element incidence (CSR), elements numbered across blocks.
        let mut count = vec![0usize; n + 1];
        for b in &mesh.blocks {
            for &a in &b.connectivity {
                count[a + 1] += 1;
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut incid: Vec<(u32, u32)> = vec![(0, 0); count[n]];
        for (bi, b) in mesh.blocks.iter().enumerate() {
            for e in 0..b.len() {
                for &a in b.element(e) {
                    incid[fill[a]] = (bi as u32, e as u32);
                    fill[a] += 1;
                }
            }
        }
        let columns: Vec<Vec<usize>> = (0..n)
            .into_par_iter()
            .map(|j| {
                let mut rows: Vec<usize> = Vec::new();
                for &(bi, e) in &incid[count[j]..count[j + 1]] {
                    rows.extend_from_slice(mesh.blocks[bi as usize].element(e as usize));
                }
                rows.sort_unstable();
                rows.dedup();
                rows
            })
            .collect();
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::with_capacity(columns.iter().map(|c| c.len()).sum());
        for c in columns {
            row_idx.extend_from_slice(&c);
            col_ptr.push(row_idx.len());
        }
        NodePattern {
            n,
            col_ptr,
            row_idx,
        }
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Position of entry `(i, j)` in the value array, if it is in the pattern.
    #[inline]
    pub fn position(&self, i: usize, j: usize) -> Option<usize> {
        let (lo, hi) = (self.col_ptr[j], self.col_ptr[j + 1]);
        self.row_idx[lo..hi].binary_search(&i).ok().map(|k| lo + k)
    }

    /// Position in the vector (3n × 3n) pattern of entry `(3i + r, 3j + c)`,
    /// given the node-pattern position `p` of `(i, j)`.
    #[inline]
    pub fn vector_position(&self, p: usize, j: usize, r: usize, c: usize) -> usize {
        let lo = self.col_ptr[j];
        let len = self.col_ptr[j + 1] - lo;
        9 * lo + 3 * c * len + 3 * (p - lo) + r
    }

    /// The scalar pattern as a faer symbolic matrix (n × n).
    pub fn scalar_symbolic(&self) -> SymbolicSparseColMat<usize> {
        // SAFETY: `col_ptr` is non-decreasing from 0 to `nnz`, and the rows
        // of each column are sorted, unique and below `n` (built so by
        // `of_mesh`; checked in debug builds).
        debug_assert!(self.is_valid());
        unsafe {
            SymbolicSparseColMat::new_unchecked(
                self.n,
                self.n,
                self.col_ptr.clone(),
                None,
                self.row_idx.clone(),
            )
        }
    }

    /// The vector pattern `pattern ⊗ 1₃ₓ₃` as a faer symbolic matrix (3n × 3n).
    pub fn vector_symbolic(&self) -> SymbolicSparseColMat<usize> {
        let mut row_idx = vec![0usize; 9 * self.nnz()];
        self.par_columns(9, &mut row_idx, |j, out| {
            let rows = self.rows(j);
            for (c, col) in out.chunks_exact_mut(3 * rows.len()).enumerate() {
                debug_assert!(c < 3);
                for (&i, r) in rows.iter().zip(col.chunks_exact_mut(3)) {
                    r.copy_from_slice(&[3 * i, 3 * i + 1, 3 * i + 2]);
                }
            }
        });
        // The rows of every vector column, `3i + r` (r = 0, 1, 2) for each
        // `i` of the node column in turn, are sorted, unique and below 3n.
        self.vector_pattern(3, row_idx)
    }

    /// The pattern of `M_s ⊗ I₃` (3n × 3n): column `3j + c` holds rows `3i + c`.
    pub fn kron_identity_symbolic(&self) -> SymbolicSparseColMat<usize> {
        let mut row_idx = vec![0usize; 3 * self.nnz()];
        self.par_columns(3, &mut row_idx, |j, out| {
            let rows = self.rows(j);
            for (c, col) in out.chunks_exact_mut(rows.len()).enumerate() {
                for (&i, r) in rows.iter().zip(col) {
                    *r = 3 * i + c;
                }
            }
        });
        // One row `3i + c` per `i`: sorted, unique and below 3n.
        self.vector_pattern(1, row_idx)
    }

    /// The rows of node column `j`.
    #[inline]
    pub fn rows(&self, j: usize) -> &[usize] {
        &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]]
    }

    /// The 3n × 3n pattern whose column `3j + c` holds `per_row` rows for
    /// each row of node column `j`, given its row indices (sorted, unique
    /// and below 3n in each column when the node pattern's are, which the
    /// callers' constructions guarantee).
    fn vector_pattern(&self, per_row: usize, row_idx: Vec<usize>) -> SymbolicSparseColMat<usize> {
        let mut col_ptr = Vec::with_capacity(3 * self.n + 1);
        col_ptr.push(0);
        for j in 0..self.n {
            let len = per_row * (self.col_ptr[j + 1] - self.col_ptr[j]);
            for _c in 0..3 {
                col_ptr.push(col_ptr.last().copied().unwrap_or(0) + len);
            }
        }
        debug_assert!(self.is_valid());
        debug_assert_eq!(col_ptr[3 * self.n], row_idx.len());
        // SAFETY: `col_ptr` runs from 0 to `row_idx.len()`, non-decreasing;
        // the rows of each column are sorted, unique and in range (above).
        unsafe {
            SymbolicSparseColMat::new_unchecked(3 * self.n, 3 * self.n, col_ptr, None, row_idx)
        }
    }

    /// Whether the pattern is a valid compressed-column pattern with sorted,
    /// unique rows.
    fn is_valid(&self) -> bool {
        self.col_ptr.len() == self.n + 1
            && self.col_ptr[0] == 0
            && self.col_ptr[self.n] == self.row_idx.len()
            && (0..self.n).all(|j| {
                let rows = self.rows(j);
                rows.windows(2).all(|w| w[0] < w[1]) && rows.iter().all(|&i| i < self.n)
            })
    }

    /// Fills `out` (`width · nnz` entries, node column `j` owning
    /// `width · col_ptr[j] .. width · col_ptr[j + 1]`) in parallel, calling
    /// `fill(j, part)` on the part of each node column that has entries (a
    /// node of no element has none). Each entry is written by one call, so
    /// the result does not depend on the schedule.
    pub(crate) fn par_columns<T: Send>(
        &self,
        width: usize,
        out: &mut [T],
        fill: impl Fn(usize, &mut [T]) + Sync,
    ) {
        /// Node columns per task.
        const NODES: usize = 2048;
        assert_eq!(out.len(), width * self.nnz());
        let mut tasks = Vec::with_capacity(self.n.div_ceil(NODES));
        let mut rest = out;
        for j0 in (0..self.n).step_by(NODES) {
            let j1 = (j0 + NODES).min(self.n);
            let (head, tail) = rest.split_at_mut(width * (self.col_ptr[j1] - self.col_ptr[j0]));
            tasks.push((j0, j1, head));
            rest = tail;
        }
        tasks.into_par_iter().for_each(|(j0, j1, mut part)| {
            for j in j0..j1 {
                let (head, tail) =
                    part.split_at_mut(width * (self.col_ptr[j + 1] - self.col_ptr[j]));
                if !head.is_empty() {
                    fill(j, head);
                }
                part = tail;
            }
        });
    }
}

/// A run of elements of one block: `(block, start, end)`, the elements
/// `order[block][start..end]` of a [`Colouring`].
pub type ElementRun = (u32, u32, u32);

/// Runs of elements in colours such that two runs of one colour share no
/// node: the runs of a colour can be assembled in parallel, each writing
/// its own entries.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Colouring {
    /// The element indices of each block in spatial order (see
    /// [`colour_elements`]).
    pub order: Vec<Vec<u32>>,
    /// The runs of each colour.
    pub colours: Vec<Vec<ElementRun>>,
}

/// Greedy colouring of runs of `run` elements so that two runs of one
/// colour share no node.
///
/// The elements of each block are first put in Morton (Z-curve) order of
/// their centroids, on a 2²¹ grid per axis over the bounding box of the
/// nodes (ties by element index: deterministic). A run is then a compact
/// cluster of elements, which keeps the cache locality of the scatter
/// (neighbouring elements share nodes and so matrix columns) and meets only
/// the few runs around it. Gmsh's own element order has no such locality:
/// on the 25 141-element benchmark beam its runs of 64 needed 340 colours
/// of one or two runs, so the assembly ran on one thread.
///
/// Runs are then visited in that order, each given the lowest colour none
/// of its nodes has yet. Returns the order and the runs of each colour.
pub fn colour_elements(mesh: &Mesh, run: usize) -> Colouring {
    let (lo, hi) = mesh.bounding_box();
    let order: Vec<Vec<u32>> = mesh
        .blocks
        .iter()
        .map(|b| spatial_order(mesh, b, lo, hi))
        .collect();
    let n = mesh.nodes.len();
    let run = run.max(1);
    let mut words = 2usize;
    'retry: loop {
        let mut used = vec![0u64; n * words];
        let mut colours: Vec<Vec<ElementRun>> = Vec::new();
        let mut mask = vec![0u64; words];
        for (bi, b) in mesh.blocks.iter().enumerate() {
            for first in (0..b.len()).step_by(run) {
                let end = (first + run).min(b.len());
                let nodes = || {
                    order[bi][first..end]
                        .iter()
                        .flat_map(|&e| b.element(e as usize))
                };
                mask.iter_mut().for_each(|m| *m = 0);
                for &a in nodes() {
                    for (m, u) in mask.iter_mut().zip(&used[a * words..(a + 1) * words]) {
                        *m |= u;
                    }
                }
                let Some(w) = mask.iter().position(|&m| m != u64::MAX) else {
                    words *= 2;
                    continue 'retry;
                };
                let c = 64 * w + mask[w].trailing_ones() as usize;
                for &a in nodes() {
                    used[a * words + c / 64] |= 1u64 << (c % 64);
                }
                if colours.len() <= c {
                    colours.resize_with(c + 1, Vec::new);
                }
                colours[c].push((bi as u32, first as u32, end as u32));
            }
        }
        return Colouring { order, colours };
    }
}

/// The elements of block `b` sorted by the Morton code of their centroids
/// in the box `lo..hi`.
fn spatial_order(mesh: &Mesh, b: &ElementBlock, lo: [f64; 3], hi: [f64; 3]) -> Vec<u32> {
    const CELLS: f64 = ((1u64 << 21) - 1) as f64;
    let scale: [f64; 3] = std::array::from_fn(|i| {
        let extent = hi[i] - lo[i];
        if extent > 0.0 {
            CELLS / extent
        } else {
            0.0
        }
    });
    let mut keyed: Vec<(u64, u32)> = (0..b.len())
        .into_par_iter()
        .map(|e| {
            let nodes = b.element(e);
            let mut c = [0.0f64; 3];
            for &a in nodes {
                for (ci, x) in c.iter_mut().zip(mesh.nodes[a]) {
                    *ci += x;
                }
            }
            let cell = |i: usize| {
                // `as` saturates (NaN → 0), so any coordinate gives a cell.
                ((c[i] / nodes.len() as f64 - lo[i]) * scale[i]).clamp(0.0, CELLS) as u64
            };
            (morton(cell(0), cell(1), cell(2)), e as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, e)| e).collect()
}

/// Interleaves the low 21 bits of `x`, `y`, `z` (`x` in bit 0).
fn morton(x: u64, y: u64, z: u64) -> u64 {
    fn spread(v: u64) -> u64 {
        let mut v = v & 0x1f_ffff;
        v = (v | v << 32) & 0x001f_0000_0000_ffff;
        v = (v | v << 16) & 0x001f_0000_ff00_00ff;
        v = (v | v << 8) & 0x100f_00f0_0f00_f00f;
        v = (v | v << 4) & 0x10c3_0c30_c30c_30c3;
        v = (v | v << 2) & 0x1249_2492_4924_9249;
        v
    }
    spread(x) | spread(y) << 1 | spread(z) << 2
}

impl NodePattern {
    /// Connected components of the node graph: the component index of every
    /// node (numbered in order of first appearance) and their number.
    ///
    /// Each component is a part that can move rigidly on its own, so a free
    /// mesh has 6 rigid-body modes per component.
    pub fn components(&self) -> (Vec<usize>, usize) {
        let mut component = vec![usize::MAX; self.n];
        let mut count = 0;
        let mut stack = Vec::new();
        for start in 0..self.n {
            if component[start] != usize::MAX {
                continue;
            }
            component[start] = count;
            stack.push(start);
            while let Some(j) = stack.pop() {
                for &i in self.rows(j) {
                    if component[i] == usize::MAX {
                        component[i] = count;
                        stack.push(i);
                    }
                }
            }
            count += 1;
        }
        (component, count)
    }
}

#[cfg(test)]
mod tests {
    use super::morton;

    /// Bit `b` of `x`, `y`, `z` lands in bit `3b`, `3b + 1`, `3b + 2`.
    #[test]
    fn morton_interleaves_the_bits() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..1000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let (x, y, z) = (
                state & 0x1f_ffff,
                (state >> 21) & 0x1f_ffff,
                (state >> 42) & 0x1f_ffff,
            );
            let mut expected = 0u64;
            for b in 0..21 {
                expected |= ((x >> b) & 1) << (3 * b);
                expected |= ((y >> b) & 1) << (3 * b + 1);
                expected |= ((z >> b) & 1) << (3 * b + 2);
            }
            assert_eq!(morton(x, y, z), expected, "{x} {y} {z}");
        }
        assert_eq!(morton(0x1f_ffff, 0x1f_ffff, 0x1f_ffff), (1u64 << 63) - 1);
    }
}
