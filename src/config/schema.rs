//! The effective configuration: its parts, defaults, the mesh-independent
//! consistency checks, and the reduction input it gives.

use super::error::ConfigError;
use crate::fem::{Material, MaterialAssignment};
use crate::mesh::LengthUnit;
use crate::reduce::{self, InterfaceSpec, Method, ReductionConfig, Reference};
use std::path::PathBuf;

/// Damping of the reduced body (parsed and validated here, applied by the body stage).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Damping {
    /// No damping given.
    #[default]
    None,
    /// One modal damping ratio for every mode.
    Ratio(f64),
    /// One ratio per mode (the last one repeats).
    Ratios(Vec<f64>),
    /// Rayleigh damping `D = α M + β K`.
    Rayleigh {
        /// Mass coefficient α [1/s].
        alpha: f64,
        /// Stiffness coefficient β \[s\].
        beta: f64,
    },
}

/// Output options (carried for the body stage).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Output {
    /// Body file to write.
    pub file: Option<PathBuf>,
    /// Store the full mode shapes in the body file.
    pub store_full_modes: bool,
}

/// The effective configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Where it was read from (`None`: defaults / string).
    pub source: Option<PathBuf>,
    /// Keys set by [`Config::apply`] (`interfaces.NAME`, `reference`,
    /// `reduction`, …): errors about them say `command line`.
    pub command_line: Vec<String>,
    /// Length unit of the mesh (and of interface master positions).
    pub length_unit: LengthUnit,
    /// Default material and materials per physical volume group (file order).
    pub materials: MaterialAssignment,
    /// Interfaces in file order; master positions in mesh units.
    pub interfaces: Vec<InterfaceSpec>,
    /// Reference condition.
    pub reference: Reference,
    /// Reduction method.
    pub method: Method,
    /// Number of (normal) modes; see [`ReductionConfig::modes`].
    pub modes: Option<usize>,
    /// Frequency cutoff \[Hz\].
    pub fmax: Option<f64>,
    /// Orthonormalise Craig–Bampton / Guyan bases.
    pub orthonormalize: bool,
    /// Sturm check of the eigen solve (`None`: modal on, Craig–Bampton off).
    pub sturm_check: Option<bool>,
    /// Geometric stiffening of the unit load cases (`[stiffening] enabled`).
    pub stiffening: bool,
    /// Damping.
    pub damping: Damping,
    /// Output.
    pub output: Output,
}

impl Default for Config {
    /// Free body (mean axes), 12 elastic modes, steel.
    fn default() -> Self {
        Config {
            source: None,
            command_line: Vec::new(),
            length_unit: LengthUnit::Metre,
            materials: MaterialAssignment::uniform(Material::STEEL),
            interfaces: Vec::new(),
            reference: Reference::Free,
            method: Method::Modal,
            modes: None,
            fmax: None,
            orthonormalize: true,
            sturm_check: None,
            stiffening: true,
            damping: Damping::None,
            output: Output::default(),
        }
    }
}

impl Config {
    /// Mesh-independent consistency checks (also after [`Config::apply`]).
    pub(super) fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let invalid = |key: &str, message: String| ConfigError::invalid(origin, key, message);
        if let Reference::Clamped { interface } = &self.reference {
            if !self.interfaces.iter().any(|i| &i.name == interface) {
                let valid: Vec<&str> = self.interfaces.iter().map(|i| i.name.as_str()).collect();
                return Err(invalid(
                    "reference.interface",
                    format!(
                        "'{interface}' is not an interface; configured interfaces: {} (add [interfaces.{interface}])",
                        if valid.is_empty() { "none".into() } else { valid.join(", ") }
                    ),
                ));
            }
        }
        reduce::validate(&self.reduction()).map_err(|e| {
            invalid(
                "reduction",
                e.to_string()
                    .trim_start_matches("invalid reduction configuration: ")
                    .to_string(),
            )
        })
    }

    /// The reduction input, master positions converted to metres.
    pub fn reduction(&self) -> ReductionConfig {
        let s = self.length_unit.to_metres();
        ReductionConfig {
            interfaces: self
                .interfaces
                .iter()
                .map(|i| InterfaceSpec {
                    master: i.master.map(|p| p.map(|v| v * s)),
                    ..i.clone()
                })
                .collect(),
            reference: self.reference.clone(),
            method: self.method,
            modes: self.modes,
            fmax: self.fmax,
            orthonormalize: self.orthonormalize,
            sturm_check: self.sturm_check,
            stiffening: self.stiffening,
        }
    }
}
