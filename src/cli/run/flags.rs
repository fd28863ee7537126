//! The flags of `coopnav run` checked against the run they ask for: a flag that would do
//! nothing is refused (or, when harmless, warned about), a thread count far beyond the cores
//! is capped, and a checkpoint's reference point obeys the flag's bounds.

use super::super::{CliError, RunArgs, check_reference_point};
use super::plan::Plan;
use crate::model::Algorithm;

/// Most worker threads a run starts per core: more only wait for a core (512 threads on 2
/// cores make a 0.3 s run last 11 s), and the archive does not depend on the count.
pub(super) const THREADS_PER_CORE: usize = 4;

/// Refuses the flags that the run of `plan` would ignore (docs/spec.md#ignored-options):
/// `--checkpoint-every` without a checkpoint, `--population` without nsga2, `--chains` and
/// `--neighbourhood` with nsga2; warns about `--force` when nothing is written. Refuses a
/// resumed checkpoint's reference point outside the bounds of `--reference-point`.
pub(super) fn check_flags(args: &RunArgs, plan: &Plan) -> Result<(), CliError> {
    let nsga2 = plan.scenario.optimizer.algorithm == Algorithm::Nsga2;
    let search = if nsga2 { "nsga2" } else { "annealing" };
    let ignored = [
        (
            "--checkpoint-every",
            args.checkpoint_every.is_some() && plan.checkpoint.is_none(),
            "it sets how often the checkpoint is written; pass --checkpoint FILE".to_string(),
        ),
        (
            "--population",
            args.population.is_some() && !nsga2,
            format!("it sizes the nsga2 population, and this run uses {search}"),
        ),
        (
            "--chains",
            args.chains.is_some() && nsga2,
            "nsga2 runs no annealing chains".to_string(),
        ),
        (
            "--neighbourhood",
            args.neighbourhood.is_some() && nsga2,
            "nsga2 mutates with its own operator, not the annealing's neighbourhood".to_string(),
        ),
    ];
    for (flag, idle, why) in ignored {
        if idle {
            return Err(CliError::input(format!("{flag} would do nothing: {why}")));
        }
    }
    if args.force && plan.out.is_none() && plan.checkpoint.is_none() {
        eprintln!("coopnav: warning: --force does nothing: no --out or --checkpoint file");
    }
    if let (Some(p), Some(resumed)) = (plan.reference_point, &args.resume) {
        check_reference_point(p)
            .map_err(|e| CliError::input(format!("{}: {e}", resumed.display())))?;
    }
    Ok(())
}

/// The thread count of `--threads` (0: every core), capped with a warning at
/// [`THREADS_PER_CORE`] per core.
pub(super) fn thread_count(asked: Option<u64>) -> usize {
    let Some(asked) = asked else {
        return 0;
    };
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let cap = THREADS_PER_CORE * cores;
    if asked > cap as u64 {
        eprintln!(
            "coopnav: warning: --threads {asked} is more than {THREADS_PER_CORE} per core \
             ({cores} cores); using {cap} threads"
        );
        cap
    } else {
        asked as usize
    }
}
