//! The `nsga2` driver: the same run loop with a population
//! ([`crate::optimize::genetic`]) instead of chains. The start-up repairs `population`
//! samples (as for several chains); each step then analyses a batch of the current
//! generation's children in parallel, offers the feasible ones to the archive in child order,
//! and applies the survival when the generation is complete. The run ends when it has done as
//! many analyses as the annealing schedule has candidates (start-up included).

use super::parallel::{ItemFailure, OnThread, par_guarded};
use super::{AnnealError, Annealer, Stage, Strategy};
use crate::eval::Evaluation;
use crate::model::Design;
use crate::optimize::Solution;
use crate::optimize::chain::Analyser;
use crate::optimize::genetic::Population;
use std::ops::Range;
use std::time::{Duration, Instant};

/// What a step of an `nsga2` run aims to take.
const STEP_TIME: Duration = Duration::from_millis(40);

/// The state of an `nsga2` run beside the annealer's shared parts (archive, store, counters).
#[derive(Debug)]
pub(super) struct Genetic {
    /// Covariance analyses the run may do, start-up included: the annealing schedule's number
    /// of candidates, so both algorithms get the same budget.
    pub(super) budget: u64,
    pub(super) population: Option<Population>,
    /// Children analysed per step: adapted so that a step takes about [`STEP_TIME`] (more
    /// children per step keep the threads busier; the result never depends on it).
    pub(super) batch: usize,
}

/// A child analysed: its canonical genome, its design, and its evaluation when feasible.
type Child = (Vec<u8>, Design, Option<Evaluation>);

impl Annealer {
    /// One step of an `nsga2` run: draws the next generation when none is under way, analyses
    /// the next children (a few per thread, in parallel; only feasibility and the evaluation
    /// of the feasible ones are needed), records and offers them in child order, and applies
    /// the survival once the generation is complete. The batch size never changes the result.
    pub(super) fn genetic_step(&mut self) -> Result<(), AnnealError> {
        let threads = self.pool.current_num_threads();
        let Some((pending, generation, mut work)) = self.next_children() else {
            self.stage = Stage::Finished;
            return Ok(());
        };
        let started = Instant::now();
        let (encoding, per_thread) = (&self.encoding, &self.per_thread);
        let analysed = par_guarded(&self.pool, &mut work, |_, genome| {
            let design = encoding.decode(genome);
            let canonical = encoding.encode(&design);
            let evaluation = OnThread(per_thread).if_feasible(&design);
            (canonical, design, evaluation)
        });
        let analysed = match analysed {
            Ok(v) => v,
            // Nothing recorded: the next step analyses the same children again.
            Err(ItemFailure::Cancelled) => return Err(AnnealError::Cancelled),
            Err(ItemFailure::Panicked(j, message)) => {
                self.stage = Stage::Finished;
                return Err(AnnealError::ChildPanicked {
                    generation,
                    child: pending.start + j,
                    message,
                });
            }
        };
        if let Strategy::Nsga2(g) = &mut self.strategy {
            let per_child = started.elapsed().as_secs_f64() / work.len().max(1) as f64;
            let fit = (STEP_TIME.as_secs_f64() / per_child.max(1e-9)) as usize;
            g.batch = fit.clamp(threads, 64 * threads);
        }
        let results = self.offer_children(work, analysed);
        if let Strategy::Nsga2(Genetic {
            budget,
            population: Some(pop),
            ..
        }) = &mut self.strategy
            && pop.record(results)
        {
            self.level = pop.generation;
            if self.stats.evaluations >= *budget {
                self.stage = Stage::Finished;
            }
        }
        Ok(())
    }

    /// The children this step analyses, the next generation bred first when none is under
    /// way: their index range, their generation and their genomes. `None` when the run is
    /// over (the budget is spent, or the population is empty).
    fn next_children(&mut self) -> Option<(Range<usize>, usize, Vec<Vec<u8>>)> {
        let Strategy::Nsga2(Genetic {
            budget,
            population: Some(pop),
            batch,
        }) = &mut self.strategy
        else {
            return None;
        };
        if !pop.breeding() {
            let left = budget.saturating_sub(self.stats.evaluations);
            let count = usize::try_from(left).unwrap_or(usize::MAX).min(pop.size);
            if count == 0 || pop.members.is_empty() {
                return None;
            }
            pop.breed(&self.encoding, count);
        }
        let pending = pop.pending(*batch);
        let work = pop.children[pending.clone()].to_vec();
        Some((pending, pop.generation, work))
    }

    /// Records the analysed children and offers the feasible ones, in child order; their
    /// objectives (`None`: infeasible) for the population.
    fn offer_children(
        &mut self,
        genomes: Vec<Vec<u8>>,
        analysed: Vec<Child>,
    ) -> Vec<Option<[f64; 3]>> {
        let mut results = Vec::with_capacity(analysed.len());
        for (genome, (canonical, design, evaluation)) in genomes.into_iter().zip(analysed) {
            self.stats.candidates += 1;
            self.stats.evaluations += 1;
            let Some(evaluation) = evaluation else {
                results.push(None);
                continue;
            };
            self.stats.feasible += 1;
            self.store.record(&canonical, &evaluation);
            let obj = evaluation.objectives();
            results.push(Some(obj));
            let solution = Solution {
                genome,
                design,
                evaluation,
            };
            if self.archive.insert(obj, true, solution).entered() {
                self.stats.insertions += 1;
            }
        }
        results
    }

    /// `nsga2`: the generations of the whole run (completed, under way and those the budget
    /// still pays for: each analyses `population` children, the last one what is left).
    pub(super) fn planned_generations(&self) -> usize {
        let Strategy::Nsga2(Genetic {
            budget,
            population: Some(pop),
            ..
        }) = &self.strategy
        else {
            return 0;
        };
        let pending = (pop.children.len() - pop.results.len()) as u64;
        let left = budget.saturating_sub(self.stats.evaluations + pending);
        let later = usize::try_from(left.div_ceil(pop.size as u64)).unwrap_or(usize::MAX);
        pop.generation + usize::from(pop.breeding()) + later
    }
}
