//! The optimizer's run: one value, [`Annealer`], that spends the scenario's budget
//! (`total_levels × inner_iterations` candidates) and feeds one shared archive. Each
//! [`Annealer::step`] does a bounded amount of work (a start-up evaluation per pending sample
//! or a few repair steps ahead, or one round of candidates, with at most about 50 ms of
//! look-ahead below), so a caller can pause, snapshot or stop between steps. Timing never
//! touches a random stream: the same scenario, seed, chain count, operator and warm start give
//! the same archive, whatever the number of threads.
//!
//! A run is a `Stage` machine (start-up, annealing, polish, finished; shown as [`Phase`])
//! driven by one `Strategy` (how the budget is spent):
//! - **One chain** (`optimizer.chains = 1`): the paper's Algorithm 1, one random stream for
//!   start-up and annealing, the Metropolis draw taken only for a feasible candidate that
//!   does not enter the archive (`annealing.rs`).
//! - **Several chains** (the default): rounds of one candidate per chain, each chain with its
//!   own stream and energy direction ([`direction`]), parallel through look-ahead
//!   (`chains.rs`, `look_ahead.rs`), ended by the topology polish (`polish_stage.rs`).
//! - **`nsga2`** (`optimizer.algorithm = "nsga2"`): a population instead of chains
//!   (`nsga2.rs`).
//!
//! Where things live: creating a run in `start.rs`; the start-up stage (samples, repairs,
//! descents, and the hand-over to the annealing) in `startup.rs`, its parallel steps in
//! `startup_ahead.rs` and the repair moves in `repair.rs` ([`repair_round`]); checkpoints and
//! resume in `resume.rs`; the thread plumbing in `parallel.rs`. A new strategy is a `Strategy`
//! variant with its own file and its arm in `Annealer::step`'s stages; a new stage is a
//! `Stage` variant with its [`Phase`]. Whatever changes, keep the order of random draws,
//! analyses and archive insertions: the archives and checkpoints of a seed are pinned bit for
//! bit (`tests/data/*-archives.txt`).

mod annealing;
mod chains;
mod look_ahead;
mod nsga2;
mod parallel;
mod polish_stage;
mod repair;
mod resume;
mod start;
mod startup;
mod startup_ahead;
#[cfg(test)]
mod tests;

pub use crate::optimize::chain::Stats;
pub use chains::direction;
pub use look_ahead::LOOK_AHEAD_TIME;
pub use repair::repair_round;
pub use start::{MAX_LEVELS, count_levels, level_cap_cuts};

use super::Solution;
use super::archive::Archive;
use super::chain::{Chain, StepOrder};
use super::encoding::Encoding;
use super::evaluation::SplitEvaluator;
use super::genetic::Population;
use super::hypervolume::hypervolume;
use super::runners_up::RunnersUp;
use super::store::Store;
use crate::eval::{CancelFlag, Evaluation, Evaluator};
use crate::model::text::fixed;
use crate::model::{Algorithm, Neighbourhood, Scenario};
use crate::sync::lock;
use chains::MultiChain;
use nsga2::Genetic;
use polish_stage::PolishStage;
use startup::Startup;
use std::sync::Mutex;
use std::time::Duration;

/// Why a run cannot start or go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnnealError {
    /// Even the richest design misses a requirement: no design is feasible.
    #[error(
        "no design can meet the requirements: the richest design's worst ratio is {}",
        fmt_ratios(.worst_ratio)
    )]
    Infeasible {
        /// The richest design's worst ratio per baseline (> 1 means missed).
        worst_ratio: Vec<f64>,
    },
    /// A chain (or a start-up sample) panicked; the run is over.
    #[error("chain {} panicked: {message}", .chain + 1)]
    ChainPanicked { chain: usize, message: String },
    /// The analysis of an `nsga2` child panicked; the run is over.
    #[error(
        "the analysis of child {} of generation {} panicked: {message}",
        .child + 1,
        .generation + 1
    )]
    ChildPanicked {
        generation: usize,
        child: usize,
        message: String,
    },
    /// An analysis of the topology polish panicked; the run is over.
    #[error("walk {} of the topology polish panicked: {message}", .walk + 1)]
    PolishPanicked { walk: usize, message: String },
    /// The cancel flag ([`AnnealOptions::cancel`]) was set: the step in progress was
    /// abandoned and the run is as it was before it; it goes on once the flag is cleared.
    #[error("cancelled")]
    Cancelled,
    /// The thread pool could not be built.
    #[error("cannot start the optimizer's threads: {0}")]
    Threads(String),
}

fn fmt_ratios(r: &[f64]) -> String {
    r.iter()
        .enumerate()
        .map(|(b, x)| format!("baseline {}: {}", b + 1, fixed(*x, 6)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why [`Annealer::warm_started`] could not start a run, with the store it was given back:
/// holding what it held and the warm-start designs evaluated before the error.
#[derive(Debug, thiserror::Error)]
#[error("{error}")]
pub struct StartError {
    pub error: AnnealError,
    pub store: Box<Store>,
}

/// How to run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AnnealOptions {
    pub seed: u64,
    pub neighbourhood: Neighbourhood,
    /// Worker threads (0: every core). Never changes the result.
    pub threads: usize,
    /// Multi-chain runs: analyse the covariance only when the step's outcome depends on it
    /// (default). `false` analyses every candidate (the store then holds every candidate);
    /// the archive is the same either way.
    pub lazy: bool,
    /// How long a multi-chain step computes ahead at most (default [`LOOK_AHEAD_TIME`]):
    /// it bounds how long a step takes, never what the run does.
    pub step_time: Duration,
    /// When this flag is set, the analyses in progress stop and the step returns
    /// [`AnnealError::Cancelled`], leaving the run as it was before it (default: none, a step
    /// always finishes).
    pub cancel: Option<CancelFlag>,
}

impl AnnealOptions {
    /// Seed and operator; every core, lazy constraint.
    pub fn new(seed: u64, neighbourhood: Neighbourhood) -> Self {
        Self {
            seed,
            neighbourhood,
            threads: 0,
            lazy: true,
            step_time: LOOK_AHEAD_TIME,
            cancel: None,
        }
    }
}

/// Where a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Drawing and repairing the start-up samples.
    Sampling,
    /// The temperature schedule.
    Annealing,
    /// The topology polish after the last level (multi-chain annealing runs).
    Polishing,
    /// The schedule has ended (or a chain failed).
    Finished,
}

/// Progress of a run, for displays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    pub phase: Phase,
    /// Feasible start-up samples found, of `samples_wanted`.
    pub samples_found: usize,
    pub samples_wanted: usize,
    /// Cost descents finished, of `descents` (0 when the run has none).
    pub descents_done: usize,
    pub descents: usize,
    /// Temperature levels completed, of `total_levels`.
    pub level: usize,
    pub total_levels: usize,
    pub temperature: f64,
    /// Candidates so far, of `total_candidates`.
    pub candidates: u64,
    pub total_candidates: u64,
    /// Covariance analyses so far (start-up included).
    pub evaluations: u64,
    /// Start-up analyses done ahead of the run and not yet in `evaluations`: they show that
    /// a slow start-up works (how many there are depends on timing, so display them only).
    pub evaluations_ahead: u64,
    /// Archive members.
    pub archive: usize,
    /// Topology polish: analyses done, of at most `polish_budget` (0 until it starts).
    pub polish_analyses: u64,
    pub polish_budget: u64,
}

/// How a run spends its budget, with the state only that way needs.
// One value per run, never moved in a loop: the size of the `nsga2` variant costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
enum Strategy {
    /// The paper's Algorithm 1: one chain, its evaluator splitting the baselines over threads.
    OneChain,
    /// Several chains in rounds, with their steps taken ahead in parallel.
    Chains(MultiChain),
    /// A population bred and cut by NSGA-II survival.
    Nsga2(Genetic),
}

/// Where a run is, with the state only that stage needs.
#[derive(Debug)]
enum Stage {
    /// Drawing, repairing and descending to the start-up designs.
    Startup(Startup),
    /// The temperature schedule (or the generations of an `nsga2` run).
    Annealing,
    /// The topology polish after the last level.
    Polish(Box<PolishStage>),
    /// The schedule has ended, or a step failed.
    Finished,
}

/// One run of the annealer.
#[derive(Debug)]
pub struct Annealer {
    scenario: Scenario,
    encoding: Encoding,
    weights: Vec<f64>,
    neighbourhood: Neighbourhood,
    order: StepOrder,
    pool: rayon::ThreadPool,
    /// The evaluator of the start-up and of a one-chain run (baselines in parallel).
    single: SplitEvaluator,
    /// One evaluator per pool thread (several chains, `nsga2`).
    per_thread: Vec<Mutex<Evaluator>>,
    store: Store,
    archive: Archive<Solution>,
    /// Runs with a polish: per SC, the best feasible designs analysed before it.
    runners_up: RunnersUp,
    seed: u64,
    strategy: Strategy,
    stage: Stage,
    chains: Vec<Chain>,
    energy_weights: [f64; 3],
    temperature: f64,
    level: usize,
    total_levels: usize,
    round: usize,
    stats: Stats,
    reference_point: [f64; 3],
    /// Analyses the topology polish may do (0: the run has none).
    polish_budget: u64,
    /// [`AnnealOptions::step_time`].
    step_time: Duration,
    /// [`AnnealOptions::cancel`].
    cancel: Option<CancelFlag>,
}

impl Annealer {
    /// Replaces the cancel flag ([`AnnealOptions::cancel`]) from the next analysis on.
    pub fn set_cancel(&mut self, flag: Option<CancelFlag>) {
        self.single.set_cancel(flag.clone());
        for e in &self.per_thread {
            lock(e).set_cancel(flag.clone());
        }
        self.cancel = flag;
    }

    fn record(&mut self, canonical: &[u8], evaluation: &Evaluation) {
        self.stats.evaluations += 1;
        self.remember(canonical, evaluation);
    }

    /// Keeps an evaluated design in the store and among the runners-up.
    fn remember(&mut self, canonical: &[u8], evaluation: &Evaluation) {
        self.store.record(canonical, evaluation);
        self.runner_up(canonical, evaluation);
    }

    /// In a run with a polish, keeps an evaluated design's SC and objectives among the
    /// runners-up.
    fn runner_up(&mut self, canonical: &[u8], evaluation: &Evaluation) {
        if self.polish_budget > 0 {
            let sc = self.encoding.decode(canonical).sc;
            self.runners_up
                .record(&sc, evaluation.objectives(), evaluation.feasible());
        }
    }

    /// Offers an evaluated (canonical) genome to the archive.
    fn offer(&mut self, genome: Vec<u8>, evaluation: Evaluation) -> bool {
        let design = self.encoding.decode(&genome);
        let obj = evaluation.objectives();
        let feasible = evaluation.feasible();
        self.archive
            .insert(
                obj,
                feasible,
                Solution {
                    genome,
                    design,
                    evaluation,
                },
            )
            .entered()
    }

    /// One step: one repair evaluation of every pending start-up sample, or one candidate of
    /// every chain that still has candidates in this level. `Ok(false)` once the schedule has
    /// ended; an error when a chain panicked (the run is then over), or
    /// [`AnnealError::Cancelled`] (the step was dropped; the run can go on).
    pub fn step(&mut self) -> Result<bool, AnnealError> {
        match self.stage {
            Stage::Finished => Ok(false),
            Stage::Startup(_) => {
                self.sample_step()?;
                Ok(true)
            }
            Stage::Annealing => {
                self.anneal_step()?;
                Ok(true)
            }
            Stage::Polish(_) => {
                self.polish_step()?;
                Ok(true)
            }
        }
    }

    /// Runs the schedule to its end.
    pub fn run(&mut self) -> Result<(), AnnealError> {
        while self.step()? {}
        Ok(())
    }

    /// Ends the annealing (or an `nsga2` run's generations) before its schedule does: a
    /// multi-chain annealing run goes on to its topology polish, any other run ends. Does
    /// nothing outside the annealing stage. A run cut so ends at another archive than its
    /// whole schedule, and the caller says so.
    pub fn end_schedule(&mut self) {
        if matches!(self.stage, Stage::Annealing) {
            match self.strategy {
                Strategy::Nsga2(_) => self.stage = Stage::Finished,
                _ => self.begin_polish(),
            }
        }
    }

    fn fail(&mut self, chain: usize, message: String) -> AnnealError {
        self.stage = Stage::Finished;
        AnnealError::ChainPanicked { chain, message }
    }

    /// The candidates of the whole schedule: levels x inner iterations.
    fn schedule_candidates(&self) -> u64 {
        (self.total_levels * self.scenario.optimizer.inner_iterations.max(1)) as u64
    }
}

/// What a run shows of itself.
impl Annealer {
    /// The schedule has ended (T < min_temperature, or [`MAX_LEVELS`] reached), or a chain
    /// failed.
    pub fn finished(&self) -> bool {
        matches!(self.stage, Stage::Finished)
    }

    /// The scenario's schedule is longer than [`MAX_LEVELS`]: the run ends at the cap, above
    /// `min_temperature` (its archive says `complete = false`).
    pub fn level_capped(&self) -> bool {
        let o = &self.scenario.optimizer;
        level_cap_cuts(o.initial_temperature, o.min_temperature, o.cooling)
    }

    /// Where the run is.
    pub fn phase(&self) -> Phase {
        match self.stage {
            Stage::Startup(_) => Phase::Sampling,
            Stage::Annealing => Phase::Annealing,
            Stage::Polish(_) => Phase::Polishing,
            Stage::Finished => Phase::Finished,
        }
    }

    /// Progress for displays.
    pub fn progress(&self) -> Progress {
        let wanted = if matches!(self.strategy, Strategy::Nsga2(_)) {
            self.scenario.optimizer.population.max(2)
        } else {
            self.scenario.optimizer.normalization_samples.max(1)
        };
        let startup = match &self.stage {
            Stage::Startup(s) => s.progress(),
            _ => startup::StartupProgress {
                samples_found: wanted,
                ..Default::default()
            },
        };
        let (polish_analyses, polish_budget) = match &self.stage {
            Stage::Polish(p) => p.polish.progress(),
            _ => (0, 0),
        };
        Progress {
            phase: self.phase(),
            samples_found: startup.samples_found,
            samples_wanted: wanted,
            descents_done: startup.descents_done,
            descents: startup.descents,
            level: self.level,
            total_levels: self.total_levels,
            temperature: self.temperature,
            candidates: if matches!(self.strategy, Strategy::Nsga2(_)) {
                self.stats.evaluations
            } else {
                self.stats.candidates
            },
            total_candidates: self.total_candidates(),
            evaluations: self.stats.evaluations,
            evaluations_ahead: startup.evaluations_ahead,
            archive: self.archive.len(),
            polish_analyses,
            polish_budget,
        }
    }

    /// The current temperature.
    pub fn temperature(&self) -> f64 {
        self.temperature
    }

    /// Temperature levels completed.
    pub fn level(&self) -> usize {
        self.level
    }

    /// Temperature levels of the whole schedule (those with T >= min_temperature).
    pub fn total_levels(&self) -> usize {
        self.total_levels
    }

    /// Candidates of the whole schedule (`nsga2`: covariance analyses of the whole run, the
    /// start-up's included).
    pub fn total_candidates(&self) -> u64 {
        match &self.strategy {
            Strategy::Nsga2(g) => g.budget,
            _ => self.schedule_candidates(),
        }
    }

    /// The search algorithm of the run.
    pub fn algorithm(&self) -> Algorithm {
        match self.strategy {
            Strategy::Nsga2(_) => Algorithm::Nsga2,
            _ => Algorithm::Annealing,
        }
    }

    /// `nsga2` runs after the start-up: the population.
    pub fn population(&self) -> Option<&Population> {
        match &self.strategy {
            Strategy::Nsga2(g) => g.population.as_ref(),
            _ => None,
        }
    }

    /// The counters (all chains).
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The chains (empty during start-up).
    pub fn chains(&self) -> &[Chain] {
        &self.chains
    }

    /// Number of chains of the run (0 for `nsga2`).
    pub fn chain_count(&self) -> usize {
        match &self.strategy {
            Strategy::OneChain => 1,
            Strategy::Chains(m) => m.count(),
            Strategy::Nsga2(_) => 0,
        }
    }

    /// Threads of the run's pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The archive.
    pub fn archive(&self) -> &Archive<Solution> {
        &self.archive
    }

    /// The energy weights (1 / standard deviation of each objective).
    pub fn energy_weights(&self) -> [f64; 3] {
        self.energy_weights
    }

    /// The hypervolume reference point ([`reference_point`](fn@crate::optimize::reference_point)).
    pub fn reference_point(&self) -> [f64; 3] {
        self.reference_point
    }

    /// The archive's hypervolume against the reference point.
    pub fn hypervolume(&self) -> f64 {
        hypervolume(&self.archive.points(), self.reference_point)
    }

    /// The analyses so far per gene of the genome (the convergence verdict's measure of work,
    /// docs/model.md#convergence-verdict).
    pub fn analyses_per_gene(&self) -> f64 {
        self.stats.evaluations as f64 / self.encoding.len().max(1) as f64
    }

    /// The scenario of the run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Every design evaluated so far.
    pub fn store(&self) -> &Store {
        &self.store
    }

    /// Ends the run, giving back its store.
    pub fn into_store(self) -> Store {
        self.store
    }
}
