//! The polish stage that ends a multi-chain annealing run: the topology polish
//! ([`crate::optimize::polish`]) of the archive's SCs and the runners-up's, its walks stepped
//! in parallel and committed in walk order, its combined designs offered at the end.

use super::parallel::{ItemFailure, OnThread, par_guarded};
use super::{AnnealError, Annealer, Stage};
use crate::eval::Evaluation;
use crate::model::{Design, SensorConfig};
use crate::optimize::chain::stream;
use crate::optimize::checkpoint::AnnealerState;
use crate::optimize::polish::Polish;

/// The stream of the topology polish (its host orders and walk orders).
const POLISH_STREAM: u64 = 3 << 32;
/// The topology polish may do this share of the schedule's candidates (1 / POLISH_SHARE)...
pub(super) const POLISH_SHARE: u64 = 3;
/// ... and, with the descents' analyses, at most this share (1 / DESCENTS_AND_POLISH_SHARE):
/// the annealing keeps at least half of the schedule.
pub(super) const DESCENTS_AND_POLISH_SHARE: u64 = 2;
/// Besides the archive's SCs the polish walks this many of the runners-up's at first, and
/// as many more each time its walks run out before its budget, up to [`POLISH_RESERVE`].
const POLISH_EXTRA_SCS: usize = 8;
const POLISH_RESERVE: usize = 8 * POLISH_EXTRA_SCS;

/// The polish under way, and the run's state at its start (what a checkpoint holds while it
/// runs: a resumed run polishes again from there).
#[derive(Debug)]
pub(super) struct PolishStage {
    pub(super) polish: Polish,
    pub(super) state: AnnealerState,
}

impl Annealer {
    /// After the last level: starts the topology polish of the archive, or ends the run when
    /// it has none.
    pub(super) fn begin_polish(&mut self) {
        if self.polish_budget == 0 || self.archive.is_empty() {
            self.stage = Stage::Finished;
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
            self.chain_count(),
            &mut stream(self.seed, POLISH_STREAM),
        );
        self.stage = Stage::Polish(Box::new(PolishStage { polish, state }));
    }

    /// One step of the topology polish: the next analysis of every walk under way (as many
    /// as the budget has left), in parallel on copies; committed in walk order. When nothing
    /// is left, the combined designs are offered to the archive and the run ends.
    pub(super) fn polish_step(&mut self) -> Result<(), AnnealError> {
        let Stage::Polish(stage) = &self.stage else {
            self.stage = Stage::Finished;
            return Ok(());
        };
        if !stage.polish.finished() {
            let mut walks = stage.polish.next_walks();
            let (scenario, weights) = (&self.scenario, &self.weights);
            let on = OnThread(&self.per_thread);
            let steps = match par_guarded(&self.pool, &mut walks, |_, w| {
                w.step(scenario, weights, |d| on.with(|e| e.feasible_baselines(d)))
            }) {
                Ok(steps) => steps,
                Err(ItemFailure::Cancelled) => return Err(AnnealError::Cancelled),
                Err(ItemFailure::Panicked(walk, message)) => {
                    self.stage = Stage::Finished;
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
            let window = self.chain_count();
            if let Stage::Polish(stage) = &mut self.stage {
                stage.polish.commit(walks, steps, window);
                if !stage.polish.finished() {
                    return Ok(());
                }
            }
        }
        if let Stage::Polish(stage) = std::mem::replace(&mut self.stage, Stage::Finished) {
            for (design, e) in stage.polish.designs(&self.scenario, &self.weights) {
                let canonical = self.encoding.encode(&design);
                self.store.record(&canonical, &e);
                if self.offer(canonical, e) {
                    self.stats.insertions += 1;
                }
            }
        }
        Ok(())
    }
}
