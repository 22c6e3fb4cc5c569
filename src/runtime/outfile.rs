//! Output files written while the simulation runs, replaced atomically: the
//! rows go to a temporary file beside the target (as in
//! [`crate::io::write_atomic`]), which is renamed over the target only by
//! [`StagedStream::commit`]. Dropping it uncommitted removes the temporary
//! file and leaves any previous target untouched, so an interrupted or
//! failed run never leaves a half-written file under the target's name.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file being written under a temporary name.
#[derive(Debug)]
pub struct StagedStream {
    w: Option<BufWriter<File>>,
    tmp: PathBuf,
    target: PathBuf,
}

impl StagedStream {
    /// Creates the temporary file `.<name>.tmp-<pid>` beside `path`.
    pub fn create(path: &Path) -> io::Result<Self> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let name = path
            .file_name()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not a file path"))?;
        if path.is_dir() {
            return Err(io::Error::new(
                io::ErrorKind::IsADirectory,
                format!("{} is a directory", path.display()),
            ));
        }
        let tmp = dir.join(format!(
            ".{}.tmp-{}",
            name.to_string_lossy(),
            std::process::id()
        ));
        let file = File::create(&tmp)?;
        Ok(StagedStream {
            w: Some(BufWriter::with_capacity(1 << 16, file)),
            tmp,
            target: path.to_path_buf(),
        })
    }

    /// The path the file will be renamed to.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes, syncs and renames the temporary file over the target.
    pub fn commit(&mut self) -> io::Result<()> {
        let Some(w) = self.w.take() else {
            return Ok(());
        };
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        fs::rename(&self.tmp, &self.target).map_err(|e| {
            io::Error::new(
                e.kind(),
                format!("cannot replace {}: {e}", self.target.display()),
            )
        })
    }
}

impl Write for StagedStream {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self.w.as_mut() {
            Some(w) => w.write(buf),
            None => Err(io::Error::other("output file already committed")),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        self.w.as_mut().map_or(Ok(()), |w| w.flush())
    }
}

impl Drop for StagedStream {
    fn drop(&mut self) {
        if self.w.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}
