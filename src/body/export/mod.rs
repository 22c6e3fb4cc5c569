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

// Each file uses only those below it: the writers (`sid`, `mbdyn`, `msh`,
// `vtu`, `json`) use the options of `options` and the coordinate maps of
// `frame`, and this file dispatches to them.
mod frame;
pub mod json;
pub mod mbdyn;
pub mod msh;
mod options;
pub mod sid;
pub mod vtu;

pub use options::{ExportFormat, ExportOptions, OutputFrame};

use super::error::BodyError;
use super::types::Body;
use std::io::{self, Write};
use std::path::Path;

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
