//! The result of the reduction stage: a basis in the body frame, ready for
//! the inertia invariants (module `body`).

use faer::Mat;

/// The body (floating) frame chosen by the reference condition (TR05 §3.3).
///
/// A point with mesh coordinates `x` has body-frame coordinates
/// `x̄ = A (x − origin)`, where the rows of `A = axes` are the body axes
/// expressed in mesh coordinates (a proper rotation).
#[derive(Clone, Debug, PartialEq)]
pub struct BodyFrame {
    /// Origin of the body frame in mesh coordinates \[m\].
    pub origin: [f64; 3],
    /// Rows: the unit body axes x̄, ȳ, z̄ in mesh coordinates.
    pub axes: [[f64; 3]; 3],
}

impl BodyFrame {
    /// The mesh frame itself.
    pub fn identity() -> Self {
        BodyFrame {
            origin: [0.0; 3],
            axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        }
    }

    /// Body-frame coordinates of the mesh point `x`.
    pub fn to_body(&self, x: [f64; 3]) -> [f64; 3] {
        let d = [
            x[0] - self.origin[0],
            x[1] - self.origin[1],
            x[2] - self.origin[2],
        ];
        let a = &self.axes;
        [
            a[0][0] * d[0] + a[0][1] * d[1] + a[0][2] * d[2],
            a[1][0] * d[0] + a[1][1] * d[1] + a[1][2] * d[2],
            a[2][0] * d[0] + a[2][1] * d[1] + a[2][2] * d[2],
        ]
    }
}

/// What a basis vector is.
#[derive(Clone, Debug, PartialEq)]
pub enum ModeKind {
    /// An elastic normal mode under the reference condition (modal basis, or
    /// a Craig–Bampton basis orthonormalised by the reduced eigenproblem).
    Elastic,
    /// A Craig–Bampton static constraint mode: unit motion of one master DOF
    /// (`dof` 0–2 translations x̄, ȳ, z̄; 3–5 rotations) of an interface.
    Constraint {
        /// Interface name.
        interface: String,
        /// Master DOF, 0..6.
        dof: usize,
    },
    /// A Craig–Bampton fixed-interface normal mode (not orthonormalised).
    FixedInterface,
}

/// One basis vector's table entry.
#[derive(Clone, Debug, PartialEq)]
pub struct ModeInfo {
    /// Frequency \[Hz\]: `√(k_ii / m_ii) / 2π` of the reduced matrices, which
    /// for an orthonormalised basis is the reduced eigenfrequency.
    pub frequency_hz: f64,
    /// What the vector is.
    pub kind: ModeKind,
}

/// Coupling of an interface to the part.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coupling {
    /// RBE2: the group's nodes move rigidly with the master node.
    Rbe2,
    /// RBE3: the master's motion is the weighted average of the group's nodes.
    Rbe3,
}

/// An interface: a physical group represented by a 6-DOF master node, with
/// the master's motion per basis vector. The reduction makes it; a body file
/// stores it and the runtime's joints and loads act on it (re-exported as
/// `body::Interface`).
#[derive(Clone, Debug, PartialEq)]
pub struct Interface {
    /// Physical group name.
    pub name: String,
    /// RBE2 or RBE3.
    pub coupling: Coupling,
    /// Master node position in the body frame \[m\].
    pub position: [f64; 3],
    /// Master translation per basis vector, body axes (3 × m) [m per unit q_f].
    pub translation: Mat<f64>,
    /// Master rotation (small angles) per basis vector, body axes (3 × m) [rad per unit q_f].
    pub rotation: Mat<f64>,
}

/// A reduced basis `Φ` (3n × m) with everything the invariants need.
#[derive(Clone, Debug)]
pub struct ReducedBasis {
    /// The body frame.
    pub frame: BodyFrame,
    /// Undeformed nodal positions in the body frame (mesh node order) \[m\].
    pub nodes: Vec<[f64; 3]>,
    /// Gmsh tag of each node.
    pub node_tags: Vec<u64>,
    /// Basis vectors, 3n × m, node-major DOFs, components along body axes.
    pub modes: Mat<f64>,
    /// Reduced stiffness `K_ff = Φᵀ K Φ` (m × m) [N/m per unit q_f²].
    pub stiffness: Mat<f64>,
    /// Reduced mass `M_ff = Φᵀ M Φ` (m × m).
    pub mass: Mat<f64>,
    /// One entry per basis vector.
    pub mode_info: Vec<ModeInfo>,
    /// Interfaces in configuration order.
    pub interfaces: Vec<Interface>,
    /// Projected geometric stiffness of the unit load cases, when computed
    /// (`ReductionConfig::stiffening`).
    pub stiffening: Option<super::load_case::Stiffening>,
}

/// A basis in retained coordinates, before expansion, with its reduced
/// matrices `K_ff = Φ_zᵀ K_z Φ_z`, `M_ff = Φ_zᵀ M_z Φ_z` (each method forms
/// them in the way that avoids cancellation, see `craig_bampton`).
pub(crate) struct Basis {
    pub vectors: Mat<f64>,
    pub info: Vec<ModeInfo>,
    pub stiffness: Mat<f64>,
    pub mass: Mat<f64>,
}
