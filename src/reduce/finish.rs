//! From a basis in retained coordinates to the [`ReducedBasis`]: expansion
//! to the mesh nodes, body-frame components, reduced matrices, interface
//! shapes and the mean-axis check.
//!
//! * `Φ = T Φ_z`, each node's block rotated to body axes, `ū = A u`
//!   (`A` = [`BodyFrame::axes`]); nodes `x̄ = A (x − origin)`.
//! * Signs: each column is flipped so that its largest-magnitude nodal
//!   component (body axes) is positive; components within a relative
//!   [`SIGN_TIE`] of the largest count as ties, and the first in DOF order
//!   wins (symmetric parts have ± extremes equal up to rounding).
//!   Constraint modes keep the sign of their unit master DOF.
//! * `K_ff = Φ_zᵀ K_z Φ_z = Φᵀ K Φ`, `M_ff = Φ_zᵀ M_z Φ_z` come with the
//!   basis (sign flips applied).
//! * Interface shapes: the master rows of `T Φ_z` — already in body axes.
//!   For RBE2 they are the group's rigid motion, for RBE3 its weighted
//!   least-squares rigid fit, for every kind of basis.

use super::basis::{Basis, Interface, ModeKind, ReducedBasis};
use super::model::ConstrainedModel;
use super::report::MeanAxisCheck;
use super::sparse::spmm;
use crate::mesh::Mesh;
use faer::Mat;

/// Relative tolerance of the sign convention's tie-break.
pub const SIGN_TIE: f64 = 1e-6;

/// Assembles the reduced basis; returns it with the mean-axis check of its
/// nodal shapes.
pub(crate) fn finish(
    mesh: &Mesh,
    assembly_ms: faer::sparse::SparseColMatRef<'_, usize, f64>,
    model: &ConstrainedModel,
    basis: Basis,
) -> (ReducedBasis, MeanAxisCheck) {
    let Basis {
        vectors,
        info,
        mut stiffness,
        mut mass,
    } = basis;
    let (nodal_mesh, master) = model.expand(vectors.as_ref());
    let n = model.nodes;
    let m = vectors.ncols();
    let a = model.frame.axes;
    let mut modes = Mat::<f64>::zeros(3 * n, m);
    for j in 0..m {
        for node in 0..n {
            let u = [0, 1, 2].map(|c| nodal_mesh[(3 * node + c, j)]);
            for k in 0..3 {
                modes[(3 * node + k, j)] = a[k][0] * u[0] + a[k][1] * u[1] + a[k][2] * u[2];
            }
        }
    }
    let mut master = master;
    for j in 0..m {
        if matches!(info[j].kind, ModeKind::Constraint { .. }) {
            continue; // the sign is that of the unit master DOF
        }
        let big = (0..3 * n).map(|i| modes[(i, j)].abs()).fold(0.0, f64::max);
        let at = (0..3 * n)
            .find(|&i| modes[(i, j)].abs() >= (1.0 - SIGN_TIE) * big)
            .unwrap_or(0);
        if modes[(at, j)] < 0.0 {
            for i in 0..3 * n {
                modes[(i, j)] = -modes[(i, j)];
            }
            for i in 0..master.nrows() {
                master[(i, j)] = -master[(i, j)];
            }
            for i in 0..m {
                if i != j {
                    stiffness[(i, j)] = -stiffness[(i, j)];
                    stiffness[(j, i)] = -stiffness[(j, i)];
                    mass[(i, j)] = -mass[(i, j)];
                    mass[(j, i)] = -mass[(j, i)];
                }
            }
        }
    }
    let nodes: Vec<[f64; 3]> = mesh.nodes.iter().map(|&x| model.frame.to_body(x)).collect();
    let interfaces = model
        .interfaces
        .iter()
        .enumerate()
        .map(|(k, g)| Interface {
            name: g.name.clone(),
            coupling: g.coupling,
            position: model.frame.to_body(g.master),
            translation: master.as_ref().subrows(6 * k, 3).to_owned(),
            rotation: master.as_ref().subrows(6 * k + 3, 3).to_owned(),
        })
        .collect();
    let check = mean_axis_check(assembly_ms, &nodes, &modes);
    let basis = ReducedBasis {
        frame: model.frame.clone(),
        nodes,
        node_tags: mesh.node_tags.clone(),
        modes,
        stiffness,
        mass,
        mode_info: info,
        interfaces,
        stiffening: None,
    };
    (basis, check)
}

/// The linearised mean-axis residuals of each column of `modes` (body
/// frame, nodes `x̄` about the body origin):
///
/// ```text
/// ε_t = |∫ρ u dV| / √(m ∫ρ|u|² dV),   ε_r = |∫ρ x̄ × u dV| / √(∫ρ|x̄|² dV ∫ρ|u|² dV),
/// ```
///
/// both ≤ 1 by Cauchy–Schwarz, computed exactly through `M_s` (symmetric,
/// both triangles stored)
/// (`∫ρ x̄ × u dV = Σ_a x̄_a × (M_s U)_a`). Returns the largest over the modes.
pub fn mean_axis_check(
    ms: faer::sparse::SparseColMatRef<'_, usize, f64>,
    nodes: &[[f64; 3]],
    modes: &Mat<f64>,
) -> MeanAxisCheck {
    let n = nodes.len();
    let m = modes.ncols();
    let mut out = MeanAxisCheck::default();
    if m == 0 {
        return out;
    }
    let comps: Vec<Mat<f64>> = (0..3)
        .map(|k| Mat::from_fn(n, m, |a, j| modes[(3 * a + k, j)]))
        .collect();
    let w: Vec<Mat<f64>> = comps.iter().map(|u| spmm(ms, u.as_ref())).collect();
    // M_s [1 x̄ ȳ z̄] in one product.
    let ones_x = Mat::<f64>::from_fn(n, 4, |a, c| if c == 0 { 1.0 } else { nodes[a][c - 1] });
    let mx = spmm(ms, ones_x.as_ref());
    let total_mass: f64 = (0..n).map(|a| mx[(a, 0)]).sum();
    let polar: f64 = (1..4)
        .map(|c| (0..n).map(|a| ones_x[(a, c)] * mx[(a, c)]).sum::<f64>())
        .sum();
    for j in 0..m {
        let mut lin = [0.0; 3];
        let mut ang = [0.0; 3];
        let mut energy = 0.0;
        for a in 0..n {
            let f = [w[0][(a, j)], w[1][(a, j)], w[2][(a, j)]];
            let x = nodes[a];
            for k in 0..3 {
                lin[k] += f[k];
                energy += comps[k][(a, j)] * f[k];
            }
            ang[0] += x[1] * f[2] - x[2] * f[1];
            ang[1] += x[2] * f[0] - x[0] * f[2];
            ang[2] += x[0] * f[1] - x[1] * f[0];
        }
        let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let et = norm(lin) / (total_mass * energy).sqrt();
        let er = norm(ang) / (polar * energy).sqrt();
        out.translation = out.translation.max(et);
        out.rotation = out.rotation.max(er);
    }
    out
}
