//! The evaluator the optimizer and the UI call: the same analysis as [`super::reference`],
//! made fast by
//! - structured propagation (F acts per 3-state axis block, no dense 6n x 6n products),
//! - sequential scalar updates for the local measurements (their noises are independent), or
//!   for large filters all of an epoch's rows in one batch (`kernels::batch`),
//! - stopping a filter's local recursion at its fixed point when its measurements have constant
//!   Jacobians (GNSS, or pairs flying with equal velocity and acceleration): later epochs repeat,
//! - caching each filter's local recursion (it depends only on its members and local
//!   measurements) and each baseline's result, both bounded,
//! - remembering failed local recursions: one with the same members and fewer or worse
//!   measurements fails too, and is not run (`failures`),
//! - early exits: a feasibility check stops at the first failing UAV and epoch.
//!
//! This facade holds the [`Evaluator`] (its caches, its counters and its entry points); the
//! analysis is in the rooms below, each for one role:
//! - `baseline`: one baseline's analysis, filter by filter (and its AVX2 twin);
//! - `local`: a filter's local recursion (propagation and local measurements);
//! - `interaction`: the interaction update of a filter from the others' local posteriors;
//! - `window`: the running maxima of ratios and variances over the settle window;
//! - `keys`: what each cached result depends on;
//! - `cache` and `failures`: the memos.
//!
//! The linear algebra they call is in `eval::kernels`. A new early exit or cache goes here
//! and in the room it concerns. A new pruning rule (a recursion or baseline answered without
//! being run, as `failures` does) gets a room of its own beside `failures`, its proof under a
//! named heading of docs/model.md, and a test that walks designs and compares every answer
//! with the reference. Any change must keep every number the same bits,
//! on the AVX2 and the portable path alike (the evaluator-against-reference integration tests
//! compare them with the reference on random designs and scenarios;
//! docs/model.md#how-the-evaluator-is-made-fast explains each device).

mod baseline;
mod cache;
mod failures;
mod interaction;
mod keys;
mod local;
mod window;

use super::cancel::CancelFlag;
use super::dynamics::{process_noise, rigid_pair, transition};
use super::structure::{BaselineStructure, MeasurementKind, baseline_structure};
use super::{BaselineEvaluation, Evaluation};
use crate::model::{Design, Scenario, Topology};
use crate::sync::lock;
use cache::BoundedCache;
use failures::FailureMemo;
use keys::kind_code;
use local::LocalRun;
use std::sync::{Arc, Mutex, OnceLock};
use window::WindowMax;

/// Cache bounds in bytes (per set of caches, which the evaluators of one run share): local
/// recursions, baseline results and interaction results. Keys are exact and grow with the
/// swarm (a 12-UAV baseline's key is about 5 KB), so the bounds are on bytes, not entries.
const LOCAL_CACHE_BYTES: usize = 48 << 20;
const BASELINE_CACHE_BYTES: usize = 16 << 20;
const INTERACTION_CACHE_BYTES: usize = 16 << 20;
/// Bound in bytes of the remembered failures ([`FailureMemo`]).
const FAILURE_MEMO_BYTES: usize = 4 << 20;

/// Counters of the evaluator's work.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EvaluatorStats {
    /// Designs evaluated (or checked for feasibility).
    pub evaluations: u64,
    /// Baseline results found in the cache, and analysed.
    pub baseline_hits: u64,
    pub baseline_misses: u64,
    /// Local recursions found in the cache, and run.
    pub local_hits: u64,
    pub local_misses: u64,
    /// Interaction window maxima found in the cache, and computed.
    pub interaction_hits: u64,
    pub interaction_misses: u64,
    /// Local recursions that stopped early in the window with their later epochs bounded
    /// (docs/model.md#bounded-tails).
    pub bounded_tails: u64,
    /// Interaction updates that stopped early in the window because the local recursions
    /// they read have bounded tails (docs/model.md#bounded-tails).
    pub bounded_interactions: u64,
    /// Local recursions that stopped at the first epoch failing the baseline that asked (not
    /// cached).
    pub failed_locals: u64,
    /// Local recursions not run: a remembered failure covers them, so they fail too
    /// (docs/model.md#covered-failures).
    pub covered_failures: u64,
}

/// A reusable evaluator bound to one scenario. Not thread-safe; make one per thread (with
/// [`Evaluator::sharing_caches`] they share their caches).
#[derive(Debug)]
pub struct Evaluator {
    scenario: Scenario,
    /// The baselines' normalised weights.
    weights: Vec<f64>,
    /// The nominal positions, `positions[k][i]` for UAV i at epoch k.
    positions: Vec<Vec<[f64; 2]>>,
    /// The nominal bearing frames, `headings[k][i]`; empty without a field of view.
    headings: Vec<Vec<f64>>,
    /// F and Q of one 3-state axis block.
    f3: [[f64; 3]; 3],
    q3: [[f64; 3]; 3],
    /// `rigid[a * n + b]`: UAVs a and b fly with equal velocity and acceleration, so their
    /// relative measurements have constant Jacobians.
    rigid: Vec<bool>,
    caches: Arc<Caches>,
    stats: EvaluatorStats,
    /// Per baseline, how often it was the one that made [`Evaluator::evaluate_if_feasible`]
    /// answer `None`: the order in which it tries uncached baselines.
    failures: Vec<u64>,
    /// When set, an analysis in progress stops at its next epoch ([`CancelFlag`]).
    cancel: Option<CancelFlag>,
    /// The analyses may use AVX2 (the CPU has it, and it was not switched off).
    avx2: bool,
}

/// The memos of [`Evaluator`], shared by the evaluators made with
/// [`Evaluator::sharing_caches`] (one per thread of a run: a chain's next candidate finds the
/// filters of its last one whichever thread analysed them). Every entry is exact, so sharing
/// changes no number, only how often a recursion is run.
#[derive(Debug)]
struct Caches {
    local: Mutex<BoundedCache<Arc<LocalRun>>>,
    baseline: Mutex<BoundedCache<BaselineEvaluation>>,
    /// Window maxima of filters with interaction, by everything they depend on.
    interaction: Mutex<BoundedCache<Vec<WindowMax>>>,
    /// Local recursions that failed a baseline, for the recursions they cover.
    failed: Mutex<FailureMemo>,
}

impl Caches {
    fn new() -> Self {
        Self {
            local: Mutex::new(BoundedCache::new(LOCAL_CACHE_BYTES)),
            baseline: Mutex::new(BoundedCache::new(BASELINE_CACHE_BYTES)),
            interaction: Mutex::new(BoundedCache::new(INTERACTION_CACHE_BYTES)),
            failed: Mutex::new(FailureMemo::new(FAILURE_MEMO_BYTES)),
        }
    }
}

/// Whether the CPU running this has AVX2.
fn avx2_present() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl Evaluator {
    /// An evaluator for `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        let n = scenario.n();
        let mut rigid = vec![false; n * n];
        for a in 0..n {
            for b in 0..n {
                rigid[a * n + b] = rigid_pair(scenario, a, b);
            }
        }
        let flight = scenario.nominal_flight();
        Self {
            weights: scenario.normalized_weights(),
            positions: flight.positions,
            headings: flight.headings,
            f3: transition(scenario.dynamics.dt),
            q3: process_noise(scenario.dynamics.dt, scenario.dynamics.accel_noise),
            rigid,
            // The requirements as the analysis checks them (times `analysis.margin`).
            scenario: scenario.analysed(),
            caches: Arc::new(Caches::new()),
            stats: EvaluatorStats::default(),
            failures: vec![0; scenario.baselines.len()],
            cancel: None,
            avx2: avx2_present(),
        }
    }

    /// Sets the flag that cancels this evaluator's analyses (`None`: they always finish).
    /// Once the flag is set, an analysis stops at its next epoch by unwinding with
    /// [`Cancelled`](super::cancel::Cancelled); no unfinished result enters the caches.
    pub fn set_cancel(&mut self, flag: Option<CancelFlag>) {
        self.cancel = flag;
    }

    /// Unwinds when the cancel flag is set.
    fn poll_cancel(&self) {
        if let Some(c) = &self.cancel {
            c.check();
        }
    }

    /// Another evaluator for the same scenario that shares this one's caches (with its own
    /// counters), for another thread of the same run.
    pub fn sharing_caches(&self) -> Self {
        Self {
            scenario: self.scenario.clone(),
            weights: self.weights.clone(),
            positions: self.positions.clone(),
            headings: self.headings.clone(),
            f3: self.f3,
            q3: self.q3,
            rigid: self.rigid.clone(),
            caches: Arc::clone(&self.caches),
            stats: EvaluatorStats::default(),
            failures: vec![0; self.scenario.baselines.len()],
            cancel: self.cancel.clone(),
            avx2: self.avx2,
        }
    }

    /// Lets the analyses use AVX2 when the CPU has it (the default), or keeps them on the
    /// portable code. The numbers are the same bit for bit either way; only the speed differs.
    pub fn set_avx2(&mut self, allowed: bool) {
        self.avx2 = allowed && avx2_present();
    }

    /// Whether the analyses use AVX2.
    pub fn uses_avx2(&self) -> bool {
        self.avx2
    }

    /// The scenario this evaluator is bound to, its requirements as the analysis checks them
    /// ([`Scenario::analysed`]).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Forgets every cached filter recursion and baseline result.
    pub fn clear_caches(&mut self) {
        lock(&self.caches.local).clear();
        lock(&self.caches.baseline).clear();
        lock(&self.caches.interaction).clear();
        lock(&self.caches.failed).clear();
    }

    /// Work counters so far.
    pub fn stats(&self) -> EvaluatorStats {
        self.stats
    }

    /// Evaluates a design (docs/spec.md §4 and §5).
    pub fn evaluate(&mut self, design: &Design) -> Evaluation {
        self.stats.evaluations += 1;
        let baselines = design
            .topologies
            .iter()
            .enumerate()
            .map(|(b, t)| self.evaluate_baseline(b, design, t, false).0)
            .collect();
        Evaluation::from_baselines(design.sc.cost(&self.scenario), baselines, &self.weights)
    }

    /// The three objectives of a design (sensor cost, weighted communication cost, weighted
    /// computation complexity), without the covariance analysis: the same numbers as
    /// `evaluate(design).objectives()`, at the cost of building the filters only.
    pub fn objectives(&self, design: &Design) -> [f64; 3] {
        let (mut comm, mut comp) = (0.0, 0.0);
        for (t, w) in design.topologies.iter().zip(&self.weights) {
            let st = baseline_structure(&self.scenario, &design.sc, t);
            comm += w * st.communication_cost as f64;
            comp += w * st.computation_complexity as f64;
        }
        [design.sc.cost(&self.scenario), comm, comp]
    }

    /// The full evaluation of a design when it is feasible, `None` when it is not; exactly
    /// `Some(e)` with `e = self.evaluate(design)` if `e.feasible()`, else `None`.
    ///
    /// An infeasible design costs less: the analysis stops at the first UAV and epoch whose
    /// ratio fails (or is not a number), and skips the remaining filters and baselines. Filters
    /// without interaction are analysed before those with, baselines found in the cache are
    /// looked at first, and the others in the order of how often each failed this check. A
    /// feasible design is analysed completely and cached, so a later [`Evaluator::evaluate`] of
    /// it is a cache hit.
    pub fn evaluate_if_feasible(&mut self, design: &Design) -> Option<Evaluation> {
        self.stats.evaluations += 1;
        let sensor_cost = design.sc.cost(&self.scenario);
        if !sensor_cost.is_finite() {
            return None;
        }
        let nb = design.topologies.len();
        let mut results: Vec<Option<BaselineEvaluation>> = vec![None; nb];
        // Cached baselines first: a cached failure ends the check for free. Then the others,
        // those that failed most often first: the answer is the same in any order.
        let mut order: Vec<usize> = (0..nb).collect();
        order.sort_by_key(|&b| std::cmp::Reverse(self.failures.get(b).copied().unwrap_or(0)));
        for pass in [true, false] {
            for &b in &order {
                let t = &design.topologies[b];
                if results[b].is_some() {
                    continue;
                }
                let (st, key) = self.baseline_key(b, design, t);
                let cached = lock(&self.caches.baseline).get(&key).cloned();
                let result = match cached {
                    Some(hit) => {
                        self.stats.baseline_hits += 1;
                        hit
                    }
                    None if pass => continue,
                    None => self.analyse_and_cache(b, &st, key, true).0,
                };
                if !result.feasible() {
                    if let Some(count) = self.failures.get_mut(b) {
                        *count += 1;
                    }
                    return None;
                }
                results[b] = Some(result);
            }
        }
        let e = Evaluation::from_baselines(
            sensor_cost,
            results.into_iter().flatten().collect(),
            &self.weights,
        );
        e.feasible().then_some(e)
    }

    /// Per baseline of `design`, its result when that baseline meets its requirement and
    /// `None` when it does not: exactly `evaluate(design).baselines[b]` where it is feasible,
    /// but each baseline's analysis stops at its first failing epoch. Counts one evaluation.
    pub fn feasible_baselines(&mut self, design: &Design) -> Vec<Option<BaselineEvaluation>> {
        self.stats.evaluations += 1;
        design
            .topologies
            .iter()
            .enumerate()
            .map(|(b, t)| {
                let (r, _) = self.evaluate_baseline(b, design, t, true);
                r.feasible().then_some(r)
            })
            .collect()
    }

    /// Baseline `b` of a design of SC `design.sc` with topology `t`, analysed with the early
    /// exit: the complete result (`evaluate(design).baselines[b]`) when it meets its
    /// requirement; otherwise a result whose `worst_ratio` is a failing ratio computed at one
    /// UAV and epoch of the window (above 1, or not a number), so at most the complete one's.
    /// Counts one evaluation.
    pub fn baseline_check(
        &mut self,
        design: &Design,
        b: usize,
        t: &Topology,
    ) -> BaselineEvaluation {
        self.stats.evaluations += 1;
        self.evaluate_baseline(b, design, t, true).0
    }

    /// Whether a design is feasible: `self.evaluate(design).feasible()`, with the early exits
    /// of [`Evaluator::evaluate_if_feasible`].
    pub fn feasible(&mut self, design: &Design) -> bool {
        self.evaluate_if_feasible(design).is_some()
    }

    /// The baseline's structure and its cache key (everything its analysis depends on).
    fn baseline_key(
        &self,
        b: usize,
        design: &Design,
        t: &Topology,
    ) -> (BaselineStructure, Vec<u64>) {
        let st = baseline_structure(&self.scenario, &design.sc, t);
        let mut key = Vec::with_capacity(2 + t.n() + 3 * st.measurements.len());
        key.push(b as u64);
        key.extend(t.host.iter().map(|&h| h as u64));
        for m in &st.measurements {
            key.extend([kind_code(m.kind), m.used_for, u64::from(m.level)]);
        }
        (st, key)
    }

    /// One baseline's result, and whether it is complete (always, unless `stop_early`).
    fn evaluate_baseline(
        &mut self,
        b: usize,
        design: &Design,
        t: &Topology,
        stop_early: bool,
    ) -> (BaselineEvaluation, bool) {
        let (st, key) = self.baseline_key(b, design, t);
        let cached = lock(&self.caches.baseline).get(&key).cloned();
        if let Some(hit) = cached {
            self.stats.baseline_hits += 1;
            return (hit, true);
        }
        self.analyse_and_cache(b, &st, key, stop_early)
    }

    /// Analyses a baseline and caches its result when complete.
    fn analyse_and_cache(
        &mut self,
        b: usize,
        st: &BaselineStructure,
        key: Vec<u64>,
        stop_early: bool,
    ) -> (BaselineEvaluation, bool) {
        self.stats.baseline_misses += 1;
        let (result, complete) = self.analyse(b, st, stop_early);
        if complete {
            let bytes = std::mem::size_of::<BaselineEvaluation>()
                + result.uav_ratio.len() * std::mem::size_of::<f64>()
                + result.worst_variance.len() * std::mem::size_of::<[f64; 6]>();
            lock(&self.caches.baseline).insert(key, result.clone(), bytes);
        }
        (result, complete)
    }

    /// One empty cell per baseline for a local recursion's window maxima.
    fn empty_summaries(&self) -> Vec<OnceLock<Vec<WindowMax>>> {
        (0..self.scenario.baselines.len())
            .map(|_| OnceLock::new())
            .collect()
    }

    /// The nominal bearing frames at epoch `k` (empty when no field of view reads them).
    fn headings_at(&self, k: usize) -> &[f64] {
        self.headings.get(k).map_or(&[], Vec::as_slice)
    }

    /// The epoch the kept posteriors of a local recursion start at: the first epoch of any
    /// baseline's window (settle_steps without windows).
    fn window_base(&self) -> usize {
        self.scenario.first_window_epoch()
    }

    /// Whether a measurement's Jacobian is the same at every epoch (GNSS, or a pair flying
    /// with equal velocity and acceleration).
    fn time_invariant(&self, kind: MeasurementKind) -> bool {
        let n = self.scenario.n();
        match kind {
            MeasurementKind::Gnss { .. } => true,
            MeasurementKind::Range { a, b } => self.rigid[a * n + b],
            MeasurementKind::Bearing { observer, target } => self.rigid[observer * n + target],
        }
    }
}
