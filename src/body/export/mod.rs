//! Exports of a body to other codes and viewers (`ffr-reduce export`).
//!
//! | format | file | needs full modes | module |
//! |---|---|---|---|
//! | `sid` | SID_FEM text: `refmod`, frame nodes, Taylor blocks (SIMPACK, MBSim) | no | [`sid`] |
//! | `mbdyn` | MBDyn modal element `.fem` (record groups 1–13) | no (interfaces only) | [`mbdyn`] |
//! | `msh` | gmsh MSH 2.2 mesh + one `$NodeData` view per mode | yes | [`msh`] |
//! | `vtu` | VTK XML unstructured grid + one point vector per mode | yes | [`vtu`] |
//! | `json` | header and all small invariants | no | [`json`] |
//!
//! Every export is written atomically (temporary file, then rename).

pub mod json;
pub mod mbdyn;
pub mod msh;
pub mod sid;
pub mod vtu;

use super::types::Body;
use super::BodyError;
use std::io::{self, Write};
use std::path::Path;

/// Export formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFormat {
    Sid,
    Mbdyn,
    Msh,
    Vtu,
    Json,
}

impl ExportFormat {
    /// All formats, in documentation order.
    pub const ALL: [ExportFormat; 5] = [
        ExportFormat::Sid,
        ExportFormat::Mbdyn,
        ExportFormat::Msh,
        ExportFormat::Vtu,
        ExportFormat::Json,
    ];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ExportFormat::Sid => "sid",
            ExportFormat::Mbdyn => "mbdyn",
            ExportFormat::Msh => "msh",
            ExportFormat::Vtu => "vtu",
            ExportFormat::Json => "json",
        }
    }

    /// Whether the format needs full mode shapes in the body file.
    pub fn needs_full_modes(self) -> bool {
        matches!(self, ExportFormat::Msh | ExportFormat::Vtu)
    }
}

impl std::str::FromStr for ExportFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|f| f.name()).collect();
                format!(
                    "unknown export format '{s}' (expected one of: {})",
                    names.join(", ")
                )
            })
    }
}

impl std::fmt::Display for ExportFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Coordinates of the mesh exports (`msh`, `vtu`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OutputFrame {
    /// The source mesh's coordinates (in metres): the export overlays the
    /// mesh. Positions `x = o + Aᵀ x̄`, displacements `Aᵀ ū`.
    #[default]
    Mesh,
    /// The body frame of the reference condition.
    Body,
}

/// Options of [`export`].
#[derive(Clone, Debug, Default)]
pub struct ExportOptions {
    /// Frame of `msh` / `vtu` coordinates.
    pub frame: OutputFrame,
    /// `mbdyn`: export only the interface master nodes even when full modes
    /// are stored (by default all FE nodes are added, see [`mbdyn`]).
    pub interface_nodes_only: bool,
}

/// Writes `body` as `format` to `path` (atomically).
pub fn export(
    body: &Body,
    format: ExportFormat,
    path: &Path,
    options: &ExportOptions,
) -> Result<(), BodyError> {
    if format.needs_full_modes() && body.full_modes.is_none() {
        return Err(BodyError::Export(format!(
            "the {format} export needs the full mode shapes, which this body file does not hold \
             (write it with --store-full-modes)"
        )));
    }
    if format.needs_full_modes()
        && body
            .full_modes
            .as_ref()
            .is_some_and(|f| f.elements.is_empty())
    {
        return Err(BodyError::Export(format!(
            "the {format} export needs element connectivity, which this body file does not hold"
        )));
    }
    crate::io::write_atomic(path, |w| write(body, format, options, w)).map_err(|source| {
        BodyError::Io {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// Writes `body` as `format` to `w` (full modes must be present for `msh`/`vtu`).
pub fn write(
    body: &Body,
    format: ExportFormat,
    options: &ExportOptions,
    w: &mut dyn Write,
) -> io::Result<()> {
    match format {
        ExportFormat::Sid => sid::write(body, w),
        ExportFormat::Mbdyn => mbdyn::write(body, options, w),
        ExportFormat::Msh => msh::write(body, options.frame, w),
        ExportFormat::Vtu => vtu::write(body, options.frame, w),
        ExportFormat::Json => {
            serde_json::to_writer_pretty(&mut *w, &json::document(body))
                .map_err(io::Error::other)?;
            writeln!(w)
        }
    }
}

/// Position and displacement maps of an [`OutputFrame`].
pub(crate) struct FrameMap {
    origin: [f64; 3],
    /// `Aᵀ` (columns = body axes in mesh coordinates) or identity.
    at: [[f64; 3]; 3],
}

impl FrameMap {
    pub(crate) fn new(body: &Body, frame: OutputFrame) -> FrameMap {
        match frame {
            OutputFrame::Body => FrameMap {
                origin: [0.0; 3],
                at: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            },
            OutputFrame::Mesh => {
                let a = body.metadata.frame_axes;
                FrameMap {
                    origin: body.metadata.frame_origin,
                    at: std::array::from_fn(|i| std::array::from_fn(|j| a[j][i])),
                }
            }
        }
    }

    pub(crate) fn vector(&self, v: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.at[i][0] * v[0] + self.at[i][1] * v[1] + self.at[i][2] * v[2])
    }

    pub(crate) fn point(&self, x: [f64; 3]) -> [f64; 3] {
        let r = self.vector(x);
        [
            self.origin[0] + r[0],
            self.origin[1] + r[1],
            self.origin[2] + r[2],
        ]
    }
}

/// Name of mode `j` (0-based) in views: `mode 1 (123.456 Hz)`.
pub(crate) fn mode_title(body: &Body, j: usize) -> String {
    let f = body
        .metadata
        .modes
        .get(j)
        .map(|m| m.frequency_hz)
        .unwrap_or(f64::NAN);
    format!("mode {} ({f:.6} Hz)", j + 1)
}
