//! ffr-reduce: reduced floating-frame-of-reference (FFR) bodies from
//! finite-element meshes.
//!
//! The pipeline (see `DESIGN.md`) is one module per stage, data flowing one way:
//!
//! ```text
//! mesh.msh ──▶ mesh ──▶ fem ──▶ eigen ──▶ reduce ──▶ body ──▶ runtime
//!                                 ▲         ▲
//!                                 └─sparse──┘  (ordering, LLᵀ/LDLᵀ, solves, inertia)
//! ```
//!
//! - [`mesh`] reads gmsh MSH 2.2 / 4.1 files (ASCII and binary, physical groups);
//! - [`fem`] assembles the linear elastic stiffness `K`, the consistent mass
//!   `M = M_s ⊗ I3` and the scalar mass `M_s`;
//! - [`sparse`] is the direct solver of `K − σM`: nested dissection / AMD
//!   ordering, one symbolic analysis, tree-parallel supernodal `LLᵀ` / `LDLᵀ`
//!   at any shift (faer's symbolic analysis and dense kernels), solves with
//!   many right-hand sides, and the inertia count;
//! - [`eigen`] computes the lowest modes by shift-invert block Lanczos on
//!   [`sparse`]'s factorisations, with a Sturm-sequence check;
//! - [`reduce`] applies the reference condition (TR05 eq. 27's `B_r`) and the
//!   RBE2 / RBE3 interfaces and builds a modal, Craig–Bampton or Guyan basis,
//!   configured by [`config`];
//! - [`body`] computes the inertia invariants and reads / writes the `.ffrb`
//!   body file ([`body::Body::load`], [`body::Body::save`]) and its exports;
//! - [`runtime`] simulates systems of such bodies (it reads body files only,
//!   never meshes); [`io`] holds the atomic file writing shared by all.

// `!(x > 0.0)` is how input checks here reject NaN together with the
// out-of-range values; it is deliberate, not a readability slip.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod body;
pub mod config;
pub mod eigen;
pub mod fem;
pub mod io;
pub mod mesh;
pub mod reduce;
pub mod runtime;
pub mod sparse;

mod rng;
