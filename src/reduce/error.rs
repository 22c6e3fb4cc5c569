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
    /// No (normal) mode lies below the frequency cutoff.
    #[error("no {what} below fmax = {fmax} Hz{}; raise fmax, or give a mode count instead", match lowest_hz { Some(f) => format!(" (the lowest is {f:.6} Hz)"), None => String::new() })]
    BelowCutoff {
        /// "elastic mode" or "fixed-interface normal mode".
        what: &'static str,
        /// The cutoff \[Hz\].
        fmax: f64,
        /// The lowest such frequency \[Hz\], when it could be computed.
        lowest_hz: Option<f64>,
    },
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

impl ReduceError {
    /// The configuration key the error is about (`interfaces.NAME`,
    /// `reference.interface`, `reference.points`, `reduction`,
    /// `reduction.fmax`) and the message without its prefix; `None` for
    /// numerical failures and mesh/assembly mismatches.
    pub fn config_key(&self) -> Option<(String, String)> {
        Some(match self {
            ReduceError::Interface { name, message } => {
                (format!("interfaces.{name}"), message.clone())
            }
            ReduceError::UnknownName { what, name, .. } if what.starts_with("interface group") => {
                (format!("interfaces.{name}"), self.to_string())
            }
            ReduceError::UnknownName { what, .. } if what.starts_with("reference.interface") => {
                ("reference.interface".into(), self.to_string())
            }
            ReduceError::UnknownName { .. } => ("reference.points".into(), self.to_string()),
            ReduceError::Reference(m) if m.starts_with("three-point") => {
                ("reference.points".into(), m.clone())
            }
            ReduceError::Reference(m) => ("reference".into(), m.clone()),
            ReduceError::Invalid(m) => ("reduction".into(), m.clone()),
            ReduceError::BelowCutoff { .. } => ("reduction.fmax".into(), self.to_string()),
            _ => return None,
        })
    }
}
