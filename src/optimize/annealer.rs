//! The annealer (docs/spec.md §6): one or several chains ([`Chain`]) that together spend the
//! scenario's budget (`total_levels × inner_iterations` candidates) and feed one shared
//! archive. Each [`Annealer::step`] does a bounded amount of work (a start-up evaluation per
//! pending sample or a few repair steps ahead, or one round of candidates, with at most about
//! 50 ms of look-ahead below), so a caller can pause, snapshot or stop between steps. Timing never touches a random stream: the same scenario, seed, chain count,
//! operator and warm start give the same archive, whatever the number of threads.
//!
//! **One chain** (`optimizer.chains = 1`) is the paper's Algorithm 1 exactly as coopnav has
//! always run it: one random stream for start-up and annealing, the Metropolis draw taken
//! only for a feasible candidate that does not enter the archive.
//!
//! **Several chains** (the default): in every temperature level the `inner_iterations`
//! candidates are shared out over the chains (chain c does `inner / C`, one more when
//! `c < inner % C`), in rounds of one candidate per chain. Within a round every chain reads
//! the archive as it was at the start of the round; after the round their offers are inserted
//! in chain order. At the end of a level every chain restarts from a uniformly random archive
//! member drawn with its own stream, in chain order (the paper's rule). Chain c anneals its own weighting
//! of the three normalised objectives ([`direction`]), so the chains pull towards different
//! parts of the front. Its step draws the Metropolis number first and analyses the covariance
//! only when the outcome depends on feasibility (*lazy constraint*, [`StepOrder::DrawFirst`]).
//!
//! *Look-ahead* (how several chains use the threads; the result is the one of the rounds
//! above, bit for bit): a step reads the archive only through one question, whether its
//! candidate's objectives would enter ([`Outcome::holds_for`]), and the archive changes only
//! when a candidate enters, which is rare. So at the start of a level every chain takes all
//! its steps of the level at once against the archive as it is, the chains in parallel; the
//! rounds then apply them in order, and a step whose question the archive now answers
//! differently is taken again; when that leaves the chain in the state it had reached
//! (an infeasible candidate, or one the Metropolis draw accepts either way) the chain's later
//! steps stand, otherwise they are dropped and taken again from there. One synchronisation per level instead of one per round, or one per 50 ms of
//! look-ahead where a level takes longer (large swarms), so that a step stays short. While
//! the last chains of a level are still working, a thread with nothing left to start takes
//! finished chains into the next level (restarted against the same archive); those steps
//! stand when the real restart gives the same chain state, so the wait at the end of a level
//! is used.
//!
//! **`nsga2`** (`optimizer.algorithm = "nsga2"`): the same run loop with a population
//! ([`super::genetic`]) instead of chains. The start-up repairs `population` samples (as for
//! several chains); each step then analyses a batch of the current generation's children in
//! parallel, offers the feasible ones to the archive in child order, and applies the survival
//! when the generation is complete. The run ends when it has done as many analyses as the
//! annealing schedule has candidates (start-up included).
//!
//! Start-up (documented deviation: the paper redraws random designs until one is feasible,
//! which almost never happens here):
//! 1. The richest design ([`Design::richest`]) is evaluated; if it is infeasible, no design
//!    is feasible and [`AnnealError::Infeasible`] reports its worst ratio per baseline.
//! 2. `normalization_samples` (at least 1) feasible designs are drawn by *random draw and
//!    repair*: a uniformly random genome is evaluated; while it is infeasible, a few random
//!    *enrichments* are applied (raise one sensor level by one, fit UWB on a UAV, switch a
//!    measurement on whose hardware is fitted, merge two filters of a baseline into one),
//!    `1 + (available enrichments) / 10` per round, and it is evaluated again. Every
//!    enrichment strictly increases the richness (levels, bits on, fewer filters), so the
//!    repair ends, at the latest at a design with everything on and one filter, which has
//!    the richest design's covariance and is feasible. With one chain the samples are drawn
//!    one after the other from the run's stream; with several, each sample has its own
//!    stream and they are repaired in parallel, each up to 16 steps ahead of
//!    the run (they are independent), so the threads do not wait at every repair step; a
//!    call computes ahead for about [`AnnealOptions::step_time`] and commits a step only
//!    once every sample has one, so a step stays short at any N. Beside the samples, a
//!    multi-chain annealing run does `descents` cost descents of the sensor configuration
//!    ([`super::descent`]), in parallel in the same way: the 1st, 3rd, ... try the lowering
//!    that saves the most first, the others a random order, and those are lean descents
//!    when the scenario has lean hosts ([`super::lean_hosts`], up to N = 5); they may do up
//!    to a third of the schedule's candidates in analyses, which replace the first levels.
//! 3. Energy weights: 1 / the sample standard deviation of each objective over those
//!    designs (1 / max(|mean|, 1) when the deviation is 0 or there is one sample).
//! 4. The warm-start designs (when the run is created), the samples and the descents' ends
//!    are offered to the archive. With one chain the
//!    current design is the first sample, or a random archive member when warm-started; with
//!    several, each chain starts as after a level.

use super::Solution;
use super::archive::Archive;
pub use super::chain::Stats;
use super::chain::{Analyser, Chain, Outcome, StepContext, StepOrder, stream};
use super::checkpoint::AnnealerState;
use super::descent::{Descent, LoweringOrder};
use super::encoding::{Encoding, GeneKind};
use super::evaluation::SplitEvaluator;
use super::genetic::{Member, Population};
use super::hypervolume::hypervolume;
use super::lean_hosts;
use super::non_cooperative;
use super::polish::Polish;
use super::reference::reference_point;
use super::runners_up::RunnersUp;
use super::store::{DEFAULT_STORE_BYTES, Store};
use crate::eval::{CancelFlag, Evaluation, Evaluator, is_cancelled};
use crate::model::{Algorithm, Design, Neighbourhood, Scenario, SensorConfig};
use crate::sync::{lock, panic_message};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Largest number of temperature levels (guards a cooling factor outside (0, 1)).
const MAX_LEVELS: usize = 1_000_000;
/// Repair steps a start-up sample of a multi-chain run takes ahead of the run at most.
const REPAIR_AHEAD: usize = 16;
/// Steps a cost descent takes ahead of the run at most: one, because its designs are the
/// richest and dearest to analyse, and a step of the run must stay short.
const DESCENT_AHEAD: usize = 1;
/// First stream number of the start-up samples of a multi-chain run (chains use 1..=C).
const SAMPLE_STREAMS: u64 = 1 << 32;
/// The stream of the topology polish (its host orders and walk orders).
const POLISH_STREAM: u64 = 3 << 32;
/// The topology polish may do this share of the schedule's candidates (1 / POLISH_SHARE)...
const POLISH_SHARE: u64 = 3;
/// ... and, with the descents' analyses, at most this share (1 / DESCENTS_AND_POLISH_SHARE):
/// the annealing keeps at least half of the schedule.
const DESCENTS_AND_POLISH_SHARE: u64 = 2;
/// Besides the archive's SCs the polish walks this many of the runners-up's at first, and
/// as many more each time its walks run out before its budget, up to [`POLISH_RESERVE`].
const POLISH_EXTRA_SCS: usize = 8;
const POLISH_RESERVE: usize = 8 * POLISH_EXTRA_SCS;
/// The cost descents may do at most this share of the schedule's candidates
/// (1 / DESCENT_SHARE); where they end sooner, the annealing keeps the rest.
const DESCENT_SHARE: u64 = 3;

/// Why a run cannot start or go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnnealError {
    /// Even the richest design misses a requirement: no design is feasible.
    #[error("no design can meet the requirements: the richest design's worst ratio is {}", fmt_ratios(.worst_ratio))]
    Infeasible {
        /// The richest design's worst ratio per baseline (> 1 means missed).
        worst_ratio: Vec<f64>,
    },
    /// A chain (or a start-up sample) panicked; the run is over.
    #[error("chain {} panicked: {message}", .chain + 1)]
    ChainPanicked { chain: usize, message: String },
    /// The analysis of an `nsga2` child panicked; the run is over.
    #[error("the analysis of child {} of generation {} panicked: {message}", .child + 1, .generation + 1)]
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
        .map(|(b, x)| format!("baseline {}: {x:.4}", b + 1))
        .collect::<Vec<_>>()
        .join(", ")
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

/// The energy direction of chain `c` of `count`: chain 0 weighs the three normalised
/// objectives equally (the paper's energy); the others are spread over the simplex by the
/// R2 low-discrepancy sequence, with every weight at least `FLOOR` of the total. The
/// components sum to 3.
pub fn direction(c: usize, count: usize) -> [f64; 3] {
    const FLOOR: f64 = 0.05;
    if c == 0 || count <= 1 {
        return [1.0; 3];
    }
    // R2 sequence (plastic number), mapped to the simplex by the square-root rule.
    let u1 = (0.5 + c as f64 * 0.754_877_666_246_692_7).fract();
    let u2 = (0.5 + c as f64 * 0.569_840_290_998_053_3).fract();
    let s = u1.sqrt();
    let x = [1.0 - s, s * (1.0 - u2), s * u2];
    let mut d = [0.0; 3];
    for k in 0..3 {
        d[k] = 3.0 * (FLOOR + (1.0 - 3.0 * FLOOR) * x[k]);
    }
    d
}

/// The designs a step analysed, in order: canonical genome and evaluation (`None`: found
/// infeasible without a full evaluation, counted but not stored).
type Evaluated = Vec<(Vec<u8>, Option<Evaluation>)>;

/// A start-up slot: draws random genomes and repairs them until it has `wanted` feasible ones.
#[derive(Debug, Clone, PartialEq)]
struct Slot {
    rng: ChaCha8Rng,
    wanted: usize,
    /// The raw genome being repaired.
    genome: Option<Vec<u8>>,
    found: Vec<(Vec<u8>, Evaluation)>,
    /// A cost descent's slot instead of a sample's (its `rng` is unused).
    descent: Option<Descent>,
}

impl Slot {
    fn done(&self) -> bool {
        match &self.descent {
            Some(d) => d.finished(),
            None => self.found.len() >= self.wanted,
        }
    }

    /// Steps the slot may take ahead of the run.
    fn ahead_limit(&self) -> usize {
        if self.descent.is_some() {
            DESCENT_AHEAD
        } else {
            REPAIR_AHEAD
        }
    }

    /// One step of the slot: a descent's analysis, or a sample's repair step.
    fn step(&mut self, scenario: &Scenario, encoding: &Encoding, on: &OnThread) -> Evaluated {
        match &mut self.descent {
            Some(d) => d
                .step(scenario, encoding, &mut |x| {
                    on.with(|e| e.evaluate_if_feasible(x))
                })
                .into_iter()
                .collect(),
            None => self.repair_step(scenario, encoding, &mut |x| on.with(|e| e.evaluate(x))),
        }
    }

    /// One evaluation of the repair (two when the repair runs out of enrichments); returns
    /// what was evaluated, for the store.
    fn repair_step(
        &mut self,
        scenario: &Scenario,
        encoding: &Encoding,
        evaluate: &mut dyn FnMut(&Design) -> Evaluation,
    ) -> Evaluated {
        let mut genome = match self.genome.take() {
            Some(g) => g,
            None => encoding.random(&mut self.rng),
        };
        let design = encoding.decode(&genome);
        let evaluation = evaluate(&design);
        let canonical = encoding.encode(&design);
        let mut out = vec![(canonical.clone(), Some(evaluation.clone()))];
        if evaluation.feasible() {
            self.found.push((canonical, evaluation));
            return out;
        }
        // Enrich the raw genome (not the canonical one): a UWB presence bit set while the
        // common level is still 0 must survive until the level is raised.
        if !repair_round(encoding, &mut genome, &mut self.rng) {
            // Everything on and one filter per baseline: the richest design's covariance,
            // which was checked feasible; reached only if the evaluator disagrees.
            let design = Design::richest(scenario);
            let evaluation = evaluate(&design);
            let canonical = encoding.encode(&design);
            out.push((canonical.clone(), Some(evaluation.clone())));
            self.found.push((canonical, evaluation));
            return out;
        }
        self.genome = Some(genome);
        out
    }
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
    /// The evaluator of a one-chain run (baselines in parallel).
    single: SplitEvaluator,
    /// One evaluator per pool thread (several chains).
    per_thread: Vec<Mutex<Evaluator>>,
    store: Store,
    archive: Archive<Solution>,
    /// Runs with a polish: per SC, the best feasible designs analysed before it.
    runners_up: RunnersUp,
    seed: u64,
    chain_count: usize,
    slots: Vec<Slot>,
    /// Per slot (several chains), the repair steps it has taken ahead of the run: the slot
    /// after each and what it evaluated ([`Annealer::take_repair_step`]).
    slots_ahead: Vec<VecDeque<(Slot, Evaluated)>>,
    warm_given: bool,
    chains: Vec<Chain>,
    /// Per chain (several chains), the steps it has taken ahead of the run in the current
    /// level, against the archive as it was then ([`Annealer::take_round`]).
    ahead: Vec<VecDeque<Ahead>>,
    /// Per chain, steps of the next level it took while a thread was otherwise idle: the
    /// chain after the restart they assume, and the steps ([`look_ahead`]).
    next_level: Vec<Option<(Chain, VecDeque<Ahead>)>>,
    energy_weights: [f64; 3],
    temperature: f64,
    level: usize,
    total_levels: usize,
    round: usize,
    phase: Phase,
    stats: Stats,
    reference_point: [f64; 3],
    /// `nsga2` runs: the population (from the end of the start-up) and the budget of
    /// covariance analyses (start-up included).
    genetic: Option<Genetic>,
    /// Analyses done by the start-up's cost descents (the non-cooperative designs' too).
    descent_analyses: u64,
    /// The feasible non-cooperative designs (canonical genome, evaluation), offered after the
    /// descents' ends when the start-up ends.
    non_cooperative: Vec<(Vec<u8>, Evaluation)>,
    /// Analyses the topology polish may do (0: the run has none).
    polish_budget: u64,
    /// The polish under way, and the run's state at its start (what a checkpoint holds while
    /// it runs: a resumed run polishes again from there).
    polish: Option<(Polish, AnnealerState)>,
    /// [`AnnealOptions::step_time`].
    step_time: Duration,
    /// [`AnnealOptions::cancel`].
    cancel: Option<CancelFlag>,
}

/// The state of an `nsga2` run beside the annealer's shared parts (archive, store, counters).
#[derive(Debug)]
struct Genetic {
    /// Covariance analyses the run may do, start-up included: the annealing schedule's number
    /// of candidates, so both algorithms get the same budget.
    budget: u64,
    population: Option<Population>,
    /// Children analysed per step: adapted so that a step takes about [`STEP_TIME`] (more
    /// children per step keep the threads busier; the result never depends on it).
    batch: usize,
}

/// What a step of an `nsga2` run aims to take.
const STEP_TIME: Duration = Duration::from_millis(40);

/// First random stream of the cost descents (one per descent, after the samples' streams).
const DESCENT_STREAMS: u64 = 2 << 32;

/// A step a chain took ahead of the run: the chain after it (its counters not yet merged
/// with those of the run's chain) and its outcome.
#[derive(Debug, Clone, PartialEq)]
struct Ahead {
    chain: Chain,
    outcome: Outcome,
}

/// Runs `f` on every item in parallel; after every item has run, a panic becomes
/// [`ItemFailure::Panicked`] of the first item (in item order) that panicked, and otherwise a
/// cancelled item [`ItemFailure::Cancelled`].
fn par_guarded<T: Send, R: Send>(
    pool: &rayon::ThreadPool,
    items: &mut [T],
    f: impl Fn(usize, &mut T) -> R + Sync,
) -> Result<Vec<R>, ItemFailure> {
    let results: Vec<Result<R, Box<dyn std::any::Any + Send>>> = pool.install(|| {
        items
            .par_iter_mut()
            .enumerate()
            .map(|(k, t)| catch_unwind(AssertUnwindSafe(|| f(k, t))))
            .collect()
    });
    let mut out = Vec::with_capacity(results.len());
    let mut cancelled = false;
    for (k, r) in results.into_iter().enumerate() {
        match r {
            Ok(x) => out.push(x),
            Err(p) if is_cancelled(p.as_ref()) => cancelled = true,
            Err(p) => return Err(ItemFailure::Panicked(k, panic_message(p.as_ref()))),
        }
    }
    if cancelled {
        return Err(ItemFailure::Cancelled);
    }
    Ok(out)
}

/// A chain's look-ahead: from `chain` (chain number `c`), `steps` steps to the end of the
/// level, and then, if a thread has nothing else to do, up to `next_steps` of the next level.
/// `stale` holds the steps the chain had taken from `chain` before the first of them stopped
/// holding for the archive: when that step, taken again, leaves the chain in the same state,
/// the others follow from it as before and are kept (each is checked against the archive
/// when its round comes, as every step is).
struct Job {
    c: usize,
    chain: Chain,
    steps: usize,
    next_steps: usize,
    stale: VecDeque<Ahead>,
}

/// What the jobs took, by job index, in job order: this level's steps (or the panic message
/// of a job), and the next level's steps some took (the chain after the restart, then the
/// steps).
type Taken = (
    Vec<(usize, Result<VecDeque<Ahead>, String>)>,
    Vec<(usize, (Chain, VecDeque<Ahead>))>,
);

/// How long one look-ahead takes steps at most by default ([`AnnealOptions::step_time`]):
/// it bounds how long an annealer step can take, so that pause, stop and snapshots stay
/// prompt at any N. Only how far ahead the chains get depends on it, never a step.
pub const LOOK_AHEAD_TIME: Duration = Duration::from_millis(50);

/// Runs the look-ahead `jobs` on the pool, each thread taking the next job when it is free;
/// a job stops early, after at least one step, once `time` has passed.
/// A thread with no job left to start, while another still works, takes a finished chain
/// into the next level (context `next`, after the level's restart against the same archive),
/// one step at a time until every job is done: otherwise idle time. Those steps stand only if
/// the real restart ends in the same chain state ([`Chain::same_state`]) and their archive
/// questions get the same answers; how many there are depends on timing, the steps not.
fn look_ahead(
    pool: &rayon::ThreadPool,
    ctx: &StepContext<'_>,
    next: Option<StepContext<'_>>,
    per_thread: &[Mutex<Evaluator>],
    jobs: &[Job],
    time: Duration,
) -> Taken {
    let deadline = Instant::now() + time;
    let queue = AtomicUsize::new(0);
    let running = AtomicUsize::new(jobs.len());
    let taken = Mutex::new(Vec::with_capacity(jobs.len()));
    let finished = Mutex::new(Vec::new());
    let extended = Mutex::new(Vec::new());
    pool.scope(|s| {
        for _ in 0..pool.current_num_threads() {
            s.spawn(|_| {
                loop {
                    let j = queue.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = jobs.get(j) else { break };
                    let r = catch_unwind(AssertUnwindSafe(|| {
                        let mut chain = job.chain.clone();
                        let mut steps = VecDeque::with_capacity(job.steps);
                        if let Some(first) = job.stale.front() {
                            let outcome = chain.propose(ctx, &mut OnThread(per_thread));
                            let same = chain.same_state(&first.chain);
                            steps.push_back(Ahead {
                                chain: chain.clone(),
                                outcome,
                            });
                            if same && job.stale.len() > 1 {
                                steps.extend(job.stale.iter().skip(1).cloned());
                                chain = job.stale.back().map_or(chain, |a| a.chain.clone());
                            }
                        }
                        while steps.len() < job.steps
                            && (steps.is_empty() || Instant::now() < deadline)
                        {
                            let outcome = chain.propose(ctx, &mut OnThread(per_thread));
                            steps.push_back(Ahead {
                                chain: chain.clone(),
                                outcome,
                            });
                        }
                        (steps, chain)
                    }));
                    match r {
                        Ok((steps, end)) => {
                            // Only a chain at the end of its level can go on into the next.
                            if steps.len() == job.steps {
                                lock(&finished).push((j, end));
                            }
                            lock(&taken).push((j, Ok(steps)));
                        }
                        // A cancelled job took no step: the round is not committed.
                        Err(p) if is_cancelled(p.as_ref()) => {
                            lock(&taken).push((j, Ok(VecDeque::new())));
                        }
                        Err(p) => lock(&taken).push((j, Err(panic_message(p.as_ref())))),
                    }
                    running.fetch_sub(1, Ordering::SeqCst);
                }
                let Some(next) = &next else { return };
                while running.load(Ordering::SeqCst) > 0 {
                    let Some((j, mut chain)) = lock(&finished).pop() else {
                        return;
                    };
                    // A panic (or a cancellation) here is dropped: the step is taken again when
                    // it is due.
                    let r = catch_unwind(AssertUnwindSafe(|| {
                        chain.restart(next.encoding, next.archive);
                        let start = chain.clone();
                        let mut steps = VecDeque::new();
                        while steps.len() < jobs[j].next_steps && running.load(Ordering::SeqCst) > 0
                        {
                            let outcome = chain.propose(next, &mut OnThread(per_thread));
                            steps.push_back(Ahead {
                                chain: chain.clone(),
                                outcome,
                            });
                        }
                        (start, steps)
                    }));
                    if let Ok(x) = r {
                        lock(&extended).push((j, x));
                    }
                }
            });
        }
    });
    let mut taken = std::mem::take(&mut *lock(&taken));
    let mut extended = std::mem::take(&mut *lock(&extended));
    taken.sort_by_key(|(j, _)| *j);
    extended.sort_by_key(|(j, _)| *j);
    (taken, extended)
}

/// A start-up slot's share of [`slots_ahead`]: its state after the steps it has ahead (`ahead`
/// of them before this call, `taken` in it), and whether a thread is taking a step of it.
struct SlotWork {
    slot: Slot,
    ahead: usize,
    taken: Vec<(Slot, Evaluated)>,
    busy: bool,
}

impl SlotWork {
    fn open(&self) -> bool {
        !self.busy && !self.slot.done() && self.ahead + self.taken.len() < self.slot.ahead_limit()
    }
}

/// Start-up steps ahead of the run: each thread repeatedly takes a step of the open slot with
/// the fewest steps ahead (lowest index first) until `time` has passed, and after that while
/// another thread is still in a step, up to 10 x `time` (so that one thread does not idle
/// while the other finishes a long analysis); the first step is always taken. A panic becomes
/// `Err((slot, message))` of the lowest slot index among the steps that panicked (no new
/// step starts after a panic).
fn slots_ahead(
    pool: &rayon::ThreadPool,
    scenario: &Scenario,
    encoding: &Encoding,
    on: &OnThread<'_>,
    work: Vec<SlotWork>,
    time: Duration,
) -> Result<Vec<SlotWork>, (usize, String)> {
    let begun = Instant::now();
    let work = Mutex::new(work);
    let busy = AtomicUsize::new(0);
    let stepped = AtomicUsize::new(0);
    let panics = Mutex::new(Vec::new());
    let cancelled = AtomicBool::new(false);
    pool.scope(|s| {
        for _ in 0..pool.current_num_threads() {
            s.spawn(|_| {
                loop {
                    let (k, mut slot) = {
                        let mut w = lock(&work);
                        let t = begun.elapsed();
                        let may = t < time
                            || stepped.load(Ordering::SeqCst) == 0
                            || (busy.load(Ordering::SeqCst) > 0 && t < 10 * time);
                        if !may || !lock(&panics).is_empty() || cancelled.load(Ordering::SeqCst) {
                            return;
                        }
                        let Some(k) = (0..w.len())
                            .filter(|&k| w[k].open())
                            .min_by_key(|&k| w[k].ahead + w[k].taken.len())
                        else {
                            return;
                        };
                        w[k].busy = true;
                        busy.fetch_add(1, Ordering::SeqCst);
                        stepped.fetch_add(1, Ordering::SeqCst);
                        (k, w[k].slot.clone())
                    };
                    let r = catch_unwind(AssertUnwindSafe(|| slot.step(scenario, encoding, on)));
                    let mut w = lock(&work);
                    w[k].busy = false;
                    busy.fetch_sub(1, Ordering::SeqCst);
                    match r {
                        Ok(out) => {
                            w[k].taken.push((slot.clone(), out));
                            w[k].slot = slot;
                        }
                        // A cancelled step is dropped (the slot is as before it).
                        Err(p) if is_cancelled(p.as_ref()) => {
                            cancelled.store(true, Ordering::SeqCst);
                            return;
                        }
                        Err(p) => {
                            lock(&panics).push((k, panic_message(p.as_ref())));
                            return;
                        }
                    }
                }
            });
        }
    });
    let mut panics = std::mem::take(&mut *lock(&panics));
    panics.sort_by_key(|(k, _)| *k);
    match panics.into_iter().next() {
        Some(p) => Err(p),
        None => Ok(work.into_inner().unwrap_or_else(|e| e.into_inner())),
    }
}

/// Runs `f`; a cancellation ([`AnnealOptions::cancel`]) becomes `Err(AnnealError::Cancelled)`,
/// a panic goes on unwinding.
fn cancellable<R>(f: impl FnOnce() -> R) -> Result<R, AnnealError> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        if is_cancelled(p.as_ref()) {
            AnnealError::Cancelled
        } else {
            resume_unwind(p)
        }
    })
}

/// Why an item of [`par_guarded`] did not finish.
#[derive(Debug, PartialEq)]
enum ItemFailure {
    /// Some item's analysis was cancelled.
    Cancelled,
    /// Item `.0` (the first in item order that panicked) panicked with message `.1`.
    Panicked(usize, String),
}

/// The evaluators of a pool, one per thread; each call uses the current thread's.
struct OnThread<'a>(&'a [Mutex<Evaluator>]);

impl OnThread<'_> {
    fn with<R>(&self, f: impl FnOnce(&mut Evaluator) -> R) -> R {
        let k = rayon::current_thread_index().unwrap_or(0) % self.0.len().max(1);
        // A poisoned evaluator only means an earlier step panicked; its caches are exact.
        let mut e = lock(&self.0[k]);
        f(&mut e)
    }
}

impl Analyser for OnThread<'_> {
    fn evaluate(&mut self, design: &Design) -> Evaluation {
        self.with(|e| e.evaluate(design))
    }

    fn if_feasible(&mut self, design: &Design) -> Option<Evaluation> {
        self.with(|e| e.evaluate_if_feasible(design))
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
        .map_err(|(e, _)| e)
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
    ) -> Result<Self, (AnnealError, Box<Store>)> {
        let cancel = options.cancel.clone();
        let fresh = || {
            let mut e = Evaluator::new(scenario);
            e.set_cancel(cancel.clone());
            e
        };
        let richest = match cancellable(|| richest_evaluation(&mut fresh())) {
            Ok(Ok(r)) => r,
            Ok(Err(e)) | Err(e) => return Err((e, Box::new(store))),
        };
        let settings = &scenario.optimizer;
        let total_levels = count_levels(
            settings.initial_temperature,
            settings.min_temperature,
            settings.cooling,
        );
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
            Err(e) => return Err((AnnealError::Threads(e.to_string()), Box::new(store))),
        };
        let genetic = settings.algorithm == Algorithm::Nsga2;
        let chain_count = if genetic { 0 } else { settings.chains.max(1) };
        let count = if genetic {
            settings.population.max(2)
        } else {
            settings.normalization_samples.max(1)
        };
        let seed = options.seed;
        // The annealing schedule's candidates: nsga2's budget of analyses.
        let budget = (total_levels * settings.inner_iterations.max(1)) as u64;
        // Cost descents: multi-chain annealing runs only (one chain is the paper's Algorithm 1).
        let descents = if genetic || chain_count == 1 {
            0
        } else {
            settings.descents
        };
        let slots = if chain_count == 1 {
            vec![Slot {
                rng: stream(seed, 0),
                wanted: count,
                genome: None,
                found: Vec::new(),
                descent: None,
            }]
        } else {
            (0..count)
                .map(|k| Slot {
                    rng: stream(seed, SAMPLE_STREAMS + k as u64),
                    wanted: 1,
                    genome: None,
                    found: Vec::new(),
                    descent: None,
                })
                .collect()
        };
        let per_thread = if chain_count == 1 {
            Vec::new()
        } else {
            let first = fresh();
            let mut evaluators: Vec<Evaluator> = (1..pool.current_num_threads())
                .map(|_| first.sharing_caches())
                .collect();
            evaluators.insert(0, first);
            evaluators.into_iter().map(Mutex::new).collect()
        };
        let mut a = Self {
            scenario: scenario.clone(),
            encoding: Encoding::new(scenario),
            weights: scenario.normalized_weights(),
            neighbourhood: options.neighbourhood,
            order: if chain_count == 1 {
                StepOrder::Paper
            } else {
                StepOrder::DrawFirst { lazy: options.lazy }
            },
            pool,
            single: SplitEvaluator::new(scenario),
            per_thread,
            store,
            archive: Archive::new(),
            runners_up: RunnersUp::new(),
            seed,
            chain_count,
            slots_ahead: vec![VecDeque::new(); slots.len()],
            slots,
            warm_given: !warm_start.is_empty(),
            chains: Vec::new(),
            ahead: vec![VecDeque::new(); chain_count],
            next_level: vec![None; chain_count],
            energy_weights: [1.0; 3],
            temperature: settings.initial_temperature,
            level: 0,
            round: 0,
            phase: Phase::Sampling,
            stats: Stats {
                evaluations: 1,
                ..Stats::default()
            },
            reference_point: reference_point(scenario),
            total_levels: if genetic {
                // An estimate until the start-up has spent its share of the budget.
                usize::try_from(budget.div_ceil(count as u64)).unwrap_or(usize::MAX)
            } else {
                total_levels
            },
            genetic: genetic.then_some(Genetic {
                budget,
                population: None,
                batch: threads,
            }),
            descent_analyses: 0,
            non_cooperative: Vec::new(),
            polish_budget: if genetic || chain_count == 1 || !settings.polish {
                0
            } else {
                budget / POLISH_SHARE
            },
            polish: None,
            step_time: options.step_time,
            cancel,
        };
        a.single.set_cancel(a.cancel.clone());
        if descents > 0 {
            // Every descent starts at the richest design: the analysis of the check above,
            // already counted, stands for all of them.
            let top = a.encoding.encode(&Design::richest(scenario));
            a.remember(&top, &richest);
            a.descent_analyses = 1;
            // The lean hosts of the richest SC, where the lean descents start.
            let (single, pool) = (&mut a.single, &a.pool);
            let lean = match cancellable(|| {
                pool.install(|| lean_hosts::search(scenario, &richest, |d| single.evaluate(d)))
            }) {
                Ok(v) => v,
                Err(e) => return Err((e, Box::new(a.into_store()))),
            };
            for (design, evaluation) in &lean.analysed {
                let canonical = a.encoding.encode(design);
                a.record(&canonical, evaluation);
                a.descent_analyses += 1;
            }
            let lean_start = lean.lean.map(|(design, evaluation)| {
                let genome = a.encoding.encode(&design);
                a.remember(&genome, &evaluation);
                (genome, evaluation)
            });
            for k in 0..descents {
                let rng = stream(seed, DESCENT_STREAMS + k as u64);
                // Every second descent is lean (docs/model.md, "Lean descents") and tries its
                // lowerings in a random order; the others try the largest saving first.
                let order = if k % 2 == 0 {
                    LoweringOrder::LargestSavingFirst
                } else {
                    LoweringOrder::Random
                };
                let descent = match &lean_start {
                    Some((g, e)) if k % 2 == 1 => Descent::from_genome(
                        rng.clone(),
                        scenario,
                        &a.encoding,
                        g.clone(),
                        e.clone(),
                        order,
                    ),
                    _ => Descent::new(rng.clone(), scenario, &a.encoding, richest.clone(), order),
                };
                a.slots_ahead.push(VecDeque::new());
                a.slots.push(Slot {
                    rng,
                    wanted: 0,
                    genome: None,
                    found: Vec::new(),
                    descent: Some(descent),
                });
            }
            // The non-cooperative designs, a few analyses, part of the descents' share.
            let (single, pool) = (&mut a.single, &a.pool);
            let analysed = match cancellable(|| {
                pool.install(|| non_cooperative::analyse(scenario, |d| single.evaluate(d)))
            }) {
                Ok(v) => v,
                Err(e) => return Err((e, Box::new(a.into_store()))),
            };
            for (design, evaluation) in analysed {
                let canonical = a.encoding.encode(&design);
                a.record(&canonical, &evaluation);
                a.descent_analyses += 1;
                if evaluation.feasible() {
                    a.non_cooperative.push((canonical, evaluation));
                }
            }
        }
        for d in warm_start {
            if d.sc.n() != scenario.n() || d.topologies.len() != scenario.baselines.len() {
                continue;
            }
            let genome = a.encoding.encode(d);
            let design = a.encoding.decode(&genome);
            let single = &mut a.single;
            let evaluation = match cancellable(|| a.pool.install(|| single.evaluate(&design))) {
                Ok(e) => e,
                Err(e) => return Err((e, Box::new(a.into_store()))),
            };
            let canonical = a.encoding.encode(&design);
            a.record(&canonical, &evaluation);
            // Offered now (before any sample, as always), so the archive shows them during
            // start-up.
            a.offer(canonical, evaluation);
        }
        Ok(a)
    }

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

    /// One step: one repair evaluation of every pending start-up sample, or one candidate of
    /// every chain that still has candidates in this level. `Ok(false)` once the schedule has
    /// ended; an error when a chain panicked (the run is then over), or
    /// [`AnnealError::Cancelled`] (the step was dropped; the run can go on).
    pub fn step(&mut self) -> Result<bool, AnnealError> {
        match self.phase {
            Phase::Finished => Ok(false),
            Phase::Sampling => {
                self.sample_step()?;
                Ok(true)
            }
            Phase::Annealing => {
                self.anneal_step()?;
                Ok(true)
            }
            Phase::Polishing => {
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

    fn fail(&mut self, chain: usize, message: String) -> AnnealError {
        self.phase = Phase::Finished;
        AnnealError::ChainPanicked { chain, message }
    }

    fn sample_step(&mut self) -> Result<(), AnnealError> {
        let (scenario, encoding) = (&self.scenario, &self.encoding);
        let results = if self.chain_count == 1 {
            // On a copy, so that a cancelled step leaves the sample as it was.
            let (single, mut slot) = (&mut self.single, self.slots[0].clone());
            let r = self.pool.install(|| {
                catch_unwind(AssertUnwindSafe(|| {
                    slot.repair_step(scenario, encoding, &mut |d| single.evaluate(d))
                }))
            });
            match r {
                Ok(v) => {
                    self.slots[0] = slot;
                    vec![v]
                }
                Err(p) if is_cancelled(p.as_ref()) => return Err(AnnealError::Cancelled),
                Err(p) => return Err(self.fail(0, panic_message(p.as_ref()))),
            }
        } else {
            match self.take_repair_step()? {
                Some(r) => r,
                None => return Ok(()),
            }
        };
        for (k, step) in results.iter().enumerate() {
            for (canonical, evaluation) in step {
                match evaluation {
                    Some(e) => self.record(canonical, e),
                    None => self.stats.evaluations += 1,
                }
            }
            if self.slots[k].descent.is_some() {
                self.descent_analyses += step.len() as u64;
            }
        }
        if self.descent_analyses >= self.descent_budget() {
            // The descents' share is spent: each keeps the cheapest design it has reached.
            for (slot, ahead) in self.slots.iter_mut().zip(&mut self.slots_ahead) {
                if let Some(d) = &mut slot.descent {
                    d.stop();
                    ahead.clear();
                }
            }
        }
        if self.slots.iter().all(Slot::done) {
            self.finish_startup();
        }
        Ok(())
    }

    /// One repair step of every pending sample of a multi-chain run (slot state committed),
    /// what each evaluated; `None` when the time of a step ran out first. The samples are
    /// independent, so they repair ahead of the run ([`slots_ahead`]); the steps are committed
    /// only once every pending sample has one, so how many are taken per call depends on
    /// timing, what is committed not.
    fn take_repair_step(&mut self) -> Result<Option<Vec<Evaluated>>, AnnealError> {
        let dry = |(slot, ahead): (&Slot, &VecDeque<_>)| !slot.done() && ahead.is_empty();
        if self.slots.iter().zip(&self.slots_ahead).any(dry) {
            let work: Vec<SlotWork> = self
                .slots
                .iter()
                .zip(&self.slots_ahead)
                .map(|(slot, ahead)| SlotWork {
                    slot: ahead.back().map_or(slot, |(s, _)| s).clone(),
                    ahead: ahead.len(),
                    taken: Vec::new(),
                    busy: false,
                })
                .collect();
            let on = OnThread(&self.per_thread);
            match slots_ahead(
                &self.pool,
                &self.scenario,
                &self.encoding,
                &on,
                work,
                self.step_time,
            ) {
                Ok(work) => {
                    for (ahead, w) in self.slots_ahead.iter_mut().zip(work) {
                        ahead.extend(w.taken);
                    }
                }
                Err((k, m)) => return Err(self.fail(k, m)),
            }
        }
        if self.slots.iter().zip(&self.slots_ahead).any(dry) {
            if self.cancel.as_ref().is_some_and(CancelFlag::is_set) {
                return Err(AnnealError::Cancelled);
            }
            return Ok(None);
        }
        let mut results = Vec::with_capacity(self.slots.len());
        for (slot, ahead) in self.slots.iter_mut().zip(&mut self.slots_ahead) {
            results.push(ahead.pop_front().map_or_else(Vec::new, |(s, out)| {
                *slot = s;
                out
            }));
        }
        Ok(Some(results))
    }

    /// Start-up steps 3 and 4: energy weights, archive, chains (or the nsga2 population).
    fn finish_startup(&mut self) {
        let mut samples: Vec<(Vec<u8>, Evaluation)> = Vec::new();
        let mut descended = Vec::new();
        for s in &mut self.slots {
            samples.append(&mut s.found);
            if let Some(d) = &s.descent {
                descended.extend(d.results(&self.encoding));
            }
        }
        self.energy_weights = energy_weights(&samples);
        let non_cooperative = std::mem::take(&mut self.non_cooperative);
        for (g, e) in samples
            .iter()
            .cloned()
            .chain(descended)
            .chain(non_cooperative)
        {
            self.offer(g, e);
        }
        if self.polish_budget > 0 {
            let schedule = self.schedule_candidates();
            self.polish_budget = (schedule / POLISH_SHARE)
                .min((schedule / DESCENTS_AND_POLISH_SHARE).saturating_sub(self.descent_analyses));
        }
        // The descents' analyses and the polish's budget take the place of the first
        // (hottest) levels.
        let inner = self.scenario.optimizer.inner_iterations.max(1) as u64;
        let skipped =
            usize::try_from((self.descent_analyses + self.polish_budget + inner / 2) / inner)
                .unwrap_or(usize::MAX)
                .min(self.total_levels.saturating_sub(1));
        for _ in 0..skipped {
            self.level += 1;
            self.temperature *= self.scenario.optimizer.cooling;
        }
        let w = self.energy_weights;
        if let Some(g) = &mut self.genetic {
            // The population: the samples, then any warm-start members (survival cuts it).
            let mut members: Vec<Member> = samples
                .iter()
                .map(|(genome, e)| Member {
                    genome: genome.clone(),
                    objectives: e.objectives(),
                })
                .collect();
            if self.warm_given {
                members.extend(self.archive.members().iter().map(|m| Member {
                    genome: m.item.genome.clone(),
                    objectives: m.objectives,
                }));
            }
            let size = self.scenario.optimizer.population.max(2);
            g.population = Some(Population::new(
                size,
                members,
                stream(self.seed, 1),
                &self.encoding,
            ));
            self.total_levels = self.planned_generations();
        } else if self.chain_count == 1 {
            let mut rng = self.slots.swap_remove(0).rng;
            let (genome, obj) = if self.warm_given && !self.archive.is_empty() {
                let k = rng.random_range(0..self.archive.len());
                let m = &self.archive.members()[k];
                (m.item.genome.clone(), m.objectives)
            } else {
                let (g, e) = samples.swap_remove(0);
                (g, e.objectives())
            };
            let mut chain = Chain {
                index: 0,
                factors: w,
                genome: Vec::new(),
                canonical: Vec::new(),
                energy: 0.0,
                rng,
                stats: Stats::default(),
            };
            chain.set_current(&self.encoding, genome, obj);
            self.chains = vec![chain];
        } else {
            let first = &samples[0];
            self.chains = (0..self.chain_count)
                .map(|c| {
                    let d = direction(c, self.chain_count);
                    let mut chain = Chain {
                        index: c,
                        factors: [d[0] * w[0], d[1] * w[1], d[2] * w[2]],
                        genome: Vec::new(),
                        canonical: Vec::new(),
                        energy: 0.0,
                        rng: stream(self.seed, 1 + c as u64),
                        stats: Stats::default(),
                    };
                    chain.set_current(&self.encoding, first.0.clone(), first.1.objectives());
                    chain
                })
                .collect();
            self.restart_chains();
        }
        self.slots.clear();
        self.slots_ahead.clear();
        self.phase = if self.total_levels == 0 {
            Phase::Finished
        } else {
            Phase::Annealing
        };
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

    /// Analyses the cost descents may do: a third of the schedule's candidates.
    fn descent_budget(&self) -> u64 {
        self.schedule_candidates() / DESCENT_SHARE
    }

    /// The candidates of the whole schedule: levels x inner iterations.
    fn schedule_candidates(&self) -> u64 {
        (self.total_levels * self.scenario.optimizer.inner_iterations.max(1)) as u64
    }

    /// Candidates chain `c` does per level.
    fn quota(&self, c: usize) -> usize {
        let inner = self.scenario.optimizer.inner_iterations.max(1);
        inner / self.chain_count + usize::from(c < inner % self.chain_count)
    }

    /// One step of an `nsga2` run: draws the next generation when none is under way, analyses
    /// the next children (a few per thread, in parallel; only feasibility and the evaluation
    /// of the feasible ones are needed), records and offers them in child order, and applies
    /// the survival once the generation is complete. The batch size never changes the result.
    fn genetic_step(&mut self) -> Result<(), AnnealError> {
        let threads = self.pool.current_num_threads();
        let Some(Genetic {
            budget,
            population: Some(pop),
            batch,
        }) = &mut self.genetic
        else {
            self.phase = Phase::Finished;
            return Ok(());
        };
        let budget = *budget;
        if !pop.breeding() {
            let left = budget.saturating_sub(self.stats.evaluations);
            let count = usize::try_from(left).unwrap_or(usize::MAX).min(pop.size);
            if count == 0 || pop.members.is_empty() {
                self.phase = Phase::Finished;
                return Ok(());
            }
            pop.breed(&self.encoding, count);
        }
        let started = Instant::now();
        let pending = pop.pending(*batch);
        let mut work: Vec<Vec<u8>> = pop.children[pending.clone()].to_vec();
        let (encoding, per_thread) = (&self.encoding, &self.per_thread);
        let analysed = par_guarded(&self.pool, &mut work, |_, genome| {
            let design = encoding.decode(genome);
            let canonical = encoding.encode(&design);
            let evaluation = OnThread(per_thread).if_feasible(&design);
            (canonical, design, evaluation)
        });
        let analysed = match analysed {
            Ok(v) => v,
            // Nothing recorded: the next step analyses the same children again.
            Err(ItemFailure::Cancelled) => return Err(AnnealError::Cancelled),
            Err(ItemFailure::Panicked(j, message)) => {
                self.phase = Phase::Finished;
                return Err(AnnealError::ChildPanicked {
                    generation: pop.generation,
                    child: pending.start + j,
                    message,
                });
            }
        };
        if let Some(g) = &mut self.genetic {
            let per_child = started.elapsed().as_secs_f64() / work.len().max(1) as f64;
            let fit = (STEP_TIME.as_secs_f64() / per_child.max(1e-9)) as usize;
            g.batch = fit.clamp(threads, 64 * threads);
        }
        let mut results = Vec::with_capacity(analysed.len());
        for (genome, (canonical, design, evaluation)) in work.into_iter().zip(analysed) {
            self.stats.candidates += 1;
            self.stats.evaluations += 1;
            let Some(evaluation) = evaluation else {
                results.push(None);
                continue;
            };
            self.stats.feasible += 1;
            self.store.record(&canonical, &evaluation);
            let obj = evaluation.objectives();
            results.push(Some(obj));
            let solution = Solution {
                genome,
                design,
                evaluation,
            };
            if self.archive.insert(obj, true, solution).entered() {
                self.stats.insertions += 1;
            }
        }
        if let Some(Genetic {
            population: Some(pop),
            ..
        }) = &mut self.genetic
            && pop.record(results)
        {
            self.level = pop.generation;
            if self.stats.evaluations >= budget {
                self.phase = Phase::Finished;
            }
        }
        Ok(())
    }

    /// `nsga2`: the generations of the whole run (completed, under way and those the budget
    /// still pays for: each analyses `population` children, the last one what is left).
    fn planned_generations(&self) -> usize {
        let Some(Genetic {
            budget,
            population: Some(pop),
            ..
        }) = &self.genetic
        else {
            return 0;
        };
        let pending = (pop.children.len() - pop.results.len()) as u64;
        let left = budget.saturating_sub(self.stats.evaluations + pending);
        let later = usize::try_from(left.div_ceil(pop.size as u64)).unwrap_or(usize::MAX);
        pop.generation + usize::from(pop.breeding()) + later
    }

    fn anneal_step(&mut self) -> Result<(), AnnealError> {
        if self.genetic.is_some() {
            return self.genetic_step();
        }
        let round = self.round;
        let quotas: Vec<usize> = (0..self.chain_count).map(|c| self.quota(c)).collect();
        let outcomes: Vec<Option<Outcome>> = if self.chain_count == 1 {
            let ctx = StepContext {
                scenario: &self.scenario,
                encoding: &self.encoding,
                weights: &self.weights,
                archive: &self.archive,
                temperature: self.temperature,
                neighbourhood: self.neighbourhood,
                order: self.order,
            };
            // On a copy, so that a cancelled step leaves the chain as it was.
            let (single, mut chain) = (&mut self.single, self.chains[0].clone());
            let r = self
                .pool
                .install(|| catch_unwind(AssertUnwindSafe(|| chain.propose(&ctx, single))));
            match r {
                Ok(o) => {
                    self.chains[0] = chain;
                    vec![Some(o)]
                }
                Err(p) if is_cancelled(p.as_ref()) => return Err(AnnealError::Cancelled),
                Err(p) => return Err(self.fail(0, panic_message(p.as_ref()))),
            }
        } else {
            self.take_round(round, &quotas)?
        };
        for (c, o) in outcomes.into_iter().enumerate() {
            let Some(o) = o else { continue };
            self.stats.add(&o.stats);
            if let Some((canonical, evaluation)) = &o.evaluated {
                self.store.record(canonical, evaluation);
                // Only what a lazy run analyses too, so that laziness changes no result.
                if o.decisive {
                    self.runner_up(canonical, evaluation);
                }
            }
            if let Some(sol) = o.offer {
                let obj = sol.evaluation.objectives();
                if self.archive.insert(obj, true, sol).entered() {
                    self.stats.insertions += 1;
                    self.chains[c].stats.insertions += 1;
                }
            }
        }
        self.round += 1;
        if self.round >= quotas[0] {
            self.cool();
        }
        Ok(())
    }

    /// The steps of round `round` of a multi-chain run, one per chain that has one (chain
    /// state committed). When a chain's step of this round is not ahead, or no longer holds
    /// for the archive ([`Outcome::holds_for`]), every chain takes the steps it lacks up to
    /// the end of the level now, against the archive as it is, in parallel ([`look_ahead`]).
    fn take_round(
        &mut self,
        round: usize,
        quotas: &[usize],
    ) -> Result<Vec<Option<Outcome>>, AnnealError> {
        let mut dry = false;
        let mut stale: Vec<VecDeque<Ahead>> = vec![VecDeque::new(); self.chain_count];
        for (c, ahead) in self.ahead.iter_mut().enumerate() {
            if round < quotas[c]
                && !ahead
                    .front()
                    .is_some_and(|a| a.outcome.holds_for(&self.archive))
            {
                stale[c] = std::mem::take(ahead);
                dry = true;
            }
        }
        if dry {
            let jobs: Vec<Job> = (0..self.chain_count)
                .filter(|&c| round + self.ahead[c].len() < quotas[c])
                .map(|c| Job {
                    c,
                    chain: self.ahead[c]
                        .back()
                        .map_or(&self.chains[c], |a| &a.chain)
                        .clone(),
                    steps: quotas[c] - round - self.ahead[c].len(),
                    next_steps: quotas[c],
                    stale: std::mem::take(&mut stale[c]),
                })
                .collect();
            let cooling = self.scenario.optimizer.cooling;
            let next = (self.level + 1 < self.total_levels)
                .then(|| self.context(self.temperature * cooling));
            let (taken, extended) = look_ahead(
                &self.pool,
                &self.context(self.temperature),
                next,
                &self.per_thread,
                &jobs,
                self.step_time,
            );
            for (j, steps) in taken {
                match steps {
                    Ok(steps) => self.ahead[jobs[j].c].extend(steps),
                    Err(m) => return Err(self.fail(jobs[j].c, m)),
                }
            }
            for (j, next) in extended {
                self.next_level[jobs[j].c] = Some(next);
            }
            // Only a cancelled job can end without a step.
            if (0..self.chain_count).any(|c| round < quotas[c] && self.ahead[c].is_empty()) {
                return Err(AnnealError::Cancelled);
            }
        }
        // Every chain with a step in this round has it in front; the others have none.
        let mut outcomes = Vec::with_capacity(self.chain_count);
        for (chain, ahead) in self.chains.iter_mut().zip(&mut self.ahead) {
            outcomes.push(ahead.pop_front().map(|a| {
                let mut stats = chain.stats;
                stats.add(&a.outcome.stats);
                *chain = Chain { stats, ..a.chain };
                a.outcome
            }));
        }
        Ok(outcomes)
    }

    /// The context of a chain step at `temperature`.
    fn context(&self, temperature: f64) -> StepContext<'_> {
        StepContext {
            scenario: &self.scenario,
            encoding: &self.encoding,
            weights: &self.weights,
            archive: &self.archive,
            temperature,
            neighbourhood: self.neighbourhood,
            order: self.order,
        }
    }

    fn cool(&mut self) {
        self.round = 0;
        self.level += 1;
        self.temperature *= self.scenario.optimizer.cooling;
        if self.level >= self.total_levels {
            self.begin_polish();
            return;
        }
        self.restart_chains();
    }

    /// After the last level: starts the topology polish of the archive, or ends the run when
    /// it has none.
    fn begin_polish(&mut self) {
        if self.polish_budget == 0 || self.archive.is_empty() {
            self.phase = Phase::Finished;
            return;
        }
        let state = self.state(false);
        let members: Vec<(&Design, &Evaluation)> = self
            .archive
            .members()
            .iter()
            .map(|m| (&m.item.design, &m.item.evaluation))
            .collect();
        let archive_scs: Vec<&SensorConfig> = members.iter().map(|(d, _)| &d.sc).collect();
        let extra = self.runners_up.best_outside(&archive_scs, POLISH_RESERVE);
        let polish = Polish::new(
            &self.scenario,
            &members,
            &extra,
            POLISH_EXTRA_SCS,
            self.polish_budget,
            self.chain_count,
            &mut stream(self.seed, POLISH_STREAM),
        );
        self.polish = Some((polish, state));
        self.phase = Phase::Polishing;
    }

    /// One step of the topology polish: the next analysis of every walk under way (as many
    /// as the budget has left), in parallel on copies; committed in walk order. When nothing
    /// is left, the combined designs are offered to the archive and the run ends.
    fn polish_step(&mut self) -> Result<(), AnnealError> {
        let Some((polish, _)) = &self.polish else {
            self.phase = Phase::Finished;
            return Ok(());
        };
        if !polish.finished() {
            let mut walks = polish.next_walks();
            let (scenario, weights) = (&self.scenario, &self.weights);
            let on = OnThread(&self.per_thread);
            let steps = match par_guarded(&self.pool, &mut walks, |_, w| {
                w.step(scenario, weights, |d| on.with(|e| e.feasible_baselines(d)))
            }) {
                Ok(steps) => steps,
                Err(ItemFailure::Cancelled) => return Err(AnnealError::Cancelled),
                Err(ItemFailure::Panicked(walk, message)) => {
                    self.phase = Phase::Finished;
                    return Err(AnnealError::PolishPanicked { walk, message });
                }
            };
            for step in &steps {
                if step.analysed {
                    self.stats.evaluations += 1;
                }
                // The store keeps the feasible designs analysed, as in the rest of the run.
                if let Some((design, e)) = &step.feasible {
                    self.store.record(&self.encoding.encode(design), e);
                }
            }
            if let Some((polish, _)) = &mut self.polish {
                polish.commit(walks, steps, self.chain_count);
                if !polish.finished() {
                    return Ok(());
                }
            }
        }
        if let Some((polish, _)) = self.polish.take() {
            for (design, e) in polish.designs(&self.scenario, &self.weights) {
                let canonical = self.encoding.encode(&design);
                self.store.record(&canonical, &e);
                if self.offer(canonical, e) {
                    self.stats.insertions += 1;
                }
            }
        }
        self.phase = Phase::Finished;
        Ok(())
    }

    /// Every chain restarts from an archive member, in chain order, each with its own stream.
    /// A chain that took steps of the new level ahead keeps them if it restarted as they
    /// assumed.
    fn restart_chains(&mut self) {
        for ((chain, ahead), next) in self
            .chains
            .iter_mut()
            .zip(&mut self.ahead)
            .zip(&mut self.next_level)
        {
            chain.restart(&self.encoding, &self.archive);
            if let Some((start, steps)) = next.take()
                && start.same_state(chain)
            {
                *ahead = steps;
            }
        }
    }

    /// The schedule has ended (T < min_temperature), or a chain failed.
    pub fn finished(&self) -> bool {
        self.phase == Phase::Finished
    }

    /// Where the run is.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Progress for displays.
    pub fn progress(&self) -> Progress {
        let found = self.slots.iter().map(|s| s.found.len()).sum::<usize>();
        let descents = self
            .slots
            .iter()
            .filter_map(|s| s.descent.as_ref().map(Descent::finished));
        let (descents_done, descents_total) =
            descents.fold((0, 0), |(d, t), f| (d + usize::from(f), t + 1));
        let wanted = if self.genetic.is_some() {
            self.scenario.optimizer.population.max(2)
        } else {
            self.scenario.optimizer.normalization_samples.max(1)
        };
        Progress {
            phase: self.phase,
            samples_found: if self.phase == Phase::Sampling {
                found
            } else {
                wanted
            },
            samples_wanted: wanted,
            descents_done,
            descents: descents_total,
            level: self.level,
            total_levels: self.total_levels,
            temperature: self.temperature,
            candidates: if self.genetic.is_some() {
                self.stats.evaluations
            } else {
                self.stats.candidates
            },
            total_candidates: self.total_candidates(),
            evaluations: self.stats.evaluations,
            evaluations_ahead: self
                .slots_ahead
                .iter()
                .flatten()
                .map(|(_, done)| done.len() as u64)
                .sum(),
            archive: self.archive.len(),
            polish_analyses: self.polish.as_ref().map_or(0, |(p, _)| p.progress().0),
            polish_budget: self.polish.as_ref().map_or(0, |(p, _)| p.progress().1),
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
        match &self.genetic {
            Some(g) => g.budget,
            None => (self.total_levels * self.scenario.optimizer.inner_iterations.max(1)) as u64,
        }
    }

    /// The search algorithm of the run.
    pub fn algorithm(&self) -> Algorithm {
        if self.genetic.is_some() {
            Algorithm::Nsga2
        } else {
            Algorithm::Annealing
        }
    }

    /// `nsga2` runs after the start-up: the population.
    pub fn population(&self) -> Option<&Population> {
        self.genetic.as_ref().and_then(|g| g.population.as_ref())
    }

    /// The counters (all chains).
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The chains (empty during start-up).
    pub fn chains(&self) -> &[Chain] {
        &self.chains
    }

    /// Number of chains of the run.
    pub fn chain_count(&self) -> usize {
        self.chain_count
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

    /// The hypervolume reference point ([`reference_point`]).
    pub fn reference_point(&self) -> [f64; 3] {
        self.reference_point
    }

    /// The archive's hypervolume against the reference point.
    pub fn hypervolume(&self) -> f64 {
        hypervolume(&self.archive.points(), self.reference_point)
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

/// Checkpoints (see [`super::checkpoint`]).
impl Annealer {
    /// The state a checkpoint needs; `None` during start-up (a resumed run redoes it). During
    /// the topology polish, the state at its start (a resumed run polishes again).
    pub fn checkpoint_state(&self) -> Option<AnnealerState> {
        match (&self.phase, &self.polish) {
            (Phase::Sampling, _) => None,
            (Phase::Polishing, Some((_, state))) => Some(state.clone()),
            _ => Some(self.state(self.phase == Phase::Finished)),
        }
    }

    /// The run's state as a checkpoint holds it.
    fn state(&self, finished: bool) -> AnnealerState {
        AnnealerState {
            level: self.level,
            round: self.round,
            finished,
            temperature: self.temperature,
            energy_weights: self.energy_weights,
            stats: self.stats,
            chains: self.chains.clone(),
            archive: self
                .archive
                .members()
                .iter()
                .map(|m| m.item.genome.clone())
                .collect(),
            population: self.population().cloned(),
            runners_up: self.runners_up.points(),
            polish_budget: Some(self.polish_budget),
        }
    }

    /// Continues a run of `scenario` and `options` from a checkpoint's `state`: the archive
    /// members are re-evaluated (same bits) and re-inserted in order. The error says what in
    /// the state does not fit the scenario.
    pub fn resume(
        scenario: &Scenario,
        options: AnnealOptions,
        state: &AnnealerState,
    ) -> Result<Self, String> {
        let mut a = Self::new(scenario, options).map_err(|e| e.to_string())?;
        let encoding = a.encoding.clone();
        let valid = |g: &[u8]| {
            g.len() == encoding.len()
                && g.iter()
                    .enumerate()
                    .all(|(k, &x)| x < encoding.cardinality(k))
        };
        match (a.genetic.is_some(), state.population.is_some()) {
            (true, false) => return Err("it has no population (an annealing run)".into()),
            (false, true) => return Err("it holds a population (an nsga2 run)".into()),
            _ => {}
        }
        if state.chains.len() != a.chain_count {
            return Err(format!(
                "it has {} chains, the run {}",
                state.chains.len(),
                a.chain_count
            ));
        }
        for (k, c) in state.chains.iter().enumerate() {
            if c.index != k || !valid(&c.genome) || !valid(&c.canonical) {
                return Err(format!("chain {} does not fit the scenario", k + 1));
            }
        }
        for (k, genome) in state.archive.iter().enumerate() {
            if !valid(genome) {
                return Err(format!(
                    "archive member {} does not fit the scenario",
                    k + 1
                ));
            }
            let design = a.encoding.decode(genome);
            let single = &mut a.single;
            let evaluation = cancellable(|| a.pool.install(|| single.evaluate(&design)))
                .map_err(|e| e.to_string())?;
            if !a.offer(genome.clone(), evaluation) {
                return Err(format!(
                    "archive member {} is not a feasible, non-dominated design",
                    k + 1
                ));
            }
        }
        if let (Some(g), Some(pop)) = (&mut a.genetic, &state.population) {
            let fits = pop.size == scenario.optimizer.population.max(2)
                && !pop.members.is_empty()
                && pop.members.iter().all(|m| valid(&m.genome))
                && pop.children.iter().all(|c| valid(c))
                && pop.results.len() <= pop.children.len();
            if !fits {
                return Err("its population does not fit the scenario".into());
            }
            g.population = Some(pop.clone());
        }
        // The polish's budget as the start-up set it (a checkpoint without one: the
        // schedule's share).
        if let Some(budget) = state.polish_budget {
            a.polish_budget = budget;
        }
        if a.polish_budget > 0 {
            a.runners_up = RunnersUp::from_points(
                &state.runners_up,
                scenario.n(),
                scenario.sensors.max_level(),
            )?;
        }
        a.slots.clear();
        a.slots_ahead.clear();
        a.chains = state.chains.clone();
        a.level = state.level;
        a.round = state.round;
        a.temperature = state.temperature;
        a.energy_weights = state.energy_weights;
        a.stats = state.stats;
        if a.genetic.is_some() {
            a.total_levels = a.planned_generations();
        }
        a.phase = if state.finished {
            Phase::Finished
        } else {
            Phase::Annealing
        };
        if a.phase == Phase::Annealing && a.genetic.is_none() && a.level >= a.total_levels {
            // Saved during the polish: the annealing had ended.
            a.begin_polish();
        }
        Ok(a)
    }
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

/// Number of temperature levels T0, T0 c, T0 c², … that are >= `t_min`.
pub fn count_levels(t0: f64, t_min: f64, cooling: f64) -> usize {
    if !(t0.is_finite() && t_min > 0.0 && cooling > 0.0 && cooling < 1.0) {
        return usize::from(t0 >= t_min);
    }
    let mut t = t0;
    let mut levels = 0;
    while t >= t_min && levels < MAX_LEVELS {
        levels += 1;
        t *= cooling;
    }
    levels
}

/// 1 / sample standard deviation of each objective (1 / max(|mean|, 1) when degenerate).
fn energy_weights(samples: &[(Vec<u8>, Evaluation)]) -> [f64; 3] {
    let n = samples.len() as f64;
    let mut w = [1.0; 3];
    for (k, wk) in w.iter_mut().enumerate() {
        let xs: Vec<f64> = samples.iter().map(|(_, e)| e.objectives()[k]).collect();
        let mean = xs.iter().sum::<f64>() / n.max(1.0);
        let var = if samples.len() > 1 {
            xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        let sd = var.sqrt();
        *wk = if sd > 0.0 && sd.is_finite() {
            1.0 / sd
        } else {
            1.0 / mean.abs().max(1.0)
        };
    }
    w
}

/// One enrichment of a genome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Enrichment {
    /// Set gene `g` to `value` (a higher level, UWB fitted, a measurement on).
    Set { g: usize, value: u8 },
    /// In baseline `b`, move every UAV hosted by `from` to `to`.
    Merge { b: usize, from: u8, to: u8 },
}

/// One round of the start-up repair on `genome`: `1 + (available enrichments) / 10` of them,
/// drawn without repetition from `rng` and applied. False (and nothing changed) when none is
/// available: everything is on and each baseline has one filter.
pub fn repair_round(encoding: &Encoding, genome: &mut [u8], rng: &mut impl Rng) -> bool {
    let mut moves = enrichments(encoding, genome);
    if moves.is_empty() {
        return false;
    }
    let rounds = 1 + moves.len() / 10;
    for _ in 0..rounds.min(moves.len()) {
        let k = rng.random_range(0..moves.len());
        let m = moves.swap_remove(k);
        apply_enrichment(encoding, genome, m);
    }
    true
}

/// The enrichments available on a genome.
fn enrichments(encoding: &Encoding, genome: &[u8]) -> Vec<Enrichment> {
    let mut out = Vec::new();
    for (g, k) in encoding.kinds().iter().enumerate() {
        let top = encoding.cardinality(g).saturating_sub(1);
        match *k {
            GeneKind::GnssLevel(_) | GeneKind::VisionLevel(_) | GeneKind::UwbLevel
                if genome[g] < top =>
            {
                out.push(Enrichment::Set {
                    g,
                    value: genome[g] + 1,
                });
            }
            GeneKind::UwbPresence(_) if genome[g] == 0 => {
                out.push(Enrichment::Set { g, value: 1 });
            }
            GeneKind::Mt { .. } if genome[g] == 0 && encoding.is_live(genome, g) => {
                out.push(Enrichment::Set { g, value: 1 });
            }
            _ => {}
        }
    }
    let n = encoding.n();
    for b in 0..encoding.baselines() {
        let at = encoding.host_offset(b);
        let mut hosts: Vec<u8> = genome[at..at + n].to_vec();
        hosts.sort_unstable();
        hosts.dedup();
        for &from in &hosts {
            for &to in &hosts {
                if from != to {
                    out.push(Enrichment::Merge { b, from, to });
                }
            }
        }
    }
    out
}

fn apply_enrichment(encoding: &Encoding, genome: &mut [u8], m: Enrichment) {
    match m {
        Enrichment::Set { g, value } => genome[g] = genome[g].max(value),
        Enrichment::Merge { b, from, to } => {
            let at = encoding.host_offset(b);
            for h in &mut genome[at..at + encoding.n()] {
                if *h == from {
                    *h = to;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Chain 0's look-ahead at the first level of a paper run with 5 steps per chain, from
    /// `stale` as the steps it had taken before.
    fn chain_zero_ahead(a: &Annealer, stale: VecDeque<Ahead>) -> VecDeque<Ahead> {
        let job = Job {
            c: 0,
            chain: a.chains[0].clone(),
            steps: 5,
            next_steps: 0,
            stale,
        };
        let ctx = a.context(a.temperature);
        let (mut taken, _) = look_ahead(&a.pool, &ctx, None, &a.per_thread, &[job], a.step_time);
        match taken.pop() {
            Some((0, Ok(steps))) => steps,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn stale_steps_are_kept_only_after_a_step_that_ends_in_their_state() {
        let mut s = Scenario::paper();
        s.optimizer.inner_iterations = 40;
        let options = AnnealOptions {
            threads: 2,
            ..AnnealOptions::new(3, Neighbourhood::Adaptive)
        };
        let mut a = Annealer::new(&s, options).expect("the paper scenario is satisfiable");
        while a.phase() == Phase::Sampling {
            assert_eq!(a.step(), Ok(true));
        }
        let fresh = chain_zero_ahead(&a, VecDeque::new());
        assert_eq!(fresh.len(), 5);
        // Stale steps marked (their counters say 99 candidates): after a first step that ends
        // in the state they follow from, they are kept.
        let mut marked = fresh.clone();
        for step in marked.iter_mut().skip(1) {
            step.outcome.stats.candidates = 99;
        }
        let kept = chain_zero_ahead(&a, marked.clone());
        assert_eq!(kept, marked);
        // The same stale steps after a first step whose state differs (another energy):
        // they are dropped and taken again.
        marked[0].chain.energy += 1.0;
        let retaken = chain_zero_ahead(&a, marked);
        assert_eq!(retaken, fresh);
    }

    #[test]
    fn paper_schedule_has_149_levels() {
        assert_eq!(count_levels(1000.0, 0.5, 0.95), 149);
        assert_eq!(count_levels(1.0, 2.0, 0.95), 0);
        assert_eq!(count_levels(1.0, 1.0, 1.5), 1);
    }

    #[test]
    fn a_panicking_start_up_slot_is_reported_by_its_index() {
        let s = Scenario::paper();
        let mut a = match Annealer::new(&s, AnnealOptions::new(7, Neighbourhood::Adaptive)) {
            Ok(a) => a,
            Err(e) => panic!("{e}"),
        };
        let work = |bad: &[usize]| -> Vec<SlotWork> {
            (0..4)
                .map(|k| {
                    let mut slot = a.slots[k].clone();
                    if bad.contains(&k) {
                        // A genome too short to decode: its step panics.
                        slot.genome = Some(Vec::new());
                    }
                    SlotWork {
                        slot,
                        ahead: 0,
                        taken: Vec::new(),
                        busy: false,
                    }
                })
                .collect()
        };
        let on = OnThread(&a.per_thread);
        let r = slots_ahead(
            &a.pool,
            &a.scenario,
            &a.encoding,
            &on,
            work(&[2]),
            LOOK_AHEAD_TIME,
        );
        match r {
            Err((k, _)) => assert_eq!(k, 2),
            Ok(_) => panic!("the panic was not reported"),
        }
        // Without a bad slot every slot gets at least one step, each its own.
        let r = slots_ahead(
            &a.pool,
            &a.scenario,
            &a.encoding,
            &on,
            work(&[]),
            Duration::from_secs(5),
        );
        match r {
            Ok(w) => assert!(w.iter().all(|x| !x.taken.is_empty() && !x.busy)),
            Err((k, m)) => panic!("slot {k}: {m}"),
        }
        assert_eq!(a.step(), Ok(true));
    }

    #[test]
    fn repair_reaches_feasible_designs() {
        let s = Scenario::paper();
        let mut s2 = s.clone();
        s2.optimizer.normalization_samples = 3;
        s2.optimizer.initial_temperature = 1.0;
        s2.optimizer.min_temperature = 1.0;
        s2.optimizer.inner_iterations = 5;
        let mut a = match Annealer::new(&s2, AnnealOptions::new(7, Neighbourhood::Adaptive)) {
            Ok(a) => a,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(a.phase(), Phase::Sampling);
        assert!(a.archive().is_empty());
        while a.phase() == Phase::Sampling {
            assert_eq!(a.step(), Ok(true));
        }
        assert!(!a.archive().is_empty());
        assert!(
            a.archive()
                .members()
                .iter()
                .all(|m| m.item.evaluation.feasible())
        );
        assert_eq!(a.run(), Ok(()));
        assert!(a.finished());
        assert_eq!(a.stats().candidates, 5);
    }

    #[test]
    fn a_panicking_item_is_reported_after_all_items_ran() {
        let pool = match rayon::ThreadPoolBuilder::new().num_threads(2).build() {
            Ok(p) => p,
            Err(e) => panic!("{e}"),
        };
        let mut items = vec![0u32; 6];
        let r = par_guarded(&pool, &mut items, |k, x| {
            *x += 1;
            assert!(k != 3 && k != 4, "item {k} fails");
            k
        });
        assert_eq!(r, Err(ItemFailure::Panicked(3, "item 3 fails".to_string())));
        assert_eq!(items, vec![1; 6]);
        let ok = par_guarded(&pool, &mut items, |k, _| 2 * k);
        assert_eq!(ok, Ok(vec![0, 2, 4, 6, 8, 10]));
    }

    #[test]
    fn directions_are_spread_and_sum_to_three() {
        assert_eq!(direction(0, 8), [1.0; 3]);
        let ds: Vec<[f64; 3]> = (0..8).map(|c| direction(c, 8)).collect();
        for d in &ds {
            assert!((d.iter().sum::<f64>() - 3.0).abs() < 1e-12);
            assert!(d.iter().all(|&x| x >= 3.0 * 0.05 - 1e-12));
        }
        // Every objective is the heaviest of some chain.
        for k in 0..3 {
            assert!(ds.iter().any(|d| (0..3).all(|j| j == k || d[k] > d[j])));
        }
    }

    #[test]
    fn impossible_requirement_is_reported() {
        let mut s = Scenario::paper();
        s.baselines[1].requirement = [1e-6; 6];
        match Annealer::new(&s, AnnealOptions::new(1, Neighbourhood::Paper)) {
            Err(AnnealError::Infeasible { worst_ratio }) => {
                assert_eq!(worst_ratio.len(), 2);
                assert!(worst_ratio[1] > 1.0);
                assert!(worst_ratio[0] <= 1.0);
            }
            other => panic!("expected Infeasible, got {other:?}"),
        }
    }

    /// With descents, the start-up analyses the non-cooperative designs and offers the
    /// cheapest feasible one, which then stays in the archive (no design communicates less);
    /// with `descents = 0` it analyses none.
    #[test]
    fn the_start_up_offers_the_cheapest_non_cooperative_design() {
        let mut s = Scenario::paper();
        for b in &mut s.baselines {
            // Loose enough for GNSS alone.
            b.requirement = [3.0; 6];
        }
        let mut ev = Evaluator::new(&s);
        let (design, e) = non_cooperative::analyse(&s, |d| ev.evaluate(d))
            .into_iter()
            .filter(|(_, e)| e.feasible())
            .min_by(|a, b| a.1.sensor_cost.total_cmp(&b.1.sensor_cost))
            .expect("GNSS alone meets these requirements");
        let mut a = match Annealer::new(&s, AnnealOptions::new(3, Neighbourhood::Adaptive)) {
            Ok(a) => a,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(
            a.non_cooperative.len(),
            3,
            "every level feasible, all uniform"
        );
        while a.phase() == Phase::Sampling {
            assert_eq!(a.step(), Ok(true));
        }
        let member = a
            .archive()
            .members()
            .iter()
            .find(|m| m.item.design == design)
            .expect("the cheapest non-cooperative design is in the archive");
        assert_eq!(member.objectives, e.objectives());
        assert_eq!(e.communication_cost, 0.0);
        s.optimizer.descents = 0;
        match Annealer::new(&s, AnnealOptions::new(3, Neighbourhood::Adaptive)) {
            Ok(a) => assert!(a.non_cooperative.is_empty()),
            Err(e) => panic!("{e}"),
        }
    }
}
