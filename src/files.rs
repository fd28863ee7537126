//! Reading and writing files safely, for every shell (CLI and explorer).
//!
//! Every input is read by [`read_input`]: only a regular file (a symlink is followed), of at
//! most [`MAX_INPUT_BYTES`], so a named pipe, a device (`/dev/zero`) or a directory is refused
//! before it is opened and nothing can block the command or fill its memory.
//!
//! A destination is *claimed* before any work that will end in writing it
//! ([`Destination::claim`]): the path is checked (an existing file is replaced only when asked;
//! directories, devices and other non-regular files are refused even then; a symlink is
//! followed and the file it points to is written, a dangling one is refused), a temporary file
//! (16 KiB) is written and removed beside it to prove the directory writable and not full, and
//! the target is held under an exclusive advisory lock (`flock`) until the process ends, so a
//! second coopnav writing the same file is refused before it starts. When the target did not
//! exist, claiming creates it empty; that placeholder is removed again if nothing is written.
//! A process killed outright leaves its placeholder behind, empty and unlocked
//! ([`Placeholder::Abandoned`]): a claim takes it over without `--force`, since replacing an
//! empty file loses nothing.
//!
//! [`Destination::write`] writes a temporary file beside the target, syncs it and renames it
//! over the target, so the target is always either the old or the new complete file; the
//! temporary is removed on every failure. The temporary's name is short enough beside any
//! legal target name (a long name is cut and a hash of it added).

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Bytes written (and removed) beside a claimed target to prove the disk has room.
const PROBE_BYTES: usize = 16 * 1024;

/// The largest input file read (1 GiB): far above any file coopnav writes for a run of the
/// shipped scenarios, and a bound on the memory a hostile input can take.
pub const MAX_INPUT_BYTES: u64 = 1 << 30;

/// Bytes of a target's name kept in the names of its temporary and rescued files, so that
/// these stay under the 255-byte limit of a name when the target's own name is long.
const KEPT_NAME_BYTES: usize = 64;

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

/// Why an input file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The input is a named pipe, a device, a directory or another non-regular file.
    #[error("{kind}, not a regular file; coopnav reads only regular files")]
    NotRegular { kind: &'static str },
    /// The input is larger than the limit.
    #[error("the file is larger than {limit} bytes, the most coopnav reads")]
    TooLarge { limit: u64 },
    /// The input is not UTF-8 text.
    #[error("the file is not UTF-8 text (invalid byte at offset {offset})")]
    NotText { offset: usize },
    /// The operating system refused to open or read it.
    #[error("cannot read the file: {0}")]
    Io(std::io::Error),
}

/// Reads the text of the regular file at `path` (symlinks followed), of at most `limit` bytes.
/// A non-regular file is refused before it is opened: opening a named pipe would block.
pub fn read_input(path: &Path, limit: u64) -> Result<String, ReadError> {
    let meta = std::fs::metadata(path).map_err(ReadError::Io)?;
    if !meta.is_file() {
        return Err(ReadError::NotRegular {
            kind: kind_of(&meta),
        });
    }
    if meta.len() > limit {
        return Err(ReadError::TooLarge { limit });
    }
    let file = File::open(path).map_err(ReadError::Io)?;
    // The path may have been replaced between the two looks: check what was opened.
    let opened = file.metadata().map_err(ReadError::Io)?;
    if !opened.is_file() {
        return Err(ReadError::NotRegular {
            kind: kind_of(&opened),
        });
    }
    let mut bytes = Vec::new();
    // One byte more than the limit tells a file that grew past it from one that fits.
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge { limit });
    }
    String::from_utf8(bytes).map_err(|e| ReadError::NotText {
        offset: e.utf8_error().valid_up_to(),
    })
}

/// An empty regular file, as a claim leaves it before the first write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placeholder {
    /// No process holds it: the process that claimed it died before writing.
    Abandoned,
    /// A process holds its lock: a claim still in progress.
    Held,
}

/// What the empty regular file at `path` is; `None` when `path` is not an empty regular file.
pub fn placeholder(path: &Path) -> Option<Placeholder> {
    // Looked at before it is opened: opening a named pipe would block.
    let meta = std::fs::metadata(path).ok()?;
    if !meta.is_file() || meta.len() != 0 {
        return None;
    }
    let file = File::open(path).ok()?;
    match file.try_lock_shared() {
        Ok(()) => Some(Placeholder::Abandoned),
        Err(std::fs::TryLockError::WouldBlock) => Some(Placeholder::Held),
        Err(std::fs::TryLockError::Error(_)) => None,
    }
}

/// Whether `a` and `b` name the same file: the same device and inode when both exist (links,
/// hard or symbolic, and every spelling of a path count), else the same canonical directory
/// and name (symlinks followed).
pub fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        return x.dev() == y.dev() && x.ino() == y.ino();
    }
    match (canonical_name(a), canonical_name(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// `path` as an absolute path: its directory made canonical, its name kept (a symlink named
/// by `path` stays a symlink, so that writing it later still writes the file it points to).
/// `None` when the directory cannot be resolved.
pub fn absolute(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?;
    Some(parent_of(path).canonicalize().ok()?.join(name))
}

/// The file `path` names after following symlinks, as a canonical directory and a name.
fn canonical_name(path: &Path) -> Option<PathBuf> {
    absolute(&resolve(path, "").ok()?)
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
    /// Claims `path` for writing; an existing file is accepted only when `overwrite` is true
    /// or when it is empty (a placeholder; refused as busy when a live claim holds it).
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
                // An empty file is a claim's placeholder: replacing it loses nothing. When the
                // claiming process is alive it holds the lock, and the claim is refused as busy
                // below; when two claims race on a fresh target, one of them is.
                if !overwrite && meta.len() > 0 {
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

    /// `.NAME.tmp-PID` beside the target, NAME shortened by [`short_name`].
    fn temporary(&self) -> PathBuf {
        let name = self
            .target
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        parent_of(&self.target).join(format!(".{}.tmp-{}", short_name(&name), std::process::id()))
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
    let stem = format!(
        "coopnav-rescued-{}-{}",
        std::process::id(),
        short_name(&name)
    );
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

/// `name` when it has at most [`KEPT_NAME_BYTES`] bytes; else its first bytes, `~` and eight
/// hexadecimal digits of a hash of the whole name (names that share their start differ).
fn short_name(name: &str) -> String {
    if name.len() <= KEPT_NAME_BYTES {
        return name.to_string();
    }
    let mut cut = KEPT_NAME_BYTES;
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    use std::hash::{Hash, Hasher};
    let mut hasher = std::hash::DefaultHasher::new();
    name.hash(&mut hasher);
    format!("{}~{:08x}", &name[..cut], hasher.finish() as u32)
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
    fn inputs_are_read_only_from_regular_files_within_the_limit() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.toml");
        std::fs::write(&f, "12345").unwrap();
        assert_eq!(read_input(&f, 5).unwrap(), "12345");
        assert!(matches!(
            read_input(&f, 4),
            Err(ReadError::TooLarge { limit: 4 })
        ));
        assert!(matches!(
            read_input(dir.path(), 100),
            Err(ReadError::NotRegular {
                kind: "a directory"
            })
        ));
        assert!(matches!(
            read_input(Path::new("/dev/zero"), 100),
            Err(ReadError::NotRegular { kind: "a device" })
        ));
        std::fs::write(&f, b"ok\xff").unwrap();
        assert!(matches!(
            read_input(&f, 100),
            Err(ReadError::NotText { offset: 2 })
        ));
    }

    #[test]
    fn an_abandoned_placeholder_is_taken_over_without_force() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.toml");
        File::create(&f).unwrap();
        assert_eq!(placeholder(&f), Some(Placeholder::Abandoned));
        let mut claimed = Destination::claim(&f, false).unwrap();
        assert_eq!(placeholder(&f), Some(Placeholder::Held));
        assert!(matches!(
            Destination::claim(&f, false),
            Err(WriteError::Busy(_))
        ));
        claimed.write("new").unwrap();
        assert_eq!(placeholder(&f), None);
    }

    #[test]
    fn the_same_file_is_found_behind_every_spelling_and_link() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().canonicalize().unwrap();
        let (a, b) = (d.join("a.toml"), d.join("b.toml"));
        // Not yet existing: the same directory and name.
        std::fs::create_dir(d.join("sub")).unwrap();
        assert!(same_file(&a, &d.join("sub/../a.toml")));
        assert!(same_file(&a, &d.join(".").join("a.toml")));
        assert!(!same_file(&a, &b));
        std::os::unix::fs::symlink(&a, d.join("link")).unwrap();
        assert!(same_file(&a, &d.join("link")));
        std::fs::write(&a, "x").unwrap();
        std::fs::hard_link(&a, &b).unwrap();
        assert!(same_file(&a, &b));
        assert!(same_file(&d.join("link"), &b));
        std::fs::write(d.join("c.toml"), "x").unwrap();
        assert!(!same_file(&a, &d.join("c.toml")));
    }

    #[test]
    fn temporaries_of_long_names_stay_short_and_distinct() {
        let long = "a".repeat(250);
        let other = format!("{}b", "a".repeat(249));
        assert!(short_name(&long).len() <= KEPT_NAME_BYTES + 9);
        assert_ne!(short_name(&long), short_name(&other));
        assert_eq!(short_name("r.toml"), "r.toml");
        // A cut inside a multi-byte character moves back to its start.
        let wide = "é".repeat(100);
        assert!(short_name(&wide).starts_with(&"é".repeat(32)));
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
