//! The export prompt (`e`): a file name in the export directory, confirmation before
//! overwriting, and the design file with its objective values and requirements.

use crate::model::Scenario;
use crate::model::archive_file::{ArchiveFile, ArchivedSolution, RunInfo};
use crate::model::archive_file::{fmt_f64, write_objectives};
use crate::model::design::toml_string;
use crate::model::fingerprint::fingerprint;
use crate::worker::{ArchiveMember, RunState, Snapshot};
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
    /// The file is to be written (the prompt stays open until [`FileResult`] says how it went).
    Write(FileRequest),
}

/// The file work of the export, which the event loop performs (see [`perform`]) so that the
/// explorer's `update` does no I/O.
#[derive(Debug, Clone, PartialEq)]
pub enum FileRequest {
    /// Open `prompt` with the first name from `stem` that is free in `dir`.
    Open {
        /// The prompt, its name still empty.
        prompt: Box<ExportPrompt>,
        /// The name without `.toml`: `-2`, `-3` ... is appended while the file exists.
        stem: String,
        /// The export directory.
        dir: PathBuf,
    },
    /// Write `text` to `path` atomically, creating the export directory when missing;
    /// unless `overwrite`, an existing file is left alone and reported.
    Write {
        /// The file.
        path: PathBuf,
        /// Its contents.
        text: String,
        /// Replace the file when it exists.
        overwrite: bool,
    },
}

/// How a [`FileRequest`] went.
#[derive(Debug, Clone, PartialEq)]
pub enum FileResult {
    /// The prompt to show, its name filled in.
    Opened(Box<ExportPrompt>),
    /// The file was written.
    Written(PathBuf),
    /// The file exists and was not to be overwritten.
    Exists,
    /// The file could not be written: why.
    Failed(String),
}

/// Performs `request`: the only file-system access of the export.
pub fn perform(request: FileRequest) -> FileResult {
    match request {
        FileRequest::Open {
            mut prompt,
            stem,
            dir,
        } => {
            prompt.name = free_name(&stem, &dir);
            FileResult::Opened(prompt)
        }
        FileRequest::Write {
            path,
            text,
            overwrite,
        } => {
            if !overwrite && path.exists() {
                return FileResult::Exists;
            }
            write(&path, &text, overwrite)
        }
    }
}

/// Writes atomically; the export directory itself is created when missing (the name holds no
/// separator, so nothing else is).
fn write(path: &Path, text: &str, overwrite: bool) -> FileResult {
    if let Some(parent) = path.parent()
        && !parent.as_os_str().is_empty()
        && let Err(e) = std::fs::create_dir_all(parent)
    {
        return FileResult::Failed(format!("cannot create {}: {e}", parent.display()));
    }
    match crate::files::write_atomic(path, text, overwrite) {
        Ok(()) => FileResult::Written(path.to_path_buf()),
        Err(e) => FileResult::Failed(e.to_string()),
    }
}

/// `<stem>.toml`, with `-2`, `-3` ... appended while that file exists in `dir`.
fn free_name(stem: &str, dir: &Path) -> String {
    let mut name = format!("{stem}.toml");
    let mut k = 2;
    while dir.join(&name).exists() {
        name = format!("{stem}-{k}.toml");
        k += 1;
    }
    name
}

impl ExportPrompt {
    /// Opens a prompt for `member` (found under `scenario`) in `dir`, pre-filled with
    /// `design-<sensor cost>-<communication>-<computation>.toml` or the first free variant.
    pub fn design(member: &ArchiveMember, scenario: &Scenario, dir: &Path) -> FileRequest {
        let e = &member.evaluation;
        let stem = format!(
            "design-{:.0}-{:.2}-{:.0}",
            e.sensor_cost, e.communication_cost, e.computation_complexity
        );
        let prompt =
            ExportPrompt::opening(design_file(member, scenario), "selected design".to_string());
        prompt.open(stem, dir)
    }

    /// Opens a prompt in `dir` for the whole front as an archive file (docs/spec.md §7,
    /// readable by `coopnav evaluate --index`, `plot` and `tui --archive`), with a `[run]`
    /// table from the latest `snapshot` of the run of `seed`, when there is one.
    pub fn front(
        archive: &[ArchiveMember],
        scenario: &Scenario,
        dir: &Path,
        seed: u64,
        snapshot: Option<&Snapshot>,
    ) -> FileRequest {
        let solutions = archive
            .iter()
            .map(|m| ArchivedSolution::new(m.design.clone(), m.evaluation.objectives()))
            .collect();
        let run = snapshot.map(|s| RunInfo {
            fingerprint: fingerprint(scenario),
            complete: s.state == RunState::Finished,
            seed: Some(seed),
            evaluations: s.evaluated,
            elapsed_s: s.elapsed.as_secs_f64(),
            hypervolume: s.hypervolume,
            reference_point: s.reference_point,
            neighbourhood: scenario.optimizer.neighbourhood.key().to_string(),
            algorithm: scenario.optimizer.algorithm.run_note(),
            merged_from: Vec::new(),
            trusted: false,
            convergence: s.convergence.map(|v| (v.key().to_string(), v.sentence())),
            effort: (s.effort.0 != "default" && !s.effort.0.is_empty()).then(|| s.effort.0.clone()),
            stopped_by: None,
            margin: scenario.analysis.margin_note(),
            from: None,
        });
        let file = ArchiveFile::from_front(scenario, solutions, run);
        let prompt = ExportPrompt::opening(
            file.to_toml(scenario),
            format!("whole front: {} designs", archive.len()),
        );
        prompt.open(format!("front-{}", archive.len()), dir)
    }

    fn opening(text: String, what: String) -> Self {
        ExportPrompt {
            name: String::new(),
            confirm_overwrite: false,
            error: None,
            text,
            what,
        }
    }

    fn open(self, stem: String, dir: &Path) -> FileRequest {
        FileRequest::Open {
            prompt: Box::new(self),
            stem,
            dir: dir.to_path_buf(),
        }
    }

    /// The path the name stands for.
    pub fn path(&self, dir: &Path) -> PathBuf {
        dir.join(self.name.trim())
    }

    /// Enter: asks to write the file (the event loop reports when it exists).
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
        self.write(dir, false)
    }

    /// y (true) or n (false) while confirming.
    pub fn confirm(&mut self, yes: bool, dir: &Path) -> PromptOutcome {
        self.confirm_overwrite = false;
        if yes {
            self.write(dir, true)
        } else {
            self.error = Some("not overwritten; edit the name or Esc".to_string());
            PromptOutcome::Open
        }
    }

    fn write(&self, dir: &Path, overwrite: bool) -> PromptOutcome {
        PromptOutcome::Write(FileRequest::Write {
            path: self.path(dir),
            text: self.text.clone(),
            overwrite,
        })
    }

    /// Takes the result of writing: open still (confirming, or with the error) unless written.
    pub fn written(&mut self, result: &FileResult) {
        match result {
            FileResult::Exists => self.confirm_overwrite = true,
            FileResult::Failed(e) => self.error = Some(e.clone()),
            FileResult::Opened(_) | FileResult::Written(_) => {}
        }
    }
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
