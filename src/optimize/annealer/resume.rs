//! Checkpoints of a run ([`crate::optimize::checkpoint`]): the state a checkpoint holds, and a
//! run continued from one.

use super::chains::quota;
use super::parallel::cancellable;
use super::{AnnealOptions, Annealer, Stage, Strategy};
use crate::model::Scenario;
use crate::model::text::number;
use crate::optimize::chain::stream;
use crate::optimize::checkpoint::AnnealerState;
use crate::optimize::encoding::Encoding;
use crate::optimize::runners_up::RunnersUp;

/// The message of a value no run of the scenario writes: names the key.
fn damaged(key: &str, what: impl std::fmt::Display) -> String {
    format!("the checkpoint is damaged: `{key}` {what}")
}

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
    /// the state does not fit the scenario or the seed, naming the key.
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
        a.check_schedule(state)?;
        a.check_streams(state)?;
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
                return Err(damaged(
                    &format!("state.chains[{k}]"),
                    "does not fit the scenario",
                ));
            }
        }
        Ok(())
    }

    /// Re-evaluates the archive members `genomes` and inserts them in order; each must enter.
    fn reinsert_archive(&mut self, genomes: &[Vec<u8>]) -> Result<(), String> {
        for (k, genome) in genomes.iter().enumerate() {
            if !fits(&self.encoding, genome) {
                return Err(damaged(
                    &format!("state.archive[{k}]"),
                    "does not fit the scenario",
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
                return Err(damaged("state.population", "does not fit the scenario"));
            }
            g.population = Some(pop.clone());
        }
        Ok(())
    }

    /// Whether the state's place in the schedule (level, round, temperature, counters, end)
    /// is one that a run of the scenario reaches. Called once the schedule's length is known.
    fn check_schedule(&self, state: &AnnealerState) -> Result<(), String> {
        let o = &self.scenario.optimizer;
        if let Some(pop) = &state.population {
            return check_generation(state, pop.generation, o.initial_temperature);
        }
        let levels = self.total_levels;
        if state.level > levels {
            return Err(damaged(
                "state.level",
                format!("is {}, beyond the schedule's {levels} levels", state.level),
            ));
        }
        if state.finished && state.level < levels {
            return Err(damaged(
                "state.finished",
                format!("is true at level {} of {levels}", state.level),
            ));
        }
        // The temperature after `level` coolings, multiplied as the run multiplies it.
        let expected = (0..state.level).fold(o.initial_temperature, |t, _| t * o.cooling);
        if state.temperature.to_bits() != expected.to_bits() {
            return Err(damaged(
                "state.temperature",
                format!(
                    "is {}, not the temperature of level {} ({})",
                    number(state.temperature),
                    state.level,
                    number(expected)
                ),
            ));
        }
        let rounds = quota(o.inner_iterations.max(1), self.chain_count(), 0);
        if state.round >= rounds {
            return Err(damaged(
                "state.round",
                format!("is {}, beyond a level's {rounds} rounds", state.round),
            ));
        }
        if state.stats.candidates > self.schedule_candidates() {
            return Err(damaged(
                "state.stats.candidates",
                format!(
                    "is {}, beyond the schedule's {}",
                    state.stats.candidates,
                    self.schedule_candidates()
                ),
            ));
        }
        Ok(())
    }

    /// Whether every random stream of the state is the one the run's seed gives it: chain k
    /// draws from stream k + 1 (one chain: stream 0, its start-up's), an nsga2 population from
    /// stream 1, all keyed by the seed.
    fn check_streams(&self, state: &AnnealerState) -> Result<(), String> {
        let key = stream(self.seed, 0).get_seed();
        let first = u64::from(!matches!(self.strategy, Strategy::OneChain));
        let chains = state
            .chains
            .iter()
            .enumerate()
            .map(|(k, c)| (format!("state.chains[{k}].rng"), &c.rng, first + k as u64));
        let population = state
            .population
            .iter()
            .map(|p| ("state.population.rng".to_string(), &p.rng, 1));
        for (name, rng, number) in chains.chain(population) {
            if rng.get_seed() != key || rng.get_stream() != number {
                return Err(format!(
                    "the checkpoint is damaged: `seed` ({}) is not the seed of its random \
                     streams (`{name}`)",
                    self.seed
                ));
            }
        }
        Ok(())
    }
}

/// Whether an nsga2 state's level is its population's `generation` and its temperature the
/// `initial` one (an nsga2 run never cools).
fn check_generation(state: &AnnealerState, generation: usize, initial: f64) -> Result<(), String> {
    if state.level != generation {
        return Err(damaged(
            "state.level",
            format!(
                "is {}, the population's generation {generation}",
                state.level
            ),
        ));
    }
    if state.temperature.to_bits() != initial.to_bits() {
        return Err(damaged(
            "state.temperature",
            format!(
                "is {}, not optimizer.initial_temperature ({})",
                number(state.temperature),
                number(initial)
            ),
        ));
    }
    Ok(())
}
