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
//! | module | stage | owns | uses |
//! |---|---|---|---|
//! | [`mesh`] | read | gmsh MSH 2.2 / 4.1 (ASCII, binary), element blocks, physical groups | — |
//! | [`fem`] | assemble | shape functions, quadrature, materials; `K`, `M = M_s ⊗ I3`, `M_s`, mass properties | `mesh` |
//! | [`sparse`] | solve | the direct solver of `K − σM`: nested dissection / AMD, one symbolic analysis, tree-parallel supernodal `LLᵀ` / `LDLᵀ` at any shift, solves of many right-hand sides, inertia (analyse → factor → solve / count) | — |
//! | [`eigen`] | modes | shift-invert block Lanczos on [`sparse`]'s factors, residuals, Sturm check | `sparse` |
//! | [`reduce`] | reduce | reference conditions (TR05 eq. 27's `B_r`), RBE2 / RBE3 interfaces, modal, Craig–Bampton and Guyan bases | `mesh`, `fem`, `sparse`, `eigen` |
//! | [`config`] | configure | the TOML schema of the stages, the command-line overrides | `mesh`, `fem`, `reduce` |
//! | [`body`] | body | inertia invariants, the [`body::Body`] type, the `.ffrb` file (written with a BLAKE3 digest of every tensor, verified on load: [`body::Body::load`], [`body::Body::save`]), exports | `mesh`, `fem`, `reduce`, `io` |
//! | [`runtime`] | simulate | FFR equations of motion, joints, forces, generalised-α, scenarios, sensors | `body`, `io` |
//! | [`io`] | — | atomic writes, Matrix Market, VTU and gmsh view writers | — |
//!
//! Inside a module each file uses only files below it: shared types sit in
//! leaf files (`types.rs`, `error.rs`, `options.rs`, …) that `mod.rs`
//! re-exports, so no file imports one that imports it back. The test suite
//! checks this, the module dependencies of the table and the length of every
//! function (`tools/structure.py`).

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
