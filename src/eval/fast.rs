//! The evaluator the optimizer and the UI call: the same analysis as [`super::reference`],
//! made fast by
//! - structured propagation (F acts per 3-state axis block, no dense 6n x 6n products),
//! - sequential scalar updates for the local measurements (their noises are independent),
//! - stopping a filter's local recursion at its fixed point when its measurements have constant
//!   Jacobians (GNSS, or pairs flying with equal velocity and acceleration): later epochs repeat,
//! - caching each filter's local recursion (it depends only on its members and local
//!   measurements) and each baseline's result, both bounded.
//!
//! Tests compare it with the reference on random designs and scenarios.

use super::dynamics::{Entry, jacobian, nominal_positions, process_noise, rigid_pair, transition};
use super::structure::{BaselineStructure, MeasurementKind, baseline_structure};
use super::{BaselineEvaluation, Evaluation};
use crate::model::{Baseline, Criterion, Design, Scenario, Topology};
use nalgebra::Matrix6;
use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

/// Relative change below which a time-invariant recursion counts as at its fixed point.
const FIXED_POINT_TOLERANCE: f64 = 1e-13;
/// Cache bounds: stored f64 of local recursions, and baseline results.
const LOCAL_CACHE_DOUBLES: usize = 8 << 20;
const BASELINE_CACHE_ENTRIES: usize = 1 << 18;

/// One filter's local posteriors over the settle window.
#[derive(Debug)]
struct LocalRun {
    dim: usize,
    /// Posteriors (row-major, dim x dim) for epochs settle..=last; after `last` they repeat.
    mats: Vec<Vec<f64>>,
    /// Whether epochs after `last` repeat `mats.last()` (false only when last = horizon).
    settled: bool,
    /// Per baseline, the window maxima of each member when the filter has no interaction.
    summaries: Vec<OnceLock<Vec<WindowMax>>>,
}

impl LocalRun {
    fn at(&self, offset: usize) -> &[f64] {
        let k = offset.min(self.mats.len() - 1);
        &self.mats[k]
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
}

/// A reusable evaluator bound to one scenario. Not thread-safe; make one per thread.
#[derive(Debug)]
pub struct Evaluator {
    scenario: Scenario,
    weights: Vec<f64>,
    positions: Vec<Vec<[f64; 2]>>,
    f3: [[f64; 3]; 3],
    q3: [[f64; 3]; 3],
    rigid: Vec<bool>,
    local_cache: HashMap<Vec<u64>, Arc<LocalRun>>,
    local_doubles: usize,
    baseline_cache: HashMap<Vec<u64>, BaselineEvaluation>,
    stats: EvaluatorStats,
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
            local_cache: HashMap::new(),
            local_doubles: 0,
            baseline_cache: HashMap::new(),
            stats: EvaluatorStats::default(),
        }
    }

    /// The scenario this evaluator is bound to.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Forgets every cached filter recursion and baseline result.
    pub fn clear_caches(&mut self) {
        self.local_cache.clear();
        self.local_doubles = 0;
        self.baseline_cache.clear();
    }

    /// Work counters so far.
    pub fn stats(&self) -> EvaluatorStats {
        self.stats
    }

    /// Evaluates a design (MODEL.md §4 and §5).
    pub fn evaluate(&mut self, design: &Design) -> Evaluation {
        self.stats.evaluations += 1;
        let baselines = design
            .topologies
            .iter()
            .enumerate()
            .map(|(b, t)| self.evaluate_baseline(b, design, t))
            .collect();
        Evaluation::from_baselines(design.sc.cost(&self.scenario), baselines, &self.weights)
    }

    fn evaluate_baseline(&mut self, b: usize, design: &Design, t: &Topology) -> BaselineEvaluation {
        let st = baseline_structure(&self.scenario, &design.sc, t);
        let mut key = Vec::with_capacity(2 + t.n() + 3 * st.measurements.len());
        key.push(b as u64);
        key.extend(t.host.iter().map(|&h| h as u64));
        for m in &st.measurements {
            key.extend([kind_code(m.kind), m.used_for, u64::from(m.level)]);
        }
        if let Some(hit) = self.baseline_cache.get(&key) {
            self.stats.baseline_hits += 1;
            return hit.clone();
        }
        self.stats.baseline_misses += 1;
        let result = self.analyse(b, &st);
        if self.baseline_cache.len() >= BASELINE_CACHE_ENTRIES {
            self.baseline_cache.clear();
        }
        self.baseline_cache.insert(key, result.clone());
        result
    }

    fn analyse(&mut self, b: usize, st: &BaselineStructure) -> BaselineEvaluation {
        let n = self.scenario.n();
        let dyn_ = &self.scenario.dynamics;
        let (settle, horizon) = (dyn_.settle_steps, dyn_.horizon_steps);
        let runs: Vec<Arc<LocalRun>> = (0..st.filters.len())
            .map(|fi| self.local_run(st, fi))
            .collect();
        let orders: Vec<Vec<usize>> = st.filters.iter().map(|f| f.members()).collect();

        // Epochs after `last` repeat exactly when every local run has settled and every
        // interaction measurement has a constant Jacobian.
        let interaction_invariant = st.filters.iter().all(|f| {
            f.interaction
                .iter()
                .all(|&k| self.time_invariant(st.measurements[k].kind))
        });
        let last = if interaction_invariant && runs.iter().all(|r| r.settled) {
            settle + runs.iter().map(|r| r.mats.len() - 1).max().unwrap_or(0)
        } else {
            horizon
        };

        let baseline = &self.scenario.baselines[b];
        let mut uav_ratio = vec![f64::NEG_INFINITY; n];
        let mut worst_variance = vec![[f64::NEG_INFINITY; 6]; n];
        for (fi, filter) in st.filters.iter().enumerate() {
            let run = &runs[fi];
            let summary: Vec<WindowMax> = if filter.interaction.is_empty() {
                // Without interaction the filter's results depend on its local run alone.
                run.summaries[b]
                    .get_or_init(|| {
                        let mut trackers = vec![WindowMax::new(baseline); orders[fi].len()];
                        for m in &run.mats {
                            for (s, t) in trackers.iter_mut().enumerate() {
                                t.add(m, run.dim, s);
                            }
                        }
                        trackers
                    })
                    .clone()
            } else {
                let mut trackers = vec![WindowMax::new(baseline); orders[fi].len()];
                for k in settle..=last {
                    let post = self.interaction_update(st, fi, &orders, &runs, k - settle, k);
                    for (s, t) in trackers.iter_mut().enumerate() {
                        t.add(&post, run.dim, s);
                    }
                }
                trackers
            };
            for (s, &i) in orders[fi].iter().enumerate() {
                uav_ratio[i] = summary[s].ratio;
                worst_variance[i] = summary[s].variance;
            }
        }
        BaselineEvaluation {
            architecture: st.architecture,
            communication_cost: st.communication_cost,
            computation_complexity: st.computation_complexity,
            worst_ratio: uav_ratio.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            uav_ratio,
            worst_variance,
        }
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

    /// The local recursion of filter `fi`, from the cache when it was run before.
    fn local_run(&mut self, st: &BaselineStructure, fi: usize) -> Arc<LocalRun> {
        let f = &st.filters[fi];
        let mut key = Vec::with_capacity(1 + 2 * f.local.len());
        key.push(f.mask);
        for &k in &f.local {
            let m = &st.measurements[k];
            key.extend([kind_code(m.kind), u64::from(m.level)]);
        }
        if let Some(hit) = self.local_cache.get(&key) {
            self.stats.local_hits += 1;
            return Arc::clone(hit);
        }
        self.stats.local_misses += 1;
        let run = Arc::new(self.run_local(st, fi));
        let size = run.mats.len() * run.dim * run.dim;
        if self.local_doubles + size > LOCAL_CACHE_DOUBLES {
            self.local_cache.clear();
            self.local_doubles = 0;
        }
        self.local_doubles += size;
        self.local_cache.insert(key, Arc::clone(&run));
        run
    }

    fn run_local(&self, st: &BaselineStructure, fi: usize) -> LocalRun {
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
        let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
        let mut ph = vec![0.0; dim];
        let mut mats = Vec::new();
        for k in 1..=horizon {
            propagate(&mut p, dim, &self.f3, &self.q3);
            if k == 1 || !invariant {
                rows.clear();
                for &mi in &f.local {
                    if let Some(r) = jacobian(&st.measurements[mi], &self.positions[k]) {
                        rows.extend(
                            r.into_iter()
                                .map(|(entries, var)| (local_entries(&entries, &slot_of), var)),
                        );
                    }
                }
            }
            for (h, var) in &rows {
                scalar_update_upper(&mut p, dim, h, *var, &mut ph);
            }
            if !rows.is_empty() {
                mirror_upper(&mut p, dim);
            }
            let converged = invariant && k > 1 && at_fixed_point(&p, &previous);
            if k >= settle || (converged && mats.is_empty()) {
                // A recursion settled before the window repeats this posterior over all of it.
                mats.push(p.clone());
            }
            if converged {
                return LocalRun {
                    dim,
                    mats,
                    settled: true,
                    summaries: self.empty_summaries(),
                };
            }
            previous.copy_from_slice(&p);
        }
        LocalRun {
            dim,
            mats,
            settled: false,
            summaries: self.empty_summaries(),
        }
    }

    /// P_f^+(k) of filter `fi` from its local posterior and the foreign filters' ones
    /// (MODEL.md §4 step 3), in the Joseph form (see [`joseph_update`]) with sparse Jacobians.
    fn interaction_update(
        &self,
        st: &BaselineStructure,
        fi: usize,
        orders: &[Vec<usize>],
        runs: &[Arc<LocalRun>],
        offset: usize,
        k: usize,
    ) -> Vec<f64> {
        let own = &orders[fi];
        let dim = 6 * own.len();
        let pl = runs[fi].at(offset);
        // Each row: own entries (state index, value), foreign entries (filter, state, value).
        let mut own_rows: Vec<Vec<(usize, f64)>> = Vec::new();
        let mut for_rows: Vec<Vec<(usize, usize, f64)>> = Vec::new();
        let mut vars: Vec<f64> = Vec::new();
        for &mi in &st.filters[fi].interaction {
            let Some(rows) = jacobian(&st.measurements[mi], &self.positions[k]) else {
                continue;
            };
            for (entries, var) in rows {
                let mut o = Vec::with_capacity(2);
                let mut f = Vec::with_capacity(2);
                for (uav, d, v) in entries {
                    if let Some(s) = own.iter().position(|&x| x == uav) {
                        o.push((6 * s + d, v));
                    } else {
                        let g = st.host_filter[uav];
                        let s = orders[g].iter().position(|&x| x == uav).unwrap_or(0);
                        f.push((g, 6 * s + d, v));
                    }
                }
                own_rows.push(o);
                for_rows.push(f);
                vars.push(var);
            }
        }
        let m = vars.len();
        if m == 0 {
            return pl.to_vec();
        }
        // PH^T (dim x m, column q contiguous) and N = H_for P_for H_for^T + R.
        let mut pht = vec![0.0; dim * m];
        for (q, row) in own_rows.iter().enumerate() {
            for i in 0..dim {
                pht[q * dim + i] = row.iter().map(|&(c, v)| pl[i * dim + c] * v).sum();
            }
        }
        let mut noise = vec![0.0; m * m];
        for q in 0..m {
            for t in q..m {
                let mut x = 0.0;
                for &(g, a, va) in &for_rows[q] {
                    for &(h, b, vb) in &for_rows[t] {
                        if g == h {
                            x += va * vb * runs[g].at(offset)[a * runs[g].dim + b];
                        }
                    }
                }
                noise[q * m + t] = x;
                noise[t * m + q] = x;
            }
            noise[q * m + q] += vars[q];
        }
        let mut s_mat = noise.clone();
        for q in 0..m {
            for t in 0..m {
                s_mat[q * m + t] += own_rows[q]
                    .iter()
                    .map(|&(c, v)| pht[t * dim + c] * v)
                    .sum::<f64>();
            }
        }
        // K^T = S^-1 (P H^T)^T: m x dim, row q = gain column q.
        let Some(kt) = solve_spd(&s_mat, m, &pht, dim) else {
            return pl.to_vec();
        };
        // A = P - K (PH^T)^T
        let mut a_mat = pl.to_vec();
        for i in 0..dim {
            for j in 0..dim {
                let mut x = 0.0;
                for q in 0..m {
                    x += kt[q * dim + i] * pht[q * dim + j];
                }
                a_mat[i * dim + j] -= x;
            }
        }
        // P+ = A - (A H^T) K^T + K N K^T
        let mut aht = vec![0.0; dim * m];
        for (q, row) in own_rows.iter().enumerate() {
            for i in 0..dim {
                aht[q * dim + i] = row.iter().map(|&(c, v)| a_mat[i * dim + c] * v).sum();
            }
        }
        let mut kn = vec![0.0; dim * m];
        for t in 0..m {
            for i in 0..dim {
                kn[t * dim + i] = (0..m).map(|q| kt[q * dim + i] * noise[q * m + t]).sum();
            }
        }
        let mut out = a_mat;
        for i in 0..dim {
            for j in 0..dim {
                let mut x = 0.0;
                for q in 0..m {
                    x += kn[q * dim + i] * kt[q * dim + j] - aht[q * dim + i] * kt[q * dim + j];
                }
                out[i * dim + j] += x;
            }
        }
        for i in 0..dim {
            for j in i + 1..dim {
                let x = 0.5 * (out[i * dim + j] + out[j * dim + i]);
                out[i * dim + j] = x;
                out[j * dim + i] = x;
            }
        }
        out
    }
}

/// Solves S X = B for symmetric positive definite S (m x m, row-major) and B given as m rows
/// of length `width` (row q = `b[q * width..]`); `None` when S is not positive definite.
fn solve_spd(s: &[f64], m: usize, b: &[f64], width: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..=i {
            let mut x = s[i * m + j];
            for k in 0..j {
                x -= l[i * m + k] * l[j * m + k];
            }
            if i == j {
                if x.is_nan() || x <= 0.0 || x.is_infinite() {
                    return None;
                }
                l[i * m + i] = x.sqrt();
            } else {
                l[i * m + j] = x / l[j * m + j];
            }
        }
    }
    let mut x = b.to_vec();
    for col in 0..width {
        for i in 0..m {
            let mut v = x[i * width + col];
            for k in 0..i {
                v -= l[i * m + k] * x[k * width + col];
            }
            x[i * width + col] = v / l[i * m + i];
        }
        for i in (0..m).rev() {
            let mut v = x[i * width + col];
            for k in i + 1..m {
                v -= l[k * m + i] * x[k * width + col];
            }
            x[i * width + col] = v / l[i * m + i];
        }
    }
    Some(x)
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

    /// Adds the block of member `slot` of a dim x dim covariance.
    fn add(&mut self, p: &[f64], dim: usize, slot: usize) {
        let base = 6 * slot;
        for d in 0..6 {
            self.variance[d] = self.variance[d].max(p[(base + d) * dim + base + d]);
        }
        if self.criterion == Criterion::Diagonal {
            for d in 0..6 {
                self.ratio = self
                    .ratio
                    .max(p[(base + d) * dim + base + d] * self.inv_req[d]);
            }
            return;
        }
        let mut m = [0.0; 36];
        for r in 0..6 {
            for c in 0..6 {
                m[6 * r + c] = p[(base + r) * dim + base + c] * self.inv_sqrt[r] * self.inv_sqrt[c];
            }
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
        let lambda = Matrix6::from_row_slice(&m).symmetric_eigenvalues().max();
        self.ratio = self.ratio.max(lambda);
        self.anchor = Some((m, lambda));
    }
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

/// Maps (UAV, state, value) entries to (filter state index, value).
fn local_entries(
    entries: &[Entry],
    slot_of: &impl Fn(usize) -> Option<usize>,
) -> Vec<(usize, f64)> {
    entries
        .iter()
        .filter_map(|&(uav, d, v)| slot_of(uav).map(|s| (6 * s + d, v)))
        .collect()
}

/// P <- F P F^T + Q with F and Q acting on each 3-state axis block.
fn propagate(p: &mut [f64], dim: usize, f: &[[f64; 3]; 3], q: &[[f64; 3]; 3]) {
    let (a, b, c) = (f[0][1], f[0][2], f[1][2]);
    // Rows: P <- F P.
    for blk in (0..dim).step_by(3) {
        for col in 0..dim {
            let x0 = p[blk * dim + col];
            let x1 = p[(blk + 1) * dim + col];
            let x2 = p[(blk + 2) * dim + col];
            p[blk * dim + col] = x0 + a * x1 + b * x2;
            p[(blk + 1) * dim + col] = x1 + c * x2;
        }
    }
    // Columns: P <- P F^T.
    for row in 0..dim {
        let r = &mut p[row * dim..(row + 1) * dim];
        for blk in (0..dim).step_by(3) {
            let (x0, x1, x2) = (r[blk], r[blk + 1], r[blk + 2]);
            r[blk] = x0 + a * x1 + b * x2;
            r[blk + 1] = x1 + c * x2;
        }
    }
    for blk in (0..dim).step_by(3) {
        for (i, qrow) in q.iter().enumerate() {
            for (j, qv) in qrow.iter().enumerate() {
                p[(blk + i) * dim + blk + j] += qv;
            }
        }
    }
}

/// Fuses one scalar measurement row h (sparse) with noise `var`: P <- P - P h h^T P / s,
/// reading and writing only the upper triangle of the symmetric P (see [`mirror_upper`]).
fn scalar_update_upper(p: &mut [f64], dim: usize, h: &[(usize, f64)], var: f64, ph: &mut [f64]) {
    if h.is_empty() {
        return;
    }
    for (r, out) in ph.iter_mut().enumerate() {
        *out = h
            .iter()
            .map(|&(c, v)| if c >= r { p[r * dim + c] } else { p[c * dim + r] } * v)
            .sum();
    }
    let s: f64 = h.iter().map(|&(c, v)| ph[c] * v).sum::<f64>() + var;
    if s <= 0.0 || !s.is_finite() {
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

/// Copies the upper triangle of P onto the lower one.
fn mirror_upper(p: &mut [f64], dim: usize) {
    for r in 1..dim {
        for c in 0..r {
            p[r * dim + c] = p[c * dim + r];
        }
    }
}

fn at_fixed_point(p: &[f64], previous: &[f64]) -> bool {
    let scale = p.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let change = p
        .iter()
        .zip(previous)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    change <= FIXED_POINT_TOLERANCE * scale
}
