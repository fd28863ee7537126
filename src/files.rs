//! Writing files safely, for every shell (CLI and explorer).
//!
//! A destination is *claimed* before any work that will end in writing it
//! ([`Destination::claim`]): the path is checked (an existing file is replaced only when asked;
//! directories, devices and other non-regular files are refused even then; a symlink is
//! followed and the file it points to is written, a dangling one is refused), a temporary file
//! (16 KiB) is written and removed beside it to prove the directory writable and not full, and
//! the target is held under an exclusive advisory lock (`flock`) until the process ends, so a
//! second coopnav writing the same file is refused before it starts. When the target did not
//! exist, claiming creates it empty; that placeholder is removed again if nothing is written.
//!
//! [`Destination::write`] writes a temporary file beside the target, syncs it and renames it
//! over the target, so the target is always either the old or the new complete file; the
//! temporary is removed on every failure.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Bytes written (and removed) beside a claimed target to prove the disk has room.
const PROBE_BYTES: usize = 16 * 1024;

/// Why a file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The target exists and replacing it was not asked for.
    #[error("{0} exists; pass --force to overwrite it")]
    Exists(String),
    /// The directory that should hold the target is missing.
    #[error("{path}: the directory {dir} does not exist")]
    NoDirectory { path: String, dir: String },
    /// The target is a directory, a device or another non-regular file.
    #[error("{path} is {kind}, not a regular file; refusing to replace it")]
    NotRegular { path: String, kind: &'static str },
    /// The target is a symlink to a file in a directory that does not exist.
    #[error("{path} is a symlink to {target}, whose directory does not exist")]
    DanglingLink { path: String, target: String },
    /// Another process holds the target's lock.
    #[error("{0} is being written by another coopnav process; refusing to run a second one")]
    Busy(String),
    /// The operating system refused a step of the write.
    #[error("cannot write {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl WriteError {
    /// Whether the error is the caller's input (an existing target, a missing directory, a
    /// non-regular target, a busy one) rather than a failure of the system.
    pub fn is_input(&self) -> bool {
        !matches!(self, WriteError::Io { .. })
    }
}

/// A claimed destination (see the module documentation).
#[derive(Debug)]
pub struct Destination {
    /// The path as the user gave it (for messages).
    shown: String,
    /// The file actually written (the symlink's target when the path is a symlink).
    target: PathBuf,
    /// The open, locked target; the lock lasts as long as this handle.
    lock: File,
    /// The target was created empty by the claim and nothing has been written yet.
    placeholder: bool,
}

impl Destination {
    /// Claims `path` for writing; an existing file is accepted only when `overwrite` is true.
    pub fn claim(path: &Path, overwrite: bool) -> Result<Self, WriteError> {
        let shown = path.display().to_string();
        let io = |source| WriteError::Io {
            path: shown.clone(),
            source,
        };
        if path.as_os_str().to_string_lossy().ends_with('/') || path.file_name().is_none() {
            return Err(WriteError::NotRegular {
                path: shown,
                kind: "a directory name",
            });
        }
        let target = resolve(path, &shown)?;
        let dir = parent_of(&target);
        if !dir.is_dir() {
            return Err(WriteError::NoDirectory {
                path: shown,
                dir: dir.display().to_string(),
            });
        }
        let (lock, placeholder) = match OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
        {
            Ok(f) => (f, true),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let meta = std::fs::metadata(&target).map_err(io)?;
                if !meta.is_file() {
                    return Err(WriteError::NotRegular {
                        path: shown,
                        kind: kind_of(&meta),
                    });
                }
                if !overwrite {
                    return Err(WriteError::Exists(shown));
                }
                // Opened for reading only: the old contents stay intact until the rename.
                (File::open(&target).map_err(io)?, false)
            }
            Err(e) => return Err(io(e)),
        };
        let claimed = Self {
            shown: shown.clone(),
            target,
            lock,
            placeholder,
        };
        match claimed.lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut busy = claimed;
                // The other process owns the file; it is not our placeholder to remove.
                busy.placeholder = false;
                return Err(WriteError::Busy(busy.shown.clone()));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        let io = |source| WriteError::Io {
            path: shown.clone(),
            source,
        };
        // Prove that a temporary can be created beside the target (the rename needs it) and
        // that the disk has room for a few blocks.
        let probe = claimed.temporary();
        let probed = (|| -> std::io::Result<()> {
            let mut f = File::create(&probe)?;
            f.write_all(&[b'\n'; PROBE_BYTES])?;
            f.sync_all()
        })();
        let _ = std::fs::remove_file(&probe);
        probed.map_err(io)?;
        Ok(claimed)
    }

    /// The path as given.
    pub fn shown(&self) -> &str {
        &self.shown
    }

    /// Replaces the target's contents with `text` atomically.
    pub fn write(&mut self, text: &str) -> Result<(), WriteError> {
        let tmp = self.temporary();
        let result = (|| -> std::io::Result<File> {
            let mut f = File::create(&tmp)?;
            // Lock the new file before it takes the target's name, so the claim holds over
            // repeated writes (checkpoints) without a gap.
            f.try_lock().map_err(std::io::Error::from)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()?;
            std::fs::rename(&tmp, &self.target)?;
            Ok(f)
        })();
        match result {
            Ok(f) => {
                self.lock = f;
                self.placeholder = false;
                Ok(())
            }
            Err(source) => {
                let _ = std::fs::remove_file(&tmp);
                Err(WriteError::Io {
                    path: self.shown.clone(),
                    source,
                })
            }
        }
    }

    /// `.NAME.tmp-PID` beside the target.
    fn temporary(&self) -> PathBuf {
        let name = self
            .target
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        parent_of(&self.target).join(format!(".{name}.tmp-{}", std::process::id()))
    }
}

impl Drop for Destination {
    fn drop(&mut self) {
        // Remove the empty placeholder of a claim that was never written, but only when it is
        // still the file this claim created (same inode, still empty).
        if !self.placeholder {
            return;
        }
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ours), Ok(now)) = (self.lock.metadata(), std::fs::metadata(&self.target))
            && ours.ino() == now.ino()
            && ours.dev() == now.dev()
            && now.len() == 0
        {
            let _ = std::fs::remove_file(&self.target);
        }
    }
}

/// Writes `text` to `path` atomically; an existing file is replaced only when `overwrite`.
pub fn write_atomic(path: &Path, text: &str, overwrite: bool) -> Result<(), WriteError> {
    Destination::claim(path, overwrite)?.write(text)
}

/// Saves `text` under a new name in the system's temporary directory, or failing that in the
/// current directory, when the intended `target` could not be written; returns where.
pub fn write_fallback(target: &Path, text: &str) -> Option<PathBuf> {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "coopnav-output".to_string());
    let stem = format!("coopnav-rescued-{}-{name}", std::process::id());
    for dir in [std::env::temp_dir(), PathBuf::from(".")] {
        let path = dir.join(&stem);
        let written = (|| -> std::io::Result<()> {
            let mut f = OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()
        })();
        match written {
            Ok(()) => return Some(path),
            Err(_) => {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
    None
}

/// The directory holding `path` (`.` for a bare name).
fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The file to write for `path`: itself, or what it links to (links followed to the end).
fn resolve(path: &Path, shown: &str) -> Result<PathBuf, WriteError> {
    let mut current = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&current) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&current).map_err(|source| WriteError::Io {
                    path: shown.to_string(),
                    source,
                })?;
                current = if link.is_absolute() {
                    link
                } else {
                    parent_of(&current).join(link)
                };
            }
            _ => {
                if current != path && !parent_of(&current).is_dir() {
                    return Err(WriteError::DanglingLink {
                        path: shown.to_string(),
                        target: current.display().to_string(),
                    });
                }
                return Ok(current);
            }
        }
    }
    Err(WriteError::Io {
        path: shown.to_string(),
        source: std::io::Error::other("too many levels of symbolic links"),
    })
}

/// A non-regular file's kind, for messages.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_fifo() {
        "a named pipe"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn claim_refuses_existing_and_non_regular_targets() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.toml");
        std::fs::write(&f, "old").unwrap();
        assert!(matches!(
            Destination::claim(&f, false),
            Err(WriteError::Exists(_))
        ));
        assert!(matches!(
            Destination::claim(dir.path(), true),
            Err(WriteError::NotRegular { .. })
        ));
        assert!(matches!(
            Destination::claim(Path::new("/dev/null"), true),
            Err(WriteError::NotRegular {
                kind: "a device",
                ..
            })
        ));
        let slash = PathBuf::from(format!("{}/new/", dir.path().display()));
        assert!(matches!(
            Destination::claim(&slash, true),
            Err(WriteError::NotRegular { .. })
        ));
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "old");
    }

    #[test]
    fn a_claimed_target_is_busy_for_a_second_claim() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.toml");
        let mut first = Destination::claim(&f, false).unwrap();
        assert!(matches!(
            Destination::claim(&f, true),
            Err(WriteError::Busy(_))
        ));
        first.write("new").unwrap();
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "new");
        // The claim holds over the rename (repeated checkpoint writes).
        assert!(matches!(
            Destination::claim(&f, true),
            Err(WriteError::Busy(_))
        ));
        first.write("newer").unwrap();
        drop(first);
        // Once the first is done, a forced claim succeeds.
        assert!(Destination::claim(&f, true).is_ok());
    }

    #[test]
    fn an_unwritten_placeholder_is_removed() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.toml");
        drop(Destination::claim(&f, false).unwrap());
        assert!(!f.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn symlinks_are_written_through_and_dangling_ones_refused() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.toml");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.toml");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, "new", true).unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        let dangling = dir.path().join("dangling.toml");
        std::os::unix::fs::symlink(dir.path().join("nowhere/x.toml"), &dangling).unwrap();
        assert!(matches!(
            write_atomic(&dangling, "x", true),
            Err(WriteError::DanglingLink { .. })
        ));
        // A link to a missing file in an existing directory creates that file (without
        // --force: nothing is overwritten).
        let fresh = dir.path().join("fresh.toml");
        std::os::unix::fs::symlink(dir.path().join("made.toml"), &fresh).unwrap();
        write_atomic(&fresh, "made", false).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.path().join("made.toml")).unwrap(),
            "made"
        );
    }

    #[test]
    fn a_full_disk_leaves_the_old_file_and_no_temporary() {
        // /dev/full is a device: refused outright. The path of a failing write is exercised
        // on a read-only directory instead, where the probe fails at claim time.
        let dir = tempfile::tempdir().unwrap();
        let ro = dir.path().join("ro");
        std::fs::create_dir(&ro).unwrap();
        std::fs::write(ro.join("a.toml"), "old").unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        let result = write_atomic(&ro.join("a.toml"), "new", true);
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
        // Root ignores directory permissions; then the write simply succeeds.
        if let Err(e) = result {
            assert!(matches!(e, WriteError::Io { .. }), "{e}");
            assert_eq!(std::fs::read_to_string(ro.join("a.toml")).unwrap(), "old");
        }
        let names: Vec<_> = std::fs::read_dir(&ro).unwrap().collect();
        assert_eq!(names.len(), 1);
    }
}
