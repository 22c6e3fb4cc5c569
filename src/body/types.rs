//! The reduced FFR body: what a body file holds and what the runtime reads.

use super::damping::Damping;
use crate::fem::MassProperties;
use crate::mesh::ElementKind;
use crate::reduce::ModeInfo;
use faer::{Mat, MatRef};

/// The inertia invariants of DESIGN.md ("Inertia invariants"; TR05 §2.2,
/// §3.4), exact through the scalar consistent mass `M_s`. `x_k` are the
/// undeformed nodal coordinates and `Φ_k` (n × m) the k-th displacement
/// component of the basis, all in the body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Invariants {
    /// `m = 1ᵀ M_s 1` \[kg\].
    pub mass: f64,
    /// `s̄ = ∫ρ ū₀ dV`, `s̄_k = x_kᵀ M_s 1` [kg m].
    pub first_moment: [f64; 3],
    /// `I_kl = ∫ρ x_k x_l dV = x_kᵀ M_s x_l` [kg m²].
    pub second_moment: [[f64; 3]; 3],
    /// `S̄ = ∫ρ S dV` (3 × m), row k = `1ᵀ M_s Φ_k`.
    pub s_bar: Mat<f64>,
    /// `S̄_kl = ∫ρ S_kᵀ S_l dV = Φ_kᵀ M_s Φ_l` (m × m), index `3k + l`.
    pub s_kl: [Mat<f64>; 9],
    /// `Ī_kl = ∫ρ x_k S_l dV = x_kᵀ M_s Φ_l` (1 × m, stored as 3×3 of rows):
    /// `i_kl[3k + l]` has length m.
    pub i_kl: [Vec<f64>; 9],
    /// `m_ff = Σ_k S̄_kk` (m × m).
    pub m_ff: Mat<f64>,
    /// `K_ff = Φᵀ K Φ` (m × m).
    pub k_ff: Mat<f64>,
    /// Modal damping `D_ff` (m × m).
    pub d_ff: Mat<f64>,
}

impl Invariants {
    /// Number of modal coordinates m.
    pub fn mode_count(&self) -> usize {
        self.k_ff.nrows()
    }

    /// `S̄_kl = Φ_kᵀ M_s Φ_l` (m × m), `k, l ∈ 0..3`.
    pub fn s_kl(&self, k: usize, l: usize) -> MatRef<'_, f64> {
        self.s_kl[3 * k + l].as_ref()
    }

    /// `Ī_kl = x_kᵀ M_s Φ_l` (length m), `k, l ∈ 0..3`.
    pub fn i_kl(&self, k: usize, l: usize) -> &[f64] {
        &self.i_kl[3 * k + l]
    }

    /// Centre of mass `c = s̄ / m` in the body frame \[m\].
    pub fn center_of_mass(&self) -> [f64; 3] {
        let m = self.mass;
        [
            self.first_moment[0] / m,
            self.first_moment[1] / m,
            self.first_moment[2] / m,
        ]
    }

    /// Rigid-body mass properties of the undeformed body, body frame:
    /// `c = s̄/m`, `I'_kl = I_kl − m c_k c_l`, inertia tensor about the
    /// centre of mass `J = tr(I') 1 − I'` (symmetric by construction).
    #[allow(clippy::needless_range_loop)]
    pub fn mass_properties(&self) -> MassProperties {
        let (m, c) = (self.mass, self.center_of_mass());
        let mut about_c = [[0.0; 3]; 3];
        for k in 0..3 {
            for l in k..3 {
                let v =
                    0.5 * (self.second_moment[k][l] + self.second_moment[l][k]) - m * c[k] * c[l];
                about_c[k][l] = v;
                about_c[l][k] = v;
            }
        }
        let trace = about_c[0][0] + about_c[1][1] + about_c[2][2];
        let mut inertia = [[0.0; 3]; 3];
        for k in 0..3 {
            for l in 0..3 {
                inertia[k][l] = if k == l { trace } else { 0.0 } - about_c[k][l];
            }
        }
        MassProperties {
            mass: m,
            first_moment: self.first_moment,
            center_of_mass: c,
            second_moments: self.second_moment,
            inertia,
        }
    }

    /// Inertia tensor about the body-frame origin, `J₀ = tr(I) 1 − I`
    /// (`∫ρ (|x|² 1 − x xᵀ) dV`), symmetric by construction.
    #[allow(clippy::needless_range_loop)]
    pub fn inertia_about_origin(&self) -> [[f64; 3]; 3] {
        let i = &self.second_moment;
        let s = |k: usize, l: usize| 0.5 * (i[k][l] + i[l][k]);
        let trace = i[0][0] + i[1][1] + i[2][2];
        let mut j = [[0.0; 3]; 3];
        for k in 0..3 {
            for l in 0..3 {
                j[k][l] = if k == l { trace } else { 0.0 } - s(k, l);
            }
        }
        j
    }
}

/// An interface master node as stored in a body file: the type the
/// reduction makes, so that a body keeps its basis's interfaces as they are.
pub use crate::reduce::Interface;

/// Unit load cases and their projected geometric stiffness, as the
/// reduction makes them.
pub use crate::reduce::{LoadCase, Stiffening, StiffeningCase};

/// The volume elements of one kind, for drawing full mode shapes.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementSet {
    /// Element kind (gmsh type [`ElementKind::gmsh_type`]).
    pub kind: ElementKind,
    /// Gmsh element tags, one per element.
    pub tags: Vec<u64>,
    /// `kind.node_count()` node indices (into [`FullModes::node_tags`]) per
    /// element, gmsh node order.
    pub connectivity: Vec<usize>,
}

impl ElementSet {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.tags.len()
    }

    /// True when the set holds no element.
    pub fn is_empty(&self) -> bool {
        self.tags.is_empty()
    }

    /// Node indices of element `e`.
    pub fn element(&self, e: usize) -> &[usize] {
        let n = self.kind.node_count();
        &self.connectivity[e * n..(e + 1) * n]
    }

    /// The element blocks of a mesh (same node numbering as the assembly).
    pub fn from_mesh(mesh: &crate::mesh::Mesh) -> Vec<ElementSet> {
        mesh.blocks
            .iter()
            .map(|b| ElementSet {
                kind: b.kind,
                tags: b.tags.clone(),
                connectivity: b.connectivity.clone(),
            })
            .collect()
    }
}

/// Full mode shapes for post-processing (optional in a body file).
#[derive(Clone, Debug, PartialEq)]
pub struct FullModes {
    /// Gmsh node tags, mesh order.
    pub node_tags: Vec<u64>,
    /// Undeformed nodal positions in the body frame (n).
    pub positions: Vec<[f64; 3]>,
    /// Basis, 3n × m, node-major, body axes.
    pub modes: Mat<f64>,
    /// Volume elements by kind ([`ElementKind::ALL`] order), node indices
    /// into `node_tags`; may be empty (no drawing possible).
    pub elements: Vec<ElementSet>,
    /// HRZ-lumped nodal masses \[kg\]: `M_s,ii · m / Σ_j M_s,jj`,
    /// positive and summing to the total mass (for exports to codes that
    /// take lumped masses, e.g. MBDyn).
    pub lumped_mass: Vec<f64>,
}

impl FullModes {
    /// Number of nodes n.
    pub fn node_count(&self) -> usize {
        self.node_tags.len()
    }

    /// Displacement of node `i` in mode `j`, body axes.
    pub fn displacement(&self, i: usize, j: usize) -> [f64; 3] {
        [
            self.modes[(3 * i, j)],
            self.modes[(3 * i + 1, j)],
            self.modes[(3 * i + 2, j)],
        ]
    }
}

/// Descriptive header of a body file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BodyMetadata {
    /// Version of ffr-reduce that wrote the file.
    pub tool_version: String,
    /// Source mesh file name (no directory).
    pub mesh_name: String,
    /// SHA-256 of the source mesh file, lowercase hex.
    pub mesh_sha256: String,
    /// The effective configuration used (materials, reference condition,
    /// interfaces, method), as JSON.
    pub config: serde_json::Value,
    /// Body frame origin in mesh coordinates and axes (rows), for placing
    /// the body relative to the mesh.
    pub frame_origin: [f64; 3],
    /// Body axes in mesh coordinates (rows).
    pub frame_axes: [[f64; 3]; 3],
    /// One entry per modal coordinate.
    pub modes: Vec<ModeInfo>,
    /// How `D_ff` was made.
    pub damping: Damping,
}

/// A reduced flexible body: everything a multibody integrator needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Header.
    pub metadata: BodyMetadata,
    /// Inertia invariants, reduced stiffness and damping.
    pub invariants: Invariants,
    /// Interface master nodes.
    pub interfaces: Vec<Interface>,
    /// Full mode shapes, if stored.
    pub full_modes: Option<FullModes>,
    /// Geometric stiffness of the unit load cases (format ≥ 3), if stored.
    pub stiffening: Option<Stiffening>,
}

impl Body {
    /// Number of modal coordinates m.
    pub fn mode_count(&self) -> usize {
        self.invariants.mode_count()
    }

    /// Total mass \[kg\].
    pub fn mass(&self) -> f64 {
        self.invariants.mass
    }

    /// Centre of mass in the body frame \[m\].
    pub fn center_of_mass(&self) -> [f64; 3] {
        self.invariants.center_of_mass()
    }

    /// Inertia tensor about the centre of mass, body axes [kg m²].
    pub fn inertia(&self) -> [[f64; 3]; 3] {
        self.invariants.mass_properties().inertia
    }

    /// The interface called `name`.
    pub fn interface(&self, name: &str) -> Option<&Interface> {
        self.interfaces.iter().find(|i| i.name == name)
    }
}
