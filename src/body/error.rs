//! Errors of the body stage. Reading a bad file never panics: every problem
//! is one of these, naming the file.

use super::integrity::HEADER_DOCUMENT;
use std::path::PathBuf;

/// `tensor 'name'`, or the header document.
fn describe(name: &str) -> String {
    if name == HEADER_DOCUMENT {
        format!("the header document {HEADER_DOCUMENT}")
    } else {
        format!("tensor '{name}'")
    }
}

/// What went wrong building, reading, writing or exporting a body.
#[derive(Debug, thiserror::Error)]
pub enum BodyError {
    /// The inputs do not fit together (dimensions, damping, names).
    #[error("{0}")]
    Invalid(String),
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is not a body file at all (not safetensors, or safetensors
    /// without the ffrb format name).
    #[error("{} is not an ffr-reduce body file: {reason}", path.display())]
    NotBodyFile { path: PathBuf, reason: String },
    /// The file ends before the data its header announces.
    #[error("{} is truncated: {reason}", path.display())]
    Truncated { path: PathBuf, reason: String },
    /// Written by a newer version of the format.
    #[error(
        "{} was written by a newer ffr-reduce (format_version {version} > {supported}); \
         upgrade ffr-reduce to read it",
        path.display()
    )]
    NewerVersion {
        path: PathBuf,
        version: u64,
        supported: u64,
    },
    /// Data that does not match its content digest in the header: the file
    /// was changed after it was written. `name` is the tensor, or
    /// [`HEADER_DOCUMENT`](super::integrity::HEADER_DOCUMENT) for the
    /// header document; the digests are lowercase hex.
    #[error(
        "{} is a corrupt body file: the bytes of {} do not match its {algorithm} digest \
         in the header (stored {}…, computed {}…); the file was changed after it was written",
        path.display(),
        describe(name),
        &stored[..stored.len().min(16)],
        &computed[..computed.len().min(16)]
    )]
    DigestMismatch {
        path: PathBuf,
        name: String,
        algorithm: &'static str,
        stored: String,
        computed: String,
    },
    /// A body file whose content is inconsistent (missing tensor, wrong
    /// shape or dtype, bad header field, non-finite value, a matrix that is
    /// not symmetric, an inertia that is not positive definite, a malformed
    /// digest entry).
    #[error("{} is a corrupt body file: {reason}", path.display())]
    Corrupt { path: PathBuf, reason: String },
    /// An export needs something the body does not hold.
    #[error("{0}")]
    Export(String),
}
