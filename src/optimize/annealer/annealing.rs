//! The annealing stage: one round of candidates per step, one per chain (one chain: its one
//! candidate; several: [`super::chains`]), the offers inserted in chain order, and the cooling
//! at the end of a level. An `nsga2` run's generations take this stage too
//! ([`super::nsga2`]).

use super::chains::{RoundFailure, quota};
use super::look_ahead::Workers;
use super::{AnnealError, Annealer, Strategy};
use crate::eval::is_cancelled;
use crate::optimize::chain::{Outcome, StepContext};
use crate::sync::panic_message;
use std::panic::{AssertUnwindSafe, catch_unwind};

impl Annealer {
    /// One step of the annealing stage.
    pub(super) fn anneal_step(&mut self) -> Result<(), AnnealError> {
        let round = self.round;
        let inner = self.scenario.optimizer.inner_iterations.max(1);
        let count = self.chain_count();
        let quotas: Vec<usize> = (0..count).map(|c| quota(inner, count, c)).collect();
        let outcomes = match &mut self.strategy {
            Strategy::Nsga2(_) => return self.genetic_step(),
            Strategy::OneChain => vec![Some(self.one_chain_step()?)],
            Strategy::Chains(multi) => {
                let ctx = StepContext {
                    scenario: &self.scenario,
                    encoding: &self.encoding,
                    weights: &self.weights,
                    archive: &self.archive,
                    temperature: self.temperature,
                    neighbourhood: self.neighbourhood,
                    order: self.order,
                };
                let cooling = self.scenario.optimizer.cooling;
                let next = (self.level + 1 < self.total_levels).then_some(StepContext {
                    temperature: self.temperature * cooling,
                    ..ctx
                });
                let workers = Workers {
                    pool: &self.pool,
                    per_thread: &self.per_thread,
                    time: self.step_time,
                };
                match multi.take_round(round, &quotas, &mut self.chains, (&ctx, next), &workers) {
                    Ok(outcomes) => outcomes,
                    Err(RoundFailure::Cancelled) => return Err(AnnealError::Cancelled),
                    Err(RoundFailure::Panicked(c, m)) => return Err(self.fail(c, m)),
                }
            }
        };
        self.apply_round(outcomes);
        self.round += 1;
        if self.round >= quotas[0] {
            self.cool();
        }
        Ok(())
    }

    /// One candidate of a one-chain run, with the baselines in parallel.
    fn one_chain_step(&mut self) -> Result<Outcome, AnnealError> {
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
                Ok(o)
            }
            Err(p) if is_cancelled(p.as_ref()) => Err(AnnealError::Cancelled),
            Err(p) => Err(self.fail(0, panic_message(p.as_ref()))),
        }
    }

    /// Records a round's outcomes and offers its accepted candidates, in chain order.
    fn apply_round(&mut self, outcomes: Vec<Option<Outcome>>) {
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

    /// Every chain restarts from an archive member, in chain order, each with its own stream
    /// (several chains: keeping the next level's steps they took ahead where they stand).
    pub(super) fn restart_chains(&mut self) {
        match &mut self.strategy {
            Strategy::Chains(multi) => {
                multi.restart(&mut self.chains, &self.encoding, &self.archive)
            }
            _ => {
                for chain in &mut self.chains {
                    chain.restart(&self.encoding, &self.archive);
                }
            }
        }
    }
}
