//! The evaluator the optimizer and the UI call: the same analysis as [`super::reference`],
//! made fast by
//! - structured propagation (F acts per 3-state axis block, no dense 6n x 6n products),
//! - sequential scalar updates for the local measurements (their noises are independent), or
//!   for large filters all of an epoch's rows in one batch (module `batch`),
//! - stopping a filter's local recursion at its fixed point when its measurements have constant
//!   Jacobians (GNSS, or pairs flying with equal velocity and acceleration): later epochs repeat,
//! - caching each filter's local recursion (it depends only on its members and local
//!   measurements) and each baseline's result, both bounded,
//! - remembering failed local recursions: one with the same members and fewer or worse
//!   measurements fails too, and is not run (module `failures`).
//!
//! Tests compare it with the reference on random designs and scenarios.

use super::batch::{BatchScratch, batch_update_upper};
use super::cache::BoundedCache;
use super::cancel::CancelFlag;
use super::dynamics::{
    for_each_jacobian_row, nominal_positions, process_noise, rigid_pair, transition,
};
use super::failures::{FailureMemo, Fitted};
use super::structure::{BaselineStructure, MeasurementKind, baseline_structure};
use super::{BaselineEvaluation, Evaluation, checked_variance, loewner_ratio, worst};
use crate::model::{Baseline, Criterion, Design, Scenario, Topology};
use crate::sync::lock;
use nalgebra::Matrix6;
use std::sync::{Arc, Mutex, OnceLock};

/// Relative change below which a time-invariant recursion counts as at its fixed point.
const FIXED_POINT_TOLERANCE: f64 = 1e-13;
/// Cholesky pivot spread of S above which the interaction update uses the Joseph form.
pub(super) const JOSEPH_PIVOT_SPREAD: f64 = 1e4;
/// Spread h^T P h / var above which a scalar local update uses the Joseph form (short form's
/// relative error along h: about epsilon times the spread).
pub(super) const JOSEPH_SCALAR_SPREAD: f64 = 1e6;
/// Largest h^T P h / var of a row at which the rows of [`compress_rows`] are fused instead of
/// the measurement rows: the compressed rows mix every member's position states, and with
/// priors this far above the measurement variance the rounding errors of the large variances
/// would swamp the small ones already resolved (relative error about epsilon times this).
const COMPRESS_PRIOR_SPREAD: f64 = 1e8;
/// Largest ratio between the information scales of rows that [`compress_rows`] merges.
const COMPRESS_SCALE_SPREAD: f64 = 1e6;
/// Pivot, relative to J's largest diagonal entry, at or below which [`compress_rows`] stops:
/// above the rounding left in the pivots after n steps (LAPACK's pivoted Cholesky stops at n
/// unit roundoffs, 4.4e-15 for the 40 position states of 20 UAVs).
const COMPRESS_PIVOT_FLOOR: f64 = 1e-14;
/// The bound on a recursion's later posteriors is (1 + BOUND_SLACK) times its first ones in
/// the window ([`tail_is_bounded`]): the window maxima found from it are within this factor
/// of the true ones.
const BOUND_SLACK: f64 = 1e-10;
/// Rounding margin of that bound's check, relative to the variances: about thirty times the
/// rounding measured in it (docs/model.md, "How the evaluator is made fast", point 11).
const BOUND_MARGIN: f64 = 1e-13;
/// Epochs of the window computed before the bound on the later ones applies
/// ([`tail_is_bounded`]).
const BOUND_EPOCHS: usize = 8;
/// Epochs between two looks for the fixed point.
const FIXED_POINT_STRIDE: usize = 8;
/// Fewest rows, and states of the filter, at which an epoch's local update fuses its rows in
/// one batch ([`batch_update_upper`]); smaller updates go one row at a time, which costs less
/// there.
const BATCH_MIN_ROWS: usize = 2;
const BATCH_MIN_DIM: usize = 48;
/// Cache bounds in bytes (per set of caches, which the evaluators of one run share): local
/// recursions, baseline results and interaction results. Keys are exact and grow with the
/// swarm (a 12-UAV baseline's key is about 5 KB), so the bounds are on bytes, not entries.
const LOCAL_CACHE_BYTES: usize = 48 << 20;
const BASELINE_CACHE_BYTES: usize = 16 << 20;
const INTERACTION_CACHE_BYTES: usize = 16 << 20;
/// Bound in bytes of the remembered failures ([`FailureMemo`]).
const FAILURE_MEMO_BYTES: usize = 4 << 20;

/// One filter's local posteriors over the settle window.
#[derive(Debug)]
struct LocalRun {
    dim: usize,
    /// Posteriors (row-major, dim x dim, one after the other) for epochs settle..=last; after
    /// `last` they repeat.
    mats: Vec<f64>,
    /// Whether epochs after `last` repeat `mats.last()` (false only when last = horizon).
    settled: bool,
    /// Whether the posterior of epoch settle + m j + i (j = [`BOUND_EPOCHS`], i < j) is
    /// proven at most (1 + [`BOUND_SLACK`]) times that of epoch settle + i
    /// ([`tail_is_bounded`]).
    bounded_tail: bool,
    /// Per baseline, the window maxima of each member when the filter has no interaction.
    summaries: Vec<OnceLock<Vec<WindowMax>>>,
}

impl LocalRun {
    /// Number of stored epochs.
    fn len(&self) -> usize {
        self.mats.len() / (self.dim * self.dim)
    }

    /// The posterior of epoch settle + offset.
    fn at(&self, offset: usize) -> &[f64] {
        let size = self.dim * self.dim;
        let k = offset.min(self.len() - 1);
        &self.mats[k * size..(k + 1) * size]
    }
}

/// Counters of the evaluator's work.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EvaluatorStats {
    pub evaluations: u64,
    pub baseline_hits: u64,
    pub baseline_misses: u64,
    pub local_hits: u64,
    pub local_misses: u64,
    pub interaction_hits: u64,
    pub interaction_misses: u64,
    /// Local recursions that stopped early in the window with their later epochs bounded
    /// (docs/model.md, "How the evaluator is made fast", point 11).
    pub bounded_tails: u64,
    /// Interaction updates that stopped early in the window because the local recursions
    /// they read have bounded tails (docs/model.md, "How the evaluator is made fast", point 11).
    pub bounded_interactions: u64,
    /// Local recursions that stopped at the first epoch failing the baseline that asked (not
    /// cached).
    pub failed_locals: u64,
    /// Local recursions not run: a remembered failure covers them, so they fail too
    /// (docs/model.md, "How the evaluator is made fast", point 14).
    pub covered_failures: u64,
}

/// How a local recursion ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LocalEnd {
    /// At the horizon or at its fixed point: complete.
    Complete,
    /// Early, its later epochs proven bounded: complete.
    Bounded,
    /// At an epoch that fails the baseline that asked: incomplete.
    Failed,
}

/// A reusable evaluator bound to one scenario. Not thread-safe; make one per thread (with
/// [`Evaluator::sharing_caches`] they share their caches).
#[derive(Debug)]
pub struct Evaluator {
    scenario: Scenario,
    weights: Vec<f64>,
    positions: Vec<Vec<[f64; 2]>>,
    f3: [[f64; 3]; 3],
    q3: [[f64; 3]; 3],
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
        Self {
            weights: scenario.normalized_weights(),
            positions: nominal_positions(scenario),
            f3: transition(scenario.dynamics.dt),
            q3: process_noise(scenario.dynamics.dt, scenario.dynamics.accel_noise),
            rigid,
            scenario: scenario.clone(),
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

    /// The scenario this evaluator is bound to.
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
    /// looked at first, and the others in the order of how often each failed this check. A feasible design is analysed completely and cached, so a later
    /// [`Evaluator::evaluate`] of it is a cache hit.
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

    /// The covariance analysis of one baseline. With `stop_early` it returns as soon as a
    /// ratio fails (the result, incomplete, is then infeasible); the flag says whether the
    /// result is complete. Runs [`Evaluator::analyse_portable`] compiled for AVX2 when the
    /// evaluator may use it.
    fn analyse(
        &mut self,
        b: usize,
        st: &BaselineStructure,
        stop_early: bool,
    ) -> (BaselineEvaluation, bool) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is only true when the CPU running this has AVX2
            // (`is_x86_feature_detected!` in `Evaluator::new` and `set_avx2`).
            return unsafe { self.analyse_avx2(b, st, stop_early) };
        }
        self.analyse_portable(b, st, stop_early)
    }

    /// [`Evaluator::analyse_portable`] with the vector instructions of AVX2 allowed. The same
    /// operations in the same order, only wider: no fused multiply-add (Rust never contracts
    /// `a * b + c`) and no reassociation, so every number is the same bit for bit
    /// (`tests/fast_vs_reference.rs` compares the two on every shipped scenario).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn analyse_avx2(
        &mut self,
        b: usize,
        st: &BaselineStructure,
        stop_early: bool,
    ) -> (BaselineEvaluation, bool) {
        self.analyse_portable(b, st, stop_early)
    }

    /// The analysis of [`Evaluator::analyse`] for any CPU; inlined into
    /// [`Evaluator::analyse_avx2`] so that its loops are compiled for AVX2 there. The functions
    /// it calls are `#[inline(always)]` for the same reason: a call that is not inlined runs
    /// the portable code (a first build without them put one AVX2 instruction in `local_run`).
    #[inline(always)]
    fn analyse_portable(
        &mut self,
        b: usize,
        st: &BaselineStructure,
        stop_early: bool,
    ) -> (BaselineEvaluation, bool) {
        let n = self.scenario.n();
        let dyn_ = &self.scenario.dynamics;
        let (settle, horizon) = (dyn_.settle_steps, dyn_.horizon_steps);
        let nf = st.filters.len();
        let keys: Vec<Vec<u64>> = (0..nf).map(|fi| local_key(st, fi)).collect();
        // Filters with interaction, and the filters whose estimates they use, need every
        // posterior of the window; the others only their window maxima.
        let mut keep_window: Vec<bool> = st
            .filters
            .iter()
            .map(|f| !f.interaction.is_empty())
            .collect();
        for f in &st.filters {
            for u in crate::eval::structure::members(f.foreign) {
                keep_window[st.host_filter[u]] = true;
            }
        }
        // Local runs are computed when first needed (an early exit may need few).
        let placeholder = Arc::new(LocalRun {
            dim: 0,
            mats: Vec::new(),
            settled: false,
            bounded_tail: false,
            summaries: Vec::new(),
        });
        let mut runs: Vec<Arc<LocalRun>> = vec![placeholder; nf];
        let mut have = vec![false; nf];
        let orders: Vec<Vec<usize>> = st.filters.iter().map(|f| f.members()).collect();

        let mut uav_ratio = vec![f64::NEG_INFINITY; n];
        let mut worst_variance = vec![[f64::NEG_INFINITY; 6]; n];
        let fails = WindowMax::fails;
        // Filters without interaction first: they are cheaper and need no other filter.
        let mut order: Vec<usize> = (0..nf).collect();
        order.sort_by_key(|&fi| !st.filters[fi].interaction.is_empty());
        let mut complete = true;
        for fi in order {
            let filter = &st.filters[fi];
            let partners: Vec<usize> = {
                let mut g: Vec<usize> = crate::eval::structure::members(filter.foreign)
                    .into_iter()
                    .map(|u| st.host_filter[u])
                    .collect();
                g.sort_unstable();
                g.dedup();
                g
            };
            for &g in partners.iter().chain(std::iter::once(&fi)) {
                if !have[g] {
                    let stop_for = stop_early.then_some(b);
                    runs[g] = self.local_run(st, g, &keys[g], keep_window[g], stop_for);
                    have[g] = true;
                }
            }
            let run = Arc::clone(&runs[fi]);
            let baseline = &self.scenario.baselines[b];
            let summary: Vec<WindowMax> = if filter.interaction.is_empty() {
                // Without interaction the filter's results depend on its local run alone.
                run.summaries[b]
                    .get_or_init(|| {
                        let mut trackers = vec![WindowMax::new(baseline); orders[fi].len()];
                        for m in run.mats.chunks_exact(run.dim * run.dim) {
                            for (s, t) in trackers.iter_mut().enumerate() {
                                t.add(m, run.dim, s);
                            }
                        }
                        trackers
                    })
                    .clone()
            } else {
                // With interaction they depend on the filter's local run, its interaction
                // measurements and the local runs of the filters hosting its foreign UAVs.
                let mut key = vec![b as u64, keys[fi].len() as u64];
                key.extend(&keys[fi]);
                key.push(filter.interaction.len() as u64);
                for &k in &filter.interaction {
                    let m = &st.measurements[k];
                    key.extend([kind_code(m.kind), u64::from(m.level)]);
                }
                for &g in &partners {
                    key.push(keys[g].len() as u64);
                    key.extend(&keys[g]);
                }
                let cached = lock(&self.caches.interaction).get(&key).cloned();
                if let Some(hit) = cached {
                    self.stats.interaction_hits += 1;
                    hit
                } else {
                    self.stats.interaction_misses += 1;
                    // Epochs after `last` repeat when the runs involved reached their fixed
                    // points and the interaction Jacobians are constant.
                    let invariant = filter
                        .interaction
                        .iter()
                        .all(|&k| self.time_invariant(st.measurements[k].kind));
                    let involved = partners.iter().chain(std::iter::once(&fi));
                    let last = if invariant && involved.clone().all(|&g| runs[g].settled) {
                        settle
                            + involved
                                .clone()
                                .map(|&g| runs[g].len() - 1)
                                .max()
                                .unwrap_or(0)
                    } else {
                        horizon
                    };
                    // The update is monotone and sub-homogeneous in the posteriors it reads, so
                    // when each of them has a bounded tail (or one posterior all window long),
                    // so has the updated one: its window maxima lie in the first BOUND_EPOCHS
                    // epochs, to within a factor 1 + BOUND_SLACK (docs/model.md, point 11).
                    let tails_bounded = invariant
                        && involved.clone().all(|&g| {
                            runs[g].bounded_tail || (runs[g].settled && runs[g].len() == 1)
                        });
                    let mut trackers = vec![WindowMax::new(baseline); orders[fi].len()];
                    let mut plan = InteractionPlan::default();
                    self.interaction_plan(st, fi, &orders, settle, &mut plan);
                    let mut scratch = Scratch::default();
                    let mut stopped = false;
                    for k in settle..=last {
                        self.poll_cancel();
                        if !invariant && k > settle {
                            self.interaction_plan(st, fi, &orders, k, &mut plan);
                        }
                        plan.update(&runs, k - settle, &mut scratch);
                        for (s, t) in trackers.iter_mut().enumerate() {
                            t.add(&scratch.out, run.dim, s);
                        }
                        if stop_early && trackers.iter().any(fails) {
                            stopped = true;
                            break;
                        }
                        if tails_bounded
                            && k + 1 == settle + BOUND_EPOCHS
                            && trackers.iter().all(|t| t.decided_within(BOUND_SLACK))
                        {
                            self.stats.bounded_interactions += 1;
                            break;
                        }
                    }
                    if stopped {
                        complete = false;
                    } else {
                        let bytes = trackers.len() * std::mem::size_of::<WindowMax>();
                        lock(&self.caches.interaction).insert(key, trackers.clone(), bytes);
                    }
                    trackers
                }
            };
            for (s, &i) in orders[fi].iter().enumerate() {
                uav_ratio[i] = summary[s].ratio;
                worst_variance[i] = summary[s].variance;
            }
            if stop_early && summary.iter().any(fails) {
                complete = false;
                break;
            }
        }
        let result = BaselineEvaluation {
            architecture: st.architecture,
            communication_cost: st.communication_cost,
            computation_complexity: st.computation_complexity,
            worst_ratio: uav_ratio.iter().copied().fold(f64::NEG_INFINITY, worst),
            uav_ratio,
            worst_variance,
        };
        (result, complete)
    }

    fn empty_summaries(&self) -> Vec<OnceLock<Vec<WindowMax>>> {
        (0..self.scenario.baselines.len())
            .map(|_| OnceLock::new())
            .collect()
    }

    fn time_invariant(&self, kind: MeasurementKind) -> bool {
        let n = self.scenario.n();
        match kind {
            MeasurementKind::Gnss { .. } => true,
            MeasurementKind::Range { a, b } => self.rigid[a * n + b],
            MeasurementKind::Bearing { observer, target } => self.rigid[observer * n + target],
        }
    }

    /// The local recursion of filter `fi` (its cache key `key`), from the cache when it was run
    /// before.
    #[inline(always)]
    fn local_run(
        &mut self,
        st: &BaselineStructure,
        fi: usize,
        key: &[u64],
        keep_window: bool,
        stop_for: Option<usize>,
    ) -> Arc<LocalRun> {
        let mut key = key.to_vec();
        key.push(u64::from(keep_window));
        let cached = lock(&self.caches.local).get(&key).map(Arc::clone);
        if let Some(hit) = cached {
            self.stats.local_hits += 1;
            return hit;
        }
        // A recursion without a kept window: when it may stop at its first failing epoch, a
        // remembered failure that covers it answers for it (docs/model.md, point 14).
        let mask = st.filters[fi].mask;
        let fitted = (!keep_window).then(|| fitted_measurements(st, fi));
        if let (Some(b), Some(fitted)) = (stop_for, &fitted) {
            let covering = lock(&self.caches.failed).covering(mask, b, fitted);
            if let Some((slot, ratio)) = covering {
                self.stats.covered_failures += 1;
                return Arc::new(self.failed_run(st, fi, b, slot, ratio));
            }
        }
        self.stats.local_misses += 1;
        let (run, end) = self.run_local(st, fi, keep_window, stop_for);
        if let Some(fitted) = fitted {
            // Every baseline a member fails, in the whole window or up to the epoch where the
            // recursion stopped.
            let mut failed = lock(&self.caches.failed);
            for (b, summary) in run.summaries.iter().enumerate() {
                let worst_member = summary.get().and_then(|trackers| {
                    trackers
                        .iter()
                        .enumerate()
                        .filter(|(_, t)| t.ratio.is_finite())
                        .max_by(|x, y| x.1.ratio.total_cmp(&y.1.ratio))
                        .map(|(slot, t)| (slot, t.ratio))
                });
                if let Some((slot, ratio)) = worst_member {
                    failed.record(mask, b, &fitted, slot, ratio);
                }
            }
        }
        let run = Arc::new(run);
        match end {
            LocalEnd::Complete => {}
            LocalEnd::Bounded => self.stats.bounded_tails += 1,
            LocalEnd::Failed => {
                self.stats.failed_locals += 1;
                return run;
            }
        }
        let bytes = run.mats.len() * std::mem::size_of::<f64>()
            + run.summaries.len() * (run.dim / 6) * std::mem::size_of::<WindowMax>();
        lock(&self.caches.local).insert(key, Arc::clone(&run), bytes);
        run
    }

    /// The failed recursion a remembered failure stands for: filter `fi`'s member `slot` has at
    /// least `ratio` (> 1) for baseline `b`, and nothing else is known. It answers only the
    /// question it was made for (baseline `b`, early exit) and is never cached; its one stored
    /// posterior is NaN, so that any other use fails.
    fn failed_run(
        &self,
        st: &BaselineStructure,
        fi: usize,
        b: usize,
        slot: usize,
        ratio: f64,
    ) -> LocalRun {
        let members = st.filters[fi].members().len();
        let dim = 6 * members;
        let mut trackers = vec![WindowMax::new(&self.scenario.baselines[b]); members];
        trackers[slot].ratio = ratio;
        let summaries = self.empty_summaries();
        // `b` is a baseline of the scenario (the caller's `stop_for`), and fresh cells are
        // empty, so the set cannot fail.
        let _ = summaries[b].set(trackers);
        LocalRun {
            dim,
            mats: vec![f64::NAN; dim * dim],
            settled: false,
            bounded_tail: false,
            summaries,
        }
    }

    /// Runs filter `fi`'s local recursion. With `keep_window` every posterior of the window is
    /// kept (an interaction update needs them); otherwise only the window maxima of every
    /// baseline are (the filter has no interaction and no other filter uses its estimates).
    #[inline(always)]
    fn run_local(
        &self,
        st: &BaselineStructure,
        fi: usize,
        keep_window: bool,
        stop_for: Option<usize>,
    ) -> (LocalRun, LocalEnd) {
        let f = &st.filters[fi];
        let order = f.members();
        let dim = 6 * order.len();
        let dyn_ = &self.scenario.dynamics;
        let (settle, horizon) = (dyn_.settle_steps, dyn_.horizon_steps);
        let invariant = f
            .local
            .iter()
            .all(|&k| self.time_invariant(st.measurements[k].kind));
        let slot_of = |uav: usize| order.iter().position(|&m| m == uav);

        let mut p = vec![0.0; dim * dim];
        for (s, &i) in order.iter().enumerate() {
            for d in 0..6 {
                p[(6 * s + d) * dim + 6 * s + d] = self.scenario.agents[i].initial_variance;
            }
        }
        let mut previous = p.clone();
        // The rows and their compressed form; both keep their buffers from epoch to epoch.
        let mut rows: Vec<Row> = Vec::new();
        let mut compressed: Vec<Row> = Vec::new();
        let mut packed = false;
        // The largest |h|_1^2 / var of the rows.
        let mut l1_scale = 0.0;
        let mut scratch = LocalScratch::new(dim, self.avx2);
        let window = horizon + 1 - settle;
        let mut mats = Vec::with_capacity(if keep_window {
            window * dim * dim
        } else {
            dim * dim
        });
        let mut trackers: Vec<Vec<WindowMax>> = if keep_window {
            Vec::new()
        } else {
            self.scenario
                .baselines
                .iter()
                .map(|b| vec![WindowMax::new(b); order.len()])
                .collect()
        };
        let mut settled = false;
        let mut bounded = false;
        let mut end = LocalEnd::Complete;
        for k in 1..=horizon {
            self.poll_cancel();
            propagate_upper(&mut p, dim, &self.f3, &self.q3);
            if k == 1 || !invariant {
                let mut n = 0;
                for &mi in &f.local {
                    for_each_jacobian_row(&st.measurements[mi], &self.positions[k], |e, var| {
                        let (h, v) = reused(&mut rows, n);
                        h.clear();
                        h.extend(
                            e.iter()
                                .filter_map(|&(uav, d, x)| slot_of(uav).map(|s| (6 * s + d, x))),
                        );
                        *v = var;
                        n += 1;
                    });
                }
                rows.truncate(n);
                packed = compress_rows(&rows, order.len(), &mut compressed);
                l1_scale = rows.iter().fold(0.0f64, |m, (h, var)| {
                    let l1: f64 = h.iter().map(|&(_, v)| v.abs()).sum();
                    worst(m, l1 * l1 / var)
                });
            }
            let packed_rows = packed.then_some(compressed.as_slice());
            fuse_local(&mut p, dim, &rows, packed_rows, l1_scale, &mut scratch);
            // The fixed point is looked for every FIXED_POINT_STRIDE epochs (from the change
            // over one epoch); finding it a few epochs late changes nothing.
            let converged =
                invariant && k % FIXED_POINT_STRIDE == 0 && at_fixed_point(&p, &previous);
            if invariant && k % FIXED_POINT_STRIDE == FIXED_POINT_STRIDE - 1 {
                previous.copy_from_slice(&p);
            }
            // A recursion settled before the window repeats this posterior over all of it.
            let in_window = k >= settle || converged;
            if in_window || converged {
                mirror_upper(&mut p, dim);
            }
            if in_window && keep_window {
                mats.extend_from_slice(&p);
            } else if in_window {
                for per_slot in trackers.iter_mut() {
                    for (slot, t) in per_slot.iter_mut().enumerate() {
                        t.add(&p, dim, slot);
                    }
                }
                // A member of the asking baseline fails: its answer is known.
                if stop_for.is_some_and(|b| trackers[b].iter().any(WindowMax::fails)) {
                    end = LocalEnd::Failed;
                    break;
                }
            }
            if converged {
                settled = true;
                break;
            }
            // A time-invariant recursion whose later posteriors are proven bounded by its
            // first BOUND_EPOCHS ones in the window has its window maxima there, to within a
            // factor 1 + BOUND_SLACK (docs/model.md, "How the evaluator is made fast", point 11).
            // A kept window stays whole: the interaction updates reading it use the bound.
            if invariant && k == settle && settle + BOUND_EPOCHS <= horizon {
                let (f3, q3) = (&self.f3, &self.q3);
                let step = |x: &mut [f64], w: &mut LocalScratch| {
                    propagate_upper(x, dim, f3, q3);
                    fuse_local(x, dim, &rows, packed_rows, l1_scale, w);
                };
                bounded = tail_is_bounded(&p, dim, step, &mut scratch);
            }
            if bounded
                && !keep_window
                && k + 1 == settle + BOUND_EPOCHS
                && trackers
                    .iter()
                    .flatten()
                    .all(|t| t.decided_within(BOUND_SLACK))
            {
                end = LocalEnd::Bounded;
                break;
            }
        }
        let summaries: Vec<OnceLock<Vec<WindowMax>>> = if keep_window {
            self.empty_summaries()
        } else {
            mats.extend_from_slice(&p);
            trackers.into_iter().map(OnceLock::from).collect()
        };
        let run = LocalRun {
            dim,
            mats,
            settled,
            bounded_tail: bounded,
            summaries,
        };
        (run, end)
    }

    /// The interaction measurements of filter `fi` at epoch `k`, as sparse rows, into `plan`
    /// (whose buffers are reused).
    #[inline(always)]
    fn interaction_plan(
        &self,
        st: &BaselineStructure,
        fi: usize,
        orders: &[Vec<usize>],
        k: usize,
        plan: &mut InteractionPlan,
    ) {
        let own = &orders[fi];
        plan.fi = fi;
        plan.dim = 6 * own.len();
        plan.vars.clear();
        plan.noise_terms.clear();
        let mut n = 0;
        for &mi in &st.filters[fi].interaction {
            for_each_jacobian_row(&st.measurements[mi], &self.positions[k], |entries, var| {
                let o = reused(&mut plan.own_rows, n);
                o.clear();
                let f = reused(&mut plan.for_rows, n);
                f.clear();
                for &(uav, d, v) in entries {
                    if let Some(s) = own.iter().position(|&x| x == uav) {
                        o.push((6 * s + d, v));
                    } else {
                        let g = st.host_filter[uav];
                        let s = orders[g].iter().position(|&x| x == uav).unwrap_or(0);
                        f.push((g, 6 * s + d, v));
                    }
                }
                plan.vars.push(var);
                n += 1;
            });
        }
        plan.own_rows.truncate(n);
        plan.for_rows.truncate(n);
        // The terms of N = H_for P_for H_for^T, in the order of the plain double loop over
        // the rows' entries (the coefficient va * vb is the product that loop forms first).
        let m = plan.vars.len();
        for q in 0..m {
            for t in q..m {
                for &(g, a, va) in &plan.for_rows[q] {
                    for &(h, b, vb) in &plan.for_rows[t] {
                        if g == h {
                            let at = a * 6 * orders[g].len() + b;
                            plan.noise_terms.push((q * m + t, g, at, va * vb));
                        }
                    }
                }
            }
        }
        plan.foreign.clear();
        plan.foreign
            .extend(plan.noise_terms.iter().map(|&(_, g, _, _)| g));
        plan.foreign.sort_unstable();
        plan.foreign.dedup();
        // Each term's filter, as its place in `foreign` (which holds every one of them).
        for term in plan.noise_terms.iter_mut() {
            term.1 = plan.foreign.binary_search(&term.1).unwrap_or(0);
        }
    }
}

/// One filter's interaction measurements at one epoch: per scalar row, the entries on its own
/// states (state index, value) and on foreign states (filter, state index, value).
#[derive(Default)]
struct InteractionPlan {
    fi: usize,
    dim: usize,
    own_rows: Vec<Vec<(usize, f64)>>,
    for_rows: Vec<Vec<(usize, usize, f64)>>,
    vars: Vec<f64>,
    /// The terms of N's upper triangle: (entry q * m + t, foreign filter as its index in
    /// `foreign`, entry of its posterior, coefficient), each entry's terms in the order of its
    /// sum.
    noise_terms: Vec<(usize, usize, usize, f64)>,
    /// The foreign filters the terms read, ascending.
    foreign: Vec<usize>,
}

/// Buffers reused across epochs by [`InteractionPlan::update`].
#[derive(Default)]
struct Scratch {
    pht: Vec<f64>,
    noise: Vec<f64>,
    s_mat: Vec<f64>,
    chol: Vec<f64>,
    kt: Vec<f64>,
    aht: Vec<f64>,
    kn: Vec<f64>,
    out: Vec<f64>,
    acc: Vec<f64>,
    /// The distinct columns of the own rows, A at those columns (one column of length dim
    /// each), and one row's entries as (offset in `a_cols`, value).
    cols: Vec<usize>,
    a_cols: Vec<f64>,
    at: Vec<(usize, f64)>,
    /// Per row i, the sums of A and of (KN - A H^T)^T K^T on its block's six columns.
    blocks: Vec<([f64; 6], [f64; 6])>,
}

/// The neutral element `Iterator::sum` starts an f64 sum from (negative zero, so that a sum of
/// negative zeros stays one); the row-wise sums start there too and give the same bits.
pub(super) const SUM_START: f64 = -0.0;

/// `acc[j] = sum_q coefficient(q) * rows[q * dim + j]`, each sum taken over `q = 0..m` in
/// order (the same bits as `(0..m).map(..).sum()` per entry), a row at a time.
#[inline(always)]
fn products_along_row(
    rows: &[f64],
    dim: usize,
    m: usize,
    coefficient: impl Fn(usize) -> f64,
    acc: &mut Vec<f64>,
) {
    acc.clear();
    acc.resize(dim, SUM_START);
    for (q, row) in rows.chunks_exact(dim).take(m).enumerate() {
        let a = coefficient(q);
        for (s, &b) in acc.iter_mut().zip(row) {
            *s += a * b;
        }
    }
}

impl InteractionPlan {
    /// P_f^+ (docs/spec.md §4 step 3) at window offset `offset` into `scratch.out` (only its
    /// members' 6 x 6 diagonal blocks, the rest zero; P itself when no row applies): the short form
    /// `P - P H^T S^-1 H P` when S is well conditioned, else the Joseph form
    /// `(I - K H) P (I - K H)^T + K N K^T` with `K = P H^T S^-1`, `N = H_for P_for H_for^T + R`,
    /// equal to it but first-order insensitive to errors in K: S is ill-conditioned when two
    /// bearings share a line of sight to a poorly known UAV, and the short form then loses
    /// about seven digits.
    ///
    /// The products run along rows (vectorisable) but add every sum's terms in the order of
    /// the plain formula, so the results are the same bits as a loop over single entries.
    #[inline(always)]
    fn update(&self, runs: &[Arc<LocalRun>], offset: usize, w: &mut Scratch) {
        let dim = self.dim;
        let pl = runs[self.fi].at(offset);
        let m = self.vars.len();
        w.out.clear();
        if m == 0 {
            w.out.extend_from_slice(pl);
            return;
        }
        // PH^T (m columns of length dim); P is symmetric, so column c is row c.
        w.pht.clear();
        w.pht.resize(m * dim, SUM_START);
        for (row, out) in self.own_rows.iter().zip(w.pht.chunks_exact_mut(dim)) {
            for &(c, v) in row {
                for (o, &x) in out.iter_mut().zip(&pl[c * dim..(c + 1) * dim]) {
                    *o += x * v;
                }
            }
        }
        // N = H_for P_for H_for^T + R, with each foreign filter's posterior looked up once.
        let posteriors: Vec<&[f64]> = self.foreign.iter().map(|&g| runs[g].at(offset)).collect();
        w.noise.clear();
        w.noise.resize(m * m, 0.0);
        for &(entry, g, at, coefficient) in &self.noise_terms {
            w.noise[entry] += coefficient * posteriors[g][at];
        }
        for q in 0..m {
            for t in q + 1..m {
                w.noise[t * m + q] = w.noise[q * m + t];
            }
            w.noise[q * m + q] += self.vars[q];
        }
        // S = N + H P H^T: the lower triangle and diagonal (what the Cholesky reads) first,
        // the upper triangle only for the pseudo-inverse.
        w.s_mat.clear();
        w.s_mat.extend_from_slice(&w.noise);
        self.add_hph(dim, m, w, |q, t| t <= q);
        // S = L L^T, then Y = L^-1 (PH^T)^T.
        if !lower_is_finite(&w.s_mat, m) {
            // S is not a number: a NaN covariance, which fails every requirement.
            w.out.resize(dim * dim, f64::NAN);
            return;
        }
        if let Some(pivot_spread) = cholesky(&w.s_mat, m, &mut w.chol) {
            w.kt.clear();
            w.kt.extend_from_slice(&w.pht);
            forward_substitute(&w.chol, m, &mut w.kt, dim);
            // How many times the prior along each measured direction exceeds its noise: the
            // short form loses the posterior along it as the scalar local update does
            // (JOSEPH_SCALAR_SPREAD).
            let own_spread = (0..m).fold(0.0f64, |x, q| {
                let n = w.noise[q * m + q];
                worst(x, (w.s_mat[q * m + q] - n) / n)
            });
            if pivot_spread < JOSEPH_PIVOT_SPREAD && own_spread <= JOSEPH_SCALAR_SPREAD {
                // S is well conditioned and no direction is measured far below its prior: the
                // short form P - Y^T Y is accurate to rounding. Only the members' 6 x 6
                // diagonal blocks are used (their window maxima), so only they are formed.
                // Each entry's sum over q runs in order from SUM_START (the bits of the plain
                // `(0..m).map(..).sum()`), a block's 21 sums side by side.
                w.out.resize(dim * dim, 0.0);
                for block in (0..dim).step_by(6) {
                    let mut acc = [[SUM_START; 6]; 6];
                    for row in w.kt.chunks_exact(dim).take(m) {
                        let y = &row[block..block + 6];
                        for i in 0..6 {
                            for j in i..6 {
                                acc[i][j] += y[i] * y[j];
                            }
                        }
                    }
                    for (i, sums) in acc.iter().enumerate() {
                        for (j, &x) in sums.iter().enumerate().skip(i) {
                            let (r, c) = (block + i, block + j);
                            let v = pl[r * dim + c] - x;
                            w.out[r * dim + c] = v;
                            w.out[c * dim + r] = v;
                        }
                    }
                }
                return;
            }
            // K^T = L^-T Y = S^-1 (PH^T)^T: row q = gain column q.
            back_substitute(&w.chol, m, &mut w.kt, dim);
        } else {
            // S is not positive definite through rounding (rows nearly dependent, beside a
            // prior far above their noise): K^T = S^+ (PH^T)^T with the pseudo-inverse, as the
            // reference does; the Joseph form below keeps the posterior positive semi-definite
            // for any gain.
            self.add_hph(dim, m, w, |q, t| t > q);
            if w.s_mat.iter().any(|x| !x.is_finite()) {
                w.out.resize(dim * dim, f64::NAN);
                return;
            }
            pseudo_solve(&w.s_mat, m, &w.pht, dim, &mut w.kt);
        }
        joseph_blocks(pl, dim, m, &self.own_rows, w);
    }

    /// Adds (H P H^T)_qt = h_q . (P h_t) to the entries (q, t) of `w.s_mat` that `which` picks.
    #[inline(always)]
    fn add_hph(&self, dim: usize, m: usize, w: &mut Scratch, which: impl Fn(usize, usize) -> bool) {
        for q in 0..m {
            for t in (0..m).filter(|&t| which(q, t)) {
                w.s_mat[q * m + t] += self.own_rows[q]
                    .iter()
                    .map(|&(c, v)| w.pht[t * dim + c] * v)
                    .sum::<f64>();
            }
        }
    }
}

/// Whether the lower triangle and diagonal of the m x m `s` are finite.
#[inline(always)]
fn lower_is_finite(s: &[f64], m: usize) -> bool {
    (0..m).all(|q| s[q * m..q * m + q + 1].iter().all(|x| x.is_finite()))
}

/// The Joseph form's P+ = A - (A H^T) K^T + K N K^T with A = P - K (PH^T)^T, on the members'
/// 6 x 6 diagonal blocks only (the rest of `w.out` zero): P is `pl`, and `w` holds PH^T, K^T
/// and N (m rows each). A H^T reads A in the own rows' columns only, so A is formed there and
/// on the blocks. Every entry formed adds its terms in the order of the whole row-by-row
/// products, so it has their bits.
#[inline(always)]
fn joseph_blocks(
    pl: &[f64],
    dim: usize,
    m: usize,
    own_rows: &[Vec<(usize, f64)>],
    w: &mut Scratch,
) {
    // A's column c for every row i at once: A_ic = P_ic - sum_q K^T_qi (PH^T)_qc.
    w.cols.clear();
    for &(c, _) in own_rows.iter().flatten() {
        if !w.cols.contains(&c) {
            w.cols.push(c);
        }
    }
    w.a_cols.clear();
    for &c in &w.cols {
        products_along_row(&w.kt, dim, m, |q| w.pht[q * dim + c], &mut w.acc);
        w.a_cols
            .extend((0..dim).map(|i| pl[i * dim + c] - w.acc[i]));
    }
    // A H^T (m rows of length dim), each entry's terms in the order of its row.
    w.aht.clear();
    for row in own_rows {
        w.at.clear();
        w.at.extend(row.iter().map(|&(c, v)| {
            // Every column of a row is in `cols`, built from these rows.
            let k = w.cols.iter().position(|&x| x == c).unwrap_or(0);
            (k * dim, v)
        }));
        for i in 0..dim {
            w.aht
                .push(w.at.iter().map(|&(k, v)| w.a_cols[k + i] * v).sum());
        }
    }
    // KN (m rows of length dim): row t is sum_q N_qt K^T row q.
    w.kn.clear();
    w.kn.resize(m * dim, SUM_START);
    for (t, out) in w.kn.chunks_exact_mut(dim).enumerate() {
        for (q, kt) in w.kt.chunks_exact(dim).enumerate() {
            let n = w.noise[q * m + t];
            for (o, &k) in out.iter_mut().zip(kt) {
                *o += k * n;
            }
        }
    }
    // The blocks of P+: row i's six entries in its block, summed over q in order (rows
    // side by side, so the sums do not wait on each other), then made symmetric.
    w.blocks.clear();
    w.blocks.resize(dim, ([SUM_START; 6], [SUM_START; 6]));
    for q in 0..m {
        let (kt, pht) = (
            &w.kt[q * dim..(q + 1) * dim],
            &w.pht[q * dim..(q + 1) * dim],
        );
        let (kn, aht) = (
            &w.kn[q * dim..(q + 1) * dim],
            &w.aht[q * dim..(q + 1) * dim],
        );
        for (i, (a, x)) in w.blocks.iter_mut().enumerate() {
            let block = i - i % 6;
            let (k, c) = (kt[i], kn[i] - aht[i]);
            let (pb, kb) = (&pht[block..block + 6], &kt[block..block + 6]);
            for jj in 0..6 {
                a[jj] += k * pb[jj];
                x[jj] += c * kb[jj];
            }
        }
    }
    w.out.clear();
    w.out.resize(dim * dim, 0.0);
    for (i, (a, x)) in w.blocks.iter().enumerate() {
        let block = i - i % 6;
        for jj in 0..6 {
            w.out[i * dim + block + jj] = (pl[i * dim + block + jj] - a[jj]) + x[jj];
        }
    }
    for block in (0..dim).step_by(6) {
        let cols = block..block + 6;
        for i in cols.clone() {
            for j in i + 1..cols.end {
                let v = 0.5 * (w.out[i * dim + j] + w.out[j * dim + i]);
                w.out[i * dim + j] = v;
                w.out[j * dim + i] = v;
            }
        }
    }
}

/// X = S^+ B for a symmetric m x m S (row-major) and B given as m rows of length `width`, with
/// the pseudo-inverse of [`crate::eval::pseudo_inverse`].
#[inline(always)]
fn pseudo_solve(s: &[f64], m: usize, b: &[f64], width: usize, x: &mut Vec<f64>) {
    let inv = crate::eval::pseudo_inverse(&nalgebra::DMatrix::from_row_slice(m, m, s));
    x.clear();
    x.resize(m * width, 0.0);
    for q in 0..m {
        for t in 0..m {
            let f = inv[(q, t)];
            if f != 0.0 {
                for (xi, bi) in x[q * width..(q + 1) * width]
                    .iter_mut()
                    .zip(&b[t * width..(t + 1) * width])
                {
                    *xi += f * bi;
                }
            }
        }
    }
}

/// The Cholesky factor L (row-major, lower) of a symmetric positive definite S (m x m,
/// row-major). Returns the squared spread of its pivots (max L_ii / min L_ii)^2, a cheap lower
/// estimate of S's condition number, or `None` when S is not positive definite.
///
/// Column by column: L_jj from row j, then L_ij = (S_ij - sum_k<j L_ik L_jk) / L_jj for the
/// rows below, four rows at a time (four independent sums, each in the order k = 0..j, so the
/// same bits as the row-by-row recurrence).
#[inline(always)]
pub(super) fn cholesky(s: &[f64], m: usize, l: &mut Vec<f64>) -> Option<f64> {
    l.clear();
    l.resize(m * m, 0.0);
    for j in 0..m {
        let mut v = s[j * m + j];
        for k in 0..j {
            v -= l[j * m + k] * l[j * m + k];
        }
        if v.is_nan() || v <= 0.0 || v.is_infinite() {
            return None;
        }
        let d = v.sqrt();
        l[j * m + j] = d;
        let mut i = j + 1;
        while i + 4 <= m {
            let mut v = [0, 1, 2, 3].map(|t| s[(i + t) * m + j]);
            for k in 0..j {
                let b = l[j * m + k];
                for (t, x) in v.iter_mut().enumerate() {
                    *x -= l[(i + t) * m + k] * b;
                }
            }
            for (t, x) in v.iter().enumerate() {
                l[(i + t) * m + j] = x / d;
            }
            i += 4;
        }
        for i in i..m {
            let mut v = s[i * m + j];
            for k in 0..j {
                v -= l[i * m + k] * l[j * m + k];
            }
            l[i * m + j] = v / d;
        }
    }
    let (lo, hi) = (0..m).fold((f64::INFINITY, 0.0f64), |(lo, hi), i| {
        (lo.min(l[i * m + i]), hi.max(l[i * m + i]))
    });
    Some((hi / lo).powi(2))
}

/// X <- L^-1 X for the Cholesky factor L (m x m) and X given as m rows of length `width`.
#[inline(always)]
pub(super) fn forward_substitute(l: &[f64], m: usize, x: &mut [f64], width: usize) {
    for i in 0..m {
        for k in 0..i {
            let f = l[i * m + k];
            if f != 0.0 {
                let (done, rest) = x.split_at_mut(i * width);
                for (xi, xk) in rest[..width]
                    .iter_mut()
                    .zip(&done[k * width..(k + 1) * width])
                {
                    *xi -= f * xk;
                }
            }
        }
        let d = l[i * m + i];
        for xi in &mut x[i * width..(i + 1) * width] {
            *xi /= d;
        }
    }
}

/// X <- L^-T X (see [`forward_substitute`]).
#[inline(always)]
fn back_substitute(l: &[f64], m: usize, x: &mut [f64], width: usize) {
    for i in (0..m).rev() {
        for k in i + 1..m {
            let f = l[k * m + i];
            if f != 0.0 {
                let (head, tail) = x.split_at_mut(k * width);
                for (xi, xk) in head[i * width..(i + 1) * width]
                    .iter_mut()
                    .zip(&tail[..width])
                {
                    *xi -= f * xk;
                }
            }
        }
        let d = l[i * m + i];
        for xi in &mut x[i * width..(i + 1) * width] {
            *xi /= d;
        }
    }
}

/// The running maxima of one UAV's ratio and variances over the settle window.
///
/// Loewner ratios are eigenvalues; most epochs are skipped exactly: with M_j the whitened block
/// of the last epoch computed exactly, lambda_max(M) <= lambda_max(M_j) + g(M - M_j) (Weyl), where
/// g is the Gershgorin bound of the difference. An epoch whose bound is not above the maximum so
/// far cannot change it.
#[derive(Debug, Clone)]
struct WindowMax {
    criterion: Criterion,
    inv_sqrt: [f64; 6],
    inv_req: [f64; 6],
    ratio: f64,
    variance: [f64; 6],
    anchor: Option<([f64; 36], f64)>,
}

impl WindowMax {
    fn new(b: &Baseline) -> Self {
        Self {
            criterion: b.criterion,
            inv_sqrt: b.requirement.map(|r| 1.0 / r.sqrt()),
            inv_req: b.requirement.map(|r| 1.0 / r),
            ratio: f64::NEG_INFINITY,
            variance: [f64::NEG_INFINITY; 6],
            anchor: None,
        }
    }

    /// Whether the maximum so far fails the requirement (or is not a number).
    fn fails(&self) -> bool {
        self.ratio.is_nan() || self.ratio > 1.0
    }

    /// Whether the maximum so far and `1 + slack` times it give the same pass or fail.
    fn decided_within(&self, slack: f64) -> bool {
        self.ratio.is_finite() && (self.ratio > 1.0 || self.ratio * (1.0 + slack) <= 1.0)
    }

    /// Adds the block of member `slot` of a dim x dim covariance.
    #[inline(always)]
    fn add(&mut self, p: &[f64], dim: usize, slot: usize) {
        let base = 6 * slot;
        for d in 0..6 {
            self.variance[d] = worst(self.variance[d], p[(base + d) * dim + base + d]);
        }
        if self.criterion == Criterion::Diagonal {
            for d in 0..6 {
                let v = checked_variance(p[(base + d) * dim + base + d]);
                self.ratio = worst(self.ratio, v * self.inv_req[d]);
            }
            return;
        }
        let mut m = [0.0; 36];
        for r in 0..6 {
            for c in 0..6 {
                m[6 * r + c] = p[(base + r) * dim + base + c] * self.inv_sqrt[r] * self.inv_sqrt[c];
            }
        }
        if m.iter().any(|x| !x.is_finite()) || (0..6).any(|d| m[7 * d] < 0.0) {
            // NaN, infinite or a negative variance: no bound holds; the ratio becomes NaN or
            // +inf for good.
            self.ratio = worst(self.ratio, loewner_ratio(&Matrix6::from_row_slice(&m)));
            self.anchor = None;
            return;
        }
        if let Some((anchor, lambda)) = &self.anchor {
            let mut g = f64::NEG_INFINITY;
            for r in 0..6 {
                let mut row = m[6 * r + r] - anchor[6 * r + r];
                for c in 0..6 {
                    if c != r {
                        row += (m[6 * r + c] - anchor[6 * r + c]).abs();
                    }
                }
                g = g.max(row);
            }
            if lambda + g <= self.ratio {
                return;
            }
        }
        let lambda = loewner_ratio(&Matrix6::from_row_slice(&m));
        self.ratio = worst(self.ratio, lambda);
        self.anchor = Some((m, lambda));
    }
}

/// What a filter's local recursion depends on: its members and its local measurements with
/// their levels.
fn local_key(st: &BaselineStructure, fi: usize) -> Vec<u64> {
    let f = &st.filters[fi];
    let mut key = Vec::with_capacity(1 + 2 * f.local.len());
    key.push(f.mask);
    for &k in &f.local {
        let m = &st.measurements[k];
        key.extend([kind_code(m.kind), u64::from(m.level)]);
    }
    key
}

/// Filter `fi`'s local measurements as the failure memo compares them, sorted.
fn fitted_measurements(st: &BaselineStructure, fi: usize) -> Vec<Fitted> {
    let mut list: Vec<Fitted> = st.filters[fi]
        .local
        .iter()
        .map(|&k| {
            let m = &st.measurements[k];
            (kind_code(m.kind), u64::from(m.level))
        })
        .collect();
    list.sort_unstable();
    list
}

fn kind_code(kind: MeasurementKind) -> u64 {
    match kind {
        MeasurementKind::Gnss { uav } => uav as u64,
        MeasurementKind::Range { a, b } => (1 << 32) | ((a as u64) << 16) | b as u64,
        MeasurementKind::Bearing { observer, target } => {
            (2 << 32) | ((observer as u64) << 16) | target as u64
        }
    }
}

/// Element `n` of `buffer` (a new default one when `n` is its length), for rewriting it in
/// place: its allocations are reused from epoch to epoch.
#[inline(always)]
fn reused<T: Default>(buffer: &mut Vec<T>, n: usize) -> &mut T {
    if n == buffer.len() {
        buffer.push(T::default());
    }
    &mut buffer[n]
}

/// P <- F P F^T + Q on the upper triangle of the symmetric P, with F and Q acting on each
/// 3-state axis block: every 3x3 block B_IJ (I <= J) becomes F B_IJ F^T (+ Q when I = J).
/// Off the diagonal, T = F B runs along the block row's three rows (contiguous) and then
/// T F^T along each row; every entry sees the same operations as in a block-by-block product.
#[inline(always)]
fn propagate_upper(p: &mut [f64], dim: usize, f: &[[f64; 3]; 3], q: &[[f64; 3]; 3]) {
    let (a, b, c) = (f[0][1], f[0][2], f[1][2]);
    for bi in 0..dim / 3 {
        let i0 = 3 * bi;
        // The diagonal block, its lower part read from the upper one.
        let mut blk = [[0.0; 3]; 3];
        for (r, row) in blk.iter_mut().enumerate() {
            for (cc, x) in row.iter_mut().enumerate() {
                let (i, j) = (i0 + r.min(cc), i0 + r.max(cc));
                *x = p[i * dim + j];
            }
        }
        let [r0, r1, r2] = &mut blk;
        for ((x0, x1), x2) in r0.iter_mut().zip(r1.iter_mut()).zip(r2.iter()) {
            *x0 += a * *x1 + b * x2;
            *x1 += c * x2;
        }
        for row in &mut blk {
            row[0] += a * row[1] + b * row[2];
            row[1] += c * row[2];
        }
        for (r, row) in blk.iter().enumerate() {
            for (cc, x) in row.iter().enumerate().skip(r) {
                p[(i0 + r) * dim + i0 + cc] = x + q[r][cc];
            }
        }
        // The blocks right of it: T = F B, then T F^T.
        let from = i0 + 3;
        if from >= dim {
            continue;
        }
        let (upper, lower) = p.split_at_mut((i0 + 1) * dim);
        let (row1, row2) = lower.split_at_mut(dim);
        let x0s = &mut upper[i0 * dim + from..];
        for ((x0, x1), x2) in x0s.iter_mut().zip(&mut row1[from..]).zip(&row2[from..dim]) {
            *x0 += a * *x1 + b * x2;
            *x1 += c * x2;
        }
        for i in i0..i0 + 3 {
            for t in p[i * dim + from..(i + 1) * dim].chunks_exact_mut(3) {
                t[0] += a * t[1] + b * t[2];
                t[1] += c * t[2];
            }
        }
    }
}

/// Fuses a filter's local rows into P (upper triangle): the compressed rows `packed` when they
/// exist and may be used at this prior, else the rows one by one.
#[inline(always)]
fn fuse_local(
    p: &mut [f64],
    dim: usize,
    rows: &[Row],
    packed: Option<&[Row]>,
    l1_scale: f64,
    w: &mut LocalScratch,
) {
    // The compressed rows mix the states of every member; they are used only while the prior
    // along every measured direction stays within COMPRESS_PRIOR_SPREAD of the measurement
    // variance (docs/model.md, "Precision"). h^T P h <= |h|_1^2 max_i P_ii settles it in
    // O(dim) at most epochs.
    let fused = match packed {
        Some(c)
            if l1_scale * max_diagonal(p, dim) <= COMPRESS_PRIOR_SPREAD
                || prior_spread(p, dim, rows) <= COMPRESS_PRIOR_SPREAD =>
        {
            c
        }
        _ => rows,
    };
    if fused.len() >= BATCH_MIN_ROWS
        && dim >= BATCH_MIN_DIM
        && batch_update_upper(p, dim, fused, &mut w.batch)
    {
        return;
    }
    for (h, var) in fused {
        scalar_update_upper(p, dim, h, *var, &mut w.ph);
    }
}

/// Buffers of [`fuse_local`], reused across epochs.
#[derive(Debug, Default)]
struct LocalScratch {
    /// P h of one scalar row.
    ph: Vec<f64>,
    batch: BatchScratch,
}

impl LocalScratch {
    /// Buffers for a filter of `dim` states; `avx2` only when the CPU has AVX2.
    fn new(dim: usize, avx2: bool) -> Self {
        Self {
            ph: vec![0.0; dim],
            batch: BatchScratch::new(avx2),
        }
    }
}

/// Whether the time-invariant recursion `step` (one epoch: propagation and local update, on
/// the upper triangle) is proven to keep every posterior after `p` (mirrored) below
/// `(1 + BOUND_SLACK)` times the largest of the next [`BOUND_EPOCHS`] ones, in the Loewner
/// order (docs/model.md, "How the evaluator is made fast", point 11).
///
/// The map R = `step` is monotone (P <= P' gives R(P) <= R(P')) and sub-homogeneous
/// (R(a P) <= a R(P) for a >= 1: a Q >= Q, and the update's information is not scaled). With
/// X = (1 + BOUND_SLACK) P and j = BOUND_EPOCHS, when X - R^j(X) is positive definite (checked
/// with a rounding margin), induction gives P_(k + m j + i) <= R^i(X) <= (1 + BOUND_SLACK)
/// P_(k + i) for every m >= 0 and i < j.
#[inline(always)]
fn tail_is_bounded(
    p: &[f64],
    dim: usize,
    step: impl Fn(&mut [f64], &mut LocalScratch),
    w: &mut LocalScratch,
) -> bool {
    let diagonal: Vec<f64> = (0..dim).map(|i| p[i * dim + i]).collect();
    if diagonal.iter().any(|d| !(d.is_finite() && *d > 0.0)) || p.iter().any(|x| !x.is_finite()) {
        return false;
    }
    let x: Vec<f64> = p.iter().map(|v| v * (1.0 + BOUND_SLACK)).collect();
    let mut next = x.clone();
    for _ in 0..BOUND_EPOCHS {
        step(&mut next, w);
    }
    // E = X - R^j(X), scaled by the diagonal of P, less the rounding margin, on both triangles.
    let scale: Vec<f64> = diagonal.iter().map(|d| 1.0 / d.sqrt()).collect();
    let mut e = vec![0.0; dim * dim];
    for i in 0..dim {
        for j in i..dim {
            let v = (x[i * dim + j] - next[i * dim + j]) * scale[i] * scale[j];
            e[i * dim + j] = v;
            e[j * dim + i] = v;
        }
    }
    for i in 0..dim {
        e[i * dim + i] -= BOUND_MARGIN;
    }
    let mut factor = Vec::new();
    cholesky(&e, dim, &mut factor).is_some()
}

/// Fuses one scalar measurement row h (sparse) with noise `var`: P <- P - P h h^T P / s,
/// reading and writing only the upper triangle of the symmetric P (see [`mirror_upper`]).
#[inline(always)]
fn scalar_update_upper(p: &mut [f64], dim: usize, h: &[(usize, f64)], var: f64, ph: &mut [f64]) {
    if h.is_empty() {
        return;
    }
    gather_upper(p, dim, h, ph);
    let hph: f64 = h.iter().map(|&(c, v)| ph[c] * v).sum();
    let s = hph + var;
    if s <= 0.0 || !s.is_finite() {
        return;
    }
    if hph > JOSEPH_SCALAR_SPREAD * var {
        joseph_scalar_upper(p, dim, h, var, ph, s);
        return;
    }
    for r in 0..dim {
        let pr = ph[r] / s;
        if pr == 0.0 {
            continue;
        }
        let row = &mut p[r * dim + r..(r + 1) * dim];
        for (x, &pc) in row.iter_mut().zip(&ph[r..]) {
            *x -= pr * pc;
        }
    }
}

/// ph = P h for the symmetric P stored in its upper triangle: column c read as rows r < c
/// from column c, rows r >= c from row c. Each entry of ph adds its terms in the order of h,
/// the same bits as a loop over h's entries one at a time.
#[inline(always)]
fn gather_upper(p: &[f64], dim: usize, h: &[(usize, f64)], ph: &mut [f64]) {
    // The entries go in groups of four: above the group's smallest column, the four terms of
    // a row are added in one pass over the rows, reading each row once.
    ph.fill(0.0);
    for group in h.chunks(4) {
        let from = match *group {
            [(c0, v0), (c1, v1), (c2, v2), (c3, v3)] => {
                let top = c0.min(c1).min(c2).min(c3);
                for (out, row) in ph[..top].iter_mut().zip(p.chunks_exact(dim)) {
                    *out = *out + row[c0] * v0 + row[c1] * v1 + row[c2] * v2 + row[c3] * v3;
                }
                top
            }
            _ => 0,
        };
        for &(c, v) in group {
            for (r, out) in ph.iter_mut().enumerate().take(c).skip(from) {
                *out += p[r * dim + c] * v;
            }
            for (out, x) in ph[c..].iter_mut().zip(&p[c * dim + c..(c + 1) * dim]) {
                *out += x * v;
            }
        }
    }
}

/// The scalar update of [`scalar_update_upper`] in the Joseph form
/// `(I - k h^T) P (I - k h^T)^T + var k k^T`, k = P h / s, on the upper triangle; `ph` holds P h.
/// Used when the prior variance along h exceeds `var` by more than [`JOSEPH_SCALAR_SPREAD`]: the
/// short form `P - P h h^T P / s` then computes the posterior variance along h, about `var`, as
/// the difference of two numbers near h^T P h, and loses it (to 0 or a negative number) when the
/// spread approaches 1 / epsilon. Here the rounding errors of `B = P - P h k^T` along h are
/// removed again by the second factor (first-order insensitivity), and `var k k^T` carries the
/// posterior along h.
#[inline(always)]
fn joseph_scalar_upper(
    p: &mut [f64],
    dim: usize,
    h: &[(usize, f64)],
    var: f64,
    ph: &[f64],
    s: f64,
) {
    let k: Vec<f64> = ph.iter().map(|x| x / s).collect();
    // c = h^T B, B_cj = P_cj - ph_c k_j, with P_cj read from the upper triangle.
    let upper = |p: &[f64], i: usize, j: usize| {
        if i <= j {
            p[i * dim + j]
        } else {
            p[j * dim + i]
        }
    };
    let c: Vec<f64> = (0..dim)
        .map(|j| {
            h.iter()
                .map(|&(r, v)| v * (upper(p, r, j) - ph[r] * k[j]))
                .sum()
        })
        .collect();
    for i in 0..dim {
        for j in i..dim {
            let b = p[i * dim + j] - ph[i] * k[j];
            p[i * dim + j] = b - k[i] * c[j] + var * k[i] * k[j];
        }
    }
}

/// One scalar measurement row: sparse Jacobian entries (filter state index, value) and the
/// noise variance.
pub(super) type Row = (Vec<(usize, f64)>, f64);

/// The largest diagonal entry of P (NaN when one is NaN).
#[inline(always)]
fn max_diagonal(p: &[f64], dim: usize) -> f64 {
    (0..dim).fold(0.0f64, |m, i| worst(m, p[i * dim + i]))
}

/// The largest h^T P h / var over `rows` (P symmetric, read from its upper triangle): how many
/// times the prior along a measured direction exceeds the measurement's variance.
#[inline(always)]
fn prior_spread(p: &[f64], dim: usize, rows: &[Row]) -> f64 {
    rows.iter().fold(0.0f64, |m, (h, var)| {
        let mut x = 0.0;
        for &(a, va) in h {
            for &(b, vb) in h {
                x += va * vb * p[a.min(b) * dim + a.max(b)];
            }
        }
        worst(m, x / var)
    })
}

/// At most 2 n rows equivalent to `rows`, into `out`, when there are more (else false): the local
/// update depends on the rows only through the information J = H^T R^-1 H, which lives on the
/// 2 n position states of the n members. The columns l_i of J's pivoted Cholesky factor
/// (J = sum of l_i l_i^T), as rows l_i^T of unit variance, carry the same information; the
/// factorization stops where the largest remaining pivot is at most [`COMPRESS_PIVOT_FLOOR`]
/// times J's largest diagonal entry (what is left there is rounding, not information).
///
/// The factor's rounding error is about epsilon times J's largest entries, so rows are
/// compressed only when their information scales |h|^2 / var lie within
/// [`COMPRESS_SCALE_SPREAD`] of each other; otherwise they are kept and fused one by one
/// (a UWB variance of 1e-15 beside a GNSS one of 1 m^2 would lose the GNSS information).
#[inline(always)]
fn compress_rows(rows: &[Row], members: usize, out: &mut Vec<Row>) -> bool {
    let npos = 2 * members;
    if rows.len() <= npos {
        return false;
    }
    let (lo, hi) = rows
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), (h, var)| {
            let scale = h.iter().map(|&(_, v)| v * v).sum::<f64>() / var;
            (lo.min(scale), hi.max(scale))
        });
    if hi.is_nan() || hi > COMPRESS_SCALE_SPREAD * lo {
        return false;
    }
    // Position state of filter state index s: 6 u + 0 -> 2 u, 6 u + 3 -> 2 u + 1.
    let slot = |state: usize| 2 * (state / 6) + usize::from(state % 6 == 3);
    let mut j = vec![0.0f64; npos * npos];
    for (h, var) in rows.iter() {
        for &(a, va) in h {
            for &(b, vb) in h {
                j[slot(a) * npos + slot(b)] += va * vb / var;
            }
        }
    }
    let state = |i: usize| 6 * (i / 2) + 3 * (i % 2);
    if j.iter().any(|x| !x.is_finite()) {
        return false;
    }
    let floor = COMPRESS_PIVOT_FLOOR * (0..npos).fold(0.0f64, |m, i| m.max(j[i * npos + i]));
    let mut open: Vec<usize> = (0..npos).collect();
    let mut column = vec![0.0f64; npos];
    let mut n = 0;
    while let Some((at, &q)) = open
        .iter()
        .enumerate()
        .max_by(|x, y| j[x.1 * npos + x.1].total_cmp(&j[y.1 * npos + y.1]))
    {
        let pivot = j[q * npos + q];
        if pivot <= floor {
            break;
        }
        open.swap_remove(at);
        let root = pivot.sqrt();
        column[q] = root;
        for &i in &open {
            column[i] = j[i * npos + q] / root;
        }
        // The Schur complement of q on the open indices.
        for &a in &open {
            for &b in &open {
                j[a * npos + b] -= column[a] * column[b];
            }
        }
        let (h, var) = reused(out, n);
        h.clear();
        h.extend(
            std::iter::once(q)
                .chain(open.iter().copied())
                .filter(|&i| column[i] != 0.0)
                .map(|i| (state(i), column[i])),
        );
        h.sort_unstable_by_key(|&(s, _)| s);
        *var = 1.0;
        n += 1;
    }
    out.truncate(n);
    true
}

/// Copies the upper triangle of P onto the lower one.
#[inline(always)]
fn mirror_upper(p: &mut [f64], dim: usize) {
    for r in 1..dim {
        for c in 0..r {
            p[r * dim + c] = p[c * dim + r];
        }
    }
}

#[inline(always)]
fn at_fixed_point(p: &[f64], previous: &[f64]) -> bool {
    if p.iter().any(|x| !x.is_finite()) {
        return false;
    }
    let scale = p.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let change = p
        .iter()
        .zip(previous)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    change <= FIXED_POINT_TOLERANCE * scale
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)] // tests panic on a broken invariant

    use super::*;
    use crate::eval::dynamics::{process_noise, transition};

    /// One UAV's local recursion (6 states) with the given rows on its position states.
    fn step_with(rows: Vec<Row>) -> impl Fn(&mut [f64], &mut LocalScratch) {
        let (f3, q3) = (transition(0.1), process_noise(0.1, 0.01));
        move |p: &mut [f64], w: &mut LocalScratch| {
            propagate_upper(p, 6, &f3, &q3);
            fuse_local(p, 6, &rows, None, 0.0, w);
        }
    }

    /// The posterior after `k` epochs from 5 I, mirrored.
    fn after(step: &impl Fn(&mut [f64], &mut LocalScratch), k: usize) -> Vec<f64> {
        let mut p = vec![0.0; 36];
        for d in 0..6 {
            p[7 * d] = 5.0;
        }
        let mut w = LocalScratch::new(6, false);
        for _ in 0..k {
            step(&mut p, &mut w);
        }
        mirror_upper(&mut p, 6);
        p
    }

    fn smallest_eigenvalue(m: &[f64]) -> f64 {
        let m = nalgebra::DMatrix::from_row_slice(6, 6, m);
        m.symmetric_eigenvalues().min()
    }

    #[test]
    fn a_bounded_tail_stays_below_its_first_epochs_for_thousands_of_epochs() {
        // GNSS fixes of 0.5 m^2 on both axes: observable, P falls from 5 I towards its limit.
        let step = step_with(vec![(vec![(0, 1.0)], 0.5), (vec![(3, 1.0)], 0.5)]);
        let settle = 100;
        let first = after(&step, settle);
        assert!(tail_is_bounded(
            &first,
            6,
            &step,
            &mut LocalScratch::new(6, false)
        ));
        // The claim, checked by brute force: (1 + slack) P_(settle + i) - P_k >= 0 for every
        // later k, with i = (k - settle) mod BOUND_EPOCHS (to rounding).
        let window: Vec<Vec<f64>> = (0..BOUND_EPOCHS)
            .map(|i| after(&step, settle + i))
            .collect();
        let mut p = first.clone();
        let mut w = LocalScratch::new(6, false);
        for k in settle + 1..settle + 3000 {
            step(&mut p, &mut w);
            mirror_upper(&mut p, 6);
            let bound = &window[(k - settle) % BOUND_EPOCHS];
            let gap: Vec<f64> = bound
                .iter()
                .zip(&p)
                .map(|(b, x)| b * (1.0 + BOUND_SLACK) - x)
                .collect();
            assert!(smallest_eigenvalue(&gap) >= -1e-15, "epoch {k}");
        }
    }

    #[test]
    fn a_bound_decides_only_ratios_clear_of_the_requirement_by_its_slack() {
        let mut t = WindowMax::new(&Scenario::paper().baselines[0]);
        for (ratio, decided) in [
            (0.5, true),
            (1.0, false),
            (1.0 - 1e-11, false),
            (1.0 + 1e-12, true),
            (2.0, true),
            (f64::NAN, false),
            (f64::INFINITY, false),
        ] {
            t.ratio = ratio;
            assert_eq!(t.decided_within(1e-10), decided, "ratio {ratio}");
        }
    }

    #[test]
    fn a_growing_covariance_is_never_bounded() {
        // No fix at all: every variance grows without bound.
        let blind = step_with(Vec::new());
        assert!(!tail_is_bounded(
            &after(&blind, 100),
            6,
            &blind,
            &mut LocalScratch::new(6, false)
        ));
        // Fixes on x only: y drifts, however well x is known.
        let half = step_with(vec![(vec![(0, 1.0)], 0.5)]);
        assert!(!tail_is_bounded(
            &after(&half, 100),
            6,
            &half,
            &mut LocalScratch::new(6, false)
        ));
        // Not a number, or a variance at 0, proves nothing.
        let gnss = step_with(vec![(vec![(0, 1.0)], 0.5), (vec![(3, 1.0)], 0.5)]);
        let mut broken = after(&gnss, 100);
        broken[7] = f64::NAN;
        assert!(!tail_is_bounded(
            &broken,
            6,
            &gnss,
            &mut LocalScratch::new(6, false)
        ));
    }

    #[test]
    fn the_grouped_product_gives_the_bits_of_one_entry_at_a_time() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let dim = 18;
        for _ in 0..200 {
            // A random upper triangle (the lower one holds garbage that must not be read)
            // and a row of 1 to 9 entries in any order, columns possibly repeated.
            let p: Vec<f64> = (0..dim * dim)
                .map(|i| {
                    if i % dim >= i / dim {
                        rng.random_range(-3.0..3.0)
                    } else {
                        f64::NAN
                    }
                })
                .collect();
            let h: Vec<(usize, f64)> = (0..rng.random_range(1..10))
                .map(|_| (rng.random_range(0..dim), rng.random_range(-2.0..2.0)))
                .collect();
            let mut plain = vec![0.0; dim];
            for &(c, v) in &h {
                for (r, out) in plain.iter_mut().enumerate() {
                    *out += p[r.min(c) * dim + r.max(c)] * v;
                }
            }
            let mut grouped = vec![1.0; dim];
            gather_upper(&p, dim, &h, &mut grouped);
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&grouped), bits(&plain), "{h:?}");
        }
    }

    /// The row-by-row Cholesky recurrence, the plain formula.
    fn plain_cholesky(s: &[f64], m: usize) -> Option<Vec<f64>> {
        let mut l = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..=i {
                let mut v = s[i * m + j];
                for k in 0..j {
                    v -= l[i * m + k] * l[j * m + k];
                }
                if i == j {
                    if !(v > 0.0 && v.is_finite()) {
                        return None;
                    }
                    l[i * m + i] = v.sqrt();
                } else {
                    l[i * m + j] = v / l[j * m + j];
                }
            }
        }
        Some(l)
    }

    #[test]
    fn the_cholesky_factor_by_columns_has_the_bits_of_the_row_recurrence() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut factored = 0;
        for trial in 0..300 {
            let m = rng.random_range(1..14);
            // S = B B^T + shift I: positive definite for a positive shift, often not for a
            // negative one.
            let b: Vec<f64> = (0..m * m).map(|_| rng.random_range(-1.0..1.0)).collect();
            let shift = if trial % 3 == 0 { -0.5 } else { 1e-3 };
            let s: Vec<f64> = (0..m * m)
                .map(|x| {
                    let (i, j) = (x / m, x % m);
                    let dot: f64 = (0..m).map(|k| b[i * m + k] * b[j * m + k]).sum();
                    dot + if i == j { shift } else { 0.0 }
                })
                .collect();
            let mut l = Vec::new();
            let by_columns = cholesky(&s, m, &mut l);
            match plain_cholesky(&s, m) {
                Some(plain) => {
                    factored += 1;
                    assert!(by_columns.is_some(), "m = {m}");
                    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&l), bits(&plain), "m = {m}");
                }
                None => assert!(by_columns.is_none(), "m = {m}"),
            }
        }
        assert!((100..300).contains(&factored), "{factored}");
    }

    #[test]
    fn the_joseph_blocks_have_the_bits_of_the_whole_products() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let x = |rng: &mut rand_chacha::ChaCha8Rng| rng.random_range(-2.0..2.0);
        for _ in 0..50 {
            let dim = 6 * rng.random_range(1..5);
            let m = rng.random_range(1..7);
            let mut pl = vec![0.0; dim * dim];
            for i in 0..dim {
                for j in i..dim {
                    let v = x(&mut rng);
                    pl[i * dim + j] = v;
                    pl[j * dim + i] = v;
                }
            }
            let mut w = Scratch {
                pht: (0..m * dim).map(|_| x(&mut rng)).collect(),
                kt: (0..m * dim).map(|_| x(&mut rng)).collect(),
                noise: (0..m * m).map(|_| x(&mut rng)).collect(),
                ..Scratch::default()
            };
            let own_rows: Vec<Vec<(usize, f64)>> = (0..m)
                .map(|_| {
                    (0..rng.random_range(0..4))
                        .map(|_| (rng.random_range(0..dim), x(&mut rng)))
                        .collect()
                })
                .collect();
            // The whole products, entry by entry, each sum in the order q = 0..m.
            let sum = |f: &dyn Fn(usize) -> f64| (0..m).map(f).sum::<f64>();
            let (kt, pht, noise) = (&w.kt, &w.pht, &w.noise);
            let a: Vec<f64> = (0..dim * dim)
                .map(|e| {
                    let (i, j) = (e / dim, e % dim);
                    pl[e] - sum(&|q| kt[q * dim + i] * pht[q * dim + j])
                })
                .collect();
            let aht: Vec<f64> = (0..m * dim)
                .map(|e| {
                    let (q, i) = (e / dim, e % dim);
                    own_rows[q].iter().map(|&(c, v)| a[i * dim + c] * v).sum()
                })
                .collect();
            let kn: Vec<f64> = (0..m * dim)
                .map(|e| {
                    let (t, i) = (e / dim, e % dim);
                    sum(&|q| kt[q * dim + i] * noise[q * m + t])
                })
                .collect();
            let mut full: Vec<f64> = (0..dim * dim)
                .map(|e| {
                    let (i, j) = (e / dim, e % dim);
                    a[e] + sum(&|q| (kn[q * dim + i] - aht[q * dim + i]) * kt[q * dim + j])
                })
                .collect();
            for i in 0..dim {
                for j in i + 1..dim {
                    let v = 0.5 * (full[i * dim + j] + full[j * dim + i]);
                    full[i * dim + j] = v;
                    full[j * dim + i] = v;
                }
            }
            joseph_blocks(&pl, dim, m, &own_rows, &mut w);
            for i in 0..dim {
                for j in 0..dim {
                    let want = if i / 6 == j / 6 {
                        full[i * dim + j]
                    } else {
                        0.0
                    };
                    assert_eq!(w.out[i * dim + j].to_bits(), want.to_bits(), "{i} {j}");
                }
            }
        }
    }

    /// J = H^T R^-1 H of `rows` on the 2 n position slots, dense.
    fn information(rows: &[Row], members: usize) -> Vec<f64> {
        let npos = 2 * members;
        let slot = |state: usize| 2 * (state / 6) + usize::from(state % 6 == 3);
        let mut j = vec![0.0; npos * npos];
        for (h, var) in rows {
            for &(a, va) in h {
                for &(b, vb) in h {
                    j[slot(a) * npos + slot(b)] += va * vb / var;
                }
            }
        }
        j
    }

    #[test]
    fn compressed_rows_carry_the_information_of_the_originals() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for case in 0..200 {
            let members = 1 + case % 6;
            let npos = 2 * members;
            let count = npos + 1 + case % 7;
            let rows: Vec<Row> = (0..count)
                .map(|_| {
                    // One or two members' positions, as GNSS, UWB and bearing rows touch.
                    let touched: Vec<usize> = (0..members)
                        .filter(|_| rng.random_bool(0.5))
                        .take(2)
                        .collect();
                    let mut h: Vec<(usize, f64)> = Vec::new();
                    for u in touched {
                        h.push((6 * u, rng.random_range(-1.0..1.0)));
                        h.push((6 * u + 3, rng.random_range(-1.0..1.0)));
                    }
                    if h.is_empty() {
                        h.push((0, 1.0));
                    }
                    (h, rng.random_range(0.5..2.0))
                })
                .collect();
            let mut packed = Vec::new();
            assert!(compress_rows(&rows, members, &mut packed), "case {case}");
            assert!(packed.len() <= npos, "case {case}: {} rows", packed.len());
            assert!(packed.iter().all(|(h, var)| *var == 1.0
                && h.windows(2).all(|w| w[0].0 < w[1].0)
                && h.iter().all(|&(s, _)| s % 6 == 0 || s % 6 == 3)));
            let (want, got) = (information(&rows, members), information(&packed, members));
            let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for (w, g) in want.iter().zip(&got) {
                assert!((w - g).abs() <= 1e-13 * scale, "case {case}: {w} vs {g}");
            }
        }
    }

    #[test]
    fn rows_that_see_one_direction_compress_to_one_row() {
        // Five ranges along x between members 1 and 2: information sum(1/var) (e1 - e2)(e1 - e2)^T.
        let vars = [0.5, 1.0, 2.0, 4.0, 8.0];
        let rows: Vec<Row> = vars
            .iter()
            .map(|&v| (vec![(0, 1.0), (6, -1.0)], v))
            .collect();
        // Stale rows in the buffer are replaced.
        let mut packed = vec![(vec![(3, 7.0)], 2.0); 3];
        assert!(compress_rows(&rows, 2, &mut packed));
        let root = vars.iter().map(|v| 1.0 / v).sum::<f64>().sqrt();
        assert_eq!(packed.len(), 1);
        let (h, var) = &packed[0];
        assert_eq!(*var, 1.0);
        assert_eq!(h.iter().map(|&(s, _)| s).collect::<Vec<_>>(), vec![0, 6]);
        assert!((h[0].1.abs() - root).abs() <= 1e-15 * root);
        assert_eq!(h[0].1, -h[1].1);
    }

    #[test]
    fn rows_of_spread_scales_or_not_finite_are_kept() {
        let spread: Vec<Row> = (0..3)
            .map(|i| (vec![(0, 1.0)], 1e-4 * 1e4f64.powi(i)))
            .collect();
        assert!(!compress_rows(&spread, 1, &mut Vec::new()));
        let huge: Vec<Row> = (0..3)
            .map(|_| (vec![(0, 1e200), (3, 1e200)], 1.0))
            .collect();
        assert!(!compress_rows(&huge, 1, &mut Vec::new()));
    }
}
