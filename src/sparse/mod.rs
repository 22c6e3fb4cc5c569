//! The sparse direct solver of `K − σM`: fill-reducing ordering, symbolic
//! analysis, tree-parallel supernodal `LLᵀ` / `LDLᵀ`, solves and the
//! inertia count, moved here from `eigen` as they are.

pub(crate) mod factor;
pub(crate) mod kernels;
pub(crate) mod ordering;
mod supernodal;
