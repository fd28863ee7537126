//! Several chains: in every temperature level the `inner_iterations` candidates are shared
//! out over the chains (chain c does `inner / C`, one more when `c < inner % C`), in rounds
//! of one candidate per chain. Within a round every chain reads the archive as it was at the
//! start of the round; after the round their offers are inserted in chain order. At the end of
//! a level every chain restarts from a uniformly random archive member drawn with its own
//! stream, in chain order (the paper's rule). Chain c anneals its own weighting of the three
//! normalised objectives ([`direction`]), so the chains pull towards different parts of the
//! front. Its step draws the Metropolis number first and analyses the covariance only when the
//! outcome depends on feasibility (*lazy constraint*,
//! [`StepOrder::DrawFirst`](crate::optimize::chain::StepOrder::DrawFirst)). The chains
//! take their steps ahead of the rounds in parallel ([`super::look_ahead`]).

use super::look_ahead::{ChainStep, Job, NextLevelSteps, Workers, look_ahead};
use crate::optimize::Solution;
use crate::optimize::archive::Archive;
use crate::optimize::chain::{Chain, Outcome, StepContext};
use crate::optimize::encoding::Encoding;
use std::collections::VecDeque;

/// The energy direction of chain `c` of `count`: chain 0 weighs the three normalised
/// objectives equally (the paper's energy); the others are spread over the simplex by the
/// R2 low-discrepancy sequence, with every weight at least `FLOOR` of the total. The
/// components sum to 3.
pub fn direction(c: usize, count: usize) -> [f64; 3] {
    const FLOOR: f64 = 0.05;
    if c == 0 || count <= 1 {
        return [1.0; 3];
    }
    // R2 sequence (plastic number), mapped to the simplex by the square-root rule.
    let u1 = (0.5 + c as f64 * 0.754_877_666_246_692_7).fract();
    let u2 = (0.5 + c as f64 * 0.569_840_290_998_053_3).fract();
    let s = u1.sqrt();
    let x = [1.0 - s, s * (1.0 - u2), s * u2];
    let mut d = [0.0; 3];
    for k in 0..3 {
        d[k] = 3.0 * (FLOOR + (1.0 - 3.0 * FLOOR) * x[k]);
    }
    d
}

/// Candidates chain `c` of `count` does per level of `inner` candidates.
pub(super) fn quota(inner: usize, count: usize, c: usize) -> usize {
    inner / count + usize::from(c < inner % count)
}

/// Why a round could not be taken.
pub(super) enum RoundFailure {
    /// A look-ahead job was cancelled before its first step.
    Cancelled,
    /// Chain `.0` panicked with message `.1`; the run is over.
    Panicked(usize, String),
}

/// The state of a multi-chain run beside its chains: the steps each chain took ahead.
#[derive(Debug)]
pub(super) struct MultiChain {
    /// Per chain, the steps it has taken ahead of the run in the current level, against the
    /// archive as it was then ([`MultiChain::take_round`]).
    ahead: Vec<VecDeque<ChainStep>>,
    /// Per chain, steps of the next level it took while a thread was otherwise idle
    /// ([`look_ahead`]).
    next_level: Vec<Option<NextLevelSteps>>,
}

impl MultiChain {
    /// `count` chains with no steps ahead.
    pub(super) fn new(count: usize) -> Self {
        Self {
            ahead: vec![VecDeque::new(); count],
            next_level: vec![None; count],
        }
    }

    /// Number of chains.
    pub(super) fn count(&self) -> usize {
        self.ahead.len()
    }

    /// The steps of round `round` of `chains`, one per chain that has one (chain state
    /// committed); `quotas`: each chain's candidates per level. When a chain's step of this
    /// round is not ahead, or no longer holds for the archive ([`Outcome::holds_for`]), every
    /// chain takes the steps it lacks up to the end of the level now, against the archive as
    /// it is (`ctx`; `next`: the next level's context, if any), in parallel ([`look_ahead`]).
    pub(super) fn take_round(
        &mut self,
        round: usize,
        quotas: &[usize],
        chains: &mut [Chain],
        (ctx, next): (&StepContext<'_>, Option<StepContext<'_>>),
        workers: &Workers<'_>,
    ) -> Result<Vec<Option<Outcome>>, RoundFailure> {
        if let Some(jobs) = self.stale_jobs(round, quotas, chains, ctx.archive) {
            let taken = look_ahead(workers, ctx, next, &jobs);
            for (j, steps) in taken.level {
                match steps {
                    Ok(steps) => self.ahead[jobs[j].c].extend(steps),
                    Err(m) => return Err(RoundFailure::Panicked(jobs[j].c, m)),
                }
            }
            for (j, next) in taken.next_level {
                self.next_level[jobs[j].c] = Some(next);
            }
            // Only a cancelled job can end without a step.
            if (0..self.count()).any(|c| round < quotas[c] && self.ahead[c].is_empty()) {
                return Err(RoundFailure::Cancelled);
            }
        }
        // Every chain with a step in this round has it in front; the others have none.
        let mut outcomes = Vec::with_capacity(self.count());
        for (chain, ahead) in chains.iter_mut().zip(&mut self.ahead) {
            outcomes.push(ahead.pop_front().map(|a| {
                let mut stats = chain.stats;
                stats.add(&a.outcome.stats);
                *chain = Chain { stats, ..a.chain };
                a.outcome
            }));
        }
        Ok(outcomes)
    }

    /// When some chain lacks a standing step of round `round`, the look-ahead jobs of every
    /// chain with steps left in the level (the stale steps of a chain go with its job).
    fn stale_jobs(
        &mut self,
        round: usize,
        quotas: &[usize],
        chains: &[Chain],
        archive: &Archive<Solution>,
    ) -> Option<Vec<Job>> {
        let mut dry = false;
        let mut stale: Vec<VecDeque<ChainStep>> = vec![VecDeque::new(); self.count()];
        for (c, ahead) in self.ahead.iter_mut().enumerate() {
            if round < quotas[c] && !ahead.front().is_some_and(|a| a.outcome.holds_for(archive)) {
                stale[c] = std::mem::take(ahead);
                dry = true;
            }
        }
        if !dry {
            return None;
        }
        let jobs = (0..self.count())
            .filter(|&c| round + self.ahead[c].len() < quotas[c])
            .map(|c| Job {
                c,
                chain: self.ahead[c]
                    .back()
                    .map_or(&chains[c], |a| &a.chain)
                    .clone(),
                steps: quotas[c] - round - self.ahead[c].len(),
                next_steps: quotas[c],
                stale: std::mem::take(&mut stale[c]),
            })
            .collect();
        Some(jobs)
    }

    /// Every chain restarts from an archive member, in chain order, each with its own stream.
    /// A chain that took steps of the new level ahead keeps them if it restarted as they
    /// assumed.
    pub(super) fn restart(
        &mut self,
        chains: &mut [Chain],
        encoding: &Encoding,
        archive: &Archive<Solution>,
    ) {
        for ((chain, ahead), next) in chains
            .iter_mut()
            .zip(&mut self.ahead)
            .zip(&mut self.next_level)
        {
            chain.restart(encoding, archive);
            if let Some(NextLevelSteps { start, steps }) = next.take()
                && start.same_state(chain)
            {
                *ahead = steps;
            }
        }
    }
}
