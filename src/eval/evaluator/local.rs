//! A filter's local recursion: from its members' initial variances, every epoch the
//! propagation and the fusion of its local measurements, up to the horizon, its fixed point,
//! an epoch whose later ones are proven bounded, or the first epoch failing the baseline that
//! asked. The recursion depends only on the filter's members and local measurements, so it is
//! cached ([`Evaluator::local_run`]) and shared by every baseline and design that has it.

use super::failures::Fitted;
use super::keys::fitted_measurements;
use super::window::WindowMax;
use super::{Evaluator, lock};
use crate::eval::dynamics::for_each_jacobian_row;
use crate::eval::kernels::batch::{BatchScratch, batch_update_upper};
use crate::eval::kernels::cholesky::cholesky;
use crate::eval::kernels::compress::compress_rows;
use crate::eval::kernels::packed::{
    max_diagonal, mirror_upper, prior_spread, propagate_upper, scalar_update_upper,
};
use crate::eval::kernels::{Row, reused};
use crate::eval::structure::{BaselineStructure, Filter};
use crate::eval::worst;
use std::sync::{Arc, OnceLock};

/// Relative change below which a time-invariant recursion counts as at its fixed point.
const FIXED_POINT_TOLERANCE: f64 = 1e-13;
/// Largest h^T P h / var of a row at which the rows of [`compress_rows`] are fused instead of
/// the measurement rows: the compressed rows mix every member's position states, and with
/// priors this far above the measurement variance the rounding errors of the large variances
/// would swamp the small ones already resolved (relative error about epsilon times this).
const COMPRESS_PRIOR_SPREAD: f64 = 1e8;
/// The bound on a recursion's later posteriors is (1 + BOUND_SLACK) times its first ones in
/// the window ([`tail_is_bounded`]): the window maxima found from it are within this factor
/// of the true ones.
pub(super) const BOUND_SLACK: f64 = 1e-10;
/// Rounding margin of that bound's check, relative to the variances: about thirty times the
/// rounding measured in it (docs/model.md#bounded-tails).
const BOUND_MARGIN: f64 = 1e-13;
/// Epochs of the window computed before the bound on the later ones applies
/// ([`tail_is_bounded`]).
pub(super) const BOUND_EPOCHS: usize = 8;
/// Epochs between two looks for the fixed point.
const FIXED_POINT_STRIDE: usize = 8;
/// Fewest rows, and states of the filter, at which an epoch's local update fuses its rows in
/// one batch ([`batch_update_upper`]); smaller updates go one row at a time, which costs less
/// there.
const BATCH_MIN_ROWS: usize = 2;
const BATCH_MIN_DIM: usize = 48;

/// One filter's local posteriors over the settle window.
#[derive(Debug)]
pub(super) struct LocalRun {
    /// States of the filter (six per member).
    pub(super) dim: usize,
    /// Posteriors (row-major, dim x dim, one after the other) for epochs settle..=last; after
    /// `last` they repeat.
    pub(super) mats: Vec<f64>,
    /// Whether epochs after `last` repeat `mats.last()` (false only when last = horizon).
    pub(super) settled: bool,
    /// Whether the posterior of epoch settle + m j + i (j = [`BOUND_EPOCHS`], i < j) is
    /// proven at most (1 + [`BOUND_SLACK`]) times that of epoch settle + i
    /// ([`tail_is_bounded`]).
    pub(super) bounded_tail: bool,
    /// Per baseline, the window maxima of each member when the filter has no interaction.
    pub(super) summaries: Vec<OnceLock<Vec<WindowMax>>>,
}

impl LocalRun {
    /// Number of stored epochs.
    pub(super) fn len(&self) -> usize {
        self.mats.len() / (self.dim * self.dim)
    }

    /// The posterior of epoch settle + offset.
    pub(super) fn at(&self, offset: usize) -> &[f64] {
        let size = self.dim * self.dim;
        let k = offset.min(self.len() - 1);
        &self.mats[k * size..(k + 1) * size]
    }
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

impl Evaluator {
    /// The local recursion of filter `fi` (its cache key `key`), from the cache when it was run
    /// before.
    #[inline(always)]
    pub(super) fn local_run(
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
        // remembered failure that covers it answers for it (docs/model.md#covered-failures).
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
            self.remember_failures(mask, &fitted, &run);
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

    /// Records in the failure memo every baseline a member of `run` (members `mask`, local
    /// measurements `fitted`) fails, in the whole window or up to the epoch where the
    /// recursion stopped.
    fn remember_failures(&self, mask: u64, fitted: &[Fitted], run: &LocalRun) {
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
                failed.record(mask, b, fitted, slot, ratio);
            }
        }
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
        let (settle, horizon) = (self.window_base(), dyn_.horizon_steps);
        // The bound on a tail holds for windows that end at the horizon (docs/model.md).
        let tails = !self.scenario.has_windows();
        let invariant = f
            .local
            .iter()
            .all(|&k| self.time_invariant(st.measurements[k].kind));
        let mut p = self.initial_prior(&order);
        let mut previous = p.clone();
        let mut rows = LocalRows::default();
        let mut scratch = LocalScratch::new(dim, self.avx2);
        let mut kept = self.kept_window(keep_window, horizon + 1 - settle, dim, order.len());
        let mut settled = false;
        let mut bounded = false;
        let mut end = LocalEnd::Complete;
        for k in 1..=horizon {
            self.poll_cancel();
            propagate_upper(&mut p, dim, &self.f3, &self.q3);
            if k == 1 || !invariant {
                rows.linearise(st, f, &order, &self.positions[k], self.headings_at(k));
            }
            rows.fuse(&mut p, dim, &mut scratch);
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
            if in_window && kept.add(&p, dim, stop_for, k, converged) {
                end = LocalEnd::Failed;
                break;
            }
            if converged {
                settled = true;
                break;
            }
            // A time-invariant recursion whose later posteriors are proven bounded by its
            // first BOUND_EPOCHS ones in the window has its window maxima there, to within a
            // factor 1 + BOUND_SLACK (docs/model.md#bounded-tails).
            // A kept window stays whole: the interaction updates reading it use the bound.
            if tails && invariant && k == settle && settle + BOUND_EPOCHS <= horizon {
                let (f3, q3) = (&self.f3, &self.q3);
                let step = |x: &mut [f64], w: &mut LocalScratch| {
                    propagate_upper(x, dim, f3, q3);
                    rows.fuse(x, dim, w);
                };
                bounded = tail_is_bounded(&p, dim, step, &mut scratch);
            }
            if bounded && !keep_window && k + 1 == settle + BOUND_EPOCHS && kept.decided() {
                end = LocalEnd::Bounded;
                break;
            }
        }
        let (mats, summaries) = kept.finish(&p, || self.empty_summaries());
        let run = LocalRun {
            dim,
            mats,
            settled,
            bounded_tail: bounded,
            summaries,
        };
        (run, end)
    }

    /// The initial covariance of a filter with members `order`: each member's initial
    /// variance on its six states, zero elsewhere.
    #[inline(always)]
    fn initial_prior(&self, order: &[usize]) -> Vec<f64> {
        let dim = 6 * order.len();
        let mut p = vec![0.0; dim * dim];
        for (s, &i) in order.iter().enumerate() {
            for d in 0..6 {
                p[(6 * s + d) * dim + 6 * s + d] = self.scenario.agents[i].initial_variance;
            }
        }
        p
    }

    /// What a recursion of `dim` states and `members` members keeps of a window of `epochs`
    /// epochs: every posterior (`keep_window`), or the window maxima of every baseline.
    #[inline(always)]
    fn kept_window(&self, keep_window: bool, epochs: usize, dim: usize, members: usize) -> Kept {
        if keep_window {
            Kept::Window(Vec::with_capacity(epochs * dim * dim))
        } else {
            let trackers = self
                .scenario
                .baselines
                .iter()
                .map(|b| vec![WindowMax::new(b); members])
                .collect();
            let windows = (0..self.scenario.baselines.len())
                .map(|b| self.scenario.window(b))
                .collect();
            Kept::Maxima(trackers, windows)
        }
    }
}

/// What a local recursion keeps of its window.
enum Kept {
    /// Every posterior of the window, one after the other.
    Window(Vec<f64>),
    /// Per baseline, the window maxima of each member, and its window (first, last epoch).
    Maxima(Vec<Vec<WindowMax>>, Vec<(usize, usize)>),
}

impl Kept {
    /// Adds the (mirrored) posterior of epoch `k` in the window, to the maxima of every
    /// baseline whose window holds `k` (or, at the fixed point, whose window has epochs from
    /// `k` on, which all repeat it); true when a member fails `stop_for`, the baseline that
    /// asked (its answer is then known).
    #[inline(always)]
    fn add(
        &mut self,
        p: &[f64],
        dim: usize,
        stop_for: Option<usize>,
        k: usize,
        converged: bool,
    ) -> bool {
        match self {
            Kept::Window(mats) => {
                mats.extend_from_slice(p);
                false
            }
            Kept::Maxima(trackers, windows) => {
                for (per_slot, &(first, last)) in trackers.iter_mut().zip(windows.iter()) {
                    if k > last || (k < first && !converged) {
                        continue;
                    }
                    for (slot, t) in per_slot.iter_mut().enumerate() {
                        t.add(p, dim, slot);
                    }
                }
                stop_for.is_some_and(|b| trackers[b].iter().any(WindowMax::fails))
            }
        }
    }

    /// Whether every maximum so far gives the same pass or fail as 1 + BOUND_SLACK times it
    /// (never for a kept window).
    #[inline(always)]
    fn decided(&self) -> bool {
        match self {
            Kept::Window(_) => false,
            Kept::Maxima(trackers, _) => trackers
                .iter()
                .flatten()
                .all(|t| t.decided_within(BOUND_SLACK)),
        }
    }

    /// The stored posteriors and the per-baseline summaries of the run: the window and empty
    /// cells (`empty`), or the last posterior `p` and the maxima.
    #[inline(always)]
    fn finish(
        self,
        p: &[f64],
        empty: impl FnOnce() -> Vec<OnceLock<Vec<WindowMax>>>,
    ) -> (Vec<f64>, Vec<OnceLock<Vec<WindowMax>>>) {
        match self {
            Kept::Window(mats) => (mats, empty()),
            Kept::Maxima(trackers, _) => (
                p.to_vec(),
                trackers.into_iter().map(OnceLock::from).collect(),
            ),
        }
    }
}

/// A filter's local measurement rows at an epoch and their compressed form; both keep their
/// buffers from epoch to epoch.
#[derive(Default)]
struct LocalRows {
    rows: Vec<Row>,
    compressed: Vec<Row>,
    /// Whether `compressed` holds the rows' compressed form ([`compress_rows`]).
    packed: bool,
    /// The largest |h|_1^2 / var of the rows.
    l1_scale: f64,
}

impl LocalRows {
    /// The rows of filter `f`'s local measurements (members `order`) at the nominal
    /// `positions` of an epoch, on the filter's states, and their compressed form.
    #[inline(always)]
    fn linearise(
        &mut self,
        st: &BaselineStructure,
        f: &Filter,
        order: &[usize],
        positions: &[[f64; 2]],
        headings: &[f64],
    ) {
        let slot_of = |uav: usize| order.iter().position(|&m| m == uav);
        let rows = &mut self.rows;
        let mut n = 0;
        for &mi in &f.local {
            for_each_jacobian_row(&st.measurements[mi], positions, headings, |e, var| {
                let (h, v) = reused(rows, n);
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
        self.packed = compress_rows(rows, order.len(), &mut self.compressed);
        self.l1_scale = rows.iter().fold(0.0f64, |m, (h, var)| {
            let l1: f64 = h.iter().map(|&(_, v)| v.abs()).sum();
            worst(m, l1 * l1 / var)
        });
    }

    /// Fuses the rows into P (upper triangle), compressed where [`fuse_local`] may.
    #[inline(always)]
    fn fuse(&self, p: &mut [f64], dim: usize, w: &mut LocalScratch) {
        let packed_rows = self.packed.then_some(self.compressed.as_slice());
        fuse_local(p, dim, &self.rows, packed_rows, self.l1_scale, w);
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
    // variance (docs/model.md#compressed-rows). h^T P h <= |h|_1^2 max_i P_ii settles it in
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
/// order (docs/model.md#bounded-tails).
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

/// Whether P changed by at most FIXED_POINT_TOLERANCE times its largest entry since `previous`.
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
mod tests;
