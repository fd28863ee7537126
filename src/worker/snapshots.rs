//! What a snapshot of a run shows: the archive as [`ArchiveMember`]s (rebuilt only when it
//! changed), its hypervolume, the clock of running time and the evaluation rate.

use super::{ArchiveMember, RunState, Snapshot};
use crate::eval::{Evaluation, Evaluator};
use crate::model::{Design, Scenario};
use crate::optimize::archive::Archive;
use crate::optimize::convergence::HypervolumeCurve;
use crate::optimize::{Annealer, Phase, Solution, reference_point};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How far back the evaluation rate looks.
const RATE_WINDOW: Duration = Duration::from_secs(2);
/// The least stretch of work the rate is computed over (0 until then).
const RATE_MIN_SPAN: Duration = Duration::from_millis(500);

/// Evaluations per second over the last [`RATE_WINDOW`] of running (not paused) time: samples
/// of the evaluation counter, dropped on pause so that start-up and warm-start evaluations and
/// pauses never enter the rate.
#[derive(Debug, Default)]
pub(super) struct RateWindow {
    samples: std::collections::VecDeque<(Instant, u64)>,
}

impl RateWindow {
    /// Records the counter at `at` (running) or forgets everything (paused, finished); the
    /// rate, 0 until [`RATE_MIN_SPAN`] of work is covered.
    pub(super) fn sample(&mut self, at: Instant, evaluations: u64, running: bool) -> f64 {
        if !running {
            self.samples.clear();
            return 0.0;
        }
        self.samples.push_back((at, evaluations));
        while self.samples.len() > 2
            && self
                .samples
                .get(1)
                .is_some_and(|&(t, _)| at.duration_since(t) >= RATE_WINDOW)
        {
            self.samples.pop_front();
        }
        match (self.samples.front(), self.samples.back()) {
            (Some(&(t0, e0)), Some(&(t1, e1))) if t1.duration_since(t0) >= RATE_MIN_SPAN => {
                e1.saturating_sub(e0) as f64 / t1.duration_since(t0).as_secs_f64()
            }
            _ => 0.0,
        }
    }
}

/// One run's bookkeeping for snapshots.
pub(super) struct RunView {
    rate: RateWindow,
    scenario: Arc<Scenario>,
    archive: Arc<Vec<ArchiveMember>>,
    archive_key: (u64, usize),
    hypervolume: f64,
    reference_point: [f64; 3],
    /// Running time before the last resume.
    pub(super) active: Duration,
    /// When the run last started or resumed.
    pub(super) resumed: Instant,
    /// The hypervolume at the end of levels (the convergence verdict's evidence).
    curve: HypervolumeCurve,
}

/// The feasible, mutually non-dominated part of `designs` evaluated under `scenario`, in
/// their order.
pub(super) fn front_of(scenario: &Scenario, designs: &[Design]) -> Vec<ArchiveMember> {
    let mut evaluator = Evaluator::new(scenario);
    let mut archive: Archive<usize> = Archive::new();
    let evaluated: Vec<Evaluation> = designs.iter().map(|d| evaluator.evaluate(d)).collect();
    for (k, e) in evaluated.iter().enumerate() {
        archive.insert(e.objectives(), e.feasible(), k);
    }
    let mut kept: Vec<usize> = archive.members().iter().map(|m| m.item).collect();
    kept.sort_unstable();
    kept.into_iter()
        .map(|k| ArchiveMember {
            design: designs[k].clone(),
            evaluation: evaluated[k].clone(),
        })
        .collect()
}

/// The members of an annealer's archive, in its order.
pub(super) fn archive_members(archive: &Archive<Solution>) -> Vec<ArchiveMember> {
    archive
        .members()
        .iter()
        .map(|m| ArchiveMember {
            design: m.item.design.clone(),
            evaluation: m.item.evaluation.clone(),
        })
        .collect()
}

/// `solutions` as archive members.
pub(super) fn members_of(solutions: &[Solution]) -> Vec<ArchiveMember> {
    solutions
        .iter()
        .map(|s| ArchiveMember {
            design: s.design.clone(),
            evaluation: s.evaluation.clone(),
        })
        .collect()
}

impl RunView {
    /// The bookkeeping of a run on `scenario` that starts now.
    pub(super) fn new(scenario: Arc<Scenario>) -> Self {
        Self {
            rate: RateWindow::default(),
            reference_point: reference_point(&scenario),
            scenario,
            archive: Arc::new(Vec::new()),
            archive_key: (u64::MAX, usize::MAX),
            hypervolume: 0.0,
            active: Duration::ZERO,
            resumed: Instant::now(),
            curve: HypervolumeCurve::default(),
        }
    }

    /// Records the hypervolume after each level of `a` (none during the start-up).
    pub(super) fn observe(&mut self, a: &Annealer) {
        if a.phase() != Phase::Sampling {
            self.curve.record(a.level(), || a.hypervolume());
        }
    }

    /// Running time so far (`running`: counting the time since the last resume).
    fn elapsed(&self, running: bool) -> Duration {
        if running {
            self.active + self.resumed.elapsed()
        } else {
            self.active
        }
    }

    /// The snapshot of `a` in `state`.
    pub(super) fn snapshot(&mut self, a: &Annealer, state: RunState) -> Snapshot {
        let stats = a.stats();
        let key = (stats.insertions, a.archive().len());
        if key != self.archive_key {
            self.archive = Arc::new(archive_members(a.archive()));
            self.hypervolume = a.hypervolume();
            self.archive_key = key;
        }
        // The start-up analyses too (its samples and descents are a third of a run at N = 20).
        let going = matches!(state, RunState::Running | RunState::Starting);
        let elapsed = self.elapsed(going);
        let evals_per_sec = self.rate.sample(Instant::now(), stats.evaluations, going);
        Snapshot {
            scenario: Arc::clone(&self.scenario),
            archive: Arc::clone(&self.archive),
            temperature: a.temperature(),
            step: a.level(),
            total_steps: a.total_levels(),
            polish: (a.phase() == Phase::Polishing).then(|| {
                let p = a.progress();
                (p.polish_analyses, p.polish_budget)
            }),
            evaluated: stats.evaluations,
            planned: a.total_candidates(),
            acceptance_rate: stats.acceptance_rate(),
            feasible_rate: stats.feasible_rate(),
            insertions: stats.insertions,
            hypervolume: self.hypervolume,
            reference_point: self.reference_point,
            evals_per_sec,
            convergence: matches!(state, RunState::Finished)
                .then(|| self.curve.verdict(self.hypervolume, a.analyses_per_gene())),
            effort: (
                a.scenario().optimizer.effort.key(),
                a.scenario().optimizer.inner_iterations,
            ),
            elapsed,
            state,
        }
    }
}
