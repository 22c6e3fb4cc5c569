//! ffr-reduce: reduced floating-frame-of-reference (FFR) bodies from
//! finite-element meshes.
//!
//! The pipeline (see `DESIGN.md`) is one module per stage, data flowing one way:
//!
//! ```text
//! mesh.msh ──▶ mesh ──▶ fem ──▶ eigen ──▶ reduce ──▶ body ──▶ runtime
//! ```
//!
//! This release provides the first two stages: [`mesh`] reads gmsh files and
//! [`fem`] assembles the linear elastic stiffness `K`, the consistent mass
//! `M = M_s ⊗ I3` and the scalar mass `M_s`.

pub mod body;
pub mod config;
pub mod eigen;
pub mod fem;
pub mod io;
pub mod mesh;
pub mod reduce;
pub mod runtime;
