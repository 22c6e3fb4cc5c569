//! Errors of the reduction stage. None of them panics.

use crate::eigen::EigenError;

/// Why a reduction could not be done.
#[derive(Debug, thiserror::Error)]
pub enum ReduceError {
    /// The mesh and the assembly do not describe the same nodes.
    #[error("the assembly has {assembly} nodes but the mesh has {mesh}; assemble the same mesh")]
    Mismatch {
        /// Nodes of the mesh.
        mesh: usize,
        /// Nodes of the assembly.
        assembly: usize,
    },
    /// A name that is no suitable physical group or interface.
    #[error("{what} '{name}' does not exist; valid: {}", if valid.is_empty() { "none".to_string() } else { valid.join(", ") })]
    UnknownName {
        /// What the name was for (e.g. "interface group", "reference.interface").
        what: String,
        /// The name given.
        name: String,
        /// The names that would be accepted.
        valid: Vec<String>,
    },
    /// The configuration is inconsistent.
    #[error("invalid reduction configuration: {0}")]
    Invalid(String),
    /// An interface cannot be built.
    #[error("interface '{name}': {message}")]
    Interface {
        /// Interface name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// The reference condition cannot be applied.
    #[error("reference condition: {0}")]
    Reference(String),
    /// The eigen solver failed.
    #[error("eigen solve ({stage}) failed: {source}")]
    Eigen {
        /// Which problem was being solved.
        stage: &'static str,
        /// The solver's error.
        #[source]
        source: EigenError,
    },
    /// A sparse factorisation failed.
    #[error("{0}")]
    Factorisation(String),
    /// A dense or sparse computation produced an unusable result.
    #[error("numerical failure: {0}")]
    Numerical(String),
}
