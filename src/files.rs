//! Writing files safely, for every shell (CLI and explorer): atomic replacement of a target.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The target exists and replacing it was not asked for.
    #[error("{0} exists; pass --force to overwrite it")]
    Exists(String),
    /// The directory that should hold the target is missing.
    #[error("{path}: the directory {dir} does not exist")]
    NoDirectory { path: String, dir: String },
    /// The operating system refused a step of the write.
    #[error("cannot write {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl WriteError {
    /// Whether the error is the caller's input (an existing target, a missing directory)
    /// rather than a failure of the system.
    pub fn is_input(&self) -> bool {
        !matches!(self, WriteError::Io { .. })
    }
}

/// Writes `text` to `path` atomically (a temporary file in the same directory, then a rename).
/// An existing file is replaced only when `overwrite` is true.
pub fn write_atomic(path: &Path, text: &str, overwrite: bool) -> Result<(), WriteError> {
    let shown = path.display().to_string();
    if path.exists() && !overwrite {
        return Err(WriteError::Exists(shown));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(WriteError::NoDirectory {
            path: shown,
            dir: dir.display().to_string(),
        });
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(source) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(WriteError::Io {
            path: shown,
            source,
        });
    }
    Ok(())
}
