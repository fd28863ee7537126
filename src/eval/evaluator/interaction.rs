//! The interaction update of a filter: from its own local posterior, its interaction
//! measurements and the local posteriors of the filters hosting its foreign UAVs, at every
//! epoch of the window, in the short form when S is well conditioned and the Joseph form
//! otherwise. Its window maxima are cached by everything they depend on
//! ([`super::keys::interaction_key`]).

use super::baseline::BaselinePass;
use super::keys::interaction_key;
use super::local::{BOUND_EPOCHS, BOUND_SLACK, LocalRun};
use super::window::WindowMax;
use super::{Evaluator, lock};
use crate::eval::dynamics::for_each_jacobian_row;
use crate::eval::kernels::cholesky::{back_substitute, cholesky, forward_substitute, pseudo_solve};
use crate::eval::kernels::{JOSEPH_PIVOT_SPREAD, JOSEPH_SCALAR_SPREAD, SUM_START, reused};
use crate::eval::structure::BaselineStructure;
use crate::eval::worst;
use std::sync::Arc;

impl Evaluator {
    /// The window maxima of filter `fi`'s members (it has interaction; its partners' local
    /// recursions and its own have run), from the cache when they were computed before; and
    /// whether they are complete (false only when `pass` stops early and they fail).
    #[inline(always)]
    pub(super) fn interaction_summary(
        &mut self,
        pass: &BaselinePass,
        fi: usize,
        partners: &[usize],
    ) -> (Vec<WindowMax>, bool) {
        let key = interaction_key(pass.st, pass.b, fi, &pass.keys, partners);
        let cached = lock(&self.caches.interaction).get(&key).cloned();
        if let Some(hit) = cached {
            self.stats.interaction_hits += 1;
            return (hit, true);
        }
        self.stats.interaction_misses += 1;
        let (trackers, stopped) = self.interaction_window(pass, fi, partners);
        if !stopped {
            let bytes = trackers.len() * std::mem::size_of::<WindowMax>();
            lock(&self.caches.interaction).insert(key, trackers.clone(), bytes);
        }
        (trackers, !stopped)
    }

    /// Runs filter `fi`'s interaction update over the window and returns its members' window
    /// maxima, and whether it stopped at a failing epoch.
    #[inline(always)]
    fn interaction_window(
        &mut self,
        pass: &BaselinePass,
        fi: usize,
        partners: &[usize],
    ) -> (Vec<WindowMax>, bool) {
        let (st, runs) = (pass.st, &pass.runs);
        let filter = &st.filters[fi];
        let base = self.window_base();
        let (settle, horizon) = self.scenario.window(pass.b);
        let tails = !self.scenario.has_windows();
        // Epochs after `last` repeat when the runs involved reached their fixed points and
        // the interaction Jacobians are constant.
        let invariant = filter
            .interaction
            .iter()
            .all(|&k| self.time_invariant(st.measurements[k].kind));
        let involved = partners.iter().chain(std::iter::once(&fi));
        let last = if invariant && involved.clone().all(|&g| runs[g].settled) {
            let repeats_from = base
                + involved
                    .clone()
                    .map(|&g| runs[g].len() - 1)
                    .max()
                    .unwrap_or(0);
            repeats_from.clamp(settle, horizon)
        } else {
            horizon
        };
        // The update is monotone and sub-homogeneous in the posteriors it reads, so when each
        // of them has a bounded tail (or one posterior all window long), so has the updated
        // one: its window maxima lie in the first BOUND_EPOCHS epochs, to within a factor
        // 1 + BOUND_SLACK (docs/model.md#bounded-tails).
        let tails_bounded = tails
            && invariant
            && involved
                .clone()
                .all(|&g| runs[g].bounded_tail || (runs[g].settled && runs[g].len() == 1));
        let baseline = &self.scenario.baselines[pass.b];
        let mut trackers = vec![WindowMax::new(baseline); pass.orders[fi].len()];
        let mut plan = InteractionPlan::default();
        self.interaction_plan(st, fi, &pass.orders, settle, &mut plan);
        let mut scratch = Scratch::default();
        let dim = runs[fi].dim;
        for k in settle..=last {
            self.poll_cancel();
            if !invariant && k > settle {
                self.interaction_plan(st, fi, &pass.orders, k, &mut plan);
            }
            plan.update(runs, k - base, &mut scratch);
            for (s, t) in trackers.iter_mut().enumerate() {
                t.add(&scratch.out, dim, s);
            }
            if pass.stop_early && trackers.iter().any(WindowMax::fails) {
                return (trackers, true);
            }
            if tails_bounded
                && k + 1 == settle + BOUND_EPOCHS
                && trackers.iter().all(|t| t.decided_within(BOUND_SLACK))
            {
                self.stats.bounded_interactions += 1;
                break;
            }
        }
        (trackers, false)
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
            let (positions, headings) = (&self.positions[k], self.headings_at(k));
            for_each_jacobian_row(&st.measurements[mi], positions, headings, |entries, var| {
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
    /// members' 6 x 6 diagonal blocks, the rest zero; P itself when no row applies): the short
    /// form `P - P H^T S^-1 H P` when S is well conditioned, else the Joseph form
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
        self.gather_pht(pl, w);
        self.innovation_noise(runs, offset, w);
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
                // short form P - Y^T Y is accurate to rounding.
                short_form_blocks(pl, dim, m, w);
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

    /// PH^T into `w.pht` (m columns of length dim); P (`pl`) is symmetric, so column c is
    /// row c.
    #[inline(always)]
    fn gather_pht(&self, pl: &[f64], w: &mut Scratch) {
        let (dim, m) = (self.dim, self.vars.len());
        w.pht.clear();
        w.pht.resize(m * dim, SUM_START);
        for (row, out) in self.own_rows.iter().zip(w.pht.chunks_exact_mut(dim)) {
            for &(c, v) in row {
                for (o, &x) in out.iter_mut().zip(&pl[c * dim..(c + 1) * dim]) {
                    *o += x * v;
                }
            }
        }
    }

    /// N = H_for P_for H_for^T + R into `w.noise` (m x m), with each foreign filter's
    /// posterior looked up once.
    #[inline(always)]
    fn innovation_noise(&self, runs: &[Arc<LocalRun>], offset: usize, w: &mut Scratch) {
        let m = self.vars.len();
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

/// The short form P - Y^T Y (`pl` is P, `w.kt` holds Y = L^-1 (PH^T)^T, m rows) into `w.out`,
/// which is empty: only the members' 6 x 6 diagonal blocks are used (their window maxima), so
/// only they are formed, the rest zero. Each entry's sum over q runs in order from SUM_START
/// (the bits of the plain `(0..m).map(..).sum()`), a block's 21 sums side by side.
#[inline(always)]
fn short_form_blocks(pl: &[f64], dim: usize, m: usize, w: &mut Scratch) {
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
    a_at_own_columns(pl, dim, m, own_rows, w);
    a_ht(dim, own_rows, w);
    k_n(dim, m, w);
    joseph_sums(pl, dim, m, w);
}

/// A's column c for every row i at once, for the columns c the own rows read, into
/// `w.a_cols` (`w.cols` lists them): A_ic = P_ic - sum_q K^T_qi (PH^T)_qc.
#[inline(always)]
fn a_at_own_columns(
    pl: &[f64],
    dim: usize,
    m: usize,
    own_rows: &[Vec<(usize, f64)>],
    w: &mut Scratch,
) {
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
}

/// A H^T into `w.aht` (m rows of length dim), each entry's terms in the order of its row.
#[inline(always)]
fn a_ht(dim: usize, own_rows: &[Vec<(usize, f64)>], w: &mut Scratch) {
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
}

/// KN into `w.kn` (m rows of length dim): row t is sum_q N_qt K^T row q.
#[inline(always)]
fn k_n(dim: usize, m: usize, w: &mut Scratch) {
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
}

/// The blocks of P+ into `w.out`: row i's six entries in its block, summed over q in order
/// (rows side by side, so the sums do not wait on each other), then made symmetric.
#[inline(always)]
fn joseph_sums(pl: &[f64], dim: usize, m: usize, w: &mut Scratch) {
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

#[cfg(test)]
mod tests;
