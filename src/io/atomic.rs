//! Atomic file replacement: write a temporary file beside the target, then rename.

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file written completely to a temporary name beside its target, waiting
/// to be renamed over the target by [`StagedFile::commit`]. Dropping it
/// uncommitted removes the temporary file, leaving any previous target untouched.
///
/// Staging several files first and committing them only when all were
/// written keeps a set of outputs consistent when one of them fails.
#[derive(Debug)]
pub struct StagedFile {
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl StagedFile {
    /// Writes the content produced by `fill` to a temporary file beside `path`
    /// (flushed and synced).
    pub fn write<F>(path: &Path, fill: F) -> io::Result<StagedFile>
    where
        F: FnOnce(&mut dyn Write) -> io::Result<()>,
    {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let name = path
            .file_name()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not a file path"))?;
        let tmp = dir.join(format!(
            ".{}.tmp-{}",
            name.to_string_lossy(),
            std::process::id()
        ));
        let staged = StagedFile {
            tmp,
            target: path.to_path_buf(),
            committed: false,
        };
        let file = fs::File::create(&staged.tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        Ok(staged)
    }

    /// The path the file will be renamed to.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Renames the temporary file over the target.
    pub fn commit(mut self) -> io::Result<()> {
        fs::rename(&self.tmp, &self.target).map_err(|e| {
            io::Error::new(
                e.kind(),
                format!("cannot replace {}: {e}", self.target.display()),
            )
        })?;
        self.committed = true;
        Ok(())
    }

    /// Commits a set of staged files: first checks that no target is a
    /// directory (the one failure a rename can be predicted to have), then
    /// renames them in order.
    pub fn commit_all(files: Vec<StagedFile>) -> io::Result<()> {
        for f in &files {
            if f.target.is_dir() {
                return Err(io::Error::new(
                    io::ErrorKind::IsADirectory,
                    format!("cannot replace {}: it is a directory", f.target.display()),
                ));
            }
        }
        files.into_iter().try_for_each(StagedFile::commit)
    }
}

impl Drop for StagedFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `path` atomically: the content goes to a temporary file in the same
/// directory, which is renamed over `path` only if `fill` succeeds. A failed
/// write leaves any previous `path` untouched.
pub fn write_atomic<F>(path: &Path, fill: F) -> io::Result<()>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    StagedFile::write(path, fill)?.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("ffr-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.txt");
        write_atomic(&path, |w| w.write_all(b"good")).unwrap();
        let err = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        });
        assert!(err.is_err());
        assert_eq!(fs::read(&path).unwrap(), b"good");
        assert_eq!(
            fs::read_dir(&dir).unwrap().count(),
            1,
            "temporary file left behind"
        );
        let staged = StagedFile::write(&path, |w| w.write_all(b"new")).unwrap();
        drop(staged);
        assert_eq!(fs::read(&path).unwrap(), b"good");
        fs::remove_dir_all(&dir).unwrap();
    }
}
