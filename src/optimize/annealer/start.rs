//! Creating a run: the richest design's check, the schedule, the thread pool and evaluators,
//! the start-up tasks (the samples, and for several chains the cost descents with their lean
//! hosts and the non-cooperative designs), and the warm-start designs.

use super::chains::MultiChain;
use super::nsga2::Genetic;
use super::parallel::cancellable;
use super::polish_stage::POLISH_SHARE;
use super::startup::{Startup, StartupTask};
use super::{AnnealError, AnnealOptions, Annealer, Stage, StartError, Stats, Strategy};
use crate::eval::{Evaluation, Evaluator};
use crate::model::{Algorithm, Design, Scenario};
use crate::optimize::archive::Archive;
use crate::optimize::chain::{StepOrder, stream};
use crate::optimize::descent::{Descent, LoweringOrder};
use crate::optimize::encoding::Encoding;
use crate::optimize::evaluation::SplitEvaluator;
use crate::optimize::lean_hosts;
use crate::optimize::non_cooperative;
use crate::optimize::reference_point::reference_point;
use crate::optimize::runners_up::RunnersUp;
use crate::optimize::store::{DEFAULT_STORE_BYTES, Store};
use std::collections::VecDeque;
use std::sync::Mutex;

/// Largest number of temperature levels: a schedule whose cooling factor is so close to 1
/// that it would take more ends here, above `min_temperature` ([`level_cap_cuts`]).
pub const MAX_LEVELS: usize = 1_000_000;
/// First stream number of the start-up samples of a multi-chain run (chains use 1..=C).
const SAMPLE_STREAMS: u64 = 1 << 32;
/// First random stream of the cost descents (one per descent, after the samples' streams).
const DESCENT_STREAMS: u64 = 2 << 32;

impl StartError {
    fn new(error: AnnealError, store: Store) -> Self {
        Self {
            error,
            store: Box::new(store),
        }
    }
}

impl Annealer {
    /// Starts a run (start-up step 1; the samples are drawn by the first steps).
    pub fn new(scenario: &Scenario, options: AnnealOptions) -> Result<Self, AnnealError> {
        Self::warm_started(
            scenario,
            options,
            &[],
            Store::new(scenario, DEFAULT_STORE_BYTES),
        )
        .map_err(|e| e.error)
    }

    /// Starts a run whose archive is seeded with `warm_start` designs (re-evaluated under
    /// `scenario`) and which records into `store` (retargeted to `scenario` by the caller).
    /// When the run cannot start (no design can be feasible, a cancellation, no threads), the
    /// error comes with the store, holding what it held and the warm-start designs evaluated.
    pub fn warm_started(
        scenario: &Scenario,
        options: AnnealOptions,
        warm_start: &[Design],
        store: Store,
    ) -> Result<Self, StartError> {
        let cancel = options.cancel.clone();
        let fresh = || {
            let mut e = Evaluator::new(scenario);
            e.set_cancel(cancel.clone());
            e
        };
        let richest = match cancellable(|| richest_evaluation(&mut fresh())) {
            Ok(Ok(r)) => r,
            Ok(Err(e)) | Err(e) => return Err(StartError::new(e, store)),
        };
        let threads = if options.threads == 0 {
            std::thread::available_parallelism().map_or(1, usize::from)
        } else {
            options.threads
        };
        let pool = match rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|k| format!("coopnav-anneal-{k}"))
            .build()
        {
            Ok(p) => p,
            Err(e) => return Err(StartError::new(AnnealError::Threads(e.to_string()), store)),
        };
        let warm_given = !warm_start.is_empty();
        let mut a = Self::created(
            scenario,
            &options,
            (pool, threads),
            &fresh,
            store,
            warm_given,
        );
        if let Err(e) = a.start_descents(&richest) {
            return Err(StartError::new(e, a.into_store()));
        }
        if let Err(e) = a.evaluate_warm_start(warm_start) {
            return Err(StartError::new(e, a.into_store()));
        }
        Ok(a)
    }

    /// The run at the start of its start-up, on `pool` of `threads` threads (`fresh`: a new
    /// evaluator of the scenario; `warm_given`: the run has warm-start designs).
    fn created(
        scenario: &Scenario,
        options: &AnnealOptions,
        (pool, threads): (rayon::ThreadPool, usize),
        fresh: &dyn Fn() -> Evaluator,
        store: Store,
        warm_given: bool,
    ) -> Self {
        let settings = &scenario.optimizer;
        let levels = count_levels(
            settings.initial_temperature,
            settings.min_temperature,
            settings.cooling,
        );
        let genetic = settings.algorithm == Algorithm::Nsga2;
        let count = if genetic {
            settings.population.max(2)
        } else {
            settings.normalization_samples.max(1)
        };
        let seed = options.seed;
        // The annealing schedule's candidates: nsga2's budget of analyses.
        let budget = (levels * settings.inner_iterations.max(1)) as u64;
        let (strategy, tasks) = Strategy::of(scenario, seed, count, budget, threads);
        let order = match strategy {
            Strategy::OneChain => StepOrder::Paper,
            _ => StepOrder::DrawFirst { lazy: options.lazy },
        };
        let per_thread = match strategy {
            Strategy::OneChain => Vec::new(),
            _ => per_thread_evaluators(fresh(), pool.current_num_threads()),
        };
        let mut a = Self {
            scenario: scenario.clone(),
            encoding: Encoding::new(scenario),
            weights: scenario.normalized_weights(),
            neighbourhood: options.neighbourhood,
            order,
            pool,
            single: SplitEvaluator::new(scenario),
            per_thread,
            store,
            archive: Archive::new(),
            runners_up: RunnersUp::new(),
            seed,
            stage: Stage::Startup(Startup::new(tasks, warm_given)),
            chains: Vec::new(),
            energy_weights: [1.0; 3],
            temperature: settings.initial_temperature,
            level: 0,
            round: 0,
            stats: Stats {
                evaluations: 1,
                ..Stats::default()
            },
            reference_point: reference_point(scenario),
            total_levels: if genetic {
                // An estimate until the start-up has spent its share of the budget.
                usize::try_from(budget.div_ceil(count as u64)).unwrap_or(usize::MAX)
            } else {
                levels
            },
            polish_budget: match strategy {
                Strategy::Chains(_) if settings.polish => budget / POLISH_SHARE,
                _ => 0,
            },
            strategy,
            step_time: options.step_time,
            cancel: options.cancel.clone(),
        };
        a.single.set_cancel(a.cancel.clone());
        a
    }

    /// Multi-chain annealing runs: the cost descents' tasks, the lean hosts they start from,
    /// and the non-cooperative designs, all analysed as part of the descents' share.
    fn start_descents(&mut self, richest: &Evaluation) -> Result<(), AnnealError> {
        let descents = match self.strategy {
            // One chain is the paper's Algorithm 1: no descents.
            Strategy::Chains(_) => self.scenario.optimizer.descents,
            _ => 0,
        };
        if descents == 0 {
            return Ok(());
        }
        // Every descent starts at the richest design: the analysis of the check above,
        // already counted, stands for all of them.
        let top = self.encoding.encode(&Design::richest(&self.scenario));
        self.remember(&top, richest);
        let mut analyses = 1;
        let lean_start = self.lean_start(richest, &mut analyses)?;
        let tasks = self.descent_tasks(descents, richest, lean_start.as_ref());
        let non_cooperative = self.analyse_non_cooperative(&mut analyses)?;
        if let Stage::Startup(s) = &mut self.stage {
            s.ahead.extend(tasks.iter().map(|_| VecDeque::new()));
            s.tasks.extend(tasks);
            s.descent_analyses = analyses;
            s.non_cooperative = non_cooperative;
        }
        Ok(())
    }

    /// The lean hosts of the richest SC, where the lean descents start (canonical genome and
    /// evaluation); the search's analyses are recorded and counted in `analyses`.
    fn lean_start(
        &mut self,
        richest: &Evaluation,
        analyses: &mut u64,
    ) -> Result<Option<(Vec<u8>, Evaluation)>, AnnealError> {
        let (scenario, single, pool) = (&self.scenario, &mut self.single, &self.pool);
        let lean = cancellable(|| {
            pool.install(|| lean_hosts::search(scenario, richest, |d| single.evaluate(d)))
        })?;
        for (design, evaluation) in &lean.analysed {
            let canonical = self.encoding.encode(design);
            self.record(&canonical, evaluation);
            *analyses += 1;
        }
        Ok(lean.lean.map(|(design, evaluation)| {
            let genome = self.encoding.encode(&design);
            self.remember(&genome, &evaluation);
            (genome, evaluation)
        }))
    }

    /// The tasks of `descents` cost descents from the richest design, or, every second one,
    /// from `lean_start`.
    fn descent_tasks(
        &self,
        descents: usize,
        richest: &Evaluation,
        lean_start: Option<&(Vec<u8>, Evaluation)>,
    ) -> Vec<StartupTask> {
        let scenario = &self.scenario;
        (0..descents)
            .map(|k| {
                let rng = stream(self.seed, DESCENT_STREAMS + k as u64);
                // Every second descent is lean (docs/model.md#lean-descents) and tries its
                // lowerings in a random order; the others try the largest saving first.
                let order = if k % 2 == 0 {
                    LoweringOrder::LargestSavingFirst
                } else {
                    LoweringOrder::Random
                };
                let descent = match lean_start {
                    Some((g, e)) if k % 2 == 1 => Descent::from_genome(
                        rng.clone(),
                        scenario,
                        &self.encoding,
                        g.clone(),
                        e.clone(),
                        order,
                    ),
                    _ => Descent::new(
                        rng.clone(),
                        scenario,
                        &self.encoding,
                        richest.clone(),
                        order,
                    ),
                };
                StartupTask::descent(rng, descent)
            })
            .collect()
    }

    /// The non-cooperative designs, a few analyses (recorded and counted in `analyses`);
    /// the feasible ones, to be offered when the start-up ends.
    fn analyse_non_cooperative(
        &mut self,
        analyses: &mut u64,
    ) -> Result<Vec<(Vec<u8>, Evaluation)>, AnnealError> {
        let (scenario, single, pool) = (&self.scenario, &mut self.single, &self.pool);
        let analysed = cancellable(|| {
            pool.install(|| non_cooperative::analyse(scenario, |d| single.evaluate(d)))
        })?;
        let mut feasible = Vec::new();
        for (design, evaluation) in analysed {
            let canonical = self.encoding.encode(&design);
            self.record(&canonical, &evaluation);
            *analyses += 1;
            if evaluation.feasible() {
                feasible.push((canonical, evaluation));
            }
        }
        Ok(feasible)
    }

    /// Evaluates the warm-start designs that fit the scenario and offers them now (before any
    /// sample), so the archive shows them during start-up.
    fn evaluate_warm_start(&mut self, warm_start: &[Design]) -> Result<(), AnnealError> {
        for d in warm_start {
            if d.sc.n() != self.scenario.n() || d.topologies.len() != self.scenario.baselines.len()
            {
                continue;
            }
            let genome = self.encoding.encode(d);
            let design = self.encoding.decode(&genome);
            let single = &mut self.single;
            let evaluation = cancellable(|| self.pool.install(|| single.evaluate(&design)))?;
            let canonical = self.encoding.encode(&design);
            self.record(&canonical, &evaluation);
            self.offer(canonical, evaluation);
        }
        Ok(())
    }
}

impl Strategy {
    /// The strategy of `scenario`'s settings and its start-up samples (`count` of them; an
    /// `nsga2` run's `budget` of analyses, its first batch of `threads` children).
    fn of(
        scenario: &Scenario,
        seed: u64,
        count: usize,
        budget: u64,
        threads: usize,
    ) -> (Self, Vec<StartupTask>) {
        let settings = &scenario.optimizer;
        if settings.algorithm == Algorithm::Nsga2 {
            let g = Genetic {
                budget,
                population: None,
                batch: threads,
            };
            (Strategy::Nsga2(g), sample_tasks(seed, count))
        } else if settings.chains.max(1) == 1 {
            let tasks = vec![StartupTask::new(stream(seed, 0), count)];
            (Strategy::OneChain, tasks)
        } else {
            let multi = MultiChain::new(settings.chains);
            (Strategy::Chains(multi), sample_tasks(seed, count))
        }
    }
}

/// The start-up samples of a multi-chain or `nsga2` run: `count` of them, each with its own
/// stream.
fn sample_tasks(seed: u64, count: usize) -> Vec<StartupTask> {
    (0..count)
        .map(|k| StartupTask::new(stream(seed, SAMPLE_STREAMS + k as u64), 1))
        .collect()
}

/// One evaluator per pool thread, `first` and copies sharing its caches.
fn per_thread_evaluators(first: Evaluator, threads: usize) -> Vec<Mutex<Evaluator>> {
    let mut evaluators: Vec<Evaluator> = (1..threads).map(|_| first.sharing_caches()).collect();
    evaluators.insert(0, first);
    evaluators.into_iter().map(Mutex::new).collect()
}

/// The richest design's evaluation ([`Design::richest`]). When it misses a requirement, so
/// does every design: the error gives its worst ratio per baseline.
fn richest_evaluation(evaluator: &mut Evaluator) -> Result<Evaluation, AnnealError> {
    let design = Design::richest(evaluator.scenario());
    let richest = evaluator.evaluate(&design);
    if richest.feasible() {
        Ok(richest)
    } else {
        Err(AnnealError::Infeasible {
            worst_ratio: richest.baselines.iter().map(|b| b.worst_ratio).collect(),
        })
    }
}

/// Number of temperature levels T0, T0 c, T0 c², … that are >= `t_min`, at most
/// [`MAX_LEVELS`].
pub fn count_levels(t0: f64, t_min: f64, cooling: f64) -> usize {
    schedule_levels(t0, t_min, cooling).0
}

/// Whether [`MAX_LEVELS`] ends the schedule before its temperature falls below `t_min`.
pub fn level_cap_cuts(t0: f64, t_min: f64, cooling: f64) -> bool {
    schedule_levels(t0, t_min, cooling).1
}

/// The schedule's levels, and whether the cap cut it.
fn schedule_levels(t0: f64, t_min: f64, cooling: f64) -> (usize, bool) {
    if !(t0.is_finite() && t_min > 0.0 && cooling > 0.0 && cooling < 1.0) {
        return (usize::from(t0 >= t_min), false);
    }
    let mut t = t0;
    let mut levels = 0;
    while t >= t_min {
        if levels == MAX_LEVELS {
            return (levels, true);
        }
        levels += 1;
        t *= cooling;
    }
    (levels, false)
}
