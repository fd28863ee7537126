//! The topology polish that ends a multi-chain annealing run
//! (docs/model.md#topology-polish).
//!
//! The walks of the annealing find good sensor configurations (SCs) but leave much of the
//! front in their topologies: from a front member nearly every one-gene move is infeasible
//! or dearer, while the cheaper topologies of the same SC are often under another fusion
//! topology. The polish uses two exact facts of the model:
//! - a baseline's feasibility and costs depend only on the SC and the baseline's own MT/FT
//!   block, so the feasible blocks found for each baseline of an SC combine freely, and the
//!   design front of an SC is the weighted sum of the baselines' own (communication,
//!   computation) fronts;
//! - under fixed hosts, switching a measurement off never makes a covariance smaller, so a
//!   measurement whose removal fails a requirement fails it after any further removal.
//!
//! A *thinning walk* takes one SC and one host assignment (the same in every baseline), starts
//! from every MT bit the hardware allows and tries each bit once: of the next
//! [`CHOICE_WINDOW`] bits in the walk's random order, the one that saves the most communication
//! first (then computation; ties in that order). A bit whose removal keeps a baseline feasible
//! is removed from that baseline. Every analysis is a step of its own, so the annealer runs
//! a window of walks in parallel and in a fixed order.
//!
//! Here: [`Polish`], the walks' queue, the baselines' fronts and their combination into
//! designs; one walk ([`Walk`]) in `walk.rs`; which host assignments are walked in `hosts.rs`.

mod hosts;
#[cfg(test)]
mod tests;
mod walk;

pub(crate) use hosts::{every_host_assignment, is_grouping};
pub use walk::{BaselineResults, Block, Walk, WalkStep};

use crate::eval::Evaluation;
use crate::model::{Design, Scenario, SensorConfig};
use hosts::relative_hardware;
use rand::Rng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// Host assignments tried per SC at most (all of them when there are fewer: 27 at N = 3).
pub const HOSTS_PER_SC: usize = 32;
/// Untried bits a walk's choice weighs at most: the first ones in the walk's order (all of
/// them up to N = 4). The choice counts the costs of every bit it weighs and is not
/// cancellable; weighing all 10,620 bits of a 60-UAV walk took 4–7 s, these take about 0.03 s.
pub const CHOICE_WINDOW: usize = 64;

/// Host assignments are enumerated whole up to this many (N ≤ 5: 3,125), drawn at random
/// beyond.
pub const ENUMERATED_HOSTS: usize = 4096;

/// Inserts `block` into a 2-D (communication, computation) front unless a block there is no
/// worse in both; drops the blocks it beats.
pub(crate) fn insert_block(front: &mut Vec<Block>, block: Block) {
    let key = |b: &Block| (b.result.communication_cost, b.result.computation_complexity);
    let (c, p) = key(&block);
    if front.iter().any(|f| key(f).0 <= c && key(f).1 <= p) {
        return;
    }
    front.retain(|f| !(c <= key(f).0 && p <= key(f).1));
    front.push(block);
}

/// An SC joining the polish: the SC with its baselines' blocks so far, and the host
/// assignments of its archive members.
type NewSc = ((SensorConfig, Vec<Vec<Block>>), Vec<Vec<usize>>);

/// The polish of one run: the walks to take and the baselines' fronts found so far.
#[derive(Debug, Clone)]
pub struct Polish {
    scs: Vec<SensorConfig>,
    /// Per SC, per baseline: the feasible blocks not beaten in (communication, computation).
    fronts: Vec<Vec<Vec<Block>>>,
    /// Walks not started, in the order they start.
    queue: VecDeque<Walk>,
    /// The walks under way (at most the window), in start order.
    active: Vec<Walk>,
    /// Runner-up SCs not walked yet, next first: `tier` of them join when the walks before
    /// them are all under way.
    reserve: VecDeque<SensorConfig>,
    tier: usize,
    baselines: usize,
    /// The stream the reserve's walks draw from (after those of the first SCs).
    rng: ChaCha8Rng,
    budget: u64,
    spent: u64,
}

impl Polish {
    /// The polish of an archive whose members are `members` (design and evaluation, in
    /// archive order): its SCs from the cheapest, then the first `tier` SCs of `extra` that
    /// are not among them, each with up to [`HOSTS_PER_SC`] host assignments (those of its
    /// members first, then every UAV hosting all, then every UAV its own host, then the
    /// others in a random order, or random ones when there are too many), taken in rounds
    /// over the SCs; the rest of `extra`, `tier` SCs at a time, when those walks are all under
    /// way and the budget is not spent. `window` walks at a time, at most `budget` analyses.
    pub fn new(
        scenario: &Scenario,
        members: &[(&Design, &Evaluation)],
        extra: &[SensorConfig],
        tier: usize,
        budget: u64,
        window: usize,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let nb = scenario.baselines.len();
        let mut order: Vec<usize> = (0..members.len()).collect();
        order.sort_by(|&a, &b| {
            members[a]
                .1
                .sensor_cost
                .total_cmp(&members[b].1.sensor_cost)
        });
        let mut scs: Vec<SensorConfig> = Vec::new();
        let mut fronts: Vec<Vec<Vec<Block>>> = Vec::new();
        let mut hosts: Vec<Vec<Vec<usize>>> = Vec::new();
        for &m in &order {
            let (design, e) = members[m];
            let k = match scs.iter().position(|s| *s == design.sc) {
                Some(k) => k,
                None => {
                    scs.push(design.sc.clone());
                    fronts.push(vec![Vec::new(); nb]);
                    hosts.push(Vec::new());
                    scs.len() - 1
                }
            };
            for (b, (t, r)) in design.topologies.iter().zip(&e.baselines).enumerate() {
                insert_block(
                    &mut fronts[k][b],
                    Block {
                        topology: t.clone(),
                        result: r.clone(),
                    },
                );
                if !hosts[k].contains(&t.host) {
                    hosts[k].push(t.host.clone());
                }
            }
        }
        let mut p = Self {
            scs: Vec::new(),
            fronts: Vec::new(),
            queue: VecDeque::new(),
            active: Vec::new(),
            reserve: extra.iter().cloned().collect(),
            tier,
            baselines: nb,
            rng: rng.clone(),
            budget,
            spent: 0,
        };
        let first_tier = p.pop_tier(&scs);
        let mut added: Vec<NewSc> = scs.into_iter().zip(fronts).zip(hosts).collect();
        added.extend(first_tier);
        p.enqueue(added);
        p.refill(window.max(1));
        p
    }

    /// Adds SCs (with their blocks so far and their members' host assignments) and queues
    /// their walks: each SC's host assignments completed to [`HOSTS_PER_SC`] (every UAV
    /// hosting all, every UAV its own host, then the groupings in a random order, then the
    /// other assignments, all enumerated or, when there are too many, random ones; every UAV
    /// its own host alone for an SC that cannot measure between UAVs), taken in rounds over
    /// the SCs.
    fn enqueue(&mut self, added: Vec<NewSc>) {
        let first = self.scs.len();
        let mut hosts = Vec::new();
        for ((sc, front), list) in added {
            self.scs.push(sc);
            self.fronts.push(front);
            hosts.push(list);
        }
        let Some(n) = self.scs.first().map(SensorConfig::n) else {
            return;
        };
        let rng = &mut self.rng;
        let structured: Vec<Vec<usize>> = (0..n)
            .map(|u| vec![u; n])
            .chain(std::iter::once((0..n).collect()))
            .collect();
        let enumerable = u32::try_from(n)
            .ok()
            .and_then(|e| n.checked_pow(e))
            .is_some_and(|c| c <= ENUMERATED_HOSTS);
        for (k, list) in hosts.iter_mut().enumerate() {
            if !relative_hardware(&self.scs[first + k]) {
                // Nothing couples the UAVs: any other host gives the same covariances with
                // more communication and computation.
                *list = vec![(0..n).collect()];
                continue;
            }
            for h in &structured {
                if !list.contains(h) {
                    list.push(h.clone());
                }
            }
            let mut rest: Vec<Vec<usize>> = if enumerable {
                every_host_assignment(n).collect()
            } else {
                (0..4 * HOSTS_PER_SC)
                    .map(|_| (0..n).map(|_| rng.random_range(0..n)).collect())
                    .collect()
            };
            rest.shuffle(rng);
            // Stable: the groupings first, each part in its random order.
            rest.sort_by_key(|h| !is_grouping(h));
            for h in rest {
                if list.len() >= HOSTS_PER_SC {
                    break;
                }
                if !list.contains(&h) {
                    list.push(h);
                }
            }
            list.truncate(HOSTS_PER_SC);
        }
        for round in 0..HOSTS_PER_SC {
            for (k, list) in hosts.iter().enumerate() {
                if let Some(h) = list.get(round) {
                    let i = first + k;
                    let walk = Walk::new(i, &self.scs[i], h, self.baselines, rng);
                    self.queue.push_back(walk);
                }
            }
        }
    }

    /// Takes the next `tier` SCs of the reserve that are not in `walked`, with no blocks
    /// and no host assignments yet.
    fn pop_tier(&mut self, walked: &[SensorConfig]) -> Vec<NewSc> {
        let mut added = Vec::new();
        while added.len() < self.tier.max(1) {
            let Some(sc) = self.reserve.pop_front() else {
                break;
            };
            if !walked.contains(&sc) {
                added.push(((sc, vec![Vec::new(); self.baselines]), Vec::new()));
            }
        }
        added
    }

    /// Queues the next `tier` SCs of the reserve that are not walked yet.
    fn take_reserve(&mut self) {
        let walked = std::mem::take(&mut self.scs);
        let added = self.pop_tier(&walked);
        self.scs = walked;
        self.enqueue(added);
    }

    /// Replaces the finished walks by the next ones, keeping start order; when every queued
    /// walk is under way and the budget has analyses left, the next SCs of the reserve are
    /// queued.
    fn refill(&mut self, window: usize) {
        self.active.retain(|w| !w.finished());
        while self.active.len() < window {
            if self.queue.is_empty() && self.spent < self.budget && !self.reserve.is_empty() {
                self.take_reserve();
            }
            match self.queue.pop_front() {
                Some(w) => self.active.push(w),
                None => break,
            }
        }
    }

    /// Nothing is left to do: no walk, or the budget is spent.
    pub fn finished(&self) -> bool {
        self.active.is_empty() || self.spent >= self.budget
    }

    /// Copies of the walks the next step takes: the active ones, as many as the budget has
    /// analyses left.
    pub fn next_walks(&self) -> Vec<Walk> {
        let left = usize::try_from(self.budget.saturating_sub(self.spent)).unwrap_or(usize::MAX);
        self.active.iter().take(left).cloned().collect()
    }

    /// Commits a step: `walks` are the walks of [`Polish::next_walks`] after their step,
    /// `steps` what each step did (in the same order).
    pub fn commit(&mut self, walks: Vec<Walk>, steps: Vec<WalkStep>, window: usize) {
        for (k, (w, s)) in walks.into_iter().zip(steps).enumerate() {
            if s.analysed {
                self.spent += 1;
            }
            for (b, block) in s.found {
                insert_block(&mut self.fronts[w.sc_index][b], block);
            }
            self.active[k] = w;
        }
        self.refill(window.max(1));
    }

    /// (analyses done, budget).
    pub fn progress(&self) -> (u64, u64) {
        (self.spent, self.budget)
    }

    /// The designs the polish offers to the archive: per SC, the combinations of the
    /// baselines' blocks whose weighted (communication, computation) no other combination
    /// beats, with their exact evaluations (`Evaluation::from_baselines` of the blocks'
    /// results, as the evaluator combines them).
    pub fn designs(&self, scenario: &Scenario, weights: &[f64]) -> Vec<(Design, Evaluation)> {
        let mut out = Vec::new();
        for (sc, fronts) in self.scs.iter().zip(&self.fronts) {
            out.extend(combine_blocks(scenario, sc, fronts, weights));
        }
        out
    }
}

/// The designs of `sc` from its baselines' fronts (`fronts[b]`: feasible blocks of baseline
/// b): the combinations of one block per baseline whose weighted (communication,
/// computation) no other combination beats (one per such pair), with their exact evaluations
/// (`Evaluation::from_baselines` of the blocks' results, as the evaluator combines them).
/// None when a baseline has no block.
pub fn combine_blocks(
    scenario: &Scenario,
    sc: &SensorConfig,
    fronts: &[Vec<Block>],
    weights: &[f64],
) -> Vec<(Design, Evaluation)> {
    let mut out = Vec::new();
    if fronts.iter().any(Vec::is_empty) {
        return out;
    }
    // Partial combinations: weighted sums so far and the chosen block per baseline.
    let mut combos: Vec<(f64, f64, Vec<usize>)> = vec![(0.0, 0.0, Vec::new())];
    for (b, front) in fronts.iter().enumerate() {
        let mut next = Vec::with_capacity(combos.len() * front.len());
        for (c, p, chosen) in &combos {
            for (k, block) in front.iter().enumerate() {
                let mut chosen = chosen.clone();
                chosen.push(k);
                next.push((
                    c + weights[b] * block.result.communication_cost as f64,
                    p + weights[b] * block.result.computation_complexity as f64,
                    chosen,
                ));
            }
        }
        next.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        let mut kept: Vec<(f64, f64, Vec<usize>)> = Vec::new();
        for x in next {
            if kept.last().is_none_or(|k| x.1 < k.1) {
                kept.push(x);
            }
        }
        combos = kept;
    }
    for (_, _, chosen) in combos {
        let blocks: Vec<&Block> = chosen.iter().zip(fronts).map(|(&k, f)| &f[k]).collect();
        let design = Design {
            sc: sc.clone(),
            topologies: blocks.iter().map(|b| b.topology.clone()).collect(),
        };
        let e = Evaluation::from_baselines(
            sc.cost(scenario),
            blocks.iter().map(|b| b.result.clone()).collect(),
            weights,
        );
        out.push((design, e));
    }
    out
}
