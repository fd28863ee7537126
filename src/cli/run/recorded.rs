//! The files a checkpoint records (the scenario file, the archive): where they are, whatever
//! the directory a resume runs in, and whether the file at the archive's place is the run's
//! own, which a resume may replace without `--force`.

use super::super::CliError;
use crate::files::{Placeholder, absolute, placeholder};
use crate::model::read_text;
use crate::optimize::checkpoint::Checkpoint;
use std::path::{Path, PathBuf};

/// The path to record for `path` in a checkpoint: absolute, so that a resume from another
/// directory finds the same file (as given when it cannot be resolved).
pub(super) fn to_record(path: &Path) -> String {
    absolute(path)
        .unwrap_or_else(|| path.to_path_buf())
        .display()
        .to_string()
}

/// The file a path recorded in the checkpoint at `checkpoint` names. Checkpoints record
/// absolute paths; a relative one (written by an older coopnav) is taken relative to the
/// checkpoint's own directory, like a path written in any other file.
pub(super) fn recorded(checkpoint: &Path, path: &str) -> PathBuf {
    let path = Path::new(path);
    if path.is_absolute() {
        return path.to_path_buf();
    }
    let dir = match checkpoint.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let joined = dir.join(path);
    absolute(&joined).unwrap_or(joined)
}

/// The refusal of an empty checkpoint file `path`: a placeholder, not a truncated checkpoint.
pub(super) fn empty_checkpoint(path: &Path) -> CliError {
    let shown = path.display();
    CliError::input(match placeholder(path) {
        Some(Placeholder::Held) => format!(
            "{shown} is empty and held by a coopnav run still in its start-up; \
             wait for it to write its first checkpoint"
        ),
        _ => format!(
            "{shown} is empty: the placeholder of a run that died before writing its first \
             checkpoint (killed, or its machine failed), so there is nothing to resume; \
             start the run again with the same --out and --checkpoint (empty files are \
             replaced without --force)"
        ),
    })
}

/// Refuses to let the resume of `ck` replace the file at `out` (the archive's recorded place)
/// unless it is the run's own: its incomplete archive (the same fingerprint and seed,
/// `complete = false`), or its complete one when the checkpoint holds the finished run (the
/// resume writes that archive again). A missing file or an empty placeholder passes too; a
/// non-regular or busy one is left to the claim to refuse.
pub(super) fn check_own_archive(out: &Path, ck: &Checkpoint) -> Result<(), CliError> {
    let Ok(meta) = std::fs::metadata(out) else {
        return Ok(());
    };
    if !meta.is_file() || placeholder(out).is_some() {
        return Ok(());
    }
    let finished = ck.state.as_ref().is_some_and(|s| s.finished);
    let held = match read_text(out) {
        Ok(text) => what_archive_holds(&text, ck, finished),
        Err(e) => Some(format!("a file that cannot be read ({})", e.message)),
    };
    match held {
        None => Ok(()),
        Some(what) => Err(CliError::input(format!(
            "{} holds {what}, not this run's incomplete archive; refusing to replace it: \
             pass --force to replace it, or --out FILE to write the archive elsewhere",
            out.display()
        ))),
    }
}

/// What the archive text holds when it is not the run's own (see [`check_own_archive`]);
/// `None` when it is.
fn what_archive_holds(text: &str, ck: &Checkpoint, finished: bool) -> Option<String> {
    let Ok(table) = text.parse::<toml::Table>() else {
        return Some("something that is not a coopnav archive (not TOML)".into());
    };
    let Some(run) = table.get("run").and_then(|r| r.as_table()) else {
        return Some("something that is not a coopnav run's archive (no [run] table)".into());
    };
    let fingerprint = run.get("fingerprint").and_then(|f| f.as_str());
    if fingerprint != Some(ck.fingerprint.as_str()) {
        return Some(format!(
            "an archive of another scenario (fingerprint {}; this run's is {})",
            fingerprint.unwrap_or("none"),
            ck.fingerprint
        ));
    }
    match run.get("seed").and_then(|s| s.as_integer()) {
        Some(s) if u64::try_from(s).ok() == Some(ck.seed) => {}
        Some(s) => {
            return Some(format!(
                "an archive of another run (seed {s}; this run's is {})",
                ck.seed
            ));
        }
        None => return Some("an archive with no seed (a merged front)".into()),
    }
    let complete = run.get("complete").and_then(|c| c.as_bool());
    match complete {
        Some(false) => None,
        Some(true) if finished => None,
        Some(true) => Some(
            "a complete archive, but this run is not finished: another run's, or a copy"
                .to_string(),
        ),
        None => Some("an archive that does not say whether its run completed".into()),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn relative_recorded_paths_are_taken_from_the_checkpoints_directory() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().canonicalize().unwrap();
        std::fs::create_dir(d.join("runs")).unwrap();
        let ck = d.join("runs/q.ckpt");
        assert_eq!(recorded(&ck, "q.toml"), d.join("runs/q.toml"));
        assert_eq!(recorded(&ck, "../s.toml"), d.join("s.toml"));
        assert_eq!(recorded(&ck, "/x/y.toml"), PathBuf::from("/x/y.toml"));
        assert_eq!(
            to_record(&d.join("runs/../s.toml")),
            d.join("s.toml").display().to_string()
        );
    }
}
