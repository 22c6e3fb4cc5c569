//! File output shared by the stages: atomic writes, Matrix Market export,
//! and the VTU / gmsh MSH mesh-view writers.

mod atomic;
pub mod msh;
pub mod mtx;
pub mod vtu;

pub use atomic::{write_atomic, StagedFile};
