//! The reduced FFR body: inertia invariants, the `Body` type and the body
//! file (`.ffrb`).

mod types;

pub use types::{Body, BodyMetadata, FullModes, Interface, Invariants};
