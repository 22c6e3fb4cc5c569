//! The geometric stiffness of stress states, projected on a basis.
//!
//! For a stress field `σ` the geometric stiffness is `K_G(σ) = G(σ) ⊗ I₃`,
//!
//! ```text
//! G(σ)_ab = ∫ ∇N_aᵀ σ ∇N_b dV,
//! ```
//!
//! the same scalar n × n block for each displacement component (TR05's
//! geometric stiffness of the initial stress: the second variation of
//! `½ ∫ σ : (∇uᵀ ∇u) dV`). Projected on a basis `Φ` (`3n × m`) it is
//!
//! ```text
//! K̄_G[a, b] = Φ_aᵀ K_G Φ_b = Σ_e Σ_q w_q det J_q Σ_k g_a,kᵀ σ(x_q) g_b,k,    g_a,k = ∇(Φ_a)_k (x_q),
//! ```
//!
//! with `(Φ_a)_k` the `k`-th displacement component of basis vector `a` as a
//! field. `G` is never assembled: with the symmetric products
//!
//! ```text
//! S_αα[a, b] = Σ_k g_a,k,α g_b,k,α,    S_αβ[a, b] = Σ_k (g_a,k,α g_b,k,β + g_a,k,β g_b,k,α)  (α < β)
//! ```
//!
//! (six components in [`VOIGT`] order, for `a ≤ b` only) each point adds
//! `Σ_s w_q det J_q σ_j,s S_s` to `K̄_G^j`, and a chunk of points is one dense
//! product `(P × 6Q) · (6Q × c)` (`P = m(m+1)/2` pairs, `Q` points, `c` stress
//! states) by faer's `matmul`. The stresses are those of [`super::stress`]
//! (gradients as in the assembly of `K`, on the rule of
//! [`quadrature::geometric_degree`]).
//!
//! Parallel and deterministic: the elements are cut into fixed groups of
//! [`GROUP`] elements (per block), each summed alone in a fixed order and
//! the groups' sums added in group order, so the result does not depend on
//! the number of threads. The result is exactly symmetric (the upper triangle
//! is mirrored).

use super::assembly::Assembly;
use super::error::FemError;
use super::quadrature;
use super::reference::ElementRule;
use super::stress::{cauchy_stress, check_inputs, field_gradients, gradient_of, NodeRows, VOIGT};
use crate::mesh::Mesh;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Elements per parallel work item (fixed: it sets the summation order).
pub const GROUP: usize = 256;
/// Target number of quadrature points per dense product.
const CHUNK_POINTS: usize = 96;

/// The projected geometric stiffness `K̄_G^j = Φᵀ (G(σ_j) ⊗ I₃) Φ` of the
/// stress states `σ_j` of `c` static displacement fields.
///
/// `displacements`: `3n × c` (node-major, mesh axes), the fields whose
/// stresses ([`super::stress`], each element's material from `assembly`) are
/// the `σ_j`. `basis`: `3n × m` (node-major); its components may be in any
/// orthonormal axes common to all nodes (e.g. body axes): `G ⊗ I₃` is
/// invariant under the same rotation of every node's components. Gradients
/// are always taken in mesh axes. Returns `c` symmetric `m × m` matrices.
///
/// Errors if `assembly` was not made of `mesh`, if either matrix does not have
/// `3n` rows, or on an element with `det J ≤ 0`.
pub fn projected_geometric_stiffness(
    mesh: &Mesh,
    assembly: &Assembly,
    displacements: MatRef<'_, f64>,
    basis: MatRef<'_, f64>,
) -> Result<Vec<Mat<f64>>, FemError> {
    check_inputs(mesh, assembly, "displacements", displacements)?;
    check_inputs(mesh, assembly, "basis", basis)?;
    let (c, m) = (displacements.ncols(), basis.ncols());
    if c == 0 || m == 0 {
        return Ok(vec![Mat::zeros(m, m); c]);
    }
    let rows = NodeRows::new(&[displacements, basis]);
    let rules: Vec<ElementRule> = mesh
        .blocks
        .iter()
        .map(|b| ElementRule::with_degree(b.kind, quadrature::geometric_degree(b.kind)))
        .collect();
    let groups: Vec<(usize, usize, usize)> = mesh
        .blocks
        .iter()
        .enumerate()
        .flat_map(|(b, block)| {
            (0..block.len())
                .step_by(GROUP)
                .map(move |lo| (b, lo, (lo + GROUP).min(block.len())))
        })
        .collect();
    let p = m * (m + 1) / 2;
    let job = Job {
        mesh,
        assembly,
        rows: &rows,
        rules: &rules,
        c,
        m,
    };
    let partial: Vec<GroupSum> = groups
        .par_iter()
        .map_init(Scratch::default, |s, &(b, lo, hi)| job.group(s, b, lo, hi))
        .collect();
    let mut total = vec![0.0; p * c];
    let mut inverted = Vec::new();
    for (sum, bad) in partial {
        for (t, x) in total.iter_mut().zip(&sum) {
            *t += x;
        }
        inverted.extend(bad);
    }
    if !inverted.is_empty() {
        return Err(FemError::inverted(mesh, inverted));
    }
    Ok((0..c)
        .map(|j| {
            let t = &total[j * p..(j + 1) * p];
            Mat::from_fn(m, m, |a, b| t[packed(m, a.min(b), a.max(b))])
        })
        .collect())
}

/// Index of the pair `a ≤ b` in the row-wise packed upper triangle of order `m`.
#[inline]
fn packed(m: usize, a: usize, b: usize) -> usize {
    a * m - a * a.saturating_sub(1) / 2 + (b - a)
}

/// A work item's packed sums (`P × c`) and its elements with `det J ≤ 0`.
type GroupSum = (Vec<f64>, Vec<(u32, u32)>);

/// Per-thread work space.
#[derive(Default)]
struct Scratch {
    coords: Vec<[f64; 3]>,
    grad: Vec<[f64; 3]>,
    values: Vec<f64>,
    /// Field gradients at one point ([`field_gradients`]).
    fg: Vec<f64>,
    /// `w det J σ_j,s`, column-major `6Q × c`.
    stress: Vec<f64>,
    /// `S_s[a ≤ b]`, column-major `P × 6Q`.
    products: Vec<f64>,
}

/// The inputs shared by all work items.
struct Job<'a> {
    mesh: &'a Mesh,
    assembly: &'a Assembly,
    rows: &'a NodeRows,
    rules: &'a [ElementRule],
    c: usize,
    m: usize,
}

impl Job<'_> {
    /// The packed sums (`P × c`, column-major) of elements `lo..hi` of block
    /// `b`, and the elements with `det J ≤ 0` (skipped).
    fn group(&self, s: &mut Scratch, b: usize, lo: usize, hi: usize) -> GroupSum {
        let (c, m) = (self.c, self.m);
        let p = m * (m + 1) / 2;
        let rule = &self.rules[b];
        let per_chunk = (CHUNK_POINTS / rule.len()).max(1);
        let qmax = per_chunk * rule.len();
        s.stress.resize(6 * qmax * c, 0.0);
        s.products.resize(p * 6 * qmax, 0.0);
        s.grad.resize(rule.nodes, [0.0; 3]);
        s.fg.resize(9 * self.rows.width, 0.0);
        let mut sum = Mat::<f64>::zeros(p, c);
        let mut inverted = Vec::new();
        for first in (lo..hi).step_by(per_chunk) {
            let mut points = 0;
            for e in first..(first + per_chunk).min(hi) {
                if !self.element(s, b, e, &mut points, qmax) {
                    inverted.push((b as u32, e as u32));
                }
            }
            if points == 0 {
                continue;
            }
            let k = 6 * points;
            let lhs = MatRef::from_column_major_slice(&s.products[..p * k], p, k);
            let rhs = MatRef::from_column_major_slice_with_stride(&s.stress, k, c, 6 * qmax);
            matmul(sum.as_mut(), Accum::Add, lhs, rhs, 1.0, Par::Seq);
        }
        let mut out = vec![0.0; p * c];
        MatMut::from_column_major_slice_mut(&mut out, p, c).copy_from(&sum);
        (out, inverted)
    }

    /// Writes the stress and product columns of element `e` of block `b` from
    /// point column `*points` on (advancing it); false if `det J ≤ 0` at some
    /// point (nothing is then added).
    fn element(
        &self,
        s: &mut Scratch,
        b: usize,
        e: usize,
        points: &mut usize,
        qmax: usize,
    ) -> bool {
        let (c, m, w) = (self.c, self.m, self.rows.width);
        let p = m * (m + 1) / 2;
        let block = &self.mesh.blocks[b];
        let rule = &self.rules[b];
        let nodes = block.element(e);
        s.coords.clear();
        s.coords.extend(nodes.iter().map(|&a| self.mesh.nodes[a]));
        self.rows.gather(nodes, &mut s.values);
        let a = &self.assembly;
        let (lambda, mu) = a.materials[a.element_materials[b][e] as usize].lame();
        let start = *points;
        for q in 0..rule.len() {
            let Some(wd) = rule.gradients(q, &s.coords, &mut s.grad) else {
                *points = start;
                return false;
            };
            field_gradients(&s.grad, &s.values, w, &mut s.fg);
            let col = *points;
            for j in 0..c {
                let sigma = cauchy_stress(lambda, mu, &gradient_of(&s.fg, w, j));
                let out = &mut s.stress[j * 6 * qmax + 6 * col..][..6];
                for (o, x) in out.iter_mut().zip(sigma) {
                    *o = wd * x;
                }
            }
            let products = &mut s.products[6 * col * p..6 * (col + 1) * p];
            mode_products(&s.fg, w, c, m, products);
            *points += 1;
        }
        true
    }
}

/// The six packed products `S_s[a ≤ b]` (module doc) of the mode gradients at
/// one point into `out` (`6 P`, component-major). `fg` holds the field
/// gradients ([`field_gradients`], width `w`), the modes from column `c` on.
fn mode_products(fg: &[f64], w: usize, c: usize, m: usize, out: &mut [f64]) {
    let p = m * (m + 1) / 2;
    // g(k, α) = ∂(Φ_·)_k/∂x_α over the m modes
    let g = |k: usize, alpha: usize| &fg[(3 * alpha + k) * w + c..][..m];
    for (s, o) in out.chunks_exact_mut(p).enumerate() {
        let (al, be) = VOIGT[s];
        let x = [g(0, al), g(1, al), g(2, al)];
        let y = [g(0, be), g(1, be), g(2, be)];
        let mut off = 0;
        for a in 0..m {
            let row = &mut o[off..off + m - a];
            off += m - a;
            let (x0, x1, x2) = (&x[0][a..], &x[1][a..], &x[2][a..]);
            let (u0, u1, u2) = (x0[0], x1[0], x2[0]);
            if al == be {
                for (r, ((p0, p1), p2)) in row.iter_mut().zip(x0.iter().zip(x1).zip(x2)) {
                    *r = u0 * p0 + u1 * p1 + u2 * p2;
                }
            } else {
                let (y0, y1, y2) = (&y[0][a..], &y[1][a..], &y[2][a..]);
                let (v0, v1, v2) = (y0[0], y1[0], y2[0]);
                let xs = x0.iter().zip(x1).zip(x2);
                let ys = y0.iter().zip(y1).zip(y2);
                for (r, (((p0, p1), p2), ((q0, q1), q2))) in row.iter_mut().zip(xs.zip(ys)) {
                    *r = u0 * q0 + v0 * p0 + u1 * q1 + v1 * p1 + u2 * q2 + v2 * p2;
                }
            }
        }
    }
}
