//! File helpers shared by the commands: loading a scenario, atomic writes.

use super::CliError;
use crate::model::Scenario;
use std::io::Write;
use std::path::Path;

/// Loads a scenario file, or the embedded paper scenario when `path` is `None`.
pub fn load_scenario(path: Option<&Path>) -> Result<Scenario, CliError> {
    match path {
        Some(p) => Ok(Scenario::load(p)?),
        None => Ok(Scenario::paper()),
    }
}

/// Writes `text` to `path` atomically (a temporary file in the same directory, then a rename).
/// An existing file is replaced only when `overwrite` is true.
pub fn write_atomic(path: &Path, text: &str, overwrite: bool) -> Result<(), CliError> {
    let shown = path.display();
    if path.exists() && !overwrite {
        return Err(CliError::input(format!(
            "{shown} exists; pass --force to overwrite it"
        )));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(CliError::input(format!(
            "{shown}: the directory {} does not exist",
            dir.display()
        )));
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
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(CliError::failure(format!("cannot write {shown}: {e}")));
    }
    Ok(())
}
