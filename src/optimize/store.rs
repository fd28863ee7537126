//! Every design evaluated in a run, kept compactly so that the front can be recomputed for an
//! edited scenario without running the optimizer again.
//!
//! Per distinct design (canonical genome): the genome bytes, and per baseline the
//! communication cost (u32), the computation complexity (u64) and each UAV's worst ratio
//! (f64; the baseline's worst ratio is their maximum, exactly as the evaluator computes it).
//! The sensor cost is recomputed from the genome, and the weighted objectives from the
//! per-baseline values, so edited weights and costs give the exact front.
//!
//! Requirement edits: the ratio is `λmax(W P W)` (or `max P_dd / req_d`), so scaling a
//! baseline's requirement uniformly by `s` divides every ratio by `s`, for both criteria; that
//! is applied in place. Any other change of a requirement or criterion, or of the dynamics,
//! agents or sensor variances, re-evaluates the stored designs with a new
//! [`crate::eval::Evaluator`] (exact, slower).

use super::Solution;
use super::archive::Archive;
use super::encoding::Encoding;
use crate::eval::{CancelFlag, Evaluation, Evaluator, is_cancelled};
use crate::model::Scenario;
use std::collections::HashMap;
use std::hash::{DefaultHasher, Hash, Hasher};

/// Default memory bound of a store: 256 MiB.
pub const DEFAULT_STORE_BYTES: usize = 256 << 20;

/// Why a store cannot serve a scenario.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StoreError {
    /// The genome layout differs (number of UAVs, baselines or sensor levels).
    #[error(
        "the edited scenario has a different shape (UAVs, baselines or sensor levels): \
         the stored designs do not apply"
    )]
    Incompatible,
}

/// The stored designs of a run.
#[derive(Debug, Clone)]
pub struct Store {
    scenario: Scenario,
    encoding: Encoding,
    max_designs: usize,
    genomes: Vec<u8>,
    comm: Vec<u32>,
    comp: Vec<u64>,
    ratios: Vec<f64>,
    heads: HashMap<u64, u32>,
    next: Vec<u32>,
    dropped: u64,
}

const NONE: u32 = u32::MAX;

fn hash_of(genome: &[u8]) -> u64 {
    let mut h = DefaultHasher::new();
    genome.hash(&mut h);
    h.finish()
}

/// How a baseline's stored ratios carry over to an edited scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Carry {
    Scale(f64),
    Reevaluate,
}

impl Store {
    /// An empty store for `scenario`, holding at most `max_bytes / bytes_per_design` designs.
    pub fn new(scenario: &Scenario, max_bytes: usize) -> Self {
        let encoding = Encoding::new(scenario);
        let mut s = Self {
            scenario: scenario.clone(),
            encoding,
            max_designs: 0,
            genomes: Vec::new(),
            comm: Vec::new(),
            comp: Vec::new(),
            ratios: Vec::new(),
            heads: HashMap::new(),
            next: Vec::new(),
            dropped: 0,
        };
        s.max_designs = (max_bytes / s.bytes_per_design()).min(NONE as usize - 1);
        s
    }

    /// The state bytes kept per design: genome, per-baseline values, the index (an estimate of
    /// the hash map's share included).
    pub fn bytes_per_design(&self) -> usize {
        let nb = self.scenario.baselines.len();
        let n = self.scenario.n();
        self.encoding.len() + nb * (4 + 8) + nb * n * 8 + 4 + 24
    }

    /// The scenario the stored ratios refer to.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Number of stored designs.
    pub fn len(&self) -> usize {
        self.next.len()
    }

    /// Nothing stored.
    pub fn is_empty(&self) -> bool {
        self.next.is_empty()
    }

    /// Designs not stored because the memory bound was reached.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// The largest number of designs the store keeps.
    pub fn capacity(&self) -> usize {
        self.max_designs
    }

    /// The stored canonical genomes, in the order they were first stored.
    pub fn genomes(&self) -> impl Iterator<Item = &[u8]> {
        (0..self.len()).map(|k| self.genome(k))
    }

    fn genome(&self, k: usize) -> &[u8] {
        let l = self.encoding.len();
        &self.genomes[k * l..(k + 1) * l]
    }

    fn find(&self, genome: &[u8], h: u64) -> Option<usize> {
        let mut k = self.heads.get(&h).copied().unwrap_or(NONE);
        while k != NONE {
            if self.genome(k as usize) == genome {
                return Some(k as usize);
            }
            k = self.next[k as usize];
        }
        None
    }

    /// Whether the design with this canonical genome is stored.
    pub fn contains(&self, canonical: &[u8]) -> bool {
        self.find(canonical, hash_of(canonical)).is_some()
    }

    /// Records an evaluated design by its canonical genome ([`Encoding::canonical`]); returns
    /// true when it was new and stored.
    pub fn record(&mut self, canonical: &[u8], evaluation: &Evaluation) -> bool {
        if canonical.len() != self.encoding.len() {
            return false;
        }
        let h = hash_of(canonical);
        if self.find(canonical, h).is_some() {
            return false;
        }
        if self.len() >= self.max_designs {
            self.dropped += 1;
            return false;
        }
        let k = self.len() as u32;
        self.genomes.extend_from_slice(canonical);
        for b in &evaluation.baselines {
            self.comm
                .push(u32::try_from(b.communication_cost).unwrap_or(u32::MAX));
            self.comp.push(b.computation_complexity);
            self.ratios.extend_from_slice(&b.uav_ratio);
        }
        let prev = self.heads.insert(h, k).unwrap_or(NONE);
        self.next.push(prev);
        true
    }

    /// Rewrites the stored ratios for `scenario` (see the module documentation) and makes it
    /// the store's scenario.
    pub fn retarget(&mut self, scenario: &Scenario) -> Result<(), StoreError> {
        let old = &self.scenario;
        if Encoding::new(scenario) != self.encoding {
            return Err(StoreError::Incompatible);
        }
        let physics_same = old.dynamics == scenario.dynamics
            && old.agents == scenario.agents
            && old.sensors.gnss.reference_variance == scenario.sensors.gnss.reference_variance
            && old.sensors.uwb.reference_variance == scenario.sensors.uwb.reference_variance
            && old.sensors.vision.reference_variance == scenario.sensors.vision.reference_variance;
        let carry: Vec<Carry> = old
            .baselines
            .iter()
            .zip(&scenario.baselines)
            .map(|(o, n)| {
                if !physics_same || o.criterion != n.criterion {
                    return Carry::Reevaluate;
                }
                let s = n.requirement[0] / o.requirement[0];
                let uniform = (0..6).all(|d| {
                    let expect = s * o.requirement[d];
                    (n.requirement[d] - expect).abs() <= 1e-12 * n.requirement[d].abs()
                });
                if uniform {
                    Carry::Scale(s)
                } else {
                    Carry::Reevaluate
                }
            })
            .collect();
        let n = scenario.n();
        let nb = scenario.baselines.len();
        if carry.contains(&Carry::Reevaluate) {
            let mut evaluator = Evaluator::new(scenario);
            for k in 0..self.len() {
                let design = self.encoding.decode(self.genome(k));
                let e = evaluator.evaluate(&design);
                for (b, be) in e.baselines.iter().enumerate() {
                    let at = (k * nb + b) * n;
                    self.ratios[at..at + n].copy_from_slice(&be.uav_ratio);
                }
            }
        } else {
            for (b, c) in carry.iter().enumerate() {
                if let Carry::Scale(s) = *c
                    && s != 1.0
                {
                    for k in 0..self.len() {
                        let at = (k * nb + b) * n;
                        for r in &mut self.ratios[at..at + n] {
                            *r /= s;
                        }
                    }
                }
            }
        }
        self.scenario = scenario.clone();
        Ok(())
    }

    /// The objective vector and feasibility of stored design `k` under the store's scenario.
    fn objectives(&self, k: usize, weights: &[f64]) -> ([f64; 3], bool) {
        let n = self.scenario.n();
        let nb = self.scenario.baselines.len();
        let design = self.encoding.decode(self.genome(k));
        let cost = design.sc.cost(&self.scenario);
        let comm: f64 = (0..nb)
            .zip(weights)
            .map(|(b, w)| w * f64::from(self.comm[k * nb + b]))
            .sum();
        let comp: f64 = (0..nb)
            .zip(weights)
            .map(|(b, w)| w * self.comp[k * nb + b] as f64)
            .sum();
        let feasible = (0..nb).all(|b| {
            let at = (k * nb + b) * n;
            let worst = self.ratios[at..at + n]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            worst <= 1.0
        });
        ([cost, comm, comp], feasible)
    }

    /// The Pareto front of the stored designs under the store's scenario, each member fully
    /// evaluated (architectures, variances) by a fresh evaluator. Members are in the order in
    /// which they were first stored.
    pub fn front(&self) -> Vec<Solution> {
        self.front_with(None)
    }

    /// [`Store::front`], or `None` when `flag` is set before the evaluations end.
    pub fn front_cancellable(&self, flag: &CancelFlag) -> Option<Vec<Solution>> {
        let run = std::panic::AssertUnwindSafe(|| self.front_with(Some(flag.clone())));
        match std::panic::catch_unwind(run) {
            Ok(front) => Some(front),
            Err(p) if is_cancelled(p.as_ref()) => None,
            Err(p) => std::panic::resume_unwind(p),
        }
    }

    /// The front, its members evaluated by an evaluator with `cancel`.
    fn front_with(&self, cancel: Option<CancelFlag>) -> Vec<Solution> {
        let weights = self.scenario.normalized_weights();
        let mut archive: Archive<usize> = Archive::new();
        for k in 0..self.len() {
            let (obj, feasible) = self.objectives(k, &weights);
            archive.insert(obj, feasible, k);
        }
        let mut idx: Vec<usize> = archive.members().iter().map(|m| m.item).collect();
        idx.sort_unstable();
        let mut evaluator = Evaluator::new(&self.scenario);
        evaluator.set_cancel(cancel);
        idx.into_iter()
            .map(|k| {
                let genome = self.genome(k).to_vec();
                let design = self.encoding.decode(&genome);
                let evaluation = evaluator.evaluate(&design);
                Solution {
                    genome,
                    design,
                    evaluation,
                }
            })
            .collect()
    }

    /// The front of the stored designs under an edited `scenario` (weights, costs,
    /// requirements), computed on a copy of the store.
    pub fn front_for(&self, scenario: &Scenario) -> Result<Vec<Solution>, StoreError> {
        let mut copy = self.clone();
        copy.retarget(scenario)?;
        Ok(copy.front())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn a_cancelled_front_is_none_and_an_uncancelled_one_is_the_front() {
        let s = Scenario::paper();
        let e = Encoding::new(&s);
        let mut store = Store::new(&s, DEFAULT_STORE_BYTES);
        let mut ev = Evaluator::new(&s);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let richest = e.encode(&crate::model::Design::richest(&s));
        store.record(&richest, &ev.evaluate(&e.decode(&richest)));
        for _ in 0..30 {
            let g = e.canonical(&e.random(&mut rng));
            store.record(&g, &ev.evaluate(&e.decode(&g)));
        }
        let front = store.front();
        assert!(!front.is_empty());
        let flag = CancelFlag::new();
        assert_eq!(store.front_cancellable(&flag), Some(front));
        flag.set();
        assert_eq!(store.front_cancellable(&flag), None);
    }

    #[test]
    fn record_deduplicates_and_respects_the_bound() {
        let s = Scenario::paper();
        let e = Encoding::new(&s);
        let mut store = Store::new(&s, 0);
        assert_eq!(store.capacity(), 0);
        let mut ev = Evaluator::new(&s);
        let g = e.canonical(&e.random(&mut ChaCha8Rng::seed_from_u64(1)));
        let eval = ev.evaluate(&e.decode(&g));
        assert!(!store.record(&g, &eval));
        assert_eq!(store.dropped(), 1);
        let mut store = Store::new(&s, DEFAULT_STORE_BYTES);
        assert!(store.record(&g, &eval));
        assert!(!store.record(&g, &eval));
        assert!(store.contains(&g));
        assert_eq!(store.len(), 1);
    }
}
