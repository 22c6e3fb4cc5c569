//! Cauchy stresses of displacement fields at the quadrature points.
//!
//! For isotropic linear elasticity with Lamé parameters `λ, μ` the stress of a
//! displacement field `u` is
//!
//! ```text
//! σ = λ tr(ε) I + 2 μ ε,    ε = ½ (∇u + ∇uᵀ),    ∇u_ij = ∂u_i/∂x_j = Σ_a u_a,i ∂N_a/∂x_j,
//! ```
//!
//! (TR05's linear elastic constitutive law: the stress behind the strain energy
//! `½ ∫ σ : ε dV = ½ uᵀ K u` of [`super::assembly`]), evaluated at the points of
//! the element rule ([`ElementRule`]: the same points and shape-function
//! gradients as the assembly of `K`). Gradients and stresses are in mesh axes;
//! tension is positive.
//!
//! Stresses are stored as 6-vectors in **Voigt order
//! `xx, yy, zz, yz, xz, xy`** ([`VOIGT`]): tensor components, no factor 2 on
//! the shear terms.
//!
//! Displacement fields are the columns of a `3n × c` matrix with node-major
//! DOFs (row `3 i + k` is component `k` of node `i`); all `c` fields are
//! evaluated in one pass over the elements ([`quadrature_stresses`]), or per
//! element with [`element_stresses`].

use super::assembly::Assembly;
use super::error::FemError;
use super::material::Material;
use super::reference::ElementRule;
use crate::mesh::{ElementKind, Mesh};
use faer::MatRef;
use rayon::prelude::*;

/// The tensor index pairs `(i, j)` of the six Voigt components, in storage
/// order: `xx, yy, zz, yz, xz, xy`.
pub const VOIGT: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// `σ = λ tr(ε) I + 2 μ ε` with `ε = ½ (∇u + ∇uᵀ)` from the displacement
/// gradient `grad[i][j] = ∂u_i/∂x_j`, in [`VOIGT`] order.
#[inline]
pub fn cauchy_stress(lambda: f64, mu: f64, grad: &[[f64; 3]; 3]) -> [f64; 6] {
    let p = lambda * (grad[0][0] + grad[1][1] + grad[2][2]);
    [
        p + 2.0 * mu * grad[0][0],
        p + 2.0 * mu * grad[1][1],
        p + 2.0 * mu * grad[2][2],
        mu * (grad[1][2] + grad[2][1]),
        mu * (grad[0][2] + grad[2][0]),
        mu * (grad[0][1] + grad[1][0]),
    ]
}

/// Several nodal fields side by side, node-row-major: `width` values per DOF
/// row, `data[(3 i + k) * width + j]` = component `k` at node `i` of field `j`
/// (the fields of several matrices follow each other).
pub(crate) struct NodeRows {
    pub width: usize,
    pub data: Vec<f64>,
}

impl NodeRows {
    /// The columns of `mats` (all with the same number of rows), transposed
    /// in parallel.
    pub fn new(mats: &[MatRef<'_, f64>]) -> Self {
        let width: usize = mats.iter().map(|m| m.ncols()).sum();
        let rows = mats.first().map_or(0, |m| m.nrows());
        let mut data = vec![0.0; rows * width];
        const ROWS: usize = 512;
        if width > 0 {
            data.par_chunks_mut(ROWS * width)
                .enumerate()
                .for_each(|(chunk, out)| {
                    let r0 = chunk * ROWS;
                    let mut offset = 0;
                    for m in mats {
                        for j in 0..m.ncols() {
                            for (r, row) in out.chunks_exact_mut(width).enumerate() {
                                row[offset + j] = m[(r0 + r, j)];
                            }
                        }
                        offset += m.ncols();
                    }
                });
        }
        NodeRows { width, data }
    }

    /// Copies the rows of the element's `nodes` into `out`
    /// (`out[(3 a + k) * width + j]` for local node `a`).
    pub fn gather(&self, nodes: &[usize], out: &mut Vec<f64>) {
        let w3 = 3 * self.width;
        out.clear();
        for &i in nodes {
            out.extend_from_slice(&self.data[i * w3..(i + 1) * w3]);
        }
    }
}

/// Mesh-axes gradients of `width` nodal fields at one point:
/// `out[(3 α + k) * width + j] = ∂(field j, component k)/∂x_α
/// = Σ_a ∂N_a/∂x_α values[(3 a + k) * width + j]`.
///
/// `grad_n` holds `∇N_a` of the element's nodes, `values` the gathered rows
/// ([`NodeRows::gather`]); `out` gets `9 width` entries.
pub(crate) fn field_gradients(grad_n: &[[f64; 3]], values: &[f64], width: usize, out: &mut [f64]) {
    let w3 = 3 * width;
    if w3 == 0 {
        return;
    }
    let out = &mut out[..3 * w3];
    out.fill(0.0);
    for (g, v) in grad_n.iter().zip(values.chunks_exact(w3)) {
        for (alpha, o) in out.chunks_exact_mut(w3).enumerate() {
            let ga = g[alpha];
            for (x, y) in o.iter_mut().zip(v) {
                *x += ga * y;
            }
        }
    }
}

/// The gradient `∂u_k/∂x_α` of field `j` from [`field_gradients`]' output.
#[inline]
pub(crate) fn gradient_of(fg: &[f64], width: usize, j: usize) -> [[f64; 3]; 3] {
    let mut g = [[0.0; 3]; 3];
    for (k, row) in g.iter_mut().enumerate() {
        for (alpha, x) in row.iter_mut().enumerate() {
            *x = fg[(3 * alpha + k) * width + j];
        }
    }
    g
}

/// Checks that `mesh` is the mesh `assembly` was made of (node and element
/// counts) and that `field` has its `3n` rows.
pub(crate) fn check_inputs(
    mesh: &Mesh,
    assembly: &Assembly,
    what: &str,
    field: MatRef<'_, f64>,
) -> Result<(), FemError> {
    let mismatch = |what: &str, expected: String, got: String| FemError::DimensionMismatch {
        path: mesh.path.clone(),
        what: what.to_string(),
        expected,
        got,
    };
    let n = mesh.nodes.len();
    if assembly.pattern.n != n {
        return Err(mismatch(
            "the assembly",
            format!("{n} nodes (those of the mesh)"),
            format!("{} nodes", assembly.pattern.n),
        ));
    }
    let blocks: Vec<usize> = mesh.blocks.iter().map(|b| b.len()).collect();
    let assigned: Vec<usize> = assembly.element_materials.iter().map(Vec::len).collect();
    if blocks != assigned {
        return Err(mismatch(
            "the assembly's element materials",
            format!("element counts {blocks:?} per block (those of the mesh)"),
            format!("{assigned:?}"),
        ));
    }
    if let Some(&bad) = assembly
        .element_materials
        .iter()
        .flatten()
        .find(|&&i| i as usize >= assembly.materials.len())
    {
        return Err(mismatch(
            "the assembly's element materials",
            format!("indices below {}", assembly.materials.len()),
            format!("index {bad}"),
        ));
    }
    if field.nrows() != 3 * n {
        return Err(mismatch(
            what,
            format!("3n = {} rows (node-major DOFs of the mesh)", 3 * n),
            format!("{} rows", field.nrows()),
        ));
    }
    Ok(())
}

/// Stresses of `fields` displacement fields at every point of `rule` in one
/// element: `out[q * fields + j]` is field `j`'s stress at point `q`
/// ([`VOIGT`] order). `coords` are the element's node coordinates, `values`
/// its nodal values (`values[(3 a + k) * fields + j]`, local node `a`,
/// component `k`), `out` has `rule.len() * fields` entries. Returns the
/// weights `w_q det J_q` in `weights`, or `None` if `det J ≤ 0` at some point.
pub fn element_stresses(
    rule: &ElementRule,
    coords: &[[f64; 3]],
    material: &Material,
    values: &[f64],
    fields: usize,
    out: &mut [[f64; 6]],
    weights: &mut [f64],
) -> Option<()> {
    let (lambda, mu) = material.lame();
    let mut grad = [[0.0; 3]; super::element::MAX_NODES];
    let mut fg = vec![0.0; 9 * fields];
    for q in 0..rule.len() {
        weights[q] = rule.gradients(q, coords, &mut grad)?;
        field_gradients(&grad[..rule.nodes], values, fields, &mut fg);
        for (j, s) in out[q * fields..(q + 1) * fields].iter_mut().enumerate() {
            *s = cauchy_stress(lambda, mu, &gradient_of(&fg, fields, j));
        }
    }
    Some(())
}

/// The stresses of one mesh block's elements.
#[derive(Clone, Debug)]
pub struct BlockStresses {
    /// The element kind (its rule: [`ElementRule::new`]).
    pub kind: ElementKind,
    /// Quadrature points per element.
    pub points: usize,
    /// Mesh coordinates of point `q` of element `e`: `positions[e * points + q]`.
    pub positions: Vec<[f64; 3]>,
    /// Integration weights `w_q det J_q` (summing to the element volume), same index.
    pub weights: Vec<f64>,
    /// Stress of field `j`: `stresses[(e * points + q) * fields + j]` ([`VOIGT`] order).
    pub stresses: Vec<[f64; 6]>,
}

/// Stresses of `fields` displacement fields at the quadrature points of every
/// element, per mesh block.
#[derive(Clone, Debug)]
pub struct QuadratureStresses {
    /// Number of fields.
    pub fields: usize,
    /// Per mesh block, in mesh order.
    pub blocks: Vec<BlockStresses>,
}

impl QuadratureStresses {
    /// Stress of field `j` at point `q` of element `e` of block `b`.
    pub fn get(&self, b: usize, e: usize, q: usize, j: usize) -> [f64; 6] {
        let blk = &self.blocks[b];
        blk.stresses[(e * blk.points + q) * self.fields + j]
    }
}

/// The stresses of the displacement fields `displacements` (`3n × c`,
/// node-major, mesh axes) at the quadrature points of all elements, with each
/// element's material from `assembly`. Parallel over elements (each element's
/// values are computed alone: the result does not depend on the thread count).
///
/// Errors if `assembly` was not made of `mesh`, if `displacements` does not
/// have `3n` rows, or on an element with `det J ≤ 0`.
pub fn quadrature_stresses(
    mesh: &Mesh,
    assembly: &Assembly,
    displacements: MatRef<'_, f64>,
) -> Result<QuadratureStresses, FemError> {
    check_inputs(mesh, assembly, "displacements", displacements)?;
    let c = displacements.ncols();
    let rows = NodeRows::new(&[displacements]);
    let mut blocks = Vec::with_capacity(mesh.blocks.len());
    let mut inverted = Vec::new();
    for (bi, block) in mesh.blocks.iter().enumerate() {
        let rule = ElementRule::new(block.kind);
        let nq = rule.len();
        // One chunk of stresses per element even without fields (truncated below).
        let per_element = nq * c.max(1);
        let mut out = BlockStresses {
            kind: block.kind,
            points: nq,
            positions: vec![[0.0; 3]; block.len() * nq],
            weights: vec![0.0; block.len() * nq],
            stresses: vec![[0.0; 6]; block.len() * per_element],
        };
        let bad: Vec<u32> = out
            .positions
            .par_chunks_mut(nq)
            .zip(out.weights.par_chunks_mut(nq))
            .zip(out.stresses.par_chunks_mut(per_element))
            .enumerate()
            .filter_map(|(e, ((pos, w), s))| {
                let nodes = block.element(e);
                let coords: Vec<[f64; 3]> = nodes.iter().map(|&a| mesh.nodes[a]).collect();
                let mut values = Vec::new();
                rows.gather(nodes, &mut values);
                for (q, p) in pos.iter_mut().enumerate() {
                    *p = rule.position(q, &coords);
                }
                let material = &assembly.materials[assembly.element_materials[bi][e] as usize];
                element_stresses(&rule, &coords, material, &values, c, s, w)
                    .is_none()
                    .then_some(e as u32)
            })
            .collect();
        inverted.extend(bad.into_iter().map(|e| (bi as u32, e)));
        out.stresses.truncate(block.len() * nq * c);
        blocks.push(out);
    }
    if !inverted.is_empty() {
        return Err(FemError::inverted(mesh, inverted));
    }
    Ok(QuadratureStresses { fields: c, blocks })
}
