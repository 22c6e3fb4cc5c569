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
//! element's default quadrature rule ([`quadrature::default_stiffness_degree`],
//! [`quadrature::default_mass_degree`]), exact for undistorted elements.
//!
//! Elements are coloured so that no two elements of one colour share a node;
//! the colours are assembled one after the other, the elements of a colour in
//! parallel, each writing its own disjoint entries. The summation order of
//! every entry is therefore fixed: the result does not depend on the number of
//! threads.

use super::element;
use super::material::{Material, MaterialAssignment};
use super::pattern::{colour_elements, NodePattern};
use super::quadrature;
use super::FemError;
use crate::mesh::{ElementKind, Mesh};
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
        let symbolic = self.pattern.kron_identity_symbolic();
        let ms = self.scalar_mass.val();
        let mut val = Vec::with_capacity(3 * ms.len());
        for j in 0..self.pattern.n {
            let col = &ms[self.pattern.col_ptr[j]..self.pattern.col_ptr[j + 1]];
            for _c in 0..3 {
                val.extend_from_slice(col);
            }
        }
        SparseColMat::new(symbolic, val)
    }
}

/// Reference-element data of one block: shape values and gradients at the
/// quadrature points, computed once.
struct Reference {
    nodes: usize,
    weights: Vec<f64>,
    /// `N_a(ξ_q)`, `q`-major: `n[q * nodes + a]`.
    n: Vec<f64>,
    /// `∂N_a/∂ξ(ξ_q)`, `q`-major.
    dn: Vec<[f64; 3]>,
}

impl Reference {
    fn new(kind: ElementKind) -> Self {
        let degree = quadrature::default_stiffness_degree(kind).max(quadrature::default_mass_degree(kind));
        let rule = quadrature::rule(kind, degree);
        let nodes = kind.node_count();
        let nq = rule.weights.len();
        let mut n = vec![0.0; nq * nodes];
        let mut dn = vec![[0.0; 3]; nq * nodes];
        for (q, xi) in rule.points.iter().enumerate() {
            element::shape(kind, *xi, &mut n[q * nodes..(q + 1) * nodes], &mut dn[q * nodes..(q + 1) * nodes]);
        }
        Reference { nodes, weights: rule.weights.to_vec(), n, dn }
    }
}

/// Per-thread work space of the element kernel.
#[derive(Default)]
struct Scratch {
    coords: Vec<[f64; 3]>,
    grad: Vec<[f64; 3]>,
    /// `K_ab` blocks, row-major 3 × 3, `ke[a * nodes + b]`.
    ke: Vec<[f64; 9]>,
    me: Vec<f64>,
}

/// Element stiffness and scalar mass; `None` if the Jacobian determinant is
/// not positive at some quadrature point. Returns the element volume.
fn element_matrices(r: &Reference, mat: &Material, s: &mut Scratch) -> Option<f64> {
    let nn = r.nodes;
    let (lambda, mu) = mat.lame();
    s.grad.resize(nn, [0.0; 3]);
    s.ke.clear();
    s.ke.resize(nn * nn, [0.0; 9]);
    s.me.clear();
    s.me.resize(nn * nn, 0.0);
    let mut volume = 0.0;
    for (q, &w) in r.weights.iter().enumerate() {
        let dn = &r.dn[q * nn..(q + 1) * nn];
        let jac = element::jacobian(dn, &s.coords);
        let (inv, det) = element::inverse_and_det(jac);
        if !(det > 0.0) {
            return None;
        }
        let wd = w * det;
        volume += wd;
        // ∇N_a = J⁻ᵀ ∂N_a/∂ξ
        for (g, d) in s.grad.iter_mut().zip(dn) {
            for i in 0..3 {
                g[i] = d[0] * inv[0][i] + d[1] * inv[1][i] + d[2] * inv[2][i];
            }
        }
        let nq = &r.n[q * nn..(q + 1) * nn];
        let (lw, mw, rw) = (lambda * wd, mu * wd, mat.density * wd);
        for a in 0..nn {
            let ga = s.grad[a];
            for b in a..nn {
                let gb = s.grad[b];
                let dot = mw * (ga[0] * gb[0] + ga[1] * gb[1] + ga[2] * gb[2]);
                let k = &mut s.ke[a * nn + b];
                for i in 0..3 {
                    for j in 0..3 {
                        k[3 * i + j] += lw * ga[i] * gb[j] + mw * ga[j] * gb[i];
                    }
                    k[4 * i] += dot;
                }
                s.me[a * nn + b] += rw * nq[a] * nq[b];
            }
        }
    }
    // Mirror the upper node-block triangle: K_ba = K_abᵀ, M_ba = M_ab.
    for a in 0..nn {
        for b in 0..a {
            let k = s.ke[b * nn + a];
            s.ke[a * nn + b] = [k[0], k[3], k[6], k[1], k[4], k[7], k[2], k[5], k[8]];
            s.me[a * nn + b] = s.me[b * nn + a];
        }
    }
    Some(volume)
}

/// Shared mutable access to the value arrays for the elements of one colour.
///
/// Safety argument: elements of one colour share no node, so the sets of
/// entries `(i, j)` they write (`i`, `j` both among the element's nodes) are
/// disjoint; no entry is written by two threads.
#[derive(Clone, Copy)]
struct Values {
    k: *mut f64,
    ms: *mut f64,
}
unsafe impl Send for Values {}
unsafe impl Sync for Values {}

/// Assembles `K` and `M_s` for all volume elements of `mesh`.
///
/// Errors if a material names an unknown group, or if any element has a
/// non-positive Jacobian determinant at a quadrature point (the error lists the
/// first offending gmsh element tags).
pub fn assemble(mesh: &Mesh, materials: &MaterialAssignment) -> Result<Assembly, FemError> {
    let (table, element_material) = materials.resolve(mesh)?;
    let pattern = NodePattern::of_mesh(mesh);
    let colours = colour_elements(mesh);
    let refs: Vec<Reference> = mesh.blocks.iter().map(|b| Reference::new(b.kind)).collect();
    let mut k_val = vec![0.0; 9 * pattern.nnz()];
    let mut ms_val = vec![0.0; pattern.nnz()];
    let mut volumes: Vec<Vec<f64>> = mesh.blocks.iter().map(|b| vec![0.0; b.len()]).collect();
    let mut inverted: Vec<(u32, u32)> = Vec::new();
    let values = Values { k: k_val.as_mut_ptr(), ms: ms_val.as_mut_ptr() };
    for colour in &colours {
        let results: Vec<Option<f64>> = colour
            .par_iter()
            .map_init(Scratch::default, |s, &(bi, e)| {
                let (bi, e) = (bi as usize, e as usize);
                let block = &mesh.blocks[bi];
                let nodes = block.element(e);
                s.coords.clear();
                s.coords.extend(nodes.iter().map(|&a| mesh.nodes[a]));
                let mat = &table[element_material[bi][e] as usize];
                let volume = element_matrices(&refs[bi], mat, s)?;
                scatter(&pattern, nodes, s, values);
                Some(volume)
            })
            .collect();
        for (&(bi, e), r) in colour.iter().zip(results) {
            match r {
                Some(v) => volumes[bi as usize][e as usize] = v,
                None => inverted.push((bi, e)),
            }
        }
    }
    if !inverted.is_empty() {
        inverted.sort_unstable();
        let tags = inverted.iter().take(10).map(|&(b, e)| mesh.blocks[b as usize].tags[e as usize]).collect();
        return Err(FemError::InvertedElements { path: mesh.path.clone(), count: inverted.len(), tags });
    }
    let stiffness = SparseColMat::new(pattern.vector_symbolic(), k_val);
    let scalar_mass = SparseColMat::new(pattern.scalar_symbolic(), ms_val);
    Ok(Assembly { pattern, stiffness, scalar_mass, element_volumes: volumes })
}

/// Adds one element's matrices into the global value arrays.
fn scatter(pattern: &NodePattern, nodes: &[usize], s: &Scratch, values: Values) {
    let nn = nodes.len();
    for (b, &j) in nodes.iter().enumerate() {
        for (a, &i) in nodes.iter().enumerate() {
            let p = pattern.position(i, j).expect("element node pairs are in the pattern");
            let kb = &s.ke[a * nn + b];
            // SAFETY: see `Values`; `p` and the vector positions are in bounds
            // because `(i, j)` is in the pattern the arrays were sized for.
            unsafe {
                *values.ms.add(p) += s.me[a * nn + b];
                for c in 0..3 {
                    let base = pattern.vector_position(p, j, 0, c);
                    for r in 0..3 {
                        *values.k.add(base + r) += kb[3 * r + c];
                    }
                }
            }
        }
    }
}
