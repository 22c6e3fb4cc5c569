//! Building a [`Body`] from the reduction stage's [`ReducedBasis`].

use super::damping::Damping;
use super::error::BodyError;
use super::types::{Body, BodyMetadata, ElementSet, FullModes, Invariants};
use crate::reduce::ReducedBasis;
use faer::sparse::SparseColMatRef;
use sha2::{Digest, Sha256};
use std::path::Path;

/// Where a body comes from: recorded in the body-file header.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BodySource {
    /// Source mesh file name (no directory).
    pub mesh_name: String,
    /// SHA-256 of the source mesh file, lowercase hex.
    pub mesh_sha256: String,
    /// The effective configuration (materials, reference condition,
    /// interfaces, method, ...), as JSON.
    pub config: serde_json::Value,
}

impl BodySource {
    /// Name and SHA-256 of the mesh file at `path`, with `config`.
    pub fn from_mesh_file(path: &Path, config: serde_json::Value) -> Result<BodySource, BodyError> {
        let bytes = std::fs::read(path).map_err(|source| BodyError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(BodySource {
            mesh_name: path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            mesh_sha256: sha256_hex(&bytes),
            config,
        })
    }
}

/// HRZ lumping of `M_s`: the diagonal scaled to the total mass.
fn hrz_lumped(ms: SparseColMatRef<'_, usize, f64>, mass: f64) -> Vec<f64> {
    let diag: Vec<f64> = (0..ms.ncols())
        .map(|j| {
            ms.row_idx_of_col_raw(j)
                .iter()
                .zip(ms.val_of_col(j))
                .filter(|(&i, _)| i == j)
                .map(|(_, v)| v)
                .sum()
        })
        .collect();
    let total: f64 = diag.iter().sum();
    diag.iter().map(|d| d * mass / total).collect()
}

/// Lowercase hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

impl Body {
    /// The body of `basis`: invariants through `M_s` ([`Invariants::compute`]),
    /// damping, interfaces in configuration order, and — if `elements` is
    /// given — the full mode shapes with the element connectivity (node
    /// indices of the basis / assembly order) for post-processing.
    ///
    /// `scalar_mass` is the assembly's `M_s` (n × n, both triangles).
    pub fn from_basis(
        basis: &ReducedBasis,
        scalar_mass: SparseColMatRef<'_, usize, f64>,
        source: BodySource,
        damping: &Damping,
        elements: Option<Vec<ElementSet>>,
    ) -> Result<Body, BodyError> {
        let m = basis.modes.ncols();
        if basis.mode_info.len() != m {
            return Err(BodyError::Invalid(format!(
                "the basis has {m} vectors but {} mode table entries",
                basis.mode_info.len()
            )));
        }
        let n = basis.nodes.len();
        if basis.node_tags.len() != n {
            return Err(BodyError::Invalid(format!(
                "{} node tags for {n} nodes",
                basis.node_tags.len()
            )));
        }
        let invariants = Invariants::compute(basis, scalar_mass, damping)?;
        let interfaces = basis.interfaces.clone();
        for (i, a) in interfaces.iter().enumerate() {
            if interfaces[..i].iter().any(|b| b.name == a.name) {
                return Err(BodyError::Invalid(format!(
                    "interface name '{}' is used twice",
                    a.name
                )));
            }
            if a.translation.shape() != (3, m) || a.rotation.shape() != (3, m) {
                return Err(BodyError::Invalid(format!(
                    "interface '{}': mode shapes are not 3 × {m}",
                    a.name
                )));
            }
        }
        let full_modes = match elements {
            None => None,
            Some(elements) => {
                for set in &elements {
                    if set.connectivity.len() != set.len() * set.kind.node_count() {
                        return Err(BodyError::Invalid(format!(
                            "{} connectivity has the wrong length",
                            set.kind
                        )));
                    }
                    if let Some(&bad) = set.connectivity.iter().find(|&&i| i >= n) {
                        return Err(BodyError::Invalid(format!(
                            "element node index {bad} ≥ {n} nodes"
                        )));
                    }
                }
                Some(FullModes {
                    node_tags: basis.node_tags.clone(),
                    positions: basis.nodes.clone(),
                    modes: basis.modes.clone(),
                    elements,
                    lumped_mass: hrz_lumped(scalar_mass, invariants.mass),
                })
            }
        };
        let metadata = BodyMetadata {
            tool_version: env!("CARGO_PKG_VERSION").to_string(),
            mesh_name: source.mesh_name,
            mesh_sha256: source.mesh_sha256,
            config: source.config,
            frame_origin: basis.frame.origin,
            frame_axes: basis.frame.axes,
            modes: basis.mode_info.clone(),
            damping: damping.clone(),
        };
        Ok(Body {
            metadata,
            invariants,
            interfaces,
            full_modes,
            stiffening: basis.stiffening.clone(),
        })
    }
}
