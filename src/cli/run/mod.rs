//! `coopnav run`: the optimizer headless; writes the archive (docs/spec.md §7 plus a `[run]`
//! table).
//!
//! Rooms: `plan` is what a run starts from (a scenario file or a checkpoint), `progress` what
//! it shows on stderr while it runs, `summary` what it prints at the end; this file makes the
//! run and writes its checkpoints and its archive.

mod flags;
mod plan;
mod progress;
mod recorded;
mod summary;

use super::interrupt::{Interrupt, exit_code, signal_name};
use super::{CliError, CliResult, RunArgs, output};
use crate::files::{Destination, WriteError, same_file, write_fallback};
use crate::model::fingerprint::fingerprint;
use crate::model::{Algorithm, ArchiveFile, ArchivedSolution, RunInfo, objective_order};
use crate::optimize::{AnnealError, AnnealOptions, Annealer, Solution, hypervolume};
use plan::{Plan, checkpoint_text, fresh_plan, resume_plan};
use progress::Bar;
use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};
use summary::Summary;

/// Seconds between two checkpoints when `--checkpoint-every` is not given.
const CHECKPOINT_EVERY: f64 = 300.0;

/// Runs the command.
pub fn run(args: RunArgs) -> CliResult {
    let interrupt = Interrupt::install()?;
    let plan = match &args.resume {
        Some(path) => resume_plan(path, &args)?,
        None => fresh_plan(&args)?,
    };
    flags::check_flags(&args, &plan)?;
    let (mut out, checkpoint) = claim(&plan, args.force)?;
    if let (Some(resumed), Some(out)) = (&args.resume, &plan.recorded_out) {
        eprintln!(
            "coopnav: resuming {}; the archive goes to {out}",
            resumed.display()
        );
    }
    let start = Instant::now();
    let bar = Bar::new();
    let mut annealer = make_annealer(&plan, &args, &bar)?;
    // From here on a signal stops the analyses of the step in progress.
    annealer.set_cancel(Some(interrupt.cancel_flag().clone()));
    let reference = plan
        .reference_point
        .unwrap_or_else(|| annealer.reference_point());
    let mut session = Session {
        plan: &plan,
        checkpoint,
        every: Duration::from_secs_f64(args.checkpoint_every.unwrap_or(CHECKPOINT_EVERY)),
        start,
        bar,
        reference,
    };
    let stopped = session.anneal(&mut annealer, &interrupt)?;
    let elapsed = session.finish(&annealer)?;
    let members = ranked_members(&annealer);
    let hv = hypervolume(&annealer.archive().points(), reference);
    let file = archive_file(&plan, &annealer, &members, reference, elapsed, hv);
    if let Some(dest) = &mut out {
        save(dest, &file.to_toml(&plan.scenario), "archive")?;
    }
    let summary = Summary {
        scenario: &plan.scenario,
        annealer: &annealer,
        members: &members,
        seed: plan.seed,
        neighbourhood: plan.neighbourhood,
        elapsed,
        reference,
        hypervolume: hv,
        complete: annealer.finished(),
    };
    print_summary(&summary, &plan, args.json)?;
    match stopped {
        None => Ok(()),
        Some(sig) => Err(interrupted(sig, &annealer, members.len(), &plan)),
    }
}

/// Claims the archive and checkpoint files before any work, so that an unwritable or busy
/// destination is refused now, not after hours of annealing.
fn claim(plan: &Plan, force: bool) -> Result<(Option<Destination>, Option<Destination>), CliError> {
    if let (Some(o), Some(c)) = (&plan.out, &plan.checkpoint)
        && same_file(o, c)
    {
        return Err(CliError::input(format!(
            "the checkpoint and the archive are the same file (--out {}, --checkpoint {}); \
             give them different files",
            o.display(),
            c.display()
        )));
    }
    let out = match &plan.out {
        Some(p) => Some(Destination::claim(p, force || plan.own_out).map_err(write_error)?),
        None => None,
    };
    let checkpoint = match &plan.checkpoint {
        Some(p) => Some(Destination::claim(p, force || plan.own_checkpoint).map_err(write_error)?),
        None => None,
    };
    Ok((out, checkpoint))
}

/// The annealer of the plan: a new run, or the checkpoint's state resumed.
fn make_annealer(plan: &Plan, args: &RunArgs, bar: &Bar) -> Result<Annealer, CliError> {
    let scenario = &plan.scenario;
    // No cancel flag while the run is made: a signal during the check of the richest design
    // (or the re-evaluation of a resumed archive) waits for it, so that the run can then save
    // what a stopped run saves (an empty, incomplete archive; a checkpoint to resume from).
    let options = AnnealOptions {
        threads: flags::thread_count(args.threads),
        ..AnnealOptions::new(plan.seed, plan.neighbourhood)
    };
    bar.note(&format!(
        "scenario `{}`: checking that the richest design meets the requirements",
        scenario.name
    ));
    match &plan.state {
        None => Annealer::new(scenario, options)
            .map_err(|e| CliError::failure(format!("scenario `{}`: {e}", scenario.name))),
        Some(state) => Annealer::resume(scenario, options, state).map_err(|e| {
            CliError::input(format!(
                "{}: cannot resume: {e}",
                args.resume.as_deref().unwrap_or(Path::new("")).display()
            ))
        }),
    }
}

/// A run being made: its plan, its checkpoint file and its clock.
struct Session<'a> {
    plan: &'a Plan,
    checkpoint: Option<Destination>,
    /// Time between two checkpoints.
    every: Duration,
    start: Instant,
    bar: Bar,
    /// The hypervolume reference point.
    reference: [f64; 3],
}

impl Session<'_> {
    /// Steps `annealer` until its schedule ends or a signal arrives (the signal), writing a
    /// checkpoint every [`Session::every`].
    fn anneal(
        &mut self,
        annealer: &mut Annealer,
        interrupt: &Interrupt,
    ) -> Result<Option<i32>, CliError> {
        let mut last_checkpoint = Instant::now();
        loop {
            self.bar
                .update(annealer, self.reference, self.start.elapsed(), false);
            if let Some(sig) = interrupt.received() {
                return Ok(Some(sig));
            }
            if let Some(dest) = &mut self.checkpoint
                && last_checkpoint.elapsed() >= self.every
            {
                let elapsed = self.plan.prior_elapsed + self.start.elapsed();
                save(
                    dest,
                    &checkpoint_text(self.plan, annealer, elapsed),
                    "checkpoint",
                )?;
                last_checkpoint = Instant::now();
            }
            match annealer.step() {
                Ok(true) => {}
                Ok(false) => return Ok(None),
                // Only a signal sets the cancel flag; the loop's next turn sees it.
                Err(AnnealError::Cancelled) => {}
                Err(e) => {
                    self.bar.clear();
                    return Err(CliError::failure(format!(
                        "scenario `{}`: {e}",
                        self.plan.scenario.name
                    )));
                }
            }
        }
    }

    /// Removes the bar and writes the last checkpoint; the run's whole time, resumed parts
    /// included.
    fn finish(&mut self, annealer: &Annealer) -> Result<Duration, CliError> {
        let elapsed = self.plan.prior_elapsed + self.start.elapsed();
        self.bar.update(annealer, self.reference, elapsed, true);
        if let Some(dest) = &mut self.checkpoint {
            save(
                dest,
                &checkpoint_text(self.plan, annealer, elapsed),
                "checkpoint",
            )?;
        }
        Ok(elapsed)
    }
}

/// The archive's solutions in objective order.
fn ranked_members(annealer: &Annealer) -> Vec<&Solution> {
    let mut members: Vec<&Solution> = annealer
        .archive()
        .members()
        .iter()
        .map(|m| &m.item)
        .collect();
    members.sort_by(|a, b| objective_order(&a.evaluation.objectives(), &b.evaluation.objectives()));
    members
}

/// The archive file of the run: its front and its `[run]` table.
fn archive_file(
    plan: &Plan,
    annealer: &Annealer,
    members: &[&Solution],
    reference: [f64; 3],
    elapsed: Duration,
    hv: f64,
) -> ArchiveFile {
    let scenario = &plan.scenario;
    let solutions = members
        .iter()
        .map(|m| ArchivedSolution::new(m.design.clone(), m.evaluation.objectives()))
        .collect();
    let run = RunInfo {
        fingerprint: fingerprint(scenario),
        complete: annealer.finished(),
        seed: Some(plan.seed),
        evaluations: annealer.stats().evaluations,
        elapsed_s: elapsed.as_secs_f64(),
        hypervolume: hv,
        reference_point: reference,
        neighbourhood: plan.neighbourhood.key().to_string(),
        algorithm: scenario.optimizer.algorithm.run_note(),
        merged_from: Vec::new(),
        trusted: false,
    };
    ArchiveFile::from_front(scenario, solutions, Some(run))
}

/// Prints the summary on stdout (JSON with `json`), after a note on stderr when nothing was
/// saved.
fn print_summary(summary: &Summary, plan: &Plan, json: bool) -> CliResult {
    if plan.out.is_none() {
        eprintln!("coopnav: note: nothing was saved; pass --out FILE to write the archive");
    }
    if json {
        output::print(&format!("{}\n", summary.json(plan.out.as_deref())))
    } else {
        let mut text = summary.text();
        if let Some(out) = &plan.out {
            let _ = writeln!(
                text,
                "wrote {} solutions to {}",
                summary.members.len(),
                out.display()
            );
        }
        output::print(&text)
    }
}

/// The error of a run stopped by signal `sig` (exit 128 + sig).
fn interrupted(sig: i32, a: &Annealer, saved: usize, plan: &Plan) -> CliError {
    let p = a.progress();
    let unit = match a.algorithm() {
        Algorithm::Annealing => "level",
        Algorithm::Nsga2 => "generation",
    };
    let mut message = format!(
        "interrupted by {} at {unit} {} of {}",
        signal_name(sig),
        p.level,
        p.total_levels
    );
    if let Some(out) = &plan.out {
        let _ = write!(
            message,
            "; the archive so far ({saved} solutions, marked incomplete) is in {}",
            out.display()
        );
    }
    if let Some(c) = &plan.checkpoint {
        let _ = write!(
            message,
            "; continue with `coopnav run --resume {}`",
            c.display()
        );
    }
    CliError {
        message,
        code: exit_code(sig),
    }
}

/// Every problem with an output file is the user's to fix (exit 2): a busy, unwritable or
/// non-regular destination, a full disk.
fn write_error(e: WriteError) -> CliError {
    CliError::input(e.to_string())
}

/// Writes `text` to a claimed destination; when that fails, saves it under a fallback path
/// and says where in the error.
fn save(dest: &mut Destination, text: &str, what: &str) -> CliResult {
    let Err(e) = dest.write(text) else {
        return Ok(());
    };
    let rescued = match write_fallback(std::path::Path::new(dest.shown()), text) {
        Some(p) => format!("; the {what} was saved to {} instead", p.display()),
        None => format!("; the {what} could not be saved anywhere else either"),
    };
    Err(CliError::input(format!("{e}{rescued}")))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_failed_final_write_saves_the_archive_elsewhere_and_says_where() {
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let mut dest = Destination::claim(&sub.join("a.toml"), false).unwrap();
        // The directory disappears during the run: the final write fails.
        std::fs::remove_dir_all(&sub).unwrap();
        let e = save(&mut dest, "archive text", "archive").unwrap_err();
        assert_eq!(e.code, 2);
        let (_, rescued) = e.message.split_once("was saved to ").unwrap();
        let rescued = std::path::PathBuf::from(rescued.trim_end_matches(" instead"));
        assert_eq!(std::fs::read_to_string(&rescued).unwrap(), "archive text");
        std::fs::remove_file(rescued).unwrap();
    }
}
