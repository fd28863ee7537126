//! The checkpoint of an exact search (docs/spec.md#exact-checkpoints): its file form (JSON,
//! every float exact, sealed by an FNV-1a `checksum` as `run`'s checkpoints are) and what a
//! resume reads from it.

use crate::cli::CliError;
use crate::files::placeholder;
use crate::model::fingerprint::fingerprint;
use crate::model::{Scenario, read_text};
use crate::optimize::checkpoint::{seal, unseal};
use crate::optimize::exact::ExactState;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` value of an exact search's checkpoint.
pub const FORMAT: &str = "coopnav-exact-checkpoint";
/// The version of the file form written by this coopnav.
pub const VERSION: u32 = 1;

/// A checkpoint file's contents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExactCheckpoint {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    pub fingerprint: String,
    /// The scenario file's absolute path, and its text.
    pub scenario_path: String,
    pub scenario_text: String,
    /// The archive file's absolute path.
    pub out: String,
    /// The part (1-based) of `parts`.
    pub part: u64,
    pub parts: u64,
    /// A hypervolume reference point given on the command line.
    pub reference_point: Option<[f64; 3]>,
    /// Wall and CPU seconds of the search before this checkpoint (all sessions).
    pub wall_s: f64,
    pub cpu_s: f64,
    pub state: ExactState,
}

impl ExactCheckpoint {
    /// The file text, sealed by its checksum.
    pub fn to_json(&self) -> String {
        // Plain data with string keys: serialising it into a string cannot fail.
        seal(serde_json::to_string(self).unwrap_or_default())
    }

    /// Reads a checkpoint's text: its checksum, format and version, and the times.
    pub fn from_json(text: &str) -> Result<Self, String> {
        unseal(text)?;
        let mut value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| format!("the checkpoint is damaged: not JSON ({e})"))?;
        if let Some(m) = value.as_object_mut() {
            m.remove("checksum");
        }
        let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
        if format != FORMAT {
            return Err(format!(
                "not a checkpoint of `coopnav exact` (format `{format}`, expected `{FORMAT}`)"
            ));
        }
        let ck: Self =
            serde_json::from_value(value).map_err(|e| format!("the checkpoint is damaged: {e}"))?;
        if ck.version != VERSION {
            return Err(format!(
                "a checkpoint of version {}; this coopnav reads version {VERSION}",
                ck.version
            ));
        }
        let time = |t: f64| (0.0..=crate::optimize::checkpoint::MAX_ELAPSED_S).contains(&t);
        if !time(ck.wall_s) || !time(ck.cpu_s) {
            return Err("the checkpoint is damaged: `wall_s` or `cpu_s` is not a time".into());
        }
        Ok(ck)
    }

    /// The search's SCs are all decided: the resume only writes the archive again.
    pub fn finished(&self) -> bool {
        let c = &self.state.counts;
        c.sc_searched + c.sc_no_design + c.sc_bounded == c.sc_owned
    }
}

/// A checkpoint read for a resume, with its scenario.
pub struct Resumed {
    pub checkpoint: ExactCheckpoint,
    pub scenario: Scenario,
}

/// Reads the checkpoint `path`; refuses (one line, exit 2) an empty, damaged or foreign one,
/// one of another scenario than `scenario_file`, or of another part than `part`.
pub fn read(
    path: &Path,
    scenario_file: Option<&Path>,
    part: Option<(u64, u64)>,
) -> Result<Resumed, CliError> {
    let shown = path.display().to_string();
    let text = read_text(path)?;
    if text.is_empty() {
        let busy = placeholder(path) == Some(crate::files::Placeholder::Held);
        return Err(CliError::input(if busy {
            format!("{shown} is empty and held by a coopnav exact still in its start-up")
        } else {
            format!(
                "{shown} is empty: the placeholder of a search that died before its first \
                 checkpoint; start it again with the same --out and --checkpoint"
            )
        }));
    }
    let ck =
        ExactCheckpoint::from_json(&text).map_err(|e| CliError::input(format!("{shown}: {e}")))?;
    let dir = Path::new(&ck.scenario_path).parent();
    let label = format!("{shown} (its copy of {})", ck.scenario_path);
    let (scenario, _) = Scenario::from_toml_str_beside(&ck.scenario_text, &label, dir)?;
    if fingerprint(&scenario) != ck.fingerprint {
        return Err(CliError::input(format!(
            "{shown}: the checkpoint's scenario does not match its fingerprint: the checkpoint \
             is damaged, or a file the scenario names has changed"
        )));
    }
    if let Some(file) = scenario_file {
        let given = crate::cli::load_scenario(Some(file))?;
        if fingerprint(&given) != ck.fingerprint {
            return Err(CliError::input(format!(
                "{shown}: a checkpoint of another scenario (fingerprint {}; {} has {})",
                ck.fingerprint,
                file.display(),
                fingerprint(&given)
            )));
        }
    }
    if let Some((k, m)) = part.filter(|&p| p != (ck.part, ck.parts)) {
        return Err(CliError::input(format!(
            "{shown}: a checkpoint of part {}/{}, not of part {k}/{m}",
            ck.part, ck.parts
        )));
    }
    Ok(Resumed {
        checkpoint: ck,
        scenario,
    })
}

/// Refuses to let the resume of `ck` replace `out` (its recorded archive) unless it is the
/// search's own: missing, an empty placeholder, its incomplete archive (the fingerprint and
/// part, `complete = false`), or its complete one when the checkpoint is finished.
pub fn check_own_archive(out: &Path, ck: &ExactCheckpoint) -> Result<(), CliError> {
    let Ok(meta) = std::fs::metadata(out) else {
        return Ok(());
    };
    if !meta.is_file() || placeholder(out).is_some() {
        return Ok(());
    }
    let held = match read_text(out) {
        Ok(text) => what_archive_holds(&text, ck),
        Err(e) => Some(format!("a file that cannot be read ({})", e.message)),
    };
    match held {
        None => Ok(()),
        Some(what) => Err(CliError::input(format!(
            "{} holds {what}, not this search's incomplete archive; refusing to replace it: \
             pass --force to replace it, or --out FILE to write the archive elsewhere",
            out.display()
        ))),
    }
}

/// What the archive text holds when it is not the search's own; `None` when it is.
fn what_archive_holds(text: &str, ck: &ExactCheckpoint) -> Option<String> {
    let Ok(table) = text.parse::<toml::Table>() else {
        return Some("something that is not a coopnav archive (not TOML)".into());
    };
    let cert = table.get("certificate").and_then(|c| c.as_table());
    let Some(cert) = cert else {
        return Some("something that is not an exact search's archive (no [certificate])".into());
    };
    let print = cert.get("fingerprint").and_then(|f| f.as_str());
    if print != Some(ck.fingerprint.as_str()) {
        return Some(format!(
            "an archive of another scenario (fingerprint {}; this search's is {})",
            print.unwrap_or("none"),
            ck.fingerprint
        ));
    }
    let parts = cert.get("parts").and_then(|p| p.as_integer());
    let present = cert.get("parts_present").and_then(|p| p.as_array());
    let own_part = present.is_some_and(|a| {
        a.len() == 1 && a[0].as_integer().and_then(|k| u64::try_from(k).ok()) == Some(ck.part)
    });
    if parts.and_then(|p| u64::try_from(p).ok()) != Some(ck.parts) || !own_part {
        return Some(format!(
            "an archive of other parts than part {}/{}",
            ck.part, ck.parts
        ));
    }
    match cert.get("complete").and_then(|c| c.as_bool()) {
        Some(false) => None,
        Some(true) if ck.finished() => None,
        _ => Some("a complete archive, but this search is not finished".into()),
    }
}

/// Where the checkpoint records `path`: absolute, so a resume from any directory finds it.
pub fn to_record(path: &Path) -> String {
    crate::files::absolute(path)
        .unwrap_or_else(|| PathBuf::from(path))
        .display()
        .to_string()
}
