//! What a run starts from: a scenario file with the command's flags, or a checkpoint checked
//! against the flags and the scenario file it was made from; and the checkpoint a run writes.

use super::super::{CliError, RunArgs};
use super::from::{FromArchive, from_copy, read_from};
use super::recorded::{check_own_archive, empty_checkpoint, recorded, to_record};
use crate::files::same_file;
use crate::model::Effort;
use crate::model::fingerprint::{differences, fingerprint};
use crate::model::{Algorithm, Neighbourhood, Scenario, read_text};
use crate::optimize::Annealer;
use crate::optimize::checkpoint::{self, AnnealerState, Checkpoint, Integrity};
use crate::optimize::convergence::HypervolumeCurve;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// What a run starts from: a scenario file, or a checkpoint.
pub(super) struct Plan {
    pub(super) scenario: Scenario,
    /// The scenario file's absolute path, for the checkpoint.
    pub(super) scenario_path: String,
    pub(super) scenario_text: String,
    pub(super) seed: u64,
    pub(super) neighbourhood: Neighbourhood,
    pub(super) reference_point: Option<[f64; 3]>,
    /// The margin of `--margin` (fresh) or of the checkpoint's `margin` (resumed), which the
    /// scenario file does not hold.
    pub(super) margin_flag: Option<f64>,
    pub(super) out: Option<PathBuf>,
    /// The out file's absolute path, for the checkpoint.
    pub(super) recorded_out: Option<String>,
    /// The out file belongs to the run being resumed (it may hold its incomplete archive).
    pub(super) own_out: bool,
    pub(super) checkpoint: Option<PathBuf>,
    /// The checkpoint file is the one being resumed.
    pub(super) own_checkpoint: bool,
    pub(super) prior_elapsed: Duration,
    pub(super) state: Option<AnnealerState>,
    /// The effort (its candidates per level are in `scenario.optimizer.inner_iterations`).
    pub(super) effort: Effort,
    /// The scenario file's own `inner_iterations`.
    pub(super) file_inner: usize,
    /// The hypervolume at the end of the levels done before this session.
    pub(super) curve: HypervolumeCurve,
    /// The archive the run starts from (`--from`).
    pub(super) from: Option<FromArchive>,
}

/// Sets the scenario's candidates per level to those of `effort` (`resumed`: those a
/// checkpoint recorded), and gives the file's own.
fn apply_effort(scenario: &mut Scenario, effort: Effort, resumed: Option<usize>) -> usize {
    let file_inner = scenario.optimizer.inner_iterations;
    scenario.optimizer.inner_iterations =
        resumed.unwrap_or_else(|| crate::optimize::effort::inner_iterations(effort, scenario));
    file_inner
}

/// A run from a scenario file.
pub(super) fn fresh_plan(args: &RunArgs) -> Result<Plan, CliError> {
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
    let effort = args.effort.unwrap_or(scenario.optimizer.effort);
    let file_inner = apply_effort(&mut scenario, effort, None);
    super::margin::apply(&mut scenario, args.margin)?;
    super::margin::check_startup(&scenario)?;
    let from = match &args.from {
        Some(f) => Some(read_from(f, &scenario, &path)?),
        None => None,
    };
    Ok(Plan {
        scenario,
        scenario_path: to_record(&path),
        scenario_text: text,
        seed,
        neighbourhood,
        reference_point: args.reference_point,
        margin_flag: args.margin,
        out: args.out.clone(),
        recorded_out: args.out.as_deref().map(to_record),
        own_out: false,
        checkpoint: args.checkpoint.clone(),
        own_checkpoint: false,
        prior_elapsed: Duration::ZERO,
        state: None,
        effort,
        file_inner,
        curve: HypervolumeCurve::default(),
        from,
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
pub(super) fn resume_plan(path: &Path, args: &RunArgs) -> Result<Plan, CliError> {
    let shown = path.display().to_string();
    let text = read_text(path)?;
    if text.is_empty() {
        return Err(empty_checkpoint(path));
    }
    let (ck, integrity) =
        Checkpoint::from_json(&text).map_err(|e| CliError::input(format!("{shown}: {e}")))?;
    if integrity == Integrity::Unsealed {
        eprintln!(
            "coopnav: warning: {shown} is a checkpoint of an older coopnav (version {}, without \
             a checksum): its values are checked, but damage to it cannot be detected",
            checkpoint::UNSEALED_VERSION
        );
    }
    let scenario_file = recorded(path, &ck.scenario_path);
    // The files the scenario names (path CSVs) are read beside the scenario file it was run on.
    let (mut scenario, _) = Scenario::from_toml_str_beside(
        &ck.scenario_text,
        &format!("{shown} (its copy of {})", ck.scenario_path),
        scenario_file.parent(),
    )?;
    if let Some(m) = ck.margin {
        scenario.analysis.margin = m;
    }
    if fingerprint(&scenario) != ck.fingerprint {
        return Err(CliError::input(format!(
            "{shown}: the checkpoint's scenario does not match its fingerprint: the checkpoint \
             is damaged, or a file the scenario names (an agent's `path`) has changed"
        )));
    }
    check_scenario_file(&shown, &scenario_file, &scenario, ck.margin, args)?;
    let neighbourhood = parse_neighbourhood(&ck.neighbourhood)
        .map_err(|e| CliError::input(format!("{shown}: {}", e.message)))?;
    let algorithm = parse_algorithm(&ck.algorithm)
        .map_err(|e| CliError::input(format!("{shown}: {}", e.message)))?;
    let population = ck.population.unwrap_or(scenario.optimizer.population);
    let expected = (
        population,
        scenario.optimizer.effort,
        scenario.analysis.margin,
    );
    check_flags(&shown, &ck, expected, args)?;
    scenario.optimizer.chains = ck.chains;
    scenario.optimizer.algorithm = algorithm;
    scenario.optimizer.population = population;
    let effort = match &ck.effort {
        Some(e) => Effort::parse(e).map_err(|e| CliError::input(format!("{shown}: {e}")))?,
        None => scenario.optimizer.effort,
    };
    let resumed_inner = ck
        .inner_iterations
        .unwrap_or(scenario.optimizer.inner_iterations);
    let file_inner = apply_effort(&mut scenario, effort, Some(resumed_inner));
    let recorded_out = ck.out.as_deref().map(|o| recorded(path, o));
    let out = args.out.clone().or(recorded_out.clone());
    let own_out = match (&out, &recorded_out) {
        (Some(o), Some(r)) => same_file(o, r),
        _ => false,
    };
    if let Some(o) = out.as_deref().filter(|_| own_out && !args.force) {
        check_own_archive(o, &ck)?;
    }
    let from = match &ck.from {
        Some(f) => Some(from_copy(f, &shown, &scenario)?),
        None => None,
    };
    Ok(Plan {
        scenario,
        scenario_path: scenario_file.display().to_string(),
        scenario_text: ck.scenario_text.clone(),
        seed: ck.seed,
        neighbourhood,
        reference_point: args.reference_point.or(ck.reference_point),
        margin_flag: ck.margin,
        recorded_out: out.as_deref().map(to_record),
        out,
        own_out,
        own_checkpoint: args
            .checkpoint
            .as_deref()
            .is_none_or(|c| same_file(c, path)),
        checkpoint: Some(
            args.checkpoint
                .clone()
                .unwrap_or_else(|| path.to_path_buf()),
        ),
        // `from_json` bounds `elapsed_s` to [0, MAX_ELAPSED_S], which a Duration holds.
        prior_elapsed: Duration::from_secs_f64(ck.elapsed_s),
        state: ck.state,
        effort,
        file_inner,
        curve: HypervolumeCurve {
            points: ck.hypervolume_curve,
        },
        from,
    })
}

/// Refuses to resume when the scenario file (`--scenario`, or `recorded`, where the run found
/// it, when it is still there) no longer says what the checkpoint's copy `scenario` says.
fn check_scenario_file(
    shown: &str,
    recorded: &Path,
    scenario: &Scenario,
    margin_flag: Option<f64>,
    args: &RunArgs,
) -> Result<(), CliError> {
    let (file, given) = match &args.scenario {
        Some(p) => (p.clone(), true),
        None => (recorded.to_path_buf(), false),
    };
    if given || file.exists() {
        let mut now = Scenario::load(&file)?;
        if let Some(m) = margin_flag {
            now.analysis.margin = m;
        }
        let diff = differences(scenario, &now);
        if !diff.is_empty() {
            return Err(CliError::input(format!(
                "{shown}: the run was made with another scenario than {} ({}); \
                 resume without edits or start a new run",
                file.display(),
                diff.join("; ")
            )));
        }
    } else {
        eprintln!(
            "coopnav: {} is gone; resuming with the checkpoint's copy of it",
            recorded.display()
        );
    }
    Ok(())
}

/// Refuses a flag that asks for another run than the checkpoint's (its seed, chains,
/// neighbourhood, algorithm, `population` or margin).
fn check_flags(
    shown: &str,
    ck: &Checkpoint,
    (population, scenario_effort, margin): (usize, Effort, f64),
    args: &RunArgs,
) -> Result<(), CliError> {
    let effort = ck.effort.clone().unwrap_or_else(|| scenario_effort.key());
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
        (
            "--effort",
            args.effort.is_some_and(|e| e.key() != effort),
            effort.clone(),
        ),
        (
            "--margin",
            args.margin.is_some_and(|m| m != margin),
            margin.to_string(),
        ),
    ];
    for (flag, differs, value) in conflicts {
        if differs {
            return Err(CliError::input(format!(
                "{flag} differs from the resumed run's ({value} in {shown})"
            )));
        }
    }
    Ok(())
}

/// The checkpoint file's text for the run's present state (`curve`: its hypervolume at the
/// end of levels).
pub(super) fn checkpoint_text(
    plan: &Plan,
    a: &Annealer,
    curve: &HypervolumeCurve,
    elapsed: Duration,
) -> String {
    sealed_checkpoint(plan, a.checkpoint_state(), curve, elapsed)
}

/// The checkpoint file's text before the run exists: the plan's own state (none for a run
/// from a scenario file: the start-up is redone), written as soon as the file is claimed so
/// that it never stays empty.
pub(super) fn startup_checkpoint_text(plan: &Plan) -> String {
    sealed_checkpoint(plan, plan.state.clone(), &plan.curve, plan.prior_elapsed)
}

/// The checkpoint file's text for `state` after `elapsed` of annealing.
fn sealed_checkpoint(
    plan: &Plan,
    state: Option<AnnealerState>,
    curve: &HypervolumeCurve,
    elapsed: Duration,
) -> String {
    let inner = plan.scenario.optimizer.inner_iterations;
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
        inner_iterations: (inner != plan.file_inner).then_some(inner),
        effort: (plan.effort != plan.scenario.optimizer.effort).then(|| plan.effort.key()),
        hypervolume_curve: curve.points.clone(),
        margin: plan.margin_flag,
        reference_point: plan.reference_point,
        out: plan.recorded_out.clone(),
        elapsed_s: elapsed.as_secs_f64(),
        state,
        from: plan.from.as_ref().map(|f| f.archive.clone()),
    }
    .to_json()
}
