//! The reduced FFR body: what a body file holds and what the runtime reads.

use crate::reduce::{Coupling, ModeInfo};
use faer::Mat;

/// The inertia invariants of DESIGN.md ("Inertia invariants"; TR05 §2.2,
/// §3.4), exact through the scalar consistent mass `M_s`. `x_k` are the
/// undeformed nodal coordinates and `Φ_k` (n × m) the k-th displacement
/// component of the basis, all in the body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Invariants {
    /// `m = 1ᵀ M_s 1` [kg].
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
}

/// An interface master node as stored in a body file.
#[derive(Clone, Debug, PartialEq)]
pub struct Interface {
    /// Physical group name.
    pub name: String,
    /// RBE2 or RBE3.
    pub coupling: Coupling,
    /// Master node position in the body frame [m].
    pub position: [f64; 3],
    /// Translation of the master per modal coordinate (3 × m), body axes.
    pub translation: Mat<f64>,
    /// Small rotation of the master per modal coordinate (3 × m), body axes.
    pub rotation: Mat<f64>,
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
}

/// Descriptive header of a body file.
#[derive(Clone, Debug, PartialEq)]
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
}
