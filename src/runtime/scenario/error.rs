//! The error of a scenario file (file, key path, place, what is wrong) and
//! the context that makes it.

use std::fmt;
use std::path::{Path, PathBuf};

/// An error in a scenario file: the key path and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// The scenario file.
    pub file: PathBuf,
    /// Key path such as `joint[0].axis` (empty for the whole file).
    pub key: String,
    /// Line and column (1-based) when known.
    pub location: Option<(usize, usize)>,
    /// What is wrong / what was expected.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((l, c)) = self.location {
            write!(f, ":{l}:{c}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": `{}`", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioError {}

/// The scenario being read: names the file in every error.
pub(crate) struct Ctx<'a> {
    /// The scenario file.
    pub(crate) file: &'a Path,
}

impl Ctx<'_> {
    /// An error at the key path `key` of the file.
    pub(crate) fn err(&self, key: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.to_path_buf(),
            key: key.into(),
            location: None,
            message: message.into(),
        }
    }
}
