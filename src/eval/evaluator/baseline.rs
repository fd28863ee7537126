//! One baseline's covariance analysis, filter by filter: the filters without interaction
//! first (their window maxima come from their local recursions alone), then those with (an
//! interaction update over the window, from their own and their partners' local recursions).
//! The local recursions are run when first needed, so an early exit may need few.

use super::Evaluator;
use super::keys::local_key;
use super::local::LocalRun;
use super::window::WindowMax;
use crate::eval::BaselineEvaluation;
use crate::eval::structure::{self, BaselineStructure};
use crate::model::Baseline;
use std::sync::Arc;

/// What the analysis of one baseline shares between its filters.
pub(super) struct BaselinePass<'a> {
    pub(super) st: &'a BaselineStructure,
    /// The baseline's index in the scenario.
    pub(super) b: usize,
    /// Whether the analysis stops at the first failing ratio.
    pub(super) stop_early: bool,
    /// The epoch of the first kept posterior, and the baseline's window (first, last epoch).
    base: usize,
    window: (usize, usize),
    /// Per filter, its local recursion's cache key.
    pub(super) keys: Vec<Vec<u64>>,
    /// Per filter, its members.
    pub(super) orders: Vec<Vec<usize>>,
    /// Per filter, whether its local recursion keeps every posterior of the window.
    keep_window: Vec<bool>,
    /// Per filter, its local recursion once it has run (`have`), a placeholder before.
    pub(super) runs: Vec<Arc<LocalRun>>,
    have: Vec<bool>,
}

impl<'a> BaselinePass<'a> {
    /// No local recursion run yet.
    #[inline(always)]
    fn new(
        st: &'a BaselineStructure,
        b: usize,
        stop_early: bool,
        base: usize,
        window: (usize, usize),
    ) -> Self {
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
            for u in structure::members(f.foreign) {
                keep_window[st.host_filter[u]] = true;
            }
        }
        let placeholder = Arc::new(LocalRun {
            dim: 0,
            mats: Vec::new(),
            settled: false,
            bounded_tail: false,
            summaries: Vec::new(),
        });
        let runs: Vec<Arc<LocalRun>> = vec![placeholder; nf];
        let have = vec![false; nf];
        let orders: Vec<Vec<usize>> = st.filters.iter().map(|f| f.members()).collect();
        Self {
            st,
            b,
            stop_early,
            base,
            window,
            keys,
            orders,
            keep_window,
            runs,
            have,
        }
    }

    /// The window maxima of filter `fi`'s members when it has no interaction: from its local
    /// recursion alone, over the baseline's window, computed once per recursion and baseline.
    #[inline(always)]
    fn local_summary(&self, fi: usize, baseline: &Baseline) -> Vec<WindowMax> {
        let run = &self.runs[fi];
        let (first, mut last) = self.window;
        if run.settled {
            // The stored posteriors end where the recursion settled; later epochs repeat.
            last = last.min((self.base + run.len() - 1).max(first));
        }
        run.summaries[self.b]
            .get_or_init(|| {
                let mut trackers = vec![WindowMax::new(baseline); self.orders[fi].len()];
                for k in first..=last {
                    let m = run.at(k - self.base);
                    for (s, t) in trackers.iter_mut().enumerate() {
                        t.add(m, run.dim, s);
                    }
                }
                trackers
            })
            .clone()
    }
}

/// The filters hosting filter `fi`'s foreign UAVs, ascending.
#[inline(always)]
fn partner_filters(st: &BaselineStructure, fi: usize) -> Vec<usize> {
    let mut g: Vec<usize> = structure::members(st.filters[fi].foreign)
        .into_iter()
        .map(|u| st.host_filter[u])
        .collect();
    g.sort_unstable();
    g.dedup();
    g
}

impl Evaluator {
    /// The covariance analysis of one baseline. With `stop_early` it returns as soon as a
    /// ratio fails (the result, incomplete, is then infeasible); the flag says whether the
    /// result is complete. Runs [`Evaluator::analyse_portable`] compiled for AVX2 when the
    /// evaluator may use it.
    pub(super) fn analyse(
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
    /// (docs/model.md#avx2-and-portable-builds; the evaluator-against-reference integration
    /// tests compare the two on every shipped scenario).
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
    /// the portable code.
    #[inline(always)]
    fn analyse_portable(
        &mut self,
        b: usize,
        st: &BaselineStructure,
        stop_early: bool,
    ) -> (BaselineEvaluation, bool) {
        let n = self.scenario.n();
        let (base, window) = (self.window_base(), self.scenario.window(b));
        let mut pass = BaselinePass::new(st, b, stop_early, base, window);
        let mut uav_ratio = vec![f64::NEG_INFINITY; n];
        let mut worst_variance = vec![[f64::NEG_INFINITY; 6]; n];
        // Filters without interaction first: they are cheaper and need no other filter.
        let mut order: Vec<usize> = (0..st.filters.len()).collect();
        order.sort_by_key(|&fi| !st.filters[fi].interaction.is_empty());
        let mut complete = true;
        for fi in order {
            let partners = partner_filters(st, fi);
            for &g in partners.iter().chain(std::iter::once(&fi)) {
                self.ensure_local_run(&mut pass, g);
            }
            let summary = if st.filters[fi].interaction.is_empty() {
                pass.local_summary(fi, &self.scenario.baselines[b])
            } else {
                let (summary, finished) = self.interaction_summary(&pass, fi, &partners);
                complete &= finished;
                summary
            };
            for (s, &i) in pass.orders[fi].iter().enumerate() {
                uav_ratio[i] = summary[s].ratio;
                worst_variance[i] = summary[s].variance;
            }
            if stop_early && summary.iter().any(WindowMax::fails) {
                complete = false;
                break;
            }
        }
        let result = BaselineEvaluation::from_worst(st, uav_ratio, worst_variance);
        (result, complete)
    }

    /// Runs filter `g`'s local recursion for `pass` unless it has run.
    #[inline(always)]
    fn ensure_local_run(&mut self, pass: &mut BaselinePass, g: usize) {
        if !pass.have[g] {
            let stop_for = pass.stop_early.then_some(pass.b);
            pass.runs[g] = self.local_run(pass.st, g, &pass.keys[g], pass.keep_window[g], stop_for);
            pass.have[g] = true;
        }
    }
}
