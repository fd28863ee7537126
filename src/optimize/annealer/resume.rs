//! Checkpoints of a run ([`crate::optimize::checkpoint`]): the state a checkpoint holds, and a
//! run continued from one.

use super::parallel::cancellable;
use super::{AnnealOptions, Annealer, Stage, Strategy};
use crate::model::Scenario;
use crate::optimize::checkpoint::AnnealerState;
use crate::optimize::encoding::Encoding;
use crate::optimize::runners_up::RunnersUp;

/// Whether `genome` is a genome of `encoding` (its length, every gene within its range).
fn fits(encoding: &Encoding, genome: &[u8]) -> bool {
    genome.len() == encoding.len()
        && genome
            .iter()
            .enumerate()
            .all(|(k, &x)| x < encoding.cardinality(k))
}

impl Annealer {
    /// The state a checkpoint needs; `None` during start-up (a resumed run redoes it). During
    /// the topology polish, the state at its start (a resumed run polishes again).
    pub fn checkpoint_state(&self) -> Option<AnnealerState> {
        match &self.stage {
            Stage::Startup(_) => None,
            Stage::Polish(stage) => Some(stage.state.clone()),
            Stage::Annealing => Some(self.state(false)),
            Stage::Finished => Some(self.state(true)),
        }
    }

    /// The run's state as a checkpoint holds it.
    pub(super) fn state(&self, finished: bool) -> AnnealerState {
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
        a.check_chains(state)?;
        a.reinsert_archive(&state.archive)?;
        a.restore_population(state)?;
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
        a.chains = state.chains.clone();
        a.level = state.level;
        a.round = state.round;
        a.temperature = state.temperature;
        a.energy_weights = state.energy_weights;
        a.stats = state.stats;
        let genetic = matches!(a.strategy, Strategy::Nsga2(_));
        if genetic {
            a.total_levels = a.planned_generations();
        }
        a.stage = if state.finished {
            Stage::Finished
        } else {
            Stage::Annealing
        };
        if !state.finished && !genetic && a.level >= a.total_levels {
            // Saved during the polish: the annealing had ended.
            a.begin_polish();
        }
        Ok(a)
    }

    /// Whether the state's algorithm and chains are the run's.
    fn check_chains(&self, state: &AnnealerState) -> Result<(), String> {
        match (
            matches!(self.strategy, Strategy::Nsga2(_)),
            state.population.is_some(),
        ) {
            (true, false) => return Err("it has no population (an annealing run)".into()),
            (false, true) => return Err("it holds a population (an nsga2 run)".into()),
            _ => {}
        }
        if state.chains.len() != self.chain_count() {
            return Err(format!(
                "it has {} chains, the run {}",
                state.chains.len(),
                self.chain_count()
            ));
        }
        for (k, c) in state.chains.iter().enumerate() {
            if c.index != k
                || !fits(&self.encoding, &c.genome)
                || !fits(&self.encoding, &c.canonical)
            {
                return Err(format!("chain {} does not fit the scenario", k + 1));
            }
        }
        Ok(())
    }

    /// Re-evaluates the archive members `genomes` and inserts them in order; each must enter.
    fn reinsert_archive(&mut self, genomes: &[Vec<u8>]) -> Result<(), String> {
        for (k, genome) in genomes.iter().enumerate() {
            if !fits(&self.encoding, genome) {
                return Err(format!(
                    "archive member {} does not fit the scenario",
                    k + 1
                ));
            }
            let design = self.encoding.decode(genome);
            let single = &mut self.single;
            let evaluation = cancellable(|| self.pool.install(|| single.evaluate(&design)))
                .map_err(|e| e.to_string())?;
            if !self.offer(genome.clone(), evaluation) {
                return Err(format!(
                    "archive member {} is not a feasible, non-dominated design",
                    k + 1
                ));
            }
        }
        Ok(())
    }

    /// `nsga2` runs: the state's population, when it fits the scenario.
    fn restore_population(&mut self, state: &AnnealerState) -> Result<(), String> {
        if let (Strategy::Nsga2(g), Some(pop)) = (&mut self.strategy, &state.population) {
            let encoding = &self.encoding;
            let ok = pop.size == self.scenario.optimizer.population.max(2)
                && !pop.members.is_empty()
                && pop.members.iter().all(|m| fits(encoding, &m.genome))
                && pop.children.iter().all(|c| fits(encoding, c))
                && pop.results.len() <= pop.children.len();
            if !ok {
                return Err("its population does not fit the scenario".into());
            }
            g.population = Some(pop.clone());
        }
        Ok(())
    }
}
