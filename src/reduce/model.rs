//! The constrained full model: interfaces and the reference condition
//! applied to `K`, `M` by elimination, `y = T z`.
//!
//! `y` holds the `3n` nodal DOFs (mesh axes) followed by `6` master DOFs per
//! interface (body axes, see [`super::interface`]). Eliminations, in order:
//!
//! 1. **RBE2** slaves: `u_s = Aᵀ t̄ − [r_s]× Aᵀ θ̄` (rigid with the master).
//! 2. **RBE3**: `q̄_m = Ḡ u_group`; six group DOFs `v_d` become dependent,
//!    `v_d = C_d⁻¹ (q̄_m − C_r v_r)`, after substituting DOFs that are already
//!    dependent (so groups may share nodes with other interfaces).
//! 3. **Reference condition** (`B_r` of TR05 eq. 27) on the remaining
//!    independent DOFs: *clamped* removes the master's six DOFs; *three-point*
//!    removes, in body axes, translations x̄ȳz̄ at A, ȳz̄ at B and z̄ at C
//!    (a node point keeps its free translations as [`DofKind::Point`]
//!    coordinates along the body axes); *free* removes nothing.
//!
//! The nodal rows of `T` are TR05 eq. 27's `B_r`: `q_n = q_o + B_r q_f`
//! with `q_f = z`, the deformation coordinates that the interfaces and the
//! reference condition leave (the master rows give the interface shapes).
//!
//! Then `K_z = Tᵀ K T`, `M_z = Tᵀ M T` (`sparse::congruence`);
//! when `T = I` (free reference, no interfaces) `K` and `M` are taken as
//! they are. A
//! master node carries no mass or stiffness of its own: `M = M_s ⊗ I₃` and
//! `K` act on the nodal rows of `T` only.

use super::basis::BodyFrame;
use super::basis::Coupling;
use super::error::ReduceError;
use super::frame;
use super::interface::{self, InterfaceGeometry};
use super::sparse::{congruence, RowMap};
use super::spec::{ReductionConfig, Reference};
use crate::fem::{Assembly, MassProperties};
use crate::mesh::Mesh;
use faer::sparse::SparseColMat;
use faer::{Mat, MatRef};
use std::collections::BTreeMap;

/// What a retained coordinate `z_j` is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DofKind {
    /// Translation of a mesh node along mesh axis `component`.
    Node { node: usize, component: u8 },
    /// DOF `dof` (0–2 translations, 3–5 rotations, body axes) of an interface master.
    Master { interface: usize, dof: u8 },
    /// Translation of a three-point node along body axis `axis`.
    Point { node: usize, axis: u8 },
}

/// The full model with interfaces and the reference condition applied.
#[derive(Clone, Debug)]
pub struct ConstrainedModel {
    /// Body frame of the reference condition.
    pub frame: BodyFrame,
    /// Rigid-body mass properties (mesh frame).
    pub mass_properties: MassProperties,
    /// Interfaces in configuration order.
    pub interfaces: Vec<InterfaceGeometry>,
    /// Meaning of each retained coordinate.
    pub dofs: Vec<DofKind>,
    /// `K_z = Tᵀ K T` (both triangles).
    pub stiffness: SparseColMat<usize, f64>,
    /// `M_z = Tᵀ M T` (both triangles).
    pub mass: SparseColMat<usize, f64>,
    /// Number of mesh nodes.
    pub nodes: usize,
    pub(crate) t_nodal: RowMap,
    pub(crate) t_master: RowMap,
}

use super::interface::Expr;

impl ConstrainedModel {
    /// Builds the constrained model (see the module documentation).
    pub fn build(
        mesh: &Mesh,
        assembly: &Assembly,
        config: &ReductionConfig,
    ) -> Result<Self, ReduceError> {
        let n = mesh.nodes.len();
        if assembly.pattern.n != n {
            return Err(ReduceError::Mismatch {
                mesh: n,
                assembly: assembly.pattern.n,
            });
        }
        let interfaces = interface::geometry(mesh, &config.interfaces)?;
        let mass_properties = MassProperties::from_scalar_mass(&assembly.scalar_mass, &mesh.nodes);
        let points = reference_points(mesh, config, &interfaces)?;
        let frame = match &config.reference {
            Reference::Free => {
                frame::free_frame(mass_properties.center_of_mass, mass_properties.inertia)
            }
            Reference::Clamped { .. } => {
                frame::clamped_frame(interfaces[clamped_interface(&points)].master)
            }
            Reference::ThreePoint { points: names } => {
                let pos: Vec<[f64; 3]> = points
                    .iter()
                    .map(|p| p.position(mesh, &interfaces))
                    .collect();
                frame::three_point_frame(pos[0], pos[1], pos[2], names)?
            }
        };
        let ny = 3 * n + 6 * interfaces.len();
        let mut dependent: Vec<Option<Expr>> = vec![None; ny];
        let mut owner: Vec<Option<usize>> = vec![None; n];
        // 1. RBE2
        for (k, g) in interfaces
            .iter()
            .enumerate()
            .filter(|(_, g)| g.coupling == Coupling::Rbe2)
        {
            for &s in &g.nodes {
                if let Some(o) = owner[s] {
                    return Err(ReduceError::Interface {
                        name: g.name.clone(),
                        message: format!(
                            "node {} also belongs to RBE2 interface '{}'; a node can be rigidly tied to one RBE2 master only",
                            mesh.node_tags[s], interfaces[o].name
                        ),
                    });
                }
                owner[s] = Some(k);
            }
            for (row, e) in interface::rbe2_rows(mesh, g, &frame.axes, 3 * n + 6 * k) {
                dependent[row] = Some(e);
            }
        }
        // Nodes of three-point conditions must stay independent.
        let mut reserved = vec![false; n];
        for p in &points {
            if let PointRef::Node { node, ref name } = *p {
                if let Some(o) = owner[node] {
                    return Err(ReduceError::Reference(format!(
                        "three-point: point group '{name}' (node {}) is a slave of RBE2 interface '{}'; name the interface instead",
                        mesh.node_tags[node], interfaces[o].name
                    )));
                }
                reserved[node] = true;
            }
        }
        // 2. RBE3
        for (k, g) in interfaces
            .iter()
            .enumerate()
            .filter(|(_, g)| g.coupling == Coupling::Rbe3)
        {
            interface::rbe3_eliminate(
                mesh,
                g,
                &frame.axes,
                3 * n + 6 * k,
                &reserved,
                &mut dependent,
            )?;
        }
        // 3. Reference condition: map of each independent y DOF to z.
        let (dofs, indep_map) = number_coordinates(
            n,
            &interfaces,
            &points,
            &frame,
            &dependent,
            &config.reference,
        );
        let nz = dofs.len();
        let mut rows: Vec<Expr> = Vec::with_capacity(ny);
        for y in 0..ny {
            let e = match &dependent[y] {
                None => indep_map[y].clone(),
                Some(expr) => {
                    let mut acc: BTreeMap<usize, f64> = BTreeMap::new();
                    for &(w, c) in expr {
                        for &(z, t) in &indep_map[w] {
                            *acc.entry(z).or_insert(0.0) += c * t;
                        }
                    }
                    acc.into_iter().filter(|&(_, v)| v != 0.0).collect()
                }
            };
            rows.push(e);
        }
        let t_master = RowMap::from_rows(nz, &rows[3 * n..]);
        rows.truncate(3 * n);
        let t_nodal = RowMap::from_rows(nz, &rows);
        drop(rows);
        // K_z and M_z side by side (each is one sequential pass).
        let (stiffness, mass) = if t_nodal.is_identity() {
            // Free body without interfaces: T = I, so K_z = K and M_z = M
            // (the congruence would reproduce them entry by entry).
            rayon::join(|| assembly.stiffness.clone(), || assembly.mass())
        } else {
            rayon::join(
                || congruence(assembly.stiffness.as_ref(), &t_nodal),
                || congruence(assembly.mass().as_ref(), &t_nodal),
            )
        };
        let model = ConstrainedModel {
            frame,
            mass_properties,
            interfaces,
            dofs,
            stiffness,
            mass,
            nodes: n,
            t_nodal,
            t_master,
        };
        model.check_mass(mesh)?;
        Ok(model)
    }

    /// Number of retained coordinates.
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }

    /// Index of master DOF `dof` of interface `interface` among the retained
    /// coordinates (`None` if the reference condition removed it).
    pub fn master_dof(&self, interface: usize, dof: usize) -> Option<usize> {
        self.dofs.iter().position(|&d| {
            d == DofKind::Master {
                interface,
                dof: dof as u8,
            }
        })
    }

    /// Retained coordinates that are interface master DOFs (the
    /// Craig–Bampton boundary), in order.
    pub fn boundary(&self) -> Vec<usize> {
        (0..self.dofs.len())
            .filter(|&j| matches!(self.dofs[j], DofKind::Master { .. }))
            .collect()
    }

    /// Expands retained coordinates: nodal displacements (`3n × m`, mesh
    /// axes) and master DOFs (`6k × m`, body axes).
    pub fn expand(&self, z: MatRef<'_, f64>) -> (Mat<f64>, Mat<f64>) {
        (self.t_nodal.apply(z), self.t_master.apply(z))
    }

    /// The six rigid-body modes in retained coordinates (columns: unit
    /// translations along, then rotations about, the body axes through the
    /// body origin). Only meaningful when no DOF is fixed (free reference).
    pub fn rigid_modes(&self, mesh: &Mesh) -> Mat<f64> {
        let f = &self.frame;
        let a = f.axes;
        Mat::from_fn(self.dofs.len(), 6, |j, r| {
            // body-frame motion v̄ = t̄ + θ̄ × x̄ of the unit mode r
            let motion = |xb: [f64; 3]| -> [f64; 3] {
                if r < 3 {
                    let mut v = [0.0; 3];
                    v[r] = 1.0;
                    v
                } else {
                    let mut th = [0.0; 3];
                    th[r - 3] = 1.0;
                    [
                        th[1] * xb[2] - th[2] * xb[1],
                        th[2] * xb[0] - th[0] * xb[2],
                        th[0] * xb[1] - th[1] * xb[0],
                    ]
                }
            };
            match self.dofs[j] {
                DofKind::Node { node, component } => {
                    let v = motion(f.to_body(mesh.nodes[node]));
                    // mesh component c of Aᵀ v̄
                    let c = component as usize;
                    a[0][c] * v[0] + a[1][c] * v[1] + a[2][c] * v[2]
                }
                DofKind::Point { node, axis } => motion(f.to_body(mesh.nodes[node]))[axis as usize],
                DofKind::Master { interface, dof } => {
                    let d = dof as usize;
                    if d < 3 {
                        motion(f.to_body(self.interfaces[interface].master))[d]
                    } else if r >= 3 && d == r {
                        1.0
                    } else {
                        0.0
                    }
                }
            }
        })
    }

    fn check_mass(&self, mesh: &Mesh) -> Result<(), ReduceError> {
        let m = self.mass.as_ref();
        for j in 0..self.dofs.len() {
            let d: f64 = m
                .row_idx_of_col_raw(j)
                .iter()
                .zip(m.val_of_col(j))
                .filter(|(&i, _)| i == j)
                .map(|(_, &v)| v)
                .sum();
            if !(d > 0.0) {
                let what = match self.dofs[j] {
                    DofKind::Node { node, component } => {
                        format!("node {} component {component}", mesh.node_tags[node])
                    }
                    DofKind::Point { node, axis } => {
                        format!("three-point node {} axis {axis}", mesh.node_tags[node])
                    }
                    DofKind::Master { interface, dof } => format!(
                        "interface '{}' master DOF {dof}",
                        self.interfaces[interface].name
                    ),
                };
                return Err(ReduceError::Numerical(format!(
                    "the constrained mass matrix has no mass on {what}"
                )));
            }
        }
        Ok(())
    }
}

/// A point of the reference condition (clamped: one; three-point: A, B, C).
#[derive(Clone, Debug)]
enum PointRef {
    Interface { index: usize },
    Node { node: usize, name: String },
}

impl PointRef {
    fn position(&self, mesh: &Mesh, interfaces: &[InterfaceGeometry]) -> [f64; 3] {
        match self {
            PointRef::Interface { index } => interfaces[*index].master,
            PointRef::Node { node, .. } => mesh.nodes[*node],
        }
    }
}

/// The interface of a clamped reference (its only point).
fn clamped_interface(points: &[PointRef]) -> usize {
    match points.first() {
        Some(PointRef::Interface { index }) => *index,
        _ => unreachable!("a clamped reference has one interface point"),
    }
}

fn reference_points(
    mesh: &Mesh,
    config: &ReductionConfig,
    interfaces: &[InterfaceGeometry],
) -> Result<Vec<PointRef>, ReduceError> {
    let names: Vec<String> = interfaces.iter().map(|g| g.name.clone()).collect();
    match &config.reference {
        Reference::Free => Ok(vec![]),
        Reference::Clamped { interface } => match names.iter().position(|x| x == interface) {
            Some(index) => Ok(vec![PointRef::Interface { index }]),
            None => Err(ReduceError::UnknownName {
                what: "reference.interface (an interface)".into(),
                name: interface.clone(),
                valid: names,
            }),
        },
        Reference::ThreePoint { points } => {
            let mut out = Vec::new();
            for (k, p) in points.iter().enumerate() {
                if points[..k].contains(p) {
                    return Err(ReduceError::Reference(format!(
                        "three-point: '{p}' is named twice; A, B and C must differ"
                    )));
                }
                if let Some(index) = names.iter().position(|x| x == p) {
                    out.push(PointRef::Interface { index });
                    continue;
                }
                match mesh.groups.iter().find(|g| g.dim == 0 && &g.name == p) {
                    Some(g) if g.nodes.len() == 1 => out.push(PointRef::Node { node: g.nodes[0], name: p.clone() }),
                    Some(g) => {
                        return Err(ReduceError::Reference(format!(
                            "three-point: point group '{p}' has {} nodes of the volume mesh; it must have exactly one",
                            g.nodes.len()
                        )))
                    }
                    None => {
                        let mut valid: Vec<String> = names.iter().map(|x| format!("{x} (interface)")).collect();
                        valid.extend(mesh.groups.iter().filter(|g| g.dim == 0).map(|g| format!("{} (point group)", g.name)));
                        return Err(ReduceError::UnknownName { what: "three-point point".into(), name: p.clone(), valid });
                    }
                }
            }
            Ok(out)
        }
    }
}

/// Numbers the retained coordinates and maps each independent `y` DOF to
/// them (empty rows for fixed DOFs; unused for dependent DOFs).
fn number_coordinates(
    n: usize,
    interfaces: &[InterfaceGeometry],
    points: &[PointRef],
    frame: &BodyFrame,
    dependent: &[Option<Expr>],
    reference: &Reference,
) -> (Vec<DofKind>, Vec<Expr>) {
    let ny = 3 * n + 6 * interfaces.len();
    // Fixed body-axis translations per point (A: 3, B: 2, C: 1).
    let fixed_axes: [&[usize]; 3] = [&[0, 1, 2], &[1, 2], &[2]];
    let mut master_fixed = vec![[false; 6]; interfaces.len()];
    let mut node_free_axes: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    match reference {
        Reference::Free => {}
        Reference::Clamped { .. } => master_fixed[clamped_interface(points)] = [true; 6],
        Reference::ThreePoint { .. } => {
            for (p, fixed) in points.iter().zip(fixed_axes) {
                match p {
                    PointRef::Interface { index } => {
                        for &a in fixed {
                            master_fixed[*index][a] = true;
                        }
                    }
                    PointRef::Node { node, .. } => {
                        node_free_axes
                            .insert(*node, (0..3).filter(|a| !fixed.contains(a)).collect());
                    }
                }
            }
        }
    }
    let mut dofs = Vec::new();
    let mut map: Vec<Expr> = vec![Vec::new(); ny];
    for node in 0..n {
        if let Some(free) = node_free_axes.get(&node) {
            // u = Σ_a Ā_a ū_a over the free body axes a (Ā_a = row a of A)
            for &a in free {
                let z = dofs.len();
                dofs.push(DofKind::Point {
                    node,
                    axis: a as u8,
                });
                for c in 0..3 {
                    let v = frame.axes[a][c];
                    if v != 0.0 {
                        map[3 * node + c].push((z, v));
                    }
                }
            }
            continue;
        }
        for c in 0..3 {
            if dependent[3 * node + c].is_none() {
                map[3 * node + c].push((dofs.len(), 1.0));
                dofs.push(DofKind::Node {
                    node,
                    component: c as u8,
                });
            }
        }
    }
    for (k, fixed) in master_fixed.iter().enumerate() {
        for d in 0..6 {
            if !fixed[d] {
                map[3 * n + 6 * k + d].push((dofs.len(), 1.0));
                dofs.push(DofKind::Master {
                    interface: k,
                    dof: d as u8,
                });
            }
        }
    }
    (dofs, map)
}
