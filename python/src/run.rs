//! `coopnav.run`: the optimizer of `coopnav run --scenario S --seed N --effort E --threads T`
//! (no `--out`), on a thread of its own, giving the archive the CLI would write.

use crate::archive::PyArchive;
use crate::background::run_interruptible;
use crate::scenario::PyScenario;
use crate::values::error;
use coopnav::eval::CancelFlag;
use coopnav::model::fingerprint::fingerprint;
use coopnav::model::{ArchiveFile, ArchivedSolution, Effort, RunInfo, Scenario, objective_order};
use coopnav::optimize::convergence::HypervolumeCurve;
use coopnav::optimize::store::DEFAULT_STORE_BYTES;
use coopnav::optimize::{
    AnnealError, AnnealOptions, Annealer, Phase, Solution, Store, hypervolume,
};
use pyo3::prelude::*;
use std::time::Instant;

/// Runs the optimizer on `scenario` (docs/spec.md §6, the scenario's schedule) and returns
/// its archive: the same archive, solution for solution and bit for bit, as `coopnav run
/// --seed SEED --effort EFFORT` (seed and effort default to the scenario's). `threads`: 0 or
/// None for every core (the archive does not depend on it). Ctrl+C stops the run within
/// about one epoch of the analysis in progress and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scenario, seed=None, effort=None, threads=None))]
pub fn run(
    py: Python<'_>,
    scenario: &PyScenario,
    seed: Option<u64>,
    effort: Option<&Bound<'_, PyAny>>,
    threads: Option<usize>,
) -> PyResult<PyArchive> {
    let mut s = Scenario::clone(&scenario.scenario);
    let effort = match effort {
        None => s.optimizer.effort,
        Some(e) => {
            Effort::parse(&e.str()?.to_string()).map_err(|m| error(format!("effort: {m}")))?
        }
    };
    s.optimizer.inner_iterations = coopnav::optimize::effort::inner_iterations(effort, &s);
    let seed = seed.unwrap_or(s.optimizer.seed);
    let options = AnnealOptions {
        threads: thread_count(threads),
        ..AnnealOptions::new(seed, s.optimizer.neighbourhood)
    };
    let cancel = CancelFlag::new();
    let file =
        run_interruptible(py, &cancel, || anneal(&s, options, effort, &cancel))?.map_err(error)?;
    Ok(PyArchive::new(scenario, file))
}

/// The run, as `coopnav run` makes it: the annealer, the hypervolume at the end of each
/// level (the convergence verdict's evidence), and the archive file with its `[run]` table.
fn anneal(
    s: &Scenario,
    options: AnnealOptions,
    effort: Effort,
    cancel: &CancelFlag,
) -> Result<ArchiveFile, String> {
    let start = Instant::now();
    let seed = options.seed;
    let neighbourhood = options.neighbourhood;
    let store = Store::new(s, DEFAULT_STORE_BYTES);
    let mut annealer = Annealer::warm_started(s, options, &[], store)
        .map_err(|e| format!("scenario `{}`: {}", s.name, e.error))?;
    annealer.set_cancel(Some(cancel.clone()));
    let reference = annealer.reference_point();
    let mut curve = HypervolumeCurve::default();
    while !cancel.is_set() {
        match annealer.step() {
            Ok(true) if annealer.phase() != Phase::Sampling => {
                curve.record(annealer.level(), || {
                    hypervolume(&annealer.archive().points(), reference)
                });
            }
            Ok(true) | Err(AnnealError::Cancelled) => {}
            Ok(false) => break,
            Err(e) => return Err(format!("scenario `{}`: {e}", s.name)),
        }
    }
    let mut members: Vec<&Solution> = (annealer.archive().members().iter())
        .map(|m| &m.item)
        .collect();
    members.sort_by(|a, b| objective_order(&a.evaluation.objectives(), &b.evaluation.objectives()));
    let hv = hypervolume(&annealer.archive().points(), reference);
    let verdict = curve.verdict(hv, annealer.analyses_per_gene());
    let run = RunInfo {
        fingerprint: fingerprint(s),
        complete: annealer.finished() && !annealer.level_capped(),
        seed: Some(seed),
        evaluations: annealer.stats().evaluations,
        elapsed_s: start.elapsed().as_secs_f64(),
        hypervolume: hv,
        reference_point: reference,
        neighbourhood: neighbourhood.key().to_string(),
        algorithm: s.optimizer.algorithm.run_note(),
        convergence: Some((verdict.key().into(), verdict.sentence())),
        effort: (effort != Effort::Default).then(|| effort.key()),
        margin: s.analysis.margin_note(),
        ..RunInfo::default()
    };
    let solutions = (members.iter())
        .map(|m| ArchivedSolution::new(m.design.clone(), m.evaluation.objectives()))
        .collect();
    Ok(ArchiveFile::from_front(s, solutions, Some(run)))
}

/// The worker threads of `threads` (None or 0: every core), at most 4 per core as for the
/// CLI: more only wait for a core, and the archive does not depend on the count.
fn thread_count(threads: Option<usize>) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    threads.unwrap_or(0).min(4 * cores)
}
