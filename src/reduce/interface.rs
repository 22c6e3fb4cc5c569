//! Interfaces: a physical group represented by a 6-DOF master node.
//!
//! Master DOFs are extra generalised coordinates (index `3n + 6k + d` of the
//! extended DOF vector `y`), **in body axes**: `d = 0..3` translations along
//! x̄, ȳ, z̄, `d = 3..6` small rotations about them. With `A` the body axes
//! (rows) and `r_s = x_s − x_m` (mesh frame):
//!
//! * **RBE2** (rigid spider): every slave node moves rigidly with the master,
//!   `u_s = Aᵀ t̄ + Aᵀ θ̄ × r_s = Aᵀ t̄ − [r_s]× Aᵀ θ̄`. The slave DOFs are
//!   eliminated.
//! * **RBE3** (weighted average, Nastran's interpolation element): the master
//!   motion is the weighted least-squares rigid fit of the group's
//!   translations, `q_m = N⁻¹ Σ_i w_i H_iᵀ u_i` with `H_i = [I, −[r_i]×]`
//!   and `N = Σ_i w_i H_iᵀ H_i` (mesh axes; then rotated: `q̄_m = diag(A, A)
//!   q_m`). The weights are tributary areas (lengths) ([`super::facets`]).
//!   The group stays deformable: only these six equations link it to the
//!   master. As Nastran's `UM` option does, six *group* DOFs are made
//!   dependent so that the master DOFs are independent coordinates (needed
//!   to clamp them and for Craig–Bampton): they are chosen by complete
//!   pivoting on the 6 × (group DOFs) coefficient matrix, which keeps the
//!   6 × 6 block to invert well conditioned.
//!
//! The master node is the tributary-weighted centroid of the group unless
//! given. A group of fewer than three nodes, or whose (weighted) nodes are
//! collinear, is rejected: the master rotation about that line would be
//! undetermined. The test is the weighted polar inertia about the centroid,
//! `J = Σ w_i (|r_i|² I − r_i r_iᵀ)`: its smallest eigenvalue must exceed
//! `1e-9` times its largest.

use super::facets::{tributary, WeightKind};
use super::spec::InterfaceSpec;
use super::{Coupling, ReduceError};
use crate::mesh::Mesh;
use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3};

/// Geometry of one interface.
#[derive(Clone, Debug)]
pub struct InterfaceGeometry {
    /// Physical group name.
    pub name: String,
    /// RBE2 or RBE3.
    pub coupling: Coupling,
    /// Dimension of the physical group.
    pub group_dim: u8,
    /// Node indices of the group (sorted).
    pub nodes: Vec<usize>,
    /// Tributary weight of each node.
    pub weights: Vec<f64>,
    /// How the weights were obtained.
    pub weight_kind: WeightKind,
    /// Master node position, mesh frame [m].
    pub master: [f64; 3],
}

/// Builds the geometry of every interface; errors on unknown groups,
/// duplicates and collinear groups.
pub fn geometry(
    mesh: &Mesh,
    specs: &[InterfaceSpec],
) -> Result<Vec<InterfaceGeometry>, ReduceError> {
    let mut out: Vec<InterfaceGeometry> = Vec::with_capacity(specs.len());
    for spec in specs {
        if out.iter().any(|g| g.name == spec.name) {
            return Err(ReduceError::Invalid(format!(
                "interface '{}' is given twice",
                spec.name
            )));
        }
        let group = mesh
            .groups
            .iter()
            .find(|g| g.name == spec.name && g.dim <= 2)
            .ok_or_else(|| ReduceError::UnknownName {
                what: "interface group (a surface, curve or point physical group)".into(),
                name: spec.name.clone(),
                valid: lower_dim_groups(mesh),
            })?;
        if group.nodes.is_empty() {
            return Err(ReduceError::Interface {
                name: spec.name.clone(),
                message: "the physical group has no nodes".into(),
            });
        }
        let trib = tributary(mesh, group);
        let total: f64 = trib.weights.iter().sum();
        let master = match spec.master {
            Some(p) => {
                if !p.iter().all(|v| v.is_finite()) {
                    return Err(ReduceError::Interface {
                        name: spec.name.clone(),
                        message: format!("master position {p:?} is not finite"),
                    });
                }
                p
            }
            None => {
                let mut c = [0.0; 3];
                for (&a, &w) in group.nodes.iter().zip(&trib.weights) {
                    for k in 0..3 {
                        c[k] += w * mesh.nodes[a][k];
                    }
                }
                c.map(|v| v / total)
            }
        };
        let g = InterfaceGeometry {
            name: spec.name.clone(),
            coupling: spec.coupling,
            group_dim: group.dim,
            nodes: group.nodes.clone(),
            weights: trib.weights,
            weight_kind: trib.kind,
            master,
        };
        check_not_collinear(mesh, &g)?;
        out.push(g);
    }
    Ok(out)
}

/// Names of the physical groups of dimension 0–2, by dimension.
pub fn lower_dim_groups(mesh: &Mesh) -> Vec<String> {
    let label = ["point", "curve", "surface"];
    let mut v = Vec::new();
    for dim in (0..=2u8).rev() {
        for g in mesh.groups.iter().filter(|g| g.dim == dim) {
            v.push(format!("{} ({})", g.name, label[dim as usize]));
        }
    }
    v
}

/// `[r]×`, the cross-product matrix: `[r]× v = r × v`.
pub fn skew(r: [f64; 3]) -> Matrix3<f64> {
    Matrix3::new(0.0, -r[2], r[1], r[2], 0.0, -r[0], -r[1], r[0], 0.0)
}

fn check_not_collinear(mesh: &Mesh, g: &InterfaceGeometry) -> Result<(), ReduceError> {
    let total: f64 = g.weights.iter().sum();
    let mut c = Vector3::zeros();
    for (&a, &w) in g.nodes.iter().zip(&g.weights) {
        c += Vector3::from(mesh.nodes[a]) * w;
    }
    c /= total;
    let mut j = Matrix3::zeros();
    for (&a, &w) in g.nodes.iter().zip(&g.weights) {
        let r = Vector3::from(mesh.nodes[a]) - c;
        j += (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * w;
    }
    let eig = SymmetricEigen::new(j).eigenvalues;
    let (lo, hi) = (eig.min(), eig.max());
    if !(hi > 0.0 && lo > 1e-9 * hi) {
        let count = g.weights.iter().filter(|&&w| w > 0.0).count();
        let message = if count < 3 {
            format!(
                "the group has {count} node(s); an interface needs at least 3 nodes that are not collinear \
                 (a surface group, or a curve group that is not straight), else the master rotations are undetermined"
            )
        } else {
            format!(
                "its {count} nodes are collinear, so the master rotation about that line is undetermined; \
                 use a surface group, or a curve group that is not straight"
            )
        };
        return Err(ReduceError::Interface {
            name: g.name.clone(),
            message,
        });
    }
    Ok(())
}

/// RBE2 rows: for each slave node `s` and component `c`, the expression of
/// `u_s,c` in the master DOFs (`first` = index of the master's first DOF).
pub fn rbe2_rows(
    mesh: &Mesh,
    g: &InterfaceGeometry,
    axes: &[[f64; 3]; 3],
    first: usize,
) -> Vec<(usize, Vec<(usize, f64)>)> {
    let at = Matrix3::from_fn(|r, c| axes[c][r]); // Aᵀ
    let mut rows = Vec::with_capacity(3 * g.nodes.len());
    for &s in &g.nodes {
        let r = [0, 1, 2].map(|k| mesh.nodes[s][k] - g.master[k]);
        let rot = -skew(r) * at;
        for c in 0..3 {
            let mut e = Vec::with_capacity(6);
            for d in 0..3 {
                e.push((first + d, at[(c, d)]));
            }
            for d in 0..3 {
                e.push((first + 3 + d, rot[(c, d)]));
            }
            e.retain(|&(_, v)| v != 0.0);
            rows.push((3 * s + c, e));
        }
    }
    rows
}

/// RBE3: the 6 × 3g matrix `Ḡ` with `q̄_m = Ḡ u_group` (body axes), columns
/// in the order of `g.nodes` × components.
pub fn rbe3_matrix(
    mesh: &Mesh,
    g: &InterfaceGeometry,
    axes: &[[f64; 3]; 3],
) -> Result<Vec<[f64; 6]>, ReduceError> {
    let mut n = Matrix6::<f64>::zeros();
    let mut hs = Vec::with_capacity(g.nodes.len());
    for (&a, &w) in g.nodes.iter().zip(&g.weights) {
        let r = [0, 1, 2].map(|k| mesh.nodes[a][k] - g.master[k]);
        let s = skew(r);
        // H = [I, −S]; Hᵀ H = [[I, −S], [S, −S²]] (Sᵀ = −S)
        let mut hth = Matrix6::zeros();
        hth.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        hth.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-s));
        hth.fixed_view_mut::<3, 3>(3, 0).copy_from(&s);
        hth.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-(s * s)));
        n += hth * w;
        hs.push((s, w));
    }
    let ninv = n.try_inverse().ok_or_else(|| ReduceError::Interface {
        name: g.name.clone(),
        message: "the RBE3 weighting matrix is singular (collinear nodes?)".into(),
    })?;
    let a = Matrix3::from_fn(|r, c| axes[r][c]);
    let mut rot = Matrix6::zeros();
    rot.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
    rot.fixed_view_mut::<3, 3>(3, 3).copy_from(&a);
    let map = rot * ninv;
    let mut cols = Vec::with_capacity(3 * hs.len());
    for (s, w) in hs {
        // Hᵀ = [I; S]; column block = map · [I; S] · w
        for c in 0..3 {
            let mut h = nalgebra::Vector6::zeros();
            h[c] = w;
            for k in 0..3 {
                h[3 + k] = s[(k, c)] * w;
            }
            let col = map * h;
            cols.push([col[0], col[1], col[2], col[3], col[4], col[5]]);
        }
    }
    Ok(cols)
}
