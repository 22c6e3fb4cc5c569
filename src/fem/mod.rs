//! Linear elastic finite elements: shape functions, quadrature, materials,
//! sparse assembly of the stiffness `K`, the consistent mass `M = M_s ⊗ I3`
//! and the scalar mass `M_s`, stresses at the quadrature points and the
//! projected geometric stiffness of stress states.
//!
//! The pipeline inside the stage follows scikit-fem's split:
//! [`element`] (reference shape functions in gmsh node order) →
//! [`quadrature`] (rules on the reference domains) → [`reference`](mod@reference) (the shape
//! functions at the points of each kind's element rule, shared by every
//! element loop below) → [`material`] (isotropic `E, ν, ρ` per physical
//! volume) → [`pattern`] (the sparsity pattern, computed once) → [`assembly`]
//! (parallel element loops; the [`Assembly`] keeps each element's material) →
//! [`mass_properties`]. On top of an assembly: [`stress`] (Cauchy stresses
//! `σ = λ tr(ε) I + 2μ ε` of displacement fields at the quadrature points) →
//! [`geometric`] (`K̄_G = Φᵀ (G(σ) ⊗ I₃) Φ` of several stress states, without
//! assembling `G`).
//!
//! Degrees of freedom are node-major: DOF `3 i + c` is component `c` of node `i`.

pub mod assembly;
pub mod element;
mod error;
pub mod geometric;
pub mod mass_properties;
pub mod material;
pub mod pattern;
pub mod quadrature;
pub mod reference;
pub mod stress;

pub use assembly::{assemble, Assembly};
pub use error::FemError;
pub use geometric::projected_geometric_stiffness;
pub use mass_properties::MassProperties;
pub use material::{Material, MaterialAssignment};
pub use reference::ElementRule;
pub use stress::{quadrature_stresses, QuadratureStresses, VOIGT};
