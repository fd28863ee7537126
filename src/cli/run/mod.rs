//! `coopnav run`: the optimizer headless; writes the archive (docs/spec.md §7 plus a `[run]`
//! table).
//!
//! Rooms: `plan` is what a run starts from (a scenario file or a checkpoint), `progress` what
//! it shows on stderr while it runs, `summary` what it prints at the end; this file makes the
//! run and writes its checkpoints and its archive.

mod flags;
pub(crate) mod flight_check;
mod from;
mod margin;
mod plan;
mod progress;
mod recorded;
mod summary;

use super::interrupt::{Interrupt, exit_code, signal_name};
use super::{CliError, CliResult, RunArgs, output};
use crate::files::{Destination, WriteError, same_file, write_fallback};
use crate::model::Effort;
use crate::model::fingerprint::fingerprint;
use crate::model::{Algorithm, ArchiveFile, ArchivedSolution, RunInfo, Scenario, objective_order};
use crate::optimize::annealer::{MAX_LEVELS, level_cap_cuts};
use crate::optimize::convergence::{HypervolumeCurve, Verdict};
use crate::optimize::store::DEFAULT_STORE_BYTES;
use crate::optimize::{AnnealError, AnnealOptions, Annealer, Phase, Solution, Store, hypervolume};
use plan::{Plan, checkpoint_text, fresh_plan, resume_plan, startup_checkpoint_text};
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
    warn_of_level_cap(&plan);
    let (mut out, checkpoint) = claim(&plan, args.force)?;
    let start = Instant::now();
    let bar = Bar::new();
    let mut annealer = make_annealer(&plan, &args, &bar)?;
    // Said once the checkpoint has passed every check, so that a refusal stays one line.
    if let (Some(resumed), Some(out)) = (&args.resume, &plan.recorded_out) {
        eprintln!(
            "coopnav: resuming {}; the archive goes to {out}",
            resumed.display()
        );
    }
    // From here on a signal stops the analyses of the step in progress.
    annealer.set_cancel(Some(interrupt.cancel_flag().clone()));
    let reference = plan
        .reference_point
        .unwrap_or_else(|| annealer.reference_point());
    let mut session = Session {
        plan: &plan,
        checkpoint,
        // Past Duration's range (centuries): no periodic checkpoint, as for any long period.
        every: Duration::try_from_secs_f64(args.checkpoint_every.unwrap_or(CHECKPOINT_EVERY))
            .unwrap_or(Duration::MAX),
        start,
        bar,
        reference,
        curve: plan.curve.clone(),
        limits: Limits {
            evaluations: args.max_evaluations,
            time: args
                .time_limit
                .and_then(|t| Duration::try_from_secs_f64(t).ok()),
        },
        stopped_by: None,
    };
    let stopped = match session.anneal(&mut annealer, &interrupt)? {
        Stop::Ended => None,
        Stop::Signal(sig) => Some(sig),
        Stop::CheckpointFailed(e) => {
            let elapsed = session.plan.prior_elapsed + session.start.elapsed();
            session.bar.clear();
            let ended = session.ending(&annealer, elapsed);
            return Err(checkpoint_failed(e, &plan, &annealer, out, &ended));
        }
    };
    let elapsed = session.finish(&annealer)?;
    let members = ranked_members(&annealer);
    let ended = session.ending(&annealer, elapsed);
    let mut file = archive_file(&plan, &annealer, &members, &ended);
    let (tables, stopped) = match (args.flight_check, stopped) {
        (Some(mode), None) => fly_front(&plan.scenario, &mut file, mode, &interrupt, reference),
        _ => (String::new(), stopped),
    };
    let hv = file
        .run
        .as_ref()
        .map_or(ended.hypervolume, |r| r.hypervolume);
    if let Some(dest) = &mut out {
        save(dest, &file.to_toml_with(&plan.scenario, &tables), "archive")?;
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
        complete: ended.complete,
        effort: plan.effort,
        file_inner: plan.file_inner,
        verdict: ended.verdict,
        stopped_by: ended.stopped_by,
    };
    print_summary(&summary, &plan, args.json)?;
    match stopped {
        None => Ok(()),
        Some(sig) => Err(interrupted(sig, &annealer, members.len(), &plan)),
    }
}

/// Warns when the scenario's schedule is longer than the annealer's level cap.
fn warn_of_level_cap(plan: &Plan) {
    let o = &plan.scenario.optimizer;
    if level_cap_cuts(o.initial_temperature, o.min_temperature, o.cooling) {
        eprintln!(
            "coopnav: warning: scenario `{}`: cooling from optimizer.initial_temperature to \
             optimizer.min_temperature takes more than {MAX_LEVELS} levels; the run stops at \
             {MAX_LEVELS} and its archive says complete = false",
            plan.scenario.name
        );
    }
}

/// Whether the run did the whole schedule the scenario asks for: it finished, and the level
/// cap did not cut it short.
fn complete(annealer: &Annealer) -> bool {
    annealer.finished() && !annealer.level_capped()
}

/// Claims the archive and checkpoint files before any work, so that an unwritable or busy
/// destination is refused now, not after hours of annealing; writes the start-up checkpoint.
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
    let mut checkpoint = match &plan.checkpoint {
        Some(p) => Some(Destination::claim(p, force || plan.own_checkpoint).map_err(write_error)?),
        None => None,
    };
    // A claimed checkpoint file is empty: one to resume from is written at once, so that a run
    // killed before its first periodic checkpoint (SIGKILL, a node failure) leaves a valid
    // one. The file being resumed already is one.
    if let Some(dest) = &mut checkpoint
        && !plan.own_checkpoint
    {
        save(dest, &startup_checkpoint_text(plan), "checkpoint")?;
    }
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
    let seeds = plan.from.as_ref().map_or(&[][..], |f| &f.designs[..]);
    let mut note = format!(
        "scenario `{}`: checking that the richest design meets the requirements",
        scenario.name
    );
    if let Some(f) = &plan.from {
        let _ = write!(
            note,
            ", re-evaluating the {} designs of {}",
            seeds.len(),
            f.archive.path
        );
    }
    bar.note(&note);
    let failed = |e| CliError::failure(format!("scenario `{}`: {e}", scenario.name));
    match &plan.state {
        // Without seeds, `Annealer::new`.
        None => {
            let store = Store::new(scenario, DEFAULT_STORE_BYTES);
            Annealer::warm_started(scenario, options, seeds, store).map_err(|e| failed(e.error))
        }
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
    /// The hypervolume at the end of levels (the convergence verdict's evidence).
    curve: HypervolumeCurve,
    limits: Limits,
    /// The limit that ended the annealing early, if one did.
    stopped_by: Option<&'static str>,
}

/// The limits of `--max-evaluations` and `--time-limit`.
struct Limits {
    evaluations: Option<u64>,
    time: Option<Duration>,
}

/// How a run ended: what its archive's `[run]` table and its summary say.
struct Ending {
    elapsed: Duration,
    reference: [f64; 3],
    hypervolume: f64,
    /// The whole schedule ran: no signal, no limit, no level cap.
    complete: bool,
    verdict: Verdict,
    stopped_by: Option<&'static str>,
}

/// Why [`Session::anneal`] stopped.
enum Stop {
    /// The schedule ended.
    Ended,
    /// This signal arrived.
    Signal(i32),
    /// A periodic checkpoint could not be written (the error says where it was saved).
    CheckpointFailed(CliError),
}

impl Session<'_> {
    /// Steps `annealer` until its schedule ends, a signal arrives or a checkpoint cannot be
    /// written, writing a checkpoint every [`Session::every`].
    fn anneal(&mut self, annealer: &mut Annealer, interrupt: &Interrupt) -> Result<Stop, CliError> {
        let mut last_checkpoint = Instant::now();
        loop {
            self.bar
                .update(annealer, self.reference, self.start.elapsed(), false);
            if let Some(sig) = interrupt.received() {
                return Ok(Stop::Signal(sig));
            }
            if let Some(dest) = &mut self.checkpoint
                && last_checkpoint.elapsed() >= self.every
            {
                let elapsed = self.plan.prior_elapsed + self.start.elapsed();
                let text = checkpoint_text(self.plan, annealer, &self.curve, elapsed);
                if let Err(e) = save(dest, &text, "checkpoint") {
                    return Ok(Stop::CheckpointFailed(e));
                }
                last_checkpoint = Instant::now();
            }
            match annealer.step() {
                Ok(true) => self.observe(annealer),
                Ok(false) => return Ok(Stop::Ended),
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

    /// Records the hypervolume at the end of each level, and ends the annealing once a limit
    /// is reached: the evaluation limit only at a level's end, which no timing moves.
    fn observe(&mut self, annealer: &mut Annealer) {
        if annealer.phase() == Phase::Sampling {
            return;
        }
        let reference = self.reference;
        let before = self.curve.points.len();
        self.curve.record(annealer.level(), || {
            hypervolume(&annealer.archive().points(), reference)
        });
        if annealer.phase() != Phase::Annealing || self.stopped_by.is_some() {
            return;
        }
        let level_ended = self.curve.points.len() > before;
        if level_ended
            && let Some(n) = self.limits.evaluations
            && annealer.stats().evaluations >= n
        {
            self.stopped_by = Some("max evaluations");
        } else if let Some(t) = self.limits.time
            && self.start.elapsed() >= t
        {
            self.stopped_by = Some("time limit");
        }
        if self.stopped_by.is_some() {
            annealer.end_schedule();
        }
    }

    /// What the run's end says of it after `elapsed` in all.
    fn ending(&self, annealer: &Annealer, elapsed: Duration) -> Ending {
        let hv = hypervolume(&annealer.archive().points(), self.reference);
        Ending {
            elapsed,
            reference: self.reference,
            hypervolume: hv,
            complete: complete(annealer) && self.stopped_by.is_none(),
            verdict: self.curve.verdict(hv, annealer.analyses_per_gene()),
            stopped_by: self.stopped_by,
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
                &checkpoint_text(self.plan, annealer, &self.curve, elapsed),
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

/// `run --flight-check`: flies the front of `file`, drops what `mode` drops (and then gives
/// the archive the hypervolume of what is left), and gives the `[flight_check]` table, or
/// no table and the signal that interrupted it.
fn fly_front(
    scenario: &Scenario,
    file: &mut ArchiveFile,
    mode: flight_check::FlightCheck,
    interrupt: &Interrupt,
    reference: [f64; 3],
) -> (String, Option<i32>) {
    let cancel = interrupt.cancel_flag().shared();
    let before = file.solutions.len();
    let Some(checked) = flight_check::check(scenario, file, mode, &cancel) else {
        eprintln!("coopnav: the flight check was interrupted; the archive has none");
        return (String::new(), interrupt.received());
    };
    // Recomputed only when the front changed, so a marked archive keeps the run's own bits.
    if file.solutions.len() < before {
        let points: Vec<[f64; 3]> = file.solutions.iter().map(|s| s.objectives()).collect();
        if let Some(run) = &mut file.run {
            run.hypervolume = hypervolume(&points, reference);
        }
    }
    (checked.table(), None)
}

/// The archive file of the run: its front and its `[run]` table.
fn archive_file(
    plan: &Plan,
    annealer: &Annealer,
    members: &[&Solution],
    ended: &Ending,
) -> ArchiveFile {
    let scenario = &plan.scenario;
    let solutions = members
        .iter()
        .map(|m| ArchivedSolution::new(m.design.clone(), m.evaluation.objectives()))
        .collect();
    let run = RunInfo {
        fingerprint: fingerprint(scenario),
        complete: ended.complete,
        seed: Some(plan.seed),
        evaluations: annealer.stats().evaluations,
        elapsed_s: ended.elapsed.as_secs_f64(),
        hypervolume: ended.hypervolume,
        reference_point: ended.reference,
        neighbourhood: plan.neighbourhood.key().to_string(),
        algorithm: scenario.optimizer.algorithm.run_note(),
        merged_from: Vec::new(),
        trusted: false,
        convergence: Some((ended.verdict.key().into(), ended.verdict.sentence())),
        effort: (plan.effort != Effort::Default).then(|| plan.effort.key()),
        stopped_by: ended.stopped_by.map(str::to_string),
        margin: scenario.analysis.margin_note(),
        from: plan.from.as_ref().map(from::FromArchive::seed_front),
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

/// The error of a run whose periodic checkpoint could not be written (`e`, saying where the
/// checkpoint went instead): the archive so far is written to `out` first (or rescued), and
/// the error says where it is.
fn checkpoint_failed(
    e: CliError,
    plan: &Plan,
    annealer: &Annealer,
    out: Option<Destination>,
    ended: &Ending,
) -> CliError {
    let p = annealer.progress();
    let mut message = format!(
        "{}; the run stopped at level {} of {}",
        e.message, p.level, p.total_levels
    );
    if let Some(mut dest) = out {
        let members = ranked_members(annealer);
        let file = archive_file(plan, annealer, &members, ended);
        match save(&mut dest, &file.to_toml(&plan.scenario), "archive") {
            Ok(()) => {
                let _ = write!(
                    message,
                    "; the archive so far ({} solutions, marked incomplete) is in {}",
                    members.len(),
                    dest.shown()
                );
            }
            Err(a) => {
                let _ = write!(message, "; {}", a.message);
            }
        }
    }
    CliError::input(message)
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
