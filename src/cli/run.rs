//! `coopnav run`: the optimizer headless; writes the archive (docs/spec.md §7 plus a `[run]` table).

use super::interrupt::{Interrupt, exit_code, signal_name};
use super::{CliError, CliResult, RunArgs, output};
use crate::eval::Architecture;
use crate::files::{Destination, WriteError, write_fallback};
use crate::model::fingerprint::{differences, fingerprint};
use crate::model::read_text;
use crate::model::{
    Algorithm, ArchiveFile, ArchivedSolution, Neighbourhood, RunInfo, Scenario, objective_order,
};
use crate::optimize::checkpoint::{self, AnnealerState, Checkpoint};
use crate::optimize::{
    AnnealError, AnnealOptions, Annealer, Phase, Progress, Solution, hypervolume,
};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Seconds between progress updates on a terminal.
const PROGRESS_EVERY: Duration = Duration::from_millis(200);

/// What a run starts from: a scenario file, or a checkpoint.
struct Plan {
    scenario: Scenario,
    scenario_path: String,
    scenario_text: String,
    seed: u64,
    neighbourhood: Neighbourhood,
    reference_point: Option<[f64; 3]>,
    out: Option<PathBuf>,
    /// The out file belongs to the run being resumed (it may hold its incomplete archive).
    own_out: bool,
    checkpoint: Option<PathBuf>,
    /// The checkpoint file is the one being resumed.
    own_checkpoint: bool,
    prior_elapsed: Duration,
    state: Option<AnnealerState>,
}

/// Runs the command.
pub fn run(args: RunArgs) -> CliResult {
    let interrupt = Interrupt::install()?;
    let plan = match &args.resume {
        Some(path) => resume_plan(path, &args)?,
        None => fresh_plan(&args)?,
    };
    if let (Some(o), Some(c)) = (&plan.out, &plan.checkpoint)
        && o == c
    {
        return Err(CliError::input(format!(
            "--out and --checkpoint both name {}; give them different files",
            o.display()
        )));
    }
    // Claimed before any work: an unwritable or busy destination is refused now, not after
    // hours of annealing.
    let mut out = match &plan.out {
        Some(p) => Some(Destination::claim(p, args.force || plan.own_out).map_err(write_error)?),
        None => None,
    };
    let mut checkpoint = match &plan.checkpoint {
        Some(p) => {
            Some(Destination::claim(p, args.force || plan.own_checkpoint).map_err(write_error)?)
        }
        None => None,
    };
    let scenario = &plan.scenario;
    let (seed, neighbourhood) = (plan.seed, plan.neighbourhood);
    // No cancel flag while the run is made: a signal during the check of the richest design
    // (or the re-evaluation of a resumed archive) waits for it, so that the run can then save
    // what a stopped run saves (an empty, incomplete archive; a checkpoint to resume from).
    let options = AnnealOptions {
        threads: args.threads.map_or(0, |t| t as usize),
        ..AnnealOptions::new(seed, neighbourhood)
    };
    let start = Instant::now();
    let mut bar = Bar::new();
    bar.note(&format!(
        "scenario `{}`: checking that the richest design meets the requirements",
        scenario.name
    ));
    let mut annealer = match &plan.state {
        None => Annealer::new(scenario, options)
            .map_err(|e| CliError::failure(format!("scenario `{}`: {e}", scenario.name)))?,
        Some(state) => Annealer::resume(scenario, options, state).map_err(|e| {
            CliError::input(format!(
                "{}: cannot resume: {e}",
                args.resume.as_deref().unwrap_or(Path::new("")).display()
            ))
        })?,
    };
    // From here on a signal stops the analyses of the step in progress.
    annealer.set_cancel(Some(interrupt.cancel_flag().clone()));
    let reference = plan
        .reference_point
        .unwrap_or_else(|| annealer.reference_point());
    let every = Duration::from_secs_f64(args.checkpoint_every);
    let mut last_checkpoint = Instant::now();
    let mut stopped = None;
    loop {
        bar.update(&annealer, reference, start.elapsed(), false);
        if let Some(sig) = interrupt.received() {
            stopped = Some(sig);
            break;
        }
        if let Some(dest) = &mut checkpoint
            && last_checkpoint.elapsed() >= every
        {
            let elapsed = plan.prior_elapsed + start.elapsed();
            save(
                dest,
                &checkpoint_text(&plan, &annealer, elapsed),
                "checkpoint",
            )?;
            last_checkpoint = Instant::now();
        }
        match annealer.step() {
            Ok(true) => {}
            Ok(false) => break,
            // Only a signal sets the cancel flag; the loop's next turn sees it.
            Err(AnnealError::Cancelled) => {}
            Err(e) => {
                bar.clear();
                return Err(CliError::failure(format!(
                    "scenario `{}`: {e}",
                    scenario.name
                )));
            }
        }
    }
    let elapsed = plan.prior_elapsed + start.elapsed();
    bar.update(&annealer, reference, elapsed, true);
    if let Some(dest) = &mut checkpoint {
        save(
            dest,
            &checkpoint_text(&plan, &annealer, elapsed),
            "checkpoint",
        )?;
    }
    let stats = annealer.stats();
    let mut members: Vec<&Solution> = annealer
        .archive()
        .members()
        .iter()
        .map(|m| &m.item)
        .collect();
    members.sort_by(|a, b| objective_order(&a.evaluation.objectives(), &b.evaluation.objectives()));
    let hv = hypervolume(&annealer.archive().points(), reference);
    let complete = annealer.finished();
    let solutions = members
        .iter()
        .map(|m| ArchivedSolution::new(m.design.clone(), m.evaluation.objectives()))
        .collect();
    let run = RunInfo {
        fingerprint: fingerprint(scenario),
        complete,
        seed: Some(seed),
        evaluations: stats.evaluations,
        elapsed_s: elapsed.as_secs_f64(),
        hypervolume: hv,
        reference_point: reference,
        neighbourhood: neighbourhood.key().to_string(),
        algorithm: scenario.optimizer.algorithm.run_note(),
        merged_from: Vec::new(),
    };
    let file = ArchiveFile::from_front(scenario, solutions, Some(run));
    if let Some(dest) = &mut out {
        save(dest, &file.to_toml(scenario), "archive")?;
    }
    let summary = Summary {
        scenario,
        annealer: &annealer,
        members: &members,
        seed,
        neighbourhood,
        elapsed,
        reference,
        hypervolume: hv,
        complete,
    };
    if plan.out.is_none() {
        eprintln!("coopnav: note: nothing was saved; pass --out FILE to write the archive");
    }
    if args.json {
        output::print(&format!("{}\n", summary.json(plan.out.as_deref())))?;
    } else {
        let mut text = summary.text();
        if let Some(out) = &plan.out {
            let _ = writeln!(
                text,
                "wrote {} solutions to {}",
                members.len(),
                out.display()
            );
        }
        output::print(&text)?;
    }
    match stopped {
        None => Ok(()),
        Some(sig) => Err(interrupted(sig, &annealer, members.len(), &plan)),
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

/// A run from a scenario file.
fn fresh_plan(args: &RunArgs) -> Result<Plan, CliError> {
    let path = args.scenario.clone().unwrap_or_default();
    let shown = path.display().to_string();
    let text = read_text(&path)?;
    let mut scenario = Scenario::from_toml_str(&text, &shown)?;
    let seed = args.seed.unwrap_or(scenario.optimizer.seed);
    let neighbourhood = match args.neighbourhood.as_deref() {
        None => scenario.optimizer.neighbourhood,
        Some(s) => parse_neighbourhood(s)?,
    };
    if let Some(c) = args.chains {
        scenario.optimizer.chains = c as usize;
    }
    if let Some(a) = args.algorithm.as_deref() {
        scenario.optimizer.algorithm = parse_algorithm(a)?;
    }
    if let Some(p) = args.population {
        scenario.optimizer.population = p as usize;
    }
    Ok(Plan {
        scenario,
        scenario_path: shown,
        scenario_text: text,
        seed,
        neighbourhood,
        reference_point: args.reference_point,
        out: args.out.clone(),
        own_out: false,
        checkpoint: args.checkpoint.clone(),
        own_checkpoint: false,
        prior_elapsed: Duration::ZERO,
        state: None,
    })
}

fn parse_algorithm(s: &str) -> Result<Algorithm, CliError> {
    Algorithm::parse(s).ok_or_else(|| {
        CliError::input(format!(
            "--algorithm must be `annealing` or `nsga2`, got `{s}`"
        ))
    })
}

fn parse_neighbourhood(s: &str) -> Result<Neighbourhood, CliError> {
    Neighbourhood::parse(s).ok_or_else(|| {
        CliError::input(format!(
            "--neighbourhood must be `paper` or `adaptive`, got `{s}`"
        ))
    })
}

/// A run continued from checkpoint `path`: the scenario is the checkpoint's copy, refused
/// when the scenario file (given, or where the run found it) now says something else.
fn resume_plan(path: &Path, args: &RunArgs) -> Result<Plan, CliError> {
    let shown = path.display().to_string();
    let text = read_text(path)?;
    let ck = Checkpoint::from_json(&text).map_err(|e| CliError::input(format!("{shown}: {e}")))?;
    let mut scenario = Scenario::from_toml_str(
        &ck.scenario_text,
        &format!("{shown} (its copy of {})", ck.scenario_path),
    )?;
    if fingerprint(&scenario) != ck.fingerprint {
        return Err(CliError::input(format!(
            "{shown}: the checkpoint is damaged (its scenario does not match its fingerprint)"
        )));
    }
    let (file, given) = match &args.scenario {
        Some(p) => (p.clone(), true),
        None => (PathBuf::from(&ck.scenario_path), false),
    };
    if given || file.exists() {
        let now = Scenario::load(&file)?;
        let diff = differences(&scenario, &now);
        if !diff.is_empty() {
            return Err(CliError::input(format!(
                "{shown}: the run was made with another scenario than {} ({}); resume without edits or start a new run",
                file.display(),
                diff.join("; ")
            )));
        }
    } else {
        eprintln!(
            "coopnav: {} is gone; resuming with the checkpoint's copy of it",
            ck.scenario_path
        );
    }
    let neighbourhood = parse_neighbourhood(&ck.neighbourhood)
        .map_err(|e| CliError::input(format!("{shown}: {}", e.message)))?;
    let algorithm = parse_algorithm(&ck.algorithm)
        .map_err(|e| CliError::input(format!("{shown}: {}", e.message)))?;
    let population = ck.population.unwrap_or(scenario.optimizer.population);
    let conflicts = [
        (
            "--seed",
            args.seed.is_some_and(|s| s != ck.seed),
            ck.seed.to_string(),
        ),
        (
            "--chains",
            args.chains.is_some_and(|c| c as usize != ck.chains),
            ck.chains.to_string(),
        ),
        (
            "--neighbourhood",
            args.neighbourhood
                .as_deref()
                .is_some_and(|n| n != ck.neighbourhood),
            ck.neighbourhood.clone(),
        ),
        (
            "--algorithm",
            args.algorithm.as_deref().is_some_and(|a| a != ck.algorithm),
            ck.algorithm.clone(),
        ),
        (
            "--population",
            args.population.is_some_and(|p| p as usize != population),
            population.to_string(),
        ),
    ];
    for (flag, differs, value) in conflicts {
        if differs {
            return Err(CliError::input(format!(
                "{flag} differs from the resumed run's ({value} in {shown})"
            )));
        }
    }
    scenario.optimizer.chains = ck.chains;
    scenario.optimizer.algorithm = algorithm;
    scenario.optimizer.population = population;
    let own_out = args.out.is_none()
        || args.out.as_deref().map(Path::new) == ck.out.as_deref().map(Path::new);
    Ok(Plan {
        scenario,
        scenario_path: ck.scenario_path.clone(),
        scenario_text: ck.scenario_text.clone(),
        seed: ck.seed,
        neighbourhood,
        reference_point: args.reference_point.or(ck.reference_point),
        out: args.out.clone().or(ck.out.as_ref().map(PathBuf::from)),
        own_out,
        own_checkpoint: args.checkpoint.is_none(),
        checkpoint: Some(
            args.checkpoint
                .clone()
                .unwrap_or_else(|| path.to_path_buf()),
        ),
        prior_elapsed: Duration::from_secs_f64(ck.elapsed_s.max(0.0)),
        state: ck.state,
    })
}

/// The checkpoint file's text for the run's present state.
fn checkpoint_text(plan: &Plan, a: &Annealer, elapsed: Duration) -> String {
    Checkpoint {
        format: checkpoint::FORMAT.to_string(),
        version: checkpoint::VERSION,
        fingerprint: fingerprint(&plan.scenario),
        scenario_path: plan.scenario_path.clone(),
        scenario_text: plan.scenario_text.clone(),
        seed: plan.seed,
        neighbourhood: plan.neighbourhood.key().to_string(),
        chains: plan.scenario.optimizer.chains,
        lazy: true,
        algorithm: plan.scenario.optimizer.algorithm.key().to_string(),
        population: (plan.scenario.optimizer.algorithm == Algorithm::Nsga2)
            .then_some(plan.scenario.optimizer.population),
        reference_point: plan.reference_point,
        out: plan.out.as_ref().map(|p| p.display().to_string()),
        elapsed_s: elapsed.as_secs_f64(),
        state: a.checkpoint_state(),
    }
    .to_json()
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

/// The progress bar of a headless run on a terminal (indicatif: elapsed time, analyses of
/// the schedule, the status text, estimated time left). When stderr is not a terminal (a
/// batch job's log) a run that lasts longer than [`LOG_AFTER`] writes a plain status line
/// then and every [`LOG_EVERY`] after; short runs write nothing.
struct Bar {
    bar: Option<ProgressBar>,
    last: Option<Instant>,
    logged: Option<Duration>,
    /// The bar shows the schedule (bar and ETA): off before and during the start-up, which
    /// has no share of the schedule to show.
    scheduled: bool,
}

/// The bar's look: the clock and the message, with the bar and the estimated time left once
/// the schedule runs.
fn bar_style(scheduled: bool) -> ProgressStyle {
    let template = if scheduled {
        "{elapsed_precise} [{bar:20}] {msg}  ETA {eta}"
    } else {
        "{elapsed_precise} {msg}"
    };
    ProgressStyle::with_template(template)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ")
}

/// When a run without a terminal writes its first status line, and how often after that.
const LOG_AFTER: Duration = Duration::from_secs(10);
const LOG_EVERY: Duration = Duration::from_secs(60);

impl Bar {
    fn new() -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(0);
            bar.set_style(bar_style(false));
            // The clock keeps ticking while one step takes long (a step of a 60-UAV start-up
            // is one analysis of a 360-state filter, tens of seconds): the run never looks
            // hung.
            bar.enable_steady_tick(Duration::from_millis(500));
            bar
        });
        Self {
            bar,
            last: None,
            logged: None,
            scheduled: false,
        }
    }

    /// A message before the run starts.
    fn note(&self, text: &str) {
        if let Some(bar) = &self.bar {
            bar.set_message(text.to_string());
            bar.tick();
        }
    }

    /// Shows the state (at most every [`PROGRESS_EVERY`] unless `last`); removes the bar at
    /// the end.
    fn update(&mut self, a: &Annealer, reference: [f64; 3], elapsed: Duration, last: bool) {
        let Some(bar) = &self.bar else {
            if !last && log_due(self.logged, elapsed) {
                self.logged = Some(elapsed);
                let text = status_text(a, reference, elapsed);
                eprintln!("coopnav: {:.0} s: {text}", elapsed.as_secs_f64());
            }
            return;
        };
        if !last && self.last.is_some_and(|t| t.elapsed() < PROGRESS_EVERY) {
            return;
        }
        self.last = Some(Instant::now());
        let p = a.progress();
        let scheduled = p.phase != Phase::Sampling;
        if scheduled != self.scheduled {
            self.scheduled = scheduled;
            bar.set_style(bar_style(scheduled));
        }
        // The bar and its ETA count analyses, the start-up's descents and the polish's
        // included (a level count leaves the polish out: up to a third of the wall at N = 20).
        bar.set_length(p.total_candidates);
        bar.set_position(p.evaluations.min(p.total_candidates));
        bar.set_message(status_text(a, reference, elapsed));
        if last {
            bar.finish_and_clear();
        }
    }

    fn clear(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Whether a run without a terminal, last logged at `logged` (None: never), writes a status
/// line at `elapsed`.
fn log_due(logged: Option<Duration>, elapsed: Duration) -> bool {
    match logged {
        None => elapsed >= LOG_AFTER,
        Some(at) => elapsed >= at + LOG_EVERY,
    }
}

/// The status text of a run now.
fn status_text(a: &Annealer, reference: [f64; 3], elapsed: Duration) -> String {
    let hv = hypervolume(&a.archive().points(), reference);
    progress_text(&a.progress(), hv, &search_label(a), a.threads(), elapsed)
}

/// How the run searches: `8 chains`, or `nsga2, population 200`.
fn search_label(a: &Annealer) -> String {
    match a.algorithm() {
        Algorithm::Annealing => format!("{} chains", a.chain_count()),
        Algorithm::Nsga2 => format!(
            "nsga2, population {}",
            a.scenario().optimizer.population.max(2)
        ),
    }
}

/// The status text of a run (pure: the text only).
fn progress_text(p: &Progress, hv: f64, search: &str, threads: usize, elapsed: Duration) -> String {
    let rate = p.evaluations as f64 / elapsed.as_secs_f64().max(1e-9);
    match p.phase {
        Phase::Sampling => format!(
            "start-up: {}/{} feasible samples, {}{} evaluations",
            p.samples_found,
            p.samples_wanted,
            if p.descents > 0 {
                format!("{}/{} cost descents, ", p.descents_done, p.descents)
            } else {
                String::new()
            },
            p.evaluations + p.evaluations_ahead
        ),
        Phase::Polishing => format!(
            "topology polish {}/{}  {} evals ({:.0}/s, {} threads)  archive {}  HV {:.6e}",
            p.polish_analyses, p.polish_budget, p.evaluations, rate, threads, p.archive, hv
        ),
        Phase::Annealing | Phase::Finished => format!(
            "{}  {} evals ({:.0}/s, {search}, {} threads)  archive {}  HV {:.6e}",
            if search.starts_with("nsga2") {
                format!("generation {}/{}", p.level, p.total_levels)
            } else {
                format!(
                    "level {}/{}  T {:.3}",
                    p.level, p.total_levels, p.temperature
                )
            },
            p.evaluations,
            rate,
            threads,
            p.archive,
            hv
        ),
    }
}

/// What the summary shows.
struct Summary<'a> {
    scenario: &'a Scenario,
    annealer: &'a Annealer,
    members: &'a [&'a Solution],
    seed: u64,
    neighbourhood: Neighbourhood,
    elapsed: Duration,
    reference: [f64; 3],
    hypervolume: f64,
    complete: bool,
}

impl Summary<'_> {
    /// Per baseline, the number of members of each architecture class.
    fn architecture_counts(&self) -> Vec<[usize; 4]> {
        (0..self.scenario.baselines.len())
            .map(|b| {
                let mut c = [0; 4];
                for m in self.members {
                    let a = m.evaluation.baselines[b].architecture;
                    if let Some(k) = Architecture::ALL.iter().position(|x| *x == a) {
                        c[k] += 1;
                    }
                }
                c
            })
            .collect()
    }

    /// Per objective, (min, max) over the members.
    fn ranges(&self) -> [[f64; 2]; 3] {
        let mut r = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
        for m in self.members {
            let o = m.evaluation.objectives();
            for k in 0..3 {
                r[k][0] = r[k][0].min(o[k]);
                r[k][1] = r[k][1].max(o[k]);
            }
        }
        r
    }

    fn json(&self, out: Option<&std::path::Path>) -> serde_json::Value {
        let s = self.annealer.stats();
        let secs = self.elapsed.as_secs_f64();
        let counts = self.architecture_counts();
        let baselines: Vec<serde_json::Value> = self
            .scenario
            .baselines
            .iter()
            .enumerate()
            .map(|(b, base)| {
                let mut arch = serde_json::Map::new();
                for (k, a) in Architecture::ALL.iter().enumerate() {
                    arch.insert(a.name().to_string(), json!(counts[b][k]));
                }
                json!({"name": base.name, "architectures": arch})
            })
            .collect();
        let r = self.ranges();
        json!({
            "scenario": self.scenario.name,
            "seed": self.seed,
            "neighbourhood": self.neighbourhood.key(),
            "complete": self.complete,
            "fingerprint": fingerprint(self.scenario),
            "archive_size": self.members.len(),
            "evaluations": s.evaluations,
            "candidates": s.candidates,
            "elapsed_s": secs,
            "evaluations_per_s": s.evaluations as f64 / secs.max(1e-9),
            "hypervolume": self.hypervolume,
            "reference_point": self.reference,
            "algorithm": self.annealer.algorithm().key(),
            "population": (self.annealer.algorithm() == Algorithm::Nsga2)
                .then(|| self.scenario.optimizer.population.max(2)),
            "chains": self.annealer.chain_count(),
            "threads": self.annealer.threads(),
            "skipped_candidates": s.skipped,
            "feasible_rate": s.feasible_rate(),
            "acceptance_rate": s.acceptance_rate(),
            "insertions": s.insertions,
            "unchanged_candidates": s.unchanged,
            "energy_weights": self.annealer.energy_weights(),
            "stored_designs": self.annealer.store().len(),
            "ranges": {
                "sensor_cost": r[0],
                "communication_cost": r[1],
                "computation_complexity": r[2],
            },
            "baselines": baselines,
            "out": out.map(|p| p.display().to_string()),
        })
    }

    fn text(&self) -> String {
        let s = self.annealer.stats();
        let secs = self.elapsed.as_secs_f64();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "Scenario `{}`, seed {}, {} neighbourhood, {} on {} threads",
            self.scenario.name,
            self.seed,
            self.neighbourhood.key(),
            search_label(self.annealer),
            self.annealer.threads()
        );
        let _ = writeln!(
            out,
            "  {} evaluations ({} candidates, {} rejected without covariance) in {secs:.2} s ({:.0}/s); feasible {:.1}%, accepted {:.1}%",
            s.evaluations,
            s.candidates,
            s.skipped,
            s.evaluations as f64 / secs.max(1e-9),
            100.0 * s.feasible_rate(),
            100.0 * s.acceptance_rate()
        );
        let rp = self.reference;
        let _ = writeln!(
            out,
            "  {} Pareto solutions; hypervolume {:.6e} (reference point {:.1}, {:.2}, {:.1})",
            self.members.len(),
            self.hypervolume,
            rp[0],
            rp[1],
            rp[2]
        );
        let names: Vec<&str> = self
            .scenario
            .baselines
            .iter()
            .map(|b| b.name.as_str())
            .collect();
        let _ = writeln!(
            out,
            "\n  {:>3}  {:>10}  {:>8}  {:>10}  architecture ({})",
            "#",
            "cost",
            "comm",
            "comp",
            names.join(" / ")
        );
        for (k, m) in self.members.iter().enumerate() {
            let e = &m.evaluation;
            let arch: Vec<&str> = e.baselines.iter().map(|b| b.architecture.name()).collect();
            let _ = writeln!(
                out,
                "  {:>3}  {:>10.1}  {:>8.2}  {:>10.1}  {}",
                k + 1,
                e.sensor_cost,
                e.communication_cost,
                e.computation_complexity,
                arch.join(" / ")
            );
        }
        let counts = self.architecture_counts();
        let _ = writeln!(out, "\n  architecture classes per baseline:");
        for (b, name) in names.iter().enumerate() {
            let parts: Vec<String> = Architecture::ALL
                .iter()
                .enumerate()
                .map(|(k, a)| format!("{} {}", a.name(), counts[b][k]))
                .collect();
            let _ = writeln!(out, "    {name}: {}", parts.join(", "));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_log_without_terminal_starts_after_ten_seconds_then_every_minute() {
        let s = Duration::from_secs;
        assert!(!log_due(None, s(9)));
        assert!(log_due(None, s(10)));
        assert!(!log_due(Some(s(10)), s(69)));
        assert!(log_due(Some(s(10)), s(70)));
        assert!(log_due(Some(s(70)), s(200)));
    }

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
