//! Parallel assembly of the stiffness `K`, the scalar consistent mass `M_s`
//! and the vector consistent mass `M = M_s ⊗ I₃`.
//!
//! For isotropic linear elasticity with Lamé parameters `λ, μ` the 3 × 3 block
//! of `K` that couples node `a` (row component `i`) to node `b` (column
//! component `j`) is
//!
//! ```text
//! K_ab,ij = ∫ λ ∂ᵢN_a ∂ⱼN_b + μ (∂ⱼN_a ∂ᵢN_b + δᵢⱼ ∇N_a·∇N_b) dV,
//! ```
//!
//! and the scalar mass is `M_s,ab = ∫ ρ N_a N_b dV`, so that the kinetic energy
//! of a nodal velocity field `v` is `½ Σ_c v_cᵀ M_s v_c`. Integrals use the
//! element rule ([`ElementRule`], of degree
//! [`quadrature::element_degree`](super::quadrature::element_degree), the
//! larger of the default stiffness and mass degrees), exact for undistorted
//! elements.
//!
//! Runs of elements in spatial order are coloured so that no two runs of one
//! colour share a node ([`colour_elements`]); the colours are assembled one
//! after the other, the runs of a colour in parallel, each writing its own
//! disjoint entries. The summation order of every entry is therefore fixed:
//! the result does not depend on the number of threads.

use super::error::FemError;
use super::material::{Material, MaterialAssignment};
use super::pattern::{colour_elements, NodePattern};
use super::reference::ElementRule;
use crate::mesh::Mesh;
use faer::sparse::SparseColMat;
use rayon::prelude::*;

/// The assembled operators of a mesh.
#[derive(Clone, Debug)]
pub struct Assembly {
    /// The node adjacency pattern the matrices were assembled on.
    pub pattern: NodePattern,
    /// Stiffness `K` (3n × 3n, both triangles stored, node-major DOFs).
    pub stiffness: SparseColMat<usize, f64>,
    /// Scalar consistent mass `M_s` (n × n, both triangles stored).
    pub scalar_mass: SparseColMat<usize, f64>,
    /// Volume of each block's elements, in mesh block order.
    pub element_volumes: Vec<Vec<f64>>,
    /// The resolved material table (index 0: the default material; see
    /// [`MaterialAssignment::resolve`]).
    pub materials: Vec<Material>,
    /// Per mesh block and element, the index of its material in `materials`.
    pub element_materials: Vec<Vec<u16>>,
}

impl Assembly {
    /// Number of degrees of freedom, `3 n`.
    pub fn dof_count(&self) -> usize {
        3 * self.pattern.n
    }

    /// Total volume (sum of element volumes, in element order).
    pub fn volume(&self) -> f64 {
        self.element_volumes.iter().flatten().sum()
    }

    /// The vector consistent mass `M = M_s ⊗ I₃` (3n × 3n), with its own pattern
    /// (only the `c = c'` component couplings are stored).
    pub fn mass(&self) -> SparseColMat<usize, f64> {
        let ms = self.scalar_mass.val();
        let mut val = vec![0.0; 3 * ms.len()];
        let p = &self.pattern;
        p.par_columns(3, &mut val, |j, out| {
            let col = &ms[p.col_ptr[j]..p.col_ptr[j + 1]];
            for part in out.chunks_exact_mut(col.len()) {
                part.copy_from_slice(col);
            }
        });
        SparseColMat::new(p.kron_identity_symbolic(), val)
    }
}

/// Nodes of the largest element (hex27).
const MAX_NODES: usize = 27;
/// Elements per colouring run (see [`colour_elements`]).
const RUN: usize = 64;

/// Per-thread work space of the element kernel.
#[derive(Default)]
struct Scratch {
    coords: Vec<[f64; 3]>,
    /// `K_ab` blocks, row-major 3 × 3, `ke[a * nodes + b]`.
    ke: Vec<[f64; 9]>,
    me: Vec<f64>,
}

/// Element stiffness and scalar mass into `s.ke`, `s.me`; `None` if the
/// Jacobian determinant is not positive at some quadrature point. Returns the
/// element volume.
fn element_matrices(r: &ElementRule, mat: &Material, s: &mut Scratch) -> Option<f64> {
    let nn = r.nodes;
    s.ke.clear();
    s.ke.resize(nn * nn, [0.0; 9]);
    s.me.clear();
    s.me.resize(nn * nn, 0.0);
    match nn {
        4 => kernel::<4>(r, mat, s),
        6 => kernel::<6>(r, mat, s),
        8 => kernel::<8>(r, mat, s),
        10 => kernel::<10>(r, mat, s),
        15 => kernel::<15>(r, mat, s),
        20 => kernel::<20>(r, mat, s),
        27 => kernel::<27>(r, mat, s),
        _ => unreachable!("no element kind has {nn} nodes"),
    }
}

/// The element kernel for `NN` nodes (monomorphised so that the node loops
/// have fixed trip counts).
///
/// With `G_ab = Σ_q w_q det J_q ∇N_a ∇N_bᵀ` the stiffness block is
/// `K_ab = λ G_ab + μ (G_abᵀ + tr(G_ab) 1)`, which needs 9 multiply-adds per
/// node pair and quadrature point. Only `b ≥ a` is computed, then mirrored.
fn kernel<const NN: usize>(r: &ElementRule, mat: &Material, s: &mut Scratch) -> Option<f64> {
    let coords: &[[f64; 3]; NN] = s.coords.as_slice().try_into().expect("coords of NN nodes");
    let mut gsum = [[[0.0f64; 9]; NN]; NN];
    let mut msum = [[0.0f64; NN]; NN];
    let mut grad = [[0.0f64; 3]; NN];
    let mut volume = 0.0;
    for q in 0..r.len() {
        let nq: &[f64; NN] = r.n[q * NN..(q + 1) * NN].try_into().expect("NN values");
        let wd = r.gradients(q, coords, &mut grad)?;
        volume += wd;
        for a in 0..NN {
            let ga = [wd * grad[a][0], wd * grad[a][1], wd * grad[a][2]];
            let na = wd * nq[a];
            for b in a..NN {
                let gb = grad[b];
                let g = &mut gsum[a][b];
                for i in 0..3 {
                    for j in 0..3 {
                        g[3 * i + j] += ga[i] * gb[j];
                    }
                }
                msum[a][b] += na * nq[b];
            }
        }
    }
    let (lambda, mu) = mat.lame();
    for a in 0..NN {
        for b in a..NN {
            let g = &gsum[a][b];
            let tr = mu * (g[0] + g[4] + g[8]);
            let mut k = [0.0; 9];
            for i in 0..3 {
                for j in 0..3 {
                    k[3 * i + j] = lambda * g[3 * i + j] + mu * g[3 * j + i];
                }
                k[4 * i] += tr;
            }
            s.ke[a * NN + b] = k;
            s.ke[b * NN + a] = [k[0], k[3], k[6], k[1], k[4], k[7], k[2], k[5], k[8]];
            let m = mat.density * msum[a][b];
            s.me[a * NN + b] = m;
            s.me[b * NN + a] = m;
        }
    }
    Some(volume)
}

/// The values of one node pair `(i, j)` while assembling: the 3 × 3 block of
/// `K` (row-major) and the entry of `M_s`, contiguous so that an element
/// touches one or two cache lines per node pair.
type PairValues = [f64; 10];

/// Shared mutable access to the pair values for the elements of one colour.
///
/// Safety argument: elements of one colour share no node, so the sets of
/// pairs `(i, j)` they write (`i`, `j` both among the element's nodes) are
/// disjoint; no entry is written by two threads.
#[derive(Clone, Copy)]
struct SharedPairs(*mut PairValues);
unsafe impl Send for SharedPairs {}
unsafe impl Sync for SharedPairs {}

/// Assembles `K` and `M_s` for all volume elements of `mesh`.
///
/// Errors if a material names an unknown group, or if any element has a
/// non-positive Jacobian determinant at a quadrature point (the error lists the
/// first offending gmsh element tags).
pub fn assemble(mesh: &Mesh, materials: &MaterialAssignment) -> Result<Assembly, FemError> {
    let (table, element_material) = materials.resolve(mesh)?;
    let pattern = NodePattern::of_mesh(mesh);
    let colouring = colour_elements(mesh, RUN);
    let refs: Vec<ElementRule> = mesh
        .blocks
        .iter()
        .map(|b| ElementRule::new(b.kind))
        .collect();
    // Zeroed by writes, in parallel: the scatter adds into fresh memory, and
    // `vec![…; n]` would leave its pages to be mapped on the first read (the
    // shared zero page) and copied on the first write, two faults and a TLB
    // shootdown per page.
    let mut pairs: Vec<PairValues> = Vec::with_capacity(pattern.nnz());
    pairs.par_extend(rayon::iter::repeat_n([0.0; 10], pattern.nnz()));
    let mut volumes: Vec<Vec<f64>> = mesh.blocks.iter().map(|b| vec![0.0; b.len()]).collect();
    let mut inverted: Vec<(u32, u32)> = Vec::new();
    let shared = SharedPairs(pairs.as_mut_ptr());
    for colour in &colouring.colours {
        let results: Vec<Vec<(u32, Option<f64>)>> = colour
            .par_iter()
            .map_init(Scratch::default, |s, &(bi, first, end)| {
                let block = &mesh.blocks[bi as usize];
                let r = &refs[bi as usize];
                colouring.order[bi as usize][first as usize..end as usize]
                    .iter()
                    .map(|&e| {
                        let nodes = block.element(e as usize);
                        s.coords.clear();
                        s.coords.extend(nodes.iter().map(|&a| mesh.nodes[a]));
                        let mat = &table[element_material[bi as usize][e as usize] as usize];
                        let volume = element_matrices(r, mat, s);
                        if volume.is_some() {
                            scatter(&pattern, nodes, s, shared);
                        }
                        (e, volume)
                    })
                    .collect()
            })
            .collect();
        for (&(bi, _, _), run) in colour.iter().zip(results) {
            for (e, volume) in run {
                match volume {
                    Some(v) => volumes[bi as usize][e as usize] = v,
                    None => inverted.push((bi, e)),
                }
            }
        }
    }
    if !inverted.is_empty() {
        return Err(FemError::inverted(mesh, inverted));
    }
    let (k_val, ms_val) = split_pairs(&pattern, &pairs);
    drop(pairs);
    let stiffness = SparseColMat::new(pattern.vector_symbolic(), k_val);
    let scalar_mass = SparseColMat::new(pattern.scalar_symbolic(), ms_val);
    Ok(Assembly {
        pattern,
        stiffness,
        scalar_mass,
        element_volumes: volumes,
        materials: table,
        element_materials: element_material,
    })
}

/// Adds one element's matrices into the pair values.
///
/// The element's nodes are visited in increasing order, so that the rows of
/// each of its columns are found by one forward walk through the column
/// (sorted rows) instead of a binary search per node pair.
fn scatter(pattern: &NodePattern, nodes: &[usize], s: &Scratch, shared: SharedPairs) {
    let nn = nodes.len();
    let mut by_node = [0usize; MAX_NODES];
    let by_node = &mut by_node[..nn];
    for (k, a) in by_node.iter_mut().enumerate() {
        *a = k;
    }
    by_node.sort_unstable_by_key(|&a| (nodes[a], a));
    for (b, &j) in nodes.iter().enumerate() {
        let lo = pattern.col_ptr[j];
        let rows = pattern.rows(j);
        let mut k = 0;
        for &a in by_node.iter() {
            let i = nodes[a];
            // Every node pair of an element is in the pattern, so the walk
            // stops inside the column.
            while rows[k] < i {
                k += 1;
            }
            debug_assert_eq!(rows[k], i);
            // SAFETY: see `SharedPairs`; `lo + k < nnz` because `rows[k]`
            // is an entry of column `j`.
            let v = unsafe { &mut *shared.0.add(lo + k) };
            let kb = &s.ke[a * nn + b];
            for (x, y) in v.iter_mut().zip(kb) {
                *x += y;
            }
            v[9] += s.me[a * nn + b];
        }
    }
}

/// The value arrays of `K` (vector pattern, column-major) and `M_s` (node
/// pattern) from the assembled pair values.
fn split_pairs(pattern: &NodePattern, pairs: &[PairValues]) -> (Vec<f64>, Vec<f64>) {
    let mut k = vec![0.0; 9 * pairs.len()];
    pattern.par_columns(9, &mut k, |j, out| {
        let column = &pairs[pattern.col_ptr[j]..pattern.col_ptr[j + 1]];
        for (c, part) in out.chunks_exact_mut(3 * column.len()).enumerate() {
            for (v, x) in column.iter().zip(part.chunks_exact_mut(3)) {
                x.copy_from_slice(&[v[c], v[3 + c], v[6 + c]]);
            }
        }
    });
    let mut ms = vec![0.0; pairs.len()];
    pattern.par_columns(1, &mut ms, |j, out| {
        let column = &pairs[pattern.col_ptr[j]..pattern.col_ptr[j + 1]];
        for (v, x) in column.iter().zip(out) {
            *x = v[9];
        }
    });
    (k, ms)
}
