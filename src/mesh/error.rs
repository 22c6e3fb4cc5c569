//! Errors of the mesh reader.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a mesh file a problem was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number (ASCII files and section headers).
    Line(usize),
    /// 0-based byte offset (binary data).
    Byte(usize),
    /// The problem concerns the file as a whole.
    None,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, ":{l}"),
            Location::Byte(b) => write!(f, " (byte offset {b})"),
            Location::None => Ok(()),
        }
    }
}

/// A mesh that could not be read: the file, the place and what was expected.
#[derive(Debug, thiserror::Error)]
#[error("{}{location}: {message}", path.display())]
pub struct MeshError {
    /// The file being read.
    pub path: PathBuf,
    /// The place in the file.
    pub location: Location,
    /// What was wrong and what was expected.
    pub message: String,
}

impl MeshError {
    /// A new error at `location` in `path`.
    pub fn new(path: &Path, location: Location, message: impl Into<String>) -> Self {
        MeshError {
            path: path.to_path_buf(),
            location,
            message: message.into(),
        }
    }

    /// The file could not be opened or read.
    pub fn io(path: &Path, e: std::io::Error) -> Self {
        Self::new(path, Location::None, format!("cannot read file: {e}"))
    }
}
