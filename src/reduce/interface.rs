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

use super::basis::Coupling;
use super::error::ReduceError;
use super::facets::{tributary, WeightKind};
use super::spec::InterfaceSpec;
use crate::mesh::Mesh;
use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3};
use std::collections::BTreeMap;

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
    /// Master node position, mesh frame \[m\].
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

/// A linear expression `Σ c_j y_j` of extended DOFs, as `(j, c_j)` sorted by `j`.
pub(crate) type Expr = Vec<(usize, f64)>;

/// Eliminates six DOFs of RBE3 group `g` (step 2 of [`super::model`]):
/// with `q̄_m = Ḡ u_group` ([`rbe3_matrix`]) written over the independent
/// DOFs `v` (DOFs already dependent are substituted), `C v = q̄_m`, six
/// columns `d` are chosen by complete pivoting among the DOFs that are
/// neither dependent nor `reserved` (three-point nodes), and
/// `v_d = C_d⁻¹ (q̄_m − C_r v_r)`; earlier expressions that use a new
/// dependent DOF are rewritten. `first` is the index of the master's first
/// DOF in `y`.
pub(crate) fn rbe3_eliminate(
    mesh: &Mesh,
    g: &InterfaceGeometry,
    axes: &[[f64; 3]; 3],
    first: usize,
    reserved: &[bool],
    dependent: &mut [Option<Expr>],
) -> Result<(), ReduceError> {
    let gbar = rbe3_matrix(mesh, g, axes)?;
    // C v = q̄_m over the independent DOFs v (after substitution).
    let mut c: BTreeMap<usize, [f64; 6]> = BTreeMap::new();
    for (col, (a, comp)) in gbar
        .iter()
        .zip(g.nodes.iter().flat_map(|&a| (0..3).map(move |c| (a, c))))
    {
        let y = 3 * a + comp;
        let terms: Expr = match &dependent[y] {
            Some(e) => e.clone(),
            None => vec![(y, 1.0)],
        };
        for (v, t) in terms {
            let entry = c.entry(v).or_insert([0.0; 6]);
            for r in 0..6 {
                entry[r] += t * col[r];
            }
        }
    }
    let cols: Vec<(usize, [f64; 6])> = c.into_iter().collect();
    let eligible: Vec<usize> = (0..cols.len())
        .filter(|&j| {
            let v = cols[j].0;
            v < reserved.len() * 3 && !reserved[v / 3] && dependent[v].is_none()
        })
        .collect();
    // Complete pivoting on the eligible columns.
    let mut work: Vec<[f64; 6]> = eligible.iter().map(|&j| cols[j].1).collect();
    let scale = work
        .iter()
        .flat_map(|c| c.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let mut row_done = [false; 6];
    let mut chosen: Vec<usize> = Vec::with_capacity(6);
    for _ in 0..6 {
        let mut best = (0.0f64, usize::MAX, usize::MAX);
        for (jj, col) in work.iter().enumerate() {
            if chosen.contains(&jj) {
                continue;
            }
            for r in 0..6 {
                if !row_done[r] && col[r].abs() > best.0 {
                    best = (col[r].abs(), jj, r);
                }
            }
        }
        if !(best.0 > 1e-10 * scale) {
            return Err(ReduceError::Interface {
                name: g.name.clone(),
                message: "too few independent group DOFs to make the RBE3 master independent (group shared with other interfaces or three-point nodes?)".into(),
            });
        }
        let (jj, r) = (best.1, best.2);
        let pivot = work[jj];
        for (kk, col) in work.iter_mut().enumerate() {
            if kk != jj {
                let f = col[r] / pivot[r];
                for q in 0..6 {
                    if !row_done[q] {
                        col[q] -= f * pivot[q];
                    }
                }
                col[r] = 0.0;
            }
        }
        row_done[r] = true;
        chosen.push(jj);
    }
    let d_idx: Vec<usize> = chosen.iter().map(|&jj| eligible[jj]).collect();
    let mut cd = nalgebra::Matrix6::<f64>::zeros();
    for (k, &j) in d_idx.iter().enumerate() {
        for r in 0..6 {
            cd[(r, k)] = cols[j].1[r];
        }
    }
    let cdinv = cd.try_inverse().ok_or_else(|| ReduceError::Interface {
        name: g.name.clone(),
        message: "singular RBE3 pivot block".into(),
    })?;
    // v_d = C_d⁻¹ (q̄_m − Σ_{l ∉ d} c_l v_l)
    let mut new_rows: Vec<(usize, Expr)> = Vec::with_capacity(6);
    for k in 0..6 {
        let mut e: Expr = (0..6).map(|r| (first + r, cdinv[(k, r)])).collect();
        for (j, (v, col)) in cols.iter().enumerate() {
            if d_idx.contains(&j) {
                continue;
            }
            let coef: f64 = (0..6).map(|r| cdinv[(k, r)] * col[r]).sum();
            if coef != 0.0 {
                e.push((*v, -coef));
            }
        }
        e.sort_unstable_by_key(|x| x.0);
        new_rows.push((cols[d_idx[k]].0, e));
    }
    // Substitute the new dependents into earlier expressions.
    let subst: BTreeMap<usize, Expr> = new_rows.iter().cloned().collect();
    for row in dependent.iter_mut().flatten() {
        if row.iter().any(|(v, _)| subst.contains_key(v)) {
            let mut acc: BTreeMap<usize, f64> = BTreeMap::new();
            for &(v, t) in row.iter() {
                match subst.get(&v) {
                    Some(e) => {
                        for &(w, s) in e {
                            *acc.entry(w).or_insert(0.0) += t * s;
                        }
                    }
                    None => *acc.entry(v).or_insert(0.0) += t,
                }
            }
            *row = acc.into_iter().filter(|&(_, x)| x != 0.0).collect();
        }
    }
    for (y, e) in new_rows {
        dependent[y] = Some(e);
    }
    Ok(())
}
