//! The paper's Algorithm 1 (MODEL.md §6), one candidate per [`Annealer::step`] so a caller can
//! pause, snapshot or stop between candidates. Timing never touches the random stream: the
//! same scenario, seed, operator and warm start give the same archive.
//!
//! Start-up (documented deviation: the paper redraws random designs until one is feasible,
//! which almost never happens here):
//! 1. The richest design ([`Design::richest`]) is evaluated; if it is infeasible, no design
//!    is feasible and [`AnnealError::Infeasible`] reports its worst ratio per baseline.
//! 2. `normalization_samples` (at least 1) feasible designs are drawn by *random draw and
//!    repair*: a uniformly random genome is evaluated; while it is infeasible, a few random
//!    *enrichments* are applied (raise one sensor level by one, fit UWB on a UAV, switch a
//!    measurement on whose hardware is fitted, merge two filters of a baseline into one),
//!    `1 + (available enrichments) / 10` per round, and it is evaluated again. Every
//!    enrichment strictly increases the richness (levels, bits on, fewer filters), so the
//!    repair ends, at the latest at a design with everything on and one filter, which has
//!    the richest design's covariance and is feasible.
//! 3. Energy weights: 1 / the sample standard deviation of each objective over those
//!    designs (1 / max(|mean|, 1) when the deviation is 0 or there is one sample).
//! 4. The samples (and the warm-start designs) are offered to the archive; the current design
//!    is the first sample, or a random archive member when warm-started.

use super::Solution;
use super::archive::Archive;
use super::encoding::{Encoding, GeneKind};
use super::evaluation::SplitEvaluator;
use super::hypervolume::hypervolume;
use super::neighbourhood::neighbour;
use super::reference::reference_point;
use super::store::{DEFAULT_STORE_BYTES, Store};
use crate::eval::{Evaluation, Evaluator};
use crate::model::{Design, Neighbourhood, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Largest number of temperature levels (guards a cooling factor outside (0, 1)).
const MAX_LEVELS: usize = 1_000_000;

/// Why a run cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnnealError {
    /// Even the richest design misses a requirement: no design is feasible.
    #[error("no design can meet the requirements: the richest design's worst ratio is {}", fmt_ratios(.worst_ratio))]
    Infeasible {
        /// The richest design's worst ratio per baseline (> 1 means missed).
        worst_ratio: Vec<f64>,
    },
}

fn fmt_ratios(r: &[f64]) -> String {
    r.iter()
        .enumerate()
        .map(|(b, x)| format!("baseline {}: {x:.4}", b + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Every evaluation, start-up included.
    pub evaluations: u64,
    /// Candidates of the annealing loop.
    pub candidates: u64,
    /// Feasible candidates.
    pub feasible: u64,
    /// Accepted candidates (entered the archive, or passed the Metropolis test).
    pub accepted: u64,
    /// Candidates that entered the archive.
    pub insertions: u64,
    /// Candidates whose decoded design equals the current one.
    pub unchanged: u64,
}

impl Stats {
    /// Feasible candidates / candidates (0 before the first).
    pub fn feasible_rate(&self) -> f64 {
        ratio(self.feasible, self.candidates)
    }

    /// Accepted candidates / candidates (0 before the first).
    pub fn acceptance_rate(&self) -> f64 {
        ratio(self.accepted, self.candidates)
    }
}

fn ratio(a: u64, b: u64) -> f64 {
    if b == 0 { 0.0 } else { a as f64 / b as f64 }
}

/// One run of the annealer.
#[derive(Debug)]
pub struct Annealer {
    scenario: Scenario,
    encoding: Encoding,
    evaluator: SplitEvaluator,
    rng: ChaCha8Rng,
    neighbourhood: Neighbourhood,
    store: Store,
    archive: Archive<Solution>,
    current: Vec<u8>,
    current_canonical: Vec<u8>,
    current_energy: f64,
    energy_weights: [f64; 3],
    temperature: f64,
    level: usize,
    total_levels: usize,
    inner: usize,
    finished: bool,
    stats: Stats,
    reference_point: [f64; 3],
}

impl Annealer {
    /// Starts a run (start-up steps 1 to 4 of the module documentation).
    pub fn new(
        scenario: &Scenario,
        seed: u64,
        neighbourhood: Neighbourhood,
    ) -> Result<Self, AnnealError> {
        Self::warm_started(
            scenario,
            seed,
            neighbourhood,
            &[],
            Store::new(scenario, DEFAULT_STORE_BYTES),
        )
    }

    /// Starts a run whose archive is seeded with `warm_start` designs (re-evaluated under
    /// `scenario`) and which records into `store` (retargeted to `scenario` by the caller).
    pub fn warm_started(
        scenario: &Scenario,
        seed: u64,
        neighbourhood: Neighbourhood,
        warm_start: &[Design],
        store: Store,
    ) -> Result<Self, AnnealError> {
        check_satisfiable(scenario)?;
        let evaluator = SplitEvaluator::new(scenario);
        let settings = &scenario.optimizer;
        let total_levels = count_levels(
            settings.initial_temperature,
            settings.min_temperature,
            settings.cooling,
        );
        let encoding = Encoding::new(scenario);
        let mut a = Self {
            scenario: scenario.clone(),
            encoding,
            evaluator,
            rng: ChaCha8Rng::seed_from_u64(seed),
            neighbourhood,
            store,
            archive: Archive::new(),
            current: Vec::new(),
            current_canonical: Vec::new(),
            current_energy: 0.0,
            energy_weights: [1.0; 3],
            temperature: settings.initial_temperature,
            level: 0,
            total_levels,
            inner: 0,
            finished: total_levels == 0,
            stats: Stats {
                evaluations: 1,
                ..Stats::default()
            },
            reference_point: reference_point(scenario),
        };
        let mut warm = Vec::new();
        for d in warm_start {
            if d.sc.n() != scenario.n() || d.topologies.len() != scenario.baselines.len() {
                continue;
            }
            let genome = a.encoding.encode(d);
            let (canonical, evaluation) = a.evaluate(&genome);
            warm.push((canonical, evaluation));
        }
        let count = settings.normalization_samples.max(1);
        let mut samples = Vec::with_capacity(count);
        for _ in 0..count {
            samples.push(a.random_feasible());
        }
        a.energy_weights = energy_weights(&samples);
        for (g, e) in warm.into_iter().chain(samples.iter().cloned()) {
            a.offer(g, e);
        }
        let (genome, evaluation) = if !warm_start.is_empty() && !a.archive.is_empty() {
            let k = a.rng.random_range(0..a.archive.len());
            let m = &a.archive.members()[k].item;
            (m.genome.clone(), m.evaluation.clone())
        } else {
            samples.swap_remove(0)
        };
        a.set_current(genome, &evaluation);
        Ok(a)
    }

    /// Evaluates a genome, records it in the store; returns the canonical genome.
    fn evaluate(&mut self, genome: &[u8]) -> (Vec<u8>, Evaluation) {
        let design = self.encoding.decode(genome);
        let evaluation = self.evaluator.evaluate(&design);
        self.stats.evaluations += 1;
        let canonical = self.encoding.encode(&design);
        self.store.record(&canonical, &evaluation);
        (canonical, evaluation)
    }

    /// Offers an evaluated (canonical) genome to the archive.
    fn offer(&mut self, genome: Vec<u8>, evaluation: Evaluation) -> bool {
        let design = self.encoding.decode(&genome);
        let obj = evaluation.objectives();
        let feasible = evaluation.feasible();
        self.archive
            .insert(
                obj,
                feasible,
                Solution {
                    genome,
                    design,
                    evaluation,
                },
            )
            .entered()
    }

    fn set_current(&mut self, genome: Vec<u8>, evaluation: &Evaluation) {
        self.current_canonical = self.encoding.canonical(&genome);
        self.current = genome;
        self.current_energy = self.energy(evaluation.objectives());
    }

    fn energy(&self, obj: [f64; 3]) -> f64 {
        (0..3).map(|k| self.energy_weights[k] * obj[k]).sum()
    }

    /// A random feasible design by random draw and repair.
    fn random_feasible(&mut self) -> (Vec<u8>, Evaluation) {
        let mut genome = self.encoding.random(&mut self.rng);
        loop {
            let (canonical, evaluation) = self.evaluate(&genome);
            if evaluation.feasible() {
                return (canonical, evaluation);
            }
            // Enrich the raw genome (not the canonical one): a UWB presence bit set while the
            // common level is still 0 must survive until the level is raised.
            let moves = enrichments(&self.encoding, &genome);
            if moves.is_empty() {
                // Everything on and one filter per baseline: the richest design's covariance,
                // which was checked feasible; reached only if the evaluator disagrees.
                let design = Design::richest(&self.scenario);
                let g = self.encoding.encode(&design);
                return self.evaluate(&g);
            }
            let rounds = 1 + moves.len() / 10;
            let mut moves = moves;
            for _ in 0..rounds.min(moves.len()) {
                let k = self.rng.random_range(0..moves.len());
                let m = moves.swap_remove(k);
                apply_enrichment(&self.encoding, &mut genome, m);
            }
        }
    }

    /// One candidate of the annealing loop; false once the schedule has ended.
    pub fn step(&mut self) -> bool {
        if self.finished {
            return false;
        }
        let candidate = neighbour(
            self.neighbourhood,
            &self.encoding,
            &self.current,
            self.scenario.optimizer.p_nbhd,
            &mut self.rng,
        );
        let design = self.encoding.decode(&candidate);
        let evaluation = self.evaluator.evaluate(&design);
        self.stats.evaluations += 1;
        self.stats.candidates += 1;
        let canonical = self.encoding.encode(&design);
        self.store.record(&canonical, &evaluation);
        if canonical == self.current_canonical {
            self.stats.unchanged += 1;
        }
        if evaluation.feasible() {
            self.stats.feasible += 1;
            let obj = evaluation.objectives();
            let e_new = self.energy(obj);
            let entered = self
                .archive
                .insert(
                    obj,
                    true,
                    Solution {
                        genome: candidate.clone(),
                        design,
                        evaluation,
                    },
                )
                .entered();
            let accept = if entered {
                self.stats.insertions += 1;
                true
            } else {
                let delta: f64 = self.rng.random();
                delta < (-(e_new - self.current_energy) / self.temperature).exp()
            };
            if accept {
                self.stats.accepted += 1;
                self.current = candidate;
                self.current_canonical = canonical;
                self.current_energy = e_new;
            }
        }
        self.inner += 1;
        if self.inner >= self.scenario.optimizer.inner_iterations.max(1) {
            self.cool();
        }
        true
    }

    fn cool(&mut self) {
        self.inner = 0;
        self.level += 1;
        self.temperature *= self.scenario.optimizer.cooling;
        if self.level >= self.total_levels {
            self.finished = true;
            return;
        }
        if !self.archive.is_empty() {
            let k = self.rng.random_range(0..self.archive.len());
            let m = &self.archive.members()[k].item;
            let (g, e) = (m.genome.clone(), m.evaluation.clone());
            self.set_current(g, &e);
        }
    }

    /// Runs the schedule to its end.
    pub fn run(&mut self) {
        while self.step() {}
    }

    /// The schedule has ended (T < min_temperature).
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// The current temperature.
    pub fn temperature(&self) -> f64 {
        self.temperature
    }

    /// Temperature levels completed.
    pub fn level(&self) -> usize {
        self.level
    }

    /// Temperature levels of the whole schedule (those with T >= min_temperature).
    pub fn total_levels(&self) -> usize {
        self.total_levels
    }

    /// Candidates of the whole schedule.
    pub fn total_candidates(&self) -> u64 {
        (self.total_levels * self.scenario.optimizer.inner_iterations.max(1)) as u64
    }

    /// The counters.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The archive.
    pub fn archive(&self) -> &Archive<Solution> {
        &self.archive
    }

    /// The energy weights (1 / standard deviation of each objective).
    pub fn energy_weights(&self) -> [f64; 3] {
        self.energy_weights
    }

    /// The hypervolume reference point ([`reference_point`]).
    pub fn reference_point(&self) -> [f64; 3] {
        self.reference_point
    }

    /// The archive's hypervolume against the reference point.
    pub fn hypervolume(&self) -> f64 {
        hypervolume(&self.archive.points(), self.reference_point)
    }

    /// The scenario of the run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Every design evaluated so far.
    pub fn store(&self) -> &Store {
        &self.store
    }

    /// Ends the run, giving back its store.
    pub fn into_store(self) -> Store {
        self.store
    }
}

/// Whether any design can be feasible: the richest design ([`Design::richest`]) is evaluated;
/// when it misses a requirement, so does every design, and the error gives its worst ratio
/// per baseline.
pub fn check_satisfiable(scenario: &Scenario) -> Result<(), AnnealError> {
    check_satisfiable_with(&mut Evaluator::new(scenario))
}

fn check_satisfiable_with(evaluator: &mut Evaluator) -> Result<(), AnnealError> {
    let design = Design::richest(evaluator.scenario());
    let richest = evaluator.evaluate(&design);
    if richest.feasible() {
        Ok(())
    } else {
        Err(AnnealError::Infeasible {
            worst_ratio: richest.baselines.iter().map(|b| b.worst_ratio).collect(),
        })
    }
}

/// Number of temperature levels T0, T0 c, T0 c², … that are >= `t_min`.
pub fn count_levels(t0: f64, t_min: f64, cooling: f64) -> usize {
    if !(t0.is_finite() && t_min > 0.0 && cooling > 0.0 && cooling < 1.0) {
        return usize::from(t0 >= t_min);
    }
    let mut t = t0;
    let mut levels = 0;
    while t >= t_min && levels < MAX_LEVELS {
        levels += 1;
        t *= cooling;
    }
    levels
}

/// 1 / sample standard deviation of each objective (1 / max(|mean|, 1) when degenerate).
fn energy_weights(samples: &[(Vec<u8>, Evaluation)]) -> [f64; 3] {
    let n = samples.len() as f64;
    let mut w = [1.0; 3];
    for (k, wk) in w.iter_mut().enumerate() {
        let xs: Vec<f64> = samples.iter().map(|(_, e)| e.objectives()[k]).collect();
        let mean = xs.iter().sum::<f64>() / n.max(1.0);
        let var = if samples.len() > 1 {
            xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        let sd = var.sqrt();
        *wk = if sd > 0.0 && sd.is_finite() {
            1.0 / sd
        } else {
            1.0 / mean.abs().max(1.0)
        };
    }
    w
}

/// One enrichment of a genome.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Enrichment {
    /// Set gene `g` to `value` (a higher level, UWB fitted, a measurement on).
    Set { g: usize, value: u8 },
    /// In baseline `b`, move every UAV hosted by `from` to `to`.
    Merge { b: usize, from: u8, to: u8 },
}

/// The enrichments available on a genome.
fn enrichments(encoding: &Encoding, genome: &[u8]) -> Vec<Enrichment> {
    let mut out = Vec::new();
    for (g, k) in encoding.kinds().iter().enumerate() {
        let top = encoding.cardinality(g).saturating_sub(1);
        match *k {
            GeneKind::GnssLevel(_) | GeneKind::VisionLevel(_) | GeneKind::UwbLevel
                if genome[g] < top =>
            {
                out.push(Enrichment::Set {
                    g,
                    value: genome[g] + 1,
                });
            }
            GeneKind::UwbPresence(_) if genome[g] == 0 => {
                out.push(Enrichment::Set { g, value: 1 });
            }
            GeneKind::Mt { .. } if genome[g] == 0 && encoding.is_live(genome, g) => {
                out.push(Enrichment::Set { g, value: 1 });
            }
            _ => {}
        }
    }
    let n = encoding.n();
    for b in 0..encoding.baselines() {
        let at = encoding.host_offset(b);
        let mut hosts: Vec<u8> = genome[at..at + n].to_vec();
        hosts.sort_unstable();
        hosts.dedup();
        for &from in &hosts {
            for &to in &hosts {
                if from != to {
                    out.push(Enrichment::Merge { b, from, to });
                }
            }
        }
    }
    out
}

fn apply_enrichment(encoding: &Encoding, genome: &mut [u8], m: Enrichment) {
    match m {
        Enrichment::Set { g, value } => genome[g] = genome[g].max(value),
        Enrichment::Merge { b, from, to } => {
            let at = encoding.host_offset(b);
            for h in &mut genome[at..at + encoding.n()] {
                if *h == from {
                    *h = to;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_schedule_has_149_levels() {
        assert_eq!(count_levels(1000.0, 0.5, 0.95), 149);
        assert_eq!(count_levels(1.0, 2.0, 0.95), 0);
        assert_eq!(count_levels(1.0, 1.0, 1.5), 1);
    }

    #[test]
    fn repair_reaches_feasible_designs() {
        let s = Scenario::paper();
        let mut s2 = s.clone();
        s2.optimizer.normalization_samples = 3;
        s2.optimizer.initial_temperature = 1.0;
        s2.optimizer.min_temperature = 1.0;
        s2.optimizer.inner_iterations = 5;
        let mut a = match Annealer::new(&s2, 7, Neighbourhood::Adaptive) {
            Ok(a) => a,
            Err(e) => panic!("{e}"),
        };
        assert!(!a.archive().is_empty());
        assert!(
            a.archive()
                .members()
                .iter()
                .all(|m| m.item.evaluation.feasible())
        );
        a.run();
        assert!(a.finished());
        assert_eq!(a.stats().candidates, 5);
    }

    #[test]
    fn impossible_requirement_is_reported() {
        let mut s = Scenario::paper();
        s.baselines[1].requirement = [1e-6; 6];
        match Annealer::new(&s, 1, Neighbourhood::Paper) {
            Err(AnnealError::Infeasible { worst_ratio }) => {
                assert_eq!(worst_ratio.len(), 2);
                assert!(worst_ratio[1] > 1.0);
                assert!(worst_ratio[0] <= 1.0);
            }
            other => panic!("expected Infeasible, got {other:?}"),
        }
    }
}
