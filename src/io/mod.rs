//! File output shared by the stages: atomic writes and Matrix Market export.

mod atomic;
pub mod mtx;

pub use atomic::{write_atomic, StagedFile};
