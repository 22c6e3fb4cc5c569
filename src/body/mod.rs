//! The reduced FFR body: inertia invariants, the `Body` type and the body
//! file (`.ffrb`), plus exports to other multibody codes and viewers.
//!
//! * [`invariants`] — every invariant of DESIGN.md's table, exact through the
//!   scalar consistent mass `M_s` and the basis, in the body frame of the
//!   reference condition ([`Invariants::compute`]).
//! * [`damping`] — `D_ff`: Rayleigh or modal damping ratios ([`Damping`]).
//! * [`Body::from_basis`] — the body of a [`crate::reduce::ReducedBasis`]:
//!   invariants, interfaces, optional full mode shapes with the element
//!   connectivity, and the header metadata.
//! * [`file`](mod@file) — [`Body::save`] / [`Body::load`]: the safetensors layout
//!   (tensor names and shapes are documented there); [`integrity`] — the
//!   content digests that prove a file unchanged; [`check`] — the semantic
//!   checks of a loaded body.
//! * [`export`] — SID (SIMPACK / MBSim standard input data), MBDyn modal
//!   `.fem`, gmsh `.msh` and VTK `.vtu` mode-shape views, JSON.

mod build;
pub mod check;
mod container;
pub mod damping;
mod error;
pub mod export;
pub mod file;
pub mod header;
pub mod integrity;
pub mod invariants;
mod reader;
mod types;

pub use build::{sha256_hex, BodySource};
pub use damping::Damping;
pub use error::BodyError;
pub use header::{FORMAT, FORMAT_VERSION};
pub use integrity::{FileInfo, HashAlgorithm, Integrity, LoadOptions};
pub use types::{
    Body, BodyMetadata, ElementSet, FullModes, Interface, Invariants, LoadCase, Stiffening,
    StiffeningCase,
};
