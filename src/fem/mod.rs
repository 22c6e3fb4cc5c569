//! Linear elastic finite elements: shape functions, quadrature, materials and
//! sparse assembly of the stiffness `K`, the consistent mass `M = M_s ⊗ I3`
//! and the scalar mass `M_s`.
//!
//! The pipeline inside the stage follows scikit-fem's split:
//! [`element`] (reference shape functions in gmsh node order) →
//! [`quadrature`] (rules on the reference domains) → [`material`] (isotropic
//! `E, ν, ρ` per physical volume) → [`pattern`] (the sparsity pattern, computed
//! once) → [`assembly`] (parallel element loops) → [`mass_properties`].
//!
//! Degrees of freedom are node-major: DOF `3 i + c` is component `c` of node `i`.

pub mod assembly;
pub mod element;
mod error;
pub mod mass_properties;
pub mod material;
pub mod pattern;
pub mod quadrature;

pub use assembly::{assemble, Assembly};
pub use error::FemError;
pub use mass_properties::MassProperties;
pub use material::{Material, MaterialAssignment};
