//! The topology polish that ends a multi-chain annealing run (docs/model.md, "Topology
//! polish").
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
//! is removed from that baseline. Every analysis is a step of its
//! own, so the annealer runs a window of walks in parallel and in a fixed order.

use crate::eval::{BaselineEvaluation, Evaluation, baseline_structure};
use crate::model::design::{LAYER_RANGE, missing_hardware};
use crate::model::{Design, Scenario, SensorConfig, Topology};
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

/// One MT bit: (layer, i, j), 0-based.
type Bit = (usize, usize, usize);

/// A baseline block found feasible, with its result.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    pub topology: Topology,
    pub result: BaselineEvaluation,
}

/// One thinning walk: an SC, hosts, and the bits still to try.
#[derive(Debug, Clone, PartialEq)]
pub struct Walk {
    /// Index of its SC in the polish's list.
    sc_index: usize,
    sc: SensorConfig,
    /// Per baseline, the current block.
    current: Vec<Topology>,
    /// Per baseline: its block with every measurement on was feasible (it is being thinned).
    live: Vec<bool>,
    /// Bits not tried yet, in the walk's random order (the tie-break of the greedy choice).
    untried: Vec<Bit>,
    /// The full block has been analysed.
    started: bool,
}

/// What one step of a walk did: whether it took an analysis (a step that changes no fusion
/// needs none), the design analysed with its evaluation when every baseline met its
/// requirement, and the blocks it found feasible (baseline index, block).
#[derive(Debug, Clone)]
pub struct WalkStep {
    pub analysed: bool,
    pub feasible: Option<(Design, Evaluation)>,
    pub found: Vec<(usize, Block)>,
}

/// Per baseline of a design, its result when it meets its requirement
/// ([`crate::eval::Evaluator::feasible_baselines`]).
pub type BaselineResults = Vec<Option<BaselineEvaluation>>;

impl Walk {
    /// A walk of `sc` under `host` in each of `baselines` baselines, drawing its order from
    /// `rng`.
    pub fn new(
        sc_index: usize,
        sc: &SensorConfig,
        host: &[usize],
        baselines: usize,
        rng: &mut impl Rng,
    ) -> Self {
        let n = sc.n();
        let mut t = Topology::empty(n);
        let mut untried = Vec::new();
        for layer in 0..3 {
            for i in 0..n {
                for j in 0..n {
                    if (layer == LAYER_RANGE || i != j)
                        && missing_hardware(sc, layer, i, j).is_none()
                    {
                        t.set_mt(layer, i, j, true);
                        untried.push((layer, i, j));
                    }
                }
            }
        }
        t.host = host.to_vec();
        untried.shuffle(rng);
        Self {
            sc_index,
            sc: sc.clone(),
            current: vec![t; baselines],
            live: vec![true; baselines],
            untried,
            started: false,
        }
    }

    /// No analysis is left: every bit was tried, or no baseline is being thinned.
    pub fn finished(&self) -> bool {
        self.started && (self.untried.is_empty() || !self.live.iter().any(|&l| l))
    }

    fn design(&self, topologies: Vec<Topology>) -> Design {
        Design {
            sc: self.sc.clone(),
            topologies,
        }
    }

    /// The next bit to try (index into `untried`) and the blocks without it: among the first
    /// [`CHOICE_WINDOW`] untried bits, the one whose removal saves the most weighted
    /// communication over the live baselines, then the most computation; the first in the
    /// walk's order among equals. Also whether the removal
    /// changes any fusion (computation unchanged in every live baseline means the same
    /// measurements are fused by the same filters, so the analysis would be the same).
    fn choose(&self, scenario: &Scenario, weights: &[f64]) -> (usize, Vec<Topology>, bool) {
        let costs = |t: &Topology| {
            let st = baseline_structure(scenario, &self.sc, t);
            (st.communication_cost, st.computation_complexity)
        };
        let now: Vec<(u64, u64)> = self.current.iter().map(costs).collect();
        let mut best: Option<(f64, f64, usize, Vec<Topology>, bool)> = None;
        for (k, &(layer, i, j)) in self.untried.iter().enumerate().take(CHOICE_WINDOW) {
            let mut cand = self.current.clone();
            let (mut comm, mut comp, mut changes) = (0.0, 0.0, false);
            for (b, t) in cand.iter_mut().enumerate() {
                if !self.live[b] {
                    continue;
                }
                t.set_mt(layer, i, j, false);
                let (c, p) = costs(t);
                comm += weights[b] * now[b].0.saturating_sub(c) as f64;
                comp += weights[b] * now[b].1.saturating_sub(p) as f64;
                changes |= p != now[b].1;
            }
            if best
                .as_ref()
                .is_none_or(|(bc, bp, ..)| comm > *bc || (comm == *bc && comp > *bp))
            {
                best = Some((comm, comp, k, cand, changes));
            }
        }
        match best {
            Some((_, _, k, cand, changes)) => (k, cand, changes),
            // Not reached: `step` is only called on an unfinished walk, which has a bit left.
            None => (0, self.current.clone(), false),
        }
    }

    /// Takes the walk's next analysis with `analyse`: the full block first, then one bit.
    /// Call only while `!finished()`.
    pub fn step(
        &mut self,
        scenario: &Scenario,
        weights: &[f64],
        analyse: impl FnOnce(&Design) -> BaselineResults,
    ) -> WalkStep {
        let design = if self.started {
            let (k, cand, changes) = self.choose(scenario, weights);
            self.untried.remove(k);
            if !changes {
                // The same fusions: feasibility and costs unchanged, nothing new to record.
                for (b, t) in cand.into_iter().enumerate() {
                    if self.live[b] {
                        self.current[b] = t;
                    }
                }
                return WalkStep {
                    analysed: false,
                    feasible: None,
                    found: Vec::new(),
                };
            }
            self.design(cand)
        } else {
            self.design(self.current.clone())
        };
        let results = analyse(&design);
        let mut found = Vec::new();
        for (b, r) in results.iter().enumerate() {
            if !self.started {
                self.live[b] = r.is_some();
            }
            if let (true, Some(r)) = (self.live[b], r) {
                self.current[b] = design.topologies[b].clone();
                found.push((
                    b,
                    Block {
                        topology: self.current[b].clone(),
                        result: r.clone(),
                    },
                ));
            }
        }
        self.started = true;
        let feasible = results.iter().all(Option::is_some).then(|| {
            let e = Evaluation::from_baselines(
                design.sc.cost(scenario),
                results.into_iter().flatten().collect(),
                weights,
            );
            (design, e)
        });
        WalkStep {
            analysed: true,
            feasible,
            found,
        }
    }
}

/// A host assignment that is a *grouping*: every host's own filter runs on itself, so the
/// UAVs fall into groups, each estimated on one of its members (every UAV hosting all and
/// every UAV its own host are groupings; two UAVs hosting each other are not).
pub(super) fn is_grouping(host: &[usize]) -> bool {
    host.iter().all(|&h| host.get(h) == Some(&h))
}

/// Every host assignment of `n` UAVs (`n^n` of them), in index order: assignment `a` hosts
/// UAV `i` on digit `i` of `a` in base `n`.
pub(super) fn every_host_assignment(n: usize) -> impl Iterator<Item = Vec<usize>> {
    (0..n.pow(n as u32)).map(move |a| (0..n).map(|i| (a / n.pow(i as u32)) % n).collect())
}

/// The SC can take a measurement between two UAVs (UWB on two of them, or vision on one of
/// at least two).
fn relative_hardware(sc: &SensorConfig) -> bool {
    let n = sc.n();
    (0..3).any(|layer| {
        (0..n).any(|i| (0..n).any(|j| i != j && missing_hardware(sc, layer, i, j).is_none()))
    })
}

/// Inserts `block` into a 2-D (communication, computation) front unless a block there is no
/// worse in both; drops the blocks it beats.
fn insert_block(front: &mut Vec<Block>, block: Block) {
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
            if fronts.iter().any(Vec::is_empty) {
                continue;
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
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::Evaluator;
    use crate::optimize::chain::stream;

    fn paper() -> Scenario {
        Scenario::from_toml_str(crate::model::scenario::PAPER_SCENARIO, "paper-3uav.toml")
            .expect("the embedded paper scenario parses")
    }

    /// A walk ends in a block from which no further measurement can be removed (checked by
    /// analysing every removal), and every block it reports is feasible by a fresh analysis.
    #[test]
    fn a_walk_ends_at_a_minimal_feasible_block() {
        let s = paper();
        let w = s.normalized_weights();
        let mut ev = Evaluator::new(&s);
        let sc = SensorConfig {
            gnss: vec![3, 3, 3],
            uwb: vec![2, 2, 2],
            vision: vec![1, 0, 2],
        };
        for host in [vec![0, 0, 0], vec![0, 1, 2], vec![1, 1, 2]] {
            let mut walk = Walk::new(0, &sc, &host, 2, &mut stream(3, 0));
            let mut found = Vec::new();
            while !walk.finished() {
                let step = walk.step(&s, &w, |d| ev.feasible_baselines(d));
                found.extend(step.found);
            }
            if host == [0, 0, 0] {
                // This SC's richest completion (centralized) meets both requirements, so the
                // walk thins both baselines and removes something.
                assert_eq!(walk.live, vec![true, true]);
                assert!(found.len() > 2, "{} blocks", found.len());
            }
            let mut check = Evaluator::new(&s);
            for (b, block) in &found {
                let mut d = Design {
                    sc: sc.clone(),
                    topologies: vec![block.topology.clone(); 2],
                };
                d.topologies[*b] = block.topology.clone();
                let e = check.evaluate(&d);
                assert!(e.baselines[*b].feasible());
                assert_eq!(e.baselines[*b], block.result);
            }
            for b in 0..2 {
                if !walk.live[b] {
                    continue;
                }
                let t = &walk.current[b];
                for layer in 0..3 {
                    for i in 0..3 {
                        for j in 0..3 {
                            if !t.mt(layer, i, j) {
                                continue;
                            }
                            let mut thinner = t.clone();
                            thinner.set_mt(layer, i, j, false);
                            let cost = |t: &Topology| {
                                baseline_structure(&s, &sc, t).computation_complexity
                            };
                            if cost(&thinner) == cost(t) {
                                continue; // the same fusions
                            }
                            let mut d = Design {
                                sc: sc.clone(),
                                topologies: vec![t.clone(); 2],
                            };
                            d.topologies[b] = thinner;
                            assert!(
                                !check.evaluate(&d).baselines[b].feasible(),
                                "hosts {host:?}, baseline {b}: bit {layer},{i},{j} could go"
                            );
                        }
                    }
                }
            }
        }
    }

    /// Every combination offered is a design whose fresh evaluation gives the same numbers;
    /// an extra SC, which no member has, is walked too.
    #[test]
    fn combined_designs_evaluate_to_their_numbers() {
        let s = paper();
        let w = s.normalized_weights();
        let mut ev = Evaluator::new(&s);
        let richest = Design::richest(&s);
        let e = ev.evaluate(&richest);
        // A 2100-cost SC of a long run's front.
        let extra = SensorConfig {
            gnss: vec![3, 3, 3],
            uwb: vec![2, 2, 2],
            vision: vec![1, 0, 1],
        };
        let extras = [extra.clone(), richest.sc.clone()];
        let mut p = Polish::new(&s, &[(&richest, &e)], &extras, 8, 400, 4, &mut stream(1, 0));
        assert_eq!(p.scs, vec![richest.sc.clone(), extra.clone()]);
        while !p.finished() {
            let mut walks = p.next_walks();
            let steps: Vec<WalkStep> = walks
                .iter_mut()
                .map(|walk| walk.step(&s, &w, |d| ev.feasible_baselines(d)))
                .collect();
            p.commit(walks, steps, 4);
        }
        assert!(p.spent <= 400);
        let designs = p.designs(&s, &w);
        assert!(designs.len() > 1, "{} designs", designs.len());
        assert!(designs.iter().any(|(d, _)| d.sc == extra));
        let mut check = Evaluator::new(&s);
        for (d, e) in designs {
            let fresh = check.evaluate(&d);
            assert!(fresh.feasible());
            assert_eq!(
                fresh.objectives().map(f64::to_bits),
                e.objectives().map(f64::to_bits)
            );
        }
    }

    /// The host assignment of every walk of `p`, in start order.
    fn queued_hosts(p: &Polish) -> Vec<Vec<usize>> {
        p.active
            .iter()
            .chain(&p.queue)
            .map(|w| w.current[0].host.clone())
            .collect()
    }

    /// An SC that cannot measure between UAVs: GNSS, and UWB on one UAV only.
    fn uncoupled() -> SensorConfig {
        SensorConfig {
            gnss: vec![2, 1, 3],
            uwb: vec![0, 0, 1],
            vision: vec![0, 0, 0],
        }
    }

    /// An SC's host assignments (no members here): every UAV hosting all, every UAV its own
    /// host, then the groupings before any other assignment, none twice. The counts of
    /// groupings (idempotent maps, 10 at N = 3 and 41 at N = 4) are the known sequence
    /// 1, 3, 10, 41, 196; beyond N = 5 the assignments are drawn at random, the groupings
    /// among them first.
    #[test]
    fn host_assignments_try_groupings_first() {
        let s = paper();
        for (n, groupings) in [(3usize, Some(10usize)), (4, Some(41)), (7, None)] {
            let sc = SensorConfig {
                gnss: vec![1; n],
                uwb: vec![1; n],
                vision: vec![0; n],
            };
            let p = Polish::new(&s, &[], &[sc], 8, 10_000, 1, &mut stream(5, 0));
            let hosts = queued_hosts(&p);
            assert_eq!(hosts.len(), HOSTS_PER_SC.min(n.pow(n as u32)), "N = {n}");
            for (u, h) in hosts.iter().take(n).enumerate() {
                assert_eq!(*h, vec![u; n], "N = {n}");
            }
            assert_eq!(hosts[n], (0..n).collect::<Vec<_>>(), "N = {n}");
            let mut distinct = hosts.clone();
            distinct.sort();
            distinct.dedup();
            assert_eq!(distinct.len(), hosts.len(), "N = {n}");
            let grouping = |h: &Vec<usize>| h.iter().all(|&x| h[x] == x);
            let first_other = hosts.iter().position(|h| !grouping(h));
            if let Some(count) = groupings {
                assert_eq!(
                    first_other.unwrap_or(hosts.len()),
                    count.min(hosts.len()),
                    "N = {n}"
                );
            }
            assert!(
                hosts[first_other.unwrap_or(hosts.len())..]
                    .iter()
                    .all(|h| !grouping(h)),
                "N = {n}"
            );
        }
    }

    /// An SC that cannot measure between UAVs is walked under every UAV its own host only;
    /// one UWB more (on a second UAV) or one camera gives it every host assignment again.
    #[test]
    fn an_sc_without_relative_measurements_is_walked_decentralized_only() {
        let s = paper();
        let alone = uncoupled();
        let mut uwb = alone.clone();
        uwb.uwb[0] = 1;
        let mut camera = alone.clone();
        camera.vision[1] = 1;
        for (sc, walks) in [(alone, 1), (uwb, 27), (camera, 27)] {
            let p = Polish::new(
                &s,
                &[],
                std::slice::from_ref(&sc),
                8,
                10_000,
                1,
                &mut stream(2, 0),
            );
            let hosts = queued_hosts(&p);
            assert_eq!(hosts.len(), walks, "{sc:?}");
            assert_eq!(
                hosts[0],
                if walks == 1 {
                    vec![0, 1, 2]
                } else {
                    vec![0, 0, 0]
                }
            );
        }
    }

    /// The reason for the rule above: without a measurement between UAVs, every host
    /// assignment gives the same ratios as every UAV its own host, and no less communication
    /// or computation (all 27 at N = 3, every measurement the hardware allows).
    #[test]
    fn without_relative_measurements_every_host_is_no_better_than_its_own() {
        let s = paper();
        let sc = uncoupled();
        let mut ev = Evaluator::new(&s);
        let design = |host: Vec<usize>| {
            let w = Walk::new(0, &sc, &host, 2, &mut stream(1, 0));
            Design {
                sc: sc.clone(),
                topologies: w.current,
            }
        };
        let own = ev.evaluate(&design(vec![0, 1, 2]));
        for a in 0..27 {
            let host = vec![a % 3, (a / 3) % 3, a / 9];
            let e = ev.evaluate(&design(host.clone()));
            for (b, o) in e.baselines.iter().zip(&own.baselines) {
                assert!(b.communication_cost >= o.communication_cost, "{host:?}");
                assert!(
                    b.computation_complexity >= o.computation_complexity,
                    "{host:?}"
                );
                for (r, q) in b.uav_ratio.iter().zip(&o.uav_ratio) {
                    assert!((r - q).abs() <= 1e-9 * q.abs(), "{host:?}: {r} against {q}");
                }
            }
        }
    }
}
