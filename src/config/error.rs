//! The error of an unusable configuration: where (file, line, key) and what.

use std::path::PathBuf;

/// Why a configuration is unusable.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown key, or a value of the wrong type.
    #[error("{origin}:{line}:{column}: {}{message}", if key.is_empty() { String::new() } else { format!("`{key}`: ") })]
    Parse {
        /// File name (or `<config>`).
        origin: String,
        /// 1-based line and column.
        line: usize,
        column: usize,
        /// Dotted key path of the offending item.
        key: String,
        /// What is wrong (lists the valid keys or values).
        message: String,
    },
    /// A value that parses but is not valid.
    #[error("{origin}: `{key}`: {message}")]
    Invalid {
        /// File name (or `<config>`, `command line`).
        origin: String,
        /// Dotted key path.
        key: String,
        /// What is wrong.
        message: String,
    },
}

impl ConfigError {
    /// A value of `origin` (file name, `<config>` or `command line`) at the
    /// dotted `key` that parses but is not valid.
    pub(super) fn invalid(origin: &str, key: &str, message: String) -> ConfigError {
        ConfigError::Invalid {
            origin: origin.into(),
            key: key.into(),
            message,
        }
    }
}
