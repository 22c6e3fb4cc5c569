//! Reduction: reference conditions (TR05 §3.3, eq. 27's `B_r`), RBE2/RBE3
//! interfaces, and modal / Craig–Bampton / Guyan bases.

mod basis;

pub use basis::{BodyFrame, Coupling, InterfaceShapes, ModeInfo, ModeKind, ReducedBasis};
