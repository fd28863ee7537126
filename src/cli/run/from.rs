//! `run --from ARCHIVE`: the archive a run starts from (docs/spec.md#starting-from-an-archive).
//! It is read with the checks of `merge` (its fingerprint must be the scenario's); its
//! solutions are the seed designs, which the annealer re-evaluates under the scenario and puts
//! in its archive before the start-up, so that the chains restart from them.

use super::super::CliError;
use super::super::merge::input_from_text;
use crate::files::{Placeholder, placeholder};
use crate::model::fingerprint::fingerprint;
use crate::model::{Design, Scenario, SeedFront, read_text};
use crate::optimize::checkpoint::SeedArchive;
use std::path::Path;

/// The archive a run starts from and its seed designs.
#[derive(Debug)]
pub(super) struct FromArchive {
    /// The file as a checkpoint keeps it.
    pub(super) archive: SeedArchive,
    /// Its solutions' designs, in file order.
    pub(super) designs: Vec<Design>,
}

impl FromArchive {
    /// What the archive's `[run]` table says of it.
    pub(super) fn seed_front(&self) -> SeedFront {
        SeedFront {
            path: self.archive.path.clone(),
            fingerprint: self.archive.fingerprint.clone(),
            checksum: self.archive.checksum.clone(),
            designs: self.designs.len(),
        }
    }
}

/// Reads archive file `path` (`--from`) for a run of `scenario` (of file `scenario_file`).
pub(super) fn read_from(
    path: &Path,
    scenario: &Scenario,
    scenario_file: &Path,
) -> Result<FromArchive, CliError> {
    let text = read_text(path)?;
    if text.is_empty() {
        let why = match placeholder(path) {
            Some(Placeholder::Held) => "a coopnav run still in progress holds it",
            _ => "the placeholder of a run that died before writing its archive",
        };
        return Err(CliError::input(format!(
            "--from {}: the file is empty (0 bytes; {why}), not an archive to start from",
            path.display()
        )));
    }
    let shown = path.display().to_string();
    from_text(text, &shown, shown.clone(), scenario, Some(scenario_file))
}

/// The archive a resumed run started from, read again from the checkpoint's copy of it
/// (`checkpoint`: the checkpoint file).
pub(super) fn from_copy(
    archive: &SeedArchive,
    checkpoint: &str,
    scenario: &Scenario,
) -> Result<FromArchive, CliError> {
    let shown = format!("{checkpoint} (its copy of {})", archive.path);
    from_text(
        archive.text.clone(),
        &shown,
        archive.path.clone(),
        scenario,
        None,
    )
}

/// The archive of text `text` (shown as `shown`, recorded as `path`), checked against
/// `scenario` as `merge` checks its inputs; refused when it holds no solution.
fn from_text(
    text: String,
    shown: &str,
    path: String,
    scenario: &Scenario,
    scenario_file: Option<&Path>,
) -> Result<FromArchive, CliError> {
    let print = fingerprint(scenario);
    let (archive, _, _) = input_from_text(&text, shown, scenario, &print, scenario_file, false)?;
    if archive.solutions.is_empty() {
        return Err(CliError::input(format!(
            "{shown}: the archive holds no solutions ([[solution]] tables): there is no design \
             to start from"
        )));
    }
    // `input_from_text` refused any other fingerprint: present, it is the scenario's.
    let recorded = toml::from_str::<toml::Table>(&text).ok().and_then(|t| {
        t.get("run")
            .and_then(|r| r.get("fingerprint"))
            .and_then(|f| f.as_str().map(str::to_string))
    });
    Ok(FromArchive {
        archive: SeedArchive::new(path, recorded, text),
        designs: archive.solutions.into_iter().map(|s| s.design).collect(),
    })
}
