//! The export prompt (`e`): a file name in the export directory, confirmation before
//! overwriting, and the design file with its objective values and requirements.

use crate::model::Scenario;
use crate::model::archive_file::{ArchiveFile, ArchivedSolution, RunInfo};
use crate::model::archive_file::{fmt_f64, write_objectives};
use crate::model::design::toml_string;
use crate::model::fingerprint::fingerprint;
use crate::worker::ArchiveMember;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The prompt's state.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportPrompt {
    /// The file name typed so far (in the export directory; path separators are refused).
    pub name: String,
    /// Waiting for y/n: the file exists.
    pub confirm_overwrite: bool,
    /// The last failure.
    pub error: Option<String>,
    /// The file's text, fixed when the prompt opened (the archive may move on meanwhile).
    pub text: String,
    /// What is exported, for the title ("selected design #4", "whole front: 12 designs").
    pub what: String,
}

/// What a key did to the prompt.
#[derive(Debug, Clone, PartialEq)]
pub enum PromptOutcome {
    /// Still open.
    Open,
    /// Closed without writing.
    Cancelled,
    /// The file was written.
    Written(PathBuf),
}

impl ExportPrompt {
    /// A prompt for `member` (found under `scenario`), pre-filled with a name that does not
    /// exist yet in `dir`.
    pub fn new(member: &ArchiveMember, scenario: &Scenario, dir: &Path) -> Self {
        ExportPrompt {
            name: default_name(member, dir),
            confirm_overwrite: false,
            error: None,
            text: design_file(member, scenario),
            what: "selected design".to_string(),
        }
    }

    /// A prompt for the whole front as an archive file (docs/spec.md §7, readable by `coopnav
    /// evaluate --index`, `plot` and `tui --archive`), with a `[run]` table when `run` gives
    /// (evaluations, elapsed, hypervolume, reference point).
    pub fn front(
        archive: &[ArchiveMember],
        scenario: &Scenario,
        dir: &Path,
        seed: u64,
        run: Option<(u64, std::time::Duration, f64, [f64; 3], bool)>,
    ) -> Self {
        let solutions = archive
            .iter()
            .map(|m| ArchivedSolution::new(m.design.clone(), m.evaluation.objectives()))
            .collect();
        let run = run.map(
            |(evaluations, elapsed, hypervolume, reference_point, complete)| RunInfo {
                fingerprint: fingerprint(scenario),
                complete,
                seed: Some(seed),
                evaluations,
                elapsed_s: elapsed.as_secs_f64(),
                hypervolume,
                reference_point,
                neighbourhood: scenario.optimizer.neighbourhood.key().to_string(),
                algorithm: scenario.optimizer.algorithm.run_note(),
                merged_from: Vec::new(),
            },
        );
        let file = ArchiveFile::from_front(scenario, solutions, run);
        let stem = format!("front-{}", archive.len());
        let mut name = format!("{stem}.toml");
        let mut k = 2;
        while dir.join(&name).exists() {
            name = format!("{stem}-{k}.toml");
            k += 1;
        }
        ExportPrompt {
            name,
            confirm_overwrite: false,
            error: None,
            text: file.to_toml(scenario),
            what: format!("whole front: {} designs", archive.len()),
        }
    }

    /// The path the name stands for.
    pub fn path(&self, dir: &Path) -> PathBuf {
        dir.join(self.name.trim())
    }

    /// Enter: writes the file, or asks for confirmation when it exists.
    pub fn submit(&mut self, dir: &Path) -> PromptOutcome {
        let name = self.name.trim();
        if name.is_empty() {
            self.error = Some("type a file name".to_string());
            return PromptOutcome::Open;
        }
        if name.contains(['/', '\\']) || name == "." || name == ".." {
            self.error = Some(format!(
                "a file name only (no / or \\): files go to {}; --export-dir picks another",
                dir.display()
            ));
            return PromptOutcome::Open;
        }
        let path = self.path(dir);
        if path.exists() {
            self.confirm_overwrite = true;
            return PromptOutcome::Open;
        }
        self.write(&path, false)
    }

    /// y (true) or n (false) while confirming.
    pub fn confirm(&mut self, yes: bool, dir: &Path) -> PromptOutcome {
        self.confirm_overwrite = false;
        if yes {
            let path = self.path(dir);
            self.write(&path, true)
        } else {
            self.error = Some("not overwritten; edit the name or Esc".to_string());
            PromptOutcome::Open
        }
    }

    /// Writes atomically; the export directory itself is created when missing (the name
    /// holds no separator, so nothing else is).
    fn write(&mut self, path: &Path, overwrite: bool) -> PromptOutcome {
        if let Some(parent) = path.parent()
            && !parent.as_os_str().is_empty()
            && let Err(e) = std::fs::create_dir_all(parent)
        {
            self.error = Some(format!("cannot create {}: {e}", parent.display()));
            return PromptOutcome::Open;
        }
        match crate::files::write_atomic(path, &self.text, overwrite) {
            Ok(()) => PromptOutcome::Written(path.to_path_buf()),
            Err(e) => {
                self.error = Some(e.to_string());
                PromptOutcome::Open
            }
        }
    }
}

/// `design-<sensor cost>-<communication>-<computation>.toml`, with `-2`, `-3` ... appended
/// when that file exists in `dir`.
pub fn default_name(member: &ArchiveMember, dir: &Path) -> String {
    let e = &member.evaluation;
    let stem = format!(
        "design-{:.0}-{:.2}-{:.0}",
        e.sensor_cost, e.communication_cost, e.computation_complexity
    );
    let mut name = format!("{stem}.toml");
    let mut k = 2;
    while dir.join(&name).exists() {
        name = format!("{stem}-{k}.toml");
        k += 1;
    }
    name
}

/// The docs/spec.md §2 design file of `member`, with its objective values as keys and the
/// requirements and weights it was found for as keys and comments.
pub fn design_file(member: &ArchiveMember, scenario: &Scenario) -> String {
    let e = &member.evaluation;
    let mut extra = String::new();
    let _ = writeln!(extra, "# Exported by the coopnav explorer.");
    write_objectives(&mut extra, e.objectives());
    let _ = writeln!(extra, "feasible = {}", e.feasible());
    let _ = writeln!(
        extra,
        "# Found for these requirements (Req diagonal) and weights:"
    );
    let names: Vec<String> = scenario
        .baselines
        .iter()
        .map(|b| toml_string(&b.name))
        .collect();
    let reqs: Vec<String> = scenario
        .baselines
        .iter()
        .map(|b| {
            let v: Vec<String> = b.requirement.iter().map(|&r| fmt_f64(r)).collect();
            format!("[{}]", v.join(", "))
        })
        .collect();
    let weights: Vec<String> = scenario
        .baselines
        .iter()
        .map(|b| fmt_f64(b.weight))
        .collect();
    let _ = writeln!(extra, "found_for_baselines = [{}]", names.join(", "));
    let _ = writeln!(extra, "found_for_requirements = [{}]", reqs.join(", "));
    let _ = writeln!(extra, "found_for_weights = [{}]", weights.join(", "));
    for (b, be) in e.baselines.iter().enumerate() {
        let _ = writeln!(
            extra,
            "# {}: {}, communication {}, computation {}, worst ratio {:.4}",
            scenario.baselines.get(b).map_or("?", |x| x.name.as_str()),
            be.architecture.name(),
            be.communication_cost,
            be.computation_complexity,
            be.worst_ratio
        );
    }
    member.design.to_toml(scenario, &extra)
}
